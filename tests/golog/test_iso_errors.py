"""The built-ins raise ISO/IEC 13211-1 error terms (as SWI-Prolog 9 does) on bad arguments, and
no argument makes one leak a Python exception."""

import io
import itertools
import random

import pytest

from golog.engine import CONTROL, DETERMINISTIC, NONDETERMINISTIC, Engine
from golog.errors import PrologError
from golog.reader import read_term
from golog.terms import String, Struct, Term, Var, deref, make_list, substitute, unify, variant
from golog.writer import term_to_text

# goal -> the formal part of the error it raises, error(Formal, _)
ERRORS = [
    # control: the whole goal is named when a part of it is not callable
    ("call((fail, 1))", "type_error(callable, (fail, 1))"),
    ("call((write(3), 1))", "type_error(callable, (write(3), 1))"),
    ("call((1 ; true))", "type_error(callable, (1 ; true))"),
    ("call(',', fail, 3)", "type_error(callable, (fail, 3))"),
    ("X = 1, call((fail, X))", "type_error(callable, (fail, 1))"),
    ("findall(X, (fail, 1), L)", "type_error(callable, (fail, 1))"),
    ("call(_)", "instantiation_error"),
    ("call((true, _))", "instantiation_error"),
    # the database
    ("asserta((foo :- 4))", "type_error(callable, 4)"),
    ("assertz((foo :- bar, (baz ; 4)))", "type_error(callable, 4)"),
    ("asserta((atom(_) :- true))", "permission_error(modify, static_procedure, atom/1)"),
    ("clause(atom(_), B)", "permission_error(access, private_procedure, atom/1)"),
    ("clause(_, B)", "instantiation_error"),
    ("clause(4, B)", "type_error(callable, 4)"),
    ("clause(f(_), 5)", "type_error(callable, 5)"),
    ("abolish(foo/(-1))", "domain_error(not_less_than_zero, -1)"),
    ("abolish(foo/a)", "type_error(integer, a)"),
    ("abolish(foo/_)", "instantiation_error"),
    ("abolish(_/2)", "instantiation_error"),
    ("abolish(5/2)", "type_error(atom, 5)"),
    ("abolish(foo)", "type_error(predicate_indicator, foo)"),
    ("abolish(abolish/1)", "permission_error(modify, static_procedure, abolish/1)"),
    ("current_predicate(4)", "type_error(predicate_indicator, 4)"),
    # characters and codes
    ("char_code(C, -2)", "representation_error(character_code)"),
    ("char_code(C, 1114112)", "representation_error(character_code)"),
    ("char_code(a, x)", "type_error(integer, x)"),
    ("char_code(ab, X)", "type_error(character, ab)"),
    ("char_code(_, _)", "instantiation_error"),
    ("atom_length(atom, '4')", "type_error(integer, '4')"),
    ("atom_length(atom, -4)", "domain_error(not_less_than_zero, -4)"),
    ("atom_length(_, 4)", "instantiation_error"),
    ("atom_chars(A, [a, b|_])", "instantiation_error"),
    ("atom_chars(A, [a, _, c])", "instantiation_error"),
    ("atom_chars(A, [a, f(b)])", "type_error(character, f(b))"),
    ("atom_chars(f(a), L)", "type_error(atom, f(a))"),
    ("atom_chars(A, iso)", "type_error(list, iso)"),
    ("atom_chars(abc, [1, 2, 3])", "type_error(character, 1)"),
    ("atom_chars('ABC', ['B'|'C'])", "type_error(list, ['B'|'C'])"),
    ("atom_codes(A, [0'a, -1])", "representation_error(character_code)"),
    ("atom_codes(A, [0'a, x])", "type_error(integer, x)"),
    # number conversion
    ("number_codes(a, L)", "type_error(number, a)"),
    ("number_codes(A, L)", "instantiation_error"),
    ("number_codes(A, 4)", "type_error(list, 4)"),
    ("number_codes(A, [0'a|_])", "instantiation_error"),
    ("number_codes(A, [0'4, -1])", "representation_error(character_code)"),
    ("number_codes(A, [0'a])", "syntax_error(illegal_number)"),
    ("number_chars(a, L)", "type_error(number, a)"),
    ("number_chars(A, ['1'|_])", "instantiation_error"),
    ("number_chars(A, ['1', f(b)])", "type_error(character, f(b))"),
    ("number_chars(A, [a])", "syntax_error(illegal_number)"),
    ("atom_number(A, foo)", "type_error(number, foo)"),
    # term construction and inspection
    ("functor(T, foo, -1)", "domain_error(not_less_than_zero, -1)"),
    ("functor(T, foo, a)", "type_error(integer, a)"),
    ("functor(T, foo(a), 1)", "type_error(atomic, foo(a))"),
    ("functor(T, 1.5, 1)", "type_error(atom, 1.5)"),
    ("functor(T, N, 3)", "instantiation_error"),
    ("functor(T, foo, N)", "instantiation_error"),
    ("functor(T, foo, 100000000000)", "resource_error(memory)"),
    ("X =.. [f(a)]", "type_error(atomic, f(a))"),
    ("X =.. [a(b), 1]", "type_error(atom, a(b))"),
    ("X =.. [3, 1]", "type_error(atom, 3)"),
    ("X =.. [_, bar]", "instantiation_error"),
    ("X =.. []", "domain_error(non_empty_list, [])"),
    ("X =.. [foo|bar]", "type_error(list, [foo|bar])"),
    ("_ =.. [foo, a|_]", "instantiation_error"),
    ("f(a) =.. foo", "type_error(list, foo)"),
    ("arg(-3, foo(a, b), A)", "domain_error(not_less_than_zero, -3)"),
    ("arg(a, foo(a, b), A)", "type_error(integer, a)"),
    ("arg(1, X, a)", "instantiation_error"),
    ("arg(1, atom, A)", "type_error(compound, atom)"),
    # comparison and sorting
    ("compare(1+2, 3, 3.0)", "type_error(atom, 1+2)"),
    ("compare(foo, 3, 3.0)", "domain_error(order, foo)"),
    ("sort([a|_], _)", "instantiation_error"),
    ("msort([a|_], _)", "instantiation_error"),
    ("keysort([1-a|_], _)", "instantiation_error"),
    ("keysort([1-a, _], _)", "instantiation_error"),
    ("keysort([1-a, b], _)", "type_error(pair, b)"),
    ("sort([b, a], foo)", "type_error(list, foo)"),
    ("findall(X, true, [A|foo])", "type_error(list, [A|foo])"),
    ("length(L, -1)", "domain_error(not_less_than_zero, -1)"),
    ("length([], a)", "type_error(integer, a)"),
    ("length([a|b], N)", "type_error(list, [a|b])"),
    ("length(L, 100000000000)", "resource_error(memory)"),
    # arithmetic and output
    ("succ(a, X)", "type_error(integer, a)"),
    ("succ(1, b)", "type_error(integer, b)"),
    ("succ(X, -1)", "type_error(not_less_than_zero, -1)"),  # SWI-Prolog's term
    ("plus(a, 1, X)", "type_error(integer, a)"),
    ("plus(X, Y, 1)", "instantiation_error"),
    ("X is 2 ** (2 ** 100)", "resource_error(memory)"),
    ("X is 1 << (2 ** 100)", "resource_error(memory)"),
    ("X is (-8.0) ** 0.5", "evaluation_error(undefined)"),
    ("tab(100000000000)", "resource_error(memory)"),
    ("format(atom(A), '~100000000000n', [])", "resource_error(memory)"),
    ("format(atom(A), '~e', [10 ** 400])", "evaluation_error(float_overflow)"),
    ("format(atom(A), '~s', [[0'a|_]])", "instantiation_error"),
    ("format(_, a, [])", "instantiation_error"),
    ("aggregate_all(_, true, C)", "instantiation_error"),
    ("atomic_list_concat(L, '', abc)", "domain_error(non_empty_atom, '')"),
    ("term_to_atom(T, 'foo(')", "syntax_error(_)"),
]

