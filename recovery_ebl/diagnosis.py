"""Failure diagnosis (seed 001, section 3): confirmation, classification, explanation and status
identification of a deviation the dispatcher reported.

- *Confirmation* (`confirmed`): whether the deviation is an execution failure at all (an operation
  that did what it should but whose trace left its profile is one only if the learned classifier
  of its situation says so).
- *Classification*: the execution failure the deviation shows (the knowledge base's
  observed_failure rules, from the elementary operation, its outcome and whether a part was carried).
- *Explanation*: the root causes consistent with it, through the error taxonomy's causal links
  (`ErrorModel`, a networkx graph built from the error frames' may_cause slots and isa links), each
  with the state fact it would make true for the objects in the failure's roles (cause_fact rules);
  the sensors confirm or rule out what they can see (`verify`: cause_verdict rules, the camera).
- *Identification*: the state the cell is in now, as planner facts: the state before the task
  operation, or after it when every action of it (grasp, ungrasp, attach, ...) succeeded and only a
  motion failed; then what the sensors contradict (the object in the jaws, the loose parts where
  the camera sees them; a part the failure may have moved in the jaws is displaced); then the facts
  every remaining cause agrees on. When the causes disagree (seed 001's spacer peg: the peg
  defective, the side plate defective, or an object in the way) the state is not identified
  uniquely: recovery assumes the likeliest (`Diagnosis.hypotheses`) and the redo verifies it.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import networkx as nx

from cell.dataset import PROBLEMS
from cell.monitor import Readings
from cell.operation import MOTIONS
from golog.kb import KnowledgeBase
from golog.terms import Struct, Var, list_items, make_list, resolve
from planner.frames import fact_of
from planner.operation import TaskOperation

from .dispatch import Deviation, DeviationKind, StepReport
from .errors import SupervisorError
from .faults import situation
from .monitoring import Context
from .world_model import HOLDING, held_in

if TYPE_CHECKING:
    from .classification import LearnedDiagnosis

ROOT_CLASSES = ("external_exception", "system_fault")
# how far beyond its band (in band widths) a completed operation's trace may stray and still be nominal
MARGINAL = 0.25


@dataclass(frozen=True)
class Cause:
    """A root cause that explains the failure, and the state facts it would make true."""
    name: str
    facts: frozenset
    transient: bool = False


@dataclass
class Diagnosis:
    step: TaskOperation
    deviation: Deviation
    failure: str                  # the execution failure class
    operation: str                # the elementary operation that failed (its operator)
    held: str | None              # the object in (or going into) the jaws
    host: str | None              # the object it was to mate with
    causes: list[Cause]
    state: set[tuple]             # the identified state
    notes: list[str] = field(default_factory=list)
    problem: str | None = None    # the learning problem of the failed operation (seed 000), if one
    learned: dict[str, str] = field(default_factory=dict)   # what its classifier said
    observed: str | None = None   # the failure the outcome alone shows (observed_failure)

    @property
    def unique(self) -> bool:
        """Whether every remaining cause leaves the planner the same state."""
        return len({c.facts for c in self.causes}) <= 1

    def hypotheses(self) -> list[tuple[frozenset, list[str]]]:
        """The distinct states the remaining causes would leave (their facts beyond the identified
        state, and the causes that leave it), in the order of the causes (the likeliest first): what
        recovery assumes in turn when the state is not identified uniquely (seed 001: "the recovery
        actions will be, simultaneously, verification actions")."""
        out: dict[frozenset, list[str]] = {}
        for cause in self.causes:
            out.setdefault(cause.facts, []).append(cause.name)
        return list(out.items())

    def text(self) -> str:
        causes = ", ".join(c.name + (f" ({', '.join(fact_text(f) for f in sorted(c.facts))})" if c.facts else "")
                           for c in self.causes) or "none known"
        return f"{self.failure} in {self.operation} of {self.step.text()}; possible causes: {causes}"


class ErrorModel:
    """The error taxonomy as a graph: may_cause edges between error classes, isa edges from a class
    to its parent."""

    def __init__(self, kb: KnowledgeBase):
        self.kb = kb
        self.graph = nx.DiGraph()
        for name in _descendants(kb, "error"):
            self.graph.add_node(name)
            for parent in kb.get_values(name, "isa") or []:
                if str(parent) != "error" and self._is_error(str(parent)):
                    self.graph.add_edge(name, str(parent), link="isa")
            for effect in kb.get_values(name, "may_cause") or []:
                self.graph.add_edge(name, str(effect), link="may_cause")
        self.roots = {n for n in self.graph if any(kb.frames.specialises(n, r) for r in ROOT_CLASSES)}
        self.isa = nx.DiGraph()
        self.isa.add_nodes_from(self.graph)
        self.isa.add_edges_from((a, b) for a, b, d in self.graph.edges(data=True) if d["link"] == "isa")
        self.causal = nx.DiGraph()
        self.causal.add_nodes_from(self.graph)
        self.causal.add_edges_from((a, b) for a, b, d in self.graph.edges(data=True) if d["link"] == "may_cause")

    def _is_error(self, name: str) -> bool:
        return self.kb.frames.exists(name) and self.kb.frames.specialises(name, "error")

    def subclasses(self, name: str) -> set[str]:
        return nx.ancestors(self.isa, name) | {name}

    def superclasses(self, name: str) -> set[str]:
        return nx.descendants(self.isa, name) | {name}

    def causes(self, failure: str) -> list[str]:
        """The root causes that may cause `failure`: with a causal path to the failure, to a class
        it belongs to, or to one of its kinds (a collision may be one in the part), directly or
        through other errors (a jammed feeder causes a missing part, which causes a grasp failure);
        a class without causes of its own inherits its parent's (the frames' may_cause)."""
        if failure not in self.graph:
            raise SupervisorError(f"'{failure}' is not an error class of the knowledge base")
        targets = self.subclasses(failure) | self.superclasses(failure)
        found = set()
        for target in targets:
            found |= nx.ancestors(self.causal, target) | ({target} if target in self.roots else set())
        return sorted(found & self.roots)


def classify(kb: KnowledgeBase, deviation: Deviation, carrying: bool, lost: bool = False) -> str | None:
    """The execution failure a deviation shows, or None when the knowledge base has no rule for it;
    `lost`: the robot was believed to carry a part its jaws no longer hold (the outcome part_gone,
    whatever the operation reported: a transfer completes as well without the part it dropped)."""
    op = deviation.elementary
    if deviation.kind is DeviationKind.GOALS or op is None:
        return None
    outcome = "part_gone" if lost else "envelope" if deviation.kind is DeviationKind.ENVELOPE else \
        deviation.result.outcome.value if deviation.result is not None else None
    if outcome is None:
        return None
    failure = Var("F")
    goal = Struct("observed_failure", (op.operation, outcome, "part" if carrying else "none", failure))
    for _ in kb.engine.solve(goal):
        return str(resolve(failure))
    return None


def explain(kb: KnowledgeBase, model: ErrorModel, failure: str, held: str | None, host: str | None,
            parameters: tuple = ()) -> list[Cause]:
    """The failure's possible root causes with the state facts each would make true; those that lie
    in a kind of station the failed task operation (its `parameters`) does not work at left out
    (cause_applies)."""
    roles = Struct("roles", (held or "none", host or "none"))
    stations = make_list(list(parameters))
    causes = []
    for name in model.causes(failure):
        if not kb.ask(Struct("cause_applies", (name, stations))):
            continue
        fact = Var("Fact")
        facts = frozenset(fact_of(resolve(fact)) for _ in kb.engine.solve(Struct("cause_fact", (name, roles, fact))))
        transient = kb.ask(Struct("transient", (name,)))
        causes.append(Cause(name, facts, transient))
    return causes


def identify(step: TaskOperation, report: StepReport, before: set[tuple], robot: str,
             observation: Readings | None = None,
             over_stations: frozenset[str] = frozenset()) -> tuple[set[tuple], list[str]]:
    """The state the cell is in after the failed task operation, from the state before it, the
    operations it completed and the sensors (`observation`, by default the report's; the loose
    parts in `over_stations` in the way), not yet any cause's facts; with notes on what was
    corrected."""
    notes = []
    actions = [op for op in step.elementary if op.operation not in MOTIONS]
    done = {id(r.request) for r in report.results if r.ok}
    if actions and all(id(op) in done for op in actions):
        state = step.after(before)
        notes.append(f"every action of {step.text()} was done: only a motion failed")
    else:
        state = set(before)
    state, sensed = as_sensed(state, report.observation if observation is None else observation, robot, over_stations)
    return state, notes + sensed


def loose_parts(observation: Readings) -> dict[str, list[float]]:
    """The loose parts the cameras see: name -> [X, Y, Z, Roll] of its bottom."""
    return {p[0]: p[1:] for key, parts in observation.items() if key.startswith("loose_parts:") for p in parts}


LOOSE = ("object_on_table", "object_in_the_way")       # a loose part: on the table, or fallen over a station
PLACES = ("part_in_pallet", "part_available_in_feeder", "object_lost") + LOOSE


def sensed_facts(kb: KnowledgeBase, state: set[tuple]) -> set[tuple]:
    """The state with the facts the sensors tell directly (the knowledge base's sensed_fact rules,
    from the cell frame's readings) made true or false."""
    out = set(state)
    for answer in kb.query("sensed_fact(F, H)"):
        fact = fact_of(answer["F"])
        if str(answer["H"]) == "true":
            out.add(fact)
        else:
            out.discard(fact)
    return out


def in_the_way(kb: KnowledgeBase) -> frozenset[str]:
    """The loose parts the camera (as the cell frame last read it) sees lying over a station."""
    return frozenset(str(a["O"]) for a in kb.query("loose_part_over_station(O, _)"))


def _loose_as_seen(state: set[tuple], observation: Readings,
                   over_stations: frozenset[str] = frozenset()) -> tuple[set[tuple], list[str]]:
    """The parts a camera sees lying loose are on the table, or in the way where they lie over a
    station (`over_stations`), wherever the state had them (a part knocked off its feeder or out of
    its pallet, one lost on the way); one the state has loose that no camera sees is lost."""
    notes = []
    seen = loose_parts(observation)
    if any(key.startswith("loose_parts:") for key in observation):
        for fact in sorted(f for f in state if f[0] in LOOSE and f[1] not in seen):
            state = (state - {fact}) | {("object_lost", fact[1])}
            notes.append(f"the camera does not see {fact[1]}: lost")
    for name in seen:
        fact = ("object_in_the_way", name) if name in over_stations else ("object_on_table", name)
        elsewhere = {f for f in state if f[0] in PLACES and f[1] == name} - {fact}
        if not elsewhere and fact in state:
            continue
        state = (state - elsewhere) | {fact}
        state |= {("no_part_available_in_feeder", f[2]) for f in elsewhere if f[0] == "part_available_in_feeder"}
        notes.append(f"the camera sees {name} lying loose" + (" in the way" if name in over_stations else ""))
    return state, notes


def as_sensed(state: set[tuple], observation: Readings, robot: str,
              over_stations: frozenset[str] = frozenset()) -> tuple[set[tuple], list[str]]:
    """The state with what the jaws hold as their sensor reads it, and the loose parts where the
    cameras see them (in the way, those in `over_stations`): a part no longer in the jaws lies loose
    where a camera sees it, else it is lost; a part in them is no longer where the state had it.
    With notes on what changed."""
    notes = []
    held = observation.get("held")
    believed = held_in(state)
    state, moved = _loose_as_seen(state, observation, over_stations)
    notes += moved
    if held == believed:
        return state, notes
    if believed is not None:
        state = {f for f in state if not (f[0] in HOLDING and f[1] == believed)} | {("robot_free", robot)}
        if believed in loose_parts(observation):
            notes.append(f"the jaws do not hold {believed}: the camera sees it lying loose")
        else:
            state.add(("object_lost", believed))
            notes.append(f"the jaws do not hold {believed}: lost")
    if held is not None:
        feeders = {f[2] for f in state if f[0] == "part_available_in_feeder" and f[1] == held}
        state = {f for f in state if not (f[0] in PLACES and f[1] == held)}
        state |= {("no_part_available_in_feeder", feeder) for feeder in feeders}
        state.discard(("robot_free", robot))
        state.add(("object_in_robot", held, robot))
        notes.append(f"the jaws hold {held}")
    return state, notes


def learned_failure(kb: KnowledgeBase, learned: LearnedDiagnosis | None, step: TaskOperation, deviation: Deviation,
                    context: Context) -> tuple[str | None, dict[str, str], str | None]:
    """(problem, the classifier's attribute values, the failure class its behaviour label names) for
    a deviation of an operation that belongs to one of the learned problems; Nones where none does
    or the classifier calls the trace normal."""
    op = deviation.elementary
    if learned is None or op is None or deviation.result is None:
        return None, {}, None
    position = next((i for i, o in enumerate(step.elementary) if o is op), None)
    following = step.elementary[position + 1] if position is not None and position + 1 < len(step.elementary) else None
    problems = sorted(p for p in situation(op, context, following) if p in learned)
    if not problems:
        return None, {}, None
    problem = problems[0]
    labels = learned.classify(problem, deviation.result.event_trace())
    if labels is None:
        return problem, {}, None
    label = labels.get("behaviour")
    if label is None:
        return problem, labels, None
    failure = Var("F")
    for _ in kb.engine.solve(Struct("learned_failure", (problem, label, failure))):
        return problem, labels, str(resolve(failure))
    return problem, labels, None


def confirmed(kb: KnowledgeBase, learned: LearnedDiagnosis | None, step: TaskOperation, deviation: Deviation,
              context: Context | None) -> bool:
    """Whether a deviation is an execution failure (seed 001: diagnosis first verifies that one
    occurred). An operation that failed, was refused or whose goals the sensors contradict is one.
    An operation that did what it should (its outcome a success) but whose trace left its
    monitoring profile is one when the part it carried is gone from the jaws; when its situation is
    one of seed 000's problems, its trace left the band by more than a quarter of the band's width
    (MARGINAL) and the learned classifier of the situation calls it a failure, or none was learned;
    when its situation is none of them and its trace left the band by more than the band is wide.
    Else it only met what the nominal runs never did: parts placed by a recovery lie a little
    otherwise, and a recovery's own motions start and end where no nominal run's do, so their
    traces may stray just outside a band learned from 20 runs."""
    if deviation.kind is not DeviationKind.ENVELOPE or deviation.result is None or not deviation.result.ok:
        return True
    if context is not None and context.held is not None and not deviation.observation.get("held"):
        return True               # it did what it should, but the part it carried is gone from the jaws
    op = deviation.elementary
    if op is None:
        return True               # no operation to judge the trace of
    position = next((i for i, o in enumerate(step.elementary) if o is op), None)
    following = step.elementary[position + 1] if position is not None and position + 1 < len(step.elementary) else None
    problems = situation(op, context or Context(), following) & set(PROBLEMS)
    beyond = max((max(e.low - e.value, e.value - e.high) / max(e.high - e.low, 1e-9) for e in deviation.excursions),
                 default=0.0)
    if not problems:
        return beyond > 1.0
    if beyond <= MARGINAL:
        return False
    if learned is None or not any(p in learned for p in problems):
        return True
    _, labels, _ = learned_failure(kb, learned, step, deviation, context or Context())
    return labels.get("behaviour", "normal") != "normal"


def diagnose(kb: KnowledgeBase, model: ErrorModel, step: TaskOperation, report: StepReport,
             before: set[tuple], robot: str, learned: LearnedDiagnosis | None = None, context: Context | None = None,
             refuted: frozenset[str] = frozenset(), observation: Readings | None = None) -> Diagnosis | None:
    """Classify, explain and identify a deviation (None when it shows no known failure), from the
    report and what the sensors read now (`observation`, the cell frame's readings; by default
    the report's).
    With `learned` (classification.LearnedDiagnosis) and the `context` the failed operation started
    in, a failure of one of the learned problems is classified by its classifier (the finer class:
    a collision from behind rather than a collision), else by the outcome. Causes in `refuted`
    (what an earlier recovery of the same operation assumed, and the operation failed again) are
    left out; when that leaves the finer class with none, the outcome's class explains it; the
    sensors narrow the causes further (verify)."""
    observation = report.observation if observation is None else observation
    deviation = report.deviation
    if deviation is None:
        raise SupervisorError(f"{step.text()}: the report shows no deviation to diagnose")
    believed_held = held_in(before)
    op = deviation.elementary
    carrying = believed_held is not None or _grasped_in(step, report)
    lost = believed_held is not None and not observation.get("held")
    observed = classify(kb, deviation, carrying, lost)
    problem, labels, finer = learned_failure(kb, learned, step, deviation, context or Context())
    failure = observed if lost and observed else finer or observed
    if failure is None or op is None:       # (with no operation, neither the outcome nor a classifier shows one)
        return None
    held = observation.get("held") or believed_held or (op.name_argument() if op.operation == "grasp" else None)
    host = _host(kb, step, before)
    causes = [c for c in explain(kb, model, failure, held, host, tuple(step.parameters)) if c.name not in refuted]
    notes = [f"ruled out by the failed recovery: {', '.join(sorted(refuted))}"] if refuted else []
    if not causes and finer and observed and observed != finer:
        failure = observed
        causes = [c for c in explain(kb, model, failure, held, host, tuple(step.parameters)) if c.name not in refuted]
    causes, sensed = verify(kb, causes)
    notes += sensed
    state, found = identify(step, report, before, robot, observation, in_the_way(kb))
    state = sensed_facts(kb, state)
    notes += found
    if held is not None and held == observation.get("held") and _displaces(kb, model, failure):
        state = {f for f in state if not (f[0] == "object_in_robot" and f[1] == held)} | \
            {("object_displaced_in_robot", held, robot)}
        notes.append(f"{held} may have moved in the jaws")
    common = frozenset.intersection(*(c.facts for c in causes)) if causes else frozenset()
    return Diagnosis(step, deviation, failure, op.operation, held, host, causes, state | set(common), notes,
                     problem, labels, observed)


def verify(kb: KnowledgeBase, causes: list[Cause]) -> tuple[list[Cause], list[str]]:
    """Narrow an explanation by what the sensors read now (the cell frame's readings): the knowledge
    base's cause_verdict(Cause, Verdict) says, where a sensor can tell, whether a cause is seen or
    not_seen (a camera that sees no foreign object rules out an object in the way). The causes
    the sensors confirm, if any; else those they do not rule out, in the order of the knowledge
    base's cause_preference list; with notes. When the sensors would rule out every cause, they are
    kept (the sensors cannot explain the failure)."""
    verdicts: dict[str, str] = {}
    for cause in causes:
        verdict = Var("V")
        for _ in kb.engine.solve(Struct("cause_verdict", (cause.name, verdict))):
            verdicts[cause.name] = str(resolve(verdict))
            break
    seen = [c for c in causes if verdicts.get(c.name) == "seen"]
    kept = seen or [c for c in causes if verdicts.get(c.name) != "not_seen"] or causes
    notes = [f"the sensors rule out {c.name}" for c in causes if c not in kept and c.name in verdicts]
    notes += [f"the sensors confirm {c.name}" for c in kept if verdicts.get(c.name) == "seen"]
    preference = Var("P")
    order: list[str] = []
    for _ in kb.engine.solve(Struct("cause_preference", (preference,))):
        order = [str(n) for n in list_items(resolve(preference)) or []]
        break
    rank: dict[str, int] = {}
    for i, name in enumerate(order):
        rank.setdefault(name, i)
    kept.sort(key=lambda c: (rank.get(c.name, len(rank)), c.name))
    return kept, notes


def _displaces(kb: KnowledgeBase, model: ErrorModel, failure: str) -> bool:
    """Whether the failure may move the part in the jaws (displaces_held_part, for it or a class it is a kind of)."""
    return any(kb.ask(Struct("displaces_held_part", (name,))) for name in model.superclasses(failure))


def _grasped_in(step: TaskOperation, report: StepReport) -> bool:
    return any(r.ok and r.operation == "grasp" for r in report.results)


def _host(kb: KnowledgeBase, step: TaskOperation, state: set[tuple]) -> str | None:
    """The object already assembled that the step's component mates with (its first contact)."""
    if step.operator != "assemble_component":
        return None
    contacts = Var("L")
    for _ in kb.engine.solve(Struct("component_contacts", (step.parameters[3], contacts))):
        for contact in list_items(resolve(contacts)) or []:
            obj = next((f[2] for f in state if f[0] == "represented_by" and f[1] == str(contact)), None)
            if obj is not None:
                return obj
    return None


def _descendants(kb: KnowledgeBase, name: str) -> list[str]:
    out, todo = [], [name]
    while todo:
        current = todo.pop()
        for sub in kb.get_values(current, "subtypes") or []:
            out.append(str(sub))
            todo.append(str(sub))
    return out


def fact_text(fact: tuple) -> str:
    """A state fact as golog text."""
    return f"{fact[0]}({', '.join(map(str, fact[1:]))})" if len(fact) > 1 else str(fact[0])
