"""LM-cut (Helmert and Domshlak 2009) with incremental h_max updates between cuts.

Each round: h_max with supporters; the goal zone is what reaches GOAL through zero-cost
justification edges; N0 is what the state reaches in the delete relaxation without entering the
zone, and the cut is the set of relaxed operators applicable in N0 that add a zone fact. The
cut's cheapest cost is added to h and subtracted from every cost owner in the cut; h_max is then
repaired only from the operators whose cost dropped (costs only fall, so values only fall).

N0 asks for all of an operator's preconditions, as pyperplan does, where the paper's
justification graph asks only for its supporter: the cut is a landmark either way (a relaxed
plan's first operator into the zone is applicable in N0), and the all-preconditions cut is never
larger for the same supporters, so values are higher where supporters tie (logistics: 767
expansions for A* instead of 1,023 on tests/planner/pddl/logistics/p03). N0 is explored only
until every candidate (a costly zone achiever with no precondition in the zone) is found.

Everything runs on the goal-relevant part of the relaxed task (`RelaxedTask.goal_relevant`),
so a state's value depends on its relevant facts only and is remembered by them. Costs are kept
per relaxed operator (the copies of one cost owner always carry the same cost), so the inner
loops index flat lists and never go through the owner.

The per-state computation also exists compiled (`_lmcut.c`, built at install where a C compiler
is found): the same algorithm step for step, so the same value on every state, 9 to 21 times
faster. `LMCutHeuristic` uses it when it was built; `_evaluate` here is the fallback. The tests
compare both with a plain implementation.
"""

from __future__ import annotations

import time
from heapq import heappop, heappush

from planner.ground import GroundTask, mask_of
from planner.heuristics.relaxation import INF, RelaxedTask
from planner.limits import UNLIMITED, Limits

TYPE_CHECKING = False  # (not typing's: the planner's start-up does without importing typing)
if TYPE_CHECKING:
    from planner.heuristics import _lmcut

Kernel: type[_lmcut.Kernel] | None
try:
    from planner.heuristics._lmcut import Kernel
except ImportError:  # not built: no C compiler at install, or run from an unbuilt checkout
    Kernel = None

MEMO_LIMIT = 1 << 18  # remembered values, at most (the search keeps its own per state)


