"""The solver: control, built-ins, laziness, deep recursion, indexing, errors."""

import itertools

import pytest

from golog.engine import Engine
from golog.errors import PrologError
from golog.kb import KnowledgeBase, LoadError
from golog.reader import Clause, Reader
from golog.terms import Struct, resolve
from golog.writer import term_to_text

READER = Reader()


def engine_with(program: str = "") -> Engine:
    engine = Engine()
    for item in READER.parse(program):
        if isinstance(item, Clause):
            engine.add_clause(Struct(":-", (item.head, item.body)))
        else:
            assert engine.once(item.goal)
    return engine


def answers(engine: Engine, query: str, limit: int = 50) -> list[dict]:
    parsed = READER.read_query(query)
    found = []
    for _ in itertools.islice(engine.solve(parsed.goal), limit):
        found.append({n: term_to_text(resolve(v)) for n, v in parsed.variables.items()})
    return found


def values(engine, query, name, limit=50):
    return [a[name] for a in answers(engine, query, limit)]


def test_backtracking_conjunction_and_disjunction():
    e = engine_with("p(1). p(2). p(3). q(2). q(3).")
    assert values(e, "p(X), q(X)", "X") == ["2", "3"]
    assert values(e, "(X = a ; X = b ; X = c)", "X") == ["a", "b", "c"]


def test_cut_commits_to_the_first_clause_and_is_local_to_call():
    e = engine_with("""
        max(X, Y, X) :- X >= Y, !.
        max(_, Y, Y).
        first(X) :- member(X, [a, b, c]), !.
        t(X) :- call((member(X, [1, 2]), !)) ; X = 3.
    """)
    assert values(e, "max(3, 2, M)", "M") == ["3"]
    assert values(e, "max(1, 2, M)", "M") == ["2"]
    assert values(e, "first(X)", "X") == ["a"]
    assert values(e, "t(X)", "X") == ["1", "3"]


def test_if_then_else_negation_and_soft_cut():
    e = engine_with("r(1). r(2).")
    assert values(e, "(r(X) -> Y = yes ; Y = no)", "Y") == ["yes"]
    assert values(e, "(r(5) -> Y = yes ; Y = no)", "Y") == ["no"]
    assert values(e, "(r(X) *-> Y = X ; Y = none)", "Y") == ["1", "2"]
    assert answers(e, "\\+ r(3)") == [{}]
    assert answers(e, "not(r(1))") == []


def test_all_solutions_predicates():
    e = engine_with("age(ann, 31). age(bob, 25). age(cid, 31).")
    assert values(e, "findall(N, age(N, _), L)", "L") == ["[ann, bob, cid]"]
    assert values(e, "bagof(N, age(N, A), L)", "L") == ["[bob]", "[ann, cid]"]
    assert values(e, "setof(A-N, age(N, A), L)", "L") == ["[25 - bob, 31 - ann, 31 - cid]"]
    assert values(e, "setof(N, A^age(N, A), L)", "L") == ["[ann, bob, cid]"]
    assert answers(e, "bagof(N, age(N, 99), L)") == []
    assert values(e, "aggregate_all(count, age(_, 31), C)", "C") == ["2"]
    assert answers(e, "forall(age(_, A), A > 20)") == [{"A": "A"}]


def test_all_3_with_lists_and_implications_as_in_figure_6():
    e = engine_with("""
        assembled(peg1). assembled(peg2). assembled(sp1).
        represented_by(peg1, o15). represented_by(sp1, o6).
        defective(o99).
    """)
    assert answers(e, "all(C, [peg1, peg2], assembled(C))") == [{"C": "C"}]
    assert answers(e, "all(C, [peg1, cb1], assembled(C))") == []
    implication = "all(C, [peg1, sp1, lv1], [assembled(C), represented_by(C, X)] -> [not(defective(X))])"
    assert len(answers(e, implication)) == 1
    e2 = engine_with("assembled(sp1). represented_by(sp1, o6). defective(o6).")
    assert answers(e2, implication) == []


