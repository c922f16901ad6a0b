"""What a user would pick instead, against ours, by honest leave-one-out on every shipped problem.

Theirs (scikit-learn): ExtraTrees (300 trees) on raw + summary + FFT features, an entropy decision
tree on the same features, 1-NN on FFT magnitudes. Ours: the seed's features only, with the honest
interpolation protocol where interpolation is used. A fixed configuration (the same on every
problem) and the best of a small grid are reported; the grid's best is selected on the same
leave-one-out, so it is optimistic, and said so in the output. Prints one JSON object.

    python benchmarks/learning_baselines.py [--data DIR] [--quick]
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from skil.data import read_problem  # noqa: E402
from skil.evaluation import leave_one_out  # noqa: E402
from skil.features import FeatureSpace  # noqa: E402
from skil.tables import data_files, seed_tables  # noqa: E402

DATA = ROOT.parent / "shared" / "data" / "robot_failures"

# fixed for every problem: a forest of 300 SKIL trees on the seed's F1+F4 of the 6 measured traces
# (raw values and FFT magnitudes, the nearest of the seed's strategies to the baseline's features)
FIXED = dict(algorithm="forest", strategy="F1+4", traces=6, interpolate=False, protocol="honest", n_trees=300)


def grid(quick: bool):
    strategies = [("F2+3", 14), ("F1+2+3+4", 14), ("F4", 6)] if quick else \
        [("F1", 6), ("F2", 6), ("F4", 6), ("F2+3", 14), ("F1+2+3", 14), ("F4", 14), ("F1+2+3+4", 14)]
    for strategy, traces in strategies:
        for interpolate in (False, True):
            common = dict(strategy=strategy, traces=traces, interpolate=interpolate, protocol="honest")
            yield dict(algorithm="1nn", **common)
            for k in (1, 3, 5):
                yield dict(algorithm="knn", k=k, standardize=True, **common)
            yield dict(algorithm="qstar", standardize=True, **common)
            yield dict(algorithm="skil", **common)
            if not interpolate:
                yield dict(algorithm="forest", n_trees=100, **common)


def summary_features(traces: np.ndarray) -> np.ndarray:
    """raw + per-trace summary (mean, std, min, max, median, range) + FFT magnitudes, 6 traces."""
    stats = [traces.mean(1), traces.std(1), traces.min(1), traces.max(1), np.median(traces, 1), np.ptp(traces, 1)]
    return np.hstack([FeatureSpace.parse("F1", 6).transform(traces), *stats, FeatureSpace.parse("F4", 6).transform(traces)])


def theirs(problem):
    from sklearn.ensemble import ExtraTreesClassifier
    from sklearn.model_selection import LeaveOneOut, cross_val_predict
    from sklearn.neighbors import KNeighborsClassifier
    from sklearn.tree import DecisionTreeClassifier
    y = problem.single_labels().astype(str)
    rich = summary_features(problem.traces)
    fft = FeatureSpace.parse("F4", 6).transform(problem.traces)
    models = {
        "extra_trees_300_raw_summary_fft": (ExtraTreesClassifier(n_estimators=300, random_state=0, n_jobs=1), rich),
        "entropy_tree_raw_summary_fft": (DecisionTreeClassifier(criterion="entropy", random_state=0), rich),
        "1nn_fft": (KNeighborsClassifier(1), fft),
    }
    out = {}
    for name, (model, X) in models.items():
        start = time.perf_counter()
        predicted = cross_val_predict(model, X, y, cv=LeaveOneOut())
        out[name] = {"accuracy": round(100 * float(np.mean(predicted == y)), 1), "features": X.shape[1],
                     "seconds": round(time.perf_counter() - start, 2)}
    return out


def ours(problem, quick: bool, jobs: int):
    def run(config):
        options = {k: v for k, v in config.items() if k not in ("algorithm", "strategy", "traces")}
        result = leave_one_out(problem, config["algorithm"], config["strategy"], config["traces"], jobs=jobs, **options)
        return {"config": config, "accuracy": round(result.accuracy["class"], 1), "features": result.features,
                "seconds": round(result.seconds, 2)}
    fixed = run(FIXED)
    tried = [run(config) for config in grid(quick)]
    best = max(tried, key=lambda r: r["accuracy"])
    return {"fixed": fixed, "grid_best": best, "grid_size": len(tried),
            "grid_best_by_algorithm": {a: max((r for r in tried if r["config"]["algorithm"] == a), key=lambda r: r["accuracy"])
                                       for a in ("1nn", "knn", "qstar", "skil", "forest")}}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--data", default=str(DATA))
    parser.add_argument("--quick", action="store_true", help="a smaller grid")
    parser.add_argument("--jobs", type=int, default=2, help="processes for the folds of our learners")
    args = parser.parse_args()
    try:
        from threadpoolctl import threadpool_limits
        threadpool_limits(1)
    except ImportError:
        pass
    names = seed_tables()["files"]
    report = {"protocol": "honest leave-one-out (interpolation, where used, inside each fold)",
              "note": "grid_best is selected on the same leave-one-out and so is optimistic; 'fixed' is not",
              "problems": {}}
    for path in data_files(args.data):
        problem = read_problem(path)
        baselines = theirs(problem)
        mine = ours(problem, args.quick, args.jobs)
        best_theirs = max(baselines.values(), key=lambda r: r["accuracy"])["accuracy"]
        report["problems"][path.name] = {
            "seed_name": names.get(path.name), "examples": len(problem), "theirs": baselines, "ours": mine,
            "fixed_matches_best_of_theirs": mine["fixed"]["accuracy"] >= best_theirs,
            "grid_best_matches_best_of_theirs": mine["grid_best"]["accuracy"] >= best_theirs}
    print(json.dumps(report))


if __name__ == "__main__":
    main()
