"""Dispatch and execution monitoring: refusing what the cell cannot do before it starts, stopping on
a deviation, and keeping the knowledge base in step with the cell, one whole operation at a time."""
import numpy as np
import pytest

from cell.faults import Fault, inject
from cell.operation import ElementaryOperation
from golog.terms import list_items
from golog.writer import term_to_text
from recovery_ebl.dispatch import DeviationKind, Dispatcher, StepStatus, Verdict
from recovery_ebl.errors import DispatchError
from recovery_ebl.monitoring import FEATURE_NAMES, Profiles
from recovery_ebl.supervisor import Supervisor
from skil.envelope import Envelope

from .conftest import KB_FILE, copy_example, edit


def cell_state(cell):
    w = cell.world
    return (round(w.t, 9), w.pose(), w.tool.name if w.tool else None, w.held.name if w.held else None,
            cell.monitor.count, sorted((n, p.position, p.state, p.place) for n, p in w.parts.items()), w.pallet,
            dict(w.fixture_product))


def fresh(seed=3, path=KB_FILE, monitoring=False):
    supervisor = Supervisor.from_file(path, seed, monitoring=monitoring)
    supervisor.make_plan()
    return supervisor, Dispatcher(supervisor.kb, supervisor.cell, supervisor.plan.frame_task.initial,
                                  supervisor.profiles)


def run_until(supervisor, dispatcher, operator, occurrence=1):
    """Execute the plan up to (not including) the occurrence-th step of `operator`; its index."""
    seen = 0
    for index, step in enumerate(supervisor.steps, 1):
        if step.operator == operator:
            seen += 1
            if seen == occurrence:
                return index
        assert dispatcher.execute(step, index).status is StepStatus.DONE
    raise AssertionError(f"no {operator} in the plan")


def world_state(kb):
    return [term_to_text(t) for t in list_items(kb.get_value("b_learn_cell", "world_state"))]


@pytest.mark.parametrize("file,old,new,operator,needle", [
    ("operators.golog", "[feed(Fd, Obj)]) :-", "[feed(feeder_9, Obj)]) :-", "feed_part",
     r"feed\(feeder_9, sp_o1\): unknown resource 'feeder_9'"),
    ("operators.golog", "[feed(Fd, Obj)]) :-", "[load_pallet(Fd, Obj)]) :-", "feed_part",
     r"load_pallet\(feeder_sp, sp_o1\): resource 'feeder_sp' has no operation 'load_pallet'"),
    ("product.golog", "mate_offset: [0, 0, 0, 0]", "mate_offset: [500, 0, 0, 0]", "assemble_component",
     r"transfer\(sony_scara, \[525, 405, 200, 0\]\): target \(525.0, 405.0\) mm is out of the arm's reach"),
])
def test_a_plan_step_the_cell_cannot_execute_is_refused_before_anything_moves(tmp_path, file, old, new, operator,
                                                                             needle):
    entry = copy_example(tmp_path)
    edit(entry.parent / file, old, new)
    supervisor = Supervisor.from_file(entry, 3, monitoring=False)
    before = cell_state(supervisor.cell)
    with pytest.raises(DispatchError, match=needle) as raised:
        supervisor.make_plan()
    assert operator in raised.value.task_operation and raised.value.task_operation in str(raised.value)
    assert cell_state(supervisor.cell) == before


def test_a_step_refused_when_its_turn_comes_leaves_nothing_half_done():
    supervisor, dispatcher = fresh()
    index = run_until(supervisor, dispatcher, "get_tool")
    step = supervisor.steps[index - 1]
    step.elementary = [step.elementary[0], ElementaryOperation("approach", "sony_scara", ((-300, 0, 600, 0),)),
                       *step.elementary[2:]]
    before = (supervisor.kb.snapshot(), cell_state(supervisor.cell))
    with pytest.raises(DispatchError, match="approach.*z = 600.0 mm is outside the vertical stroke") as raised:
        dispatcher.execute(step, index)
    assert raised.value.task_operation == step.name
    assert (supervisor.kb.snapshot(), cell_state(supervisor.cell)) == before


