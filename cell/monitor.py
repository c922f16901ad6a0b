"""The low-level monitor: samples the sensors at a fixed rate into a ring buffer, evaluates conditions
given as data, and returns the trace around an event."""
from __future__ import annotations

import math
import operator
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import Any

import numpy as np

from skil.data import MEASURED_TRACES as CHANNELS
from skil.data import SAMPLES_PER_TRACE as TRACE_LENGTH

from .errors import ConditionError
from .sensors import ForceTorqueSensor
from .world import PROPRIOCEPTION, World

SIGNALS = CHANNELS + PROPRIOCEPTION   # what `Monitor.signals` holds per sample
DISCRETE_EVERY = 10        # the discrete sensors are polled every tenth force/torque sample

Reading = bool | float | str | None   # a discrete sensor's: presence, jaw width (mm), tool, held object, ...
# the sensors' readings by name (presence:<resource>, tool_id, jaw, held, pallet:<system>, ...; the
# server's observe adds the pose, the wrench and what each camera sees): each of its own kind, JSON-like
Readings = dict[str, Any]

_OPS: dict[str, Callable[[Any, Any], bool]] = {">": operator.gt, ">=": operator.ge, "<": operator.lt,
                                               "<=": operator.le, "==": operator.eq, "!=": operator.ne}
_DERIVED = {"Fxy": (0, 1), "Fxyz": (0, 1, 2), "Txy": (3, 4), "Txyz": (3, 4, 5)}


@dataclass(frozen=True)
class Condition:
    """A compiled condition; `text` is how it reads."""
    text: str
    test: Callable[[Monitor], bool]
    discrete: bool

    def __call__(self, monitor: Monitor) -> bool:
        return self.test(monitor)


def compile_condition(spec: object) -> Condition:
    """Build a condition from data, e.g. {"sensor": "Fz", "op": ">", "value": 120}.

    Sensors: Fx..Tz, Fxy, Fxyz, Txy, Txyz (counts); a leading "d" (dFz, dFxy) means the change from the
    baseline taken when the operation started; "presence:<resource>", "tool_id", "jaw" (mm).
    Compound: {"any": [...]} and {"all": [...]}.
    """
    if not isinstance(spec, dict):
        raise ConditionError(f"condition {spec!r} is not an object")
    for key in ("any", "all"):
        if key in spec:
            parts = [compile_condition(s) for s in spec[key]]
            agg = any if key == "any" else all

            def test(m: Monitor, ps: list[Condition] = parts, a: Callable[[Iterable[object]], bool] = agg) -> bool:
                return a(p(m) for p in ps)

            return Condition(f" {key} ".join(f"({p.text})" for p in parts) or key, test,
                             any(p.discrete for p in parts))
    try:
        sensor, op, value = spec["sensor"], spec["op"], spec["value"]
    except KeyError as exc:
        raise ConditionError(f"condition {spec!r} lacks {exc}") from None
    if op not in _OPS:
        raise ConditionError(f"condition {spec!r}: unknown operator '{op}' (use one of {', '.join(_OPS)})")
    fn = _OPS[op]
    text = f"{sensor} {op} {value}"
    if sensor.startswith("presence:") or sensor in ("tool_id", "jaw"):
        return Condition(text, lambda m: fn(m.discrete(sensor), value), True)
    delta = sensor.startswith("d") and sensor[1:] in CHANNELS + tuple(_DERIVED)
    name = sensor[1:] if delta else sensor
    if name in CHANNELS:
        i = CHANNELS.index(name)
        if delta:
            return Condition(text, lambda m: fn(m.last[i] - m.base[i], value), False)
        return Condition(text, lambda m: fn(m.last[i], value), False)
    if name in _DERIVED:
        idx = list(_DERIVED[name])
        if delta:
            return Condition(text, lambda m: fn(math.sqrt(sum((m.last[k] - m.base[k]) ** 2 for k in idx)), value),
                             False)
        return Condition(text, lambda m: fn(math.sqrt(sum(m.last[k] ** 2 for k in idx)), value), False)
    raise ConditionError(f"condition {spec!r}: unknown sensor '{sensor}'")


