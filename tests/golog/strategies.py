"""Hypothesis strategies for random terms."""

from hypothesis import strategies as st

from golog.terms import String, Struct, Var, make_list

ATOMS = ["a", "b", "foo", "o#21", "sony", "hello world", "it's", "[]", "{}", "-", "+", "is", ",",
         "|", ";", "!", "A", "_x", "", "\\", "é", "=..", "mod", "@#", "x\ny", "dynamic", "->", ":-"]

atoms = st.sampled_from(ATOMS)
numbers = st.one_of(st.integers(min_value=-10**20, max_value=10**20),
                    st.floats(allow_nan=False, allow_infinity=False))
strings = st.text(max_size=6).map(String)


def terms(max_leaves: int = 12):
    pool = [Var(name) for name in ("X", "Y", "Z", "_")]
    variables = st.sampled_from(pool)
    leaves = st.one_of(atoms, numbers, strings, variables)

    def extend(children):
        compounds = st.builds(lambda name, args: Struct(name, tuple(args)), atoms,
                              st.lists(children, min_size=1, max_size=3))
        lists = st.builds(lambda items, tail: make_list(items, tail), st.lists(children, max_size=4),
                          st.one_of(st.just("[]"), variables))
        return st.one_of(compounds, lists)

    return st.recursive(leaves, extend, max_leaves=max_leaves)
