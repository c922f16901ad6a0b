"""PDDL reader: domain and problem files to a lifted `Task`.

Reading has three steps, each its own module: the text to S-expressions (`planner.sexpr`), those
to domain and problem definitions (`planner.pddl_syntax`), and here the definitions checked
against each other (types, objects, predicates, arities, variables in scope, costs) and built
into the task. Names are case-insensitive and read in lower case. Every error is a `PDDLError`
(a `PlannerError`) whose message starts with file:line:column: `PDDLSyntaxError` for text that
does not have PDDL's shape (the message shows the line and a caret), `PDDLError` for a task that
reads but is wrong (unknown predicate, object or type, wrong arity, unbound variable, something
declared twice, with both places).
"""

from __future__ import annotations

from pathlib import Path

from planner.errors import PDDLError, PDDLSyntaxError
from planner.limits import UNLIMITED, Limits
from planner.pddl_syntax import ActionDef, DomainDef, ProblemDef, read_domain, read_problem
from planner.sexpr import Source
from planner.task import (
    And,
    Atom,
    Cost,
    Equals,
    Exists,
    Fact,
    Forall,
    Formula,
    FunctionTerm,
    Imply,
    Location,
    Not,
    Or,
    Schema,
    Task,
    Term,
    Var,
)

__all__ = ["PDDLError", "PDDLSyntaxError", "build_task", "parse_task", "parse_task_text"]


class _Checker:
    """Semantic checks of formulas: predicates, arities, objects, variables in scope."""

    def __init__(self, domain: DomainDef, where: dict[int, Location], objects: dict[str, str]) -> None:
        self.domain = domain
        self.where = where
        self.objects = objects
        self.types = domain.types

    def error(self, node: object, message: str, fallback: Location | None = None) -> PDDLError:
        """`message` at the place of `node` (else at `fallback`)."""
        return PDDLError(f"{self.where.get(id(node), fallback)}: {message}")

    def is_subtype(self, type_name: str, ancestor: str) -> bool:
        current: str | None = type_name
        while current is not None:
            if current == ancestor:
                return True
            current = self.types.get(current)
        return False

    def term(self, term: Term, scope: dict[str, str], node: object, loc: Location | None) -> None:
        if isinstance(term, Var):
            if term.name not in scope:
                raise self.error(term, f"variable {term} is not bound here", loc)
        elif term not in self.objects:
            raise self.error(node, f"unknown object {term} in {node}", loc)

    def atom(self, atom: Atom, scope: dict[str, str], loc: Location | None) -> None:
        predicate = self.domain.predicates.get(atom.predicate)
        if predicate is None:
            raise self.error(atom, f"unknown predicate {atom.predicate} in {atom}", loc)
        if predicate.arity != len(atom.args):
            raise self.error(
                atom,
                f"{atom.predicate} takes {predicate.arity} arguments, "
                f"{atom} gives {len(atom.args)}",
                loc,
            )
        for term, (_, expected) in zip(atom.args, predicate.parameters):
            self.term(term, scope, atom, loc)
            actual = scope[term.name] if isinstance(term, Var) else self.objects[term]
            if not isinstance(term, Var) and not self.is_subtype(actual, expected):
                raise self.error(
                    atom,
                    f"{term} is of type {actual}, but {atom.predicate} expects {expected} there",
                    loc,
                )

    def formula(self, formula: Formula, scope: dict[str, str], loc: Location | None) -> None:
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
                inner[var.name] = type_name
            self.formula(formula.body, inner, loc)


def _check_types(domain: DomainDef, problem: ProblemDef) -> None:
    """Every type named is declared, and no type is its own ancestor."""
    for type_name, loc in domain.type_uses + problem.type_uses:
        if type_name not in domain.types:
            raise PDDLError(f"{loc}: unknown type {type_name}")
    for type_name in domain.types:
        seen: set[str] = set()
        current: str | None = type_name
        while current is not None:
            if current in seen:
                where = domain.places[("type", type_name)]
                raise PDDLError(f"{where}: type {type_name} is its own ancestor")
            seen.add(current)
            current = domain.types[current]


def _objects(domain: DomainDef, problem: ProblemDef) -> dict[str, str]:
    """The domain's constants and the problem's objects; a name may be declared once only."""
    objects = dict(domain.constants)
    for name, type_name in problem.objects.items():
        if name in objects:
            raise PDDLError(
                f"{problem.places[('object', name)]}: object {name} is declared twice "
                f"(first as a constant at {domain.places[('constant', name)]})"
            )
        objects[name] = type_name
    return objects


