"""Autonomy over a campaign: supervised assemblies with faults provoked at random places of the
plan, one episode store kept from run to run; the share of detected faults that needed the tutor,
run by run, and the wall time of an assembly with its faults. Prints one JSON object.

    python benchmarks/autonomy.py [--runs 20] [--faults 5] [--seed 1] [--menu recoverable|every] [--no-assume]

Targets (issue "The supervisor recovers and learns"): tutor calls per fault falling to under 10%
by run 20; one supervised assembly with 5 faults under 20 s of wall time on 2 cores. Also the
in-loop accuracy of SKIL, Q* and 1-NN side by side on the faults the campaign met.
"""
from __future__ import annotations

import argparse
import json
import pathlib
import sys

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from golog.kb import KnowledgeBase  # noqa: E402
from recovery_ebl.campaign import campaign_summary, supervised_run  # noqa: E402
from recovery_ebl.classification import LEARNERS, LearnedDiagnosis  # noqa: E402
from recovery_ebl.faults import EVERY_FAULT, RECOVERABLE  # noqa: E402
from recovery_ebl.store import EpisodeStore  # noqa: E402

KB = ROOT / "examples" / "cranfield" / "cranfield.golog"
TUTOR_TARGET = 0.10
SECONDS_TARGET = 20.0


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.partition("\n")[0])
    parser.add_argument("--runs", type=int, default=20)
    parser.add_argument("--faults", type=int, default=5)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--menu", choices=("recoverable", "every"), default="recoverable")
    parser.add_argument("--no-assume", action="store_true",
                        help="replan only from a state identified uniquely, else ask the tutor (as the original did)")
    args = parser.parse_args(argv)
    store = EpisodeStore()
    menu = RECOVERABLE if args.menu == "recoverable" else EVERY_FAULT
    runs = []
    for i in range(args.runs):
        runs.append(supervised_run(KB, args.seed + i, args.faults, store, menu, assume=not args.no_assume))
        row = runs[-1].summary()
        print(f"run {i + 1}: {row['tutor_calls']} tutor calls for {row['detected']} detected faults, "
              f"{row['recovered_by']}, {'completed' if row['completed'] else 'safe stop'}, {row['seconds']:.1f} s",
              file=sys.stderr, flush=True)
    summary = campaign_summary(runs)
    rows = summary["runs"]
    share = [round(r["tutor_calls"] / max(r["detected"], 1), 3) for r in rows]
    last = rows[-5:]
    last_share = sum(r["tutor_calls"] for r in last) / max(sum(r["detected"] for r in last), 1)
    seconds = sorted(r["seconds"] for r in rows)
    print(json.dumps({
        "in_loop_accuracy": in_loop_accuracy([m for run in runs for m in run.met]),
        "runs": args.runs, "faults_per_run": args.faults, "seed": args.seed, "menu": args.menu,
        "assume": not args.no_assume,
        "tutor_calls_per_fault": share, "tutor_share_last_5_runs": round(last_share, 3),
        "tutor_target": TUTOR_TARGET, "tutor_target_met": last_share < TUTOR_TARGET,
        "recovered_by": summary["recovered_by"], "episodes_learned": summary["episodes_learned"],
        "runs_completed": summary["runs_completed"], "safe_stops": summary["safe_stops"],
        "parts_unaccounted": summary["parts_unaccounted"], "faults": summary["faults_injected"],
        "detected": summary["detected"], "diagnosed_correctly": summary["diagnosed_correctly"],
        "assembly_seconds": {"median": seconds[len(seconds) // 2], "max": seconds[-1]},
        "seconds_target": SECONDS_TARGET, "seconds_target_met": seconds[-1] < SECONDS_TARGET,
        "store": {"episodes": len(store), "uses": sum(e.uses for e in store.all()),
                  "successes": sum(e.successes for e in store.all())}}))
    return 0


def in_loop_accuracy(met) -> dict:
    """% of the faults met in the campaign (detected at the operation they were provoked in, a full
    15-sample window) whose class each learner names, trained on the knowledge base's training
    files, by problem: {problem: {"faults": n, learner: %}}."""
    kb = KnowledgeBase()
    kb.load(KB)
    learned = {name: LearnedDiagnosis.from_kb(kb, KB, name) for name in LEARNERS}
    out = {}
    for problem in sorted({p for p, _, _ in met}):
        cases = [(trace, label) for p, trace, label in met if p == problem and len(trace) == 15]
        row = {"faults": len(cases)}
        for name, diagnoser in learned.items():
            if problem in diagnoser and cases:
                right = sum((diagnoser.classify(problem, trace) or {}).get("behaviour") == label for trace, label in cases)
                row[name] = round(100.0 * right / len(cases), 1)
        out[problem] = row
    return out


if __name__ == "__main__":
    sys.exit(main())
