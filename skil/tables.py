"""Tables I and II of seed 000 (sections 4.2 and 4.3) computed on the data files of a directory.

Table I: leave-one-out accuracy of SKIL, Q* and 1-NN for the fifteen strategy rows, originals only.
Table II: the same with example interpolation, under both protocols (paper and honest).
The seed's printed numbers (skil/seed_tables.json) stand beside ours for the files it reports on.
"""
from __future__ import annotations

import json
import os
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, NotRequired, TypedDict

from .data import read_problem
from .errors import SkilError
from .evaluation import ALGORITHMS, PROTOCOLS, leave_one_out

SEED_TABLES = Path(__file__).parent / "seed_tables.json"
ALGORITHM_TITLES = {"skil": "SKIL", "qstar": "Q*", "1nn": "1-NN"}


class Row(TypedDict):
    """One cell of a table: one file, strategy row and learner."""

    file: str
    problem: str | None        # the seed's name of the file's problem, where it reports on it
    table: str                 # "I" or "II"
    protocol: str | None       # None for Table I
    traces: int
    strategy: str
    algorithm: str
    features: int
    seed_features: int
    accuracy: float
    seed_accuracy: float | None
    training_examples: float
    seconds: float


class FileSummary(TypedDict):
    examples: int
    classes: int


class Tables(TypedDict):
    """What `compute_tables` returns (and `python -m skil tables --json` prints)."""

    directory: str
    files: dict[str, FileSummary]
    rows: list[Row]
    seconds: NotRequired[float]  # the whole computation's, added by the command line


# what one leave-one-out run gives: accuracy, features, average training set, seconds
_Result = tuple[float, int, float, float]


def seed_tables() -> dict[str, Any]:
    """The seed's printed tables (skil/seed_tables.json, as parsed JSON)."""
    return json.loads(SEED_TABLES.read_text())


def table_rows() -> list[tuple[int, str, int]]:
    """(traces, strategy label, the seed's printed feature count) of the fifteen rows."""
    return [(r["traces"], r["strategy"], r["features"]) for r in seed_tables()["table1"]["rows"]]


def data_files(directory: str | os.PathLike[str]) -> list[Path]:
    """The data files of a directory: every regular file but documentation and hidden files."""
    directory = Path(directory)
    if not directory.is_dir():
        raise FileNotFoundError(f"{directory}: not a directory")
    files = sorted(p for p in directory.iterdir()
                   if p.is_file() and not p.name.startswith(".") and p.suffix.lower() not in (".md", ".json", ".png"))
    if not files:
        raise FileNotFoundError(f"{directory}: no data files")
    return files


@dataclass
class Cell:
    file: str
    table: str           # "I" or "II"
    protocol: str | None  # None for Table I
    traces: int
    strategy: str
    algorithm: str


def _compute(cell_and_path: tuple[Cell, str]) -> _Result:
    cell, path = cell_and_path
    _single_threaded_blas()
    problem = read_problem(path)
    result = leave_one_out(problem, cell.algorithm, cell.strategy, cell.traces,
                           interpolate=cell.table == "II", protocol=cell.protocol or "paper")
    accuracy = result.summary_accuracy()
    if isinstance(accuracy, dict):  # one file is one attribute
        raise SkilError(f"{path}: {len(accuracy)} accuracies for one classification attribute")
    return accuracy, result.features, result.training_examples, result.seconds


def _single_threaded_blas() -> None:
    """Worker processes share the cores: keep each BLAS to one thread where threadpoolctl exists."""
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:
        return
    threadpool_limits(1)


