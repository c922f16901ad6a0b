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
from dataclasses import dataclass, field

import numpy as np

from .data import Problem
from .features import FeatureSpace
from .forest import SKILForest
from .induction import SKIL
from .interpolation import concat_labels, interpolate as interpolate_examples
from .knn import KNearestNeighbours, exact_squared_distances
from .qstar import QStar
from .spec import ProblemSpec, SpecError

ALGORITHMS = ("skil", "qstar", "1nn")   # the seed's
EXTRA_ALGORITHMS = ("knn", "forest")     # k-NN with k > 1, a forest of SKIL trees
PROTOCOLS = ("paper", "honest")
WHOLE = "all"


def make_model(algorithm: str, spec: ProblemSpec | None = None, **options):
    """A fresh learner by its command-line name (options: k, standardize for k-NN and Q*; n_trees)."""
    if algorithm == "skil":
        return SKIL(spec=spec)
    if algorithm == "forest":
        return SKILForest(n_trees=options.get("n_trees", 100), spec=spec)
    if algorithm == "qstar":
        return QStar(standardize=options.get("standardize", False))
    if algorithm in ("1nn", "knn"):
        return KNearestNeighbours(k=options.get("k", 1), standardize=options.get("standardize", False))
    raise ValueError(f"unknown algorithm {algorithm!r}; expected one of {ALGORITHMS + EXTRA_ALGORITHMS}")


@dataclass
class Evaluation:
    accuracy: dict[str, float]            # attribute (or 'class') -> percent; WHOLE when several
    examples: int
    features: int
    seconds: float
    training_examples: float              # average size of the training sets
    predictions: dict[str, list] = field(default_factory=dict)

    def summary_accuracy(self):
        """One number for one attribute, else the per-attribute dict."""
        return next(iter(self.accuracy.values())) if len(self.accuracy) == 1 else dict(self.accuracy)


def problem_labels(problem: Problem, spec: ProblemSpec | None) -> dict[str, np.ndarray]:
    """Attribute labels of the examples: the problem's own, or its class decomposed by `spec`."""
    if spec is not None and spec.label_map:
        try:
            return spec.decompose(problem.single_labels())
        except SpecError as error:
            where = ", ".join(problem.sources) or "the data"
            raise SpecError(f"{where}: {error} of specification {spec.name or '(unnamed)'}; "
                            f"is it this problem's?") from None
    return dict(problem.labels)


def _joint(labels: dict[str, np.ndarray]) -> np.ndarray:
    """One flat label per example from several attributes (for learners of one attribute)."""
    if len(labels) == 1:
        return next(iter(labels.values()))
    names = list(labels)
    return np.array(["|".join(f"{a}={v}" for a, v in zip(names, row) if v is not None)
                     for row in zip(*(labels[a] for a in names))], dtype=object)


def _split_joint(values: np.ndarray, names: list[str]) -> dict[str, np.ndarray]:
    out = {a: np.full(len(values), None, dtype=object) for a in names}
    for i, text in enumerate(values):
        for part in filter(None, str(text).split("|")):
            a, v = part.split("=", 1)
            out[a][i] = v
    return out


def leave_one_out(problem: Problem, algorithm: str = "1nn", strategy: str = "F1", traces: int = 6,
                  interpolate: bool = False, protocol: str = "paper", spec: ProblemSpec | None = None,
                  hierarchical: bool = True, jobs: int = 1, **options) -> Evaluation:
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
    target = labels if learns_attributes else _joint(labels)
    X = space.transform(problem.traces)
    n = len(X)
    if n < 2:
        raise ValueError(f"leave-one-out needs at least 2 examples, the problem has {n}")
    if options.get("k", 1) < 1:
        raise ValueError(f"k must be at least 1, not {options['k']}")
    if options.get("k", 1) > n - 1 and not interpolate:  # interpolation adds training examples
        raise ValueError(f"k = {options['k']} is more than the {n - 1} training examples of a fold")
    if algorithm == "1nn" and not options.get("standardize") and options.get("k", 1) == 1:
        predicted, sizes = _one_nn_folds(problem.traces, X, target, space, interpolate, protocol)
    else:
        model = (algorithm, spec if learns_attributes else None, options)
        predicted, sizes = _generic_folds(problem.traces, X, target, space, interpolate, protocol, model, jobs)
    if learns_attributes:
        predicted_by_attribute = {a: np.array([row[j] for row in predicted], dtype=object) for j, a in enumerate(names)}
    else:
        predicted_by_attribute = _split_joint(np.asarray(predicted, dtype=object), names) if multi else {names[0]: np.asarray(predicted, dtype=object)}
    accuracy = {}
    for a in names:
        applies = np.array([v is not None for v in labels[a]])
        accuracy[a] = 100.0 * float(np.mean(predicted_by_attribute[a][applies] == labels[a][applies]))
    if multi:
        whole = np.ones(n, dtype=bool)
        for a in names:
            whole &= predicted_by_attribute[a] == labels[a]
        accuracy[WHOLE] = 100.0 * float(whole.mean())
    return Evaluation(accuracy, n, X.shape[1], time.perf_counter() - start, float(np.mean(sizes)),
                      {a: v.tolist() for a, v in predicted_by_attribute.items()})


