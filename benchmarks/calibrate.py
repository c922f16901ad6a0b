"""Fit the cell's trace-relevant physical parameters (`cell/calibration.json`) to the real UCI traces.

The objective compares, per problem (approach-grasp with lp1, approach-ungrasp with lp4), class and
channel, seven per-trace statistics of simulated and real traces: mean, sd, the peak value and the
peak sample (as in `benchmarks/sim_to_real.py`), how far the trace lies from its median in its first
and in its last five samples (a spike that decays, a load that builds up), and its mean absolute
step from sample to sample (ringing against a smooth load): the squared difference of their means in
units of the real spread, plus the squared log ratio of their spreads, each term capped at 25, all
averaged. A simulated example whose detection differs from its class's in the real files (every real
failure was detected, no real normal run was) counts as a capped term for all of them: a fault too
faint for the guard to notice leaves no failure trace, whatever its statistics. The simulated sets
are generated with one fixed seed for every candidate (common random numbers), so candidates differ
only by their parameters.

The search is a seeded (1+1) random search from the file's parameters: each step multiplies a few
parameters, drawn at random, by log-normal factors (kept within the bounds below) and keeps the
candidate if it lowers the objective. The file is rewritten, with a record of the fit, only if the
best candidate's objective is lower than the file's own; a real file whose labels are not those of
its problem is refused and nothing is written. Prints one JSON object.

    python benchmarks/calibrate.py [--evaluations 40] [--examples 60] [--seed 101] [--search-seed 0]
                                   [--data DIR] [--real PROBLEM=PATH ...] [--dry-run] [--out FILE]

The labels are never used to shape a trace: a class's simulated traces come from the fault that
`cell.dataset` injects for it; only the parameters of the physics and of the fault ranges move.
"""
from __future__ import annotations

import argparse
import json
import math
import sys
import time
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import numpy.typing as npt

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from benchmarks.sim_to_real import DATA, RefusedFile, parse_real, peak_sample, peak_value, read_real  # noqa: E402
from cell import calibration  # noqa: E402
from cell.dataset import PROBLEMS, generate  # noqa: E402

Array = npt.NDArray[np.float64]
FITTED_PROBLEMS = ("approach-grasp", "approach-ungrasp")
TERM_CAP = 25.0
STEP_SIGMA = 0.35            # sd of the log factor of one step
PARAMETERS_PER_STEP = 3

# search bounds; the upper ones of the stiffnesses keep the explicit integration (10.5 ms physics
# step, half of it for the vertical axis) stable
BOUNDS = {
    "wrist_stiffness": (2000.0, 12000.0),
    "wrist_damping_ratio": (0.03, 0.6),
    "wrist_torsion_hz": (8.0, 25.0),
    "wrist_torsion_damping_ratio": (0.03, 0.6),
    "contact_stiffness": (3.0e4, 2.0e5),
    "contact_damping": (50.0, 1500.0),
    "servo_kp": (5.0e3, 2.0e5),
    "servo_kd": (100.0, 1500.0),
    "quill_mass": (0.5, 6.0),
    "stop_time": (0.02, 0.6),
    "trip_time": (0.0, 0.3),
    "offset_drift": (0.2, 4.0),
    "collision_mass_min": (0.05, 1.0),
    "collision_mass_span": (0.2, 4.0),
    "thrown_speed_min": (0.05, 0.6),
    "thrown_speed_span": (0.2, 2.0),
    "band_low": (0.1, 0.9),
    "band_high": (0.2, 1.0),
    "obstruction_log_k_min": (3.0, 5.2),
    "obstruction_log_k_span": (0.1, 2.5),
    "front_log_k_min": (2.0, 5.0),
    "front_log_k_span": (0.1, 2.0),
    "obstruction_height_min": (0.001, 0.01),
    "obstruction_height_span": (0.004, 0.04),
    "obstruction_yield_min": (30.0, 600.0),
    "obstruction_yield_span": (0.0, 600.0),
    "obstruction_give_max": (0.0, 0.03),
    "obstruction_give_load": (2.0, 80.0),
    "obstruction_offset_max": (0.0, 0.02),
    "obstruction_slope_max": (0.0, 0.5),
}


def trace_statistics(traces: Array) -> Array:
    """Per trace and channel: mean, sd, peak value, peak sample, mean distance from the median over
    the first and over the last five samples, mean absolute step (examples x 7 x 6)."""
    away = np.abs(traces - np.median(traces, axis=1, keepdims=True))
    return np.stack([traces.mean(1), traces.std(1), peak_value(traces), peak_sample(traces).astype(float),
                     away[:, :5].mean(1), away[:, -5:].mean(1), np.abs(np.diff(traces, axis=1)).mean(1)], axis=1)


