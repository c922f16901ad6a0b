"""Plan the Cranfield benchmark assembly from its knowledge base (seed 001: an optimal plan of
53 operations) and print the plan as task operations with their elementary operations: the
library's `python -m planner frames` on the Cranfield knowledge base, each motion of the plan then
given its monitoring profile's name (as the supervisor does before it executes the plan).

    python examples/cranfield/plan.py                       # the plan and a summary
    python examples/cranfield/plan.py --json                # the DESIGN.md contract
    python examples/cranfield/plan.py --show 30             # task operation 30 as a frame (Figure 7)
    python examples/cranfield/plan.py --export-pddl out/    # the same ground problem as PDDL
    python examples/cranfield/plan.py --export-pddl out/ --strips   # ... as STRIPS, for pyperplan
    python examples/cranfield/plan.py --assembled cranf_sp1 --defective p_o3 --missing-tool gp_3
    python examples/cranfield/plan.py --knowledge none --heuristic lmcut --time-limit 60

Exit status 0 when a plan was found, 1 when not (unsolvable, out of budget, a bad variant).
"""
from __future__ import annotations

import sys
from pathlib import Path

from planner.errors import PlannerError
from planner.frames_cli import build_parser, run
from recovery_ebl.errors import ProfileError
from recovery_ebl.monitoring import Profiles, name_profiles

KB_FILE = Path(__file__).resolve().parent / "cranfield.golog"


def name_motion_profiles(kb, plan, steps) -> None:
    """Each motion of the plan gets the name of its monitoring profile."""
    try:
        name_profiles(kb, steps, plan.frame_task.initial, Profiles.from_kb(kb))
    except ProfileError as error:
        raise PlannerError(str(error)) from None


def main(argv: list[str] | None = None) -> int:
    parser = build_parser(prog="plan.py", kb_default=str(KB_FILE))
    parser.description = __doc__.partition("\n\n")[0]
    return run(parser.parse_args(argv), after_plan=name_motion_profiles)


if __name__ == "__main__":
    try:
        sys.exit(main())
    except BrokenPipeError:      # the reader of our output went away (`| head`): not an error
        sys.stderr.close()
        sys.exit(0)
