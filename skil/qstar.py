"""Q*: supervised clustering into class prototypes (seed 000, section 3.2; TOOLDIAG's Q*).

Learning starts from one prototype per class (its mean). Each pass visits the training examples in
order; an example the current prototypes misclassify becomes a new prototype of its class. Then every
prototype moves to the mean of the examples of its class that are nearest to it (a prototype left
with none is dropped). Passes repeat until no prototype is added and none moves, or `max_passes`.
New examples get the class of the nearest prototype.
"""
from __future__ import annotations

import numpy as np

from .knn import KNearestNeighbours, squared_distances


class QStar:
    def __init__(self, max_passes: int = 20, standardize: bool = False, tolerance: float = 1e-9):
        self.max_passes = max_passes
        self.standardize = standardize
        self.tolerance = tolerance

    def fit(self, X, y):
        scaler = KNearestNeighbours(standardize=self.standardize).fit(X, y)
        X = scaler.X_
        y = scaler.y_
        self.classes_ = scaler.classes_
        codes = np.searchsorted(self.classes_, y)
        prototypes = np.stack([X[codes == c].mean(axis=0) for c in range(len(self.classes_))])
        owners = np.arange(len(self.classes_))
        self.passes_ = 0
        for _ in range(self.max_passes):
            self.passes_ += 1
            prototypes, owners, added = self._add_misclassified(X, codes, prototypes, owners)
            moved, prototypes, owners = self._move(X, codes, prototypes, owners)
            if not added and moved <= self.tolerance:
                break
        self.prototypes_ = prototypes
        self.prototype_classes_ = self.classes_[owners]
        self.mean_, self.scale_ = scaler.mean_, scaler.scale_
        return self

    @staticmethod
    def _add_misclassified(X, codes, prototypes, owners):
        """One pass in order: each misclassified example becomes a prototype, updating the nearest table."""
        d = squared_distances(X, prototypes)
        nearest = np.argmin(d, axis=1)
        best = d[np.arange(len(X)), nearest]
        nearest_class = owners[nearest]
        new_rows = []
        for i in range(len(X)):
            if nearest_class[i] != codes[i]:
                new_rows.append(i)
                d_new = ((X - X[i]) ** 2).sum(axis=1)
                closer = d_new < best
                best[closer] = d_new[closer]
                nearest_class[closer] = codes[i]
        if not new_rows:
            return prototypes, owners, 0
        return np.vstack([prototypes, X[new_rows]]), np.concatenate([owners, codes[new_rows]]), len(new_rows)

    @staticmethod
    def _move(X, codes, prototypes, owners):
        """Move each prototype to the mean of the same-class examples nearest to it."""
        d = squared_distances(X, prototypes)
        d[codes[:, None] != owners[None, :]] = np.inf
        assigned = np.argmin(d, axis=1)
        counts = np.bincount(assigned, minlength=len(prototypes))
        membership = np.zeros((len(prototypes), len(X)))
        membership[assigned, np.arange(len(X))] = 1.0
        sums = membership @ X
        keep = counts > 0
        moved_to = sums[keep] / counts[keep][:, None]
        shift = float(np.max(np.abs(moved_to - prototypes[keep]))) if keep.any() else 0.0
        if not keep.all():
            shift = np.inf
        return shift, moved_to, owners[keep]

    def predict(self, X) -> np.ndarray:
        X = (np.asarray(X, dtype=float) - self.mean_) / self.scale_
        return self.prototype_classes_[np.argmin(squared_distances(X, self.prototypes_), axis=1)]

    def predict_one(self, x):
        return self.predict(np.asarray(x, dtype=float)[None, :])[0]
