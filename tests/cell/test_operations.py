import math

import numpy as np
import pytest

from cell import OperationalServer, OperationError, Pose, WorkspaceError
from cell.monitor import ConditionError, compile_condition
from cell.operation import OPERATIONS, ElementaryOperation, Outcome

from .conftest import staged

MM = 1000


def state(s):
    w = s.world
    return (round(w.t, 9), w.pose(), w.tool.name if w.tool else None, w.held.name if w.held else None,
            s.monitor.count, sorted((n, p.position, p.state) for n, p in w.parts.items()), w.pallet,
            dict(w.fixture_product), dict(w.feeder_stock))


def at(x, y, z, roll=0):
    """A position in the knowledge base's terms: mm and degrees."""
    return (round(x * MM, 3), round(y * MM, 3), round(z * MM, 3), roll)


def station_visit(s, target, action):
    """transfer above, approach, act, depart: the expansion of a pick or a tool exchange."""
    above = (target[0], target[1], s.layout.robot.safe_z * MM, target[3])
    return [s.execute(s.robot, "transfer", above), s.execute(s.robot, "approach", target), action(),
            s.execute(s.robot, "depart", above)]


def grasp_at(s, part_type, xy, bottom):
    return at(xy[0], xy[1], bottom + s.layout.part_types[part_type].grasp_height)


def tool_place(s, place, tool, attach):
    r = s.layout.resources[place]
    return at(*r.center, r.height + (s.layout.tools[tool].tcp if attach else 0.0))


@pytest.fixture(scope="module")
def assembled():
    """Get gp_1, put the side plate in the fixture, change to gp_3 and insert a peg into it,
    with the positions worked out here from the layout."""
    s = staged(seed=3)
    lay = s.layout
    fix, feeder = lay.resources["fix_1"], lay.resources["feeder_sp"]
    hole = lay.part_types["side_plate"].holes["peg_1"]
    peg_xy = lay.slot_xy("pal_2", "peg_o1")
    pallet_top = lay.resources["pal_sys"].height + lay.pallets["pal_2"].height
    log = []
    log += station_visit(s, tool_place(s, "toolp_1", "gp_1", True), lambda: s.execute(s.robot, "attach_tool", "gp_1"))
    log += station_visit(s, grasp_at(s, "side_plate", feeder.center, feeder.height),
                         lambda: s.execute("gp_1", "grasp", "sp_o1"))
    mate = grasp_at(s, "side_plate", fix.center, fix.height)
    above = mate[:2] + (lay.robot.safe_z * MM, 0)
    log += [s.execute(s.robot, "transfer", above), s.execute(s.robot, "insert", mate),
            s.execute("gp_1", "ungrasp", "sp_o1"), s.execute(s.robot, "depart", above)]
    log += station_visit(s, tool_place(s, "toolp_1", "gp_1", False), lambda: s.execute(s.robot, "detach_tool", "gp_1"))
    log += station_visit(s, tool_place(s, "toolp_3", "gp_3", True), lambda: s.execute(s.robot, "attach_tool", "gp_3"))
    log += station_visit(s, grasp_at(s, "spacer_peg", peg_xy, pallet_top), lambda: s.execute("gp_3", "grasp", "peg_o1"))
    mate = grasp_at(s, "spacer_peg", (fix.center[0] + hole.x, fix.center[1] + hole.y), fix.height)
    above = mate[:2] + (lay.robot.safe_z * MM, 0)
    log += [s.execute(s.robot, "transfer", above), s.execute(s.robot, "insert", mate),
            s.execute("gp_3", "ungrasp", "peg_o1"), s.execute(s.robot, "depart", above)]
    return s, log


def test_nominal_sequence_succeeds_and_parts_end_where_they_should(assembled):
    s, log = assembled
    assert all(r.ok for r in log), [(r.operation, r.reason) for r in log if not r.ok]
    assert [r.outcome for r in log if r.operation in ("insert", "grasp")] == \
           [Outcome.HOLDING, Outcome.SEATED, Outcome.HOLDING, Outcome.SEATED]
    w = s.world
    plate, peg = w.parts["sp_o1"], w.parts["peg_o1"]
    fix = s.layout.resources["fix_1"]
    assert math.dist(plate.position, fix.center) < 0.001
    assert plate.entity.zlo == pytest.approx(fix.height, abs=1e-4)
    hole = plate.body.local_to_world((plate.type.holes["peg_1"].x, plate.type.holes["peg_1"].y))
    assert math.dist(peg.position, (hole.x, hole.y)) < 0.0003      # within the clearance
    assert plate.state == peg.state == "mated" and plate.place == "fix_1"
    assert peg.entity.zlo == pytest.approx(fix.height, abs=5e-4)   # through the plate's hole to the fixture
    assert w.tool.name == "gp_3" and w.tool_at["toolp_1"] == "gp_1" and w.tool_at["toolp_3"] is None
    assert w.overlaps() == [] and w.off_table() == []


