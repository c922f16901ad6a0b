"""`python -m planner DOMAIN PROBLEM`: read PDDL, ground, search, print the plan. (`python -m planner
frames KB...` plans from a knowledge base's frames: planner/frames_cli.py.)"""

from __future__ import annotations

import argparse
import json
import sys
import time

from planner.errors import PlannerError
from planner.ground import GroundTask
from planner.grounding import ground_task
from planner.heuristics import HEURISTICS
from planner.limits import LimitExceeded, Limits, peak_mb
from planner.pddl import parse_task
from planner.search import SEARCHES, solve
from planner.search.result import SOLVED, SearchResult
from planner.task import Task
from planner.validate import validate_plan

TYPE_CHECKING = False  # (not typing's: the planner's start-up does without importing typing)
if TYPE_CHECKING:
    from collections.abc import Callable
    from pathlib import Path
    from typing import TypedDict, TypeVar

    from planner.search.result import SearchJSON

    _T = TypeVar("_T")

    class _Phases(TypedDict):
        facts: int | None
        operators: int | None
        grounding_seconds: float | None
        search_seconds: float | None

    class Report(SearchJSON, _Phases, total=False):
        """What `python -m planner` prints (as JSON with --json)."""

        valid: bool | None
        peak_mb: float


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="python -m planner",
        description=__doc__,
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    parser.add_argument("domain", help="PDDL domain file")
    parser.add_argument("problem", help="PDDL problem file")
    parser.add_argument("--search", choices=SEARCHES, default="astar")
    parser.add_argument("--heuristic", choices=list(HEURISTICS), default="lmcut")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument(
        "--time-limit",
        type=float,
        metavar="S",
        help="time budget of the whole run: parsing, grounding, heuristic set-up, search",
    )
    parser.add_argument(
        "--memory-limit",
        type=float,
        metavar="MB",
        help="memory budget (resident MB of the process), for the whole run",
    )
    parser.add_argument(
        "--export-pddl",
        metavar="DIR",
        help="write the task to DIR/domain.pddl and DIR/problem.pddl",
    )
    parser.add_argument(
        "--ground",
        action="store_true",
        help="with --export-pddl: write the ground task instead of the lifted one",
    )
    return parser


class _Stopped(Exception):
    """A limit was reached before the search: the report says in which phase."""

    def __init__(self, stop: LimitExceeded, phase: str) -> None:
        super().__init__(stop.reason)
        self.stop = stop
        self.phase = phase


def _phase(phase: str, limits: Limits, run: Callable[[], _T]) -> _T:
    """`run()`, with a limit reached (or memory exhausted) in it reported as `_Stopped`."""
    try:
        return run()
    except LimitExceeded as stop:
        raise _Stopped(stop, phase) from None
    except MemoryError:
        raise _Stopped(limits.out_of_memory(), phase) from None


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        limits = Limits(args.time_limit, args.memory_limit)
    except ValueError as error:
        parser.error(str(error))
    start = time.perf_counter()
    phases: _Phases = {
        "facts": None, "operators": None, "grounding_seconds": None, "search_seconds": None
    }
    try:
        task = _phase("parsing", limits, lambda: parse_task(args.domain, args.problem, limits))
        ground = _phase("grounding", limits, lambda: ground_task(task, limits=limits))
        phases["grounding_seconds"] = round(time.perf_counter() - start, 6)
        phases["facts"] = len(ground.facts)
        phases["operators"] = len(ground.operators)
        if args.export_pddl:
            paths = _export(ground if args.ground else task, args.export_pddl)
            if not args.json:
                print(f"wrote {paths[0]} and {paths[1]}")
        result = solve(ground, args.search, args.heuristic, limits=limits)
    except PlannerError as error:
        return _fail(args, str(error))
    except _Stopped as stopped:
        result = SearchResult(
            stopped.stop.status, reason=f"{stopped.stop.reason} while {stopped.phase}"
        )
    else:
        phases["search_seconds"] = round(result.seconds, 6)
    report: Report = {**result.to_json(), **phases}
    if result.solved:
        report["valid"] = _validate(task, result, limits, report)
    report["seconds"] = round(time.perf_counter() - start, 6)
    report["peak_mb"] = round(peak_mb(), 1)
    if args.json:
        print(json.dumps(report))
    else:
        _print_report(report)
    return 0 if report["status"] == SOLVED else 1


def _export(task: Task | GroundTask, directory: str) -> tuple[Path, Path]:
    from planner.pddl_writer import export_pddl  # only runs that export need the writer

    try:
        return export_pddl(task, directory)
    except (OSError, ValueError) as error:
        raise PlannerError(f"--export-pddl {directory}: {error}") from None


def _validate(task: Task, result: SearchResult, limits: Limits, report: Report) -> bool | None:
    """Whether the lifted validator accepts the plan (None: the limits stopped it first, which
    the report's reason says); an invalid plan turns the report's status to "invalid"."""
    try:
        check = validate_plan(task, result.plan_strings(), limits)
    except LimitExceeded as stop:
        report["reason"] = f"the plan was not validated: {stop.reason}"
        return None
    except MemoryError:
        report["reason"] = f"the plan was not validated: {limits.out_of_memory().reason}"
        return None
    if not check.valid:
        report["status"] = "invalid"
        report["reason"] = check.message
    return check.valid


def _fail(args: argparse.Namespace, message: str) -> int:
    if args.json:
        print(
            json.dumps(
                {
                    "status": "error",
                    "reason": message,
                    "length": None,
                    "cost": None,
                    "expanded": 0,
                    "seconds": 0.0,
                    "plan": [],
                }
            )
        )
    else:
        print(f"error: {message}", file=sys.stderr)
    return 1


def _print_report(report: Report) -> None:
    if report["facts"] is not None:
        print(
            f"task: {report['facts']} facts, {report['operators']} ground operators "
            f"(grounded in {report['grounding_seconds']:.3f} s)"
        )
    guided = f" with {report['heuristic']}" if report["heuristic"] else ""
    bound = report["lower_bound"]
    proven = (
        f"; the optimal cost is at least {bound:g}"
        if bound is not None and report["status"] != SOLVED
        else ""
    )
    searched = f"search: {report['algorithm']}{guided}, " if report["algorithm"] else ""
    print(
        f"{searched}status: {report['status']}"
        + (f" ({report['reason']}{proven})" if report["reason"] else "")
    )
    if report["status"] == SOLVED:
        for i, step in enumerate(report["plan"], 1):
            print(f"{i:4d}. {step}")
        optimal = " (optimal)" if report["optimal"] else ""
        print(
            f"length {report['length']}, cost {report['cost']:g}{optimal}, valid: {report['valid']}"
        )
    print(
        f"expanded {report['expanded']}, generated {report['generated']}, "
        f"{report['seconds']:.3f} s in all"
    )