# goals that must succeed
SUCCEEDS = [
    # bagof unifies the witnesses: the same variables, not fresh ones
    "bagof(X, (X = Y ; X = Z), L), L == [Y, Z]",
    "setof(X-Y, member(X-Y, [b-1, a-2, a-1]), L), L == [a-1, a-2, b-1]",
    "asserta((bar(X) :- X)), clause(bar(Y), B), B == call(Y)",
    "asserta((bar2(X) :- (true ; X))), clause(bar2(Y), B), B == (true ; call(Y))",
    "findall(Z-X, call((Z = !, member(X, [1, 2]), Z)), L), L == [!-1, !-2]",   # a cut bound late is local
    # number_codes parses a complete list, and a string is a text as a code list is
    "number_codes(33.0, \"3.3E+01\")",
    "number_codes(33.0, [0'3, 0'., 0'3, 0'E, 0'+, 0'0, 0'1])",
    "number_codes(N, \" 0x1f\"), N == 31",
    "number_codes(33.0, L), number_codes(N, L), N == 33.0",
    "number_chars(12, ['1', '2'])",
    "number_chars(N, ['3', '.', '5']), N == 3.5",
    "atom_codes(A, \"abc\"), A == abc",
    "atom_chars('North', ['N'|X]), X == [o, r, t, h]",
    "char_code(a, 0'a)",
    "arg(N, foo(a, b), b), N == 2",
    "functor(T, foo, 0), T == foo",
    "functor(T, 1.1, 0), T == 1.1",
    "X =.. [1.5], X == 1.5",
    "abolish(foo/2)",
    "assertz(gone(1)), abolish(gone/1), catch(gone(_), error(existence_error(procedure, gone/1), _), true)",
    "predsort(compare, [c, a, b, a], L), L == [a, b, c]",
    "aggregate_all(sum(X), member(X, [1, 2.5]), S), S == 3.5",
    "X is 10 ** 5000, atom_length(X, 5001)",
    "format(atom(A), '~s', [\"abc\"]), A == abc",
]

