"""Failure recovery (seed 001, section 4): a deviation that diagnosis does not confirm as a failure
lets the step go on; otherwise the robot is retracted to the travel height and the failure
diagnosed; then, in this order, a stored episode whose schema unifies with the failure is adapted,
or the planner replans from the identified state (when the causes left leave different states,
from the likeliest one's: the recovery is then also a verification, and a failed redo rules the
assumed causes out), or the tutor is asked. A recovery plan is executed in the cell under the
same monitoring, a fault during it being recovered the same way (to a bounded depth); a successful
recovery that did not come from an episode is generalised (ebl.py) and stored. What cannot be
recovered ends in a safe stop: the part put down, the tool stored, the robot parked.

The recovery plan is the part of a plan from the identified state up to where the failed operation
is done again (the same operator: the same pick, the assembly of the same component, perhaps with
a spare); the assembly then goes on by a plan from the state the recovery reached.
"""
from __future__ import annotations

import time
from abc import ABC, abstractmethod
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field, replace
from enum import Enum, StrEnum
from functools import partial
from typing import TYPE_CHECKING, TypeVar

from cell.operation import ElementaryOperation
from golog.errors import GologError
from golog.reader import read_term
from golog.terms import Struct, Term, bind_unify, make_list, resolve, term_variables, undo
from golog.writer import term_to_text
from planner.errors import PlannerError
from planner.frame_plan import plan_problem
from planner.frames import FrameOperator, FrameTask, _is_negative, fact_of, fact_term, task_operators
from planner.ground import GroundOperator
from planner.limits import LimitExceeded
from planner.operation import TaskOperation, expand, ground_conditions, task_operations

from .diagnosis import PLACES, Diagnosis, ErrorModel, as_sensed, confirmed, diagnose, fact_text, in_the_way, sensed_facts
from .dispatch import Dispatcher, StepReport, StepStatus
from .ebl import HANDLING, Schema, SchemaParts, bind_operator, generalise, instantiate
from .errors import DispatchError, SupervisorError
from .monitoring import Context
from .store import EpisodeStore

if TYPE_CHECKING:
    from .faults import FaultSchedule, Injected
    from .supervisor import Supervisor

T = TypeVar("T")
OnReport = Callable[[StepReport], object]      # sees every step a recovery executes

RECOVERY_PROBLEM = "recovery_problem"
RECOVERY_OPERATORS = "recovery_operator"     # the class of the operators recovery problems add
PLANNING_LIMIT = 10.0         # s for one recovery plan
SETTLE_SAMPLES = 72           # 1.5 s at the sensor's 47.6 Hz: what was thrown has gone, what swings has stopped
SAFE_STOP_ATTEMPTS = 3        # a fault may meet the safe stop too
MAX_DEPTH = 2                 # recoveries inside recoveries
MAX_ATTEMPTS = 3              # failures of one task operation (the same head) before a safe stop
# the retract's guard: near the arm's vertical force limit (180 N; 5 counts a newton)
RETRACT_GUARD = {"any": [{"sensor": "dFz", "op": ">", "value": 850}, {"sensor": "dFz", "op": "<", "value": -850},
                         {"sensor": "dFxy", "op": ">", "value": 600}]}


class RecoveredBy(StrEnum):
    """How a deviation was recovered (the values are what the campaigns' JSON says)."""
    EPISODE = "episode"           # by a stored episode
    REPLAN = "replan"             # by replanning from the identified state
    TUTOR = "tutor"               # by the tutor's plan
    UNCONFIRMED = "unconfirmed"   # no failure: the step went on
    NONE = "none"                 # not recovered: a safe stop followed


class _Progress(Enum):
    """How executing a recovery's steps went (Recoverer._execute_steps)."""
    DONE = "done"                 # every step was done
    REFUSED = "refused"           # the cell refused the first before anything moved
    RECOVERED = "recovered"       # a deviation of one was recovered, with the rest of the assembly planned
    FAILED = "failed"             # one could not be recovered, or was refused later


@dataclass
class Recovery:
    """One recovery: what failed, how it was diagnosed, how it was recovered."""
    step: str                     # the task operation's frame name
    operation: str                # its head
    failure: str | None
    causes: list[str]
    by: RecoveredBy
    plan: list[str] = field(default_factory=list)
    episode: int | None = None    # the episode used
    learned: int | None = None    # the episode stored from it
    seconds: float = 0.0
    depth: int = 0
    note: str = ""


