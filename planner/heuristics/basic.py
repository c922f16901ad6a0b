"""Blind, h_max, h_add and h_FF (all with action costs)."""

from __future__ import annotations

from planner.ground import GroundTask
from planner.heuristics.relaxation import INF, Exploration, RelaxedTask
from planner.limits import UNLIMITED, Limits


class BlindHeuristic:
    """0 in goal states, else the cost of the cheapest operator (admissible)."""

    name = label = "blind"
    admissible = True

    def __init__(self, task: GroundTask, limits: Limits = UNLIMITED) -> None:
        self.task = task
        self.cheapest = min((op.cost for op in task.operators), default=0)

    def __call__(self, state: int) -> float:
        return 0 if self.task.goal_reached(state) else self.cheapest


class _RelaxedHeuristic:
    name: str
    additive = False

    def __init__(
        self, task: GroundTask, relaxed: RelaxedTask | None = None, limits: Limits = UNLIMITED
    ) -> None:
        self.relaxed = relaxed or RelaxedTask(task, limits)

    @property
    def label(self) -> str:
        return self.name

    def _explore(self, state: int) -> Exploration:
        r = self.relaxed
        return r.explore(state, r.cost, self.additive)


class HMaxHeuristic(_RelaxedHeuristic):
    """h_max: the costliest single goal fact under the delete relaxation (admissible)."""

    name = "hmax"
    admissible = True

    def __call__(self, state: int) -> float:
        return self._explore(state)[0][self.relaxed.goal_fact]


class HAddHeuristic(_RelaxedHeuristic):
    """h_add: the sum of the goal facts' relaxed costs (not admissible)."""

    name = "hadd"
    admissible = False
    additive = True

    def __call__(self, state: int) -> float:
        return self._explore(state)[0][self.relaxed.goal_fact]


class HFFHeuristic(_RelaxedHeuristic):
    """h_FF: the cost of a relaxed plan read off the h_add achievers (not admissible)."""

    name = "hff"
    admissible = False
    additive = True

    def __call__(self, state: int) -> float:
        return self.relaxed_plan_cost(state)

    def relaxed_plan(self, state: int) -> list[int] | None:
        """Cost owners (ground operator indices) of a relaxed plan; None at a dead end."""
        r = self.relaxed
        fact_cost, _, _, achiever = self._explore(state)
        if fact_cost[r.goal_fact] == INF:
            return None
        chosen: set[int] = set()
        used_ops: set[int] = set()
        stack = [r.goal_fact]
        seen = {r.goal_fact}
        while stack:
            f = stack.pop()
            o = achiever[f]
            if o < 0 or o in used_ops:
                continue
            used_ops.add(o)
            chosen.add(r.owner[o])
            for p in r.pre[o]:
                if p not in seen:
                    seen.add(p)
                    stack.append(p)
        return sorted(chosen)

    def relaxed_plan_cost(self, state: int) -> float:
        plan = self.relaxed_plan(state)
        if plan is None:
            return INF
        cost = self.relaxed.cost
        return sum(cost[o] for o in plan)
