import numpy as np
import pytest

from skil.envelope import Envelope


def test_band_and_first_excursion():
    rng = np.random.default_rng(0)
    nominal = rng.normal(0, 1, size=(40, 15, 6)) + np.arange(6)
    envelope = Envelope(k=3).fit(nominal)
    np.testing.assert_allclose(envelope.mean_, nominal.mean(axis=0))
    np.testing.assert_allclose(envelope.high_ - envelope.mean_, 3 * nominal.std(axis=0, ddof=1))
    trace = envelope.mean_.copy()
    assert envelope.check(trace) == [] and envelope.first_excursion(trace) is None
    trace[9, 2] = envelope.high_[9, 2] + 0.5
    trace[11, 0] = envelope.low_[11, 0] - 0.1
    found = envelope.check(trace)
    assert [(e.feature, e.sample) for e in found] == [("Fz", 9), ("Fx", 11)]
    assert "Fz left the nominal band at sample 9" in str(found[0]) and "above" in str(found[0])
    assert "below" in str(found[1])


def test_constant_feature_with_minimum_width():
    nominal = np.zeros((5, 15, 6))
    assert Envelope(k=1).fit(nominal).first_excursion(np.full((15, 6), 0.01)).feature == "Fx"
    assert Envelope(k=1, min_width=0.5).fit(nominal).first_excursion(np.full((15, 6), 0.01)) is None


def test_bad_shapes():
    with pytest.raises(ValueError):
        Envelope().fit(np.zeros((1, 15, 6)))
    envelope = Envelope().fit(np.zeros((3, 15, 6)))
    with pytest.raises(ValueError):
        envelope.check(np.zeros((14, 6)))