def discrepancy(real: Array, y_real: npt.NDArray[np.str_], sim: Array, y_sim: npt.NDArray[np.str_],
                detected: npt.NDArray[np.bool_]) -> float:
    """Mean over classes, statistics and channels of the capped terms (module docstring);
    `detected` flags the simulated examples whose fault the guard noticed."""
    terms = []
    for c in sorted(set(y_real)):
        r, s = trace_statistics(real[y_real == c]), trace_statistics(sim[y_sim == c])
        wrong = float(np.mean(detected[y_sim == c] == (c == "normal"))) if len(s) else 1.0
        if len(s) == 0:
            terms.append(np.full(r.shape[1:], TERM_CAP))
            continue
        floor = np.array([1.0, 1.0, 1.0, 0.5, 1.0, 1.0, 1.0])[:, None]      # counts, except the peak sample
        sd_r, sd_s = r.std(0) + floor, s.std(0) + floor
        shift = ((s.mean(0) - r.mean(0)) / sd_r) ** 2
        spread = np.log(sd_s / sd_r) ** 2
        terms.append((1.0 - wrong) * np.minimum(shift + spread, TERM_CAP) + wrong * TERM_CAP)
    return float(np.mean(terms))


class Objective:
    """The objective of a calibration, on fixed real files and a fixed simulation seed."""

    def __init__(self, real: dict[str, tuple[Array, npt.NDArray[np.str_]]], examples: int, seed: int) -> None:
        self.real, self.examples, self.seed = real, examples, seed
        self.evaluations = 0

    def __call__(self, cal: calibration.Calibration) -> dict[str, float]:
        self.evaluations += 1
        out = {}
        with calibration.using(cal):
            for problem, (traces, labels) in self.real.items():
                sim = generate(problem, self.examples, self.seed)
                s = np.asarray([e.trace for e in sim], dtype=float)
                y = np.asarray([e.labels["behaviour"] for e in sim], dtype=str)
                out[problem] = discrepancy(traces, labels, s, y, np.asarray([e.detected for e in sim]))
        out["total"] = float(np.mean(list(out.values())))
        return out


def step(cal: calibration.Calibration, rng: np.random.Generator) -> calibration.Calibration:
    """A neighbour: a few parameters multiplied by log-normal factors, kept within BOUNDS (and the
    band's low end below its high end)."""
    values = cal.as_dict()
    for name in rng.choice(sorted(BOUNDS), size=PARAMETERS_PER_STEP, replace=False):
        lo, hi = BOUNDS[str(name)]
        values[str(name)] = float(min(max(values[str(name)] * math.exp(rng.normal(0.0, STEP_SIGMA)), lo), hi))
    if values["band_low"] > values["band_high"]:
        values["band_low"], values["band_high"] = values["band_high"], values["band_low"]
    return cal.with_values(values)


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--evaluations", type=int, default=40, help="candidates tried besides the file's own")
    parser.add_argument("--examples", type=int, default=60, help="simulated examples per problem and candidate")
    parser.add_argument("--seed", type=int, default=101, help="seed of the simulated sets (one for all candidates)")
    parser.add_argument("--search-seed", type=int, default=0)
    parser.add_argument("--data", default=str(DATA))
    parser.add_argument("--real", action="append", default=[], metavar="PROBLEM=PATH")
    parser.add_argument("--out", default=str(calibration.PATH), help="the calibration file to read and rewrite")
    parser.add_argument("--dry-run", action="store_true", help="fit and report, write nothing")
    args = parser.parse_args(argv)
    if args.evaluations < 0 or args.examples < 10:
        parser.error("--evaluations must be >= 0 and --examples >= 10")
    try:
        paths = parse_real(args.real)
    except ValueError as e:
        parser.error(str(e))
    try:
        real = {p: read_real(paths.get(p, Path(args.data) / f"{PROBLEMS[p].uci}.data.txt"), p) for p in FITTED_PROBLEMS}
        start_cal = calibration.load(args.out)
    except (RefusedFile, calibration.CalibrationError) as e:
        print(f"calibrate: {e}", file=sys.stderr)
        return 2
    objective = Objective(real, args.examples, args.seed)
    rng = np.random.default_rng(args.search_seed)
    started = time.perf_counter()
    start_value = objective(start_cal)
    best, best_value = start_cal, start_value
    for _ in range(args.evaluations):
        candidate = step(best, rng)
        value = objective(candidate)
        if value["total"] < best_value["total"]:
            best, best_value = candidate, value
    improved = best_value["total"] < start_value["total"]
    fit = {"method": "seeded (1+1) random search, benchmarks/calibrate.py", "objective": round(best_value["total"], 4),
           "objective_before": round(start_value["total"], 4), "evaluations": objective.evaluations,
           "examples": args.examples, "seed": args.seed, "search_seed": args.search_seed,
           "real_files": {p: Path(paths.get(p, Path(args.data) / f"{PROBLEMS[p].uci}.data.txt")).name
                          for p in FITTED_PROBLEMS}}
    written = improved and not args.dry_run
    if written:
        calibration.save(best, fit, args.out)
    changed = {k: [start_cal.as_dict()[k], v] for k, v in best.as_dict().items() if v != start_cal.as_dict()[k]}
    print(json.dumps({"before": start_value, "after": best_value, "improved": improved, "written": written,
                      "file": args.out, "changed": changed, "evaluations": objective.evaluations,
                      "seconds": round(time.perf_counter() - started, 1)}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
