"""What the learners have in common: the types of labels and predictions, and `Classifier`, the
protocol SKIL, SKILForest, QStar and KNearestNeighbours follow (what `evaluation.make_model` gives
and `diagnoser.TraceClassifier` wraps)."""
from __future__ import annotations

from collections.abc import Mapping
from typing import Protocol, Self, TypeAlias

import numpy as np
import numpy.typing as npt

FloatArray: TypeAlias = npt.NDArray[np.float64]
IndexArray: TypeAlias = npt.NDArray[np.intp]
LabelArray: TypeAlias = npt.NDArray[np.object_]  # labels (str; None where an attribute does not apply)
Labels: TypeAlias = LabelArray | dict[str, LabelArray]  # one attribute's labels, or each attribute's
LabelsLike: TypeAlias = npt.ArrayLike | Mapping[str, npt.ArrayLike]  # what `fit` takes as labels
Label: TypeAlias = str
# one example's class (None: the attribute does not apply), or its value of each attribute
Prediction: TypeAlias = Label | None | dict[str, Label | None]


class Classifier(Protocol):
    """A learner: `fit` to examples (rows of X) and their labels, then classify rows of features.

    A learner of one attribute (k-NN, Q*) takes an array of labels; SKIL and SKILForest also a
    dict attribute -> labels, and then predict examples x attributes."""

    def fit(self, X: npt.ArrayLike, y: LabelsLike) -> Self: ...

    def predict(self, X: npt.ArrayLike) -> LabelArray: ...

    def predict_one(self, x: npt.ArrayLike) -> Prediction: ...
