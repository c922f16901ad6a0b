"""The elementary-operation vocabulary: what the planner's expansions yield and the cell executes.

An elementary operation is a small typed value, `ElementaryOperation(operation, resource,
arguments)`: `approach(sony_scara, [25, 405, 35, 0])` is
`ElementaryOperation("approach", "sony_scara", ((25, 405, 35, 0),))`. Arguments are names (str),
positions (tuples of four numbers: X, Y, Z in millimetres, roll in degrees) or trajectories
(tuples of positions one sensor period apart: what `follow` runs, a learned motion's rollout). What a kind of
resource offers, and the kind of each argument, is `OPERATIONS`; `is_number` says what counts as
a number in them.

What an operation did is an `Outcome` (an enum, with the reason text kept beside it in the
result): a success outcome says what was achieved, a failure outcome what stopped it.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from enum import Enum, StrEnum
from typing import TypeGuard

from .errors import OperationError

POSITION, NAME, TRAJECTORY = "position", "name", "trajectory"

Position = tuple[float, ...]            # X, Y, Z (mm), Roll (degrees)
Trajectory = tuple[Position, ...]       # positions one sensor period apart
Argument = str | float | Position | Trajectory

# resource kind -> operation -> the kinds of its arguments
OPERATIONS: dict[str, dict[str, tuple[str, ...]]] = {
    "robot": {"transfer": (POSITION,), "approach": (POSITION,), "depart": (POSITION,),
              "insert": (POSITION,), "follow": (TRAJECTORY,), "attach_tool": (NAME,), "detach_tool": (NAME,),
              "dwell": ()},
    "gripper": {"grasp": (NAME,), "ungrasp": (NAME,)},
    "feeder": {"feed": (NAME,)},
    "pallet_system": {"load_pallet": (NAME,), "unload_pallet": (NAME,)},
    "fixture": {"configure_fixture": (NAME,)},
}
# the robot's operations that move it: to their position, or along their trajectory to its end
MOTIONS = tuple(op for op, kinds in OPERATIONS["robot"].items() if kinds in ((POSITION,), (TRAJECTORY,)))


def goal_of(op: ElementaryOperation) -> Position | None:
    """Where a motion ends: its position, or its trajectory's last; None for a named target."""
    if op.operation not in MOTIONS or not op.arguments:
        return None
    target = op.arguments[0]
    if is_trajectory(target):
        return target[-1]
    return target if is_position(target) else None


def is_trajectory(value: object) -> TypeGuard[Trajectory]:
    """Whether an argument is a trajectory (a non-empty tuple of positions)."""
    return isinstance(value, tuple) and bool(value) and isinstance(value[0], tuple)


def is_position(value: object) -> TypeGuard[Position]:
    """Whether an argument is a position (a tuple of numbers, not a trajectory)."""
    return isinstance(value, tuple) and not is_trajectory(value)


def is_number(value: object) -> bool:
    """A finite int or float (not a bool): what a position's coordinates and numeric data are."""
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


@dataclass(frozen=True)
class ElementaryOperation:
    """One call to a resource's skill: `operation(resource, arguments...)`."""
    operation: str
    resource: str
    arguments: tuple[Argument, ...] = ()

    def __str__(self) -> str:
        return f"{self.operation}({', '.join([self.resource, *map(_text, self.arguments)])})"

    def _argument(self, index: int) -> Argument:
        if index >= len(self.arguments):
            raise OperationError(f"{self}: no argument {index + 1}")
        return self.arguments[index]

    def name_argument(self, index: int = 0) -> str:
        """The argument at `index`, a name (OperationError if it is none)."""
        value = self._argument(index)
        if not isinstance(value, str):
            raise OperationError(f"{self}: {_text(value)} is not a name")
        return value

    def position_argument(self, index: int = 0) -> Position:
        """The argument at `index`, a position (OperationError if it is none)."""
        value = self._argument(index)
        if not is_position(value):
            raise OperationError(f"{self}: {_text(value)} is not a position [X, Y, Z, Roll]")
        return value

    def trajectory_argument(self, index: int = 0) -> Trajectory:
        """The argument at `index`, a trajectory (OperationError if it is none)."""
        value = self._argument(index)
        if not is_trajectory(value):
            raise OperationError(f"{self}: {_text(value)} is not a trajectory")
        return value


def _text(argument: Argument) -> str:
    if is_trajectory(argument):
        return f"<trajectory of {len(argument)} points to {_text(argument[-1])}>"
    if isinstance(argument, tuple):
        return "[" + ", ".join(f"{v:g}" for v in argument) + "]"
    return str(argument)


class Outcome(Enum):
    """What an elementary operation did."""
    # successes
    COMPLETED = "completed"              # a motion reached its goal
    SEATED = "seated"                    # insert: the part reached its mating position and rests there
    HOLDING = "holding"                  # grasp: the named object is between the jaws
    RELEASED = "released"                # ungrasp: the named object was let go
    LOCKED = "locked"                    # attach_tool: the named tool is on the flange
    UNLOCKED = "unlocked"                # detach_tool: the tool is back in its place
    PRESENTED = "presented"              # feed: the named part is at the feeder
    PALLET_IN = "pallet_in"              # load_pallet
    PALLET_OUT = "pallet_out"            # unload_pallet
    CONFIGURED = "configured"            # configure_fixture
    # failures
    GUARD = "guard"                      # a guarded move stopped on its condition
    TIMEOUT = "timeout"                  # a guarded move did not get there in time
    NOT_SEATED = "not_seated"            # insert: the target was reached with nothing holding the part there
    NOTHING_GRASPED = "nothing_grasped"  # grasp: the jaws closed on nothing
    WRONG_OBJECT = "wrong_object"        # grasp/ungrasp: another object than the one named
    NOT_HOLDING = "not_holding"          # ungrasp: the jaws held nothing
    DROPPED = "dropped"                  # ungrasp: the part fell rather than resting where it was
    NO_TOOL = "no_tool"                  # attach_tool: the tool place is empty
    WRONG_TOOL = "wrong_tool"            # attach_tool: another tool than the one named
    OCCUPIED = "occupied"                # feed, load_pallet, configure_fixture: the place is taken
    STOCK_EMPTY = "stock_empty"          # feed: the feeder has no part left
    JAMMED = "jammed"                    # feed: the feeder is jammed

    @property
    def ok(self) -> bool:
        return self in SUCCESSES


class OperationStatus(StrEnum):
    """Whether an elementary operation got done (its outcome a success) or stopped."""
    DONE = "done"
    STOPPED = "stopped"


SUCCESSES = frozenset({Outcome.COMPLETED, Outcome.SEATED, Outcome.HOLDING, Outcome.RELEASED, Outcome.LOCKED,
                       Outcome.UNLOCKED, Outcome.PRESENTED, Outcome.PALLET_IN, Outcome.PALLET_OUT,
                       Outcome.CONFIGURED})
