"""`python -m planner frames` on the Cranfield knowledge base (and examples/cranfield/plan.py over
it): the 53-operation plan found and proven optimal, the JSON contract, Figure 7 frames, PDDL
export checked by other planners, the variants and other goals."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from collections import Counter
from pathlib import Path

import pytest

from benchmarks import downward
from planner.frame_plan import plan_problem
from planner.frames_cli import main as frames_main
from planner.operation import check_plan
from planner.pddl_writer import export_pddl
from planner.positive import without_negative_preconditions
from planner.variants import make_variant
from tests.cranfield.test_plan_53 import PLAN_53, SEED_COUNTS
from tests.planner.cranfield_variants import load, reduced

ROOT = Path(__file__).resolve().parents[2]
SCRIPT = ROOT / "examples" / "cranfield" / "plan.py"
CONTRACT = {
    "status",
    "length",
    "cost",
    "optimal",
    "expanded",
    "seconds",
    "elementary_operations",
    "plan",
}


KB_FILE = ROOT / "examples" / "cranfield" / "cranfield.golog"


def run(capsys, *args) -> tuple[int, str]:
    """`python -m planner frames` on the Cranfield knowledge base."""
    status = frames_main([str(KB_FILE), *args])
    return status, capsys.readouterr().out


@pytest.fixture(scope="module")
def cranfield():
    kb = load()
    return kb, plan_problem(kb)


def test_the_plan_has_53_operations_and_is_proven_optimal(cranfield):
    _kb, plan = cranfield
    result = plan.result
    assert result.solved and result.optimal
    assert result.length == 53 and result.cost == 53
    assert plan.estimate_at_start == 53
    counts = Counter(op.schema for op in result.plan)
    # what every optimal plan has, as the seed's: 17 assemblies, 17 picks, 3 feeds, the fixture
    for operator in ("assemble_component", "feed_part", "set_fixture_for_product"):
        assert counts[operator] == SEED_COUNTS[operator]
    assert counts["pick_part_from_pallet"] + counts["pick_part_from_feeder"] == 17
    # and 15 tool and pallet operations, split 12 + 3 where the seed's split is 10 + 5
    switching = ("get_tool", "store_tool", "feed_pallet", "putaway_pallet")
    assert (
        sum(counts[o] for o in switching)
        == sum(SEED_COUNTS[o] for o in switching)
        == 15
    )


def test_the_seeds_plan_is_an_optimal_plan_too(cranfield):
    _, plan = cranfield
    check = check_plan(plan.frame_task, PLAN_53)
    assert check.valid and check.cost == plan.result.cost
    assert Counter(step.split("(")[0] for step in PLAN_53) == SEED_COUNTS


def test_json_contract(capsys):
    status, out = run(capsys, "--json")
    report = json.loads(out)
    assert status == 0 and CONTRACT <= report.keys()
    assert report["status"] == "solved" and report["optimal"] is True
    assert report["length"] == len(report["plan"]) == 53 and report["cost"] == 53
    assert report["plan"][0].split("(")[0] in {
        "feed_pallet",
        "get_tool",
        "set_fixture_for_product",
    }
    assert report["elementary_operations"] > 53


def test_human_report_numbers_operations_with_their_expansions(capsys):
    status, out = run(capsys)
    lines = out.splitlines()
    assert status == 0
    assert lines[0].startswith(" 1. ") and any(
        line.startswith("53. ") for line in lines
    )
    assert any(line.startswith("      transfer(sony_scara, ") for line in lines)
    assert "53 task operations (cost 53, optimal)" in out


def test_show_prints_a_task_operation_frame(capsys):
    status, out = run(capsys, "--json")
    plan = json.loads(out)["plan"]
    number = next(
        i
        for i, s in enumerate(plan, 1)
        if s.startswith("assemble_component") and "cranf_cb1" in s
    )
    status, out = run(capsys, "--show", str(number))
    assert status == 0
    assert out.startswith(
        f"Frame: cranfield_plan_{number:02d}_assemble_component {{\n"
        "isa: task_operation\nin_plan: cranfield_plan\noperator: assemble_component\n"
    )
    assert "  assembled(cranf_peg2, cranfield_benchmark, fix_1),\n" in out
    status, out = run(capsys, "--show", "54")
    assert status == 1


def test_runs_are_deterministic(cranfield):
    _kb, plan = cranfield
    again = plan_problem(load())
    assert again.result.plan_strings() == plan.result.plan_strings()
    assert again.result.expanded == plan.result.expanded


@pytest.mark.slow
def test_deterministic_across_hash_seeds():
    outputs = []
    for seed in ("1", "2"):
        env = {**os.environ, "PYTHONHASHSEED": seed}
        done = subprocess.run(
            [sys.executable, str(SCRIPT), "--json"],
            capture_output=True,
            text=True,
            env=env,
            check=True,
        )
        report = json.loads(done.stdout)
        outputs.append((report["plan"], report["expanded"]))
    assert outputs[0] == outputs[1]


def test_export_pddl_writes_the_same_problem(tmp_path, capsys):
    status, _ = run(capsys, "--json", "--export-pddl", str(tmp_path))
    assert status == 0
    domain = (tmp_path / "domain.pddl").read_text()
    assert domain.count("(:action ") == 347
    assert "(:goal" in (tmp_path / "problem.pddl").read_text()


def test_plan_passes_unified_planning_validator(tmp_path, cranfield):
    up = pytest.importorskip("unified_planning")
    from unified_planning.engines import ValidationResultStatus
    from unified_planning.io import PDDLReader
    from unified_planning.shortcuts import PlanValidator, get_environment

    get_environment().credits_stream = None
    _, plan = cranfield
    domain, problem = export_pddl(plan.ground, tmp_path)
    reader = PDDLReader()
    task = reader.parse_problem(str(domain), str(problem))
    steps = [
        name.strip("()").replace(" ", "_").replace("#", "_")
        for name in plan.result.plan_strings()
    ]

    def valid(steps):
        up_plan = reader.parse_plan_string(task, "\n".join(f"({s})" for s in steps))
        with PlanValidator(problem_kind=task.kind, plan_kind=up_plan.kind) as validator:
            return (
                validator.validate(task, up_plan).status == ValidationResultStatus.VALID
            )

    assert up is not None and valid(steps)
    assert not valid(steps[:-1])


@pytest.mark.parametrize("variant", ["pegs_and_a_pin", "two_pallets"])
def test_pyperplan_finds_the_same_optimum_on_reduced_variants(tmp_path, variant):
    """pyperplan reads no negative preconditions: it gets the same ground task compiled to
    STRIPS (planner/positive.py)."""
    pytest.importorskip("pyperplan")
    from tests.planner.test_cranfield_knowledge import VARIANTS

    kb = reduced(*VARIANTS[variant])
    ours = plan_problem(kb)
    domain, problem = export_pddl(without_negative_preconditions(ours.ground), tmp_path)
    subprocess.run(
        [
            sys.executable,
            "-m",
            "pyperplan",
            "-s",
            "astar",
            "-H",
            "lmcut",
            str(domain),
            str(problem),
        ],
        capture_output=True,
        check=True,
        timeout=120,
    )
    solution = Path(str(problem) + ".soln").read_text().split("\n")
    assert len([line for line in solution if line.strip()]) == ours.result.cost


# ---------------------------------------------------------------- variants


def test_defective_pin_is_unsolvable_and_names_it(capsys):
    status, out = run(capsys, "--json", "--defective", "p_o3")
    report = json.loads(out)
    assert status == 1 and report["status"] == "unsolvable"
    assert "lock_pin" in report["reason"] and "p_o3 cannot be used" in report["reason"]


def test_defective_spare_side_plate_is_planned_around(capsys):
    # sp_o4 is never needed: the plan is as long as the cranfield's
    status, out = run(capsys, "--json", "--defective", "sp_o4")
    report = json.loads(out)
    assert status == 0 and report["cost"] == 53 and report["optimal"]
    assert not any("sp_o4" in step for step in report["plan"])


def test_defective_first_side_plate_blocks_its_feeder(capsys):
    status, out = run(capsys, "--json", "--defective", "sp_o1")
    report = json.loads(out)
    assert status == 1 and report["status"] == "unsolvable"
    assert "assembled cranf_sp1" in report["reason"]


def test_assembled_components_shorten_the_plan(capsys):
    status, out = run(capsys, "--json", "--assembled", "cranf_cb1")
    report = json.loads(out)
    # cb1 follows peg1 and peg2, which follow sp1: four components and the fixture are done
    assert status == 0 and report["optimal"]
    assert report["problem"] == "cranfield_variant"
    assert not any(
        "cranf_cb1" in s or "cranf_peg1" in s or "set_fixture" in s
        for s in report["plan"]
    )
    assert report["cost"] < 53
    kb = load()
    make_variant(kb, "cranfield_problem", assembled=["cranf_cb1"])
    check = check_plan(plan_problem(kb, "cranfield_variant").frame_task, report["plan"])
    assert check.valid


def test_missing_tool_is_unsolvable_and_names_the_tool(capsys):
    status, out = run(capsys, "--json", "--missing-tool", "gp_3")
    report = json.loads(out)
    assert status == 1 and report["status"] == "unsolvable"
    assert report["reason"].startswith("gp_3 is missing from the magazine")
    assert "cranf_peg1" in report["reason"]


def test_bad_variant_options_are_reported(capsys):
    for option, value in (
        ("--defective", "p_o99"),
        ("--assembled", "cranf_x"),
        ("--missing-tool", "gp_9"),
    ):
        status, out = run(capsys, "--json", option, value)
        assert status == 1
        assert value in json.loads(out)["reason"]


def test_domain_independent_configurations_run_with_a_time_limit(capsys):
    status, out = run(
        capsys,
        "--json",
        "--knowledge",
        "none",
        "--heuristic",
        "hff",
        "--search",
        "gbfs",
        "--time-limit",
        "20",
    )
    report = json.loads(out)
    assert status == 0 and report["status"] == "solved" and not report["optimal"]
    status, out = run(
        capsys,
        "--json",
        "--knowledge",
        "none",
        "--heuristic",
        "lmcut",
        "--time-limit",
        "0.5",
    )
    report = json.loads(out)
    assert status == 1 and report["status"] == "out_of_time"
    status, out = run(capsys, "--json", "--time-limit", "0")      # before the search: the same status
    assert status == 1 and json.loads(out) == {"status": "out_of_time",
                                               "reason": "while grounding: time limit of 0 s reached"}


def test_report_says_what_guided_the_search_and_what_it_proved(capsys):
    status, out = run(capsys)
    assert status == 0
    assert "search: astar guided by the sequencing estimate, symmetric states merged, 54 states" in out
    # the limit counts from the command's start, the loading of the knowledge base included: a
    # loaded machine may spend a short one before the search starts, so longer ones follow
    status, out = cut_short(capsys, "--knowledge", "none", "--heuristic", "lmcut")
    assert status == 1 and "search: astar guided by lmcut (" in out
    bound = int(re.search(r"the optimal cost is at least (\d+)", out).group(1))
    assert 31 <= bound <= 53  # LM-cut gives the initial state 31; the optimum is 53
    status, out = cut_short(capsys, "--search", "bfs", "--knowledge", "none")
    assert "search: bfs unguided," in out and "at least" not in out


def cut_short(capsys, *args):
    """A search stopped by its time limit: 4 s, or 8 or 16 if the limit ran out before the search began."""
    for limit in ("4", "8", "16"):
        status, out = run(capsys, *args, "--time-limit", limit)
        if "search:" in out:
            break
    return status, out


@pytest.mark.parametrize("variant", ["pegs_and_a_pin", "both_plates"])
def test_fast_downward_finds_the_same_optimum_on_reduced_variants(tmp_path, variant):
    if downward.binary() is None:
        pytest.skip("up-fast-downward (a dev dependency) is not installed")
    from tests.planner.test_cranfield_knowledge import VARIANTS

    ours = plan_problem(reduced(*VARIANTS[variant]))
    domain, problem = export_pddl(ours.ground, tmp_path)
    theirs = downward.run(domain, problem, timeout=120)
    assert not theirs.timed_out and theirs.cost == ours.result.cost


def test_export_pddl_strips_has_no_negative_preconditions(tmp_path, capsys):
    status, _ = run(capsys, "--json", "--export-pddl", str(tmp_path), "--strips")
    domain = (tmp_path / "domain.pddl").read_text()
    assert (
        status == 0 and "(not_assembled cranf_cb1 cranfield_benchmark fix_1)" in domain
    )
    preconditions = [
        part.split(":effect")[0] for part in domain.split(":precondition")[1:]
    ]
    assert not any("(not " in text for text in preconditions)


def test_another_goal_is_planned_from_the_problems_initial_state(capsys):
    status, out = run(capsys, "--json", "--goal", "assembled(cranf_sp1, cranfield_benchmark, fix_1)")
    report = json.loads(out)
    assert status == 0 and report["optimal"] and report["problem"] == "cranfield_goal"
    assert report["plan"][-1].startswith("assemble_component(") and "cranf_sp1" in report["plan"][-1]
    assert report["length"] < 10


def test_the_problem_is_the_knowledge_bases_only_one_or_named(tmp_path, capsys):
    status, out = run(capsys, "--json", "--problem", "gp_1")
    assert status == 1 and json.loads(out)["reason"] == "--problem gp_1: not a planning_problem frame of the knowledge base"
    other = tmp_path / "other.golog"
    other.write_text("Frame: other_problem {\nisa: planning_problem\n}\n")
    status = frames_main([str(KB_FILE), str(other), "--json"])
    reason = json.loads(capsys.readouterr().out)["reason"]
    assert status == 1 and reason == ("the knowledge base has 2 planning_problem frames: cranfield_problem, "
                                      "other_problem; name one with --problem")


def test_a_goal_that_does_not_read_is_named(capsys):
    status, out = run(capsys, "--json", "--goal", "assembled(cranf_sp1")
    reason = json.loads(out)["reason"]
    assert status == 1 and reason.startswith("--goal 'assembled(cranf_sp1': --goal:1:") and "syntax error" in reason


def test_a_limit_that_is_no_limit_is_named(capsys):
    for option, value in (("--time-limit", "-1"), ("--time-limit", "nan"), ("--memory-limit", "-5")):
        status, out = run(capsys, "--json", option, value)
        assert status == 1 and "must be a number >= 0" in json.loads(out)["reason"]
