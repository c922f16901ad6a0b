"""Soak: many supervised assemblies with random faults of every kind (standing obstacles, slips,
missing parts, collisions while carrying, ...), the scripted tutor and one episode store. Counts
supervisor crashes (an exception out of the run), parts unaccounted for at the end of a run (a
part neither in a feeder, a pallet, the gripper, the fixture, the buffer nor the bin, or where the
knowledge base does not have it), and how the runs ended. Prints one JSON object.

    python benchmarks/soak.py --assemblies 1000 [--faults 5] [--seed 1]     # hours on one core
    python benchmarks/soak.py --assemblies 20                               # a few minutes

With `--log FILE` each assembly is appended to FILE as one JSON line as soon as it ends, and a
soak started again with the same log goes on after the last assembly logged (the episode store
then lives in `--store FILE`, by default the log's name with `.sqlite`): a long soak may be
stopped and resumed, or split into seed ranges run side by side and summed with `--summarise
LOG...`.

An assembly that misses a target leaves the episode store as it was before that assembly beside
the log (`LOG.seedN.sqlite`, named in its record as `store_before`): a copy of it and `--assemblies 1
--seed N --store COPY` replays that assembly exactly.

Targets: 0 crashes, 0 parts unaccounted for, every run that did not complete a safe stop; the
exit status is 1 when one is missed (CI runs 20 assemblies beside the tests).
"""
from __future__ import annotations

import argparse
import json
import pathlib
import sqlite3
import sys
import time
import traceback

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from recovery_ebl.campaign import supervised_run  # noqa: E402
from recovery_ebl.faults import EVERY_FAULT  # noqa: E402
from recovery_ebl.store import EpisodeStore  # noqa: E402

KB = ROOT / "examples" / "cranfield" / "cranfield.golog"


def soak_one(seed: int, faults: int, store: EpisodeStore) -> dict:
    """One supervised assembly, as the record the soak logs."""
    start = time.perf_counter()
    try:
        run = supervised_run(KB, seed, faults, store, EVERY_FAULT)
    except Exception as error:  # what the soak counts: any crash of the supervisor
        return {"seed": seed, "end": "crash", "error": f"{type(error).__name__}: {error}",
                "where": traceback.format_exc().splitlines()[-3:],
                "seconds": round(time.perf_counter() - start, 1)}
    end = "completed" if run.report.completed else "safe_stop" if run.report.safe_stop else "stopped"
    record = {"seed": seed, "end": end, "faults": len(run.injected), "parts_unaccounted": run.parts,
              "seconds": round(time.perf_counter() - start, 1)}
    if end != "completed":     # what the supervisor could not recover: the last recovery that gave up
        last = next((r for r in reversed(run.recoveries) if r.by == "none"), None)
        record["gave_up"] = {"operation": last.operation, "failure": last.failure, "note": last.note} \
            if last is not None else None
    return record


def summarise(records: list[dict], **header) -> dict:
    """The soak's figures from its assemblies' records."""
    crashes = [r for r in records if r["end"] == "crash"]
    unaccounted = [{"seed": r["seed"], "parts": r["parts_unaccounted"]} for r in records
                   if r.get("parts_unaccounted")]
    return {**header, "assemblies": len(records), "crashes": len(crashes),
            "completed": sum(r["end"] == "completed" for r in records),
            "safe_stops": sum(r["end"] == "safe_stop" for r in records),
            "stopped_without_safe_stop": [r["seed"] for r in records if r["end"] == "stopped"],
            "runs_with_parts_unaccounted": len(unaccounted), "unaccounted": unaccounted[:10],
            "crash_examples": crashes[:5],
            "seconds_per_assembly": round(sum(r["seconds"] for r in records) / max(1, len(records)), 1)}


def met(summary: dict) -> bool:
    """Whether a soak met its targets."""
    return summary["crashes"] == 0 and summary["runs_with_parts_unaccounted"] == 0 and \
        not summary["stopped_without_safe_stop"]


def _read_log(path: pathlib.Path) -> list[dict]:
    records, lines = [], path.read_text().splitlines()
    for number, line in enumerate(lines, 1):
        if not line.strip():
            continue
        try:
            records.append(json.loads(line))
        except json.JSONDecodeError as error:
            if number == len(lines):
                break       # the last line of a soak killed while writing it: that assembly runs again
            raise SystemExit(f"{path}:{number}: not a soak record ({error.msg})") from None
    return records


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.partition("\n")[0])
    parser.add_argument("--assemblies", type=int, default=20)
    parser.add_argument("--faults", type=int, default=5)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--log", type=pathlib.Path, help="append each assembly as a JSON line; resume from it")
    parser.add_argument("--store", type=pathlib.Path, help="the episode store's file (default: beside the log)")
    parser.add_argument("--summarise", type=pathlib.Path, nargs="+", metavar="LOG",
                        help="only sum up the logs of soaks run before")
    args = parser.parse_args(argv)
    if args.summarise:
        records = [r for log in args.summarise for r in _read_log(log)]
        summary = summarise(records, logs=[str(p) for p in args.summarise])
        print(json.dumps(summary))
        return 0 if met(summary) else 1
    records = _read_log(args.log) if args.log and args.log.exists() else []
    store_path = args.store or (args.log.with_suffix(".sqlite") if args.log else ":memory:")
    store = EpisodeStore(store_path)
    done = {r["seed"] for r in records}
    log = args.log.open("a") if args.log else None
    try:
        for i in range(args.assemblies):
            seed = args.seed + i
            if seed in done:
                continue
            before = sqlite3.connect(":memory:")
            store.db.backup(before)           # what the assembly starts from, kept if it misses a target
            record = soak_one(seed, args.faults, store)
            record["episodes_before"] = before.execute("SELECT count(*) FROM episodes").fetchone()[0]
            if record["end"] in ("crash", "stopped") or record.get("parts_unaccounted"):
                snapshot = (args.log or pathlib.Path("soak.jsonl")).with_suffix(f".seed{seed}.sqlite")
                kept = sqlite3.connect(snapshot)
                before.backup(kept)
                kept.close()
                record["store_before"] = str(snapshot)
            before.close()
            records.append(record)
            if log:
                log.write(json.dumps(record) + "\n")
                log.flush()
            print(f"assembly {i + 1}/{args.assemblies} (seed {seed}): {record['end'].replace('_', ' ')}"
                  + (f", {record['error']}" if record["end"] == "crash" else
                     f", {record['faults']} faults, {len(record['parts_unaccounted'])} parts unaccounted"),
                  file=sys.stderr, flush=True)
    finally:
        if log:
            log.close()
    summary = summarise(records, faults_per_assembly=args.faults, seed=args.seed, episodes=len(store))
    print(json.dumps(summary))
    return 0 if met(summary) else 1


if __name__ == "__main__":
    sys.exit(main())
