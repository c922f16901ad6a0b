"""Feature construction strategies F1 to F4 of seed 000, section 4.2, over 6 or 14 traces.

F1  the raw values of each trace.
F2  each trace cut into three sub-intervals of five samples: their averages and slopes, and the
    trace's monotonicity (increases minus decreases between consecutive samples).
F3  the same with five sub-intervals of three samples: their averages and the monotonicity
    (see docs/skil.md for why F3 keeps no slopes: it is the reading that reproduces Table I).
F4  the magnitudes of the trace's FFT (eight harmonics for 15 samples).

A combination such as ``F1+F2+F3`` (or ``F1+2+3``) is the union of the strategies' features; the
monotonicity, defined the same way in F2 and F3, is one feature.
"""
from __future__ import annotations

import re
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from .classifier import FloatArray
from .data import MEASURED_TRACES

DERIVED_TRACES = ("Fxy", "Fyz", "Fxz", "Fxyz", "Txy", "Tyz", "Txz", "Txyz")
ALL_TRACES = MEASURED_TRACES + DERIVED_TRACES
STRATEGIES = ("F1", "F2", "F3", "F4")


def expand_traces(traces: npt.ArrayLike, count: int = 6) -> FloatArray:
    """The 6 measured traces, or those plus the 2D and 3D magnitudes of force and torque (14)."""
    traces = np.asarray(traces, dtype=float)
    if count == 6:
        return traces
    if count != 14:
        raise ValueError(f"traces must be 6 or 14, not {count}")
    derived = []
    for offset in (0, 3):  # forces, then torques
        x, y, z = (traces[:, :, offset + i] for i in range(3))
        derived += [np.hypot(x, y), np.hypot(y, z), np.hypot(x, z), np.sqrt(x * x + y * y + z * z)]
    return np.concatenate([traces, np.stack(derived, axis=2)], axis=2)


def parse_strategy(text: str) -> tuple[str, ...]:
    """``F2+F3`` or ``F2+3`` -> ('F2', 'F3'), in canonical order."""
    parts = [p.strip() for p in str(text).upper().split("+")]
    if not parts or any(not re.fullmatch(r"F?[1-4]", p) for p in parts):
        raise ValueError(f"strategy {text!r}: expected codes F1..F4 joined by '+', e.g. F2+F3 or F1+2+3")
    codes = {"F" + p.lstrip("F") for p in parts}
    return tuple(s for s in STRATEGIES if s in codes)


def strategy_label(strategies: tuple[str, ...]) -> str:
    """The seed's short label: ('F1','F2','F3') -> 'F1+2+3'."""
    return strategies[0] + "".join("+" + s[1:] for s in strategies[1:])


def _sub_interval_slopes(blocks: FloatArray) -> FloatArray:
    """Least-squares slope (per sample) of each block along the last axis."""
    t = np.arange(blocks.shape[-1], dtype=float)
    t -= t.mean()
    return (blocks * t).sum(axis=-1) / (t * t).sum()


def _blocks(values: FloatArray, parts: int) -> FloatArray:
    n, samples, traces = values.shape
    if samples % parts:
        raise ValueError(f"{samples} samples cannot be cut into {parts} equal sub-intervals")
    # examples x traces x parts x samples-per-part
    return values.transpose(0, 2, 1).reshape(n, traces, parts, samples // parts)


def _monotonicity(values: FloatArray) -> FloatArray:
    steps = np.sign(np.diff(values, axis=1))
    return steps.sum(axis=1)  # increases minus decreases, per trace


def _strategy_blocks(code: str, values: FloatArray, names: tuple[str, ...]) -> Iterator[tuple[list[str], FloatArray]]:
    """(feature names, matrix examples x features) blocks of one strategy."""
    n, samples, _ = values.shape
    if code == "F1":
        yield [f"{t}@{i}" for t in names for i in range(samples)], values.transpose(0, 2, 1).reshape(n, -1)
    elif code in ("F2", "F3"):
        parts = 3 if code == "F2" else 5
        blocks = _blocks(values, parts)
        averages = blocks.mean(axis=-1)
        columns = [averages]
        labels = [[f"{t}.avg{parts}_{i}" for i in range(parts)] for t in names]
        if code == "F2":
            columns.append(_sub_interval_slopes(blocks))
            labels = [row + [f"{t}.slope{parts}_{i}" for i in range(parts)] for row, t in zip(labels, names)]
        per_trace = np.concatenate(columns, axis=2).reshape(n, -1)
        yield [name for row in labels for name in row], per_trace
        yield [f"{t}.mono" for t in names], _monotonicity(values)
    elif code == "F4":
        magnitudes = np.abs(np.fft.rfft(values, axis=1))  # examples x harmonics x traces
        harmonics = magnitudes.shape[1]
        yield [f"{t}.fft{i}" for t in names for i in range(harmonics)], magnitudes.transpose(0, 2, 1).reshape(n, -1)
    else:
        raise ValueError(f"unknown strategy {code!r}")


@dataclass(frozen=True)
class FeatureSpace:
    """A strategy combination over 6 or 14 traces; `transform` maps traces to a feature matrix."""

    strategies: tuple[str, ...] = ("F1",)
    traces: int = 6

    @classmethod
    def parse(cls, strategy: str, traces: int = 6) -> FeatureSpace:
        return cls(parse_strategy(strategy), traces)

    @property
    def label(self) -> str:
        return strategy_label(self.strategies)

    def transform_with_names(self, traces: npt.ArrayLike) -> tuple[FloatArray, list[str]]:
        values = expand_traces(traces, self.traces)
        names = ALL_TRACES[: self.traces]
        columns: list[FloatArray] = []
        labels: list[str] = []
        seen: set[str] = set()
        for code in self.strategies:
            for block_names, block in _strategy_blocks(code, values, names):
                keep = [i for i, name in enumerate(block_names) if name not in seen]
                seen.update(block_names)
                columns.append(block[:, keep])
                labels += [block_names[i] for i in keep]
        return np.concatenate(columns, axis=1), labels

    def transform(self, traces: npt.ArrayLike) -> FloatArray:
        return self.transform_with_names(traces)[0]

    def feature_names(self, samples: int = 15) -> list[str]:
        return self.transform_with_names(np.zeros((1, samples, 6)))[1]

    def count(self, samples: int = 15) -> int:
        return len(self.feature_names(samples))
