"""The frame front-end: task-level operator frames of a golog knowledge base as a lifted `Task`.

An operator frame (seed 001, Figure 6) has `op_cost` and `op_functionality: [Head, Info, Keep,
Del, Add]`. Info is solved in the knowledge base (static knowledge) and binds parameters; the
variables it leaves free are bound by matching the positive Keep and Del preconditions against
the facts reachable from the initial state (a relaxed fixpoint over the lifted instances, so no
parameter is ever enumerated over all objects). Keep becomes preconditions that stay, Del
preconditions that are deleted, Add added facts; `all(C, List, Goal)` over a list Info bound
becomes one conjunct per element, and `[Conds] -> [Concls]` inside it a universally quantified
implication over state atoms. The planning problem is read from a `planning_problem` frame.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field

from golog.kb import KnowledgeBase
from golog.terms import Struct, deref, list_items, make_list, rename, resolve, term_variables
from golog.terms import Term as LogicTerm
from golog.terms import Var as LogicVar
from golog.writer import term_to_text
from planner.errors import PlannerError
from planner.task import (
    TRUE,
    And,
    Atom,
    Binder,
    Binding,
    Effect,
    Fact,
    Forall,
    Formula,
    Imply,
    Not,
    Predicate,
    Schema,
    Task,
    Term,
    Var,
)

OBJECT = "object"


class FrameError(PlannerError, ValueError):
    """An operator frame or a problem that cannot be read as a planning task."""


# ---------------------------------------------------------------- golog terms to formulas


def conjunction(goals: Sequence[LogicTerm]) -> LogicTerm:
    """The golog conjunction of `goals` (`true` when empty)."""
    result: LogicTerm = "true"
    for goal in reversed(list(goals)):
        result = goal if result == "true" else Struct(",", (goal, result))
    return result


def fact_of(term: LogicTerm) -> Fact:
    """A ground golog atom as a planner fact `(predicate, arg, ...)`."""
    term = deref(resolve(term))
    if isinstance(term, str):
        return (term,)
    if not isinstance(term, Struct) or any(
        isinstance(deref(a), LogicVar) for a in term.args
    ):
        raise FrameError(f"{term_to_text(term)} is not a ground fact")
    return (term.name, *(_constant(a) for a in term.args))


def _constant(term: LogicTerm) -> str:
    term = deref(term)
    if isinstance(term, Struct):
        raise FrameError(f"{term_to_text(term)}: a fact's arguments must be constants")
    return str(term)


def fact_term(fact: Fact) -> LogicTerm:
    """The golog term of a planner fact."""
    return fact[0] if len(fact) == 1 else Struct(fact[0], tuple(fact[1:]))


class _Translator:
    """Golog condition terms to planner formulas; logic variables become `Var`s named by id.

    Terms are read through their current bindings, so under an Info solution the variables Info
    bound read as constants and the others as the schema's parameters."""

    def __init__(self, where: str) -> None:
        self.where = where

    @staticmethod
    def var(term: LogicVar) -> Var:
        return Var(f"{term.name or 'V'}_{term.id}")

    def term(self, term: LogicTerm) -> Term:
        term = deref(term)
        if isinstance(term, LogicVar):
            return self.var(term)
        if isinstance(term, Struct):
            raise FrameError(
                f"{self.where}: {term_to_text(term)} is not a constant or variable"
            )
        return str(term)

    def atom(self, term: LogicTerm) -> Atom:
        term = deref(term)
        if isinstance(term, str):
            return Atom(term, ())
        if not isinstance(term, Struct) or term.name in (
            "not",
            "\\+",
            "all",
            "->",
            ",",
        ):
            raise FrameError(f"{self.where}: {term_to_text(term)} is not a state fact")
        return Atom(term.name, tuple(self.term(a) for a in term.args))

    def condition(self, term: LogicTerm, bound: set[str]) -> Formula:
        """A Keep condition: an atom, `not(Atom)`, or `all(C, List, Goal)` with List bound;
        variables outside `bound` (the schema's parameters) are universally quantified."""
        term = deref(term)
        if isinstance(term, Struct) and _is_negative(term):
            return Not(self.condition(term.args[0], bound))
        if isinstance(term, Struct) and _is_quantified(term):
            variable, listed, goal = term.args
            variable = deref(variable)
            items = list_items(resolve(listed))
            if items is None or not isinstance(variable, LogicVar):
                raise FrameError(
                    f"{self.where}: all(C, List, Goal) needs a variable C and a list bound by "
                    f"Info, got {term_to_text(resolve(term))}"
                )
            parts: list[Formula] = []
            for item in items:
                variable.ref = item
                try:
                    parts.append(self.universal(goal, bound))
                finally:
                    variable.ref = None
            return And(tuple(parts))
        if isinstance(term, Struct) and term.name == "->" and len(term.args) == 2:
            return Imply(
                self.conditions(term.args[0], bound),
                self.conditions(term.args[1], bound),
            )
        return self.atom(term)

    def conditions(self, term: LogicTerm, bound: set[str]) -> Formula:
        items = list_items(deref(term))
        if items is None:
            return self.condition(term, bound)
        return And(tuple(self.condition(item, bound) for item in items))

    def universal(self, goal: LogicTerm, bound: set[str]) -> Formula:
        """`goal` with its variables outside `bound` universally quantified."""
        body = self.condition(goal, bound)
        free = [v for v in term_variables(goal) if self.var(v).name not in bound]
        if not free:
            return body
        return Forall(tuple((self.var(v), OBJECT) for v in free), body)


