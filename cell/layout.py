"""The cell's layout as plain data: robot, sensor, tools, resources, pallets, part types, fits.

A layout is built from a dictionary (`layout_from_dict`), in millimetres as the knowledge base
holds the cell; the loaded layout is in metres. The supervisor builds that dictionary from the
knowledge base's frames (recovery_ebl.world_model), so the cell knows nothing of frames or plans;
`cell/layouts/cranfield.json` is that dictionary for the Cranfield cell, generated from the
knowledge base (`python -m recovery_ebl layout`), never edited by hand.

A layout that describes an impossible cell is refused with a LayoutError naming the entry (the
entries carry the knowledge base's frame names): overlapping stations, a station, a pallet slot or
a tool place out of the arm's reach, a pallet slot outside its pallet, a part too large for its
feeder, a hole outside its part, an unknown reference.
"""
from __future__ import annotations

import json
import math
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from functools import lru_cache
from importlib import resources as _resources
from pathlib import Path
from typing import Any

from .errors import LayoutError

MM = 1e-3
STATION_KINDS = ("tool_place", "fixture", "feeder", "pallet_system", "buffer", "discard_bin")


@dataclass(frozen=True)
class RobotSpec:
    name: str
    base: tuple[float, float]
    links: tuple[float, float]
    link_masses: tuple[float, float]
    joint_limits: tuple[tuple[float, float], tuple[float, float]]
    torque_limits: tuple[float, float]
    z_range: tuple[float, float]
    z_force_limit: float
    flange_mass: float
    safe_z: float                  # the travel height
    home: tuple[float, float, float, float]   # x, y, z (m), roll (rad)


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
    finger_length: float = 0.025
    finger_radius: float = 0.005


@dataclass(frozen=True)
class ResourceSpec:
    name: str
    kind: str                      # one of STATION_KINDS
    center: tuple[float, float]
    size: tuple[float, float]
    height: float
    part_type: str | None = None   # feeder: what it feeds
    stock: int = 0                 # feeder: how many parts it holds
    inside: str | None = None      # tool place: its magazine
    pallets: tuple[str, ...] = ()  # pallet system: the pallets it handles


@dataclass(frozen=True)
class PalletSpec:
    name: str
    system: str
    size: tuple[float, float]
    height: float
    slots: dict[str, tuple[float, float]]


@dataclass(frozen=True)
class Hole:
    x: float
    y: float
    depth: float


@dataclass(frozen=True)
class PartType:
    name: str
    shape: str                     # box or cylinder
    size: tuple[float, float]      # box: length, width; cylinder: diameter, diameter
    height: float
    mass: float
    tool: str
    grasp_width: float
    grasp_height: float = 0.0      # tool centre point above the part's bottom when grasped
    holes: dict[str, Hole] = field(default_factory=dict)
    axial_hole_depth: float = 0.0  # a hole down the part's own axis from its top (0: none)

    @property
    def radius(self) -> float:
        """Radius of the footprint's bounding circle."""
        return 0.5 * math.hypot(*self.size) if self.shape == "box" else 0.5 * self.size[0]


@dataclass(frozen=True)
class Fit:
    part: str
    into: str
    clearance: float               # diametral


@dataclass(frozen=True)
class ObjectSpec:
    name: str
    type: str
    at: str                        # its pallet


@dataclass(frozen=True)
class CameraSpec:
    """A fixed camera looking down at the table: the loose parts in its view, where they lie."""
    name: str
    view: tuple[tuple[float, float], tuple[float, float]]   # (x0, x1), (y0, y1), m
    position_noise: float          # m, standard deviation
    angle_noise: float             # rad, standard deviation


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
    cameras: tuple[CameraSpec, ...] = ()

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

    def pallet_system(self, pallet: str) -> ResourceSpec:
        return self.resources[self.pallets[pallet].system]

    def slot_xy(self, pallet: str, obj: str) -> tuple[float, float]:
        """Where an object of a pallet lies (world, m) when the pallet is in its system."""
        system = self.pallet_system(pallet)
        dx, dy = self.pallets[pallet].slots[obj]
        return system.center[0] + dx, system.center[1] + dy


Box = tuple[float, float, float, float]      # x0, x1, y0, y1


