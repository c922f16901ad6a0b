"""Leave-one-out evaluation of the learners on a problem (seed 000, sections 4.2 to 4.4).

Without interpolation each original example is classified by a model trained on all the others.
With interpolation two protocols exist:
  paper   interpolate once over the whole set and leave out only the original example (as the seed
          did: examples generated from the left-out one stay in training);
  honest  interpolate inside each fold, from the training originals only.
Several classification attributes are learned together by SKIL; 1-NN and Q* learn their combination
as one flat class. Accuracy is given per attribute (over the examples the attribute applies to) and
for the whole concept.
"""
from __future__ import annotations

import time
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from .classifier import Classifier, FloatArray, IndexArray, LabelArray, Labels
from .data import Problem
from .errors import ProblemTooLarge
from .features import FeatureSpace
from .forest import SKILForest
from .induction import SKIL
from .interpolation import concat_labels
from .interpolation import interpolate as interpolate_examples
from .knn import ExactDistances, KNearestNeighbours
from .qstar import QStar
from .spec import ProblemSpec, SpecError

ALGORITHMS = ("skil", "qstar", "1nn")   # the seed's
EXTRA_ALGORITHMS = ("knn", "forest")     # k-NN with k > 1, a forest of SKIL trees
PROTOCOLS = ("paper", "honest")
WHOLE = "all"
# Memory bounds: what leave-one-out trains on (feature values of the originals and the interpolated
# examples: 1 GiB as float64, a few GiB with SKIL's sorted copies) and 1-NN's block of distances.
POOL_VALUES = 2 ** 27
BLOCK_DISTANCES = 2 ** 22


def make_model(algorithm: str, spec: ProblemSpec | None = None, **options: int | bool) -> Classifier:
    """A fresh learner by its command-line name (options: k, standardize for k-NN and Q*; n_trees)."""
    if algorithm == "skil":
        return SKIL(spec=spec)
    if algorithm == "forest":
        return SKILForest(n_trees=int(options.get("n_trees", 100)), spec=spec)
    if algorithm == "qstar":
        return QStar(standardize=bool(options.get("standardize", False)))
    if algorithm in ("1nn", "knn"):
        return KNearestNeighbours(k=int(options.get("k", 1)), standardize=bool(options.get("standardize", False)))
    raise ValueError(f"unknown algorithm {algorithm!r}; expected one of {ALGORITHMS + EXTRA_ALGORITHMS}")


@dataclass
class Evaluation:
    accuracy: dict[str, float]            # attribute (or 'class') -> percent; WHOLE when several
    examples: int
    features: int
    seconds: float
    training_examples: float              # average size of the training sets
    predictions: dict[str, list[str | None]] = field(default_factory=dict)

    def summary_accuracy(self) -> float | dict[str, float]:
        """One number for one attribute, else the per-attribute dict."""
        return next(iter(self.accuracy.values())) if len(self.accuracy) == 1 else dict(self.accuracy)


def problem_labels(problem: Problem, spec: ProblemSpec | None) -> dict[str, LabelArray]:
    """Attribute labels of the examples: the problem's own, or its class decomposed by `spec`."""
    if spec is not None and spec.label_map:
        try:
            return spec.decompose(problem.single_labels())
        except SpecError as error:
            where = ", ".join(problem.sources) or "the data"
            raise SpecError(f"{where}: {error} of specification {spec.name or '(unnamed)'}; "
                            f"is it this problem's?") from None
    return dict(problem.labels)


def _joint(labels: Mapping[str, LabelArray]) -> LabelArray:
    """One flat label per example from several attributes (for learners of one attribute)."""
    if len(labels) == 1:
        return next(iter(labels.values()))
    names = list(labels)
    return np.array(["|".join(f"{a}={v}" for a, v in zip(names, row) if v is not None)
                     for row in zip(*(labels[a] for a in names))], dtype=object)


def _split_joint(values: LabelArray, names: list[str]) -> dict[str, LabelArray]:
    out = {a: np.full(len(values), None, dtype=object) for a in names}
    for i, text in enumerate(values):
        for part in filter(None, str(text).split("|")):
            a, v = part.split("=", 1)
            out[a][i] = v
    return out


