import numpy as np

from skil import evaluation
from skil.data import Problem
from skil.evaluation import leave_one_out


def test_honest_protocol_never_trains_on_the_left_out_example(lp1, monkeypatch):
    """Every interpolated example used in fold i has parents among the training originals only."""
    seen = []
    original = evaluation.interpolate_examples

    def spy(traces, labels):
        result = original(traces, labels)
        seen.append(traces)
        return result

    monkeypatch.setattr(evaluation, "interpolate_examples", spy)
    leave_one_out(lp1, "knn", "F1", 6, interpolate=True, protocol="honest", k=1)
    assert len(seen) == len(lp1)
    for i, traces in enumerate(seen):
        assert len(traces) == len(lp1) - 1
        assert not np.any(np.all(traces == lp1.traces[i], axis=(1, 2)))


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
