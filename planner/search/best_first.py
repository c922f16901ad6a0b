"""Best-first search: A* (f = g + h, ties on smaller h, then first inserted) and greedy
best-first search (h, then first inserted), with pluggable domain knowledge.

`cost_to_go(state) -> float` is a domain-specific lower bound; the search uses
`max(heuristic(state), cost_to_go(state))`. `equivalence(state) -> key` maps a state to a
canonical key; states with the same key are one node (duplicate detection by key), so
interchangeable objects do not multiply the search. See docs/planner.md for when A* stays optimal.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Hashable
from heapq import heappop, heappush
from itertools import count

from planner.ground import GroundTask
from planner.heuristics.relaxation import INF
from planner.limits import UNLIMITED, LimitExceeded, Limits
from planner.search.result import UNSOLVABLE, SearchResult, exhausted, solved, unsolved
from planner.search.space import SearchSpace

TYPE_CHECKING = False  # (not typing's: the planner's start-up does without importing typing)
if TYPE_CHECKING:
    from planner.heuristics.protocol import Heuristic

Estimate = Callable[[int], float]  # a state's estimated cost to the goal (INF: unreachable)


def combined(heuristic: Heuristic | None, cost_to_go: Estimate | None) -> Estimate:
    """The max of a domain-independent heuristic and a domain cost-to-go estimate."""
    if cost_to_go is None:
        return heuristic or (lambda state: 0)
    if heuristic is None:
        return cost_to_go

    def both(state: int) -> float:
        return max(heuristic(state), cost_to_go(state))

    return both


def best_first_search(
    task: GroundTask,
    heuristic: Heuristic | None,
    *,
    greedy: bool = False,
    cost_to_go: Estimate | None = None,
    equivalence: Callable[[int], Hashable] | None = None,
    limits: Limits = UNLIMITED,
    admissible: bool = False,
) -> SearchResult:
    """A* (or greedy best-first when `greedy`) from the initial state of `task`.

    `admissible` says whether the estimates are admissible, which makes an A* plan optimal.
    A* reopens a node when it finds a cheaper path to it; greedy search never does. `limits`
    are checked at every expansion and before every evaluation.
    """
    algorithm = "gbfs" if greedy else "astar"
    start = time.perf_counter()

    def seconds() -> float:
        return time.perf_counter() - start

    if task.unsolvable_reason:
        return unsolved(UNSOLVABLE, task.unsolvable_reason, seconds(), algorithm)
    h_of = combined(heuristic, cost_to_go)
    space = SearchSpace(task, equivalence)
    tie = count()
    expanded = generated = evaluated = 0
    # A* always pops f <= the optimal cost (an optimal path keeps a node with its optimal g on the
    # open list), so the largest f popped is a lower bound on it, as long as the estimates are
    # admissible and `equivalence` only merges states that are symmetric (docs/planner.md)
    proves_bound = admissible and not greedy
    bound: float | None = None
    check = limits.check
    try:
        task.build_successors(limits)
        init_key = space.add_root()
        h_init = h_of(task.init)
        evaluated = 1
        if h_init == INF:
            return unsolved(
                UNSOLVABLE,
                "the goal is unreachable from the initial state even ignoring deletes",
                seconds(),
                algorithm,
                evaluated=1,
            )
        h_cache = {init_key: h_init}
        # entries: (priority, h, insertion order, g, key); priority is h (greedy) or g + h, g = 0
        open_list: list[tuple[float, float, int, float, Hashable]] = [(h_init, h_init, next(tie), 0, init_key)]
        g_of = space.g
        closed: set[Hashable] = set()
        while open_list:
            f, h, _, g, key = heappop(open_list)
            if g > g_of[key] or (greedy and key in closed):
                continue  # stale entry
            if proves_bound and (bound is None or f > bound):
                bound = f
            closed.add(key)
            check()
            expanded += 1
            state = space.state[key]
            if task.goal_reached(state):
                return solved(space.plan(key), seconds(), algorithm, expanded, generated,
                              evaluated, optimal=admissible and not greedy)
            for op in task.applicable(state):
                successor = op.apply(state)
                generated += 1
                new_g = g + op.cost
                succ_key, improved = space.offer(successor, new_g, key, op.index, reopen=not greedy)
                if not improved:
                    continue
                succ_h = h_cache.get(succ_key)
                if succ_h is None:
                    check()  # one evaluation can cost more than the rest of an expansion
                    succ_h = h_of(successor)
                    evaluated += 1
                    h_cache[succ_key] = succ_h
                if succ_h == INF:
                    continue
                heappush(
                    open_list,
                    (succ_h if greedy else new_g + succ_h, succ_h, next(tie), new_g, succ_key),
                )
    except LimitExceeded as stop:
        return unsolved(stop.status, stop.reason, seconds(), algorithm, expanded, generated,
                        evaluated, bound)
    except MemoryError:
        exhausted_memory = limits.out_of_memory()
        return unsolved(exhausted_memory.status, exhausted_memory.reason, seconds(), algorithm, expanded, generated,
                        evaluated, bound)
    return unsolved(UNSOLVABLE, exhausted(len(g_of)), seconds(), algorithm, expanded, generated,
                    evaluated)
