import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from cell.kinematics import Pose, Scara, WorkspaceError
from cell.layout import load_layout
from cell.world import Reference

ARM = Scara(load_layout().robot)


@settings(max_examples=200, deadline=None)
@given(st.floats(-0.55, 0.55), st.floats(-0.55, 0.55))
def test_inverse_then_forward_is_the_identity_where_reachable(x, y):
    try:
        q1, q2 = ARM.inverse(x, y)
    except WorkspaceError as exc:
        assert "mm" in str(exc)
        r = math.hypot(x, y)
        assert r > 0.549 or r < 0.2 or abs(math.atan2(y, x)) > math.radians(100)
        return
    fx, fy = ARM.forward(q1, q2)
    assert math.hypot(fx - x, fy - y) < 1e-9
    (a0, a1), (b0, b1) = ARM.spec.joint_limits
    assert a0 <= q1 <= a1 and b0 <= q2 <= b1
    near = ARM.track(x, y, q2)
    assert near == pytest.approx((q1, q2), abs=1e-9)


@settings(max_examples=100, deadline=None)
@given(st.floats(0.05, 0.3), st.floats(-math.pi, math.pi), st.floats(0.05, 0.5), st.floats(0.2, 2.0))
def test_a_reference_reaches_its_goal_within_its_speed(d, ang, vmax, amax):
    start = Pose(0.2, 0.2, 0.15)
    goal = Pose(0.2 + d * math.cos(ang), 0.2 + d * math.sin(ang), 0.1)
    ref = Reference(start, goal, 0.0, vmax, amax)
    prev = start
    for i in range(1, 201):
        p, v = ref.at(ref.duration * i / 200)
        assert math.hypot(*v) <= vmax + 1e-9
        step = math.dist((p.x, p.y, p.z), (prev.x, prev.y, prev.z))
        assert step <= vmax * ref.duration / 200 + 1e-9
        prev = p
    end, v = ref.at(ref.duration + 1.0)
    assert math.dist((end.x, end.y, end.z), (goal.x, goal.y, goal.z)) < 1e-9 and math.hypot(*v) == 0
