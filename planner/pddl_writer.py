"""Write a task as PDDL so that other planners and validators can check it.

`lifted_pddl(task)` writes the schemas as they are (tasks whose schemas use a binder cannot be
written lifted: the binder is code). `ground_pddl(ground_task)` writes one parameterless action
per ground operator, with its DNF precondition, conditional effects and cost; a comment line
above each action gives the operator's own name. Names that PDDL does not allow (such as the
frame system's `o#21`) are rewritten to legal, unique names in a ground task, and refused in a
lifted one. What is written reads back (`planner.pddl`) as the same task; numbers are written in
plain decimal notation, exactly, and one the reader would refuse is refused here.
"""

from __future__ import annotations

import math
import re
from collections.abc import Iterable, Iterator, Sequence
from decimal import Decimal
from pathlib import Path

from golog.files import write_atomically
from planner.errors import PlannerError
from planner.ground import Clause, GroundTask, bits
from planner.pddl_syntax import KEYWORDS, MAX_NUMBER, NAME
from planner.task import (
    TRUE,
    And,
    Effect,
    Equals,
    Exists,
    Forall,
    Formula,
    FunctionTerm,
    Imply,
    Not,
    Or,
    Task,
    Var,
)

_LEGAL = re.compile(r"[a-z][a-z0-9_\-]*")


class ExportError(PlannerError, ValueError):
    """A task that cannot be written as PDDL that reads back the same."""


def pddl_number(value: int | float) -> str:
    """`value` as PDDL reads numbers: digits, a sign and a decimal point, no exponent (for a
    float, the shortest decimal that reads back as the same float)."""
    if not math.isfinite(value) or abs(value) > MAX_NUMBER:
        raise ExportError(f"the number {value} is out of the range of PDDL numbers (at most "
                          f"2**53 = {MAX_NUMBER} in magnitude)")
    if isinstance(value, int):
        return str(value)
    text = format(Decimal(repr(value)), "f")
    return text if "." in text else text + ".0"  # a float reads back as a float


class Names:
    """Maps names to legal, unique PDDL names (the same name always to the same result)."""

    def __init__(self) -> None:
        self._out: dict[str, str] = {}
        self._used: set[str] = set(KEYWORDS)  # a fact (not ...) would read as a negation

    def __call__(self, name: str) -> str:
        if name not in self._out:
            legal = name.lower()
            if not _LEGAL.fullmatch(legal):
                legal = re.sub(r"[^a-z0-9_\-]", "_", legal)
                if not legal[:1].isalpha():
                    legal = "n" + legal
            candidate, suffix = legal, 1
            while candidate in self._used:
                suffix += 1
                candidate = f"{legal}-{suffix}"
            self._used.add(candidate)
            self._out[name] = candidate
        return self._out[name]


def export_pddl(task: Task | GroundTask, directory: str | Path) -> tuple[Path, Path]:
    """Write domain.pddl and problem.pddl into `directory` (created if missing)."""
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    domain, problem = ground_pddl(task) if isinstance(task, GroundTask) else lifted_pddl(task)
    paths = directory / "domain.pddl", directory / "problem.pddl"
    write_atomically(paths[0], domain)
    write_atomically(paths[1], problem)
    return paths


# ---------------------------------------------------------------- lifted


def _requirements(formulas: Iterable[Formula], effects: Iterable[Effect], costs: bool) -> str:
    found = {":strips", ":typing"}

    def visit(f: Formula) -> None:
        if isinstance(f, Not):
            found.add(":negative-preconditions")
            visit(f.body)
        elif isinstance(f, And):
            for p in f.parts:
                visit(p)
        elif isinstance(f, Or):
            found.add(":disjunctive-preconditions")
            for p in f.parts:
                visit(p)
        elif isinstance(f, Imply):
            found.add(":disjunctive-preconditions")
            visit(f.condition)
            visit(f.consequence)
        elif isinstance(f, Forall | Exists):
            found.add(":quantified-preconditions")
            visit(f.body)
        elif isinstance(f, Equals):
            found.add(":equality")

    for f in formulas:
        visit(f)
    if any(e.condition != TRUE or e.variables for e in effects):
        found.add(":conditional-effects")
    if costs:
        found.add(":action-costs")
    return "(:requirements " + " ".join(sorted(found)) + ")"


