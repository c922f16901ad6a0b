"""The optimised LM-cut, in Python and compiled, must be the same heuristic as a plain
implementation (here only as the reference): the same value on every state, so A* expands the
same nodes. Checked on states sampled from the PDDL tasks, on
arbitrary fact sets (dead ends and unreachable states included) and on random tasks with zero
costs and conditional effects."""

import random
from heapq import heappop, heappush

import pytest
from hypothesis import given

from planner.grounding import ground_task
from planner.heuristics import INF, LMCutHeuristic, RelaxedTask
from planner.heuristics.lmcut import Kernel
from tests.planner.helpers import ADL_TASKS, STRIPS_TASKS, load
from tests.planner.test_properties import SETTINGS, SHARED_COST, random_tasks, to_task


def reference_lmcut(r: RelaxedTask, state: int) -> float:
    """LM-cut written plainly on the whole relaxed task: h_max exploration, goal zone, N0 as a
    fixpoint over all operators, the cut, and the incremental h_max repair (whose choice of
    supporter among tied preconditions, the first in precondition order, decides the value)."""
    cost = r.cost[:]  # per cost owner
    fact_cost, op_value, supporter, _ = r.explore(state, cost, additive=False)
    goal = r.goal_fact
    if fact_cost[goal] == INF:
        return INF
    pre, eff, owner = r.pre, r.eff, r.owner
    supported = [[] for _ in range(r.num_facts)]
    for o, s in enumerate(supporter):
        if s >= 0:
            supported[s].append(o)
    h_max = fact_cost[goal]
    h = 0
    while fact_cost[goal] > 0:
        zone = {goal}
        stack = [goal]
        while stack:
            for o in r.achievers[stack.pop()]:
                s = supporter[o]
                if s >= 0 and cost[owner[o]] == 0 and s not in zone:
                    zone.add(s)
                    stack.append(s)
        # N0: apply every operator whose preconditions are all reached and which adds no zone
        # fact, until nothing changes; the cut: the operators applicable in N0 adding a zone fact
        reached = (set(r.start_facts(state))) - zone
        changed = True
        while changed:
            changed = False
            for o in range(r.num_ops):
                if set(pre[o]) <= reached and not zone & set(eff[o]):
                    if not set(eff[o]) <= reached:
                        reached |= set(eff[o])
                        changed = True
        cut_owners = {
            owner[o] for o in range(r.num_ops) if set(pre[o]) <= reached and zone & set(eff[o])
        }
        m = min([cost[c] for c in cut_owners])
        assert m > 0
        h += m
        for c in cut_owners:
            cost[c] -= m
        heap = []
        for c in cut_owners:
            for o in r.copies[c]:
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
            for o in supported[f][:]:
                best, best_fact = -1, -1
                for p in pre[o]:
                    if fact_cost[p] > best:
                        best, best_fact = fact_cost[p], p
                if best_fact != f:
                    supported[f].remove(o)
                    supported[best_fact].append(o)
                    supporter[o] = best_fact
                elif best >= op_value[o]:
                    continue
                op_value[o] = best
                value = best + cost[owner[o]]
                for e in eff[o]:
                    if value < fact_cost[e]:
                        fact_cost[e] = value
                        heappush(heap, (value, e))
    return max(h, h_max)


IMPLEMENTATIONS = pytest.mark.parametrize(
    "compiled",
    [
        False,
        pytest.param(
            True,
            marks=pytest.mark.skipif(Kernel is None, reason="planner.heuristics._lmcut not built"),
        ),
    ],
    ids=["python", "compiled"],
)


