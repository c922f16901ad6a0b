"""Command line: python -m cell dataset | render | trace."""
from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Sequence
from pathlib import Path

from .arguments import number
from .dataset import ATTRIBUTES, PROBLEMS, generate, write
from .render import PICTURE_SUFFIXES


def _magnitude(text: str) -> tuple[float, float]:
    try:
        lo, _, hi = text.partition("-")
        pair = (float(lo), float(hi or lo))
    except ValueError:
        raise argparse.ArgumentTypeError(f"magnitude '{text}' is not LOW-HIGH (e.g. 0.3-1.0)") from None
    if not 0 <= pair[0] <= pair[1] <= 1:
        raise argparse.ArgumentTypeError(f"magnitude '{text}' must satisfy 0 <= LOW <= HIGH <= 1")
    return pair


def _dataset(args: argparse.Namespace) -> int:
    t = time.perf_counter()
    try:
        examples = generate(args.problem, args.examples, args.seed, args.magnitude,
                            args.classes.split(",") if args.classes else None)
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    try:
        files = write(examples, args.out, args.attributes)
    except OSError as exc:
        print(f"error: cannot write {args.out}: {exc.strerror}", file=sys.stderr)
        return 1
    seconds = time.perf_counter() - t
    classes: dict[str, int] = {}
    for e in examples:
        classes[e.labels["behaviour"]] = classes.get(e.labels["behaviour"], 0) + 1
    simulated = sum(e.simulated for e in examples)
    detected = sum(e.detected for e in examples)
    report = {"problem": args.problem, "examples": len(examples), "classes": classes,
              "seconds": round(seconds, 3), "simulated_seconds": round(simulated, 3),
              "detected": detected, "files": files, "seed": args.seed, "magnitude": list(args.magnitude)}
    if args.json:
        print(json.dumps(report))
    else:
        print(f"{args.problem}: {len(examples)} examples in {seconds:.2f} s "
              f"({simulated:.1f} s simulated, {detected} detected by the guards)")
        for c, k in classes.items():
            print(f"  {c:20s} {k}")
        for f in files:
            print(f"  wrote {f}")
    return 0


def _render(args: argparse.Namespace) -> int:
    from .render import RenderError, render_animation, render_cell
    try:
        if args.animate:
            info = render_animation(args.animate, args.operation, args.seed, args.fault)
        else:
            info = render_cell(args.out)
    except RenderError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    print(json.dumps(info) if args.json else f"wrote {info['file']}")
    return 0


def _trace(args: argparse.Namespace) -> int:
    from .render import RenderError, render_trace
    try:
        info = render_trace(args.file, args.out, args.index, args.nominal, args.k, args.label)
    except RenderError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    if args.json:
        print(json.dumps(info))
    else:
        print(f"wrote {info['file']}: example {info['index']} ({info['label']}) against "
              f"{info['nominal_runs']} nominal runs; {info['outside']} of 90 values outside mean +- {args.k} std")
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m cell", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)
    d = sub.add_parser("dataset", help="simulated failure traces in the UCI format")
    d.add_argument("--problem", required=True, choices=sorted(PROBLEMS))
    d.add_argument("--examples", type=number(int, 1), required=True)
    d.add_argument("--seed", type=int, default=0)
    d.add_argument("--out", required=True)
    d.add_argument("--attributes", action="store_true",
                   help=f"also write one file per attribute ({', '.join(ATTRIBUTES)})")
    d.add_argument("--magnitude", type=_magnitude, default=(0.3, 1.0),
                   help="range of fault magnitudes, LOW-HIGH in [0, 1] (default 0.3-1.0)")
    d.add_argument("--classes", help="comma-separated classes in equal shares instead of the problem's mix "
                                     "(its own classes, slip, bump)")
    d.add_argument("--json", action="store_true")
    r = sub.add_parser("render", help="draw the cell (SVG, or PNG with matplotlib) or animate an operation")
    r.add_argument("--out", default="cell.svg")
    r.add_argument("--animate", metavar="GIF", help="animate an operation into a GIF (needs matplotlib)")
    r.add_argument("--operation", default="transfer", choices=sorted(PROBLEMS),
                   help="the learning problem whose operation is animated")
    r.add_argument("--fault", default="normal", help="label of the fault to show in the animation")
    r.add_argument("--seed", type=int, default=0)
    r.add_argument("--json", action="store_true")
    t = sub.add_parser("trace", help="plot a recorded trace against the nominal envelope")
    t.add_argument("file", help="a UCI-format file")
    t.add_argument("--index", type=number(int, 0), default=0, help="which example to plot (from 0)")
    t.add_argument("--label", help="plot the INDEX-th example with this label instead")
    t.add_argument("--nominal", help="UCI file whose 'normal' examples give the envelope (default: FILE)")
    t.add_argument("--k", type=number(float, 0, strict=True), default=1.0,
                   help="envelope half-width in standard deviations (> 0)")
    t.add_argument("--out", default="trace.svg", help="an .svg or .png file name")
    t.add_argument("--json", action="store_true")
    args = parser.parse_args(argv)
    if args.command == "trace" and Path(args.out).suffix.lower() not in PICTURE_SUFFIXES:
        t.error(f"--out {args.out}: use a .svg or .png file name")
    return {"dataset": _dataset, "render": _render, "trace": _trace}[args.command](args)


if __name__ == "__main__":
    sys.exit(main())