def compute_tables(directory: str | os.PathLike[str], jobs: int | None = None, tables: Iterable[str] = ("I", "II"),
                   progress: Callable[[int, int], None] | None = None) -> Tables:
    """Every cell of both tables for every data file of `directory`, as a JSON-ready dict;
    `progress(done, total)` is called as the leave-one-out runs finish."""
    files = data_files(directory)
    problems = {str(p): read_problem(p) for p in files}  # fail early, with the file and line
    seed = seed_tables()
    cells = []
    for path in files:
        for table in tables:
            for protocol in ((None,) if table == "I" else PROTOCOLS):
                for traces, strategy, _ in table_rows():
                    for algorithm in ALGORITHMS:
                        cells.append(Cell(path.name, table, protocol, traces, strategy, algorithm))
    jobs = jobs or os.cpu_count() or 1
    work = [(c, str(Path(directory) / c.file)) for c in cells]
    work.sort(key=lambda w: (w[0].table != "II", w[0].algorithm == "1nn"))  # the order of the rows
    # computed longest first (interpolated, then most features x examples): the pool stays busy to the end
    size = {(t, s): f for t, s, f in table_rows()}

    def cost(i: int) -> tuple[bool, bool, int]:
        cell, path = work[i]
        return cell.table != "II", cell.algorithm == "1nn", -size[cell.traces, cell.strategy] * len(problems[path])

    schedule = sorted(range(len(work)), key=cost)
    ordered = [work[i] for i in schedule]
    computed: list[_Result] = []
    if jobs > 1:
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor
        with ProcessPoolExecutor(jobs, mp_context=multiprocessing.get_context("fork")) as pool:
            for result in pool.map(_compute, ordered, chunksize=1):
                computed.append(result)
                if progress:
                    progress(len(computed), len(ordered))
    else:
        for item in ordered:
            computed.append(_compute(item))
            if progress:
                progress(len(computed), len(ordered))
    by_index = dict(zip(schedule, computed))
    results = [by_index[i] for i in range(len(work))]
    rows: list[Row] = []
    for (cell, _), (accuracy, features, training, seconds) in zip(work, results):
        name = seed["files"].get(cell.file)
        table_key = "table1" if cell.table == "I" else "table2"
        printed = _seed_value(seed[table_key], name, cell) if name else None
        printed_features = next(f for t, s, f in table_rows() if t == cell.traces and s == cell.strategy)
        rows.append({"file": cell.file, "problem": name, "table": cell.table, "protocol": cell.protocol,
                     "traces": cell.traces, "strategy": cell.strategy, "algorithm": cell.algorithm,
                     "features": features, "seed_features": printed_features, "accuracy": accuracy,
                     "seed_accuracy": printed, "training_examples": training, "seconds": round(seconds, 3)})
    summary: dict[str, FileSummary] = {
        str(p): {"examples": len(problems[str(p)]),
                 "classes": len(problems[str(p)].attribute_values[problems[str(p)].attributes[0]])}
        for p in files}
    return {"directory": str(directory), "files": summary, "rows": rows}


def _seed_value(table: Mapping[str, Any], name: str, cell: Cell) -> float | None:
    for row in table["rows"]:
        if row["traces"] == cell.traces and row["strategy"] == cell.strategy:
            return row["accuracy"].get(name, {}).get(cell.algorithm)
    return None


def format_tables(result: Tables) -> str:
    """Both tables in the seed's layout: one block per file, ours and (where printed) the seed's."""
    seed = seed_tables()
    out: list[str] = []
    rows = result["rows"]
    tables: tuple[tuple[str, tuple[str | None, ...]], ...] = (("I", (None,)), ("II", PROTOCOLS))
    for table, protocols in tables:
        for protocol in protocols:
            subset = [r for r in rows if r["table"] == table and r["protocol"] == protocol]
            if not subset:
                continue
            title = ("Table I. Leave-one-out accuracy (%), original examples" if table == "I" else
                     f"Table II. Leave-one-out accuracy (%) with example interpolation, protocol '{protocol}'")
            out.append(title)
            for file in sorted({r["file"] for r in subset}):
                here = [r for r in subset if r["file"] == file]
                name = here[0]["problem"]
                info = next(v for k, v in result["files"].items() if Path(k).name == file)
                seed_info = seed["table1" if table == "I" else "table2"]["problems"].get(name) if name else None
                header = (f"  {file}" + (f" = {name}" if name else "")
                          + f": {info['classes']} classes, {info['examples']} examples")
                if table == "II":
                    training = sorted({round(r["training_examples"]) + 1 for r in here if r["algorithm"] == "1nn"})
                    header += f"; with interpolation {training[0]}" + (f"-{training[-1]}" if len(training) > 1 else "")
                    if seed_info:
                        header += f" (seed: {seed_info['examples']})"
                out.append(header)
                has_seed = any(r["seed_accuracy"] is not None for r in here)
                columns = "".join(f"{ALGORITHM_TITLES[a]:>15}" for a in ALGORITHMS)
                out.append(f"  {'traces':>6} {'strategy':<9} {'features':>13}{columns}")
                if has_seed:
                    out.append(f"  {'':>6} {'':<9} {'ours (seed)':>13}" + "".join(f"{'ours (seed)':>15}" for _ in ALGORITHMS))
                for traces, strategy, printed in table_rows():
                    cells = {r["algorithm"]: r for r in here if r["traces"] == traces and r["strategy"] == strategy}
                    ours = cells[ALGORITHMS[0]]["features"]
                    features = f"{ours}" + (f" ({printed})" if has_seed or ours != printed else "")
                    line = f"  {traces:>6} {strategy:<9} {features:>13}"
                    for algorithm in ALGORITHMS:
                        r = cells[algorithm]
                        text = f"{r['accuracy']:.1f}" + (f" ({r['seed_accuracy']:.1f})" if r["seed_accuracy"] is not None else "")
                        line += f"{text:>15}"
                    out.append(line)
                out.append("")
    return "\n".join(out)