def sampled_states(ground, count: int, seed: int) -> list[int]:
    """Up to `count` reachable states (random-order exploration from the initial state) and
    `count // 4` arbitrary fact sets."""
    rng = random.Random(seed)
    states, seen, frontier = [], {ground.init}, [ground.init]
    while frontier and len(states) < count:
        state = frontier.pop(rng.randrange(len(frontier)))
        states.append(state)
        for op in ground.applicable(state):
            successor = op.apply(state)
            if successor not in seen:
                seen.add(successor)
                frontier.append(successor)
    n = len(ground.facts)
    states += [rng.getrandbits(n) for _ in range(count // 4)]
    return states


@IMPLEMENTATIONS
@pytest.mark.parametrize("domain, problem", STRIPS_TASKS + ADL_TASKS)
def test_same_values_as_the_reference_on_sampled_states(domain, problem, compiled):
    _, ground = load(domain, problem)
    heuristic = LMCutHeuristic(ground, compiled=compiled)
    states = sampled_states(ground, 300, seed=len(domain) + len(problem))
    values = [heuristic(s) for s in states]
    assert values == [reference_lmcut(heuristic.relaxed, s) for s in states]
    assert len(set(values)) > 1  # the states are not all alike


@IMPLEMENTATIONS
@SETTINGS
@given(random_tasks())
def test_same_values_as_the_reference_on_random_tasks(compiled, spec):
    ground = ground_task(to_task(spec))
    heuristic = LMCutHeuristic(ground, compiled=compiled)
    for state in range(1 << len(ground.facts)):  # every fact set
        assert heuristic(state) == reference_lmcut(heuristic.relaxed, state), state


@IMPLEMENTATIONS
def test_shared_cost_example_matches_the_reference(compiled):
    ground = ground_task(to_task(SHARED_COST))
    heuristic = LMCutHeuristic(ground, compiled=compiled)
    assert heuristic(ground.init) == reference_lmcut(heuristic.relaxed, ground.init) == 2


@IMPLEMENTATIONS
def test_goal_irrelevant_facts_do_not_change_the_value(compiled):
    # logistics p02 has facts no goal achiever depends on; the heuristic remembers values by
    # the relevant part of a state, which must be safe against the full computation.
    _, ground = load("logistics", "p02.pddl")
    heuristic = LMCutHeuristic(ground, compiled=compiled)
    irrelevant = ((1 << len(ground.facts)) - 1) & ~heuristic.relevant.relevant_mask
    assert irrelevant
    rng = random.Random(7)
    for state in sampled_states(ground, 150, seed=3):
        variant = state ^ (rng.getrandbits(len(ground.facts)) & irrelevant)
        expected = reference_lmcut(heuristic.relaxed, variant)
        assert expected == reference_lmcut(heuristic.relaxed, state)
        assert heuristic(state) == heuristic(variant) == expected


@pytest.mark.skipif(Kernel is None, reason="planner.heuristics._lmcut not built")
def test_compiled_and_python_computations_agree_step_for_step():
    # Not only the values: both return ints for integer costs and inf for dead ends, and the
    # compiled one is what the heuristic uses by default where it is built.
    _, ground = load("depot", "p01.pddl")
    python = LMCutHeuristic(ground, compiled=False)
    compiled = LMCutHeuristic(ground)
    assert compiled.compiled and not python.compiled
    for state in sampled_states(ground, 200, seed=11):
        expected = python(state)
        got = compiled(state)
        assert got == expected and type(got) is type(expected), state
    assert compiled(0) == python(0) == INF


def test_compiled_kernel_rejects_malformed_tasks():
    if Kernel is None:
        pytest.skip("planner.heuristics._lmcut not built")
    # facts 0, TRUE = 1, GOAL = 2; one operator from TRUE to GOAL owned by cost 0
    with pytest.raises(ValueError, match="pre\\[0\\]: index 5 out of range"):
        Kernel(3, 1, 2, [[5]], [[2]], [0], [1.0])
    with pytest.raises(ValueError, match="pre\\[0\\] is empty"):
        Kernel(3, 1, 2, [[]], [[2]], [0], [1.0])
    with pytest.raises(ValueError, match="owner\\[0\\]: 4 out of range"):
        Kernel(3, 1, 2, [[1]], [[2]], [4], [1.0])
    with pytest.raises(ValueError, match="owner_cost\\[0\\] is -1.0, not a cost >= 0"):
        Kernel(3, 1, 2, [[1]], [[2]], [0], [-1.0])

    class Liar(list):  # a length that is not the number of items
        def __len__(self):
            return 0

    with pytest.raises(ValueError, match="index"):
        Kernel(3, 1, 2, [Liar([7] * 1000)], [[2]], [0], [1.0])

    class Shrinking:  # converting it to an int would empty the list being read
        def __index__(self):
            facts.clear()
            return 1

    facts = [Shrinking(), 1]
    with pytest.raises(TypeError, match="pre\\[0\\]: .* is not an int"):
        Kernel(3, 1, 2, [facts], [[2]], [0], [1.0])
    with pytest.raises(TypeError, match="owner_cost\\[0\\]: 'x' is not a number"):
        Kernel(3, 1, 2, [[1]], [[2]], [0], ["x"])
    kernel = Kernel(3, 1, 2, [Liar([1] * 1000)], [[2]], [0], [1.0])  # the items are what count
    assert kernel.evaluate(b"") == 1.0
    with pytest.raises(ValueError, match="fact 3"):
        kernel.evaluate(b"\x08")
    with pytest.raises(ValueError, match="TRUE or GOAL"):
        kernel.evaluate(b"\x02")
    with pytest.raises(RuntimeError, match="initialised once"):
        kernel.__init__(3, 1, 2, [[1]], [[2]], [0], [1.0])
    broken = Kernel.__new__(Kernel)
    with pytest.raises(ValueError):
        broken.__init__(3, 1, 2, [[1]], [[2]], [0], [-1.0])
    with pytest.raises(RuntimeError, match="not initialised"):
        broken.evaluate(b"")


def one_step(cost):
    """p holds, q is the goal, one operator of `cost` adds q."""
    return ground_task(to_task((["p", "q"], [("a", ["p"], [], ["q"], [], [], cost)], ["p"], ["q"])))


def test_costs_beyond_doubles_use_the_exact_python_computation():
    ground = one_step(2**53 + 1)
    heuristic = LMCutHeuristic(ground)
    assert not heuristic.compiled and heuristic(ground.init) == 2**53 + 1
    if Kernel is not None:
        with pytest.raises(RuntimeError, match="2\\*\\*53"):
            LMCutHeuristic(ground, compiled=True)
    # each cost fits a double, their sum does not: doubles would round 2**53 + 3 up
    steps = [("a", ["p"], [], ["q"], [], [], 2**53), ("b", ["q"], [], ["r"], [], [], 3)]
    ground = ground_task(to_task((["p", "q", "r"], steps, ["p"], ["r"])))
    heuristic = LMCutHeuristic(ground)
    assert not heuristic.compiled and heuristic(ground.init) == 2**53 + 3


@IMPLEMENTATIONS
def test_values_are_ints_for_integer_costs_and_floats_otherwise(compiled):
    for cost, kind in ((3, int), (0.5, float)):
        ground = one_step(cost)
        heuristic = LMCutHeuristic(ground, compiled=compiled)
        goal_state = 1 << ground.fact_index[("q",)]
        assert heuristic(ground.init) == cost and type(heuristic(ground.init)) is kind
        assert heuristic(goal_state) == 0 and type(heuristic(goal_state)) is kind
