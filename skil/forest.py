"""A forest of SKIL trees: bootstrap samples and a random subset of features at each node
(Breiman's random forest with SKIL as the tree). Not in the seed: it is our answer to what a user
would pick instead (an ensemble of trees), measured in benchmarks/learning_baselines.py.
"""
from __future__ import annotations

from collections.abc import Mapping
from typing import Literal

import numpy as np
import numpy.typing as npt

from .classifier import LabelArray, LabelsLike, Prediction
from .induction import SKIL
from .spec import ProblemSpec


class SKILForest:
    """n_trees SKIL trees; max_features per node: 'sqrt', an int, or None for all."""

    trees_: list[SKIL]
    single_: bool
    attributes_: tuple[str, ...]

    def __init__(self, n_trees: int = 100, max_features: Literal["sqrt"] | int | None = "sqrt",
                 spec: ProblemSpec | None = None, random_state: int = 0) -> None:
        self.n_trees = n_trees
        self.max_features = max_features
        self.spec = spec
        self.random_state = random_state

    def fit(self, X: npt.ArrayLike, y: LabelsLike) -> SKILForest:
        X = np.asarray(X, dtype=float)
        labels = ({a: np.asarray(v, dtype=object) for a, v in y.items()} if isinstance(y, Mapping)
                  else np.asarray(y, dtype=object))
        n, d = X.shape
        per_node = max(1, int(np.sqrt(d))) if self.max_features == "sqrt" else self.max_features
        rng = np.random.default_rng(self.random_state)
        self.trees_ = []
        for _ in range(self.n_trees):
            sample = rng.integers(0, n, n)
            target = {a: v[sample] for a, v in labels.items()} if isinstance(labels, Mapping) else labels[sample]
            tree = SKIL(spec=self.spec, max_features=per_node, random_state=int(rng.integers(2**31)))
            self.trees_.append(tree.fit(X[sample], target))
        self.single_ = self.trees_[0].single_
        self.attributes_ = self.trees_[0].attributes_
        return self

    def predict(self, X: npt.ArrayLike) -> LabelArray:
        """The most voted value per example (and attribute); ties go to the value seen first."""
        votes = np.stack([tree.predict(X) for tree in self.trees_])  # trees x examples [x attributes]
        if votes.ndim == 2:
            votes = votes[:, :, None]
        out = np.empty(votes.shape[1:], dtype=object)
        for index in np.ndindex(*votes.shape[1:]):
            column = votes[(slice(None),) + index].tolist()
            out[index] = max(dict.fromkeys(column), key=column.count)
        return out[:, 0] if self.single_ else out

    def predict_one(self, x: npt.ArrayLike) -> Prediction:
        row = self.predict(np.asarray(x, dtype=float)[None, :])[0]
        return row if self.single_ else dict(zip(self.attributes_, row))
