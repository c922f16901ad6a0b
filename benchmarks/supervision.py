"""Speed of the whole supervised assembly: the Cranfield plan made from the knowledge base and all
its task operations executed in the simulated cell, each elementary operation checked against its
monitoring profile and each task operation's goals against the sensors. Prints one JSON object.

    python benchmarks/supervision.py [--seeds 3]

The target (issue "The Cranfield plan runs in the simulated cell"): a nominal assembly in under
15 s of wall time on 2 cores, planning included.
"""
from __future__ import annotations

import argparse
import json
import pathlib
import sys
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from recovery_ebl.supervisor import Supervisor  # noqa: E402

KB = ROOT / "examples" / "cranfield" / "cranfield.golog"
TARGET_S = 15.0


def assembly(seed: int) -> dict:
    wall, cpu = time.perf_counter(), time.process_time()
    supervisor = Supervisor.from_file(KB, seed)
    loaded = time.perf_counter()
    supervisor.make_plan()
    planned = time.perf_counter()
    report = supervisor.run()
    done = time.perf_counter()
    cpu = time.process_time() - cpu
    total = done - wall
    return {"seed": seed, "completed": report.completed, "task_operations": len(report.steps),
            "elementary_operations": report.elementary_operations,
            "wall_s": round(total, 3), "cpu_s": round(cpu, 3),
            "loading_s": round(loaded - wall, 3), "planning_s": round(planned - loaded, 3),
            "execution_s": round(done - planned, 3), "simulated_s": round(report.simulated_seconds, 2),
            "simulated_per_wall_s": round(report.simulated_seconds / (done - planned), 1),
            "simulated_per_wall_s_all_in": round(report.simulated_seconds / total, 1)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=3, help="assemblies to run, seeds 1, 2, ...")
    args = parser.parse_args()
    runs = [assembly(seed) for seed in range(1, args.seeds + 1)]
    worst = max(r["wall_s"] for r in runs)
    print(json.dumps({"benchmark": "supervised Cranfield assembly", "runs": runs,
                      "worst_wall_s": worst, "target_wall_s": TARGET_S, "target_met": worst < TARGET_S and
                      all(r["completed"] for r in runs)}, indent=1))


if __name__ == "__main__":
    main()
