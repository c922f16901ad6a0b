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
    write_profiles(profiles, args.out, args.runs, args.seed)
    report = {"profiles": len(profiles), "runs": args.runs, "seed": args.seed, "k": args.k,
              "min_width": args.min_width, "file": str(args.out), "seconds": round(time.perf_counter() - start, 2)}
    if args.json:
        print(json.dumps(report))
    else:
        print(f"{len(profiles)} monitoring profiles from {args.runs} nominal runs in {report['seconds']} s; "
              f"wrote {args.out}")
    return 0


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m recovery_ebl", description=__doc__.splitlines()[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter, epilog=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)
    lay = sub.add_parser("layout", help="write the cell's layout file from the knowledge base")
    lay.add_argument("--kb", default=str(KB), help="the knowledge base (default: the Cranfield one)")
    lay.add_argument("--out", default=str(LAYOUT))
    lay.add_argument("--check", action="store_true", help="only say whether the file is current (exit 1 if not)")
    train = sub.add_parser("train", help="learn the monitoring profiles from nominal runs of the plan")
    train.add_argument("--kb", default=str(KB))
    train.add_argument("--runs", type=number(int, 2), default=20, help="nominal runs (at least 2; default 20)")
    train.add_argument("--seed", type=int, default=1000, help="seed of the first run (default 1000)")
    train.add_argument("--k", type=number(float, 0, strict=True), default=None, help="envelope half-width in standard deviations")
    train.add_argument("--min-width", type=number(float, 0, strict=True), default=None, help="least half-width (counts)")
    train.add_argument("--out", default=str(PROFILES))
    train.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)
    if args.command == "train":
        from .monitoring import DEFAULT_K, DEFAULT_MIN_WIDTH
        args.k = DEFAULT_K if args.k is None else args.k
        args.min_width = DEFAULT_MIN_WIDTH if args.min_width is None else args.min_width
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
