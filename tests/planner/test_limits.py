"""Time and memory limits bound a whole run: each phase (parsing, grounding, heuristic set-up,
search) stops within the limit plus 10% plus 1 s on generated tasks far too large for it, and
the run reports the status and the phase, in text and in JSON."""

import json
import math
import time

import pytest

from benchmarks.planning_limits import (
    GRIPPER_DOMAIN,
    PAIRS_DOMAIN,
    gripper_problem,
    pairs_problem,
    run,
    within_tolerance,
)
from planner.cli import main
from planner.ground import Clause, ConditionalEffect, GroundOperator, GroundTask
from planner.grounding import ground_task
from planner.heuristics import LMCutHeuristic
from planner.heuristics.lmcut import Kernel
from planner.limits import OUT_OF_MEMORY, OUT_OF_TIME, LimitExceeded, Limits
from planner.pddl import parse_task
from planner.search import solve
from planner.validate import validate_plan
from tests.planner.helpers import load

LIMIT = 0.5


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    """Generated PDDL: gripper with 40,000 balls (parsing alone takes seconds), with 300 and
    1,000 balls (quick to ground, slow to search), and pairs with 1,000 nodes (a million
    bindings to ground)."""
    directory = tmp_path_factory.mktemp("generated")
    paths = {"pairs-domain": directory / "pairs-domain.pddl"}
    paths["pairs-domain"].write_text(PAIRS_DOMAIN)
    for balls in (300, 1000, 40_000):
        paths[f"gripper-{balls}"] = directory / f"gripper-{balls}.pddl"
        paths[f"gripper-{balls}"].write_text(gripper_problem(balls))
    paths["pairs-1000"] = directory / "pairs-1000.pddl"
    paths["pairs-1000"].write_text(pairs_problem(1000))
    return paths


def _run_cli(capsys, *args) -> tuple[dict, float]:
    start = time.perf_counter()
    status = main([*map(str, args), "--json"])
    seconds = time.perf_counter() - start
    report = json.loads(capsys.readouterr().out)
    assert status == 1
    return report, seconds


def test_the_time_limit_holds_while_parsing(files, capsys):
    report, seconds = _run_cli(capsys, GRIPPER_DOMAIN, files["gripper-40000"], "--time-limit", LIMIT)
    assert report["status"] == OUT_OF_TIME
    assert report["reason"] == f"time limit of {LIMIT:g} s reached while parsing"
    assert report["facts"] is None and report["plan"] == []
    assert within_tolerance(LIMIT, seconds)


def test_the_time_limit_holds_while_grounding(files, capsys):
    report, seconds = _run_cli(
        capsys, files["pairs-domain"], files["pairs-1000"], "--time-limit", LIMIT
    )
    assert report["status"] == OUT_OF_TIME
    assert report["reason"] == f"time limit of {LIMIT:g} s reached while grounding"
    assert within_tolerance(LIMIT, seconds)


def test_the_text_report_says_which_limit_stopped_the_run_and_where(files, capsys):
    assert main([str(files["pairs-domain"]), str(files["pairs-1000"]), "--time-limit", str(LIMIT)]) == 1
    out = capsys.readouterr().out.splitlines()
    # where it ran out: grounding, or on a loaded machine already parsing (the JSON tests pin each phase)
    assert out[0] in (f"status: out_of_time (time limit of {LIMIT:g} s reached while {phase})"
                      for phase in ("grounding", "parsing"))
    assert out[1].startswith("expanded 0, generated 0, ")


def _wide_task(operators: int) -> GroundTask:
    """A ground task with many operators over 64 facts, each with 8 conditional effects (all
    shared): quick to build, slow to set a heuristic up for (each operator becomes 9 relaxed
    operators and their index entries)."""
    clauses = [(Clause(1 << i),) for i in range(64)]
    conditional = tuple(ConditionalEffect(Clause(1 << j), 1 << (j + 1)) for j in range(8))
    ops = [
        GroundOperator(f"(o{k})", "o", (), 1, clauses[k % 64], 1 << (k + 1) % 64, 0, conditional)
        for k in range(operators)
    ]
    return GroundTask("wide", [(f"f{i}",) for i in range(64)], ops, 1, (Clause(1 << 63),))


