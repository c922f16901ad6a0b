"""Dispatch and execution monitoring (seed 001: dispatching and monitoring).

For each task operation the dispatcher first makes sure the cell can execute it at all (every
elementary operation's resource, operation, arguments and reach; the gripper that will be on the
flange; each object where the knowledge base believes it is; the preconditions in the knowledge
base's state) and raises a DispatchError naming the task operation and the elementary operation
before anything moves if not. Then it runs the elementary operations in order. After each one:
its outcome must be a success, its effect on the frames (the operator's op_implementation method)
is recorded in one transaction, so that no elementary operation is half-applied to the knowledge
base, and its trace must stay inside its monitoring profile's envelope. After the last one the
sensors are read into the cell's frame and every goal of the task operation is checked against
them (the fact_evidence rules of the knowledge base); when they hold, the knowledge base's state
(the cell's world_state slot) becomes the state after the operation. A failed outcome, an
operation the cell refuses once it gets there, one the frames refuse to record, an excursion from
the envelope or a contradicted goal is a deviation: the task operation stops there (the frames
hold what the cell did up to it, the world_state the state before the task operation) and the
report says what was observed, for diagnosis.
"""
from __future__ import annotations

import numbers
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from enum import Enum
from typing import Protocol

from cell.errors import CellError
from cell.monitor import Readings
from cell.operation import ElementaryOperation
from cell.server import OperationalServer, OperationResult
from cell.world import PartState
from golog.kb import KnowledgeBase
from golog.terms import Struct, Term, Var, make_list
from golog.writer import term_to_text
from planner.errors import PlannerError
from planner.frames import fact_of, fact_term
from planner.operation import TaskOperation
from skil.envelope import Excursion

from .errors import DispatchError
from .monitoring import Context, Profiles, initial_context, profile_key, profile_name
from .world_model import HOLDING, cell_frame, part_types

START_TOLERANCE = 2.0      # mm: an operation starts where a nominal one does

# called before the cell runs an elementary operation: (the operation, the context it starts in, the
# operation after it in the step or None, how many the cell has executed so far)
BeforeOperation = Callable[[ElementaryOperation, Context, ElementaryOperation | None, int], object]


class OperationRunner(Protocol):
    """What runs the elementary operations of a step in the cell instead of the cell itself
    (adaptive.MotionRecovery: recovering from anomalies inside motions)."""

    def run(self, cell: OperationalServer, step: TaskOperation, position: int, op: ElementaryOperation,
            following: ElementaryOperation | None, watch: bool = True) -> OperationResult: ...


class Verdict(Enum):
    VERIFIED = "verified"
    CONTRADICTED = "contradicted"
    UNOBSERVABLE = "unobservable"


class StepStatus(Enum):
    DONE = "done"
    DEVIATION = "deviation"


class DeviationKind(Enum):
    OUTCOME = "outcome"          # an elementary operation did not succeed
    REFUSED = "refused"          # the cell refused an operation once its turn came (OperationError)
    FRAMES = "frames"            # the frames refused to record what the cell did (they disagree)
    ENVELOPE = "envelope"        # an operation's trace left its monitoring profile
    GOALS = "goals"              # the sensors contradict a goal of the task operation


@dataclass
class GoalCheck:
    goal: str
    verdict: Verdict


@dataclass
class Deviation:
    """What the monitor saw go wrong, for the diagnosis."""
    task_operation: str
    kind: DeviationKind
    reason: str
    elementary: ElementaryOperation | None = None
    result: OperationResult | None = None
    profile: str | None = None
    excursions: list[Excursion] = field(default_factory=list)
    contradicted: list[str] = field(default_factory=list)
    observation: Readings = field(default_factory=dict)


@dataclass
class StepReport:
    index: int
    name: str
    text: str
    status: StepStatus
    results: list[OperationResult]
    goals: list[GoalCheck]
    observation: Readings
    deviation: Deviation | None = None
    unprofiled: int = 0          # elementary operations that had no monitoring profile