def _pair(v: Sequence[float], scale: float = MM) -> tuple[float, float]:
    return (float(v[0]) * scale, float(v[1]) * scale)


def _build(raw: Mapping[str, Any], source: str) -> Layout:
    """The layout of plain data (parsed JSON, or the knowledge base's description of the cell)."""
    try:
        r = raw["robot"]
        home = r["home"]
        first_joint, second_joint = r["joint_limits_deg"]
        robot = RobotSpec(
            name=r["name"], base=_pair(r["base"]), links=_pair(r["links"]),
            link_masses=_pair(r.get("link_masses", (8.0, 4.0)), 1.0),
            joint_limits=(_pair(first_joint, math.pi / 180), _pair(second_joint, math.pi / 180)),
            torque_limits=_pair(r["torque_limits"], 1.0), z_range=_pair(r["z_range"]),
            z_force_limit=float(r["z_force_limit"]), flange_mass=float(r["flange_mass"]),
            safe_z=float(r["travel_height"]) * MM,
            home=(home[0] * MM, home[1] * MM, home[2] * MM, math.radians(home[3])))
        s = raw["sensor"]
        sensor = SensorSpec(s["name"], float(s["rate_hz"]), float(s["force_resolution"]),
                            float(s["torque_resolution"]), tuple(map(float, s["offsets"])),
                            tuple(map(float, s["noise"])))
        tools = {t["name"]: ToolSpec(t["name"], t["tcp"] * MM, float(t["mass"]), t["radius"] * MM,
                                     _pair(t["jaw"]), float(t["grip_force"]), float(t["friction"]),
                                     t["place"], t.get("finger_length", 25) * MM, t.get("finger_radius", 5) * MM)
                 for t in raw["tools"]}
        res: dict[str, ResourceSpec] = {}
        for e in raw["resources"]:
            res[e["name"]] = ResourceSpec(
                e["name"], e["kind"], _pair(e["center"]), _pair(e["size"]), e["height"] * MM,
                e.get("part_type"), int(e.get("stock", 0)), e.get("in"), tuple(e.get("pallets", ())))
        pallets = {p["name"]: PalletSpec(p["name"], p["system"], _pair(p["size"]), p["height"] * MM,
                                         {k: _pair(v) for k, v in p["slots"].items()})
                   for p in raw["pallets"]}
        types: dict[str, PartType] = {}
        for name, t in raw["part_types"].items():
            size = _pair(t["size"]) if t["shape"] == "box" else (t["diameter"] * MM, t["diameter"] * MM)
            holes = {k: Hole(v[0] * MM, v[1] * MM, v[2] * MM) for k, v in t.get("holes", {}).items()}
            types[name] = PartType(name, t["shape"], size, t["height"] * MM, float(t["mass"]), t["tool"],
                                   t["grasp_width"] * MM, t.get("grasp_height", 0) * MM, holes,
                                   t.get("axial_hole_depth", 0) * MM)
        fits = {(f["part"], f["into"]): Fit(f["part"], f["into"], f["clearance"] * MM) for f in raw["fits"]}
        objects = {o["name"]: ObjectSpec(o["name"], o["type"], o["at"]) for o in raw["objects"]}
        table = (_pair(raw["table"]["x"]), _pair(raw["table"]["y"]))
        cameras = tuple(CameraSpec(c["name"], (_pair(c["view"]["x"]), _pair(c["view"]["y"])),
                                   float(c["noise"][0]) * MM, math.radians(float(c["noise"][1])))
                        for c in raw.get("cameras", ()))
        layout = Layout(raw.get("name", Path(source).stem), source, table, robot, sensor, tools, res,
                        pallets, types, fits, objects, tuple(raw.get("presence_sensors", ())), cameras)
    except KeyError as exc:
        raise LayoutError(f"{source}: missing key {exc}") from None
    except (TypeError, ValueError, IndexError, AttributeError) as exc:
        raise LayoutError(f"{source}: malformed entry ({exc})") from None
    _validate(layout)
    return layout


def _box(center: Sequence[float], size: Sequence[float]) -> Box:
    return (center[0] - size[0] / 2, center[0] + size[0] / 2, center[1] - size[1] / 2, center[1] + size[1] / 2)


def _overlap(a: Box, b: Box) -> bool:
    return a[0] < b[1] and b[0] < a[1] and a[2] < b[3] and b[2] < a[3]


