"""Command line of the supervisor: python -m recovery_ebl layout | train.

    python -m recovery_ebl layout [--check]          # cell/layouts/cranfield.json from the knowledge base
    python -m recovery_ebl train --runs 20 --seed 1000 [--json]   # monitoring profiles

Exit status 0 on success, 1 when the job failed (a knowledge base that does not load or describes
an impossible cell, a stale layout with --check, a training run that did not succeed), 2 for a
usage error.
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from cell.arguments import number
from cell.errors import CellError
from golog.errors import GologError
from golog.files import write_atomically
from planner.errors import PlannerError

from .errors import SupervisorError
from .monitoring import DEFAULT_K, DEFAULT_MIN_WIDTH

ROOT = Path(__file__).resolve().parents[1]
KB = ROOT / "examples" / "cranfield" / "cranfield.golog"
LAYOUT = ROOT / "cell" / "layouts" / "cranfield.json"
PROFILES = ROOT / "examples" / "cranfield" / "monitoring.golog"


def _layout(args) -> int:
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


def _train(args) -> int:
    from .training import train_profiles, write_profiles
    start = time.perf_counter()

    def progress(seed, cell):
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


def main(argv=None) -> int:
    first, _, rest = __doc__.partition("\n")
    parser = argparse.ArgumentParser(prog="python -m recovery_ebl", description=first,
                                     formatter_class=argparse.RawDescriptionHelpFormatter, epilog=rest)
    sub = parser.add_subparsers(dest="command", required=True)
    lay = sub.add_parser("layout", help="write the cell's layout file from the knowledge base")
    lay.add_argument("--kb", default=str(KB), help="the knowledge base (default: the Cranfield one)")
    lay.add_argument("--out", help="the layout file (default: cell/layouts/cranfield.json for the Cranfield "
                                   "knowledge base, layout.json beside another)")
    lay.add_argument("--check", action="store_true", help="only say whether the file is current (exit 1 if not)")
    train = sub.add_parser("train", help="learn the monitoring profiles from nominal runs of the plan")
    train.add_argument("--kb", default=str(KB), help="the knowledge base (default: the Cranfield one)")
    train.add_argument("--runs", type=number(int, 2), default=20, help="nominal runs (at least 2; default 20)")
    train.add_argument("--seed", type=number(int, 0), default=1000, help="seed of the first run (default 1000)")
    train.add_argument("--k", type=number(float, 0, strict=True), default=DEFAULT_K,
                       help=f"envelope half-width in standard deviations (default {DEFAULT_K:g})")
    train.add_argument("--min-width", type=number(float, 0, strict=True), default=DEFAULT_MIN_WIDTH,
                       help=f"least half-width of the envelope, in counts (default {DEFAULT_MIN_WIDTH:g})")
    train.add_argument("--out", help="the profiles file (default: monitoring.golog beside the knowledge base, "
                                     "which it consults)")
    train.add_argument("--json", action="store_true", help="print one JSON object")
    args = parser.parse_args(argv)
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
    sys.exit(main())
