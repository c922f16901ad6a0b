"""The frame front-end: task-level operator frames read into a lifted task, task operations as
Figure 7 frames, and plans re-checked against the operators."""

from __future__ import annotations

import pytest

from golog.kb import KnowledgeBase
from planner.frames import FrameError, read_task
from planner.grounding import ground_task
from planner.operation import check_plan, store_plan, task_operations
from planner.search import solve
from planner.task import And, Atom, Forall, Imply, Not
from planner.validate import validate_plan
from tests.cranfield.test_plan_53 import PLAN_53
from tests.planner.cranfield_variants import ENTRY, load

OPERATORS = [
    "feed_pallet",
    "putaway_pallet",
    "get_tool",
    "store_tool",
    "pick_part_from_pallet",
    "place_part_in_pallet",
    "pick_part_from_feeder",
    "feed_part",
    "putdown_object",
    "pickup_object",
    "pickup_part",
    "set_fixture_for_product",
    "assemble_component",
    "disassemble_component",
]


@pytest.fixture(scope="module")
def kb() -> KnowledgeBase:
    return load()


@pytest.fixture(scope="module")
def frame_task(kb):
    return read_task(kb)


@pytest.fixture(scope="module")
def ground(frame_task):
    return ground_task(frame_task.task)


def bindings(frame_task, name):
    schema = frame_task.task.schema(name)
    return list(schema.binder(frame_task.task, schema))


def test_the_fourteen_operators_are_read(frame_task):
    assert [s.name for s in frame_task.task.schemas] == OPERATORS
    assert all(s.cost == 1 for s in frame_task.task.schemas)
    # the head's parameters, plus feed_part's next object name (a variable of its Add list)
    assert [frame_task.head_arity[s.name] for s in frame_task.task.schemas] == [
        2,
        2,
        3,
        3,
        6,
        6,
        5,
        3,
        3,
        3,
        4,
        2,
        7,
        7,
    ]
    assert len(frame_task.task.schema("feed_part").parameters) == 4


def test_keep_and_del_are_preconditions_del_and_add_are_effects(frame_task):
    schema = frame_task.task.schema("assemble_component")
    parts = schema.precondition.parts
    assert [type(p).__name__ for p in parts] == [
        "Atom",
        "Not",
        "Atom",
        "Not",
        "Not",
        "Not",
        "Atom",
    ]
    assert parts[-1].predicate == "object_in_robot"  # the Del-PC
    deletes = [e.atom.predicate for e in schema.effects if e.delete]
    adds = [e.atom.predicate for e in schema.effects if not e.delete]
    assert deletes == ["object_in_robot"]
    assert adds == ["assembled", "represented_by", "robot_free"]


def test_info_binds_parameters_and_all3_becomes_the_instance_precondition(frame_task):
    names = [v.name for v, _ in frame_task.task.schema("assemble_component").parameters]
    comp, obj = names[3], names[2]
    cb1 = [
        b
        for b in bindings(frame_task, "assemble_component")
        if b.values[comp] == "cranf_cb1"
    ]
    assert {b.values[obj] for b in cb1} == {"cb_o1", "cb_o2"}
    precedence, contacts = cb1[0].precondition.parts
    assert [p.args[0] for p in precedence.parts] == ["cranf_peg1", "cranf_peg2"]
    # [assembled(C,..), represented_by(C,X)] -> [not(defective(X))] for each contact C
    assert len(contacts.parts) == 4
    first = contacts.parts[0]
    assert isinstance(first, Forall) and isinstance(first.body, Imply)
    assert first.body.condition.parts[0].args[0] == "cranf_sp1"
    assert first.body.consequence == And(
        (Not(Atom("defective", (first.variables[0][0],))),)
    )


def test_free_variables_are_bound_from_reachable_facts(frame_task):
    # Info leaves the robot and the fixture free; only the cell's robot and fixture occur
    names = [v.name for v, _ in frame_task.task.schema("assemble_component").parameters]
    found = bindings(frame_task, "assemble_component")
    assert {b.values[names[0]] for b in found} == {"sony_scara"}
    assert {b.values[names[6]] for b in found} == {"fix_1"}
    pallets = bindings(frame_task, "feed_pallet")
    assert sorted(tuple(b.values.values()) for b in pallets) == [
        ("pal_1", "pal_sys"),
        ("pal_2", "pal_sys"),
    ]


def test_grounding_prunes_to_the_reachable_operations(ground):
    names = {op.name for op in ground.operators}
    assert "(feed_part feeder_sp sp_o1 side_plate sp_o2)" in names
    # place_part_in_pallet only into the pallet with the object's pocket: 52 operators and the 26
    # part_in_pallet facts of an object in another pallet fewer than before (399, 233)
    assert len(ground.operators) == 347 and len(ground.facts) == 207
    assert all(len(op.clauses) == 1 and not op.conditional for op in ground.operators)


def test_problem_is_read_from_the_frame(frame_task):
    assert len(frame_task.initial) == 27 and len(frame_task.goal) == 19
    assert ("no_tool_attached", "sony_scara") in frame_task.goal


def test_seed_plan_validates_and_a_broken_one_names_step_and_precondition(frame_task):
    check = check_plan(frame_task, PLAN_53)
    assert check.valid and check.cost == 53
    pick = next(
        i
        for i, step in enumerate(PLAN_53)
        if step.startswith("pick") and "peg_o2" in step
    )
    broken = PLAN_53[:pick] + PLAN_53[pick + 1 :]  # drop the pick of the second peg
    check = check_plan(frame_task, broken)
    assert not check.valid and check.step == pick + 1
    assert "(object_in_robot peg_o2 sony_scara)" in check.message


