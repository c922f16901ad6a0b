"""The simulated assembly cell: a pymunk SCARA robot, sensors, elementary operations, faults."""
from .kinematics import Pose, WorkspaceError
from .layout import Layout, LayoutError, load_layout
from .monitor import ConditionError, Monitor, compile_condition
from .server import OperationalServer, OperationError, OperationResult

__all__ = ["Pose", "WorkspaceError", "Layout", "LayoutError", "load_layout", "ConditionError", "Monitor",
           "compile_condition", "OperationalServer", "OperationError", "OperationResult"]
