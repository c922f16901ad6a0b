"""The UCI Robot Execution Failures text format: a label line, 15 tab-led lines of 6 integers
(Fx Fy Fz Tx Ty Tz), blank lines between examples."""
from __future__ import annotations

import numpy as np

SAMPLES, CHANNELS = 15, 6


class FormatError(ValueError):
    """A file that is not in the format; the message names the file and line."""


def uci_text(traces, labels) -> str:
    """Write examples exactly as the UCI files are laid out."""
    blocks = []
    for trace, label in zip(traces, labels):
        rows = "".join("\t" + "\t".join(str(int(v)) for v in row) + "\n" for row in trace)
        blocks.append(f"{label}\n{rows}")
    return "\n\n".join(blocks)


def read_uci(text: str, source: str = "<text>") -> tuple[list[str], np.ndarray]:
    """Labels and an (examples, 15, 6) integer array."""
    lines = text.split("\n")
    labels, traces = [], []
    i = 0
    while i < len(lines):
        if not lines[i].strip():
            i += 1
            continue
        label = lines[i].strip()
        rows = []
        for k in range(1, SAMPLES + 1):
            n = i + k
            if n >= len(lines) or not lines[n].strip():
                raise FormatError(f"{source}:{i + 1}: example '{label}' ends after {k - 1} of {SAMPLES} samples")
            fields = lines[n].split()
            try:
                values = [int(v) for v in fields]
            except ValueError:
                raise FormatError(f"{source}:{n + 1}: expected {CHANNELS} integers, got '{lines[n].strip()}'") from None
            if len(values) != CHANNELS:
                raise FormatError(f"{source}:{n + 1}: expected {CHANNELS} integers, got {len(values)}")
            rows.append(values)
        labels.append(label)
        traces.append(rows)
        i += SAMPLES + 1
    if not labels:
        raise FormatError(f"{source}: no examples")
    return labels, np.array(traces, dtype=np.int64)