@dataclass
class TutorAnswer:
    """What the tutor gives: the recovery plan as ground operator heads (golog terms), the facts it
    knows to be true, and what it did with its own hands (nothing to learn from: the next time the
    cell cannot do it)."""
    steps: list[Term]
    facts: list[tuple] = field(default_factory=list)
    intervened: str = ""
    stop: bool = False            # no recovery: the facts are told, then the cell stops safely


class Tutor(ABC):
    """Who is asked when neither an episode nor replanning recovers (None: stop)."""

    @abstractmethod
    def recovery(self, recoverer: Recoverer, diagnosis: Diagnosis) -> TutorAnswer | None:
        """The recovery for a diagnosed failure, or None."""

    def clear(self, recoverer: Recoverer) -> str:
        """The request of a safe stop that could not get the robot safe: clear the way by hand
        (what was done; nothing by default)."""
        return ""


class ScriptedTutor(Tutor):
    """A tutor who saw the fault happen (tests, campaigns): it knows the root cause, states its
    facts, and gives the recovery part of a plan from there."""

    def __init__(self, schedule: FaultSchedule | None = None) -> None:
        self.schedule = schedule
        self.calls = 0

    def recovery(self, recoverer: Recoverer, diagnosis: Diagnosis) -> TutorAnswer | None:
        self.calls += 1
        truth: set[tuple] = set()
        intervened = ""
        fault = self.cause(diagnosis)
        if fault is not None:
            kind = fault.fault.kind
            if kind == "defective_part":
                truth.add(("defective", fault.fault.target))
            elif kind == "missing_part":
                truth.add(("missing", fault.fault.target))
            elif kind in ("collision", "obstruction") and not fault.fault.moving:
                removed = recoverer.supervisor.cell.remove_unexpected_objects()
                intervened = f"took {', '.join(removed)} out of the cell" if removed else ""
        binned = recoverer.supervisor.cell.bin_loose_parts()
        if binned:
            intervened = "; ".join(filter(None, [intervened, f"put {', '.join(binned)} into the bin"]))
        truth |= {("object_discarded", name) for name in binned}
        plan = recoverer.plan_from(diagnosis.state | truth)
        if plan is None:
            return TutorAnswer([], sorted(truth), intervened, stop=True)
        return TutorAnswer([s.head for s in recovery_part(plan, diagnosis.step)], sorted(truth), intervened)

    def clear(self, recoverer: Recoverer) -> str:
        cell = recoverer.supervisor.cell
        removed, binned = cell.remove_unexpected_objects(), cell.bin_loose_parts()
        return "; ".join(filter(None, [f"took {', '.join(removed)} out of the cell" if removed else "",
                                       f"put {', '.join(binned)} into the bin" if binned else ""]))

    def cause(self, diagnosis: Diagnosis) -> Injected | None:
        """The provoked fault behind a failure, as the person who saw them all would tell: a
        defective or missing part among the objects of the failure (the held one or the one it
        mates with), else the latest fault."""
        injected = list(self.schedule.injected) if self.schedule else []
        objects = {diagnosis.held, diagnosis.host} - {None}
        for fault in reversed(injected):
            if fault.fault.kind in ("defective_part", "missing_part") and fault.fault.target in objects:
                return fault
        return next((f for f in reversed(injected) if f.fault.kind not in ("defective_part", "missing_part")), None)


