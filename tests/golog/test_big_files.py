"""Big files: long comments and long quoted text read in memory proportional to their size, many
clauses load, and error positions after them stay exact (benchmarks/golog_load.py measures more)."""

import tracemalloc

import pytest

from golog.kb import KnowledgeBase
from golog.reader import GologSyntaxError, default_reader

MB = 1_000_000
COMMENT_LINE = "a long comment, with 'quotes', \"strings\", [brackets], 0'c and full stops. \n"


def peak_memory(function, *args) -> int:
    """The most memory (bytes) Python allocated while ``function`` ran."""
    tracemalloc.start()
    try:
        function(*args)
        return tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()


LONG_TEXTS = {
    "a block comment": "/* " + COMMENT_LINE * (3 * MB // len(COMMENT_LINE)) + "*/\n",
    "a javadoc comment": "/**\n" + (" * " + COMMENT_LINE) * (3 * MB // len(COMMENT_LINE)) + " */\n",
    "line comments": ("% " + COMMENT_LINE) * (3 * MB // len(COMMENT_LINE)),
    "a quoted atom": "long('" + "text, \\'escaped\\' and ''doubled'' quotes. " * (MB // 40) + "').\n",
    "a string": 'long("' + "text, \\\"escaped\\\" and \"\"doubled\"\" quotes. " * (MB // 40) + '").\n',
}


@pytest.mark.parametrize("what", LONG_TEXTS)
def test_long_text_loads_in_memory_proportional_to_its_size(what):
    text = LONG_TEXTS[what] + "after.\n"
    kb = KnowledgeBase()
    # The regex engine once kept a record per character: 190 bytes a character of a comment, 500
    # of quoted text. Unescaping text with an escape every ten characters joins many pieces.
    bound = 15 if what.startswith("a quoted") or what == "a string" else 3
    assert peak_memory(kb.load_text, text, "big.golog") < bound * len(text)
    assert kb.ask("after")


@pytest.mark.parametrize("what", LONG_TEXTS)
def test_errors_after_long_text_have_their_exact_line_and_column(what):
    text = LONG_TEXTS[what] + "after.\nbroken(a,, b).\n"
    line = text.count("\n", 0, text.index("broken")) + 1
    with pytest.raises(GologSyntaxError) as caught:
        KnowledgeBase().load_text(text, "big.golog")
    error = caught.value
    assert (error.filename, error.line, error.column) == ("big.golog", line, 10)
    assert str(error).startswith(f"big.golog:{line}:10: syntax error: unexpected ','")
    assert error.source_line == "broken(a,, b)."


def test_an_error_on_the_line_a_long_comment_ends():
    text = LONG_TEXTS["a block comment"][:-1] + " broken(a,, b).\n"
    with pytest.raises(GologSyntaxError) as caught:
        default_reader().parse(text, "big.golog")
    error = caught.value
    assert error.line == text.count("\n") and error.column == len("*/ broken(a,") + 1


def test_a_comment_never_closed_is_reported_where_it_starts():
    text = "p(1).\n\n  /* " + COMMENT_LINE * (MB // len(COMMENT_LINE))
    with pytest.raises(GologSyntaxError, match=r"^big.golog:3:3: syntax error: a comment that is never closed"):
        default_reader().parse(text, "big.golog")


def test_many_clauses_load_with_their_lines():
    clauses = [f"edge(n{i}, n{i + 1}, {i % 7}.5).\nlabel(n{i}, 'node {i}').\n"
               f"path_{i % 10}(X, Y) :- edge(X, Z, _), path_{i % 10}(Z, Y).\n" for i in range(1000)]
    kb = KnowledgeBase()
    kb.load_text("/* many clauses */\n" + "".join(clauses) + ":- fail.\n", "many.golog")
    assert kb.warnings == [f"many.golog:{2 + 3 * 1000}: warning: directive failed: fail"]
    assert sum(1 for _ in kb.query("edge(_, _, _)")) == 1000
    assert [a["L"] for a in kb.query("label(n999, L)")] == ["node 999"]
    assert sum(1 for _ in kb.query("clause(path_3(_, _), _)")) == 100
