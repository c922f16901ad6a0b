"""The supervisor's errors: one root class, `SupervisorError`."""
from __future__ import annotations


class SupervisorError(Exception):
    """Something the supervisor cannot do; the message names what and where."""


class WorldModelError(SupervisorError, ValueError):
    """A knowledge base whose frames do not describe a cell the simulation can build."""


class DispatchError(SupervisorError):
    """A plan step the cell cannot execute; raised before that step, with nothing half done.

    `task_operation` and `elementary` name the step and the elementary operation concerned."""

    def __init__(self, task_operation: str, elementary: str, message: str):
        self.task_operation, self.elementary = task_operation, elementary
        super().__init__(f"task operation {task_operation}, elementary operation {elementary}: {message}")


class ProfileError(SupervisorError, ValueError):
    """A monitoring profile frame of the knowledge base that cannot be read as one."""


class NodeError(SupervisorError, ValueError):
    """A motion node or an adaptation that cannot be made or used; nothing was changed."""
