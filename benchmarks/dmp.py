"""DMPs side by side: ours (`cell.dmp`), movement_primitives and pydmps on the same demonstrations.

Each demonstration is known in closed form: a minimum-jerk move from start to goal plus a bump
that starts and ends at rest, y(t; g) = x0 + (g - x0) mj(t) + bump(t), sampled at 200 points over
one second, in 2-D and 4-D (seeded). Measured per library, with 50 basis functions each:

- reproduction: RMSE of the rollout against the demonstration, over the range of each degree of
  freedom (the worst one), at the times each library reports;
- goal change: RMSE against the same family with a new goal, y(t; g'), over the range;
- fit time: the median over demonstrations of the best of 7 fits, in ms.

    python benchmarks/dmp.py [--demonstrations 10] [--seed 1] [--basis 50]

Prints one JSON object; a library that is not installed is reported as missing (pip install
movement_primitives pytransform3d pydmps). Targets (issue 13): reproduction below 1e-4 of the range,
fit under 10 ms.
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

from cell.dmp import DMP  # noqa: E402

SAMPLES, DURATION = 200, 1.0


class Family:
    """One demonstration's family: the same bump, any goal."""

    def __init__(self, rng: np.random.Generator, dofs: int):
        self.start = rng.uniform(-0.3, 0.3, dofs)
        self.goal = self.start + rng.uniform(-0.4, 0.4, dofs)
        self.amplitude = rng.uniform(0.05, 0.3, dofs)
        self.frequency = rng.uniform(0.5, 3.0, dofs)
        self.phase = rng.uniform(0, 2 * np.pi, dofs)

    def at(self, t: np.ndarray, goal=None) -> np.ndarray:
        goal = self.goal if goal is None else goal
        u = (np.asarray(t) / DURATION)[:, None]
        minimum_jerk = 10 * u ** 3 - 15 * u ** 4 + 6 * u ** 5
        bump = 16 * (u * (1 - u)) ** 2 * self.amplitude * np.sin(2 * np.pi * self.frequency * u + self.phase)
        return self.start + (goal - self.start) * minimum_jerk + bump


def ours(demo, dt, new_goal, basis):
    dmp = DMP(n_basis=basis)
    seconds = _timed(lambda: dmp.fit(demo, dt))
    times = np.arange(len(demo)) * dt
    return seconds, (times, dmp.rollout()), (times, dmp.rollout(goal=new_goal))


def movement_primitives(demo, dt, new_goal, basis, int_dt=None, step_function="rk4-cython"):
    from movement_primitives.dmp import DMP as MPDMP
    times = np.arange(len(demo)) * dt
    options = {} if int_dt is None else {"int_dt": int_dt}

    def fit():
        dmp = MPDMP(n_dims=demo.shape[1], execution_time=times[-1], dt=dt, n_weights_per_dim=basis, **options)
        dmp.imitate(times, demo)
        return dmp
    seconds = _timed(fit)
    dmp = fit()
    dmp.configure(start_y=demo[0], goal_y=demo[-1])
    reproduced = dmp.open_loop(step_function=step_function)
    dmp.configure(start_y=demo[0], goal_y=new_goal)
    return seconds, reproduced, dmp.open_loop(step_function=step_function)


def pydmps(demo, dt, new_goal, basis):
    from pydmps.dmp_discrete import DMPs_discrete

    def fit():
        dmp = DMPs_discrete(n_dmps=demo.shape[1], n_bfs=basis, dt=dt)
        dmp.imitate_path(y_des=demo.T)
        return dmp
    seconds = _timed(fit)
    dmp = fit()
    times = (np.arange(dmp.timesteps) + 1) * dmp.dt     # pydmps reports the state after each step
    reproduced = (times, dmp.rollout()[0])
    dmp.goal = np.asarray(new_goal, dtype=float)
    return seconds, reproduced, (times, dmp.rollout()[0])


LIBRARIES = {"ours (cell.dmp)": ours,
             "movement_primitives": movement_primitives,
             # its Runge-Kutta step ignores int_dt; its Euler step takes it
             "movement_primitives, Euler at dt/10":
                 lambda demo, dt, goal, basis: movement_primitives(demo, dt, goal, basis, int_dt=dt / 10,
                                                                   step_function="euler-cython"),
             "pydmps": pydmps}


def _timed(fit, repeats: int = 7) -> float:
    """The best of `repeats` fits (the least disturbed by whatever else the machine runs)."""
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fit()
        times.append(time.perf_counter() - start)
    return min(times)


def _error(family: Family, result, goal=None) -> float:
    """Worst degree of freedom's RMSE over its range, at the times given (up to the duration)."""
    times, positions = result
    keep = np.asarray(times) <= DURATION + 1e-9
    truth = family.at(np.asarray(times)[keep], goal)
    span = np.ptp(family.at(np.linspace(0, DURATION, SAMPLES), goal), axis=0)
    rmse = np.sqrt(((np.asarray(positions)[keep] - truth) ** 2).mean(axis=0))
    return float((rmse / span).max())


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.partition("\n")[0])
    parser.add_argument("--demonstrations", type=int, default=10)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--basis", type=int, default=50)
    args = parser.parse_args(argv)
    rng = np.random.default_rng(args.seed)
    times = np.linspace(0, DURATION, SAMPLES)
    dt = times[1]
    report = {"demonstrations": args.demonstrations, "samples": SAMPLES, "basis_functions": args.basis,
              "seed": args.seed, "libraries": {}}
    for dofs in (2, 4):
        families = [Family(rng, dofs) for _ in range(args.demonstrations)]
        goals = [f.goal + rng.uniform(-0.2, 0.2, dofs) for f in families]
        for name, library in LIBRARIES.items():
            try:
                runs = [library(f.at(times), dt, g, args.basis) for f, g in zip(families, goals)]
            except ImportError as missing:
                report["libraries"][name] = {"missing": str(missing)}
                continue
            row = report["libraries"].setdefault(name, {})
            row[f"{dofs}-D"] = {
                "reproduction_rmse_over_range": {
                    "median": statistics.median(_error(f, r[1]) for f, r in zip(families, runs)),
                    "worst": max(_error(f, r[1]) for f, r in zip(families, runs))},
                "goal_change_rmse_over_range": {
                    "median": statistics.median(_error(f, r[2], g) for f, r, g in zip(families, runs, goals)),
                    "worst": max(_error(f, r[2], g) for f, r, g in zip(families, runs, goals))},
                "fit_ms": round(statistics.median(r[0] for r in runs) * 1000, 3)}   # median of the bests
    print(json.dumps(report, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
