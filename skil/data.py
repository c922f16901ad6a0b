"""Reading and writing the UCI Robot Execution Failures format.

A file is a sequence of examples. Each example is a line holding its class label, then one line per
sample with the six measured values (Fx Fy Fz Tx Ty Tz) separated by whitespace, then blank lines.
Several files holding the same traces in the same order make one problem whose examples carry one
classification attribute per file.
"""
from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from golog.files import write_atomically

from .errors import SkilError

MEASURED_TRACES = ("Fx", "Fy", "Fz", "Tx", "Ty", "Tz")
SAMPLES_PER_TRACE = 15


class DataFormatError(SkilError, ValueError):
    """A data file that does not follow the format; the message names file, line and column."""

    def __init__(self, path: str | os.PathLike, line: int | None, message: str,
                 column: int | None = None):
        """`line` None: the file as a whole (it cannot be read)."""
        where = str(path) if line is None else f"{path}:{line}" + (f":{column}" if column is not None else "")
        super().__init__(f"{where}: {message}")
        self.path, self.line, self.column = str(path), line, column


@dataclass
class Problem:
    """Examples of one learning problem: traces (examples x samples x 6) and labels per attribute."""

    traces: np.ndarray
    labels: dict[str, np.ndarray]
    sources: tuple[str, ...] = ()
    attribute_values: dict[str, tuple[str, ...]] = field(default_factory=dict)

    def __post_init__(self):
        self.traces = np.asarray(self.traces, dtype=float)
        if self.traces.ndim != 3 or self.traces.shape[2] != len(MEASURED_TRACES):
            raise ValueError(f"traces must be examples x samples x 6, got shape {self.traces.shape}")
        for name, values in self.labels.items():
            values = np.asarray(values, dtype=object)
            if values.shape != (len(self.traces),):
                raise ValueError(f"attribute {name!r} has {values.shape[0]} labels for {len(self.traces)} examples")
            self.labels[name] = values
            self.attribute_values.setdefault(name, tuple(sorted({v for v in values if v is not None})))

    @property
    def attributes(self) -> tuple[str, ...]:
        return tuple(self.labels)

    def __len__(self) -> int:
        return len(self.traces)

    def single_labels(self) -> np.ndarray:
        """The labels of a one-attribute problem."""
        if len(self.labels) != 1:
            raise ValueError(f"problem has {len(self.labels)} classification attributes, expected one")
        return next(iter(self.labels.values()))


def _parse_number(text: str) -> float:
    value = float(text)
    if not np.isfinite(value):
        raise ValueError(text)
    return value


def read_examples(path: str | os.PathLike, samples: int | None = SAMPLES_PER_TRACE) -> tuple[np.ndarray, list[str]]:
    """Traces (examples x samples x 6) and labels of one file; `samples=None` takes the first example's count."""
    traces, labels, _ = _read(Path(path), samples)
    return traces, labels


def _read(path: Path, samples: int | None) -> tuple[np.ndarray, list[str], list[int]]:
    """Traces, labels and the line number of each label."""
    try:
        text = path.read_text()
    except OSError as error:
        raise DataFormatError(path, None, f"cannot read ({error.strerror})") from None
    except UnicodeDecodeError as error:
        raise DataFormatError(path, None, f"cannot read: not UTF-8 text (byte {error.start})") from None
    examples: list[list[list[float]]] = []
    labels: list[str] = []
    label_lines: list[int] = []
    current: list[list[float]] | None = None

    def close() -> None:
        nonlocal samples
        if current is None:
            return
        if samples is None:
            samples = len(current)
        if len(current) != samples:
            raise DataFormatError(path, label_lines[-1],
                                  f"example {labels[-1]!r} has {len(current)} samples, expected {samples}")

    def start(label: str, number: int) -> list:
        examples.append([])
        labels.append(label)
        label_lines.append(number)
        return examples[-1]

    for number, raw in enumerate(text.splitlines(), start=1):
        fields = raw.split()
        if not fields:
            close()
            current = None
            continue
        is_label = len(fields) == 1 and not _looks_numeric(fields[0])
        if is_label:
            close()  # a label ends the example before it, even without a blank line
            current = start(raw.strip(), number)
            continue
        if current is None:
            if not _looks_numeric(fields[0]):
                raise DataFormatError(path, number, f"expected a class label (one word), found {raw.strip()[:40]!r}", 1)
            raise DataFormatError(path, number, "sample line without a class label before it (empty label?)", 1)
        if len(fields) != len(MEASURED_TRACES):
            raise DataFormatError(path, number, f"expected {len(MEASURED_TRACES)} values, found {len(fields)}", 1)
        row = []
        column = 1
        for value in fields:
            column = raw.index(value, column - 1) + 1
            try:
                row.append(_parse_number(value))
            except ValueError:
                raise DataFormatError(path, number, f"not a number: {value!r}", column) from None
            column += len(value)
        current.append(row)
    close()
    if not examples:
        raise DataFormatError(path, 1, "no examples")
    return np.asarray(examples, dtype=float), labels, label_lines


