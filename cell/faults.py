"""Fault injection: the seeds' external exceptions as parameterised, seeded events with graded magnitude.

A fault is data (`Fault`); `inject` turns it into bodies, events and changes in the world before an
operation runs along its planned path. Magnitude 1 is a clear case; towards 0 the fault fades into the
nominal behaviour (lighter, slower objects; softer obstructions; smaller offsets).
"""
from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from typing import TYPE_CHECKING

import numpy as np

from .errors import FaultError
from .kinematics import Pose
from .layout import PartType
from .world import Part, Push, World, body_of, extent_along

if TYPE_CHECKING:
    from .server import OperationalServer

KINDS = ("collision", "obstruction", "misplaced_part", "missing_part", "defective_part", "missing_tool",
         "wrong_tool", "slip", "bump", "feeder_jam")
SIDES = ("front", "back", "left", "right")
WHERE = ("tool", "part", "bottom")
THROWN_OBJECT_GONE = 1.0      # s after a moving object hits, when it has left the work area


@dataclass(frozen=True)
class Fault:
    kind: str
    magnitude: float = 1.0
    side: str = "front"           # collision: where the object comes from, relative to the motion
    where: str = "tool"           # collision: what it hits (tool, part, bottom of the part)
    moving: bool = False          # collision: a moving object (thrown, pushed) rather than one in the way
    at: float = 0.6               # fraction of the motion when it happens / where the object stands
    target: str | None = None     # the part, feeder or tool place concerned
    direction: float | None = None  # misplacement or bump direction (rad, table axes); None: random

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise FaultError(f"unknown fault kind '{self.kind}' (kinds: {', '.join(KINDS)})")
        if not 0.0 <= self.magnitude <= 1.0:
            raise FaultError(f"fault magnitude {self.magnitude} is outside [0, 1]")
        if self.side not in SIDES:
            raise FaultError(f"unknown collision side '{self.side}'")
        if self.where not in WHERE:
            raise FaultError(f"unknown collision place '{self.where}'")

    def as_dict(self) -> dict[str, object]:
        return asdict(self)


def _box_type(size: float, height: float, mass: float) -> PartType:
    return PartType("unexpected_object", "box", (size, size), height, mass, "", size)


def _sideways_path(start: Pose, goals: list[Pose]) -> list[Pose]:
    """The first stretch of the path that moves sideways (the whole way for a transfer, which is
    given as points along its joint-space path; the across leg of an approach)."""
    points: list[Pose] = []
    prev = start
    for g in goals:
        sideways = math.hypot(g.x - prev.x, g.y - prev.y) > max(1e-3, 0.5 * abs(g.z - prev.z))
        if sideways:
            points = points or [prev]
            points.append(g)
        elif points:
            break
        prev = g
    if len(points) < 2 or _length(points) < 0.02:
        return [start, Pose(start.x + 0.1 * math.cos(start.theta), start.y + 0.1 * math.sin(start.theta), start.z,
                            start.theta)]
    return points


def _length(points: Sequence[Pose]) -> float:
    return sum(math.hypot(b.x - a.x, b.y - a.y) for a, b in zip(points, points[1:]))


def _along(points: list[Pose], f: float) -> tuple[Pose, tuple[float, float]]:
    """The point at fraction f of a sideways path's length, and the unit direction of travel there."""
    goal = f * _length(points)
    for a, b in zip(points, points[1:]):
        d = math.hypot(b.x - a.x, b.y - a.y)
        if goal <= d or b is points[-1]:
            u = min(goal / d, 1.0) if d > 0 else 0.0
            return (Pose(a.x + u * (b.x - a.x), a.y + u * (b.y - a.y), a.z + u * (b.z - a.z), a.theta),
                    ((b.x - a.x) / d, (b.y - a.y) / d) if d > 0 else (1.0, 0.0))
        goal -= d
    raise ValueError("empty path")


def _side_vector(direction: tuple[float, float], side: str) -> tuple[float, float]:
    dx, dy = direction
    return {"front": (dx, dy), "back": (-dx, -dy), "left": (-dy, dx), "right": (dy, -dx)}[side]


def _path_time(start: Pose, goals: list[Pose], vmax: float, amax: float) -> float:
    """About how long the path takes: its length at full speed, plus the time to speed up and slow
    down in each leg (a new leg where the path turns by more than 20 degrees; a transfer's points
    along its joint-space path make one leg)."""
    t, prev = 0.0, start
    heading: tuple[float, ...] | None = None
    for g in goals:
        step = (g.x - prev.x, g.y - prev.y, g.z - prev.z)
        d = math.sqrt(sum(c * c for c in step))
        if d == 0:
            continue
        unit = tuple(c / d for c in step)
        if heading is None or sum(a * b for a, b in zip(unit, heading)) < math.cos(math.radians(20)):
            t += vmax / amax
        t += d / vmax
        heading, prev = unit, g
    return t


