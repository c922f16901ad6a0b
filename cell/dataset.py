"""Simulated failure traces for the seed's four learning problems, written in the UCI format.

Each example runs the problem's operation once in a fresh cell, either nominally or with one injected
fault, and keeps the 15 force/torque samples after the failure was detected (or, when nothing was
detected, the last 15 samples of the operation). Labels are those of the UCI Robot Execution Failures
files; with attributes, the same traces in the same order are also labelled by failure type,
collision type and part status, one file per attribute.
"""
from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from functools import partial
from pathlib import Path

import numpy as np

from skil.data import write_examples

from .faults import Fault, inject
from .kinematics import Pose, WorkspaceError
from .monitor import Monitor
from .server import SPEED, OperationalServer

ATTRIBUTES = ("failure_type", "collision_type", "part_status")


@dataclass(frozen=True)
class Problem:
    name: str
    uci: str                         # the UCI file of this problem
    classes: dict[str, float]        # label -> share of the examples


PROBLEMS = {
    "approach-grasp": Problem("approach-grasp", "lp1",
                              {"normal": 0.24, "collision": 0.19, "fr_collision": 0.18, "obstruction": 0.39}),
    "transfer": Problem("transfer", "lp2",
                        {"normal": 0.2, "front_col": 0.2, "back_col": 0.2, "right_col": 0.2, "left_col": 0.2}),
    "approach-ungrasp": Problem("approach-ungrasp", "lp4",
                                {"normal": 0.21, "collision": 0.61, "obstruction": 0.18}),
    "motion-with-part": Problem("motion-with-part", "lp5",
                                {"normal": 0.2, "bottom_collision": 0.2, "bottom_obstruction": 0.2,
                                 "collision_in_part": 0.2, "collision_in_tool": 0.2}),
}

EXTRA_CLASSES = ("slip", "bump")     # faults any problem can be asked for besides its own classes

# every example starts with pal_2 in the pallet system and a part presented by each feeder
SCENE_PALLET = "pal_2"
SCENE_FEED = (("feeder_sp", "sp_o1"), ("feeder_cb", "cb_o1"))
GRASP_SCENES = (("gp_1", "sp_o1"), ("gp_2", "cb_o1"), ("gp_3", "peg_o2"), ("gp_3", "p_o4"))
CARRY_SCENES = (("gp_1", "sp_o1"), ("gp_2", "cb_o1"), ("gp_3", "peg_o2"))
PLACES = ("fix_1", {"x": 110, "y": 290}, {"x": -20, "y": 225}, {"x": 160, "y": 150})   # clear spots on the table


@dataclass
class Example:
    trace: np.ndarray                # 15 x 6 integer counts
    labels: dict[str, str]
    detected: bool
    simulated: float
    info: dict[str, object] = field(default_factory=dict)


def _mix(problem: Problem, n: int, rng: np.random.Generator) -> list[str]:
    """n labels in the problem's proportions (largest remainder), in a random order."""
    names = list(problem.classes)
    shares = np.array([problem.classes[c] for c in names]) * n
    counts = np.floor(shares).astype(int)
    for i in np.argsort(-(shares - counts))[: n - counts.sum()]:
        counts[i] += 1
    labels = [c for c, k in zip(names, counts) for _ in range(k)]
    rng.shuffle(labels)
    return labels


def _random_start(server: OperationalServer, goal: Pose, rng: np.random.Generator,
                  dist: tuple[float, float] = (0.08, 0.16), dz: tuple[float, float] = (0.04, 0.08)) -> Pose:
    for _ in range(50):
        a = rng.uniform(0, 2 * math.pi)
        d = rng.uniform(*dist)
        p = Pose(goal.x + d * math.cos(a), goal.y + d * math.sin(a), goal.z + rng.uniform(*dz), goal.theta)
        try:
            server.world.kin.check(p)
            server.world.kin.check(Pose(p.x, p.y, goal.z, goal.theta))
        except WorkspaceError:
            continue
        if server.layout.on_table(p.x, p.y, 0.1):
            return p
    raise RuntimeError("no start pose found in the workspace")


def part_status(server: OperationalServer) -> str:
    """How the held part sits in the jaws now: ok, slightly_moved, moved, or lost (seed 000, section 3)."""
    w = server.world
    if w.held is None:
        return "lost"
    d = w.grasp_displacement()
    return "ok" if d < 0.0015 else "slightly_moved" if d < 0.006 else "moved"