def test_sensors_report_the_sequence(assembled):
    s, log = assembled
    grasp = next(r for r in log if r.operation == "grasp")
    assert grasp.outcome is Outcome.HOLDING and grasp.sensors["jaw"] == 80.0 and grasp.sensors["held"] == "sp_o1"
    attach = [r for r in log if r.operation == "attach_tool"]
    assert [r.sensors["tool_id"] for r in attach] == ["gp_1", "gp_3"]
    assert s.monitor.query("presence:fix_1") is True
    assert s.monitor.query("presence:feeder_sp") is False
    assert s.monitor.query("presence:toolp_1") is True and s.monitor.query("presence:toolp_3") is False
    assert all(len(r.event_trace()) == 15 for r in log)      # every operation lasts at least one trace


def test_the_gripper_load_tracks_tool_and_part_weight():
    s = staged(seed=2)
    s.stage(tool="gp_1")
    empty = s.sensor.to_si(np.median(s.dwell(20).trace, axis=0))
    assert empty[2] == pytest.approx((s.layout.robot.flange_mass + s.layout.tools["gp_1"].mass) * 9.81, abs=0.6)
    s.stage(hold="sp_o1")
    s.depart()
    counts = np.median(s.dwell(20).trace, axis=0)
    loaded = s.sensor.to_si(counts)
    weight = s.layout.part_types["side_plate"].mass * 9.81
    assert loaded[2] - empty[2] == pytest.approx(weight, abs=0.5)
    # the sensor was zeroed as the jaws closed on the part (the real lp4 reads 6 to 23 counts)
    assert counts[2] * s.layout.sensor.force_resolution == pytest.approx(weight, abs=1.0)


def plate_in_fixture(seed):
    s = staged(seed=seed)
    fix = s.layout.resources["fix_1"]
    s.stage(tool="gp_1", hold="sp_o1")
    s.depart()
    s.transfer(at(*fix.center, s.layout.robot.safe_z))
    assert s.insert(grasp_at(s, "side_plate", fix.center, fix.height)).ok
    s.ungrasp("sp_o1")
    s.depart()
    s.approach("toolp_1")
    s.detach_tool("gp_1")
    s.depart()
    s.stage(tool="gp_3", hold="peg_o2")
    s.depart()
    return s


def hole_position(s, part, hole, held_type, bottom):
    p = s.world.parts[part]
    h = p.type.holes[hole] if hole else None
    xy = p.body.local_to_world((h.x, h.y)) if h else p.body.position
    return grasp_at(s, held_type, (xy.x, xy.y), bottom)


@pytest.mark.parametrize("oversize,seated", [(0.0, True), (0.001, False)])
def test_a_defective_peg_jams_in_the_hole(oversize, seated):
    s = plate_in_fixture(4)
    s.world.held.oversize = oversize
    fix = s.layout.resources["fix_1"]
    target = hole_position(s, "sp_o1", "peg_2", "spacer_peg", fix.height)
    s.transfer(target[:2] + (200, 0))
    r = s.insert(target)
    plate_top = s.world.parts["sp_o1"].entity.zhi
    if seated:
        assert r.ok and r.outcome is Outcome.SEATED
        assert s.world.held.entity.zlo == pytest.approx(fix.height, abs=5e-4)
    else:
        assert r.outcome is Outcome.GUARD and r.reason.startswith("condition: ")
        assert np.median(r.event_trace()[:, 2]) < np.median(r.trace[:3, 2]) - 100   # pressing, not seated
        assert s.world.held.entity.zlo > plate_top - 0.003
        assert s.ungrasp("peg_o2").ok and s.world.parts["peg_o2"].state != "mated"   # not seated: not mated


def test_a_part_that_misses_its_hole_lands_on_the_plate_and_stops():
    s = plate_in_fixture(5)
    fix = s.layout.resources["fix_1"]
    target = list(hole_position(s, "sp_o1", "peg_2", "spacer_peg", fix.height))
    target[0] += 4.0      # 4 mm off: outside the clearance and the chamfer
    s.transfer(tuple(target[:2]) + (200, 0))
    r = s.insert(tuple(target))
    assert r.outcome is Outcome.GUARD
    # on the plate: the stop brakes the arm along its path (cell.calibration stop_time), so it
    # presses on into the stiff penalty contact by up to the force limit over its stiffness (1.8 mm)
    assert s.world.held.entity.zlo == pytest.approx(s.world.parts["sp_o1"].entity.zhi, abs=2e-3)


