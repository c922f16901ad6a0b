"""The planner's errors: one root class, `PlannerError`."""
from __future__ import annotations


class PlannerError(Exception):
    """A task the planner cannot read, ground or plan for; the message names what and where."""
