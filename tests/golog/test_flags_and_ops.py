"""ISO built-ins of issue item 3: repeat/0, the Prolog flags, current_predicate/1, op/3 and
current_op/3, with the error terms SWI-Prolog 9 raises (see docs/golog.md for where golog
follows ISO instead)."""

from __future__ import annotations

import io
import itertools

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from golog.engine import Engine
from golog.errors import PrologError
from golog.kb import KnowledgeBase, LoadError
from golog.operators import STANDARD
from golog.reader import GologSyntaxError, Reader
from golog.terms import Struct, Term, deref, resolve
from golog.writer import term_to_text

from .test_iso_errors import is_instance


def new_engine() -> Engine:
    return Engine(io.StringIO())


def KnowledgeBank() -> KnowledgeBase:   # noqa: N802 - a knowledge base that prints nowhere
    return KnowledgeBase(io.StringIO())


def run(engine: Engine, query: str, limit: int = 20) -> list[dict[str, str]]:
    """The answers (at most ``limit``) to ``query``, read with the engine's operators and flags,
    each variable's value as text written with its operators."""
    parsed = Reader(engine.operators, engine.flags).read_query(query)
    found = []
    solutions = engine.solve(parsed.goal)
    try:
        for _ in itertools.islice(solutions, limit):
            found.append({name: term_to_text(resolve(var), operators=engine.operators)
                          for name, var in parsed.variables.items()})
    finally:
        solutions.close()
    return found


def error_of(engine: Engine, query: str) -> Term:
    """The formal part of the error ``query`` raises."""
    with pytest.raises(PrologError) as raised:
        run(engine, query)
    ball = raised.value.term
    assert isinstance(ball, Struct) and ball.name == "error" and len(ball.args) == 2, term_to_text(ball)
    return deref(ball.args[0])


def assert_error(engine: Engine, query: str, formal: str) -> None:
    found = error_of(engine, query)
    expected = Reader().read_term(formal)
    assert is_instance(found, expected), f"{query}: {term_to_text(found)}, expected {formal}"


# repeat/0

def test_repeat_succeeds_again_on_each_backtrack():
    engine = new_engine()
    assert len(run(engine, "repeat", limit=7)) == 7
    assert run(engine, "repeat, !") == [{}]
    # the classic loop: a counter in the database, repeat until it reaches 3
    assert run(engine, "assertz(c(0)), repeat, retract(c(N)), N1 is N + 1, assertz(c(N1)), N1 >= 3, !") \
        == [{"N": "2", "N1": "3"}]
    assert run(engine, "findall(X, (repeat, retract(c(X)), !), L)") == [{"X": "X", "L": "[3]"}]


# operator tables

def test_each_engine_reads_and_writes_with_its_own_operator_table():
    a, b = new_engine(), new_engine()
    assert a.operators is not b.operators and a.operators is not STANDARD
    a.operators.add(700, "xfx", "likes")
    likes = Struct("likes", ("x", "y"))
    assert Reader(a.operators).read_term("x likes y") == likes
    with pytest.raises(GologSyntaxError):
        Reader(b.operators).read_term("x likes y")
    assert term_to_text(likes, operators=a.operators) == "x likes y"
    assert term_to_text(likes, operators=b.operators) == term_to_text(likes) == "likes(x, y)"
    assert "likes" not in STANDARD and "likes" not in b.operators
    a.operators.add(0, "xfx", "likes")
    assert "likes" not in a.operators


# op/3 and current_op/3

