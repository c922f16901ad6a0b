"""Command line of the supervisor: python -m recovery_ebl layout | train | train-diagnosis | train-adaptive | episodes.

    python -m recovery_ebl layout [--check]          # cell/layouts/cranfield.json from the knowledge base
    python -m recovery_ebl train --runs 20 --seed 1000 [--json]   # monitoring profiles
    python -m recovery_ebl train-diagnosis --runs 40 --seed 2000 --faults 8 [--json]   # failure classifiers
    python -m recovery_ebl train-adaptive --per-class 40 --seed 1 [--json]   # anomaly classifier (motions)
    python -m recovery_ebl train-detectors --runs 6 --seed 1000 [--json]    # each motion node's HMM
    python -m recovery_ebl episodes list|show ID|forget ID --store FILE [--json]       # the episode store

Exit status 0 on success, 1 when the job failed (a knowledge base that does not load or describes
an impossible cell, a stale layout with --check, a training run that did not succeed), 2 for a
usage error.
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

from cell.arguments import number
from cell.errors import CellError
from golog.errors import GologError
from golog.files import write_atomically
from planner.errors import PlannerError

from .errors import SupervisorError
from .monitoring import DEFAULT_K, DEFAULT_MIN_WIDTH

if TYPE_CHECKING:
    from cell.server import OperationalServer

ROOT = Path(__file__).resolve().parents[1]
KB = ROOT / "examples" / "cranfield" / "cranfield.golog"
LAYOUT = ROOT / "cell" / "layouts" / "cranfield.json"
PROFILES = ROOT / "examples" / "cranfield" / "monitoring.golog"
ADAPTIVE = ROOT / "examples" / "cranfield" / "adaptive"


def _layout(args: argparse.Namespace) -> int:
    from golog.kb import KnowledgeBase

    from .world_model import cell_layout, layout_text
    kb = KnowledgeBase()
    kb.load(args.kb)
    cell_layout(kb, str(args.kb))        # refuse an impossible cell before writing anything
    text = layout_text(kb)
    if args.check:
        current = Path(args.out).read_text() if Path(args.out).exists() else ""
        if current != text:
            print(f"{args.out} is not the layout of {args.kb}: run python -m recovery_ebl layout", file=sys.stderr)
            return 1
        print(f"{args.out} is the layout of {args.kb}")
        return 0
    write_atomically(args.out, text)
    print(f"wrote {args.out}")
    return 0


def _train(args: argparse.Namespace) -> int:
    from .training import train_profiles, write_profiles
    start = time.perf_counter()

    def progress(seed: int, cell: OperationalServer) -> None:
        if not args.json:
            print(f"  run with seed {seed}: {cell.world.t:.1f} s simulated", flush=True)

    profiles = train_profiles(args.kb, args.runs, args.seed, args.k, args.min_width, progress)
    write_profiles(profiles, args.out, args.runs, args.seed, args.k, args.min_width)
    report = {"profiles": len(profiles), "runs": args.runs, "seed": args.seed, "k": args.k,
              "min_width": args.min_width, "file": str(args.out), "seconds": round(time.perf_counter() - start, 2)}
    if args.json:
        print(json.dumps(report))
    else:
        print(f"{len(profiles)} monitoring profiles from {args.runs} nominal runs in {report['seconds']} s; "
              f"wrote {args.out}")
    return 0


def _train_diagnosis(args: argparse.Namespace) -> int:
    from golog.kb import KnowledgeBase

    from .classification import accuracy_table
    from .training import collect_failures, write_diagnosis
    from .world_model import cell_digest
    start = time.perf_counter()

    def progress(seed: int, provoked: int, total: int) -> None:
        if not args.json:
            print(f"  run with seed {seed}: {provoked} faults provoked, {total} examples so far", flush=True)

    examples, counts = collect_failures(args.kb, args.runs, args.seed, args.faults, on_run=progress)
    kb = KnowledgeBase()
    kb.load(args.kb)
    out = write_diagnosis(examples, args.kb, args.runs, args.seed, args.faults, cell_digest(kb))
    table = accuracy_table(examples)
    report = {"examples": {p: len(e.traces) for p, e in examples.items()}, **counts,
              "leave_one_out": table, "file": str(out), "seconds": round(time.perf_counter() - start, 2)}
    if args.json:
        print(json.dumps(report))
        return 0
    print(f"{counts['detected']} of {counts['provoked']} provoked faults detected at their operation; wrote {out}")
    print("leave-one-out accuracy on the training traces (%: behaviour; _all: every attribute right)")
    columns = sorted({c for row in table.values() for c in row})
    print(f"  {'problem':18} {'examples':>8} " + " ".join(f"{c:>9}" for c in columns))
    for problem, row in table.items():
        print(f"  {problem:18} {len(examples[problem].traces):>8} " + " ".join(f"{row.get(c, ''):>9}" for c in columns))
    return 0


def _train_adaptive(args: argparse.Namespace) -> int:
    from .adaptive import leave_one_out_accuracy, training_windows, write_training
    start = time.perf_counter()

    def progress(anomaly: str, made: int) -> None:
        if not args.json and made and made % 10 == 0:
            print(f"  {anomaly}: {made} windows", flush=True)

    windows, labels, groups = training_windows(args.per_class, args.seed, on_example=progress)
    Path(args.out).mkdir(parents=True, exist_ok=True)
    files = write_training(args.out, windows, labels, groups)
    table = leave_one_out_accuracy(windows, labels, groups)
    report = {"windows": len(labels), "per_class": args.per_class, "seed": args.seed, "files": [str(f) for f in files],
              "leave_one_out": table, "seconds": round(time.perf_counter() - start, 2)}
    if args.json:
        print(json.dumps(report))
        return 0
    print(f"{len(labels)} anomaly windows; wrote {', '.join(map(str, files))}")
    print("leave-one-out accuracy per motion group (%)")
    for group, row in table.items():
        print(f"  {group:6} " + "  ".join(f"{k} {v}" for k, v in row.items()))
    return 0


def _train_detectors(args: argparse.Namespace) -> int:
    from .adaptive import NodeDetectors
    from .training import collect_node_signals
    start = time.perf_counter()

    def progress(seed: int, executions: int) -> None:
        if not args.json:
            print(f"  nominal run with seed {seed}: {executions} motion executions so far", flush=True)

    runs = collect_node_signals(args.kb, args.runs, args.seed, progress)
    detectors = NodeDetectors.fit(runs, n_states=args.states, seed=args.seed, margin=args.margin)
    detectors.save(args.out)
    report = {"nodes": len(detectors), "executions": {str(k): len(v) for k, v in sorted(runs.items())},
              "runs": args.runs, "seed": args.seed, "states": args.states, "margin": args.margin, "file": str(args.out),
              "seconds": round(time.perf_counter() - start, 2)}
    if args.json:
        print(json.dumps(report))
    else:
        print(f"{len(detectors)} node detectors from {args.runs} nominal runs in {report['seconds']} s; wrote {args.out}")
    return 0


def _episodes(args: argparse.Namespace) -> int:
    from .store import EpisodeStore
    if not Path(args.store).exists():
        print(f"error: {args.store}: no such episode store", file=sys.stderr)
        return 1
    store = EpisodeStore(args.store)
    try:
        if args.action == "list":
            episodes = [e.as_dict() for e in store.all()]
            if args.json:
                print(json.dumps({"episodes": episodes}))
            else:
                print(f"{len(episodes)} episode(s) in {args.store}")
                for e in episodes:
                    print(f"  {e['id']:>4}  {e['failed_operator']:24} {e['failure']:22} uses {e['uses']:>3}  "
                          f"successes {e['successes']:>3}  savings {e['savings']:>8.3f} s  {e['skeleton']}")
            return 0
        if args.id is None:
            print(f"error: episodes {args.action} needs an episode id", file=sys.stderr)
            return 2
        if args.action == "show":
            episode = store.get(args.id)
            if episode is None:
                print(f"error: {args.store}: no episode {args.id}", file=sys.stderr)
                return 1
            print(json.dumps({"episodes": [episode.as_dict()]}) if args.json else episode.frame_text())
            return 0
        if not store.forget(args.id):
            print(f"error: {args.store}: no episode {args.id}", file=sys.stderr)
            return 1
        print(json.dumps({"forgotten": args.id}) if args.json else f"forgot episode {args.id}")
        return 0
    finally:
        store.close()


def _in_source_tree(parser: argparse.ArgumentParser, default: Path, option: str) -> Path:
    """A default that lives in the project's source tree (the Cranfield example), or a usage error
    where the library was installed without it."""
    if not default.exists():
        parser.error(f"{option} is needed: the default, {default.relative_to(ROOT)}, is the Cranfield example of "
                     "the project's source tree, which an installed library does not have")
    return default


def main(argv: Sequence[str] | None = None) -> int:
    first, _, rest = __doc__.partition("\n")
    parser = argparse.ArgumentParser(prog="python -m recovery_ebl", description=first,
                                     formatter_class=argparse.RawDescriptionHelpFormatter, epilog=rest)
    sub = parser.add_subparsers(dest="command", required=True)
    lay = sub.add_parser("layout", help="write the cell's layout file from the knowledge base")
    lay.add_argument("--kb", help="the knowledge base (default: the Cranfield one, in the source tree)")
    lay.add_argument("--out", help="the layout file (default: cell/layouts/cranfield.json for the Cranfield "
                                   "knowledge base, layout.json beside another)")
    lay.add_argument("--check", action="store_true", help="only say whether the file is current (exit 1 if not)")
    train = sub.add_parser("train", help="learn the monitoring profiles from nominal runs of the plan")
    train.add_argument("--kb", help="the knowledge base (default: the Cranfield one, in the source tree)")
    train.add_argument("--runs", type=number(int, 2), default=20, help="nominal runs (at least 2; default 20)")
    train.add_argument("--seed", type=number(int, 0), default=1000, help="seed of the first run (default 1000)")
    train.add_argument("--k", type=number(float, 0, strict=True), default=DEFAULT_K,
                       help=f"envelope half-width in standard deviations (default {DEFAULT_K:g})")
    train.add_argument("--min-width", type=number(float, 0, strict=True), default=DEFAULT_MIN_WIDTH,
                       help=f"least half-width of the envelope, in counts (default {DEFAULT_MIN_WIDTH:g})")
    train.add_argument("--out", help="the profiles file (default: monitoring.golog beside the knowledge base, "
                                     "which it consults)")
    train.add_argument("--json", action="store_true", help="print one JSON object")
    diag = sub.add_parser("train-diagnosis", help="learn the failure classifiers from faults provoked in the plan")
    diag.add_argument("--kb", help="the knowledge base (default: the Cranfield one, in the source tree)")
    diag.add_argument("--runs", type=number(int, 1), default=40, help="supervised runs (default 40)")
    diag.add_argument("--seed", type=number(int, 0), default=2000, help="seed of the first run (default 2000)")
    diag.add_argument("--faults", type=number(int, 1), default=8, help="faults provoked a run (default 8)")
    diag.add_argument("--json", action="store_true", help="print one JSON object")
    adapt = sub.add_parser("train-adaptive", help="learn the anomaly classifier of motion-level recovery")
    adapt.add_argument("--per-class", type=number(int, 2), default=40,
                       help="detected windows of each anomaly type (default 40)")
    adapt.add_argument("--seed", type=number(int, 0), default=1, help="seed of the scenes (default 1)")
    adapt.add_argument("--out", help="the directory of the training files (default: examples/cranfield/adaptive)")
    adapt.add_argument("--json", action="store_true", help="print one JSON object")
    detect = sub.add_parser("train-detectors", help="learn each motion node's HMM anomaly detector from nominal runs")
    detect.add_argument("--kb", help="the knowledge base (default: the Cranfield one, in the source tree)")
    detect.add_argument("--runs", type=number(int, 1), default=6, help="nominal runs (default 6)")
    detect.add_argument("--seed", type=number(int, 0), default=1000, help="seed of the first run (default 1000)")
    detect.add_argument("--states", type=number(int, 1), default=5, help="HMM states (default 5)")
    detect.add_argument("--margin", type=number(float, 0), default=2.0,
                        help="the threshold below the held-out runs' lowest score, in spreads (default 2)")
    detect.add_argument("--out", help="the detectors file (default: examples/cranfield/adaptive/detectors.json)")
    detect.add_argument("--json", action="store_true", help="print one JSON object")
    episodes = sub.add_parser("episodes", help="inspect the episode store")
    episodes.add_argument("action", choices=("list", "show", "forget"))
    episodes.add_argument("id", nargs="?", type=number(int, 1), help="the episode (show, forget)")
    episodes.add_argument("--store", required=True, help="the episode store (an SQLite file)")
    episodes.add_argument("--json", action="store_true", help="print one JSON object")
    args = parser.parse_args(argv)
    if getattr(args, "kb", "") is None:
        args.kb = str(_in_source_tree(parser, KB, "--kb"))
    if args.command == "train-adaptive" and args.out is None:
        args.out = str(_in_source_tree(parser, ADAPTIVE, "--out"))
    if args.command == "train-detectors" and args.out is None:
        args.out = str(_in_source_tree(parser, ADAPTIVE, "--out") / "detectors.json")
    if args.command in ("train-diagnosis", "episodes", "train-adaptive", "train-detectors"):
        try:
            return {"train-diagnosis": _train_diagnosis, "episodes": _episodes, "train-adaptive": _train_adaptive,
                    "train-detectors": _train_detectors}[args.command](args)
        except (GologError, PlannerError, CellError, SupervisorError, RuntimeError) as error:
            print(f"error: {error}", file=sys.stderr)
            return 1
    if args.out is None:
        if args.command == "layout":
            args.out = str(LAYOUT) if Path(args.kb).resolve() == KB else str(Path(args.kb).with_name("layout.json"))
        else:
            args.out = str(Path(args.kb).with_name(PROFILES.name))
    if not (Path(args.out).parent if str(Path(args.out).parent) else Path(".")).is_dir():
        parser.error(f"--out {args.out}: there is no directory {Path(args.out).parent}")
    try:
        return {"layout": _layout, "train": _train}[args.command](args)
    except (GologError, PlannerError, CellError, SupervisorError, RuntimeError) as error:
        print(f"error: {error}", file=sys.stderr)
        return 1
    except OSError as error:
        print(f"error: {error.filename or ''}: {error.strerror}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    try:
        sys.exit(main())
    except BrokenPipeError:      # the reader of our output went away (`| head`): not an error
        sys.stderr.close()
        sys.exit(0)
