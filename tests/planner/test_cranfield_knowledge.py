"""The domain knowledge of examples/cranfield/planning.golog checked by brute force on reduced
Cranfield variants: every reachable state's exact cost-to-go is computed backwards over the
explicit state graph, and the estimate never exceeds it; states the equivalence merges have
equal cost-to-go; A* with the knowledge finds the cost of blind breadth-first search."""

from __future__ import annotations

from collections import deque

import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from planner.errors import PlannerError
from planner.frame_plan import plan_problem
from planner.frames import read_task
from planner.grounding import ground_task
from planner.knowledge import INF, SequencingEstimate, object_symmetry
from tests.planner.cranfield_variants import load, reduced

# (components, objects in the pallets, side plate names, cross bar names)
VARIANTS = {
    "pegs_and_a_pin": (
        ["cranf_sp1", "cranf_peg1", "cranf_peg2", "cranf_p1"],
        ["peg_o1", "peg_o2", "p_o1"],
        1,
        0,
    ),
    "cross_bar": (
        ["cranf_sp1", "cranf_peg1", "cranf_peg2", "cranf_cb1"],
        ["peg_o1", "peg_o2"],
        2,
        1,
    ),
    "two_pallets": (
        ["cranf_sp1", "cranf_peg1", "cranf_peg3", "cranf_p7", "cranf_sft1"],
        ["peg_o1", "peg_o3", "p_o3", "sft_o1"],
        1,
        0,
    ),
    "both_plates": (
        ["cranf_sp1", "cranf_peg1", "cranf_lv1", "cranf_sft1", "cranf_sp2", "cranf_p3"],
        ["peg_o1", "sft_o1", "lv_o1", "p_o5"],
        2,
        0,
    ),
}


def exact_cost_to_go(ground) -> dict[int, float]:
    """h* of every state reachable from the initial state (unit costs: backward BFS)."""
    seen, frontier, parents = {ground.init}, deque([ground.init]), {}
    while frontier:
        state = frontier.popleft()
        for op in ground.applicable(state):
            assert op.cost == 1
            successor = op.apply(state)
            parents.setdefault(successor, []).append(state)
            if successor not in seen:
                seen.add(successor)
                frontier.append(successor)
    cost = {s: 0 for s in seen if ground.goal_reached(s)}
    frontier = deque(cost)
    while frontier:
        state = frontier.popleft()
        for parent in parents.get(state, ()):
            if parent not in cost:
                cost[parent] = cost[state] + 1
                frontier.append(parent)
    return {s: cost.get(s, INF) for s in seen}


@pytest.fixture(scope="module", params=sorted(VARIANTS))
def variant(request):
    kb = reduced(*VARIANTS[request.param])
    ground = ground_task(read_task(kb).task)
    return request.param, kb, ground, exact_cost_to_go(ground)


def test_estimate_never_exceeds_the_exact_cost_to_go(variant):
    name, kb, ground, exact = variant
    estimate = SequencingEstimate.from_knowledge(kb, ground)
    over = [(s, estimate(s), h) for s, h in exact.items() if estimate(s) > h]
    assert not over, (
        f"{name}: {len(over)} states overestimated, e.g. {ground.describe(over[0][0])}"
    )
    # and it is informative: exact on the initial state, and never infinite where a plan exists
    assert estimate(ground.init) == exact[ground.init]
    solvable = [s for s, h in exact.items() if h < INF]
    tight = sum(1 for s in solvable if estimate(s) == exact[s])
    assert tight / len(solvable) > 0.3


def test_equivalent_states_have_equal_cost_to_go(variant):
    _name, kb, ground, exact = variant
    key = object_symmetry(kb, ground)
    classes: dict = {}
    for state, h in exact.items():
        classes.setdefault(key(state), set()).add(h)
    assert all(len(costs) == 1 for costs in classes.values())
    assert len(classes) < len(exact)  # every variant has two objects of one kind


