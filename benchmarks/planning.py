"""Planner benchmark: our planner, pyperplan and Fast Downward on the same PDDL tasks, one run.

    python benchmarks/planning.py [--quick] [--no-fast-downward] [--startup]

For each task (each search timed --repeat times, the fastest kept, as the machine may be busy):
A* with LM-cut (expansions, search seconds, expansions per second) for us (with the compiled
LM-cut where it is built, and with the Python one), for pyperplan (imported in-process) and for
Fast Downward (from the `up-fast-downward` package, run as a subprocess, when installed); greedy
best-first search with h_FF for us and pyperplan. ADL tasks are run by us and Fast Downward only
(pyperplan reads STRIPS only). Start-up: `python -m planner` and `python -m pyperplan` (both A*
with LM-cut) on the same trivial task (blocks p04-0), as commands, interleaved --startup-runs
times, the fastest of each kept, in CPU seconds (the machine may be busy) and wall seconds.
Prints one JSON object; the `summary` holds the ratios the targets are stated in; with
--startup, only the start-up comparison is run.
"""

from __future__ import annotations

import argparse
import io
import json
import logging
import re
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from contextlib import redirect_stdout
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from benchmarks import downward  # noqa: E402
from planner.grounding import ground_task  # noqa: E402
from planner.heuristics import LMCutHeuristic  # noqa: E402
from planner.heuristics.lmcut import Kernel  # noqa: E402
from planner.pddl import parse_task  # noqa: E402
from planner.search import best_first_search, solve  # noqa: E402
from planner.validate import validate_plan  # noqa: E402

PDDL = ROOT / "tests" / "planner" / "pddl"
STRIPS = [
    ("gripper", "p03"),
    ("gripper", "p04"),
    ("gripper", "p05"),
    ("gripper", "p06"),
    ("gripper", "p07"),
    ("blocks", "p04-0"),
    ("blocks", "p05-0"),
    ("blocks", "p06-0"),
    ("blocks", "p07-0"),
    ("blocks", "p08-0"),
    ("logistics", "p01"),
    ("logistics", "p02"),
    ("logistics", "p03"),
    ("depot", "p01"),
]
ADL = [("assembly", "p01"), ("assembly", "p02"), ("briefcase", "p01"), ("transport", "p01")]
QUICK = [("gripper", "p04"), ("blocks", "p06-0"), ("logistics", "p02")]


def files(domain: str, problem: str) -> tuple[Path, Path]:
    return PDDL / domain / "domain.pddl", PDDL / domain / f"{problem}.pddl"


def rate(expanded: int, seconds: float) -> float:
    return round(expanded / seconds, 1) if seconds > 0 else None


def ours(domain_file: Path, problem_file: Path, search: str, heuristic: str, repeat: int) -> dict:
    """Our `search` with `heuristic` (by name, as `python -m planner` runs them)."""
    return _measure(domain_file, problem_file, repeat, lambda ground: solve(ground, search, heuristic))


def ours_python_lmcut(domain_file: Path, problem_file: Path, repeat: int) -> dict:
    """Our A* with the Python LM-cut, what an install without a C compiler runs."""

    def search(ground):
        return best_first_search(ground, LMCutHeuristic(ground, compiled=False), admissible=True)

    return _measure(domain_file, problem_file, repeat, search)


def _measure(domain_file: Path, problem_file: Path, repeat: int, search) -> dict:
    """Parse and ground once, run `search(ground)` `repeat` times, report the fastest run."""
    start = time.perf_counter()
    task = parse_task(domain_file, problem_file)
    ground = ground_task(task)
    prepared = time.perf_counter() - start
    result = min((search(ground) for _ in range(repeat)), key=lambda r: r.seconds)
    return {
        "status": result.status,
        "length": result.length,
        "cost": result.cost,
        "expanded": result.expanded,
        "generated": result.generated,
        "search_seconds": round(result.seconds, 4),
        "total_seconds": round(prepared + result.seconds, 4),
        "expanded_per_second": rate(result.expanded, result.seconds),
        "valid": validate_plan(task, result.plan_strings()).valid if result.solved else None,
    }


class _ExpansionCounter(logging.Handler):
    """pyperplan reports its expansion count only in its log."""

    def __init__(self) -> None:
        super().__init__(logging.INFO)
        self.expanded = None

    def emit(self, record: logging.LogRecord) -> None:
        match = re.match(r"(\d+) Nodes expanded", record.getMessage())
        if match:
            self.expanded = int(match.group(1))


