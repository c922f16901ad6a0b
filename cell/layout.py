"""The cell's layout read from a data file: robot, sensor, tools, resources, pallets, part types, fits.

The file is in millimetres (as the original cell models); the loaded layout is in metres.
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from functools import lru_cache
from importlib import resources as _resources
from pathlib import Path

from .errors import LayoutError

MM = 1e-3


@dataclass(frozen=True)
class RobotSpec:
    name: str
    base: tuple[float, float]
    links: tuple[float, float]
    joint_limits: tuple[tuple[float, float], tuple[float, float]]
    torque_limits: tuple[float, float]
    z_range: tuple[float, float]
    z_force_limit: float
    flange_mass: float
    safe_z: float


@dataclass(frozen=True)
class SensorSpec:
    name: str
    rate_hz: float
    force_resolution: float
    torque_resolution: float
    offsets: tuple[float, ...]
    noise: tuple[float, ...]


@dataclass(frozen=True)
class ToolSpec:
    name: str
    tcp: float
    mass: float
    radius: float
    jaw: tuple[float, float]
    grip_force: float
    friction: float
    place: str


@dataclass(frozen=True)
class ResourceSpec:
    name: str
    kind: str
    center: tuple[float, float]
    size: tuple[float, float]
    height: float
    part_type: str | None = None
    stock: int = 0
    inside: str | None = None
    pallets: tuple[str, ...] = ()
    current: str | None = None


@dataclass(frozen=True)
class PalletSpec:
    name: str
    size: tuple[float, float]
    height: float
    slots: dict[str, tuple[float, float]]


@dataclass(frozen=True)
class PartType:
    name: str
    shape: str
    size: tuple[float, float]
    height: float
    mass: float
    tool: str
    grasp_width: float
    holes: dict[str, tuple[float, float]] = field(default_factory=dict)
    axial_hole: bool = False       # a hole along its own axis (a peg for its pin, the lever)

    @property
    def radius(self) -> float:
        """Radius of the footprint's bounding circle."""
        return 0.5 * math.hypot(*self.size) if self.shape == "box" else 0.5 * self.size[0]


@dataclass(frozen=True)
class Fit:
    part: str
    into: str
    clearance: float
    depth: float


@dataclass(frozen=True)
class ObjectSpec:
    name: str
    type: str
    at: str


@dataclass(frozen=True)
class Layout:
    name: str
    source: str
    table: tuple[tuple[float, float], tuple[float, float]]
    robot: RobotSpec
    sensor: SensorSpec
    tools: dict[str, ToolSpec]
    resources: dict[str, ResourceSpec]
    pallets: dict[str, PalletSpec]
    part_types: dict[str, PartType]
    fits: dict[tuple[str, str], Fit]
    objects: dict[str, ObjectSpec]
    presence_sensors: tuple[str, ...]

    def reachable(self, x: float, y: float) -> bool:
        """Whether the arm can put its wrist at (x, y) within its joint limits."""
        from .kinematics import Scara, WorkspaceError
        try:
            Scara(self.robot).inverse(x, y)
        except WorkspaceError:
            return False
        return True

    def on_table(self, x: float, y: float, margin: float = 0.0) -> bool:
        (x0, x1), (y0, y1) = self.table
        return x0 + margin <= x <= x1 - margin and y0 + margin <= y <= y1 - margin


def _pair(v, scale=MM):
    return (float(v[0]) * scale, float(v[1]) * scale)