def leave_one_out(problem: Problem, algorithm: str = "1nn", strategy: str = "F1", traces: int = 6,
                  interpolate: bool = False, protocol: str = "paper", spec: ProblemSpec | None = None,
                  hierarchical: bool = True, jobs: int = 1, **options: int | bool) -> Evaluation:
    """Leave-one-out accuracy over the original examples of `problem`.

    hierarchical=False makes SKIL learn the combination of the attributes as one flat class.
    jobs > 1 runs the folds in that many processes.
    """
    if protocol not in PROTOCOLS:
        raise ValueError(f"protocol must be one of {PROTOCOLS}, not {protocol!r}")
    start = time.perf_counter()
    space = FeatureSpace.parse(strategy, traces)
    labels = problem_labels(problem, spec)
    names = list(labels)
    multi = len(names) > 1
    learns_attributes = algorithm in ("skil", "forest") and hierarchical and multi
    target: Labels = labels if learns_attributes else _joint(labels)
    X = space.transform(problem.traces)
    n = len(X)
    if n < 2:
        raise ValueError(f"leave-one-out needs at least 2 examples, the problem has {n}")
    if options.get("k", 1) < 1:
        raise ValueError(f"k must be at least 1, not {options['k']}")
    if options.get("k", 1) > n - 1 and not interpolate:  # interpolation adds training examples
        raise ValueError(f"k = {options['k']} is more than the {n - 1} training examples of a fold")
    if X.size > POOL_VALUES:
        raise ProblemTooLarge(f"{n} examples of {X.shape[1]} features are {X.size} values, more than the "
                              f"{POOL_VALUES} leave-one-out holds in memory; use fewer features or examples")
    pool = _pool(problem.traces, X, target, space, interpolate, protocol)
    predicted: LabelArray | _Predicted
    if algorithm == "1nn" and not options.get("standardize") and options.get("k", 1) == 1:
        predicted = _one_nn_folds(pool)
    else:
        predicted = _generic_folds(pool, (algorithm, spec if learns_attributes else None, options), jobs)
    table = np.asarray(predicted, dtype=object)  # folds [x attributes]
    if learns_attributes:
        predicted_by_attribute = {a: table[:, j] for j, a in enumerate(names)}
    else:
        predicted_by_attribute = _split_joint(table, names) if multi else {names[0]: table}
    accuracy = {}
    for a in names:
        applies = np.array([v is not None for v in labels[a]])
        accuracy[a] = 100.0 * float(np.mean(predicted_by_attribute[a][applies] == labels[a][applies]))
    if multi:
        whole = np.ones(n, dtype=bool)
        for a in names:
            whole &= predicted_by_attribute[a] == labels[a]
        accuracy[WHOLE] = 100.0 * float(whole.mean())
    return Evaluation(accuracy, n, X.shape[1], time.perf_counter() - start, float(np.mean(pool.sizes())),
                      {a: v.tolist() for a, v in predicted_by_attribute.items()})


def _interpolated(
    traces: FloatArray, target: Labels, space: FeatureSpace, max_examples: int | None = None
) -> tuple[FloatArray, Labels, IndexArray]:
    """Features, labels and parents of the examples interpolated from (traces, target).

    A generated example depends only on its two parents, and whether two examples are neighbours
    depends only on them, so interpolating inside fold i (honest protocol) gives exactly the
    examples interpolated from the whole set whose parents are not i, in the same order.
    """
    generated = interpolate_examples(traces, target, max_examples)
    features = space.transform(generated.traces) if len(generated.traces) else np.zeros((0, space.count(traces.shape[1])))
    return features, generated.labels, generated.parents


def _take(labels: Labels, index: IndexArray) -> Labels:
    return {k: v[index] for k, v in labels.items()} if isinstance(labels, dict) else labels[index]