def test_an_operation_the_cell_cannot_execute_is_refused_and_nothing_changes():
    s = staged(seed=5)
    before = state(s)
    for op, needle in [
            (ElementaryOperation("feed", "fix_1", ("x",)), "'fix_1' has no operation 'feed'"),
            (ElementaryOperation("grasp", "feeder_sp", ("sp_o1",)), "'feeder_sp' has no operation 'grasp'"),
            (ElementaryOperation("approach", "robot_9", ((0, 0, 0, 0),)), "unknown resource 'robot_9'"),
            (ElementaryOperation("grasp", "gp_2", ("cb_o1",)), "gripper 'gp_2' is not attached"),
            (ElementaryOperation("approach", "sony_scara", ("fix_1",)), "'fix_1' is not a position"),
            (ElementaryOperation("approach", "sony_scara", ()), "takes 1 argument"),
            (ElementaryOperation("attach_tool", "sony_scara", ("gp_9",)), "'gp_9' is not a tool"),
            (ElementaryOperation("load_pallet", "pal_sys", ("pal_9",)), "'pal_9' is not a pallet of pal_sys"),
            (ElementaryOperation("attach_tool", "sony_scara", ("gp_1",)), "not at a tool place"),
            (ElementaryOperation("feed", "feeder_sp", ("peg_o1",)), "already something called 'peg_o1'"),
            (ElementaryOperation("unload_pallet", "pal_sys", ("pal_1",)), "pal_sys holds pal_2")]:
        with pytest.raises(OperationError, match=needle):
            s.run(op)
    with pytest.raises(WorkspaceError, match="approach.*out of the arm's reach"):
        s.run(ElementaryOperation("approach", "sony_scara", ((900, 0, 100, 0),)))
    assert state(s) == before


def test_every_operation_of_the_vocabulary_has_an_implementation():
    s = OperationalServer(seed=0)
    for kind, operations in OPERATIONS.items():
        for name in operations:
            assert callable(getattr(s, name)), (kind, name)


@pytest.mark.parametrize("target", [{"x": 900, "y": 0, "z": 100}, {"x": 20, "y": 10, "z": 100},
                                    {"x": 200, "y": 200, "z": 900}])
def test_a_target_out_of_the_workspace_is_refused_naming_it(target):
    s = staged(seed=6)
    before = state(s)
    with pytest.raises(WorkspaceError, match="approach target"):
        s.approach(target)
    assert state(s) == before


def test_grasp_and_ungrasp_check_the_named_object():
    s = staged(seed=7)
    s.stage(tool="gp_3")
    s.transfer("pal_2/peg_o1")
    s.approach("peg_o1")
    r = s.grasp("peg_o2")
    assert r.outcome is Outcome.WRONG_OBJECT and s.world.held.name == "peg_o1" and not r.ok
    r = s.ungrasp("peg_o2")
    assert r.outcome is Outcome.WRONG_OBJECT and s.world.held.name == "peg_o1"    # not let go
    assert s.ungrasp("peg_o1").outcome is Outcome.RELEASED and s.world.parts["peg_o1"].state == "pocket"
    assert s.ungrasp("peg_o1").outcome is Outcome.NOT_HOLDING
    s.depart()
    assert s.grasp("peg_o1").outcome is Outcome.NOTHING_GRASPED
    with pytest.raises(OperationError, match="no gripper attached"):
        OperationalServer(seed=1).grasp("peg_o1")


def test_feeders_present_named_parts_until_the_stock_runs_out():
    s = OperationalServer(seed=8)
    assert s.feed("feeder_cb", "cb_o1").outcome is Outcome.PRESENTED
    assert s.monitor.query("presence:feeder_cb") is True and "cb_o1" in s.world.parts
    assert s.feed("feeder_cb", "cb_o2").outcome is Outcome.OCCUPIED
    s.world.remove_part("cb_o1")
    assert s.feed("feeder_cb", "cb_o2").ok
    s.world.remove_part("cb_o2")
    assert s.feed("feeder_cb", "cb_o3").outcome is Outcome.STOCK_EMPTY      # two in stock
    assert "cb_o3" not in s.world.parts


