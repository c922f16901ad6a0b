"""Sim-to-real transfer: learners trained on simulated traces only, tested on the real UCI file of
the same problem (issue 12's measure of how far the simulated cell's failures look like the real ones).

Per problem: simulated examples from `cell.dataset.generate` (fixed seed), one fixed feature set
(the 90 raw values plus, per channel, mean, sd, min, max and the sample of the peak: the one farthest
from the trace's median), three learners (1-NN on features standardised by the simulated set,
scikit-learn ExtraTrees(300), the project's SKIL), each trained once on the simulated set and tested
on the whole real file. Beside them: the real file's majority class, the simulated majority class
on the real file, 1-NN leave-one-out on the real file (what the features can do on real data), and
per class and channel the mean, sd, peak value and peak sample of the real and the simulated traces,
with how many simulated channel means lie within one real sd of the real mean. Prints one JSON object.

    python benchmarks/sim_to_real.py [--examples 200] [--seed 5] [--data DIR]
                                     [--problems approach-grasp,approach-ungrasp]
                                     [--real approach-grasp=PATH ...] [--calibration FILE] [--no-skil]
                                     [--figures DIR]

A real file whose labels are not exactly those of its problem is refused (exit status 2, the file,
the line and the label named).
"""
from __future__ import annotations

import argparse
import json
import re
import sys
import time
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import numpy.typing as npt

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from cell import calibration  # noqa: E402
from cell.dataset import PROBLEMS, generate  # noqa: E402
from cell.errors import RenderError  # noqa: E402
from cell.render import draw_class_envelopes  # noqa: E402
from skil.data import MEASURED_TRACES, DataFormatError, read_examples  # noqa: E402
from skil.induction import SKIL  # noqa: E402

DATA = ROOT.parent / "shared" / "data" / "robot_failures"
DEFAULT_PROBLEMS = ("approach-grasp", "approach-ungrasp")    # those whose real files we have
FOREST_SEED = 0
Array = npt.NDArray[np.float64]
_NUMBER = re.compile(r"-?[0-9]+(?:\.[0-9]+)?")


class RefusedFile(Exception):
    """A real file this benchmark cannot use; the message names file, line and value."""


def features(traces: Array) -> Array:
    """The fixed feature set: 90 raw values (channel by channel), then per channel mean, sd, min,
    max and the peak sample (0..14)."""
    n = len(traces)
    by_channel = traces.transpose(0, 2, 1)                          # examples x channels x samples
    peak = peak_sample(traces).astype(float)
    return np.hstack([by_channel.reshape(n, -1), traces.mean(1), traces.std(1), traces.min(1), traces.max(1), peak])


def peak_sample(traces: Array) -> npt.NDArray[np.intp]:
    """Per example and channel, the sample farthest from the trace's median (examples x channels)."""
    return np.abs(traces - np.median(traces, axis=1, keepdims=True)).argmax(axis=1)


def peak_value(traces: Array) -> Array:
    """Per example and channel, the value at the peak sample."""
    return np.take_along_axis(traces, peak_sample(traces)[:, None, :], axis=1)[:, 0, :]


def label_lines(path: Path) -> list[int]:
    """Line numbers (1-based) of the label lines of a file the reader accepted: the lines with a word
    that is not a number (a sample line holds numbers only)."""
    with open(path, encoding="ascii") as f:
        return [i for i, line in enumerate(f, 1) if line.split() and not _NUMBER.fullmatch(line.split()[0])]


def read_real(path: Path, problem: str) -> tuple[Array, npt.NDArray[np.str_]]:
    """Traces and labels of a real file, refused unless its labels are exactly the problem's classes."""
    if not path.is_file():
        raise RefusedFile(f"{path}: no such file (the real file of problem '{problem}')")
    try:
        traces, labels = read_examples(path)
    except DataFormatError as e:
        raise RefusedFile(str(e)) from None
    classes = set(PROBLEMS[problem].classes)
    for line, label in zip(label_lines(path), labels):
        if label not in classes:
            raise RefusedFile(f"{path}:{line}: label '{label}' is not a class of problem '{problem}' "
                              f"({', '.join(PROBLEMS[problem].classes)}): a file of another problem?")
    missing = [c for c in PROBLEMS[problem].classes if c not in set(labels)]
    if missing:
        raise RefusedFile(f"{path}: no example of class '{missing[0]}' of problem '{problem}' "
                          f"({', '.join(PROBLEMS[problem].classes)}): a file of another problem?")
    return traces, np.asarray(labels, dtype=str)


