import math

import numpy as np
import pytest

from cell import OperationalServer, OperationError, WorkspaceError
from cell.monitor import ConditionError, compile_condition


def state(s):
    w = s.world
    return (round(w.t, 9), w.pose(), w.tool.name if w.tool else None, w.held.name if w.held else None,
            s.monitor.count, sorted((n, p.position) for n, p in w.parts.items()))


@pytest.fixture(scope="module")
def assembled():
    """Get gp_1, put the side plate in the fixture, change to gp_3 and insert a peg into it."""
    s = OperationalServer(seed=3)
    log = []
    for resource, op, args in [
            ("sony_scara", "approach", {"target": "toolp_1"}), ("sony_scara", "attach_tool", {}),
            ("sony_scara", "depart", {}), ("sony_scara", "approach", {"target": "feeder_sp"}),
            ("gp_1", "grasp", {}), ("sony_scara", "depart", {}), ("sony_scara", "transfer", {"target": "fix_1"}),
            ("sony_scara", "approach", {"target": "fix_1"}), ("gp_1", "ungrasp", {}), ("sony_scara", "depart", {}),
            ("sony_scara", "approach", {"target": "toolp_1"}), ("sony_scara", "detach_tool", {}),
            ("sony_scara", "depart", {}), ("sony_scara", "approach", {"target": "toolp_3"}),
            ("sony_scara", "attach_tool", {}), ("sony_scara", "depart", {}),
            ("sony_scara", "approach", {"target": "peg_o1"}), ("gp_3", "grasp", {}), ("sony_scara", "depart", {}),
            ("sony_scara", "transfer", {"target": "sp_o1/peg_1"}), ("sony_scara", "approach", {"target": "sp_o1/peg_1"}),
            ("sony_scara", "insert", {"target": "sp_o1/peg_1"}), ("gp_3", "ungrasp", {}), ("sony_scara", "depart", {})]:
        log.append(s.execute(resource, op, **args))
    return s, log


def test_nominal_sequence_succeeds_and_parts_end_where_they_should(assembled):
    s, log = assembled
    assert [r.status for r in log] == ["done"] * len(log), [(r.operation, r.reason) for r in log]
    w = s.world
    plate, peg = w.parts["sp_o1"], w.parts["peg_o1"]
    fix = s.layout.resources["fix_1"]
    assert math.dist(plate.position, fix.center) < 0.001
    assert plate.entity.zlo == pytest.approx(fix.height, abs=1e-4)
    hole = plate.body.local_to_world(plate.type.holes["peg_1"])
    assert math.dist(peg.position, (hole.x, hole.y)) < 0.0003      # within the clearance
    assert peg.state == "inserted" and peg.place == "sp_o1"
    assert peg.entity.zlo == pytest.approx(plate.entity.zhi - 0.010, abs=5e-4)
    assert w.tool.name == "gp_3" and w.tool_at["toolp_1"] == "gp_1" and w.tool_at["toolp_3"] is None
    assert w.overlaps() == [] and w.off_table() == []


def test_sensors_report_the_sequence(assembled):
    s, log = assembled
    grasp = next(r for r in log if r.operation == "grasp")
    assert grasp.reason == "holding" and grasp.sensors["jaw"] == 50.0
    attach = [r for r in log if r.operation == "attach_tool"]
    assert [r.sensors["tool_id"] for r in attach] == ["gp_1", "gp_3"]
    assert s.monitor.query("presence:fix_1") is True
    assert s.monitor.query("presence:feeder_sp") is False
    assert s.monitor.query("presence:toolp_1") is True and s.monitor.query("presence:toolp_3") is False


def test_the_gripper_load_tracks_tool_and_part_weight():
    s = OperationalServer(seed=2)
    s.stage(tool="gp_1")
    empty = s.sensor.to_si(np.median(s.dwell(20).trace, axis=0))
    assert empty[2] == pytest.approx((s.layout.robot.flange_mass + s.layout.tools["gp_1"].mass) * 9.81, abs=0.6)
    s.stage(hold="sp_o1")
    s.depart()
    loaded = s.sensor.to_si(np.median(s.dwell(20).trace, axis=0))
    assert loaded[2] - empty[2] == pytest.approx(s.layout.part_types["side_plate"].mass * 9.81, abs=0.5)


def plate_in_fixture(seed):
    s = OperationalServer(seed=seed)
    s.stage(tool="gp_1", hold="sp_o1")
    s.depart()
    s.transfer("fix_1")
    s.approach("fix_1")
    s.ungrasp()
    s.depart()
    s.approach("toolp_1")
    s.detach_tool()
    s.depart()
    s.stage(tool="gp_3", hold="peg_o2")
    s.depart()
    return s


@pytest.mark.parametrize("oversize,seated", [(0.0, True), (0.001, False)])
def test_a_defective_peg_jams_in_the_hole(oversize, seated):
    s = plate_in_fixture(4)
    s.world.held.oversize = oversize
    s.transfer("sp_o1/peg_2")
    s.approach("sp_o1/peg_2")
    r = s.insert("sp_o1/peg_2")
    plate_top = s.world.parts["sp_o1"].entity.zhi
    if seated:
        assert r.ok and r.reason == "seated"
        assert s.world.held.entity.zlo == pytest.approx(plate_top - 0.010, abs=5e-4)
    else:
        assert r.status == "stopped" and r.reason.startswith("condition: ")
        assert np.median(r.event_trace()[:, 2]) < np.median(r.trace[:3, 2]) - 100   # pressing, not seated
        assert s.world.held.entity.zlo > plate_top - 0.003


