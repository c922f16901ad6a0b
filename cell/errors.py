"""The cell's errors: one root class, `CellError`, for everything the cell refuses."""
from __future__ import annotations


class CellError(Exception):
    """Something the simulated cell cannot build, do or draw; the message names what."""


class LayoutError(CellError, ValueError):
    """A layout that cannot be built; the message names the source and the offending entry."""


class WorkspaceError(CellError, ValueError):
    """A target the arm cannot reach; the message names the target."""


class OperationError(CellError, ValueError):
    """An operation that cannot be asked (wrong resource, impossible here); nothing was changed."""


class ConditionError(CellError, ValueError):
    """A monitoring condition that cannot be evaluated; the message names the offending part."""


class FaultError(CellError, ValueError):
    """A fault that cannot be injected as asked; the message names it."""


class RenderError(CellError, RuntimeError):
    """A picture that cannot be made (missing optional dependency, bad input file)."""
