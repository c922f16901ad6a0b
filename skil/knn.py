"""k-nearest-neighbour classification with the Euclidean distance (seed 000, section 3.2)."""
from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import numpy.typing as npt

from .classifier import FloatArray, IndexArray, LabelArray, LabelsLike, Prediction


def squared_distances(a: npt.ArrayLike, b: npt.ArrayLike) -> FloatArray:
    """Squared Euclidean distances between the rows of a and of b (clipped at 0)."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    d = (a * a).sum(1)[:, None] + (b * b).sum(1)[None, :] - 2.0 * a @ b.T
    return np.maximum(d, 0.0)


class ExactDistances:
    """Squared distances to the rows of `b`, exact for integer data (so that ties are real ties): by
    a matrix product when every partial sum is an integer below 2**53 (as for the raw samples of the
    UCI files), else as sums of squared differences. What depends on b alone is computed once."""

    def __init__(self, b: npt.ArrayLike) -> None:
        self.b = np.asarray(b, dtype=float)
        self.largest = _largest_integer(self.b)
        self.norms = (self.b * self.b).sum(1)

    def __call__(self, a: npt.ArrayLike) -> FloatArray:
        a = np.asarray(a, dtype=float)
        largest = _largest_integer(a)
        if largest is not None and self.largest is not None and a.shape[1] * (largest + self.largest) ** 2 < 2.0 ** 53:
            return (a * a).sum(1)[:, None] + self.norms[None, :] - 2.0 * a @ self.b.T
        b = self.b
        out = np.empty((len(a), len(b)))
        step = max(1, 2_000_000 // max(1, b.size))  # bound the temporary's memory
        for start in range(0, len(a), step):
            diff = a[start:start + step, None, :] - b[None, :, :]
            out[start:start + step] = np.einsum("ijk,ijk->ij", diff, diff)
        return out


def _largest_integer(x: FloatArray) -> float | None:
    """The largest magnitude in x if x holds only integers, else None."""
    if not x.size or not np.all(np.isfinite(x)) or not np.array_equal(x, np.round(x)):
        return None
    return float(np.abs(x).max())


def exact_squared_distances(a: npt.ArrayLike, b: npt.ArrayLike) -> FloatArray:
    """Squared distances between the rows of a and of b, exact for integer data (see ExactDistances)."""
    return ExactDistances(b)(a)


def vote(neighbour_labels: LabelArray, classes: LabelArray) -> LabelArray:
    """Most frequent label in each row; ties go to the nearer neighbour (the first in the row)."""
    k = neighbour_labels.shape[1]
    if k == 1:
        return neighbour_labels[:, 0]
    codes = np.searchsorted(classes, neighbour_labels)
    counts = np.zeros((len(codes), len(classes)), dtype=int)
    np.add.at(counts, (np.arange(len(codes))[:, None], codes), 1)
    best = counts.max(axis=1, keepdims=True)
    is_best = counts[np.arange(len(codes))[:, None], codes] == best
    first = np.argmax(is_best, axis=1)
    return neighbour_labels[np.arange(len(codes)), first]


def nearest(d: FloatArray, k: int) -> IndexArray:
    """Column indices of the k smallest entries per row; ties go to the lower index."""
    if k == 1:
        return np.argmin(d, axis=1)[:, None]
    return np.argsort(d, axis=1, kind="stable")[:, :k]


class KNearestNeighbours:
    """k-NN; `standardize` rescales each feature to zero mean and unit deviation on the training set."""

    mean_: FloatArray
    scale_: FloatArray
    X_: FloatArray
    y_: LabelArray
    classes_: LabelArray

    def __init__(self, k: int = 1, standardize: bool = False) -> None:
        self.k = k
        self.standardize = standardize

    def fit(self, X: npt.ArrayLike, y: LabelsLike) -> KNearestNeighbours:
        """Remember the examples; `y` is an array of labels (k-NN learns one attribute)."""
        if isinstance(y, Mapping):
            raise TypeError("k-NN learns one attribute: give an array of labels, not a dict of attributes")
        X = np.asarray(X, dtype=float)
        y = np.asarray(y, dtype=object)
        if len(X) != len(y) or len(X) == 0:
            raise ValueError(f"{len(X)} examples and {len(y)} labels")
        self.mean_ = X.mean(axis=0) if self.standardize else np.zeros(X.shape[1])
        scale = X.std(axis=0) if self.standardize else np.ones(X.shape[1])
        self.scale_ = np.where(scale > 0, scale, 1.0)
        self.X_ = (X - self.mean_) / self.scale_
        self.y_ = y
        self.classes_ = np.array(sorted(set(y.tolist())), dtype=object)
        return self

    def transform(self, X: npt.ArrayLike) -> FloatArray:
        return (np.asarray(X, dtype=float) - self.mean_) / self.scale_

    def predict(self, X: npt.ArrayLike) -> LabelArray:
        d = exact_squared_distances(self.transform(X), self.X_)
        return vote(self.y_[nearest(d, min(self.k, len(self.y_)))], self.classes_)

    def predict_one(self, x: npt.ArrayLike) -> Prediction:
        return self.predict(np.asarray(x, dtype=float)[None, :])[0]
