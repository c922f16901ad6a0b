"""Search: optimal costs against breadth-first / uniform-cost search and pyperplan, plans that
validate, determinism, budgets, and the domain-knowledge hooks."""

import pytest

from planner.ground import bits
from planner.heuristics import LMCutHeuristic
from planner.limits import Limits
from planner.search import (
    OUT_OF_MEMORY,
    OUT_OF_TIME,
    SOLVED,
    UNSOLVABLE,
    best_first_search,
    solve,
)
from planner.validate import validate_plan
from tests.planner.helpers import ADL_TASKS, STRIPS_TASKS, load, paths

ADMISSIBLE = ["blind", "hmax", "lmcut"]


@pytest.fixture(scope="module")
def tasks():
    return {key: load(*key) for key in STRIPS_TASKS + ADL_TASKS}


LARGE = ("logistics", "p02.pddl")  # 186,000 states: breadth-first search takes seconds


@pytest.mark.parametrize("key", [k for k in STRIPS_TASKS + ADL_TASKS if k != LARGE], ids="/".join)
def test_astar_is_optimal_and_plans_validate(tasks, key):
    _check_optimal(tasks, key, ADMISSIBLE)


@pytest.mark.slow
def test_astar_is_optimal_on_the_larger_logistics_task(tasks):
    _check_optimal(tasks, LARGE, ["lmcut"])


@pytest.mark.slow
@pytest.mark.parametrize(
    "key", [("gripper", "p06.pddl"), ("gripper", "p07.pddl"), ("blocks", "p08-0.pddl")], ids="/".join
)
def test_astar_with_lmcut_is_optimal_on_the_benchmark_only_tasks(key):
    # too large for breadth-first search; A* with h_max (another admissible heuristic, another
    # code path) is the reference
    task, ground = load(*key)
    reference = solve(ground, "astar", "hmax")
    result = solve(ground, "astar", "lmcut")
    assert result.optimal and result.cost == reference.cost
    assert result.expanded < reference.expanded
    assert validate_plan(task, result.plan_strings()).valid


def _check_optimal(tasks, key, heuristics):
    task, ground = tasks[key]
    reference = solve(ground, "bfs" if ground.unit_cost else "ucs")
    assert reference.solved and reference.optimal
    for heuristic in heuristics:
        result = solve(ground, "astar", heuristic)
        assert result.status == SOLVED and result.optimal
        assert result.cost == reference.cost, heuristic
        check = validate_plan(task, result.plan_strings())
        assert check.valid, check.message
        assert check.cost == result.cost
        assert validate_plan(ground, result.plan).valid


@pytest.mark.parametrize("key", STRIPS_TASKS + ADL_TASKS, ids="/".join)
@pytest.mark.parametrize(
    "search,heuristic",
    [("gbfs", "hff"), ("gbfs", "hadd"), ("dfs", "hff"), ("dfs", "hmax"), ("astar", "hadd")],
)
def test_satisficing_searches_return_valid_plans(tasks, key, search, heuristic):
    task, ground = tasks[key]
    result = solve(ground, search, heuristic)
    assert result.solved and not result.optimal
    assert validate_plan(task, result.plan_strings()).valid


def test_same_input_same_plan_and_counts():
    runs = []
    for _ in range(2):
        _, ground = load("logistics", "p02.pddl")
        result = solve(ground, "astar", "lmcut")
        runs.append((result.plan_strings(), result.expanded, result.generated))
    assert runs[0] == runs[1]


PYPERPLAN_TASKS = [k for k in STRIPS_TASKS if k != LARGE]


@pytest.mark.parametrize("key", PYPERPLAN_TASKS, ids="/".join)
def test_optimal_lengths_equal_pyperplans_astar_lmcut(tasks, key):
    pyperplan = pytest.importorskip("pyperplan.planner")
    from pyperplan.search import a_star

    problem = pyperplan._parse(*map(str, paths(*key)))
    their_task = pyperplan._ground(problem)
    their_plan = a_star.astar_search(their_task, pyperplan.HEURISTICS["lmcut"](their_task))
    ours = solve(tasks[key][1], "astar", "lmcut")
    assert ours.length == len(their_plan)


def test_unreachable_goal_is_reported_with_the_fact():
    from planner.grounding import ground_task
    from planner.pddl import parse_task_text

    domain = """(define (domain d) (:predicates (p) (q) (r))
      (:action a :parameters () :precondition (p) :effect (q)))"""
    problem = "(define (problem x) (:domain d) (:init (p)) (:goal (and (q) (r))))"
    result = solve(ground_task(parse_task_text(domain, problem)), "astar", "lmcut")
    assert result.status == UNSOLVABLE
    assert result.reason == "no operator adds (r)"


