"""Reading and writing the UCI Robot Execution Failures format.

A file is a sequence of examples. Each example is a line holding its class label, then one line per
sample with the six measured values (Fx Fy Fz Tx Ty Tz) separated by spaces or tabs, then blank lines.
Several files holding the same traces in the same order make one problem whose examples carry one
classification attribute per file.

The reader is strict. A file is ASCII text, its lines ending with LF or CR LF. A value is an ASCII
decimal (an optional minus, digits, optionally a point and digits: `-12`, `3.25`; no exponent, no
'+', no digit separators) of at most MAX_ABS_VALUE in absolute value. A label is one word of ASCII
letters, digits, '_' and '-' with at least one letter. Anything else raises DataFormatError naming
file, line and column. The reader scans the file with numpy by blocks of lines, in memory
proportional to the file. The writer writes only what the reader reads.
"""
from __future__ import annotations

import os
import re
import string
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import numpy.typing as npt

from golog.files import write_atomically

from .errors import SkilError

MEASURED_TRACES = ("Fx", "Fy", "Fz", "Tx", "Ty", "Tz")
SAMPLES_PER_TRACE = 15
# A thousand times the largest value of the real files (3617 counts), and small enough that 1-NN's
# sums of squared differences of integer samples stay exact in float64 (distance ties are real ties).
MAX_ABS_VALUE = 1e6


class DataFormatError(SkilError, ValueError):
    """A data file that does not follow the format; the message names file, line and column."""

    def __init__(self, path: str | os.PathLike[str], line: int | None, message: str,
                 column: int | None = None) -> None:
        """`line` None: the file as a whole (it cannot be read)."""
        where = str(path) if line is None else f"{path}:{line}" + (f":{column}" if column is not None else "")
        super().__init__(f"{where}: {message}")
        self.path, self.line, self.column = str(path), line, column


@dataclass
class Problem:
    """Examples of one learning problem: traces (examples x samples x 6) and labels per attribute."""

    traces: npt.NDArray[np.float64]
    labels: dict[str, npt.NDArray[np.object_]]
    sources: tuple[str, ...] = ()
    attribute_values: dict[str, tuple[str, ...]] = field(default_factory=dict)

    def __post_init__(self) -> None:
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

    def single_labels(self) -> npt.NDArray[np.object_]:
        """The labels of a one-attribute problem."""
        if len(self.labels) != 1:
            raise ValueError(f"problem has {len(self.labels)} classification attributes, expected one")
        return next(iter(self.labels.values()))


def read_examples(
    path: str | os.PathLike[str], samples: int | None = SAMPLES_PER_TRACE
) -> tuple[npt.NDArray[np.float64], list[str]]:
    """Traces (examples x samples x 6) and labels of one file; `samples=None` takes the first example's count."""
    traces, labels, _ = _read(Path(path), samples)
    return traces, labels


# What a file may hold (module docstring): checked vectorised over blocks of lines, and by these
# expressions on the one line an error is reported for.
_TEXT_BYTES = bytes([9, 10, 13, *range(0x20, 0x7f)])
_NOT_TEXT = re.compile(rb"[^\t\n\r\x20-\x7e]|\r(?!\n)")
_WORD = re.compile(r"[^ \t\r]+")
_NUMBER = re.compile(r"-?[0-9]+(?:\.[0-9]+)?")
_LABEL = re.compile(r"[A-Za-z0-9_-]*[A-Za-z][A-Za-z0-9_-]*")
_NUMBER_FORM = "values are ASCII decimals such as -12 or 3.25"
_LABEL_FORM = "a label is one word of ASCII letters, digits, '_' and '-', with at least one letter"

_BLOCK_BYTES = 1 << 20   # a block's temporaries stay a few tens of MB whatever the file's size

