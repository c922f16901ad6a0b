"""What a search returns."""

from __future__ import annotations

from planner.ground import GroundOperator
from planner.status import SearchStatus
from planner.value import Record

TYPE_CHECKING = False  # (not typing's: the planner's start-up does without importing typing)
if TYPE_CHECKING:
    from typing import Final, TypedDict

    class SearchJSON(TypedDict):
        """`SearchResult.to_json()`: the result as JSON."""

        status: str  # a SearchStatus (python -m planner reports "invalid" for a plan that fails validation)
        length: int | None
        cost: float | None
        optimal: bool
        expanded: int
        generated: int
        seconds: float
        reason: str
        algorithm: str
        heuristic: str
        lower_bound: float | None
        plan: list[str]

SOLVED: Final = SearchStatus.SOLVED
UNSOLVABLE: Final = SearchStatus.UNSOLVABLE


class SearchResult(Record):
    """The outcome of one search. `plan` is empty unless `status is SearchStatus.SOLVED`.

    `status` is a `SearchStatus`: SOLVED, UNSOLVABLE, OUT_OF_TIME or OUT_OF_MEMORY (a `StrEnum`:
    it is the string "solved" etc., in JSON as in text).
    `optimal` is True when the search guarantees the plan's cost is minimal (A* or uniform-cost
    search with admissible estimates); `reason` says why there is no plan. `lower_bound` is what
    the search has proven of the optimal cost: for A* and uniform-cost search, the largest f it
    popped, also when it ran out of budget; the cost itself whenever the plan is optimal; None
    where nothing is proven (greedy and depth-first search, unsolvable tasks). `heuristic` names
    what guided the search, e.g. "lmcut (compiled)" ("" for none).
    """

    __slots__ = ("status", "plan", "cost", "expanded", "generated", "evaluated", "seconds",
                 "reason", "optimal", "algorithm", "heuristic", "lower_bound")

    def __init__(
        self,
        status: SearchStatus,
        plan: list[GroundOperator] | None = None,
        cost: float | None = None,
        expanded: int = 0,
        generated: int = 0,
        evaluated: int = 0,
        seconds: float = 0.0,
        reason: str = "",
        optimal: bool = False,
        algorithm: str = "",
        heuristic: str = "",
        lower_bound: float | None = None,
    ) -> None:
        self.status = status
        self.plan = [] if plan is None else plan
        self.cost = cost
        self.expanded = expanded
        self.generated = generated
        self.evaluated = evaluated
        self.seconds = seconds
        self.reason = reason
        self.optimal = optimal
        self.algorithm = algorithm
        self.heuristic = heuristic
        self.lower_bound = lower_bound

    @property
    def solved(self) -> bool:
        return self.status == SOLVED

    @property
    def length(self) -> int:
        return len(self.plan)

    def plan_strings(self) -> list[str]:
        return [op.name for op in self.plan]

    def to_json(self) -> SearchJSON:
        return {
            "status": self.status,
            "length": self.length if self.solved else None,
            "cost": self.cost,
            "optimal": self.optimal,
            "expanded": self.expanded,
            "generated": self.generated,
            "seconds": round(self.seconds, 6),
            "reason": self.reason,
            "algorithm": self.algorithm,
            "heuristic": self.heuristic,
            "lower_bound": self.lower_bound,
            "plan": self.plan_strings(),
        }


def unsolved(status: SearchStatus, reason: str, seconds: float, algorithm: str, expanded: int = 0,
             generated: int = 0, evaluated: int = 0, lower_bound: float | None = None) -> SearchResult:
    """The result of a search that stopped without a plan."""
    return SearchResult(status, expanded=expanded, generated=generated, evaluated=evaluated,
                        seconds=seconds, reason=reason, algorithm=algorithm,
                        lower_bound=lower_bound)


def exhausted(states: int) -> str:
    """The reason given when every reachable state was explored without reaching the goal."""
    return f"no goal state among the {states} states reachable from the initial state"


def solved(plan: list[GroundOperator], seconds: float, algorithm: str, expanded: int, generated: int,
           evaluated: int = 0, optimal: bool = False) -> SearchResult:
    """The result of a search that found ``plan``."""
    cost = sum(op.cost for op in plan)
    return SearchResult(SOLVED, plan, cost, expanded, generated, evaluated, seconds,
                        optimal=optimal, algorithm=algorithm, lower_bound=cost if optimal else None)
