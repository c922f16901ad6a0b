"""Search algorithms over ground tasks, and `solve`, which picks one by name."""

from __future__ import annotations

from collections.abc import Callable, Hashable

from planner.ground import GroundTask
from planner.heuristics import make_heuristic
from planner.search.best_first import best_first_search
from planner.search.depth_first import breadth_first_search, depth_first_search
from planner.search.result import (
    OUT_OF_MEMORY,
    OUT_OF_TIME,
    SOLVED,
    UNSOLVABLE,
    Budget,
    SearchResult,
)

SEARCHES = ("astar", "gbfs", "dfs", "bfs", "ucs")


def solve(
    task: GroundTask,
    search: str = "astar",
    heuristic: str = "lmcut",
    *,
    cost_to_go: Callable[[int], float] | None = None,
    equivalence: Callable[[int], Hashable] | None = None,
    time_limit: float | None = None,
    memory_limit: float | None = None,
) -> SearchResult:
    """Plan for `task` with the search and heuristic named (see SEARCHES and HEURISTICS).

    `bfs` (breadth-first) and `ucs` (uniform-cost: A* with h = 0) ignore `heuristic`; `cost_to_go`
    and `equivalence` are the domain-knowledge hooks described in docs/planner.md.
    """
    limits = {"time_limit": time_limit, "memory_limit": memory_limit}
    if search == "bfs":
        return breadth_first_search(task, equivalence=equivalence, **limits)
    if search == "ucs":
        result = best_first_search(
            task, None, cost_to_go=cost_to_go, equivalence=equivalence, admissible=True, **limits
        )
        result.algorithm = "ucs"
        return result
    if search not in SEARCHES:
        raise ValueError(f"unknown search {search!r}; choose from {', '.join(SEARCHES)}")
    h = make_heuristic(heuristic, task)
    if search == "dfs":
        result = depth_first_search(
            task, h, cost_to_go=cost_to_go, equivalence=equivalence, **limits
        )
    else:
        result = best_first_search(
            task,
            h,
            greedy=search == "gbfs",
            cost_to_go=cost_to_go,
            equivalence=equivalence,
            admissible=h.admissible,
            **limits,
        )
    result.heuristic = getattr(h, "label", heuristic)
    return result


__all__ = [
    "OUT_OF_MEMORY",
    "OUT_OF_TIME",
    "SEARCHES",
    "SOLVED",
    "UNSOLVABLE",
    "Budget",
    "SearchResult",
    "best_first_search",
    "breadth_first_search",
    "depth_first_search",
    "solve",
]
