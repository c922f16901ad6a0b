"""Example interpolation of seed 000, section 4.3.

Two traces are qualitatively similar when their averages have the same sign and so have the slopes
between consecutive groups of three samples (Figure 7). Two examples are neighbours when they have
the same class and at least one similar trace. For each example (the one that motivates the search)
and each of its neighbours one example is generated: similar traces are averaged, the others are
inherited from the motivating example. "Each pair of neighbour examples" is read as each unordered
pair, found while searching the neighbours of its first member, which is the motivating example.
"""
from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from .classifier import FloatArray, IndexArray, LabelArray, Labels, LabelsLike
from .errors import ProblemTooLarge

GROUP = 3  # samples per group in the qualitative description


def qualitative_signature(traces: npt.ArrayLike) -> FloatArray:
    """Signs of each trace's average and of the slopes between consecutive groups: examples x traces x signs."""
    traces = np.asarray(traces, dtype=float)
    n, samples, count = traces.shape
    usable = samples - samples % GROUP
    groups = traces[:, :usable].reshape(n, usable // GROUP, GROUP, count).mean(axis=2)  # n x groups x traces
    average = np.sign(traces.mean(axis=1))[:, None, :]
    slopes = np.sign(np.diff(groups, axis=1))
    return np.concatenate([average, slopes], axis=1).transpose(0, 2, 1)


@dataclass
class Interpolated:
    """Generated examples with, for each, the original examples (motivating, neighbour) it came from."""

    traces: FloatArray
    labels: Labels       # like the originals': an array, or a dict attribute -> array
    parents: IndexArray  # generated x 2 indices into the originals


def interpolate(traces: npt.ArrayLike, labels: LabelsLike, max_examples: int | None = None) -> Interpolated:
    """One new example per unordered pair of neighbours (same labels, at least one similar trace).

    The neighbours are searched by blocks of motivating examples, in memory linear in the examples;
    ProblemTooLarge if more than `max_examples` (None: no limit) would be generated.
    """
    traces = np.asarray(traces, dtype=float)
    single = not isinstance(labels, Mapping)
    label_sets = ({k: np.asarray(v, dtype=object) for k, v in labels.items()} if isinstance(labels, Mapping)
                  else {"class": np.asarray(labels, dtype=object)})
    signature = qualitative_signature(traces)
    motivating, neighbour = _neighbour_pairs(signature, _class_codes(label_sets), max_examples)
    mask = np.all(signature[motivating] == signature[neighbour], axis=2)[:, None, :]  # the similar traces
    averaged = (traces[motivating] + traces[neighbour]) / 2
    new = np.where(mask, averaged, traces[motivating])
    new_labels = {k: v[motivating] for k, v in label_sets.items()}
    return Interpolated(new, new_labels["class"] if single else new_labels, np.stack([motivating, neighbour], axis=1))


def _class_codes(label_sets: dict[str, LabelArray]) -> npt.NDArray[np.int64]:
    """One integer per example, equal for two examples exactly when all their labels are."""
    lookup: dict[tuple[object, ...], int] = {}
    return np.array([lookup.setdefault(row, len(lookup)) for row in zip(*label_sets.values())], dtype=np.int64)


BLOCK_COMPARISONS = 2 ** 24  # signature comparisons per block of motivating examples


def _neighbour_pairs(
    signature: FloatArray, classes: npt.NDArray[np.int64], max_pairs: int | None
) -> tuple[IndexArray, IndexArray]:
    """(motivating, neighbour) of each unordered pair of neighbours, motivating < neighbour, in
    row-major order."""
    n = len(signature)
    step = max(1, BLOCK_COMPARISONS // max(1, n * signature.shape[1] * signature.shape[2]))
    found: list[tuple[IndexArray, IndexArray]] = []
    count = 0
    for start in range(0, n, step):
        rows = np.arange(start, min(n, start + step))
        similar = np.all(signature[rows, None] == signature[None, :], axis=3).any(axis=2)
        pairs = similar & (classes[rows, None] == classes[None, :]) & (np.arange(n)[None, :] > rows[:, None])
        motivating, neighbour = np.nonzero(pairs)
        count += motivating.size
        if max_pairs is not None and count > max_pairs:
            raise ProblemTooLarge(f"interpolation would make more than {max_pairs} examples from {n} "
                                  f"(already {count} from the first {rows[-1] + 1}): more than fit in memory; "
                                  f"evaluate without interpolation, or on fewer examples or features")
        found.append((motivating + start, neighbour))
    if not found:
        return np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)
    return np.concatenate([f[0] for f in found]), np.concatenate([f[1] for f in found])


def concat_labels(first: LabelsLike, second: Labels) -> Labels:
    """Labels of two example sets one after the other (arrays, or dicts attribute -> array)."""
    if isinstance(first, Mapping):
        if not isinstance(second, Mapping):
            raise TypeError("labels of one attribute cannot follow labels of several")
        return {k: np.concatenate([np.asarray(first[k], dtype=object), second[k]]) for k in first}
    if isinstance(second, Mapping):
        raise TypeError("labels of several attributes cannot follow labels of one")
    return np.concatenate([np.asarray(first, dtype=object), second])