def test_op_declares_operators_that_read_and_write():
    engine = new_engine()
    assert run(engine, "op(700, xfx, likes)") == [{}]
    assert run(engine, "X = (alice likes bob), X =.. L") == [{"X": "alice likes bob", "L": "['likes', alice, bob]"}]
    assert run(engine, "X = likes(a + b, c), Y = likes(a, b) + c") == [{"X": "a + b likes c", "Y": "(a likes b) + c"}]
    assert run(engine, "X = (a likes b + c), X = likes(_, _ + _)") == [{"X": "a likes b + c"}]
    assert run(engine, "writeq(likes(a, b)), format(' ~w ~q', [likes(c, d), likes(e, f)])") == [{}]
    assert engine.output.getvalue() == "a likes b c likes d e likes f"   # type: ignore[attr-defined]
    assert run(engine, "term_to_atom(likes(a, b), A), term_to_atom(T, 'x likes y')") \
        == [{"A": "'a likes b'", "T": "x likes y"}]
    with pytest.raises(GologSyntaxError):      # xfx: not associative
        run(engine, "X = (a likes b likes c)")
    # removed with priority 0: canonical form again
    assert run(engine, "op(0, xfx, likes), X = likes(a, b)") == [{"X": "likes(a, b)"}]
    with pytest.raises(GologSyntaxError):
        run(engine, "X = (a likes b)")


@pytest.mark.parametrize(("declaration", "text", "canonical", "written"), [
    ("op(200, xfy, ~>)", "a ~> b ~> c", "~>(a, ~>(b, c))", "a ~> b ~> c"),
    ("op(200, yfx, <~)", "a <~ b <~ c", "<~(<~(a, b), c)", "a <~ b <~ c"),
    ("op(200, yfx, <~)", "a <~ (b <~ c)", "<~(a, <~(b, c))", "a <~ (b <~ c)"),
    ("op(200, fy, ~)", "~ ~ a", "~(~(a))", "~ ~a"),
    ("op(200, fx, ?)", "? a", "?(a)", "?a"),
    ("op(200, fx, ?)", "?(?(a))", "?(?(a))", "? (?a)"),
    ("op(200, xf, is_true)", "a is_true", "is_true(a)", "a is_true"),
    ("op(200, yf, ++)", "a ++ ++", "++(++(a))", "a ++ ++"),
    ("op(200, xf, is_true)", "a + b is_true", "+(a, is_true(b))", "a + b is_true"),
    ("op(700, xf, is_true)", "a + b is_true", "is_true(+(a, b))", "a + b is_true"),
    ("op(200, xf, is_true)", "(a + b) is_true", "is_true(+(a, b))", "(a + b) is_true"),
    ("op(700, xfx, [likes, hates])", "a likes b", "likes(a, b)", "a likes b"),
    ("op(700, xfx, [likes, hates])", "a hates b", "hates(a, b)", "a hates b"),
])
def test_each_operator_type_reads_and_writes_back(declaration, text, canonical, written):
    engine = new_engine()
    assert run(engine, declaration) == [{}]
    expected = Reader().read_term(f"'$'({canonical})").args[0]      # canonical: no new operators
    read = Reader(engine.operators).read_term(text)
    assert read == expected
    assert term_to_text(read, operators=engine.operators) == written
    assert Reader(engine.operators).read_term(written) == read


@pytest.mark.parametrize("text", ["a ~~ b ~~ c", "a is_ok is_ok", "- a is_ok is_ok"])
def test_non_associative_operators_do_not_chain(text):
    engine = new_engine()
    assert run(engine, "op(200, xfx, ~~), op(200, xf, is_ok)") == [{}]
    with pytest.raises(GologSyntaxError):
        Reader(engine.operators).read_term(text)


def test_an_operator_name_the_reader_takes_only_quoted_is_written_canonically():
    engine = new_engine()
    assert run(engine, "op(700, xfx, 'my op'), current_op(P, T, 'my op')") == [{"P": "700", "T": "xfx"}]
    assert run(engine, "X = 'my op'(a, b)") == [{"X": "'my op'(a, b)"}]


def test_op_of_one_engine_or_knowledge_base_is_no_operator_of_another():
    a, b = new_engine(), new_engine()
    run(a, "op(700, xfx, likes)")
    assert run(b, "current_op(P, T, likes)") == []
    with pytest.raises(GologSyntaxError):
        run(b, "X = (alice likes bob)")
    kb1, kb2 = KnowledgeBase(io.StringIO()), KnowledgeBase(io.StringIO())
    kb1.load_text(":- op(700, xfx, likes).\nalice likes bob.\n")
    assert [str(answer["X"]) for answer in kb1.query("X likes bob")] == ["alice"]
    with pytest.raises(GologSyntaxError):
        list(kb2.query("X likes bob"))
    assert "likes" not in STANDARD


