"""Terms, unification, substitution and renaming."""

from hypothesis import given, settings

from golog.reader import read_term
from golog.terms import Struct, Var, list_items, make_list, rename, resolve, same_term, substitute, term_variables, unify, variant

from .strategies import terms


def test_unify_binds_both_ways_and_leaves_terms_unbound():
    x, y = Var("X"), Var("Y")
    a = Struct("f", (x, "b"))
    b = Struct("f", ("a", y))
    mgu = unify(a, b)
    assert mgu is not None
    assert same_term(substitute(a, mgu), substitute(b, mgu))
    assert same_term(substitute(a, mgu), read_term("f(a, b)"))
    assert x.ref is None and y.ref is None


def test_unify_fails_on_clash_and_on_arity():
    assert unify(read_term("f(a)"), read_term("f(b)")) is None
    assert unify(read_term("f(a)"), read_term("f(a, b)")) is None
    assert unify(1, 1.0) is None
    assert unify("1", 1) is None


def test_occurs_check_is_optional():
    x = Var("X")
    assert unify(x, Struct("f", (x,))) is not None
    assert unify(x, Struct("f", (x,)), occurs_check=True) is None


def test_renaming_apart_gives_fresh_variables_with_the_same_sharing():
    t = read_term("f(X, g(X, Y), Y)")
    r = rename(t)
    assert variant(t, r)
    assert not set(map(id, term_variables(t))) & set(map(id, term_variables(r)))


def test_resolve_handles_long_lists_without_recursion_limit():
    long = make_list(range(20000))
    assert list_items(resolve(long)) == list(range(20000))
    assert variant(rename(long), long)


@settings(max_examples=200, deadline=None)
@given(terms(), terms())
def test_unifier_makes_terms_identical(a, b):
    mgu = unify(a, b, occurs_check=True)
    if mgu is not None:
        assert same_term(substitute(a, mgu), substitute(b, mgu))
        # the unifier is idempotent
        once = substitute(a, mgu)
        assert same_term(substitute(once, mgu), once)


@settings(max_examples=200, deadline=None)
@given(terms())
def test_a_term_unifies_with_its_renaming_and_is_a_variant(a):
    r = rename(a)
    assert variant(a, r)
    assert unify(a, r) is not None


@settings(max_examples=100, deadline=None)
@given(terms(), terms())
def test_unification_is_symmetric(a, b):
    assert (unify(a, b, occurs_check=True) is None) == (unify(b, a, occurs_check=True) is None)
