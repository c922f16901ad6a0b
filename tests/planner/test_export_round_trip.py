"""What `--export-pddl` writes, the reader reads back as the task it was written from: random
lifted tasks (types, constants, quantifiers, equality, conditional and forall effects, integer,
decimal and function costs) and their ground tasks."""

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from planner.ground import bits
from planner.grounding import ground_task
from planner.pddl import parse_task_text
from planner.pddl_writer import ground_pddl, lifted_pddl
from planner.task import (
    TRUE,
    And,
    Atom,
    Effect,
    Equals,
    Exists,
    Forall,
    FunctionTerm,
    Imply,
    Not,
    Or,
    Predicate,
    Schema,
    Task,
    Var,
)

# numbers as the reader reads them: integers and decimals (written back exactly)
NUMBERS = st.one_of(
    st.integers(0, 2**53),
    st.sampled_from([0.5, 2.25, 0.1, 1e-05, 3.0, 123456.789, 0.30000000000000004]),
)


@st.composite
def lifted_tasks(draw):
    types = {"object": None}
    for i in range(draw(st.integers(0, 3))):
        types[f"t{i}"] = draw(st.sampled_from(sorted(types)))

    def is_a(type_name, ancestor):
        while type_name is not None:
            if type_name == ancestor:
                return True
            type_name = types[type_name]
        return False

    objects = {f"o{i}": draw(st.sampled_from(sorted(types))) for i in range(draw(st.integers(1, 4)))}
    constants = {o for o in objects if draw(st.booleans())}
    inhabited = sorted(t for t in types if any(is_a(ot, t) for ot in objects.values()))
    predicates = {}
    for i in range(draw(st.integers(1, 4))):
        arity = draw(st.integers(0, 2))
        parameters = tuple((Var(f"a{j}"), draw(st.sampled_from(inhabited))) for j in range(arity))
        predicates[f"p{i}"] = Predicate(f"p{i}", parameters)
    functions = {f"f{i}": draw(st.integers(0, 2)) for i in range(draw(st.integers(0, 2)))}
    function_values = {}
    for name, arity in functions.items():
        keys = [()]
        for _ in range(arity):
            keys = [k + (o,) for k in keys for o in sorted(objects)]
        function_values.update({(name, *k): draw(NUMBERS) for k in keys})
    fresh = iter(range(10**6))

    def term(scope, type_name):
        candidates = [Var(v) for v in scope] + sorted(o for o, t in objects.items() if is_a(t, type_name))
        return draw(st.sampled_from(candidates))

    def atom(scope):
        predicate = predicates[draw(st.sampled_from(sorted(predicates)))]
        return Atom(predicate.name, tuple(term(scope, t) for _, t in predicate.parameters))

    def formula(scope, depth):
        kind = draw(st.sampled_from(["atom", "atom", "=", "not", "and", "or", "imply", "exists",
                                     "forall"] if depth else ["atom", "="]))
        if kind == "atom":
            return atom(scope)
        if kind == "=":
            return Equals(term(scope, "object"), term(scope, "object"))
        if kind == "not":
            return Not(formula(scope, depth - 1))
        if kind in ("and", "or"):
            parts = tuple(formula(scope, depth - 1) for _ in range(draw(st.integers(0, 3))))
            return And(parts) if kind == "and" else Or(parts)
        if kind == "imply":
            return Imply(formula(scope, depth - 1), formula(scope, depth - 1))
        variable = (Var(f"q{next(fresh)}"), draw(st.sampled_from(sorted(types))))
        body = formula({**scope, variable[0].name: variable[1]}, depth - 1)
        return (Exists if kind == "exists" else Forall)((variable,), body)

    def cost(scope):
        kind = draw(st.sampled_from(["unit", "number"] + (["function"] if functions else [])))
        if kind == "unit":
            return 1
        if kind == "number":
            return draw(NUMBERS)
        name = draw(st.sampled_from(sorted(functions)))
        return FunctionTerm(name, tuple(term(scope, "object") for _ in range(functions[name])))

    schemas = []
    for i in range(draw(st.integers(1, 3))):
        parameters = tuple(
            (Var(f"x{j}"), draw(st.sampled_from(sorted(types)))) for j in range(draw(st.integers(0, 2)))
        )
        scope = {v.name: t for v, t in parameters}
        effects = []
        for _ in range(draw(st.integers(0, 3))):
            variables = ()
            if draw(st.booleans()):
                variables = ((Var(f"e{next(fresh)}"), draw(st.sampled_from(sorted(types)))),)
            inner = {**scope, **{v.name: t for v, t in variables}}
            condition = formula(inner, 1) if draw(st.booleans()) else TRUE
            effects.append(Effect(atom(inner), draw(st.booleans()), condition, variables))
        schemas.append(Schema(f"act{i}", parameters, formula(scope, 2), tuple(effects), cost(scope)))
    init = set()
    for predicate in predicates.values():
        facts = [(predicate.name,)]
        for _, t in predicate.parameters:
            facts = [f + (o,) for f in facts for o in sorted(objects) if is_a(objects[o], t)]
        init.update(f for f in facts if draw(st.booleans()))
    return Task("random", "random-domain", types, objects, predicates, schemas, init,
                formula({}, 2), function_values, constants)


