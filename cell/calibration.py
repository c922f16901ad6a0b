"""The cell's trace-relevant physical parameters, read once from `calibration.json` beside this module.

What the knowledge base does not describe: the lumped dynamics of the wrist, the vertical contact
and servo, the controller's braking on a stop, the sensor's tare drift, and the physical ranges of
the injected faults (what a magnitude from 0 to 1 spans). The tool and part masses, the sensor's offsets and noise and
the vertical force limit stay frames of the knowledge base (`examples/cranfield/cell.golog`).
`benchmarks/calibrate.py` fits these parameters to the real UCI traces and rewrites the file only
when the fit improves its objective; `using(calibration)` lets it try one without the file.
"""
from __future__ import annotations

import json
import math
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import asdict, dataclass, fields, replace
from functools import cache
from pathlib import Path

from .errors import CellError

PATH = Path(__file__).with_name("calibration.json")


class CalibrationError(CellError, ValueError):
    """A calibration file that cannot be used; the message names the file, the key and the value."""


@dataclass(frozen=True)
class Calibration:
    """Trace-relevant physical parameters (SI units); their values are calibration.json's."""
    wrist_stiffness: float                   # N/m: lumped compliance of the arm and the sensor's flexure
    wrist_damping_ratio: float
    wrist_torsion_hz: float                  # the torsional mode about the vertical axis
    wrist_torsion_damping_ratio: float
    contact_stiffness: float                 # N/m, vertical penalty contact (surfaces, parts)
    contact_damping: float                   # N s/m at contact_stiffness (scaled by sqrt(k) for softer ones)
    servo_kp: float                          # N/m, z servo
    servo_kd: float                          # N s/m
    quill_mass: float                        # kg, the vertical axis's moving mass without the tool
    stop_time: float                         # s the controller's stop takes to bring the arm to rest along its path
    trip_time: float                         # s the vertical axis may push at its force limit before the overload stop
    offset_drift: float                      # counts, sd of the sensor's tare change between runs
    collision_mass_min: float                # kg, an unexpected object at magnitude 0 ...
    collision_mass_span: float               # ... plus this times the magnitude
    thrown_speed_min: float                  # m/s, a thrown object's speed towards the tool at magnitude 0 ...
    thrown_speed_span: float                 # ... plus this times the magnitude
    band_low: float                          # where up the tool (fraction of the tool's length) an object's
    band_high: float                         # top lies: drawn uniformly in [band_low, band_high]
    obstruction_log_k_min: float             # log10 N/m of an obstruction at magnitude 0 ...
    obstruction_log_k_span: float            # ... plus this times the magnitude
    front_log_k_min: float                   # log10 N/m of an object in front of a gripper going down, at magnitude 0 ...
    front_log_k_span: float                  # ... plus this times the magnitude
    obstruction_height_min: float            # m, an obstruction under a finger at magnitude 0 ...
    obstruction_height_span: float           # ... plus this times the magnitude
    obstruction_yield_min: float             # N a finger presses on an obstruction's edge before it slides off: at least ...
    obstruction_yield_span: float            # ... plus this times a uniform draw
    obstruction_give_max: float              # m an obstruction under a held part may give, lying tilted (uniform up to this) ...
    obstruction_give_load: float             # ... resisting with up to this load (N) before it lies flat and bears
    obstruction_offset_max: float            # m off the held part's centre an obstruction under it lies at most (uniform)
    obstruction_slope_max: float             # sideways push per newton down of a tilted obstruction's top (uniform up to this)

    def __post_init__(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v < 0:
                raise CalibrationError(f"calibration parameter '{f.name}' must be a finite number >= 0, not {v!r}")
        if not self.band_low <= self.band_high <= 1.0:
            raise CalibrationError(f"calibration: band_low ({self.band_low}) <= band_high ({self.band_high}) <= 1 "
                                   "does not hold")

    def as_dict(self) -> dict[str, float]:
        return asdict(self)

    def with_values(self, values: dict[str, float]) -> Calibration:
        """A copy with some parameters changed (CalibrationError naming an unknown one)."""
        unknown = sorted(set(values) - set(NAMES))
        if unknown:
            raise CalibrationError(f"unknown calibration parameter '{unknown[0]}' (parameters: {', '.join(NAMES)})")
        return replace(self, **values)


NAMES = tuple(f.name for f in fields(Calibration))


def load(path: str | Path = PATH) -> Calibration:
    """The calibration a file holds: {"parameters": {name: value, ...}, "fit": {...}} (every
    parameter named; "fit" records how the values were fitted and is not read)."""
    path = Path(path)
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except OSError as e:
        raise CalibrationError(f"{path}: cannot read the calibration file: {e.strerror}") from None
    except json.JSONDecodeError as e:
        raise CalibrationError(f"{path}:{e.lineno}:{e.colno}: not JSON: {e.msg}") from None
    params = data.get("parameters") if isinstance(data, dict) else None
    if not isinstance(params, dict):
        raise CalibrationError(f"{path}: expected an object with a \"parameters\" object")
    missing = [n for n in NAMES if n not in params]
    if missing:
        raise CalibrationError(f"{path}: parameter '{missing[0]}' is missing")
    unknown = sorted(set(params) - set(NAMES))
    if unknown:
        raise CalibrationError(f"{path}: unknown calibration parameter '{unknown[0]}' (parameters: {', '.join(NAMES)})")
    try:
        return Calibration(**{name: params[name] for name in NAMES})
    except CalibrationError as e:
        raise CalibrationError(f"{path}: {e}") from None


def save(calibration: Calibration, fit: dict[str, object], path: str | Path = PATH) -> None:
    """Write a calibration file (atomically) with the record of its fit."""
    from golog.files import write_atomically
    text = json.dumps({"parameters": calibration.as_dict(), "fit": fit}, indent=2) + "\n"
    write_atomically(Path(path), text)


_override: list[Calibration] = []


@cache
def _from_file() -> Calibration:
    return load(PATH)


def current() -> Calibration:
    """The calibration a new cell uses: the one `using` set, else the packaged file's (read once)."""
    return _override[-1] if _override else _from_file()


@contextmanager
def using(calibration: Calibration) -> Iterator[Calibration]:
    """Cells built inside the block use `calibration` (what the fitting script tries)."""
    _override.append(calibration)
    try:
        yield calibration
    finally:
        _override.pop()