# byte kinds, in this order: the blank ones first, those that cannot be in a number last
_SPACE, _NEWLINE, _DIGIT, _MINUS, _DOT, _LETTER, _UNDERSCORE, _OTHER = range(8)
_KIND = np.full(256, _OTHER, dtype=np.uint8)
for _chars, _kind in ((b" \t\r", _SPACE), (b"\n", _NEWLINE), (b"0123456789", _DIGIT), (b"-", _MINUS),
                      (b".", _DOT), (string.ascii_letters.encode(), _LETTER), (b"_", _UNDERSCORE)):
    _KIND[list(_chars)] = _kind
# what a byte rules out for its word, OR-ed over the word
_NOT_NUMBER, _NOT_LABEL, _HAS_LETTER = 1, 2, 4
_FLAGS = np.zeros(8, dtype=np.uint8)
_FLAGS[[_LETTER, _UNDERSCORE, _OTHER]] = _NOT_NUMBER
_FLAGS[[_DOT, _OTHER]] |= _NOT_LABEL
_FLAGS[_LETTER] |= _HAS_LETTER
# a decimal of at most 15 digits is its digits (exact below 2**53) over a power of ten (exact up to
# 10**22): one correctly rounded division, the same double as float(text)
_FAST_DIGITS = 15
_POWERS_OF_TEN = np.array([float(10 ** k) for k in range(_FAST_DIGITS + 1)])

# line kinds
_BLANK, _LABEL_LINE, _SAMPLE, _MALFORMED = range(4)


@dataclass
class _Lines:
    kinds: npt.NDArray[np.uint8]      # one per line
    values: npt.NDArray[np.float64]   # the sample lines' values, sample lines x 6
    labels: list[str]      # the label lines' labels


def _read(path: Path, samples: int | None) -> tuple[npt.NDArray[np.float64], list[str], list[int]]:
    """Traces, labels and the line number of each label."""
    try:
        data = path.read_bytes()
    except OSError as error:
        raise DataFormatError(path, None, f"cannot read ({error.strerror})") from None
    suspect = data.translate(None, _TEXT_BYTES) or data.count(b"\r") != data.count(b"\r\n")  # fast checks first
    not_text = _NOT_TEXT.search(data) if suspect else None
    if not_text:
        raise _character_error(path, data, not_text.start())
    blocks = [_scan(block) for block in _blocks(data)]
    lines = _Lines(np.concatenate([b.kinds for b in blocks]) if blocks else np.zeros(0, dtype=np.uint8),
                   np.concatenate([b.values for b in blocks]) if blocks else np.zeros((0, len(MEASURED_TRACES))),
                   [label for b in blocks for label in b.labels])
    return _examples(path, data, lines, samples)


def _blocks(data: bytes) -> Iterator[bytes]:
    """The file in blocks of whole lines, about _BLOCK_BYTES each."""
    start = 0
    while start < len(data):
        end = data.find(b"\n", start + _BLOCK_BYTES)
        end = len(data) if end < 0 else end + 1
        yield data[start:end]
        start = end


