"""The operational server: elementary operations as guarded moves that report what happened.

`run(ElementaryOperation)` executes one operation of the vocabulary in `cell.operation`; `check`
says, before anything moves, whether the cell can execute it at all (the resource, the operation,
its arguments, the reach). Each operation ends with an `OperationResult` whose `outcome` is an
`Outcome`. The motions also take named targets (a station, a part, a pallet slot, a hole) or poses,
which the dataset generator uses to stage its scenes.
"""
from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, TypedDict

import numpy as np

from .errors import OperationError, WorkspaceError
from .kinematics import Pose
from .layout import Fit, Layout, PartType, ResourceSpec, ToolSpec, load_layout
from .monitor import TRACE_LENGTH, Condition, Monitor, Readings, compile_condition
from .operation import (
    NAME,
    OPERATIONS,
    POSITION,
    TRAJECTORY,
    Argument,
    ElementaryOperation,
    OperationStatus,
    Outcome,
    is_number,
    is_position,
    is_trajectory,
)
from .sensors import Camera, ForceTorqueSensor
from .world import MATE_SEARCH, RESTING, JointReference, Mating, Part, PartState, World, _filter

# where a motion goes: a pose; a position [X, Y, Z, Roll] (mm, degrees); {"x", "y"[, "z", "theta"]} in mm; a name
Target = Pose | str | Sequence[float] | Mapping[str, float]
# what stops a guarded motion: a compiled condition, or one as data ({"sensor": "dFz", "op": ">", "value": 50}, ...)
Guard = Condition | dict[str, Any]


class BodyRecord(TypedDict):
    """A part's body as the simulation has it (`OperationalServer.inspect`)."""
    type: str                   # its part type
    state: PartState
    place: str
    bottom: list[float]         # the pose of its bottom centre [X, Y, Z, Roll] (mm, degrees)


SPEED = {"approach": (0.15, 0.8), "depart": (0.15, 0.8), "transfer": (0.30, 1.2), "insert": (0.02, 0.2)}
DEFAULT_GUARD = {"any": [{"sensor": "dFxy", "op": ">", "value": 50},
                         {"sensor": "dFz", "op": "<", "value": -50},
                         {"sensor": "dFz", "op": ">", "value": 50},
                         {"sensor": "dTxy", "op": ">", "value": 60}]}
INSERT_GUARD = {"any": [{"sensor": "dFz", "op": "<", "value": -150}, {"sensor": "dFxy", "op": ">", "value": 80}]}
APPROACH_CLEARANCE = 0.003      # m above the surface where an approach with a part ends
ENTRY_CLEARANCE = 0.005         # m above the highest feature where an insertion slows down
ENGAGE = 0.001                  # m two features must overlap in height to meet in an insertion
SEAT_TOLERANCE = 0.001          # m between a seated part's bottom and what holds it up
AT_TOLERANCE = 0.004
FOLLOW_START = 0.002, math.radians(2.0)   # m, rad: how near the arm a path to follow must start
RELEASE_MARGIN = 50.0           # counts: how much harder a contact a motion leaves may press before it stops
SETTLE_SAMPLES, SETTLED = 60, 12.0   # settle: wait at most 60 samples for the load to vary by 12 counts or less
TARE_SAMPLES = 5                # the sensor is zeroed on the mean of this many samples
IDLE_SAMPLES = TRACE_LENGTH     # a resource operation that moves nothing lasts one trace
PALLET_SAMPLES = 95             # the pallet system takes 2 s to exchange a pallet


@dataclass
class OperationResult:
    """What an elementary operation did."""
    operation: str
    resource: str
    args: dict[str, object]
    outcome: Outcome
    reason: str                  # the outcome in words, with the condition that stopped a move
    pose: Pose
    start_sample: int
    end_sample: int
    event_sample: int | None
    trace: np.ndarray
    sensors: Readings = field(default_factory=dict)
    request: ElementaryOperation | None = None    # the operation as asked, when run from the vocabulary

    @property
    def ok(self) -> bool:
        return self.outcome.ok

    @property
    def status(self) -> OperationStatus:
        return OperationStatus.DONE if self.ok else OperationStatus.STOPPED

    def event_trace(self) -> np.ndarray:
        """The TRACE_LENGTH samples after the detection; without one, the last TRACE_LENGTH samples."""
        if self.event_sample is None:
            return self.trace[-TRACE_LENGTH:]
        i = self.event_sample + 1 - self.start_sample
        return self.trace[i:i + TRACE_LENGTH]

    def to_dict(self) -> dict[str, object]:
        return {"operation": self.operation, "resource": self.resource, "args": self.args,
                "outcome": self.outcome.value, "reason": self.reason, "pose": self.pose.as_dict(),
                "samples": [self.start_sample, self.end_sample], "event_sample": self.event_sample,
                "sensors": self.sensors}


@dataclass(frozen=True)
class Leg:
    """One straight (or joint-space) stretch of a guarded move, or a given path (`path`: poses
    one sensor period apart, x y z theta in SI) ending at `goal`."""
    goal: Pose
    speed: tuple[float, float]
    guard: Condition
    joint: bool = False
    path: np.ndarray | None = None


