"""Speed of SKIL's leave-one-out on larger problems, and of reading the UCI format. Prints one JSON
object: wall and CPU seconds per configuration.

    python benchmarks/learning_speed.py [--data DIR] [--jobs N]

The 164-example, 5-class problem (the size of UCI's LP5) is simulated by the cell (motion with part,
seed 5): 490 features (F1+2+3+4 from 14 traces) and the paper's interpolation give 961 training
examples per fold. The real LP-3 (lp4.data.txt, 117 examples) is timed too when DIR holds it. The
reader is timed on LP-3 repeated to 3.4 MB. The target is 5 s for the paper protocol on the
164 examples.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))  # before benchmarks/, whose cell.py would hide the cell package

from cell.dataset import generate
from skil.data import Problem, read_examples, read_problem
from skil.evaluation import leave_one_out

DATA = ROOT.parent / "shared" / "data" / "robot_failures"
TARGET_SECONDS = 5.0


def _timed(run, *args, **options) -> tuple[object, float, float]:
    """run(*args, **options), its wall and CPU seconds."""
    wall, cpu = time.perf_counter(), time.process_time()
    result = run(*args, **options)
    return result, round(time.perf_counter() - wall, 3), round(time.process_time() - cpu, 3)


def _simulated_problem() -> Problem:
    examples = generate("motion-with-part", 164, seed=5)
    traces = np.asarray([e.trace for e in examples], dtype=float)
    return Problem(traces, {"class": np.array([e.labels["behaviour"] for e in examples], dtype=object)})


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--data", default=str(DATA), help="directory holding lp4.data.txt (default: shared/)")
    parser.add_argument("--jobs", type=int, default=2, help="processes for the folds, beside one (default 2)")
    args = parser.parse_args()
    try:
        from threadpoolctl import threadpool_limits
        threadpool_limits(1)  # small matrices: one BLAS thread is faster and the timing steadier
    except ImportError:
        pass
    problems = {"simulated motion-with-part (164 examples, 5 classes)": _simulated_problem()}
    lp4 = Path(args.data) / "lp4.data.txt"
    if lp4.exists():
        problems["lp4.data.txt (117 examples, 3 classes)"] = read_problem(lp4)
    report = {"cpu_count": os.cpu_count(), "load_average_1min": round(os.getloadavg()[0], 2),
              "strategy": "F1+2+3+4", "traces": 14, "target_seconds": TARGET_SECONDS, "skil_leave_one_out": []}
    for name, problem in problems.items():
        for protocol in ("paper", "honest"):
            for jobs in sorted({1, args.jobs}):
                result, wall, cpu = _timed(leave_one_out, problem, "skil", "F1+2+3+4", 14, interpolate=True,
                                           protocol=protocol, jobs=jobs)
                report["skil_leave_one_out"].append({
                    "problem": name, "protocol": protocol, "jobs": jobs, "features": result.features,
                    "training_examples": round(result.training_examples, 1),
                    "accuracy": round(result.accuracy["class"], 2), "seconds": wall,
                    "cpu_seconds": cpu if jobs == 1 else None})  # the workers' CPU is not this process's
    if lp4.exists():
        with tempfile.TemporaryDirectory() as directory:
            big = Path(directory) / "lp4x100.data.txt"
            big.write_text("\n\n\n".join([lp4.read_text()] * 100))
            (traces, _), wall, cpu = _timed(read_examples, big)
            report["read"] = {"file": "lp4.data.txt 100 times", "megabytes": round(big.stat().st_size / 1e6, 1),
                              "examples": len(traces), "seconds": wall, "cpu_seconds": cpu}
    print(json.dumps(report))


if __name__ == "__main__":
    main()
