"""Failure recovery (seed 001, section 4): after a deviation the robot is retracted to the travel
height and the failure diagnosed; then, in this order, a stored episode whose schema unifies with
the failure is adapted, or the planner replans from the identified state (when the diagnosis
identifies it uniquely), or the tutor is asked. A recovery plan is executed in the cell under the
same monitoring, a fault during it being recovered the same way (to a bounded depth); a successful
recovery that did not come from an episode is generalised (ebl.py) and stored. What cannot be
recovered ends in a safe stop: the part put down, the tool stored, the robot parked.

The recovery plan is the part of a plan from the identified state up to where the failed operation
is done again (the same operator: the same pick, the assembly of the same component, perhaps with
a spare); the assembly then goes on by a plan from the state the recovery reached.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field, replace

from cell.operation import ElementaryOperation
from golog.terms import Struct, bind_unify, make_list, resolve, undo
from golog.writer import term_to_text
from planner.errors import PlannerError
from planner.frame_plan import plan_problem
from planner.frames import FrameOperator, fact_of, fact_term, task_operators
from planner.ground import GroundOperator
from planner.operation import TaskOperation, expand, ground_conditions, task_operations

from .diagnosis import Diagnosis, ErrorModel, diagnose
from .dispatch import StepReport, StepStatus
from .ebl import Schema, bind_operator, generalise, instantiate
from .errors import DispatchError, SupervisorError
from .monitoring import Context
from .store import EpisodeStore

RECOVERY_PROBLEM = "recovery_problem"
RECOVERY_OPERATORS = "recovery_operator"     # the class of the operators recovery problems add
MAX_DEPTH = 2                 # recoveries inside recoveries
MAX_ATTEMPTS = 3              # failures of one task operation before a safe stop
# the retract's guard: near the arm's vertical force limit (180 N; 5 counts a newton)
RETRACT_GUARD = {"any": [{"sensor": "dFz", "op": ">", "value": 850}, {"sensor": "dFz", "op": "<", "value": -850},
                         {"sensor": "dFxy", "op": ">", "value": 600}]}


@dataclass
class Recovery:
    """One recovery: what failed, how it was diagnosed, how it was recovered."""
    step: str
    failure: str | None
    causes: list[str]
    by: str                       # episode, replan, tutor, or none (a safe stop followed)
    plan: list[str] = field(default_factory=list)
    episode: int | None = None    # the episode used
    learned: int | None = None    # the episode stored from it
    seconds: float = 0.0
    depth: int = 0
    note: str = ""


class Tutor:
    """Who is asked when neither an episode nor replanning recovers: returns the recovery plan as
    ground operator heads (golog terms) and the facts it knows to be true, or None to stop."""

    def recovery(self, recoverer: "Recoverer", diagnosis: Diagnosis) -> tuple[list, list[tuple]] | None:
        raise NotImplementedError


class ScriptedTutor(Tutor):
    """A tutor who saw the fault happen (tests, campaigns): it knows the root cause, states its
    facts, and gives the recovery part of a plan from there."""

    def __init__(self, schedule=None):
        self.schedule = schedule
        self.calls = 0

    def recovery(self, recoverer, diagnosis):
        self.calls += 1
        fault = self.schedule.injected[-1] if self.schedule and self.schedule.injected else None
        truth = set()
        if fault is not None:
            kind = fault.fault.kind
            target = fault.fault.target or diagnosis.held
            if kind == "defective_part":
                truth.add(("defective", target))
            elif kind == "missing_part":
                truth.add(("missing", target))
            elif kind in ("collision", "obstruction") and not fault.fault.moving:
                return None          # an object stands in the way: a person must take it out
        plan = recoverer.plan_from(diagnosis.state | truth)
        if plan is None:
            return None
        return [s.head for s in recovery_part(plan, diagnosis.step)], sorted(truth)


def recovery_part(plan: list[TaskOperation], failed: TaskOperation) -> list[TaskOperation]:
    """The steps of a plan before the failed operation is done again."""
    for i, step in enumerate(plan):
        if step.operator == failed.operator and _same_target(step, failed):
            return plan[:i]
    return plan


def _same_target(step: TaskOperation, failed: TaskOperation) -> bool:
    if failed.operator == "assemble_component":
        return step.parameters[3] == failed.parameters[3]          # the same component
    return True


class Recoverer:
    def __init__(self, supervisor, store: EpisodeStore | None = None, tutor: Tutor | None = None):
        self.supervisor = supervisor
        self.kb = supervisor.kb
        self.store = store if store is not None else EpisodeStore()
        self.tutor = tutor
        self.model = ErrorModel(self.kb)
        self.records: list[Recovery] = []
        nominal = supervisor.plan.frame_task
        self.task = replace(nominal, operators={name: FrameOperator.read(self.kb, name) for name in
                                                task_operators(self.kb, nominal.problem) +
                                                [str(n) for n in self.kb.get_values(RECOVERY_OPERATORS, "subtypes") or []]})
        self.attempts: dict[str, int] = {}
        self.plans = 0

    # ------------------------------------------------------------ planning
    def plan_from(self, state: set[tuple], goal: list[tuple] | None = None) -> list[TaskOperation] | None:
        """A plan from `state` to the problem's goal (or `goal`), as task operations; None if none."""
        frames = self.kb.frames
        if frames.exists(RECOVERY_PROBLEM):
            frames.delete_frame(RECOVERY_PROBLEM)
        frames.new_frame(RECOVERY_PROBLEM)
        frames.new_values(RECOVERY_PROBLEM, "isa", [self.supervisor.problem])
        frames.new_values(RECOVERY_PROBLEM, "extra_operators", [RECOVERY_OPERATORS])
        frames.new_values(RECOVERY_PROBLEM, "initial_state", [make_list([fact_term(f) for f in sorted(state)])])
        if goal is not None:
            frames.new_values(RECOVERY_PROBLEM, "goal", [make_list([fact_term(f) for f in goal])])
        self.plans += 1
        result = plan_problem(self.kb, RECOVERY_PROBLEM)
        if not result.result.solved:
            return None
        return task_operations(result.frame_task, result.result.plan, f"recovery_{self.plans}")

    def operations(self, heads: list, name: str) -> list[TaskOperation]:
        """Task operations of ground operator heads, from the state the dispatcher is in (a
        SupervisorError naming the head that is not one)."""
        task = self.task
        state = set(self.supervisor.dispatcher.state)
        steps = []
        for i, head in enumerate(heads, 1):
            head = resolve(head)
            operator = _name(head)
            if operator not in task.operators:
                raise SupervisorError(f"{term_to_text(head)}: '{operator}' is not a task-level operator "
                                      f"(operators: {', '.join(sorted(task.operators))})")
            args = _all_parameters(task, operator, head, state)
            if args is None:
                raise SupervisorError(f"{term_to_text(head)}: its preconditions do not hold in the state")
            ground = GroundOperator(term_to_text(head), operator, args, 1.0, ())
            try:
                head_term, preconditions, goals = ground_conditions(task, ground, state)
                shown = list(head.args) if isinstance(head, Struct) else []
                step = TaskOperation(f"{name}_{i:02d}_{operator}", operator, shown, preconditions, goals,
                                     expand(task, head_term), _deletes(task, operator, args))
            except PlannerError as error:
                raise SupervisorError(f"{term_to_text(head)}: {error}") from None
            state = (state - {fact_of(t) for t in step.deletes}) | {fact_of(g) for g in step.goals}
            steps.append(step)
        return steps

    # ------------------------------------------------------------ recovering
    def recover(self, step: TaskOperation, report: StepReport, before: set[tuple], depth: int = 0,
                on_report=None) -> list[TaskOperation] | None:
        """Recover from a deviation of `step` (started in state `before`): the steps to go on with,
        or None for a safe stop. `on_report(report)` sees every step the recovery executes."""
        start = time.perf_counter()
        self.attempts[step.name] = self.attempts.get(step.name, 0) + 1
        dispatcher = self.supervisor.dispatcher
        if not self.retract():
            self._record(step, None, [], "none", start, depth, note="the robot could not be retracted")
            return None
        robot = self.supervisor.cell.robot
        diagnosis = diagnose(self.kb, self.model, step, report, before, robot)
        if diagnosis is None:
            self._record(step, None, [], "none", start, depth, note=f"no known failure: {report.deviation.reason}")
            return None
        self._set_state(diagnosis.state)
        causes = [c.name for c in diagnosis.causes]
        if self.attempts[step.name] > MAX_ATTEMPTS or depth > MAX_DEPTH:
            self._record(step, diagnosis.failure, causes, "none", start, depth,
                         note="failed too often" if depth <= MAX_DEPTH else "recovery nested too deep")
            return None
        # (a) an episode
        for episode in self.store.candidates(step.operator, diagnosis.failure):
            match_start = time.perf_counter()
            found = instantiate(self.kb, episode.schema, step, diagnosis.failure, dispatcher.state)
            match = time.perf_counter() - match_start
            if found is None:
                continue
            heads, facts = found
            try:
                steps = self._with_facts(facts, lambda: self.operations(heads, f"episode_{episode.id}"))
            except SupervisorError:
                continue
            ok, rest = self._execute_steps(steps, facts, depth, on_report)
            self.store.record_use(episode.id, ok, match)
            if ok:
                self._record(step, diagnosis.failure, causes, "episode", start, depth,
                             [s.text() for s in steps], episode=episode.id)
                return rest if rest is not None else self._resume()
        # (b) replanning, when the state is identified
        if diagnosis.unique:
            plan_start = time.perf_counter()
            plan = self.plan_from(dispatcher.state)
            planning = time.perf_counter() - plan_start
            if plan is not None:
                prefix = recovery_part(plan, step)
                ok, rest = self._execute_steps(prefix, [], depth, on_report)
                if ok:
                    learned = self._learn(step, diagnosis, [], prefix, planning)
                    self._record(step, diagnosis.failure, causes, "replan", start, depth,
                                 [s.text() for s in prefix], learned=learned)
                    return rest if rest is not None else plan[len(prefix):]
        # (c) the tutor
        if self.tutor is not None:
            plan_start = time.perf_counter()
            answer = self.tutor.recovery(self, diagnosis)
            planning = time.perf_counter() - plan_start
            if answer is not None:
                heads, facts = answer
                try:
                    steps = self._with_facts(facts, lambda: self.operations(heads, f"tutor_{len(self.records) + 1}"))
                except SupervisorError as error:
                    self._record(step, diagnosis.failure, causes, "none", start, depth, note=f"tutor: {error}")
                    return None
                ok, rest = self._execute_steps(steps, facts, depth, on_report)
                if ok:
                    learned = self._learn(step, diagnosis, facts, steps, planning)
                    self._record(step, diagnosis.failure, causes, "tutor", start, depth,
                                 [s.text() for s in steps], learned=learned)
                    return rest if rest is not None else self._resume()
        self._record(step, diagnosis.failure, causes, "none", start, depth, note="no recovery")
        return None

    def _with_facts(self, facts, build):
        self._set_state(set(self.supervisor.dispatcher.state) | set(facts))
        return build()

    def _execute_steps(self, steps: list[TaskOperation], facts, depth: int, on_report) -> tuple[bool, list | None]:
        """Execute recovery steps, recovering from their own deviations: whether the recovery got
        through, and the rest of the assembly when a nested recovery planned it."""
        dispatcher = self.supervisor.dispatcher
        self._set_state(set(dispatcher.state) | set(facts))
        agenda = list(steps)
        while agenda:
            current = agenda.pop(0)
            before = set(dispatcher.state)
            try:
                report = dispatcher.execute(current, 0, envelopes=False)
            except DispatchError:
                return False, None
            if on_report is not None:
                on_report(report)
            if report.status is not StepStatus.DONE:
                rest = self.recover(current, report, before, depth + 1, on_report)
                return rest is not None, rest
        return True, None

    def _resume(self) -> list[TaskOperation] | None:
        """The rest of the assembly from the state reached."""
        return self.plan_from(set(self.supervisor.dispatcher.state))

    def _learn(self, step, diagnosis: Diagnosis, facts, recovery: list[TaskOperation], planning: float) -> int | None:
        if not recovery:
            schema = Schema(*_redo_schema(self.task, step, diagnosis.failure))
        else:
            schema = generalise(self.task, step, diagnosis.failure,
                                sorted(set(facts)), recovery)
        return self.store.add(schema, schema.skeleton(self.kb), planning)

    def _set_state(self, state: set[tuple]) -> None:
        dispatcher = self.supervisor.dispatcher
        dispatcher.state = set(state)
        dispatcher._write_state()
        seen = self.supervisor.cell.observe()
        dispatcher.context = Context(seen["tool_id"], seen["held"])

    def retract(self) -> bool:
        """Bring the robot up to the travel height where it stands (twice at most), pulling harder
        than a motion's guard allows: a part may be stuck where it jammed."""
        cell = self.supervisor.cell
        for _ in range(2):
            pose = cell.observe()["pose"]
            travel = cell.layout.robot.safe_z * 1000
            if pose[2] >= travel - 1.0:
                return True
            op = ElementaryOperation("depart", cell.robot, ((round(pose[0], 3), round(pose[1], 3), travel,
                                                             round(pose[3], 3)),))
            result = cell.run(op, guard=RETRACT_GUARD)
            if result.ok:
                self.supervisor.dispatcher.record(op)
        return cell.observe()["pose"][2] >= cell.layout.robot.safe_z * 1000 - 1.0

    def safe_stop(self, on_report=None) -> bool:
        """Put down what the robot holds, store its tool and park it (by a plan to that goal);
        whether it got there."""
        dispatcher = self.supervisor.dispatcher
        robot = self.supervisor.cell.robot
        if not self.retract():
            return False
        plan = self.plan_from(set(dispatcher.state), [("robot_free", robot), ("no_tool_attached", robot)])
        if plan is None:
            return False
        for step in plan:
            try:
                report = dispatcher.execute(step, 0, envelopes=False)
            except DispatchError:
                return False
            if on_report is not None:
                on_report(report)
            if report.status is not StepStatus.DONE:
                return False
        return True

    def _record(self, step, failure, causes, by, start, depth, plan=None, episode=None, learned=None, note=""):
        self.records.append(Recovery(step.name, failure, causes, by, plan or [], episode, learned,
                                     time.perf_counter() - start, depth, note))