def test_a_file_reads_its_later_clauses_and_frames_with_its_operators():
    kb = KnowledgeBank()
    kb.load_text(
        "likes(carol, dave).\n"
        ":- op(700, xfx, likes).\n"
        "alice likes bob.\n"
        "friends(X, Y) :- X likes Y ; Y likes X.\n"
        ":- op(200, xf, is_done).\n"
        "Frame: task { state: assembly is_done  pairs: [a likes b] }\n")
    assert [term_to_text(a["Y"]) for a in kb.query("friends(bob, Y)")] == ["alice"]
    assert [term_to_text(a["X"]) for a in kb.query("friends(X, dave)")] == ["carol"]
    assert kb.get_values("task", "state") == [Struct("is_done", ("assembly",))]
    assert kb.show_frame("task") == "Frame: task {\nstate: assembly is_done\npairs: [a likes b]\n}"
    # a directive reads with the operators declared before it, too
    kb.load_text(":- op(700, xfx, hates).\n:- X = (a hates b), assertz(fact(X)).\n")
    assert [term_to_text(a["X"], operators=kb.engine.operators) for a in kb.query("fact(X)")] == ["a hates b"]


def test_a_failed_load_takes_back_its_operators():
    kb = KnowledgeBank()
    with pytest.raises(GologSyntaxError):
        kb.load_text(":- op(700, xfx, likes).\nalice likes bob.\nfoo(.\n")
    assert "likes" not in kb.engine.operators
    with pytest.raises(LoadError):
        kb.load_text(":- op(700, xfx, likes), op(0, yfx, -).\n:- fail_with_an_error.\n")
    assert "likes" not in kb.engine.operators and kb.engine.operators.infix("-") == (500, "yfx")
    assert list(kb.query("current_predicate(likes/2)")) == []


def test_a_saved_knowledge_base_declares_its_operators_first():
    kb = KnowledgeBank()
    kb.load_text(":- op(700, xfx, likes), op(200, xf, is_done), op(0, fy, \\).\n"
                 "alice likes bob.\nFrame: task { state: assembly is_done }\n")
    text = kb.to_text()
    assert text.index(":- op(200, xf, is_done).") < text.index("Frame: task") < text.index("alice likes bob.")
    assert r":- op(0, fy, '\\')." in text and ":- op(700, xfx, likes)." in text
    again = KnowledgeBank()
    again.load_text(text)
    assert again.snapshot() == kb.snapshot()
    assert again.to_text() == text


OP_ERRORS = [
    ("op(_, xfx, foo)", "instantiation_error"),
    ("op(700, _, foo)", "instantiation_error"),
    ("op(700, xfx, _)", "instantiation_error"),
    ("op(700, xfx, [foo|_])", "instantiation_error"),
    ("op(700, xfx, [foo, _])", "instantiation_error"),
    ("op(a, xfx, foo)", "type_error(integer, a)"),
    ("op(700.0, xfx, foo)", "type_error(integer, 700.0)"),
    ("op(1201, xfx, foo)", "domain_error(operator_priority, 1201)"),
    ("op(-1, xfx, foo)", "domain_error(operator_priority, -1)"),
    ("op(700, 1, foo)", "type_error(atom, 1)"),
    ("op(700, yfy, foo)", "domain_error(operator_specifier, yfy)"),
    ("op(700, xfx, 1)", "type_error(list, 1)"),
    ("op(700, xfx, f(x))", "type_error(list, f(x))"),
    ("op(700, xfx, [foo|bar])", "type_error(list, [foo|bar])"),
    ("op(700, xfx, [foo, 1])", "type_error(atom, 1)"),
    ("op(700, xfx, \"foo\")", "type_error(list, \"foo\")"),
    ("op(1000, xfy, ',')", "permission_error(modify, operator, ',')"),
    ("op(0, xfy, ',')", "permission_error(modify, operator, ',')"),
    ("op(700, xfx, [foo, ','])", "permission_error(modify, operator, ',')"),
    ("op(700, xfx, '|')", "permission_error(create, operator, '|')"),
    ("op(1100, fy, '|')", "permission_error(create, operator, '|')"),
    ("op(700, xfx, {})", "permission_error(create, operator, {})"),
    ("op(200, xf, +)", "permission_error(create, operator, +)"),          # + is infix
    ("op(200, xf, foo), op(700, xfx, foo)", "permission_error(create, operator, foo)"),
    # ISO's order: the priority is checked before the specifier, the specifier before the names
    ("op(1201, yfy, 1)", "domain_error(operator_priority, 1201)"),
    ("op(700, yfy, 1)", "domain_error(operator_specifier, yfy)"),
]


