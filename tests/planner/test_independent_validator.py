"""Every plan we return passes unified-planning's sequential plan validator (an independent
implementation of the PDDL semantics), and a broken plan does not."""

import pytest

from planner.pddl_writer import export_pddl
from planner.search import solve
from tests.planner.helpers import ADL_TASKS, STRIPS_TASKS, load, paths

up = pytest.importorskip("unified_planning")
from unified_planning.engines import ValidationResultStatus  # noqa: E402
from unified_planning.io import PDDLReader  # noqa: E402
from unified_planning.shortcuts import PlanValidator, get_environment  # noqa: E402

get_environment().credits_stream = None


def up_validates(domain, problem, plan: list[str]) -> bool:
    reader = PDDLReader()
    up_problem = reader.parse_problem(str(domain), str(problem))
    up_plan = reader.parse_plan_string(up_problem, "\n".join(plan))
    with PlanValidator(problem_kind=up_problem.kind, plan_kind=up_plan.kind) as validator:
        return validator.validate(up_problem, up_plan).status == ValidationResultStatus.VALID


@pytest.mark.parametrize("key", STRIPS_TASKS + ADL_TASKS, ids="/".join)
def test_plans_pass_unified_planning_validator(tmp_path, key):
    task, ground = load(*key)
    rename = str
    if key[0] == "assembly":
        # unified-planning does not read (either ...) types: check our lifted export instead
        files = export_pddl(task, tmp_path)
    elif key[0] == "transport":
        # nor road lengths left undefined for pairs without a road: check the ground export,
        # whose actions are named schema_arg1_..._argN
        files = export_pddl(ground, tmp_path)
        rename = lambda step: step.replace(" ", "_")  # noqa: E731
    else:
        files = paths(*key)
    search, heuristic = ("gbfs", "hff") if key in ADL_TASKS else ("astar", "lmcut")
    plan = [rename(step) for step in solve(ground, search, heuristic).plan_strings()]
    assert up_validates(*files, plan)
    assert not up_validates(*files, plan[1:])