class Monitor:
    """Ring buffer of force/torque samples (counts) with their times and the arm's proprioception
    (joints, rates, jaws: `world.PROPRIOCEPTION`) at each, and the discrete sensors."""

    def __init__(self, world: World, sensor: ForceTorqueSensor, capacity: int = 4096) -> None:
        self.world = world
        self.sensor = sensor
        self.capacity = capacity
        self.buffer = np.zeros((capacity, 6), dtype=np.int64)
        self.proprioception = np.zeros((capacity, len(PROPRIOCEPTION)))
        self.times = np.zeros(capacity)
        self.count = 0                       # samples taken since the start
        self.last = np.zeros(6)
        self.base = np.zeros(6)
        self._discrete: Readings = {}
        self.listeners: list[Callable[[Monitor], object]] = []      # called with the monitor after every sample
        self._poll_discrete()

    # ------------------------------------------------------------ sampling
    def sample(self) -> np.ndarray:
        """Advance the world one sensor period and record what the sensors say."""
        load = self.world.sample()
        counts = self.sensor.read(load, self.world.wrist.angle)
        k = self.count % self.capacity
        self.buffer[k] = counts
        self.proprioception[k] = self.world.proprioception()
        self.times[k] = self.world.t
        self.count += 1
        self.last = counts
        if self.count % DISCRETE_EVERY == 0:
            self._poll_discrete()
        for listener in self.listeners:
            listener(self)
        return counts

    def _poll_discrete(self) -> None:
        w = self.world
        d: Readings = {f"presence:{r}": w.presence(r) for r in w.layout.presence_sensors}
        d["tool_id"] = w.tool.name if w.tool else None
        d["jaw"] = round(w.jaw * 1000, 1) if w.tool else None
        d["held"] = w.held.name if w.held else None
        for r in w.layout.resources.values():
            if r.kind == "pallet_system":
                d[f"pallet:{r.name}"] = w.pallet
            elif r.kind == "fixture":
                d[f"fixture:{r.name}"] = w.fixture_product.get(r.name)
        self._discrete = d

    def discrete(self, name: str) -> Reading:
        """A discrete sensor's reading (polled at most DISCRETE_EVERY samples ago)."""
        if name not in self._discrete:
            self._poll_discrete()
        if name not in self._discrete:
            raise ConditionError(f"unknown discrete sensor '{name}'")
        return self._discrete[name]

    def query(self, name: str) -> Reading:
        """Answer a question about a sensor now (diagnosis): polls the discrete sensors afresh."""
        self._poll_discrete()
        if name in CHANNELS:
            return int(self.last[CHANNELS.index(name)])
        return self.discrete(name)

    def snapshot(self) -> Readings:
        self._poll_discrete()
        return dict(self._discrete)

    def set_baseline(self, samples: int = 5) -> None:
        """The reference for the d-conditions: the mean of the most recent samples."""
        n = min(samples, self.count, self.capacity)
        if n:
            self.base = self.window(self.count - n, self.count).mean(axis=0)
        else:
            self.base = np.zeros(6)

    def tare(self, samples: int = 5) -> None:
        """Zero the force/torque sensor on the mean of the most recent samples (the baseline and the
        last reading move with the zero, so the d-conditions keep their meaning)."""
        n = min(samples, self.count, self.capacity)
        change = self.sensor.tare(self.window(self.count - n, self.count).mean(axis=0))
        self.base = self.base + change
        self.last = self.last + change

    # ------------------------------------------------------------ traces
    def window(self, start: int, stop: int) -> np.ndarray:
        """Samples with absolute indices [start, stop) still in the ring buffer."""
        if start < max(0, self.count - self.capacity) or stop > self.count or start > stop:
            raise IndexError(f"samples {start}..{stop} are not in the buffer "
                             f"(it holds {max(0, self.count - self.capacity)}..{self.count})")
        idx = np.arange(start, stop) % self.capacity
        return self.buffer[idx].copy()

    def signals(self, start: int, stop: int) -> np.ndarray:
        """The multimodal signals of samples [start, stop): force/torque (counts) and proprioception,
        one row per sample (SIGNALS names the columns)."""
        self.window(start, stop)            # the same bounds check
        idx = np.arange(start, stop) % self.capacity
        return np.hstack([self.buffer[idx], self.proprioception[idx]])

    def trace(self, event: int, after: int = TRACE_LENGTH, before: int = 0) -> np.ndarray:
        """The samples around the event sample: `before` ones before it, `after` ones starting after it."""
        return self.window(event + 1 - before, event + 1 + after)