class OperationalServer:
    """Runs elementary operations on the simulated cell, one at a time."""

    def __init__(self, layout: Layout | None = None, seed: int = 0) -> None:
        self.layout = layout or load_layout()
        self.world = World(self.layout)
        self.rng = np.random.default_rng(seed)
        self.sensor = ForceTorqueSensor(self.layout.sensor, self.rng, drift=self.world.cal.offset_drift)
        # the cameras draw their noise apart, so that looking changes no force/torque trace
        self.cameras = [Camera(spec, np.random.default_rng([seed, i + 1])) for i, spec in enumerate(self.layout.cameras)]
        self.monitor = Monitor(self.world, self.sensor)
        self.robot = self.layout.robot.name
        self._guards = {"default": compile_condition(DEFAULT_GUARD), "insert": compile_condition(INSERT_GUARD)}
        # conditions every guarded motion also stops on, besides its own guards (an online anomaly
        # detector watching the signals: recovery_ebl.adaptive)
        self.watchers: list[Condition] = []
        for _ in range(3):
            self.monitor.sample()

    def stage(self, tool: str | None = None, hold: str | None = None, pose: Pose | None = None,
              settle: int = 5, pallet: str | None = None, feed: tuple[tuple[str, str], ...] = ()) -> None:
        """Set up a scenario directly: bring `pallet` in, let feeders present the named parts
        (`feed`: (feeder, name) pairs), attach `tool`, grasp the part `hold` where it lies, move to `pose`."""
        w = self.world
        if pallet is not None and w.pallet != pallet:
            if w.pallet is not None:
                w.unload_pallet()
            w.load_pallet(pallet)
        for feeder, name in feed:
            self._present(feeder, name)
        if tool is not None and (w.tool is None or w.tool.name != tool):
            if w.tool is not None:
                raise OperationError(f"stage: {self.robot} already carries '{w.tool.name}'")
            w.take_tool(tool)
        if hold is not None:
            part = w.parts.get(hold)
            if part is None:
                raise OperationError(f"stage: unknown part '{hold}'")
            w.teleport(self.location(hold))
            for _ in range(TARE_SAMPLES):
                self.monitor.sample()
            self.monitor.tare(TARE_SAMPLES)     # as grasp does
            w.hold(part)
        if pose is not None:
            w.teleport(pose)
        for _ in range(settle):
            self.monitor.sample()

    # ------------------------------------------------------------ the vocabulary
    def resource_kind(self, resource: str) -> str:
        """The kind of a resource (a key of OPERATIONS); OperationError for an unknown one."""
        if resource == self.robot:
            return "robot"
        if resource in self.layout.tools:
            return "gripper"
        r = self.layout.resources.get(resource)
        if r is None:
            raise OperationError(f"unknown resource '{resource}'")
        return r.kind

    def operators(self, resource: str) -> tuple[str, ...]:
        """The elementary operations a resource offers."""
        return tuple(OPERATIONS.get(self.resource_kind(resource), {}))

    def check(self, op: ElementaryOperation, static: bool = False) -> None:
        """Refuse, before anything moves, an operation this cell cannot execute: an unknown resource,
        an operation the resource lacks, arguments of the wrong kind or number, unknown names, a
        target out of reach, a gripper that is not attached (`static`: all but the last, which
        depends on the operations before it)."""
        offered = OPERATIONS.get(self.resource_kind(op.resource), {})
        if op.operation not in offered:
            raise OperationError(f"{op}: resource '{op.resource}' has no operation '{op.operation}' "
                                 f"(it offers {', '.join(offered) or 'none'})")
        kinds = offered[op.operation]
        if len(op.arguments) != len(kinds):
            raise OperationError(f"{op}: {op.operation} takes {len(kinds)} argument(s), not {len(op.arguments)}")
        for kind, value in zip(kinds, op.arguments):
            if kind == POSITION:
                if not (is_position(value) and len(value) == 4 and all(is_number(v) for v in value)):
                    raise OperationError(f"{op}: {value!r} is not a position [X, Y, Z, Roll]")
                try:
                    self.world.kin.check(Pose.from_position(value), what=f"{op}: target")
                except WorkspaceError as exc:
                    raise WorkspaceError(str(exc)) from None
            elif kind == TRAJECTORY:
                self._check_trajectory(op, value)
            elif kind == NAME and not isinstance(value, str):
                raise OperationError(f"{op}: {value!r} is not a name")
        name = op.arguments[0] if op.arguments else None
        if op.operation in ("attach_tool", "detach_tool") and name not in self.layout.tools:
            raise OperationError(f"{op}: '{name}' is not a tool of this cell")
        if op.operation in ("load_pallet", "unload_pallet") and name not in self.layout.resources[op.resource].pallets:
            raise OperationError(f"{op}: '{name}' is not a pallet of {op.resource}")
        if not static and self.resource_kind(op.resource) == "gripper" and \
                (self.world.tool is None or self.world.tool.name != op.resource):
            raise OperationError(f"{op}: gripper '{op.resource}' is not attached to {self.robot}")

    def _check_trajectory(self, op: ElementaryOperation, value: Argument) -> None:
        if not (is_trajectory(value) and len(value) >= 2 and
                all(isinstance(p, tuple) and len(p) == 4 and all(is_number(v) for v in p) for p in value)):
            raise OperationError(f"{op.operation}: a trajectory is two or more positions [X, Y, Z, Roll]")
        for i, point in enumerate(value):
            try:
                self.world.kin.check(Pose.from_position(point), what=f"{op.operation}: trajectory point {i}")
            except WorkspaceError as exc:
                raise WorkspaceError(str(exc)) from None

    def run(self, op: ElementaryOperation, guard: Guard | None = None, timeout: float | None = None) -> OperationResult:
        """Execute one elementary operation (checked first; OperationError if it cannot be asked)."""
        self.check(op)
        result: OperationResult
        if op.operation in ("transfer", "approach", "depart", "insert"):
            result = getattr(self, op.operation)(Pose.from_position(op.position_argument()), guard=guard, timeout=timeout)
        elif op.operation in ("grasp", "ungrasp", "attach_tool", "detach_tool"):
            result = getattr(self, op.operation)(op.name_argument())
        elif op.operation == "dwell":
            result = self.dwell()
        elif op.operation == "follow":
            result = self.follow(op.trajectory_argument(), guard=guard, timeout=timeout)
        else:
            result = getattr(self, op.operation)(op.resource, op.name_argument())
        result.request = op
        return result

    def execute(self, resource: str, operation: str, *arguments: Argument | list[float]) -> OperationResult:
        """`run` of ElementaryOperation(operation, resource, arguments), positions given as lists."""
        args = tuple(tuple(a) if isinstance(a, list) else a for a in arguments)
        return self.run(ElementaryOperation(operation, resource, args))

    # ------------------------------------------------------------ locations
    def location(self, target: object) -> Pose:
        """The pose where the current tool (and held part) would work at `target`: a Pose, a
        position [X, Y, Z, Roll] (mm, degrees), {"x", "y"[, "z", "theta"]} in mm, or a name."""
        w = self.world
        if isinstance(target, Pose):
            return target
        if isinstance(target, (tuple, list)):
            return Pose.from_position(target)
        if isinstance(target, dict):
            try:
                xy = (target["x"] / 1000, target["y"] / 1000)
            except (KeyError, TypeError):
                raise OperationError(f"location {target!r} needs numeric x and y (mm)") from None
            if "z" not in target:
                return self._surface_pose(xy, None)
            return Pose(xy[0], xy[1], target["z"] / 1000, math.radians(target.get("theta", 0.0)))
        name = str(target)
        held = w.held
        if "/" in name:
            owner, sub = name.split("/", 1)
            host = w.parts.get(owner)
            if host is not None and (sub in host.type.holes or sub == "" and host.type.axial_hole_depth):
                p = host.body.local_to_world(_feature(host.type, sub)) if sub else host.body.position
                z = host.entity.zhi + (w.hang + APPROACH_CLEARANCE if held else 0.05)
                return Pose(p.x, p.y, z, host.body.angle if not held else w.wrist.angle)
            if owner in self.layout.pallets and sub in self.layout.pallets[owner].slots:
                return self._surface_pose(self.layout.slot_xy(owner, sub), owner)
            raise OperationError(f"unknown location '{name}'")
        if name in self.layout.resources and self.layout.resources[name].kind == "tool_place":
            r = self.layout.resources[name]
            if w.tool:
                return Pose(r.center[0], r.center[1], r.height, 0.0)
            stored = w.tool_at.get(name)
            tcp = self.layout.tools[stored].tcp if stored else max(t.tcp for t in self.layout.tools.values())
            return Pose(r.center[0], r.center[1], r.height + tcp, 0.0)
        part = w.parts.get(name)
        if part is None and name in self.layout.resources and not held:
            present = [p for p in w.parts.values() if p.state != PartState.HELD and p.place == name]
            part = present[0] if present else None
        if part is not None and not held:
            x, y = part.position
            return Pose(x, y, part.entity.zlo + part.type.grasp_height, part.body.angle)
        if name in self.layout.resources:
            return self._surface_pose(self.layout.resources[name].center, name)
        raise OperationError(f"unknown location '{name}'")

    def _surface_pose(self, xy: Sequence[float], name: str | None) -> Pose:
        w = self.world
        r = self.layout.resources.get(name) if name is not None else None
        if r is not None and r.kind == "pallet_system" or name in self.layout.pallets:
            top = w.entities[w.pallet].zhi if w.pallet else (r.height if r is not None else 0.0)
        else:
            top = r.height if r is not None else 0.0
        if w.held:
            return Pose(xy[0], xy[1], top + w.hang + APPROACH_CLEARANCE, w.wrist.angle)
        return Pose(xy[0], xy[1], top + 0.02, w.wrist.angle)

    def path(self, operation: str, target: object = None, height: float | None = None) -> list[Pose]:
        """The poses a motion operation will go through (checked against the workspace); a transfer,
        which moves in joint space, is given as points along its way, a trajectory as its points."""
        w = self.world
        if operation == "follow":
            if not is_trajectory(target):
                raise OperationError(f"follow: {target!r} is not a trajectory")
            return [Pose.from_position(p) for p in target[1:]]
        now = w.pose()
        what = f"{operation} target '{target}'" if target is not None else operation
        if operation == "depart":
            if target is None:
                goals = [Pose(now.x, now.y, self.layout.robot.safe_z if height is None else now.z + height, now.theta)]
            else:
                goal = self.location(target)
                # a retreat turns the tool only once it is out: up at its roll (a part grasped the
                # other way round by a recovery would turn in its pocket), then the turn
                goals = [goal] if abs(goal.theta - now.theta) < math.radians(1.0) else \
                    [Pose(goal.x, goal.y, goal.z, now.theta), goal]
        else:
            goal = self.location(target)
            if operation == "transfer":
                goal = Pose(goal.x, goal.y, goal.z if height is None and _positional(target) else
                            (now.z if height is None else height), goal.theta)
                w.kin.check(goal, what=what)
                q = w.kin.inverse(now.x, now.y, near=w.joints())
                return JointReference(w.kin, now, goal, q, 0.0, 1.0, 1.0).path()
            if operation == "approach":
                goals = [Pose(goal.x, goal.y, now.z, goal.theta), goal]
                if math.hypot(goal.x - now.x, goal.y - now.y) < 1e-3:
                    goals = [goal]
            else:
                goals = [goal]
        for g in goals:
            w.kin.check(g, what=what)
        return goals

    # ------------------------------------------------------------ guarded moves
    def _guard(self, guard: Guard | None, default: str) -> Condition:
        if guard is None:
            return self._guards[default]
        return guard if isinstance(guard, Condition) else compile_condition(guard)

    def _guarded(self, operation: str, args: dict[str, object], legs: list[Leg], timeout: float | None,
                 rebase: bool = True) -> OperationResult:
        w, m = self.world, self.monitor
        w.seated = False
        if rebase:
            m.set_baseline()
        start = m.count
        outcome, reason = Outcome.COMPLETED, "completed"
        event: int | None = None
        t_end = w.t + (timeout if timeout is not None else 1e9)
        for leg in legs:
            if leg.path is not None:
                w.follow(leg.path)
            else:
                w.command(leg.goal, *leg.speed, what=operation, joint=leg.joint)
            if timeout is None:
                t_end = w.t + 2 * w.ref.duration + 1.0
            goal, cond = leg.goal, leg.guard
            settled = 0
            while True:
                m.sample()
                hit = cond if cond(m) else next((c for c in self.watchers if c(m)), None)
                if hit is not None:
                    event = m.count - 1
                    outcome, reason = Outcome.GUARD, f"condition: {hit.text}"
                    break
                if w.t >= t_end:
                    event = m.count - 1
                    outcome, reason = Outcome.TIMEOUT, "timeout"
                    break
                if w.ref.done(w.t):
                    tp = w.pose()
                    if math.hypot(tp.x - goal.x, tp.y - goal.y) < 5e-4 and abs(tp.z - goal.z) < 5e-4:
                        settled += 1
                        if settled >= 2:
                            break
            if event is not None:
                break
        if event is not None:
            w.stop()
            for _ in range(TRACE_LENGTH):
                m.sample()
        return self._result(operation, self.robot, args, outcome, reason, start, event)

    def _result(self, operation: str, resource: str, args: dict[str, object], outcome: Outcome, reason: str, start: int,
                event: int | None = None) -> OperationResult:
        m = self.monitor
        return OperationResult(operation, resource, args, outcome, reason, self.world.pose(), start, m.count,
                               event, m.window(start, m.count), m.snapshot())

    def _idle(self, operation: str, resource: str, args: dict[str, object], outcome: Outcome, reason: str,
              samples: int = IDLE_SAMPLES) -> OperationResult:
        """A resource operation during which the arm holds still and the sensors keep sampling."""
        start = self.monitor.count
        self.monitor.set_baseline()
        for _ in range(samples):
            self.monitor.sample()
        return self._result(operation, resource, args, outcome, reason, start)

    def approach(self, target: Target, guard: Guard | None = None, timeout: float | None = None) -> OperationResult:
        """Fine motion to a grasp or release position: across at the current height, then down
        (with the jaws opened wide if they hold nothing, ready to grasp)."""
        w = self.world
        w.clear_matings()
        if w.tool is not None and w.held is None and w.jaw < w.tool.jaw[1]:
            w.set_jaw(w.tool.jaw[1])
        legs = [Leg(g, SPEED["approach"], self._guard(guard, "default")) for g in self.path("approach", target)]
        return self._guarded("approach", {"target": _target_text(target)}, legs, timeout)

    def transfer(self, target: Target, height: float | None = None, guard: Guard | None = None,
                 timeout: float | None = None) -> OperationResult:
        """Gross motion to a station, interpolated in joint space (a position keeps its own height;
        a named target is reached at the current height, or at `height`)."""
        self.world.clear_matings()
        goal = self.path("transfer", target, height)[-1]
        leg = Leg(goal, SPEED["transfer"], self._guard(guard, "default"), joint=True)
        return self._guarded("transfer", {"target": _target_text(target)}, [leg], timeout)

    def depart(self, target: Target | None = None, height: float | None = None, guard: Guard | None = None,
               timeout: float | None = None) -> OperationResult:
        """Motion back up: straight to `target` (up at the current roll first, when its roll is
        another), or up to the travel height (or by `height`)."""
        goals = self.path("depart", target, height)
        # a turn on the spot is a joint-space leg (a Cartesian one interpolates the roll along the way)
        legs = [Leg(g, SPEED["depart"], self._guard(guard, "default"), joint=i > 0) for i, g in enumerate(goals)]
        return self._guarded("depart", {"target": _target_text(target)} if target is not None else {}, legs, timeout)

    def move(self, goal: Pose, guard: Guard | None = None, timeout: float | None = None,
             operation: str = "transfer") -> OperationResult:
        """A guarded straight-line move to an explicit pose (used by the motion-with-part problem)."""
        self.world.kin.check(goal, what=f"{operation} target")
        return self._guarded(operation, {"target": goal.as_dict()},
                             [Leg(goal, SPEED["transfer"], self._guard(guard, "default"))], timeout)

    def follow(self, trajectory: Sequence[Sequence[float]], guard: Guard | None = None, timeout: float | None = None,
               rebase: bool = True) -> OperationResult:
        """A guarded motion along a path (a learned motion's rollout): positions [X, Y, Z, Roll]
        one sensor period apart, the first where the arm is now, as the controller measures it
        (OperationError if not). Without `rebase` the guards compare the load with the baseline of
        the operation before (a recovery that starts pressed on what stopped that operation
        judges its forces against the free load from before the contact, not the contact's)."""
        w = self.world
        path = np.array([[p[0] / 1000, p[1] / 1000, p[2] / 1000, math.radians(p[3])] for p in trajectory])
        now = w.pose()
        off = math.dist(path[0, :3], (now.x, now.y, now.z))
        if off > FOLLOW_START[0] or abs(path[0, 3] - now.theta) > FOLLOW_START[1]:
            raise OperationError(f"follow: the trajectory starts {off * 1000:.1f} mm and "
                                 f"{math.degrees(abs(path[0, 3] - now.theta)):.1f} degrees from the arm "
                                 f"(at most {FOLLOW_START[0] * 1000:g} mm, {math.degrees(FOLLOW_START[1]):g})")
        held = w.ref.at(w.t)[0]         # where the controller holds the arm (pressed on something: off it)
        path[0] = (held.x, held.y, held.z, held.theta)
        w.clear_matings()
        goal = Pose(*map(float, path[-1]))
        cond = self._guard(guard, "default")
        leg = Leg(goal, SPEED["transfer"], cond if rebase else self._releasing(cond), path=path)
        return self._guarded("follow", {"target": _target_text(goal), "samples": len(path)}, [leg], timeout,
                             rebase)

    def _releasing(self, guard: Condition) -> Condition:
        """`guard` for a motion that starts in a contact, judged against the baseline from before
        it: armed once the contact has let go (the guard holds no longer), and until then tripping
        only if the load moves further from the baseline than it was at the start (the contact
        pressing harder rather than letting go)."""
        m = self.monitor
        start = float(np.linalg.norm(m.last - m.base))
        armed = [not guard(m)]

        def test(monitor: Monitor) -> bool:
            if armed[0]:
                return guard(monitor)
            if not guard(monitor):
                armed[0] = True
                return False
            return float(np.linalg.norm(monitor.last - monitor.base)) > start + RELEASE_MARGIN
        return Condition(f"{guard.text} once released", test, guard.discrete)

    def settle(self, most: int = SETTLE_SAMPLES, spread: float = SETTLED) -> int:
        """Hold still until the load has stopped ringing (the last 5 samples within `spread` counts
        of each other), at most `most` samples; the guards' baseline stays as it was. Returns the
        samples waited."""
        m = self.monitor
        for waited in range(0, most, 5):
            for _ in range(5):
                m.sample()
            if np.ptp(m.window(m.count - 5, m.count), axis=0).max() <= spread:
                return waited + 5
        return most

    def dwell(self, samples: int = TRACE_LENGTH) -> OperationResult:
        """Hold still for a number of sensor samples."""
        return self._idle("dwell", self.robot, {"samples": samples}, Outcome.COMPLETED, "completed", samples)

    def insert(self, target: Target, guard: Guard | None = None, timeout: float | None = None) -> OperationResult:
        """Compliant motion that mates the held part at `target` (the tool centre point when the
        part is in place): down at approach speed to just above the features it meets there (the
        holes it goes into, the parts that go into its holes), then slowly to the target, the holes
        centring it; it stops if it lands on something instead."""
        w = self.world
        if w.held is None:
            raise OperationError(f"insert {_target_text(target)}: {self.robot} holds no part")
        goal = self.location(target)
        w.kin.check(goal, what=f"insert target {_target_text(target)}")
        now = w.pose()
        matings = self.matings_at(goal)
        bottom = goal.z - w.hang + w.slip
        entry_bottom = max((m.host.entity.zhi for m in matings), default=bottom) + ENTRY_CLEARANCE
        entry_z = max(goal.z, entry_bottom + w.hang - w.slip)
        legs = []
        if entry_z < now.z - 1e-3:
            legs.append(Leg(Pose(goal.x, goal.y, entry_z, goal.theta), SPEED["approach"], self._guards["default"]))
        legs.append(Leg(goal, SPEED["insert"], self._guard(guard, "insert")))
        w.set_matings(matings)
        res = self._guarded("insert", {"target": _target_text(target)}, legs, timeout)
        held = w.held
        if res.ok and held is None:
            res.outcome, res.reason = Outcome.DROPPED, "the part left the jaws on the way down"
        elif res.ok and held is not None:
            support = w.held_support(SEAT_TOLERANCE).height
            gap = held.entity.zlo - support
            if gap > SEAT_TOLERANCE:
                res.outcome, res.reason = Outcome.NOT_SEATED, (f"the target was reached, but nothing holds the part "
                                                               f"there: {gap * 1000:.1f} mm above what is under it")
            else:
                w.seated = True
                res.outcome, res.reason = Outcome.SEATED, "seated"
        return res

    def matings_at(self, goal: Pose) -> list[Mating]:
        """The features the held part meets when the tool centre point is at `goal`: its axis in
        holes of other parts, or other parts' axes in its holes, where a fit says they go (none when
        the jaws hold nothing)."""
        w, held = self.world, self.world.held
        out: list[Mating] = []
        if held is None:
            return out
        c, s = math.cos(goal.theta), math.sin(goal.theta)
        gx, gy = w.grasp_offset
        cx, cy = goal.x + c * gx - s * gy, goal.y + s * gx + c * gy
        angle = goal.theta + w.grasp_angle
        bottom = goal.z - w.hang + w.slip      # where the held part's bottom ends
        others = [p for p in w.parts.values() if p is not held and p.state != PartState.HELD]
        if held.type.shape == "cylinder":
            for p in others:
                fit = self.layout.fits.get((held.type.name, p.type.name))
                if fit is None:
                    continue
                for local, depth in _holes(p.type):
                    hx, hy = p.body.local_to_world(local)
                    if math.hypot(hx - cx, hy - cy) <= MATE_SEARCH and p.entity.zhi > bottom + ENGAGE:
                        floor = p.entity.zhi - depth if depth < p.type.height - 1e-9 else None
                        out.append(Mating(p, (0.0, 0.0), local, self._clearance(held, p, (hx, hy), others, fit), floor))
        ca, sa = math.cos(angle), math.sin(angle)
        for local, depth in _holes(held.type):
            hx, hy = cx + ca * local[0] - sa * local[1], cy + sa * local[0] + ca * local[1]
            for p in others:
                fit = self.layout.fits.get((p.type.name, held.type.name))
                if fit is None or p.type.shape != "cylinder":
                    continue
                if math.hypot(p.position[0] - hx, p.position[1] - hy) <= MATE_SEARCH and p.entity.zhi > bottom + ENGAGE:
                    floor = p.entity.zhi - depth if depth < held.type.height - 1e-9 else None
                    out.append(Mating(p, local, (0.0, 0.0), fit.clearance, floor))
        return out

    def _clearance(self, held: Part, host: Part, xy: tuple[float, float], others: list[Part], fit: Fit) -> float:
        """The held part's diametral clearance in the host's hole at xy: the fit's, unless the hole is
        made for another part that stands in it or ends in it (a peg under a plate resting on it),
        and so is as wide as that part and its own fit."""
        for p in others:
            if p is not host and p.type.shape == "cylinder" and p.state == PartState.MATED and \
                    math.hypot(p.position[0] - xy[0], p.position[1] - xy[1]) <= MATE_SEARCH and \
                    p.entity.zhi > host.entity.zlo - ENGAGE and p.entity.zlo < host.entity.zhi:
                own = self.layout.fits.get((p.type.name, host.type.name))
                return max(fit.clearance, p.type.size[0] + (own.clearance if own else 0.0) - held.type.size[0])
        return fit.clearance

    # ------------------------------------------------------------ gripper
    def _attached(self, operation: str) -> ToolSpec:
        if self.world.tool is None:
            raise OperationError(f"{operation}: no gripper attached to {self.robot}")
        return self.world.tool

    def grasp(self, obj: str | None = None) -> OperationResult:
        """Close the jaws; holds the part between the fingers if there is one that fits, and
        checks that it is `obj` when one is named."""
        w, m = self.world, self.monitor
        tool = self._attached("grasp")
        if w.held is not None:
            raise OperationError(f"grasp: {tool.name} already holds '{w.held.name}'")
        start = m.count
        m.set_baseline()
        part = self._part_between_fingers(tool)
        for _ in range(TARE_SAMPLES):
            m.sample()
        if part is not None and tool.jaw[0] <= part.type.grasp_width + part.oversize <= tool.jaw[1]:
            m.tare(TARE_SAMPLES)     # zeroed as the jaws close, the part still in its pocket: it then reads its own load
            w.hold(part)
            if obj is None or part.name == obj:
                outcome, reason = Outcome.HOLDING, f"holding {part.name}"
            else:
                outcome, reason = Outcome.WRONG_OBJECT, f"holding {part.name}, not {obj}"
        else:
            w.set_jaw(tool.jaw[0])
            outcome, reason = Outcome.NOTHING_GRASPED, "the jaws closed on nothing"
        for _ in range(IDLE_SAMPLES - TARE_SAMPLES):
            m.sample()
        return self._result("grasp", tool.name, {"object": obj} if obj else {}, outcome, reason, start)

    def _part_between_fingers(self, tool: ToolSpec) -> Part | None:
        w = self.world
        z, jaw = w.z, w.jaw
        for part in list(w.parts.values()) + list(w.obstacles.values()):
            if part.state == PartState.HELD:
                continue
            local = w.wrist.world_to_local(part.body.position)
            half_along = part.type.size[0] / 2
            half_across = part.type.grasp_width / 2
            rel = part.body.angle - w.wrist.angle
            if part.type.shape == "box" and abs(math.sin(rel)) > 0.5:
                continue        # the part lies across the jaws
            if abs(local.y) + half_across <= jaw / 2 + 1e-4 and abs(local.x) <= half_along and \
                    part.entity.zlo < z + tool.finger_length and part.entity.zhi > z:
                return part
        return None

    def ungrasp(self, obj: str | None = None) -> OperationResult:
        """Open the jaws. After a seated insertion the part stays mated where it is; otherwise it
        rests on what is under it (a pallet or feeder keeps it in place). With `obj` named, a jaw
        holding another object is not opened."""
        w, m = self.world, self.monitor
        tool = self._attached("ungrasp")
        start = m.count
        m.set_baseline()
        part = w.held
        args: dict[str, object] = {"object": obj} if obj else {}
        if part is not None and obj is not None and part.name != obj:
            return self._idle("ungrasp", tool.name, args, Outcome.WRONG_OBJECT,
                              f"{tool.name} holds {part.name}, not {obj}")
        if part is None:
            w.set_jaw(tool.jaw[1])
            outcome, reason = Outcome.NOT_HOLDING, "the jaws held nothing"
        elif w.seated:
            place = w.resting_on(part)
            w.release(on_support=part.entity.zlo)
            part.state, part.place = PartState.MATED, place
            part.body.body_type = part.body.KINEMATIC
            part.shape.filter = _filter(RESTING)
            w._drop_friction(part)
            outcome, reason = Outcome.RELEASED, f"released {part.name}, mated with {place}"
        else:
            drop = part.entity.zlo
            w.release()
            if drop - part.entity.zlo > 0.005:
                part.state = PartState.FALLEN
                outcome, reason = Outcome.DROPPED, f"{part.name} fell {1000 * (drop - part.entity.zlo):.0f} mm"
                w.landed(part)
            else:
                self._settle(part)
                outcome, reason = Outcome.RELEASED, f"released {part.name} at {part.place}"
        w.clear_matings()
        w.seated = False
        for _ in range(IDLE_SAMPLES):
            m.sample()
        return self._result("ungrasp", tool.name, args, outcome, reason, start)

    def _settle(self, part: Part) -> None:
        """A released part: in a pallet or on a feeder it is held in its pocket, elsewhere it is free
        (over the discard bin it falls in)."""
        w = self.world
        r = w.landed(part)
        if r is None or r.kind not in ("pallet_system", "feeder"):
            return
        top = w.entities[part.place].zhi if part.place in w.entities else r.height
        if abs(part.entity.zlo - top) < 0.003:
            part.state = PartState.POCKET
            part.body.body_type = part.body.KINEMATIC
            part.shape.filter = _filter(RESTING)
            w._drop_friction(part)

    # ------------------------------------------------------------ tools
    def _tool_place_here(self, operation: str) -> ResourceSpec:
        p = self.world.pose()
        best = min((r for r in self.layout.resources.values() if r.kind == "tool_place"),
                   key=lambda r: math.hypot(p.x - r.center[0], p.y - r.center[1]))
        dist = math.hypot(p.x - best.center[0], p.y - best.center[1])
        if dist > AT_TOLERANCE:
            raise OperationError(f"{operation}: the flange is not at a tool place (the nearest, '{best.name}', "
                                 f"is {dist * 1000:.0f} mm away)")
        return best

    def attach_tool(self, tool: str | None = None) -> OperationResult:
        """Lock the tool that sits in the tool place under the flange (checked to be `tool`)."""
        w = self.world
        if w.tool is not None:
            raise OperationError(f"attach_tool: {self.robot} already carries '{w.tool.name}'")
        place = self._tool_place_here("attach_tool")
        name = w.tool_at.get(place.name)
        args: dict[str, object] = {"place": place.name, **({"tool": tool} if tool else {})}
        if name is None:
            return self._idle("attach_tool", self.robot, args, Outcome.NO_TOOL, f"no tool in {place.name}")
        if tool is not None and name != tool:
            return self._idle("attach_tool", self.robot, args, Outcome.WRONG_TOOL,
                              f"{place.name} holds {name}, not {tool}")
        spec = self.layout.tools[name]
        if abs(w.z - (place.height + spec.tcp)) > AT_TOLERANCE:
            raise OperationError(f"attach_tool: the flange is {abs(w.z - place.height - spec.tcp) * 1000:.0f} mm "
                                 f"from the tool in '{place.name}'")
        w.space.remove(w.stored_tool_shapes.pop(place.name))
        w.tool_at[place.name] = None
        w.z -= spec.tcp          # the pose now refers to the new tool centre point
        w.hold_still()
        w.attach_tool(name)
        return self._idle("attach_tool", self.robot, args, Outcome.LOCKED, f"locked {name}")

    def detach_tool(self, tool: str | None = None) -> OperationResult:
        """Leave the attached tool (checked to be `tool`) in the tool place under it."""
        w = self.world
        if w.tool is None:
            raise OperationError(f"detach_tool: {self.robot} carries no tool")
        if tool is not None and w.tool.name != tool:
            raise OperationError(f"detach_tool {tool}: {self.robot} carries '{w.tool.name}'")
        if w.held is not None:
            raise OperationError(f"detach_tool: {w.tool.name} still holds '{w.held.name}'")
        place = self._tool_place_here("detach_tool")
        if w.tool_at.get(place.name):
            raise OperationError(f"detach_tool: '{place.name}' already holds '{w.tool_at[place.name]}'")
        if abs(w.z - place.height) > AT_TOLERANCE:
            raise OperationError(f"detach_tool: the tool is {abs(w.z - place.height) * 1000:.0f} mm above "
                                 f"'{place.name}'")
        spec = w.tool
        w.detach_tool()
        w.tool_at[place.name] = spec.name
        w._store_tool_shape(spec.name, place.name)
        w.z += spec.tcp
        w.hold_still()
        return self._idle("detach_tool", self.robot, {"place": place.name, "tool": spec.name}, Outcome.UNLOCKED,
                          f"left {spec.name} in {place.name}")

    # ------------------------------------------------------------ feeders, pallets, fixture
    def _present(self, feeder: str, name: str) -> None:
        """Put a part of the feeder's type, called `name`, at the feeder (no checks, no time)."""
        w = self.world
        r = self.layout.resources[feeder]
        if r.part_type is None:
            raise OperationError(f"feed({feeder}, {name}): '{feeder}' feeds no part type")
        if name in w.entities:
            raise OperationError(f"feed({feeder}, {name}): there is already something called '{name}' in the cell")
        w.feeder_stock[feeder] -= 1
        w.add_part(name, self.layout.part_types[r.part_type], r.center, r.height, state=PartState.POCKET, place=feeder)

    def feed(self, feeder: str, obj: str) -> OperationResult:
        """The feeder presents its next part, which is given the name `obj`."""
        w = self.world
        if self.resource_kind(feeder) != "feeder":
            raise OperationError(f"feed: '{feeder}' is not a feeder")
        if obj in w.entities:
            raise OperationError(f"feed({feeder}, {obj}): there is already something called '{obj}' in the cell")
        args: dict[str, object] = {"object": obj}
        if w.presence(feeder):
            return self._idle("feed", feeder, args, Outcome.OCCUPIED, f"a part is already at {feeder}")
        if feeder in w.jammed:
            return self._idle("feed", feeder, args, Outcome.JAMMED, f"{feeder} is jammed")
        if w.feeder_stock[feeder] <= 0:
            return self._idle("feed", feeder, args, Outcome.STOCK_EMPTY, f"{feeder} has no part left")
        self._present(feeder, obj)
        return self._idle("feed", feeder, args, Outcome.PRESENTED, f"{obj} presented")

    def load_pallet(self, system: str, pallet: str) -> OperationResult:
        """The pallet system brings `pallet` in (it must be empty)."""
        w = self.world
        if pallet not in self.layout.resources[system].pallets:
            raise OperationError(f"load_pallet({system}, {pallet}): '{pallet}' is not a pallet of {system}")
        if w.pallet is not None:
            return self._idle("load_pallet", system, {"pallet": pallet}, Outcome.OCCUPIED,
                              f"{system} already holds {w.pallet}")
        w.load_pallet(pallet)
        return self._idle("load_pallet", system, {"pallet": pallet}, Outcome.PALLET_IN, f"{pallet} in",
                          PALLET_SAMPLES)

    def unload_pallet(self, system: str, pallet: str) -> OperationResult:
        """The pallet system takes `pallet` out (with the parts left in it)."""
        w = self.world
        if w.pallet != pallet:
            raise OperationError(f"unload_pallet({system}, {pallet}): {system} holds "
                                 f"{w.pallet or 'no pallet'}")
        w.unload_pallet()
        return self._idle("unload_pallet", system, {"pallet": pallet}, Outcome.PALLET_OUT, f"{pallet} out",
                          PALLET_SAMPLES)

    def configure_fixture(self, fixture: str, product: str) -> OperationResult:
        """Set the fixture's clamps for `product` (refused while it holds parts of another)."""
        w = self.world
        current = w.fixture_product.get(fixture)
        if current not in (None, product) and w.presence(fixture):
            return self._idle("configure_fixture", fixture, {"product": product}, Outcome.OCCUPIED,
                              f"{fixture} holds parts of {current}")
        w.fixture_product[fixture] = product
        return self._idle("configure_fixture", fixture, {"product": product}, Outcome.CONFIGURED,
                          f"{fixture} set for {product}")

    def bin_loose_parts(self) -> list[str]:
        """A person puts every part that lies loose on the table (fallen, or left free outside the
        buffer and the stations) into the discard bin; their names."""
        bin_name = next((r.name for r in self.layout.resources.values() if r.kind == "discard_bin"), None)
        if bin_name is None:
            return []
        loose = sorted(n for n, p in self.world.parts.items()
                       if p.state == PartState.FALLEN or p.state == PartState.FREE and
                       p.place in ("table",) + tuple(self.layout.tools))
        for name in loose:
            self.world.remove_part(name)
            self.world.discarded[name] = bin_name
        return loose

    def remove_unexpected_objects(self) -> list[str]:
        """A person takes every unexpected object out of the cell (the tutor's hand, not an
        operation of the robot); their names."""
        names = sorted(self.world.obstacles)
        for name in names:
            self.world.remove_part(name)
        return names

    # ------------------------------------------------------------ what the cell knows
    def observe(self) -> Readings:
        """The sensors now: presence at the stations, the tool identity and jaw width, the held
        object, the pallet and fixture readers, the arm's pose (mm, degrees), the wrench (counts)
        and what each camera sees (loose_parts:<camera>, foreign_objects:<camera>)."""
        reading = self.monitor.snapshot()
        reading["pose"] = list(self.world.pose().position())
        reading["wrench"] = [int(v) for v in self.monitor.last]
        for camera in self.cameras:
            seen = camera.look(self.world)
            reading[f"loose_parts:{camera.spec.name}"] = seen["loose_parts"]
            reading[f"foreign_objects:{camera.spec.name}"] = seen["foreign_objects"]
        return reading

    def where(self, obj: str) -> tuple[PartState, str] | None:
        """(state, place) of an object in the cell: pocket at a feeder or pallet, held by a tool,
        mated with a part, free or fallen at a place, discarded in a bin; None if the cell has no
        such object."""
        part = self.world.parts.get(obj)
        if part is None:
            if obj in self.world.discarded:
                return PartState.DISCARDED, self.world.discarded[obj]
            stored = next((p for p, items in self.world.pallet_store.items() if any(n == obj for n, *_ in items)), None)
            return (PartState.POCKET, stored) if stored else None
        return part.state, part.place

    def inspect(self) -> dict[str, BodyRecord]:
        """The bodies as the simulation has them (not a sensor): every part's state, place and the
        pose of its bottom centre [X, Y, Z, Roll] (mm, degrees)."""
        out: dict[str, BodyRecord] = {}
        for name, part in self.world.parts.items():
            x, y = part.position
            out[name] = {"type": part.type.name, "state": part.state, "place": part.place,
                         "bottom": [round(x * 1000, 2), round(y * 1000, 2), round(part.entity.zlo * 1000, 2),
                                    round(math.degrees(part.body.angle), 2)]}
        return out


def _positional(target: object) -> bool:
    return isinstance(target, (Pose, tuple, list)) or isinstance(target, dict) and "z" in target


def _target_text(target: object) -> str:
    if isinstance(target, Pose):
        return "[" + ", ".join(f"{v:g}" for v in target.position()) + "]"
    return str(target)


def _feature(ptype: PartType, name: str) -> tuple[float, float]:
    h = ptype.holes[name]
    return (h.x, h.y)


def _holes(ptype: PartType) -> list[tuple[tuple[float, float], float]]:
    """(local position, depth) of a part type's holes, its axial hole included."""
    out: list[tuple[tuple[float, float], float]] = [((h.x, h.y), h.depth) for h in ptype.holes.values()]
    if ptype.axial_hole_depth:
        out.append(((0.0, 0.0), ptype.axial_hole_depth))
    return out
