"""Adaptive recovery at the motion level (seed 002): an anomaly inside a motion node is classified,
its key (node, anomaly type, context) looked up, and the adaptive node for it run from where the
arm is; the first time, a tutor demonstrates the recovery and the demonstration becomes the
adaptive node. When the recovery motion ends, the node that failed counts as done and its
successor follows, as if no anomaly had happened. An anomaly during a recovery motion is handled
the same way, keyed by the adaptive node, down to `max_depth` recoveries inside each other;
anything the motion level cannot recover (no demonstration, too deep, an anomaly that is no
motion's: a part missing or slipped) goes back to the dispatcher as the failed operation it was,
for the task-level recovery.

The anomaly types are seed 002's: a human collision (a moving body meets the arm: a person's push,
an object thrown), a tool collision (a finger meets an object at a pick), a wall collision (the
arm or the part it carries meets something fixed while it moves, or an adapted motion does not
fit), an object slip, no object (the jaws close on nothing).
"""
from __future__ import annotations

import json
import math
from abc import ABC, abstractmethod
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from enum import StrEnum
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike

from cell.errors import CellError
from cell.monitor import SIGNALS, Condition, Monitor
from cell.operation import ElementaryOperation, Outcome, Position, goal_of
from cell.server import OperationalServer, OperationResult
from golog.files import write_atomically
from planner.operation import TaskOperation
from skil.anomaly import HMMAnomalyDetector
from skil.diagnoser import TraceClassifier
from skil.errors import SkilError

from .errors import NodeError
from .nodes import Adaptations, AdaptiveNode, TaskGraph, read_json

ANOMALIES = ("human_collision", "tool_collision", "wall_collision", "object_slip", "no_object")
SHAPE_MATTERS = ("tool_collision", "wall_collision")   # their recovery depends on the part's shape
MAX_DEPTH = 3
DEMONSTRATION_SPEED = 50.0        # mm/s along a demonstration's straight stretches
DEMONSTRATION_TURN = 90.0         # degrees/s of roll
LIFT = 25.0                       # mm the tutor lifts the tool off what a finger met


# the joints' positions among the monitor's signals: identification reads them as the displacement
# since the operation started (a node's instances start and end in different places)
POSITIONS = [SIGNALS.index(name) for name in ("q1", "q2", "z", "roll")]
DETECTORS_FORMAT = "node detectors 1"


def node_features(rows: ArrayLike) -> np.ndarray:
    """An operation's multimodal samples (Monitor.signals rows) as anomaly identification reads
    them: the forces, the joints' displacement since its first sample and their rates, the jaws."""
    x = np.array(rows, dtype=float)
    x[:, POSITIONS] -= x[0, POSITIONS]
    return x


class NodeDetectors(dict[int, HMMAnomalyDetector]):
    """An HMM anomaly detector per motion node (node id -> skil.anomaly.HMMAnomalyDetector), learned
    from the node's nominal executions (in the order of the runs that made them): those of the first
    two thirds of the runs train the HMM, the rest set its threshold, with a margin of two spreads
    (a node's executions start and end in many places, more varied than one scene's runs, and a
    false alarm stops a nominal assembly)."""

    @classmethod
    def fit(cls, runs_by_node: dict[int, list[np.ndarray]], n_states: int = 5, least: int = 9, seed: int = 0,
            margin: float = 2.0) -> NodeDetectors:
        out = cls()
        for node_id, runs in sorted(runs_by_node.items()):
            if len(runs) < least:
                continue          # too few executions to learn what nominal is: the guards alone watch it
            # the executions come run by run: the first two thirds of the runs train, the last third
            # holds out, so that every instance of the node (a peg, the shaft, another tool's
            # jaws) is in both, and the threshold covers the rare ones too
            cut = (2 * len(runs)) // 3
            out[node_id] = HMMAnomalyDetector(n_states=n_states, margin=margin, random_state=seed).fit(
                runs[:cut], runs[cut:])
        return out

    def save(self, path: str | Path) -> None:
        write_atomically(path, json.dumps({"format": DETECTORS_FORMAT,
                                           "detectors": {str(k): d.to_dict() for k, d in self.items()}}))

    @classmethod
    def load(cls, path: str | Path) -> NodeDetectors:
        path = Path(path)
        data = read_json(path, DETECTORS_FORMAT, "detectors", dict, "node detectors")
        out = cls()
        for key, item in data["detectors"].items():
            try:
                out[int(key)] = HMMAnomalyDetector.from_dict(item)
            except (ValueError, SkilError) as error:
                raise NodeError(f"{path}: node {key}: {error}") from None
        return out


