"""Anomaly identification on the simulated cell's multimodal signals: the HMM of nominal runs
(k = 3, 5, 10 states) beside Isolation Forest and LOF with seed 002's settings, on the same runs.

Per problem of seed 000 (approach-grasp, transfer, approach-ungrasp, motion-with-part) the cell
runs the problem's operation nominally (training, held-out and test runs, each in its own seeded
scene) and with each of the problem's faults plus the arm bumped by a person and, when it carries
a part, the part slipping, at magnitudes drawn from [0.1, 1] (graded: the faintest are hard to tell
from nominal). Each sample is the force/torque (6 counts), the joints' displacement since the
operation started and their rates (q1, q2, z, roll), and the jaws' opening. The detectors see only
nominal runs in training: the HMM's threshold is learned from the held-out nominal runs;
Isolation Forest (scikit-learn defaults, contamination 0.01) and LOF (novelty, contamination 0.01)
are fitted on the training samples, as the seed's baselines are.

A run is flagged at its first flagged sample; its score (for ROC AUC) is its lowest sample score.
An anomalous run counts as detected when it is flagged at or after the sample where its fault
first acts (the contact with an object, the push, the grip weakening); flagged before, it is a
false alarm, like a flagged nominal run. Measured per detector: precision, recall and F1 at its
own threshold, ROC AUC, and the detection delay in samples (flag minus onset, over the detected). These are simulated
runs, not the seed's real kitting data (91.0% identification reported there).

    python benchmarks/identification.py [--train 30] [--held-out 15] [--test 15] [--anomalies 8] [--seed 1]

Prints one JSON object. Needs scikit-learn for the baselines and the AUC (the dev extra).
"""
from __future__ import annotations

import argparse
import json
import pathlib
import statistics
import sys
import time

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from cell.dataset import PROBLEMS, run_example  # noqa: E402
from recovery_ebl.adaptive import node_features  # noqa: E402
from skil.anomaly import HMMAnomalyDetector, MaxAbsScaler  # noqa: E402


def signals_of(problem: str, label: str, magnitude: float, seed) -> tuple[np.ndarray, int | None]:
    """One run's multimodal samples and the sample where its fault first acts (None: nominal)."""
    rows, onset = [], []

    def record(monitor):
        rows.append(monitor.signals(monitor.count - 1, monitor.count)[0])
        if not onset and label != "normal" and _acting(monitor.world):
            onset.append(len(rows) - 1)
    run_example(problem, label, magnitude, seed, on_sample=record)
    return node_features(rows), (onset[0] if onset else None)


def _acting(world) -> bool:
    """Whether the fault acts now: an obstacle touches the tool or the held part, from the side or
    from below; a push is on; the grip is weakened."""
    if any(p.t0 <= world.t <= p.t0 + p.duration for p in world.pushes) or world.grip_scale < 1.0:
        return True
    held = world.held.entity if world.held else None
    for obj in world.obstacles.values():
        if obj.name in world.z_contacts:
            return True
        for hit in world._query_all(obj.shape):
            e = getattr(hit.shape, "entity", None)
            if e is not None and (e.kind in ("tool", "finger") or e is held) and \
                    min(e.zhi, obj.entity.zhi) - max(e.zlo, obj.entity.zlo) > 0:
                return True
    return False


def runs_for(problem: str, args, rng) -> dict:
    """The problem's nominal runs (train, held out, test) and anomalous runs by class."""
    def nominal(n, tag):
        return [signals_of(problem, "normal", 1.0, [args.seed, tag, i])[0] for i in range(n)]
    classes = [c for c in PROBLEMS[problem].classes if c != "normal"] + ["bump"] + \
        (["slip"] if problem != "approach-grasp" else [])
    anomalous, no_effect = {}, {}
    for c in classes:
        made = [signals_of(problem, c, float(rng.uniform(0.1, 1.0)), [args.seed, 7, classes.index(c), i])
                for i in range(args.anomalies)]
        # a fault that never acted (an object that stood off the path, a throw that missed) left a
        # nominal run: it is not counted either way
        anomalous[c] = [(x, onset) for x, onset in made if onset is not None]
        no_effect[c] = len(made) - len(anomalous[c])
    return {"train": nominal(args.train, 1), "held_out": nominal(args.held_out, 2), "test": nominal(args.test, 3),
            "anomalous": anomalous, "no_effect": no_effect}


