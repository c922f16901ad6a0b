import shutil
from pathlib import Path

import pytest

from golog.kb import KnowledgeBase
from recovery_ebl.supervisor import Supervisor

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "cranfield"
KB_FILE = EXAMPLE / "cranfield.golog"


def load(path=KB_FILE) -> KnowledgeBase:
    kb = KnowledgeBase()
    kb.load(path)
    return kb


def copy_example(tmp_path) -> Path:
    """A copy of the Cranfield knowledge base to edit; returns its entry file."""
    target = tmp_path / "cranfield"
    shutil.copytree(EXAMPLE, target, ignore=shutil.ignore_patterns("*.py", "__pycache__"))
    return target / "cranfield.golog"


def edit(path: Path, old: str, new: str) -> None:
    text = path.read_text()
    assert text.count(old) == 1, old
    path.write_text(text.replace(old, new))


@pytest.fixture(scope="session")
def nominal_run():
    """The whole assembly, seed 1, with the knowledge base's monitoring profiles."""
    supervisor = Supervisor.from_file(KB_FILE, seed=1)
    return supervisor, supervisor.run()
