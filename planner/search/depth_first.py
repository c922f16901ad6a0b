"""The seeds' depth-first heuristic search, and blind breadth-first search for cross-checks.

Depth-first (seed 001, section 4): in each state the applicable operator instances are evaluated
by the heuristic (with domain knowledge) and the search continues with the best; on a dead end
it backtracks to the next best. States already visited are not entered again, which makes the
search complete on finite tasks. Plans are not optimal in general.
"""

from __future__ import annotations

import time
from collections import deque
from collections.abc import Callable, Hashable

from planner.ground import GroundTask
from planner.heuristics.relaxation import INF
from planner.limits import UNLIMITED, LimitExceeded, Limits
from planner.search.best_first import Estimate, combined
from planner.search.result import UNSOLVABLE, SearchResult, exhausted, solved, unsolved
from planner.search.space import SearchSpace

TYPE_CHECKING = False  # (not typing's: the planner's start-up does without importing typing)
if TYPE_CHECKING:
    from planner.heuristics.protocol import Heuristic

# a successor still to try: (h, order of generation, key, g)
_Child = tuple[float, int, Hashable, float]


def depth_first_search(
    task: GroundTask,
    heuristic: Heuristic | None,
    *,
    cost_to_go: Estimate | None = None,
    equivalence: Callable[[int], Hashable] | None = None,
    limits: Limits = UNLIMITED,
) -> SearchResult:
    """The seeds' depth-first search; `limits` are checked at every expansion and evaluation."""
    start = time.perf_counter()

    def seconds() -> float:
        return time.perf_counter() - start

    if task.unsolvable_reason:
        return unsolved(UNSOLVABLE, task.unsolvable_reason, seconds(), "dfs")
    h_of = combined(heuristic, cost_to_go)
    space = SearchSpace(task, equivalence)
    root = space.add_root()
    expanded = generated = evaluated = 0
    # each frame: (key, g, successors still to try, best first)
    stack: list[tuple[Hashable, float, list[_Child] | None]] = [(root, 0, None)]
    check = limits.check
    try:
        task.build_successors(limits)
        while stack:
            key, g, pending = stack[-1]
            if pending is None:
                check()
                state = space.state[key]
                if task.goal_reached(state):
                    return solved(space.plan(key), seconds(), "dfs", expanded, generated, evaluated)
                expanded += 1
                children: list[_Child] = []
                for op in task.applicable(state):
                    successor = op.apply(state)
                    generated += 1
                    succ_key, new = space.offer(successor, g + op.cost, key, op.index, reopen=False)
                    if not new:
                        continue
                    check()
                    h = h_of(successor)
                    evaluated += 1
                    if h != INF:
                        children.append((h, len(children), succ_key, g + op.cost))
                children.sort(reverse=True)  # pop() takes the best: lowest h, then first made
                pending = children
                stack[-1] = (key, g, pending)
            if pending:
                _, _, child, child_g = pending.pop()
                stack.append((child, child_g, None))
            else:
                stack.pop()
    except LimitExceeded as stop:
        return unsolved(stop.status, stop.reason, seconds(), "dfs", expanded, generated, evaluated)
    except MemoryError:
        exhausted_memory = limits.out_of_memory()
        return unsolved(exhausted_memory.status, exhausted_memory.reason, seconds(), "dfs", expanded, generated, evaluated)
    return unsolved(UNSOLVABLE, exhausted(len(space.g)), seconds(), "dfs", expanded, generated,
                    evaluated)


def breadth_first_search(
    task: GroundTask,
    *,
    equivalence: Callable[[int], Hashable] | None = None,
    limits: Limits = UNLIMITED,
) -> SearchResult:
    """Blind breadth-first search: a plan with the fewest steps (optimal for unit costs);
    `limits` are checked at every expansion."""
    start = time.perf_counter()

    def seconds() -> float:
        return time.perf_counter() - start

    if task.unsolvable_reason:
        return unsolved(UNSOLVABLE, task.unsolvable_reason, seconds(), "bfs")
    space = SearchSpace(task, equivalence)
    root = space.add_root()
    expanded = generated = 0
    unit = task.unit_cost

    def found(key: Hashable) -> SearchResult:
        return solved(space.plan(key), seconds(), "bfs", expanded, generated, optimal=unit)

    if task.goal_reached(task.init):
        return found(root)
    queue = deque([root])
    check = limits.check
    try:
        task.build_successors(limits)
        while queue:
            key = queue.popleft()
            check()
            expanded += 1
            state = space.state[key]
            g = space.g[key]
            for op in task.applicable(state):
                successor = op.apply(state)
                generated += 1
                succ_key, new = space.offer(successor, g + op.cost, key, op.index, reopen=False)
                if new:
                    if task.goal_reached(successor):
                        return found(succ_key)
                    queue.append(succ_key)
    except LimitExceeded as stop:
        return unsolved(stop.status, stop.reason, seconds(), "bfs", expanded, generated)
    except MemoryError:
        exhausted_memory = limits.out_of_memory()
        return unsolved(exhausted_memory.status, exhausted_memory.reason, seconds(), "bfs", expanded, generated)
    return unsolved(UNSOLVABLE, exhausted(len(space.g)), seconds(), "bfs", expanded, generated)
