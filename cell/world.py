"""The physical cell: a pymunk top view of the table plus a 1-D vertical dynamic for the arm's z axis.

Seen from above, pymunk simulates the arm's two links (driven by torque-limited motors), the wrist (tool
plus flange) coupled to the second link through the compliance of the wrist force/torque sensor, the
parts and any unexpected objects, with friction against the table. Every shape carries a height interval;
two shapes only collide sideways when their intervals overlap. The vertical axis is a separate mass
driven by a force-limited position servo; it touches what lies under the fingers and the held part
through a stiff penalty contact, so pressing down or meeting an obstruction produces forces in z too.
"""
from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any, NamedTuple, Protocol

import numpy as np
import pymunk

from . import calibration
from .errors import OperationError
from .kinematics import Pose, Scara
from .layout import Layout, LayoutError, PartType, ResourceSpec, ToolSpec

G = 9.81
SUBSTEPS = 2                 # physics steps per sensor sample
Z_SUBSTEPS = 2               # inner steps of the vertical dynamic per physics step
ROBOT = 1                    # collision type of the tool's shapes and the held part
# the wrist's compliance, the vertical contact and servo, the quill's mass: cell.calibration
JOINT_KP = 40.0                           # 1/s, joint position loop feeding the motor rates
TABLE_FRICTION = 0.45
LATERAL_OVERLAP = 0.003      # m of height overlap below which two shapes are in z contact, not side contact
ROLL_RADIUS = 0.05           # m: a joint-space move rolls the tool no faster than this rim at vmax
RELEASE_STROKE = 0.006       # m the jaws open by to let a part go (opening wide would hit its neighbours)
PALM_GAP = 0.003             # m the held part can be pushed up before it meets the palm
FINGERTIP_HOLD = 0.1         # of its half length along the jaws, what must stay between the fingers to be held
SLIP_DAMPING = 40.0          # N s/m, viscous relation between excess load and slip speed of a held part
HOLE_CHAMFER = 0.0015
MATE_SEARCH = 0.005          # m: a feature this close to its partner at the target takes part in a mating
WALL_K = 4.0e4               # N/m, hole wall against a misaligned part
INTERFERENCE_K = 3.0e8       # N/m^2, oversize part pressed into a hole


PROPRIOCEPTION = ("q1", "q2", "z", "roll", "dq1", "dq2", "dz", "droll", "jaw")

FIXED, RESTING, MOVING = 1, 2, 4     # collision categories: only moving things touch anything

Point = tuple[float, float] | pymunk.Vec2d
Velocity = tuple[float, float, float]
# what the controller follows at a time: joint angles, joint rates, z, vertical rate, tool angle
Setpoint = tuple[float, float, float, float, float, float, float]
StoredPart = tuple[str, PartType, tuple[float, float], float]    # a pallet's part outside the cell: name, type, offset, angle
MatingState = tuple[tuple[float, float], float, float, bool]     # offset, radial clearance, engagement, captured


class PartState(StrEnum):
    """Where a part is in its life in the cell (`OperationalServer.where` adds DISCARDED)."""
    POCKET = "pocket"          # held in a pallet's or a feeder's pocket
    FREE = "free"              # resting loose on what is under it
    HELD = "held"              # between the jaws
    MATED = "mated"            # seated in (or over) another part
    FALLEN = "fallen"          # dropped
    DISCARDED = "discarded"    # in a discard bin, out of the simulation


def _filter(category: int, group: int = 0) -> pymunk.ShapeFilter:
    mask = pymunk.ShapeFilter.ALL_MASKS() if category == MOVING else MOVING
    return pymunk.ShapeFilter(group=group, categories=category, mask=mask)


@dataclass
class Entity:
    """Something with a footprint on the table and a height interval [zlo, zhi]."""
    name: str
    kind: str                 # resource, part, obstacle, tool, finger, stored_tool
    zlo: float
    zhi: float
    stiffness: float | None = None  # N/m of its top surface when pressed down on; None: the cell's contact
    bears: bool = True              # whether it can hold up what presses down on it (an object in flight cannot)
    yield_load: float | None = None  # N a finger may press on its edge before it slides off and is pushed aside
    give: float = 0.0                # m its top gives under a light load (a tilted object pressed flat) ...
    give_stiffness: float = 0.0      # ... with this stiffness, before it bears with `stiffness`
    slope: tuple[float, float] = (0.0, 0.0)  # sideways push (x, y) per newton pressed down on it: a tilted top


class Support(NamedTuple):
    """The highest surface under something that moves down: its top (m; -1 for none) and how it
    pushes back when pressed into (N/m; the first `give` metres with `give_stiffness`)."""
    height: float
    stiffness: float
    give: float = 0.0
    give_stiffness: float = 0.0
    point: tuple[float, float] | None = None    # where it bears (world x, y), if not under the centre
    slope: tuple[float, float] = (0.0, 0.0)     # sideways push per newton of its vertical load


@dataclass
class Part:
    name: str
    type: PartType
    body: pymunk.Body
    shape: pymunk.Shape
    entity: Entity
    state: PartState
    place: str                # resource, pallet slot or host part where it rests
    oversize: float = 0.0     # m; a defective part is larger than its type
    friction: list[pymunk.Constraint] = field(default_factory=list)

    @property
    def position(self) -> tuple[float, float]:
        return float(self.body.position.x), float(self.body.position.y)


@dataclass
class Mating:
    """One pair of features that meet in an insertion: a feature of the held part (its axis or one
    of its holes) and one of the host part (one of its holes, or its axis), in each part's frame."""
    host: Part
    held_local: tuple[float, float]
    host_local: tuple[float, float]
    clearance: float                 # diametral
    floor: float | None              # lowest height the held part's bottom reaches (blind hole), or None


@dataclass
class Push:
    """An external force on a body of the arm during [t0, t0 + duration] (half-sine profile)."""
    body: str
    t0: float
    duration: float
    force: tuple[float, float]


class _Cartesian(Protocol):
    def at(self, t: float) -> tuple[Pose, Velocity]: ...


class MotionReference(Protocol):
    """What the controller follows: a pose and velocity at each time, ending at `goal`."""
    goal: Pose
    duration: float

    def at(self, t: float) -> tuple[Pose, Velocity]: ...

    def done(self, t: float) -> bool: ...

    def setpoint(self, t: float, kin: Scara, q2_now: float, q_now: tuple[float, float]) -> Setpoint: ...


def _cartesian_setpoint(self: _Cartesian, t: float, kin: Scara, q2_now: float, q_now: tuple[float, float]) -> Setpoint:
    """Joint angles, joint rates, z, vertical rate and tool angle the controller follows at t, for
    a reference given in Cartesian space (its `at(t)`: pose and velocity)."""
    pose, vel = self.at(t)
    q1d, q2d = kin.track(pose.x, pose.y, q2_now) or q_now
    w1, w2 = kin.jacobian_inverse_times(q1d, q2d, vel[0], vel[1])
    return q1d, q2d, w1, w2, pose.z, vel[2], pose.theta


