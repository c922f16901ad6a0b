import re

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from sklearn.tree import DecisionTreeClassifier

from skil.evaluation import leave_one_out
from skil.features import FeatureSpace
from skil.induction import SKIL
from skil.spec import ProblemSpec, builtin_spec


def _entropy(labels):
    _, counts = np.unique(labels, return_counts=True)
    p = counts / counts.sum()
    return float(-(p * np.log2(p)).sum())


def _split_entropy(X, y, feature, threshold):
    left = X[:, feature] <= threshold
    return (left.sum() * _entropy(y[left]) + (~left).sum() * _entropy(y[~left])) / len(y)


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 10_000), st.integers(20, 80), st.integers(2, 6), st.integers(2, 4))
def test_tree_matches_scikit_learn_entropy_tree(seed, n, d, k):
    """Node by node, our cut has the entropy of scikit-learn's (both are optimal); where the cuts are
    the same the subtrees are compared further (equal-entropy cuts may be chosen differently)."""
    rng = np.random.default_rng(seed)
    X = rng.normal(size=(n, d))
    y = np.array([f"c{v}" for v in rng.integers(0, k, n) + (X[:, 0] > 0)], dtype=object)
    ours = SKIL().fit(X, y)
    theirs = DecisionTreeClassifier(criterion="entropy", random_state=0).fit(X, y.astype(str)).tree_
    compared = 0
    pending = [(0, 0, np.arange(n))]
    while pending:
        mine, other, rows = pending.pop()
        node = ours.nodes_[mine]
        if theirs.children_left[other] < 0:
            assert node.is_leaf and len(set(y[rows])) == 1
            continue
        assert not node.is_leaf
        a = _split_entropy(X[rows], y[rows], node.feature, node.threshold)
        b = _split_entropy(X[rows], y[rows], theirs.feature[other], theirs.threshold[other])
        assert a == pytest.approx(b, abs=1e-9)
        compared += 1
        if node.feature == theirs.feature[other] and node.threshold == pytest.approx(theirs.threshold[other]):
            left = X[rows, node.feature] <= node.threshold
            pending += [(node.children[0], theirs.children_left[other], rows[left]),
                        (node.children[1], theirs.children_right[other], rows[~left])]
    assert compared >= 1


def test_leave_one_out_close_to_scikit_learn_on_real_data(lp1, lp4):
    for problem in (lp1, lp4):
        for strategy, traces in (("F1", 6), ("F2+3", 14)):
            X = FeatureSpace.parse(strategy, traces).transform(problem.traces)
            y = problem.single_labels().astype(str)
            ours = leave_one_out(problem, "skil", strategy, traces).accuracy["class"]
            right = 0
            for i in range(len(X)):
                keep = np.arange(len(X)) != i
                model = DecisionTreeClassifier(criterion="entropy", random_state=0).fit(X[keep], y[keep])
                right += model.predict(X[i:i + 1])[0] == y[i]
            assert abs(ours - 100 * right / len(X)) <= 9  # integer data: many tied cuts, broken differently


def _hierarchy_data(n, rng):
    """behaviour {normal, failure}; failure_type {collision, obstruction} only for failures;
    collision_type {front, side} only for collisions. Each attribute is decided by one feature."""
    X = rng.uniform(-1, 1, size=(n, 6))
    behaviour = np.where(X[:, 0] > 0, "failure", "normal")
    failure = np.where(behaviour == "failure", np.where(X[:, 1] > 0.2, "collision", "obstruction"), None)
    collision = np.where(failure == "collision", np.where(X[:, 2] > -0.3, "front", "side"), None)
    return X, {"behaviour": behaviour.astype(object), "failure_type": failure.astype(object),
               "collision_type": collision.astype(object)}


SPEC = ProblemSpec(
    attributes={"behaviour": ("normal", "failure"), "failure_type": ("collision", "obstruction"),
                "collision_type": ("front", "side")},
    roots=("behaviour",),
    enabling=(("behaviour", "failure", ("failure_type",)), ("failure_type", "collision", ("collision_type",))))


