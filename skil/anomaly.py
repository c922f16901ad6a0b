"""Anomaly identification on multimodal signals: an HMM of nominal runs and a threshold on how
likely each new sample is under it (seed 002: introspection by the likelihood of an HMM).

    detector = HMMAnomalyDetector(n_states=5).fit(nominal_runs, held_out_nominal_runs)
    detector.flag(run)                  # index of the first anomalous sample, or None
    online = detector.online(); online.update(sample)   # the same, sample by sample: True once flagged

The signals are scaled to [-1, 1] by the largest absolute value of each channel in the training
runs (seed 002, Appendix E 1.2). A run's score at sample t is the mean, over the last `window`
samples, of log p(x_t | x_1..x_t-1) under the HMM: a sample the nominal runs make unlikely pulls
it down at once, whatever the run's length. The threshold is learned from held-out nominal runs
only: their lowest score, lowered by `margin` times the spread (standard deviation) of their
scores; no anomalous run is ever seen in training.
"""
from __future__ import annotations

from collections import deque
from collections.abc import Iterable, Mapping
from typing import Any, TypedDict

import numpy as np
import numpy.typing as npt

from .classifier import FloatArray
from .errors import SkilError
from .hmm import GaussianHMM, _runs


class DetectorData(TypedDict):
    """`HMMAnomalyDetector.to_dict()`: a fitted detector as plain data (JSON)."""

    n_states: int
    covariance: str
    window: int
    margin: float
    threshold: float
    scale: list[float]
    startprob: list[float]
    transmat: list[list[float]]
    means: list[list[float]]
    covars: list[list[float]] | list[list[list[float]]]


class MaxAbsScaler:
    """Scale each channel by its largest absolute value in the training runs (to [-1, 1] there)."""

    scale_: FloatArray

    def fit(self, runs: Iterable[npt.ArrayLike]) -> MaxAbsScaler:
        data = np.concatenate(_runs(runs))
        peak = np.abs(data).max(axis=0)
        self.scale_ = np.where(peak > 0, peak, 1.0)
        return self

    def transform(self, run: npt.ArrayLike) -> FloatArray:
        return np.asarray(run, dtype=float) / self.scale_