def _looks_numeric(token: str) -> bool:
    try:
        float(token)
    except ValueError:
        return False
    return True


def read_problem(paths, attribute_names: list[str] | None = None, samples: int | None = SAMPLES_PER_TRACE) -> Problem:
    """One problem from one file, or from several files holding the same traces (one attribute per file)."""
    paths = [Path(p) for p in ([paths] if isinstance(paths, (str, os.PathLike)) else paths)]
    if not paths:
        raise ValueError("no data file given")
    if attribute_names is None:
        attribute_names = ["class"] if len(paths) == 1 else [_attribute_name(p) for p in paths]
    if len(set(attribute_names)) != len(attribute_names):
        raise ValueError(f"attribute names must differ: {attribute_names}")
    traces, labels, _ = _read(paths[0], samples)
    all_labels = {attribute_names[0]: labels}
    for path, name in zip(paths[1:], attribute_names[1:]):
        other, other_labels, label_lines = _read(path, samples)
        if other.shape != traces.shape:
            raise DataFormatError(path, 1, f"{len(other)} examples of {other.shape[1]} samples, but {paths[0]} "
                                           f"has {len(traces)} of {traces.shape[1]}: not the same traces")
        differing = np.flatnonzero(np.any(other != traces, axis=(1, 2)))
        if differing.size:
            raise DataFormatError(path, label_lines[int(differing[0])],
                                  f"example {int(differing[0])} has other traces than in {paths[0]}")
        all_labels[name] = other_labels
    return Problem(traces, {k: np.asarray(v, dtype=object) for k, v in all_labels.items()},
                   sources=tuple(str(p) for p in paths))


def _attribute_name(path: Path) -> str:
    name = path.name
    for suffix in (".txt", ".data"):
        name = name.removesuffix(suffix)
    return name


def format_examples(traces: np.ndarray, labels) -> str:
    """The text of a data file laid out exactly as the UCI files are: a label line, one line per
    sample (each value after a tab), two blank lines between examples, none after the last (the
    real `lp1.data.txt` is reproduced byte for byte)."""
    traces = np.asarray(traces, dtype=float)
    if len(traces) != len(labels):
        raise ValueError(f"{len(traces)} traces but {len(labels)} labels")
    blocks = []
    for example, label in zip(traces, labels):
        label = str(label)
        if not label or any(c.isspace() for c in label) or _looks_numeric(label):
            raise ValueError(f"label {label!r} cannot be written: it must be one non-numeric word")
        rows = "".join("\t" + "\t".join(_format_number(v) for v in row) + "\n" for row in example)
        blocks.append(f"{label}\n{rows}")
    return "\n\n".join(blocks)


def _format_number(value: float) -> str:
    return str(int(value)) if float(value).is_integer() else repr(float(value))


def write_examples(path: str | os.PathLike, traces: np.ndarray, labels) -> None:
    """Write a data file atomically (see golog.files)."""
    write_atomically(path, format_examples(traces, labels))