def test_recovers_a_known_hierarchy():
    rng = np.random.default_rng(3)
    X, labels = _hierarchy_data(300, rng)
    model = SKIL(spec=SPEC).fit(X, labels, feature_names=[f"f{i}" for i in range(6)])
    root = model.nodes_[0]
    assert (root.attribute, root.feature) == ("behaviour", 0) and abs(root.threshold) < 0.05
    failure = next(model.nodes_[c] for c in root.children if model.nodes_[c].fixed.get("behaviour") == "failure")
    assert (failure.attribute, failure.feature) == ("failure_type", 1) and abs(failure.threshold - 0.2) < 0.05
    collision = next(model.nodes_[c] for c in failure.children if model.nodes_[c].fixed.get("failure_type") == "collision")
    assert (collision.attribute, collision.feature) == ("collision_type", 2)
    assert len(model.nodes_) == 7 and len(model.rules()) == 4
    X_test, truth = _hierarchy_data(500, rng)
    predicted = model.predict(X_test)
    for j, attribute in enumerate(model.attributes_):
        assert np.mean(predicted[:, j] == truth[attribute]) > 0.97
    # attributes outside the enabled context are not applicable
    normal = truth["behaviour"] == "normal"
    assert all(v is None for v in predicted[normal & (predicted[:, 0] == "normal"), 1])


TYPES = tuple(f"t{i}" for i in range(8))
TWO_LEVELS = ProblemSpec(attributes={"behaviour": ("normal", "failure"), "failure_type": TYPES},
                         roots=("behaviour",), enabling=(("behaviour", "failure", ("failure_type",)),))


def _two_levels(n, rng, noise):
    """behaviour from x0 (labels flipped with probability `noise`); eight failure types from x1."""
    X = rng.uniform(0, 1, size=(n, 4))
    behaviour = np.where((X[:, 0] > 0.5) ^ (rng.uniform(size=n) < noise), "failure", "normal")
    kind = np.array(TYPES)[np.minimum((X[:, 1] * 8).astype(int), 7)]
    return X, {"behaviour": behaviour.astype(object),
               "failure_type": np.where(behaviour == "failure", kind, None).astype(object)}


def test_enabling_triples_beat_the_flat_version():
    """Section 4.4: the key attribute first, on all the examples, then the details below it. The flat
    learner of the combined classes splits on the many failure types first and places the noisy
    behaviour threshold on fragments of the data."""
    rng = np.random.default_rng(5)
    gains = []
    for _ in range(10):
        X, labels = _two_levels(200, rng, 0.2)
        X_test, truth = _two_levels(2000, rng, 0.0)
        hierarchical = SKIL(spec=TWO_LEVELS).fit(X, labels).predict(X_test)[:, 0]
        joint = np.array([f"{b}|{t}" for b, t in zip(labels["behaviour"], labels["failure_type"])], dtype=object)
        flat = np.array([s.split("|")[0] for s in SKIL().fit(X, joint).predict(X_test)])
        gains.append(np.mean(hierarchical == truth["behaviour"]) - np.mean(flat == truth["behaviour"]))
    assert np.mean(gains) > 0.01 and np.mean(np.array(gains) > 0) >= 0.6


def test_hierarchy_on_real_data_is_consistent(lp1):
    spec = builtin_spec("approach_grasp")
    result = leave_one_out(lp1, "skil", "F1+2+3+4", 14, spec=spec)
    assert set(result.accuracy) == {"behaviour", "failure_type", "collision_type", "all"}
    assert result.accuracy["all"] <= result.accuracy["behaviour"]
    # a concept never names an attribute its context does not enable
    for behaviour, failure, collision in zip(*(result.predictions[a] for a in ("behaviour", "failure_type", "collision_type"))):
        assert (failure is None) == (behaviour == "normal")
        assert (collision is None) == (failure != "collision")


def _apply_rules(model, X):
    """Classify with the printed rules only (an independent reading of the hierarchy)."""
    out = []
    parsed = []
    for conditions, concept in model.rules():
        tests = []
        for condition in conditions:
            name, op, value = re.fullmatch(r"(\S+) (<=|>|=) (\S+)", condition).groups()
            tests.append((model.feature_names_.index(name), op, float(value)))
        parsed.append((tests, concept))
    for x in X:
        matching = [concept for tests, concept in parsed
                    if all((x[f] <= v) if op == "<=" else (x[f] > v) if op == ">" else x[f] == v for f, op, v in tests)]
        out.append(matching)
    return out


