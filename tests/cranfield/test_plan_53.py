"""A hand check of the Cranfield model: the 53-operation plan of the seed (1 set_fixture_for_product,
5 get_tool, 5 store_tool, 3 feed_part, 3 pick_part_from_feeder, 3 feed_pallet, 2 putaway_pallet,
14 pick_part_from_pallet, 17 assemble_component) is executed step by step against the operators of
examples/cranfield/operators.golog, from the initial state to the goal of problem.golog.

The small interpreter below applies [Head, Info, Keep, Delete, Add] by hand: Info is solved in the
knowledge base (static facts), Keep and Delete are solved in the knowledge base against the state
(each state literal L becomes member(L, State)), Delete facts are removed and Add facts added.  It
lives here on purpose: the real planner is planner/, this only checks the model.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from golog.kb import KnowledgeBase
from golog.terms import Struct, deref, list_items, make_list, rename, resolve
from golog.writer import term_to_text

ENTRY = Path(__file__).resolve().parents[2] / "examples" / "cranfield" / "cranfield.golog"

R, PROD, FIX = "sony_scara", "cranfield_benchmark", "fix_1"


def _pick_and_assemble(tool, obj, part, component, pallet="pal_2"):
    return [f"pick_part_from_pallet({R}, {tool}, {obj}, {part}, {pallet}, pal_sys)",
            f"assemble_component({R}, {tool}, {obj}, {component}, {part}, {PROD}, {FIX})"]


def _from_feeder(tool, obj, part, feeder, component):
    return [f"pick_part_from_feeder({R}, {tool}, {obj}, {part}, {feeder})",
            f"assemble_component({R}, {tool}, {obj}, {component}, {part}, {PROD}, {FIX})"]


PLAN_53 = [
    f"set_fixture_for_product({FIX}, {PROD})",
    f"get_tool({R}, gp_1, toolp_1)",
    "feed_part(feeder_sp, sp_o1, side_plate)",
    *_from_feeder("gp_1", "sp_o1", "side_plate", "feeder_sp", "cranf_sp1"),
    "feed_pallet(pal_2, pal_sys)",
    f"store_tool({R}, gp_1, toolp_1)",
    f"get_tool({R}, gp_3, toolp_3)",
    *(step for i in range(1, 5) for step in _pick_and_assemble("gp_3", f"peg_o{i}", "spacer_peg", f"cranf_peg{i}")),
    "feed_part(feeder_cb, cb_o1, cross_bar)",
    *(step for obj, comp in (("p_o1", "cranf_p1"), ("p_o2", "cranf_p2"), ("p_o3", "cranf_p7"), ("p_o4", "cranf_p8"))
      for step in _pick_and_assemble("gp_3", obj, "lock_pin", comp)),
    f"store_tool({R}, gp_3, toolp_3)",
    f"get_tool({R}, gp_2, toolp_2)",
    *_from_feeder("gp_2", "cb_o1", "cross_bar", "feeder_cb", "cranf_cb1"),
    "putaway_pallet(pal_2, pal_sys)",
    "feed_pallet(pal_1, pal_sys)",
    *_pick_and_assemble("gp_2", "sft_o1", "shaft", "cranf_sft1", "pal_1"),
    *_pick_and_assemble("gp_2", "lv_o1", "lever", "cranf_lv1", "pal_1"),
    "feed_part(feeder_sp, sp_o2, side_plate)",
    f"store_tool({R}, gp_2, toolp_2)",
    f"get_tool({R}, gp_1, toolp_1)",
    *_from_feeder("gp_1", "sp_o2", "side_plate", "feeder_sp", "cranf_sp2"),
    f"store_tool({R}, gp_1, toolp_1)",
    f"get_tool({R}, gp_3, toolp_3)",
    "putaway_pallet(pal_1, pal_sys)",
    "feed_pallet(pal_2, pal_sys)",
    *(step for obj, comp in (("p_o5", "cranf_p3"), ("p_o6", "cranf_p4"), ("p_o7", "cranf_p5"), ("p_o8", "cranf_p6"))
      for step in _pick_and_assemble("gp_3", obj, "lock_pin", comp)),
    f"store_tool({R}, gp_3, toolp_3)",
]

SEED_COUNTS = {"set_fixture_for_product": 1, "get_tool": 5, "store_tool": 5, "feed_part": 3,
               "pick_part_from_feeder": 3, "feed_pallet": 3, "putaway_pallet": 2,
               "pick_part_from_pallet": 14, "assemble_component": 17}


class PreconditionFailed(Exception):
    def __init__(self, index: int, step: str, condition: str):
        self.index, self.step, self.condition = index, step, condition
        super().__init__(f"step {index} {step}: {condition} does not hold")


def text(term) -> str:
    return term_to_text(term)


def conjunction(goals: list):
    result = "true"
    for goal in reversed(goals):
        result = goal if result == "true" else Struct(",", (goal, result))
    return result


def on_state(condition, state):
    """The condition with every state literal L read as member(L, State)."""
    condition = deref(condition)
    if isinstance(condition, Struct):
        if condition.name in ("not", "\\+") and len(condition.args) == 1:
            return Struct(condition.name, (on_state(condition.args[0], state),))
        if condition.name == "all" and len(condition.args) == 3:
            variable, listed, goal = condition.args
            return Struct("all", (variable, listed, on_state(goal, state)))
        if condition.name == "->" and len(condition.args) == 2:
            return Struct("->", tuple(on_state(part, state) for part in condition.args))
    items = list_items(condition)
    if items is not None:
        return make_list([on_state(item, state) for item in items])
    return Struct("member", (condition, state))


@dataclass
class HandInterpreter:
    """Applies the knowledge base's task-level operators to a state (text -> ground fact)."""

    kb: KnowledgeBase

    def holds(self, goal) -> bool:
        for _ in self.kb.engine.solve(goal):
            return True
        return False

    def apply(self, state: dict, step: str, index: int = 0) -> dict:
        kb = self.kb
        operation = kb.reader.read_term(step)
        operator = deref(operation).name
        head, info, keep, delete, add = list_items(rename(kb.get_value(operator, "op_functionality")))
        facts = make_list(list(state.values()))
        for _ in kb.engine.solve(conjunction([Struct("=", (head, operation)), *list_items(info)])):
            for condition in list_items(keep):
                if not self.holds(on_state(condition, facts)):
                    raise PreconditionFailed(index, step, text(resolve(condition)))
            removed = [text(resolve(fact)) for fact in list_items(delete)]
            for key in removed:
                if key not in state:
                    raise PreconditionFailed(index, step, key)
            added = {text(fact): fact for fact in (resolve(f) for f in list_items(add))}
            return {**{k: v for k, v in state.items() if k not in removed}, **added}
        raise PreconditionFailed(index, step, "Info " + text(resolve(info)))

    def run(self, state: dict, plan: list[str]) -> dict:
        for index, step in enumerate(plan, start=1):
            state = self.apply(state, step, index)
        return state

    def applicable(self, state: dict) -> dict[str, dict]:
        """Every ground operation applicable in ``state``, with the state it leads to.  Info is
        solved once per operator; the variables it leaves free are bound by matching the
        positive Delete and Keep preconditions against the state."""
        present = {(deref(fact).name, len(deref(fact).args)) for fact in state.values()}
        facts = make_list(list(state.values()))
        found = {}
        for partial in self._info_groundings():
            head, keep, delete, add = list_items(rename(partial))
            conditions = list_items(delete) + list_items(keep)
            positive = [c for c in conditions if not _is_test(c)]
            if any((deref(c).name, len(deref(c).args)) not in present for c in positive):
                continue
            ordered = positive + [c for c in conditions if _is_test(c)]
            for _ in self.kb.engine.solve(conjunction([on_state(c, facts) for c in ordered])):
                removed = {text(resolve(fact)) for fact in list_items(delete)}
                added = {text(fact): fact for fact in (resolve(f) for f in list_items(add))}
                found[text(resolve(head))] = {**{k: v for k, v in state.items() if k not in removed}, **added}
        return found

    def _info_groundings(self) -> list:
        if not hasattr(self, "_groundings"):
            self._groundings = []
            for answer in self.kb.query("isa(Operator, tasklevel_operator)"):
                head, info, keep, delete, add = list_items(
                    rename(self.kb.get_value(answer["Operator"], "op_functionality")))
                for _ in self.kb.engine.solve(conjunction(list_items(info))):
                    self._groundings.append(rename(resolve(make_list([head, keep, delete, add]))))
        return self._groundings


