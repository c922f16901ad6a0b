"""Task planning: task-level operators as frames or PDDL, grounding, A* and friends, heuristics.

The pipeline is `Task` (lifted, from `planner.pddl.parse_task` or built by another front-end)
-> `ground_task` -> `GroundTask` -> `solve` -> `SearchResult`, checked by `validate_plan`.
"""

from planner.ground import Clause, ConditionalEffect, GroundOperator, GroundTask
from planner.grounding import ground_task
from planner.normal_form import GroundingError
from planner.pddl import PDDLError, PDDLSyntaxError, parse_task, parse_task_text
from planner.pddl_writer import export_pddl
from planner.search import SearchResult, solve
from planner.task import (
    FALSE,
    TRUE,
    And,
    Atom,
    Binding,
    Effect,
    Equals,
    Exists,
    Forall,
    FunctionTerm,
    Imply,
    Not,
    Or,
    Predicate,
    Schema,
    Task,
    Var,
    substitute,
)
from planner.validate import ValidationResult, validate_plan

__all__ = [
    "FALSE",
    "TRUE",
    "And",
    "Atom",
    "Binding",
    "Clause",
    "ConditionalEffect",
    "Effect",
    "Equals",
    "Exists",
    "Forall",
    "FunctionTerm",
    "GroundOperator",
    "GroundTask",
    "GroundingError",
    "Imply",
    "Not",
    "Or",
    "PDDLError",
    "PDDLSyntaxError",
    "Predicate",
    "Schema",
    "SearchResult",
    "Task",
    "ValidationResult",
    "Var",
    "export_pddl",
    "ground_task",
    "parse_task",
    "parse_task_text",
    "solve",
    "substitute",
    "validate_plan",
]