# goals that must fail
FAILS = [
    "call((fail, X))",
    "call((fail, call(1)))",
    "arg(0, foo(a, b), foo)",
    "arg(3, foo(a, b), _)",
    "atom_length(scarlet, 5)",
    "atom_chars(soap, [s, o, p])",
    "number_codes(123, [0'2|_])",
    "succ(X, 0)",
    "predsort(no_order, [b, a], L)",
    "predsort(never, [b, a], L)",
    "bagof(X, fail, L)",
]


def solve(goal: str, limit: int = 5) -> int:
    """The number of solutions of ``goal`` (at most ``limit``) in a new engine."""
    engine = Engine(io.StringIO())
    for clause in ("no_order(maybe, _, _)", "never(_, _, _) :- fail"):    # predicates for predsort/3
        engine.add_clause(read_term(clause))
    solutions = engine.solve(read_term(goal))
    try:
        return sum(1 for _ in itertools.islice(solutions, limit))
    finally:
        solutions.close()


def is_instance(term: Term, pattern: Term) -> bool:
    """True when ``term`` is ``pattern`` with some of its variables bound."""
    mgu = unify(pattern, term)
    return mgu is not None and variant(substitute(term, mgu), term)


@pytest.mark.parametrize(("goal", "formal"), ERRORS)
def test_a_bad_argument_raises_the_iso_error_term(goal: str, formal: str) -> None:
    with pytest.raises(PrologError) as raised:
        solve(goal)
    ball = raised.value.term
    assert isinstance(ball, Struct) and ball.name == "error" and len(ball.args) == 2
    assert is_instance(deref(ball.args[0]), read_term(formal)), term_to_text(ball)


@pytest.mark.parametrize("goal", SUCCEEDS)
def test_the_goal_succeeds(goal: str) -> None:
    assert solve(goal) > 0


@pytest.mark.parametrize("goal", FAILS)
def test_the_goal_fails(goal: str) -> None:
    assert solve(goal) == 0


# The fuzz: every built-in of the engine, with every combination of these arguments.

def hostile() -> list[Term]:
    """Arguments a built-in may be given: unbound, an atom, a negative, a huge integer, a float,
    NaN, a string, a compound, a partial list and a list (new terms for each call; an index that
    repeats puts the same term in two places, ``length(L, L)``)."""
    return [Var(), "foo", -1, 2 ** 100, 1.5, float("nan"), String("abc"), Struct("f", ("a",)),
            make_list(["a"], Var()), make_list([1, "a"])]


#: The formal parts of ISO error terms, name -> arity; format/1 is SWI-Prolog's error of format/2.
ISO_FORMALS = {"instantiation_error": 0, "type_error": 2, "domain_error": 2, "existence_error": 2,
               "permission_error": 3, "representation_error": 1, "evaluation_error": 1,
               "resource_error": 1, "syntax_error": 1, "format": 1}

#: Combinations tried of a built-in with more than three arguments (all for fewer).
SAMPLES = 300


def builtins() -> list[tuple[str, int]]:
    procedures = Engine(io.StringIO()).procedures
    # throw/1 raises its argument, whatever it is: it is what throw is for
    return sorted(key for key, proc in procedures.items()
                  if proc.kind in (DETERMINISTIC, NONDETERMINISTIC, CONTROL) and key != ("throw", 1))


def argument_lists(arity: int) -> list[tuple[int, ...]]:
    """Indexes into ``hostile()`` for each argument."""
    count = len(hostile())
    if arity <= 3:
        return list(itertools.product(range(count), repeat=arity))
    rng = random.Random(arity)
    return [tuple(rng.randrange(count) for _ in range(arity)) for _ in range(SAMPLES)]


def is_iso_error(ball: Term) -> bool:
    ball = deref(ball)
    if not (isinstance(ball, Struct) and ball.name == "error" and len(ball.args) == 2):
        return False
    formal = deref(ball.args[0])
    if isinstance(formal, str):
        name, args = formal, ()
    elif isinstance(formal, Struct):
        name, args = formal.name, formal.args
    else:
        return False
    if ISO_FORMALS.get(name) != len(args):
        return False
    return name not in ("type_error", "domain_error") or isinstance(deref(args[0]), str)


@pytest.mark.parametrize(("name", "arity"), builtins())
def test_no_arguments_make_a_builtin_leak_a_python_exception(name: str, arity: int) -> None:
    engine = Engine(io.StringIO())
    for indexes in argument_lists(arity):
        values = hostile()
        goal = Struct(name, tuple(values[i] for i in indexes)) if arity else name
        solutions = engine.solve(goal)
        try:
            for _ in itertools.islice(solutions, 3):
                pass
        except PrologError as error:
            assert is_iso_error(error.term), f"{term_to_text(goal)}: {term_to_text(error.term)}"
        finally:
            solutions.close()
        assert not engine.trail, term_to_text(goal)