class Dispatcher:
    """Executes task operations in the cell and keeps the knowledge base's picture of it in step."""

    def __init__(self, kb: KnowledgeBase, cell: OperationalServer, initial_state: Iterable[tuple],
                 profiles: Profiles | None = None, before_operation: BeforeOperation | None = None,
                 expand: Callable[[Term], list[ElementaryOperation]] | None = None,
                 starts: dict[str, set[tuple[int, int]]] | None = None, motion: OperationRunner | None = None) -> None:
        """`before_operation(op, context, following, executed)`, if given, is called before the cell runs
        each elementary operation (with the operation after it in the step, or None, and how many the
        cell has executed so far): where faults are provoked. `expand(head)`, if given, gives a task
        operation's elementary operations from the knowledge base as it is when the operation's turn
        comes (where the camera last saw a loose part); without it a step runs as it was planned.
        `starts` (monitoring.profile_starts): where the nominal plan starts each profile's
        operations; an operation that starts elsewhere (after a recovery, from where a part was
        put down) is not judged by its profile, learned on motions from there. `motion`
        (adaptive.MotionRecovery), if given, runs each elementary operation and recovers from
        anomalies inside motions; an operation it recovered counts as done (its recovery motion's
        trace is judged by no profile)."""
        self.kb, self.cell, self.profiles = kb, cell, profiles or Profiles()
        self.motion = motion
        self.before_operation = before_operation
        self.expand = expand
        self.executed = 0
        self.starts = starts
        self.cell_frame = cell_frame(kb)
        self.part_of = part_types(kb)
        self.state: set[tuple] = set(initial_state)
        self.context = initial_context(self.state)
        self._write_state()

    # ------------------------------------------------------------ the knowledge base

    def _write_state(self) -> None:
        self.kb.frames.new_values(self.cell_frame, "world_state",
                                  [make_list([fact_term(f) for f in sorted(self.state)])])

    def record(self, op: ElementaryOperation) -> bool:
        """The elementary operation's effect on the frames, all or nothing; False if the frames refuse it."""
        call = Struct("call_method", (op.resource, Struct("^", (op.operation, "op_implementation")),
                                      make_list([_term(a) for a in op.arguments])))
        try:
            with self.kb.frames.transaction():
                if not self.kb.ask(call):
                    raise _Refused()
        except _Refused:
            return False
        return True

    # ------------------------------------------------------------ before a step
    def check(self, step: TaskOperation) -> None:
        """Raise DispatchError, with nothing changed, if the cell cannot execute the task operation."""
        for condition in step.preconditions:
            negative = isinstance(condition, Struct) and condition.name in ("not", "\\+") and len(condition.args) == 1
            fact = fact_of(condition.args[0] if isinstance(condition, Struct) and negative else condition)
            if (fact in self.state) == negative:
                raise DispatchError(step.name, "-", f"precondition {term_to_text(condition)} does not hold in the "
                                                    "knowledge base's state")
        self.check_static(step)
        tool = self.cell.world.tool.name if self.cell.world.tool else None
        for op in step.elementary:
            if self.cell.resource_kind(op.resource) == "gripper" and op.resource != tool:
                raise DispatchError(step.name, str(op), f"gripper '{op.resource}' will not be on the flange "
                                                        f"(it will carry {tool or 'no tool'})")
            if op.operation == "attach_tool":
                tool = op.name_argument()
            elif op.operation == "detach_tool":
                tool = None
            if op.operation in ("grasp", "ungrasp", "feed"):
                self._check_object(step, op, op.name_argument())

    def check_static(self, step: TaskOperation) -> None:
        """The checks that do not depend on when the step runs: each elementary operation's resource,
        operation, arguments and reach (DispatchError naming the first that fails)."""
        for op in step.elementary:
            try:
                self.cell.check(op, static=True)
            except CellError as error:
                raise DispatchError(step.name, str(op), _without_prefix(str(error), f"{op}: ")) from None

    def _check_object(self, step: TaskOperation, op: ElementaryOperation, obj: str) -> None:
        believed = self._believed_place(obj)
        actual = self.cell.where(obj)
        if believed is None:
            if actual is not None and op.operation != "ungrasp":
                raise DispatchError(step.name, str(op), f"'{obj}' is {actual[0]} at {actual[1]} in the cell, "
                                                        "but the knowledge base does not know it")
            return
        if actual is None and op.operation == "grasp":
            return       # a part gone from its place is what the grasp finds out (the jaws close on nothing)
        if actual is None or not _agrees(believed, actual):
            said = f"{believed[0]} at {believed[1]}" if believed[1] else believed[0]
            seen = f"{actual[0]} at {actual[1]}" if actual else "not in the cell"
            raise DispatchError(step.name, str(op), f"'{obj}' is {seen}, not {said} as the knowledge base says")

    def _believed_place(self, obj: str) -> tuple[str, str | None] | None:
        for fact in self.state:
            if fact[0] == "part_in_pallet" and fact[1] == obj:
                return "pocket", fact[2]
            if fact[0] == "part_available_in_feeder" and fact[1] == obj:
                return "pocket", fact[2]
            if fact[0] in HOLDING and fact[1] == obj:
                return "held", None
            if fact[0] == "represented_by" and fact[2] == obj:
                return "mated", None
            if fact[0] in ("object_on_table", "object_in_the_way") and fact[1] == obj:
                return "on the table", None
        return None

    # ------------------------------------------------------------ a step
    def execute(self, step: TaskOperation, index: int, envelopes: bool = True,
                done: list[OperationResult] | None = None) -> StepReport:
        """Run one task operation of a plan (`index`: its number in the plan, from 1). Without
        `envelopes` the traces are not checked against the monitoring profiles (a recovery's motions
        go where the nominal plan, which the profiles were learned on, never went); the outcomes
        and the goals still are. `done`: the results of its first elementary operations, which were
        executed already (the step goes on after them)."""
        if done:
            return self._run(step, index, envelopes, list(done))
        if self.expand is not None:
            try:
                step.elementary = self.expand(Struct(step.operator, tuple(step.parameters)) if step.parameters
                                              else step.operator)
            except PlannerError as error:
                raise DispatchError(step.name, "-", str(error)) from None
        self.check(step)
        return self._run(step, index, envelopes, [])

    def _run(self, step: TaskOperation, index: int, envelopes: bool, results: list[OperationResult]) -> StepReport:
        unprofiled = 0
        for position, op in enumerate(step.elementary[len(results):], len(results)):
            profile = profile_name(profile_key(op, self.context, self.part_of))
            judged = envelopes and self._from_a_nominal_start(profile)
            following = step.elementary[position + 1] if position + 1 < len(step.elementary) else None
            if self.before_operation is not None:
                self.before_operation(op, self.context, following, self.executed)
            self.executed += 1
            try:
                result = self.cell.run(op) if self.motion is None else \
                    self.motion.run(self.cell, step, position, op, following, watch=judged)
            except CellError as error:
                return self._deviation(step, index, results, unprofiled, Deviation(
                    step.name, DeviationKind.REFUSED, f"{op}: {_without_prefix(str(error), f'{op}: ')}", op,
                    profile=profile))
            results.append(result)
            if not result.ok:
                return self._deviation(step, index, results, unprofiled, Deviation(
                    step.name, DeviationKind.OUTCOME, f"{op}: {result.outcome.value} ({result.reason})", op, result,
                    profile))
            if not self.record(op):
                return self._deviation(step, index, results, unprofiled, Deviation(
                    step.name, DeviationKind.FRAMES, f"{op}: the cell did it, but the knowledge base's "
                                                     "op_implementation refuses it (the frames and the cell disagree)",
                    op, result, profile))
            self.context = self.context.advance(op)
            recovered = result.operation != op.operation      # by a recovery motion: no profile of its own
            excursions = self.profiles.check(profile, result.event_trace()) if judged and not recovered else None
            if excursions is None:
                unprofiled += 1
            elif excursions:
                return self._deviation(step, index, results, unprofiled, Deviation(
                    step.name, DeviationKind.ENVELOPE, f"{op}: {excursions[0]}", op, result, profile, excursions))
        observation = self._observe(results)
        goals = [GoalCheck(term_to_text(g), self._verify(g)) for g in step.goals]
        contradicted = [g.goal for g in goals if g.verdict is Verdict.CONTRADICTED]
        if contradicted:
            deviation = Deviation(step.name, DeviationKind.GOALS, f"the sensors contradict {', '.join(contradicted)}",
                                  contradicted=contradicted, observation=observation)
            return StepReport(index, step.name, step.text(), StepStatus.DEVIATION, results, goals, observation,
                              deviation, unprofiled)
        self.state = step.after(self.state)
        self._write_state()
        return StepReport(index, step.name, step.text(), StepStatus.DONE, results, goals, observation,
                          unprofiled=unprofiled)

    def _from_a_nominal_start(self, profile: str) -> bool:
        """Whether the robot stands (within 2 mm) where the nominal plan starts operations of this profile."""
        if self.starts is None:
            return True
        x, y = self.cell.world.pose().position()[:2]        # mm, as the controller reports it
        return any(abs(x - sx) <= START_TOLERANCE and abs(y - sy) <= START_TOLERANCE
                   for sx, sy in self.starts.get(profile, ()))

    def _deviation(self, step: TaskOperation, index: int, results: list[OperationResult], unprofiled: int,
                   deviation: Deviation) -> StepReport:
        deviation.observation = self._observe(results)
        return StepReport(index, step.name, step.text(), StepStatus.DEVIATION, results, [], deviation.observation,
                          deviation, unprofiled)

    # ------------------------------------------------------------ sensing
    def _observe(self, results: list[OperationResult]) -> Readings:
        """Read the sensors into the cell's frame, with what each elementary operation reported."""
        observation = self.look()
        reported = [Struct("result", (r.operation, r.resource, make_list(_arguments(r)), r.outcome.value,
                                      make_list(list(r.pose.position()))))
                    for r in results]
        self.kb.frames.new_values(self.cell_frame, "operation_results", [make_list(reported)])
        return observation

    def look(self) -> Readings:
        """Read the sensors into the cell's frame (what the operations reported stays as it was)."""
        observation = self.cell.observe()
        readings = [Struct("reading", (_sensor(k), _term(v))) for k, v in observation.items() if k != "wrench"]
        self.kb.frames.new_values(self.cell_frame, "sensor_readings", [make_list(readings)])
        return observation

    def _verify(self, goal: Term) -> Verdict:
        check = Var("Check")
        rule = Struct("fact_evidence", (goal, check))
        if not self.kb.ask(rule):
            return Verdict.UNOBSERVABLE
        return Verdict.VERIFIED if self.kb.ask(Struct(",", (rule, Struct("call", (check,))))) else Verdict.CONTRADICTED


