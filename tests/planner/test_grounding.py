"""Grounding: static facts, reachability, ADL compilation, and the binder API that the frame
front-end uses (Info bindings with per-instance preconditions, pools of new objects)."""

import pytest

from planner.ground import bits
from planner.grounding import ground_task
from planner.normal_form import GroundingError
from planner.pddl import parse_task
from planner.pddl_writer import export_pddl
from planner.search import solve
from planner.task import (
    And,
    Atom,
    Binding,
    Effect,
    Equals,
    Exists,
    Forall,
    Imply,
    Not,
    Or,
    Predicate,
    Schema,
    Task,
    Var,
)
from planner.validate import validate_plan
from tests.planner.helpers import load


def test_static_predicates_are_decided_at_grounding_time():
    task, ground = load("logistics", "p02.pddl")
    assert not any(f[0] == "in-city" for f in ground.facts)
    assert ("in-city", "pos1", "cit1") in ground.static_facts
    # drive-truck only between places of one city: 2 trucks x 2 cities x 2 x 2 places
    assert sum(op.schema == "drive-truck" for op in ground.operators) == 8


def test_reachability_prunes_operators_and_facts():
    _, ground = load("depot", "p01.pddl")
    # hoists never move: no (at hoist0 distributor0) fact, no lift by hoist0 at distributor0
    assert ("at", "hoist0", "distributor0") not in ground.fact_index
    assert not any(
        op.args[0] == "hoist0" and op.args[3] == "distributor0"
        for op in ground.operators
        if op.schema == "lift"
    )


def test_negative_preconditions_are_masks():
    _, ground = load("briefcase", "p01.pddl")
    put_in = ground.operator("(put-in dict home)")
    (clause,) = put_in.clauses
    assert [ground.facts[i] for i in bits(clause.neg)] == [("in", "dict")]


def test_forall_when_effects_become_ground_conditional_effects():
    _, ground = load("briefcase", "p01.pddl")
    move = ground.operator("(move home office)")
    assert len(move.conditional) == 3  # one per portable: (when (in ?x) add and delete)
    assert all(
        bin(e.add).count("1") == 1 and bin(e.delete).count("1") == 1 for e in move.conditional
    )
    assert not ground.operator("(move home office)").applicable(ground.state_of([]))
    with pytest.raises(KeyError):
        ground.operator("(move home home)")  # (not (= ?m ?l)) is decided while grounding


def test_disjunctive_preconditions_give_several_clauses():
    _, ground = load("assembly", "p01.pddl")
    remove = ground.operator("(remove gimcrack widget)")
    assert len(remove.clauses) == 1  # gimcrack is only transient: the other disjunct is static
    assemble = ground.operator("(assemble bolt widget)")
    assert assemble.clauses[0].pos  # requires (committed drill widget), (available bolt)


def test_dnf_limit_is_a_clear_error():
    # (and (or p1 q1) ... (or p5 q5)) has 32 clauses in DNF
    names = [f"{c}{i}" for i in range(5) for c in "pq"]
    pre = And(tuple(Or((Atom(f"p{i}"), Atom(f"q{i}"))) for i in range(5)))
    task = Task(
        "t",
        "d",
        predicates={n: Predicate(n) for n in names},
        schemas=[_schema("op", [], pre, [Effect(Atom(n), True) for n in names])],
        init={(n,) for n in names},
        goal=Atom("p0"),
    )
    assert len(ground_task(task).operators[0].clauses) == 32
    with pytest.raises(
        GroundingError,
        match=r"\(op\): the disjunctive normal form has more "
        r"than 20 clauses",
    ):
        ground_task(task, dnf_limit=20)


def _schema(name, params, pre, effects, binder=None, cost=1):
    return Schema(name, tuple((Var(p), t) for p, t in params), pre, tuple(effects), cost, binder)


def test_unbound_effect_variable_is_a_grounding_error():
    task = Task(
        "t",
        "d",
        predicates={"p": Predicate("p", ((Var("x"), "object"),))},
        objects={"a": "object"},
        schemas=[_schema("op", [("x", "object")], And(()), [Effect(Atom("p", (Var("z"),)))])],
    )
    with pytest.raises(GroundingError, match=r"\(op a\): variable \?z is not bound"):
        ground_task(task)


def test_binder_unknown_object_is_a_grounding_error():
    def binder(task, schema):
        yield {"x": "nowhere"}

    task = Task(
        "t",
        "d",
        predicates={"p": Predicate("p", ((Var("x"), "object"),))},
        objects={"a": "object"},
        schemas=[
            _schema("op", [("x", "object")], And(()), [Effect(Atom("p", (Var("x"),)))], binder)
        ],
    )
    with pytest.raises(GroundingError, match="bound x to nowhere, which is not an object"):
        ground_task(task)


