"""Files the project writes: atomically, with the mode users expect (that of the file replaced,
else 0666 less the umask), through the one helper every part saves with."""
import os
import stat

import numpy as np
import pytest

from golog.files import write_atomically
from golog.kb import KnowledgeBase
from skil.data import write_examples


def mode(path):
    return stat.S_IMODE(path.stat().st_mode)


@pytest.fixture
def umask():
    previous = os.umask(0o022)
    yield lambda value: os.umask(value)
    os.umask(previous)


@pytest.mark.parametrize("value, expected", [(0o022, 0o644), (0o077, 0o600), (0o002, 0o664)])
def test_a_new_file_gets_the_usual_mode_under_the_umask(tmp_path, umask, value, expected):
    umask(value)
    write_atomically(tmp_path / "new.txt", "x")
    assert mode(tmp_path / "new.txt") == expected


@pytest.mark.parametrize("existing", [0o644, 0o600, 0o755, 0o640])
def test_a_replaced_file_keeps_its_mode(tmp_path, umask, existing):
    path = tmp_path / "old.txt"
    path.write_text("before")
    path.chmod(existing)
    umask(0o077)                        # the umask does not decide for a file that exists
    write_atomically(path, "after")
    assert mode(path) == existing and path.read_text() == "after"
    assert [p.name for p in tmp_path.iterdir()] == ["old.txt"]      # no temporary left


def test_the_writers_of_the_project_keep_the_mode_too(tmp_path, umask):
    saved, traces = tmp_path / "kb.golog", tmp_path / "traces.data.txt"
    for path in (saved, traces):
        path.write_text("")
        path.chmod(0o644)
    kb = KnowledgeBase()
    kb.load_text("p(1).\n", "test")
    kb.save(saved)
    write_examples(traces, np.zeros((1, 15, 6), dtype=int), ["normal"])
    assert mode(saved) == 0o644 and "p(1)" in saved.read_text()
    assert mode(traces) == 0o644 and "normal" in traces.read_text()