def _is_test(condition) -> bool:
    """Negations and universal conditions only test the state; they bind nothing."""
    condition = deref(condition)
    return isinstance(condition, Struct) and condition.name in ("not", "\\+", "all")


def facts(terms) -> dict:
    return {text(term): term for term in list_items(terms)}


@pytest.fixture(scope="module")
def kb() -> KnowledgeBase:
    knowledge = KnowledgeBase()
    knowledge.load(ENTRY)
    return knowledge


@pytest.fixture(scope="module")
def problem(kb):
    return (facts(kb.get_value("cranfield_problem", "initial_state")),
            facts(kb.get_value("cranfield_problem", "goal")))


def test_plan_has_the_seed_length_and_operator_counts():
    assert len(PLAN_53) == 53
    assert Counter(step.split("(")[0] for step in PLAN_53) == SEED_COUNTS


def test_the_53_operation_plan_reaches_the_goal(kb, problem):
    initial, goal = problem
    final = HandInterpreter(kb).run(initial, PLAN_53)
    missing = set(goal) - set(final)
    assert not missing
    assert "robot_free(sony_scara)" in final and "fixture_available(fix_1)" not in final
    assert {key for key in final if key.startswith("represented_by(")} == {
        f"represented_by({c}, {o})" for c, o in
        [("cranf_sp1", "sp_o1"), ("cranf_sp2", "sp_o2"), ("cranf_cb1", "cb_o1"), ("cranf_sft1", "sft_o1"),
         ("cranf_lv1", "lv_o1"), *((f"cranf_peg{i}", f"peg_o{i}") for i in range(1, 5)),
         ("cranf_p1", "p_o1"), ("cranf_p2", "p_o2"), ("cranf_p7", "p_o3"), ("cranf_p8", "p_o4"),
         ("cranf_p3", "p_o5"), ("cranf_p4", "p_o6"), ("cranf_p5", "p_o7"), ("cranf_p6", "p_o8")]}
    assert not any(key.startswith("part_in_pallet(") for key in final)