def _band(world: World, fault: Fault, z_path: float, rng: np.random.Generator) -> tuple[float | None, float]:
    """(bottom, top) of an object that hits what `fault.where` names when the tool is at height z;
    bottom None means the object stands on whatever is below it."""
    held = world.held
    band = (world.cal.band_low, world.cal.band_high)
    if held is None or fault.where == "tool":
        hi = z_path + (world.tool.tcp if world.tool else 0.05)
        if held is None:
            return None, z_path + rng.uniform(band[0], band[1]) * (hi - z_path)
        lo = max(z_path, held.entity.zhi - world.z + z_path) + 0.001
        return lo, lo + rng.uniform(band[0], band[1]) * (hi - lo)
    bottom = z_path - world.hang + world.slip
    if fault.where == "bottom":
        return None, bottom + rng.uniform(0.005, max(0.0055, min(0.009, 0.6 * held.type.height)))
    top = min(bottom + rng.uniform(0.4, 0.8) * held.type.height, z_path - 0.001)
    return None, max(top, bottom + 0.005)


def _stand(world: World, obj: Part, lo: float | None, hi: float) -> None:
    """Give an object its height interval: from `lo` (or what lies under it) up to `hi`."""
    support = world._support(obj.shape, hi - 0.004, exclude=(obj.entity,))
    obj.entity.zlo = support if lo is None else lo
    obj.entity.zhi = hi
    world.low_zone = max(world.low_zone, hi + 0.05)


