"""What a search returns, and the budgets that stop it."""

from __future__ import annotations

import resource
import time
from dataclasses import dataclass, field

from planner.errors import PlannerError
from planner.ground import GroundOperator

SOLVED = "solved"
UNSOLVABLE = "unsolvable"
OUT_OF_TIME = "out_of_time"
OUT_OF_MEMORY = "out_of_memory"


@dataclass(slots=True)
class SearchResult:
    """The outcome of one search. `plan` is empty unless `status == "solved"`.

    `optimal` is True when the search guarantees the plan's cost is minimal (A* or uniform-cost
    search with admissible estimates); `reason` says why there is no plan. `lower_bound` is what
    the search has proven of the optimal cost: for A* and uniform-cost search, the largest f it
    popped, also when it ran out of budget; the cost itself whenever the plan is optimal; None
    where nothing is proven (greedy and depth-first search, unsolvable tasks).
    """

    status: str
    plan: list[GroundOperator] = field(default_factory=list)
    cost: float | None = None
    expanded: int = 0
    generated: int = 0
    evaluated: int = 0
    seconds: float = 0.0
    reason: str = ""
    optimal: bool = False
    algorithm: str = ""
    heuristic: str = ""  # the heuristic that guided it, e.g. "lmcut (compiled)"; "" for none
    lower_bound: float | None = None  # a proven lower bound on the optimal cost, where known

    @property
    def solved(self) -> bool:
        return self.status == SOLVED

    @property
    def length(self) -> int:
        return len(self.plan)

    def plan_strings(self) -> list[str]:
        return [op.name for op in self.plan]

    def to_json(self) -> dict:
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


class BudgetExceeded(PlannerError):
    """A search passed its time or memory budget (caught by the search, which reports it)."""

    def __init__(self, status: str, reason: str) -> None:
        super().__init__(reason)
        self.status = status
        self.reason = reason


def _resident_mb() -> float:
    try:
        with open("/proc/self/statm") as statm:
            pages = int(statm.read().split()[1])
        return pages * resource.getpagesize() / 2**20
    except OSError:  # not Linux: the peak is the best we have
        return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


class Budget:
    """Time (seconds) and memory (resident MB of the process) limits; `None` is unlimited."""

    MEMORY_CHECK_PERIOD = 1024

    def __init__(self, time_limit: float | None = None, memory_limit: float | None = None) -> None:
        self.start = time.perf_counter()
        self.deadline = None if time_limit is None else self.start + time_limit
        self.time_limit = time_limit
        self.memory_limit = memory_limit
        self._ticks = 0

    def elapsed(self) -> float:
        return time.perf_counter() - self.start

    def check(self) -> None:
        """Raise `BudgetExceeded` when a limit is passed (called once per expansion)."""
        if self.deadline is not None and time.perf_counter() > self.deadline:
            raise BudgetExceeded(OUT_OF_TIME, f"time limit of {self.time_limit:g} s reached")
        if self.memory_limit is not None:
            self._ticks += 1
            if self._ticks >= self.MEMORY_CHECK_PERIOD:
                self._ticks = 0
                used = _resident_mb()
                if used > self.memory_limit:
                    raise BudgetExceeded(
                        OUT_OF_MEMORY,
                        f"memory limit of {self.memory_limit:g} MB reached ({used:.0f} MB in use)",
                    )


def unsolved(status: str, reason: str, budget: "Budget", algorithm: str, expanded: int,
             generated: int, evaluated: int = 0, lower_bound: float | None = None) -> SearchResult:
    """The result of a search that stopped without a plan."""
    return SearchResult(status, expanded=expanded, generated=generated, evaluated=evaluated,
                        seconds=budget.elapsed(), reason=reason, algorithm=algorithm,
                        lower_bound=lower_bound)


def exhausted(states: int) -> str:
    """The reason given when every reachable state was explored without reaching the goal."""
    return f"no goal state among the {states} states reachable from the initial state"


def solved(plan: list, budget: "Budget", algorithm: str, expanded: int, generated: int,
           evaluated: int = 0, optimal: bool = False) -> SearchResult:
    """The result of a search that found ``plan``."""
    cost = sum(op.cost for op in plan)
    return SearchResult(SOLVED, plan, cost, expanded, generated, evaluated, budget.elapsed(),
                        optimal=optimal, algorithm=algorithm, lower_bound=cost if optimal else None)