def test_the_pallet_system_brings_one_pallet_at_a_time_with_its_parts():
    s = OperationalServer(seed=9)
    r = s.execute("pal_sys", "load_pallet", "pal_1")
    assert r.outcome is Outcome.PALLET_IN and s.world.pallet == "pal_1" and r.sensors["pallet:pal_sys"] == "pal_1"
    assert {"sft_o1", "lv_o1"} == set(s.world.parts)
    assert s.load_pallet("pal_sys", "pal_2").outcome is Outcome.OCCUPIED
    s.world.remove_part("lv_o1")          # taken by the robot, say
    assert s.unload_pallet("pal_sys", "pal_1").outcome is Outcome.PALLET_OUT and not s.world.parts
    s.load_pallet("pal_sys", "pal_2")
    assert "peg_o1" in s.world.parts
    s.unload_pallet("pal_sys", "pal_2")
    s.load_pallet("pal_sys", "pal_1")
    assert set(s.world.parts) == {"sft_o1"}         # what left with the pallet comes back with it


def test_the_fixture_is_configured_for_a_product():
    s = OperationalServer(seed=9)
    r = s.execute("fix_1", "configure_fixture", "cranfield_benchmark")
    assert r.outcome is Outcome.CONFIGURED and s.observe()["fixture:fix_1"] == "cranfield_benchmark"


def test_monitor_ring_buffer_and_traces():
    s = OperationalServer(seed=10)
    for _ in range(s.monitor.capacity + 20):
        s.monitor.sample()
    n = s.monitor.count
    assert s.monitor.trace(n - 16).shape == (15, 6)
    with pytest.raises(IndexError, match="not in the buffer"):
        s.monitor.window(0, 10)


@pytest.mark.parametrize("spec,needle", [({"sensor": "Fq", "op": ">", "value": 1}, "unknown sensor 'Fq'"),
                                         ({"sensor": "Fz", "op": "=>", "value": 1}, "unknown operator '=>'"),
                                         ({"sensor": "Fz", "op": ">"}, "lacks 'value'"),
                                         ("Fz > 3", "is not an object")])
def test_bad_conditions_name_the_problem(spec, needle):
    with pytest.raises(ConditionError, match=needle):
        compile_condition(spec)


def test_conditions_evaluate_like_python():
    from hypothesis import given
    from hypothesis import strategies as st

    class Fake:
        def __init__(self, last, base):
            self.last, self.base = last, base

    ops = {">": lambda a, b: a > b, "<=": lambda a, b: a <= b, "==": lambda a, b: a == b}

    @given(st.lists(st.integers(-500, 500), min_size=6, max_size=6),
           st.lists(st.integers(-500, 500), min_size=6, max_size=6),
           st.sampled_from(sorted(ops)), st.integers(-600, 600))
    def check(last, base, op, value):
        m = Fake(last, base)
        assert compile_condition({"sensor": "Fz", "op": op, "value": value})(m) == ops[op](last[2], value)
        d = math.hypot(last[0] - base[0], last[1] - base[1])
        assert compile_condition({"sensor": "dFxy", "op": op, "value": value})(m) == ops[op](d, value)
        both = compile_condition({"all": [{"sensor": "Tx", "op": op, "value": value},
                                          {"sensor": "dTz", "op": ">", "value": 0}]})
        assert both(m) == (ops[op](last[3], value) and last[5] - base[5] > 0)

    check()


def test_guard_conditions_stop_a_move_on_a_sensor_condition():
    s = staged(seed=11)
    s.stage(tool="gp_1")
    r = s.approach("feeder_sp", guard={"sensor": "presence:feeder_sp", "op": "==", "value": True})
    assert r.outcome is Outcome.GUARD and r.reason == "condition: presence:feeder_sp == True"
    assert len(r.event_trace()) == 15


def test_a_move_times_out():
    s = staged(seed=12)
    s.stage(tool="gp_1")
    r = s.approach("fix_1", timeout=0.2)
    assert r.outcome is Outcome.TIMEOUT and r.status == "stopped"


def test_a_transfer_moves_in_joint_space_through_the_front_of_the_cell():
    """From the magazine to the cross bar feeder the straight line passes within 50 mm of the
    base, where the arm cannot go; the joint-space transfer gets there."""
    s = OperationalServer(seed=1)
    s.stage(pose=Pose(-0.3, 0.0, 0.2))
    r = s.transfer((370, 60, 200, 0))
    assert r.ok and math.dist((r.pose.x, r.pose.y), (0.37, 0.06)) < 5e-4
    assert all(math.hypot(p.x, p.y) > 0.06 for p in s.path("transfer", (-300, 0, 200, 0)))