@pytest.mark.parametrize(("goal", "formal"), OP_ERRORS)
def test_op_raises_the_iso_errors(goal, formal):
    assert_error(new_engine(), goal, formal)


def test_op_changes_nothing_when_it_raises_and_allows_what_iso_allows():
    engine = new_engine()
    assert_error(engine, "op(700, xfx, [foo, ','])", "permission_error(modify, operator, ',')")
    assert "foo" not in engine.operators
    # the bar may be an infix operator of priority 1001 or more, or be removed; [] declares nothing
    assert run(engine, "op(1150, xfx, '|'), current_op(P, T, '|')") == [{"P": "1150", "T": "xfx"}]
    assert run(engine, "op(700, xfx, [])") == [{}]
    # once + is no infix operator, it may be a postfix one
    assert run(engine, "op(0, yfx, +), op(200, xf, +), findall(P-T, current_op(P, T, +), L)") \
        == [{"P": "P", "T": "T", "L": "[200 - fy, 200 - xf]"}]


def test_current_op_enumerates_the_table():
    engine = new_engine()
    assert run(engine, "current_op(P, T, +)") == [{"P": "200", "T": "fy"}, {"P": "500", "T": "yfx"}]
    assert run(engine, "current_op(700, xfx, =)") == [{}]
    assert run(engine, "current_op(1201, T, N)") == []
    assert run(engine, "current_op(P, xfx, likes)") == []
    count = run(engine, "findall(P-T-N, current_op(P, T, N), L), length(L, C)")[0]["C"]
    assert int(count) == len(list(engine.operators.operators())) > 40
    run(engine, "op(700, xfx, likes)")
    assert run(engine, "current_op(P, T, likes)") == [{"P": "700", "T": "xfx"}]
    assert run(engine, "findall(N-T, current_op(1200, T, N), L), msort(L, S)")[0]["S"] \
        == "['-->' - xfx, ':-' - fx, ':-' - xfx, '?-' - fy]"


CURRENT_OP_ERRORS = [      # SWI-Prolog's (its tests, src/Tests/core/test_op.pl)
    ("current_op(_, _, 1)", "type_error(atom, 1)"),
    ("current_op(_, 1, _)", "type_error(atom, 1)"),
    ("current_op(_, xxx, _)", "domain_error(operator_specifier, xxx)"),
    ("current_op(x, _, _)", "type_error(integer, x)"),
    ("current_op(1.2, _, _)", "type_error(integer, 1.2)"),
]


@pytest.mark.parametrize(("goal", "formal"), CURRENT_OP_ERRORS)
def test_current_op_raises_swi_prologs_errors(goal, formal):
    assert_error(new_engine(), goal, formal)


# set_prolog_flag/2 and current_prolog_flag/2

def test_current_prolog_flag_reports_and_enumerates_the_flags():
    engine = new_engine()
    assert run(engine, "current_prolog_flag(bounded, B), current_prolog_flag(max_integer, Max), "
                       "current_prolog_flag(min_integer, Min)") \
        == [{"B": "false", "Max": "9223372036854775807", "Min": "-9223372036854775808"}]
    assert run(engine, "current_prolog_flag(unknown, U), current_prolog_flag(double_quotes, D), "
                       "current_prolog_flag(occurs_check, O)") == [{"U": "error", "D": "string", "O": "false"}]
    flags = [answer["F"] for answer in run(engine, "current_prolog_flag(F, _)")]
    assert flags == ["bounded", "max_integer", "min_integer", "integer_rounding_function", "max_arity",
                     "unknown", "double_quotes", "occurs_check"]
    assert run(engine, "current_prolog_flag(F, error)") == [{"F": "unknown"}]
    assert run(engine, "current_prolog_flag(no_such_flag, _)") == []      # SWI-Prolog fails; ISO raises
    assert run(engine, "set_prolog_flag(unknown, fail), current_prolog_flag(unknown, V)") == [{"V": "fail"}]
    assert run(new_engine(), "current_prolog_flag(unknown, V)") == [{"V": "error"}]   # flags are per engine