@pytest.mark.parametrize("heuristic", ["lmcut", "hff"])
def test_the_time_limit_holds_while_setting_up_the_heuristic(heuristic):
    ground = _wide_task(50_000)  # h_FF's set-up takes 2 s, LM-cut's 6 s
    start = time.perf_counter()
    result = solve(ground, "astar", heuristic, time_limit=LIMIT)
    seconds = time.perf_counter() - start
    assert result.status == OUT_OF_TIME
    assert result.reason == f"time limit of {LIMIT:g} s reached while setting up the heuristic"
    assert within_tolerance(LIMIT, seconds)


@pytest.fixture(scope="module")
def gripper_300(files):
    return ground_task(parse_task(GRIPPER_DOMAIN, files["gripper-300"]))


@pytest.mark.parametrize("search,heuristic", [("astar", "lmcut"), ("gbfs", "hff"),
                                              ("dfs", "hadd"), ("bfs", "blind")])
def test_the_time_limit_holds_in_the_search(gripper_300, search, heuristic):
    start = time.perf_counter()
    result = solve(gripper_300, search, heuristic, time_limit=LIMIT)
    seconds = time.perf_counter() - start
    assert result.status == OUT_OF_TIME and result.reason == f"time limit of {LIMIT:g} s reached"
    assert within_tolerance(LIMIT, seconds)


@pytest.fixture(scope="module")
def gripper_1000(files):
    return ground_task(parse_task(GRIPPER_DOMAIN, files["gripper-1000"]))


def test_one_python_lmcut_evaluation_stops_at_the_limit(gripper_1000):
    # one evaluation of the initial state takes seconds in Python (a thousand cuts); the limits
    # start after the set-up, which a busy machine can make take as long
    h = LMCutHeuristic(gripper_1000, compiled=False)
    h.limits = Limits(LIMIT)
    start = time.perf_counter()
    with pytest.raises(LimitExceeded):
        h(gripper_1000.init)
    assert within_tolerance(LIMIT, time.perf_counter() - start)


@pytest.mark.skipif(Kernel is None, reason="the compiled LM-cut is not built")
def test_one_compiled_lmcut_evaluation_stops_at_its_time_budget(gripper_1000):
    h = LMCutHeuristic(gripper_1000, compiled=True)
    state = (gripper_1000.init & h.relevant.relevant_mask).to_bytes(h._state_bytes, "little")
    start = time.perf_counter()
    assert h._kernel.evaluate(state) == 2 * 1000 + 1  # a pick and a drop per ball, one move
    whole = time.perf_counter() - start
    start = time.perf_counter()
    assert h._kernel.evaluate(state, whole / 10) is None
    assert time.perf_counter() - start < whole / 2
    assert h._kernel.evaluate(state, math.inf) == h._kernel.evaluate(state)


def test_validation_checks_the_limits():
    task, ground = load("gripper", "p02.pddl")
    plan = solve(ground).plan_strings()
    with pytest.raises(LimitExceeded):
        validate_plan(task, plan, Limits(time_limit=0.0))


def test_the_whole_command_keeps_the_time_limit(files):
    done = run(GRIPPER_DOMAIN, files["gripper-40000"], "--time-limit", "1", kill_after=30)
    assert done["status"] == OUT_OF_TIME and done["exit_status"] == 1
    assert within_tolerance(1, done["wall_seconds"])


def test_the_memory_limit_is_a_result_not_a_kill(files):
    limit = 100  # MB, about five times what the interpreter and the planner take to start
    done = run(GRIPPER_DOMAIN, files["gripper-40000"], "--memory-limit", str(limit), kill_after=60)
    assert done["status"] == OUT_OF_MEMORY and done["exit_status"] == 1
    assert done["reason"].startswith(f"memory limit of {limit} MB reached (")
    assert done["reason"].endswith(" MB in use) while parsing")
    assert done["peak_mb"] <= limit * 1.1 + 10  # read every 10 ms: what grows in between


@pytest.mark.parametrize("value", ["-1", "nan"])
def test_a_limit_must_be_a_number_at_least_zero(value, capsys):
    with pytest.raises(SystemExit) as info:
        main(["d.pddl", "p.pddl", "--time-limit", value])
    assert info.value.code == 2 and "the time limit must be a number >= 0" in capsys.readouterr().err