def inject(server: OperationalServer, fault: Fault, goals: list[Pose], rng: np.random.Generator,
           speed: tuple[float, float] = (0.3, 1.2)) -> dict[str, object]:
    """Prepare `fault` in the server's world for an operation about to follow `goals`.

    Returns a description of what was done (for the record)."""
    w = server.world
    cal = w.cal
    m = fault.magnitude
    start = w.pose()
    t0 = w.t
    info: dict[str, object] = {"fault": fault.as_dict()}
    if fault.kind == "collision":
        path = _sideways_path(start, goals)
        mass = cal.collision_mass_min + cal.collision_mass_span * m
        if not fault.moving and fault.side == "front" and w.held is None and _descends(goals):
            info.update(_in_the_descent(w, fault, goals))
        elif not fault.moving:
            where, direction = _along(path, fault.at)
            obj = w.add_part(f"object_{len(w.obstacles) + 1}", _box_type(0.03, 1.0, mass), (where.x, where.y), 0.0,
                             kind="obstacle", angle=rng.uniform(0, math.pi))
            # the fainter the fault, the further the object stands off the path (down to a graze)
            perp = (-direction[1], direction[0])
            target = w.held.shape if (fault.where != "tool" and w.held) else \
                (w.tool_shapes[0] if w.tool else None)
            reach = (extent_along(target, body_of(target).position, perp) if target is not None else 0.02) + 0.015
            off = float(rng.choice([-1.0, 1.0])) * (1.0 - m) * 0.9 * reach
            # stand it on the path where it touches nothing else (moving back towards the start)
            for f in np.arange(fault.at, 0.2, -0.05):
                point, direction = _along(path, f)
                perp = (-direction[1], direction[0])
                cx = point.x + off * perp[0]
                cy = point.y + off * perp[1]
                obj.body.position = (cx, cy)
                w.space.reindex_shapes_for_body(obj.body)
                lo, hi = _band(w, fault, point.z, rng)
                _stand(w, obj, lo, hi)
                if not _touches(w, obj):
                    break
            info.update(object=obj.name, mass=round(mass, 3), at=[round(cx, 4), round(cy, 4)],
                        heights=[round(obj.entity.zlo, 4), round(hi, 4)])
        else:
            speed_rel = cal.thrown_speed_min + cal.thrown_speed_span * m
            t_hit = t0 + fault.at * _path_time(start, goals, *speed)
            direction = _along(path, fault.at)[1]

            def launch(world: World, fault: Fault = fault, direction: tuple[float, float] = direction,
                       speed_rel: float = speed_rel, mass: float = mass, rng: np.random.Generator = rng) -> None:
                if not world.tool_shapes:
                    return          # the tool is gone by now (the operation ended before the throw)
                u = _side_vector(direction, fault.side)
                target = world.held.shape if (fault.where != "tool" and world.held) else world.tool_shapes[0]
                center = world.wrist.position
                reach = extent_along(target, center, u)
                lo, hi = _band(world, fault, world.z, rng)
                size = 0.03
                pos = (center.x + u[0] * (reach + size * 0.75 + 0.004), center.y + u[1] * (reach + size * 0.75 + 0.004))
                obj = world.add_part(f"object_{len(world.obstacles) + 1}", _box_type(size, 1.0, mass), pos, 0.0,
                                     kind="obstacle")
                world._drop_friction(obj)
                _stand(world, obj, max(0.0, hi - 0.06) if lo is None else lo, hi)
                obj.entity.bears = False       # in flight: it bounces off the tool, nothing comes to rest on it
                v = world.wrist.velocity
                obj.body.velocity = (v.x - u[0] * speed_rel, v.y - u[1] * speed_rel)

                def leaves(wd: World, o: Part = obj) -> None:
                    if o.name in wd.obstacles:
                        wd.remove_part(o.name)

                # a thrown object flies past and leaves the work area: a second after the hit it is
                # gone (long after the 15 samples a trace keeps), where one standing in the way stays
                world.events.append((world.t + THROWN_OBJECT_GONE, leaves))
                world.events.sort(key=lambda e: e[0])

            w.events.append((t_hit, launch))
            w.events.sort(key=lambda e: e[0])
            info.update(mass=round(mass, 3), speed=round(speed_rel, 3), time=round(t_hit - t0, 3))
    elif fault.kind == "obstruction":
        goal = goals[-1]
        stiffness = 10 ** (cal.obstruction_log_k_min + cal.obstruction_log_k_span * m)
        held = w.held
        give, yield_load, slope = 0.0, None, (0.0, 0.0)
        if held is not None:
            # something lies where the part is put down; no taller than the part will have come down
            # by the time it is over it, so that it is met from above
            size = 0.03
            # under the part's footprint, not necessarily under its centre (the load then has a moment)
            r, a = cal.obstruction_offset_max * math.sqrt(rng.uniform()), rng.uniform(0, 2 * math.pi)
            x, y = goal.x + r * math.cos(a), goal.y + r * math.sin(a)
            bottom = goal.z - w.hang
            prev = goals[-2] if len(goals) > 1 else start
            run = math.hypot(goal.x - prev.x, goal.y - prev.y)
            reach = held.type.radius + size
            still_to_come = (prev.z - goal.z) * (1.0 if run <= reach else reach / run)
            rigid = min((0.002 + 0.012 * m) * rng.uniform(0.6, 1.0), 0.7 * still_to_come)
            # it may lie tilted: its top first gives under a light load until it lies flat
            give = min(cal.obstruction_give_max * rng.uniform(), 0.7 * still_to_come - rigid)
            height = rigid + give
            tilt, b = cal.obstruction_slope_max * rng.uniform(), rng.uniform(0, 2 * math.pi)
            slope = (tilt * math.cos(b), tilt * math.sin(b))
        else:
            # something lies under a finger at the grasp position
            side = rng.choice([-1.0, 1.0])
            c, s = math.cos(goal.theta), math.sin(goal.theta)
            off = side * (w.jaw / 2 + 0.005)
            x, y = goal.x - s * off, goal.y + c * off
            size = 0.016
            bottom = goal.z
            height = (cal.obstruction_height_min + cal.obstruction_height_span * m) * rng.uniform(0.6, 1.0)
            # a finger meets it on an edge, which it slides off when pressed hard enough
            yield_load = cal.obstruction_yield_min + cal.obstruction_yield_span * rng.uniform()
        obj = w.add_part(f"object_{len(w.obstacles) + 1}", _box_type(size, 1.0, 2.0), (x, y), 0.0,
                         kind="obstacle")
        support = w._support(obj.shape, bottom + 1e-4, exclude=(obj.entity,))
        obj.entity.zlo, obj.entity.zhi = support, max(support, bottom) + height
        obj.entity.stiffness, obj.entity.yield_load, obj.entity.slope = stiffness, yield_load, slope
        if give > 0:
            obj.entity.give, obj.entity.give_stiffness = give, cal.obstruction_give_load / give
        w._drop_friction(obj)
        obj.body.body_type = obj.body.KINEMATIC
        info.update(object=obj.name, stiffness=round(stiffness), top=round(obj.entity.zhi, 4))
        if yield_load is not None:
            info.update(yield_load=round(yield_load, 1))
        if give > 0:
            info.update(give_mm=round(give * 1000, 2))
    elif fault.kind == "misplaced_part":
        part = _target_part(w, fault)
        ang = rng.uniform(0, 2 * math.pi) if fault.direction is None else fault.direction
        d = 0.002 + 0.013 * m
        part.body.position = (part.body.position.x + d * math.cos(ang), part.body.position.y + d * math.sin(ang))
        w.space.reindex_shapes_for_body(part.body)
        info.update(part=part.name, offset_mm=round(d * 1000, 2))
    elif fault.kind == "missing_part":
        part = _target_part(w, fault)
        w.remove_part(part.name)
        info.update(part=part.name)
    elif fault.kind == "defective_part":
        part = _target_part(w, fault)
        part.oversize = 0.0002 + 0.0013 * m
        info.update(part=part.name, oversize_mm=round(part.oversize * 1000, 3))
    elif fault.kind in ("missing_tool", "wrong_tool"):
        place = fault.target or next(p for p, t in w.tool_at.items() if t)
        if fault.kind == "missing_tool":
            if w.tool_at.get(place):
                w.space.remove(w.stored_tool_shapes.pop(place))
                w.tool_at[place] = None
        else:
            other = next(p for p, t in w.tool_at.items() if t and p != place)
            here, there = w.tool_at.get(place), w.tool_at[other]
            if here is None or there is None:
                raise FaultError(f"wrong_tool: tool place '{place}' holds no tool to swap with '{other}'")
            for p in (place, other):
                w.space.remove(w.stored_tool_shapes.pop(p))
            w.tool_at[place], w.tool_at[other] = there, here
            w._store_tool_shape(there, place)
            w._store_tool_shape(here, other)
        info.update(place=place, now=w.tool_at.get(place))
    elif fault.kind == "slip":
        if w.held is None:
            raise FaultError("slip: the robot holds no part")
        weight = w.held.type.mass * 9.81
        scale = weight / w.grip_capacity * (1.6 - 1.3 * m)
        t_slip = t0 + fault.at * _path_time(start, goals, *speed)

        def weaken(world: World, scale: float = scale) -> None:
            world.grip_scale = scale
            world._set_grip_limits()

        w.events.append((t_slip, weaken))
        w.events.sort(key=lambda e: e[0])
        info.update(grip_scale=round(scale, 4), time=round(t_slip - t0, 3))
    elif fault.kind == "bump":
        ang = rng.uniform(0, 2 * math.pi) if fault.direction is None else fault.direction
        force = 30 + 250 * m
        dur = rng.uniform(0.08, 0.25)
        t_bump = t0 + fault.at * _path_time(start, goals, *speed)
        w.pushes.append(Push("link2", t_bump, dur, (force * math.cos(ang), force * math.sin(ang))))
        info.update(force=round(force, 2), duration=round(dur, 3), time=round(t_bump - t0, 3))
    elif fault.kind == "feeder_jam":
        feeder = fault.target or "feeder_sp"
        if feeder not in w.layout.resources or w.layout.resources[feeder].kind != "feeder":
            raise FaultError(f"feeder_jam: '{feeder}' is not a feeder")
        w.jammed.add(feeder)
        info.update(feeder=feeder)
    return info