def evaluate(flags: list, scores: list, truth: list, onsets: list) -> dict:
    """Run-level figures: an anomalous run is detected when it is flagged at its fault's onset or
    after (one sample early allowed: the onset is known to a sample); a flag before that is a
    false alarm, as a flag on a nominal run is."""
    from sklearn.metrics import roc_auc_score
    early = [t and f is not None and f < o - 1 for f, o, t in zip(flags, onsets, truth)]
    detected = [t and f is not None and not e for f, t, e in zip(flags, truth, early)]
    false_alarms = sum((not t and f is not None) or e for f, t, e in zip(flags, truth, early))
    hits, anomalous = sum(detected), sum(truth)
    precision = hits / (hits + false_alarms) if hits + false_alarms else 0.0
    recall = hits / anomalous
    delays = [f - o for f, o, d in zip(flags, onsets, detected) if d]
    return {"precision": round(precision, 3), "recall": round(recall, 3),
            "f1": round(2 * precision * recall / (precision + recall), 3) if precision + recall else 0.0,
            "roc_auc": round(roc_auc_score(truth, [-s for s in scores]), 3),
            "delay_samples_median": statistics.median(delays) if delays else None,
            "flagged_before_onset": sum(early),
            "nominal_runs_flagged": sum(not t and f is not None for f, t in zip(flags, truth))}


def detect_all(runs: dict, seed: int) -> dict:
    from sklearn.ensemble import IsolationForest
    from sklearn.neighbors import LocalOutlierFactor
    test = [(x, None, False) for x in runs["test"]] + \
        [(x, onset, True) for items in runs["anomalous"].values() for x, onset in items]
    truth = [t for _, _, t in test]
    onsets = [o for _, o, _ in test]
    out = {}
    for k in (3, 5, 10):
        start = time.perf_counter()
        detector = HMMAnomalyDetector(n_states=k, random_state=seed).fit(runs["train"], runs["held_out"])
        fit = time.perf_counter() - start
        scores = [detector.scores(x) for x, _, _ in test]
        flags = [detector.flag(x) for x, _, _ in test]
        out[f"hmm_k{k}"] = {**evaluate(flags, [s.min() for s in scores], truth, onsets),
                            "fit_seconds": round(fit, 2)}
    scaler = MaxAbsScaler().fit(runs["train"])
    samples = np.concatenate([scaler.transform(x) for x in runs["train"]])
    for name, model in (("isolation_forest", IsolationForest(contamination=0.01, random_state=seed)),
                        ("lof", LocalOutlierFactor(novelty=True, contamination=0.01))):
        model.fit(samples)
        flags, scores = [], []
        for x, _, _ in test:
            z = scaler.transform(x)
            outlier = np.flatnonzero(model.predict(z) == -1)
            flags.append(int(outlier[0]) if len(outlier) else None)
            scores.append(float(model.score_samples(z).min()))
        out[name] = evaluate(flags, scores, truth, onsets)
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.partition("\n")[0])
    parser.add_argument("--train", type=int, default=30)
    parser.add_argument("--held-out", type=int, default=15)
    parser.add_argument("--test", type=int, default=15)
    parser.add_argument("--anomalies", type=int, default=8, help="anomalous runs per class")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--problems", nargs="+", default=list(PROBLEMS), choices=list(PROBLEMS))
    args = parser.parse_args(argv)
    rng = np.random.default_rng(args.seed)
    report = {"simulated": True, "train": args.train, "held_out": args.held_out, "test_nominal": args.test,
              "anomalous_per_class": args.anomalies, "seed": args.seed, "problems": {}}
    start = time.perf_counter()
    for problem in args.problems:
        runs = runs_for(problem, args, rng)
        report["problems"][problem] = {"anomalous_runs": {c: len(v) for c, v in runs["anomalous"].items()},
                                       "faults_without_effect": runs["no_effect"], **detect_all(runs, args.seed)}
        print(f"{problem}: done", file=sys.stderr, flush=True)
    report["seconds"] = round(time.perf_counter() - start, 1)
    print(json.dumps(report, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