def test_astar_reports_a_proven_lower_bound():
    _, ground = load("logistics", "p02.pddl")
    optimum = solve(ground, "astar", "lmcut")
    assert optimum.optimal and optimum.lower_bound == optimum.cost == 20
    # a heuristic set up without limits, a search that stops at its first expansion
    h = LMCutHeuristic(ground)
    initial = best_first_search(ground, h, admissible=True, limits=Limits(time_limit=0.0))
    assert initial.status == OUT_OF_TIME
    assert initial.lower_bound == h(ground.init) == 19  # the root's f
    stopped = solve(ground, "astar", "blind", time_limit=0.3)  # blind A* is far from done then
    assert stopped.status == OUT_OF_TIME
    assert 1 <= stopped.lower_bound < optimum.cost
    assert solve(ground, "gbfs", "hff").lower_bound is None  # greedy search proves nothing


def test_exhausted_state_space_is_unsolvable():
    from planner.grounding import ground_task
    from planner.pddl import parse_task_text

    domain = """(define (domain d) (:requirements :negative-preconditions) (:predicates (p) (q))
      (:action a :parameters () :precondition (not (p)) :effect (p))
      (:action b :parameters () :precondition (p) :effect (and (q) (not (p)))))"""
    # reaching q needs p, which is only added when p is false: q and not-p ... (q) and (p) clash
    problem = """(define (problem x) (:domain d) (:init)
                   (:goal (and (q) (p) (not (q)))))"""
    ground = ground_task(parse_task_text(domain, problem))
    assert ground.unsolvable_reason == "the goal contradicts itself: it can hold in no state"
    problem = "(define (problem x) (:domain d) (:init (q)) (:goal (and (p) (not (q)))))"
    for search in ("astar", "gbfs", "dfs", "bfs"):
        result = solve(ground_task(parse_task_text(domain, problem)), search, "lmcut")
        assert result.status == UNSOLVABLE, search
        assert "no goal state among the" in result.reason


def test_time_limit_stops_cleanly():
    _, ground = load(*LARGE)
    result = solve(ground, "astar", "blind", time_limit=0.05)
    assert result.status == OUT_OF_TIME
    assert "time limit" in result.reason and result.plan == []
    assert 0.05 <= result.seconds < 0.5
    assert result.expanded > 0


def test_memory_limit_stops_cleanly():
    _, ground = load(*LARGE)
    result = solve(ground, "bfs", memory_limit=1)
    assert result.status == OUT_OF_MEMORY and "memory limit" in result.reason


def _ball_symmetry(ground):
    """Canonical key for gripper: which rooms/grippers hold how many balls (balls are alike)."""

    def key(state):
        facts = ground.state_facts(state)
        return tuple(
            sorted((f[0], *[a for a in f[1:] if not a.startswith("ball")]) for f in facts)
        ), len(facts)

    return key


def test_equivalence_of_interchangeable_balls_keeps_the_optimum_and_cuts_the_search():
    task, ground = load("gripper", "p05.pddl")
    plain = solve(ground, "astar", "lmcut")
    merged = solve(ground, "astar", "lmcut", equivalence=_ball_symmetry(ground))
    assert merged.cost == plain.cost
    assert merged.expanded < plain.expanded / 3
    assert validate_plan(task, merged.plan_strings()).valid
    blind_merged = solve(ground, "bfs", equivalence=_ball_symmetry(ground))
    assert blind_merged.cost == plain.cost


def test_cost_to_go_is_combined_by_max():
    task, ground = load("gripper", "p05.pddl")
    goal_balls = [ground.fact_index[("at", f"ball{i}", "roomb")] for i in range(1, 6)]

    def balls_left(state):
        # each ball not yet in room b needs a pick and a drop: an admissible bound
        return 2 * sum(1 for f in goal_balls if not state >> f & 1)

    blind = solve(ground, "astar", "blind")
    guided = solve(ground, "astar", "blind", cost_to_go=balls_left)
    assert guided.cost == blind.cost
    assert guided.expanded < blind.expanded
    assert validate_plan(task, guided.plan_strings()).valid


def test_applicable_operators_match_a_full_scan(tasks):
    for _, ground in tasks.values():
        state = ground.init
        for op in solve(ground, "gbfs", "hff").plan:
            expected = [o for o in ground.operators if o.applicable(state)]
            assert ground.applicable(state) == expected
            state = op.apply(state)


def test_states_are_bitsets_of_fact_indices(tasks):
    task, ground = tasks[("gripper", "p02.pddl")]
    assert set(ground.state_facts(ground.init)) == {f for f in task.init}
    assert ground.state_of(task.init) == ground.init
    assert sorted(bits(ground.init)) == sorted(ground.fact_index[f] for f in task.init)