def test_rules_are_the_tree(lp4):
    X, names = FeatureSpace.parse("F2", 6).transform_with_names(lp4.traces)
    model = SKIL().fit(X, lp4.single_labels(), feature_names=names)
    # thresholds print with 4 significant digits: use examples away from them
    for matches, label in zip(_apply_rules(model, X), model.predict(X)):
        assert len(matches) == 1 and matches[0]["class"] == label
    assert model.taxonomy().splitlines()[0].startswith("(any) (n=117)")


def test_symbolic_feature_splits_by_value():
    rng = np.random.default_rng(0)
    colour = rng.integers(0, 3, 90).astype(float)
    noise = rng.normal(size=90)
    y = np.array(["red", "green", "blue"], dtype=object)[colour.astype(int)]
    model = SKIL(symbolic=[0]).fit(np.column_stack([colour, noise]), y)
    assert model.nodes_[0].feature == 0 and model.nodes_[0].branches == (0.0, 1.0, 2.0)
    assert model.predict_one([2.0, 5.0]) == "blue"
    assert model.predict_one([7.0, 0.0]) in set(y)  # unseen value: the node's majority


def test_deterministic_and_pure_leaves(lp1):
    X = FeatureSpace.parse("F1+4", 6).transform(lp1.traces)
    y = lp1.single_labels()
    first, second = SKIL().fit(X, y), SKIL().fit(X, y)
    assert [(n.feature, n.threshold) for n in first.nodes_] == [(n.feature, n.threshold) for n in second.nodes_]
    assert np.array_equal(first.predict(X), y)  # no two identical examples disagree in LP-1


def test_bad_input():
    with pytest.raises(ValueError):
        SKIL().fit(np.zeros((3, 2)), ["a", "b"])
    model = SKIL().fit(np.eye(3), ["a", "b", "c"])
    with pytest.raises(ValueError):
        model.predict(np.zeros((1, 4)))


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 10_000), st.integers(8, 70), st.integers(1, 8), st.integers(2, 4), st.integers(1, 12),
       st.booleans(), st.sampled_from([2, 5]), st.sampled_from([None, 3]))
def test_fold_predictions_are_those_of_fitting_each_fold(seed, n, d, k, values, symbolic, min_split, max_depth):
    """Sorting once, growing only the query's path and searching only the features a reference node
    leaves possible change nothing: on small integer data (many ties), with a symbolic feature or
    not, leaving out one row or several (the honest protocol's folds)."""
    rng = np.random.default_rng(seed)
    X = rng.integers(0, values + 1, size=(n, d)).astype(float)
    y = np.array([f"c{v}" for v in rng.integers(0, k, n)], dtype=object)
    options = dict(symbolic=[0] if symbolic else (), min_split=min_split, max_depth=max_depth)
    folds = [rng.choice(n, size=rng.integers(1, min(6, n - 1) + 1), replace=False) for _ in range(12)]
    queries = np.vstack([X[fold[0]] if j % 2 else rng.integers(0, values + 2, d) for j, fold in enumerate(folds)])
    expected = [SKIL(**options).fit(np.delete(X, fold, axis=0), np.delete(y, fold)).predict(q[None])[0]
                for fold, q in zip(folds, queries)]
    assert SKIL(**options).fold_predictions(X, y, folds, queries).tolist() == expected


def test_fold_predictions_of_a_hierarchy_are_those_of_fitting_each_fold():
    rng = np.random.default_rng(4)
    X, labels = _two_levels(150, rng, 0.15)
    X = np.round(X * 20)  # ties
    folds = [np.array([i]) for i in range(0, 150, 3)] + [rng.choice(150, 8, replace=False) for _ in range(10)]
    queries = X[[fold[0] for fold in folds]]
    expected = []
    for fold, q in zip(folds, queries):
        keep = np.setdiff1d(np.arange(150), fold)
        expected.append(SKIL(spec=TWO_LEVELS).fit(X[keep], {a: v[keep] for a, v in labels.items()}).predict(q[None])[0].tolist())
    assert SKIL(spec=TWO_LEVELS).fold_predictions(X, labels, folds, queries).tolist() == expected


def test_fold_predictions_refuse_random_feature_draws():
    with pytest.raises(ValueError, match="max_features"):
        SKIL(max_features=2).fold_predictions(np.eye(3), ["a", "b", "c"], [[0]], np.eye(3)[:1])