def _scan(block: bytes) -> _Lines:
    """Kind of each line of `block` and the values of its sample lines (block: ASCII text, whole lines)."""
    lines = block.count(b"\n") + (not block.endswith(b"\n"))
    codes = np.frombuffer(block, dtype=np.uint8)
    kind = _KIND[codes]
    blank = kind <= _NEWLINE
    begins, finishes = ~blank, ~blank
    begins[1:] &= blank[:-1]
    finishes[:-1] &= blank[1:]
    starts, ends = np.flatnonzero(begins), np.flatnonzero(finishes)  # word w: bytes starts[w]..ends[w]
    line_of = np.searchsorted(np.flatnonzero(kind == _NEWLINE), starts)
    digit, dot = kind == _DIGIT, kind == _DOT
    beside_digits = np.zeros_like(dot)
    beside_digits[1:-1] = digit[:-2] & digit[2:]
    flags = _FLAGS[kind] | (((kind == _MINUS) & ~begins) | (dot & ~beside_digits)) * _NOT_NUMBER
    word_flags = np.bitwise_or.reduceat(flags, starts) if starts.size else np.zeros(0, dtype=np.uint8)
    digits_upto, dots_upto = np.cumsum(digit, dtype=np.int32), np.cumsum(dot, dtype=np.int32)
    digits = digits_upto[ends] - digits_upto[starts] + digit[starts]
    is_number = (word_flags & _NOT_NUMBER == 0) & (digits > 0) & (dots_upto[ends] - dots_upto[starts] <= 1)
    is_label = (word_flags & (_NOT_LABEL | _HAS_LETTER)) == _HAS_LETTER
    word = np.cumsum(begins, dtype=np.int32) - 1       # the word each byte belongs to
    values = _decimal_values(codes, starts, ends, word, digit, digits_upto, dot, is_number & (digits <= _FAST_DIGITS))
    for w in np.flatnonzero(is_number & (digits > _FAST_DIGITS)):
        values[w] = float(block[starts[w]:ends[w] + 1])
    in_range = is_number & (np.abs(values) <= MAX_ABS_VALUE)

    words_per_line = np.bincount(line_of, minlength=lines)
    numbers_per_line = np.bincount(line_of[in_range], minlength=lines)
    first_word = np.searchsorted(line_of, np.arange(lines))
    kinds = np.full(lines, _MALFORMED, dtype=np.uint8)
    kinds[words_per_line == 0] = _BLANK
    single = np.flatnonzero(words_per_line == 1)
    kinds[single[is_label[first_word[single]]]] = _LABEL_LINE
    kinds[(words_per_line == len(MEASURED_TRACES)) & (numbers_per_line == len(MEASURED_TRACES))] = _SAMPLE
    labels = [block[starts[w]:ends[w] + 1].decode("ascii") for w in first_word[kinds == _LABEL_LINE]]
    return _Lines(kinds, values[kinds[line_of] == _SAMPLE].reshape(-1, len(MEASURED_TRACES)), labels)


def _decimal_values(
    codes: npt.NDArray[np.uint8],
    starts: npt.NDArray[np.intp],
    ends: npt.NDArray[np.intp],
    word: npt.NDArray[np.int32],
    digit: npt.NDArray[np.bool_],
    digits_upto: npt.NDArray[np.int32],
    dot: npt.NDArray[np.bool_],
    fast: npt.NDArray[np.bool_],
) -> npt.NDArray[np.float64]:
    """The value of each word marked `fast` (a decimal of at most _FAST_DIGITS digits); 0 elsewhere."""
    at = np.flatnonzero(digit)
    at = at[fast[word[at]]]
    owner = word[at]
    after = digits_upto[ends[owner]] - digits_upto[at]  # digits after this one in its word
    mantissa = np.bincount(owner, weights=(codes[at] - ord("0")) * _POWERS_OF_TEN[after], minlength=starts.size)
    points = np.flatnonzero(dot)
    points = points[fast[word[points]]]
    fraction = np.zeros(starts.size, dtype=np.int64)
    fraction[word[points]] = digits_upto[ends[word[points]]] - digits_upto[points]
    values = np.where(fast, mantissa / _POWERS_OF_TEN[np.where(fast, fraction, 0)], 0.0)
    return np.where(codes[starts] == ord("-"), -values, values)