class HMMAnomalyDetector:
    """Flags the samples of a run that the HMM of nominal runs finds too unlikely."""

    scaler_: MaxAbsScaler
    hmm_: GaussianHMM
    threshold_: float

    def __init__(self, n_states: int = 5, covariance: str = "diag", window: int = 3, margin: float = 1.0,
                 n_iter: int = 30, random_state: int = 0) -> None:
        if window < 1:
            raise SkilError(f"the score window is at least one sample, not {window}")
        self.n_states, self.covariance, self.window, self.margin = n_states, covariance, window, margin
        self.n_iter, self.random_state = n_iter, random_state

    def fit(self, nominal_runs: Iterable[npt.ArrayLike], held_out_runs: Iterable[npt.ArrayLike]) -> HMMAnomalyDetector:
        """Learn the HMM from `nominal_runs` and the threshold from `held_out_runs` (nominal too)."""
        nominal = _runs(nominal_runs)
        held_out = _runs(held_out_runs, nominal[0].shape[1])
        self.scaler_ = MaxAbsScaler().fit(nominal)
        self.hmm_ = GaussianHMM(self.n_states, self.covariance, self.n_iter,
                                random_state=self.random_state).fit([self.scaler_.transform(r) for r in nominal])
        scores = np.concatenate([self.scores(r)[self.window - 1:] for r in held_out])
        self.threshold_ = float(scores.min() - self.margin * scores.std())
        return self

    def scores(self, run: npt.ArrayLike) -> FloatArray:
        """The run's score at each sample (higher: more like the nominal runs)."""
        if not hasattr(self, "hmm_"):
            raise SkilError("the anomaly detector has not been fitted yet")
        increments = self.hmm_.increments(self.scaler_.transform(_runs([run], len(self.scaler_.scale_))[0]))
        sums = np.cumsum(np.concatenate([[0.0], increments]))
        t = np.arange(1, len(increments) + 1)
        lo = np.maximum(t - self.window, 0)
        return (sums[t] - sums[lo]) / (t - lo)

    def flag(self, run: npt.ArrayLike) -> int | None:
        """The first sample whose score is below the threshold, or None for a nominal run."""
        self._check_fitted()
        start = self.window - 1
        below = np.flatnonzero(self.scores(run)[start:] < self.threshold_)
        return int(below[0]) + start if len(below) else None

    def to_dict(self) -> DetectorData:
        """The fitted detector as plain data (JSON)."""
        self._check_fitted()
        h = self.hmm_
        return {"n_states": self.n_states, "covariance": self.covariance, "window": self.window,
                "margin": self.margin, "threshold": self.threshold_, "scale": self.scaler_.scale_.tolist(),
                "startprob": h.startprob_.tolist(), "transmat": h.transmat_.tolist(), "means": h.means_.tolist(),
                "covars": h.covars_.tolist()}

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> HMMAnomalyDetector:
        """A detector from `to_dict`'s data (SkilError naming what is wrong)."""
        try:
            detector = cls(int(data["n_states"]), str(data["covariance"]), int(data["window"]), float(data["margin"]))
            hmm = GaussianHMM(detector.n_states, detector.covariance)
            hmm.startprob_, hmm.transmat_ = np.asarray(data["startprob"], float), np.asarray(data["transmat"], float)
            hmm.means_, hmm.covars_ = np.asarray(data["means"], float), np.asarray(data["covars"], float)
            scaler = MaxAbsScaler()
            scaler.scale_ = np.asarray(data["scale"], float)
            k, d = hmm.means_.shape
            shapes = {"startprob": (hmm.startprob_.shape, (k,)), "transmat": (hmm.transmat_.shape, (k, k)),
                      "covars": (hmm.covars_.shape, (k, d) if detector.covariance == "diag" else (k, d, d)),
                      "scale": (scaler.scale_.shape, (d,))}
            bad = [name for name, (have, want) in shapes.items() if have != want]
            if bad or k != detector.n_states:
                raise ValueError(f"{', '.join(bad) or 'means'} of the wrong shape")
            arrays = (hmm.startprob_, hmm.transmat_, hmm.means_, hmm.covars_, scaler.scale_)
            if not all(np.isfinite(a).all() for a in arrays) or not np.isfinite(float(data["threshold"])):
                raise ValueError("values that are not finite numbers")
        except (KeyError, TypeError, ValueError) as error:
            raise SkilError(f"not an anomaly detector: {type(error).__name__}: {error}") from None
        detector.hmm_, detector.scaler_, detector.threshold_ = hmm, scaler, float(data["threshold"])
        return detector

    def online(self) -> OnlineDetector:
        self._check_fitted()
        return OnlineDetector(self)

    def _check_fitted(self) -> None:
        if not hasattr(self, "threshold_"):
            raise SkilError("the anomaly detector has not been fitted yet")


class OnlineDetector:
    """The detector run on a live stream: `update(sample)` is True from the first flagged sample on."""

    def __init__(self, detector: HMMAnomalyDetector) -> None:
        self.detector = detector
        self.filter = detector.hmm_.filter()
        self.recent: deque[float] = deque(maxlen=detector.window)
        self.count = 0
        self.flagged_at: int | None = None
        self.score = 0.0

    def update(self, sample: npt.ArrayLike) -> bool:
        x = self.detector.scaler_.transform(np.asarray(sample, dtype=float))
        self.recent.append(self.filter.update(x))
        self.score = sum(self.recent) / len(self.recent)
        if self.flagged_at is None and self.count >= self.detector.window - 1 and \
                self.score < self.detector.threshold_:
            self.flagged_at = self.count
        self.count += 1
        return self.flagged_at is not None
