"""Domain-independent heuristics on ground tasks: blind, h_max, h_add, h_FF, LM-cut.

Each is built from a `GroundTask` and called with a state (an int bitset); it returns a cost
estimate, `inf` for a state from which the goal is unreachable even ignoring deletes.
"""

from planner.heuristics.basic import BlindHeuristic, HAddHeuristic, HFFHeuristic, HMaxHeuristic
from planner.heuristics.lmcut import LMCutHeuristic
from planner.heuristics.relaxation import INF, RelaxedTask
from planner.limits import UNLIMITED, Limits

HEURISTICS = {
    "blind": BlindHeuristic,
    "hmax": HMaxHeuristic,
    "hadd": HAddHeuristic,
    "hff": HFFHeuristic,
    "lmcut": LMCutHeuristic,
}


def make_heuristic(name: str, task, limits: Limits = UNLIMITED):
    """The heuristic called `name` (a key of HEURISTICS) for the ground `task`; its set-up and
    its evaluations stop with `LimitExceeded` when `limits` are passed."""
    if name not in HEURISTICS:
        raise ValueError(f"unknown heuristic {name!r}; choose from {', '.join(HEURISTICS)}")
    return HEURISTICS[name](task, limits=limits)


__all__ = [
    "HEURISTICS",
    "INF",
    "BlindHeuristic",
    "HAddHeuristic",
    "HFFHeuristic",
    "HMaxHeuristic",
    "LMCutHeuristic",
    "RelaxedTask",
    "make_heuristic",
]