def _descends(goals: list[Pose]) -> bool:
    """Whether the path ends going straight down (an approach's last leg)."""
    return len(goals) > 1 and math.hypot(goals[-1].x - goals[-2].x, goals[-1].y - goals[-2].y) < 1e-3 \
        and goals[-2].z - goals[-1].z > 0.01


def _in_the_descent(w: World, fault: Fault, goals: list[Pose]) -> dict[str, object]:
    """A front collision of an empty gripper going down: a fixed object lies in front of it, on
    what it goes down to and between the open jaws, and the palm meets its top `fault.at` of the way
    down (early, while the descent still speeds up). Its top gives way by the calibrated stiffness."""
    tool = w._attached("a collision in the descent")
    top_leg, goal = goals[-2], goals[-1]
    size = min(0.03, 0.6 * tool.jaw[1])          # clear of the fingers, which straddle it
    obj = w.add_part(f"object_{len(w.obstacles) + 1}", _box_type(size, 1.0, 2.0), (goal.x, goal.y), 0.0,
                     kind="obstacle", angle=goal.theta)
    met = top_leg.z - (1.0 - fault.at) * (top_leg.z - goal.z)     # the tool centre point's height then
    _stand(w, obj, None, met + tool.finger_length)
    obj.entity.stiffness = 10 ** (w.cal.front_log_k_min + w.cal.front_log_k_span * fault.magnitude)
    w._drop_friction(obj)
    obj.body.body_type = obj.body.KINEMATIC
    return {"object": obj.name, "stiffness": round(obj.entity.stiffness), "top": round(obj.entity.zhi, 4)}


def _touches(world: World, obj: Part) -> bool:
    """Whether the object overlaps anything that shares its heights."""
    for hit in world._query_all(obj.shape):
        e = getattr(hit.shape, "entity", None)
        if e is not None and e is not obj.entity and e.kind not in ("tool", "finger") and \
                min(e.zhi, obj.entity.zhi) - max(e.zlo, obj.entity.zlo) > 0:
            return True
    return False


def _target_part(world: World, fault: Fault) -> Part:
    if fault.target in world.parts:
        return world.parts[fault.target]
    at = [p for p in world.parts.values() if p.place == fault.target and p.state != "held"]
    if not at:
        raise FaultError(f"{fault.kind}: no part '{fault.target}' (nor one resting at it)")
    return at[0]


