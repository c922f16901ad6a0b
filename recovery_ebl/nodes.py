"""The task's motions as a graph of nodes (seed 002, Appendix A): nominal nodes, adaptive nodes
learned from a demonstration, and the map from (node, anomaly type) to the adaptive node.

A **nominal node** is one elementary operation of one operator's expansion: the third operation
of every `pick_part_from_pallet` is the same node, whichever part it picks; its motion model is
the operation's kind, its goal the operation's position where the plan runs it (`goal_of`).
Node ids are integers given in the order the plan first meets each node. `determine_successor`
is the next node of the operator's expansion, or None at its end (the plan's next task
operation follows).

An **adaptive node** is made after a demonstration: a unique id, a DMP fitted to the
demonstration (x, y, z in mm, roll in degrees, one per degree of freedom) and the rigid transform
from the goal the failed node had to the demonstration's last pose. Run again, its goal is that
transform applied to the goal the failed node has then (a peg elsewhere on the pallet), its start
wherever the arm is. When it ends, the nominal node that failed chooses its successor, as if no
anomaly had happened.

The key is seed 002's compound key (node id, anomaly type) with one more element, the context:
for the anomalies whose recovery touches the part (a finger on something at a pick, an adapted
motion against a wall) the shape of the part handled (round, square or elongated), else "any".
Seed 002 (Appendix E 1.4) saw an adaptation taught on one object fail on an object of another
shape; the knowledge base knows each part's shape, so such an adaptation is not reused on it.

The graph, the adaptive nodes and the map are frames (`show_frame node_7`, `show_frame
adaptive_node_101`, `show_frame adaptations`); `Adaptations` also saves and loads them as JSON,
so that a campaign keeps what the tutor taught across assemblies.
"""
from __future__ import annotations

import json
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from cell.dmp import DMP, DMPError
from cell.operation import MOTIONS
from golog.files import write_atomically
from golog.frames import FrameStore
from golog.kb import KnowledgeBase
from golog.terms import Struct, Term, make_list
from planner.operation import TaskOperation

from .errors import NodeError

ADAPTIVE_IDS = 1001          # adaptive nodes are numbered from here, nominal ones from 1
FORMAT = "adaptations 1"


@dataclass(frozen=True)
class NominalNode:
    """One elementary operation of an operator's expansion."""
    node_id: int
    operator: str
    position: int                 # its place in the operator's expansion, from 0
    motion: str                   # the elementary operation's kind: approach, grasp, ...
    successor: int | None         # the next node of the expansion; None at its end

    @property
    def frame(self) -> str:
        return f"node_{self.node_id}"

    def determine_successor(self) -> int | None:
        return self.successor

    @property
    def moves(self) -> bool:
        return self.motion in MOTIONS


class TaskGraph:
    """The nominal nodes of a plan's operators, and which node each planned operation is."""

    def __init__(self, steps: list[TaskOperation]) -> None:
        self.nodes: dict[int, NominalNode] = {}
        self._by_place: dict[tuple[str, int], int] = {}
        for step in steps:
            kinds = [op.operation for op in step.elementary]
            for position, motion in enumerate(kinds):
                key = (step.operator, position)
                if key in self._by_place:
                    known = self.nodes[self._by_place[key]]
                    if known.motion != motion:
                        raise NodeError(f"{step.name}: operation {position + 1} is {motion}, where other "
                                        f"{step.operator} operations have {known.motion}")
                    continue
                node_id = len(self.nodes) + 1
                successor = node_id + 1 if position + 1 < len(kinds) else None
                self.nodes[node_id] = NominalNode(node_id, step.operator, position, motion, successor)
                self._by_place[key] = node_id

    def node_of(self, step: TaskOperation, position: int) -> NominalNode | None:
        """The node that the step's elementary operation at `position` is (None: not in the graph,
        as the operations of recovery operators are, or of another kind than the node's)."""
        node = self.nodes.get(self._by_place.get((step.operator, position), 0))
        if node is None or position >= len(step.elementary) or step.elementary[position].operation != node.motion:
            return None
        return node

    def write(self, kb: KnowledgeBase) -> None:
        """The nodes as frames `node_<id>` (isa nominal_node)."""
        with kb.frames.transaction():
            for node in self.nodes.values():
                _write_frame(kb.frames, node.frame, "nominal_node", {
                    "node_id": node.node_id, "operator": node.operator, "position": node.position + 1,
                    "motion": node.motion,
                    "successor": node.successor if node.successor is not None else "end_of_operation"})


# ------------------------------------------------------------------ poses and transforms
def pose_matrix(position: Sequence[float]) -> np.ndarray:
    """A position [X, Y, Z, Roll] (mm, degrees) as a homogeneous 4x4 matrix (rotation about z)."""
    x, y, z, roll = (float(v) for v in position)
    c, s = math.cos(math.radians(roll)), math.sin(math.radians(roll))
    return np.array([[c, -s, 0, x], [s, c, 0, y], [0, 0, 1, z], [0, 0, 0, 1]])