# ---------------------------------------------------------------- a Figure 6 operator, by hand

OBJECT_TYPE = {"o1": "spacer_peg", "o2": "spacer_peg", "o3": "cross_bar", "o4": "spacer_peg"}
PART_TOOL = {"spacer_peg": "gp2", "cross_bar": "gp2"}
MATE = {
    "peg1": ("spacer_peg", []),
    "peg2": ("spacer_peg", []),
    "cb1": ("cross_bar", ["peg1", "peg2"]),
}
CONTACTS = {"peg1": ["cb1"], "peg2": ["cb1"], "cb1": ["peg1", "peg2"]}


def A(predicate, *args):
    return Atom(predicate, tuple(Var(a[1:]) if a.startswith("?") else a for a in args))


def assemble_binder(task, schema):
    """Solves the Info list of Figure 6 against the static knowledge above, and turns the
    `all(...)` Keep conditions into this instance's precondition."""
    for obj, part in sorted(OBJECT_TYPE.items()):
        for comp, (mate_part, prec) in sorted(MATE.items()):
            if mate_part != part:
                continue
            after = [A("assembled", c, "cranfield", "fix1") for c in prec]
            neighbours = [
                Forall(
                    ((Var("x"), "object"),),
                    Imply(
                        And((A("assembled", c, "cranfield", "fix1"), A("represented_by", c, "?x"))),
                        Not(A("defective", "?x")),
                    ),
                )
                for c in CONTACTS[comp]
            ]
            yield Binding(
                {
                    "r": "sony",
                    "t": PART_TOOL[part],
                    "obj": obj,
                    "comp": comp,
                    "part": part,
                    "prod": "cranfield",
                    "fix": "fix1",
                },
                And(tuple(after + neighbours)),
            )


def figure6_task(defective=("o2",)) -> Task:
    params = [
        ("r", "object"),
        ("t", "object"),
        ("obj", "object"),
        ("comp", "object"),
        ("part", "object"),
        ("prod", "object"),
        ("fix", "object"),
    ]
    keep = [
        A("current_tool", "?r", "?t"),
        Not(A("assembled", "?comp", "?prod", "?fix")),
        A("fixture_with_product", "?fix", "?prod"),
        Not(A("robot_arm_breakdown", "?r")),
        Not(A("tool_breakdown", "?t")),
        Not(A("defective", "?obj")),
    ]
    delete = [A("object_in_robot", "?obj", "?r")]
    add = [
        A("assembled", "?comp", "?prod", "?fix"),
        A("represented_by", "?comp", "?obj"),
        A("robot_free", "?r"),
    ]
    assemble = _schema(
        "assemble_component",
        params,
        And(tuple(keep + delete)),
        [Effect(a, True) for a in delete] + [Effect(a) for a in add],
        assemble_binder,
    )
    pick = _schema(
        "pick",
        [("r", "object"), ("obj", "object")],
        And((A("robot_free", "?r"), A("on_table", "?obj"))),
        [
            Effect(A("robot_free", "?r"), True),
            Effect(A("on_table", "?obj"), True),
            Effect(A("object_in_robot", "?obj", "?r")),
        ],
        lambda task, schema: ({"r": "sony", "obj": o} for o in sorted(OBJECT_TYPE)),
    )
    arities = {
        "current_tool": 2,
        "assembled": 3,
        "fixture_with_product": 2,
        "robot_arm_breakdown": 1,
        "tool_breakdown": 1,
        "defective": 1,
        "object_in_robot": 2,
        "represented_by": 2,
        "robot_free": 1,
        "on_table": 1,
    }
    predicates = {
        p: Predicate(p, tuple((Var(f"a{i}"), "object") for i in range(k)))
        for p, k in arities.items()
    }
    objects = {
        o: "object"
        for o in [
            "sony",
            "gp2",
            "cranfield",
            "fix1",
            "spacer_peg",
            "cross_bar",
            *OBJECT_TYPE,
            *MATE,
        ]
    }
    init = {
        ("current_tool", "sony", "gp2"),
        ("fixture_with_product", "fix1", "cranfield"),
        ("robot_free", "sony"),
    } | {("on_table", o) for o in OBJECT_TYPE}
    init |= {("defective", o) for o in defective}
    goal = And(tuple(A("assembled", c, "cranfield", "fix1") for c in MATE))
    return Task(
        "figure6",
        "cell",
        objects=objects,
        predicates=predicates,
        schemas=[assemble, pick],
        init=init,
        goal=goal,
    )