def one_nn(train: Array, y: npt.NDArray[np.str_], test: Array) -> npt.NDArray[np.str_]:
    """1-NN on features standardised by the training set's mean and sd (a constant feature left as is)."""
    mu, sd = train.mean(0), train.std(0)
    sd[sd == 0] = 1.0
    a, b = (train - mu) / sd, (test - mu) / sd
    d = (b * b).sum(1)[:, None] - 2 * b @ a.T + (a * a).sum(1)[None, :]
    return y[d.argmin(1)]


def real_loo_one_nn(X: Array, y: npt.NDArray[np.str_]) -> float:
    """1-NN leave-one-out accuracy on the real file itself (standardised by the whole file)."""
    mu, sd = X.mean(0), X.std(0)
    sd[sd == 0] = 1.0
    a = (X - mu) / sd
    d = (a * a).sum(1)[:, None] - 2 * a @ a.T + (a * a).sum(1)[None, :]
    np.fill_diagonal(d, np.inf)
    return float(np.mean(y[d.argmin(1)] == y))


def class_stats(traces: Array) -> dict[str, object]:
    """Per channel, over all samples of the class's traces: mean and sd; the mean peak value and
    peak sample of its traces."""
    return {"n": len(traces),
            "mean": _rounded(traces.mean((0, 1))), "sd": _rounded(traces.std((0, 1))),
            "peak": _rounded(peak_value(traces).mean(0)), "peak_sample": _rounded(peak_sample(traces).mean(0))}


def _rounded(v: npt.ArrayLike) -> list[float]:
    return [round(float(x), 1) for x in np.asarray(v, dtype=float)]


def measure(problem: str, real_path: Path, examples: int, seed: int, skil: bool,
            figure: Path | None = None) -> dict[str, object]:
    """The transfer figures of one problem; with `figure`, also its classes' real and simulated
    envelopes drawn to that .svg file."""
    real, y_real = read_real(real_path, problem)
    start = time.perf_counter()
    sim_examples = generate(problem, examples, seed)
    simulating = time.perf_counter() - start
    sim = np.asarray([e.trace for e in sim_examples], dtype=float)
    y_sim = np.asarray([e.labels["behaviour"] for e in sim_examples], dtype=str)
    X_sim, X_real = features(sim), features(real)

    from sklearn.ensemble import ExtraTreesClassifier
    predicted = {"1nn": one_nn(X_sim, y_sim, X_real),
                 "extra_trees": ExtraTreesClassifier(n_estimators=300, random_state=FOREST_SEED, n_jobs=1)
                 .fit(X_sim, y_sim).predict(X_real)}
    if skil:
        predicted["skil"] = np.asarray(SKIL().fit(X_sim, y_sim).predict(X_real), dtype=str)
    names, counts = np.unique(y_real, return_counts=True)
    sim_names, sim_counts = np.unique(y_sim, return_counts=True)
    sim_majority = str(sim_names[sim_counts.argmax()])
    classes: dict[str, object] = {}
    within_total = 0
    for c in PROBLEMS[problem].classes:
        r, s = real[y_real == c], sim[y_sim == c]
        rs, ss = class_stats(r), class_stats(s)
        within = int(np.sum(np.abs(s.mean((0, 1)) - r.mean((0, 1))) <= r.std((0, 1)))) if len(s) else 0
        within_total += within
        classes[c] = {"real": rs, "sim": ss, "means_within_one_real_sd": within,
                      "recall": {k: round(float(np.mean(p[y_real == c] == c)), 3) for k, p in predicted.items()}}
    report: dict[str, object] = {"figure": str(figure)} if figure is not None else {}
    if figure is not None:
        draw_class_envelopes(figure, [(c, real[y_real == c], sim[y_sim == c]) for c in PROBLEMS[problem].classes],
                             f"{problem}: {real_path.name} (grey) against the simulated cell (blue)")
    return {
        **report,
        "real_file": str(real_path), "real_examples": len(real), "sim_examples": len(sim),
        "sim_detected": sum(e.detected for e in sim_examples), "sim_seconds": round(simulating, 2),
        "accuracy": {k: round(float(np.mean(p == y_real)), 3) for k, p in predicted.items()},
        "majority_class": {"class": str(names[counts.argmax()]), "accuracy": round(float(counts.max() / len(y_real)), 3)},
        "sim_majority_on_real": {"class": sim_majority, "accuracy": round(float(np.mean(y_real == sim_majority)), 3)},
        "real_loo_1nn": round(real_loo_one_nn(X_real, y_real), 3),
        "channel_means_within_one_real_sd": f"{within_total}/{len(MEASURED_TRACES) * len(PROBLEMS[problem].classes)}",
        "classes": classes,
    }