def _collision(rng: np.random.Generator, magnitude: float, moving: bool, side: str, where: str,
               at: tuple[float, float]) -> Fault:
    return Fault("collision", magnitude, side=side, where=where, moving=moving, at=float(rng.uniform(*at)))


SIDES3 = ("back", "left", "right")
TRANSFER_SIDES = {"front_col": "front", "back_col": "back", "right_col": "right", "left_col": "left"}


def fault_for(problem: str, label: str, magnitude: float, rng: np.random.Generator) -> Fault | None:
    """The fault that the UCI class `label` of `problem` names (None for normal), with the random
    choices the real cell varies (side, what is hit, when); ValueError for a class the problem lacks."""
    if problem not in PROBLEMS:
        raise ValueError(f"unknown problem '{problem}' (problems: {', '.join(PROBLEMS)})")
    if label in EXTRA_CLASSES:
        return Fault(label, magnitude, at=float(rng.uniform(0.3, 0.6)))
    if label != "normal" and label not in PROBLEMS[problem].classes:
        raise ValueError(f"problem '{problem}' has no class '{label}'")
    if label == "normal":
        return None
    if problem == "approach-grasp":
        if label == "collision":
            return _collision(rng, magnitude, True, str(rng.choice(SIDES3)), "tool", (0.3, 0.8))
        if label == "fr_collision":
            return _collision(rng, magnitude, False, "front", "tool", (0.55, 0.85))
        return Fault("obstruction", magnitude)
    if problem == "transfer":
        side = TRANSFER_SIDES[label]
        return _collision(rng, magnitude, side != "front", side, str(rng.choice(["tool", "part"])), (0.35, 0.75))
    if problem == "approach-ungrasp":
        if label == "collision":
            moving = bool(rng.random() < 0.6)
            side = str(rng.choice(SIDES3)) if moving else "front"
            return _collision(rng, magnitude, moving, side, str(rng.choice(["tool", "part"])), (0.4, 0.9))
        return Fault("obstruction", magnitude)
    if label == "bottom_collision":
        return _collision(rng, magnitude, False, "front", "bottom", (0.4, 0.7))
    if label == "bottom_obstruction":
        return Fault("obstruction", magnitude)
    moving = bool(rng.random() < 0.5)
    side = str(rng.choice(SIDES3)) if moving else "front"
    return _collision(rng, magnitude, moving, side, label.rsplit("_", 1)[1], (0.35, 0.75))


def labels_of(problem: str, fault: Fault | None, part_status: str) -> dict[str, str]:
    """The classification attributes of a fault met in `problem` (seed 000, section 3), besides behaviour."""
    return {
        "failure_type": "normal" if fault is None else fault.kind,  # collision, obstruction, slip, bump
        "collision_type": "none" if fault is None or fault.kind != "collision" else
        (fault.where if problem == "motion-with-part" else fault.side),
        "part_status": part_status,
    }


