"""The simulated assembly cell: a pymunk SCARA robot, sensors, elementary operations, faults.

The names below are imported when first used, so that `cell.operation` (the elementary-operation
vocabulary the planner yields) can be imported without loading the simulation."""
from __future__ import annotations

import importlib
from typing import TYPE_CHECKING

if TYPE_CHECKING:          # what the names below are, for the type checker (imported when first used)
    from .errors import CellError as CellError
    from .errors import ConditionError as ConditionError
    from .errors import FaultError as FaultError
    from .errors import LayoutError as LayoutError
    from .errors import OperationError as OperationError
    from .errors import RenderError as RenderError
    from .errors import WorkspaceError as WorkspaceError
    from .kinematics import Pose as Pose
    from .layout import Layout as Layout
    from .layout import load_layout as load_layout
    from .monitor import Monitor as Monitor
    from .monitor import compile_condition as compile_condition
    from .operation import ElementaryOperation as ElementaryOperation
    from .operation import Outcome as Outcome
    from .server import OperationalServer as OperationalServer
    from .server import OperationResult as OperationResult

_EXPORTS = {"CellError": "errors", "ConditionError": "errors", "FaultError": "errors", "LayoutError": "errors",
            "OperationError": "errors", "RenderError": "errors", "WorkspaceError": "errors", "Pose": "kinematics",
            "Layout": "layout", "load_layout": "layout", "Monitor": "monitor", "compile_condition": "monitor",
            "OperationalServer": "server", "OperationResult": "server",
            "ElementaryOperation": "operation", "Outcome": "operation"}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str) -> object:
    if name in _EXPORTS:
        return getattr(importlib.import_module(f".{_EXPORTS[name]}", __name__), name)
    raise AttributeError(f"module 'cell' has no attribute '{name}'")