def _examples(
    path: Path, data: bytes, lines: _Lines, samples: int | None
) -> tuple[npt.NDArray[np.float64], list[str], list[int]]:
    """Group the lines into examples, or raise the error of the first line that does not fit."""
    kinds = lines.kinds
    index = np.arange(kinds.size)
    is_sample = kinds == _SAMPLE
    others = np.flatnonzero(~is_sample)
    heads = np.flatnonzero(kinds == _LABEL_LINE)
    tails = np.append(others, kinds.size)[np.searchsorted(others, heads, side="right")]  # the line after the samples
    counts = tails - heads - 1
    expected = samples if samples is not None else int(counts[0]) if heads.size else 0
    before = np.maximum.accumulate(np.where(is_sample, -1, index))  # the last line that is not a sample, at or before
    head_of = np.where(before >= 0, kinds[np.maximum(before, 0)], _BLANK)
    # (line index where found, rank among errors found on one line, a maker of the error)
    errors: list[tuple[int, int, Callable[[], DataFormatError]]] = []
    malformed = np.flatnonzero(kinds == _MALFORMED)
    if malformed.size:
        m = int(malformed[0])
        in_example = m > 0 and head_of[m - 1] == _LABEL_LINE
        errors.append((m, 0, lambda: _line_error(path, data, m, in_example)))
    orphans = np.flatnonzero(is_sample & (head_of != _LABEL_LINE))
    if orphans.size:
        o = int(orphans[0])
        errors.append((o, 0, lambda: DataFormatError(path, o + 1, "sample line without a class label before it", 1)))
    wrong = np.flatnonzero((counts != expected) | (counts == 0))
    if wrong.size:
        k = int(wrong[0])
        found = f"{counts[k]} samples, expected {expected}" if counts[k] else "no samples"
        errors.append((int(tails[k]), 1, lambda: DataFormatError(path, int(heads[k]) + 1,
                                                                 f"example {lines.labels[k]!r} has {found}")))
    if errors:
        raise min(errors, key=lambda e: e[:2])[2]()
    if not heads.size:
        raise DataFormatError(path, 1, "no examples")
    traces = lines.values.reshape(heads.size, expected, len(MEASURED_TRACES))
    return traces, lines.labels, (heads + 1).tolist()


def _line_error(path: Path, data: bytes, index: int, in_example: bool) -> DataFormatError:
    """What is wrong with line `index` (0-based), which is neither blank, a label nor a sample."""
    newlines = np.flatnonzero(np.frombuffer(data, dtype=np.uint8) == ord("\n"))
    start = int(newlines[index - 1]) + 1 if index else 0
    end = int(newlines[index]) if index < newlines.size else len(data)
    text = data[start:end].decode("ascii")
    number = index + 1
    words = [(m.start() + 1, m.group()) for m in _WORD.finditer(text)]
    column, first = words[0]
    if len(words) == 1 and not _NUMBER.fullmatch(first):
        return DataFormatError(path, number, f"not a class label: {first[:40]!r} ({_LABEL_FORM})", column)
    if not in_example:
        if _NUMBER.fullmatch(first):
            return DataFormatError(path, number, "sample line without a class label before it", column)
        return DataFormatError(path, number, f"expected a class label (one word), found {text.strip()[:40]!r}", column)
    if len(words) != len(MEASURED_TRACES):
        return DataFormatError(path, number, f"expected {len(MEASURED_TRACES)} values, found {len(words)}", column)
    for column, word in words:
        if not _NUMBER.fullmatch(word):
            return DataFormatError(path, number, f"not a number: {word[:40]!r} ({_NUMBER_FORM})", column)
        if abs(float(word)) > MAX_ABS_VALUE:
            return DataFormatError(path, number, f"value {word[:40]} is out of range "
                                                 f"(at most {MAX_ABS_VALUE:.0f} in absolute value)", column)
    raise AssertionError(f"{path}:{number}: the vectorised scan and the line check disagree on {text!r}")


def _character_error(path: Path, data: bytes, offset: int) -> DataFormatError:
    """The error for the first byte that is not ASCII text (everything before it is)."""
    start = data.rfind(b"\n", 0, offset) + 1
    byte = data[offset]
    if byte == ord("\r"):
        what = "a carriage return not followed by a line feed"
    elif byte < 0x80:
        what = f"control character {chr(byte)!r}"
    else:
        char = data[offset:offset + 4].decode("utf-8", "replace")[0]
        what = f"non-ASCII character {char!r} (U+{ord(char):04X})" if char != "\ufffd" else f"byte 0x{byte:02x}, not text"
    return DataFormatError(path, data.count(b"\n", 0, offset) + 1, f"{what}: a data file is ASCII text",
                           offset - start + 1)


