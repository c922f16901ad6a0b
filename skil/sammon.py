"""Sammon mapping (Sammon 1969): points in the plane whose distances keep the originals' (Figure 6)."""
from __future__ import annotations

import numpy as np
import numpy.typing as npt
from scipy.spatial.distance import pdist, squareform

from .classifier import FloatArray


def sammon(X: npt.ArrayLike, dimensions: int = 2, iterations: int = 500, step: float = 0.3,
           tolerance: float = 1e-9) -> tuple[FloatArray, float]:
    """(embedding, stress). Starts from the principal components; Sammon's pseudo-Newton steps."""
    X = np.asarray(X, dtype=float)
    n = len(X)
    if n < 3:
        raise ValueError("a Sammon map needs at least three examples")
    D = squareform(pdist(X))
    scale = D[np.triu_indices(n, 1)].sum()
    if scale == 0:
        raise ValueError("all examples are identical")
    D_safe = np.where(D > 0, D, 1.0)
    np.fill_diagonal(D_safe, 1.0)
    weights = np.where(D > 0, 1.0 / D_safe, 0.0)  # identical examples do not pull on each other
    np.fill_diagonal(weights, 0.0)
    centred = X - X.mean(axis=0)
    _, _, vt = np.linalg.svd(centred, full_matrices=False)
    Y = centred @ vt[:dimensions].T
    Y = Y + 1e-6 * np.arange(n)[:, None]  # separate duplicates deterministically

    def stress(Y: FloatArray) -> tuple[float, FloatArray]:
        d = squareform(pdist(Y))
        return float(((D - d) ** 2 * weights).sum() / 2 / scale), d

    E, d = stress(Y)
    for _ in range(iterations):
        d_safe = np.where(d > 0, d, 1e-12)
        np.fill_diagonal(d_safe, 1.0)
        delta = (D - d) / (D_safe * d_safe) * (weights > 0)
        np.fill_diagonal(delta, 0.0)
        diff = Y[:, None, :] - Y[None, :, :]
        gradient = -(delta[:, :, None] * diff).sum(axis=1)
        term = (weights > 0) / (D_safe * d_safe)
        curvature = (D - d)[:, :, None] - diff ** 2 / d_safe[:, :, None] * (1 + (D - d) / d_safe)[:, :, None]
        hessian = -(term[:, :, None] * curvature).sum(axis=1)
        update = gradient / np.maximum(np.abs(hessian), 1e-12)
        for _ in range(20):  # halve the step until the stress goes down
            Y_new = Y - step * update
            E_new, d_new = stress(Y_new)
            if E_new < E:
                break
            step /= 2
        else:
            break
        converged = E - E_new < tolerance * E
        Y, E, d = Y_new, E_new, d_new
        if converged:
            break
    return Y, E