def pyperplan(domain_file: Path, problem_file: Path, greedy: bool, repeat: int) -> dict:
    from pyperplan import planner as pp
    from pyperplan.search import a_star

    counter = _ExpansionCounter()
    root = logging.getLogger()
    previous = root.level
    root.addHandler(counter)
    root.setLevel(logging.INFO)
    try:
        start = time.perf_counter()
        with redirect_stdout(io.StringIO()):
            task = pp._ground(pp._parse(str(domain_file), str(problem_file)))
            heuristic = pp.HEURISTICS["hff" if greedy else "lmcut"](task)
        prepared = time.perf_counter() - start
        search = a_star.greedy_best_first_search if greedy else a_star.astar_search
        seconds = float("inf")
        for _ in range(repeat):
            start = time.perf_counter()
            plan = search(task, heuristic)
            seconds = min(seconds, time.perf_counter() - start)
    finally:
        root.removeHandler(counter)
        root.setLevel(previous)
    return {
        "status": "solved" if plan is not None else "unsolvable",
        "length": len(plan) if plan is not None else None,
        "expanded": counter.expanded,
        "search_seconds": round(seconds, 4),
        "total_seconds": round(prepared + seconds, 4),
        "expanded_per_second": rate(counter.expanded or 0, seconds),
    }


def fast_downward(domain_file: Path, problem_file: Path) -> dict:
    """A* with LM-cut; where Fast Downward's LM-cut lacks a feature the task needs (its
    translator turns ADL conditions into axioms), A* with h_max, which has them."""
    try:
        done = downward.run(domain_file, problem_file, ("astar(lmcut())", "astar(hmax())"))
    except RuntimeError as error:
        return {"status": "error", "reason": str(error)}
    seconds = done.number(r"Search time: ([\d.]+)s")
    return {
        "config": done.config,
        "status": "solved" if "Solution found" in done.output else "no solution",
        "length": done.number(r"Plan length: (\d+) step", int),
        "cost": done.cost,
        "expanded": done.expanded,
        "search_seconds": seconds,
        "expanded_per_second": rate(done.expanded or 0, seconds or 0),
    }


def startup(runs: int) -> dict:
    """Both planners as commands on blocks p04-0: the fastest of `runs` runs of each, in CPU
    seconds of the process (user + system) and wall seconds, and ours / pyperplan's."""
    with tempfile.TemporaryDirectory() as directory:
        for name in files("blocks", "p04-0"):  # pyperplan writes its plan beside the problem
            shutil.copy(name, directory)
        domain, problem = (str(Path(directory) / n) for n in ("domain.pddl", "p04-0.pddl"))
        commands = {
            "ours": [sys.executable, "-m", "planner", domain, problem],
            "pyperplan": [sys.executable, "-m", "pyperplan", "-H", "lmcut", domain, problem],
        }
        cpu = {name: [] for name in commands}
        wall = {name: [] for name in commands}
        for _ in range(runs):
            for name, command in commands.items():
                before = resource.getrusage(resource.RUSAGE_CHILDREN)
                start = time.perf_counter()
                subprocess.run(command, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                               check=True, cwd=directory)
                wall[name].append(time.perf_counter() - start)
                after = resource.getrusage(resource.RUSAGE_CHILDREN)
                cpu[name].append(after.ru_utime + after.ru_stime - before.ru_utime - before.ru_stime)
    out = {"task": "blocks/p04-0", "runs": runs}
    for name in commands:
        out[name] = {"cpu_seconds": round(min(cpu[name]), 4), "wall_seconds": round(min(wall[name]), 4)}
    for kind in ("cpu_seconds", "wall_seconds"):
        out[f"{kind}_ratio"] = round(out["ours"][kind] / out["pyperplan"][kind], 3)
    return out


