"""The PDDL reader: what it accepts, and the errors it gives for what it does not."""

import pytest

from planner.grounding import ground_task
from planner.pddl import PDDLError, PDDLSyntaxError, parse_task, parse_task_text
from planner.pddl_writer import export_pddl
from planner.search import solve
from planner.task import Atom, Forall, Imply, Var
from tests.planner.helpers import ADL_TASKS, STRIPS_TASKS, load, paths

DOMAIN = """(define (domain d)
  (:requirements :strips :typing :negative-preconditions)
  (:types block)
  (:predicates (on ?x ?y - block) (clear ?x - block))
  (:action move
    :parameters (?x ?y - block)
    :precondition (and (clear ?x) (not (on ?x ?y)))
    :effect (and (on ?x ?y) (not (clear ?y)))))
"""
PROBLEM = """(define (problem p) (:domain d)
  (:objects a b - block)
  (:init (clear a) (clear b))
  (:goal (on a b)))
"""


def test_reads_typed_strips():
    task = parse_task_text(DOMAIN, PROBLEM)
    assert task.objects == {"a": "block", "b": "block"}
    assert task.init == {("clear", "a"), ("clear", "b")}
    move = task.schema("move")
    assert [v.name for v, _ in move.parameters] == ["x", "y"]
    assert move.cost == 1


def test_case_insensitive_and_comments():
    text = DOMAIN.replace("(define (domain d)", "(DEFINE (Domain D) ; a comment\n")
    task = parse_task_text(text.replace(":action move", ":ACTION Move"), PROBLEM)
    assert task.schema("move")


def test_reads_quantifiers_and_either_types():
    task, _ = load("assembly", "p01.pddl")
    assemble = task.schema("assemble")
    first = assemble.precondition.parts[0]
    assert isinstance(first, Forall) and isinstance(first.body, Imply)
    assert first.variables == ((Var("res"), "resource"),)
    assert task.predicates["available"].parameters[0][1] == "object"
    # the conditional effect of assemble is kept as a condition of two literal effects
    assert sum(1 for e in assemble.effects if e.condition != Atom("x")) == 4


def test_action_costs_from_functions():
    task, ground = load("transport", "p01.pddl")
    drive = ground.operator("(drive t1 c1 c3)")
    assert drive.cost == 30
    assert {op.cost for op in ground.operators if op.schema == "pick-up"} == {1}
    assert task.function_values[("road-length", "c3", "c4")] == 7


def _error(domain=DOMAIN, problem=PROBLEM) -> str:
    with pytest.raises(PDDLError) as info:
        parse_task_text(domain, problem, "dom.pddl", "prob.pddl")
    return str(info.value)


def test_syntax_error_names_file_line_column_and_shows_the_line():
    broken = DOMAIN.replace("(clear ?x - block))", "(clear ?x - (block)))")
    with pytest.raises(PDDLSyntaxError) as info:
        parse_task_text(broken, PROBLEM, "dom.pddl", "prob.pddl")
    message = str(info.value)
    assert message.startswith("dom.pddl:4:48: unexpected 'block', expected one of 'either'")
    line, caret = message.splitlines()[1:3]
    assert line.strip() == "(:predicates (on ?x ?y - block) (clear ?x - (block)))"
    assert caret.index("^") == line.index("block)))")


def test_unclosed_parenthesis_is_reported_at_end_of_file():
    message = _error(problem=PROBLEM.rstrip().rstrip(")"))
    assert message.startswith("prob.pddl:") and "end of file" in message


def test_unknown_predicate_is_named_with_its_place():
    message = _error(problem=PROBLEM.replace("(:goal (on a b))", "(:goal (onn a b))"))
    assert "unknown predicate onn" in message


def test_unknown_object():
    message = _error(problem=PROBLEM.replace("(:init (clear a)", "(:init (clear c)"))
    assert message.startswith("prob.pddl:3:") and "unknown object c" in message


def test_wrong_arity():
    message = _error(DOMAIN.replace("(not (on ?x ?y))", "(not (on ?x))"))
    assert message.startswith("dom.pddl:7:") and "on takes 2 arguments" in message


def test_unbound_variable_in_effect():
    message = _error(DOMAIN.replace("(not (clear ?y))", "(not (clear ?z))"))
    assert "dom.pddl:8:" in message and "variable ?z is not bound" in message


def test_unknown_type():
    message = _error(DOMAIN.replace("(?x ?y - block)\n", "(?x ?y - blok)\n"))
    assert "unknown type blok" in message


def test_domain_mismatch():
    assert "is for domain e" in _error(problem=PROBLEM.replace("(:domain d)", "(:domain e)"))


def test_unsupported_requirement():
    assert "requirement :fluents is not supported" in _error(
        DOMAIN.replace(":negative-preconditions", ":fluents")
    )


def test_missing_file():
    with pytest.raises(PDDLError, match="no-such-file.pddl: cannot read"):
        parse_task("no-such-file.pddl", "other.pddl")


@pytest.mark.parametrize("ground", [False, True], ids=["lifted", "ground"])
@pytest.mark.parametrize("domain,problem", STRIPS_TASKS[:4] + ADL_TASKS)
def test_exported_task_has_the_same_optimum(tmp_path, domain, problem, ground):
    task, grounded = load(domain, problem)
    expected = solve(grounded, "astar", "lmcut").cost
    domain_file, problem_file = export_pddl(grounded if ground else task, tmp_path)
    again = ground_task(parse_task(domain_file, problem_file))
    assert solve(again, "astar", "lmcut").cost == expected
    assert len(again.operators) == len(grounded.operators)


def test_paths_exist():
    for domain, problem in STRIPS_TASKS + ADL_TASKS:
        assert all(p.exists() for p in paths(domain, problem))
