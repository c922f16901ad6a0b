"""Search algorithms over ground tasks, and `solve`, which picks one by name."""

from __future__ import annotations

import time
from collections.abc import Callable, Hashable

from planner.ground import GroundTask
from planner.heuristics import make_heuristic
from planner.limits import OUT_OF_MEMORY, OUT_OF_TIME, LimitExceeded, Limits
from planner.search.best_first import best_first_search
from planner.search.depth_first import breadth_first_search, depth_first_search
from planner.search.result import SOLVED, UNSOLVABLE, SearchResult, unsolved
from planner.status import SearchStatus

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
    limits: Limits | None = None,
) -> SearchResult:
    """Plan for `task` with the search and heuristic named (see SEARCHES and HEURISTICS).

    `bfs` (breadth-first) and `ucs` (uniform-cost: A* with h = 0) ignore `heuristic`; `cost_to_go`
    and `equivalence` are the domain-knowledge hooks described in docs/planner.md. The heuristic's
    set-up and the search stop at `limits` (a `Limits` already running, e.g. since parsing) or at
    `time_limit` seconds and `memory_limit` MB from now; stopped, they return status
    OUT_OF_TIME or OUT_OF_MEMORY with the reason.
    """
    if search not in SEARCHES:
        raise ValueError(f"unknown search {search!r}; choose from {', '.join(SEARCHES)}")
    if limits is None:
        limits = Limits(time_limit, memory_limit)
    elif time_limit is not None or memory_limit is not None:
        raise ValueError("give either limits or time_limit and memory_limit, not both")
    if search == "bfs":
        return breadth_first_search(task, equivalence=equivalence, limits=limits)
    if search == "ucs":
        result = best_first_search(
            task, None, cost_to_go=cost_to_go, equivalence=equivalence, admissible=True,
            limits=limits,
        )
        result.algorithm = "ucs"
        return result
    start = time.perf_counter()
    try:
        h = make_heuristic(heuristic, task, limits)
    except (LimitExceeded, MemoryError) as error:
        stop = error if isinstance(error, LimitExceeded) else limits.out_of_memory()
        result = unsolved(stop.status, f"{stop.reason} while setting up the heuristic",
                          time.perf_counter() - start, search)
        result.heuristic = heuristic
        return result
    if search == "dfs":
        result = depth_first_search(
            task, h, cost_to_go=cost_to_go, equivalence=equivalence, limits=limits
        )
    else:
        result = best_first_search(
            task,
            h,
            greedy=search == "gbfs",
            cost_to_go=cost_to_go,
            equivalence=equivalence,
            admissible=h.admissible,
            limits=limits,
        )
    result.heuristic = h.label
    return result


__all__ = [
    "OUT_OF_MEMORY",
    "OUT_OF_TIME",
    "SEARCHES",
    "SOLVED",
    "UNSOLVABLE",
    "Limits",
    "SearchResult",
    "SearchStatus",
    "best_first_search",
    "breadth_first_search",
    "depth_first_search",
    "solve",
]
