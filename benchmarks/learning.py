"""Speed of the learners: leave-one-out on the largest shipped problem at 490 features with
interpolation (both protocols), and the whole `tables` run. Prints one JSON object.

    python benchmarks/learning.py [--data DIR] [--jobs N] [--skip-tables]
"""
from __future__ import annotations

import argparse
import json
import os
import resource
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from skil.data import read_problem  # noqa: E402
from skil.evaluation import ALGORITHMS, PROTOCOLS, leave_one_out  # noqa: E402
from skil.tables import compute_tables, data_files  # noqa: E402

DATA = ROOT.parent / "shared" / "data" / "robot_failures"


def _cpu_seconds() -> float:
    """User + system time of this process and of its finished worker processes."""
    own, children = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + children.ru_utime + children.ru_stime


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--data", default=str(DATA))
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--skip-tables", action="store_true")
    args = parser.parse_args()
    try:
        from threadpoolctl import threadpool_limits
        threadpool_limits(1)  # small matrices: one BLAS thread is faster and the timing steadier
    except ImportError:
        pass
    problems = {p.name: read_problem(p) for p in data_files(args.data)}
    largest = max(problems, key=lambda name: len(problems[name]))
    problem = problems[largest]
    report = {"problem": largest, "examples": len(problem), "strategy": "F1+2+3+4", "traces": 14,
              "cpu_count": os.cpu_count(), "leave_one_out": []}
    for protocol in PROTOCOLS:
        for algorithm in ALGORITHMS:
            for jobs in sorted({1, args.jobs}):
                if jobs > 1 and algorithm == "1nn":
                    continue  # the 1-NN folds are a distance matrix, not separate fits
                start = time.perf_counter()
                result = leave_one_out(problem, algorithm, "F1+2+3+4", 14, interpolate=True, protocol=protocol, jobs=jobs)
                report["leave_one_out"].append({
                    "algorithm": algorithm, "protocol": protocol, "jobs": jobs, "features": result.features,
                    "training_examples": round(result.training_examples, 1), "accuracy": round(result.accuracy["class"], 1),
                    "seconds": round(time.perf_counter() - start, 3), "target_seconds": 5.0})
    if not args.skip_tables:
        start, cpu = time.perf_counter(), _cpu_seconds()
        tables = compute_tables(args.data, jobs=args.jobs)
        report["tables"] = {"files": len(problems), "leave_one_out_runs": len(tables["rows"]), "jobs": args.jobs,
                            "seconds": round(time.perf_counter() - start, 2),
                            "cpu_seconds": round(_cpu_seconds() - cpu, 2), "target_seconds": 120.0,
                            "load_average_1min": round(os.getloadavg()[0], 2)}
    print(json.dumps(report))


if __name__ == "__main__":
    main()