def matrix_position(matrix: np.ndarray, near_roll: float = 0.0) -> tuple[float, float, float, float]:
    """The position of a homogeneous matrix; the roll the one nearest `near_roll` (degrees)."""
    roll = math.degrees(math.atan2(matrix[1, 0], matrix[0, 0]))
    roll += 360.0 * round((near_roll - roll) / 360.0)
    return float(matrix[0, 3]), float(matrix[1, 3]), float(matrix[2, 3]), roll


def check_transform(matrix: ArrayLike) -> np.ndarray:
    """A transform an adaptive node may hold: a finite rigid motion about z (NodeError if not)."""
    m = np.asarray(matrix, dtype=float)
    if m.shape != (4, 4) or not np.isfinite(m).all():
        raise NodeError(f"a transform is a finite 4x4 matrix, not {np.asarray(matrix).tolist()!r}")
    if abs(np.linalg.det(m)) < 1e-9:
        raise NodeError("the transform is singular")
    rotation = m[:3, :3]
    if not np.allclose(rotation @ rotation.T, np.eye(3), atol=1e-6) or not np.allclose(m[3], [0, 0, 0, 1]) \
            or not np.allclose(rotation[2], [0, 0, 1], atol=1e-6):
        raise NodeError("the transform is not a rigid motion about the vertical axis (what a SCARA can do)")
    return m


# ------------------------------------------------------------------ adaptive nodes
@dataclass
class AdaptiveNode:
    """A recovery motion learned from one demonstration, for one (node, anomaly type) key."""
    node_id: int
    repairs: int                  # the node (nominal or adaptive) whose anomaly it recovers from
    anomaly: str
    context: str                  # what else the key holds (the shape of the part handled, or "any")
    dmp: DMP
    transform: np.ndarray         # from the failed node's goal to the demonstration's last pose
    demonstrated_goal: tuple[float, ...]     # the failed node's goal when it was demonstrated
    uses: int = 0
    successes: int = 0

    @property
    def frame(self) -> str:
        return f"adaptive_node_{self.node_id}"

    @property
    def key(self) -> tuple[int, str, str]:
        return self.repairs, self.anomaly, self.context

    @classmethod
    def from_demonstration(cls, node_id: int, key: tuple[int, str, str], demonstration: ArrayLike, dt: float,
                           failed_goal: Sequence[float], n_basis: int = 30) -> AdaptiveNode:
        """Fit the DMP to a demonstration (positions, samples x 4, one sensor period apart) made
        where the failed node's goal was `failed_goal`."""
        demo = np.asarray(demonstration, dtype=float)
        if demo.ndim != 2 or demo.shape[1] != 4:
            raise NodeError(f"a demonstration is positions [X, Y, Z, Roll] per sample, not of shape {demo.shape}")
        try:
            dmp = DMP(n_basis=min(n_basis, max(2, len(demo) - 1))).fit(demo, dt)
        except DMPError as error:
            raise NodeError(f"demonstration for {key}: {error}") from None
        transform = check_transform(np.linalg.inv(pose_matrix(failed_goal)) @ pose_matrix(demo[-1]))
        return cls(node_id, *key, dmp, transform, tuple(float(v) for v in failed_goal))

    def goal_for(self, failed_goal: Sequence[float]) -> tuple[float, float, float, float]:
        """Where the recovery ends when the failed node's goal is `failed_goal`."""
        return matrix_position(pose_matrix(failed_goal) @ self.transform, near_roll=float(failed_goal[3]))

    def trajectory(self, start: Sequence[float], failed_goal: Sequence[float], dt: float) -> tuple[tuple[float, ...], ...]:
        """The recovery motion from `start` (where the arm is) as positions every `dt` seconds."""
        path = self.dmp.rollout(start=np.asarray(start, dtype=float), goal=np.asarray(self.goal_for(failed_goal)),
                                dt=dt)
        return tuple(tuple(round(float(v), 3) for v in p) for p in path)

    def to_dict(self) -> dict[str, Any]:
        d = self.dmp
        return {"node_id": self.node_id, "repairs": self.repairs, "anomaly": self.anomaly, "context": self.context,
                "transform": self.transform.tolist(), "demonstrated_goal": list(self.demonstrated_goal),
                "uses": self.uses, "successes": self.successes,
                "dmp": {"n_basis": d.n_basis, "stiffness": d.stiffness, "damping": d.damping, "alpha": d.alpha,
                        "weights": d.weights_.tolist(), "start": d.start_.tolist(), "goal": d.goal_.tolist(),
                        "duration": d.duration_, "dt": d.dt_, "start_velocity": d.start_velocity_.tolist()}}

    @classmethod
    def from_dict(cls, data: dict[str, Any], where: str) -> AdaptiveNode:
        try:
            p = data["dmp"]
            dmp = DMP(n_basis=int(p["n_basis"]), stiffness=float(p["stiffness"]), damping=float(p["damping"]),
                      alpha=float(p["alpha"]))
            dmp.weights_ = np.asarray(p["weights"], dtype=float)
            dmp.start_, dmp.goal_ = np.asarray(p["start"], dtype=float), np.asarray(p["goal"], dtype=float)
            dmp.start_velocity_ = np.asarray(p["start_velocity"], dtype=float)
            dmp.duration_, dmp.dt_ = float(p["duration"]), float(p["dt"])
            dmp.n_dofs_ = len(dmp.start_)
            if dmp.weights_.shape != (dmp.n_basis, 4) or dmp.n_dofs_ != 4 or not np.isfinite(dmp.weights_).all():
                raise ValueError("the DMP's weights are not 4 finite numbers per basis function")
            node = cls(int(data["node_id"]), int(data["repairs"]), str(data["anomaly"]), str(data["context"]), dmp,
                       check_transform(data["transform"]), tuple(float(v) for v in data["demonstrated_goal"]),
                       int(data.get("uses", 0)), int(data.get("successes", 0)))
        except NodeError as error:
            raise NodeError(f"{where}: {error}") from None
        except (KeyError, TypeError, ValueError, DMPError) as error:
            raise NodeError(f"{where}: not an adaptive node ({type(error).__name__}: {error})") from None
        return node


