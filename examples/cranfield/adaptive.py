"""Supervised Cranfield assemblies with seed 002's anomalies, recovered at the motion level first.

    python examples/cranfield/adaptive.py --runs 20 --faults 5 --seed 1             # a campaign
    python examples/cranfield/adaptive.py --runs 20 --faults 5 --plot adaptive.png --json
    python examples/cranfield/adaptive.py --faults 3 --tutor prompt                 # you demonstrate

Each run plans and executes the assembly with --faults anomalies provoked at random places: a
person's push while the arm moves (also during a recovery motion), a finger on something beside
the part at a pick, the held part slipping, the part to pick taken away. An anomaly inside a motion
(stopped by its guards, or with --detect hmm also by its node's HMM watching the signals) is
classified (the classifier `python -m recovery_ebl train-adaptive` learned) and keyed by its
node, its type and the part's shape; the first time a key is met the tutor demonstrates a recovery
motion (the scripted tutor, or you at the prompt with --tutor prompt), which becomes an adaptive
node (a DMP); later anomalies of the key run the adaptive node instead, from wherever the arm is,
to a goal placed relative to the failed node's. What the motion level cannot recover (no motion for
it, a part gone) goes on to the task-level recovery (episodes, replanning, the task tutor). The
adaptive nodes are kept from run to run (--adaptations FILE keeps them across campaigns too).

Prints a line per run and the campaign's figures, or one JSON object with --json. Exit status 0
when every run completed, 1 when one did not, 2 for a usage error.
"""
from __future__ import annotations

import argparse
import json
import sys
from collections import defaultdict
from pathlib import Path

from cell.arguments import number
from cell.errors import CellError
from cell.render import PICTURE_SUFFIXES, draw_series
from golog.errors import GologError
from planner.errors import PlannerError
from recovery_ebl.adaptive import AdaptiveSetup, PromptDemonstrator, ScriptedDemonstrator
from recovery_ebl.campaign import motion_summary, supervised_run
from recovery_ebl.errors import SupervisorError
from recovery_ebl.faults import ADAPTIVE_FAULTS
from recovery_ebl.store import EpisodeStore

KB_FILE = Path(__file__).resolve().parent / "cranfield.golog"
TRAINING = Path(__file__).resolve().parent / "adaptive"


def build_parser() -> argparse.ArgumentParser:
    first, _, rest = __doc__.partition("\n")
    parser = argparse.ArgumentParser(description=first, formatter_class=argparse.RawDescriptionHelpFormatter,
                                     epilog=rest)
    parser.add_argument("--faults", type=number(int, 0), default=5, help="anomalies to provoke in each run (default 5)")
    parser.add_argument("--runs", type=number(int, 1), default=1, help="runs, with seeds SEED, SEED+1, ...")
    parser.add_argument("--seed", type=number(int, 0), default=1, help="seed of the first run (default 1)")
    parser.add_argument("--tutor", choices=("scripted", "prompt"), default="scripted",
                        help="who demonstrates recoveries (default: the scripted tutor)")
    parser.add_argument("--adaptations", metavar="FILE", help="keep the adaptive nodes in FILE (JSON), read at the "
                                                              "start and written after each run")
    parser.add_argument("--training", default=str(TRAINING), help="the anomaly classifier's training directory")
    parser.add_argument("--detect", choices=("guards", "hmm"), default="guards",
                        help="what stops an anomalous motion: its guards, or also each node's HMM watching its "
                             "signals online (TRAINING/detectors.json, python -m recovery_ebl train-detectors)")
    parser.add_argument("--plot", metavar="FILE", help="with --runs: demonstrations and recoveries per run (.png/.svg)")
    parser.add_argument("--kb", default=str(KB_FILE), help="the knowledge base to load")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.plot:
        if args.runs < 2:
            parser.error("--plot draws a campaign: use it with --runs 2 or more")
        if Path(args.plot).suffix.lower() not in PICTURE_SUFFIXES:
            parser.error(f"--plot {args.plot}: use a {' or '.join(PICTURE_SUFFIXES)} file name")
    demonstrator = PromptDemonstrator() if args.tutor == "prompt" else ScriptedDemonstrator()
    runs = []
    try:
        setup = AdaptiveSetup.from_files(args.training, args.adaptations, demonstrator,
                                         Path(args.training) / "detectors.json" if args.detect == "hmm" else None)
        store = EpisodeStore()
        for number_ in range(args.runs):
            run = supervised_run(args.kb, args.seed + number_, args.faults, store, ADAPTIVE_FAULTS, adaptive=setup)
            runs.append(run)
            if args.adaptations:
                setup.adaptations.save(args.adaptations)
            if not args.json:
                print(_line(number_ + 1, args.runs, run, len(setup.adaptations)), flush=True)
    except (GologError, PlannerError, CellError, SupervisorError) as error:
        print(json.dumps({"error": str(error)}) if args.json else f"error: {error}", file=sys.stderr)
        return 1
    except OSError as error:
        print(f"error: {error.filename}: {error.strerror}", file=sys.stderr)
        return 1
    summary = campaign(runs, setup)
    if args.plot:
        summary["plot"] = draw(runs, args.plot)
    if args.json:
        print(json.dumps(summary))
    else:
        print_summary(summary)
    return 0 if all(r.report.completed for r in runs) else 1


