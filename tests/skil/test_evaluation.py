import json
import tracemalloc
from pathlib import Path

import numpy as np
import pytest

from skil import evaluation
from skil.data import Problem
from skil.errors import ProblemTooLarge
from skil.evaluation import leave_one_out
from skil.features import FeatureSpace
from skil.interpolation import interpolate
from skil.spec import builtin_spec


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
    X = FeatureSpace().transform(lp1.traces)
    pool = evaluation._pool(lp1.traces, X, lp1.single_labels(), FeatureSpace(), True, "honest")
    for i in (3, 50):
        rows = pool.rows(i)
        assert len(rows) == pool.sizes()[i] == len(lp1) - 1 + np.sum(~np.any(pool.parents == i, axis=1))
        assert not np.any(np.all(pool.X[rows] == X[i], axis=1))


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


RECORDED = json.loads((Path(__file__).parent / "recorded_predictions.json").read_text())["runs"]


@pytest.mark.parametrize("run", RECORDED, ids=lambda r: "-".join(str(r.get(k)) for k in ("file", "algorithm", "strategy",
                                                                                       "traces", "protocol", "spec")))
def test_predictions_are_those_recorded_before_the_speed_ups(run, lp1, lp4):
    """SKIL's shared folds, 1-NN and interpolation by blocks: the same predictions, example for example."""
    problem = {"lp1": lp1, "lp4": lp4}[run["file"]]
    options = {"n_trees": run["n_trees"]} if "n_trees" in run else {}
    result = leave_one_out(problem, run["algorithm"], run["strategy"], run["traces"], interpolate=run["protocol"] is not None,
                           protocol=run["protocol"] or "paper", spec=builtin_spec(run["spec"]) if run.get("spec") else None,
                           **options)
    assert result.predictions == run["predictions"] and result.accuracy == run["accuracy"]


def test_one_nn_leave_one_out_takes_memory_linear_in_the_examples(monkeypatch):
    """The old code held the examples x examples distances, 8 n^2 bytes: 128 MB here, 212 GiB for
    a 50 MB file. By blocks of 1 MB (so that the test's n can be small) it needs a fraction of that."""
    monkeypatch.setattr(evaluation, "BLOCK_DISTANCES", 2 ** 17)
    rng = np.random.default_rng(0)
    n = 4000
    traces = rng.integers(-50, 50, size=(n, 15, 6)).astype(float)
    problem = Problem(traces, {"class": np.where(traces[:, 0, 0] > 0, "up", "down").astype(object)})
    tracemalloc.start()
    result = leave_one_out(problem, "1nn", "F1", 6)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert result.examples == n and peak < 8 * n * n / 3


def test_too_many_interpolated_examples_is_refused_up_front(lp1, monkeypatch):
    monkeypatch.setattr(evaluation, "POOL_VALUES", 200 * 90)  # room for 112 interpolated examples, not 249
    with pytest.raises(ProblemTooLarge, match="more than 112 examples from 88"):
        leave_one_out(lp1, "skil", "F1", 6, interpolate=True)
    with pytest.raises(ProblemTooLarge, match="88 examples of 490 features"):
        leave_one_out(lp1, "1nn", "F1+2+3+4", 14)
