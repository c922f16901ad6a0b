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
    # the controller's stop brakes the arm along its path (cell.calibration stop_time): the load
    # builds up after the detection, as in the real UCI obstructions (an impact, then a plateau)
    assert dev[0] < dev[-5:].min() and dev[-5:].min() > 0.6 * dev.max() and dev.mean() > 50
    assert s.world.held is not None


def _obstructed_grasp(seed, yield_load):
    """Approach sp_o1 to grasp it with gp_1 and an obstruction under a finger of the given yield load."""
    s = staged(seed=seed)
    s.stage(tool="gp_1", pose=Pose(-0.05, 0.45, 0.12, 0.0))
    goals = s.path("approach", "sp_o1")
    info = inject(s, Fault("obstruction", 0.9), goals, np.random.default_rng(seed))
    s.world.obstacles[info["object"]].entity.yield_load = yield_load
    base = np.median(s.dwell(5).trace, axis=0)
    return s, s.approach("sp_o1"), base, info["object"]


def test_an_obstruction_under_a_finger_holds_below_its_yield_load_and_is_pushed_aside_above_it():
    held, r_held, base, _ = _obstructed_grasp(3, yield_load=None)
    assert r_held.status == "stopped" and "dFz" in r_held.reason
    sustained = np.abs(r_held.event_trace()[:, 2] - base[2])
    assert sustained[-5:].min() > 0.6 * sustained.max() > 100        # pressed on to the end of the trace
    s, r, base, name = _obstructed_grasp(3, yield_load=0.5 * sustained.max() * 0.2)   # counts to N
    dev = np.abs(r.event_trace()[:, 2] - base[2])
    assert r.status == "stopped" and dev.max() > 100
    assert not np.allclose(dev, sustained, atol=20)                  # what follows the yield differs
    obstacle = s.world.obstacles[name]                                # pushed aside, still on the table
    assert obstacle.entity.yield_load is None and name not in s.world.z_contacts
    touching = {getattr(h.shape, "entity", None) for h in s.world.space.shape_query(obstacle.shape)}
    assert not any(e is not None and e.kind in ("tool", "finger") for e in touching)
    assert s.world.off_table() == []


def test_an_axis_blocked_at_its_force_limit_stops_pushing_after_the_trip_time():
    """The overload stop: with a servo stiff enough to reach its force limit on an obstruction, the
    axis pushes at its limit for trip_time, then opens its position loop and the load falls away."""
    from cell import calibration
    cal = calibration.load(calibration.PATH).with_values({"servo_kp": 300000.0, "trip_time": 0.04})
    with calibration.using(cal):
        s = carrying(2)
        inject(s, Fault("obstruction", 1.0), s.path("approach", "fix_1"), np.random.default_rng(2))
        base = np.median(s.dwell(5).trace, axis=0)
        r = s.approach("fix_1")
        limit = s.world.layout.robot.z_force_limit / 0.2                # N to counts
        dev = np.abs(r.event_trace()[:, 2] - base[2])
        assert s.world.z_tripped
        assert dev.max() > 0.8 * limit and dev[-3:].max() < 0.1 * dev.max()
        s.depart(height=0.05)                                            # a new motion: the loop is closed again
        assert not s.world.z_tripped and s.world.held is not None


def _obstructed_put_down(seed, **values):
    """Approach fix_1 carrying sp_o1 with an obstruction under the part, under calibration `values`;
    the event trace's deviation from the loads before it (counts) and what the fault drew."""
    from cell import calibration
    with calibration.using(calibration.load(calibration.PATH).with_values(values)):
        s = carrying(seed)
        info = inject(s, Fault("obstruction", 0.9), s.path("approach", "fix_1"), np.random.default_rng(seed))
        base = np.median(s.dwell(5).trace, axis=0)
        r = s.approach("fix_1")
    assert r.status == "stopped"
    return r.event_trace() - base, info


def test_a_tilted_obstruction_gives_under_a_light_load_before_it_bears():
    flat = {"obstruction_give_max": 0.0, "obstruction_offset_max": 0.0, "obstruction_slope_max": 0.0}
    rigid, _ = _obstructed_put_down(8, **flat)
    tilted, info = _obstructed_put_down(8, **{**flat, "obstruction_give_max": 0.012, "obstruction_give_load": 20.0})
    assert info["give_mm"] > 4
    # light first (the guard's 50 counts and a little more: 20 N is 100 counts), then the rigid load
    assert abs(rigid[0, 2]) > 300 and abs(tilted[0, 2]) < 200
    assert abs(tilted[:, 2]).max() > 3 * abs(tilted[0, 2])


def test_an_obstruction_off_the_part_s_centre_gives_a_moment_and_a_tilted_one_a_sideways_push():
    flat = {"obstruction_give_max": 0.0, "obstruction_offset_max": 0.0, "obstruction_slope_max": 0.0}
    centred, _ = _obstructed_put_down(5, **flat)
    off, _ = _obstructed_put_down(5, **{**flat, "obstruction_offset_max": 0.008})
    sloped, _ = _obstructed_put_down(5, **{**flat, "obstruction_slope_max": 0.2})
    newtons, newton_metres = 0.2, 0.008                   # one count (the knowledge base's ft_wrist)

    def late(dev, cols, scale):
        return float(np.linalg.norm(dev[-5:, cols].mean(0)) * scale)
    load = late(centred, [2], newtons)
    assert load > 50
    assert late(centred, [3, 4], newton_metres) < 0.001 * load        # under the centre: no moment
    assert 0.0005 * load < late(off, [3, 4], newton_metres) < 0.009 * load   # within 8 mm of it
    assert late(centred, [0, 1], newtons) < 0.01 * load
    assert 0.01 * load < late(sloped, [0, 1], newtons) < 0.25 * load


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


def test_a_front_collision_going_down_to_grasp_is_a_vertical_load_that_builds():
    """An object in front of the empty gripper on its way down (lp1's fr_collision): met early in the
    descent, pressed on while the controller's stop brakes the arm, mostly in Fz, small sideways."""
    s = staged(seed=4)
    s.stage(tool="gp_1", pose=Pose(0.35, 0.25, 0.1, 0.0))
    goals = s.path("approach", "sp_o1")
    info = inject(s, Fault("collision", 0.8, side="front", moving=False, at=0.7), goals, np.random.default_rng(4))
    base = np.median(s.dwell(5).trace, axis=0)
    r = s.approach("sp_o1")
    assert r.status == "stopped" and "stiffness" in info
    dz = base[2] - r.event_trace()[:, 2]
    assert dz[-1] > dz[0] > 0 and dz[-1] > 50
    assert deviation(r.event_trace(), base, [0, 1]).max() < 0.3 * dz.max()