def _build(raw: dict, source: str) -> Layout:
    def where(section, name=None):
        return f"{source}: {section}" + (f" '{name}'" if name else "")

    try:
        r = raw["robot"]
        robot = RobotSpec(
            name=r["name"], base=_pair(r["base"]), links=_pair(r["links"]),
            joint_limits=tuple(_pair(lim, math.pi / 180) for lim in r["joint_limits_deg"]),
            torque_limits=_pair(r["torque_limits"], 1.0), z_range=_pair(r["z_range"]),
            z_force_limit=float(r["z_force_limit"]), flange_mass=float(r["flange_mass"]),
            safe_z=float(r["safe_z"]) * MM)
        s = raw["sensor"]
        sensor = SensorSpec(s["name"], float(s["rate_hz"]), float(s["force_resolution"]),
                            float(s["torque_resolution"]), tuple(map(float, s["offsets"])),
                            tuple(map(float, s["noise"])))
        tools = {t["name"]: ToolSpec(t["name"], t["tcp"] * MM, float(t["mass"]), t["radius"] * MM,
                                     _pair(t["jaw"]), float(t["grip_force"]), float(t["friction"]),
                                     t["place"]) for t in raw["tools"]}
        res = {}
        for e in raw["resources"]:
            res[e["name"]] = ResourceSpec(
                e["name"], e["kind"], _pair(e["center"]), _pair(e["size"]), e["height"] * MM,
                e.get("part_type"), int(e.get("stock", 0)), e.get("in"), tuple(e.get("pallets", ())),
                e.get("current"))
        pallets = {p["name"]: PalletSpec(p["name"], _pair(p["size"]), p["height"] * MM,
                                         {k: _pair(v) for k, v in p["slots"].items()})
                   for p in raw["pallets"]}
        types = {}
        for name, t in raw["part_types"].items():
            size = _pair(t["size"]) if t["shape"] == "box" else (t["diameter"] * MM, t["diameter"] * MM)
            types[name] = PartType(name, t["shape"], size, t["height"] * MM, float(t["mass"]), t["tool"],
                                   t["grasp_width"] * MM, {k: _pair(v) for k, v in t.get("holes", {}).items()},
                                   bool(t.get("axial_hole", False)))
        fits = {(f["part"], f["into"]): Fit(f["part"], f["into"], f["clearance"] * MM, f["depth"] * MM)
                for f in raw["fits"]}
        objects = {o["name"]: ObjectSpec(o["name"], o["type"], o["at"]) for o in raw["objects"]}
        table = (_pair(raw["table"]["x"]), _pair(raw["table"]["y"]))
        layout = Layout(raw.get("name", Path(source).stem), source, table, robot, sensor, tools, res,
                        pallets, types, fits, objects, tuple(raw.get("presence_sensors", ())))
    except KeyError as exc:
        raise LayoutError(f"{source}: missing key {exc}") from None
    except (TypeError, ValueError, IndexError) as exc:
        raise LayoutError(f"{source}: malformed entry ({exc})") from None
    _validate(layout, where)
    return layout


def _validate(layout: Layout, where) -> None:
    for t in layout.tools.values():
        if t.place not in layout.resources or layout.resources[t.place].kind != "tool_place":
            raise LayoutError(f"{where('tool', t.name)}: tool place '{t.place}' is not a tool_place")
    for e in layout.resources.values():
        if not layout.on_table(*e.center):
            raise LayoutError(f"{where('resource', e.name)}: centre {e.center} is off the table")
        if e.kind != "magazine" and not layout.reachable(*e.center):
            raise LayoutError(f"{where('resource', e.name)}: centre {e.center} is out of the robot's reach")
        if e.part_type and e.part_type not in layout.part_types:
            raise LayoutError(f"{where('resource', e.name)}: unknown part type '{e.part_type}'")
        for p in e.pallets:
            if p not in layout.pallets:
                raise LayoutError(f"{where('resource', e.name)}: unknown pallet '{p}'")
    for pt in layout.part_types.values():
        if pt.tool not in layout.tools:
            raise LayoutError(f"{where('part type', pt.name)}: unknown tool '{pt.tool}'")
    for (part, into) in layout.fits:
        if part not in layout.part_types or into not in layout.part_types:
            raise LayoutError(f"{where('fit', part + ' into ' + into)}: unknown part type")
    for o in layout.objects.values():
        if o.type not in layout.part_types:
            raise LayoutError(f"{where('object', o.name)}: unknown part type '{o.type}'")
        if o.at not in layout.resources and o.at not in layout.pallets:
            raise LayoutError(f"{where('object', o.name)}: unknown place '{o.at}'")
    for n in layout.presence_sensors:
        if n not in layout.resources:
            raise LayoutError(f"{where('presence sensor', n)}: no such resource")


@lru_cache(maxsize=1)
def _packaged() -> Layout:
    text = _resources.files("cell").joinpath("layouts/cranfield.json").read_text()
    return _parse(text, "cell/layouts/cranfield.json")


def load_layout(path: str | Path | None = None) -> Layout:
    """Read a layout file (JSON); without a path, the packaged Cranfield cell (read once)."""
    if path is None:
        return _packaged()
    else:
        try:
            text = Path(path).read_text()
        except OSError as exc:
            raise LayoutError(f"{path}: cannot read ({exc.strerror})") from None
        except UnicodeDecodeError as exc:
            raise LayoutError(f"{path}: not UTF-8 text (byte {exc.start})") from None
        source = str(path)
    return _parse(text, source)


def _parse(text: str, source: str) -> Layout:
    try:
        raw = json.loads(text)
    except json.JSONDecodeError as exc:
        raise LayoutError(f"{source}:{exc.lineno}:{exc.colno}: {exc.msg}") from None
    return _build(raw, source)


def layout_from_dict(raw: dict, source: str = "<dict>") -> Layout:
    """Build a layout from an already parsed dictionary (same schema as the file)."""
    return _build(raw, source)
