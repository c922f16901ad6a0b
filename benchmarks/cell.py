"""Speed of the simulated cell: simulated seconds per wall (and CPU) second running elementary
operations with the force/torque sensor at its nominal rate, and seconds to generate 100-example
datasets. Prints one JSON object.

    python benchmarks/cell.py [--examples 100] [--repeat 3]
"""
from __future__ import annotations

import argparse
import json
import pathlib
import sys
import tempfile
import time

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1]))

from cell.dataset import PROBLEMS, SCENE_FEED, SCENE_PALLET, generate, write  # noqa: E402
from cell.server import OperationalServer  # noqa: E402


def operations(repeat: int) -> dict:
    """A pick-and-place cycle (approach, grasp, depart, transfer, approach, ungrasp, depart) repeated."""
    best = None
    for _ in range(repeat):
        s = OperationalServer(seed=1)
        s.stage(tool="gp_1", pallet=SCENE_PALLET, feed=SCENE_FEED)
        t_sim = s.world.t
        wall, cpu = time.perf_counter(), time.process_time()
        ops = 0
        for i in range(4):
            here, there = ("feeder_sp", "fix_1") if i % 2 == 0 else ("fix_1", "feeder_sp")
            for r in (s.approach(here), s.grasp(), s.depart(), s.transfer(there), s.approach(there),
                      s.ungrasp(), s.depart()):
                assert r.status == "done", (r.operation, r.reason)
                ops += 1
        wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
        simulated = s.world.t - t_sim
        run = {"operations": ops, "simulated_s": round(simulated, 3), "wall_s": round(wall, 3),
               "cpu_s": round(cpu, 3), "samples": s.monitor.count,
               "realtime_factor_wall": round(simulated / wall, 1),
               "realtime_factor_cpu": round(simulated / cpu, 1)}
        if best is None or run["realtime_factor_cpu"] > best["realtime_factor_cpu"]:
            best = run
    best["sensor_rate_hz"] = round(s.layout.sensor.rate_hz, 3)
    best["physics_step_ms"] = round(s.world.dt * 1000, 2)
    return best


def datasets(n: int) -> dict:
    out = {}
    with tempfile.TemporaryDirectory() as tmp:
        for p in sorted(PROBLEMS):
            wall, cpu = time.perf_counter(), time.process_time()
            examples = generate(p, n, seed=1)
            write(examples, pathlib.Path(tmp) / f"{p}.data.txt", attributes=True)
            wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
            simulated = sum(e.simulated for e in examples)
            out[p] = {"examples": n, "wall_s": round(wall, 2), "cpu_s": round(cpu, 2),
                      "simulated_s": round(simulated, 1), "realtime_factor_cpu": round(simulated / cpu, 1)}
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--examples", type=int, default=100)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    result = {"benchmark": "cell", "operations": operations(args.repeat), "datasets": datasets(args.examples),
              "target_realtime_factor": 100}
    print(json.dumps(result))
    return 0


if __name__ == "__main__":
    sys.exit(main())
