"""`python -m planner DOMAIN PROBLEM`: read PDDL, ground, search, print the plan."""

from __future__ import annotations

import argparse
import json
import sys
import time

from planner.grounding import ground_task
from planner.heuristics import HEURISTICS
from planner.normal_form import GroundingError
from planner.pddl import PDDLError, parse_task
from planner.pddl_writer import export_pddl
from planner.search import SEARCHES, solve
from planner.validate import validate_plan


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
    parser.add_argument("--time-limit", type=float, metavar="S", help="search time budget (s)")
    parser.add_argument(
        "--memory-limit",
        type=float,
        metavar="MB",
        help="memory budget (resident MB of the process)",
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


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    start = time.perf_counter()
    try:
        task = parse_task(args.domain, args.problem)
        ground = ground_task(task)
    except (PDDLError, GroundingError) as error:
        return _fail(args, str(error))
    grounding_seconds = time.perf_counter() - start
    if args.export_pddl:
        try:
            paths = export_pddl(ground if args.ground else task, args.export_pddl)
        except (OSError, ValueError) as error:
            return _fail(args, f"--export-pddl {args.export_pddl}: {error}")
        if not args.json:
            print(f"wrote {paths[0]} and {paths[1]}")
    result = solve(
        ground,
        args.search,
        args.heuristic,
        time_limit=args.time_limit,
        memory_limit=args.memory_limit,
    )
    report = result.to_json()
    report["seconds"] = round(time.perf_counter() - start, 6)
    report["search_seconds"] = round(result.seconds, 6)
    report["grounding_seconds"] = round(grounding_seconds, 6)
    report["facts"] = len(ground.facts)
    report["operators"] = len(ground.operators)
    if result.solved:
        check = validate_plan(task, result.plan_strings())
        report["valid"] = check.valid
        if not check.valid:
            report["status"] = "invalid"
            report["reason"] = check.message
    if args.json:
        print(json.dumps(report))
    else:
        _print_report(report)
    return 0 if report["status"] == "solved" else 1


def _fail(args, message: str) -> int:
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


def _print_report(report: dict) -> None:
    print(
        f"task: {report['facts']} facts, {report['operators']} ground operators "
        f"(grounded in {report['grounding_seconds']:.3f} s)"
    )
    guided = f" with {report['heuristic']}" if report["heuristic"] else ""
    bound = report["lower_bound"]
    proven = (
        f"; the optimal cost is at least {bound:g}"
        if bound is not None and report["status"] != "solved"
        else ""
    )
    print(
        f"search: {report['algorithm']}{guided}, status: {report['status']}"
        + (f" ({report['reason']}{proven})" if report["reason"] else "")
    )
    if report["status"] == "solved":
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