def part_shape(cell: OperationalServer, part: str | None) -> str:
    """round, square or elongated: how a part's footprint looks to the jaws (none: no part)."""
    obj = cell.world.parts.get(part) if part else None
    if obj is None:
        return "none"
    ptype = obj.type
    if ptype.shape == "cylinder":
        return "round"
    length, width = sorted(ptype.size, reverse=True)
    return "square" if length <= 1.25 * width else "elongated"


@dataclass
class Situation:
    """What the tutor is shown: the anomaly, where it struck and what the arm was doing."""
    key: tuple[int, str, str]
    operation: ElementaryOperation       # the operation it struck in (a nominal one, or a recovery's follow)
    failed_goal: Position                # where that operation was going
    part: str | None                     # the part held, or about to be grasped
    depth: int                           # 1: in a nominal node; 2: in a recovery; ...
    group: str = "move"                  # pick or move (motion_group)

    @property
    def anomaly(self) -> str:
        return self.key[1]


class Demonstrator(ABC):
    """Who shows the cell a recovery motion (the human tutor of seed 002)."""

    calls: int = 0

    @abstractmethod
    def waypoints(self, cell: OperationalServer, situation: Situation) -> list[Position] | None:
        """Positions [X, Y, Z, Roll] to move through from where the arm is, ending where the failed
        operation should have ended (or wherever its successor can start); None: no motion recovers it."""


class ScriptedDemonstrator(Demonstrator):
    """A tutor who sees the cell (tests, campaigns): after a push or a throw it guides the arm on the
    way it was going, to where it was going; with a finger on something at the pick of a round or
    square part it lifts the tool, turns it a quarter turn and brings it down to grasp the part the
    other way round; for an elongated part, a slip, a missing part or an adapted motion that does not
    fit it has no motion to show."""

    def waypoints(self, cell: OperationalServer, situation: Situation) -> list[Position] | None:
        self.calls += 1
        now = cell.world.pose().position()
        goal = situation.failed_goal
        if situation.anomaly == "human_collision":
            return self._on_its_way(situation.operation, now, goal)
        if situation.anomaly == "tool_collision" and situation.key[2] in ("round", "square") and \
                situation.operation.operation == "approach":
            up = now[2] + LIFT
            return [(now[0], now[1], up, now[3]), (goal[0], goal[1], up, goal[3] + 90.0),
                    (goal[0], goal[1], goal[2], goal[3] + 90.0)]
        return None

    @staticmethod
    def _on_its_way(op: ElementaryOperation, now: Position, goal: Position) -> list[Position]:
        """The way the interrupted motion was going, from where the push left the arm: the rest of a
        path it was following, an approach's across-then-down, else straight on."""
        if op.operation == "follow":
            path = np.asarray(op.trajectory_argument(), dtype=float)
            nearest = int(np.argmin(np.linalg.norm(path[:, :3] - np.asarray(now[:3]), axis=1)))
            rest = path[nearest + 1:]
            return [tuple(p) for p in rest[::5]] + [tuple(path[-1])] if len(rest) else [tuple(path[-1])]
        if op.operation == "approach":
            return [(goal[0], goal[1], max(now[2], goal[2]), goal[3]), tuple(goal)]
        return [tuple(goal)]


class PromptDemonstrator(Demonstrator):
    """A person at the prompt: shown the anomaly and the arm's pose, types waypoints as four numbers
    (X Y Z Roll, mm and degrees) a line, an empty line to end; `none` when no motion recovers it."""

    def __init__(self, read: Callable[[str], str] = input, write: Callable[[str], object] = print) -> None:
        self.read, self.write = read, write

    def waypoints(self, cell: OperationalServer, situation: Situation) -> list[Position] | None:
        self.calls += 1
        now = cell.world.pose().position()
        self.write(f"anomaly {situation.anomaly} in {situation.operation} (node {situation.key[0]}, "
                   f"part shape {situation.key[2]}); the arm is at {list(now)}, the operation was going to "
                   f"{list(situation.failed_goal)}. Waypoints X Y Z Roll, one a line, empty to end, 'none': no motion")
        points: list[Position] = []
        while True:
            line = self.read("waypoint> ").strip()
            if not line:
                return points or None
            if line.lower() == "none":
                return None
            try:
                values = tuple(float(v) for v in line.replace(",", " ").split())
            except ValueError:
                values = ()
            if len(values) != 4 or not all(math.isfinite(v) for v in values):
                self.write(f"'{line}' is not four numbers X Y Z Roll")
                continue
            points.append(values)