def _line(number_: int, total: int, run, nodes: int) -> str:
    m = motion_summary(run.motion_events)
    by = m["recovered_by"]
    end = "completed" if run.report.completed else "safe stop" if run.report.safe_stop is not None else "stopped"
    return (f"run {number_}/{total} (seed {run.report.seed}): {end}; {len(run.injected)} anomalies provoked, "
            f"{m['anomalies']} met in motions ({m['during_recoveries']} during recoveries), "
            f"{m['classified_correctly']}/{m['with_truth']} classified right; by adaptive node {by['adaptive_node']}, "
            f"demonstration {by['demonstration']}, nested {by['nested_recovery']}, task level {by['task_level']}; "
            f"{nodes} adaptive nodes; {run.seconds:.1f} s")


def reuse(runs) -> dict:
    """After a key's first demonstration, how many of its later anomalies the adaptive node recovered
    (alone or with a nested recovery) without the tutor; keys the tutor had no motion for apart, and
    apart the anomalies met again where the key's node had already not recovered one (the task level
    retrying the same pick with the same object in the way: the node is not run there again)."""
    seen: dict[tuple, str] = {}
    later = defaultdict(lambda: [0, 0])
    again = 0
    for run in runs:
        for event in run.motion_events:
            key = tuple(event.key)
            if event.again:
                again += 1
            elif key in seen and seen[key] == "demonstration":
                later[key][0] += 1
                later[key][1] += event.recovered_by in ("adaptive_node", "nested_recovery")
            seen.setdefault(key, event.recovered_by)
    total = sum(n for n, _ in later.values())
    recovered = sum(k for _, k in later.values())
    return {"later_anomalies": total, "recovered_without_tutor": recovered, "met_again_where_it_failed": again,
            "share": round(recovered / total, 3) if total else None,
            "per_key": {f"{k[0]}/{k[1]}/{k[2]}": {"later": n, "recovered": r} for k, (n, r) in sorted(later.items())},
            "keys_left_to_task_level": sorted(f"{k[0]}/{k[1]}/{k[2]}" for k, v in seen.items() if v == "task_level")}


def campaign(runs, setup) -> dict:
    rows = []
    for run in runs:
        m = motion_summary(run.motion_events)
        rows.append({"seed": run.report.seed, "completed": run.report.completed,
                     "safe_stop": run.report.safe_stop is not None, "anomalies_provoked": len(run.injected),
                     **{k: m[k] for k in ("anomalies", "classified_correctly", "with_truth", "during_recoveries",
                                          "recovered_by", "demonstrations")},
                     "task_level_recoveries": run.recovered_by(),
                     "task_tutor_calls": run.tutor_calls, "parts_unaccounted": run.parts,
                     "seconds": round(run.seconds, 2), "events": m["events"]})
    keys = ("anomalies", "classified_correctly", "with_truth", "during_recoveries", "demonstrations",
            "task_tutor_calls")
    return {"runs_completed": sum(r["completed"] for r in rows), "runs": len(rows),
            "safe_stops": sum(r["safe_stop"] for r in rows), **{k: sum(r[k] for r in rows) for k in keys},
            "recovered_by": {k: sum(r["recovered_by"][k] for r in rows) for k in rows[0]["recovered_by"]},
            "adaptive_nodes": len(setup.adaptations), "reuse": reuse(runs),
            "parts_unaccounted": sum(len(r["parts_unaccounted"]) for r in rows), "per_run": rows}


def print_summary(summary: dict) -> None:
    by, reuse_ = summary["recovered_by"], summary["reuse"]
    print(f"{summary['runs_completed']} of {summary['runs']} runs completed ({summary['safe_stops']} safe stops); "
          f"{summary['anomalies']} anomalies met in motions, {summary['during_recoveries']} of them during recoveries, "
          f"{summary['classified_correctly']} of {summary['with_truth']} classified right")
    print(f"recovered at the motion level: by an adaptive node {by['adaptive_node']}, by a demonstration "
          f"{by['demonstration']}, with a nested recovery {by['nested_recovery']}; left to the task level "
          f"{by['task_level']}; {summary['demonstrations']} demonstrations, {summary['adaptive_nodes']} adaptive nodes")
    if reuse_["later_anomalies"]:
        print(f"after a key's demonstration, {reuse_['recovered_without_tutor']} of its {reuse_['later_anomalies']} "
              f"later anomalies recovered without the tutor ({100 * reuse_['share']:.0f}%)")
    if reuse_["keys_left_to_task_level"]:
        print("keys without a motion recovery (the task level takes them): "
              + ", ".join(reuse_["keys_left_to_task_level"]))
    if "plot" in summary:
        print(f"wrote {summary['plot']['file']}")


def draw(runs, out: str) -> dict:
    """Cumulative over the campaign: anomalies met, demonstrations asked, recoveries without the
    tutor (the learning shows as the last pulling away from the second); per run: by kind."""
    rows = [motion_summary(r.motion_events) for r in runs]

    def cumulative(values):
        total, out_ = 0, []
        for v in values:
            total += v
            out_.append(total)
        return out_
    learning = {"anomalies met": cumulative(r["anomalies"] for r in rows),
                "demonstrations": cumulative(r["demonstrations"] for r in rows),
                "recovered by an adaptive node": cumulative(r["recovered_by"]["adaptive_node"] +
                                                            r["recovered_by"]["nested_recovery"] for r in rows)}
    kinds = {f"by {k.replace('_', ' ')}": [r["recovered_by"][k] for r in rows] for k in rows[0]["recovered_by"]}
    return draw_series(out, [("so far", learning), ("in the run", kinds)],
                       "run", f"Motion-level recovery over {len(rows)} runs")


if __name__ == "__main__":
    sys.exit(main())