def _redo_schema(task, step: TaskOperation, failure: str):
    """The schema of a recovery that only does the failed operation again: its failed operator with
    variables and no steps (the operation itself is the rest of the assembly)."""
    operator = task.operators[step.operator].fresh()
    return operator.head, failure, [], [], []


def _all_parameters(task, operator: str, head, state: set[tuple]) -> tuple | None:
    """All the operator's parameters for a head (bind_operator), or None."""
    schema = task.operators[operator].fresh()
    parameters = schema.parameters()        # before any binding: they are the unbound variables
    trail: list = []
    try:
        if not bind_operator(task.kb, schema, head, trail, state):
            return None
        return tuple(resolve(v) for v in parameters)
    finally:
        undo(trail, 0)


def _functor(term) -> str:
    term = resolve(term)
    return term.name if isinstance(term, Struct) else str(term)


def _deletes(task, operator: str, args: tuple) -> list:
    schema = task.operators[operator].fresh()
    trail: list = []
    for variable, value in zip(schema.parameters(), args):
        bind_unify(variable, value, trail)
    try:
        return [resolve(t) for t in schema.delete]
    finally:
        undo(trail, 0)


def _name(term) -> str:
    term = resolve(term)
    if isinstance(term, Struct) and term.name in ("not", "\\+") and len(term.args) == 1:
        return _name(term.args[0])
    return term.name if isinstance(term, Struct) else str(term)
