"""LM-cut (Helmert and Domshlak 2009) with incremental h_max updates between cuts.

Each round: h_max with supporters; the goal zone is what reaches GOAL through zero-cost
justification edges; the cut is the set of relaxed operators whose supporter is reachable from
the state without entering the goal zone and which add a goal-zone fact. The cut's cheapest cost
is added to h and subtracted from every cost owner in the cut; h_max is then repaired only from
the operators whose cost dropped (costs only fall, so values only fall). The reachable part of
the justification graph (N0) is found bit-parallel: one integer OR per fact.
"""

from __future__ import annotations

from heapq import heappop, heappush

from planner.ground import GroundTask
from planner.heuristics.relaxation import INF, RelaxedTask


class LMCutHeuristic:
    """The LM-cut lower bound (admissible)."""

    admissible = True

    def __init__(self, task: GroundTask, relaxed: RelaxedTask | None = None) -> None:
        self.relaxed = relaxed or RelaxedTask(task)

    def __call__(self, state: int) -> float:
        r = self.relaxed
        cost = r.cost[:]
        fact_cost, op_value, supporter, _ = r.explore(state, cost, additive=False)
        goal = r.goal_fact
        if fact_cost[goal] == INF:
            return INF
        pre, eff, eff_mask, owner = r.pre, r.eff, r.eff_mask, r.owner
        achievers, copies = r.achievers, r.copies
        # The justification graph: supported[f] lists the reached operators whose supporter is
        # f, reach_mask[f] is the set (bit mask) of the facts they add.
        supported = [[] for _ in range(r.num_facts)]
        reach_mask = [0] * r.num_facts
        for o, s in enumerate(supporter):
            if s >= 0:
                supported[s].append(o)
                reach_mask[s] |= eff_mask[o]
        h_max = fact_cost[goal]
        start_mask = state | 1 << r.true_fact
        h = 0
        while fact_cost[goal] > 0:
            # goal zone: facts that reach GOAL through zero-cost justification edges
            zone = 1 << goal
            stack = [goal]
            zone_achievers = []
            while stack:
                for o in achievers[stack.pop()]:
                    s = supporter[o]
                    if s < 0:
                        continue
                    if cost[owner[o]] == 0:
                        if not zone >> s & 1:
                            zone |= 1 << s
                            stack.append(s)
                    else:
                        zone_achievers.append(o)
            # N0: facts reachable from the state without entering the zone (bit-parallel)
            outside = ~zone
            reached = frontier = start_mask & outside
            while frontier:
                new = 0
                while frontier:
                    low = frontier & -frontier
                    new |= reach_mask[low.bit_length() - 1]
                    frontier ^= low
                frontier = new & outside & ~reached
                reached |= frontier
            # the cut: operators from N0 into the zone
            cut_owners = {
                owner[o]
                for o in zone_achievers
                if reached >> supporter[o] & 1 and not zone >> supporter[o] & 1
            }
            m = min([cost[c] for c in cut_owners])
            h += m
            for c in cut_owners:
                cost[c] -= m
            self._repair(
                cut_owners,
                cost,
                fact_cost,
                op_value,
                supporter,
                supported,
                reach_mask,
                pre,
                eff,
                eff_mask,
                owner,
                copies,
            )
        # With conditional effects the relaxed copies of one operator share its cost, and the
        # cuts can sum to less than h_max (which is admissible too): take the better bound.
        return max(h, h_max)

    @staticmethod
    def _repair(
        changed_owners,
        cost,
        fact_cost,
        op_value,
        supporter,
        supported,
        reach_mask,
        pre,
        eff,
        eff_mask,
        owner,
        copies,
    ) -> None:
        """Lower h_max values after the costs of `changed_owners` dropped; keep the
        justification graph (supporters) up to date."""
        heap = []
        for c in changed_owners:
            for o in copies[c]:
                if supporter[o] < 0:
                    continue
                value = op_value[o] + cost[c]
                for e in eff[o]:
                    if value < fact_cost[e]:
                        fact_cost[e] = value
                        heappush(heap, (value, e))
        while heap:
            c, f = heappop(heap)
            if c > fact_cost[f]:
                continue
            moved = False
            for o in supported[f][:]:
                best, best_fact = -1, -1
                for p in pre[o]:
                    if fact_cost[p] > best:
                        best, best_fact = fact_cost[p], p
                if best_fact != f:
                    supported[f].remove(o)
                    supported[best_fact].append(o)
                    reach_mask[best_fact] |= eff_mask[o]
                    supporter[o] = best_fact
                    moved = True
                elif best >= op_value[o]:
                    continue
                op_value[o] = best
                value = best + cost[owner[o]]
                for e in eff[o]:
                    if value < fact_cost[e]:
                        fact_cost[e] = value
                        heappush(heap, (value, e))
            if moved:
                mask = 0
                for o in supported[f]:
                    mask |= eff_mask[o]
                reach_mask[f] = mask
