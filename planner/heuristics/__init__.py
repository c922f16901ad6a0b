"""Domain-independent heuristics on ground tasks: blind, h_max, h_add, h_FF, LM-cut.

Each is built from a `GroundTask` and called with a state (an int bitset); it returns a cost
estimate, `inf` for a state from which the goal is unreachable even ignoring deletes. Each is a
`Heuristic` (planner/heuristics/protocol.py): its `name`, whether it is `admissible`, its `label`.
"""

from __future__ import annotations

from planner.ground import GroundTask
from planner.heuristics.basic import BlindHeuristic, HAddHeuristic, HFFHeuristic, HMaxHeuristic
from planner.heuristics.lmcut import LMCutHeuristic
from planner.heuristics.relaxation import INF, RelaxedTask
from planner.limits import UNLIMITED, Limits

TYPE_CHECKING = False  # (not typing's: the planner's start-up does without importing typing)
if TYPE_CHECKING:
    from planner.heuristics.protocol import Heuristic, HeuristicFactory

HEURISTICS: dict[str, HeuristicFactory] = {
    "blind": BlindHeuristic,
    "hmax": HMaxHeuristic,
    "hadd": HAddHeuristic,
    "hff": HFFHeuristic,
    "lmcut": LMCutHeuristic,
}


def make_heuristic(name: str, task: GroundTask, limits: Limits = UNLIMITED) -> Heuristic:
    """The heuristic called `name` (a key of HEURISTICS) for the ground `task`; its set-up and
    its evaluations stop with `LimitExceeded` when `limits` are passed."""
    if name not in HEURISTICS:
        raise ValueError(f"unknown heuristic {name!r}; choose from {', '.join(HEURISTICS)}")
    return HEURISTICS[name](task, limits=limits)


def __getattr__(name: str) -> object:
    if name == "Heuristic":  # loaded on demand: it imports typing
        from planner.heuristics.protocol import Heuristic

        return Heuristic
    raise AttributeError(f"module 'planner.heuristics' has no attribute {name!r}")


__all__ = [
    "HEURISTICS",
    "INF",
    "BlindHeuristic",
    "HAddHeuristic",
    "HFFHeuristic",
    "HMaxHeuristic",
    "Heuristic",
    "LMCutHeuristic",
    "RelaxedTask",
    "make_heuristic",
]
