"""Grounding: from a lifted `Task` to a `GroundTask`, once per problem.

1. Predicates that no effect mentions are static; their facts are decided at grounding time.
2. Each schema's parameters are bound by its binder (if any), then by joining the static atoms of
   its precondition against the static facts, then over the typed domains for what is left.
3. Preconditions, effect conditions and the goal are instantiated to ground formulas over
   fluent facts (quantifiers and `forall` effects expanded); costs are evaluated.
4. A relaxed reachability fixpoint (deletes and negative literals ignored) keeps only the
   operators and facts reachable from the initial state.
5. Literals on unreachable facts are decided, and only then are the formulas put in DNF, which
   keeps quantified conditions small.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator, Mapping, Sequence

from planner.ground import Clause, ConditionalEffect, GroundOperator, GroundTask
from planner.limits import UNLIMITED, Limits
from planner.normal_form import (
    GroundingError,
    Instantiator,
    conjoin,
    disjoin,
    dnf,
    ground_atom,
    ground_term,
)
from planner.task import (
    TRUE,
    And,
    Atom,
    Binder,
    Binding,
    Equals,
    Fact,
    Formula,
    FunctionTerm,
    Schema,
    Task,
    Var,
    fact_str,
)

TYPE_CHECKING = False  # (not typing's: the planner's start-up does without importing typing)
if TYPE_CHECKING:
    from planner.normal_form import GroundFormula

DNF_LIMIT = 4096


class _Candidate:
    """An operator before reachability: a ground NNF precondition (planner.normal_form) and
    literal effects (fact, is a delete, ground condition)."""

    __slots__ = ("schema", "args", "cost", "precondition", "effects")

    def __init__(self, schema: str, args: tuple[str, ...], cost: float, precondition: GroundFormula,
                 effects: list[tuple[Fact, bool, GroundFormula]]) -> None:
        self.schema = schema
        self.args = args
        self.cost = cost
        self.precondition = precondition
        self.effects = effects

    @property
    def name(self) -> str:
        return "(" + " ".join((self.schema, *self.args)) + ")"


def fluent_predicates(task: Task) -> set[str]:
    return {effect.atom.predicate for schema in task.schemas for effect in schema.effects}


def ground_task(task: Task, dnf_limit: int = DNF_LIMIT, limits: Limits = UNLIMITED) -> GroundTask:
    """Ground `task`; raises `GroundingError` for what cannot be grounded, `LimitExceeded`
    when `limits` are passed (checked for every binding, candidate operator and clause)."""
    fluents = fluent_predicates(task)
    static_facts = {f for f in task.init if f[0] not in fluents}
    inst = Instantiator(task, lambda p: p not in fluents, static_facts, limits)
    join = _StaticJoin(static_facts, limits)
    candidates: list[_Candidate] = []
    for schema in task.schemas:
        candidates.extend(_ground_schema(task, schema, inst, join))
    init = {f for f in task.init if f[0] in fluents}
    goal = inst.ground(task.goal, {}, "goal")
    ground = _build(task, candidates, init, goal, frozenset(static_facts), dnf_limit, limits)
    if goal is False:
        ground.unsolvable_reason = _why_static_goal_fails(task, inst)
    return ground


def _why_static_goal_fails(task: Task, inst: Instantiator) -> str:
    """Name the goal conditions that fail on the static facts alone."""
    failing = [part for part in _conjuncts(task.goal) if inst.ground(part, {}, "goal") is False]
    atoms = [p for p in failing if isinstance(p, Atom)]
    if atoms and len(atoms) == len(failing):
        return "no operator adds " + ", ".join(str(a) for a in atoms)
    shown = ", ".join(str(p) for p in failing) or str(task.goal)
    return f"the goal is false in every state: {shown} fails on the static facts alone"


# ---------------------------------------------------------------- parameter bindings


def _ground_schema(
    task: Task, schema: Schema, inst: Instantiator, join: _StaticJoin
) -> Iterator[_Candidate]:
    join_atoms = [
        part
        for part in _conjuncts(schema.precondition)
        if isinstance(part, Atom) and inst.is_static(part.predicate)
    ]
    equalities = [part for part in _conjuncts(schema.precondition) if isinstance(part, Equals)]
    seeds = _binder_bindings(task, schema, schema.binder, inst) if schema.binder else [Binding({})]
    seen: set[tuple[str, ...]] = set()
    names = [v.name for v, _ in schema.parameters]
    for seed in seeds:
        precondition = (
            schema.precondition
            if seed.precondition == TRUE
            else And((schema.precondition, seed.precondition))
        )
        for binding in join.extend(seed.values, join_atoms, equalities, schema, inst):
            for full in inst.bindings(
                [(v, t) for v, t in schema.parameters if v.name not in binding], binding
            ):
                args = tuple(full[name] for name in names)
                if args in seen:
                    continue
                seen.add(args)
                candidate = _ground_operator(task, schema, precondition, full, args, inst)
                if candidate is not None:
                    yield candidate


def _binder_bindings(task: Task, schema: Schema, binder: Binder, inst: Instantiator) -> Iterator[Binding]:
    """The bindings `binder` (the schema's) gives that fit the parameters' types."""
    parameter_types = {v.name: t for v, t in schema.parameters}
    for solution in binder(task, schema):
        if not isinstance(solution, Binding):
            solution = Binding(dict(solution))
        binding = solution.values
        for name, value in binding.items():
            if name not in parameter_types:
                raise GroundingError(
                    f"operator {schema.name}: the binder bound {name}, which is not a parameter"
                )
            if value not in task.objects:
                raise GroundingError(
                    f"operator {schema.name}: the binder bound {name} to "
                    f"{value}, which is not an object of the task"
                )
        # A binding that does not fit the parameters' types is no instance of the schema.
        if all(inst.in_domain(value, parameter_types[name]) for name, value in binding.items()):
            yield solution


def _conjuncts(formula: Formula) -> Iterator[Formula]:
    if isinstance(formula, And):
        for part in formula.parts:
            yield from _conjuncts(part)
    else:
        yield formula


class _StaticJoin:
    """Extends bindings by matching static precondition atoms against the static facts."""

    def __init__(self, static_facts: set[Fact], limits: Limits) -> None:
        self.limits = limits
        self._by_predicate: dict[str, list[Fact]] = {}
        for fact in sorted(static_facts):
            self._by_predicate.setdefault(fact[0], []).append(fact)
        self._index: dict[tuple[str, tuple[int, ...]], dict[tuple[str, ...], list[Fact]]] = {}

    def _matches(self, predicate: str, bound: tuple[int, ...], values: tuple[str, ...]) -> list[Fact]:
        key = (predicate, bound)
        if key not in self._index:
            table: dict[tuple[str, ...], list[Fact]] = {}
            for fact in self._by_predicate.get(predicate, ()):
                table.setdefault(tuple(fact[1 + i] for i in bound), []).append(fact)
            self._index[key] = table
        return self._index[key].get(values, [])

    def extend(
        self,
        seed: Mapping[str, str],
        atoms: list[Atom],
        equalities: list[Equals],
        schema: Schema,
        inst: Instantiator,
    ) -> Iterator[dict[str, str]]:
        types = {v.name: t for v, t in schema.parameters}

        def fits(binding: Mapping[str, str]) -> bool:
            for eq in equalities:
                left = binding.get(eq.left.name, None) if isinstance(eq.left, Var) else eq.left
                right = binding.get(eq.right.name, None) if isinstance(eq.right, Var) else eq.right
                if left is not None and right is not None and left != right:
                    return False
            return True

        def walk(binding: dict[str, str], remaining: list[Atom]) -> Iterator[dict[str, str]]:
            if not remaining:
                yield binding
                return
            # Join the atom with the most bound arguments first: fewest matches.
            atom = max(
                remaining,
                key=lambda a: sum(1 for t in a.args if not isinstance(t, Var) or t.name in binding),
            )
            rest = [a for a in remaining if a is not atom]
            bound = tuple(
                i for i, t in enumerate(atom.args) if not isinstance(t, Var) or t.name in binding
            )
            values = tuple(
                binding[t.name] if isinstance(t, Var) else t for t in (atom.args[i] for i in bound)
            )
            for fact in self._matches(atom.predicate, bound, values):
                self.limits.check()
                extended = dict(binding)
                ok = True
                for term, value in zip(atom.args, fact[1:]):
                    if isinstance(term, Var):
                        previous = extended.setdefault(term.name, value)
                        if previous != value or not inst.in_domain(value, types[term.name]):
                            ok = False
                            break
                if ok and fits(extended):
                    yield from walk(extended, rest)

        if fits(seed):
            yield from walk(
                dict(seed),
                [
                    a
                    for a in atoms
                    if all(not isinstance(t, Var) or t.name in types for t in a.args)
                ],
            )


# ---------------------------------------------------------------- one operator


def _ground_operator(
    task: Task,
    schema: Schema,
    precondition: Formula,
    binding: dict[str, str],
    args: tuple[str, ...],
    inst: Instantiator,
) -> _Candidate | None:
    name = "(" + " ".join((schema.name, *args)) + ")"
    pre = inst.ground(precondition, binding, name)
    if pre is False:
        return None
    effects: list[tuple[Fact, bool, GroundFormula]] = []
    for effect in schema.effects:
        for full in inst.bindings(effect.variables, binding):
            condition = inst.ground(effect.condition, full, name)
            if condition is not False:
                effects.append((ground_atom(effect.atom, full, name), effect.delete, condition))
    return _Candidate(schema.name, args, _cost(task, schema, binding, name), pre, effects)


def _cost(task: Task, schema: Schema, binding: dict[str, str], where: str) -> float:
    cost: float | FunctionTerm = schema.cost
    if isinstance(cost, FunctionTerm):
        key = (cost.name, *(ground_term(t, binding, where) for t in cost.args))
        if key not in task.function_values:
            raise GroundingError(
                f"{where}: the cost {fact_str(key)} has no value in the initial state"
            )
        cost = task.function_values[key]
    if cost < 0:
        raise GroundingError(f"{where}: negative cost {cost}")
    return int(cost) if float(cost).is_integer() else float(cost)


# ---------------------------------------------------------------- reachability


def _build(
    task: Task,
    candidates: list[_Candidate],
    init: set[Fact],
    goal: GroundFormula,
    static_facts: frozenset[Fact],
    dnf_limit: int,
    limits: Limits,
) -> GroundTask:
    """Keep what is relaxed-reachable, decide literals on unreachable facts, build masks."""
    reached, fired = _relaxed_reachable(candidates, init, limits)
    facts = sorted(reached)
    index = {fact: i for i, fact in enumerate(facts)}

    def mask(literals: Iterable[Fact]) -> int:
        m = 0
        for fact in literals:
            m |= 1 << index[fact]
        return m

    def clauses_of(formula: GroundFormula, where: str) -> tuple[Clause, ...]:
        return tuple(
            Clause(mask(pos), mask(neg))
            for pos, neg in dnf(restrict(formula, reached), dnf_limit, where, limits)
        )

    operators = []
    for c in (c for c, on in zip(candidates, fired) if on):
        limits.check()
        clauses = clauses_of(c.precondition, c.name)
        add: set[Fact] = set()
        delete: set[Fact] = set()
        conditional: list[ConditionalEffect] = []
        for fact, is_delete, condition in c.effects:
            if fact not in reached:
                continue  # deleting a fact that never holds changes nothing
            for effect_clause in clauses_of(condition, c.name):
                if not effect_clause.pos and not effect_clause.neg:
                    (delete if is_delete else add).add(fact)
                    break
                bit = 1 << index[fact]
                conditional.append(
                    ConditionalEffect(
                        effect_clause, 0 if is_delete else bit, bit if is_delete else 0
                    )
                )
        operators.append(
            GroundOperator(
                c.name,
                c.schema,
                c.args,
                c.cost,
                clauses,
                mask(add),
                mask(delete),
                tuple(_merge(conditional)),
            )
        )
    goal_clauses = clauses_of(goal, "goal")
    reason = None
    if not goal_clauses and goal is not False:
        reason = _why_unreachable(candidates, reached, goal, limits)
    return GroundTask(
        task.name,
        facts,
        operators,
        mask(init),
        goal_clauses,
        index,
        static_facts=static_facts,
        unsolvable_reason=reason,
    )


def _merge(effects: list[ConditionalEffect]) -> list[ConditionalEffect]:
    """One conditional effect per distinct condition, in first-seen order."""
    merged: dict[Clause, ConditionalEffect] = {}
    for e in effects:
        old = merged.get(e.condition)
        merged[e.condition] = (
            e
            if old is None
            else ConditionalEffect(e.condition, old.add | e.add, old.delete | e.delete)
        )
    return list(merged.values())


def relaxed_holds(formula: GroundFormula, reached: set[Fact]) -> bool:
    """Whether `formula` can hold once the facts in `reached` can: negative literals count as
    true (the delete relaxation)."""
    if formula is True or formula is False:
        return formula
    if formula[0] == "lit":
        return not formula[2] or formula[1] in reached
    if formula[0] == "and":
        return all(relaxed_holds(p, reached) for p in formula[1])
    return any(relaxed_holds(p, reached) for p in formula[1])


def restrict(formula: GroundFormula, reached: set[Fact]) -> GroundFormula:
    """`formula` with literals on facts outside `reached` decided (those facts never hold)."""
    if formula is True or formula is False:
        return formula
    if formula[0] == "lit":
        return formula if formula[1] in reached else not formula[2]
    parts = [restrict(p, reached) for p in formula[1]]
    return conjoin(parts) if formula[0] == "and" else disjoin(parts)


def _positive_facts(formula: GroundFormula, out: set[Fact]) -> set[Fact]:
    if formula is True or formula is False:
        return out
    if formula[0] == "lit":
        if formula[2]:
            out.add(formula[1])
    else:
        for part in formula[1]:
            _positive_facts(part, out)
    return out


def _relaxed_reachable(
    candidates: list[_Candidate], init: set[Fact], limits: Limits
) -> tuple[set[Fact], list[bool]]:
    """Facts and operators reachable when deletes and negative literals are ignored.

    Semi-naive: a precondition or effect condition is re-evaluated only when a fact it mentions
    positively has just been reached.
    """
    reached = set(init)
    fired = [False] * len(candidates)
    done_effects: set[tuple[int, int]] = set()
    watchers: dict[Fact, list[tuple[int, int]]] = {}
    for i, c in enumerate(candidates):
        limits.check()
        for fact in _positive_facts(c.precondition, set()):
            watchers.setdefault(fact, []).append((i, -1))
        for j, (_, is_delete, condition) in enumerate(c.effects):
            if not is_delete:
                for fact in _positive_facts(condition, set()):
                    watchers.setdefault(fact, []).append((i, j))
    agenda = {(i, -1) for i in range(len(candidates))}
    while agenda:
        new_facts: set[Fact] = set()
        for i, j in sorted(agenda):
            limits.check()
            c = candidates[i]
            effects: Sequence[int]
            if j < 0:
                if fired[i] or not relaxed_holds(c.precondition, reached):
                    continue
                fired[i] = True
                effects = range(len(c.effects))
            elif fired[i] and (i, j) not in done_effects:
                effects = (j,)
            else:
                continue
            for k in effects:
                fact, is_delete, condition = c.effects[k]
                if is_delete or (i, k) in done_effects:
                    continue
                if relaxed_holds(condition, reached):
                    done_effects.add((i, k))
                    if fact not in reached:
                        new_facts.add(fact)
        reached |= new_facts
        agenda = {w for fact in new_facts for w in watchers.get(fact, ())}
    return reached, fired


def _why_unreachable(candidates: list[_Candidate], reached: set[Fact], goal: GroundFormula, limits: Limits) -> str:
    added = {fact for c in candidates for fact, is_delete, _ in c.effects if not is_delete}
    clauses = dnf(goal, DNF_LIMIT, "goal", limits)
    if not clauses:
        return "the goal contradicts itself: it can hold in no state"
    pos, _ = min(clauses, key=lambda clause: (len(clause[0] - reached), sorted(clause[0])))
    lost = sorted(pos - reached)
    never = [f for f in lost if f not in added]
    if never:
        return "no operator adds " + ", ".join(fact_str(f) for f in never)
    return "not reachable from the initial state even ignoring deletes: " + ", ".join(
        fact_str(f) for f in lost
    )
