import numpy as np

from skil.forest import SKILForest
from skil.induction import SKIL


def _noisy(n, rng):
    X = rng.normal(size=(n, 10))
    y = np.where(X[:, 0] + X[:, 1] + 0.8 * rng.normal(size=n) > 0, "a", "b").astype(object)
    return X, y


def test_forest_beats_one_tree_on_noisy_data_and_is_deterministic():
    rng = np.random.default_rng(4)
    X, y = _noisy(150, rng)
    X_test, y_test = _noisy(1000, rng)
    forest = SKILForest(n_trees=40).fit(X, y)
    assert np.mean(forest.predict(X_test) == y_test) > np.mean(SKIL().fit(X, y).predict(X_test) == y_test) + 0.03
    again = SKILForest(n_trees=40).fit(X, y)
    assert np.array_equal(forest.predict(X_test), again.predict(X_test))
    assert forest.predict_one(X_test[0]) == forest.predict(X_test[:1])[0]


def test_random_feature_subsets_are_used():
    rng = np.random.default_rng(0)
    X, y = _noisy(80, rng)
    chosen = {SKIL(max_features=2, random_state=s).fit(X, y).nodes_[0].feature for s in range(12)}
    assert len(chosen) > 2  # with all features the root would always test feature 0 or 1


def test_forest_with_several_attributes():
    rng = np.random.default_rng(1)
    X = rng.normal(size=(60, 4))
    labels = {"p": np.where(X[:, 0] > 0, "x", "y").astype(object), "q": np.where(X[:, 1] > 0, "u", "v").astype(object)}
    predicted = SKILForest(n_trees=15).fit(X, labels).predict(X)
    assert predicted.shape == (60, 2)
    assert np.mean(predicted[:, 0] == labels["p"]) > 0.9 and np.mean(predicted[:, 1] == labels["q"]) > 0.9


def test_trace_classifier_on_raw_traces(lp4):
    from skil.diagnoser import TraceClassifier
    from skil.spec import builtin_spec
    train = np.arange(len(lp4)) % 4 != 0
    model = TraceClassifier("skil", "F4", 6).fit(lp4.traces[train], lp4.single_labels()[train])
    predicted = model.predict(lp4.traces[~train])
    assert np.mean(predicted == lp4.single_labels()[~train]) > 0.8
    assert model.predict_one(lp4.traces[0]) == predicted[0]
    spec = builtin_spec("approach_ungrasp")
    hierarchical = TraceClassifier("skil", "F4", 6, interpolate=True, spec=spec).fit(
        lp4.traces, spec.decompose(lp4.single_labels()))
    concept = hierarchical.predict_one(lp4.traces[5])
    assert set(concept) == {"behaviour", "failure_type"}