def test_goal_is_not_reached_before_the_last_step(kb, problem):
    initial, goal = problem
    state = HandInterpreter(kb).run(initial, PLAN_53[:-1])
    assert set(goal) - set(state) == {"no_tool_attached(sony_scara)"}


@pytest.mark.slow
def test_every_step_is_needed(kb, problem):
    initial, goal = problem
    interpreter = HandInterpreter(kb)
    for index in range(len(PLAN_53)):
        shorter = PLAN_53[:index] + PLAN_53[index + 1:]
        try:
            final = interpreter.run(initial, shorter)
        except PreconditionFailed:
            continue
        assert set(goal) - set(final), f"the plan without step {index + 1} {PLAN_53[index]} still works"


def test_precedence_is_enforced(kb, problem):
    initial, _ = problem
    plan = list(PLAN_53)
    cb1 = next(i for i, s in enumerate(plan) if "cranf_cb1" in s)
    peg2 = next(i for i, s in enumerate(plan) if "cranf_peg2" in s)
    # pick and assemble the cross bar before the second peg: the pegs' tool is on the robot then,
    # so bring gp_2 for the cross bar and gp_3 back
    reordered = plan[:peg2 - 1] + ["feed_part(feeder_cb, cb_o1, cross_bar)",
                                   f"store_tool({R}, gp_3, toolp_3)", f"get_tool({R}, gp_2, toolp_2)",
                                   plan[cb1 - 1], plan[cb1]]
    with pytest.raises(PreconditionFailed) as failure:
        HandInterpreter(kb).run(initial, reordered)
    assert failure.value.index == len(reordered)
    assert failure.value.condition == "all(C, [cranf_peg1, cranf_peg2], assembled(C, cranfield_benchmark, fix_1))"