def _quantified_variables(formula: Formula) -> Iterator[tuple[Var, str]]:
    if isinstance(formula, Not):
        yield from _quantified_variables(formula.body)
    elif isinstance(formula, And | Or):
        for part in formula.parts:
            yield from _quantified_variables(part)
    elif isinstance(formula, Imply):
        yield from _quantified_variables(formula.condition)
        yield from _quantified_variables(formula.consequence)
    elif isinstance(formula, Forall | Exists):
        yield from formula.variables
        yield from _quantified_variables(formula.body)


def _check_names(task: Task) -> None:
    """Every name of a lifted task is one the reader reads back unchanged."""
    named = [("domain", task.domain_name), ("problem", task.name)]
    named += [("type", t) for t in task.types] + [("object", o) for o in task.objects]
    for p in task.predicates.values():
        named += [("predicate", p.name)] + [("variable", v.name) for v, _ in p.parameters]
    for s in task.schemas:
        named += [("operator", s.name)] + [("variable", v.name) for v, _ in s.parameters]
        formulas = [s.precondition] + [e.condition for e in s.effects]
        variables = [v for e in s.effects for v in e.variables]
        variables += [v for f in formulas for v in _quantified_variables(f)]
        named += [("variable", v.name) for v, _ in variables]
        if isinstance(s.cost, FunctionTerm):
            named.append(("function", s.cost.name))
    named += [("variable", v.name) for v, _ in _quantified_variables(task.goal)]
    named += [("function", key[0]) for key in task.function_values]
    for kind, name in named:
        if not NAME.fullmatch(name) or (kind in ("predicate", "function") and name in KEYWORDS):
            raise ExportError(
                f"{kind} {name!r} has no PDDL name that reads back the same; "
                f"export the ground task instead, which renames"
            )


def lifted_pddl(task: Task) -> tuple[str, str]:
    for schema in task.schemas:
        if schema.binder is not None:
            raise ExportError(
                f"operator {schema.name} binds its parameters with code; "
                f"export the ground task instead"
            )
    _check_names(task)
    costs = any(s.cost != 1 for s in task.schemas)
    formulas = [s.precondition for s in task.schemas] + [task.goal]
    formulas += [e.condition for s in task.schemas for e in s.effects]
    effects = [e for s in task.schemas for e in s.effects]
    types = " ".join(
        f"{t} - {parent}" for t, parent in sorted(task.types.items()) if parent is not None
    )
    constants = _typed_objects({o: t for o, t in task.objects.items() if o in task.constants})
    lines = [
        f"(define (domain {task.domain_name})",
        "  " + _requirements(formulas, effects, costs),
        f"  (:types {types})",
    ]
    if constants:
        lines.append(f"  (:constants {constants})")
    lines.append("  (:predicates")
    for p in task.predicates.values():
        params = " ".join(f"{v} - {t}" for v, t in p.parameters)
        lines.append(f"    ({p.name}{' ' + params if params else ''})")
    lines.append("  )")
    # the functions of costs and of initial values (name -> arity), and total-cost for costs
    functions = {key[0]: len(key) - 1 for key in task.function_values}
    functions.update(
        (s.cost.name, len(s.cost.args)) for s in task.schemas if isinstance(s.cost, FunctionTerm)
    )
    declared = ["(total-cost)"] if costs else []
    declared += [
        "(" + " ".join([name, *(f"?a{i}" for i in range(arity))]) + ")"
        for name, arity in sorted(functions.items())
    ]
    if declared:
        lines.append(f"  (:functions {' '.join(declared)} - number)")
    for s in task.schemas:
        params = " ".join(f"{v} - {t}" for v, t in s.parameters)
        effect = " ".join(str(e) for e in s.effects)
        if costs:
            cost = s.cost if isinstance(s.cost, FunctionTerm) else pddl_number(s.cost)
            effect += f" (increase (total-cost) {cost})"
        lines += [
            f"  (:action {s.name}",
            f"    :parameters ({params})",
            f"    :precondition {s.precondition}",
            f"    :effect (and {effect}))",
        ]
    lines.append(")")
    init = [f"({' '.join(f)})" for f in sorted(task.init)]
    init += [f"(= ({' '.join(k)}) {pddl_number(v)})" for k, v in sorted(task.function_values.items())]
    if costs:
        init.append("(= (total-cost) 0)")
    objects = _typed_objects({o: t for o, t in task.objects.items() if o not in task.constants})
    problem = [
        f"(define (problem {task.name})",
        f"  (:domain {task.domain_name})",
        f"  (:objects {objects})",
        "  (:init",
        *("    " + i for i in init),
        "  )",
        f"  (:goal {task.goal})",
    ]
    if costs:
        problem.append("  (:metric minimize (total-cost))")
    problem.append(")")
    return "\n".join(lines) + "\n", "\n".join(problem) + "\n"


