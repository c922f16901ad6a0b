"""follow: a guarded motion along a given path (a learned motion's rollout)."""
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from cell import OperationalServer, OperationError, Pose, WorkspaceError
from cell.dmp import DMP
from cell.faults import Fault, inject
from cell.operation import ElementaryOperation, Outcome, goal_of
from cell.world import TrajectoryReference


def arm_at(position):
    s = OperationalServer(seed=3)
    assert s.execute(s.robot, "transfer", list(position)).ok
    return s


def curved_path(start, goal, samples=60, bow=(0.0, 30.0, 0.0, 0.0)):
    u = np.linspace(0, 1, samples)[:, None]
    return np.asarray(start) + (np.asarray(goal) - np.asarray(start)) * (10 * u ** 3 - 15 * u ** 4 + 6 * u ** 5) \
        + np.asarray(bow) * 16 * (u * (1 - u)) ** 2


def as_trajectory(path):
    return tuple(tuple(float(v) for v in p) for p in path)


def test_the_arm_follows_a_rollout_through_its_points_to_its_end():
    s = arm_at((300, 0, 200, 0))
    start = np.array(s.world.pose().position())
    goal = start + np.array([80, 60, -40, 30])
    dmp = DMP().fit(curved_path(start, goal), s.world.dt_sample)
    path = dmp.rollout(start=start, goal=goal)
    result = s.run(ElementaryOperation("follow", s.robot, (as_trajectory(path),)))
    assert result.outcome is Outcome.COMPLETED
    end = s.world.pose().position()
    assert math.dist(end[:3], goal[:3]) < 0.5 and abs(end[3] - goal[3]) < 0.2
    assert len(result.trace) >= len(path)


def test_the_arm_goes_the_curved_way_not_the_straight_one():
    s = arm_at((300, 0, 200, 0))
    start = np.array(s.world.pose().position())
    path = curved_path(start, start + np.array([80, 0, 0, 0]))
    half = path[:len(path) // 2]
    assert s.run(ElementaryOperation("follow", s.robot, (as_trajectory(half),))).ok
    end = s.world.pose().position()
    assert half[-1][1] - start[1] > 25                  # the bow: 30 mm off the straight line, halfway
    assert math.dist(end[:3], half[-1][:3]) < 0.5


def test_follow_says_where_the_path_ends_and_is_a_motion():
    op = ElementaryOperation("follow", "sony_scara", (((300, 0, 200, 0), (310, 0, 200, 0)),))
    assert goal_of(op) == (310, 0, 200, 0)
    assert "trajectory of 2 points" in str(op)
    assert goal_of(ElementaryOperation("approach", "sony_scara", ((1, 2, 3, 4),))) == (1, 2, 3, 4)


def test_a_path_that_does_not_start_at_the_arm_is_refused_before_anything_moves():
    s = arm_at((300, 0, 200, 0))
    before = (s.world.t, s.world.pose())
    far = as_trajectory(curved_path((330, 0, 200, 0), (380, 20, 180, 0)))
    with pytest.raises(OperationError, match="starts 30.0 mm"):
        s.run(ElementaryOperation("follow", s.robot, (far,)))
    assert (s.world.t, s.world.pose()) == before


@pytest.mark.parametrize("bad, error, message", [
    (((300, 0, 200, 0),), OperationError, "two or more positions"),
    (((300, 0, 200, 0), (300, 0, 200)), OperationError, "two or more positions"),
    (((300, 0, 200, 0), (300, 0, float("nan"), 0)), OperationError, "two or more positions"),
    (((300, 0, 200, 0), (2000, 0, 200, 0)), WorkspaceError, "trajectory point 1"),
    (((300, 0, 200, 0), (300, 0, 900, 0)), WorkspaceError, "vertical stroke"),
])
def test_a_path_out_of_reach_or_malformed_is_refused(bad, error, message):
    s = arm_at((300, 0, 200, 0))
    before = (s.world.t, s.world.pose())
    with pytest.raises(error, match=message):
        s.run(ElementaryOperation("follow", s.robot, (bad,)))
    assert (s.world.t, s.world.pose()) == before


def test_the_guards_stop_a_followed_path_on_an_obstacle():
    s = OperationalServer(seed=3)
    s.stage(tool="gp_1")
    assert s.execute(s.robot, "transfer", [300, 0, 60, 0]).ok
    start = np.array(s.world.pose().position())
    goal = start + np.array([0, 150, 0, 0])
    path = curved_path(start, goal, samples=120, bow=(0, 0, 0, 0))
    goals = [Pose.from_position(p) for p in path[1:]]
    inject(s, Fault("collision", magnitude=1.0, at=0.5), goals, np.random.default_rng(1))
    result = s.run(ElementaryOperation("follow", s.robot, (as_trajectory(path),)))
    assert result.outcome is Outcome.GUARD
    assert s.world.pose().y * 1000 < goal[1] - 20


@settings(max_examples=200, deadline=None)
@given(samples=st.integers(2, 300), dt=st.floats(0.001, 0.1), t0=st.floats(0.0, 1e4), when=st.floats(-1.0, 2.0))
def test_a_path_reference_is_defined_at_any_time_and_ends_at_its_last_point(samples, dt, t0, when):
    poses = np.cumsum(np.ones((samples, 4)) * 0.001, axis=0)
    ref = TrajectoryReference(poses, t0, dt)
    t = t0 + when * ref.duration
    pose, _ = ref.at(t)
    assert np.isfinite([pose.x, pose.y, pose.z, pose.theta]).all()
    assert poses[0, 0] - 1e-12 <= pose.x <= poses[-1, 0] + 1e-12
    end, _ = ref.at(t0 + ref.duration + 1e-9 * (1 + t0))
    assert abs(end.x - poses[-1, 0]) < 1e-9 and ref.done(t0 + ref.duration + 1e-9 * (1 + t0))


def test_a_depart_to_another_roll_goes_up_first_then_turns():
    s = OperationalServer(seed=3)
    s.stage(tool="gp_3")
    assert s.execute(s.robot, "transfer", [300, 0, 60, 90]).ok
    rolls = []
    s.monitor.listeners.append(lambda m: rolls.append((m.world.z, math.degrees(m.world.wrist.angle))))
    result = s.execute(s.robot, "depart", [300, 0, 200, 0])
    assert result.ok
    end = s.world.pose().position()
    assert abs(end[2] - 200) < 0.5 and abs(end[3]) < 1.0
    # below the travel height the tool kept its roll
    assert all(abs(roll - 90) < 2 for z, roll in rolls if z < 0.19)


def test_a_watcher_stops_any_guarded_motion_and_is_named():
    from cell.monitor import Condition
    s = OperationalServer(seed=3)
    start = s.monitor.count
    s.watchers.append(Condition("an outside detector", lambda m: m.count > start + 10, False))
    result = s.execute(s.robot, "transfer", [300, 0, 200, 0])
    assert result.outcome is Outcome.GUARD and result.reason == "condition: an outside detector"
    s.watchers.clear()
    assert s.execute(s.robot, "transfer", [300, 0, 200, 0]).ok