def test_a_defective_object_cannot_be_assembled(kb, problem):
    initial, _ = problem
    state = {**initial, "defective(peg_o3)": kb.reader.read_term("defective(peg_o3)")}
    with pytest.raises(PreconditionFailed) as failure:
        HandInterpreter(kb).run(state, PLAN_53)
    assert failure.value.step.startswith("assemble_component") and "peg_o3" in failure.value.step
    assert failure.value.condition == "not(defective(peg_o3))"


@pytest.mark.parametrize("defective, blocks_cross_bar", [
    ("sp_o1", True), ("peg_o1", True), ("peg_o2", True),   # Figure 7: sp1, peg1, peg2 touch cb1
    ("peg_o3", False), ("p_o1", False)])                   # assembled, but not in contact with cb1
def test_assembly_checks_the_assembled_neighbours_of_figure_7(kb, problem, defective, blocks_cross_bar):
    initial, _ = problem
    cb1 = next(i for i, s in enumerate(PLAN_53) if s.startswith("assemble_component") and "cranf_cb1" in s)
    interpreter = HandInterpreter(kb)
    state = interpreter.run(initial, PLAN_53[:cb1])
    state[f"defective({defective})"] = kb.reader.read_term(f"defective({defective})")
    if blocks_cross_bar:
        with pytest.raises(PreconditionFailed) as failure:
            interpreter.apply(state, PLAN_53[cb1], cb1 + 1)
        assert failure.value.condition.startswith("all(C, [cranf_sp1, cranf_peg1, cranf_peg2, cranf_sp2]")
    else:
        assert "assembled(cranf_cb1, cranfield_benchmark, fix_1)" in interpreter.apply(state, PLAN_53[cb1])


def test_new_objects_are_named_in_order_and_run_out(kb, problem):
    initial, _ = problem
    interpreter = HandInterpreter(kb)
    with pytest.raises(PreconditionFailed):      # sp_o2 is not the next name
        interpreter.apply(initial, "feed_part(feeder_sp, sp_o2, side_plate)")
    state = initial
    for name in ("sp_o1", "sp_o2", "sp_o3", "sp_o4"):
        state = interpreter.apply(state, f"feed_part(feeder_sp, {name}, side_plate)")
        assert f"part_available_in_feeder({name}, feeder_sp)" in state
        assert f"object_type({name}, side_plate)" in state
        state = {k: v for k, v in state.items() if not k.startswith("part_available_in_feeder")}
        state["no_part_available_in_feeder(feeder_sp)"] = kb.reader.read_term("no_part_available_in_feeder(feeder_sp)")
    assert "next_object_name(feeder_sp, no_more_objects)" in state
    with pytest.raises(PreconditionFailed):
        interpreter.apply(state, "feed_part(feeder_sp, no_more_objects, side_plate)")


def test_elementary_expansion_of_the_plan_runs_on_the_world_model():
    """Every step's expansion, run as call_method(Resource, Operator^op_implementation, Args),
    keeps the frames' world model consistent from the first step to the last."""
    kb = KnowledgeBase()
    kb.load(ENTRY)
    elementary = 0
    for step in PLAN_53:
        expansion = list_items(next(kb.query(f"task_expansion({step}, E)"))["E"])
        assert expansion, step
        for operation in expansion:
            resource, *args = deref(operation).args
            call = Struct("call_method", (resource, Struct("^", (deref(operation).name, "op_implementation")),
                                          make_list(args)))
            assert kb.ask(call), f"{step}: {text(operation)}"
            elementary += 1
    assert kb.get_value("sony_scara", "current_tool") == "nil"
    assert kb.get_value("pal_sys", "current_pallet") == "pal_2"
    assert kb.get_value("fix_1", "fixture_product") == PROD
    assert text(kb.get_value("sony_scara", "current_arm_pos")) == "[-300, 180, 200, 0]"    # above toolp_3
    assert all(kb.get_value(f"gp_{i}", "current_part") == "nil" for i in (1, 2, 3))
    assert elementary == 4 * (53 - 1 - 3 - 3 - 2) + 1 + 3 + 3 + 2   # station visits are 4 operations


