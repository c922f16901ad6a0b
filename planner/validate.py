"""Plan validation: re-execute a plan and say which step failed and which precondition.

Against a lifted `Task` the validator evaluates the schemas' formulas directly on sets of facts
(quantifiers over the typed objects), independently of grounding and its normal forms; against a
`GroundTask` it executes the ground operators on bitsets. Either way the first failing step is
reported with the preconditions that did not hold, and a plan that ends outside the goal is
reported with the goal conditions that fail.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator, Mapping, Sequence

from planner.ground import Clause, GroundOperator, GroundTask, bits
from planner.limits import UNLIMITED, Limits
from planner.task import (
    And,
    Atom,
    Binding,
    Cost,
    Equals,
    Exists,
    Fact,
    Forall,
    Formula,
    FunctionTerm,
    Imply,
    Not,
    Or,
    Task,
    Term,
    Var,
    fact_str,
    substitute,
)
from planner.value import Record


class ValidationResult(Record):
    """`step` is the 1-based index of the failing step (None: all steps applied)."""

    __slots__ = ("valid", "message", "step", "operator", "failures", "cost")

    def __init__(
        self,
        valid: bool,
        message: str,
        step: int | None = None,
        operator: str | None = None,
        failures: list[str] | None = None,
        cost: float = 0,
    ) -> None:
        self.valid = valid
        self.message = message
        self.step = step
        self.operator = operator
        self.failures = [] if failures is None else failures
        self.cost = cost

    def __bool__(self) -> bool:
        return self.valid


def parse_step(text: str) -> tuple[str, tuple[str, ...]]:
    """`"(pick ball1 rooma left)"` to `("pick", ("ball1", "rooma", "left"))`."""
    words = text.strip().strip("()").lower().split()
    if not words:
        raise ValueError(f"empty plan step {text!r}")
    return words[0], tuple(words[1:])


def validate_plan(
    task: Task | GroundTask, plan: Sequence[str | GroundOperator], limits: Limits = UNLIMITED
) -> ValidationResult:
    """Re-execute `plan` on `task`; `limits` are checked at every step."""
    names = [step.name if isinstance(step, GroundOperator) else step for step in plan]
    if isinstance(task, GroundTask):
        return _validate_ground(task, names, limits)
    return _validate_lifted(task, names, limits)


# ---------------------------------------------------------------- ground


def _validate_ground(task: GroundTask, names: list[str], limits: Limits) -> ValidationResult:
    by_name = {op.name: op for op in task.operators}
    state = task.init
    cost: float = 0
    for step, name in enumerate(names, 1):
        limits.check()
        schema, args = parse_step(name)
        key = "(" + " ".join((schema, *args)) + ")"
        op = by_name.get(key)
        if op is None:
            return ValidationResult(
                False,
                f"step {step}: {name} is not an operator of the ground "
                f"task (unknown, or never applicable)",
                step,
                name,
            )
        if not op.applicable(state):
            failures = _clause_failures(task, op.clauses, state)
            return ValidationResult(
                False,
                f"step {step}: {name} is not applicable: " + "; ".join(failures),
                step,
                name,
                failures,
                cost,
            )
        state = op.apply(state)
        cost += op.cost
    if not task.goal_reached(state):
        failures = _clause_failures(task, task.goal, state)
        return ValidationResult(
            False,
            "the goal does not hold after the plan: " + "; ".join(failures),
            None,
            None,
            failures,
            cost,
        )
    return ValidationResult(True, f"valid plan of {len(names)} steps, cost {cost:g}", cost=cost)


def _clause_failures(task: GroundTask, clauses: Iterable[Clause], state: int) -> list[str]:
    """The failed literals of the clause that comes closest to holding."""
    best: list[str] | None = None
    for clause in clauses:
        failed = [f"{fact_str(task.facts[i])} does not hold" for i in bits(clause.pos & ~state)]
        failed += [
            f"(not {fact_str(task.facts[i])}) does not hold" for i in bits(clause.neg & state)
        ]
        if best is None or len(failed) < len(best):
            best = failed
    return best or ["no clause of the precondition can hold (it is false on the static facts)"]


# ---------------------------------------------------------------- lifted


class _Evaluator:
    def __init__(self, task: Task) -> None:
        self.task = task
        self._objects: dict[str, list[str]] = {}
        self._object_sets: dict[str, frozenset[str]] = {}

    def objects_of_type(self, type_name: str) -> list[str]:
        """The objects of a type, sorted (computed once per type: plans can be long)."""
        if type_name not in self._objects:
            self._objects[type_name] = self.task.objects_of_type(type_name)
            self._object_sets[type_name] = frozenset(self._objects[type_name])
        return self._objects[type_name]

    def is_of_type(self, value: str, type_name: str) -> bool:
        self.objects_of_type(type_name)
        return value in self._object_sets[type_name]

    def holds(self, formula: Formula, binding: Mapping[str, str], state: set[Fact]) -> bool:
        if isinstance(formula, Atom):
            return _ground(formula, binding) in state
        if isinstance(formula, Equals):
            return _term(formula.left, binding) == _term(formula.right, binding)
        if isinstance(formula, Not):
            return not self.holds(formula.body, binding, state)
        if isinstance(formula, And):
            return all(self.holds(p, binding, state) for p in formula.parts)
        if isinstance(formula, Or):
            return any(self.holds(p, binding, state) for p in formula.parts)
        if isinstance(formula, Imply):
            return not self.holds(formula.condition, binding, state) or self.holds(
                formula.consequence, binding, state
            )
        if isinstance(formula, Forall | Exists):
            test = all if isinstance(formula, Forall) else any
            return test(
                self.holds(formula.body, b, state)
                for b in self.bindings(formula.variables, binding)
            )
        raise TypeError(f"not a formula: {formula!r}")

    def bindings(
        self, variables: Sequence[tuple[Var, str]], binding: Mapping[str, str]
    ) -> Iterator[Mapping[str, str]]:
        if not variables:
            yield binding
            return
        (var, type_name), rest = variables[0], variables[1:]
        for obj in self.objects_of_type(type_name):
            yield from self.bindings(rest, {**binding, var.name: obj})


def _term(term: Term, binding: Mapping[str, str]) -> str:
    return binding[term.name] if isinstance(term, Var) else term


def _ground(atom: Atom, binding: Mapping[str, str]) -> Fact:
    return (atom.predicate, *(_term(t, binding) for t in atom.args))


def _show(formula: Formula, binding: Mapping[str, str]) -> str:
    """The formula with the binding's variables replaced by their values."""
    return str(substitute(formula, binding))