def test_arithmetic_and_comparison():
    e = engine_with()
    assert values(e, "X is 7 // 2 + 7 mod 3 * 2 ** 3", "X") == ["11"]
    assert values(e, "X is -7 // 2", "X") == ["-3"]
    assert values(e, "X is 2 ** 0.5 * 2 ** 0.5", "X") == ["2.0000000000000004"]
    assert values(e, "X is max(3, 4.0) + abs(-2)", "X") == ["6.0"]
    assert answers(e, "1 =:= 1.0, 1 \\== 1.0, 2 > 1, 1 =< 1") == [{}]
    with pytest.raises(PrologError, match="zero_divisor"):
        answers(e, "X is 1 / 0")
    with pytest.raises(PrologError, match="instantiation"):
        answers(e, "X is Y + 1")
    with pytest.raises(PrologError, match="evaluable"):
        answers(e, "X is foo + 1")


def test_term_construction_and_atoms():
    e = engine_with()
    assert values(e, "T =.. [f, a, B], functor(T, N, A)", "N") == ["f"]
    assert values(e, "functor(T, point, 2)", "T") == ["point(_, _)"]
    assert values(e, "arg(N, f(a, b), b)", "N") == ["2"]
    assert values(e, "atom_codes(A, [0'h, 0'i]), atom_length(A, L)", "L") == ["2"]
    assert values(e, "atom_concat(X, Y, ab)", "X") == ["''", "a", "ab"]
    assert values(e, "atom_number('12.5', N)", "N") == ["12.5"]
    assert answers(e, "copy_term(f(X, X, Y), f(A, B, D)), A == B, A \\== X, D \\== Y, var(A)") != []
    assert values(e, "sort([c, a, b, a], L)", "L") == ["[a, b, c]"]
    assert values(e, "msort([c, a, b, a], L)", "L") == ["[a, a, b, c]"]
    assert values(e, "length(L, N)", "N", limit=3) == ["0", "1", "2"]


def test_answers_come_lazily_one_at_a_time():
    e = engine_with("nat(0). nat(N) :- nat(M), N is M + 1.")
    assert values(e, "nat(X)", "X", limit=5) == ["0", "1", "2", "3", "4"]
    assert values(e, "between(1, inf, X), X * X > 50", "X", limit=1) == ["8"]


def test_clauses_of_any_size_compile_and_match():
    """Generated code once nested a level per subterm of a head (a list of about 98 elements did
    not load) and per goal of a body; now deep subterms are built and unified generically."""
    size = 2000
    e = engine_with(f"""
        numbers([{', '.join(map(str, range(size)))}]).
        shared([{', '.join(f'X{i}' for i in range(size))}], X5, X1999).
        long :- {', '.join(f'X{i} = {i}' for i in range(size))}, X1999 == {size - 1}.
        deep({'f(' * 500}X{')' * 500}, X).
    """)
    (answer,) = answers(e, f"numbers(L), length(L, N), N == {size}, last(L, {size - 1})")
    assert answer["N"] == str(size)
    assert answers(e, "numbers([0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10|T]), T = [11|_]") != []
    assert answers(e, "numbers([0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 11|_])") == []
    assert answers(e, "shared(L, a, b), L = [_, _, _, _, _, A|_], last(L, B)") != []
    (answer,) = answers(e, "shared(L, a, b), L = [_, _, _, _, _, A|_], last(L, B)")
    assert (answer["A"], answer["B"]) == ("a", "b")
    assert answers(e, "long") == [{}]
    (answer,) = answers(e, f"deep({'f(' * 500}g(Y){')' * 500}, Z)")
    assert answer["Z"] == "g(Y)"
    assert answers(e, f"deep({'f(' * 499}a{')' * 499}, _)") == []


def test_deep_recursion_does_not_use_the_python_stack():
    e = engine_with("""
        numbers(N, N, [N]) :- !.
        numbers(I, N, [I|T]) :- I1 is I + 1, numbers(I1, N, T).
        nrev([], []).
        nrev([H|T], R) :- nrev(T, RT), append(RT, [H], R).
        count(0) :- !.
        count(N) :- M is N - 1, count(M).
    """)
    (answer,) = answers(e, "numbers(1, 1000, L), nrev(L, R), reverse(L, R2), R == R2, R = [F|_]")
    assert answer["F"] == "1000"
    assert answers(e, "count(50000)") == [{}]
    (long,) = answers(e, "numbers(1, 30000, L), length(L, N)")
    assert long["N"] == "30000"