def parse_real(values: Sequence[str]) -> dict[str, Path]:
    """--real PROBLEM=PATH options as a dict (ValueError naming a malformed one)."""
    out = {}
    for v in values:
        problem, eq, path = v.partition("=")
        if not eq or problem not in PROBLEMS or not path:
            raise ValueError(f"--real '{v}': expected PROBLEM=PATH with PROBLEM one of {', '.join(PROBLEMS)}")
        out[problem] = Path(path)
    return out


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--examples", type=int, default=200, help="simulated examples per problem")
    parser.add_argument("--seed", type=int, default=5, help="seed of the simulated set")
    parser.add_argument("--data", default=str(DATA), help="directory of the real files (lp1.data.txt, lp4.data.txt)")
    parser.add_argument("--problems", default=",".join(DEFAULT_PROBLEMS))
    parser.add_argument("--real", action="append", default=[], metavar="PROBLEM=PATH",
                        help="the real file of a problem (default DATA/<uci>.data.txt)")
    parser.add_argument("--calibration", help="the cell's parameter file to simulate with (default: cell/calibration.json)")
    parser.add_argument("--no-skil", action="store_true", help="leave out the SKIL learner")
    parser.add_argument("--figures", metavar="DIR",
                        help="also draw each problem's class envelopes, real and simulated, to DIR/sim_to_real_<problem>.svg")
    args = parser.parse_args(argv)
    problems = [p for p in args.problems.split(",") if p]
    unknown = [p for p in problems if p not in PROBLEMS]
    if unknown:
        parser.error(f"unknown problem '{unknown[0]}' (problems: {', '.join(PROBLEMS)})")
    if args.examples < 10:
        parser.error(f"--examples {args.examples}: at least 10 simulated examples are needed")
    try:
        real = parse_real(args.real)
    except ValueError as e:
        parser.error(str(e))
    report: dict[str, object] = {"examples": args.examples, "seed": args.seed, "forest_seed": FOREST_SEED,
                                 "features": "raw 90 + per channel mean, sd, min, max, peak sample (120)",
                                 "problems": {}}
    start = time.perf_counter()
    try:
        cal = calibration.load(args.calibration or calibration.PATH)
        report["calibration"] = str(args.calibration or calibration.PATH)
        with calibration.using(cal):
            report["problems"] = {p: measure(p, real.get(p, Path(args.data) / f"{PROBLEMS[p].uci}.data.txt"),
                                             args.examples, args.seed, not args.no_skil,
                                             Path(args.figures) / f"sim_to_real_{p}.svg" if args.figures else None)
                                  for p in problems}
    except (RefusedFile, calibration.CalibrationError, RenderError) as e:
        print(f"sim_to_real: {e}", file=sys.stderr)
        return 2
    report["seconds"] = round(time.perf_counter() - start, 1)
    print(json.dumps(report))
    return 0


if __name__ == "__main__":
    sys.exit(main())