@pytest.fixture(scope="module")
def interpreter(kb) -> HandInterpreter:
    return HandInterpreter(kb)


def test_each_plan_step_is_among_the_applicable_operations(interpreter, problem):
    initial, _ = problem
    state, branching = initial, []
    for step in PLAN_53:
        successors = interpreter.applicable(state)
        key = text(interpreter.kb.reader.read_term(step))
        assert key in successors, step
        following = interpreter.apply(state, step)
        assert successors[key] == following
        branching.append(len(successors))
        state = following
    # the seed reports an average branching factor of 9; along this plan the model gives 8.4
    # (examples/cranfield/README.md quotes this figure)
    assert round(sum(branching) / len(branching), 1) == 8.4


def _count(state: dict, prefix: str) -> int:
    return sum(1 for key in state if key.startswith(prefix))


def check_invariants(kb: KnowledgeBase, state: dict) -> None:
    """What must hold in every reachable state of the cell."""
    objects = [key[len("object_in_robot("):].split(",")[0] for key in state if key.startswith("object_in_robot(")]
    assert ("robot_free(sony_scara)" in state) != bool(objects) and len(objects) <= 1
    assert ("no_tool_attached(sony_scara)" in state) + _count(state, "current_tool(sony_scara,") == 1
    for i in (1, 2, 3):
        assert _count(state, f"tool_in_magazine(gp_{i},") + _count(state, f"current_tool(sony_scara, gp_{i})") == 1
        assert (f"toolplace_empty(toolp_{i})" in state) + sum(
            f"tool_in_magazine(gp_{j}, toolp_{i})" in state for j in (1, 2, 3)) == 1
    assert ("no_pallet_available(pal_sys)" in state) + _count(state, "pallet_available(") == 1
    for feeder in ("feeder_sp", "feeder_cb"):
        assert (f"no_part_available_in_feeder({feeder})" in state) + sum(
            key.startswith("part_available_in_feeder(") and key.endswith(f", {feeder})") for key in state) == 1
        assert sum(key.startswith(f"next_object_name({feeder},") for key in state) == 1
    assert ("fixture_available(fix_1)" in state) + ("fixture_with_product(fix_1, cranfield_benchmark)" in state) == 1
    places = Counter()
    for key in state:
        for prefix in ("part_in_pallet(", "object_in_robot(", "part_available_in_feeder(", "object_on_table("):
            if key.startswith(prefix):
                places[key[len(prefix):].split(",")[0].rstrip(")")] += 1
        if key.startswith("represented_by("):
            places[key.split(", ")[1].rstrip(")")] += 1
    assert all(count == 1 for count in places.values()), places
    assembled = {key.split("(")[1].split(",")[0] for key in state if key.startswith("assembled(")}
    for component in assembled:
        assert set(kb.get_values(component, "previous_mates")) <= assembled, component
        assert _count(state, f"represented_by({component},") == 1


@pytest.mark.slow
@settings(max_examples=8, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(choices=st.lists(st.integers(min_value=0, max_value=10**6), min_size=5, max_size=30))
def test_random_walks_keep_the_cell_consistent(interpreter, problem, choices):
    state, _ = problem
    check_invariants(interpreter.kb, state)
    for choice in choices:
        successors = interpreter.applicable(state)
        assert successors, "a state of the cell with no applicable operation"
        state = successors[sorted(successors)[choice % len(successors)]]
        check_invariants(interpreter.kb, state)


def test_the_invariants_catch_an_operator_that_forgets_an_effect(problem):
    broken = KnowledgeBase()
    broken.load(ENTRY)
    functionality = list_items(broken.get_value("get_tool", "op_functionality"))
    add = [fact for fact in list_items(functionality[4]) if deref(fact).name != "toolplace_empty"]
    broken.frames.new_value("get_tool", "op_functionality", make_list(functionality[:4] + [make_list(add)]))
    initial, _ = problem
    state = HandInterpreter(broken).run(initial, PLAN_53[:2])      # set the fixture, get gp_1
    with pytest.raises(AssertionError):
        check_invariants(broken, state)
    check_invariants(broken, initial)
