import numpy as np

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