@dataclass
class Adaptations:
    """The adaptive nodes and the map (node id, anomaly type, context) -> adaptive node; `declined`:
    the keys the tutor has no motion for (the task-level recovery takes them, without asking again)."""
    nodes: dict[int, AdaptiveNode] = field(default_factory=dict)
    declined: set[tuple[int, str, str]] = field(default_factory=set)

    def find(self, key: tuple[int, str, str]) -> AdaptiveNode | None:
        return next((n for n in self.nodes.values() if n.key == key), None)

    def add(self, node: AdaptiveNode) -> None:
        if self.find(node.key) is not None or node.key in self.declined:
            raise NodeError(f"{node.key} has an adaptation already")
        if node.node_id in self.nodes:
            raise NodeError(f"adaptive node {node.node_id} exists already")
        self.nodes[node.node_id] = node

    def next_id(self) -> int:
        return max(self.nodes, default=ADAPTIVE_IDS - 1) + 1

    def __len__(self) -> int:
        return len(self.nodes)

    def write(self, kb: KnowledgeBase) -> None:
        """The adaptive nodes as frames `adaptive_node_<id>` and the map as the frame `adaptations`."""
        with kb.frames.transaction():
            for node in self.nodes.values():
                _write_frame(kb.frames, node.frame, "adaptive_node", {
                    "node_id": node.node_id, "repairs": node.repairs, "anomaly": node.anomaly,
                    "context": node.context, "uses": node.uses, "successes": node.successes,
                    "samples": int(round(node.dmp.duration_ / node.dmp.dt_)) + 1,
                    "transform": make_list([make_list([round(float(v), 6) for v in row]) for row in node.transform]),
                    "demonstrated_goal": make_list(list(node.demonstrated_goal))})
            _write_frame(kb.frames, "adaptations", "logical_entity", {"recovery_map": make_list(
                [Struct("key", (*n.key, n.frame)) for n in self.nodes.values()] +
                [Struct("key", (*k, "task_level")) for k in sorted(self.declined)])})

    def save(self, path: str | Path) -> None:
        write_atomically(path, json.dumps({"format": FORMAT, "nodes": [n.to_dict() for n in self.nodes.values()],
                                           "declined": [list(k) for k in sorted(self.declined)]}))

    @classmethod
    def load(cls, path: str | Path) -> Adaptations:
        path = Path(path)
        data = read_json(path, FORMAT, "nodes", list, "adaptations")
        out = cls()
        for i, item in enumerate(data["nodes"]):
            out.add(AdaptiveNode.from_dict(item, f"{path}: node {i + 1}"))
        for i, key in enumerate(data.get("declined", [])):
            if not (isinstance(key, list) and len(key) == 3 and isinstance(key[0], int) and
                    all(isinstance(k, str) for k in key[1:])):
                raise NodeError(f"{path}: declined key {i + 1} is not [node id, anomaly, context]")
            out.declined.add((key[0], key[1], key[2]))
        return out


def read_json(path: Path, file_format: str, key: str, kind: type, what: str) -> dict[str, Any]:
    """A JSON file of ours: its data, whose "format" is `file_format` and whose `key` holds a `kind`
    (NodeError naming the file, with line and column for a syntax error)."""
    try:
        data = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError) as error:
        raise NodeError(f"{path}: cannot be read ({error})") from None
    except json.JSONDecodeError as error:
        raise NodeError(f"{path}:{error.lineno}:{error.colno}: not JSON ({error.msg})") from None
    if not isinstance(data, dict) or data.get("format") != file_format or not isinstance(data.get(key), kind):
        raise NodeError(f"{path}: not a file of {what} (format '{file_format}')")
    return data


def _write_frame(frames: FrameStore, name: str, isa: str, slots: dict[str, Term]) -> None:
    """A frame `name` (isa `isa`) with these local slots, made or overwritten."""
    if not frames.exists(name):
        frames.new_frame(name)
        frames.new_slot(name, "isa", isa)
    have = frames.frame(name).slots
    for slot, value in slots.items():
        if slot in have:
            frames.new_values(name, slot, [value])
        else:
            frames.new_slot(name, slot, value)
