"""Property tests on random small tasks (nullary STRIPS with negative preconditions, costs and
conditional effects), against a brute-force model of the semantics written here."""

import heapq

from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from planner.grounding import ground_task
from planner.heuristics import make_heuristic
from planner.limits import LimitExceeded, Limits
from planner.pddl import parse_task
from planner.pddl_writer import export_pddl
from planner.search import OUT_OF_TIME, SOLVED, UNSOLVABLE, best_first_search, solve
from planner.task import And, Atom, Effect, Not, Predicate, Schema, Task
from planner.validate import validate_plan

INF = float("inf")


@st.composite
def random_tasks(draw, conditional=True):
    n = draw(st.integers(3, 6))
    facts = [f"f{i}" for i in range(n)]
    subset = st.sets(st.sampled_from(facts), max_size=3).map(sorted)
    ops = []
    for i in range(draw(st.integers(2, 7))):
        pos = draw(subset)
        neg = [f for f in draw(subset) if f not in pos]
        add, delete = draw(subset), draw(subset)
        when = []
        if conditional and draw(st.booleans()):
            when.append((draw(subset), draw(subset), draw(subset)))
        ops.append((f"o{i}", pos, neg, add, delete, when, draw(st.integers(0, 3))))
    init = draw(st.sets(st.sampled_from(facts)).map(sorted))
    goal = draw(st.sets(st.sampled_from(facts), min_size=1, max_size=3).map(sorted))
    return facts, ops, init, goal


def to_task(spec) -> Task:
    facts, ops, init, goal = spec
    schemas = []
    for name, pos, neg, add, delete, when, cost in ops:
        pre = And(tuple(Atom(f) for f in pos) + tuple(Not(Atom(f)) for f in neg))
        effects = [Effect(Atom(f)) for f in add] + [Effect(Atom(f), delete=True) for f in delete]
        for cond, cadd, cdel in when:
            condition = And(tuple(Atom(f) for f in cond))
            effects += [Effect(Atom(f), False, condition) for f in cadd]
            effects += [Effect(Atom(f), True, condition) for f in cdel]
        schemas.append(Schema(name, (), pre, tuple(effects), cost))
    return Task(
        "random",
        "random",
        predicates={f: Predicate(f) for f in facts},
        schemas=schemas,
        init={(f,) for f in init},
        goal=And(tuple(Atom(f) for f in goal)),
    )


def successors(spec, state: frozenset):
    """The semantics, independently: conditions read in `state`, deletes then adds."""
    for name, pos, neg, add, delete, when, cost in spec[1]:
        if set(pos) <= state and not set(neg) & state:
            adds, dels = set(add), set(delete)
            for cond, cadd, cdel in when:
                if set(cond) <= state:
                    adds |= set(cadd)
                    dels |= set(cdel)
            yield name, cost, frozenset((state - dels) | adds)


def reachable(spec):
    start = frozenset(spec[2])
    seen, stack = {start}, [start]
    while stack:
        for _, _, nxt in successors(spec, stack.pop()):
            if nxt not in seen:
                seen.add(nxt)
                stack.append(nxt)
    return seen


def true_cost(spec, state: frozenset) -> float:
    """h*(state) by Dijkstra over the explicit state space."""
    goal = set(spec[3])
    best, heap = {state: 0}, [(0, sorted(state), state)]
    while heap:
        g, _, s = heapq.heappop(heap)
        if g > best[s]:
            continue
        if goal <= s:
            return g
        for _, cost, nxt in successors(spec, s):
            if g + cost < best.get(nxt, INF):
                best[nxt] = g + cost
                heapq.heappush(heap, (g + cost, sorted(nxt), nxt))
    return INF


def ground_state(ground, state: frozenset) -> int:
    return ground.state_of((f,) for f in state if (f,) in ground.fact_index)