def test_an_operation_the_resource_lacks_is_refused_and_nothing_changes():
    s = OperationalServer(seed=5)
    before = state(s)
    with pytest.raises(OperationError, match="'fix_1' has no operation 'feed'"):
        s.execute("fix_1", "feed")
    with pytest.raises(OperationError, match="'feeder_sp' has no operation 'grasp'"):
        s.execute("feeder_sp", "grasp")
    with pytest.raises(OperationError, match="unknown resource 'robot_9'"):
        s.execute("robot_9", "approach", target="fix_1")
    with pytest.raises(OperationError, match="gripper 'gp_2' is not attached"):
        s.execute("gp_2", "grasp")
    with pytest.raises(OperationError, match="not at a tool place"):
        s.execute("sony_scara", "attach_tool")
    with pytest.raises(OperationError, match="unknown location 'nowhere'"):
        s.execute("sony_scara", "approach", target="nowhere")
    assert state(s) == before


@pytest.mark.parametrize("target", [{"x": 900, "y": 0, "z": 100}, {"x": 20, "y": 10, "z": 100},
                                    {"x": 200, "y": 200, "z": 900}])
def test_a_target_out_of_the_workspace_is_refused_naming_it(target):
    s = OperationalServer(seed=6)
    before = state(s)
    with pytest.raises(WorkspaceError, match="approach target"):
        s.approach(target)
    assert state(s) == before


def test_an_insertion_without_a_fit_is_refused():
    s = OperationalServer(seed=7)
    s.stage(tool="gp_2", hold="cb_o1")
    before = state(s)
    with pytest.raises(OperationError, match="cross_bar does not fit into a side_plate"):
        s.insert("sp_o1/peg_1")
    assert state(s) == before


def test_feeders_present_parts_until_the_stock_runs_out():
    s = OperationalServer(seed=8)
    assert s.feed("feeder_sp").reason == "occupied"
    s.world.remove_part("sp_o1")
    assert s.monitor.query("presence:feeder_sp") is False
    r = s.execute("feeder_sp", "feed")
    assert r.ok and s.monitor.query("presence:feeder_sp") is True
    assert "sp_o2" in s.world.parts
    s.world.remove_part("sp_o2")
    s.feed("feeder_sp")
    s.world.remove_part("sp_o3")
    assert s.feed("feeder_sp").reason == "stock_empty"


def test_the_pallet_system_exchanges_pallets_with_their_parts():
    s = OperationalServer(seed=9)
    r = s.execute("pal_sys", "feed", pallet="pal_1")
    assert r.ok and s.world.pallet == "pal_1"
    assert {"sft_o1", "lv_o1"} <= set(s.world.parts) and "peg_o1" not in s.world.parts
    s.feed("pal_sys", pallet="pal_2")
    assert "peg_o1" in s.world.parts and "sft_o1" not in s.world.parts
    with pytest.raises(OperationError, match="no pallet 'pal_9'"):
        s.feed("pal_sys", pallet="pal_9")


def test_monitor_ring_buffer_and_traces():
    s = OperationalServer(seed=10)
    s.monitor.capacity  # default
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
    from hypothesis import given, strategies as st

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
    s = OperationalServer(seed=11)
    s.stage(tool="gp_1")
    r = s.approach("feeder_sp", guard={"sensor": "presence:feeder_sp", "op": "==", "value": True})
    assert r.status == "stopped" and r.reason == "condition: presence:feeder_sp == True"
    assert len(r.event_trace()) == 15


def test_a_move_times_out():
    s = OperationalServer(seed=12)
    s.stage(tool="gp_1")
    r = s.approach("fix_1", timeout=0.2)
    assert r.status == "stopped" and r.reason == "timeout"


@pytest.mark.parametrize("oversize,seated", [(0.0, True), (0.0006, False)])
def test_a_locking_pin_goes_into_the_hole_of_a_peg(oversize, seated):
    s = OperationalServer(seed=13)
    peg = s.layout.part_types["spacer_peg"]
    s.world.add_part("peg_t", peg, (0.05, 0.30), 0.0, state="pocket", place="table")
    s.stage(tool="gp_3", hold="p_o1")
    s.depart()
    s.world.held.oversize = oversize
    s.transfer("peg_t/")
    s.approach("peg_t/")
    r = s.insert("peg_t/")
    assert r.ok == seated, r.reason
    pin = s.world.held
    top = s.world.parts["peg_t"].entity.zhi
    if seated:
        assert pin.entity.zlo == pytest.approx(top - 0.008, abs=5e-4)
        s.ungrasp()
        assert pin.state == "inserted" and pin.place == "peg_t"
    else:
        assert pin.entity.zlo > top - 0.003


def test_the_lever_goes_over_the_shaft():
    s = OperationalServer(seed=14)
    s.feed("pal_sys", pallet="pal_1")
    shaft = s.layout.part_types["shaft"]
    s.world.add_part("sft_t", shaft, (0.10, 0.32), 0.0, state="pocket", place="table")
    s.stage(tool="gp_2", hold="lv_o1")
    s.depart()
    s.transfer("sft_t/")
    s.approach("sft_t/")
    r = s.insert("sft_t/")
    assert r.ok and r.reason == "seated"
    lever = s.world.held
    assert lever.entity.zlo == pytest.approx(s.world.parts["sft_t"].entity.zhi - 0.010, abs=5e-4)
    assert math.dist(lever.position, (0.10, 0.32)) < 0.0003