def _action_cost(checker: _Checker, action: ActionDef, scope: dict[str, str]) -> Cost:
    """The cost of an action under a metric: the sum of its increases, or one function."""
    cost: float = 0
    for value, loc in action.costs:
        if isinstance(value, FunctionTerm):
            arity = checker.domain.functions.get(value.name)
            if arity is None:
                raise PDDLError(f"{loc}: unknown function {value.name}")
            if arity != len(value.args):
                raise PDDLError(f"{loc}: {value.name} takes {arity} arguments, {value} gives "
                                f"{len(value.args)}")
            for term in value.args:
                checker.term(term, scope, value, loc)
            if len(action.costs) > 1:
                raise PDDLError(f"{loc}: one (increase (total-cost) ...) per action")
            return value
        cost += value
    return cost


def _function_values(checker: _Checker, problem: ProblemDef) -> dict[tuple[str, ...], float]:
    """The initial values of functions, each of a declared function on objects."""
    values: dict[tuple[str, ...], float] = {}
    for head, value in problem.function_values.items():
        arity = checker.domain.functions.get(head.name)
        if arity is None:
            reason = f"unknown function {head.name}"
        elif arity != len(head.args):
            reason = f"{head.name} takes {arity} arguments"
        else:
            objects = [a for a in head.args if isinstance(a, str) and a in checker.objects]
            if len(objects) == len(head.args):
                values[(head.name, *objects)] = value
                continue
            unknown = [a for a in head.args if a not in checker.objects]
            reason = f"unknown object {unknown[0]}"
        raise PDDLError(f"{problem.places[('value of', str(head))]}: {head} is given a value, "
                        f"but {reason}")
    return values


def build_task(
    domain: DomainDef, problem: ProblemDef, where: dict[int, Location], limits: Limits = UNLIMITED
) -> Task:
    """Check the definitions against each other and build the lifted task."""
    if problem.domain_name != domain.name:
        raise PDDLError(
            f"{problem.location}: the problem is for domain {problem.domain_name}, but "
            f"{domain.places[('domain', domain.name)]} defines domain {domain.name}"
        )
    _check_types(domain, problem)
    objects = _objects(domain, problem)
    checker = _Checker(domain, where, objects)
    schemas: list[Schema] = []
    for action in domain.actions:
        limits.check()
        scope = {var.name: type_name for var, type_name, _ in action.parameters}
        checker.formula(action.precondition, scope, action.location)
        for effect in action.effects:
            inner = dict(scope)
            inner.update((var.name, type_name) for var, type_name in effect.variables)
            checker.formula(effect.condition, inner, action.location)
            checker.atom(effect.atom, inner, where.get(id(effect), action.location))
        schemas.append(
            Schema(
                action.name,
                tuple((v, t) for v, t, _ in action.parameters),
                action.precondition,
                tuple(action.effects),
                _action_cost(checker, action, scope) if problem.metric else 1,
                location=action.location,
            )
        )
    init: set[Fact] = set()
    for atom, loc in problem.init:
        limits.check()
        args = [t for t in atom.args if not isinstance(t, Var)]
        if len(args) != len(atom.args):
            raise PDDLError(f"{loc}: the initial state holds ground facts only, not {atom}")
        checker.atom(atom, {}, loc)
        init.add((atom.predicate, *args))
    checker.formula(problem.goal, {}, problem.location)
    return Task(
        problem.name,
        domain.name,
        dict(domain.types),
        objects,
        dict(domain.predicates),
        schemas,
        init,
        problem.goal,
        _function_values(checker, problem),
        set(domain.constants),
    )


def parse_task_text(
    domain_text: str,
    problem_text: str,
    domain_source: str = "domain",
    problem_source: str = "problem",
    limits: Limits = UNLIMITED,
) -> Task:
    """Read a task from PDDL text; the sources name the texts in error messages."""
    where: dict[int, Location] = {}
    domain = read_domain(Source(domain_source, domain_text), where, limits)
    problem = read_problem(Source(problem_source, problem_text), where, limits)
    return build_task(domain, problem, where, limits)


def parse_task(
    domain_file: str | Path, problem_file: str | Path, limits: Limits = UNLIMITED
) -> Task:
    """Read a task from a PDDL domain file and a problem file."""
    texts = []
    for path in (domain_file, problem_file):
        try:
            texts.append(Path(path).read_text(encoding="utf-8"))
        except OSError as error:
            raise PDDLError(f"{path}: cannot read: {error.strerror}") from None
        except UnicodeDecodeError as error:
            raise PDDLError(f"{path}: not UTF-8 text (byte {error.start})") from None
    return parse_task_text(texts[0], texts[1], str(domain_file), str(problem_file), limits)

