"""The plan validator names the failing step and the precondition that did not hold."""

import pytest

from planner.search import solve
from planner.validate import validate_plan
from tests.planner.helpers import load


@pytest.fixture(scope="module")
def gripper():
    return load("gripper", "p02.pddl")


@pytest.mark.parametrize("which", ["lifted", "ground"])
def test_valid_plan(gripper, which):
    task, ground = gripper
    plan = solve(ground, "astar", "lmcut").plan_strings()
    result = validate_plan(task if which == "lifted" else ground, plan)
    assert result.valid and result.cost == 5 and "valid plan of 5 steps" in result.message


@pytest.mark.parametrize("which", ["lifted", "ground"])
def test_failed_precondition_is_named(gripper, which):
    task, ground = gripper
    plan = ["(pick ball1 rooma left)", "(drop ball1 roomb left)"]
    result = validate_plan(task if which == "lifted" else ground, plan)
    assert not result.valid and result.step == 2
    assert result.failures == (
        ["(at-robby roomb)"] if which == "lifted" else ["(at-robby roomb) does not hold"]
    )
    assert result.message.startswith("step 2: (drop ball1 roomb left) is not applicable")


@pytest.mark.parametrize("which", ["lifted", "ground"])
def test_negative_precondition_failure(which):
    task, ground = load("briefcase", "p01.pddl")
    plan = ["(put-in dict home)", "(put-in dict home)"]
    result = validate_plan(task if which == "lifted" else ground, plan)
    assert result.step == 2 and "(not (in dict))" in result.message


@pytest.mark.parametrize("which", ["lifted", "ground"])
def test_goal_not_reached(gripper, which):
    task, ground = gripper
    result = validate_plan(task if which == "lifted" else ground, ["(pick ball1 rooma left)"])
    assert not result.valid and result.step is None
    assert "goal does not hold" in result.message and "(at ball1 roomb)" in result.message


def test_unknown_operator_and_wrong_arguments(gripper):
    task, ground = gripper
    assert "no operator called fly" in validate_plan(task, ["(fly ball1)"]).message
    assert "takes 3 parameters" in validate_plan(task, ["(pick ball1 rooma)"]).message
    assert (
        "not an object of type gripper"
        in validate_plan(task, ["(pick ball1 rooma middle)"]).message
    )
    assert "not an operator of the ground task" in validate_plan(ground, ["(fly ball1)"]).message


def test_conditional_effects_are_executed():
    task, ground = load("briefcase", "p01.pddl")
    plan = [
        "(take-out paycheck)",
        "(put-in dict home)",
        "(move home office)",
        "(take-out dict)",
        "(move office park)",
        "(put-in book park)",
        "(move park home)",
    ]
    for which in (task, ground):
        assert validate_plan(which, plan).valid
    # without take-out the dictionary travels on to the park and the goal fails
    broken = plan[:3] + plan[4:]
    result = validate_plan(task, broken)
    assert not result.valid and "(at dict office)" in result.message
