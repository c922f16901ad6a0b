"""Soak: many supervised assemblies with random faults of every kind (standing obstacles, slips,
missing parts, collisions while carrying, ...), the scripted tutor and one episode store. Counts
supervisor crashes (an exception out of the run), parts unaccounted for at the end of a run (a
part neither in a feeder, a pallet, the gripper, the fixture, the buffer nor the bin, or where the
knowledge base does not have it), and how the runs ended. Prints one JSON object.

    python benchmarks/soak.py --assemblies 1000 [--faults 5] [--seed 1]     # may take an hour
    python benchmarks/soak.py --assemblies 20                               # what CI runs

Targets: 0 crashes, 0 parts unaccounted for, every run that did not complete a safe stop.
"""
from __future__ import annotations

import argparse
import json
import pathlib
import sys
import time
import traceback

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from recovery_ebl.campaign import supervised_run  # noqa: E402
from recovery_ebl.faults import EVERY_FAULT  # noqa: E402
from recovery_ebl.store import EpisodeStore  # noqa: E402

KB = ROOT / "examples" / "cranfield" / "cranfield.golog"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.partition("\n")[0])
    parser.add_argument("--assemblies", type=int, default=20)
    parser.add_argument("--faults", type=int, default=5)
    parser.add_argument("--seed", type=int, default=1)
    args = parser.parse_args(argv)
    start = time.perf_counter()
    store = EpisodeStore()
    crashes, unaccounted, completed, safe, unsafe = [], [], 0, 0, []
    for i in range(args.assemblies):
        seed = args.seed + i
        try:
            run = supervised_run(KB, seed, args.faults, store, EVERY_FAULT)
        except Exception as error:  # what the soak counts: any crash of the supervisor
            crashes.append({"seed": seed, "error": f"{type(error).__name__}: {error}",
                            "where": traceback.format_exc().splitlines()[-3:]})
            continue
        if run.parts:
            unaccounted.append({"seed": seed, "parts": run.parts})
        if run.report.completed:
            completed += 1
        elif run.report.safe_stop:
            safe += 1
        else:
            unsafe.append(seed)
        print(f"assembly {i + 1}/{args.assemblies}: {'completed' if run.report.completed else 'safe stop' if run.report.safe_stop else 'STOPPED'}"
              f", {len(run.injected)} faults, {len(run.parts)} parts unaccounted", file=sys.stderr, flush=True)
    print(json.dumps({"assemblies": args.assemblies, "faults_per_assembly": args.faults, "seed": args.seed,
                      "crashes": len(crashes), "completed": completed, "safe_stops": safe,
                      "stopped_without_safe_stop": unsafe, "runs_with_parts_unaccounted": len(unaccounted),
                      "unaccounted": unaccounted[:10], "crash_examples": crashes[:5],
                      "episodes": len(store), "seconds": round(time.perf_counter() - start, 1)}))
    return 0 if not crashes else 1


if __name__ == "__main__":
    sys.exit(main())