FLAG_ERRORS = [
    ("set_prolog_flag(_, true)", "instantiation_error"),
    ("set_prolog_flag(unknown, _)", "instantiation_error"),
    ("set_prolog_flag(1, true)", "type_error(atom, 1)"),
    ("set_prolog_flag(f(x), true)", "type_error(atom, f(x))"),
    ("set_prolog_flag(no_such_flag, true)", "domain_error(prolog_flag, no_such_flag)"),
    ("set_prolog_flag(unknown, maybe)", "domain_error(flag_value, unknown+maybe)"),
    ("set_prolog_flag(unknown, 1)", "domain_error(flag_value, unknown+1)"),
    ("set_prolog_flag(double_quotes, text)", "domain_error(flag_value, double_quotes+text)"),
    ("set_prolog_flag(occurs_check, yes)", "domain_error(flag_value, occurs_check+yes)"),
    ("set_prolog_flag(bounded, true)", "permission_error(modify, flag, bounded)"),
    ("set_prolog_flag(bounded, false)", "permission_error(modify, flag, bounded)"),
    ("set_prolog_flag(max_integer, 5)", "permission_error(modify, flag, max_integer)"),
    ("set_prolog_flag(min_integer, 5)", "permission_error(modify, flag, min_integer)"),
    ("set_prolog_flag(max_arity, 5)", "permission_error(modify, flag, max_arity)"),
    ("current_prolog_flag(1, _)", "type_error(atom, 1)"),
    ("current_prolog_flag(f(x), _)", "type_error(atom, f(x))"),
]


@pytest.mark.parametrize(("goal", "formal"), FLAG_ERRORS)
def test_the_flag_builtins_raise_the_iso_errors(goal, formal):
    assert_error(new_engine(), goal, formal)


def test_the_unknown_flag_decides_what_an_unknown_procedure_does(capsys):
    engine = new_engine()
    assert_error(engine, "no_such_procedure(1)", "existence_error(procedure, no_such_procedure/1)")
    run(engine, "set_prolog_flag(unknown, fail)")
    assert run(engine, "no_such_procedure(1)") == []
    assert run(engine, "catch(no_such_procedure(1), _, true)") == []
    assert run(engine, "\\+ no_such_procedure(1)") == [{}]
    assert capsys.readouterr().err == ""
    run(engine, "set_prolog_flag(unknown, warning)")
    assert run(engine, "no_such_procedure(1)") == []
    assert "unknown procedure no_such_procedure/1" in capsys.readouterr().err
    run(engine, "set_prolog_flag(unknown, error)")
    assert_error(engine, "call(no_such_procedure, 1)", "existence_error(procedure, no_such_procedure/1)")
    # a dynamic procedure is known, clauses or not
    assert run(engine, "dynamic(known/1), \\+ known(_)") == [{}]


def test_the_unknown_flag_leaves_slots_answered_from_frames():
    kb = KnowledgeBank()
    kb.load_text(":- set_prolog_flag(unknown, fail).\nFrame: gripper { weight: 3 }\n")
    assert [a["W"] for a in kb.query("weight(gripper, W)")] == [3]
    assert list(kb.query("colour(gripper, C)")) == []


@pytest.mark.parametrize(("mode", "value"), [
    ("codes", "[97, 98, 99]"), ("chars", "[a, b, c]"), ("atom", "abc"), ("string", '"abc"')])