class PromptTutor(Tutor):
    """A person at a prompt: shown the failure, its possible causes and the identified state, they
    type the recovery plan, one task operation a line (`plan` shows what the planner would do from
    the state with the facts given so far, `fact F` states a fact, `operators` lists the operators,
    an empty line ends the plan, `stop` gives up)."""

    def __init__(self, read: Callable[[str], str] = input, write: Callable[[str], object] = print) -> None:
        self.read, self.write = read, write
        self.calls = 0

    def clear(self, recoverer: Recoverer) -> str:
        try:
            return self.read("the robot cannot get to a safe place: clear its way, then press enter> ") or "cleared"
        except EOFError:
            return ""

    def recovery(self, recoverer: Recoverer, diagnosis: Diagnosis) -> TutorAnswer | None:
        self.calls += 1
        self.write(f"failure: {diagnosis.text()}")
        self.write("state: " + ", ".join(fact_text(f) for f in sorted(diagnosis.state)
                                         if f[0] not in ("object_type", "pallet_in_system", "next_object_name")))
        steps: list[Term] = []
        facts: list[tuple] = []
        while True:
            try:
                line = self.read("recovery> ").strip()
            except EOFError:
                return None
            if line == "stop":
                return None
            if not line:
                return TutorAnswer(steps, facts)
            if line == "operators":
                self.write(", ".join(sorted(recoverer.task.operators)))
            elif line == "plan":
                plan = recoverer.plan_from(diagnosis.state | set(facts))
                self.write("no plan" if plan is None else
                           "\n".join(s.text() for s in recovery_part(plan, diagnosis.step)) or "(do it again)")
            else:
                try:
                    term = read_term(line[5:] if line.startswith("fact ") else line)
                    if line.startswith("fact "):
                        facts.append(fact_of(term))
                    else:
                        steps.append(term)
                except (GologError, ValueError) as error:
                    self.write(f"not understood: {error}")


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
    def __init__(self, supervisor: Supervisor, store: EpisodeStore | None = None, tutor: Tutor | None = None,
                 planning_limit: float = PLANNING_LIMIT, on_diagnosis: Callable[[Diagnosis | None], object] | None = None,
                 assume: bool = True) -> None:
        """`planning_limit`: seconds a recovery plan may take (a state the planner cannot recover
        from may not be proved hopeless quickly); `on_diagnosis(diagnosis)` sees every diagnosis
        (None when a deviation showed no known failure); `assume`: replan on the likeliest cause
        when the causes left leave different states (False: replan only from a state identified
        uniquely, and ask the tutor otherwise, as the original system did; no good part is thrown
        away on a wrong guess)."""
        self.planning_limit = planning_limit
        self.assume = assume
        self.on_diagnosis = on_diagnosis
        self.supervisor = supervisor
        self.kb = supervisor.kb
        self.store = store if store is not None else EpisodeStore()
        self.tutor = tutor
        self.model = ErrorModel(self.kb)
        self.records: list[Recovery] = []
        nominal = supervisor.planned()[0].frame_task
        self.task = replace(nominal, operators={name: FrameOperator.read(self.kb, name) for name in
                                                task_operators(self.kb, nominal.problem) +
                                                [str(n) for n in self.kb.get_values(RECOVERY_OPERATORS, "subtypes") or []]})
        self.attempts: dict[str, int] = {}
        self.diagnoses: list[Diagnosis | None] = []
        self.unusable_episodes: list[tuple[int, str]] = []   # episodes whose schema this knowledge base cannot read
        self.last_diagnosis: dict[str, Diagnosis | None] = {}     # by failed operation (its head)
        self.refuted: dict[str, set[str]] = {}
        self.assumed: dict[str, set[str]] = {}    # by failed operation: the causes its recovery assumed
        self.plans = 0

    @property
    def dispatcher(self) -> Dispatcher:
        """The supervisor's dispatcher (of the plan it made)."""
        return self.supervisor.planned()[1]

    # ------------------------------------------------------------ planning
    def plan_from(self, state: set[tuple], goal: list[tuple] | None = None, clear: bool = True) -> list[TaskOperation] | None:
        """A plan from `state` to the problem's goal (or `goal`), as task operations; None if none.
        With `clear`, loose parts in the way (fallen over a station) are cleared to the buffer first:
        no operator of the plan asks for its station to be clear, so a plan would work round them."""
        state = self._told(state)
        blocking = sorted(f[1] for f in state if f[0] == "object_in_the_way") if clear else []
        if not blocking:
            return self._plan(state, goal)
        clearing = self._plan(state, [("object_on_table", name) for name in blocking])
        if clearing is None:
            return None
        for step in clearing:
            state = step.after(state)
        rest = self._plan(state, goal)
        return None if rest is None else clearing + rest

    def _plan(self, state: set[tuple], goal: list[tuple] | None) -> list[TaskOperation] | None:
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
        try:
            result = plan_problem(self.kb, RECOVERY_PROBLEM, time_limit=self.planning_limit)
        except LimitExceeded:    # out of time (or memory) while grounding: no plan, as out of it searching
            return None
        if not result.result.solved:
            return None
        try:
            return task_operations(result.frame_task, result.result.plan, f"recovery_{self.plans}")
        except PlannerError:
            return None          # an operation of the plan cannot be expanded here (no room on the buffer)

    def operations(self, heads: list[Term], name: str, state: set[tuple] | None = None) -> list[TaskOperation]:
        """Task operations of ground operator heads, from `state` (by default the one the dispatcher
        is in); a SupervisorError naming the head that is not one."""
        task = self.task
        state = set(self.dispatcher.state if state is None else state)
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
                head_term = resolve(head_term)
                shown = list(head_term.args) if isinstance(head_term, Struct) else []
                step = TaskOperation(f"{name}_{i:02d}_{operator}", operator, shown, preconditions, goals,
                                     expand(task, head_term), _deletes(task, operator, args))
            except PlannerError as error:
                raise SupervisorError(f"{term_to_text(head)}: {error}") from None
            state = step.after(state)
            steps.append(step)
        return steps

    # ------------------------------------------------------------ recovering
    def recover(self, step: TaskOperation, report: StepReport, before: set[tuple], depth: int = 0,
                on_report: OnReport | None = None) -> list[TaskOperation] | None:
        """Recover from a deviation of `step` (started in state `before`): the steps to go on with,
        or None for a safe stop. `on_report(report)` sees every step the recovery executes. A
        recovery counts (and is learned) only when the failed operation, done again after it, is
        done: that is what verifies it."""
        start = time.perf_counter()
        deviation = report.deviation
        if deviation is None:
            raise SupervisorError(f"{step.text()}: the report shows no deviation to recover from")
        key = step.text()
        self.attempts[key] = self.attempts.get(key, 0) + 1
        if not confirmed(self.kb, self.supervisor.diagnoser, step, deviation, self.dispatcher.context) \
                and self.attempts[key] <= MAX_ATTEMPTS:
            return self._go_on(step, report, before, depth, on_report, start)
        if not self.retract():
            self._record(step, None, [], RecoveredBy.NONE, start, depth, note="the robot could not be retracted")
            return None
        context = self.dispatcher.context
        observation = self.dispatcher.look()       # what the sensors read now that the cell has settled
        # the operation failed again after a recovery: the transient causes and the causes it
        # assumed are refuted
        previous = self.last_diagnosis.get(key)
        refuted = self.refuted.setdefault(key, set())
        if previous is not None:
            refuted |= {c.name for c in previous.causes if c.transient or len(previous.causes) == 1}
            refuted |= self.assumed.pop(key, set())
        diagnosis = diagnose(self.kb, self.model, step, report, before, self.supervisor.cell.robot,
                             self.supervisor.diagnoser, context, frozenset(refuted), observation)
        self.last_diagnosis[key] = diagnosis
        self.diagnoses.append(diagnosis)
        if self.on_diagnosis is not None:
            self.on_diagnosis(diagnosis)
        if diagnosis is None:
            self._record(step, None, [], RecoveredBy.NONE, start, depth, note=f"no known failure: {deviation.reason}")
            return None
        self._set_state(diagnosis.state)
        causes = [c.name for c in diagnosis.causes]
        if self.attempts[key] > MAX_ATTEMPTS or depth > MAX_DEPTH:
            self._give_up(diagnosis)
            self._record(step, diagnosis.failure, causes, RecoveredBy.NONE, start, depth,
                         note="failed too often" if depth <= MAX_DEPTH else "recovery nested too deep")
            return None
        identified = set(self.dispatcher.state)
        # (a) an episode (none can take away what needs a person's hands)
        for episode in [] if self._needs_hands(identified) else self.store.candidates(step.operator, diagnosis.failure):
            match_start = time.perf_counter()
            try:
                found = instantiate(self.kb, episode.schema, step, diagnosis.failure, identified)
                adapted = found is None
                if adapted:      # its conditions on the state do not hold: plan along its skeleton
                    found = instantiate(self.kb, episode.schema, step, diagnosis.failure, identified, on_state=False)
            except SupervisorError as error:    # a schema this knowledge base cannot read: not used
                self.unusable_episodes.append((episode.id, str(error)))
                continue
            steps = None
            if found is not None:
                heads, facts = found
                try:
                    steps = self._along(heads, facts, f"episode_{episode.id}") if adapted else \
                        self._with_facts(facts, partial(self.operations, heads, f"episode_{episode.id}"))
                except SupervisorError:
                    steps = None
            match = time.perf_counter() - match_start
            if steps is None:
                self._set_state(identified)
                continue
            outcome = self._attempt(steps, facts, None, step, depth, on_report)
            self.store.record_use(episode.id, outcome is not None and outcome[0], match)
            if outcome is not None:
                done, rest = outcome
                self._record(step, diagnosis.failure, causes, RecoveredBy.EPISODE if done else RecoveredBy.NONE,
                             start, depth, [s.text() for s in steps], episode=episode.id,
                             note=_after_redo("adapted along its skeleton" if adapted else "", done, rest))
                return rest
            self._set_state(identified)
        # (b) replanning from the identified state; when the causes leave different states, from
        # the likeliest in turn: the redone operation verifies the assumption (if it fails again,
        # the assumed causes are ruled out)
        hypotheses = diagnosis.hypotheses() or [(frozenset(), [])]
        for assumed_facts, assumed in hypotheses if self.assume or diagnosis.unique else []:
            if self._needs_hands(identified | assumed_facts):
                continue
            plan_start = time.perf_counter()
            plan = self.plan_from(identified | assumed_facts)
            planning = time.perf_counter() - plan_start
            if plan is None:
                continue
            prefix = recovery_part(plan, step)
            if not diagnosis.unique:
                self.assumed[key] = set(assumed)
            outcome = self._attempt(prefix, sorted(assumed_facts), plan[len(prefix):], step, depth, on_report)
            if outcome is None:
                self._set_state(identified)
                continue
            done, rest = outcome
            learned = self._learn(step, diagnosis, sorted(assumed_facts) if not diagnosis.unique else [], prefix,
                                  planning) if done else None
            self._record(step, diagnosis.failure, causes, RecoveredBy.REPLAN if done else RecoveredBy.NONE, start, depth,
                         [s.text() for s in prefix], learned=learned,
                         note=_after_redo("" if diagnosis.unique else f"assumed {', '.join(assumed)}", done, rest))
            return rest
        # (c) the tutor
        answer = None
        if self.tutor is not None:
            plan_start = time.perf_counter()
            answer = self.tutor.recovery(self, diagnosis)
            planning = time.perf_counter() - plan_start
            if answer is not None and answer.stop:
                self._set_state(set(self.dispatcher.state) | set(answer.facts))
            elif answer is not None:
                try:
                    steps = self._with_facts(answer.facts, partial(self.operations, answer.steps,
                                                                   f"tutor_{len(self.records) + 1}"))
                except SupervisorError as error:
                    self._give_up(diagnosis)
                    self._record(step, diagnosis.failure, causes, RecoveredBy.NONE, start, depth, note=f"tutor: {error}")
                    return None
                outcome = self._attempt(steps, answer.facts, None, step, depth, on_report)
                if outcome is not None:
                    done, rest = outcome
                    learned = self._learn(step, diagnosis, answer.facts, steps, planning) \
                        if done and not answer.intervened else None
                    self._record(step, diagnosis.failure, causes, RecoveredBy.TUTOR if done else RecoveredBy.NONE,
                                 start, depth, [s.text() for s in steps], learned=learned,
                                 note=_after_redo(answer.intervened, done, rest))
                    return rest
        if answer is None or not answer.stop:
            self._give_up(diagnosis)
        self._record(step, diagnosis.failure, causes, RecoveredBy.NONE, start, depth, note="no recovery")
        return None

    def _give_up(self, diagnosis: Diagnosis) -> None:
        """The state a recovery that gives up leaves for the safe stop and the person who comes: the
        identified one with, when the causes disagree and recovery assumes (`assume`), the
        likeliest one's facts (a part the jaws closed on nothing at is taken for missing rather
        than left at its place)."""
        hypotheses = diagnosis.hypotheses()
        if self.assume and hypotheses and not diagnosis.unique:
            self._set_state(set(self.dispatcher.state) | hypotheses[0][0])

    def _go_on(self, step: TaskOperation, report: StepReport, before: set[tuple], depth: int,
               on_report: OnReport | None, start: float) -> list[TaskOperation] | None:
        """Finish a step whose deviation is not an execution failure (`confirmed`), then plan the rest
        of the assembly from the state reached (None: a safe stop)."""
        reason = report.deviation.reason if report.deviation is not None else ""
        self._record(step, None, [], RecoveredBy.UNCONFIRMED, start, depth, note=f"not a failure: {reason}")
        try:
            finished = self.dispatcher.execute(step, 0, envelopes=False, done=report.results)
        except DispatchError:
            return None
        if on_report is not None:
            on_report(finished)
        if finished.status is not StepStatus.DONE:
            return self.recover(step, finished, before, depth, on_report)
        return self._resume()

    def _attempt(self, steps: list[TaskOperation], facts: Iterable[tuple], rest: list[TaskOperation] | None,
                 step: TaskOperation, depth: int,
                 on_report: OnReport | None) -> tuple[bool, list[TaskOperation] | None] | None:
        """Execute a recovery plan, then the failed operation again (from `rest`, else from a plan
        from the state reached: its steps up to the failed operation's, or its first). None when the
        cell refused the plan's first step (nothing moved: another way may be tried); else (whether
        the redone operation was done, the steps to go on with: those after it, what a recovery met
        on the way left, or None to stop)."""
        status, nested = self._execute_steps(steps, facts, depth, on_report)
        if status is _Progress.REFUSED:
            return None
        if status is not _Progress.DONE:
            return False, nested
        rest = rest if rest is not None else self._resume()
        if not rest:
            return rest is not None, rest
        # up to the failed operation done again (what the recovery plan left out comes first)
        redo = min(len(recovery_part(rest, step)), len(rest) - 1) + 1
        status, nested = self._execute_steps(rest[:redo], [], depth, on_report)
        if status is _Progress.DONE:
            return True, rest[redo:]
        return False, nested

    def _along(self, heads: list[Term], facts: list[tuple], name: str) -> list[TaskOperation] | None:
        """An episode's recovery adapted to a state its conditions do not hold in (seed 001: the
        schema's abstract plan guides the planner): of its skeleton (no tool or pallet handling),
        the steps its failure determines (what to do with the failed operation's objects: discard
        the part, put it down to grasp it again), each preceded by a plan to its preconditions
        where they do not hold, one whose effects hold already left out; the rest, which the state
        decides (where a spare comes from), the planner finds when the assembly resumes. None when
        no such step is left or one cannot be reached."""
        state = set(self.dispatcher.state) | set(facts)
        out: list[TaskOperation] = []
        for i, head in enumerate(heads, 1):
            head = resolve(head)
            if _name(head) in HANDLING or term_variables(head):
                continue
            step = self.operations([head], f"{name}_{i}", state)[0]
            if not _hold(step.preconditions, state):
                if all(fact_of(g) in state for g in step.goals):
                    continue
                goal = [fact_of(p) for p in step.preconditions if not _is_negative(resolve(p))]
                gap = self.plan_from(state, goal)
                if gap is None:
                    return None
                for s in gap:
                    state = s.after(state)
                out += gap
                step = self.operations([head], f"{name}_{i}", state)[0]
                if not _hold(step.preconditions, state):
                    return None
            out.append(step)
            state = step.after(state)
        return out or None

    def _needs_hands(self, state: set[tuple]) -> bool:
        """Whether the state holds a fact only a person can make false (needs_hands)."""
        return any(self.kb.ask(Struct("needs_hands", (fact_term(f),))) for f in state)

    def _with_facts(self, facts: Iterable[tuple], build: Callable[[], T]) -> T:
        self._set_state(set(self.dispatcher.state) | set(facts))
        return build()

    @staticmethod
    def _told(state: set[tuple]) -> set[tuple]:
        """A state with what told facts imply: a missing or discarded object, or one put into the bin
        by hand, is nowhere else (no longer lost, nor lying loose, nor the component it was in the
        product: that component is not assembled; the feeder that presented it presents nothing)."""
        gone = {f[1] for f in state if f[0] in ("missing", "object_discarded")}
        emptied = {("no_part_available_in_feeder", f[2]) for f in state
                   if f[0] == "part_available_in_feeder" and f[1] in gone}      # a feeder that presented it has none now
        components = {f[1] for f in state if f[0] == "represented_by" and f[2] in gone}
        return {f for f in state if not (f[0] in PLACES and f[1] in gone or f[0] == "represented_by" and f[2] in gone
                                         or f[0] == "assembled" and f[1] in components)} | emptied

    def _execute_steps(self, steps: list[TaskOperation], facts: Iterable[tuple], depth: int,
                       on_report: OnReport | None) -> tuple[_Progress, list[TaskOperation] | None]:
        """Execute steps, recovering from their own deviations: DONE; REFUSED if the cell refused
        the first before anything moved; RECOVERED with the rest of the assembly a recovery of a
        deviation planned; FAILED when one could not be recovered or was refused later."""
        dispatcher = self.dispatcher
        self._set_state(set(dispatcher.state) | set(facts))
        for i, current in enumerate(steps):
            before = set(dispatcher.state)
            try:
                report = dispatcher.execute(current, 0, envelopes=False)
            except DispatchError:
                return (_Progress.REFUSED if i == 0 else _Progress.FAILED), None
            if on_report is not None:
                on_report(report)
            if report.status is not StepStatus.DONE:
                rest = self.recover(current, report, before, depth + 1, on_report)
                return (_Progress.RECOVERED, rest) if rest is not None else (_Progress.FAILED, None)
        return _Progress.DONE, None

    def _resume(self) -> list[TaskOperation] | None:
        """The rest of the assembly from the state reached."""
        return self.plan_from(set(self.dispatcher.state))

    def _learn(self, step: TaskOperation, diagnosis: Diagnosis, facts: Iterable[tuple], recovery: list[TaskOperation],
               planning: float) -> int:
        """Generalise a recovery and store it (the store's id); its frame goes into the knowledge base."""
        if not recovery:
            schema = Schema(*_redo_schema(self.task, step, diagnosis.failure))
        else:
            schema = generalise(self.task, step, diagnosis.failure, sorted(set(facts)), recovery)
        episode = self.store.get(self.store.add(schema, schema.skeleton(self.kb), planning))
        if episode is None:
            raise SupervisorError(f"{self.store.path}: the episode learned from {step.text()} was not stored")
        if self.kb.frames.exists(episode.frame):
            self.kb.frames.delete_frame(episode.frame)
        self.kb.load_text(episode.frame_text(), "the episode store")
        return episode.id

    def _set_state(self, state: set[tuple]) -> None:
        """The identified state becomes the knowledge base's; the gripper's frame is told what its
        jaws hold (a part lost on the way is no longer in it)."""
        dispatcher = self.dispatcher
        dispatcher.state = self._told(set(state))
        dispatcher._write_state()
        seen = self.supervisor.cell.observe()
        dispatcher.context = Context(seen["tool_id"], seen["held"])
        tool, frames = seen["tool_id"], self.kb.frames
        if tool is not None and frames.get_value(tool, "current_part") not in (seen["held"] or "nil",):
            frames.delete_values(tool, "current_part")
            if seen["held"] is not None:
                frames.new_value(tool, "current_part", seen["held"])

    def retract(self) -> bool:
        """Let the cell settle, then bring the robot up to the travel height where it stands (twice
        at most), pulling harder than a motion's guard allows: a part may be stuck where it jammed."""
        cell = self.supervisor.cell
        cell.dwell(SETTLE_SAMPLES)
        for _ in range(2):
            pose = cell.observe()["pose"]
            travel = cell.layout.robot.safe_z * 1000
            if pose[2] >= travel - 1.0:
                return True
            op = ElementaryOperation("depart", cell.robot, ((round(float(pose[0]), 3), round(float(pose[1]), 3),
                                                             float(travel), round(float(pose[3]), 3)),))
            result = cell.run(op, guard=RETRACT_GUARD)
            if result.ok:
                self.dispatcher.record(op)
        return cell.observe()["pose"][2] >= cell.layout.robot.safe_z * 1000 - 1.0

    def safe_stop(self, on_report: OnReport | None = None) -> bool:
        """Put down what the robot holds, store its tool and park it (by a plan to that goal);
        whether it got there. When that fails, the tutor is asked to clear the way (Tutor.clear) and
        the part, which may sit askew in the jaws, is taken for unusable: the next tries put it into
        the discard bin."""
        dispatcher = self.dispatcher
        robot = self.supervisor.cell.robot
        for attempt in range(SAFE_STOP_ATTEMPTS):
            if not self.retract():
                return False
            state = self._as_sensed(set(dispatcher.state))
            held = self.supervisor.cell.observe()["held"]
            if attempt and held is not None:
                self._set_state(state | {("defective", held)})
                state = set(dispatcher.state)
            if attempt and self.tutor is not None:
                self.tutor.clear(self)
                self._set_state(self._as_sensed(set(dispatcher.state)))
                state = set(dispatcher.state)
            plan = self.plan_from(state, [("robot_free", robot), ("no_tool_attached", robot)], clear=False)
            if plan is None:
                return False
            if self._run_plainly(plan, on_report):
                return True
        return False

    def _as_sensed(self, state: set[tuple]) -> set[tuple]:
        """The state with what the jaws hold as the sensor reads it (a part that fell on the way is
        on the table where the camera sees it, else lost) and the parts a person put into the bin
        discarded."""
        cell = self.supervisor.cell
        state, _ = as_sensed(state, self.dispatcher.look(), cell.robot, in_the_way(self.kb))
        state = sensed_facts(self.kb, state)
        state |= {("object_discarded", name) for name in cell.world.discarded}
        return self._told(state)

    def _run_plainly(self, plan: list[TaskOperation], on_report: OnReport | None) -> bool:
        """Execute steps without recovering from their deviations; whether all were done."""
        for step in plan:
            try:
                report = self.dispatcher.execute(step, 0, envelopes=False)
            except DispatchError:
                return False
            if on_report is not None:
                on_report(report)
            if report.status is not StepStatus.DONE:
                return False
        return True

    def _record(self, step: TaskOperation, failure: str | None, causes: list[str], by: RecoveredBy, start: float,
                depth: int, plan: list[str] | None = None, episode: int | None = None, learned: int | None = None,
                note: str = "") -> None:
        self.records.append(Recovery(step.name, step.text(), failure, causes, by, plan or [], episode, learned,
                                     time.perf_counter() - start, depth, note))