def _typed_objects(objects: dict[str, str]) -> str:
    by_type: dict[str, list[str]] = {}
    for obj, t in sorted(objects.items()):
        by_type.setdefault(t, []).append(obj)
    return " ".join(" ".join(objs) + f" - {t}" for t, objs in sorted(by_type.items()))


# ---------------------------------------------------------------- ground


def ground_pddl(task: GroundTask) -> tuple[str, str]:
    names = Names()
    facts = ["(" + " ".join(names(part) for part in fact) + ")" for fact in task.facts]
    predicates = {}
    for fact in task.facts:
        predicates[names(fact[0])] = len(fact) - 1
    objects = sorted({names(arg) for fact in task.facts for arg in fact[1:]})
    costs = not task.unit_cost
    action_names = Names()

    def literals(clause: Clause) -> list[str]:
        return [facts[i] for i in bits(clause.pos)] + [
            f"(not {facts[i]})" for i in bits(clause.neg)
        ]

    def conjunction(items: list[str]) -> str:
        return "(and " + " ".join(items) + ")"

    def formula(clauses: Sequence[Clause]) -> str:
        if len(clauses) == 1:
            return conjunction(literals(clauses[0]))
        return "(or " + " ".join(conjunction(literals(c)) for c in clauses) + ")"

    def effect_list(add: int, delete: int) -> list[str]:
        return [facts[i] for i in bits(add)] + [f"(not {facts[i]})" for i in bits(delete)]

    requirements = {":strips"}
    if any(c.neg for op in task.operators for c in op.clauses) or any(c.neg for c in task.goal):
        requirements.add(":negative-preconditions")
    if any(len(op.clauses) > 1 for op in task.operators) or len(task.goal) > 1:
        requirements.add(":disjunctive-preconditions")
    if any(op.conditional for op in task.operators):
        requirements.add(":conditional-effects")
    if costs:
        requirements.add(":action-costs")
    lines = [
        f"(define (domain {names(task.name)}-ground)",
        f"  (:requirements {' '.join(sorted(requirements))})",
    ]
    if objects:
        lines.append(f"  (:constants {' '.join(objects)})")
    lines.append(
        "  (:predicates "
        + " ".join(
            f"({p}{''.join(f' ?a{i}' for i in range(k))})" for p, k in sorted(predicates.items())
        )
        + ")"
    )
    if costs:
        lines.append("  (:functions (total-cost) - number)")
    for op in task.operators:
        effects = effect_list(op.add, op.delete)
        effects += [
            f"(when {conjunction(literals(e.condition))} "
            f"{conjunction(effect_list(e.add, e.delete))})"
            for e in op.conditional
        ]
        if costs:
            effects.append(f"(increase (total-cost) {pddl_number(op.cost)})")
        lines += [
            f"  ; {op.name}",
            f"  (:action {action_names(op.name.strip('()').replace(' ', '_'))}",
            "    :parameters ()",
            f"    :precondition {formula(op.clauses)}",
            f"    :effect {conjunction(effects)})",
        ]
    lines.append(")")
    init = [facts[i] for i in bits(task.init)]
    if costs:
        init.append("(= (total-cost) 0)")
    problem = [
        f"(define (problem {names(task.name)})",
        f"  (:domain {names(task.name)}-ground)",
        "  (:init",
        *("    " + i for i in init),
        "  )",
        f"  (:goal {formula(task.goal)})",
    ]
    if costs:
        problem.append("  (:metric minimize (total-cost))")
    problem.append(")")
    return "\n".join(lines) + "\n", "\n".join(problem) + "\n"