def test_the_reader_honours_the_double_quotes_flag(mode, value):
    engine = new_engine()
    run(engine, f"set_prolog_flag(double_quotes, {mode})")
    assert run(engine, 'X = "abc"') == [{"X": value}]
    assert run(engine, "term_to_atom(T, '\"abc\"')") == [{"T": value}]
    kb = KnowledgeBank()
    kb.load_text(f':- set_prolog_flag(double_quotes, {mode}).\np("abc").\nFrame: f {{ s: "abc" }}\n')
    assert [term_to_text(a["X"]) for a in kb.query("p(X)")] == [value]
    assert [term_to_text(v) for v in kb.get_values("f", "s") or []] == [value]


def test_double_quotes_hold_from_the_directive_on_and_a_failed_load_takes_them_back():
    kb = KnowledgeBank()
    kb.load_text('p("ab").\n:- set_prolog_flag(double_quotes, codes).\nq("ab").\n')
    assert [term_to_text(a["X"]) for a in kb.query("p(X)")] == ['"ab"']
    assert [term_to_text(a["X"]) for a in kb.query("q(X)")] == ["[97, 98]"]
    assert [term_to_text(a["X"]) for a in kb.query('X = "ab"')] == ["[97, 98]"]
    with pytest.raises(GologSyntaxError):
        kb.load_text(":- set_prolog_flag(double_quotes, atom), set_prolog_flag(unknown, fail).\nfoo(.\n")
    assert kb.engine.flags["double_quotes"] == "codes" and kb.engine.flags["unknown"] == "error"


def test_the_occurs_check_flag_holds_for_every_unification():
    engine = new_engine()
    for clause in ("u(X, X)", "p(X, f(X))", "my_unify(X, s(X)) :- fail", "my_unify(_, _) :- fail"):
        engine.add_clause(Reader().read_term(clause))
    # false, the default: cyclic terms are made (and the clauses get compiled); \+ \+ undoes
    # them before they are written
    cyclic = "\\+ \\+ (X = f(X), u(Y, f(Y)), p(Z, Z), append([], W, f(W)))"
    assert len(run(engine, cyclic)) == 1
    run(engine, "set_prolog_flag(occurs_check, true)")
    for goal in ("X = f(X)", "u(Y, f(Y))", "p(Z, Z)", "append([], W, f(W))", "X = f(Y), Y = g(X)",
                 "f(X, Y) = f(Y, g(X))", "retractall(u(X, f(X))), fail"):
        assert run(engine, f"\\+ \\+ ({goal})") == [], goal     # (a cyclic answer is never written)
    assert run(engine, "X \\= f(X), unify_with_occurs_check(Y, g(Z)), u(A, b)") \
        == [{"X": "X", "Y": "g(Z)", "Z": "Z", "A": "b"}]
    run(engine, "set_prolog_flag(occurs_check, error)")
    for goal, culprit in (("X = f(X)", "f(_)"), ("u(Y, f(Y))", "f(_)"), ("my_unify(X, X)", "s(_)"),
                          ("p(Z, Z)", "f(_)")):
        formal = error_of(engine, f"\\+ \\+ ({goal})")
        assert is_instance(formal, Reader().read_term(f"occurs_check(_, {culprit})")), goal
        assert isinstance(formal, Struct) and deref(formal.args[1]).args[0] is deref(formal.args[0])   # X, f(X)
    assert run(engine, "catch(X = f(X), error(occurs_check(_, _), _), true)") == [{"X": "X"}]
    run(engine, "set_prolog_flag(occurs_check, false)")
    assert len(run(engine, cyclic)) == 1


# current_predicate/1

