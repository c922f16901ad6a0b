"""The contracts shared by several parts are each defined once, and each package has one root error.

Read from the sources: where atomic writing, the trace format, UCI reading and writing, the
envelope and the elementary operation are defined, and which exception classes each package has.
"""
import ast
import importlib
import inspect
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("golog", "planner", "skil", "cell", "recovery_ebl")
ROOT_ERRORS = {"golog": "golog.errors.GologError", "planner": "planner.errors.PlannerError",
               "skil": "skil.errors.SkilError", "cell": "cell.errors.CellError",
               "recovery_ebl": "recovery_ebl.errors.SupervisorError"}


def sources():
    for package in PACKAGES:
        for path in sorted((ROOT / package).rglob("*.py")):
            yield path.relative_to(ROOT).as_posix(), ast.parse(path.read_text())


def where(predicate) -> list[str]:
    return sorted({name for name, tree in sources() for node in ast.walk(tree) if predicate(node)})


def calls(module: str, attribute: str):
    return lambda node: isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute) and \
        node.func.attr == attribute and isinstance(node.func.value, ast.Name) and node.func.value.id == module


def defines(name: str):
    return lambda node: isinstance(node, (ast.FunctionDef, ast.ClassDef)) and node.name == name


def test_atomic_writing_is_written_once():
    assert where(calls("os", "replace")) == ["golog/files.py"]
    assert where(calls("tempfile", "mkstemp")) == ["golog/files.py"]
    assert where(calls("os", "fsync")) == ["golog/files.py"]


def test_the_trace_format_is_defined_once():
    def assigns(name):
        return lambda node: isinstance(node, ast.Assign) and any(
            isinstance(t, ast.Name) and t.id == name for t in node.targets)

    assert where(assigns("MEASURED_TRACES")) == ["skil/data.py"]
    assert where(assigns("SAMPLES_PER_TRACE")) == ["skil/data.py"]

    def channel_tuple(node):
        return isinstance(node, ast.Tuple) and [getattr(e, "value", None) for e in node.elts] == \
            ["Fx", "Fy", "Fz", "Tx", "Ty", "Tz"]

    assert where(channel_tuple) == ["skil/data.py"]


def test_uci_reading_and_writing_envelope_and_operation_are_defined_once():
    assert where(defines("read_examples")) == ["skil/data.py"]
    assert where(defines("format_examples")) == ["skil/data.py"]
    assert where(defines("Envelope")) == ["skil/envelope.py"]
    assert where(defines("ElementaryOperation")) == ["cell/operation.py"]
    assert where(defines("Outcome")) == ["cell/operation.py"]
    assert where(defines("write_atomically")) == ["golog/files.py"]


@pytest.mark.parametrize("package", PACKAGES)
def test_each_package_has_one_root_error(package):
    module_name, _, root_name = ROOT_ERRORS[package].rpartition(".")
    root = getattr(importlib.import_module(module_name), root_name)
    found = []
    for path in sorted((ROOT / package).rglob("*.py")):
        if path.name == "__main__.py":
            continue
        module = importlib.import_module(".".join(path.relative_to(ROOT).with_suffix("").parts))
        for _, cls in inspect.getmembers(module, inspect.isclass):
            if issubclass(cls, BaseException) and cls.__module__ == module.__name__:
                found.append(cls)
    assert root in found
    strays = [c.__qualname__ for c in found if not issubclass(c, root) and not c.__name__.startswith("_")]
    assert strays == [], f"{package}: exceptions outside {root_name}: {strays}"


def test_the_planner_takes_the_vocabulary_without_the_simulation():
    import subprocess
    import sys
    code = "import sys, planner.operation; print('pymunk' in sys.modules, 'cell.world' in sys.modules)"
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, check=True)
    assert done.stdout.split() == ["False", "False"]
