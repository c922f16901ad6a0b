"""The Gaussian HMM: the forward pass and one EM step against hmmlearn, EM never lowers the
likelihood, the online filter is the batch pass, bad input."""
import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from skil.errors import SkilError
from skil.hmm import GaussianHMM


def walks(seed, runs=4, samples=50, channels=3):
    rng = np.random.default_rng(seed)
    return [np.cumsum(rng.normal(size=(samples, channels)), axis=0) * 0.1 + rng.normal(size=channels)
            for _ in range(runs)]


@pytest.mark.parametrize("covariance", ["diag", "full"])
def test_the_likelihood_and_one_em_step_are_hmmlearns(covariance):
    hmmlearn = pytest.importorskip("hmmlearn.hmm")
    runs = walks(0)
    ours = GaussianHMM(n_states=3, covariance=covariance, min_covar=0.0)
    ours._initialise(np.concatenate(runs))
    ref = hmmlearn.GaussianHMM(n_components=3, covariance_type=covariance, n_iter=1, init_params="",
                               params="stmc", covars_prior=0, covars_weight=0 if covariance == "full" else 1, tol=0)
    ref.startprob_, ref.transmat_ = ours.startprob_.copy(), ours.transmat_.copy()
    ref.means_, ref.covars_ = ours.means_.copy(), ours.covars_.copy()
    data, lengths = np.concatenate(runs), [len(r) for r in runs]
    assert sum(ours.score(r) for r in runs) == pytest.approx(ref.score(data, lengths), rel=1e-12)
    ours._em_step(runs)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ref.fit(data, lengths)
    assert np.allclose(ours.startprob_, ref.startprob_, atol=1e-12)
    assert np.allclose(ours.transmat_, ref.transmat_, atol=1e-12)
    assert np.allclose(ours.means_, ref.means_, atol=1e-12)
    assert np.allclose(ours.covars_, ref._covars_, atol=1e-12)


@settings(max_examples=15, deadline=None)
@given(seed=st.integers(0, 10 ** 6), states=st.integers(1, 6), covariance=st.sampled_from(["diag", "full"]))
def test_em_never_lowers_the_likelihood(seed, states, covariance):
    hmm = GaussianHMM(n_states=states, covariance=covariance, n_iter=15, tol=0.0, min_covar=0.0,
                      random_state=seed).fit(walks(seed, runs=3, samples=30, channels=2))
    steps = np.diff(hmm.history_)
    assert (steps > -1e-6 * np.abs(hmm.history_[1:])).all()
    assert np.allclose(hmm.transmat_.sum(axis=1), 1.0) and hmm.startprob_.sum() == pytest.approx(1.0)


def test_the_online_filter_gives_the_batch_increments_and_they_sum_to_the_score():
    runs = walks(3)
    hmm = GaussianHMM(n_states=4).fit(runs[:3])
    online = hmm.filter()
    step = [online.update(x) for x in runs[3]]
    assert np.allclose(step, hmm.increments(runs[3]), atol=1e-9)
    assert online.log_likelihood == pytest.approx(hmm.score(runs[3]), rel=1e-12)


def test_a_sample_far_from_every_state_is_very_unlikely_not_an_error():
    hmm = GaussianHMM(n_states=3).fit(walks(4))
    run = walks(5)[0].copy()
    run[20] = 1e6
    increments = hmm.increments(run)
    assert np.isfinite(increments).all()
    assert increments[20] < increments[np.arange(len(run)) != 20].min() - 1e6


def test_constant_channels_keep_the_states_proper():
    runs = [np.column_stack([np.sin(np.linspace(0, 3, 40)), np.ones(40)]) for _ in range(3)]
    hmm = GaussianHMM(n_states=3).fit(runs)
    assert np.isfinite(hmm.score(runs[0])) and (hmm.covars_ > 0).all()


@pytest.mark.parametrize("runs, message", [
    ([], "no runs"),
    ([np.zeros((0, 2))], "at least one sample"),
    ([np.full((10, 2), np.nan)], "not finite"),
    ([np.zeros((10, 2)), np.zeros((10, 3))], "has 3 channels where the model has 2"),
    ([np.zeros((2, 2))], "cannot fit an HMM of 5 states"),
])
def test_runs_that_cannot_be_fitted_are_refused(runs, message):
    with pytest.raises(SkilError, match=message):
        GaussianHMM(n_states=5).fit(runs)


def test_bad_hyper_parameters_and_an_unfitted_model_are_refused():
    with pytest.raises(SkilError, match="covariance must be one of"):
        GaussianHMM(covariance="spherical")
    with pytest.raises(SkilError, match="at least one state"):
        GaussianHMM(n_states=0)
    with pytest.raises(SkilError, match="not been fitted"):
        GaussianHMM().score(np.zeros((3, 2)))
    hmm = GaussianHMM(n_states=2).fit(walks(1))
    with pytest.raises(SkilError, match="has 2 channels where the model has 3"):
        hmm.score(np.zeros((5, 2)))
