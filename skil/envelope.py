"""The nominal behaviour envelope used for monitoring (seed 000, section 2).

From traces of nominal runs, the typical behaviour of each feature at each sample is the band
between the average minus k standard deviations and the average plus k standard deviations.
A trace is checked against the band; the first excursion says which feature left it and when.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .data import MEASURED_TRACES


@dataclass(frozen=True)
class Excursion:
    feature: str
    sample: int
    value: float
    low: float
    high: float

    def __str__(self) -> str:
        side = "below" if self.value < self.low else "above"
        return (f"{self.feature} left the nominal band at sample {self.sample}: {self.value:g} is {side} "
                f"[{self.low:g}, {self.high:g}]")


class Envelope:
    """mean ± k·std per sample and feature; `min_width` keeps a constant nominal feature from flagging noise."""

    def __init__(self, k: float = 1.0, min_width: float = 0.0, feature_names=MEASURED_TRACES):
        self.k = k
        self.min_width = min_width
        self.feature_names = tuple(feature_names)

    def fit(self, traces):
        """traces: runs x samples x features of nominal behaviour."""
        traces = np.asarray(traces, dtype=float)
        if traces.ndim != 3 or len(traces) < 2:
            raise ValueError(f"need at least two nominal runs as runs x samples x features, got shape {traces.shape}")
        if traces.shape[2] != len(self.feature_names):
            raise ValueError(f"{traces.shape[2]} features but {len(self.feature_names)} feature names")
        self.mean_ = traces.mean(axis=0)
        half = np.maximum(self.k * traces.std(axis=0, ddof=1), self.min_width)
        self.low_ = self.mean_ - half
        self.high_ = self.mean_ + half
        return self

    def outside(self, trace) -> np.ndarray:
        """Boolean samples x features: where the trace is out of the band."""
        trace = np.asarray(trace, dtype=float)
        if trace.shape != self.mean_.shape:
            raise ValueError(f"trace has shape {trace.shape}, the envelope {self.mean_.shape}")
        return (trace < self.low_) | (trace > self.high_)

    def check(self, trace) -> list[Excursion]:
        """Every excursion, in time order then feature order (empty: the trace is nominal)."""
        trace = np.asarray(trace, dtype=float)
        samples, features = np.nonzero(self.outside(trace))
        return [Excursion(self.feature_names[f], int(s), float(trace[s, f]), float(self.low_[s, f]), float(self.high_[s, f]))
                for s, f in zip(samples, features)]

    def first_excursion(self, trace) -> Excursion | None:
        found = self.check(trace)
        return found[0] if found else None
