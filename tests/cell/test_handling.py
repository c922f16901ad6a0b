"""The jaws, compliant insertion, parts let go and the camera: what recovery relies on when a part
has moved in the gripper or fallen from it."""
import math

import numpy as np
import pytest

from cell.dataset import fault_for
from cell.faults import inject
from cell.kinematics import Pose
from cell.server import SPEED, OperationalServer

from .test_operations import pin_over_peg


def carrying(seed, part="lv_o1", tool="gp_2"):
    s = OperationalServer(seed=seed)
    s.stage(pallet="pal_1")
    s.stage(tool=tool, hold=part, pose=Pose(-0.21, 0.33, 0.2, 0))
    return s


def in_jaws(world):
    """Where the held part is in the jaws now, from where it was grasped: (along, across) in m."""
    local = world.wrist.world_to_local(world.held.body.position)
    return local.x - world.grasp_offset.x, local.y - world.grasp_offset.y


@pytest.mark.parametrize("label", ["back_col", "left_col", "right_col"])
@pytest.mark.parametrize("seed", range(4))
def test_a_hit_while_carrying_moves_the_part_along_the_jaws_never_across_them(label, seed):
    s = carrying(seed)
    rng = np.random.default_rng(seed)
    fault = fault_for("transfer", label, 0.95, rng)
    goal = (25, 405, 200, 0)
    inject(s, fault, s.path("transfer", goal), rng, SPEED["transfer"])
    s.transfer(goal)
    if s.world.held is not None:
        _, across = in_jaws(s.world)
        assert abs(across) < 1.5e-3, f"{across * 1000:.2f} mm across the jaws"


def test_a_part_pushed_past_the_fingertips_falls_and_lies_where_it_lands():
    s = carrying(3)
    w = s.world
    part = w.held
    # push it along the jaws until only its end is between the fingers
    part.body.position = w.wrist.local_to_world((0.95 * part.type.size[0] / 2, 0.0))
    s.dwell(3)
    assert w.held is None and part.state == "fallen"
    assert part.place == w.pallet or part.place in s.layout.resources or part.place == "table"
    assert s.where(part.name) == ("fallen", part.place)


def test_a_part_let_go_over_the_discard_bin_falls_in():
    s = carrying(1)
    bin_ = s.layout.resources["bin_1"]
    s.transfer((bin_.center[0] * 1000, bin_.center[1] * 1000, 200, 0))
    name = s.world.held.name
    s.ungrasp(name)
    assert s.where(name) == ("discarded", "bin_1") and name not in s.world.parts


@pytest.mark.parametrize("offset_mm", [0.0, 0.3, 0.8, 1.2])
def test_a_pin_off_its_hole_by_less_than_the_chamfer_is_guided_in(offset_mm):
    """The wrist's compliance lets the chamfer and the walls centre a misaligned pin."""
    s, peg, top, target = pin_over_peg()
    aimed = (target[0] + offset_mm * 0.8, target[1] + offset_mm * 0.6) + tuple(target[2:])
    s.transfer(aimed[:2] + (200, 0))
    r = s.insert(aimed)
    assert r.ok, r.reason
    pin = s.world.held
    off = math.dist(pin.position, s.world.parts["peg_t"].position)
    assert off < 0.15e-3 + 0.3e-3, f"{off * 1000:.2f} mm off the hole's axis"
    assert pin.entity.zlo == pytest.approx(top - peg.axial_hole_depth, abs=3e-4)


def test_the_camera_sees_the_loose_parts_where_they_lie_and_counts_foreign_objects():
    s = OperationalServer(seed=4)
    lever = s.layout.part_types["lever"]
    s.world.add_part("loose_1", lever, (0.28, -0.17), 0.0, angle=0.4)
    s.world.add_part("object_1", lever, (0.10, -0.20), 0.0, kind="obstacle")
    seen = s.observe()
    parts = {p[0]: p[1:] for p in seen["loose_parts:cam_1"]}
    assert set(parts) == {"loose_1"}            # neither the parts in pockets nor the foreign object
    x, y, z, roll = parts["loose_1"]
    assert math.dist((x, y), (280, -170)) < 1.5 and abs(roll - math.degrees(0.4)) < 2.5
    assert all(isinstance(v, float) for v in parts["loose_1"])
    assert seen["foreign_objects:cam_1"] == 1
    # a part in the jaws is not loose
    s.stage(tool="gp_2", hold="loose_1")
    assert "loose_1" not in {p[0] for p in s.observe()["loose_parts:cam_1"]}