class _Refused(Exception):
    """The frames' op_implementation failed: undo the transaction."""


def _agrees(believed: tuple[str, str | None], actual: tuple[PartState, str]) -> bool:
    state, place = believed
    if state == "on the table":
        return actual[0] in (PartState.FREE, PartState.FALLEN, PartState.POCKET)
    return actual[0] == state and (place is None or actual[1] == place)


def _without_prefix(text: str, prefix: str) -> str:
    return text[len(prefix):] if text.startswith(prefix) else text


def _term(value: object) -> Term:
    """A Python value (a reading, an argument) as a golog term."""
    if value is None:
        return "none"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (list, tuple)):
        return make_list([_term(v) for v in value])
    if isinstance(value, numbers.Integral):
        return int(value)             # a numpy integer is no golog number
    if isinstance(value, numbers.Real):
        return float(value)
    if isinstance(value, (str, Struct, Var)):
        return value
    raise TypeError(f"not a value the knowledge base can hold: {value!r}")


def _sensor(key: str) -> Term:
    """presence:feeder_sp -> presence(feeder_sp); tool_id -> tool_id."""
    kind, _, resource = key.partition(":")
    return Struct(kind, (resource,)) if resource else kind


def _arguments(result: OperationResult) -> list[Term]:
    """The arguments the elementary operation was asked with (its ElementaryOperation's), as terms."""
    return [_term(a) for a in result.request.arguments] if result.request is not None else []
