"""The nominal behaviour envelope of a trace: mean +- k standard deviations per sample and channel
over nominal runs (seed 000's monitoring model, kept minimal for plotting)."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class Envelope:
    k: float = 1.0

    def fit(self, traces) -> "Envelope":
        """Learn from an (runs, samples, channels) array of nominal traces."""
        t = np.asarray(traces, float)
        if t.ndim != 3 or len(t) < 2:
            raise ValueError("an envelope needs at least two nominal traces of shape (samples, channels)")
        self.mean_ = t.mean(axis=0)
        self.std_ = t.std(axis=0, ddof=1)
        return self

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        return self.mean_ - self.k * self.std_, self.mean_ + self.k * self.std_

    def outside(self, trace) -> np.ndarray:
        """Boolean mask of the values of `trace` outside the envelope."""
        lo, hi = self.bounds()
        t = np.asarray(trace, float)
        return (t < lo) | (t > hi)