def test_current_predicate_enumerates_the_users_predicates_only():
    engine = new_engine()
    assert run(engine, "current_predicate(P)") == []           # the library's and built-ins are not the user's
    for goal in ("current_predicate(append/3)", "current_predicate(atom/1)", "current_predicate(call/1)",
                 "current_predicate(member/_)", "current_predicate(_/_)"):
        assert run(engine, goal) == [], goal
    run(engine, "assertz(edge(a, b)), assertz(edge(b, c)), assertz((path(X, Y) :- edge(X, Y))), dynamic(seen/1)")
    engine.add_clause(Reader().read_term("greeting(S0, S) :- S0 = [hello|S]"))   # greeting --> [hello]
    engine.add_clause(Reader().read_term("caller :- never_defined"))     # a mere reference defines nothing
    assert [a["P"] for a in run(engine, "current_predicate(P)")] \
        == ["caller / 0", "edge / 2", "greeting / 2", "path / 2", "seen / 1"]
    assert run(engine, "current_predicate(edge/A)") == [{"A": "2"}]
    assert run(engine, "current_predicate(N/2)") == [{"N": "edge"}, {"N": "greeting"}, {"N": "path"}]
    assert run(engine, "current_predicate(seen/1)") == [{}]      # dynamic, with no clauses
    assert run(engine, "current_predicate(edge/3)") == []
    assert run(engine, "current_predicate(never_defined/0)") == []
    assert run(engine, "current_predicate(greeting//0)") == [{}]   # a grammar rule's, two arguments fewer
    assert run(engine, "current_predicate(N//A)") == [{"N": "edge", "A": "0"}, {"N": "greeting", "A": "0"},
                                                        {"N": "path", "A": "0"}]
    assert run(engine, "retract(edge(a, b)), retract(edge(b, c)), current_predicate(edge/2)") == [{}]
    assert run(engine, "abolish(edge/2), current_predicate(edge/2)") == []


CURRENT_PREDICATE_ERRORS = [       # SWI-Prolog's (pl-proc.c): the whole indicator is named
    ("current_predicate(4)", "type_error(predicate_indicator, 4)"),
    ("current_predicate(foo)", "type_error(predicate_indicator, foo)"),
    ("current_predicate(foo(1, 2))", "type_error(predicate_indicator, foo(1, 2))"),
    ("current_predicate(1/2)", "type_error(predicate_indicator, 1/2)"),
    ("current_predicate(foo/bar)", "type_error(predicate_indicator, foo/bar)"),
    ("current_predicate(foo/1.0)", "type_error(predicate_indicator, foo/1.0)"),
    ("current_predicate(foo/(-1))", "domain_error(not_less_than_zero, -1)"),
]


@pytest.mark.parametrize(("goal", "formal"), CURRENT_PREDICATE_ERRORS)
def test_current_predicate_raises_swi_prologs_errors(goal, formal):
    assert_error(new_engine(), goal, formal)


def test_the_browser_reads_and_answers_with_the_knowledge_bases_operators_and_flags():
    from golog.repl import Browser

    kb, out, err = KnowledgeBank(), io.StringIO(), io.StringIO()
    text = (":- op(700, xfx, likes).\n?- X = likes(a, b), Y = (c likes d).\n"
            ":- set_prolog_flag(double_quotes, chars).\n?- X = \"ab\".\n")
    Browser(kb, io.StringIO(text), out, err).run()
    assert err.getvalue() == ""
    assert out.getvalue().splitlines() == ["Yes", "X = (a likes b)", "Y = (c likes d)", "Yes", "Yes", "X = [a, b]",
                                          "Yes"]


USER_OPERATORS = [(700, "xfx", "likes"), (200, "xfy", "~>"), (400, "yfx", "<~"), (200, "fy", "~"),
                  (900, "fx", "??"), (200, "xf", "is_done"), (150, "yf", "++"), (1150, "fx", "rule")]


@settings(max_examples=400, deadline=None)
@given(st.recursive(
    st.one_of(st.sampled_from(["a", "b", "likes", "~", "++", "is_done", "-", "rule"]), st.integers(-5, 5)),
    lambda children: st.one_of(
        st.builds(lambda name, args: Struct(name, tuple(args)),
                  st.sampled_from(["likes", "~>", "<~", "~", "??", "is_done", "++", "rule", "-", "+", "f"]),
                  st.lists(children, min_size=1, max_size=2)),
        st.lists(children, max_size=2).map(lambda items: Struct(".", (items[0], "[]")) if items else "[]")),
    max_leaves=10))
def test_terms_written_with_user_operators_read_back_equal(term):
    engine = new_engine()
    for priority, type_, name in USER_OPERATORS:
        engine.operators.add(priority, type_, name)
    text = term_to_text(term, operators=engine.operators)
    assert Reader(engine.operators).read_term(text) == term, text
