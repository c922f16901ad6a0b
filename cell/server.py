"""The operational server: elementary operations as guarded moves that report what happened."""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .errors import OperationError
from .kinematics import Pose
from .layout import Layout, load_layout
from .monitor import TRACE_LENGTH, Monitor, compile_condition
from .sensors import ForceTorqueSensor
from .world import FINGER_LEN, RESTING, World, _filter

ROBOT_OPERATIONS = ("approach", "depart", "transfer", "insert", "attach_tool", "detach_tool", "dwell")
GRIPPER_OPERATIONS = ("grasp", "ungrasp")
FEEDER_OPERATIONS = ("feed",)

SPEED = {"approach": (0.15, 0.8), "depart": (0.15, 0.8), "transfer": (0.30, 1.2), "insert": (0.015, 0.2)}
DEFAULT_GUARD = {"any": [{"sensor": "dFxy", "op": ">", "value": 50},
                         {"sensor": "dFz", "op": "<", "value": -50},
                         {"sensor": "dFz", "op": ">", "value": 50},
                         {"sensor": "dTxy", "op": ">", "value": 60}]}
INSERT_GUARD = {"any": [{"sensor": "dFz", "op": "<", "value": -150}, {"sensor": "dFxy", "op": ">", "value": 80}]}
APPROACH_CLEARANCE = 0.003      # m above the surface where an approach with a part ends
AT_TOLERANCE = 0.004


@dataclass
class OperationResult:
    """What an elementary operation did."""
    operation: str
    resource: str
    args: dict
    status: str                  # done | stopped
    reason: str                  # completed, condition text, timeout, holding, jaws_closed, no_tool, ...
    pose: Pose
    start_sample: int
    end_sample: int
    event_sample: int | None
    trace: np.ndarray
    sensors: dict = field(default_factory=dict)

    @property
    def ok(self) -> bool:
        return self.status == "done"

    def event_trace(self) -> np.ndarray:
        """The TRACE_LENGTH samples after the detection; without one, the last TRACE_LENGTH samples."""
        if self.event_sample is None:
            return self.trace[-TRACE_LENGTH:]
        i = self.event_sample + 1 - self.start_sample
        return self.trace[i:i + TRACE_LENGTH]

    def to_dict(self) -> dict:
        return {"operation": self.operation, "resource": self.resource, "args": self.args,
                "status": self.status, "reason": self.reason, "pose": self.pose.as_dict(),
                "samples": [self.start_sample, self.end_sample], "event_sample": self.event_sample,
                "sensors": self.sensors}