def demonstration_path(start: Sequence[float], waypoints: Sequence[Sequence[float]], dt: float) -> list[Position]:
    """The path through the waypoints, minimum-jerk on each stretch, one position per sensor period."""
    path: list[Position] = [tuple(float(v) for v in start)]
    for target in waypoints:
        a, b = np.asarray(path[-1]), np.asarray(target, dtype=float)
        seconds = max(math.dist(a[:3], b[:3]) / DEMONSTRATION_SPEED, abs(b[3] - a[3]) / DEMONSTRATION_TURN, 0.2)
        u = np.linspace(0.0, 1.0, max(2, int(round(seconds / dt)) + 1))[1:, None]
        path += [tuple(p) for p in a + (b - a) * (10 * u ** 3 - 15 * u ** 4 + 6 * u ** 5)]
    return path


def motion_group(op: ElementaryOperation, following: ElementaryOperation | None) -> str:
    """pick: a motion down to grasp a part (where a finger can meet a neighbour); move: any other."""
    return "pick" if op.operation == "approach" and following is not None and following.operation == "grasp" \
        else "move"


class AnomalyClassifier:
    """The anomaly type of a failed motion, from its 15-sample force/torque window after the
    detection and from what the operation reported: the jaws closing on nothing is no object, a
    held part gone or moved in the jaws a slip; otherwise a learned TraceClassifier (bagged SKIL
    trees by default) for the motion's group, pick or move (as seed 000 learns one classifier per
    problem: a pick tells a tool collision from a person's push, a move a wall collision from it).
    A tool collision in a recovery motion is the adapted motion not fitting: a wall collision."""

    def __init__(self, algorithm: str = "forest") -> None:
        self.algorithm = algorithm

    def fit(self, windows: ArrayLike, labels: Sequence[str], groups: Sequence[str]) -> AnomalyClassifier:
        x, y, g = np.asarray(windows, dtype=float), np.asarray(labels), np.asarray(groups)
        unknown = sorted(set(y) - set(ANOMALIES))
        if unknown:
            raise NodeError(f"unknown anomaly types {', '.join(unknown)} (types: {', '.join(ANOMALIES)})")
        self.models_: dict[str, str | TraceClassifier] = {}      # by motion group: its one type, or a classifier
        for group in sorted(set(g)):
            mine = g == group
            classes = sorted(set(y[mine]))
            self.models_[group] = classes[0] if len(classes) == 1 else TraceClassifier(self.algorithm).fit(x[mine], y[mine])
        return self

    def classify(self, result: OperationResult, held_before: str | None, in_recovery: bool, group: str) -> str:
        if result.outcome is Outcome.NOTHING_GRASPED:
            return "no_object"
        if held_before is not None and result.sensors.get("held") != held_before:
            return "object_slip"
        if not hasattr(self, "models_"):
            raise NodeError("the anomaly classifier has not been fitted yet")
        model = self.models_.get(group) or self.models_.get("move")
        if model is None:
            raise NodeError(f"the anomaly classifier has learned no motion group '{group}' (nor 'move')")
        anomaly = model if isinstance(model, str) else str(model.predict_one(result.event_trace()))
        return "wall_collision" if in_recovery and anomaly == "tool_collision" else anomaly


# the anomaly types the classifier learns, and the scenes of cell.dataset (problem, class) where
# they are provoked; a slip is told by the held-object sensor, no object by the grasp's outcome
TRAINING_SCENES = {
    "human_collision": (("approach-grasp", "bump"), ("transfer", "bump"), ("motion-with-part", "bump"),
                        ("approach-grasp", "collision"), ("transfer", "back_col"), ("approach-ungrasp", "bump"),
                        ("transfer", "left_col")),
    "tool_collision": (("approach-grasp", "obstruction"), ("approach-grasp", "fr_collision")),
    "wall_collision": (("transfer", "front_col"), ("motion-with-part", "bottom_collision"),
                       ("approach-ungrasp", "obstruction")),
}