# One operator adds f0 and, while f2 holds, f1: the relaxation splits it in two relaxed operators,
# and counting its cost once per part would give 4 where the optimum is 2.
SHARED_COST = (
    ["f0", "f1", "f2"],
    [("o0", [], [], ["f0"], [], [(["f2"], ["f1"], [])], 2), ("o1", [], [], [], ["f2"], [], 1)],
    ["f2"],
    ["f0", "f1"],
)

SETTINGS = settings(max_examples=120, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@SETTINGS
@given(random_tasks())
@example(SHARED_COST)
def test_astar_with_admissible_heuristics_is_optimal(spec):
    task = to_task(spec)
    ground = ground_task(task)
    optimum = true_cost(spec, frozenset(spec[2]))
    for search, heuristic in [
        ("ucs", "blind"),
        ("astar", "blind"),
        ("astar", "hmax"),
        ("astar", "lmcut"),
    ]:
        result = solve(ground, search, heuristic)
        if optimum == INF:
            assert result.status == UNSOLVABLE, (search, heuristic)
            continue
        assert result.status == SOLVED and result.cost == optimum, (search, heuristic)
        check = validate_plan(task, result.plan_strings())
        assert check.valid and check.cost == optimum, check.message


@SETTINGS
@given(random_tasks())
@example(SHARED_COST)
def test_admissible_heuristics_never_overestimate(spec):
    ground = ground_task(to_task(spec))
    heuristics = {name: make_heuristic(name, ground) for name in ("blind", "hmax", "lmcut")}
    for state in reachable(spec):
        optimum = true_cost(spec, state)
        values = {name: h(ground_state(ground, state)) for name, h in heuristics.items()}
        for name, value in values.items():
            assert value <= optimum, (name, sorted(state))
        assert values["hmax"] <= values["lmcut"]  # LM-cut dominates h_max (it takes the max)
        if optimum == 0:
            assert values["lmcut"] == 0


@SETTINGS
@given(random_tasks())
def test_satisficing_plans_are_valid_and_complete(spec):
    task = to_task(spec)
    ground = ground_task(task)
    solvable = true_cost(spec, frozenset(spec[2])) < INF
    for search, heuristic in [("gbfs", "hff"), ("gbfs", "hadd"), ("dfs", "hff"), ("bfs", "blind")]:
        result = solve(ground, search, heuristic)
        assert result.solved == solvable, (search, heuristic)
        if solvable:
            assert validate_plan(task, result.plan_strings()).valid


@settings(max_examples=30, deadline=None)
@given(random_tasks())
def test_exported_pddl_reads_back_to_the_same_optimum(tmp_path_factory, spec):
    task = to_task(spec)
    ground = ground_task(task)
    expected = solve(ground, "ucs").cost
    for written in (task, ground):
        directory = tmp_path_factory.mktemp("export")
        again = ground_task(parse_task(*export_pddl(written, directory)))
        assert solve(again, "ucs").cost == expected


class _CountedLimits(Limits):
    """Limits that run out after a given number of checks (deterministic, unlike time)."""

    def __init__(self, checks: int) -> None:
        super().__init__()
        self.left = checks

    def check(self) -> None:
        if self.left == 0:
            raise LimitExceeded(OUT_OF_TIME, "check budget reached")
        self.left -= 1


@SETTINGS
@given(random_tasks(), st.integers(0, 30))
def test_the_lower_bound_of_a_stopped_astar_never_exceeds_the_optimum(spec, checks):
    # zero-cost operators and inconsistent estimates make A* reopen states; the bound must hold
    ground = ground_task(to_task(spec))
    optimum = true_cost(spec, frozenset(spec[2]))
    for heuristic in (None, "hmax", "lmcut"):
        h = heuristic and make_heuristic(heuristic, ground)
        result = best_first_search(ground, h, admissible=True, limits=_CountedLimits(checks))
        if result.status == OUT_OF_TIME:
            # stopped before the first expansion, it has popped nothing and claims nothing
            assert result.lower_bound is None or result.lower_bound <= optimum, heuristic
            assert result.lower_bound is not None or result.expanded == 0, heuristic
        elif result.status == SOLVED:
            assert result.lower_bound == result.cost == optimum, heuristic
