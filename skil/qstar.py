"""Q*: supervised clustering into class prototypes (seed 000, section 3.2; TOOLDIAG's Q*).

Learning starts from one prototype per class (its mean). Each pass visits the training examples in
order; an example the current prototypes misclassify becomes a new prototype of its class. Then every
prototype moves to the mean of the examples of its class that are nearest to it (a prototype left
with none is dropped). Passes repeat until no prototype is added and no example changes prototype
(the prototypes are then fixed), or `max_passes`. New examples get the class of the nearest prototype.
"""
from __future__ import annotations

import numpy as np
import numpy.typing as npt

from .classifier import FloatArray, IndexArray, LabelArray, LabelsLike, Prediction
from .knn import KNearestNeighbours, squared_distances

BLOCK_DISTANCES = 2 ** 22  # examples x prototypes distances computed at once


class _Nearest:
    """For each example, its nearest prototype's distance and class, and its nearest prototype of
    its own class; ties go to the lower prototype index. Kept as vectors: the examples x prototypes
    distances are computed by blocks of examples, never held whole."""

    def __init__(self, X: FloatArray, norms: FloatArray, codes: IndexArray, prototypes: FloatArray,
                 owners: IndexArray) -> None:
        n = len(X)
        self.codes = codes
        self.distance, self.any_class = np.empty(n), np.empty(n, dtype=owners.dtype)
        self.own, self.own_distance = np.empty(n, dtype=np.int64), np.empty(n)
        squares = (prototypes * prototypes).sum(axis=1)
        step = max(1, BLOCK_DISTANCES // len(prototypes))
        for start in range(0, n, step):
            rows = slice(start, min(n, start + step))
            d = np.maximum(norms[rows, None] + squares - 2.0 * X[rows] @ prototypes.T, 0.0)
            index = np.arange(d.shape[0])
            closest = np.argmin(d, axis=1)
            self.distance[rows], self.any_class[rows] = d[index, closest], owners[closest]
            d[codes[rows, None] != owners[None, :]] = np.inf
            self.own[rows] = np.argmin(d, axis=1)
            self.own_distance[rows] = d[index, self.own[rows]]

    def add(self, column: FloatArray, owner: int, index: int) -> None:
        """A new prototype of class `owner`, numbered `index` (after every other), at distances `column`."""
        closer = column < self.distance
        self.distance[closer], self.any_class[closer] = column[closer], owner
        mine = (self.codes == owner) & (column < self.own_distance)
        self.own_distance[mine], self.own[mine] = column[mine], index


class QStar:
    classes_: LabelArray
    prototypes_: FloatArray
    prototype_classes_: LabelArray
    mean_: FloatArray
    scale_: FloatArray

    def __init__(self, max_passes: int = 20, standardize: bool = False) -> None:
        self.max_passes = max_passes
        self.standardize = standardize

    def fit(self, X: npt.ArrayLike, y: LabelsLike) -> QStar:
        """Learn the prototypes; `y` is an array of labels (Q* learns one attribute)."""
        scaler = KNearestNeighbours(standardize=self.standardize).fit(X, y)
        X, y = scaler.X_, scaler.y_
        self.classes_ = scaler.classes_
        codes = np.searchsorted(self.classes_, y)
        norms = (X * X).sum(axis=1)
        prototypes = np.stack([X[codes == c].mean(axis=0) for c in range(len(self.classes_))])
        owners = np.arange(len(self.classes_))
        previous = None
        self.passes_ = 0
        while self.passes_ < self.max_passes:
            self.passes_ += 1
            nearest = _Nearest(X, norms, codes, prototypes, owners)
            prototypes, owners, added = self._add_misclassified(X, norms, codes, nearest, prototypes, owners)
            if not added and previous is not None and np.array_equal(nearest.own, previous):
                break
            prototypes, owners, assigned = self._move(X, nearest.own, prototypes, owners)
            previous = assigned
        self.prototypes_ = prototypes
        self.prototype_classes_ = self.classes_[owners]
        self.mean_, self.scale_ = scaler.mean_, scaler.scale_
        return self

    @staticmethod
    def _add_misclassified(
        X: FloatArray, norms: FloatArray, codes: IndexArray, nearest: _Nearest, prototypes: FloatArray,
        owners: IndexArray,
    ) -> tuple[FloatArray, IndexArray, int]:
        """One pass in order: each misclassified example becomes a prototype (`nearest` kept up to date)."""
        new_rows: list[int] = []
        i = 0
        while True:  # jump to the next misclassified example in order: the others change nothing
            wrong = np.flatnonzero(nearest.any_class[i:] != codes[i:])
            if not wrong.size:
                break
            i += int(wrong[0])
            column = np.maximum(norms + norms[i] - 2.0 * (X @ X[i]), 0.0)
            column[i] = 0.0
            nearest.add(column, codes[i], len(prototypes) + len(new_rows))
            new_rows.append(i)
            i += 1
        if not new_rows:
            return prototypes, owners, 0
        return np.vstack([prototypes, X[new_rows]]), np.concatenate([owners, codes[new_rows]]), len(new_rows)

    @staticmethod
    def _move(
        X: FloatArray, assigned: IndexArray, prototypes: FloatArray, owners: IndexArray
    ) -> tuple[FloatArray, IndexArray, IndexArray]:
        """Each prototype to the mean of its examples; prototypes without examples are dropped."""
        counts = np.bincount(assigned, minlength=len(prototypes))
        keep = counts > 0
        sizes = counts[keep]
        # sums over the examples grouped by prototype: linear in the examples, not examples x prototypes
        starts = np.concatenate([[0], np.cumsum(sizes)[:-1]])
        means = np.add.reduceat(X[np.argsort(assigned, kind="stable")], starts, axis=0) / sizes[:, None]
        renumber = np.cumsum(keep) - 1
        return means, owners[keep], renumber[assigned]

    def predict(self, X: npt.ArrayLike) -> LabelArray:
        X = (np.asarray(X, dtype=float) - self.mean_) / self.scale_
        return self.prototype_classes_[np.argmin(squared_distances(X, self.prototypes_), axis=1)]

    def predict_one(self, x: npt.ArrayLike) -> Prediction:
        return self.predict(np.asarray(x, dtype=float)[None, :])[0]