def pin_over_peg():
    """A pin in gp_3's jaws above a peg that stands alone on the table: (the cell, the peg's type,
    its top, the pin's target in the peg's axial hole)."""
    s = staged(seed=13)
    peg = s.layout.part_types["spacer_peg"]
    s.world.add_part("peg_t", peg, (0.05, 0.30), 0.0, state="pocket", place="table")
    s.stage(tool="gp_3", hold="p_o1")
    s.depart()
    top = s.world.parts["peg_t"].entity.zhi
    return s, peg, top, hole_position(s, "peg_t", None, "lock_pin", top - peg.axial_hole_depth)


@pytest.mark.parametrize("oversize,seated", [(0.0, True), (0.0006, False)])
def test_a_locking_pin_goes_into_the_hole_of_a_peg(oversize, seated):
    s, peg, top, target = pin_over_peg()
    s.world.held.oversize = oversize
    s.transfer(target[:2] + (200, 0))
    r = s.insert(target)
    assert r.ok == seated, r.reason
    pin = s.world.held
    if seated:
        assert pin.entity.zlo == pytest.approx(top - 0.008, abs=5e-4)
        s.ungrasp("p_o1")
        assert pin.state == "mated" and pin.place == "peg_t"
    else:
        assert pin.entity.zlo > top - 0.003


def test_a_pin_pushed_past_the_floor_of_its_blind_hole_stops():
    s, peg, top, _ = pin_over_peg()
    target = hole_position(s, "peg_t", None, "lock_pin", top - peg.axial_hole_depth - 0.004)
    s.transfer(target[:2] + (200, 0))
    assert s.insert(target).outcome is Outcome.GUARD
    assert s.world.held.entity.zlo == pytest.approx(top - 0.008, abs=1.5e-3)   # pressed into the floor's contact


def test_the_lever_goes_down_the_shaft_by_the_hole_at_its_end():
    s = staged(seed=14)
    s.stage(pallet="pal_1")
    shaft = s.layout.part_types["shaft"]
    s.world.add_part("sft_t", shaft, (0.10, 0.32), 0.0, state="pocket", place="table")
    s.stage(tool="gp_2", hold="lv_o1")
    s.depart()
    hole = s.layout.part_types["lever"].holes["shaft"]
    target = grasp_at(s, "lever", (0.10 - hole.x, 0.32 - hole.y), 0.0)     # the lever rests on the table
    s.transfer(target[:2] + (200, 0))
    r = s.insert(target)
    assert r.outcome is Outcome.SEATED
    lever = s.world.held
    assert lever.entity.zlo == pytest.approx(0.0, abs=5e-4)
    end = lever.body.local_to_world((hole.x, hole.y))
    assert math.dist((end.x, end.y), (0.10, 0.32)) < 0.0003


def test_detach_checks_the_named_tool_and_the_place():
    s = staged(seed=15)
    s.stage(tool="gp_1")
    s.approach("toolp_1")
    before = state(s)
    with pytest.raises(OperationError, match="detach_tool gp_2: sony_scara carries 'gp_1'"):
        s.detach_tool("gp_2")
    assert state(s) == before
    assert s.detach_tool("gp_1").outcome is Outcome.UNLOCKED and s.world.tool_at["toolp_1"] == "gp_1"
    with pytest.raises(OperationError, match="carries no tool"):
        s.detach_tool("gp_1")


def test_a_fixture_holding_parts_of_another_product_is_not_reconfigured():
    s = plate_in_fixture(16)
    s.world.fixture_product["fix_1"] = "cranfield_benchmark"
    assert s.configure_fixture("fix_1", "cranfield_benchmark").outcome is Outcome.CONFIGURED
    r = s.configure_fixture("fix_1", "another_product")
    assert r.outcome is Outcome.OCCUPIED and s.observe()["fixture:fix_1"] == "cranfield_benchmark"


def test_an_insertion_that_ends_in_the_air_is_not_seated_and_the_part_is_not_mated():
    s = plate_in_fixture(17)
    fix = s.layout.resources["fix_1"]
    target = list(hole_position(s, "sp_o1", "peg_2", "spacer_peg", fix.height))
    target[2] += 30.0      # 30 mm above where the peg would rest
    s.transfer(tuple(target[:2]) + (200, 0))
    r = s.insert(tuple(target))
    assert r.outcome is Outcome.NOT_SEATED and not r.ok and "nothing holds the part" in r.reason
    s.ungrasp("peg_o2")
    assert s.world.parts["peg_o2"].state != "mated"
