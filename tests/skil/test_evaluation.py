import numpy as np

from skil import evaluation
from skil.data import Problem
from skil.features import FeatureSpace
from skil.interpolation import interpolate
from skil.evaluation import leave_one_out


def test_honest_folds_equal_interpolation_inside_the_fold(lp1):
    """The honest protocol filters the whole set's interpolation by parent: check that this is the
    same, example for example and in the same order, as interpolating from the fold's originals."""
    y = lp1.single_labels()
    everything = interpolate(lp1.traces, y)
    for i in (0, 17, 40, 87):
        keep = np.arange(len(lp1)) != i
        inside = interpolate(lp1.traces[keep], y[keep])
        own = np.any(everything.parents == i, axis=1)
        assert np.array_equal(inside.traces, everything.traces[~own])
        assert inside.labels.tolist() == everything.labels[~own].tolist()


def test_honest_protocol_never_trains_on_the_left_out_example(lp1):
    X_new, y_new, parents = evaluation._interpolated(lp1.traces, lp1.single_labels(), FeatureSpace())
    X = FeatureSpace().transform(lp1.traces)
    for i in (3, 50):
        X_train, _ = evaluation._fold_training(i, X, lp1.single_labels(), True, "honest", (X_new, y_new, parents))
        assert len(X_train) == len(lp1) - 1 + np.sum(~np.any(parents == i, axis=1))
        assert not np.any(np.all(X_train == X[i], axis=1))


def test_paper_protocol_leaks_and_honest_does_not(lp1):
    paper = leave_one_out(lp1, "1nn", "F1", 6, interpolate=True, protocol="paper")
    honest = leave_one_out(lp1, "1nn", "F1", 6, interpolate=True, protocol="honest")
    plain = leave_one_out(lp1, "1nn", "F1", 6)
    assert paper.training_examples == len(lp1) - 1 + 249
    assert paper.accuracy["class"] > honest.accuracy["class"] >= plain.accuracy["class"] - 5


def test_several_attributes_and_the_whole_concept():
    rng = np.random.default_rng(2)
    traces = rng.normal(size=(30, 15, 6))
    a = np.where(traces[:, 0, 0] > 0, "hi", "lo").astype(object)
    b = np.where(traces[:, 0, 1] > 0, "up", "down").astype(object)
    traces[:, :, 0] += np.where(a == "hi", 5, -5)[:, None]
    traces[:, :, 1] += np.where(b == "up", 5, -5)[:, None]
    problem = Problem(traces, {"a": a, "b": b})
    for algorithm in ("skil", "1nn", "qstar"):
        result = leave_one_out(problem, algorithm, "F1", 6)
        assert set(result.accuracy) == {"a", "b", "all"}
        assert result.accuracy["all"] <= min(result.accuracy["a"], result.accuracy["b"])
        assert result.accuracy["a"] == 100.0 and result.accuracy["b"] == 100.0
