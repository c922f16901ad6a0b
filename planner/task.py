"""The lifted planning task: types, objects, predicates, operator schemas, initial state and goal.

Every front-end (the PDDL reader, the frame reader) builds this one representation; grounding
turns it into a `planner.ground.GroundTask`. Terms are constants (plain `str`) or `Var`s; a ground
atom (a fact) is a tuple `(predicate, arg1, ..., argN)`.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from typing import Union

ROOT_TYPE = "object"


@dataclass(frozen=True, slots=True)
class Var:
    """A variable of a schema or a quantifier (the name carries no '?')."""

    name: str

    def __str__(self) -> str:
        return "?" + self.name


Term = Union[str, Var]
Fact = tuple  # (predicate, arg1, ..., argN), all constants


@dataclass(frozen=True, slots=True)
class Location:
    """Where a piece of a task was written, for error messages."""

    source: str
    line: int = 0
    column: int = 0

    def __str__(self) -> str:
        return f"{self.source}:{self.line}:{self.column}" if self.line else self.source


# ---------------------------------------------------------------- formulas


@dataclass(frozen=True, slots=True)
class Atom:
    predicate: str
    args: tuple[Term, ...] = ()

    def __str__(self) -> str:
        return "(" + " ".join([self.predicate, *map(str, self.args)]) + ")"


@dataclass(frozen=True, slots=True)
class Equals:
    left: Term
    right: Term

    def __str__(self) -> str:
        return f"(= {self.left} {self.right})"


@dataclass(frozen=True, slots=True)
class Not:
    body: "Formula"

    def __str__(self) -> str:
        return f"(not {self.body})"


@dataclass(frozen=True, slots=True)
class And:
    parts: tuple["Formula", ...] = ()

    def __str__(self) -> str:
        return "(and " + " ".join(map(str, self.parts)) + ")" if self.parts else "(and)"


@dataclass(frozen=True, slots=True)
class Or:
    parts: tuple["Formula", ...] = ()

    def __str__(self) -> str:
        return "(or " + " ".join(map(str, self.parts)) + ")" if self.parts else "(or)"


@dataclass(frozen=True, slots=True)
class Imply:
    condition: "Formula"
    consequence: "Formula"

    def __str__(self) -> str:
        return f"(imply {self.condition} {self.consequence})"


def _typed_list(variables: tuple[tuple[Var, str], ...]) -> str:
    return " ".join(f"{v} - {t}" for v, t in variables)


@dataclass(frozen=True, slots=True)
class Forall:
    variables: tuple[tuple[Var, str], ...]
    body: "Formula"

    def __str__(self) -> str:
        return f"(forall ({_typed_list(self.variables)}) {self.body})"


@dataclass(frozen=True, slots=True)
class Exists:
    variables: tuple[tuple[Var, str], ...]
    body: "Formula"

    def __str__(self) -> str:
        return f"(exists ({_typed_list(self.variables)}) {self.body})"


Formula = Union[Atom, Equals, Not, And, Or, Imply, Forall, Exists]
TRUE = And(())
FALSE = Or(())


# ---------------------------------------------------------------- effects


@dataclass(frozen=True, slots=True)
class Effect:
    """One literal effect, made under `condition`, for every binding of `variables` (a forall).

    A nested PDDL effect `(forall (?x) (when C (and (p ?x) (not (q ?x)))))` becomes two of these.
    """

    atom: Atom
    delete: bool = False
    condition: Formula = TRUE
    variables: tuple[tuple[Var, str], ...] = ()

    def __str__(self) -> str:
        text = f"(not {self.atom})" if self.delete else str(self.atom)
        if self.condition != TRUE:
            text = f"(when {self.condition} {text})"
        if self.variables:
            text = f"(forall ({_typed_list(self.variables)}) {text})"
        return text


@dataclass(frozen=True, slots=True)
class FunctionTerm:
    """A numeric fluent such as `(road-length ?from ?to)`, used for action costs."""

    name: str
    args: tuple[Term, ...] = ()

    def __str__(self) -> str:
        return "(" + " ".join([self.name, *map(str, self.args)]) + ")"


Cost = Union[int, float, FunctionTerm]


@dataclass(frozen=True, slots=True)
class Binding:
    """One solution of a binder: parameter values (names without '?'), and a precondition that
    holds for this instance only, conjoined with the schema's own.

    The frame front-end needs the extra precondition because an operator's Keep list depends on
    what its Info conditions bound: `all(C, Prec, assembled(C, Prod, Fix))` with `Prec` bound to
    `[peg1, peg2]` becomes `(and (assembled peg1 ...) (assembled peg2 ...))`.
    """

    values: Mapping[str, str]
    precondition: "Formula" = TRUE


# A binder enumerates bindings of (some of) a schema's parameters, each a `Binding` or a plain
# mapping from parameter name to object.  The grounder extends each binding over the remaining
# parameters by joining the schema's static preconditions and the typed domains.
Binder = Callable[["Task", "Schema"], Iterable[Union[Binding, Mapping[str, str]]]]


@dataclass(slots=True)
class Schema:
    """An operator schema: parameters, cost, precondition formula, literal effects.

    `binder`, when given, enumerates parameter bindings computed outside the task (the frame
    front-end solves an operator's Info conditions with the logic solver; an operator that creates
    an object picks it from a pool of object names).  Without it, bindings come from the typed
    domains joined with the static atoms of the precondition.
    """

    name: str
    parameters: tuple[tuple[Var, str], ...]
    precondition: Formula = TRUE
    effects: tuple[Effect, ...] = ()
    cost: Cost = 1
    binder: Binder | None = None
    location: Location | None = None

    def __str__(self) -> str:
        return f"({self.name} {_typed_list(self.parameters)})"


@dataclass(frozen=True, slots=True)
class Predicate:
    name: str
    parameters: tuple[tuple[Var, str], ...] = ()

    @property
    def arity(self) -> int:
        return len(self.parameters)


@dataclass(slots=True)
class Task:
    """A lifted planning problem.

    `types` maps each type to its parent type (`object` has none); `objects` maps each object
    (constant) to its type; `init` holds the true facts (closed world); `function_values` holds the
    numeric fluents of the initial state used by action costs, keyed by `(name, arg1, ...)`.
    """

    name: str
    domain_name: str
    types: dict[str, str | None] = field(default_factory=lambda: {ROOT_TYPE: None})
    objects: dict[str, str] = field(default_factory=dict)
    predicates: dict[str, Predicate] = field(default_factory=dict)
    schemas: list[Schema] = field(default_factory=list)
    init: set[Fact] = field(default_factory=set)
    goal: Formula = TRUE
    function_values: dict[tuple, float] = field(default_factory=dict)
    constants: set[str] = field(default_factory=set)  # objects declared in the domain

    def subtypes(self, type_name: str) -> set[str]:
        """`type_name` and every type below it."""
        children: dict[str, list[str]] = {}
        for name, parent in self.types.items():
            if parent is not None:
                children.setdefault(parent, []).append(name)
        found, stack = set(), [type_name]
        while stack:
            current = stack.pop()
            if current not in found:
                found.add(current)
                stack.extend(children.get(current, ()))
        return found

    def objects_of_type(self, type_name: str) -> list[str]:
        """The objects of `type_name` or any subtype, sorted (grounding order is deterministic)."""
        types = self.subtypes(type_name)
        return sorted(obj for obj, t in self.objects.items() if t in types)

    def schema(self, name: str) -> Schema:
        for schema in self.schemas:
            if schema.name == name:
                return schema
        raise KeyError(name)


def substitute(formula: Formula, binding: Mapping[str, str]) -> Formula:
    """`formula` with the variables of `binding` replaced by their values (quantified variables
    of the formula itself are left alone)."""

    def term(t):
        return binding.get(t.name, t) if isinstance(t, Var) else t

    if isinstance(formula, Atom):
        return Atom(formula.predicate, tuple(term(t) for t in formula.args))
    if isinstance(formula, Equals):
        return Equals(term(formula.left), term(formula.right))
    if isinstance(formula, Not):
        return Not(substitute(formula.body, binding))
    if isinstance(formula, And | Or):
        return type(formula)(tuple(substitute(p, binding) for p in formula.parts))
    if isinstance(formula, Imply):
        return Imply(
            substitute(formula.condition, binding), substitute(formula.consequence, binding)
        )
    inner = {k: v for k, v in binding.items() if all(k != var.name for var, _ in formula.variables)}
    return type(formula)(formula.variables, substitute(formula.body, inner))


def fact_str(fact: Fact) -> str:
    """`(on a b)` for the fact `("on", "a", "b")`."""
    return "(" + " ".join(fact) + ")"