def _inside(inner: Box, outer: Box) -> bool:
    return outer[0] <= inner[0] and inner[1] <= outer[1] and outer[2] <= inner[2] and inner[3] <= outer[3]


def _validate(layout: Layout) -> None:
    src = layout.source

    def where(section: str, name: str) -> str:
        return f"{src}: {section} '{name}'"

    for t in layout.tools.values():
        if t.place not in layout.resources or layout.resources[t.place].kind != "tool_place":
            raise LayoutError(f"{where('tool', t.name)}: tool place '{t.place}' is not a tool_place")
        if not 0 < t.jaw[0] <= t.jaw[1]:
            raise LayoutError(f"{where('tool', t.name)}: jaw range {t.jaw} is not 0 < min <= max")
    robot = layout.robot
    hx, hy, hz, _ = robot.home
    if not layout.reachable(hx, hy) or not robot.z_range[0] <= hz <= robot.z_range[1]:
        raise LayoutError(f"{where('robot', robot.name)}: home position {_mm((hx, hy, hz))} is out of its reach "
                          "or vertical stroke")
    if not robot.z_range[0] <= robot.safe_z <= robot.z_range[1]:
        raise LayoutError(f"{where('robot', robot.name)}: travel height {robot.safe_z * 1000:g} mm is outside its "
                          "vertical stroke")
    stations = list(layout.resources.values())
    for e in stations:
        if e.kind not in STATION_KINDS:
            raise LayoutError(f"{where('resource', e.name)}: unknown kind '{e.kind}' (kinds: {', '.join(STATION_KINDS)})")
        if not layout.on_table(*e.center):
            raise LayoutError(f"{where('resource', e.name)}: centre {_mm(e.center)} is off the table")
        if not layout.reachable(*e.center):
            raise LayoutError(f"{where('resource', e.name)}: centre {_mm(e.center)} is out of the robot's reach")
        if e.part_type and e.part_type not in layout.part_types:
            raise LayoutError(f"{where('resource', e.name)}: unknown part type '{e.part_type}'")
        if e.kind == "feeder":
            if e.part_type is None:
                raise LayoutError(f"{where('resource', e.name)}: a feeder needs the part type it feeds")
            part = layout.part_types[e.part_type]
            if part.size[0] > e.size[0] or part.size[1] > e.size[1]:
                raise LayoutError(f"{where('resource', e.name)}: a {part.name} ({_mm(part.size)}) does not fit "
                                  f"on its top ({_mm(e.size)})")
        for p in e.pallets:
            if p not in layout.pallets:
                raise LayoutError(f"{where('resource', e.name)}: unknown pallet '{p}'")
    order = {e.name: i for i, e in enumerate(stations)}
    _refuse_overlaps(sorted((_box(e.center, e.size), e.name) for e in stations),
                     lambda a, b: f"{where('resource', max(a, b, key=order.__getitem__))}: its footprint overlaps "
                                  f"that of '{min(a, b, key=order.__getitem__)}'")
    for pt in layout.part_types.values():
        if pt.tool not in layout.tools:
            raise LayoutError(f"{where('part type', pt.name)}: unknown tool '{pt.tool}'")
        if pt.shape not in ("box", "cylinder"):
            raise LayoutError(f"{where('part type', pt.name)}: shape '{pt.shape}' is neither box nor cylinder")
        tool = layout.tools[pt.tool]
        if not tool.jaw[0] <= pt.grasp_width <= tool.jaw[1]:
            raise LayoutError(f"{where('part type', pt.name)}: grasp width {pt.grasp_width * 1000:g} mm is outside "
                              f"the jaw range of '{tool.name}'")
        for hole, h in pt.holes.items():
            if not _inside(_box((h.x, h.y), (0, 0)), _box((0, 0), pt.size)):
                raise LayoutError(f"{where('part type', pt.name)}: hole '{hole}' at {_mm((h.x, h.y))} is outside the part")
    for (held, into) in layout.fits:
        if held not in layout.part_types or into not in layout.part_types:
            raise LayoutError(f"{where('fit', held + ' into ' + into)}: unknown part type")
    for spec in layout.pallets.values():
        system = layout.resources.get(spec.system)
        if system is None or system.kind != "pallet_system":
            raise LayoutError(f"{where('pallet', spec.name)}: '{spec.system}' is not a pallet system")
        if spec.name not in system.pallets:
            raise LayoutError(f"{where('pallet', spec.name)}: pallet system '{spec.system}' does not list it")
    for o in layout.objects.values():
        if o.type not in layout.part_types:
            raise LayoutError(f"{where('object', o.name)}: unknown part type '{o.type}'")
        pallet = layout.pallets.get(o.at)
        if pallet is None:
            raise LayoutError(f"{where('object', o.name)}: unknown pallet '{o.at}'")
        if o.name not in pallet.slots:
            raise LayoutError(f"{where('object', o.name)}: no slot for it in pallet '{o.at}'")
        footprint = _box(pallet.slots[o.name], layout.part_types[o.type].size)
        if not _inside(footprint, _box((0, 0), pallet.size)):
            raise LayoutError(f"{where('object', o.name)}: its slot {_mm(pallet.slots[o.name])} in pallet '{o.at}' "
                              "is outside the pallet")
        if not layout.reachable(*layout.slot_xy(o.at, o.name)):
            raise LayoutError(f"{where('object', o.name)}: its slot in pallet '{o.at}' is out of the robot's reach")
    for pallet in layout.pallets.values():
        boxes = sorted((_box(pallet.slots[o.name], layout.part_types[o.type].size), o.name)
                       for o in layout.objects.values() if o.at == pallet.name)

        def overlap(a: str, b: str, pallet_name: str = pallet.name) -> str:
            return f"{where('object', b)}: it overlaps object '{a}' in pallet '{pallet_name}'"

        _refuse_overlaps(boxes, overlap)
    for n in layout.presence_sensors:
        if n not in layout.resources:
            raise LayoutError(f"{where('presence sensor', n)}: no such resource")
    for c in layout.cameras:
        (x0, x1), (y0, y1) = c.view
        if not (x0 < x1 and y0 < y1):
            raise LayoutError(f"{where('camera', c.name)}: its view {_mm(c.view[0])} x {_mm(c.view[1])} is empty")
        if not (c.position_noise >= 0 and c.angle_noise >= 0):
            raise LayoutError(f"{where('camera', c.name)}: negative noise")


