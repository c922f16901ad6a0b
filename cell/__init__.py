"""The simulated assembly cell: a pymunk SCARA robot, sensors, elementary operations, faults."""
from .errors import CellError, ConditionError, FaultError, LayoutError, OperationError, RenderError, WorkspaceError
from .kinematics import Pose
from .layout import Layout, load_layout
from .monitor import Monitor, compile_condition
from .server import OperationalServer, OperationResult

__all__ = ["CellError", "ConditionError", "FaultError", "LayoutError", "OperationError", "RenderError",
           "WorkspaceError", "Pose", "Layout", "load_layout", "Monitor", "compile_condition",
           "OperationalServer", "OperationResult"]
