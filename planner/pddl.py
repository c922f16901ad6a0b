"""PDDL reader: domain and problem files to a lifted `Task` (grammar in `pddl.lark`).

Names are case-insensitive and read in lower case. Errors name the file, line and column:
`PDDLSyntaxError` for text that does not parse (with the line and a caret), `PDDLError` for a
task that parses but is wrong (unknown predicate, object or type, wrong arity, unbound variable).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path

from lark import Lark, Transformer, v_args
from lark.exceptions import (
    UnexpectedCharacters,
    UnexpectedEOF,
    UnexpectedInput,
    UnexpectedToken,
    VisitError,
)

from planner.errors import PlannerError
from planner.task import (
    ROOT_TYPE,
    TRUE,
    And,
    Atom,
    Effect,
    Equals,
    Exists,
    Forall,
    FunctionTerm,
    Imply,
    Location,
    Not,
    Or,
    Predicate,
    Schema,
    Task,
    Var,
)

SUPPORTED_REQUIREMENTS = {
    ":strips",
    ":typing",
    ":negative-preconditions",
    ":disjunctive-preconditions",
    ":equality",
    ":existential-preconditions",
    ":universal-preconditions",
    ":quantified-preconditions",
    ":conditional-effects",
    ":adl",
    ":action-costs",
}
TOTAL_COST = "total-cost"


class PDDLError(PlannerError, ValueError):
    """A PDDL file that parses but does not make a valid task."""


class PDDLSyntaxError(PDDLError):
    """A PDDL file that does not parse."""


@lru_cache(maxsize=1)
def _parser() -> Lark:
    return Lark.open(
        str(Path(__file__).with_name("pddl.lark")), parser="lalr", propagate_positions=True
    )


# ---------------------------------------------------------------- parse tree to definitions


@dataclass
class DomainDef:
    name: str
    requirements: list[str] = field(default_factory=list)
    types: dict[str, str | None] = field(default_factory=lambda: {ROOT_TYPE: None})
    constants: dict[str, str] = field(default_factory=dict)
    predicates: dict[str, Predicate] = field(default_factory=dict)
    functions: dict[str, int] = field(default_factory=dict)
    actions: list[tuple] = field(default_factory=list)  # (name, params, pre, effects, costs, loc)


@dataclass
class ProblemDef:
    name: str
    domain_name: str
    objects: dict[str, str] = field(default_factory=dict)
    init: list[tuple] = field(default_factory=list)  # (Atom, Location)
    function_values: dict[tuple, float] = field(default_factory=dict)
    goal: object = TRUE
    metric: tuple | None = None


@v_args(meta=True)
class _ToDefinitions(Transformer):
    """Builds `DomainDef` / `ProblemDef`; remembers where each formula node was written."""

    def __init__(self, source: str) -> None:
        super().__init__()
        self.source = source
        self.where: dict[int, Location] = {}

    def _at(self, meta, node):
        self.where[id(node)] = Location(
            self.source, getattr(meta, "line", 0), getattr(meta, "column", 0)
        )
        return node

    # names and typed lists
    def simple_type(self, meta, children):
        return [children[0].lower()]

    def either_type(self, meta, children):
        return [c.lower() for c in children]

    def type_annotation(self, meta, children):
        return ("-", children[0], self._loc(meta))

    def _loc(self, meta) -> Location:
        return Location(self.source, getattr(meta, "line", 0), getattr(meta, "column", 0))

    def _group(self, items, meta):
        """Flat `a b - t c` items to [(name, type, location)]; untyped names are objects."""
        out, pending = [], []
        for item in items:
            if isinstance(item, tuple):
                types, loc = item[1], item[2]
                if not pending:
                    raise PDDLError(f"{loc}: a type annotation with nothing before it")
                out.extend((name, types, where) for name, where in pending)
                pending = []
            else:
                pending.append((item.lower(), Location(self.source, item.line, item.column)))
        out.extend((name, [ROOT_TYPE], where) for name, where in pending)
        return out

    @staticmethod
    def _single(entries):
        """Typed entries with one type each: (either ...) is only read in predicate declarations."""
        for _, types, loc in entries:
            if len(types) > 1:
                raise PDDLError(f"{loc}: (either ...) types are not supported here")
        return [(name, types[0], loc) for name, types, loc in entries]

    def typed_names(self, meta, children):
        return self._single(self._group(children, meta))

    def typed_variables(self, meta, children):
        return [(Var(name[1:]), t, loc) for name, t, loc in self._group(children, meta)]

    # formulas
    def constant(self, meta, children):
        return children[0].lower()

    def variable(self, meta, children):
        return self._at(meta, Var(children[0][1:].lower()))

    def atom(self, meta, children):
        return self._at(meta, Atom(children[0].lower(), tuple(children[1:])))

    def empty_and(self, meta, children):
        return self._at(meta, And(()))

    def and_gd(self, meta, children):
        return self._at(meta, And(tuple(children)))

    def or_gd(self, meta, children):
        return self._at(meta, Or(tuple(children)))

    def not_gd(self, meta, children):
        return self._at(meta, Not(children[0]))

    def imply_gd(self, meta, children):
        return self._at(meta, Imply(children[0], children[1]))

    def exists_gd(self, meta, children):
        return self._at(
            meta, Exists(tuple((v, t) for v, t, _ in self._single(children[0])), children[1])
        )

    def forall_gd(self, meta, children):
        return self._at(
            meta, Forall(tuple((v, t) for v, t, _ in self._single(children[0])), children[1])
        )

    def equals_gd(self, meta, children):
        return self._at(meta, Equals(children[0], children[1]))

    # effects: lists of Effect (and ("cost", value, location) items from increase)
    def add_effect(self, meta, children):
        return [self._at(meta, Effect(children[0]))]

    def delete_effect(self, meta, children):
        return [self._at(meta, Effect(children[0], delete=True))]

    def empty_effect(self, meta, children):
        return []

    def and_effect(self, meta, children):
        return [e for child in children for e in child]

    def forall_effect(self, meta, children):
        variables = tuple((v, t) for v, t, _ in self._single(children[0]))
        out = []
        for e in children[1]:
            if isinstance(e, tuple):
                raise PDDLError(f"{e[2]}: cost increases inside forall are not supported")
            out.append(
                self._at(meta, Effect(e.atom, e.delete, e.condition, variables + e.variables))
            )
        return out

    def when_effect(self, meta, children):
        condition, effects = children
        out = []
        for e in effects:
            if isinstance(e, tuple):
                raise PDDLError(f"{e[2]}: conditional cost increases are not supported")
            if e.variables:
                raise PDDLError(f"{self._loc(meta)}: forall inside when is not supported")
            joined = condition if e.condition == TRUE else And((condition, e.condition))
            out.append(self._at(meta, Effect(e.atom, e.delete, joined)))
        return out

    def increase_effect(self, meta, children):
        head, value = children
        if head.name != TOTAL_COST or head.args:
            raise PDDLError(
                f"{self._loc(meta)}: only (increase (total-cost) ...) is supported, not {head}"
            )
        return [("cost", value, self._loc(meta))]

    def function_head(self, meta, children):
        return self._at(meta, FunctionTerm(children[0].lower(), tuple(children[1:])))

    def number(self, meta, children):
        text = str(children[0])
        return float(text) if "." in text else int(text)

    # domain
    def requirements(self, meta, children):
        return ("requirements", [str(c).lower() for c in children], self._loc(meta))

    def types(self, meta, children):
        return ("types", children[0])

    def constants(self, meta, children):
        return ("constants", children[0])

    def predicate(self, meta, children):
        # A parameter of type (either a b) accepts any object: the check is left to the
        # operators' own typed parameters.
        params = [
            (v, types[0] if len(types) == 1 else ROOT_TYPE, loc) for v, types, loc in children[1]
        ]
        return (children[0].lower(), params, self._loc(meta))

    def parameters(self, meta, children):
        return ("parameters", self._single(children[0]))

    def predicates(self, meta, children):
        return ("predicates", children)

    def function(self, meta, children):
        return (children[0].lower(), len(children[1]))

    def function_type(self, meta, children):
        return None

    def functions(self, meta, children):
        return ("functions", [c for c in children if c is not None])

    def precondition(self, meta, children):
        return ("precondition", children[0])

    def effect(self, meta, children):
        return ("effect", children[0])

    def action(self, meta, children):
        name = children[0].lower()
        parts = dict(children[1:])
        effects = [e for e in parts.get("effect", []) if not isinstance(e, tuple)]
        costs = [e for e in parts.get("effect", []) if isinstance(e, tuple)]
        return (
            "action",
            (
                name,
                parts.get("parameters", []),
                parts.get("precondition", TRUE),
                effects,
                costs,
                self._loc(meta),
            ),
        )

    def domain(self, meta, children):
        domain = DomainDef(children[0].lower())
        for item in children[1:]:
            kind = item[0]
            if kind == "requirements":
                domain.requirements.extend(item[1])
                for requirement in item[1]:
                    if requirement not in SUPPORTED_REQUIREMENTS:
                        raise PDDLError(f"{item[2]}: requirement {requirement} is not supported")
            elif kind == "types":
                for name, parent, _ in item[1]:
                    if name != ROOT_TYPE:
                        domain.types[name] = parent
            elif kind == "constants":
                domain.constants.update((name, t) for name, t, _ in item[1])
            elif kind == "predicates":
                for name, params, _ in item[1]:
                    domain.predicates[name] = Predicate(name, tuple((v, t) for v, t, _ in params))
            elif kind == "functions":
                domain.functions.update(item[1])
            elif kind == "action":
                domain.actions.append(item[1])
        return domain

    # problem
    def objects(self, meta, children):
        return ("objects", children[0])

    def function_value_init(self, meta, children):
        return ("value", children[0], self.number(meta, [children[1]]), self._loc(meta))

    def init(self, meta, children):
        return ("init", children)

    def goal(self, meta, children):
        return ("goal", children[0])

    def metric(self, meta, children):
        return ("metric", (str(children[0]).lower(), children[1]), self._loc(meta))

    def problem(self, meta, children):
        problem = ProblemDef(children[0].lower(), children[1].lower())
        for item in children[2:]:
            kind = item[0]
            if kind == "objects":
                problem.objects.update((name, t) for name, t, _ in item[1])
            elif kind == "init":
                for element in item[1]:
                    if isinstance(element, tuple):
                        _, head, value, loc = element
                        problem.function_values[(head.name, *head.args)] = value
                    else:
                        problem.init.append((element, self.where[id(element)]))
            elif kind == "goal":
                problem.goal = item[1]
            elif kind == "metric":
                optimization, head = item[1]
                if optimization != "minimize" or head.name != TOTAL_COST:
                    raise PDDLError(f"{item[2]}: only (:metric minimize (total-cost)) is supported")
                problem.metric = item[1]
        return problem


def _parse(text: str, source: str, transformer: _ToDefinitions):
    try:
        tree = _parser().parse(text)
    except UnexpectedInput as error:
        raise PDDLSyntaxError(_syntax_message(text, source, error)) from None
    try:
        return transformer.transform(tree)
    except VisitError as error:
        if isinstance(error.orig_exc, PDDLError):
            raise error.orig_exc from None
        raise


def _syntax_message(text: str, source: str, error: UnexpectedInput) -> str:
    if isinstance(error, UnexpectedEOF) or getattr(error, "line", -1) in (-1, None):
        lines = text.splitlines() or [""]
        line, column = len(lines), len(lines[-1]) + 1
        what = "unexpected end of file (a parenthesis is not closed?)"
    else:
        line, column = error.line, error.column
        if isinstance(error, UnexpectedCharacters):
            what = f"unexpected character {text[error.pos_in_stream]!r}"
        elif isinstance(error, UnexpectedToken):
            token = error.token
            what = (
                "unexpected end of file (a parenthesis is not closed?)"
                if token.type == "$END"
                else f"unexpected {str(token)!r}"
            )
            expected = sorted(error.expected)
            if expected and len(expected) <= 8:
                what += ", expected one of " + ", ".join(_readable(e) for e in expected)
        else:
            what = "syntax error"
    lines = text.splitlines()
    shown = lines[line - 1] if 0 < line <= len(lines) else ""
    return f"{source}:{line}:{column}: {what}\n    {shown}\n    {' ' * (column - 1)}^"


def _readable(terminal: str) -> str:
    names = {
        "LPAR": "'('",
        "RPAR": "')'",
        "NAME": "a name",
        "VARIABLE": "a variable",
        "NUMBER": "a number",
        "MINUS": "'-'",
        "EQUAL": "'='",
    }
    if terminal in names:
        return names[terminal]
    try:  # an anonymous terminal (a keyword written in the grammar): show its text
        pattern = _parser().get_terminal(terminal).pattern
    except KeyError:
        return repr(terminal.lower())
    text = pattern.value if pattern.type == "str" else pattern.value.replace("\\", "")
    return repr(text.split("(?")[0] if "(?" in text else text)


# ---------------------------------------------------------------- definitions to a checked task


class _Checker:
    """Semantic checks of formulas: predicates, arities, objects, variables in scope."""

    def __init__(self, domain: DomainDef, where: dict[int, Location], objects: dict[str, str]):
        self.domain = domain
        self.where = where
        self.objects = objects
        self.types = domain.types

    def fail(self, node, message: str, fallback: Location | None = None):
        loc = self.where.get(id(node), fallback)
        raise PDDLError(f"{loc}: {message}")

    def check_type(self, type_name: str, loc: Location) -> None:
        if type_name not in self.types:
            raise PDDLError(f"{loc}: unknown type {type_name}")

    def is_subtype(self, type_name: str, ancestor: str) -> bool:
        current = type_name
        while current is not None:
            if current == ancestor:
                return True
            current = self.types.get(current)
        return False

    def term(self, term, scope: dict[str, str], node, loc) -> None:
        if isinstance(term, Var):
            if term.name not in scope:
                self.fail(term, f"variable {term} is not bound here", loc)
        elif term not in self.objects:
            self.fail(node, f"unknown object {term} in {node}", loc)

    def atom(self, atom: Atom, scope: dict[str, str], loc) -> None:
        predicate = self.domain.predicates.get(atom.predicate)
        if predicate is None:
            self.fail(atom, f"unknown predicate {atom.predicate} in {atom}", loc)
        if predicate.arity != len(atom.args):
            self.fail(
                atom,
                f"{atom.predicate} takes {predicate.arity} arguments, "
                f"{atom} gives {len(atom.args)}",
                loc,
            )
        for term, (_, expected) in zip(atom.args, predicate.parameters):
            self.term(term, scope, atom, loc)
            actual = scope[term.name] if isinstance(term, Var) else self.objects[term]
            if not isinstance(term, Var) and not self.is_subtype(actual, expected):
                self.fail(
                    atom,
                    f"{term} is of type {actual}, but {atom.predicate} expects {expected} there",
                    loc,
                )

    def formula(self, formula, scope: dict[str, str], loc) -> None:
        loc = self.where.get(id(formula), loc)
        if isinstance(formula, Atom):
            self.atom(formula, scope, loc)
        elif isinstance(formula, Equals):
            self.term(formula.left, scope, formula, loc)
            self.term(formula.right, scope, formula, loc)
        elif isinstance(formula, Not):
            self.formula(formula.body, scope, loc)
        elif isinstance(formula, And | Or):
            for part in formula.parts:
                self.formula(part, scope, loc)
        elif isinstance(formula, Imply):
            self.formula(formula.condition, scope, loc)
            self.formula(formula.consequence, scope, loc)
        elif isinstance(formula, Forall | Exists):
            inner = dict(scope)
            for var, type_name in formula.variables:
                self.check_type(type_name, loc)
                inner[var.name] = type_name
            self.formula(formula.body, inner, loc)


def _typed_scope(checker: _Checker, typed, what: str) -> dict[str, str]:
    scope = {}
    for var, type_name, loc in typed:
        checker.check_type(type_name, loc)
        if var.name in scope:
            raise PDDLError(f"{loc}: {what} {var} is declared twice")
        scope[var.name] = type_name
    return scope


def build_task(
    domain: DomainDef,
    problem: ProblemDef,
    where: dict[int, Location],
    problem_source: str = "problem",
) -> Task:
    """Check the definitions against each other and build the lifted task."""
    if problem.domain_name != domain.name:
        raise PDDLError(
            f"{problem_source}: the problem is for domain {problem.domain_name}, "
            f"but the domain file defines {domain.name}"
        )
    for name, parent in domain.types.items():
        if parent is not None and parent not in domain.types:
            raise PDDLError(f"type {name}: unknown parent type {parent}")
    objects = dict(domain.constants)
    for name, type_name in problem.objects.items():
        if name in objects and objects[name] != type_name:
            raise PDDLError(f"{problem_source}: object {name} is declared with two types")
        objects[name] = type_name
    for name, type_name in objects.items():
        if type_name not in domain.types:
            raise PDDLError(f"{problem_source}: object {name} has unknown type {type_name}")
    checker = _Checker(domain, where, objects)
    for predicate in domain.predicates.values():
        for _, type_name in predicate.parameters:
            checker.check_type(type_name, Location("domain"))
    uses_costs = problem.metric is not None
    schemas = []
    for name, typed, precondition, effects, costs, loc in domain.actions:
        scope = _typed_scope(checker, typed, "parameter")
        checker.formula(precondition, scope, loc)
        for effect in effects:
            inner = dict(scope)
            for var, type_name in effect.variables:
                checker.check_type(type_name, loc)
                inner[var.name] = type_name
            checker.formula(effect.condition, inner, loc)
            checker.atom(effect.atom, inner, where.get(id(effect), loc))
        cost = 1
        if uses_costs:
            cost = 0
            for _, value, cost_loc in costs:
                if isinstance(value, FunctionTerm):
                    if value.name not in domain.functions:
                        raise PDDLError(f"{cost_loc}: unknown function {value.name}")
                    for term in value.args:
                        checker.term(term, scope, value, cost_loc)
                    if len(costs) > 1:
                        raise PDDLError(f"{cost_loc}: one (increase (total-cost) ...) per action")
                    cost = value
                else:
                    cost += value
        schemas.append(
            Schema(
                name,
                tuple((v, t) for v, t, _ in typed),
                precondition,
                tuple(effects),
                cost,
                location=loc,
            )
        )
    init = set()
    for atom, loc in problem.init:
        if any(isinstance(t, Var) for t in atom.args):
            raise PDDLError(f"{loc}: the initial state holds ground facts only, not {atom}")
        checker.atom(atom, {}, loc)
        init.add((atom.predicate, *atom.args))
    checker.formula(problem.goal, {}, Location(problem_source))
    return Task(
        problem.name,
        domain.name,
        dict(domain.types),
        objects,
        dict(domain.predicates),
        schemas,
        init,
        problem.goal,
        dict(problem.function_values),
        set(domain.constants),
    )


def parse_task_text(
    domain_text: str,
    problem_text: str,
    domain_source: str = "domain",
    problem_source: str = "problem",
) -> Task:
    """Read a task from PDDL text; the sources name the texts in error messages."""
    transformer = _ToDefinitions(domain_source)
    domain = _parse(domain_text, domain_source, transformer)
    if not isinstance(domain, DomainDef):
        raise PDDLError(f"{domain_source}: this is a problem, not a domain")
    transformer.source = problem_source
    problem = _parse(problem_text, problem_source, transformer)
    if not isinstance(problem, ProblemDef):
        raise PDDLError(f"{problem_source}: this is a domain, not a problem")
    return build_task(domain, problem, transformer.where, problem_source)


def parse_task(domain_file: str | Path, problem_file: str | Path) -> Task:
    """Read a task from a PDDL domain file and a problem file."""
    texts = []
    for path in (domain_file, problem_file):
        try:
            texts.append(Path(path).read_text())
        except OSError as error:
            raise PDDLError(f"{path}: cannot read: {error.strerror}") from None
        except UnicodeDecodeError as error:
            raise PDDLError(f"{path}: not UTF-8 text (byte {error.start})") from None
    return parse_task_text(texts[0], texts[1], str(domain_file), str(problem_file))
