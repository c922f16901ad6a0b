import numpy as np
import pytest

from cell import Pose
from cell.faults import Fault, FaultError, inject
from cell.operation import Outcome

from .conftest import staged


def carrying(seed, part="sp_o1", tool="gp_1"):
    s = staged(seed=seed)
    s.stage(tool=tool, hold=part)
    s.depart(height=0.08)
    return s


def deviation(trace, base, cols):
    return np.linalg.norm(trace[:, cols] - base[cols], axis=1)


def run_transfer(fault, seed=1, guard=None):
    s = carrying(seed)
    goals = s.path("transfer", "fix_1")
    inject(s, fault, goals, np.random.default_rng(seed))
    base = np.median(s.dwell(5).trace, axis=0)
    r = s.transfer("fix_1", guard=guard)
    return s, r, base


@pytest.mark.parametrize("side", ["back", "left", "right"])
def test_a_collision_is_a_spike_that_decays(side):
    s, r, base = run_transfer(Fault("collision", 0.9, side=side, where="tool", moving=True, at=0.5))
    assert r.status == "stopped"
    dev = deviation(r.event_trace(), base, [0, 1])
    assert dev[:6].max() > 60                      # counts: well above the noise
    assert dev[-4:].mean() < 0.4 * dev[:6].max()   # and it dies away
    assert s.world.overlaps() == [] and s.world.off_table() == []


def test_an_obstruction_is_a_sustained_rise():
    s = carrying(2)
    goals = s.path("approach", "fix_1")
    inject(s, Fault("obstruction", 0.9), goals, np.random.default_rng(2))
    base = np.median(s.dwell(5).trace, axis=0)
    r = s.approach("fix_1")
    assert r.status == "stopped" and "dFz" in r.reason
    dev = np.abs(r.event_trace()[:, 2] - base[2])
    assert dev.min() > 0.6 * dev.max() and dev.mean() > 50   # stays up while the arm presses
    assert s.world.held is not None


def test_a_slip_is_a_drop_in_the_gripper_load():
    s, r, base = run_transfer(Fault("slip", 1.0, at=0.3), seed=3,
                              guard={"sensor": "dFz", "op": "<", "value": -9})
    weight = s.layout.part_types["side_plate"].mass * 9.81 / s.layout.sensor.force_resolution
    assert r.status == "stopped" and r.reason == "condition: dFz < -9"
    after = s.dwell(15).trace
    assert base[2] - np.median(after[:, 2]) > 0.7 * weight
    assert s.world.held is None and s.world.parts["sp_o1"].state == "fallen"


def test_a_weak_slip_only_moves_the_part_in_the_jaws():
    s, r, base = run_transfer(Fault("slip", 0.35, at=0.3), seed=3)
    assert s.world.held is not None


def test_a_person_bumping_the_arm_disturbs_the_wrist_and_fades():
    s = carrying(4)
    goals = s.path("transfer", "fix_1")
    inject(s, Fault("bump", 1.0, at=0.4), goals, np.random.default_rng(4))
    base = np.median(s.dwell(5).trace, axis=0)
    r = s.transfer("fix_1")
    dev = deviation(r.trace, base, [0, 1])
    assert dev.max() > 50
    later = deviation(s.dwell(25).trace, base, [0, 1])
    assert later[-5:].max() < 0.3 * dev.max()


def test_collisions_and_obstructions_differ_in_kind():
    """Across magnitudes: late/peak force stays low for collisions, high for obstructions."""
    ratios = {"collision": [], "obstruction": []}
    for i, m in enumerate([0.6, 0.8, 1.0]):
        s, r, base = run_transfer(Fault("collision", m, side="left", where="part", moving=True), seed=10 + i)
        dev = deviation(r.event_trace(), base, [0, 1, 2])
        ratios["collision"].append(dev[-4:].mean() / dev.max())
        s = carrying(20 + i)
        inject(s, Fault("obstruction", m), s.path("approach", "fix_1"), np.random.default_rng(i))
        base = np.median(s.dwell(5).trace, axis=0)
        r = s.approach("fix_1")
        dev = deviation(r.event_trace(), base, [0, 1, 2])
        ratios["obstruction"].append(dev[-4:].mean() / dev.max())
    assert max(ratios["collision"]) < min(ratios["obstruction"])


@pytest.mark.parametrize("magnitude,obstructed", [(1.0, True), (0.0, False)])
def test_a_misplaced_part_is_met_by_a_finger_only_when_far_off(magnitude, obstructed):
    s = staged(seed=5)
    s.stage(tool="gp_1", pose=Pose(0.33, 0.26, 0.09, 0.0))
    goals = s.path("approach", "sp_o1")
    fault = Fault("misplaced_part", magnitude, target="sp_o1", direction=np.pi / 2)   # across the jaws
    inject(s, fault, goals, np.random.default_rng(1))
    r = s.approach(goals[-1])
    assert (r.status == "stopped") == obstructed
    if not obstructed:
        assert s.grasp("sp_o1").outcome is Outcome.HOLDING


def test_a_missing_part_leaves_the_jaws_closed_on_nothing():
    s = staged(seed=6)
    s.stage(tool="gp_1")
    goal = s.location("feeder_sp")
    inject(s, Fault("missing_part", target="feeder_sp"), [goal], np.random.default_rng(0))
    assert s.monitor.query("presence:feeder_sp") is False
    s.approach(goal)
    g = s.grasp()
    assert g.status == "stopped" and g.outcome is Outcome.NOTHING_GRASPED
    assert g.sensors["jaw"] == pytest.approx(s.layout.tools["gp_1"].jaw[0] * 1000)


def test_a_wrong_tool_is_seen_by_the_tool_identity_sensor():
    s = staged(seed=7)
    inject(s, Fault("wrong_tool", target="toolp_1"), [], np.random.default_rng(0))
    s.approach("toolp_1")
    r = s.attach_tool("gp_1")
    assert r.outcome is Outcome.WRONG_TOOL and s.world.tool is None     # the named tool is checked
    r = s.attach_tool()
    assert r.ok and r.sensors["tool_id"] != "gp_1"


def test_a_missing_tool_is_reported_by_attach():
    s = staged(seed=8)
    inject(s, Fault("missing_tool", target="toolp_2"), [], np.random.default_rng(0))
    assert s.monitor.query("presence:toolp_2") is False
    s.approach("toolp_2")
    r = s.attach_tool()
    assert r.status == "stopped" and r.outcome is Outcome.NO_TOOL and s.world.tool is None


def test_a_jammed_feeder_presents_nothing():
    s = staged(seed=9)
    s.world.remove_part("cb_o1")
    inject(s, Fault("feeder_jam", target="feeder_cb"), [], np.random.default_rng(0))
    assert s.feed("feeder_cb", "cb_o2").outcome is Outcome.JAMMED


@pytest.mark.parametrize("kwargs,needle", [({"kind": "meteor"}, "unknown fault kind 'meteor'"),
                                           ({"kind": "collision", "magnitude": 2}, "outside"),
                                           ({"kind": "collision", "side": "up"}, "side 'up'")])
def test_bad_faults_are_refused(kwargs, needle):
    with pytest.raises(FaultError, match=needle):
        Fault(**kwargs)
