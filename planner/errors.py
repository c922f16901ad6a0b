"""The planner's errors: one root class, `PlannerError`; every message names what and where."""
from __future__ import annotations


class PlannerError(Exception):
    """A task the planner cannot read, ground or plan for; the message names what and where."""


class PDDLError(PlannerError, ValueError):
    """A PDDL file that does not make a valid task; the message starts with file:line:column."""


class PDDLSyntaxError(PDDLError):
    """PDDL text that does not read (the message also shows the line, with a caret)."""
