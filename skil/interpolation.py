"""Example interpolation of seed 000, section 4.3.

Two traces are qualitatively similar when their averages have the same sign and so have the slopes
between consecutive groups of three samples (Figure 7). Two examples are neighbours when they have
the same class and at least one similar trace. For each example (the one that motivates the search)
and each of its neighbours one example is generated: similar traces are averaged, the others are
inherited from the motivating example. "Each pair of neighbour examples" is read as each unordered
pair, found while searching the neighbours of its first member, which is the motivating example.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

GROUP = 3  # samples per group in the qualitative description


def qualitative_signature(traces: np.ndarray) -> np.ndarray:
    """Signs of each trace's average and of the slopes between consecutive groups: examples x traces x signs."""
    traces = np.asarray(traces, dtype=float)
    n, samples, count = traces.shape
    usable = samples - samples % GROUP
    groups = traces[:, :usable].reshape(n, usable // GROUP, GROUP, count).mean(axis=2)  # n x groups x traces
    average = np.sign(traces.mean(axis=1))[:, None, :]
    slopes = np.sign(np.diff(groups, axis=1))
    return np.concatenate([average, slopes], axis=1).transpose(0, 2, 1)


def similar_traces(traces: np.ndarray) -> np.ndarray:
    """Boolean examples x examples x traces: trace t of examples i and j are qualitatively similar."""
    signature = qualitative_signature(traces)
    return np.all(signature[:, None] == signature[None, :], axis=3)


@dataclass
class Interpolated:
    """Generated examples with, for each, the original examples (motivating, neighbour) it came from."""

    traces: np.ndarray
    labels: dict[str, np.ndarray]
    parents: np.ndarray  # generated x 2 indices into the originals


def interpolate(traces: np.ndarray, labels: dict[str, np.ndarray] | np.ndarray) -> Interpolated:
    """One new example per unordered pair of neighbours (same labels, at least one similar trace)."""
    traces = np.asarray(traces, dtype=float)
    single = not isinstance(labels, dict)
    label_sets = {"class": np.asarray(labels, dtype=object)} if single else labels
    n = len(traces)
    same_class = np.ones((n, n), dtype=bool)
    for values in label_sets.values():
        same_class &= values[:, None] == values[None, :]
    similar = similar_traces(traces)
    neighbours = same_class & similar.any(axis=2)
    motivating, neighbour = np.nonzero(np.triu(neighbours, k=1))  # row-major: deterministic order
    mask = similar[motivating, neighbour][:, None, :]
    averaged = (traces[motivating] + traces[neighbour]) / 2
    new = np.where(mask, averaged, traces[motivating])
    new_labels = {k: v[motivating] for k, v in label_sets.items()}
    return Interpolated(new, new_labels["class"] if single else new_labels, np.stack([motivating, neighbour], axis=1))


def concat_labels(first, second):
    """Labels of two example sets one after the other (arrays, or dicts attribute -> array)."""
    if isinstance(first, dict):
        return {k: np.concatenate([np.asarray(first[k], dtype=object), second[k]]) for k in first}
    return np.concatenate([np.asarray(first, dtype=object), second])
