"""What a search asks of a heuristic (`planner.heuristics.Heuristic`).

A module of its own because it imports `typing`, which the planner's start-up does without: the
searches name the protocol in annotations only, and `planner.heuristics` loads this module when
`Heuristic` is asked for.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Protocol

if TYPE_CHECKING:
    from planner.ground import GroundTask
    from planner.limits import Limits


class Heuristic(Protocol):
    """A state evaluator built for one ground task.

    Called with a state (an int bitset), it returns an estimate of the cost from there to the
    goal: `INF` where the goal is unreachable even ignoring deletes. `name` is its key in
    `planner.heuristics.HEURISTICS`; `admissible` says the estimate never exceeds the optimal
    cost, which makes A*'s plans optimal; `label` is what `SearchResult.heuristic` shows
    (the name, and for LM-cut which computation ran).
    """

    name: str
    admissible: bool

    @property
    def label(self) -> str: ...

    def __call__(self, state: int) -> float: ...


class HeuristicFactory(Protocol):
    """How a heuristic is made for a task (a value of `planner.heuristics.HEURISTICS`)."""

    def __call__(self, task: GroundTask, *, limits: Limits = ...) -> Heuristic: ...
