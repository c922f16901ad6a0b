"""Training the monitoring profiles: the nominal plan run N times in the cell (seed 001: "the human
will carry out an initial training phase for the nominal plan execution").

    python -m recovery_ebl train --runs 20 --seed 1000      # writes examples/cranfield/monitoring.golog
"""
from __future__ import annotations

from pathlib import Path

from golog.files import write_atomically

from .monitoring import DEFAULT_K, DEFAULT_MIN_WIDTH, Profiles, collect
from .supervisor import Supervisor
from .world_model import cell_digest, cell_layout


def train_profiles(kb_path: str | Path, runs: int = 20, seed: int = 1000, k: float = DEFAULT_K,
                   min_width: float = DEFAULT_MIN_WIDTH, on_run=None) -> Profiles:
    """Plan the knowledge base's problem, run the plan nominally `runs` times (seeds seed, seed+1, ...)
    and fit one profile per kind of elementary operation."""
    supervisor = Supervisor.from_file(kb_path, seed, monitoring=False)
    steps = supervisor.make_plan()
    samples = collect(cell_layout(supervisor.kb), steps, supervisor.plan.frame_task.initial,
                      supervisor.part_of, range(seed, seed + runs), on_run)
    profiles = Profiles.fit(samples, k, min_width)
    profiles.layout = cell_digest(supervisor.kb)
    return profiles


def write_profiles(profiles: Profiles, out: str | Path, runs: int, seed: int, k: float = DEFAULT_K,
                   min_width: float = DEFAULT_MIN_WIDTH) -> None:
    """The profiles as a golog file the knowledge base consults (written atomically)."""
    header = (f"% Monitoring profiles of the cell's elementary operations: the envelopes of the F2 features of\n"
              f"% their force/torque traces over {runs} nominal runs of the plan (seeds {seed} to {seed + runs - 1}).\n"
              f"% Written by `python -m recovery_ebl train --runs {runs} --seed {seed} --k {k:g} --min-width "
              f"{min_width:g}`;\n% train again rather than edit (recovery_ebl/monitoring.py says what the slots hold).\n")
    write_atomically(out, profiles.frames_text(header))
