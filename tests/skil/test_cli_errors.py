"""Bad input to the skil command line gets a clear error and exit status 1, never a traceback."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

DATA = Path(__file__).resolve().parents[2].parent / "shared" / "data" / "robot_failures"


def run(*args):
    return subprocess.run([sys.executable, "-m", "skil", *map(str, args)], capture_output=True, text=True,
                          cwd=Path(__file__).resolve().parents[2])


def test_leave_one_out_of_a_single_example_is_refused(tmp_path):
    path = tmp_path / "one.txt"
    path.write_text("normal\n" + "\t1\t2\t3\t4\t5\t6\n" * 15)
    done = run("evaluate", path, "--algorithm", "1nn")
    assert done.returncode == 1 and "at least 2 examples" in done.stderr and "Traceback" not in done.stderr


@pytest.mark.skipif(not DATA.exists(), reason="the shared UCI data is not beside the repository")
def test_a_specification_of_the_wrong_shape_is_named(tmp_path):
    spec = tmp_path / "s.json"
    spec.write_text(json.dumps({"attributes": 3}))
    done = run("evaluate", DATA / "lp1.data.txt", "--algorithm", "skil", "--spec", spec)
    assert done.returncode == 1 and "malformed specification" in done.stderr and "Traceback" not in done.stderr


def test_plot_refuses_a_table_it_cannot_read_and_a_name_that_is_not_png(tmp_path):
    table = tmp_path / "t.json"
    table.write_text(json.dumps({"a": 1}))
    done = run("plot", table, "--out", tmp_path / "f.png")
    assert done.returncode == 1 and "not the JSON written by" in done.stderr
    done = run("plot", table, "--out", tmp_path / "f.svg")
    assert done.returncode == 1 and "use a .png file name" in done.stderr


@pytest.mark.parametrize("row, where, message", [
    ("\t1\t1\t1e300\t1\t1\t1", ":2:6:", "not a number: '1e300'"),
    ("\t1\t\uff11\t1\t1\t1\t1", ":2:4:", "non-ASCII character"),
    ("\t1\t1\x0c\t1\t1\t1\t1", ":2:5:", "control character"),
])
def test_a_value_the_reader_refuses_is_named_without_a_traceback(tmp_path, row, where, message):
    path = tmp_path / "bad.txt"
    path.write_text("normal\n" + f"{row}\n" * 15, encoding="utf-8")
    done = run("evaluate", path, "--algorithm", "qstar")
    assert done.returncode == 1 and f"{path}{where}" in done.stderr and message in done.stderr
    assert "Traceback" not in done.stderr
