"""Hidden Markov models with Gaussian emissions, fitted by expectation-maximisation (Baum-Welch).

    hmm = GaussianHMM(n_states=5).fit([run_1, run_2, ...])     # runs: arrays (samples, channels)
    hmm.score(run)                                               # log p(run)
    hmm.increments(run)                                          # log p(x_t | x_1..t-1), per sample
    online = hmm.filter(); online.update(x)                      # the same, one sample at a time

The forward-backward passes are scaled (each step's probabilities normalised, the normalisers'
logarithms summed, each step's sum over states taken in logs), so that long runs do not underflow
and a sample far from every state still gets a finite, very low likelihood.
Covariances are "diag" (one variance per channel and state) or "full"; `min_covar` is added to
their diagonals after each M-step, so that a state seen on constant data stays proper (hmmlearn
adds it at initialisation only and floors the update by a prior instead; with `min_covar=0` and
no prior the two updates are the same, which the tests check).
"""
from __future__ import annotations

import math
from collections.abc import Iterable

import numpy as np
import numpy.typing as npt

from .classifier import FloatArray
from .errors import SkilError

COVARIANCES = ("diag", "full")


class GaussianHMM:
    """An HMM with one Gaussian per state (fitted state ends with `_`)."""

    startprob_: FloatArray    # states
    transmat_: FloatArray     # states x states
    means_: FloatArray        # states x channels
    covars_: FloatArray       # states x channels ("diag"), states x channels x channels ("full")
    history_: list[float]     # the log-likelihood of the runs at each EM step

    def __init__(self, n_states: int = 5, covariance: str = "diag", n_iter: int = 50, tol: float = 1e-3,
                 min_covar: float = 1e-3, random_state: int = 0) -> None:
        if n_states < 1:
            raise SkilError(f"an HMM needs at least one state, not {n_states}")
        if covariance not in COVARIANCES:
            raise SkilError(f"covariance must be one of {', '.join(COVARIANCES)}, not {covariance!r}")
        self.n_states, self.covariance, self.n_iter, self.tol = n_states, covariance, n_iter, tol
        self.min_covar, self.random_state = min_covar, random_state

    # ------------------------------------------------------------------- fit
    def fit(self, sequences: Iterable[npt.ArrayLike]) -> GaussianHMM:
        """Fit to runs (each an array samples x channels, all with the same channels)."""
        runs = _runs(sequences)
        data = np.concatenate(runs)
        if len(data) < self.n_states:
            raise SkilError(f"{len(data)} samples cannot fit an HMM of {self.n_states} states")
        self._initialise(data)
        self.history_ = []
        for _ in range(self.n_iter):
            total = self._em_step(runs)
            self.history_.append(total)
            if len(self.history_) > 1 and abs(total - self.history_[-2]) < self.tol:
                break
        return self

    def _initialise(self, data: FloatArray) -> None:
        k, d = self.n_states, data.shape[1]
        self.startprob_ = np.full(k, 1.0 / k)
        self.transmat_ = np.full((k, k), 1.0 / k)
        self.means_ = _kmeans(data, k, np.random.default_rng(self.random_state))
        cov = np.atleast_2d(np.cov(data, rowvar=False)) + self.min_covar * np.eye(d)
        self.covars_ = np.tile(np.diag(cov), (k, 1)) if self.covariance == "diag" else np.tile(cov, (k, 1, 1))

    def _em_step(self, runs: list[FloatArray]) -> float:
        k, d = self.n_states, runs[0].shape[1]
        start, trans = np.zeros(k), np.zeros((k, k))
        weight, first, second = np.zeros(k), np.zeros((k, d)), np.zeros((k, d) if self.covariance == "diag"
                                                                          else (k, d, d))
        total = 0.0
        for x in runs:
            log_b = self.log_emissions(x)
            alpha, log_c = self._forward(log_b)
            ratio = _ratio(log_b, log_c)
            beta = self._backward(ratio)
            total += float(log_c.sum())
            gamma = alpha * beta
            start += gamma[0]
            if len(x) > 1:
                trans += self.transmat_ * (alpha[:-1].T @ (ratio[1:] * beta[1:]))
            weight += gamma.sum(axis=0)
            first += gamma.T @ x
            if self.covariance == "diag":
                second += gamma.T @ (x * x)
            else:
                second += np.einsum("tk,ti,tj->kij", gamma, x, x)
        self.startprob_ = start / start.sum()
        rows = trans.sum(axis=1, keepdims=True)
        self.transmat_ = np.where(rows > 0, trans / np.where(rows > 0, rows, 1.0), self.transmat_)
        seen = weight > 1e-12
        w = np.where(seen, weight, 1.0)
        means = np.where(seen[:, None], first / w[:, None], self.means_)
        if self.covariance == "diag":
            var = second / w[:, None] - means ** 2
            covars = np.maximum(var, 0.0) + self.min_covar
            self.covars_ = np.where(seen[:, None], covars, self.covars_)
        else:
            cov = second / w[:, None, None] - np.einsum("ki,kj->kij", means, means)
            cov = 0.5 * (cov + cov.transpose(0, 2, 1)) + self.min_covar * np.eye(d)
            self.covars_ = np.where(seen[:, None, None], cov, self.covars_)
        self.means_ = means
        return total

    # ------------------------------------------------------------ likelihood
    def log_emissions(self, x: npt.ArrayLike) -> FloatArray:
        """log N(x_t; mean_k, covar_k): (samples, states)."""
        x = np.atleast_2d(np.asarray(x, dtype=float))
        d = x.shape[1]
        if self.covariance == "diag":
            var = self.covars_
            diff = x[:, None, :] - self.means_[None]
            return -0.5 * (d * math.log(2 * math.pi) + np.log(var).sum(axis=1)[None]
                           + (diff * diff / var[None]).sum(axis=2))
        out = np.empty((len(x), self.n_states))
        for j in range(self.n_states):
            chol = np.linalg.cholesky(self.covars_[j])
            z = np.linalg.solve(chol, (x - self.means_[j]).T)
            out[:, j] = -0.5 * (d * math.log(2 * math.pi) + 2 * np.log(np.diag(chol)).sum() + (z * z).sum(axis=0))
        return out

    def _forward(self, log_b: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Normalised forward probabilities and the log normaliser of each step (log p(x_t | x_<t))."""
        alpha, log_c = np.empty_like(log_b), np.empty(len(log_b))
        prior = self.startprob_
        for t in range(len(log_b)):
            if t:
                prior = alpha[t - 1] @ self.transmat_
            alpha[t], log_c[t] = _normalised(prior, log_b[t])
        return alpha, log_c

    def _backward(self, ratio: FloatArray) -> FloatArray:
        """Backward probabilities scaled by the forward normalisers; ratio = b_t / c_t per state."""
        beta = np.empty_like(ratio)
        beta[-1] = 1.0
        for t in range(len(ratio) - 2, -1, -1):
            beta[t] = self.transmat_ @ (ratio[t + 1] * beta[t + 1])
        return beta

    def increments(self, sequence: npt.ArrayLike) -> FloatArray:
        """log p(x_t | x_1..x_t-1) for each sample t (their sum is `score`)."""
        self._check_fitted()
        return self._forward(self.log_emissions(_runs([sequence], self.means_.shape[1])[0]))[1]

    def score(self, sequence: npt.ArrayLike) -> float:
        """log p(sequence)."""
        return float(self.increments(sequence).sum())

    def filter(self) -> ForwardFilter:
        """An online forward filter: feed it samples one at a time."""
        self._check_fitted()
        return ForwardFilter(self)

    def _check_fitted(self) -> None:
        if not hasattr(self, "means_"):
            raise SkilError("the HMM has not been fitted yet")


class ForwardFilter:
    """The forward pass of an HMM, one sample at a time (what online anomaly identification runs)."""

    def __init__(self, hmm: GaussianHMM) -> None:
        self.hmm = hmm
        self.alpha: FloatArray | None = None
        self.log_likelihood = 0.0

    def update(self, x: npt.ArrayLike) -> float:
        """Take one sample; return log p(x | the samples before)."""
        log_b = self.hmm.log_emissions(np.asarray(x, dtype=float)[None])[0]
        prior = self.hmm.startprob_ if self.alpha is None else self.alpha @ self.hmm.transmat_
        self.alpha, increment = _normalised(prior, log_b)
        self.log_likelihood += increment
        return increment


def _normalised(prior: FloatArray, log_b: FloatArray) -> tuple[FloatArray, float]:
    """prior * b normalised, and the log of its sum, computed in logs: a sample no state with any
    prior probability explains still gets a finite (very low) likelihood."""
    with np.errstate(divide="ignore"):
        la = np.log(prior) + log_b
    top = la.max()
    a = np.exp(la - top)
    total = a.sum()
    return a / total, float(top + math.log(total))


def _ratio(log_b: FloatArray, log_c: FloatArray) -> FloatArray:
    """b_t / c_t per state, capped where a state the forward pass gave no weight would overflow."""
    return np.exp(np.minimum(log_b - log_c[:, None], 700.0))


def _runs(sequences: Iterable[npt.ArrayLike], channels: int | None = None) -> list[FloatArray]:
    runs = []
    for i, s in enumerate(sequences):
        x = np.asarray(s, dtype=float)
        if x.ndim == 1:
            x = x[:, None]
        if x.ndim != 2 or len(x) == 0:
            raise SkilError(f"run {i}: a run is an array (samples, channels) with at least one sample, "
                            f"not of shape {x.shape}")
        if not np.isfinite(x).all():
            raise SkilError(f"run {i}: holds values that are not finite numbers")
        if channels is not None and x.shape[1] != channels:
            raise SkilError(f"run {i}: has {x.shape[1]} channels where the model has {channels}")
        channels = x.shape[1]
        runs.append(x)
    if not runs:
        raise SkilError("no runs to fit")
    return runs


def _kmeans(data: FloatArray, k: int, rng: np.random.Generator, iterations: int = 20) -> FloatArray:
    """k-means++ seeding and Lloyd's iterations: the initial means."""
    seeds = [data[rng.integers(len(data))]]
    for _ in range(1, k):
        d2 = np.min(((data[:, None, :] - np.array(seeds)[None]) ** 2).sum(axis=2), axis=1)
        p = d2 / d2.sum() if d2.sum() > 0 else np.full(len(data), 1.0 / len(data))
        seeds.append(data[rng.choice(len(data), p=p)])
    centres = np.array(seeds)
    for _ in range(iterations):
        label = np.argmin(((data[:, None, :] - centres[None]) ** 2).sum(axis=2), axis=1)
        new = np.array([data[label == j].mean(axis=0) if (label == j).any() else centres[j] for j in range(k)])
        if np.allclose(new, centres):
            break
        centres = new
    return centres