def _interpolated(traces, target, space):
    """Features, labels and parents of the examples interpolated from (traces, target).

    A generated example depends only on its two parents, and whether two examples are neighbours
    depends only on them, so interpolating inside fold i (honest protocol) gives exactly the
    examples interpolated from the whole set whose parents are not i, in the same order.
    """
    generated = interpolate_examples(traces, target)
    features = space.transform(generated.traces) if len(generated.traces) else np.zeros((0, space.count(traces.shape[1])))
    return features, generated.labels, generated.parents


def _take(labels, index):
    return {k: v[index] for k, v in labels.items()} if isinstance(labels, dict) else labels[index]


def _fold_training(i, X, target, interpolate, protocol, pool):
    """Training features and labels for the fold that leaves out original example i."""
    keep = np.arange(len(X)) != i
    X_train, y_train = X[keep], _take(target, keep)
    if not interpolate:
        return X_train, y_train
    X_new, y_new, parents = pool
    if protocol == "honest":
        own = ~np.any(parents == i, axis=1)
        X_new, y_new = X_new[own], _take(y_new, own)
    return np.vstack([X_train, X_new]), concat_labels(y_train, y_new)


def _generic_folds(traces, X, target, space, interpolate, protocol, model, jobs):
    pool = _interpolated(traces, target, space) if interpolate else None
    job = (X, target, interpolate, protocol, model, pool)
    folds = np.arange(len(X))
    if jobs <= 1:
        return _run_folds(job, folds)
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor
    chunks = np.array_split(folds, min(jobs, len(folds)))
    with ProcessPoolExecutor(len(chunks), mp_context=multiprocessing.get_context("fork")) as pool:
        parts = list(pool.map(_run_folds, [job] * len(chunks), chunks))
    return [p for part in parts for p in part[0]], [s for part in parts for s in part[1]]


def _run_folds(job, folds):
    X, target, interpolate, protocol, (algorithm, spec, options), pool = job
    predicted, sizes = [], []
    for i in folds:
        X_train, y_train = _fold_training(i, X, target, interpolate, protocol, pool)
        row = make_model(algorithm, spec, **options).fit(X_train, y_train).predict(X[i:i + 1])[0]
        predicted.append(row)
        sizes.append(len(X_train))
    return predicted, sizes


def _one_nn_folds(traces, X, target, space, interpolate, protocol):
    """1-NN leave-one-out from distance matrices (ties go to the lowest index, originals first)."""
    n = len(X)
    d = exact_squared_distances(X, X)
    np.fill_diagonal(d, np.inf)
    if not interpolate:
        return target[np.argmin(d, axis=1)], [n - 1] * n
    X_new, y_new, parents = _interpolated(traces, target, space)
    d_new = exact_squared_distances(X, X_new)
    sizes = np.full(n, n - 1 + len(X_new))
    if protocol == "honest":
        own = np.zeros((n, len(X_new)), dtype=bool)  # own[i, g]: example g was generated from i
        own[parents[:, 0], np.arange(len(X_new))] = True
        own[parents[:, 1], np.arange(len(X_new))] = True
        d_new[own] = np.inf
        sizes -= own.sum(axis=1)
    pool = np.concatenate([target, y_new])
    return pool[np.argmin(np.hstack([d, d_new]), axis=1)], sizes.tolist()
