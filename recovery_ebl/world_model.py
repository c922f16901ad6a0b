"""One world model: the simulated cell is built from the knowledge base's frames.

`cell_description(kb)` reads the cell's frames (robot, wrist sensor, grippers, tool places,
fixture, feeders, pallet system and pallets with their objects, buffer, part types with their
geometry and fits, presence sensors) into the plain data that `cell.layout.layout_from_dict`
builds a cell from; `build_cell(kb, seed)` does both. The knowledge base is the only truth: the
packaged `cell/layouts/cranfield.json` is this data for the Cranfield knowledge base, written by
`python -m recovery_ebl layout` and checked by the tests to be current.

A frame that lacks a slot the cell needs, or holds a value of the wrong kind, is refused with a
WorldModelError naming the frame and the slot; an impossible cell (overlapping stations, a slot
outside its pallet, ...) is refused by the layout with the frame's name.
"""
from __future__ import annotations

import hashlib
import json
from collections.abc import Callable, Iterable
from typing import Literal, NotRequired, TypedDict, overload

from cell.layout import STATION_KINDS, Layout, layout_from_dict
from cell.operation import is_number
from cell.server import OperationalServer
from golog.kb import KnowledgeBase
from golog.terms import Struct, Term, deref, list_items
from golog.writer import atom_text, term_to_text

from .errors import WorldModelError

HOLDING = ("object_in_robot", "object_displaced_in_robot")     # the state facts that say the robot holds an object


def held_in(state: Iterable[tuple]) -> str | None:
    """The object the robot holds in a planning state."""
    return next((f[1] for f in state if f[0] in HOLDING), None)


def plain(term: Term | None) -> object:
    """A golog term as Python data: lists as lists, atoms as str, numbers as numbers, compound
    terms as tuples (name, arguments...); None (a slot without a value) as None."""
    if term is None:
        return None
    term = deref(term)
    items = list_items(term)
    if items is not None:
        return [plain(t) for t in items]
    if isinstance(term, Struct):
        return (term.name, *(plain(a) for a in term.args))
    return term


Kind = Literal["any", "number", "pair", "position", "numbers", "atom", "limits"]


class CellDescription(TypedDict):
    """The cell as plain data, in the layout files' schema (cell.layout.layout_from_dict builds it):
    millimetres, kilograms, newtons; angles in degrees."""
    name: str
    units: str
    table: dict[str, list[float]]
    robot: dict[str, object]
    sensor: dict[str, object]
    tools: list[dict[str, object]]
    resources: list[dict[str, object]]
    pallets: list[dict[str, object]]
    part_types: dict[str, dict[str, object]]
    fits: list[dict[str, object]]
    objects: list[dict[str, object]]
    presence_sensors: list[object]
    cameras: NotRequired[list[dict[str, object]]]


class _Frames:
    """Reads slots of the knowledge base's frames, naming the frame and slot when one is wrong."""

    def __init__(self, kb: KnowledgeBase, source: str) -> None:
        self.kb, self.source = kb, source

    @overload
    def value(self, frame: str, slot: str, kind: Literal["number"], default: float | None = None) -> float: ...

    @overload
    def value(self, frame: str, slot: str, kind: Literal["atom"], default: str | None = None) -> str: ...

    @overload
    def value(self, frame: str, slot: str, kind: Literal["pair", "position", "numbers"]) -> list[float]: ...

    @overload
    def value(self, frame: str, slot: str, kind: Literal["limits"]) -> list[list[float]]: ...

    @overload
    def value(self, frame: str, slot: str, kind: Literal["any"] = "any", default: object = None) -> object: ...

    def value(self, frame: str, slot: str, kind: Kind = "any", default: object = None) -> object:
        """The slot's value as plain data, checked to be of `kind` (WorldModelError if it is not, or
        if the frame has none and there is no `default`)."""
        term = self.kb.get_value(frame, slot)
        if term in (None, "nil"):
            if default is not None:
                return default
            raise WorldModelError(f"{self.source}: frame '{frame}' has no {slot}, which the cell needs")
        value = plain(term)
        if not _is_kind(value, kind):
            raise WorldModelError(f"{self.source}: frame '{frame}', slot {slot}: {term_to_text(term)} "
                                  f"is not {_KIND_TEXT[kind]}")
        return value

    def values(self, frame: str, slot: str) -> list[object]:
        return [plain(v) for v in self.kb.get_values(frame, slot) or []]

    def names(self, frame: str, slot: str) -> list[str]:
        """The slot's values, each a name (WorldModelError naming the first that is not)."""
        out = []
        for value in self.values(frame, slot):
            if not isinstance(value, str):
                raise WorldModelError(f"{self.source}: frame '{frame}', slot {slot}: {value!r} is not a name")
            out.append(value)
        return out

    def members(self, cls: str) -> list[str]:
        """The cell's resources of a class, in the order the cell lists them."""
        return [a["R"] for a in _answers(self.kb, f"cell_resource(R, {cls})")]


