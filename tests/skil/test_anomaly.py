"""Anomaly identification: the threshold comes from nominal runs only, flags what departs from
them at once, online as offline."""
import numpy as np
import pytest

from skil.anomaly import HMMAnomalyDetector, MaxAbsScaler
from skil.errors import SkilError


def nominal(seed, samples=80):
    """A skill's nominal run: a smooth profile in three channels with noise and a little timing jitter."""
    rng = np.random.default_rng(seed)
    t = np.linspace(0, 1, samples) * rng.uniform(0.95, 1.05)
    return np.column_stack([np.sin(np.pi * t) * 40, np.cos(2 * np.pi * t) * 10, t]) + rng.normal(0, 0.5, (samples, 3))


def with_contact(run, at, force):
    out = run.copy()
    out[at:, 0] += force
    return out


@pytest.fixture(scope="module")
def detector():
    return HMMAnomalyDetector(n_states=5).fit([nominal(s) for s in range(20)], [nominal(s) for s in range(20, 30)])


def test_the_scaler_maps_the_training_runs_to_within_one():
    runs = [nominal(s) for s in range(5)]
    scaler = MaxAbsScaler().fit(runs)
    assert max(np.abs(scaler.transform(r)).max() for r in runs) == pytest.approx(1.0)


def test_no_held_out_nominal_run_is_flagged_and_new_ones_rarely(detector):
    assert all(detector.flag(nominal(s)) is None for s in range(20, 30))
    assert sum(detector.flag(nominal(s)) is not None for s in range(100, 140)) <= 2


def test_a_contact_is_flagged_where_it_begins(detector):
    for seed, at in ((200, 30), (201, 55), (202, 10)):
        flag = detector.flag(with_contact(nominal(seed), at, 15.0))
        assert flag is not None and at <= flag <= at + 2


def test_the_stronger_the_anomaly_the_lower_the_score(detector):
    run = nominal(300)
    means = [detector.scores(with_contact(run, 40, force))[40:].mean() for force in (0.0, 4.0, 8.0, 15.0)]
    assert means == sorted(means, reverse=True)


def test_the_online_detector_flags_the_same_sample(detector):
    run = with_contact(nominal(400), 47, 15.0)
    online = detector.online()
    flagged = [online.update(x) for x in run]
    assert online.flagged_at == detector.flag(run)
    assert flagged.index(True) == online.flagged_at and all(flagged[online.flagged_at:])


def test_the_threshold_is_learned_from_nominal_runs_only():
    """Held out runs that include anomalies would lower it: it is whatever the nominal ones give."""
    train = [nominal(s) for s in range(20)]
    clean = HMMAnomalyDetector().fit(train, [nominal(s) for s in range(20, 30)])
    lowered = HMMAnomalyDetector().fit(train, [nominal(s) for s in range(20, 30)] + [with_contact(nominal(31), 30, 15)])
    assert lowered.threshold_ < clean.threshold_


def test_bad_input_is_refused(detector):
    with pytest.raises(SkilError, match="not been fitted"):
        HMMAnomalyDetector().flag(nominal(1))
    with pytest.raises(SkilError, match="at least one sample"):
        HMMAnomalyDetector(window=0)
    with pytest.raises(SkilError, match="has 2 channels"):
        detector.flag(nominal(1)[:, :2])


def test_a_detector_saved_as_data_scores_as_before_and_bad_data_is_refused(detector):
    import json
    again = HMMAnomalyDetector.from_dict(json.loads(json.dumps(detector.to_dict())))
    run = with_contact(nominal(500), 33, 15.0)
    assert np.allclose(again.scores(run), detector.scores(run)) and again.flag(run) == detector.flag(run)
    broken = detector.to_dict()
    broken["transmat"] = broken["transmat"][:-1]
    with pytest.raises(SkilError, match="transmat of the wrong shape"):
        HMMAnomalyDetector.from_dict(broken)
    broken = detector.to_dict()
    broken["threshold"] = float("nan")
    with pytest.raises(SkilError, match="not finite"):
        HMMAnomalyDetector.from_dict(broken)
    with pytest.raises(SkilError, match="not an anomaly detector"):
        HMMAnomalyDetector.from_dict({"n_states": 5})


def test_a_run_is_judged_once_its_window_is_full(detector):
    run = nominal(600)
    run[0, 0] += 500.0                  # the first sample alone, where one operation hands over to the next
    assert detector.flag(run) is None or detector.flag(run) >= detector.window - 1


def test_runs_may_come_from_generators(detector):
    # the nominal runs used to be read twice, so a generator left none to fit the HMM with
    again = HMMAnomalyDetector(n_states=5).fit((nominal(s) for s in range(20)), (nominal(s) for s in range(20, 30)))
    assert again.threshold_ == detector.threshold_
