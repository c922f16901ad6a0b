import tracemalloc

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from skil import qstar
from skil.evaluation import leave_one_out
from skil.qstar import QStar


def test_multimodal_class_gets_several_prototypes():
    rng = np.random.default_rng(1)
    centres = {"a": [(0, 0), (10, 10)], "b": [(0, 10), (10, 0)]}  # XOR: class means coincide
    X, y = [], []
    for label, points in centres.items():
        for c in points:
            X.append(rng.normal(c, 0.5, size=(30, 2)))
            y += [label] * 30
    X = np.vstack(X)
    y = np.array(y, dtype=object)
    model = QStar().fit(X, y)
    assert len(model.prototypes_) >= 4
    assert np.mean(model.predict(X) == y) == 1.0
    assert model.predict_one([9.5, 0.3]) == "b"
    # each prototype sits at (near) one cluster centre
    for p, label in zip(model.prototypes_, model.prototype_classes_):
        assert min(np.hypot(*(p - c)) for c in centres[label]) < 1.5


def test_deterministic(lp1):
    a = leave_one_out(lp1, "qstar", "F2", 6)
    b = leave_one_out(lp1, "qstar", "F2", 6)
    assert a.predictions == b.predictions and 75 < a.accuracy["class"] <= 100


def _plain_qstar(X, y, max_passes=20):
    """Q* as the module docstring states it, one example and one prototype at a time."""
    classes = sorted(set(y))
    prototypes = [X[y == c].mean(axis=0) for c in classes]
    owners = list(classes)
    previous = None
    for _ in range(max_passes):
        added = False
        for i in range(len(X)):
            nearest = min(range(len(prototypes)), key=lambda p: ((X[i] - prototypes[p]) ** 2).sum())
            if owners[nearest] != y[i]:
                prototypes.append(X[i].copy())
                owners.append(y[i])
                added = True
        assigned = [min((p for p in range(len(prototypes)) if owners[p] == y[i]),
                        key=lambda p: ((X[i] - prototypes[p]) ** 2).sum()) for i in range(len(X))]
        if not added and assigned == previous:
            break
        used = sorted(set(assigned))
        prototypes = [X[[i for i in range(len(X)) if assigned[i] == p]].mean(axis=0) for p in used]
        owners = [owners[p] for p in used]
        previous = [used.index(p) for p in assigned]
    return np.array(prototypes), np.array(owners, dtype=object)


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 10_000), n=st.integers(6, 40), classes=st.integers(2, 4))
def test_matches_a_plain_implementation(seed, n, classes):
    rng = np.random.default_rng(seed)
    X = rng.normal(size=(n, 3))
    y = np.array([f"c{i % classes}" for i in rng.permutation(n)], dtype=object)
    model = QStar().fit(X, y)
    prototypes, owners = _plain_qstar(X, y)
    assert model.prototypes_.shape == prototypes.shape
    assert np.allclose(model.prototypes_, prototypes) and list(model.prototype_classes_) == list(owners)


def test_memory_stays_below_the_examples_x_prototypes_distances(monkeypatch):
    """Random labels make about half the examples prototypes: the old code held their distances to
    every example (6000 x 3000 here, 144 MB; quadratic in a large file); by blocks of 2 MB it does not."""
    monkeypatch.setattr(qstar, "BLOCK_DISTANCES", 2 ** 18)
    rng = np.random.default_rng(0)
    n = 6000
    X = rng.normal(size=(n, 10))
    y = np.array(["a", "b"], dtype=object)[rng.integers(0, 2, n)]
    tracemalloc.start()
    model = QStar(max_passes=2).fit(X, y)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert len(model.prototypes_) > n / 3 and peak < 8 * n * len(model.prototypes_) / 4