def test_astar_with_the_knowledge_finds_the_breadth_first_optimum(variant):
    _name, kb, ground, exact = variant
    with_knowledge = plan_problem(kb)
    blind = plan_problem(kb, search="bfs", knowledge="none")
    assert with_knowledge.result.optimal and blind.result.solved
    assert with_knowledge.result.cost == blind.result.cost == exact[ground.init]
    assert with_knowledge.result.expanded < blind.result.expanded
    each = {
        k: plan_problem(kb, knowledge=k).result.cost for k in ("estimate", "symmetry")
    }
    assert set(each.values()) == {blind.result.cost}


def test_the_full_benchmark_estimate_is_the_optimum():
    kb = load()
    ground = ground_task(read_task(kb).task)
    assert SequencingEstimate.from_knowledge(kb, ground)(ground.init) == 53


PRECEDING = {
    "cranf_peg1": ["cranf_sp1"],
    "cranf_peg2": ["cranf_sp1"],
    "cranf_peg3": ["cranf_sp1"],
    "cranf_peg4": ["cranf_sp1"],
    "cranf_sft1": ["cranf_sp1"],
    "cranf_cb1": ["cranf_peg1", "cranf_peg2"],
    "cranf_lv1": ["cranf_sft1"],
    "cranf_p1": ["cranf_peg1"],
    "cranf_p2": ["cranf_peg2"],
    "cranf_p7": ["cranf_peg3"],
    "cranf_p8": ["cranf_peg4"],
}
PALLET_OBJECTS = {
    "spacer_peg": ["peg_o1", "peg_o2", "peg_o3", "peg_o4"],
    "lock_pin": [f"p_o{i}" for i in range(1, 9)],
    "shaft": ["sft_o1"],
    "lever": ["lv_o1"],
}
PART = {
    "cranf_sp1": "side_plate",
    "cranf_cb1": "cross_bar",
    "cranf_sft1": "shaft",
    "cranf_lv1": "lever",
    **{f"cranf_peg{i}": "spacer_peg" for i in range(1, 5)},
    **{f"cranf_p{i}": "lock_pin" for i in (1, 2, 7, 8)},
}


def closed(components: set[str]) -> list[str]:
    """`components` with every component they must follow."""
    found, stack = set(), list(components)
    while stack:
        component = stack.pop()
        if component not in found:
            found.add(component)
            stack.extend(PRECEDING.get(component, ()))
    return sorted(found)


@pytest.mark.slow
@settings(max_examples=6, deadline=None)
@given(
    chosen=st.sets(st.sampled_from(sorted(PART)), min_size=1, max_size=3),
    spares=st.sets(
        st.sampled_from(["spacer_peg", "lock_pin", "side_plate"]), max_size=2
    ),
)
def test_estimate_is_admissible_on_random_reduced_variants(chosen, spares):
    components = closed(chosen)
    assume(len(components) + len(spares) <= 4)  # keeps the explicit state graph small
    needed = {}
    for component in components:
        needed[PART[component]] = needed.get(PART[component], 0) + 1
    for kind in spares:
        needed[kind] = needed.get(kind, 0) + 1
    objects = [
        obj
        for kind, objs in PALLET_OBJECTS.items()
        for obj in objs[: needed.get(kind, 0)]
    ]
    kb = reduced(
        components, objects, needed.get("side_plate", 0), needed.get("cross_bar", 0)
    )
    ground = ground_task(read_task(kb).task)
    exact = exact_cost_to_go(ground)
    estimate = SequencingEstimate.from_knowledge(kb, ground)
    assert all(estimate(state) <= cost for state, cost in exact.items())
    key = object_symmetry(kb, ground)
    classes: dict = {}
    for state, cost in exact.items():
        classes.setdefault(key(state), set()).add(cost)
    assert all(len(costs) == 1 for costs in classes.values())


def test_a_place_the_estimate_does_not_know_is_refused_when_it_is_read():
    # a place other than held, loose, used or store(Resource, Value) used to be taken for a store
    # of no resource, and the estimate failed with a KeyError when it weighed that store
    kb = load()
    kb.add_clause("object_place(object_on_table(Obj), Obj, shelf)")
    ground = ground_task(read_task(kb).task)
    with pytest.raises(PlannerError, match=r"object_place: shelf \(for .*\) is not a place"):
        SequencingEstimate.from_knowledge(kb, ground)
