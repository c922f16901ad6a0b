"""EBL generalisation on the seed's kind of example: a defective side plate that will not go in,
recovered by discarding it and fetching a spare from the feeder."""
import pytest

from golog.reader import read_term
from golog.terms import Var, term_variables
from golog.writer import term_to_text
from recovery_ebl.ebl import Schema, generalise, instantiate
from recovery_ebl.errors import SupervisorError
from recovery_ebl.recovery import Recoverer
from recovery_ebl.supervisor import Supervisor

from .conftest import KB_FILE


@pytest.fixture(scope="module")
def recoverer():
    supervisor = Supervisor.from_file(KB_FILE, seed=1)
    supervisor.make_plan()
    return Recoverer(supervisor)


def state_before(recoverer, name_index: int) -> set:
    """The nominal state before task operation `name_index` (from 1)."""
    supervisor = recoverer.supervisor
    state = set(supervisor.plan.frame_task.initial)
    for step in supervisor.steps[:name_index - 1]:
        state = step.after(state)
    return state


def failed_plate_assembly(recoverer):
    """The assembly of the second side plate, and the state it starts in (sp_o2 in the robot)."""
    steps = recoverer.supervisor.steps
    index = next(i for i, s in enumerate(steps, 1) if s.operator == "assemble_component" and
                 s.parameters[2] == "sp_o2")
    return steps[index - 1], state_before(recoverer, index)


def tutor_steps(recoverer, state, heads):
    recoverer._set_state(state)
    return recoverer.operations([read_term(h) for h in heads], "tutor")


def test_each_constant_in_one_role_becomes_one_variable_and_the_failure_supports_link_them(recoverer):
    failed, state = failed_plate_assembly(recoverer)
    state = state | {("defective", "sp_o2")}
    heads = ["discard_object(sony_scara, gp_1, sp_o2)", "feed_part(feeder_sp, sp_o3, side_plate)",
             "pick_part_from_feeder(sony_scara, gp_1, sp_o3, side_plate, feeder_sp)"]
    schema = generalise(recoverer.task, failed, "mating_failure", [("defective", "sp_o2")],
                        tutor_steps(recoverer, state, heads))
    discard, feed, pick = schema.steps
    failed_head = schema.failed
    robot, tool, obj = failed_head.args[0], failed_head.args[1], failed_head.args[2]
    # the failed operation's robot, tool and object are those the discard uses (supported by
    # current_tool(R, T) and object_in_robot(Obj, R), the failure's supports)
    assert discard.args == (robot, tool, obj)
    # the fed object is the picked one, and the feeder the same (feed_part's adds support the pick)
    assert feed.args[1] is pick.args[2] and feed.args[0] is pick.args[4]
    # the pick uses the failed operation's robot and tool (current_tool supported by the failure)
    assert pick.args[0] is robot and pick.args[1] is tool
    # the diagnosis's fact is about the failed operation's object
    assert schema.facts[0].name == "defective" and schema.facts[0].args[0] is obj
    # what nothing in the episode supported became conditions: the feeder empty and its next name
    texts = [term_to_text(c) for c in schema.conditions]
    assert any(t.startswith("holds(no_part_available_in_feeder(") for t in texts)
    assert any(t.startswith("holds(next_object_name(") for t in texts)
    # nothing concrete is left of the objects: no constant sp_o2 or sp_o3 in the schema
    assert "sp_o2" not in schema.text() and "sp_o3" not in schema.text()
    assert all(isinstance(v, Var) for v in term_variables(schema.term()))


def test_the_schema_reads_back_and_applies_to_another_object_and_refuses_what_does_not_hold(recoverer):
    failed, state = failed_plate_assembly(recoverer)
    heads = ["discard_object(sony_scara, gp_1, sp_o2)", "feed_part(feeder_sp, sp_o3, side_plate)",
             "pick_part_from_feeder(sony_scara, gp_1, sp_o3, side_plate, feeder_sp)"]
    schema = generalise(recoverer.task, failed, "mating_failure", [("defective", "sp_o2")],
                        tutor_steps(recoverer, state | {("defective", "sp_o2")}, heads))
    again = Schema.from_text(schema.text())
    assert again.text() == schema.text()
    found = instantiate(recoverer.kb, again, failed, "mating_failure", state)
    assert found is not None
    steps, facts = found
    assert [term_to_text(s) for s in steps] == heads and facts == [("defective", "sp_o2")]
    # another failure class, or a state where the feeder already presents a part: it does not apply
    assert instantiate(recoverer.kb, again, failed, "collision", state) is None
    busy = (state - {("no_part_available_in_feeder", "feeder_sp")}) | {("part_available_in_feeder", "sp_o9",
                                                                         "feeder_sp")}
    assert instantiate(recoverer.kb, again, failed, "mating_failure", busy) is None
    # with the feeder's next name moved on, the schema names the new spare
    later = (state - {("next_object_name", "feeder_sp", "sp_o3")}) | {("next_object_name", "feeder_sp", "sp_o4")}
    steps, _ = instantiate(recoverer.kb, again, failed, "mating_failure", later)
    assert term_to_text(steps[1]) == "feed_part(feeder_sp, sp_o4, side_plate)"


