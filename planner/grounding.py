"""Grounding: from a lifted `Task` to a `GroundTask`, once per problem.

1. Predicates that no effect mentions are static; their facts are decided at grounding time.
2. Each schema's parameters are bound by its binder (if any), then by joining the static atoms of
   its precondition against the static facts, then over the typed domains for what is left.
3. Preconditions, effect conditions and the goal become ground DNF over fluent facts; `forall`
   effects are expanded; costs are evaluated.
4. A relaxed reachability fixpoint (deletes and negative literals ignored) keeps only the
   operators and facts reachable from the initial state.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

from planner.ground import Clause, ConditionalEffect, GroundOperator, GroundTask
from planner.normal_form import GroundingError, Instantiator, dnf, ground_atom, ground_term
from planner.task import And, Atom, Equals, Fact, FunctionTerm, Schema, Task, Var, fact_str

DNF_LIMIT = 4096


@dataclass(slots=True)
class _Candidate:
    """An operator before reachability: literal sets instead of masks."""

    schema: str
    args: tuple[str, ...]
    cost: float
    clauses: list[tuple[frozenset, frozenset]]
    add: set
    delete: set
    conditional: list[tuple[frozenset, frozenset, frozenset, frozenset]]  # pos, neg, add, del


def fluent_predicates(task: Task) -> set[str]:
    return {effect.atom.predicate for schema in task.schemas for effect in schema.effects}


def ground_task(task: Task, dnf_limit: int = DNF_LIMIT) -> GroundTask:
    """Ground `task`; raises `GroundingError` for what cannot be grounded."""
    fluents = fluent_predicates(task)
    static_facts = {f for f in task.init if f[0] not in fluents}
    inst = Instantiator(task, lambda p: p not in fluents, static_facts)
    candidates: list[_Candidate] = []
    for schema in task.schemas:
        candidates.extend(_ground_schema(task, schema, inst, static_facts, dnf_limit))
    goal_clauses = dnf(inst.ground(task.goal, {}, "goal"), dnf_limit, "goal")
    init = {f for f in task.init if f[0] in fluents}
    ground = _prune(task, candidates, init, goal_clauses, frozenset(static_facts))
    if not goal_clauses:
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


def _ground_schema(task: Task, schema: Schema, inst: Instantiator, static_facts: set,
                   dnf_limit: int):
    where = f"operator {schema.name}"
    join_atoms = [part for part in _conjuncts(schema.precondition)
                  if isinstance(part, Atom) and inst.is_static(part.predicate)]
    equalities = [part for part in _conjuncts(schema.precondition) if isinstance(part, Equals)]
    seeds = _binder_bindings(task, schema, inst) if schema.binder else [{}]
    join = _StaticJoin(static_facts)
    seen = set()
    names = [v.name for v, _ in schema.parameters]
    for seed in seeds:
        for binding in join.extend(seed, join_atoms, equalities, schema, inst):
            for full in inst.bindings([(v, t) for v, t in schema.parameters if v.name not in binding],
                                      binding):
                args = tuple(full[name] for name in names)
                if args in seen:
                    continue
                seen.add(args)
                candidate = _ground_operator(task, schema, full, args, inst, dnf_limit)
                if candidate is not None:
                    yield candidate


def _binder_bindings(task: Task, schema: Schema, inst: Instantiator):
    parameter_types = {v.name: t for v, t in schema.parameters}
    for binding in schema.binder(task, schema):
        binding = dict(binding)
        for name, value in binding.items():
            if name not in parameter_types:
                raise GroundingError(f"operator {schema.name}: the binder bound {name}, "
                                     f"which is not a parameter")
            if value not in task.objects:
                raise GroundingError(f"operator {schema.name}: the binder bound {name} to "
                                     f"{value}, which is not an object of the task")
        # A binding that does not fit the parameters' types is no instance of the schema.
        if all(value in inst.domain(parameter_types[name]) for name, value in binding.items()):
            yield binding


def _conjuncts(formula):
    if isinstance(formula, And):
        for part in formula.parts:
            yield from _conjuncts(part)
    else:
        yield formula


class _StaticJoin:
    """Extends bindings by matching static precondition atoms against the static facts."""

    def __init__(self, static_facts: set) -> None:
        self._by_predicate: dict[str, list[Fact]] = {}
        for fact in sorted(static_facts):
            self._by_predicate.setdefault(fact[0], []).append(fact)
        self._index: dict[tuple, dict[tuple, list[Fact]]] = {}

    def _matches(self, predicate: str, bound: tuple[int, ...], values: tuple) -> list[Fact]:
        key = (predicate, bound)
        if key not in self._index:
            table: dict[tuple, list[Fact]] = {}
            for fact in self._by_predicate.get(predicate, ()):
                table.setdefault(tuple(fact[1 + i] for i in bound), []).append(fact)
            self._index[key] = table
        return self._index[key].get(values, [])

    def extend(self, seed: Mapping[str, str], atoms: list[Atom], equalities: list[Equals],
               schema: Schema, inst: Instantiator):
        types = {v.name: t for v, t in schema.parameters}
        domains = {name: set(inst.domain(t)) for name, t in types.items()}

        def fits(binding) -> bool:
            for eq in equalities:
                left = binding.get(eq.left.name, None) if isinstance(eq.left, Var) else eq.left
                right = binding.get(eq.right.name, None) if isinstance(eq.right, Var) else eq.right
                if left is not None and right is not None and left != right:
                    return False
            return True

        def walk(binding, remaining):
            if not remaining:
                yield binding
                return
            # Join the atom with the most bound arguments first: fewest matches.
            atom = max(remaining, key=lambda a: sum(
                1 for t in a.args if not isinstance(t, Var) or t.name in binding))
            rest = [a for a in remaining if a is not atom]
            bound = tuple(i for i, t in enumerate(atom.args)
                          if not isinstance(t, Var) or t.name in binding)
            values = tuple(binding[t.name] if isinstance(t, Var) else t
                           for t in (atom.args[i] for i in bound))
            for fact in self._matches(atom.predicate, bound, values):
                extended = dict(binding)
                ok = True
                for term, value in zip(atom.args, fact[1:]):
                    if isinstance(term, Var):
                        previous = extended.setdefault(term.name, value)
                        if previous != value or (term.name in domains
                                                 and value not in domains[term.name]):
                            ok = False
                            break
                if ok and fits(extended):
                    yield from walk(extended, rest)

        if fits(seed):
            yield from walk(dict(seed), [a for a in atoms if all(
                not isinstance(t, Var) or t.name in types for t in a.args)])


# ---------------------------------------------------------------- one operator


def _ground_operator(task: Task, schema: Schema, binding: dict, args: tuple, inst: Instantiator,
                     dnf_limit: int) -> _Candidate | None:
    name = "(" + " ".join((schema.name, *args)) + ")"
    clauses = dnf(inst.ground(schema.precondition, binding, name), dnf_limit, name)
    if not clauses:
        return None
    add, delete, conditional = set(), set(), []
    for effect in schema.effects:
        for full in inst.bindings(effect.variables, binding):
            fact = ground_atom(effect.atom, full, name)
            condition = dnf(inst.ground(effect.condition, full, name), dnf_limit, name)
            for pos, neg in condition:
                if not pos and not neg:
                    (delete if effect.delete else add).add(fact)
                    break
            else:
                for pos, neg in condition:
                    conditional.append((pos, neg, frozenset() if effect.delete else frozenset([fact]),
                                        frozenset([fact]) if effect.delete else frozenset()))
    return _Candidate(schema.name, args, _cost(task, schema, binding, name), clauses, add, delete,
                      conditional)


def _cost(task: Task, schema: Schema, binding: dict, where: str) -> float:
    cost = schema.cost
    if isinstance(cost, FunctionTerm):
        key = (cost.name, *(ground_term(t, binding, where) for t in cost.args))
        if key not in task.function_values:
            raise GroundingError(f"{where}: the cost {fact_str(key)} has no value in the "
                                 f"initial state")
        cost = task.function_values[key]
    if cost < 0:
        raise GroundingError(f"{where}: negative cost {cost}")
    return int(cost) if float(cost).is_integer() else float(cost)


# ---------------------------------------------------------------- reachability


def _prune(task: Task, candidates: list[_Candidate], init: set, goal_clauses,
           static_facts: frozenset) -> GroundTask:
    reached = _relaxed_reachable(candidates, init)
    facts = sorted(reached)
    index = {fact: i for i, fact in enumerate(facts)}

    def mask(literals) -> int:
        m = 0
        for fact in literals:
            if fact in index:
                m |= 1 << index[fact]
        return m

    def clauses_of(pairs):
        return tuple(Clause(mask(pos), mask(neg)) for pos, neg in pairs if pos <= reached)

    operators = []
    for c in candidates:
        clauses = clauses_of(c.clauses)
        if not clauses:
            continue
        conditional = tuple(ConditionalEffect(Clause(mask(pos), mask(neg)), mask(a), mask(d))
                            for pos, neg, a, d in c.conditional if pos <= reached)
        operators.append(GroundOperator(
            name="(" + " ".join((c.schema, *c.args)) + ")", schema=c.schema, args=c.args,
            cost=c.cost, clauses=clauses, add=mask(c.add), delete=mask(c.delete),
            conditional=conditional))
    goal = clauses_of(goal_clauses)
    reason = None if goal or not goal_clauses else _why_unreachable(candidates, reached,
                                                                   goal_clauses)
    return GroundTask(task.name, facts, operators, mask(init), goal, index,
                      static_facts=static_facts, unsolvable_reason=reason)


def _relaxed_reachable(candidates: list[_Candidate], init: set) -> set:
    """Facts reachable when deletes and negative literals are ignored (counter propagation).

    Nodes are facts and one node per candidate operator; a rule fires its heads once all of
    its body nodes are reached.
    """
    rules: list[tuple[list, list]] = []
    for i, c in enumerate(candidates):
        op_node = ("#op", i)
        for pos, _ in c.clauses:
            rules.append((list(pos), [op_node]))
        rules.append(([op_node], list(c.add)))
        for pos, _, add, _ in c.conditional:
            rules.append(([op_node, *pos], list(add)))
    waiting: dict = {}
    missing = []
    for r, (body, _) in enumerate(rules):
        missing.append(len(body))
        for node in body:
            waiting.setdefault(node, []).append(r)
    reached = set()
    queue = list(init)
    queue.extend(node for r, (body, heads) in enumerate(rules) if not body for node in heads)
    while queue:
        node = queue.pop()
        if node in reached:
            continue
        reached.add(node)
        for r in waiting.get(node, ()):
            missing[r] -= 1
            if missing[r] == 0:
                queue.extend(rules[r][1])
    return {node for node in reached if node[0] != "#op"}


def _why_unreachable(candidates: list[_Candidate], reached: set, goal_clauses) -> str:
    added = set()
    for c in candidates:
        added |= c.add
        for _, _, add, _ in c.conditional:
            added |= add
    pos, _ = min(goal_clauses, key=lambda clause: len(clause[0] - reached))
    lost = sorted(pos - reached)
    never = [f for f in lost if f not in added]
    if never:
        return "no operator adds " + ", ".join(fact_str(f) for f in never)
    return ("not reachable from the initial state even ignoring deletes: "
            + ", ".join(fact_str(f) for f in lost))