_KIND_TEXT = {"any": "a value", "number": "a number", "pair": "a list of two numbers",
              "position": "a list [X, Y, Z, Roll] of numbers", "numbers": "a list of numbers",
              "atom": "a name", "limits": "a list of two [low, high] pairs"}


def _is_kind(value: object, kind: Kind) -> bool:
    number = is_number
    if kind == "number":
        return number(value)
    if kind == "atom":
        return isinstance(value, str)
    if kind == "numbers":
        return isinstance(value, list) and all(number(v) for v in value)
    if kind == "pair":
        return isinstance(value, list) and len(value) == 2 and all(number(v) for v in value)
    if kind == "position":
        return isinstance(value, list) and len(value) == 4 and all(number(v) for v in value)
    if kind == "limits":
        return isinstance(value, list) and len(value) == 2 and all(_is_kind(v, "pair") for v in value)
    return True


def _answers(kb: KnowledgeBase, query: str) -> list[dict[str, str]]:
    seen: set[tuple[tuple[str, str], ...]] = set()
    out: list[dict[str, str]] = []
    for answer in kb.query(query):
        row = {k: term_to_text(v) for k, v in answer.items()}
        key = tuple(sorted(row.items()))
        if key not in seen:
            seen.add(key)
            out.append(row)
    return out


def cell_frame(kb: KnowledgeBase, source: str = "knowledge base") -> str:
    """The frame of the assembly cell the knowledge base describes (the_cell/1)."""
    cells = [a["C"] for a in _answers(kb, "the_cell(C)")] if kb.ask("current_predicate(the_cell/1)") else []
    if len(cells) != 1:
        raise WorldModelError(f"{source}: expected one assembly cell (the_cell/1), found {len(cells)}")
    return cells[0]


def part_types(kb: KnowledgeBase) -> Callable[[str], str]:
    """A function from an object's name to its part type (object_type/2), remembering the answers;
    'unknown' for an object of no type."""
    known: dict[str, str] = {}

    def part_of(obj: str) -> str:
        if obj not in known:
            answer = next(kb.query(f"object_type({atom_text(obj)}, P)"), None)
            known[obj] = term_to_text(answer["P"]) if answer else "unknown"
        return known[obj]
    return part_of


