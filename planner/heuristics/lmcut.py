"""LM-cut (Helmert and Domshlak 2009) with incremental h_max updates between cuts.

Each round: h_max with supporters; the goal zone is what reaches GOAL through zero-cost
justification edges; the cut is the set of relaxed operators whose supporter is reachable from
the state without entering the goal zone and which add a goal-zone fact. The cut's cheapest cost
is added to h and subtracted from every cost owner in the cut; h_max is then repaired only from
the operators whose cost dropped (costs only fall, so values only fall).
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
        pre, eff, owner = r.pre, r.eff, r.owner
        achievers, precondition_of, copies = r.achievers, r.precondition_of, r.copies
        start = r.start_facts(state)
        h = 0
        while fact_cost[goal] > 0:
            # goal zone: facts that reach GOAL through zero-cost justification edges
            in_zone = bytearray(r.num_facts)
            in_zone[goal] = 1
            stack = [goal]
            while stack:
                f = stack.pop()
                for o in achievers[f]:
                    s = supporter[o]
                    if s >= 0 and cost[owner[o]] == 0 and not in_zone[s]:
                        in_zone[s] = 1
                        stack.append(s)
            # forward from the state, not entering the zone; collect the cut
            seen = bytearray(r.num_facts)
            for f in start:
                seen[f] = 1
            stack = start[:]
            cut_owners = set()
            while stack:
                f = stack.pop()
                for o in precondition_of[f]:
                    if supporter[o] != f:
                        continue
                    for e in eff[o]:
                        if in_zone[e]:
                            cut_owners.add(owner[o])
                        elif not seen[e]:
                            seen[e] = 1
                            stack.append(e)
            m = min(cost[c] for c in cut_owners)
            h += m
            for c in cut_owners:
                cost[c] -= m
            self._repair(cut_owners, cost, fact_cost, op_value, supporter, pre, eff, owner,
                         precondition_of, copies)
        return h

    @staticmethod
    def _repair(changed_owners, cost, fact_cost, op_value, supporter, pre, eff, owner,
                precondition_of, copies) -> None:
        """Lower h_max values after the costs of `changed_owners` dropped."""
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
            for o in precondition_of[f]:
                if supporter[o] != f:
                    continue
                best, best_fact = -1, -1
                for p in pre[o]:
                    if fact_cost[p] > best:
                        best, best_fact = fact_cost[p], p
                if best >= op_value[o] and best_fact == f:
                    continue
                supporter[o] = best_fact
                op_value[o] = best
                value = best + cost[owner[o]]
                for e in eff[o]:
                    if value < fact_cost[e]:
                        fact_cost[e] = value
                        heappush(heap, (value, e))