def test_seed_plan_expands_to_its_elementary_operations(frame_task, ground):
    plan = [ground.operator(name) for name in _names(frame_task, PLAN_53)]
    steps = task_operations(frame_task, plan, "seed_plan")
    assert (
        sum(len(step.elementary) for step in steps) == 185
    )  # tests/cranfield/test_plan_53.py
    assert [str(e) for e in steps[0].elementary] == [
        "configure_fixture(fix_1, cranfield_benchmark)"
    ]


def _names(frame_task, heads):
    from planner.operation import step_names

    return step_names(frame_task, heads)


FIGURE_7_SLOTS = [
    "isa",
    "in_plan",
    "operator",
    "parameters",
    "preconditions",
    "goals",
    "monitoring_profile",
    "next_operation",
]


def test_task_operation_frame_is_figure_7(kb, frame_task, ground):
    plan = [ground.operator(name) for name in _names(frame_task, PLAN_53)]
    steps = task_operations(frame_task, plan, "cranfield_plan")
    store_plan(frame_task, steps, "cranfield_plan")
    cb1 = next(
        s
        for s in steps
        if s.operator == "assemble_component" and "cranf_cb1" in s.text()
    )
    text = kb.show_frame(cb1.name)
    slots = [
        line.split(":")[0]
        for line in text.splitlines()[1:-1]
        if not line.startswith(" ")
    ]
    assert slots[:8] == FIGURE_7_SLOTS and slots[8:] == ["previous_operation"]
    assert text.startswith(
        f"Frame: {cb1.name} {{\nisa: task_operation\nin_plan: cranfield_plan\n"
        "operator: assemble_component\n"
    )
    preconditions = [str(p) for p in cb1.preconditions]
    # Figure 7: Keep with all/3 written out (the precedence, then each assembled neighbour's
    # object not defective), then Del
    assert preconditions == [
        "current_tool(sony_scara, gp_2)",
        "not(assembled(cranf_cb1, cranfield_benchmark, fix_1))",
        "fixture_with_product(fix_1, cranfield_benchmark)",
        "not(robot_arm_breakdown(sony_scara))",
        "not(tool_breakdown(gp_2))",
        "not(defective(cb_o1))",
        "assembled(cranf_peg1, cranfield_benchmark, fix_1)",
        "assembled(cranf_peg2, cranfield_benchmark, fix_1)",
        "not(defective(sp_o1))",
        "not(defective(peg_o1))",
        "not(defective(peg_o2))",
        "object_in_robot(cb_o1, sony_scara)",
    ]
    assert [str(g) for g in cb1.goals] == [
        "assembled(cranf_cb1, cranfield_benchmark, fix_1)",
        "represented_by(cranf_cb1, cb_o1)",
        "robot_free(sony_scara)",
    ]
    assert (
        "monitoring_profile:\n" in text
        and f"next_operation: {cb1.next_operation}" in text
    )


def test_task_operation_frames_load_back_equal(kb, frame_task, ground):
    plan = [ground.operator(name) for name in _names(frame_task, PLAN_53)]
    steps = task_operations(frame_task, plan, "cranfield_plan")
    store_plan(frame_task, steps, "cranfield_plan")
    texts = [kb.show_frame("cranfield_plan")] + [kb.show_frame(s.name) for s in steps]
    fresh = KnowledgeBase()
    fresh.load(ENTRY)
    # frames first without their links, then the full text (relations need their targets)
    fresh.load_text(
        "".join(f"Frame: {s.name} {{\nisa: task_operation\n}}\n" for s in steps)
        + "Frame: cranfield_plan {\nisa: task_plan\n}\n"
    )
    fresh.load_text("\n".join(texts[1:]) + "\n")
    assert [fresh.show_frame(s.name) for s in steps] == texts[1:]


def test_a_plan_we_find_passes_the_validator(frame_task, ground):
    result = solve(ground, "gbfs", "hff")
    assert result.solved
    assert validate_plan(frame_task.task, result.plan_strings()).valid


def test_bad_operator_frames_are_reported_with_the_operator():
    kb = load()
    kb.load_text(
        "Frame: broken_op {\nisa: tasklevel_operator\nop_cost: 1\n"
        "op_functionality: [broken_op(R), [], [], []]\n}\n"
    )
    with pytest.raises(
        FrameError, match="operator broken_op: op_functionality must be"
    ):
        read_task(kb)
    kb = load()
    kb.load_text(
        "Frame: loose_op {\nisa: tasklevel_operator\nop_cost: 1\n"
        "op_functionality: [loose_op(R, Q), [], [not(robot_free(R))], [], [robot_free(R)]]\n}\n"
    )
    with pytest.raises(
        FrameError, match="operator loose_op: parameters R, Q are bound neither"
    ):
        read_task(kb)
    kb = load()
    kb.load_text(
        "Frame: costly_op {\nisa: tasklevel_operator\nop_cost: cheap\n"
        "op_functionality: [costly_op, [], [], [], []]\n}\n"
    )
    with pytest.raises(
        FrameError, match="operator costly_op: op_cost must be a number"
    ):
        read_task(kb)


def test_a_problem_frame_without_its_facts_is_a_frame_error():
    kb = load()
    kb.load_text("Frame: bare_problem {\nisa: logical_entity\n}\n")
    # the missing slot used to reach the error message as None (a TypeError)
    with pytest.raises(FrameError, match="bare_problem has no initial_state slot"):
        read_task(kb, "bare_problem")


def test_a_plan_step_that_is_no_operator_head_fails_validation(frame_task):
    # a number or a variable as a step used to raise AttributeError
    check = check_plan(frame_task, ["42"])
    assert not check.valid and check.message == "step 1: no operator called 42"
