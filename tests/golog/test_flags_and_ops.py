"""ISO built-ins of issue item 3: repeat/0, the Prolog flags, current_predicate/1, op/3 and
current_op/3, with the error terms SWI-Prolog 9 raises (see docs/golog.md for where golog
follows ISO instead)."""

from __future__ import annotations

import io
import itertools

import pytest

from golog.engine import Engine
from golog.errors import PrologError
from golog.operators import STANDARD
from golog.reader import GologSyntaxError, Reader
from golog.terms import Struct, Term, deref, resolve
from golog.writer import term_to_text

from .test_iso_errors import is_instance


def new_engine() -> Engine:
    return Engine(io.StringIO())


def run(engine: Engine, query: str, limit: int = 20) -> list[dict[str, str]]:
    """The answers (at most ``limit``) to ``query``, each variable's value as text."""
    parsed = Reader().read_query(query)
    found = []
    solutions = engine.solve(parsed.goal)
    try:
        for _ in itertools.islice(solutions, limit):
            found.append({name: term_to_text(resolve(var)) for name, var in parsed.variables.items()})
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
