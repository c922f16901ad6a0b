"""Sensor models: the wrist force/torque sensor (counts, noise, offsets) and the discrete sensors."""
from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING, TypedDict

import numpy as np

from .layout import CameraSpec, SensorSpec

if TYPE_CHECKING:
    from .world import World

NOISE_BLOCK = 512


class ForceTorqueSensor:
    """Turns the wrist load into integer counts as the real sensor's interface reports them.

    Frame: x along the tool, y to its right, z down (so the tool's weight reads positive Fz).
    One count is `force_resolution` newtons or `torque_resolution` newton metres.
    """

    def __init__(self, spec: SensorSpec, rng: np.random.Generator, drift: float = 0.6) -> None:
        self.spec = spec
        self.rng = rng
        scale = np.array([spec.force_resolution] * 3 + [spec.torque_resolution] * 3)
        self.inv_scale = 1.0 / scale
        self.drift = drift
        self.offsets = np.asarray(spec.offsets) + rng.normal(0.0, drift, 6)   # tare drifts between runs
        self.noise = np.asarray(spec.noise)
        self._block = np.empty((0, 6))
        self._i = 0

    def _next_noise(self) -> np.ndarray:
        if self._i >= len(self._block):
            self._block = self.rng.normal(0.0, 1.0, (NOISE_BLOCK, 6)) * self.noise
            self._i = 0
        n = self._block[self._i]
        self._i += 1
        return n

    def read(self, load: np.ndarray, tool_angle: float) -> np.ndarray:
        """Counts for a load given in world axes: (Fx, Fy, Fz_down, Mx, My, Mz)."""
        c, s = math.cos(tool_angle), math.sin(tool_angle)
        fx, fy, fz, mx, my, mz = load
        v = np.array([fx * c + fy * s, fx * s - fy * c, fz, mx * c + my * s, mx * s - my * c, -mz])
        return np.rint(v * self.inv_scale + self.offsets + self._next_noise()).astype(np.int64)

    def tare(self, counts: np.ndarray) -> np.ndarray:
        """Zero the sensor on `counts` (a mean of readings at rest), as the controller does: the
        load then read reads 0, up to a drift of the new zero; returns the change of the zero."""
        change = -np.asarray(counts, float) + self.rng.normal(0.0, self.drift, 6)
        self.offsets = self.offsets + change
        return change

    def to_si(self, counts: np.ndarray) -> np.ndarray:
        """Counts back to newtons and newton metres (offsets removed)."""
        return (np.asarray(counts, float) - self.offsets) / self.inv_scale


class CameraView(TypedDict):
    """What a camera sees: the loose parts [name, X, Y, Z, Roll] by name, and how many foreign objects."""
    loose_parts: list[list[str | float]]
    foreign_objects: int


class Camera:
    """A camera over the table that recognises the loose parts of the product (neither held, nor in
    a pocket, nor mated) in its view and tells where each lies: [name, X, Y, Z, Roll] with the
    position of the part's bottom centre in mm and the roll in degrees, to its noise. Foreign
    objects in its view are counted, not recognised."""

    def __init__(self, spec: CameraSpec, rng: np.random.Generator) -> None:
        self.spec = spec
        self.rng = rng

    def _in_view(self, position: Sequence[float]) -> bool:
        (x0, x1), (y0, y1) = self.spec.view
        return x0 <= position[0] <= x1 and y0 <= position[1] <= y1

    def look(self, world: World) -> CameraView:
        """{"loose_parts": [[name, X, Y, Z, Roll], ...] by name, "foreign_objects": count}."""
        seen: list[list[str | float]] = []
        for name in sorted(world.parts):
            part = world.parts[name]
            if part.state not in ("free", "fallen") or not self._in_view(part.position):
                continue
            x, y = part.position
            dx, dy = (float(v) for v in self.rng.normal(0.0, self.spec.position_noise, 2))
            roll = math.degrees(part.body.angle + float(self.rng.normal(0.0, self.spec.angle_noise)))
            seen.append([name, round((x + dx) * 1000, 1), round((y + dy) * 1000, 1),
                         round(float(part.entity.zlo) * 1000, 1), round((roll + 180.0) % 360.0 - 180.0, 1)])
        foreign = sum(self._in_view(o.position) for o in world.obstacles.values())
        return {"loose_parts": seen, "foreign_objects": foreign}