def _lifted_view(task: Task) -> tuple:
    """What the reader is to read back: everything but the schemas' places."""
    schemas = [(s.name, s.parameters, s.precondition, s.effects, s.cost) for s in task.schemas]
    return (task.name, task.domain_name, task.types, task.objects, task.predicates, schemas,
            task.init, task.goal, task.function_values, task.constants)


SETTINGS = settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@SETTINGS
@given(lifted_tasks())
def test_a_lifted_task_reads_back_equal(task):
    assert _lifted_view(parse_task_text(*lifted_pddl(task))) == _lifted_view(task)


def _clause_facts(ground, clause) -> tuple[frozenset, frozenset]:
    return (frozenset(ground.facts[i] for i in bits(clause.pos)),
            frozenset(ground.facts[i] for i in bits(clause.neg)))


def _ground_view(ground) -> tuple:
    """A ground task by its facts: per operator its clauses, effects and cost; init; goal."""

    def facts(mask):
        return frozenset(ground.facts[i] for i in bits(mask))

    operators = [
        (
            tuple(_clause_facts(ground, c) for c in op.clauses),
            facts(op.add),
            facts(op.delete),
            tuple((_clause_facts(ground, e.condition), facts(e.add), facts(e.delete))
                  for e in op.conditional),
            op.cost,
        )
        for op in ground.operators
    ]
    return operators, facts(ground.init), tuple(_clause_facts(ground, c) for c in ground.goal)


def _read_back_view(task: Task) -> tuple:
    """The same view of the task the ground writer's PDDL reads as: one parameterless action
    per operator, preconditions and goal in DNF, a (when ...) per conditional effect."""

    def fact(a: Atom) -> tuple:
        return (a.predicate, *a.args)

    def clause(conjunction: And) -> tuple[frozenset, frozenset]:
        return (frozenset(fact(p) for p in conjunction.parts if isinstance(p, Atom)),
                frozenset(fact(p.body) for p in conjunction.parts if isinstance(p, Not)))

    def clauses(f) -> tuple:
        return tuple(clause(c) for c in f.parts) if isinstance(f, Or) else (clause(f),)

    operators = []
    for schema in task.schemas:
        plain = [e for e in schema.effects if e.condition == TRUE]
        conditional: dict = {}  # condition -> (adds, deletes), in the order written
        for e in schema.effects:
            if e.condition != TRUE:
                conditional.setdefault(e.condition, (set(), set()))[e.delete].add(fact(e.atom))
        operators.append((
            clauses(schema.precondition),
            frozenset(fact(e.atom) for e in plain if not e.delete),
            frozenset(fact(e.atom) for e in plain if e.delete),
            tuple((clause(c), frozenset(a), frozenset(d)) for c, (a, d) in conditional.items()),
            schema.cost,
        ))
    return operators, frozenset(task.init), clauses(task.goal)


@SETTINGS
@given(lifted_tasks())
def test_a_ground_task_reads_back_equal(task):
    ground = ground_task(task)
    assert _read_back_view(parse_task_text(*ground_pddl(ground))) == _ground_view(ground)
