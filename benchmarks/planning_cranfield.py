"""Cranfield benchmark planning: our A* with the knowledge base's domain knowledge against the
domain-independent configurations, pyperplan and Fast Downward on the same ground problem.

    python benchmarks/planning_cranfield.py [--time-limit 60] [--repeat 5] [--quick]

Ours: A* with the domain knowledge (the sequencing estimate and object symmetry of
examples/cranfield/planning.golog), each alone, A* with LM-cut, greedy best-first with h_FF
and breadth-first search, each under the time limit. Others, on the ground problem exported as
PDDL (plan.py --export-pddl): pyperplan's A* with LM-cut and greedy best-first with h_FF on the
STRIPS compilation (pyperplan reads no negative preconditions), and Fast Downward's A* with
LM-cut (from the up-fast-downward package, where installed). Prints one JSON object; `ratios`
compare seconds and expansions with ours.
"""

from __future__ import annotations

import argparse
import json
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from benchmarks import downward
from golog.kb import KnowledgeBase
from planner.frame_plan import plan_problem
from planner.pddl_writer import export_pddl
from planner.positive import without_negative_preconditions
from planner.validate import validate_plan

KB_FILE = ROOT / "examples" / "cranfield" / "cranfield.golog"

OURS = [
    ("astar", "blind", "all"),
    ("astar", "blind", "estimate"),
    ("astar", "lmcut", "symmetry"),
    ("astar", "lmcut", "none"),
    ("gbfs", "hff", "none"),
    ("bfs", "blind", "none"),
]
QUICK = OURS[:2] + OURS[4:5]


def load() -> KnowledgeBase:
    kb = KnowledgeBase()
    kb.load(KB_FILE)
    return kb


def ours(
    search: str, heuristic: str, knowledge: str, time_limit: float, repeat: int
) -> dict:
    """The fastest of `repeat` runs (one when the first runs out of time)."""
    best = None
    for _ in range(repeat):
        kb = load()
        plan = plan_problem(
            kb,
            search=search,
            heuristic=heuristic,
            knowledge=knowledge,
            time_limit=time_limit,
        )
        result = plan.result
        row = {
            "status": result.status,
            "length": result.length if result.solved else None,
            "cost": result.cost,
            "optimal": result.optimal,
            "expanded": result.expanded,
            "generated": result.generated,
            "lower_bound": result.lower_bound,
            "seconds": round(result.seconds, 4),
            "seconds_with_grounding": round(
                plan.reading_seconds
                + plan.grounding_seconds
                + plan.knowledge_seconds
                + result.seconds,
                4,
            ),
            "valid": validate_plan(plan.frame_task.task, result.plan_strings()).valid
            if result.solved
            else None,
        }
        if best is None or row["seconds"] < best["seconds"]:
            best = row
        if not result.solved:
            break
    return best


def ground_problem(directory: Path) -> tuple[tuple[Path, Path], tuple[Path, Path]]:
    """The benchmark's ground problem as PDDL, as it is and compiled to STRIPS."""
    plan = plan_problem(
        load(), knowledge="none", search="gbfs", heuristic="hff", time_limit=1
    )
    plain = export_pddl(plan.ground, directory / "adl")
    strips = export_pddl(
        without_negative_preconditions(plan.ground), directory / "strips"
    )
    return plain, strips


def pyperplan(
    files: tuple[Path, Path], search: str, heuristic: str, time_limit: float
) -> dict:
    command = [
        sys.executable,
        "-m",
        "pyperplan",
        "-l",
        "info",
        "-s",
        search,
        "-H",
        heuristic,
        str(files[0]),
        str(files[1]),
    ]
    start = time.perf_counter()
    try:
        run = subprocess.run(
            command, capture_output=True, text=True, timeout=time_limit, check=False
        )
    except subprocess.TimeoutExpired:
        return {"status": "out_of_time", "seconds": time_limit}
    out = run.stdout + run.stderr
    expanded = re.search(r"(\d+) Nodes expanded", out)
    search_time = re.search(r"Search time: ([\d.]+)", out)
    length = re.search(r"Plan length: (\d+)", out)
    return {
        "status": "solved" if length else "error",
        "length": int(length.group(1)) if length else None,
        "expanded": int(expanded.group(1)) if expanded else None,
        "seconds": float(search_time.group(1)) if search_time else None,
        "seconds_with_grounding": round(time.perf_counter() - start, 4),
    }


def fast_downward(files: tuple[Path, Path], time_limit: float) -> dict:
    if downward.binary() is None:
        return {"status": "not_installed"}
    try:
        done = downward.run(*files, timeout=time_limit)
    except RuntimeError as error:
        return {"status": "error", "reason": str(error)}
    search_time = done.number(r"Search time: ([\d.]+)s")
    return {
        "status": "out_of_time" if done.timed_out else ("solved" if done.cost else "error"),
        "cost": int(done.cost) if done.cost else None,
        "expanded": done.expanded,
        "seconds": search_time if search_time is not None else time_limit,
        "f_bound_reached": done.f_bound,
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--time-limit", type=float, default=60, metavar="S")
    parser.add_argument(
        "--repeat",
        type=int,
        default=5,
        help="runs of each of our solved configurations",
    )
    parser.add_argument(
        "--quick", action="store_true", help="our fast configurations only"
    )
    args = parser.parse_args(argv)
    report: dict = {"time_limit": args.time_limit, "ours": {}, "others": {}}
    for search, heuristic, knowledge in QUICK if args.quick else OURS:
        name = f"{search}_{heuristic}_knowledge_{knowledge}"
        report["ours"][name] = ours(
            search, heuristic, knowledge, args.time_limit, args.repeat
        )
    if not args.quick:
        with tempfile.TemporaryDirectory() as work:
            plain, strips = ground_problem(Path(work))
            report["others"]["pyperplan_astar_lmcut"] = pyperplan(
                strips, "astar", "lmcut", args.time_limit
            )
            report["others"]["pyperplan_gbfs_hff"] = pyperplan(
                strips, "gbf", "hff", args.time_limit
            )
            report["others"]["fast_downward_astar_lmcut"] = fast_downward(
                plain, args.time_limit
            )
    reference = report["ours"]["astar_blind_knowledge_all"]
    ratios = {}
    for group in ("ours", "others"):
        for name, row in report[group].items():
            if row is reference or not row.get("seconds"):
                continue
            ratios[name] = {
                "seconds_over_ours": round(row["seconds"] / reference["seconds"], 1),
                "expanded_over_ours": round(row["expanded"] / reference["expanded"], 1)
                if row.get("expanded")
                else None,
                # out of time: the ratios are lower bounds
                "lower_bound": row.get("status") != "solved",
                "cost_equals_optimum": row.get("status") == "solved"
                and row.get("cost", row.get("length")) == reference["cost"],
            }
    report["ratios"] = ratios
    print(json.dumps(report, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