def run_example(problem: str, label: str, magnitude: float, seed: int | Sequence[int],
                on_sample: Callable[[Monitor], object] | None = None) -> Example:
    """Run one example of `problem` with the fault that `label` names (none for normal);
    `on_sample(monitor)` is called after every sensor sample (for animations)."""
    if problem not in PROBLEMS:
        raise ValueError(f"unknown problem '{problem}' (problems: {', '.join(PROBLEMS)})")
    rng = np.random.default_rng(seed)
    server = OperationalServer(seed=int(rng.integers(2 ** 31)))
    server.stage(pallet=SCENE_PALLET, feed=SCENE_FEED, settle=0)
    if on_sample is not None:
        server.monitor.listeners.append(on_sample)
    if problem == "approach-grasp":
        tool, part = GRASP_SCENES[rng.integers(len(GRASP_SCENES))]
        server.stage(tool=tool, settle=0)
        goal = server.location(part)
        server.stage(pose=_random_start(server, goal, rng))
        fault = fault_for(problem, label, magnitude, rng)
        goals = server.path("approach", part)
        op = partial(server.approach, part)
        speed = SPEED["approach"]
    else:
        tool, part = CARRY_SCENES[rng.integers(len(CARRY_SCENES))]
        server.stage(tool=tool, hold=part, settle=0)
        if problem == "transfer":
            place = PLACES[rng.integers(len(PLACES))]
            dest = server.location(place)
            z = rng.uniform(0.10, 0.18)
            dest = Pose(dest.x, dest.y, z, dest.theta)
            server.stage(pose=_random_start(server, dest, rng, dist=(0.15, 0.3), dz=(0.0, 0.0)))
            fault = fault_for(problem, label, magnitude, rng)
            goals = server.path("transfer", place)
            op = partial(server.transfer, place)
            speed = SPEED["transfer"]
        elif problem == "approach-ungrasp":
            place = PLACES[rng.integers(len(PLACES))]
            goal = server.location(place)
            server.stage(pose=_random_start(server, goal, rng, dist=(0.05, 0.12), dz=(0.03, 0.07)))
            fault = fault_for(problem, label, magnitude, rng)
            goals = server.path("approach", place)
            op = partial(server.approach, place)
            speed = SPEED["approach"]
        else:
            start = server.world.pose()
            a = rng.uniform(0, 2 * math.pi)
            mid = Pose(0.05 + rng.uniform(-0.1, 0.15), 0.25 + rng.uniform(-0.05, 0.08), rng.uniform(0.12, 0.16),
                       start.theta)
            d = rng.uniform(0.12, 0.2)
            goal = Pose(mid.x + d * math.cos(a), mid.y + d * math.sin(a), mid.z - rng.uniform(0.03, 0.05), mid.theta)
            try:
                server.world.kin.check(goal)
            except WorkspaceError:
                goal = Pose(mid.x - d * math.cos(a), mid.y - d * math.sin(a), goal.z, goal.theta)
            server.stage(pose=mid)
            fault = fault_for(problem, label, magnitude, rng)
            goals = [goal]
            op = partial(server.move, goal)
            speed = SPEED["transfer"]
    if label == "slip" and server.world.held is None:
        raise ValueError(f"problem '{problem}' carries no part to slip")
    info = inject(server, fault, goals, rng, speed) if fault else {}
    t0 = server.world.t
    result = op()
    trace = result.event_trace()
    status = part_status(server) if problem != "approach-grasp" else "none"
    labels = {"behaviour": label, **labels_of(problem, fault, status)}
    checks = {"overlaps": server.world.overlaps(), "off_table": server.world.off_table()}
    return Example(trace, labels, result.event_sample is not None, server.world.t - t0,
                   {"result": result.reason, "checks": checks, **info})


def generate(problem: str, n: int, seed: int, magnitude: tuple[float, float] = (0.3, 1.0),
             classes: Sequence[str] | None = None) -> list[Example]:
    """n examples of `problem`, reproducible from `seed`; `classes` replaces the problem's class mix
    by equal shares of the classes named (its own, or slip and bump)."""
    if problem not in PROBLEMS:
        raise ValueError(f"unknown problem '{problem}' (problems: {', '.join(PROBLEMS)})")
    mix = PROBLEMS[problem]
    if classes:
        unknown = [c for c in classes if c not in mix.classes and c not in EXTRA_CLASSES]
        if unknown:
            raise ValueError(f"problem '{problem}' has no class '{unknown[0]}' "
                             f"(classes: {', '.join(list(mix.classes) + list(EXTRA_CLASSES))})")
        mix = Problem(problem, mix.uci, {c: 1.0 / len(classes) for c in classes})
    rng = np.random.default_rng(seed)
    labels = _mix(mix, n, rng)
    mags = rng.uniform(magnitude[0], magnitude[1], n)
    return [run_example(problem, lab, float(m), [seed, i]) for i, (lab, m) in enumerate(zip(labels, mags))]


def attribute_path(out: Path, attribute: str) -> Path:
    """lp2.data.txt -> lp2.part_status.data.txt (the attribute goes before the first dot)."""
    stem, dot, rest = out.name.partition(".")
    return out.with_name(f"{stem}.{attribute}{dot}{rest}")


def write(examples: list[Example], out: str | Path, attributes: bool = False) -> list[str]:
    """Write the behaviour labels to `out` and, with attributes, one more file per attribute."""
    out = Path(out)
    traces = np.asarray([e.trace for e in examples], dtype=float)
    write_examples(out, traces, [e.labels["behaviour"] for e in examples])
    files = [str(out)]
    if attributes:
        for a in ATTRIBUTES:
            p = attribute_path(out, a)
            write_examples(p, traces, [e.labels[a] for e in examples])
            files.append(str(p))
    return files
