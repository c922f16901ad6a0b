"""Discrete dynamic movement primitives (DMPs): a motion learned from one demonstration.

One point attractor per degree of freedom (seed 002, Appendix D; Pastor et al. 2009):

    tau v' = K (g - x) - D v - K (g - x0) s + K f(s)        tau x' = v        tau s' = -alpha s

with spring `K`, damper `D` (critical, 2 sqrt(K), unless given), goal `g`, start `x0`, phase `s`
and temporal scale `tau` (the motion's duration). The forcing term is a phase-weighted mixture
of Gaussian basis functions, f(s) = s * sum_i psi_i(s) w_i / sum_i psi_i(s), whose weights are
fitted by least squares to what the demonstration needs. The `(g - x0) s` term keeps the learned
shape when the goal moves, also where the demonstration starts and ends at the same place.

    dmp = DMP(n_basis=50).fit(demo, dt)          # demo: (samples, dofs)
    path = dmp.rollout()                         # reproduces the demonstration
    path = dmp.rollout(goal=g, duration=2.0)     # goal change, temporal scaling

The fit reads the demonstration's velocities and accelerations off a quintic spline through it
(a cubic one's accelerations cost 20 times the reproduction error on 200 samples), and
a rollout integrates the linear system exactly over each step (the phase, hence the forcing term,
is known in closed form; it is taken linear over a step): reproducing a smooth demonstration then
has errors of the basis fit only, not of the integration step.
"""
from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike
from scipy.interpolate import make_interp_spline
from scipy.linalg import expm
from scipy.signal import lfilter, lfiltic

from .errors import CellError

MIN_SAMPLES = 6        # the quintic spline the fit reads derivatives from needs six


class DMPError(CellError, ValueError):
    """A demonstration a DMP cannot be fitted to, or a rollout it cannot make; the message says why."""


