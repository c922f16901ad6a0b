"""`python -m planner`: the report, the JSON contract keys, exit statuses, PDDL export."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

from planner.cli import main
from tests.planner.helpers import paths

ROOT = Path(__file__).resolve().parents[2]


def run_json(capsys, *args) -> tuple[int, dict]:
    status = main([*map(str, args), "--json"])
    return status, json.loads(capsys.readouterr().out)


def test_json_has_the_contract_keys(capsys):
    status, report = run_json(
        capsys, *paths("gripper", "p02.pddl"), "--search", "astar", "--heuristic", "lmcut"
    )
    assert status == 0
    assert {"status", "length", "cost", "expanded", "seconds", "plan"} <= report.keys()
    assert report["status"] == "solved" and report["length"] == 5 and report["cost"] == 5
    assert report["plan"][0].startswith("(pick ball") and report["valid"] is True


@pytest.mark.parametrize("search", ["astar", "gbfs", "dfs", "bfs", "ucs"])
@pytest.mark.parametrize("heuristic", ["blind", "hmax", "hadd", "hff", "lmcut"])
def test_every_search_and_heuristic_runs(capsys, search, heuristic):
    status, report = run_json(
        capsys, *paths("briefcase", "p01.pddl"), "--search", search, "--heuristic", heuristic
    )
    assert status == 0 and report["valid"]
    # the report names what guided the search; breadth-first and uniform-cost search use none
    if search in ("bfs", "ucs"):
        assert report["heuristic"] == ""
    elif heuristic == "lmcut":
        assert report["heuristic"] in ("lmcut (compiled)", "lmcut (Python)")
    else:
        assert report["heuristic"] == heuristic


def test_human_report_of_a_search_out_of_time_gives_its_bound(capsys):
    assert main([*map(str, paths("logistics", "p02.pddl")), "--heuristic", "blind",
                 "--time-limit", "1"]) == 1    # (0.2 s: a loaded machine could stop before the search)
    line = capsys.readouterr().out.splitlines()[1]
    assert line.startswith("search: astar with blind, status: out_of_time (time limit of 1 s")
    assert 1 <= int(line.rsplit("at least ", 1)[1].rstrip(")")) < 20  # the optimum is 20


def test_human_report(capsys):
    assert main([*map(str, paths("transport", "p01.pddl"))]) == 0
    out = capsys.readouterr().out
    assert "status: solved" in out and "cost 40 (optimal)" in out and "   1. (drive" in out


def test_bad_file_exits_1_with_file_line_column(tmp_path, capsys):
    bad = tmp_path / "bad.pddl"
    bad.write_text("(define (problem p) (:domain gripper-typed)\n  (:objects x - room\n")
    domain, _ = paths("gripper", "p02.pddl")
    status, report = run_json(capsys, domain, bad)
    assert status == 1 and report["status"] == "error"
    assert report["reason"].startswith(f"{bad}:")
    assert main([str(domain), str(bad)]) == 1
    assert "error: " in capsys.readouterr().err


def test_unsolvable_exits_1(tmp_path, capsys):
    domain, problem = paths("gripper", "p02.pddl")
    text = problem.read_text().replace(
        "(:goal (and", "(:goal (and (carry ball1 left) (carry ball2 left)"
    )
    unsolvable = tmp_path / "p.pddl"
    unsolvable.write_text(text)
    status, report = run_json(capsys, domain, unsolvable, "--heuristic", "blind")
    assert status == 1 and report["status"] == "unsolvable"


def test_out_of_time_exits_1(capsys):
    status, report = run_json(
        capsys, *paths("logistics", "p02.pddl"), "--heuristic", "blind", "--time-limit", "0.05"
    )
    assert status == 1 and report["status"] == "out_of_time"


def test_usage_error_exits_2():
    result = subprocess.run(
        [sys.executable, "-m", "planner", "a.pddl", "b.pddl", "--search", "nope"],
        cwd=ROOT,
        capture_output=True,
        text=True,
    )
    assert result.returncode == 2 and "invalid choice" in result.stderr


def test_export_pddl_round_trip(tmp_path, capsys):
    for ground in (False, True):
        out = tmp_path / ("ground" if ground else "lifted")
        args = [*paths("assembly", "p01.pddl"), "--export-pddl", out] + (
            ["--ground"] if ground else []
        )
        status, report = run_json(capsys, *args)
        assert status == 0
        status, again = run_json(capsys, out / "domain.pddl", out / "problem.pddl")
        assert status == 0 and again["cost"] == report["cost"]


def test_module_entry_point():
    result = subprocess.run(
        [sys.executable, "-m", "planner", *map(str, paths("gripper", "p02.pddl")), "--json"],
        cwd=ROOT,
        capture_output=True,
        text=True,
    )
    assert result.returncode == 0 and json.loads(result.stdout)["length"] == 5


def test_same_plan_and_counts_under_any_hash_seed():
    outputs = []
    for seed in ("0", "12345"):
        result = subprocess.run(
            [sys.executable, "-m", "planner", *map(str, paths("assembly", "p02.pddl")), "--json"],
            cwd=ROOT,
            capture_output=True,
            text=True,
            env={"PYTHONHASHSEED": seed, "PATH": ""},
        )
        report = json.loads(result.stdout)
        outputs.append((report["plan"], report["expanded"], report["generated"]))
    assert outputs[0] == outputs[1]
