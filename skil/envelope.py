"""The nominal behaviour envelope used for monitoring (seed 000, section 2).

From nominal runs, the typical behaviour of each feature is the band between the average minus k
standard deviations and the average plus k standard deviations. The envelope is learned over runs
of any shape: traces (samples x measured traces), as in the seed, or feature vectors (the F2
features of an operation's trace, as the supervisor's monitoring profiles use). A run is checked
against the band; the first excursion says which feature left it and, for traces, when.

This is the one envelope of the project: the cell's pictures and the supervisor's monitor use it.
"""
from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from .data import MEASURED_TRACES


@dataclass(frozen=True)
class Excursion:
    feature: str
    sample: int | None          # None for a run that is a feature vector
    value: float
    low: float
    high: float

    def __str__(self) -> str:
        side = "below" if self.value < self.low else "above"
        when = f" at sample {self.sample}" if self.sample is not None else ""
        return (f"{self.feature} left the nominal band{when}: {self.value:g} is {side} "
                f"[{self.low:g}, {self.high:g}]")


class Envelope:
    """mean ± k·std per position of a run (sample and feature, or feature); `min_width` (a number
    or an array shaped like a run) keeps a nearly constant feature from flagging noise."""

    def __init__(
        self, k: float = 1.0, min_width: npt.ArrayLike = 0.0, feature_names: Iterable[str] = MEASURED_TRACES
    ) -> None:
        self.k = k
        self.min_width = min_width
        self.feature_names = tuple(feature_names)

    def fit(self, runs: npt.ArrayLike) -> Envelope:
        """runs: nominal runs stacked on the first axis (runs x samples x features, or runs x features)."""
        runs = np.asarray(runs, dtype=float)
        if runs.ndim not in (2, 3) or len(runs) < 2:
            raise ValueError(f"need at least two nominal runs as runs x samples x features or runs x features, "
                             f"got shape {runs.shape}")
        if runs.shape[-1] != len(self.feature_names):
            raise ValueError(f"{runs.shape[-1]} features but {len(self.feature_names)} feature names")
        self.n_runs_ = len(runs)
        self.mean_ = runs.mean(axis=0)
        self.std_ = runs.std(axis=0, ddof=1)
        half = np.maximum(self.k * self.std_, self.min_width)
        self.low_ = self.mean_ - half
        self.high_ = self.mean_ + half
        return self

    def outside(self, run: npt.ArrayLike) -> npt.NDArray[np.bool_]:
        """Boolean, shaped like a run: where it is out of the band."""
        run = np.asarray(run, dtype=float)
        if run.shape != self.mean_.shape:
            raise ValueError(f"run has shape {run.shape}, the envelope {self.mean_.shape}")
        return (run < self.low_) | (run > self.high_)

    def check(self, run: npt.ArrayLike) -> list[Excursion]:
        """Every excursion, in time order then feature order (empty: the run is nominal)."""
        run = np.asarray(run, dtype=float)
        mask = self.outside(run)
        if run.ndim == 1:
            return [Excursion(self.feature_names[f], None, float(run[f]), float(self.low_[f]), float(self.high_[f]))
                    for f in np.flatnonzero(mask)]
        samples, features = np.nonzero(mask)
        return [Excursion(self.feature_names[f], int(s), float(run[s, f]), float(self.low_[s, f]),
                          float(self.high_[s, f]))
                for s, f in zip(samples, features)]

    def first_excursion(self, run: npt.ArrayLike) -> Excursion | None:
        found = self.check(run)
        return found[0] if found else None