def cell_description(kb: KnowledgeBase, source: str = "knowledge base") -> CellDescription:
    """The cell of the knowledge base as plain data (the layout schema, millimetres)."""
    f = _Frames(kb, source)
    cell = cell_frame(kb, source)
    robots = f.members("robot")
    if len(robots) != 1:
        raise WorldModelError(f"{source}: the cell '{cell}' has {len(robots)} robots; the simulation has one")
    robot = robots[0]
    sensors = [s for s in f.names(robot, "sensors") if kb.ask(f"is_a({s}, force_torque_sensor)")]
    if not sensors:
        raise WorldModelError(f"{source}: robot '{robot}' has no force_torque_sensor among its sensors")
    ft = sensors[0]
    table = f.value(cell, "table_area", "limits")
    description: CellDescription = {
        "name": cell,
        "units": "mm, kg, N; angles in degrees; heights are z of a surface above the table",
        "table": {"x": table[0], "y": table[1]},
        "robot": {
            "name": robot, "base": f.value(robot, "resource_location", "pair"),
            "links": f.value(robot, "link_lengths", "pair"), "link_masses": f.value(robot, "link_masses", "pair"),
            "joint_limits_deg": f.value(robot, "joint_limits", "limits"),
            "torque_limits": f.value(robot, "joint_torque_limits", "pair"),
            "z_range": f.value(robot, "vertical_stroke", "pair"),
            "z_force_limit": f.value(robot, "vertical_force_limit", "number"),
            "flange_mass": f.value(robot, "flange_mass", "number"),
            "travel_height": f.value(robot, "travel_height", "number"),
            "home": f.value(robot, "home_position", "position")},
        "sensor": {
            "name": ft, "rate_hz": f.value(ft, "sample_rate", "number"),
            "force_resolution": f.value(ft, "force_resolution", "number"),
            "torque_resolution": f.value(ft, "torque_resolution", "number"),
            "offsets": f.value(ft, "zero_offsets", "numbers"), "noise": f.value(ft, "noise_counts", "numbers")},
        "tools": [], "resources": [], "pallets": [], "part_types": {}, "fits": [], "objects": [],
        "presence_sensors": []}
    for tool in f.members("gripper"):
        places = f.names(tool, "in_tool_place")
        if len(places) != 1:
            raise WorldModelError(f"{source}: gripper '{tool}' has {len(places)} tool places (in_tool_place); it needs one")
        tcp = f.value(tool, "tcp_location", "position")
        description["tools"].append({
            "name": tool, "tcp": -tcp[2], "mass": f.value(tool, "tool_mass", "number"),
            "radius": f.value(tool, "palm_radius", "number"), "jaw": f.value(tool, "jaw_range", "pair"),
            "grip_force": f.value(tool, "grip_force", "number"), "friction": f.value(tool, "jaw_friction", "number"),
            "finger_length": f.value(tool, "finger_length", "number"),
            "finger_radius": f.value(tool, "finger_radius", "number"), "place": places[0]})
    for cls in STATION_KINDS:     # the station kinds are the knowledge base's class names
        for name in f.members(cls):
            entry: dict[str, object] = {"name": name, "kind": cls, "center": f.value(name, "resource_location", "pair"),
                     "size": f.value(name, "footprint", "pair"), "height": f.value(name, "resource_height", "number")}
            if cls == "tool_place":
                entry["in"] = f.value(name, "in_magazine", "atom")
            elif cls == "feeder":
                parts = f.names(name, "feeder_part")
                if len(parts) != 1:
                    raise WorldModelError(f"{source}: feeder '{name}' feeds {len(parts)} part types "
                                          "(part_source of the part types); it needs one")
                entry["part_type"] = parts[0]
                entry["stock"] = f.value(name, "feeder_stock", "number")
            elif cls == "pallet_system":
                entry["pallets"] = f.names(name, "pallets")
            description["resources"].append(entry)
    for pallet in f.members("pallet"):
        slots: dict[str, list[float]] = {}
        for obj in f.names(pallet, "pallet_objects"):
            slots[obj] = f.value(obj, "location_in_pallet", "pair")
            types = [a["P"] for a in _answers(kb, f"object_type({obj}, P)")]
            if len(types) != 1:
                raise WorldModelError(f"{source}: object '{obj}' has {len(types)} part types; it needs one")
            description["objects"].append({"name": obj, "type": types[0], "at": pallet})
        description["pallets"].append({"name": pallet, "system": f.value(pallet, "in_pallet_system", "atom"),
                                       "size": f.value(pallet, "footprint", "pair"),
                                       "height": f.value(pallet, "pallet_height", "number"), "slots": slots})
    for part in [a["P"] for a in _answers(kb, "assembly_part_type(P)")]:
        entry = {"tool": f.value(part, "part_tool", "atom"), "height": f.value(part, "part_height", "number"),
                 "mass": f.value(part, "part_mass", "number"), "grasp_width": f.value(part, "grasp_width", "number"),
                 "grasp_height": f.value(part, "grasp_height", "number")}
        if kb.get_value(part, "part_footprint") not in (None, "nil"):
            entry.update(shape="box", size=f.value(part, "part_footprint", "pair"))
        else:
            entry.update(shape="cylinder", diameter=f.value(part, "part_diameter", "number"))
        holes: dict[str, list[object]] = {}
        part_holes = f.value(part, "part_holes", default=[])
        if not isinstance(part_holes, list):
            raise WorldModelError(f"{source}: frame '{part}', slot part_holes: {part_holes!r} is not a list of "
                                  "hole(Name, X, Y, Depth)")
        for hole in part_holes:
            if not (isinstance(hole, tuple) and len(hole) == 5 and hole[0] == "hole" and isinstance(hole[1], str)
                    and all(_is_kind(v, "number") for v in hole[2:])):
                raise WorldModelError(f"{source}: frame '{part}', slot part_holes: {hole!r} is not "
                                      "hole(Name, X, Y, Depth)")
            holes[hole[1]] = list(hole[2:])
        if holes:
            entry["holes"] = holes
        depth = f.value(part, "axial_hole_depth", "number", default=0)
        if depth:
            entry["axial_hole_depth"] = depth
        description["part_types"][part] = entry
        for fit in f.values(part, "fits_into"):
            if not (isinstance(fit, tuple) and len(fit) == 3 and fit[0] == "fit" and _is_kind(fit[2], "number")):
                raise WorldModelError(f"{source}: frame '{part}', slot fits_into: {fit!r} is not fit(Host, Clearance)")
            description["fits"].append({"part": part, "into": fit[1], "clearance": fit[2]})
    for sensor in f.members("presence_sensor"):
        description["presence_sensors"].append(f.value(sensor, "in_resource", "atom"))
    for camera in f.members("camera"):
        view = f.value(camera, "field_of_view", "limits")
        description.setdefault("cameras", []).append({
            "name": camera, "view": {"x": view[0], "y": view[1]},
            "noise": [f.value(camera, "position_noise", "number"), f.value(camera, "angle_noise", "number")]})
    return description