def _is_quantified(term: LogicTerm) -> bool:
    term = deref(term)
    return isinstance(term, Struct) and term.name == "all" and len(term.args) == 3


def _is_negative(term: LogicTerm) -> bool:
    term = deref(term)
    return (
        isinstance(term, Struct) and term.name in ("not", "\\+") and len(term.args) == 1
    )


# ---------------------------------------------------------------- operators


@dataclass
class FrameOperator:
    """One task-level operator frame, as read: its parts are golog terms."""

    name: str
    cost: float
    head: Struct | str  # name(Params...), or the atom name for an operator without parameters
    info: list[LogicTerm]
    keep: list[LogicTerm]
    delete: list[LogicTerm]
    add: list[LogicTerm]
    expansion: str | None

    @classmethod
    def read(cls, kb: KnowledgeBase, name: str) -> FrameOperator:
        functionality = kb.get_value(name, "op_functionality")  # None: no such slot
        parts = list_items(rename(functionality)) if functionality not in (None, "nil") else None
        if parts is None or len(parts) != 5:
            raise FrameError(
                f"operator {name}: op_functionality must be [Head, Info, Keep, Del, Add]"
            )
        info, keep, delete, add = (list_items(part) for part in parts[1:])
        if info is None or keep is None or delete is None or add is None:
            raise FrameError(f"operator {name}: Info, Keep, Del and Add must be lists")
        head = deref(parts[0])
        if head == name:
            head = name
        elif not (isinstance(head, Struct) and head.name == name):
            raise FrameError(
                f"operator {name}: the head {term_to_text(head)} must be {name}(...)"
            )
        cost = kb.get_value(name, "op_cost")
        if not isinstance(cost, int | float) or cost < 0:
            raise FrameError(
                f"operator {name}: op_cost must be a number >= 0, not {cost}"
            )
        expansion = kb.get_value(name, "get_op_expansion")
        return cls(
            name, cost, head, info, keep, delete, add, None if expansion in (None, "nil") else str(expansion)
        )

    def fresh(self) -> FrameOperator:
        """A copy with fresh variables."""
        head, info, keep, delete, add = _items(
            rename(
                make_list(
                    [
                        self.head,
                        make_list(self.info),
                        make_list(self.keep),
                        make_list(self.delete),
                        make_list(self.add),
                    ]
                )
            )
        )
        head = deref(head)
        if not isinstance(head, Struct | str):
            raise FrameError(f"operator {self.name}: the head {term_to_text(head)} is not a term it can have")
        return FrameOperator(
            self.name,
            self.cost,
            head,
            _items(info),
            _items(keep),
            _items(delete),
            _items(add),
            self.expansion,
        )

    def parameters(self) -> list[LogicVar]:
        """The head's variables, then the other variables of its state literals (such as the
        next object name of feed_part), in order of appearance."""
        found = {id(v): v for v in term_variables(self.head)}
        for literal in [*self.keep, *self.delete, *self.add]:
            if not _is_quantified(literal):
                for v in term_variables(literal):
                    found.setdefault(id(v), v)
        return list(found.values())


