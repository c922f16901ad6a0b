"""Figures: the Sammon map of a problem (Figure 6) and the accuracy summary (Figure 8). Needs matplotlib."""
from __future__ import annotations

from types import ModuleType
from typing import TYPE_CHECKING

import numpy as np

from .data import Problem
from .features import FeatureSpace
from .sammon import sammon

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from .tables import Tables

ALGORITHM_TITLES = {"skil": "SKIL", "qstar": "Q*", "1nn": "1-NN"}


def sammon_figure(problem: Problem, space: FeatureSpace, plt: ModuleType, title: str = "") -> Figure:
    """The Sammon map of the problem's examples in `space`, one marker a class (`plt`: matplotlib.pyplot)."""
    X = space.transform(problem.traces)
    scale = X.std(axis=0)
    Y, stress = sammon((X - X.mean(axis=0)) / np.where(scale > 0, scale, 1.0))
    labels = problem.single_labels() if len(problem.labels) == 1 else np.array(
        ["/".join(map(str, row)) for row in zip(*problem.labels.values())], dtype=object)
    figure, axes = plt.subplots(figsize=(6, 5))
    for index, value in enumerate(sorted(set(labels.tolist()))):
        here = labels == value
        axes.scatter(Y[here, 0], Y[here, 1], s=18, label=f"{value} ({here.sum()})", marker="osD^vx+*"[index % 8])
    axes.set_title(f"Sammon map of {title} ({space.label}, {space.traces} traces; stress {stress:.3f})", fontsize=9)
    axes.legend(fontsize=8)
    axes.set_xticks([])
    axes.set_yticks([])
    figure.tight_layout()
    return figure


def figure8_summary(tables: Tables, protocol: str = "paper") -> dict[str, dict[str, dict[str, float]]]:
    """Per file and algorithm: a worst three, b no processing, c best three, d best three interpolated."""
    out: dict[str, dict[str, dict[str, float]]] = {}
    rows = tables["rows"]
    for file in sorted({r["file"] for r in rows}):
        out[file] = {}
        for algorithm in ALGORITHM_TITLES:
            plain = [r for r in rows if r["file"] == file and r["algorithm"] == algorithm and r["table"] == "I"]
            interpolated = [r for r in rows if r["file"] == file and r["algorithm"] == algorithm
                            and r["table"] == "II" and r["protocol"] == protocol]
            if not plain:
                continue
            accuracies = sorted(r["accuracy"] for r in plain)
            raw = next(r["accuracy"] for r in plain if r["traces"] == 6 and r["strategy"] == "F1")
            entry = {"a": float(np.mean(accuracies[:3])), "b": raw, "c": float(np.mean(accuracies[-3:]))}
            if interpolated:
                entry["d"] = float(np.mean(sorted(r["accuracy"] for r in interpolated)[-3:]))
            out[file][algorithm] = entry
    return out


def figure8(tables: Tables, plt: ModuleType, protocol: str = "honest") -> Figure:
    """Figure 8 of the seed from the tables (`plt`: matplotlib.pyplot)."""
    summary = figure8_summary(tables, protocol)
    figure, axes = plt.subplots(1, len(summary), figsize=(4 * len(summary), 3.8), squeeze=False)
    bars = ("a", "b", "c", "d")
    for axis, (file, by_algorithm) in zip(axes[0], summary.items()):
        for offset, algorithm in enumerate(by_algorithm):
            values = [by_algorithm[algorithm].get(b, np.nan) for b in bars]
            axis.bar(np.arange(len(bars)) + offset * 0.27 - 0.27, values, width=0.27, label=ALGORITHM_TITLES[algorithm])
        axis.set_xticks(range(len(bars)), bars)
        axis.set_ylim(40, 100)
        axis.set_title(f"{file} (d: {protocol} protocol)", fontsize=9)
    axes[0, 0].set_ylabel("leave-one-out accuracy (%)", fontsize=8)
    # one legend for all panels, below them, where it covers no bar
    handles, names = axes[0, 0].get_legend_handles_labels()
    figure.legend(handles, names, loc="lower center", ncol=len(names), fontsize=8, frameon=False)
    figure.suptitle("a worst three, b no processing, c best three, d best three with interpolation", fontsize=8)
    figure.tight_layout(rect=(0, 0.08, 1, 1))
    return figure
