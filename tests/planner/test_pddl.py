"""The PDDL reader: what it accepts, and the errors it gives for what it does not."""

import re
import subprocess
import sys
from pathlib import Path

import pytest

from planner.grounding import ground_task
from planner.pddl import PDDLError, PDDLSyntaxError, parse_task, parse_task_text
from planner.pddl_writer import export_pddl
from planner.search import solve
from planner.sexpr import MAX_NESTING
from planner.task import Atom, Forall, Imply, Var
from planner.validate import validate_plan
from tests.planner.helpers import ADL_TASKS, PDDL, STRIPS_TASKS, load, paths

ROOT = Path(__file__).resolve().parents[2]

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
    assert message.startswith("dom.pddl:4:48: expected 'either', as in (either TYPE ...), not 'block'")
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


# ---------------------------------------------------------------- strictness


def _places(message: str) -> list[str]:
    """The file:line:column places a message names."""
    return re.findall(r"(?:dom|prob)\.pddl:\d+:\d+", message)


@pytest.mark.parametrize(
    "kind,domain,problem,places",
    [
        (
            "action",
            DOMAIN.replace("  (:action move", "  (:action move :parameters ())\n  (:action move"),
            PROBLEM,
            ["dom.pddl:6:12", "dom.pddl:5:12"],
        ),
        (
            "predicate",
            DOMAIN.replace("(clear ?x - block))", "(clear ?x - block) (on ?y))"),
            PROBLEM,
            ["dom.pddl:4:55", "dom.pddl:4:17"],
        ),
        (
            "object",
            DOMAIN,
            PROBLEM.replace("(:objects a b - block)", "(:objects a b - block a)"),
            ["prob.pddl:2:25", "prob.pddl:2:13"],
        ),
        (
            "constant",
            DOMAIN.replace("(:types block)", "(:types block) (:constants c c - block)"),
            PROBLEM,
            ["dom.pddl:3:32", "dom.pddl:3:30"],
        ),
        (
            "type",
            DOMAIN.replace("(:types block)", "(:types block block)"),
            PROBLEM,
            ["dom.pddl:3:17", "dom.pddl:3:11"],
        ),
        (
            "section",
            DOMAIN,
            PROBLEM.replace("(:goal (on a b))", "(:init (clear b)) (:goal (on a b))"),
            ["prob.pddl:4:3", "prob.pddl:3:3"],
        ),
        (
            "section",
            DOMAIN,
            PROBLEM.replace("(:goal (on a b))", "(:goal (on a b)) (:goal (on b a))"),
            ["prob.pddl:4:20", "prob.pddl:4:3"],
        ),
    ],
)
def test_what_is_declared_twice_is_an_error_naming_both_places(kind, domain, problem, places):
    message = _error(domain, problem)
    assert f"{kind} " in message and "declared twice" in message
    assert _places(message) == places


def test_an_object_that_is_a_constant_too_names_both_files():
    domain = DOMAIN.replace("(:types block)", "(:types block) (:constants a - block)")
    message = _error(domain, PROBLEM)
    assert _places(message) == ["prob.pddl:2:13", "dom.pddl:3:30"]
    assert "object a is declared twice (first as a constant" in message


def test_a_function_given_two_values_names_both():
    task_text = (PDDL / "transport" / "p01.pddl").read_text()
    first = "(= (road-length c1 c2) 10)"
    assert first in task_text
    with pytest.raises(PDDLError, match=r"value of \(road-length c1 c2\) is declared twice"):
        parse_task_text((PDDL / "transport" / "domain.pddl").read_text(),
                        task_text.replace(first, first + " (= (road-length c1 c2) 11)"))


@pytest.mark.parametrize(
    "number,accepted",
    [
        (str(2**53), True),
        ("0.25", True),
        ("-0.0", True),
        (str(2**53 + 1), False),
        ("1" + "0" * 301, False),  # was read as 10**301 and exported as 1e+301
        ("9" * 5000, False),  # more digits than Python converts to an int
        ("9007199254740993.5", False),
        ("0." + "0" * 400 + "1", False),  # a nonzero number that would read as 0
    ],
)
def test_numbers_out_of_range_are_errors(number, accepted):
    domain = (PDDL / "transport" / "domain.pddl").read_text()
    problem = (PDDL / "transport" / "p01.pddl").read_text()
    problem = problem.replace("(= (road-length c1 c2) 10)", f"(= (road-length c1 c2) {number})")
    if accepted:
        task = parse_task_text(domain, problem)
        assert task.function_values[("road-length", "c1", "c2")] == float(number)
        return
    with pytest.raises(PDDLSyntaxError) as info:
        parse_task_text(domain, problem, "dom.pddl", "prob.pddl")
    assert "number out of range" in str(info.value)
    assert str(info.value).startswith("prob.pddl:")


def _nested_goal(depth: int) -> str:
    """A problem whose goal is (on a b) inside and/or wrappers, `depth` parentheses deep in all
    (the define and the :goal count)."""
    wrappers = depth - 3  # (define, (:goal and the atom itself
    opening = "".join("(and " if i % 2 else "(or " for i in reversed(range(wrappers)))
    return PROBLEM.replace("(:goal (on a b))", f"(:goal {opening}(on a b){')' * wrappers})")