class OperationalServer:
    """Runs elementary operations on the simulated cell, one at a time."""

    def __init__(self, layout: Layout | None = None, seed: int = 0):
        self.layout = layout or load_layout()
        self.world = World(self.layout)
        self.rng = np.random.default_rng(seed)
        self.sensor = ForceTorqueSensor(self.layout.sensor, self.rng)
        self.monitor = Monitor(self.world, self.sensor)
        self.robot = self.layout.robot.name
        for _ in range(3):
            self.monitor.sample()

    def stage(self, tool: str | None = None, hold: str | None = None, pose: Pose | None = None,
              settle: int = 5):
        """Set up a scenario directly: attach `tool`, grasp the part `hold` where it lies, move to `pose`."""
        w = self.world
        if tool is not None and (w.tool is None or w.tool.name != tool):
            if w.tool is not None:
                raise OperationError(f"stage: {self.robot} already carries '{w.tool.name}'")
            w.take_tool(tool)
        if hold is not None:
            part = w.parts.get(hold)
            if part is None:
                raise OperationError(f"stage: unknown part '{hold}'")
            w.teleport(self.location(hold))
            w.hold(part)
        if pose is not None:
            w.teleport(pose)
        for _ in range(settle):
            self.monitor.sample()

    # ------------------------------------------------------------ dispatch
    def operators(self, resource: str) -> tuple[str, ...]:
        """The elementary operations a resource offers."""
        if resource == self.robot:
            return ROBOT_OPERATIONS
        if resource in self.layout.tools:
            return GRIPPER_OPERATIONS
        r = self.layout.resources.get(resource)
        if r is None:
            raise OperationError(f"unknown resource '{resource}'")
        return FEEDER_OPERATIONS if r.kind in ("feeder", "pallet_system") else ()

    def execute(self, resource: str, operation: str, **args) -> OperationResult:
        """Ask `resource` to perform `operation`; raises OperationError if it cannot be asked."""
        ops = self.operators(resource)
        if operation not in ops:
            offers = ", ".join(ops) if ops else "no operations"
            raise OperationError(f"resource '{resource}' has no operation '{operation}' (it offers {offers})")
        if resource in self.layout.tools and (self.world.tool is None or self.world.tool.name != resource):
            raise OperationError(f"gripper '{resource}' is not attached to {self.robot}")
        if operation == "feed":
            return self.feed(resource, **args)
        return getattr(self, operation)(**args)

    # ------------------------------------------------------------ locations
    def location(self, target) -> Pose:
        """The pose where the current tool (and held part) would work at `target`."""
        w = self.world
        if isinstance(target, Pose):
            return target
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
            axial = sub == "" and host is not None and (host.type.axial_hole or (held and held.type.axial_hole))
            if host is not None and (sub in host.type.holes or axial):
                p = host.body.local_to_world(host.type.holes[sub]) if sub else host.body.position
                z = host.entity.zhi + (w.hang + APPROACH_CLEARANCE if held else 0.05)
                return Pose(p.x, p.y, z, host.body.angle if not held else w.wrist.angle)
            if owner in self.layout.pallets and sub in self.layout.pallets[owner].slots:
                return self._surface_pose(self._slot_xy(owner, sub), owner)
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
            present = [p for p in w.parts.values() if p.state != "held" and p.place == name]
            part = present[0] if present else None
        if part is not None and not held:
            x, y = part.position
            return Pose(x, y, part.entity.zlo + grasp_height(part), part.body.angle)
        if name in self.layout.resources:
            return self._surface_pose(self.layout.resources[name].center, name)
        raise OperationError(f"unknown location '{name}'")

    def _slot_xy(self, pallet, slot):
        sys = next(r for r in self.layout.resources.values() if r.kind == "pallet_system")
        off = self.layout.pallets[pallet].slots[slot]
        return sys.center[0] + off[0], sys.center[1] + off[1]

    def _surface_pose(self, xy, name) -> Pose:
        w = self.world
        r = self.layout.resources.get(name)
        if r is not None and r.kind == "pallet_system" or name in self.layout.pallets:
            top = w.entities[w.pallet].zhi if w.pallet else self.layout.resources["pal_sys"].height
        else:
            top = r.height if r is not None else 0.0
        if w.held:
            return Pose(xy[0], xy[1], top + w.hang + APPROACH_CLEARANCE, w.wrist.angle)
        return Pose(xy[0], xy[1], top + 0.02, w.wrist.angle)

    def path(self, operation: str, target=None, height: float | None = None) -> list[Pose]:
        """The reference poses a motion operation will go through (checked against the workspace)."""
        w = self.world
        now = w.pose()
        if operation == "depart":
            z = self.layout.robot.safe_z if height is None else now.z + height
            goals = [Pose(now.x, now.y, z, now.theta)]
        else:
            goal = self.location(target)
            if operation == "transfer":
                goals = [Pose(goal.x, goal.y, now.z if height is None else height, goal.theta)]
            elif operation == "approach":
                goals = [Pose(goal.x, goal.y, now.z, goal.theta), goal]
                if math.hypot(goal.x - now.x, goal.y - now.y) < 1e-3:
                    goals = [goal]
            else:
                goals = [goal]
        for i, g in enumerate(goals):
            w.kin.check(g, what=f"{operation} target '{target}'" if target is not None else operation)
        return goals

    # ------------------------------------------------------------ guarded moves
    def _guarded(self, operation, args, goals, guard, timeout, speed) -> OperationResult:
        w, m = self.world, self.monitor
        cond = compile_condition(guard) if isinstance(guard, dict) else guard
        m.set_baseline()
        start = m.count
        vmax, amax = speed
        reason, event = "completed", None
        plan = 0.0
        t_end = w.t + (timeout if timeout is not None else 1e9)
        for goal in goals:
            w.command(goal, vmax, amax, what=operation)
            plan = w.ref.duration
            if timeout is None:
                t_end = w.t + 2 * plan + 1.0
            settled = 0
            while True:
                m.sample()
                if cond(m):
                    event = m.count - 1
                    reason = f"condition: {cond.text}"
                    break
                if w.t >= t_end:
                    reason = "timeout"
                    event = m.count - 1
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
        status = "done" if event is None else "stopped"
        return self._result(operation, self.robot, args, status, reason, start, event)

    def _result(self, operation, resource, args, status, reason, start, event) -> OperationResult:
        m = self.monitor
        return OperationResult(operation, resource, args, status, reason, self.world.pose(), start, m.count,
                               event, m.window(start, m.count), m.snapshot())

    def approach(self, target, guard=None, timeout=None) -> OperationResult:
        goals = self.path("approach", target)
        return self._guarded("approach", {"target": str(target)}, goals, guard or DEFAULT_GUARD, timeout,
                             SPEED["approach"])

    def transfer(self, target, height=None, guard=None, timeout=None) -> OperationResult:
        goals = self.path("transfer", target, height)
        return self._guarded("transfer", {"target": str(target)}, goals, guard or DEFAULT_GUARD, timeout,
                             SPEED["transfer"])

    def depart(self, height=None, guard=None, timeout=None) -> OperationResult:
        goals = self.path("depart", None, height)
        return self._guarded("depart", {}, goals, guard or DEFAULT_GUARD, timeout, SPEED["depart"])

    def move(self, goal: Pose, guard=None, timeout=None, operation="transfer") -> OperationResult:
        """A guarded straight-line move to an explicit pose (used by the motion-with-part problem)."""
        self.world.kin.check(goal, what=f"{operation} target")
        return self._guarded(operation, {"target": goal.as_dict()}, [goal], guard or DEFAULT_GUARD,
                             timeout, SPEED["transfer"])

    def dwell(self, samples: int = TRACE_LENGTH) -> OperationResult:
        """Hold still for a number of sensor samples."""
        start = self.monitor.count
        for _ in range(samples):
            self.monitor.sample()
        return self._result("dwell", self.robot, {"samples": samples}, "done", "completed", start, None)

    def insert(self, target, depth=None, guard=None, timeout=None) -> OperationResult:
        """Push the held part down into the hole `target` ('object/hole') until seated or jammed."""
        w = self.world
        if w.held is None:
            raise OperationError(f"insert '{target}': {self.robot} holds no part")
        owner, _, hole = str(target).partition("/")
        host = w.parts.get(owner)
        axial = hole == "" and (host is not None and host.type.axial_hole or w.held.type.axial_hole)
        if host is None or hole not in host.type.holes and not axial:
            raise OperationError(f"insert: unknown hole '{target}'")
        fit = self.layout.fits.get((w.held.type.name, host.type.name))
        if fit is None:
            raise OperationError(f"insert: a {w.held.type.name} does not fit into a {host.type.name} "
                                 f"('{target}')")
        xy = host.body.local_to_world(host.type.holes[hole]) if hole else host.body.position
        d = fit.depth if depth is None else depth
        now = w.pose()
        goal = Pose(now.x, now.y, host.entity.zhi - d + w.hang, now.theta)
        w.kin.check(goal, what=f"insert target '{target}'")
        w.set_insertion(host, (xy.x, xy.y), fit.clearance, d)
        res = self._guarded("insert", {"target": str(target)}, [goal], guard or INSERT_GUARD, timeout,
                            SPEED["insert"])
        if res.ok:
            res.reason = "seated"
        return res

    # ------------------------------------------------------------ gripper
    def grasp(self) -> OperationResult:
        """Close the jaws; holds the part between the fingers if there is one that fits."""
        w, m = self.world, self.monitor
        if w.tool is None:
            raise OperationError(f"grasp: no gripper attached to {self.robot}")
        if w.held is not None:
            raise OperationError(f"grasp: {w.tool.name} already holds '{w.held.name}'")
        start = m.count
        m.set_baseline()
        part = self._part_between_fingers()
        for _ in range(5):
            m.sample()
        if part is not None and w.tool.jaw[0] <= part.type.grasp_width <= w.tool.jaw[1]:
            w.hold(part)
            reason = "holding"
        else:
            w.set_jaw(w.tool.jaw[0])
            reason = "jaws_closed"
        for _ in range(5):
            m.sample()
        return self._result("grasp", w.tool.name, {}, "done" if reason == "holding" else "stopped", reason,
                            start, None)

    def _part_between_fingers(self):
        w = self.world
        z, jaw = w.z, w.jaw
        for part in list(w.parts.values()) + list(w.obstacles.values()):
            if part.state == "held":
                continue
            local = w.wrist.world_to_local(part.body.position)
            half_along = (part.type.size[0] / 2) if part.type.shape == "box" else part.type.size[0] / 2
            half_across = part.type.grasp_width / 2
            rel = part.body.angle - w.wrist.angle
            if part.type.shape == "box" and abs(math.sin(rel)) > 0.5:
                continue        # the part lies across the jaws
            if abs(local.y) + half_across <= jaw / 2 + 1e-4 and abs(local.x) <= half_along and \
                    part.entity.zlo < z + FINGER_LEN and part.entity.zhi > z:
                return part
        return None

    def ungrasp(self) -> OperationResult:
        w, m = self.world, self.monitor
        if w.tool is None:
            raise OperationError(f"ungrasp: no gripper attached to {self.robot}")
        start = m.count
        m.set_baseline()
        part = w.held
        if part is not None and w.insertion and w._hole_state()[3] and part.entity.zlo < w.insertion[0].entity.zhi:
            w.release(on_support=part.entity.zlo)
            part.state, part.place = "inserted", w.insertion[0].name
            part.body.body_type = part.body.KINEMATIC
            part.shape.filter = _filter(RESTING)
            w._drop_friction(part)
            w.clear_insertion()
        elif part is not None:
            drop = part.entity.zlo
            w.release()
            if drop - part.entity.zlo > 0.005:
                part.state = "fallen"
            else:
                part.place = self._place_of(part)
        else:
            w.set_jaw(w.tool.jaw[1])
        w.clear_insertion()
        for _ in range(8):
            m.sample()
        return self._result("ungrasp", w.tool.name, {}, "done", "released" if part else "opened", start, None)

    def _place_of(self, part) -> str:
        x, y = part.position
        for r in self.layout.resources.values():
            if r.kind != "magazine" and abs(x - r.center[0]) <= r.size[0] / 2 and abs(y - r.center[1]) <= r.size[1] / 2:
                return r.name
        return "table"

    # ------------------------------------------------------------ tools
    def _tool_place_here(self):
        p = self.world.pose()
        best = min((r for r in self.layout.resources.values() if r.kind == "tool_place"),
                   key=lambda r: math.hypot(p.x - r.center[0], p.y - r.center[1]))
        dist = math.hypot(p.x - best.center[0], p.y - best.center[1])
        if dist > AT_TOLERANCE:
            raise OperationError(f"the flange is not at a tool place (the nearest, '{best.name}', is "
                                 f"{dist * 1000:.0f} mm away)")
        return best

    def attach_tool(self) -> OperationResult:
        """Lock the tool that sits in the tool place under the flange."""
        w, m = self.world, self.monitor
        if w.tool is not None:
            raise OperationError(f"attach_tool: {self.robot} already carries '{w.tool.name}'")
        place = self._tool_place_here()
        start = m.count
        m.set_baseline()
        name = w.tool_at.get(place.name)
        if name is None:
            reason, status = "no_tool", "stopped"
        else:
            tool = self.layout.tools[name]
            if abs(w.z - (place.height + tool.tcp)) > AT_TOLERANCE:
                raise OperationError(f"attach_tool: the flange is {abs(w.z - place.height - tool.tcp) * 1000:.0f} mm "
                                     f"from the tool in '{place.name}'")
            w.space.remove(w.stored_tool_shapes.pop(place.name))
            w.tool_at[place.name] = None
            w.z -= tool.tcp          # the pose now refers to the new tool centre point
            w.ref = type(w.ref)(w.pose(), w.pose(), w.t, 0.1, 1.0)
            w.attach_tool(name)
            reason, status = "locked", "done"
        for _ in range(8):
            m.sample()
        return self._result("attach_tool", self.robot, {"place": place.name}, status, reason, start, None)

    def detach_tool(self) -> OperationResult:
        w, m = self.world, self.monitor
        if w.tool is None:
            raise OperationError(f"detach_tool: {self.robot} carries no tool")
        if w.held is not None:
            raise OperationError(f"detach_tool: {w.tool.name} still holds '{w.held.name}'")
        place = self._tool_place_here()
        if w.tool_at.get(place.name):
            raise OperationError(f"detach_tool: '{place.name}' already holds '{w.tool_at[place.name]}'")
        if abs(w.z - place.height) > AT_TOLERANCE:
            raise OperationError(f"detach_tool: the tool is {abs(w.z - place.height) * 1000:.0f} mm above "
                                 f"'{place.name}'")
        start = m.count
        m.set_baseline()
        tool = w.tool
        w.detach_tool()
        w.tool_at[place.name] = tool.name
        w._store_tool_shape(tool.name, place.name)
        w.z += tool.tcp
        w.ref = type(w.ref)(w.pose(), w.pose(), w.t, 0.1, 1.0)
        for _ in range(8):
            m.sample()
        return self._result("detach_tool", self.robot, {"place": place.name}, "done", "unlocked", start, None)

    # ------------------------------------------------------------ feeders
    def feed(self, resource: str, pallet: str | None = None) -> OperationResult:
        """A feeder presents its next part; the pallet system brings `pallet` in."""
        w, m = self.world, self.monitor
        r = self.layout.resources[resource]
        start = m.count
        if r.kind == "pallet_system":
            if pallet not in r.pallets:
                raise OperationError(f"feed: pallet system '{resource}' has no pallet '{pallet}'")
            w.exchange_pallet(pallet)
            status, reason = "done", "pallet_in"
        elif w.presence(resource):
            status, reason = "stopped", "occupied"
        elif w.feeder_stock.get(resource, r.stock) <= 0 or resource in w.jammed:
            status, reason = "stopped", "jammed" if resource in w.jammed else "stock_empty"
        else:
            w.feeder_stock[resource] = w.feeder_stock.get(resource, r.stock) - 1
            ptype = self.layout.part_types[r.part_type]
            w.add_part(w.new_object_name(r.part_type), ptype, r.center, r.height, state="pocket", place=resource)
            status, reason = "done", "presented"
        for _ in range(10):
            m.sample()
        return self._result("feed", resource, {"pallet": pallet} if pallet else {}, status, reason, start, None)


def grasp_height(part) -> float:
    """Height of the tool centre point above a part's bottom when the jaws hold it."""
    h = part.type.height
    return max(min(0.5 * h, 0.015), h - FINGER_LEN + 0.003)    # the part's top stays clear of the palm