def read_problem(
    paths: str | os.PathLike[str] | Iterable[str | os.PathLike[str]],
    attribute_names: Sequence[str] | None = None,
    samples: int | None = SAMPLES_PER_TRACE,
) -> Problem:
    """One problem from one file, or from several files holding the same traces (one attribute per file)."""
    files = [Path(p) for p in ([paths] if isinstance(paths, (str, os.PathLike)) else paths)]
    if not files:
        raise ValueError("no data file given")
    if attribute_names is None:
        attribute_names = ["class"] if len(files) == 1 else [_attribute_name(p) for p in files]
    if len(set(attribute_names)) != len(attribute_names):
        raise ValueError(f"attribute names must differ: {attribute_names}")
    traces, labels, _ = _read(files[0], samples)
    all_labels = {attribute_names[0]: labels}
    for path, name in zip(files[1:], attribute_names[1:]):
        other, other_labels, label_lines = _read(path, samples)
        if other.shape != traces.shape:
            raise DataFormatError(path, 1, f"{len(other)} examples of {other.shape[1]} samples, but {files[0]} "
                                           f"has {len(traces)} of {traces.shape[1]}: not the same traces")
        differing = np.flatnonzero(np.any(other != traces, axis=(1, 2)))
        if differing.size:
            raise DataFormatError(path, label_lines[int(differing[0])],
                                  f"example {int(differing[0])} has other traces than in {files[0]}")
        all_labels[name] = other_labels
    return Problem(traces, {k: np.asarray(v, dtype=object) for k, v in all_labels.items()},
                   sources=tuple(str(p) for p in files))


def _attribute_name(path: Path) -> str:
    name = path.name
    for suffix in (".txt", ".data"):
        name = name.removesuffix(suffix)
    return name


def format_examples(traces: npt.ArrayLike, labels: Sequence[object] | npt.NDArray[np.object_]) -> str:
    """The text of a data file laid out exactly as the UCI files are: a label line, one line per
    sample (each value after a tab), two blank lines between examples, none after the last (the
    real `lp1.data.txt` is reproduced byte for byte). ValueError for what the reader would refuse."""
    traces = np.asarray(traces, dtype=float)
    if traces.ndim != 3 or traces.shape[2] != len(MEASURED_TRACES):
        raise ValueError(f"traces must be examples x samples x {len(MEASURED_TRACES)}, got shape {traces.shape}")
    if len(traces) != len(labels):
        raise ValueError(f"{len(traces)} traces but {len(labels)} labels")
    outside = np.argwhere(~(np.abs(traces) <= MAX_ABS_VALUE))  # NaN is outside too
    if outside.size:
        example, sample, trace = outside[0]
        raise ValueError(f"example {example}, sample {sample}: {MEASURED_TRACES[trace]} = {traces[example, sample, trace]} "
                         f"cannot be written: values must be finite, at most {MAX_ABS_VALUE:.0f} in absolute value")
    blocks = []
    for example, label in zip(traces, labels):
        label = str(label)
        if not _LABEL.fullmatch(label):
            raise ValueError(f"label {label!r} cannot be written: {_LABEL_FORM}")
        rows = "".join("\t" + "\t".join(_format_number(v) for v in row) + "\n" for row in example)
        blocks.append(f"{label}\n{rows}")
    return "\n\n".join(blocks)


def _format_number(value: float) -> str:
    """An integer as the UCI files write it; any other value as the shortest decimal that reads back to it."""
    return str(int(value)) if value.is_integer() else np.format_float_positional(value, unique=True, trim="-")


def write_examples(
    path: str | os.PathLike[str], traces: npt.ArrayLike, labels: Sequence[object] | npt.NDArray[np.object_]
) -> None:
    """Write a data file atomically (see golog.files)."""
    write_atomically(path, format_examples(traces, labels))