def _first_too_deep(text: str) -> int:
    """The index of the first '(' nested deeper than MAX_NESTING, counted on the text (it has no
    comments)."""
    level = 0
    for i, character in enumerate(text):
        level += {"(": 1, ")": -1}.get(character, 0)
        if level > MAX_NESTING:
            return i
    raise AssertionError("nothing in the text is nested that deep")


@pytest.mark.parametrize("depth", [MAX_NESTING + 1, 500, 5_000, 50_000])
def test_nesting_deeper_than_the_limit_is_a_clear_error(depth):
    with pytest.raises(PDDLSyntaxError) as info:
        parse_task_text(DOMAIN, _nested_goal(depth), "dom.pddl", "prob.pddl")
    text = _nested_goal(depth)
    where = _first_too_deep(text)
    line = text.count("\n", 0, where) + 1
    column = where - text.rfind("\n", 0, where)
    assert str(info.value).startswith(
        f"prob.pddl:{line}:{column}: nested more than {MAX_NESTING} parentheses deep"
    )


def test_the_deepest_nesting_allowed_goes_through_every_step(tmp_path):
    task = parse_task_text(DOMAIN, _nested_goal(MAX_NESTING))
    ground = ground_task(task)
    result = solve(ground, "astar", "lmcut")
    assert result.solved and validate_plan(task, result.plan_strings()).valid
    assert hash(task.goal) == hash(parse_task_text(DOMAIN, _nested_goal(MAX_NESTING)).goal)
    for written in (task, ground):
        again = parse_task(*export_pddl(written, tmp_path / type(written).__name__))
        assert solve(ground_task(again), "astar", "lmcut").cost == result.cost


@pytest.mark.parametrize("text", ["", "   \n\t\n", "; only a comment\n  ; and another\n"])
def test_an_empty_file_says_so(text):
    message = _error(problem=text)
    assert message == "prob.pddl:1:1: the file is empty (it holds no PDDL, only blanks or comments)"


@pytest.mark.parametrize(
    "problem,start,what",
    [
        (PROBLEM.replace("(:init (clear a)", "(:init (clear a))"), "prob.pddl:4:19:",
         "unexpected ')': no '(' is open here"),
        (PROBLEM + "(extra)", "prob.pddl:5:1:", "a PDDL file holds one parenthesised definition"),
        (PROBLEM.replace("(:init (clear a) (clear b))", "(:init (clear a) (clear b)"),
         "prob.pddl:4:20:", "unexpected end of file: the '(' at prob.pddl:1:1 is not closed"),
        (PROBLEM.replace("(:goal (on a b))", "(:goal (on a b) (on b a))"), "prob.pddl:4:3:",
         "(:goal ...) takes 1 argument(s), not 2"),
        (PROBLEM.replace("(:domain d)", "(:domain d) (:objectz c)"), "prob.pddl:1:34:",
         "expected a section, one of"),
        (PROBLEM.replace("(on a b)", "(on a b#)"), "prob.pddl:4:16:",
         "expected an object or a variable, not 'b#'"),
    ],
)
def test_malformed_text_is_named_with_its_place_and_shown(problem, start, what):
    message = _error(problem=problem)
    assert message.startswith(start) and what in message.splitlines()[0]
    assert message.splitlines()[2].strip() == "^"


def test_a_keyword_cannot_name_a_predicate():
    message = _error(DOMAIN.replace("(clear ?x - block))", "(clear ?x - block) (not ?x))"))
    assert message.startswith("dom.pddl:4:55: not is a keyword of PDDL")


def test_a_cycle_of_types_is_an_error():
    message = _error(DOMAIN.replace("(:types block)", "(:types block - thing thing - block)"))
    assert message.startswith("dom.pddl:3:11: type block is its own ancestor")


def test_the_command_line_prints_reader_errors_without_a_traceback(tmp_path):
    problem = tmp_path / "p.pddl"
    problem.write_text(_nested_goal(50_000))
    domain = tmp_path / "d.pddl"
    domain.write_text(DOMAIN)
    for args in ([domain, problem], [domain, tmp_path / "empty.pddl"]):
        (tmp_path / "empty.pddl").write_text("")
        done = subprocess.run([sys.executable, "-m", "planner", *map(str, args)],
                              capture_output=True, text=True, cwd=ROOT)
        assert done.returncode == 1 and done.stdout == ""
        assert done.stderr.startswith(f"error: {args[1]}:") and "Traceback" not in done.stderr


def test_a_section_whose_key_is_a_list_is_a_syntax_error():
    # a parenthesised list where a section's key belongs used to raise TypeError (unhashable)
    message = _error(DOMAIN.replace("(:types block)", "((:types) block)"))
    assert message.startswith("dom.pddl:3:4: expected a section") and "a parenthesised list" in message
    message = _error(problem=PROBLEM.replace("(:objects a b - block)", "((:objects) a b - block)"))
    assert message.startswith("prob.pddl:2:4: expected a section")