class LMCutHeuristic:
    """The LM-cut lower bound (admissible)."""

    name = "lmcut"
    admissible = True

    def __init__(
        self,
        task: GroundTask,
        relaxed: RelaxedTask | None = None,
        compiled: bool | None = None,
        limits: Limits = UNLIMITED,
    ) -> None:
        """`compiled`: use the compiled computation (True: it must be used; None: where it is
        built and integer costs sum to at most 2**53, which its doubles hold exactly). `limits`
        bound the set-up and every evaluation (checked once per cut)."""
        self.limits = limits
        self.relaxed = relaxed or RelaxedTask(task, limits)
        self.relevant = r = self.relaxed.goal_relevant()
        self._op_cost = [r.cost[c] for c in r.owner]
        owner_costs = [r.cost[c] for c in set(r.owner)]  # what values are sums of
        # values are ints for integer costs and floats otherwise, from either computation
        self._integral = all(float(c).is_integer() for c in owner_costs)
        # the compiled one adds in doubles, exact for integer sums up to 2**53
        exact = not all(isinstance(c, int) for c in owner_costs) or sum(owner_costs) <= 2**53
        if compiled and (Kernel is None or not exact):
            raise RuntimeError(
                "the compiled LM-cut (planner.heuristics._lmcut) is not built"
                if Kernel is None
                else "the compiled LM-cut needs integer costs summing to at most 2**53"
            )
        self.compiled = Kernel is not None and compiled is not False and exact
        if Kernel is not None and self.compiled:
            self._kernel = Kernel(
                r.num_facts, r.true_fact, r.goal_fact, r.pre, r.eff, r.owner, r.cost
            )
            self._state_bytes = (len(task.facts) + 7) // 8
        self._pre_mask: list[int] = []  # for the Python computation's zone test
        for pre in r.pre:
            limits.check()
            self._pre_mask.append(mask_of(pre))
        self._compute = self._evaluate_compiled if self.compiled else self._evaluate
        # States that differ only in goal-irrelevant facts have the same value: remember values
        # by relevant part where there are irrelevant facts (the search caches by state already).
        everything = (1 << len(task.facts)) - 1
        self._memo: dict[int, float] | None = {} if everything & ~self.relevant.relevant_mask else None

    @property
    def label(self) -> str:
        return f"lmcut ({'compiled' if self.compiled else 'Python'})"

    def __call__(self, state: int) -> float:
        memo = self._memo
        if memo is None:
            return self._value(state)
        state &= self.relevant.relevant_mask
        h = memo.get(state)
        if h is None:
            if len(memo) >= MEMO_LIMIT:
                memo.clear()
            h = memo[state] = self._value(state)
        return h

    def _value(self, state: int) -> float:
        h = self._compute(state)
        return int(h) if self._integral and h != INF else float(h)

    def _evaluate_compiled(self, state: int) -> float:
        state &= self.relevant.relevant_mask
        packed = state.to_bytes(self._state_bytes, "little")
        deadline = self.limits.deadline
        if deadline == INF:
            return self._kernel.evaluate(packed)
        h = self._kernel.evaluate(packed, deadline - time.monotonic())
        if h is None:
            raise self.limits.out_of_time()
        return h

    def _evaluate(self, state: int) -> float:
        r = self.relevant
        state &= r.relevant_mask
        cost = self._op_cost[:]  # per relaxed operator
        fact_cost, op_value, supporter, supported = self._explore(state, cost)
        goal = r.goal_fact
        if fact_cost[goal] == INF:
            return INF
        owner, achievers, copies, eff = r.owner, r.achievers, r.copies, r.eff
        pre_mask, precondition_of = self._pre_mask, r.precondition_of
        start = r.start_facts(state)
        h_max = fact_cost[goal]
        h: float = 0
        check = self.limits.check
        while fact_cost[goal] > 0:
            check()
            # goal zone: facts that reach GOAL through zero-cost justification edges
            zone = 1 << goal
            stack = [goal]
            costly: list[int] = []
            while stack:
                for o in achievers[stack.pop()]:
                    s = supporter[o]
                    if s < 0:
                        continue
                    if cost[o] == 0:
                        if not zone >> s & 1:
                            zone |= 1 << s
                            stack.append(s)
                    else:
                        costly.append(o)
            # only the zone's costly achievers with no precondition inside can be in the cut
            candidates = {o for o in costly if not pre_mask[o] & zone}
            # N0: what the state reaches in the delete relaxation without entering the zone; an
            # operator applicable there that adds a zone fact is in the cut. Explored until
            # every candidate is found.
            unsatisfied = r.pre_count[:]
            blocked = zone
            queue: list[int] = []
            for f in start:
                if not blocked >> f & 1:
                    blocked |= 1 << f
                    queue.append(f)
            left = len(candidates)
            m = INF
            cut_owners: set[int] = set()
            while queue and left:
                for o in precondition_of[queue.pop()]:
                    unsatisfied[o] -= 1
                    if unsatisfied[o]:
                        continue
                    if o in candidates:
                        left -= 1
                        cut_owners.add(owner[o])
                        if cost[o] < m:
                            m = cost[o]
                        continue
                    for e in eff[o]:
                        if not blocked >> e & 1:
                            blocked |= 1 << e
                            queue.append(e)
            h += m
            lowered = [o for c in cut_owners for o in copies[c]]
            for o in lowered:
                cost[o] -= m
            self._repair(lowered, cost, fact_cost, op_value, supporter, supported, r)
        # With conditional effects the relaxed copies of one operator share its cost, and the
        # cuts can sum to less than h_max (which is admissible too): take the better bound.
        return max(h, h_max)

    def _explore(
        self, state: int, cost: list[float]
    ) -> tuple[list[float], list[float], list[int], list[list[int]]]:
        """h_max from `state` with the justification graph: (fact_cost, op_value, supporter,
        supported). `supported[f]` lists the reached operators whose supporter (last
        precondition reached) is f."""
        r = self.relevant
        precondition_of, eff = r.precondition_of, r.eff
        fact_cost = [INF] * r.num_facts
        op_value: list[float] = [0] * r.num_ops
        supporter = [-1] * r.num_ops
        supported: list[list[int]] = [[] for _ in range(r.num_facts)]
        unsatisfied = r.pre_count[:]
        heap: list[tuple[float, int]] = []
        for f in r.start_facts(state):
            fact_cost[f] = 0
            heap.append((0, f))
        while heap:
            c, f = heappop(heap)
            if c > fact_cost[f]:
                continue
            for o in precondition_of[f]:
                left = unsatisfied[o] - 1
                unsatisfied[o] = left
                if left:
                    continue
                # facts come out of the queue cheapest first: f is o's costliest precondition
                supporter[o] = f
                supported[f].append(o)
                op_value[o] = c
                value = c + cost[o]
                for e in eff[o]:
                    if value < fact_cost[e]:
                        fact_cost[e] = value
                        heappush(heap, (value, e))
        return fact_cost, op_value, supporter, supported

    @staticmethod
    def _repair(
        lowered: list[int],
        cost: list[float],
        fact_cost: list[float],
        op_value: list[float],
        supporter: list[int],
        supported: list[list[int]],
        relaxed: RelaxedTask,
    ) -> None:
        """Lower h_max values after the costs of the relaxed operators `lowered` dropped; keep
        the justification graph (supporters) up to date."""
        pre, eff = relaxed.pre, relaxed.eff
        heap: list[tuple[float, int]] = []
        for o in lowered:
            if supporter[o] < 0:
                continue
            value = op_value[o] + cost[o]
            for e in eff[o]:
                if value < fact_cost[e]:
                    fact_cost[e] = value
                    heappush(heap, (value, e))
        while heap:
            c, f = heappop(heap)
            if c > fact_cost[f]:
                continue
            moved = False
            for o in supported[f]:
                best: float = -1
                for p in pre[o]:  # the first costliest precondition becomes the supporter
                    v = fact_cost[p]
                    if v > best:
                        best, best_fact = v, p
                if best_fact != f:
                    supported[best_fact].append(o)
                    supporter[o] = best_fact
                    moved = True
                elif best >= op_value[o]:
                    continue
                op_value[o] = best
                value = best + cost[o]
                for e in eff[o]:
                    if value < fact_cost[e]:
                        fact_cost[e] = value
                        heappush(heap, (value, e))
            if moved:
                supported[f] = [o for o in supported[f] if supporter[o] == f]
