"""First-argument indexing gives the same answers, in the same order, as trying every clause;
and a goal that fails leaves no binding behind."""

from __future__ import annotations

from hypothesis import given, settings
from hypothesis import strategies as st

from golog.kb import KnowledgeBase
from golog.reader import read_term
from golog.terms import Var, deref, unify

KB = KnowledgeBase()
FIRST_ARGUMENTS = ["a", "b", "f(a)", "f(b)", "g(x, y)", "1", "2", "X"]


@given(st.lists(st.sampled_from(FIRST_ARGUMENTS), min_size=1, max_size=25), st.sampled_from(FIRST_ARGUMENTS))
@settings(max_examples=80, deadline=None)
def test_indexed_answers_equal_a_scan_of_every_clause(firsts, query_first):
    KB.ask("retractall(fact(_, _))")
    heads = [f"fact({first}, {number})" for number, first in enumerate(firsts)]
    for head in heads:
        KB.add_clause(head)
    query = f"fact({query_first}, N)"
    answers = [deref(answer["N"]) for answer in KB.query(query)]
    goal = read_term(query)
    expected = [number for number, head in enumerate(heads) if unify(read_term(head), goal) is not None]
    assert answers == expected


def test_a_failed_once_leaves_its_variables_unbound():
    kb = KnowledgeBase()
    kb.load_text("".join(f"p(a{i}, b{i}).\n" for i in range(20)))
    query = kb.reader.read_query("p(X, Y), fail")
    assert not kb.engine.once(query.goal)
    assert all(isinstance(deref(var), Var) for var in query.variables.values())
    assert kb.engine.trail == []