@dataclass
class Reference:
    """A straight-line Cartesian reference with a trapezoidal velocity profile."""
    start: Pose
    goal: Pose
    t0: float
    vmax: float
    amax: float

    def __post_init__(self) -> None:
        d = [self.goal.x - self.start.x, self.goal.y - self.start.y, self.goal.z - self.start.z]
        self.length = math.sqrt(sum(c * c for c in d))
        self.dir = [c / self.length for c in d] if self.length > 0 else [0.0, 0.0, 0.0]
        ta = self.vmax / self.amax
        if self.amax * ta * ta > self.length:
            ta = math.sqrt(self.length / self.amax)
            self.v = self.amax * ta
        else:
            self.v = self.vmax
        self.ta = ta
        self.duration = 2 * ta + (self.length - self.amax * ta * ta) / self.v if self.v > 0 else 0.0

    def at(self, t: float) -> tuple[Pose, Velocity]:
        tau = min(max(t - self.t0, 0.0), self.duration)
        a, ta, T = self.amax, self.ta, self.duration
        if tau < ta:
            s, v = 0.5 * a * tau * tau, a * tau
        elif tau > T - ta:
            r = T - tau
            s, v = self.length - 0.5 * a * r * r, a * r
        else:
            s, v = 0.5 * a * ta * ta + self.v * (tau - ta), self.v
        f = s / self.length if self.length > 0 else 1.0
        th = self.start.theta + f * (self.goal.theta - self.start.theta)
        pose = Pose(self.start.x + s * self.dir[0], self.start.y + s * self.dir[1],
                    self.start.z + s * self.dir[2], th)
        return pose, (v * self.dir[0], v * self.dir[1], v * self.dir[2])

    def done(self, t: float) -> bool:
        return t - self.t0 >= self.duration

    setpoint = _cartesian_setpoint


class TrajectoryReference:
    """A path given as poses every `dt` seconds from t0 (a learned motion's rollout), followed
    in Cartesian space, linear between its samples."""

    def __init__(self, poses: np.ndarray, t0: float, dt: float) -> None:
        self.poses, self.t0, self.dt = np.asarray(poses, dtype=float), t0, dt
        self.duration = (len(self.poses) - 1) * dt
        self.goal = Pose(*self.poses[-1])
        self.velocities = np.vstack([np.diff(self.poses, axis=0) / dt, np.zeros((1, 4))])

    def at(self, t: float) -> tuple[Pose, Velocity]:
        tau = min(max(t - self.t0, 0.0), self.duration) / self.dt
        i = min(int(tau), len(self.poses) - 2)      # the last stretch takes its end (and float round-off)
        f = min(tau - i, 1.0)
        here = (1 - f) * self.poses[i] + f * self.poses[i + 1]
        v = self.velocities[i] if t - self.t0 < self.duration else self.velocities[-1]
        return Pose(*map(float, here)), (float(v[0]), float(v[1]), float(v[2]))

    def done(self, t: float) -> bool:
        return t - self.t0 >= self.duration

    setpoint = _cartesian_setpoint


class JointReference:
    """A move interpolated in joint space (the SCARA's point-to-point motion for gross transfers):
    both joints, z and the tool angle reach the goal together, along a trapezoidal profile whose
    path length bounds the distance the tool centre point travels (and a point on the tool's rim,
    ROLL_RADIUS from its axis, for the roll), so that vmax bounds their speeds."""

    def __init__(self, kin: Scara, start: Pose, goal: Pose, q_start: tuple[float, float], t0: float,
                 vmax: float, amax: float) -> None:
        self.kin, self.start, self.goal, self.t0 = kin, start, goal, t0
        q_goal = kin.inverse(goal.x, goal.y, near=q_start)
        self.q0 = q_start
        self.dq = (q_goal[0] - q_start[0], q_goal[1] - q_start[1])
        l1, l2 = kin.l1, kin.l2
        self.dz, self.dth = goal.z - start.z, goal.theta - start.theta
        length = math.hypot(abs(self.dq[0]) * (l1 + l2) + abs(self.dq[1]) * l2, self.dz) + ROLL_RADIUS * abs(self.dth)
        length = max(length, 1e-9)
        self.profile = Reference(Pose(0.0, 0.0, 0.0), Pose(length, 0.0, 0.0), t0, vmax, amax)
        self.length = length
        self.duration = self.profile.duration

    def _fraction(self, t: float) -> tuple[float, float]:
        pose, vel = self.profile.at(t)
        return pose.x / self.length, vel[0] / self.length

    def at(self, t: float) -> tuple[Pose, Velocity]:
        f, _ = self._fraction(t)
        x, y = self.kin.forward(self.q0[0] + f * self.dq[0], self.q0[1] + f * self.dq[1])
        return Pose(x, y, self.start.z + f * self.dz, self.start.theta + f * self.dth), (0.0, 0.0, 0.0)

    def done(self, t: float) -> bool:
        return self.profile.done(t)

    def setpoint(self, t: float, kin: Scara, q2_now: float, q_now: tuple[float, float]) -> Setpoint:
        f, df = self._fraction(t)
        return (self.q0[0] + f * self.dq[0], self.q0[1] + f * self.dq[1], df * self.dq[0], df * self.dq[1],
                self.start.z + f * self.dz, df * self.dz, self.start.theta + f * self.dth)

    def path(self, steps: int = 40) -> list[Pose]:
        """Points along the move (for placing things on its way)."""
        out = []
        for i in range(1, steps + 1):
            f = i / steps
            x, y = self.kin.forward(self.q0[0] + f * self.dq[0], self.q0[1] + f * self.dq[1])
            out.append(Pose(x, y, self.start.z + f * self.dz, self.start.theta + f * self.dth))
        return out


class StoppingReference:
    """A reference brought to rest along its own path: from t0 its time runs on ever slower, to a
    standstill `braking` seconds later (the controller's stop decelerates the arm; it does not
    freeze it where it was when the stop was asked)."""

    def __init__(self, ref: MotionReference, t0: float, braking: float) -> None:
        self.ref, self.t0, self.braking = ref, t0, braking
        self.duration = braking
        self.goal = ref.at(self._warp(t0 + braking)[0])[0]

    def _warp(self, t: float) -> tuple[float, float]:
        """The followed reference's time at t, and its speed factor (1 at t0, falling to 0)."""
        tau = min(max(t - self.t0, 0.0), self.braking)
        return self.t0 + tau - tau * tau / (2 * self.braking), 1.0 - tau / self.braking

    def at(self, t: float) -> tuple[Pose, Velocity]:
        tw, f = self._warp(t)
        pose, v = self.ref.at(tw)
        return pose, (v[0] * f, v[1] * f, v[2] * f)

    def done(self, t: float) -> bool:
        return t - self.t0 >= self.braking

    def setpoint(self, t: float, kin: Scara, q2_now: float, q_now: tuple[float, float]) -> Setpoint:
        tw, f = self._warp(t)
        q1d, q2d, w1, w2, z, vz, theta = self.ref.setpoint(tw, kin, q2_now, q_now)
        return q1d, q2d, w1 * f, w2 * f, z, vz * f, theta