def test_an_object_not_where_the_knowledge_base_says_is_refused_before_the_step():
    supervisor, dispatcher = fresh()
    index = run_until(supervisor, dispatcher, "pick_part_from_feeder")
    part = supervisor.cell.world.parts["sp_o1"]
    part.state, part.place = "free", "table"            # knocked off the feeder, the KB does not know
    before = (supervisor.kb.snapshot(), cell_state(supervisor.cell))
    with pytest.raises(DispatchError, match="'sp_o1' is free at table, not pocket at feeder_sp as the knowledge "
                                            "base says") as raised:
        dispatcher.execute(supervisor.steps[index - 1], index)
    assert raised.value.elementary == "grasp(gp_1, sp_o1)"
    assert (supervisor.kb.snapshot(), cell_state(supervisor.cell)) == before


def test_a_part_gone_from_its_place_is_what_the_grasp_finds_out():
    # nothing tells the supervisor before: the jaws close on nothing, a deviation to diagnose
    supervisor, dispatcher = fresh()
    index = run_until(supervisor, dispatcher, "pick_part_from_feeder")
    supervisor.cell.world.remove_part("sp_o1")
    report = dispatcher.execute(supervisor.steps[index - 1], index)
    assert report.status is StepStatus.DEVIATION
    assert report.deviation.elementary.operation == "grasp"
    assert report.deviation.result.outcome.value == "nothing_grasped"


def test_a_precondition_the_knowledge_base_does_not_hold_is_refused():
    supervisor, dispatcher = fresh()
    step = next(s for s in supervisor.steps if s.operator == "assemble_component")
    with pytest.raises(DispatchError, match="precondition current_tool\\(sony_scara, gp_1\\) does not hold"):
        dispatcher.execute(step, 8)


def test_a_failed_outcome_is_a_deviation_and_the_task_operation_is_not_applied():
    supervisor, dispatcher = fresh()
    index = run_until(supervisor, dispatcher, "get_tool")
    state = world_state(supervisor.kb)
    inject(supervisor.cell, Fault("missing_tool", target="toolp_1"), [], np.random.default_rng(0))
    report = dispatcher.execute(supervisor.steps[index - 1], index)
    assert report.status is StepStatus.DEVIATION
    deviation = report.deviation
    assert deviation.kind is DeviationKind.OUTCOME and str(deviation.elementary) == "attach_tool(sony_scara, gp_1)"
    assert deviation.result.outcome.value == "no_tool" and deviation.observation["tool_id"] is None
    assert [r.operation for r in report.results] == ["transfer", "approach", "attach_tool"]
    kb = supervisor.kb
    # the motions that were done are in the frames; the attach that failed is not; the state is as before
    assert term_to_text(kb.get_value("sony_scara", "current_arm_pos")) == "[-300, 0, 120, 0]"
    assert kb.get_value("sony_scara", "current_tool") == "nil"
    assert world_state(kb) == state


def test_sensors_that_contradict_a_goal_are_a_deviation(monkeypatch):
    supervisor, dispatcher = fresh()
    index = run_until(supervisor, dispatcher, "get_tool")
    state = world_state(supervisor.kb)
    real = supervisor.cell.observe
    monkeypatch.setattr(supervisor.cell, "observe", lambda: {**real(), "tool_id": None})   # a tool sensor fault
    report = dispatcher.execute(supervisor.steps[index - 1], index)
    assert report.status is StepStatus.DEVIATION and report.deviation.kind is DeviationKind.GOALS
    assert report.deviation.contradicted == ["current_tool(sony_scara, gp_1)"]
    verdicts = {g.goal: g.verdict for g in report.goals}
    assert verdicts["toolplace_empty(toolp_1)"] is Verdict.VERIFIED
    assert world_state(supervisor.kb) == state


