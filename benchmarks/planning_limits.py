"""Whether `--time-limit` and `--memory-limit` bound a whole `python -m planner` run on large
generated tasks (the PDDL is written to a temporary directory), one run each.

    python benchmarks/planning_limits.py [--time-limit S] [--memory-limit MB] [--kill-after S]

Runs: gripper with 2,000 balls (A* with LM-cut, greedy best-first with h_FF), gripper with
10,000 balls (10,004 objects: grounding alone takes longer than the limit; with four times the
limit the run gets to the heuristic and the search; with the memory limit it runs out of
memory), and `pairs` with 10,000 nodes (10**8 bindings of one action: grounding never ends).
Each run is a subprocess; prints one JSON object with, per run, the requested limit, the wall
seconds, the status and reason the planner reported and the peak resident MB of the process,
and whether the run kept to the tolerance (the limit plus 10% plus 1 s). A run still going after
--kill-after seconds is killed and reported as such (a planner that does not keep its limits).
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
GRIPPER_DOMAIN = ROOT / "tests" / "planner" / "pddl" / "gripper" / "domain.pddl"

PAIRS_DOMAIN = """; one action over every two nodes, no static precondition: grounding enumerates them all
(define (domain pairs)
  (:requirements :strips :typing)
  (:types node)
  (:predicates (free ?n - node) (linked ?a ?b - node))
  (:action link
    :parameters (?a ?b - node)
    :precondition (and (free ?a) (free ?b))
    :effect (and (linked ?a ?b) (not (free ?a)))))
"""


def gripper_problem(balls: int) -> str:
    """Gripper (the IPC-1998 domain) with `balls` balls, all to be carried to roomb."""
    names = [f"ball{i}" for i in range(1, balls + 1)]
    return (
        f"(define (problem gripper-{balls}) (:domain gripper-typed)\n"
        f"  (:objects rooma roomb - room {' '.join(names)} - ball)\n"
        f"  (:init (at-robby rooma) (free left) (free right) "
        + " ".join(f"(at {b} rooma)" for b in names)
        + ")\n  (:goal (and " + " ".join(f"(at {b} roomb)" for b in names) + ")))\n"
    )


def pairs_problem(nodes: int) -> str:
    """`pairs` with `nodes` nodes, all free, the first two to be linked."""
    names = [f"n{i}" for i in range(nodes)]
    return (
        f"(define (problem pairs-{nodes}) (:domain pairs)\n"
        f"  (:objects {' '.join(names)} - node)\n"
        "  (:init " + " ".join(f"(free {n})" for n in names) + ")\n"
        "  (:goal (linked n0 n1)))\n"
    )


def within_tolerance(limit: float, seconds: float) -> bool:
    """The time bound the planner promises: the limit plus 10% plus 1 s."""
    return seconds <= limit * 1.1 + 1


def _peak_mb(pid: int) -> float | None:
    """The peak resident MB of a running process (Linux), None where it cannot be read."""
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) / 1024
    except OSError:
        pass
    return None


def run(domain: Path, problem: Path, *options: str, kill_after: float) -> dict:
    """One `python -m planner --json` run: its report, wall seconds and peak resident MB (as
    the planner reports it; read from outside before killing a run still going after
    `kill_after` seconds)."""
    with tempfile.TemporaryFile("w+") as out:
        start = time.perf_counter()
        process = subprocess.Popen(
            [sys.executable, "-m", "planner", str(domain), str(problem), "--json", *options],
            stdout=out,
            cwd=ROOT,
        )
        try:
            process.wait(timeout=kill_after)
        except subprocess.TimeoutExpired:
            peak = _peak_mb(process.pid)
            process.kill()
            process.wait()
            report = {"status": "killed", "reason": f"still running after {kill_after:g} s",
                      "peak_mb": peak}
        else:
            out.seek(0)
            report = json.loads(out.read())
        seconds = time.perf_counter() - start
    return {
        "wall_seconds": round(seconds, 3),
        "exit_status": process.returncode,
        "status": report["status"],
        "reason": report["reason"],
        "peak_mb": report.get("peak_mb"),  # None from a planner that does not report it
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--time-limit", type=float, default=5.0, metavar="S")
    parser.add_argument("--memory-limit", type=float, default=500.0, metavar="MB")
    parser.add_argument("--kill-after", type=float, default=300.0, metavar="S")
    args = parser.parse_args(argv)
    limit, memory = args.time_limit, args.memory_limit
    runs = [
        ("gripper, 2,000 balls", "gripper", 2000, ("--time-limit", limit)),
        ("gripper, 2,000 balls", "gripper", 2000, ("--time-limit", limit, "--search", "gbfs",
                                                   "--heuristic", "hff")),
        ("gripper, 10,000 balls", "gripper", 10000, ("--time-limit", limit)),
        ("gripper, 10,000 balls", "gripper", 10000, ("--time-limit", 4 * limit)),
        ("gripper, 10,000 balls", "gripper", 10000, ("--memory-limit", memory)),
        ("pairs, 10,000 nodes", "pairs", 10000, ("--time-limit", limit)),
    ]
    rows = []
    with tempfile.TemporaryDirectory() as directory:
        for task, kind, size, options in runs:
            problem = Path(directory) / f"{kind}-{size}.pddl"
            domain = GRIPPER_DOMAIN
            if kind == "pairs":
                domain = Path(directory) / "pairs-domain.pddl"
                domain.write_text(PAIRS_DOMAIN)
            if not problem.exists():
                problem.write_text(gripper_problem(size) if kind == "gripper" else pairs_problem(size))
            options = tuple(map(str, options))
            row = {"task": task, "options": " ".join(options) or "(none)"}
            named = dict(zip(options[::2], options[1::2]))
            row["time_limit"] = float(named["--time-limit"]) if "--time-limit" in named else None
            row["memory_limit"] = (
                float(named["--memory-limit"]) if "--memory-limit" in named else None
            )
            row.update(run(domain, problem, *options, kill_after=args.kill_after))
            if row["time_limit"] is not None:
                row["within_tolerance"] = within_tolerance(row["time_limit"], row["wall_seconds"])
            else:
                # the memory is read every 10 ms: allow for what grows in between
                row["within_tolerance"] = (
                    row["peak_mb"] is not None and row["peak_mb"] <= row["memory_limit"] * 1.1 + 10
                )
            rows.append(row)
            print(f"{task} {row['options']}: {row['status']}, {row['wall_seconds']} s, "
                  f"{row['peak_mb']} MB", file=sys.stderr)
    print(json.dumps({"runs": rows, "all_within_tolerance": all(r["within_tolerance"]
                                                                for r in rows)}, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