class World:
    """The simulated cell; advance it with `sample()` one sensor period at a time."""

    def __init__(self, layout: Layout) -> None:
        self.layout = layout
        self.cal = calibration.current()
        self.kin = Scara(layout.robot)
        self.dt_sample = 1.0 / layout.sensor.rate_hz
        self.dt = self.dt_sample / SUBSTEPS
        self.t = 0.0
        self.space = pymunk.Space()
        self.space.iterations = 40
        self.space.collision_slop = 0.0002
        self.space.collision_bias = 1e-5     # resolve overlaps quickly (default leaves 0.2% after 1 s)
        # pairs of things that do not move in z are sorted out once, when they first touch;
        # pairs involving the robot, whose height changes, are checked at every step
        self.space.on_collision(None, None, begin=self._begin)
        self.space.on_collision(ROBOT, None, pre_solve=self._pre_solve)
        self.entities: dict[str, Entity] = {}
        self.parts: dict[str, Part] = {}
        self.obstacles: dict[str, Part] = {}
        self.discarded: dict[str, str] = {}       # parts dropped into a discard bin, and the bin
        self.tool_at: dict[str, str | None] = {}     # tool place -> tool name
        self.stored_tool_shapes: dict[str, pymunk.Shape] = {}
        self.pallet: str | None = None      # the pallet in the pallet system
        self.pushes: list[Push] = []
        self.events: list[tuple[float, Callable[[World], object]]] = []     # (time, what happens then)
        self.matings: list[Mating] = []     # the features meeting in the insertion under way
        self.seated = False                 # the last insertion reached its goal
        self.feeder_stock = {r.name: r.stock for r in layout.resources.values() if r.kind == "feeder"}
        self.jammed: set[str] = set()
        self.fixture_product: dict[str, str] = {}
        # the parts of each pallet while it is outside the cell: name, type, offset, angle
        self.pallet_store: dict[str, list[StoredPart]] = {p: [] for p in layout.pallets}
        self.low_zone = 0.15          # below this height the vertical contacts are looked for
        self.z_contacts: set[str] = set()   # what the fingers or the held part press on
        self._found: set[str] = set()
        self._robot_mask = -1
        self._tops: dict[int, tuple[tuple[object, ...], float]] = {}
        self.n_part = 0.0             # vertical load on the held part's bottom (for its drag)
        self.n_tool = 0.0             # vertical load on the fingers' tips
        self._build_static()
        self._build_arm()
        self._place_objects()

    # ----------------------------------------------------------------- building
    def _static_box(self, name: str, kind: str, center: Point, size: tuple[float, float], zlo: float, zhi: float,
                    angle: float = 0.0) -> pymunk.Poly:
        ent = Entity(name, kind, zlo, zhi)
        w, h = size
        pts = [(-w / 2, -h / 2), (w / 2, -h / 2), (w / 2, h / 2), (-w / 2, h / 2)]
        tr = pymunk.Transform.translation(*center) @ pymunk.Transform.rotation(angle)
        shape = pymunk.Poly(self.space.static_body, pts, transform=tr)
        shape.entity = ent
        shape.friction = 0.5
        shape.filter = _filter(FIXED)
        self.space.add(shape)
        self.entities[name] = ent
        return shape

    def _build_static(self) -> None:
        (x0, x1), (y0, y1) = self.layout.table
        for a, b in [((x0, y0), (x1, y0)), ((x1, y0), (x1, y1)), ((x1, y1), (x0, y1)), ((x0, y1), (x0, y0))]:
            seg = pymunk.Segment(self.space.static_body, a, b, 0.01)
            seg.entity = Entity("table_edge", "resource", 0.0, 0.03)   # a 30 mm rail round the table
            seg.friction = 0.5
            seg.filter = _filter(FIXED)
            self.space.add(seg)
        self.resource_shapes: dict[str, pymunk.Poly] = {}
        for r in self.layout.resources.values():
            if r.kind in ("buffer", "discard_bin"):
                continue       # an area of the table itself
            self.resource_shapes[r.name] = self._static_box(r.name, "resource", r.center, r.size, 0.0, r.height)
        for tool in self.layout.tools.values():
            self.tool_at[tool.place] = tool.name
            self._store_tool_shape(tool.name, tool.place)

    def _store_tool_shape(self, tool_name: str, place: str) -> None:
        tool = self.layout.tools[tool_name]
        res = self.layout.resources[place]
        body = self.space.static_body
        shape = pymunk.Circle(body, tool.radius, res.center)
        shape.entity = Entity(tool_name, "stored_tool", res.height, res.height + tool.tcp)
        shape.filter = _filter(FIXED)
        self.space.add(shape)
        self.stored_tool_shapes[place] = shape

    def load_pallet(self, name: str) -> None:
        """The pallet system brings pallet `name` (with the parts it holds) to its working position."""
        spec = self.layout.pallets[name]
        system = self.layout.resources[spec.system]
        self.pallet = name
        self.pallet_shape = self._static_box(name, "resource", system.center, spec.size, system.height,
                                             system.height + spec.height)
        top = system.height + spec.height
        for pname, ptype, (dx, dy), angle in self.pallet_store[name]:
            self.add_part(pname, ptype, (system.center[0] + dx, system.center[1] + dy), top, state=PartState.POCKET,
                          place=name, angle=angle)
        self.pallet_store[name] = []

    def unload_pallet(self) -> None:
        """The pallet system takes its pallet, and the parts lying in it, out of the cell."""
        name = self.pallet
        if name is None:
            raise OperationError("unload_pallet: the pallet system holds no pallet")
        system = self.layout.resources[self.layout.pallets[name].system]
        leaving = [p for p in self.parts.values() if p.place == name and p.state in (PartState.POCKET, PartState.FREE)]
        self.pallet_store[name] = [(p.name, p.type, (p.position[0] - system.center[0], p.position[1] - system.center[1]),
                                    p.body.angle) for p in leaving]
        for p in leaving:
            self.remove_part(p.name)
        self.space.remove(self.pallet_shape)
        self.entities.pop(name, None)
        self.pallet = None

    def _build_arm(self) -> None:
        rs = self.layout.robot
        l1, l2 = rs.links
        self.base = pymunk.Body(body_type=pymunk.Body.STATIC)
        self.base.position = rs.base
        m1, m2 = rs.link_masses
        self.link1 = pymunk.Body(m1, m1 * l1 * l1 / 12)
        self.link2 = pymunk.Body(m2, m2 * l2 * l2 / 12)
        self.wrist = pymunk.Body(1.0, 1e-3)
        self.space.add(self.base, self.link1, self.link2, self.wrist)
        self.m1 = pymunk.SimpleMotor(self.base, self.link1, 0.0)
        self.m2 = pymunk.SimpleMotor(self.link1, self.link2, 0.0)
        self.m1.max_force, self.m2.max_force = rs.torque_limits
        self.tool: ToolSpec | None = None
        self.tool_shapes: list[pymunk.Shape] = []
        self.jaw = 0.0
        self.held: Part | None = None
        self.grip_capacity = 0.0     # N of friction the jaws can give
        self.grip_scale = 1.0        # < 1 while a slip fault weakens the grip (until the part is let go)
        self.slip = 0.0              # m the held part has slid down in the jaws
        self.z_saturated = 0.0       # s the vertical servo has pushed down at its force limit, without a break
        self.z_tripped = False       # the overload stop: the vertical position loop is open until the next motion
        self.hang = 0.0              # m from the held part's bottom to the tool centre point
        self.grasp_offset = pymunk.Vec2d(0.0, 0.0)    # where the held part was in the jaws when grasped
        self.grasp_angle = 0.0                         # and its angle to them
        hx, hy, hz, htheta = rs.home
        q1, q2 = self.kin.inverse(hx, hy)
        self.z, self.vz, self.az = hz, 0.0, 0.0
        self._set_joints(q1, q2, htheta)
        self.ref: MotionReference = Reference(self.pose(), self.pose(), 0.0, 0.1, 1.0)
        self.pivots = [pymunk.PivotJoint(self.base, self.link1, rs.base),
                       pymunk.PivotJoint(self.link1, self.link2, self.kin.elbow(q1))]
        self.space.add(self.m1, self.m2, *self.pivots)
        self._update_wrist_mass()
        self._tip_local = (rs.links[1] / 2, 0.0)
        self._acc = np.zeros(6)
        self._last_wrist_v = (0.0, 0.0)

    def _set_joints(self, q1: float, q2: float, theta: float) -> None:
        l1, l2 = self.layout.robot.links
        ex, ey = self.kin.elbow(q1)
        bx, by = self.layout.robot.base
        self.link1.position = ((bx + ex) / 2, (by + ey) / 2)
        self.link1.angle = q1
        tx, ty = self.kin.forward(q1, q2)
        self.link2.position = ((ex + tx) / 2, (ey + ty) / 2)
        self.link2.angle = q1 + q2
        self.wrist.position = (tx, ty)
        self.wrist.angle = theta
        for b in (self.link1, self.link2, self.wrist):
            b.velocity, b.angular_velocity = (0, 0), 0.0

    def _place_objects(self) -> None:
        """The pallets' objects wait, in their pallets, outside the cell until a pallet is loaded."""
        for o in self.layout.objects.values():
            self.pallet_store[o.at].append((o.name, self.layout.part_types[o.type],
                                            self.layout.pallets[o.at].slots[o.name], 0.0))

    def _query_all(self, shape: pymunk.Shape) -> list[pymunk.ShapeQueryInfo]:
        """Shapes overlapping `shape`, whatever the collision categories."""
        keep = shape.filter
        shape.filter = pymunk.ShapeFilter()
        try:
            return self.space.shape_query(shape)
        finally:
            shape.filter = keep

    def add_part(self, name: str, ptype: PartType, center: Point, zlo: float, state: PartState = PartState.FREE,
                 place: str = "table", angle: float = 0.0, kind: str = "part", oversize: float = 0.0) -> Part:
        """Put a body on the table (or on a resource at height zlo)."""
        if name in self.entities:
            raise LayoutError(f"{self.layout.source}: there is already something called '{name}' in the cell")
        body = pymunk.Body(ptype.mass, 1.0)
        shape: pymunk.Shape
        if ptype.shape == "box":
            box = pymunk.Poly.create_box(body, ptype.size)
            body.moment = pymunk.moment_for_poly(ptype.mass, box.get_vertices())
            shape = box
        else:
            shape = pymunk.Circle(body, ptype.size[0] / 2 + oversize / 2)
            body.moment = pymunk.moment_for_circle(ptype.mass, 0, ptype.size[0] / 2)
        body.position, body.angle = center, angle
        shape.friction = 0.4
        shape.elasticity = 0.1
        ent = Entity(name, kind, zlo, zlo + ptype.height)
        shape.entity = ent
        part = Part(name, ptype, body, shape, ent, state, place, oversize)
        self.space.add(body, shape)
        self.low_zone = max(self.low_zone, ent.zhi + 0.05)
        if state == PartState.POCKET:
            body.body_type = pymunk.Body.KINEMATIC
            shape.filter = _filter(RESTING)
        else:
            shape.filter = _filter(MOVING)
            self._add_table_friction(part)
        (self.obstacles if kind == "obstacle" else self.parts)[name] = part
        self.entities[name] = ent
        return part

    def remove_part(self, name: str) -> None:
        part = self.parts.pop(name, None) or self.obstacles.pop(name)
        self._drop_friction(part)
        self.space.remove(part.body, part.shape)
        self.entities.pop(name, None)

    def _add_table_friction(self, part: Part) -> None:
        self._drop_friction(part)
        f = TABLE_FRICTION * part.type.mass * G
        lin = pymunk.PivotJoint(self.space.static_body, part.body, (0, 0), (0, 0))
        rot = pymunk.GearJoint(self.space.static_body, part.body, 0.0, 1.0)
        lin.max_bias = rot.max_bias = 0.0
        lin.max_force, rot.max_force = f, f * part.type.radius * 0.5
        part.friction = [lin, rot]
        self.space.add(lin, rot)

    def _drop_friction(self, part: Part) -> None:
        for c in part.friction:
            self.space.remove(c)
        part.friction = []

    # ----------------------------------------------------------------- the tool
    def attach_tool(self, tool_name: str) -> None:
        tool = self.layout.tools[tool_name]
        self.tool = tool
        self._make_tool_shapes(tool.jaw[1])
        self._update_wrist_mass()

    def detach_tool(self) -> None:
        for s in self.tool_shapes:
            self.space.remove(s)
        self.tool_shapes = []
        self.tool = None
        self._update_wrist_mass()

    def _attached(self, what: str) -> ToolSpec:
        """The tool on the flange (OperationError naming `what` needs it, if there is none)."""
        if self.tool is None:
            raise OperationError(f"{what}: no tool on the flange")
        return self.tool

    def _make_tool_shapes(self, jaw: float) -> None:
        tool = self._attached("the jaws")
        for s in self.tool_shapes:
            self.space.remove(s)
        self.jaw = jaw
        palm = pymunk.Circle(self.wrist, tool.radius)
        palm.entity = Entity(tool.name, "tool", 0.0, 0.0)
        fingers = []
        for side in (1, -1):
            f = pymunk.Circle(self.wrist, tool.finger_radius, (0.0, side * (jaw / 2 + tool.finger_radius)))
            f.entity = Entity(f"{tool.name}_finger", "finger", 0.0, 0.0)
            fingers.append(f)
        self.tool_shapes = [palm, *fingers]
        self._robot_mask = -1
        for s in self.tool_shapes:
            s.filter = _filter(MOVING, group=1)
            s.collision_type = ROBOT
            s.friction, s.elasticity = 0.5, 0.2
            self.space.add(s)
        self._update_tool_heights()

    def set_jaw(self, width: float) -> None:
        self._make_tool_shapes(width)

    def _update_wrist_mass(self) -> None:
        m = self.layout.robot.flange_mass + (self.tool.mass if self.tool else 0.0)
        r = self.tool.radius if self.tool else 0.03
        self.wrist.mass = m
        self.wrist.moment = 0.5 * m * r * r
        cal = self.cal
        wt = 2 * math.pi * cal.wrist_torsion_hz
        self.wrist_k = cal.wrist_stiffness
        self.wrist_c = 2 * cal.wrist_damping_ratio * math.sqrt(cal.wrist_stiffness * m)
        self.wrist_kt = self.wrist.moment * wt ** 2
        self.wrist_ct = 2 * cal.wrist_torsion_damping_ratio * self.wrist.moment * wt

    def _update_tool_heights(self) -> None:
        if not self.tool:
            return
        z = self.z
        palm, f1, f2 = self.tool_shapes
        length = self.tool.finger_length
        palm.entity.zlo, palm.entity.zhi = z + length, z + self.tool.tcp
        for f in (f1, f2):
            f.entity.zlo, f.entity.zhi = z, z + length
        if self.held:
            self.held.entity.zlo = z - self.hang + self.slip
            self.held.entity.zhi = self.held.entity.zlo + self.held.type.height

    # ----------------------------------------------------------------- grasping
    def hold(self, part: Part) -> None:
        """Close the jaws on `part` and hold it by friction."""
        tool = self._attached(f"hold {part.name}")
        part.state, part.place = PartState.HELD, tool.name
        part.body.body_type = pymunk.Body.DYNAMIC
        part.body.mass = part.type.mass
        part.body.moment = pymunk.moment_for_circle(part.type.mass, 0, part.type.radius)
        self._drop_friction(part)
        # the jaws centre the part across them (along the jaws it stays where it was), and parallel
        # fingers closing on a box turn it square to them
        local = self.wrist.world_to_local(part.body.position)
        part.body.position = self.wrist.local_to_world((local.x, 0.0))
        if part.type.shape == "box":
            turn = part.body.angle - self.wrist.angle
            part.body.angle = self.wrist.angle + math.pi * round(turn / math.pi)
        part.body.velocity = self.wrist.velocity
        self.hang = self.z - part.entity.zlo
        self.slip = 0.0
        self.held = part
        self.grip_capacity = 2 * tool.friction * tool.grip_force
        self.set_jaw(part.type.grasp_width + part.oversize)
        part.shape.filter = _filter(MOVING, group=1)
        part.shape.collision_type = ROBOT
        self._robot_mask = -1
        # the fingers hold it across the jaws (a groove along them, as far as the part reaches);
        # along them and about its axis only the jaws' friction does
        reach = part.type.size[0] / 2
        fingers = pymunk.GrooveJoint(self.wrist, part.body, (-reach, 0.0), (reach, 0.0), (0, 0))
        lin = pymunk.PivotJoint(self.wrist, part.body, part.body.position)
        rot = pymunk.GearJoint(self.wrist, part.body, part.body.angle - self.wrist.angle, 1.0)
        lin.max_bias = rot.max_bias = 0.0
        part.friction = [lin, rot, fingers]
        self.space.add(lin, rot, fingers)
        self._set_grip_limits()
        self.grasp_offset = self.wrist.world_to_local(part.body.position)
        self.grasp_angle = part.body.angle - self.wrist.angle

    def _set_grip_limits(self) -> None:
        if self.held:
            cap = self.grip_capacity * self.grip_scale
            lin, rot, _ = self.held.friction
            lin.max_force = cap
            rot.max_force = cap * self.held.type.grasp_width / 2

    def release(self, on_support: float | None = None) -> Part | None:
        """Open the jaws; the part stays where it is and rests on what is below it."""
        part = self.held
        if part is None:
            return None
        self._drop_friction(part)
        part.shape.filter = _filter(MOVING)
        part.shape.collision_type = 0
        self.held = None
        self.grip_capacity = 0.0
        self.grip_scale = 1.0        # a weakened grip is that grasp's: the next one holds as it should
        self.set_jaw(min(self._attached(f"release {part.name}").jaw[1], self.jaw + RELEASE_STROKE))
        h = self._support(part.shape, part.entity.zlo + 0.004, exclude=(part.entity,)) \
            if on_support is None else on_support
        part.entity.zlo, part.entity.zhi = h, h + part.type.height
        part.state = PartState.FREE
        part.body.velocity, part.body.angular_velocity = (0, 0), 0.0
        self._add_table_friction(part)
        return part

    def grasp_displacement(self) -> float:
        """How far (m) the held part has moved in the jaws since it was grasped, sideways and down."""
        if not self.held:
            return 0.0
        local = self.wrist.world_to_local(self.held.body.position)
        return math.hypot(local.x - self.grasp_offset.x, local.y - self.grasp_offset.y, self.slip)

    # ----------------------------------------------------------------- state
    def joints(self) -> tuple[float, float]:
        return self.link1.angle, self.link2.angle - self.link1.angle

    def proprioception(self) -> tuple[float, ...]:
        """What the controller knows of the arm itself: the joints (q1, q2 in rad, z in m, the tool's
        roll in rad), their rates, and the jaws' opening (m; 0 without a gripper): PROPRIOCEPTION."""
        q1, q2 = self.joints()
        w1 = self.link1.angular_velocity
        return (q1, q2, self.z, self.wrist.angle, w1, self.link2.angular_velocity - w1, self.vz,
                self.wrist.angular_velocity, self.jaw if self.tool else 0.0)

    def pose(self) -> Pose:
        """The measured tool pose (from the joints, as the robot controller reports it)."""
        q1, q2 = self.joints()
        x, y = self.kin.forward(q1, q2)
        return Pose(x, y, self.z, self.wrist.angle)

    def tool_pose(self) -> Pose:
        """Where the tool really is (wrist body), including the sensor's compliance."""
        p = self.wrist.position
        return Pose(float(p.x), float(p.y), self.z, float(self.wrist.angle))

    def _start(self, ref: MotionReference) -> None:
        """Follow a new reference: a new motion, which also resets the overload stop."""
        self.ref = ref
        self.z_saturated, self.z_tripped = 0.0, False

    def command(self, goal: Pose, vmax: float, amax: float, what: str = "target", joint: bool = False) -> None:
        """Start a move from the current reference to `goal`: a straight line, or (joint) a
        joint-space point-to-point move."""
        self.kin.check(goal, what)
        # after the overload stop the axis is where the contact left it, not where its reference was
        start = self.pose() if self.z_tripped else self.ref.at(self.t)[0]
        if joint:
            q_start = self.kin.inverse(start.x, start.y, near=self.joints())
            self._start(JointReference(self.kin, start, goal, q_start, self.t, vmax, amax))
        else:
            self._start(Reference(start, goal, self.t, vmax, amax))

    def follow(self, poses: np.ndarray) -> None:
        """Start following a path: poses (x, y, z, theta) one sensor period apart, from the current
        reference on (its first pose is where the reference is now; each is checked for reach)."""
        for x, y, z, theta in poses:
            self.kin.check(Pose(x, y, z, theta), "trajectory point")
        self._start(TrajectoryReference(poses, self.t, self.dt_sample))

    def teleport(self, pose: Pose) -> None:
        """Put the arm (and what it holds) at `pose` at rest, without simulating the way there."""
        self.kin.check(pose, what="teleport target")
        q1, q2 = self.kin.inverse(pose.x, pose.y)
        self._set_joints(q1, q2, pose.theta)
        self.z, self.vz, self.az = pose.z, 0.0, 0.0
        self._start(Reference(pose, pose, self.t, 0.1, 1.0))
        self._last_wrist_v = (0.0, 0.0)
        if self.held:
            b = self.held.body
            b.position = self.wrist.local_to_world(self.grasp_offset)
            b.angle = self.wrist.angle + self.grasp_angle
            b.velocity, b.angular_velocity = (0, 0), 0.0
        self._update_tool_heights()
        self.space.reindex_shapes_for_body(self.wrist)

    def take_tool(self, tool_name: str) -> None:
        """Attach a tool straight from its place in the magazine (staging a scenario)."""
        place = next(p for p, t in self.tool_at.items() if t == tool_name)
        self.space.remove(self.stored_tool_shapes.pop(place))
        self.tool_at[place] = None
        self.attach_tool(tool_name)

    def hold_still(self) -> None:
        """Make the current pose the reference (after the pose's meaning changed: a tool put on or off)."""
        self._start(Reference(self.pose(), self.pose(), self.t, 0.1, 1.0))

    def stop(self) -> None:
        """The controller's stop: the reference decelerates along its path to rest within the
        calibrated braking time (frozen where it is now if that is 0)."""
        if self.cal.stop_time > 0:
            self.ref = StoppingReference(self.ref, self.t, self.cal.stop_time)
            return
        pose, _ = self.ref.at(self.t)
        self.ref = Reference(pose, pose, self.t, 0.1, 1.0)

    # ----------------------------------------------------------------- stepping
    def _begin(self, arbiter: pymunk.Arbiter, space: pymunk.Space, data: Any) -> None:
        a, b = arbiter.shapes
        if a.collision_type == ROBOT or b.collision_type == ROBOT:
            return
        ea, eb = a.entity, b.entity
        if min(ea.zhi, eb.zhi) - max(ea.zlo, eb.zlo) < LATERAL_OVERLAP:
            arbiter.process_collision = False

    def _pre_solve(self, arbiter: pymunk.Arbiter, space: pymunk.Space, data: Any) -> None:
        a, b = arbiter.shapes
        ea, eb = a.entity, b.entity
        overlap = min(ea.zhi, eb.zhi) - max(ea.zlo, eb.zlo)
        if overlap < LATERAL_OVERLAP or ea.name in self.z_contacts or eb.name in self.z_contacts:
            arbiter.process_collision = False
        elif self.matings and self.held and (ea is self.held.entity or eb is self.held.entity) and \
                any(m.host.entity is ea or m.host.entity is eb for m in self.matings):
            arbiter.process_collision = False

    def _support(self, shape: pymunk.Shape, bottom: float, exclude: Iterable[Entity] = ()) -> float:
        """Height of the highest surface under `shape` that lies below `bottom` (the table is 0)."""
        return self._support_under(shape, bottom, exclude).height

    def _support_under(self, shape: pymunk.Shape, bottom: float, exclude: Iterable[Entity] = ()) -> Support:
        """The highest surface under `shape` below `bottom` (the table's at 0), leaving out the
        entities in `exclude`."""
        exclude = tuple(exclude)
        best, found = Support(0.0, self.cal.contact_stiffness), None
        for hit in self.space.shape_query(shape):
            e = getattr(hit.shape, "entity", None)
            if e is None or e.kind in ("tool", "finger") or not e.bears or any(e is x for x in exclude):
                continue
            # a surface already pressed on stays a support however deep a soft one is pushed in
            if (e.zhi <= bottom or e.name in self.z_contacts) and e.zhi > best.height:
                k = self.cal.contact_stiffness if e.stiffness is None else e.stiffness
                best = Support(e.zhi, k, e.give, e.give_stiffness, _overlap_centre(shape, hit.shape), e.slope)
                found = e.name
        if found is not None:
            self._found.add(found)
        return best

    def _contact(self, pen: float, v: float, surface: Support) -> float:
        """The vertical load of a surface pressed `pen` metres into at `v` m/s (up positive)."""
        if pen <= 0:
            return 0.0
        k = surface.stiffness if pen > surface.give else surface.give_stiffness
        elastic = surface.give_stiffness * min(pen, surface.give) + surface.stiffness * max(pen - surface.give, 0.0)
        return max(0.0, elastic - self.cal.contact_damping * math.sqrt(k / self.cal.contact_stiffness) * v)

    def sample(self) -> np.ndarray:
        """Advance one sensor period; returns the mean wrist load over it (Fx Fy Fz Tx Ty Tz, SI, world z up)."""
        self._acc[:] = 0.0
        self._supports = self._find_supports()
        self._update_robot_mask()
        for _ in range(SUBSTEPS):
            self._step()
        self._yield_under_fingers()
        return self._acc / SUBSTEPS

    def _yield_under_fingers(self) -> None:
        """An object a finger presses on harder than its yield load slides off the finger's edge:
        it is pushed aside, out from under the tool, and stays on the table."""
        if self.n_tool <= 0:
            return
        for name in sorted(self.z_contacts):
            ob = self.obstacles.get(name)
            if ob is None or ob.entity.yield_load is None or self.n_tool <= ob.entity.yield_load:
                continue
            ob.entity.yield_load = None
            c, p = self.wrist.position, ob.body.position
            d = p - c
            u = d / d.length if d.length > 1e-9 else pymunk.Vec2d(1.0, 0.0)
            reach = max(extent_along(s, c, u) for s in self.tool_shapes)
            away = reach + ob.type.radius + 0.002 - d.dot(u)
            ob.body.position = p + u * max(away, 0.0)
            self.space.reindex_shapes_for_body(ob.body)
            self.z_contacts = self.z_contacts - {name}

    def _step(self) -> None:
        dt, t = self.dt, self.t
        while self.events and self.events[0][0] <= t:
            _, fn = self.events.pop(0)
            fn(self)
        wrist, link2 = self.wrist, self.link2
        # joint control: the reference's joint angles plus a position loop, as motor rates
        q1 = self.link1.angle
        a2 = link2.angle
        q2 = a2 - q1
        q1d, q2d, w1, w2, z_d, vz_d, theta_d = self.ref.setpoint(t, self.kin, q2, (q1, q2))
        if q1d - q1 > math.pi:
            q1d -= 2 * math.pi
        elif q1 - q1d > math.pi:
            q1d += 2 * math.pi
        self.m1.rate = -(w1 + JOINT_KP * (q1d - q1))
        self.m2.rate = -(w2 + JOINT_KP * (q2d - q2))
        # wrist compliance: spring between the second link's tip and the tool
        tip = link2.local_to_world(self._tip_local)
        vtip = link2.velocity_at_world_point(tip)
        wp, wv = wrist.position, wrist.velocity
        # pymunk moves bodies before it applies forces, so springs act on the predicted positions
        # (this makes the coupling symplectic and stable)
        rvx, rvy = vtip.x - wv.x, vtip.y - wv.y
        k, c = self.wrist_k, self.wrist_c
        fx = k * (tip.x - wp.x + dt * rvx) + c * rvx
        fy = k * (tip.y - wp.y + dt * rvy) + c * rvy
        theta4 = theta_d - (q1d + q2d)
        rw = link2.angular_velocity - wrist.angular_velocity
        tz = self.wrist_kt * (a2 + theta4 - wrist.angle + dt * rw) + self.wrist_ct * rw
        wrist.apply_force_at_world_point((fx, fy), wp)
        link2.apply_force_at_world_point((-fx, -fy), tip)
        wrist.torque += tz
        link2.torque -= tz
        for p in self.pushes:
            if p.t0 <= t <= p.t0 + p.duration:
                s = math.sin(math.pi * (t - p.t0) / p.duration)
                body = link2 if p.body == "link2" else wrist
                body.apply_force_at_world_point((p.force[0] * s, p.force[1] * s), body.position)
        held = self.held
        if held is not None:
            if self.n_part > 0:
                # a tilted surface pushes the part pressed on it sideways, where it bears
                sx, sy = self._supports[1].slope
                if sx or sy:
                    px, py = self._supports[1].point or (held.body.position.x, held.body.position.y)
                    held.body.apply_force_at_world_point((sx * self.n_part, sy * self.n_part), (px, py))
                # a part pressed onto a surface drags on it while it moves
                v = held.body.velocity
                speed = math.hypot(v.x, v.y)
                if speed > 1e-4:
                    f = min(0.4 * self.n_part, held.type.mass * speed / dt)
                    held.body.apply_force_at_world_point((-f * v.x / speed, -f * v.y / speed),
                                                         held.body.position)
        self.space.step(dt)
        if held is not None and self.matings:
            self._mating_lateral()
        fz, mx, my = self._z_step(z_d, vz_d)
        self._update_tool_heights()
        # sensor: the force the tool exerts on the flange, in world axes (z up)
        wv = wrist.velocity
        ax = (wv.x - self._last_wrist_v[0]) / dt
        ay = (wv.y - self._last_wrist_v[1]) / dt
        self._last_wrist_v = (wv.x, wv.y)
        cmx, cmy = self._lateral_moments(ax, ay)
        acc = self._acc
        acc[0] -= fx
        acc[1] -= fy
        acc[2] += fz
        acc[3] += mx + cmx
        acc[4] += my + cmy
        acc[5] -= tz
        self.t = t + dt

    def _tool_length(self) -> float:
        return self.tool.tcp if self.tool else 0.0

    def _z_step(self, z_d: float, vz_d: float) -> tuple[float, float, float]:
        """Advance the vertical axis; returns the sensor's Fz (down positive) and the moments of the
        vertical loads about the sensor (world x, y)."""
        zmax = self.layout.robot.z_force_limit
        m_tool = self.wrist.mass
        held = self.held
        m_p = held.type.mass if held else 0.0
        mq = self.cal.quill_mass + m_tool
        m_all = mq + m_p
        tool_support, part_support = self._supports
        engaged = self._mating_states() if held and self.matings else []
        h = self.dt / Z_SUBSTEPS
        cap = self.grip_capacity * self.grip_scale
        contact = self._contact
        kp, kd = self.cal.servo_kp, self.cal.servo_kd
        z, vz, slip, hang = self.z, self.vz, self.slip, self.hang
        fz_sum = n_t_sum = n_p_sum = 0.0
        a = 0.0
        trip_time, saturated, tripped = self.cal.trip_time, self.z_saturated, self.z_tripped
        for _ in range(Z_SUBSTEPS):
            if tripped:
                servo = m_all * G - kd * vz      # it holds its weight and no longer pushes
            else:
                servo = m_all * G + kp * (z_d - z) + kd * (vz_d - vz)
                saturated = saturated + h if servo <= -zmax else 0.0
                servo = min(max(servo, -zmax), zmax + m_all * G)
                # the overload stop: an axis blocked at its force limit for trip_time opens its position loop
                tripped = saturated >= trip_time
            n_t = contact(tool_support.height - z, vz, tool_support) if tool_support.height >= 0 else 0.0
            n_p = f = 0.0
            if held is not None:
                bottom = z - hang + slip
                if part_support.height >= 0:
                    n_p = contact(part_support.height - bottom, vz, part_support)
                if engaged:
                    n_p += self._mating_resistance(engaged, bottom)
                # assume the part sticks in the jaws; f is the friction they give it (up)
                a = (servo + n_t + n_p - m_all * G) / m_all
                f = m_p * (G + a) - n_p
                if abs(f) > cap and not (slip <= -PALM_GAP and f < 0):
                    f = math.copysign(cap, f)
                    a = (servo + n_t - mq * G - f) / mq
                    slip = max(slip + (m_p * (G + a) - n_p - f) / SLIP_DAMPING * h, -PALM_GAP)
            else:
                a = (servo + n_t - mq * G) / mq
            vz += a * h
            z += vz * h
            fz_sum += m_tool * (G + a) - n_t + f
            n_t_sum += n_t
            n_p_sum += n_p
        self.z, self.vz, self.slip, self.az = z, vz, slip, a
        self.z_saturated, self.z_tripped = saturated, tripped
        n_t, n_p = n_t_sum / Z_SUBSTEPS, n_p_sum / Z_SUBSTEPS
        self.n_part = n_p
        self.n_tool = n_t
        self.z_contacts = self._found if (n_t > 0 or n_p > 0) else set()
        if held is not None and (slip > hang or self._past_fingertips(held)):
            self._drop_held()
        # moments of the vertical contact loads about the sensor (world axes): r x (0, 0, N)
        mx = my = 0.0
        if n_t:
            dx, dy = self._finger_load_point()
            mx += dy * n_t
            my -= dx * n_t
        if held is not None:
            # the part's weight acts at its centre, the load from below where the support bears
            c, w = held.body.position, self.wrist.position
            px, py = part_support.point or (c.x, c.y)
            mx += (py - w.y) * n_p - (c.y - w.y) * m_p * G
            my -= (px - w.x) * n_p - (c.x - w.x) * m_p * G
        return fz_sum / Z_SUBSTEPS, mx, my

    def _update_robot_mask(self) -> None:
        """Let the tool and the held part skip the broad phase against fixed and resting things while
        they are well above all of them (a pure speed-up: such pairs could not touch anyway)."""
        bottom = self.z if self.held is None else min(self.z, self.held.entity.zlo)
        margin = 0.01 + abs(self.vz) * self.dt_sample
        mask = MOVING
        if bottom < self._top(FIXED) + margin:
            mask |= FIXED
        if bottom < self._top(RESTING) + margin:
            mask |= RESTING
        if mask != self._robot_mask:
            self._robot_mask = mask
            shapes = self.tool_shapes + ([self.held.shape] if self.held else [])
            for sh in shapes:
                sh.filter = pymunk.ShapeFilter(group=1, categories=MOVING, mask=mask)

    def _top(self, category: int) -> float:
        """Highest top among the shapes of a collision category (recomputed when they change)."""
        key = (category, len(self.space.shapes), self.pallet, tuple(self.tool_at.values()))
        if self._tops.get(category, (None,))[0] != key:
            top = max((sh.entity.zhi for sh in self.space.shapes
                       if hasattr(sh, "entity") and sh.filter.categories == category), default=0.0)
            self._tops[category] = (key, top)
        return self._tops[category][1]

    def _find_supports(self) -> tuple[Support, Support]:
        """What lies under the fingers and under the held part, looked up once per sensor sample.

        A surface counts as lying under when its top is below the bottom of what moves over it, with the
        margin the vertical motion can use up within one sample."""
        held = self.held
        tol = LATERAL_OVERLAP + abs(self.vz) * self.dt_sample
        none = Support(-1.0, self.cal.contact_stiffness)
        tool_support = part_support = none
        self._found = set()
        if self.tool and self.z < self.low_zone:
            length = self.tool.finger_length
            tool_support = max(self._support_under(s, self.z + tol) for s in self.tool_shapes[1:])
            palm = self._support_under(self.tool_shapes[0], self.z + length + tol, exclude=(held.entity,) if held else ())
            if palm.height - length > tool_support.height:
                tool_support = palm._replace(height=palm.height - length)
        if held and held.entity.zlo < self.low_zone:
            part_support = self.held_support(tol)
        return tool_support, part_support

    def held_support(self, tol: float) -> Support:
        """What holds the held part up from below: the highest surface under it (within `tol` above
        its bottom), the parts whose features have captured it letting it pass, or the floor of a
        blind hole it is in."""
        held = self.held
        if held is None:
            raise OperationError("held_support: the jaws hold no part")
        bottom = held.entity.zlo + tol
        captured = [m for m, (_, _, _, ok) in zip(self.matings, self._mating_states()) if ok]
        support = self._support_under(held.shape, bottom, exclude=(held.entity, *(m.host.entity for m in captured)))
        for m in captured:
            if m.floor is not None and support.height < m.floor <= bottom:
                support = Support(m.floor, self.cal.contact_stiffness)
        return support

    def _finger_load_point(self) -> tuple[float, float]:
        """Offset (world) from the axis to where the fingers bear, weighted to the lower support."""
        f1, f2 = self.tool_shapes[1], self.tool_shapes[2]
        h1 = self._support(f1, self.z + 0.004)
        h2 = self._support(f2, self.z + 0.004)
        if abs(h1 - h2) < 1e-4:
            return (0.0, 0.0)
        f = f1 if h1 > h2 else f2
        p = self.wrist.local_to_world(f.offset) - self.wrist.position
        return (p.x, p.y)

    def _lateral_moments(self, ax: float, ay: float) -> tuple[float, float]:
        """Moments about the sensor (world x, y) of the sideways loads on tool and part: contact forces
        at the height where they touch, and the inertia of the tool and the part."""
        z_sensor = self.z + self._tool_length()
        mx = my = 0.0
        bodies = [self.wrist] + ([self.held.body] if self.held else [])
        wp = self.wrist.position
        dt = self.dt
        for body in bodies:
            for arb in _arbiters(body):
                imp = arb.total_impulse
                if imp.x == 0 and imp.y == 0:
                    continue
                a, b = arb.shapes
                zc = 0.5 * (max(a.entity.zlo, b.entity.zlo) + min(a.entity.zhi, b.entity.zhi))
                pts = arb.contact_point_set.points
                p = pts[0].point_a if pts else body.position
                rx, ry, rz = p.x - wp.x, p.y - wp.y, zc - z_sensor
                fx, fy = imp.x / dt, imp.y / dt
                mx += ry * 0 - rz * fy
                my += rz * fx - rx * 0
        # d'Alembert forces of the tool's mass (centre half-way down the tool)
        rz = -0.5 * self._tool_length()
        mx += -rz * (-self.wrist.mass * ay)
        my += rz * (-self.wrist.mass * ax)
        if self.held:
            rz = self.held.entity.zlo + 0.5 * self.held.type.height - z_sensor
            mx += -rz * (-self.held.type.mass * ay)
            my += rz * (-self.held.type.mass * ax)
        return mx, my

    def _past_fingertips(self, held: Part) -> bool:
        """Whether the held part has been pushed along the jaws until only its end is between them."""
        local = self.wrist.world_to_local(held.body.position)
        return abs(local.x) >= (1.0 - FINGERTIP_HOLD) * held.type.size[0] / 2

    def _drop_held(self) -> None:
        part = self.release()
        if part is not None:
            part.state = PartState.FALLEN
            self.landed(part)

    def landed(self, part: Part) -> ResourceSpec | None:
        """A part let go has come to rest: over the discard bin it falls in (out of the work area);
        elsewhere its place is the resource under its centre (the pallet in the pallet system), or
        the table. The resource, or None."""
        x, y = part.position
        for r in self.layout.resources.values():
            if abs(x - r.center[0]) <= r.size[0] / 2 and abs(y - r.center[1]) <= r.size[1] / 2:
                if r.kind == "discard_bin":
                    self.remove_part(part.name)
                    self.discarded[part.name] = r.name
                else:
                    part.place = self.pallet if r.kind == "pallet_system" and self.pallet else r.name
                return r
        part.place = "table"
        return None

    # ----------------------------------------------------------------- insertion
    def set_matings(self, matings: Sequence[Mating]) -> None:
        """The features that meet in the insertion about to start (empty: a plain placement)."""
        self.matings = list(matings)
        self.seated = False

    def clear_matings(self) -> None:
        self.matings = []

    def _mating_states(self) -> list[MatingState]:
        """Per mating: (offset vector host feature - held feature, radial clearance, engagement
        depth so far, captured); none while the jaws hold nothing."""
        held = self.held
        out: list[MatingState] = []
        if held is None:
            return out
        for m in self.matings:
            a = held.body.local_to_world(m.held_local)
            b = m.host.body.local_to_world(m.host_local)
            ex, ey = b.x - a.x, b.y - a.y
            clear = (m.clearance - held.oversize - m.host.oversize) / 2
            captured = math.hypot(ex, ey) <= max(clear, 0.0) + HOLE_CHAMFER
            out.append(((ex, ey), clear, m.host.entity.zhi - held.entity.zlo, captured))
        return out

    def _mating_lateral(self) -> None:
        """The walls of the holes keep a captured, engaged part within its clearance of their axes:
        the part, and the tool that holds it, are moved back to the wall and lose the speed that took
        them through it (a contact far stiffer than the wrist's compliance, which then gives way and
        the sensor feels it)."""
        held = self.held
        if held is None:
            return
        for (ex, ey), clear, depth_in, captured in self._mating_states():
            if not captured or depth_in < -HOLE_CHAMFER:
                continue
            e = math.hypot(ex, ey)
            excess = e - max(clear, 0.0)
            if excess <= 0 or e == 0:
                continue
            ux, uy = ex / e, ey / e
            for body in (self.wrist, held.body):
                body.position = (body.position.x + excess * ux, body.position.y + excess * uy)
                v = body.velocity
                outward = -(v.x * ux + v.y * uy)
                if outward > 0:
                    body.velocity = (v.x + outward * ux, v.y + outward * uy)
                self.space.reindex_shapes_for_body(body)

    def _mating_resistance(self, engaged: list[MatingState], bottom: float) -> float:
        """Vertical resistance of the engaged holes: wall friction of a misaligned part, interference
        of an oversize one."""
        n = 0.0
        for m, ((ex, ey), clear, _, captured) in zip(self.matings, engaged):
            d_in = m.host.entity.zhi - bottom
            if not captured or d_in <= 0:
                continue
            excess = math.hypot(ex, ey) - max(clear, 0.0)
            if excess > 0:
                n += 0.3 * WALL_K * excess
            if clear < 0:
                n += INTERFERENCE_K * (-clear) * min(d_in, 0.01)
        return n

    def resting_on(self, part: Part) -> str:
        """What a part's bottom rests on: the floor of a blind hole it is in, or the surface under it."""
        if part is self.held:
            for m, state in zip(self.matings, self._mating_states()):
                if state[3] and m.floor is not None and abs(m.floor - part.entity.zlo) < 0.001:
                    return m.host.name
            captured = tuple(m.host.entity for m, st in zip(self.matings, self._mating_states()) if st[3])
        else:
            captured = ()
        best, top = "table", 0.0
        for hit in self.space.shape_query(part.shape):
            e = getattr(hit.shape, "entity", None)
            if e is None or e is part.entity or e.kind in ("tool", "finger") or any(e is c for c in captured):
                continue
            if e.zhi <= part.entity.zlo + 0.001 and e.zhi > top:
                best, top = e.name, e.zhi
        return best

    # ----------------------------------------------------------------- queries
    def presence(self, resource: str) -> bool:
        """A presence sensor: is something resting on the resource (a part, or a tool in a tool place)?"""
        if resource in self.tool_at:
            return self.tool_at[resource] is not None
        r = self.layout.resources[resource]
        top = self.entities[self.pallet].zhi if r.kind == "pallet_system" and self.pallet else r.height
        (cx, cy), (w, hgt) = r.center, r.size
        for part in list(self.parts.values()) + list(self.obstacles.values()):
            if part.state == PartState.HELD:
                continue
            x, y = part.position
            if abs(x - cx) <= w / 2 and abs(y - cy) <= hgt / 2 and abs(part.entity.zlo - top) < 0.003:
                return True
        return False

    def overlaps(self) -> list[tuple[str, str, float]]:
        """Pairs of bodies that interpenetrate by more than 1 mm while sharing heights (tunnelling)."""
        out: list[tuple[str, str, float]] = []
        items = list(self.parts.values()) + list(self.obstacles.values())
        for part in items:
            for hit in self._query_all(part.shape):
                e = getattr(hit.shape, "entity", None)
                if e is None or e.kind not in ("part", "obstacle") or e.name <= part.name:
                    continue
                if min(e.zhi, part.entity.zhi) - max(e.zlo, part.entity.zlo) < LATERAL_OVERLAP:
                    continue
                if self.held and {e.name, part.name} & self.z_contacts and self.held.name in (e.name, part.name):
                    continue         # the held part presses down on it: a vertical contact
                other = self.parts.get(e.name)
                if part.state == PartState.MATED and other is not None and other.state == PartState.MATED:
                    continue         # mated parts stand in each other's holes
                hosts = {m.host.name for m in self.matings}
                if self.held and self.held.name in (e.name, part.name) and {e.name, part.name} & hosts:
                    continue         # the held part going into its host
                depth = _penetration(hit, part.shape)
                if depth > 0.001:
                    out.append((part.name, e.name, depth))
        return out

    def off_table(self) -> list[str]:
        return [p.name for p in list(self.parts.values()) + list(self.obstacles.values())
                if not self.layout.on_table(*p.position)]