def test_frame_style_operator_plans_with_info_bindings_and_quantified_keep():
    task = figure6_task()
    ground = ground_task(task)
    result = solve(ground, "astar", "lmcut")
    assert result.cost == 6 and result.optimal
    assert validate_plan(task, result.plan_strings()).valid
    assert "(assemble_component sony gp2 o2 peg1 spacer_peg cranfield fix1)" not in {
        op.name for op in ground.operators
    }  # not(defective(o2)) is decided statically
    cb1 = ground.operator("(assemble_component sony gp2 o3 cb1 cross_bar cranfield fix1)")
    required = {ground.facts[i] for i in bits(cb1.clauses[0].pos)}
    assert {
        ("assembled", "peg1", "cranfield", "fix1"),
        ("assembled", "peg2", "cranfield", "fix1"),
        ("object_in_robot", "o3", "sony"),
    } <= required
    assert ("current_tool", "sony", "gp2") in ground.static_facts  # no operator changes tools


def test_quantified_keep_blocks_assembly_next_to_a_defective_part():
    # o1 becomes defective after it was assembled as peg1: the cross bar may no longer go on
    task = figure6_task(defective=())
    task.init |= {
        ("assembled", "peg1", "cranfield", "fix1"),
        ("represented_by", "peg1", "o1"),
        ("assembled", "peg2", "cranfield", "fix1"),
        ("represented_by", "peg2", "o4"),
    }
    task.init -= {("on_table", "o1"), ("on_table", "o4")}
    task.schemas.append(
        _schema(
            "break",
            [("x", "object")],
            And(()),
            [Effect(A("defective", "?x"))],
            lambda task, schema: [{"x": "o1"}],
        )
    )
    ground = ground_task(task)
    plan = [
        "(break o1)",
        "(pick sony o3)",
        "(assemble_component sony gp2 o3 cb1 cross_bar cranfield fix1)",
    ]
    check = validate_plan(task, plan)
    assert not check.valid and check.step == 3
    assert "(not (defective ?x))" in check.message and "peg1" in check.message
    ground_check = validate_plan(ground, plan)
    assert not ground_check.valid and ground_check.step == 3
    assert "(defective o1)" in ground_check.message
    assert solve(ground, "astar", "lmcut").cost == 2  # without breaking o1


def test_pool_of_new_objects_through_the_binder(tmp_path):
    """feed(Fd, Obj, Next): Obj is the next unused name of a pool (o#1, o#2, ...)."""
    pool = [f"o#{i}" for i in range(1, 5)]

    def feed_binder(task, schema):
        for obj, nxt in zip(pool, pool[1:]):
            yield {"fd": "feeder", "obj": obj, "next": nxt}

    schemas = [
        _schema(
            "feed",
            [("fd", "object"), ("obj", "object"), ("next", "object")],
            And((A("empty", "?fd"), A("next_free", "?obj"))),
            [
                Effect(A("empty", "?fd"), True),
                Effect(A("next_free", "?obj"), True),
                Effect(A("next_free", "?next")),
                Effect(A("in_feeder", "?obj", "?fd")),
            ],
            feed_binder,
        ),
        _schema(
            "take",
            [("obj", "object"), ("fd", "object")],
            A("in_feeder", "?obj", "?fd"),
            [
                Effect(A("in_feeder", "?obj", "?fd"), True),
                Effect(A("taken", "?obj")),
                Effect(A("empty", "?fd")),
            ],
        ),
    ]
    arities = {"empty": 1, "next_free": 1, "in_feeder": 2, "taken": 1}
    task = Task(
        "pool",
        "feeding",
        objects={"feeder": "object", **{o: "object" for o in pool}},
        predicates={
            p: Predicate(p, tuple((Var(f"a{i}"), "object") for i in range(k)))
            for p, k in arities.items()
        },
        schemas=schemas,
        init={("empty", "feeder"), ("next_free", "o#1")},
        goal=Exists(
            ((Var("x"), "object"), (Var("y"), "object")),
            And((A("taken", "?x"), A("taken", "?y"), Not(Equals(Var("x"), Var("y"))))),
        ),
    )
    ground = ground_task(task)
    result = solve(ground, "astar", "lmcut")
    assert result.plan_strings() == [
        "(feed feeder o#1 o#2)",
        "(take o#1 feeder)",
        "(feed feeder o#2 o#3)",
        "(take o#2 feeder)",
    ]
    assert validate_plan(task, result.plan_strings()).valid
    again = ground_task(parse_task(*export_pddl(ground, tmp_path)))
    assert solve(again, "astar", "lmcut").cost == 4