def _conjuncts(formula: Formula) -> Iterator[Formula]:
    if isinstance(formula, And):
        for part in formula.parts:
            yield from _conjuncts(part)
    else:
        yield formula


def _validate_lifted(task: Task, names: list[str], limits: Limits) -> ValidationResult:
    evaluator = _Evaluator(task)
    state = set(task.init)
    cost: float = 0
    allowed: dict[str, list[Binding]] = {}
    for step, text in enumerate(names, 1):
        limits.check()
        name, args = parse_step(text)
        try:
            schema = task.schema(name)
        except KeyError:
            return ValidationResult(False, f"step {step}: no operator called {name}", step, text)
        if len(args) != len(schema.parameters):
            return ValidationResult(
                False,
                f"step {step}: {name} takes {len(schema.parameters)} "
                f"parameters, {text} gives {len(args)}",
                step,
                text,
            )
        binding: dict[str, str] = {}
        for (var, type_name), value in zip(schema.parameters, args):
            if not evaluator.is_of_type(value, type_name):
                return ValidationResult(
                    False, f"step {step}: {value} is not an object of type {type_name}", step, text
                )
            binding[var.name] = value
        precondition = schema.precondition
        if schema.binder is not None:
            if name not in allowed:
                allowed[name] = [
                    b if isinstance(b, Binding) else Binding(dict(b))
                    for b in schema.binder(task, schema)
                ]
            matching = [
                b for b in allowed[name] if all(binding[k] == v for k, v in b.values.items())
            ]
            if not matching:
                return ValidationResult(
                    False, f"step {step}: the binder of {name} does not allow {text}", step, text
                )
            # A partial binding can match several solutions: the step is applicable when the
            # precondition of one of them holds; report against the first otherwise.
            candidates = [And((precondition, b.precondition)) for b in matching]
            precondition = next(
                (c for c in candidates if evaluator.holds(c, binding, state)), candidates[0]
            )
        failures = [
            _show(part, binding)
            for part in _conjuncts(precondition)
            if not evaluator.holds(part, binding, state)
        ]
        if failures:
            return ValidationResult(
                False,
                f"step {step}: {text} is not applicable: precondition "
                + "; ".join(failures)
                + " does not hold",
                step,
                text,
                failures,
                cost,
            )
        adds: set[Fact] = set()
        deletes: set[Fact] = set()
        for effect in schema.effects:
            for full in evaluator.bindings(effect.variables, binding):
                if evaluator.holds(effect.condition, full, state):
                    (deletes if effect.delete else adds).add(_ground(effect.atom, full))
        state -= deletes  # in place: a step costs its effects, not the size of the state
        state |= adds
        cost += _cost(task, schema.cost, binding)
    goal_failures = [
        _show(part, {}) for part in _conjuncts(task.goal) if not evaluator.holds(part, {}, state)
    ]
    if goal_failures:
        return ValidationResult(
            False,
            "the goal does not hold after the plan: " + "; ".join(goal_failures),
            None,
            None,
            goal_failures,
            cost,
        )
    return ValidationResult(True, f"valid plan of {len(names)} steps, cost {cost:g}", cost=cost)


def _cost(task: Task, cost: Cost, binding: Mapping[str, str]) -> float:
    if isinstance(cost, FunctionTerm):
        return task.function_values[(cost.name, *(_term(t, binding) for t in cost.args))]
    return cost