@dataclass
class _Pool:
    """Every example a fold may train on: the originals, then the interpolated ones."""

    X: FloatArray
    labels: Labels
    originals: int
    parents: IndexArray          # interpolated x 2: the originals each was made from
    honest: bool                 # a fold leaves out the examples made from its original too

    def left_out(self, i: int) -> IndexArray:
        """The rows fold i does not train on: original i, and in the honest protocol those made from it."""
        if not self.honest:
            return np.array([i])
        return np.concatenate([[i], self.originals + np.flatnonzero(np.any(self.parents == i, axis=1))])

    def rows(self, i: int) -> IndexArray:
        """The rows fold i trains on, in order."""
        keep = np.ones(len(self.X), dtype=bool)
        keep[self.left_out(i)] = False
        return np.flatnonzero(keep)

    def sizes(self) -> IndexArray:
        """The training set size of each fold."""
        sizes = np.full(self.originals, len(self.X) - 1)
        if self.honest:
            sizes -= np.bincount(self.parents.ravel(), minlength=self.originals)
        return sizes


def _pool(traces: FloatArray, X: FloatArray, target: Labels, space: FeatureSpace, interpolate: bool,
          protocol: str) -> _Pool:
    if not interpolate:
        return _Pool(X, target, len(X), np.zeros((0, 2), dtype=int), False)
    limit = POOL_VALUES // max(1, X.shape[1]) - len(X)
    X_new, y_new, parents = _interpolated(traces, target, space, max_examples=limit)
    return _Pool(np.vstack([X, X_new]), concat_labels(target, y_new), len(X), parents, protocol == "honest")


# how a fold makes its model: the algorithm, the specification (SKIL, forest), make_model's options
_Model = tuple[str, ProblemSpec | None, dict[str, int | bool]]
# a fold's prediction: a label, or (SKIL learning attributes) a row of values in attribute order
_Predicted = list[object]


def _generic_folds(pool: _Pool, model: _Model, jobs: int) -> _Predicted:
    folds = np.arange(pool.originals)
    if jobs <= 1:
        return _run_folds((pool, model), folds)
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor
    chunks = np.array_split(folds, min(jobs, len(folds)))
    with ProcessPoolExecutor(len(chunks), mp_context=multiprocessing.get_context("fork")) as executor:
        parts = list(executor.map(_run_folds, [(pool, model)] * len(chunks), chunks))
    return [p for part in parts for p in part]


def _run_folds(job: tuple[_Pool, _Model], folds: IndexArray) -> _Predicted:
    """The prediction of each fold for its left-out original."""
    pool, (algorithm, spec, options) = job
    queries = pool.X[folds]
    if algorithm == "skil":  # grows only the nodes each left-out example reaches
        return list(SKIL(spec=spec).fold_predictions(pool.X, pool.labels, map(pool.left_out, folds), queries))
    predicted: _Predicted = []
    for i, query in zip(folds, queries):
        rows = pool.rows(int(i))
        model = make_model(algorithm, spec, **options).fit(pool.X[rows], _take(pool.labels, rows))
        predicted.append(model.predict(query[None])[0])
    return predicted


def _one_nn_folds(pool: _Pool) -> LabelArray:
    """1-NN leave-one-out by blocks of left-out examples, in memory linear in the pool (ties go to
    the lowest index, so originals first)."""
    n = pool.originals
    nearest = np.empty(n, dtype=int)
    to_pool = ExactDistances(pool.X)
    step = max(1, BLOCK_DISTANCES // len(pool.X))
    for start in range(0, n, step):
        rows = np.arange(start, min(n, start + step))
        d = to_pool(pool.X[rows])
        d[rows - start, rows] = np.inf
        if pool.honest:  # the examples made from the left-out one are not in its fold
            for parent in pool.parents.T:
                made = np.flatnonzero((parent >= start) & (parent < start + len(rows)))
                d[parent[made] - start, n + made] = np.inf
        nearest[rows] = np.argmin(d, axis=1)
    if isinstance(pool.labels, Mapping):
        raise TypeError("1-NN learns one attribute: its pool holds one array of labels")
    return pool.labels[nearest]
