"""A classifier of raw traces: feature construction followed by a learner.

This is what the supervisor calls on a failure: `predict_one(trace)` takes one example's traces
(samples x 6, Fx Fy Fz Tx Ty Tz) and returns its class, or a dict of attribute values for a
hierarchical problem.
"""
from __future__ import annotations

import numpy as np
import numpy.typing as npt

from .classifier import Classifier, LabelArray, LabelsLike, Prediction
from .evaluation import make_model
from .features import FeatureSpace
from .induction import SKIL
from .interpolation import concat_labels
from .interpolation import interpolate as interpolate_examples
from .spec import ProblemSpec


class TraceClassifier:
    """strategy/traces: the feature space; algorithm: skil, qstar, 1nn, knn or forest."""

    space_: FeatureSpace
    feature_names_: list[str]
    model_: Classifier

    def __init__(self, algorithm: str = "skil", strategy: str = "F2+F3", traces: int = 14,
                 interpolate: bool = False, spec: ProblemSpec | None = None, **options: int | bool) -> None:
        self.algorithm = algorithm
        self.strategy = strategy
        self.traces = traces
        self.interpolate = interpolate
        self.spec = spec
        self.options = options

    def fit(self, traces: npt.ArrayLike, y: LabelsLike) -> TraceClassifier:
        """traces: examples x samples x 6; y: labels, or a dict attribute -> labels."""
        traces = np.asarray(traces, dtype=float)
        self.space_ = FeatureSpace.parse(self.strategy, self.traces)
        if self.interpolate:
            generated = interpolate_examples(traces, y)
            traces = np.concatenate([traces, generated.traces])
            y = concat_labels(y, generated.labels)
        X, self.feature_names_ = self.space_.transform_with_names(traces)
        self.model_ = model = make_model(self.algorithm, self.spec, **self.options)
        if isinstance(model, SKIL):  # names make the taxonomy and rules readable
            model.fit(X, y, feature_names=self.feature_names_)
        else:
            model.fit(X, y)
        return self

    def predict(self, traces: npt.ArrayLike) -> LabelArray:
        return self.model_.predict(self.space_.transform(np.asarray(traces, dtype=float)))

    def predict_one(self, trace: npt.ArrayLike) -> Prediction:
        trace = np.asarray(trace, dtype=float)
        if trace.ndim != 2:
            raise ValueError(f"one example's traces are samples x 6, got shape {trace.shape}")
        return self.model_.predict_one(self.space_.transform(trace[None])[0])
