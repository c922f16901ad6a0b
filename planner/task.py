"""The lifted planning task: types, objects, predicates, operator schemas, initial state and goal.

Every front-end (the PDDL reader, the frame reader) builds this one representation; grounding
turns it into a `planner.ground.GroundTask`. Terms are constants (plain `str`) or `Var`s; a ground
atom (a fact) is a tuple `(predicate, arg1, ..., argN)`.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping

from planner.value import Record, Value, set_field

ROOT_TYPE = "object"


class Var(Value):
    """A variable of a schema or a quantifier (the name carries no '?')."""

    __slots__ = ("name",)
    name: str

    def __init__(self, name: str) -> None:
        set_field(self, "name", name)

    def __str__(self) -> str:
        return "?" + self.name


Term = str | Var
Fact = tuple[str, ...]  # (predicate, arg1, ..., argN), all constants


class Location(Value):
    """Where a piece of a task was written, for error messages."""

    __slots__ = ("source", "line", "column")
    source: str
    line: int
    column: int

    def __init__(self, source: str, line: int = 0, column: int = 0) -> None:
        set_field(self, "source", source)
        set_field(self, "line", line)
        set_field(self, "column", column)

    def __str__(self) -> str:
        return f"{self.source}:{self.line}:{self.column}" if self.line else self.source


# ---------------------------------------------------------------- formulas


class Atom(Value):
    __slots__ = ("predicate", "args")
    predicate: str
    args: tuple[Term, ...]

    def __init__(self, predicate: str, args: tuple[Term, ...] = ()) -> None:
        set_field(self, "predicate", predicate)
        set_field(self, "args", args)

    def __str__(self) -> str:
        return "(" + " ".join([self.predicate, *map(str, self.args)]) + ")"


class Equals(Value):
    __slots__ = ("left", "right")
    left: Term
    right: Term

    def __init__(self, left: Term, right: Term) -> None:
        set_field(self, "left", left)
        set_field(self, "right", right)

    def __str__(self) -> str:
        return f"(= {self.left} {self.right})"


class Not(Value):
    __slots__ = ("body",)
    body: Formula

    def __init__(self, body: Formula) -> None:
        set_field(self, "body", body)

    def __str__(self) -> str:
        return f"(not {self.body})"


class And(Value):
    __slots__ = ("parts",)
    parts: tuple[Formula, ...]

    def __init__(self, parts: tuple[Formula, ...] = ()) -> None:
        set_field(self, "parts", parts)

    def __str__(self) -> str:
        return "(and " + " ".join(map(str, self.parts)) + ")" if self.parts else "(and)"


class Or(Value):
    __slots__ = ("parts",)
    parts: tuple[Formula, ...]

    def __init__(self, parts: tuple[Formula, ...] = ()) -> None:
        set_field(self, "parts", parts)

    def __str__(self) -> str:
        return "(or " + " ".join(map(str, self.parts)) + ")" if self.parts else "(or)"


class Imply(Value):
    __slots__ = ("condition", "consequence")
    condition: Formula
    consequence: Formula

    def __init__(self, condition: Formula, consequence: Formula) -> None:
        set_field(self, "condition", condition)
        set_field(self, "consequence", consequence)

    def __str__(self) -> str:
        return f"(imply {self.condition} {self.consequence})"


def _typed_list(variables: tuple[tuple[Var, str], ...]) -> str:
    return " ".join(f"{v} - {t}" for v, t in variables)


class Forall(Value):
    __slots__ = ("variables", "body")
    variables: tuple[tuple[Var, str], ...]
    body: Formula

    def __init__(self, variables: tuple[tuple[Var, str], ...], body: Formula) -> None:
        set_field(self, "variables", variables)
        set_field(self, "body", body)

    def __str__(self) -> str:
        return f"(forall ({_typed_list(self.variables)}) {self.body})"


class Exists(Value):
    __slots__ = ("variables", "body")
    variables: tuple[tuple[Var, str], ...]
    body: Formula

    def __init__(self, variables: tuple[tuple[Var, str], ...], body: Formula) -> None:
        set_field(self, "variables", variables)
        set_field(self, "body", body)

    def __str__(self) -> str:
        return f"(exists ({_typed_list(self.variables)}) {self.body})"


Formula = Atom | Equals | Not | And | Or | Imply | Forall | Exists
TRUE = And(())
FALSE = Or(())


# ---------------------------------------------------------------- effects


class Effect(Value):
    """One literal effect, made under `condition`, for every binding of `variables` (a forall).

    A nested PDDL effect `(forall (?x) (when C (and (p ?x) (not (q ?x)))))` becomes two of these.
    """

    __slots__ = ("atom", "delete", "condition", "variables")
    atom: Atom
    delete: bool
    condition: Formula
    variables: tuple[tuple[Var, str], ...]

    def __init__(
        self,
        atom: Atom,
        delete: bool = False,
        condition: Formula = TRUE,
        variables: tuple[tuple[Var, str], ...] = (),
    ) -> None:
        set_field(self, "atom", atom)
        set_field(self, "delete", delete)
        set_field(self, "condition", condition)
        set_field(self, "variables", variables)

    def __str__(self) -> str:
        text = f"(not {self.atom})" if self.delete else str(self.atom)
        if self.condition != TRUE:
            text = f"(when {self.condition} {text})"
        if self.variables:
            text = f"(forall ({_typed_list(self.variables)}) {text})"
        return text


class FunctionTerm(Value):
    """A numeric fluent such as `(road-length ?from ?to)`, used for action costs."""

    __slots__ = ("name", "args")
    name: str
    args: tuple[Term, ...]

    def __init__(self, name: str, args: tuple[Term, ...] = ()) -> None:
        set_field(self, "name", name)
        set_field(self, "args", args)

    def __str__(self) -> str:
        return "(" + " ".join([self.name, *map(str, self.args)]) + ")"


Cost = int | float | FunctionTerm


class Binding(Value):
    """One solution of a binder: parameter values (names without '?'), and a precondition that
    holds for this instance only, conjoined with the schema's own.

    The frame front-end needs the extra precondition because an operator's Keep list depends on
    what its Info conditions bound: `all(C, Prec, assembled(C, Prod, Fix))` with `Prec` bound to
    `[peg1, peg2]` becomes `(and (assembled peg1 ...) (assembled peg2 ...))`.
    """

    __slots__ = ("values", "precondition")
    values: Mapping[str, str]
    precondition: Formula

    def __init__(self, values: Mapping[str, str], precondition: Formula = TRUE) -> None:
        set_field(self, "values", values)
        set_field(self, "precondition", precondition)


# A binder enumerates bindings of (some of) a schema's parameters, each a `Binding` or a plain
# mapping from parameter name to object.  The grounder extends each binding over the remaining
# parameters by joining the schema's static preconditions and the typed domains.
Binder = Callable[["Task", "Schema"], Iterable[Binding | Mapping[str, str]]]


class Schema(Record):
    """An operator schema: parameters, cost, precondition formula, literal effects.

    `binder`, when given, enumerates parameter bindings computed outside the task (the frame
    front-end solves an operator's Info conditions with the logic solver; an operator that creates
    an object picks it from a pool of object names).  Without it, bindings come from the typed
    domains joined with the static atoms of the precondition.
    """

    __slots__ = ("name", "parameters", "precondition", "effects", "cost", "binder", "location")

    def __init__(
        self,
        name: str,
        parameters: tuple[tuple[Var, str], ...],
        precondition: Formula = TRUE,
        effects: tuple[Effect, ...] = (),
        cost: Cost = 1,
        binder: Binder | None = None,
        location: Location | None = None,
    ) -> None:
        self.name = name
        self.parameters = parameters
        self.precondition = precondition
        self.effects = effects
        self.cost = cost
        self.binder = binder
        self.location = location

    def __str__(self) -> str:
        return f"({self.name} {_typed_list(self.parameters)})"


class Predicate(Value):
    __slots__ = ("name", "parameters")
    name: str
    parameters: tuple[tuple[Var, str], ...]

    def __init__(self, name: str, parameters: tuple[tuple[Var, str], ...] = ()) -> None:
        set_field(self, "name", name)
        set_field(self, "parameters", parameters)

    @property
    def arity(self) -> int:
        return len(self.parameters)


class Task(Record):
    """A lifted planning problem.

    `types` maps each type to its parent type (`object` has none); `objects` maps each object
    (constant) to its type; `init` holds the true facts (closed world); `function_values` holds the
    numeric fluents of the initial state used by action costs, keyed by `(name, arg1, ...)`;
    `constants` are the objects declared in the domain.
    """

    __slots__ = (
        "name",
        "domain_name",
        "types",
        "objects",
        "predicates",
        "schemas",
        "init",
        "goal",
        "function_values",
        "constants",
    )

    def __init__(
        self,
        name: str,
        domain_name: str,
        types: dict[str, str | None] | None = None,
        objects: dict[str, str] | None = None,
        predicates: dict[str, Predicate] | None = None,
        schemas: list[Schema] | None = None,
        init: set[Fact] | None = None,
        goal: Formula = TRUE,
        function_values: dict[tuple[str, ...], float] | None = None,
        constants: set[str] | None = None,
    ) -> None:
        self.name = name
        self.domain_name = domain_name
        self.types = {ROOT_TYPE: None} if types is None else types
        self.objects = {} if objects is None else objects
        self.predicates = {} if predicates is None else predicates
        self.schemas = [] if schemas is None else schemas
        self.init = set() if init is None else init
        self.goal = goal
        self.function_values = {} if function_values is None else function_values
        self.constants = set() if constants is None else constants

    def subtypes(self, type_name: str) -> set[str]:
        """`type_name` and every type below it."""
        children: dict[str, list[str]] = {}
        for name, parent in self.types.items():
            if parent is not None:
                children.setdefault(parent, []).append(name)
        found: set[str] = set()
        stack = [type_name]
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

    def term(t: Term) -> Term:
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
