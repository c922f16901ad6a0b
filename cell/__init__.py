"""The simulated assembly cell: a pymunk SCARA robot, sensors, elementary operations, faults.

The names below are imported when first used, so that `cell.operation` (the elementary-operation
vocabulary the planner yields) can be imported without loading the simulation."""
from __future__ import annotations

import importlib

_EXPORTS = {"CellError": "errors", "ConditionError": "errors", "FaultError": "errors", "LayoutError": "errors",
            "OperationError": "errors", "RenderError": "errors", "WorkspaceError": "errors", "Pose": "kinematics",
            "Layout": "layout", "load_layout": "layout", "Monitor": "monitor", "compile_condition": "monitor",
            "OperationalServer": "server", "OperationResult": "server",
            "ElementaryOperation": "operation", "Outcome": "operation"}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str):
    if name in _EXPORTS:
        return getattr(importlib.import_module(f".{_EXPORTS[name]}", __name__), name)
    raise AttributeError(f"module 'cell' has no attribute '{name}'")
