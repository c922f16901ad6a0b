"""Task planning: task-level operators as frames or PDDL, grounding, A* and friends, heuristics.

The pipeline is `Task` (lifted, from `planner.pddl.parse_task` or built by another front-end)
-> `ground_task` -> `GroundTask` -> `solve` -> `SearchResult`, checked by `validate_plan`.

The names below are imported on first use, so that `import planner` (and `python -m planner`,
which imports this package first) loads only the modules a run needs.
"""

from importlib import import_module

_MODULES = {
    "planner.errors": ["PDDLError", "PDDLSyntaxError", "PlannerError"],
    "planner.ground": ["Clause", "ConditionalEffect", "GroundOperator", "GroundTask"],
    "planner.grounding": ["ground_task"],
    "planner.limits": ["LimitExceeded", "Limits"],
    "planner.normal_form": ["GroundingError"],
    "planner.pddl": ["parse_task", "parse_task_text"],
    "planner.pddl_writer": ["export_pddl"],
    "planner.search": ["SearchResult", "solve"],
    "planner.task": [
        "FALSE",
        "TRUE",
        "And",
        "Atom",
        "Binding",
        "Effect",
        "Equals",
        "Exists",
        "Forall",
        "FunctionTerm",
        "Imply",
        "Not",
        "Or",
        "Predicate",
        "Schema",
        "Task",
        "Var",
        "substitute",
    ],
    "planner.validate": ["ValidationResult", "validate_plan"],
}
_HOME = {name: module for module, names in _MODULES.items() for name in names}

__all__ = sorted(_HOME)


def __getattr__(name: str) -> object:
    if name not in _HOME:
        raise AttributeError(f"module 'planner' has no attribute {name!r}")
    value = getattr(import_module(_HOME[name]), name)
    globals()[name] = value  # the next access does not come here
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_HOME))