def test_a_trace_outside_its_envelope_is_a_deviation_the_frames_still_holding_what_the_cell_did():
    supervisor, dispatcher = fresh()
    index = run_until(supervisor, dispatcher, "get_tool")
    narrow = Envelope(5, 0, FEATURE_NAMES)
    narrow.mean_ = narrow.low_ = narrow.high_ = np.zeros(len(FEATURE_NAMES))
    narrow.n_runs_ = 2
    dispatcher.profiles = Profiles({"profile_transfer_bare_empty": narrow}, {"profile_transfer_bare_empty":
                                                                             ("transfer", "bare", "empty")})
    state = world_state(supervisor.kb)
    report = dispatcher.execute(supervisor.steps[index - 1], index)
    assert report.deviation.kind is DeviationKind.ENVELOPE and report.deviation.profile == "profile_transfer_bare_empty"
    assert report.deviation.excursions and "left the nominal band" in report.deviation.reason
    assert len(report.results) == 1 and report.results[0].ok
    # the transfer happened: the frames say where the arm is; the task operation is not applied
    assert term_to_text(supervisor.kb.get_value("sony_scara", "current_arm_pos")) == "[-300, 0, 200, 0]"
    assert world_state(supervisor.kb) == state


def test_an_operation_the_frames_refuse_is_a_deviation_that_leaves_them_as_they_were():
    supervisor, dispatcher = fresh()
    index = run_until(supervisor, dispatcher, "get_tool")
    supervisor.kb.frames.new_value("sony_scara", "current_tool", "gp_2")    # the frames believe another tool
    report = dispatcher.execute(supervisor.steps[index - 1], index)
    assert report.deviation.kind is DeviationKind.FRAMES
    assert "attach_tool(sony_scara, gp_1): the cell did it, but the knowledge base's op_implementation refuses it" \
        in report.deviation.reason
    assert supervisor.kb.get_value("sony_scara", "current_tool") == "gp_2"
    assert supervisor.cell.world.tool.name == "gp_1"


def test_a_gripper_that_will_not_be_on_the_flange_is_refused():
    supervisor, dispatcher = fresh()
    index = run_until(supervisor, dispatcher, "pick_part_from_feeder")
    step = supervisor.steps[index - 1]
    step.elementary = [ElementaryOperation("grasp", "gp_2", ("sp_o1",)) if op.operation == "grasp" else op
                       for op in step.elementary]
    with pytest.raises(DispatchError, match="gripper 'gp_2' will not be on the flange \\(it will carry gp_1\\)"):
        dispatcher.execute(step, index)


def test_an_operation_the_cell_refuses_when_its_turn_comes_is_a_deviation():
    supervisor, dispatcher = fresh()
    index = run_until(supervisor, dispatcher, "store_tool")
    step = supervisor.steps[index - 1]
    high = tuple(v + 10 if i == 2 else v for i, v in enumerate(step.elementary[1].arguments[0]))
    step.elementary = [step.elementary[0], ElementaryOperation("approach", "sony_scara", (high,)), *step.elementary[2:]]
    state = world_state(supervisor.kb)
    report = dispatcher.execute(step, index)
    assert report.deviation.kind is DeviationKind.REFUSED
    assert report.deviation.reason == "detach_tool(sony_scara, gp_1): detach_tool: the tool is 10 mm above 'toolp_1'"
    assert [r.operation for r in report.results] == ["transfer", "approach"]
    assert world_state(supervisor.kb) == state and supervisor.kb.get_value("sony_scara", "current_tool") == "gp_1"


def test_an_object_the_knowledge_base_does_not_know_is_refused_before_the_step():
    supervisor, dispatcher = fresh()
    index = run_until(supervisor, dispatcher, "feed_part")
    supervisor.cell.stage(feed=(("feeder_cb", "sp_o1"),), settle=0)      # something called sp_o1 is in the cell
    with pytest.raises(DispatchError, match="'sp_o1' is pocket at feeder_cb in the cell, but the knowledge base "
                                            "does not know it"):
        dispatcher.execute(supervisor.steps[index - 1], index)


@pytest.mark.slow
def test_a_component_mated_in_the_air_stops_the_run(tmp_path):
    entry = copy_example(tmp_path)
    edit(entry.parent / "product.golog", "mate_offset: [0, 0, 10, 0]", "mate_offset: [0, 0, 25, 0]")   # cranf_cb1
    report = Supervisor.from_file(entry, 3).run()
    assert not report.completed and report.final is None
    deviation = report.deviation
    assert "cranf_cb1" in report.steps[-1].text and deviation.kind is DeviationKind.OUTCOME
    assert deviation.result.outcome.value == "not_seated"
