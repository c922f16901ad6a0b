import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp
from sklearn.neighbors import KNeighborsClassifier

from skil.evaluation import leave_one_out
from skil.features import FeatureSpace
from skil.knn import KNearestNeighbours, exact_squared_distances


def test_seed_one_nn_numbers(lp1, lp4):
    # Table I, F1 from 6 traces: LP-1 86.4, LP-3 88.0
    assert round(leave_one_out(lp1, "1nn", "F1", 6).accuracy["class"], 1) == 86.4
    assert round(leave_one_out(lp4, "1nn", "F1", 6).accuracy["class"], 1) == 88.0


@pytest.mark.parametrize("strategy,traces", [("F1", 6), ("F1+2+3+4", 14)])
def test_leave_one_out_agrees_with_scikit_learn(lp1, lp4, strategy, traces):
    for problem in (lp1, lp4):
        X = FeatureSpace.parse(strategy, traces).transform(problem.traces)
        y = problem.single_labels().astype(str)
        ours = leave_one_out(problem, "1nn", strategy, traces).predictions["class"]
        d = exact_squared_distances(X, X)
        np.fill_diagonal(d, np.inf)
        tied = np.sum(d == d.min(axis=1, keepdims=True), axis=1) > 1
        theirs = []
        for i in range(len(X)):
            keep = np.arange(len(X)) != i
            model = KNeighborsClassifier(1, algorithm="brute").fit(X[keep], y[keep])
            theirs.append(model.predict(X[i:i + 1])[0])
        theirs = np.array(theirs)
        assert np.array_equal(np.array(ours)[~tied], theirs[~tied])  # ties may be broken either way
        assert tied.sum() <= 2


def test_k_nearest_vote_and_standardisation():
    X = np.array([[0.0, 0], [0, 1], [10, 0], [10, 1], [10, 2]])
    y = np.array(["a", "a", "b", "b", "b"], dtype=object)
    assert KNearestNeighbours(k=3).fit(X, y).predict_one([1, 0]) == "a"
    assert KNearestNeighbours(k=5).fit(X, y).predict_one([1, 0]) == "b"
    # feature 1 has a large scale that hides feature 0 unless standardised
    X2 = np.array([[0.0, 0], [0, 1000], [1, 400], [1, 600]])
    y2 = np.array(["a", "a", "b", "b"], dtype=object)
    assert KNearestNeighbours().fit(X2, y2).predict_one([0.1, 450]) == "b"
    assert KNearestNeighbours(standardize=True).fit(X2, y2).predict_one([0.1, 450]) == "a"


@pytest.mark.parametrize("protocol", ["paper", "honest"])
def test_fast_path_equals_generic_path(lp1, protocol):
    fast = leave_one_out(lp1, "1nn", "F2", 6, interpolate=True, protocol=protocol)
    generic = leave_one_out(lp1, "knn", "F2", 6, interpolate=True, protocol=protocol, k=1)
    assert fast.predictions == generic.predictions


@settings(max_examples=60, deadline=None)
@given(st.integers(1, 120).flatmap(lambda f: st.tuples(
    hnp.arrays(np.int64, st.tuples(st.integers(1, 5), st.just(f)), elements=st.integers(-10 ** 6, 10 ** 6)),
    hnp.arrays(np.int64, st.tuples(st.integers(1, 6), st.just(f)), elements=st.integers(-10 ** 6, 10 ** 6)))))
def test_distances_of_integer_data_are_exact(case):
    """Whether by the matrix product or by differences, integer samples get their exact distances."""
    a, b = case
    exact = ((a[:, None, :] - b[None, :, :]) ** 2).sum(axis=2)  # int64: no rounding at these sizes
    assert np.array_equal(exact_squared_distances(a.astype(float), b.astype(float)), exact.astype(float))
    assert np.array_equal(exact_squared_distances(a + 0.5, b + 0.5), exact.astype(float))  # by differences
