"""The examples in docs/golog.md run as written."""

import doctest
from pathlib import Path


def test_golog_docs_examples():
    path = Path(__file__).parents[2] / "docs" / "golog.md"
    result = doctest.testfile(str(path), module_relative=False, optionflags=doctest.ELLIPSIS)
    assert result.attempted > 0 and result.failed == 0
