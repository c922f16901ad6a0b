"""Command line: evaluate, tables, rules, plot (contract in DESIGN.md)."""
from __future__ import annotations

import argparse
import io
import json
import sys
import time
from collections.abc import Sequence
from pathlib import Path

from golog.files import write_atomically

from .data import read_problem
from .errors import SkilError
from .evaluation import ALGORITHMS, EXTRA_ALGORITHMS, PROTOCOLS, leave_one_out, problem_labels
from .features import FeatureSpace
from .induction import SKIL
from .spec import ProblemSpec, SpecError, builtin_spec


def _is_spec_file(text: str) -> bool:
    return Path(text).suffix == ".json" or Path(text).exists()


def _spec(text: str | None) -> ProblemSpec | None:
    if text is None:
        return None
    return ProblemSpec.load(text) if _is_spec_file(text) else builtin_spec(text)


def _add_features(parser: argparse.ArgumentParser, strategy: str, traces: int, spec: bool = True) -> None:
    parser.add_argument("--strategy", default=strategy, help=f"F1..F4 joined by '+', e.g. F2+F3 (default {strategy})")
    parser.add_argument("--traces", type=int, choices=(6, 14), default=traces,
                        help="measured traces only, or with the 2D/3D magnitudes")
    if spec:
        parser.add_argument("--spec", help="SKIL problem specification: a JSON file or a shipped name "
                                           "(approach_grasp, approach_ungrasp); decomposes the class into attributes")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="python -m skil", description=__doc__)
    commands = parser.add_subparsers(dest="command", required=True)

    evaluate = commands.add_parser("evaluate", help="leave-one-out accuracy of one learner on one problem")
    evaluate.add_argument("files", nargs="+", help="UCI data files; several files with the same traces are several attributes")
    evaluate.add_argument("--algorithm", choices=ALGORITHMS + EXTRA_ALGORITHMS, default="1nn",
                          help="the seed's skil, qstar, 1nn; or knn (with --k) or forest (SKIL trees, --trees)")
    _add_features(evaluate, "F1", 6)
    evaluate.add_argument("--interpolate", action="store_true", help="add interpolated examples (section 4.3)")
    evaluate.add_argument("--protocol", choices=PROTOCOLS, help="with --interpolate (default paper)")
    evaluate.add_argument("--flat", action="store_true", help="SKIL learns the attributes' combination as one class")
    evaluate.add_argument("--k", type=int, help="neighbours for --algorithm knn (default 1)")
    evaluate.add_argument("--standardize", action="store_true", help="k-NN and Q*: rescale features on the training set")
    evaluate.add_argument("--trees", type=int, help="trees for --algorithm forest (default 100)")
    evaluate.add_argument("--jobs", type=int, default=1, help="processes for the folds")
    evaluate.add_argument("--json", action="store_true")
    evaluate.set_defaults(check=lambda args: _check_evaluate(evaluate, args))

    tables = commands.add_parser("tables", help="Table I and Table II of seed 000 for every data file in DIR")
    tables.add_argument("directory")
    tables.add_argument("--jobs", type=int, default=None, help="processes (default: all cores)")
    tables.add_argument("--table", choices=("I", "II", "both"), default="both")
    tables.add_argument("--json", action="store_true")

    rules = commands.add_parser("rules", help="the concept hierarchy SKIL learns from FILE, and its rules")
    rules.add_argument("files", nargs="+")
    _add_features(rules, "F2+F3", 14)
    rules.add_argument("--json", action="store_true")

    plot = commands.add_parser("plot", help="Sammon map of a data file (Figure 6), or Figure 8 from a tables JSON")
    plot.add_argument("file", help="a UCI data file, or the JSON written by 'tables --json'")
    plot.add_argument("--out", required=True, help="PNG file to write")
    _add_features(plot, "F1", 6, spec=False)
    return parser


def _check_evaluate(parser: argparse.ArgumentParser, args: argparse.Namespace) -> None:
    """Refuse options that would be ignored with the others given; fill in their defaults."""
    if args.protocol is not None and not args.interpolate:
        parser.error("--protocol applies only with --interpolate")
    args.protocol = args.protocol or "paper"
    if args.k is not None and args.algorithm != "knn":
        parser.error(f"--k applies only to --algorithm knn, not {args.algorithm}")
    args.k = 1 if args.k is None else args.k
    if args.k < 1:
        parser.error(f"--k must be at least 1, not {args.k}")
    if args.trees is not None and args.algorithm != "forest":
        parser.error(f"--trees applies only to --algorithm forest, not {args.algorithm}")
    args.trees = 100 if args.trees is None else args.trees
    if args.trees < 1:
        parser.error(f"--trees must be at least 1, not {args.trees}")
    if args.flat and args.algorithm not in ("skil", "forest"):
        parser.error(f"--flat applies only to --algorithm skil or forest, not {args.algorithm}")
    if args.standardize and args.algorithm not in ("qstar", "1nn", "knn"):
        parser.error(f"--standardize applies only to qstar, 1nn and knn, not {args.algorithm}")
    if args.jobs < 1:
        parser.error(f"--jobs must be at least 1, not {args.jobs}")
    if args.jobs > 1 and args.algorithm == "1nn" and not args.standardize:
        parser.error("--jobs: 1-NN without --standardize runs as one vectorised pass, not in folds")
    try:
        FeatureSpace.parse(args.strategy, args.traces)
        if args.spec is not None and not _is_spec_file(args.spec):
            builtin_spec(args.spec)
    except (ValueError, SpecError) as error:
        parser.error(str(error))


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if hasattr(args, "check"):
        args.check(args)
    try:
        return {"evaluate": _evaluate, "tables": _tables, "rules": _rules, "plot": _plot}[args.command](args)
    except (SkilError, ValueError) as error:  # bad data, specification or size: the message says which
        print(f"error: {error}", file=sys.stderr)
        return 1
    except BrokenPipeError:  # the reader of our output went away (`| head`): not an error
        sys.stderr.close()
        return 0
    except OSError as error:
        print(f"error: {error.filename or ''}: {error.strerror or error}", file=sys.stderr)
        return 1