class DMP:
    """A discrete DMP for any number of degrees of freedom (fitted state ends with `_`)."""

    def __init__(self, n_basis: int = 50, stiffness: float = 150.0, damping: float | None = None,
                 alpha: float = 4.0, overlap: float = 1.5, regularisation: float = 1e-9, substeps: int = 10) -> None:
        if n_basis < 2:
            raise DMPError(f"a DMP needs at least 2 basis functions, not {n_basis}")
        if not stiffness > 0:
            raise DMPError(f"the spring constant must be positive, not {stiffness}")
        self.n_basis, self.stiffness, self.alpha = n_basis, float(stiffness), float(alpha)
        self.damping = 2.0 * math.sqrt(stiffness) if damping is None else float(damping)
        self.overlap, self.regularisation, self.substeps = overlap, regularisation, int(substeps)
        # centres evenly spaced in time, hence exponentially in phase
        self.centres = np.exp(-self.alpha * np.linspace(0.0, 1.0, n_basis))
        gaps = np.diff(self.centres)
        widths = np.append(gaps, gaps[-1])
        self.widths = 1.0 / (overlap * widths) ** 2

    # ------------------------------------------------------------------ model
    def phase(self, t: ArrayLike, duration: float) -> np.ndarray:
        """The canonical system's phase at times t of a motion lasting `duration`."""
        return np.exp(-self.alpha * np.asarray(t, dtype=float) / duration)

    def _features(self, s: np.ndarray) -> np.ndarray:
        psi = np.exp(-self.widths * (s[:, None] - self.centres) ** 2)
        return psi * s[:, None] / psi.sum(axis=1, keepdims=True)

    def forcing(self, s: ArrayLike) -> np.ndarray:
        """The learned forcing term at phases s: (len(s), dofs)."""
        return self._features(np.asarray(s, dtype=float)) @ self.weights_

    # -------------------------------------------------------------------- fit
    def fit(self, demonstration: ArrayLike, dt: float) -> DMP:
        """Fit to one demonstration sampled every `dt` seconds: an array (samples, dofs)."""
        y = np.asarray(demonstration, dtype=float)
        if y.ndim == 1:
            y = y[:, None]
        if y.ndim != 2 or y.shape[1] == 0:
            raise DMPError(f"a demonstration is an array (samples, degrees of freedom), not of shape {y.shape}")
        if not np.isfinite(y).all():
            raise DMPError("the demonstration holds values that are not finite numbers")
        if not (math.isfinite(dt) and dt > 0):
            raise DMPError(f"the sampling period must be a positive number of seconds, not {dt}")
        if len(y) < max(self.n_basis, MIN_SAMPLES):
            raise DMPError(f"a demonstration of {len(y)} samples is too short to fit {self.n_basis} basis "
                           f"functions (it needs at least {max(self.n_basis, MIN_SAMPLES)})")
        duration = (len(y) - 1) * dt
        t = np.linspace(0.0, duration, len(y))
        spline = make_interp_spline(t, y, k=5, axis=0)
        yd, ydd = spline(t, 1), spline(t, 2)
        x0, g = y[0], y[-1]
        s = self.phase(t, duration)
        k, d, tau = self.stiffness, self.damping, duration
        target = (tau * tau * ydd + d * tau * yd) / k - (g - y) + (g - x0) * s[:, None]
        phi = self._features(s)
        gram = phi.T @ phi + self.regularisation * np.eye(self.n_basis)
        self.weights_ = np.linalg.solve(gram, phi.T @ target)
        self.start_, self.goal_, self.duration_, self.dt_ = x0, g, duration, float(dt)
        self.start_velocity_ = yd[0]
        self.n_dofs_ = y.shape[1]
        return self

    # ---------------------------------------------------------------- rollout
    def rollout(self, start: ArrayLike | None = None, goal: ArrayLike | None = None, duration: float | None = None,
                dt: float | None = None, samples: int | None = None,
                start_velocity: ArrayLike | None = None) -> np.ndarray:
        """Positions (samples, dofs) of the motion from `start` to `goal` lasting `duration`, sampled
        every `dt` (defaults: the demonstration's); `samples` (default: up to the end of the
        duration) may carry it on past the end, where it settles on the goal. It starts with the
        demonstration's velocity (scaled to the duration) unless `start_velocity` says otherwise."""
        if not hasattr(self, "weights_"):
            raise DMPError("the DMP has not been fitted to a demonstration yet")
        x0 = self._vector(self.start_ if start is None else start, "start")
        g = self._vector(self.goal_ if goal is None else goal, "goal")
        tau = self.duration_ if duration is None else float(duration)
        step = self.dt_ if dt is None else float(dt)
        if not (math.isfinite(tau) and tau > 0) or not (math.isfinite(step) and step > 0):
            raise DMPError(f"duration and sampling period must be positive, not {tau} and {step}")
        n = int(round(tau / step)) + 1 if samples is None else int(samples)
        if n < 1:
            raise DMPError(f"a rollout has at least one sample, not {n}")
        v0 = tau * (self.start_velocity_ * self.duration_ / tau if start_velocity is None
                     else self._vector(start_velocity, "start velocity"))
        h = step / self.substeps
        fine = (n - 1) * self.substeps + 1
        s = self.phase(np.arange(fine) * h, tau)
        u = self.stiffness * (g + self.forcing(s) - np.outer(s, g - x0)) / tau
        return self._integrate(x0, v0, u, tau, h)[::self.substeps]

    def _integrate(self, x0: np.ndarray, v0: np.ndarray, u: np.ndarray, tau: float, h: float) -> np.ndarray:
        """Positions of the system d/dt [x, v] = A [x, v] + [0, u] from (x0, v0), the input u
        (steps, dofs) linear between samples h apart: exact over each step (first-order hold),
        run as a second-order recursion in x alone (Cayley-Hamilton), a C loop in lfilter."""
        k, d = self.stiffness, self.damping
        m = np.zeros((4, 4))
        m[:2, :2] = np.array([[0.0, 1.0 / tau], [-k / tau, -d / tau]]) * h
        m[:2, 2] = [0.0, h]
        m[2, 3] = 1.0
        e = expm(m)
        phi, g0, g1 = e[:2, :2], e[:2, 2] - e[:2, 3], e[:2, 3]
        # z' = phi z + g0 u_k + g1 u_k+1; with phi^2 = tr phi - det I:
        # x_k+2 - tr x_k+1 + det x_k = c0 u_k + c1 u_k+1 + c2 u_k+2
        tr, det = np.trace(phi), np.linalg.det(phi)
        c0 = (phi @ g0 - tr * g0)[0]
        c1 = (phi @ g1 + g0 - tr * g1)[0]
        c2 = g1[0]
        out = np.empty_like(u)
        out[0] = x0
        if len(u) == 1:
            return out
        out[1] = phi[0, 0] * x0 + phi[0, 1] * v0 + g0[0] * u[0] + g1[0] * u[1]
        if len(u) > 2:
            b, a = [c2, c1, c0], [1.0, -tr, det]
            zi = np.stack([lfiltic(b, a, [out[1, j], out[0, j]], [u[1, j], u[0, j]]) for j in range(u.shape[1])],
                          axis=1)
            out[2:] = lfilter(b, a, u[2:], axis=0, zi=zi)[0]
        return out

    def _vector(self, value: ArrayLike, what: str) -> np.ndarray:
        v = np.atleast_1d(np.asarray(value, dtype=float))
        if v.shape != (self.n_dofs_,) or not np.isfinite(v).all():
            raise DMPError(f"the {what} must be {self.n_dofs_} finite numbers, not {value!r}")
        return v