def training_windows(per_class: int, seed: int, magnitude: tuple[float, float] = (0.3, 1.0),
                     on_example: Callable[[str, int], object] | None = None) -> tuple[np.ndarray, list[str], list[str]]:
    """Force/torque windows (15 x 6 after the detection) of each anomaly type the classifier learns,
    provoked in the seed's scenes at graded magnitudes, and the motion group of each; only those the
    guards detected (the loop classifies no other). Returns (windows, labels, groups)."""
    from cell.dataset import run_example
    rng = np.random.default_rng(seed)
    windows: list[np.ndarray] = []
    labels: list[str] = []
    groups: list[str] = []
    for anomaly, scenes in TRAINING_SCENES.items():
        made, attempt = 0, 0
        while made < per_class and attempt < 4 * per_class:
            problem, label = scenes[attempt % len(scenes)]
            example = run_example(problem, label, float(rng.uniform(*magnitude)),
                                  [seed, ANOMALIES.index(anomaly), attempt])
            attempt += 1
            if example.detected:
                windows.append(example.trace)
                labels.append(anomaly)
                groups.append("pick" if problem == "approach-grasp" else "move")
                made += 1
                if on_example is not None:
                    on_example(anomaly, made)
    return np.asarray(windows), labels, groups


TRAINING_FILE = "anomalies.data.txt"      # the windows and their anomaly types (UCI format)
GROUP_FILE = "anomalies.group.data.txt"   # the same windows, labelled by motion group


def write_training(directory: str | Path, windows: np.ndarray, labels: Sequence[str],
                   groups: Sequence[str]) -> list[Path]:
    """The classifier's training examples as two UCI-format files in `directory`."""
    from skil.data import write_examples
    directory = Path(directory)
    write_examples(directory / TRAINING_FILE, windows, labels)
    write_examples(directory / GROUP_FILE, windows, groups)
    return [directory / TRAINING_FILE, directory / GROUP_FILE]


def read_training(directory: str | Path) -> tuple[np.ndarray, list[str], list[str]]:
    """(windows, labels, groups) from the files write_training wrote (NodeError naming a bad file)."""
    from skil.data import read_examples
    from skil.errors import SkilError
    directory = Path(directory)
    try:
        windows, labels = read_examples(directory / TRAINING_FILE)
        same, groups = read_examples(directory / GROUP_FILE)
    except (OSError, SkilError, ValueError) as error:
        raise NodeError(f"the anomaly classifier's training data in {directory} cannot be read: {error}") from None
    if same.shape != windows.shape or not np.array_equal(same, windows):
        raise NodeError(f"{directory / GROUP_FILE}: its windows are not those of {directory / TRAINING_FILE}")
    return windows, list(labels), list(groups)


def leave_one_out_accuracy(windows: ArrayLike, labels: Sequence[str], groups: Sequence[str],
                           algorithms: Sequence[str] = ("skil", "qstar", "1nn", "forest")) -> dict[str, dict[str, float]]:
    """Percent of the training windows each learner classifies right when left out, per group
    (the classifier's own protocol: one learner a group)."""
    x, y, g = np.asarray(windows, dtype=float), np.asarray(labels), np.asarray(groups)
    table: dict[str, dict[str, float]] = {}
    for group in sorted(set(g)):
        mine = np.flatnonzero(g == group)
        row: dict[str, float] = {}
        for algorithm in algorithms:
            right = 0
            for i in mine:
                rest = mine[mine != i]
                model = TraceClassifier(algorithm).fit(x[rest], y[rest])
                right += model.predict_one(x[i]) == y[i]
            row[algorithm] = round(100.0 * right / len(mine), 1)
        table[group] = {"examples": len(mine), **row}
    return table


class MotionRecoveredBy(StrEnum):
    """What recovered an anomaly met at the motion level (the values are what the campaigns' JSON says)."""
    ADAPTIVE_NODE = "adaptive_node"          # the key's adaptive node
    DEMONSTRATION = "demonstration"          # the tutor's demonstration (which became the key's adaptive node)
    NESTED_RECOVERY = "nested_recovery"      # a recovery of an anomaly in the recovery motion
    TASK_LEVEL = "task_level"                # nothing at the motion level: the task-level recovery takes it


@dataclass
class MotionEvent:
    """One anomaly met at the motion level and what became of it."""
    key: tuple[int, str, str]
    operation: str
    depth: int
    recovered_by: MotionRecoveredBy
    adaptive_node: int | None = None
    truth: str | None = None     # the anomaly provoked, where the campaign knows it
    again: bool = False          # met again where the key's adaptive node had not recovered it (not run)


MOTION_RECOVERIES = tuple(MotionRecoveredBy)


