"""SCARA kinematics: forward and inverse kinematics of the two revolute joints, and the workspace."""
from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from .errors import WorkspaceError
from .layout import RobotSpec


@dataclass(frozen=True)
class Pose:
    """Tool centre point: x, y, z in metres (z above the table), theta in radians."""
    x: float
    y: float
    z: float
    theta: float = 0.0

    @classmethod
    def from_position(cls, position: Sequence[float]) -> Pose:
        """A pose from a knowledge-base position [X, Y, Z, Roll] (mm, degrees)."""
        x, y, z, roll = (float(v) for v in position)
        return cls(x / 1000, y / 1000, z / 1000, math.radians(roll))

    def position(self) -> tuple[float, float, float, float]:
        """The pose as a position (X, Y, Z, Roll) in mm and degrees, rounded to 0.01."""
        return (round(float(self.x) * 1000, 2), round(float(self.y) * 1000, 2), round(float(self.z) * 1000, 2),
                round(math.degrees(float(self.theta)), 2))      # Python floats: they go into golog terms

    def as_dict(self) -> dict[str, float]:
        return {"x": round(self.x, 5), "y": round(self.y, 5), "z": round(self.z, 5),
                "theta": round(self.theta, 5)}


class Scara:
    """Kinematic model of the arm described by a RobotSpec."""

    def __init__(self, spec: RobotSpec) -> None:
        self.spec = spec
        self.l1, self.l2 = spec.links
        self.bx, self.by = spec.base

    def forward(self, q1: float, q2: float) -> tuple[float, float]:
        x = self.bx + self.l1 * math.cos(q1) + self.l2 * math.cos(q1 + q2)
        y = self.by + self.l1 * math.sin(q1) + self.l2 * math.sin(q1 + q2)
        return x, y

    def elbow(self, q1: float) -> tuple[float, float]:
        return self.bx + self.l1 * math.cos(q1), self.by + self.l1 * math.sin(q1)

    def inverse(self, x: float, y: float, near: tuple[float, float] | None = None,
                what: str = "target") -> tuple[float, float]:
        """Joint angles putting the wrist at (x, y), the elbow solution nearest `near`."""
        dx, dy = x - self.bx, y - self.by
        c2 = (dx * dx + dy * dy - self.l1 ** 2 - self.l2 ** 2) / (2 * self.l1 * self.l2)
        if not -1.0 <= c2 <= 1.0:
            raise WorkspaceError(f"{what} ({x * 1000:.1f}, {y * 1000:.1f}) mm is out of the arm's reach")
        best = None
        for sign in (1.0, -1.0):
            q2 = sign * math.acos(c2)
            q1 = math.atan2(dy, dx) - math.atan2(self.l2 * math.sin(q2), self.l1 + self.l2 * math.cos(q2))
            q1 = math.atan2(math.sin(q1), math.cos(q1))
            if not self._within(q1, q2):
                continue
            cost = 0.0 if near is None else abs(q1 - near[0]) + abs(q2 - near[1])
            if near is None:
                cost = -sign  # prefer the right-handed elbow
            if best is None or cost < best[0]:
                best = (cost, q1, q2)
        if best is None:
            raise WorkspaceError(f"{what} ({x * 1000:.1f}, {y * 1000:.1f}) mm needs joint angles "
                                 "outside the joint limits")
        return best[1], best[2]

    def track(self, x: float, y: float, q2_now: float) -> tuple[float, float] | None:
        """Joint angles for (x, y) keeping the elbow on the side it is now (no limit check; None if
        unreachable). Used by the controller at every step, where speed matters."""
        dx, dy = x - self.bx, y - self.by
        c2 = (dx * dx + dy * dy - self.l1 * self.l1 - self.l2 * self.l2) / (2 * self.l1 * self.l2)
        if not -1.0 <= c2 <= 1.0:
            return None
        q2 = math.copysign(math.acos(c2), q2_now)
        q1 = math.atan2(dy, dx) - math.atan2(self.l2 * math.sin(q2), self.l1 + self.l2 * math.cos(q2))
        return math.atan2(math.sin(q1), math.cos(q1)), q2

    def _within(self, q1: float, q2: float) -> bool:
        (a0, a1), (b0, b1) = self.spec.joint_limits
        return a0 <= q1 <= a1 and b0 <= q2 <= b1

    def jacobian_inverse_times(self, q1: float, q2: float, vx: float, vy: float) -> tuple[float, float]:
        """Joint rates giving wrist velocity (vx, vy); zero near the singular stretched arm."""
        s1, c1 = math.sin(q1), math.cos(q1)
        s12, c12 = math.sin(q1 + q2), math.cos(q1 + q2)
        j11, j12 = -self.l1 * s1 - self.l2 * s12, -self.l2 * s12
        j21, j22 = self.l1 * c1 + self.l2 * c12, self.l2 * c12
        det = j11 * j22 - j12 * j21
        if abs(det) < 1e-6:
            return 0.0, 0.0
        return (j22 * vx - j12 * vy) / det, (-j21 * vx + j11 * vy) / det

    def check(self, pose: Pose, what: str = "target") -> None:
        """Raise WorkspaceError naming `what` if the pose is outside the workspace."""
        self.inverse(pose.x, pose.y, what=what)
        z0, z1 = self.spec.z_range
        if not z0 - 1e-9 <= pose.z <= z1 + 1e-9:
            raise WorkspaceError(f"{what} z = {pose.z * 1000:.1f} mm is outside the vertical stroke "
                                 f"[{z0 * 1000:.0f}, {z1 * 1000:.0f}] mm")