def _items(term: LogicTerm) -> list[LogicTerm]:
    """The items of a golog list this module made (so a proper list)."""
    items = list_items(term)
    if items is None:
        raise FrameError(f"{term_to_text(term)} is not a list")
    return items


def task_operators(kb: KnowledgeBase, problem: str | None = None) -> list[str]:
    """The operators a problem is planned with: the task-level operators (subtypes of
    tasklevel_operator) and the subtypes of each class the problem's `extra_operators` slot names
    (a recovery problem's recovery operators)."""
    classes = ["tasklevel_operator"]
    if problem is not None and kb.frames.exists(problem):
        classes += [str(c) for c in kb.get_values(problem, "extra_operators") or [] if c != "nil"]
    return [str(n) for c in classes for n in kb.get_values(c, "subtypes") or []]


# ---------------------------------------------------------------- the task


@dataclass
class FrameTask:
    """The lifted task read from a knowledge base, with what is needed to map plan steps back
    to their operator frames."""

    kb: KnowledgeBase
    task: Task
    operators: dict[str, FrameOperator]
    head_arity: dict[str, int]
    problem: str
    initial: list[Fact] = field(default_factory=list)
    goal: list[Fact] = field(default_factory=list)


def _match(pattern: Atom, fact: Fact, binding: dict[str, str]) -> dict[str, str] | None:
    if pattern.predicate != fact[0] or len(pattern.args) != len(fact) - 1:
        return None
    extended = binding
    for term, value in zip(pattern.args, fact[1:]):
        if isinstance(term, Var):
            old = extended.get(term.name)
            if old is None:
                if extended is binding:
                    extended = dict(binding)
                extended[term.name] = value
            elif old != value:
                return None
        elif term != value:
            return None
    return extended


def _join(
    atoms: list[Atom], index: dict[str, list[Fact]], binding: dict[str, str]
) -> Iterator[dict[str, str]]:
    if not atoms:
        yield binding
        return
    first, rest = atoms[0], atoms[1:]
    for fact in index.get(first.predicate, ()):
        extended = _match(first, fact, binding)
        if extended is not None:
            yield from _join(rest, index, extended)


@dataclass
class _Instance:
    """An operator after Info: its lifted schema pieces, and the per-instance precondition."""

    values: dict[str, str]
    positive: list[Atom]
    adds: list[Atom]
    extra: Formula


def problem_facts(kb: KnowledgeBase, problem: str, slot: str) -> list[Fact]:
    value = kb.get_value(problem, slot)
    if value is None:
        raise FrameError(f"{problem} has no {slot} slot (or a demon refused to read it)")
    items = list_items(value) if value != "nil" else None
    if items is None:
        raise FrameError(
            f"{problem}.{slot} must be a list of ground facts, not {term_to_text(value)}"
        )
    return [fact_of(item) for item in items]


def read_task(kb: KnowledgeBase, problem: str = "cranfield_problem") -> FrameTask:
    """The lifted planning task of `problem` (a planning_problem frame) over the knowledge
    base's task-level operators."""
    initial = problem_facts(kb, problem, "initial_state")
    goal = problem_facts(kb, problem, "goal")
    operators = {name: FrameOperator.read(kb, name) for name in task_operators(kb, problem)}
    if not operators:
        raise FrameError(
            "the knowledge base has no task-level operators (tasklevel_operator)"
        )
    translator = _Translator("")
    schemas: list[Schema] = []
    instances: dict[str, list[_Instance]] = {}
    arity: dict[str, int] = {}
    kept: dict[str, FrameOperator] = {}
    predicates: dict[str, Predicate] = {}

    def declare(atom: Atom) -> None:
        predicates.setdefault(
            atom.predicate,
            Predicate(
                atom.predicate,
                tuple((Var(f"a{i}"), OBJECT) for i in range(len(atom.args))),
            ),
        )

    for name, op in operators.items():
        translator.where = f"operator {name}"
        op = op.fresh()
        params = op.parameters()
        param_vars = [translator.var(v) for v in params]
        bound = {v.name for v in param_vars}
        keep = [
            translator.condition(t, bound) for t in op.keep if not _is_quantified(t)
        ]
        deletes = [translator.atom(t) for t in op.delete]
        adds = [translator.atom(t) for t in op.add]
        for atom in [*deletes, *adds, *(k for k in keep if isinstance(k, Atom))]:
            declare(atom)
        schema = Schema(
            name,
            tuple((v, OBJECT) for v in param_vars),
            And((*keep, *deletes)),
            tuple(Effect(a, delete=True) for a in deletes)
            + tuple(Effect(a) for a in adds),
            op.cost,
        )
        schemas.append(schema)
        arity[name] = len(op.head.args) if isinstance(op.head, Struct) else 0
        instances[name] = list(_instances(kb, op, params, translator))
        kept[name] = op
    for fact in [*initial, *goal]:
        declare(Atom(fact[0], tuple(fact[1:])))
    found = _reachable_bindings(schemas, instances, initial)
    objects: dict[str, str] = {}
    for fact in [*initial, *goal]:
        objects.update((a, OBJECT) for a in fact[1:])
    for schema in schemas:
        for binding in found[schema.name]:
            objects.update((value, OBJECT) for value in binding.values.values())
        schema.binder = _fixed_binder(found[schema.name])
    task = Task(
        name=problem,
        domain_name="task_level_operators",
        objects=dict(sorted(objects.items())),
        predicates=predicates,
        schemas=schemas,
        init=set(initial),
        goal=And(tuple(Atom(f[0], tuple(f[1:])) for f in goal)),
    )
    return FrameTask(kb, task, kept, arity, problem, initial, goal)