def spread(key: str, rows: list[dict], median: bool = True) -> dict:
    """`key`_min, (`key`_median,) `key`_max over the rows."""
    values = [r[key] for r in rows]
    out = {f"{key}_min": min(values)}
    if median:
        out[f"{key}_median"] = round(statistics.median(values), 2)
    out[f"{key}_max"] = max(values)
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="three STRIPS tasks only")
    parser.add_argument("--no-fast-downward", action="store_true")
    parser.add_argument(
        "--repeat",
        type=int,
        default=3,
        metavar="N",
        help="time each search N times and keep the fastest (default 3)",
    )
    parser.add_argument("--startup", action="store_true", help="only the start-up comparison")
    parser.add_argument("--startup-runs", type=int, default=10, metavar="N")
    args = parser.parse_args(argv)
    if args.startup:
        print(json.dumps({"startup": startup(args.startup_runs)}, indent=1))
        return 0
    binary = None if args.no_fast_downward else downward.binary()
    rows = []
    for domain, problem in QUICK if args.quick else STRIPS + ADL:
        domain_file, problem_file = files(domain, problem)
        strips = (domain, problem) not in ADL
        row = {
            "task": f"{domain}/{problem}",
            "astar_lmcut": {"ours": ours(domain_file, problem_file, "astar", "lmcut", args.repeat)},
            "gbfs_hff": {"ours": ours(domain_file, problem_file, "gbfs", "hff", args.repeat)},
        }
        if Kernel is not None:
            row["astar_lmcut"]["ours_python_lmcut"] = ours_python_lmcut(
                domain_file, problem_file, args.repeat
            )
        if strips:
            row["astar_lmcut"]["pyperplan"] = pyperplan(
                domain_file, problem_file, greedy=False, repeat=args.repeat
            )
            row["gbfs_hff"]["pyperplan"] = pyperplan(
                domain_file, problem_file, greedy=True, repeat=args.repeat
            )
            mine, theirs = row["astar_lmcut"]["ours"], row["astar_lmcut"]["pyperplan"]
            row["expansions_ratio"] = round(mine["expanded"] / theirs["expanded"], 3)
            row["speed_ratio"] = round(
                mine["expanded_per_second"] / theirs["expanded_per_second"], 2
            )
            if Kernel is not None:
                python = row["astar_lmcut"]["ours_python_lmcut"]
                row["speed_ratio_python_lmcut"] = round(
                    python["expanded_per_second"] / theirs["expanded_per_second"], 2
                )
        if binary is not None:
            row["astar_lmcut"]["fast_downward"] = fast_downward(domain_file, problem_file)
        rows.append(row)
        print(f"{row['task']}: done", file=sys.stderr)
    compared = [r for r in rows if "speed_ratio" in r]
    summary = {
        "ratios": "ours / pyperplan (expansions, expansions per second); "
        "fast_downward_speed_over_ours: Fast Downward / ours",
        "lmcut_compiled": Kernel is not None,
        "strips_tasks": len(compared),
        "same_optimal_length_as_pyperplan": all(
            r["astar_lmcut"]["ours"]["length"] == r["astar_lmcut"]["pyperplan"]["length"]
            for r in compared
        ),
        **spread("expansions_ratio", compared, median=False),
        **spread("speed_ratio", compared),
        **(spread("speed_ratio_python_lmcut", compared) if Kernel is not None else {}),
        "gbfs_hff_solves_all_pyperplan_solves": all(
            r["gbfs_hff"]["ours"]["status"] == "solved"
            for r in compared
            if r["gbfs_hff"]["pyperplan"]["status"] == "solved"
        ),
        "all_plans_valid": all(
            result["valid"]
            for r in rows
            for k in ("astar_lmcut", "gbfs_hff")
            for name, result in r[k].items()
            if name.startswith("ours")
        ),
        "fast_downward": binary is not None,
    }
    if binary is None and not args.no_fast_downward:
        summary["fast_downward_missing"] = "pip install up-fast-downward to compare with it"
    if binary is not None:
        fd = [r for r in rows if r["astar_lmcut"]["fast_downward"].get("expanded")]
        summary["fast_downward_tasks"] = len(fd)
        summary["same_optimal_cost_as_fast_downward"] = all(
            r["astar_lmcut"]["ours"]["cost"] == r["astar_lmcut"]["fast_downward"]["cost"]
            for r in fd
        )
        summary["fast_downward_speed_over_ours_median"] = statistics.median(
            r["astar_lmcut"]["fast_downward"]["expanded_per_second"]
            / r["astar_lmcut"]["ours"]["expanded_per_second"]
            for r in fd
            if r["astar_lmcut"]["fast_downward"]["config"] == "astar(lmcut())"
            if r["astar_lmcut"]["fast_downward"]["expanded_per_second"]
        )
    launch = startup(args.startup_runs)
    summary["startup_cpu_ratio"] = launch["cpu_seconds_ratio"]
    summary["startup_wall_ratio"] = launch["wall_seconds_ratio"]
    print(json.dumps({"tasks": rows, "startup": launch, "summary": summary}, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