def test_a_quantified_precondition_of_a_recovery_step_is_read_from_the_state(recoverer):
    """assemble_component needs all(C, Prec, assembled(C, Prod, Fix)): reused, the schema reads
    assembled/3 in the state (the soak met it asked of the knowledge base as a procedure)."""
    failed, state = failed_plate_assembly(recoverer)
    state = state | {("defective", "sp_o2")}
    heads = ["discard_object(sony_scara, gp_1, sp_o2)", "feed_part(feeder_sp, sp_o3, side_plate)",
             "pick_part_from_feeder(sony_scara, gp_1, sp_o3, side_plate, feeder_sp)",
             "assemble_component(sony_scara, gp_1, sp_o3, cranf_sp2, side_plate, cranfield_benchmark, fix_1)"]
    schema = generalise(recoverer.task, failed, "mating_failure", [("defective", "sp_o2")],
                        tutor_steps(recoverer, state, heads))
    quantified = [c for c in schema.conditions if term_to_text(c).startswith("all(")]
    assert quantified and all("holds(assembled(" in term_to_text(c) for c in quantified)
    steps, _ = instantiate(recoverer.kb, Schema.from_text(schema.text()), failed, "mating_failure", state)
    assert [term_to_text(s) for s in steps] == heads


def test_a_schema_the_knowledge_base_cannot_evaluate_says_so(recoverer):
    failed, state = failed_plate_assembly(recoverer)
    schema = Schema.from_text(f"episode({term_to_text(failed.head)}, mating_failure, [], "
                              "[all(C, [a], no_such_procedure(C))], [])")
    with pytest.raises(SupervisorError, match="cannot be evaluated"):
        instantiate(recoverer.kb, schema, failed, "mating_failure", state)


def test_a_tutor_plan_naming_an_unknown_operator_or_a_head_that_does_not_hold_is_refused(recoverer):
    from recovery_ebl.errors import SupervisorError
    failed, state = failed_plate_assembly(recoverer)
    with pytest.raises(SupervisorError, match="'throw_away' is not a task-level operator"):
        tutor_steps(recoverer, state, ["throw_away(sony_scara, sp_o2)"])
    with pytest.raises(SupervisorError, match="discard_object"):
        tutor_steps(recoverer, state, ["discard_object(sony_scara, gp_1, no_such_object)"])


def test_the_skeleton_drops_tool_and_pallet_handling_and_groups_repeats(recoverer):
    steps = [read_term(t) for t in ("store_tool(R, T, P)", "get_tool(R, T2, P2)", "pick_part_from_feeder(R, T2, O, P3, F)",
                                    "feed_pallet(Pl, S)", "discard_object(R, T2, O)", "discard_object(R, T2, O2)")]
    schema = Schema(read_term("assemble_component(R, T, O, C, P, Pr, F)"), "mating_failure", [], [], steps)
    assert schema.skeleton() == ["pick_part_from_feeder", "discard_object*2"]


def test_a_schema_whose_conditions_do_not_hold_is_adapted_by_planning_along_its_skeleton(recoverer):
    """The feeder already presents a part: the schema's conditions (the feeder empty, its next name)
    fail, so it guides the planner instead: what it does with the failed operation's part (discard
    it) is done, where the spare comes from is left to the plan from there (the part presented)."""
    failed, state = failed_plate_assembly(recoverer)
    heads = ["discard_object(sony_scara, gp_1, sp_o2)", "feed_part(feeder_sp, sp_o3, side_plate)",
             "pick_part_from_feeder(sony_scara, gp_1, sp_o3, side_plate, feeder_sp)"]
    schema = generalise(recoverer.task, failed, "mating_failure", [("defective", "sp_o2")],
                        tutor_steps(recoverer, state | {("defective", "sp_o2")}, heads))
    busy = (state - {("no_part_available_in_feeder", "feeder_sp"), ("next_object_name", "feeder_sp", "sp_o3")}) | \
        {("part_available_in_feeder", "sp_o3", "feeder_sp"), ("object_type", "sp_o3", "side_plate"),
         ("next_object_name", "feeder_sp", "sp_o4")}
    assert instantiate(recoverer.kb, schema, failed, "mating_failure", busy) is None
    found = instantiate(recoverer.kb, schema, failed, "mating_failure", busy, on_state=False)
    assert found is not None
    heads_found, facts = found
    recoverer._set_state(busy | set(facts))
    steps = recoverer._along(heads_found, facts, "episode_1")
    assert [s.text() for s in steps] == ["discard_object(sony_scara, gp_1, sp_o2)"]
    after = (busy | set(facts)) - {("object_in_robot", "sp_o2", "sony_scara")} | \
        {("object_discarded", "sp_o2"), ("robot_free", "sony_scara")}
    rest = recoverer.plan_from(after)
    assert rest[0].text() == "pick_part_from_feeder(sony_scara, gp_1, sp_o3, side_plate, feeder_sp)"