def _fixed_binder(bindings: list[Binding]) -> Binder:
    def binder(task: Task, schema: Schema) -> list[Binding]:
        return bindings

    return binder


def _instances(
    kb: KnowledgeBase, op: FrameOperator, params: list[LogicVar], translator: _Translator
) -> Iterator[_Instance]:
    """The operator's Info solutions: the parameters Info bound, the positive preconditions and
    the added facts (with the other parameters as variables), and the all/3 conditions."""
    bound = {translator.var(v).name for v in params}
    for _ in kb.engine.solve(conjunction(op.info)):
        values: dict[str, str] = {}
        for v in params:
            value = deref(v)
            if isinstance(value, Struct):
                raise FrameError(
                    f"operator {op.name}: Info bound {v.name} to the compound "
                    f"{term_to_text(resolve(value))}; parameters must be constants"
                )
            if not isinstance(value, LogicVar):
                values[translator.var(v).name] = str(value)
        positive = [translator.atom(t) for t in op.delete] + [
            translator.atom(t)
            for t in op.keep
            if not _is_quantified(t) and not _is_negative(t)
        ]
        adds = [translator.atom(t) for t in op.add]
        quantified = [
            translator.condition(t, bound) for t in op.keep if _is_quantified(t)
        ]
        yield _Instance(
            values, positive, adds, And(tuple(quantified)) if quantified else TRUE
        )


def _reachable_bindings(
    schemas: list[Schema], instances: dict[str, list[_Instance]], initial: list[Fact]
) -> dict[str, list[Binding]]:
    """Complete each Info solution by joining its positive preconditions with the facts that are
    reachable ignoring deletes and negative conditions, to a fixpoint."""
    reached = set(initial)
    index: dict[str, list[Fact]] = {}
    for fact in sorted(reached):
        index.setdefault(fact[0], []).append(fact)
    found: dict[str, dict[tuple[str, ...], Binding]] = {s.name: {} for s in schemas}
    changed = True
    while changed:
        changed = False
        new_facts: set[Fact] = set()
        for schema in schemas:
            names = [v.name for v, _ in schema.parameters]
            known = found[schema.name]
            for instance in instances[schema.name]:
                for binding in _join(instance.positive, index, instance.values):
                    missing = [n for n in names if n not in binding]
                    if missing:
                        raise FrameError(
                            f"operator {schema.name}: parameters "
                            f"{', '.join(n.rsplit('_', 1)[0] for n in missing)} are bound neither "
                            f"by Info nor by a positive Keep or Del precondition"
                        )
                    key = tuple(binding[n] for n in names)
                    if key in known:
                        continue
                    known[key] = Binding({n: binding[n] for n in names}, instance.extra)
                    changed = True
                    for atom in instance.adds:
                        fact = (
                            atom.predicate,
                            *(
                                binding[t.name] if isinstance(t, Var) else t
                                for t in atom.args
                            ),
                        )
                        if fact not in reached:
                            new_facts.add(fact)
        for fact in sorted(new_facts):
            reached.add(fact)
            index.setdefault(fact[0], []).append(fact)
    return {name: list(bindings.values()) for name, bindings in found.items()}