def test_exceptions_are_caught_by_matching_catchers_only():
    e = engine_with("risky(X) :- X > 1, throw(too_big(X)). risky(_).")
    assert values(e, "catch(risky(5), too_big(V), true)", "V") == ["5"]
    with pytest.raises(PrologError, match="too_big"):
        answers(e, "catch(risky(5), other, true)")
    # an exception raised after the catch/3 goal exited is not caught by it
    with pytest.raises(PrologError, match="late"):
        answers(e, "catch(member(X, [1, 2]), late, true), throw(late)")
    with pytest.raises(PrologError, match="unknown procedure nowhere / 0"):
        answers(e, "nowhere")


def test_database_changes():
    engine_with(":- dynamic counter/1.")
    e2 = engine_with()
    assert answers(e2, "assert(counter(0)), retract(counter(X)), assertz(counter(1)), asserta(counter(2))") != []
    assert values(e2, "counter(X)", "X") == ["2", "1"]
    assert values(e2, "retractall(counter(_)), findall(X, counter(X), L)", "L") == ["[]"]
    assert values(e2, "assert((double(X, Y) :- Y is 2 * X)), double(4, D)", "D") == ["8"]
    assert answers(e2, "clause(double(A, B), Body), Body = (B2 is 2 * A2), B2 == B, A2 == A") != []
    with pytest.raises(PrologError, match="permission"):
        answers(e2, "assert(atom(x))")


def test_first_argument_indexing_selects_only_matching_clauses():
    facts = "\n".join(f"parent(p{i}, c{i})." for i in range(10000))
    e = engine_with(facts)
    proc = e.procedures[("parent", 2)]
    assert len(proc.candidates("p4242")) == 1
    assert len(proc.candidates("nobody")) == 0
    assert values(e, "parent(p4242, C)", "C") == ["c4242"]
    # a call with a bound first argument leaves no choicepoint: its answer is the only one
    assert len(answers(e, "parent(p17, X)")) == 1


def test_list_library():
    e = engine_with("even(X) :- 0 is X mod 2. add(X, A0, A) :- A is A0 + X.")
    assert values(e, "nth1(2, [a, b, c], E)", "E") == ["b"]
    assert values(e, "nth0(I, [a, b, c], c)", "I") == ["2"]
    assert values(e, "last([a, b, c], E)", "E") == ["c"]
    assert values(e, "include(even, [1, 2, 3, 4], L)", "L") == ["[2, 4]"]
    assert values(e, "exclude(even, [1, 2, 3, 4], L)", "L") == ["[1, 3]"]
    assert values(e, "maplist(succ, [1, 2], L)", "L") == ["[2, 3]"]
    assert values(e, "foldl(add, [1, 2, 3], 0, S)", "S") == ["6"]
    assert values(e, "sum_list([1, 2.5], S), max_list([3, 1, 4], M)", "M") == ["4"]
    assert values(e, "select(b, [a, b, c], R)", "R") == ["[a, c]"]
    assert values(e, "subtract([a, b, c], [b], R)", "R") == ["[a, c]"]
    assert values(e, "list_to_set([a, b, a], R)", "R") == ["[a, b]"]
    assert values(e, "flatten([a, [b, [c]], []], R)", "R") == ["[a, b, c]"]


def test_output_goes_to_the_engine_stream():
    import io

    out = io.StringIO()
    e = Engine(out)
    assert answers(e, "write(f('A b')), nl, writeq('A b'), format(' ~w=~a~n', [x, y])") == [{}]
    assert out.getvalue() == "f(A b)\n'A b' x=y\n"


def test_a_body_goal_that_is_a_number_is_a_type_error():
    # compiling it used to raise AttributeError ('int' object has no attribute 'name')
    kb = KnowledgeBase()
    with pytest.raises(LoadError, match="type error: expected callable, found 3"):
        kb.load_text("foo :- bar, 3.\n", "bad.pl")
    with pytest.raises(PrologError, match="type error: expected callable, found 3"):
        kb.ask("assertz((foo :- 3))")