def extent_along(shape: pymunk.Shape, center: pymunk.Vec2d, u: tuple[float, float]) -> float:
    """How far the shape reaches from `center` along unit vector u."""
    body = body_of(shape)
    if isinstance(shape, pymunk.Poly):
        return max((body.local_to_world(v) - center).dot(u) for v in shape.get_vertices())
    offset = shape.offset if isinstance(shape, pymunk.Circle) else (0.0, 0.0)
    return shape.radius + (body.local_to_world(offset) - center).dot(u)


def body_of(shape: pymunk.Shape) -> pymunk.Body:
    """The body a shape of the cell is on (every one is on one)."""
    if shape.body is None:
        raise OperationError("a shape of the cell is on no body")
    return shape.body


def _overlap_centre(a: pymunk.Shape, b: pymunk.Shape) -> tuple[float, float]:
    """The centre of where two footprints' bounding boxes overlap (where one bears on the other)."""
    ba, bb = a.bb, b.bb
    return ((max(ba.left, bb.left) + min(ba.right, bb.right)) / 2, (max(ba.bottom, bb.bottom) + min(ba.top, bb.top)) / 2)


def _penetration(hit: pymunk.ShapeQueryInfo, shape: pymunk.Shape) -> float:
    """How deep two overlapping shapes interpenetrate; coincident shapes (no contact normal) count
    by the overlap of their bounding boxes."""
    pts = hit.contact_point_set.points
    depth = -min(p.distance for p in pts) if pts else 0.0
    if depth == 0.0 and hit.contact_point_set.normal == (0, 0):
        a, b = shape.bb, hit.shape.bb
        depth = max(0.0, min(a.right, b.right) - max(a.left, b.left), 0.0)
        depth = min(depth, max(0.0, min(a.top, b.top) - max(a.bottom, b.bottom)))
    return depth


def _arbiters(body: pymunk.Body) -> list[pymunk.Arbiter]:
    out: list[pymunk.Arbiter] = []
    body.each_arbiter(out.append)
    return out