def cell_layout(kb: KnowledgeBase, source: str = "knowledge base") -> Layout:
    """The cell's layout, built from the knowledge base (refused if it describes an impossible cell)."""
    return layout_from_dict(cell_description(kb, source), source)


def build_cell(kb: KnowledgeBase, seed: int = 0, source: str = "knowledge base") -> OperationalServer:
    """A simulated cell built from the knowledge base's frames."""
    return OperationalServer(cell_layout(kb, source), seed=seed)


def cell_digest(kb: KnowledgeBase) -> str:
    """A short digest of the cell the knowledge base describes (its layout data): what learned
    knowledge of the cell, such as the monitoring profiles, belongs to."""
    return hashlib.sha256(layout_text(kb).encode()).hexdigest()[:16]


def layout_text(kb: KnowledgeBase) -> str:
    """The layout file of the knowledge base's cell (what cell/layouts/cranfield.json holds):
    JSON with one line per entry of a section."""
    description = cell_description(kb)
    lines: list[str] = []
    for key, value in description.items():
        if isinstance(value, list) and value and isinstance(value[0], dict):
            body = ",\n".join("  " + json.dumps(entry) for entry in value)
            lines.append(f" {json.dumps(key)}: [\n{body}\n ]")
        elif isinstance(value, dict) and value and all(isinstance(v, dict) for v in value.values()):
            body = ",\n".join(f"  {json.dumps(name)}: {json.dumps(entry)}" for name, entry in value.items())
            lines.append(f" {json.dumps(key)}: {{\n{body}\n }}")
        else:
            lines.append(f" {json.dumps(key)}: {json.dumps(value)}")
    return "{\n" + ",\n".join(lines) + "\n}\n"
