"""The delete relaxation of a ground task, as flat integer lists, and its cost exploration.

Each relaxed operator has a list of precondition facts, a list of effect facts and a *cost
owner*: several relaxed operators can share one cost. A ground operator with clauses c1..ck and
conditional effects e1..em gives, per clause, one relaxed operator for its unconditional adds
and one per conditional effect (precondition: the clause plus the effect's condition). They all
share the ground operator's cost, which keeps LM-cut's cost partitioning admissible: one
application of the real operator pays for all of them at once. Negative literals are dropped
(a relaxation, so lower bounds stay lower bounds).

Two facts are added: TRUE (in every state; the precondition of operators that have none) and
GOAL (added by one zero-cost relaxed operator per goal clause).
"""

from __future__ import annotations

from copy import copy
from heapq import heappop, heappush

from planner.ground import GroundTask, bits
from planner.limits import UNLIMITED, Limits

INF = float("inf")

# what `RelaxedTask.explore` returns: (fact_cost, op_value, supporter, achiever)
Exploration = tuple[list[float], list[float], list[int], list[int]]


class RelaxedTask:
    """Flat lists: `pre[o]`, `eff[o]`, `owner[o]`; `cost[owner]`; indexes by fact."""

    def __init__(self, task: GroundTask, limits: Limits = UNLIMITED) -> None:
        self.limits = limits
        n = len(task.facts)
        self.relevant_mask = (1 << n + 2) - 1  # every fact
        self.true_fact, self.goal_fact = n, n + 1
        self.num_facts = n + 2
        self.pre: list[list[int]] = []
        self.eff: list[list[int]] = []
        self.owner: list[int] = []
        self.cost: list[float] = [op.cost for op in task.operators]
        for op in task.operators:
            limits.check()
            for clause in op.clauses:
                base = list(bits(clause.pos))
                self._add(base, list(bits(op.add)), op.index)
                for effect in op.conditional:
                    condition = sorted(set(base) | set(bits(effect.condition.pos)))
                    self._add(condition, list(bits(effect.add)), op.index)
        for clause in task.goal:
            self.cost.append(0)
            self._add(list(bits(clause.pos)), [self.goal_fact], len(self.cost) - 1)
        self._index()

    def _index(self) -> None:
        """Build the indexes by fact and by cost owner from `pre`, `eff` and `owner`."""
        self.num_ops = len(self.pre)
        self.pre_count = [len(p) for p in self.pre]
        self.precondition_of: list[list[int]] = [[] for _ in range(self.num_facts)]
        self.achievers: list[list[int]] = [[] for _ in range(self.num_facts)]
        check = self.limits.check
        for o in range(self.num_ops):
            check()
            for f in self.pre[o]:
                self.precondition_of[f].append(o)
            for f in self.eff[o]:
                self.achievers[f].append(o)
        self.copies: list[list[int]] = [[] for _ in self.cost]
        for o, owner in enumerate(self.owner):
            self.copies[owner].append(o)

    def goal_relevant(self) -> RelaxedTask:
        """The same relaxed task restricted to what can matter for GOAL: the operators adding a
        relevant fact (GOAL, or a precondition of such an operator), with their effects on
        relevant facts only. Facts keep their indices; `relevant_mask` holds the relevant ones.
        Costs, supporters and justification paths of relevant facts only ever involve relevant
        operators, so h_max and LM-cut of GOAL are the same on both."""
        relevant = 1 << self.goal_fact
        stack = [self.goal_fact]
        keep: set[int] = set()
        while stack:
            self.limits.check()
            for o in self.achievers[stack.pop()]:
                if o not in keep:
                    keep.add(o)
                    for p in self.pre[o]:
                        if not relevant >> p & 1:
                            relevant |= 1 << p
                            stack.append(p)
        part = copy(self)
        kept = sorted(keep)
        part.pre = [self.pre[o] for o in kept]
        part.eff = [[e for e in self.eff[o] if relevant >> e & 1] for o in kept]
        part.owner = [self.owner[o] for o in kept]
        part.relevant_mask = relevant
        part._index()
        return part

    def _add(self, pre: list[int], eff: list[int], owner: int) -> None:
        if not eff:
            return  # a relaxed operator without adds achieves nothing
        self.pre.append(pre or [self.true_fact])
        self.eff.append(eff)
        self.owner.append(owner)

    def start_facts(self, state: int) -> list[int]:
        facts = list(bits(state))
        facts.append(self.true_fact)
        return facts

    def explore(self, state: int, cost: list[float], additive: bool) -> Exploration:
        """Cheapest costs of all facts from `state` under h_max (or h_add when `additive`).

        Returns (fact_cost, op_value, supporter, achiever): `op_value[o]` is the max (sum) of
        o's precondition costs, `supporter[o]` its costliest precondition (-1: unreached),
        `achiever[f]` the operator that gave f its cost (-1: none).
        """
        fact_cost = [INF] * self.num_facts
        op_value: list[float] = [0] * self.num_ops
        supporter = [-1] * self.num_ops
        achiever = [-1] * self.num_facts
        unsatisfied = self.pre_count[:]
        precondition_of, eff, owner = self.precondition_of, self.eff, self.owner
        heap: list[tuple[float, int]] = []
        for f in self.start_facts(state):
            fact_cost[f] = 0
            heap.append((0, f))
        while heap:
            c, f = heappop(heap)
            if c > fact_cost[f]:
                continue
            for o in precondition_of[f]:
                unsatisfied[o] -= 1
                if additive:
                    op_value[o] += c
                elif c > op_value[o]:
                    op_value[o] = c
                if unsatisfied[o] == 0:
                    supporter[o] = f
                    value = op_value[o] + cost[owner[o]]
                    for e in eff[o]:
                        if value < fact_cost[e]:
                            fact_cost[e] = value
                            achiever[e] = o
                            heappush(heap, (value, e))
        return fact_cost, op_value, supporter, achiever
