"""The search space: best g per node, parent links, plan extraction.

A node is a state, or with an `equivalence` function the class of states sharing a key. The node
remembers the state through which its best path arrived. A plan is read back through the parent
links; with equivalence classes it is rebuilt forwards from the initial state (at each step, the
cheapest operator that leads into the next class), because the recorded operator was applied to
the representative of the class, which need not be the state the rebuilt plan is in.
"""

from __future__ import annotations

from collections.abc import Callable, Hashable

from planner.ground import GroundOperator, GroundTask


class SearchSpace:
    def __init__(self, task: GroundTask, equivalence: Callable[[int], Hashable] | None) -> None:
        self.task = task
        self.equivalence = equivalence
        self.g: dict[Hashable, float] = {}
        self.parent: dict[Hashable, tuple[Hashable, int] | None] = {}  # (parent key, operator index)
        self.state: dict[Hashable, int] = {}

    def key(self, state: int) -> Hashable:
        return state if self.equivalence is None else self.equivalence(state)

    def add_root(self) -> Hashable:
        key = self.key(self.task.init)
        self.g[key] = 0
        self.parent[key] = None
        self.state[key] = self.task.init
        return key

    def offer(
        self, state: int, g: float, parent_key: Hashable, op_index: int, reopen: bool
    ) -> tuple[Hashable, bool]:
        """Record a path of cost g to `state`; returns (key, whether the node is new or cheaper)."""
        key = self.key(state)
        old = self.g.get(key)
        if old is not None and (not reopen or g >= old):
            return key, False
        self.g[key] = g
        self.parent[key] = (parent_key, op_index)
        self.state[key] = state
        return key, True

    def plan(self, key: Hashable) -> list[GroundOperator]:
        keys: list[Hashable] = []
        ops: list[GroundOperator] = []
        while (link := self.parent[key]) is not None:
            parent_key, op_index = link
            keys.append(key)
            ops.append(self.task.operators[op_index])
            key = parent_key
        keys.reverse()
        ops.reverse()
        if self.equivalence is None:
            return ops
        return self._rebuild(keys)

    def _rebuild(self, keys: list[Hashable]) -> list[GroundOperator]:
        state = self.task.init
        plan: list[GroundOperator] = []
        for step, target in enumerate(keys):
            options = [
                op for op in self.task.applicable(state) if self.key(op.apply(state)) == target
            ]
            if not options:
                raise RuntimeError(
                    f"the equivalence function is not a symmetry of the task: at step {step + 1} "
                    f"no operator leads into the class the search went through"
                )
            op = min(options, key=lambda o: o.cost)
            plan.append(op)
            state = op.apply(state)
        return plan