@dataclass
class AdaptiveSetup:
    """What motion-level recovery keeps from one assembly to the next: the adaptive nodes and the
    key map, the classifier, the demonstrator."""
    adaptations: Adaptations
    classifier: AnomalyClassifier
    demonstrator: Demonstrator | None = None
    max_depth: int = MAX_DEPTH
    detectors: NodeDetectors | None = None

    @classmethod
    def from_files(cls, training_directory: str | Path, adaptations_file: str | Path | None = None,
                   demonstrator: Demonstrator | None = None, detectors_file: str | Path | None = None) -> AdaptiveSetup:
        classifier = AnomalyClassifier().fit(*read_training(training_directory))
        adaptations = Adaptations.load(adaptations_file) if adaptations_file and Path(adaptations_file).exists() \
            else Adaptations()
        detectors = NodeDetectors.load(detectors_file) if detectors_file else None
        return cls(adaptations, classifier, demonstrator, detectors=detectors)

    def recovery(self, graph: TaskGraph) -> MotionRecovery:
        return MotionRecovery(graph, self.adaptations, self.classifier, self.demonstrator, self.max_depth,
                              detectors=self.detectors)


@dataclass
class MotionRecovery:
    """Runs a plan's elementary operations for the dispatcher, recovering inside motions."""
    graph: TaskGraph
    adaptations: Adaptations
    classifier: AnomalyClassifier
    demonstrator: Demonstrator | None = None
    max_depth: int = MAX_DEPTH
    before_operation: Callable[[ElementaryOperation], object] | None = None   # sees each recovery motion first (faults)
    on_event: Callable[[MotionEvent], object] | None = None      # sees each MotionEvent when it is met
    events: list[MotionEvent] = field(default_factory=list)
    # (adaptive node, goal) where it did not recover, this run
    failed_here: set[tuple[int, tuple[float, ...]]] = field(default_factory=set)
    detectors: NodeDetectors | None = None   # watch each motion node's signals online (else the guards alone)
    recording: dict[int, list[np.ndarray]] | None = None     # node id -> the features of its nominal executions (training)

    def run(self, cell: OperationalServer, step: TaskOperation, position: int, op: ElementaryOperation,
            following: ElementaryOperation | None, watch: bool = True) -> OperationResult:
        """Run `op` (the step's elementary operation at `position`); on an anomaly in a motion node,
        recover at the motion level if it can. Returns the result of what ended the node: the
        operation's own, a recovery motion's (the node is then done), or the failure. `watch`: let
        the node's detector watch it (the dispatcher says so where its profile judges it too: an
        operation of the nominal plan, from where nominal ones start; not a recovery's, whose
        signals no nominal run had)."""
        held = cell.world.held.name if cell.world.held else None
        node = self.graph.node_of(step, position)
        start = cell.monitor.count
        detector = self.detectors.get(node.node_id) \
            if watch and self.detectors and node is not None and node.moves else None
        result = cell.run(op) if detector is None else self._watched(cell, op, detector)
        if self.recording is not None and result.ok and node is not None and node.moves:
            self.recording.setdefault(node.node_id, []).append(
                node_features(cell.monitor.signals(start, cell.monitor.count)))
        goal = goal_of(op)
        if result.ok or node is None or not node.moves or goal is None:
            return result
        part = held or (following.name_argument() if following is not None and following.operation == "grasp"
                        and following.arguments else None)
        return self._recover(cell, node.node_id, op, goal, result, held, part, 1, motion_group(op, following))

    def _recover(self, cell: OperationalServer, failed_id: int, op: ElementaryOperation, failed_goal: Sequence[float],
                 result: OperationResult, held: str | None, part: str | None, depth: int, group: str) -> OperationResult:
        # a recovery motion lifts, turns and comes down again: what stops it is a push or something
        # fixed it meets, as in a move (a pick's classes, a finger on a neighbour, are the first approach's)
        anomaly = self.classifier.classify(result, held, depth > 1, group if depth == 1 else "move")
        context = part_shape(cell, part) if anomaly in SHAPE_MATTERS else "any"
        key = (failed_id, anomaly, context)
        event = MotionEvent(key, str(op), depth, MotionRecoveredBy.TASK_LEVEL)
        self.events.append(event)
        if self.on_event is not None:
            self.on_event(event)
        if depth > self.max_depth or key in self.adaptations.declined or anomaly in ("object_slip", "no_object"):
            return result
        # a recovery starts once the arm has stopped ringing from what stopped it (a push leaves the
        # wrist swinging for a second; a motion started then would stop on the swing)
        cell.settle()
        node = self.adaptations.find(key)
        situation = Situation(key, op, tuple(failed_goal), part, depth, group)
        if node is None:
            return self._demonstrated(cell, situation, event, result, held)
        here = (node.node_id, tuple(round(v, 1) for v in failed_goal))
        if here in self.failed_here:
            event.again = True
            return result           # it failed here before: the task level, not the same motion again
        self.failed_here.add(here)
        event.adaptive_node = node.node_id
        try:
            path = node.trajectory(cell.world.pose().position(), failed_goal, cell.world.dt_sample)
            follow = ElementaryOperation("follow", cell.robot, (path,))
            cell.check(follow)
        except (CellError, NodeError):
            return result           # out of reach from here: refused, nothing moved
        node.uses += 1
        outcome = self._follow(cell, follow)
        if outcome.ok:
            node.successes += 1
            event.recovered_by = MotionRecoveredBy.ADAPTIVE_NODE
            self.failed_here.discard(here)
            return outcome
        nested = self._nested(cell, event, node.node_id, follow, node.goal_for(failed_goal), outcome, held, part,
                              depth, group)
        if nested.ok:
            self.failed_here.discard(here)
        return nested

    def _nested(self, cell: OperationalServer, event: MotionEvent, failed_id: int, follow: ElementaryOperation,
                goal: Sequence[float], outcome: OperationResult, held: str | None, part: str | None, depth: int,
                group: str) -> OperationResult:
        """An anomaly in a recovery motion: recovered the same way, one level deeper."""
        result = self._recover(cell, failed_id, follow, goal, outcome, held, part, depth + 1, group)
        if result.ok:
            event.recovered_by = MotionRecoveredBy.NESTED_RECOVERY
        return result

    @staticmethod
    def _watched(cell: OperationalServer, op: ElementaryOperation, detector: HMMAnomalyDetector) -> OperationResult:
        """Run `op` with the node's HMM watching its signals sample by sample: the motion also stops
        (a guard outcome) at the first sample the detector flags."""
        online = detector.online()
        first: list[np.ndarray] = []

        def feed(monitor: Monitor) -> None:
            row = monitor.signals(monitor.count - 1, monitor.count)[0]
            if not first:
                first.append(row[POSITIONS].copy())
            row[POSITIONS] -= first[0]
            online.update(row)
        flagged = Condition("the signals are unlikely under the node's nominal HMM",
                            lambda monitor: online.flagged_at is not None, False)
        cell.monitor.listeners.append(feed)
        cell.watchers.append(flagged)
        try:
            return cell.run(op)
        finally:
            cell.monitor.listeners.remove(feed)
            cell.watchers.remove(flagged)

    def _demonstrated(self, cell: OperationalServer, situation: Situation, event: MotionEvent, result: OperationResult,
                      held: str | None) -> OperationResult:
        """Ask the tutor; a demonstration that gets there becomes the key's adaptive node."""
        if self.demonstrator is None:
            return result
        waypoints = self.demonstrator.waypoints(cell, situation)
        if not waypoints:
            self.adaptations.declined.add(situation.key)
            return result
        dt = cell.world.dt_sample
        path = demonstration_path(cell.world.pose().position(), waypoints, dt)
        follow = ElementaryOperation("follow", cell.robot, (tuple(path),))
        try:
            cell.check(follow)
        except CellError:
            return result           # a waypoint out of reach: nothing moved, nothing learned
        recorded: list[Position] = []

        def record(monitor: Monitor) -> None:
            recorded.append(monitor.world.pose().position())
        cell.monitor.listeners.append(record)
        try:
            outcome = self._follow(cell, follow)
        finally:
            cell.monitor.listeners.remove(record)
        if not outcome.ok:
            return self._nested(cell, event, situation.key[0], follow, path[-1], outcome, held, situation.part,
                                situation.depth, situation.group)
        demonstration = [path[0]] + recorded
        try:
            node = AdaptiveNode.from_demonstration(self.adaptations.next_id(), situation.key, demonstration, dt,
                                                   situation.failed_goal)
        except NodeError:
            return outcome          # the motion recovered the node, but there is nothing to learn from it
        self.adaptations.add(node)
        event.recovered_by, event.adaptive_node = MotionRecoveredBy.DEMONSTRATION, node.node_id
        return outcome

    def _follow(self, cell: OperationalServer, follow: ElementaryOperation) -> OperationResult:
        if self.before_operation is not None:
            self.before_operation(follow)
        result = cell.follow(follow.trajectory_argument(), rebase=False)
        result.request = follow
        return result