def _evaluate(args: argparse.Namespace) -> int:
    problem = read_problem(args.files)
    result = leave_one_out(problem, args.algorithm, args.strategy, args.traces,
                           interpolate=args.interpolate, protocol=args.protocol, spec=_spec(args.spec),
                           hierarchical=not args.flat, jobs=args.jobs, k=args.k, standardize=args.standardize,
                           n_trees=args.trees)
    report = {"files": args.files, "algorithm": args.algorithm, "strategy": FeatureSpace.parse(args.strategy).label,
              "traces": args.traces, "interpolate": args.interpolate,
              "protocol": args.protocol if args.interpolate else None,
              "accuracy": result.summary_accuracy(), "examples": result.examples, "features": result.features,
              "training_examples": result.training_examples, "seconds": round(result.seconds, 3)}
    if args.json:
        print(json.dumps(report))
        return 0
    how = f"with interpolation ({args.protocol} protocol)" if args.interpolate else "original examples"
    print(f"{args.algorithm} on {', '.join(args.files)}: {report['strategy']} from {args.traces} traces, "
          f"{result.features} features, {how}")
    print(f"leave-one-out over {result.examples} examples (training sets of {result.training_examples:.0f} on average), "
          f"{result.seconds:.2f} s")
    for attribute, accuracy in result.accuracy.items():
        print(f"  accuracy {attribute}: {accuracy:.1f}%")
    return 0


def _tables(args: argparse.Namespace) -> int:
    from .tables import compute_tables, format_tables
    start = time.perf_counter()
    tables = ("I", "II") if args.table == "both" else (args.table,)
    def progress(done: int, total: int) -> None:
        print(f"\r{done}/{total} leave-one-out runs", end="\n" if done == total else "", file=sys.stderr, flush=True)

    result = compute_tables(args.directory, jobs=args.jobs, tables=tables,
                            progress=progress if sys.stderr.isatty() else None)
    result["seconds"] = round(time.perf_counter() - start, 2)
    if args.json:
        print(json.dumps(result))
    else:
        print(format_tables(result))
        print(f"({len(result['rows'])} leave-one-out runs in {result['seconds']:.1f} s)")
    return 0


def _rules(args: argparse.Namespace) -> int:
    problem = read_problem(args.files)
    spec = _spec(args.spec)
    space = FeatureSpace.parse(args.strategy, args.traces)
    X, names = space.transform_with_names(problem.traces)
    labels = problem_labels(problem, spec)
    target = labels if len(labels) > 1 else next(iter(labels.values()))
    model = SKIL(spec=spec if len(labels) > 1 else None).fit(X, target, feature_names=names)
    if args.json:
        print(json.dumps({"taxonomy": model.taxonomy().splitlines(),
                          "rules": [{"if": c, "then": v} for c, v in model.rules()], "nodes": len(model.nodes_)}))
        return 0
    print(f"Concept hierarchy learned by SKIL from {', '.join(args.files)} ({space.label}, {args.traces} traces, "
          f"{len(names)} features):")
    print(model.taxonomy())
    print("\nRules:")
    print(model.format_rules())
    return 0


def _plot(args: argparse.Namespace) -> int:
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("error: plotting needs matplotlib (pip install 'learning-supervisor[plot]')", file=sys.stderr)
        return 1
    from .plots import figure8, sammon_figure
    if not args.out.lower().endswith(".png"):
        raise ValueError(f"--out {args.out}: plots are written as PNG, use a .png file name")
    if args.file.endswith(".json"):
        try:
            table = json.loads(Path(args.file).read_text())
            rows = table["rows"]
        except (json.JSONDecodeError, KeyError, TypeError) as error:
            raise ValueError(f"{args.file}: not the JSON written by 'python -m skil tables --json' ({error})") from None
        if not rows:
            raise ValueError(f"{args.file}: the table has no rows")
        figure = figure8(table, plt)
    else:
        problem = read_problem(args.file)
        figure = sammon_figure(problem, FeatureSpace.parse(args.strategy, args.traces), plt, title=Path(args.file).name)
    buffer = io.BytesIO()
    figure.savefig(buffer, format="png", dpi=90)
    write_atomically(args.out, buffer.getvalue())
    print(f"wrote {args.out}")
    return 0