def _after_redo(note: str, done: bool, rest: list[TaskOperation] | None) -> str:
    """A recovery record's note, with what became of the failed operation done again."""
    if done:
        return note
    said = "done again, it failed, and that was recovered in turn" if rest is not None else "done again, it failed"
    return "; ".join(filter(None, [note, said]))


def _redo_schema(task: FrameTask, step: TaskOperation, failure: str) -> SchemaParts:
    """The schema of a recovery that only does the failed operation again: its failed operator with
    variables and no steps (the operation itself is the rest of the assembly)."""
    operator = task.operators[step.operator].fresh()
    return operator.head, failure, [], [], []


def _all_parameters(task: FrameTask, operator: str, head: Term, state: set[tuple]) -> tuple | None:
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


def _functor(term: Term) -> str:
    term = resolve(term)
    return term.name if isinstance(term, Struct) else str(term)


def _deletes(task: FrameTask, operator: str, args: tuple) -> list[Term]:
    schema = task.operators[operator].fresh()
    trail: list = []
    for variable, value in zip(schema.parameters(), args):
        bind_unify(variable, value, trail)
    try:
        return [resolve(t) for t in schema.delete]
    finally:
        undo(trail, 0)


def _hold(literals: Iterable[Term], state: set[tuple]) -> bool:
    """Whether ground precondition literals hold in a state (not(F): F is not in it)."""
    return all(_holds(resolve(p), state) for p in literals)


def _holds(literal: Term, state: set[tuple]) -> bool:
    if isinstance(literal, Struct) and _is_negative(literal):
        return fact_of(literal.args[0]) not in state
    return fact_of(literal) in state


def _name(term: Term) -> str:
    term = resolve(term)
    if isinstance(term, Struct) and term.name in ("not", "\\+") and len(term.args) == 1:
        return _name(term.args[0])
    return term.name if isinstance(term, Struct) else str(term)