def _refuse_overlaps(boxes: Iterable[tuple[Box, str]], message: Callable[[str, str], str]) -> None:
    """Raise a LayoutError (message(a, b)) for the first two overlapping boxes; `boxes` are
    ((x0, x1, y0, y1), name) sorted by x0, swept along x so that this is not quadratic."""
    active: list[tuple[Box, str]] = []
    for box, name in boxes:
        active = [(b, n) for b, n in active if b[1] > box[0]]
        for other, other_name in active:
            if _overlap(box, other):
                raise LayoutError(message(other_name, name))
        active.append((box, name))


def _mm(pair: Iterable[float]) -> str:
    return "(" + ", ".join(f"{v * 1000:g}" for v in pair) + ") mm"


@lru_cache(maxsize=1)
def _packaged() -> Layout:
    text = _resources.files("cell").joinpath("layouts/cranfield.json").read_text()
    return _parse(text, "cell/layouts/cranfield.json")


def load_layout(path: str | Path | None = None) -> Layout:
    """Read a layout file (JSON); without a path, the packaged Cranfield cell (read once)."""
    if path is None:
        return _packaged()
    try:
        text = Path(path).read_text()
    except OSError as exc:
        raise LayoutError(f"{path}: cannot read ({exc.strerror})") from None
    except UnicodeDecodeError as exc:
        raise LayoutError(f"{path}: not UTF-8 text (byte {exc.start})") from None
    return _parse(text, str(path))


def _parse(text: str, source: str) -> Layout:
    try:
        raw = json.loads(text)
    except json.JSONDecodeError as exc:
        raise LayoutError(f"{source}:{exc.lineno}:{exc.colno}: {exc.msg}") from None
    if not isinstance(raw, dict):
        raise LayoutError(f"{source}: a layout is a JSON object")
    return _build(raw, source)


def layout_from_dict(raw: Mapping[str, Any], source: str = "<dict>") -> Layout:
    """Build a layout from plain data (the schema of the layout files)."""
    return _build(raw, source)
