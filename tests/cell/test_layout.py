import copy
import json

import pytest

from cell.layout import LayoutError, layout_from_dict, load_layout
from cell.server import OperationalServer
from cell.world import World


def raw():
    from importlib import resources
    return json.loads(resources.files("cell").joinpath("layouts/cranfield.json").read_text())


def entry(r, section, name):
    return next(e for e in r[section] if e["name"] == name)


def test_packaged_layout_has_the_original_resources():
    lay = load_layout()
    assert lay.robot.name == "sony_scara"
    assert {t: lay.tools[t].place for t in lay.tools} == {"gp_1": "toolp_1", "gp_2": "toolp_2", "gp_3": "toolp_3"}
    assert all(lay.resources[f"toolp_{i}"].inside == "magazine_1" for i in (1, 2, 3))
    for name in ("fix_1", "feeder_sp", "feeder_cb", "pal_sys", "table_1"):
        assert name in lay.resources
    assert set(lay.resources["pal_sys"].pallets) == {"pal_1", "pal_2"}
    assert set(lay.pallets["pal_1"].slots) == {"sft_o1", "lv_o1"}
    slots = set(lay.pallets["pal_2"].slots)
    assert slots == {f"peg_o{i}" for i in range(1, 5)} | {f"p_o{i}" for i in range(1, 9)}
    assert ("spacer_peg", "side_plate") in lay.fits and ("lock_pin", "spacer_peg") in lay.fits
    # tool centre points 80, 70, 60 mm below the flange
    assert [round(lay.tools[t].tcp * 1000) for t in ("gp_1", "gp_2", "gp_3")] == [80, 70, 60]


def test_the_cell_starts_as_the_knowledge_base_says():
    """No pallet in the pallet system, the feeders empty, every tool in its place."""
    w = World(load_layout())
    assert w.pallet is None and not w.parts
    assert not w.presence("feeder_sp") and not w.presence("pal_sys") and not w.presence("fix_1")
    assert all(w.presence(f"toolp_{i}") for i in (1, 2, 3))
    w.load_pallet("pal_2")
    assert {f"peg_o{i}" for i in range(1, 5)} | {f"p_o{i}" for i in range(1, 9)} == set(w.parts)
    assert w.presence("pal_sys") and w.overlaps() == []
    w.unload_pallet()
    w.load_pallet("pal_1")
    assert set(w.parts) == {"sft_o1", "lv_o1"}


def test_objects_inside_each_other_are_refused_naming_both():
    r = raw()
    entry(r, "pallets", "pal_2")["slots"]["p_o2"] = [-73, -15]
    with pytest.raises(LayoutError, match="object 'p_o2'.*overlaps object 'p_o1'"):
        layout_from_dict(r, "bad.json")


def test_overlapping_stations_are_refused_naming_both():
    r = raw()
    entry(r, "resources", "feeder_cb")["center"] = [330, 230]
    with pytest.raises(LayoutError, match="bad.json: resource 'feeder_cb'.*overlaps.*'feeder_sp'"):
        layout_from_dict(r, "bad.json")


def test_resource_out_of_reach_is_refused_naming_it():
    r = raw()
    entry(r, "resources", "fix_1")["center"] = [560, 600]
    with pytest.raises(LayoutError, match="bad.json: resource 'fix_1'.*reach"):
        layout_from_dict(r, "bad.json")


def test_slot_outside_its_pallet_or_out_of_reach_is_refused_naming_the_object():
    r = raw()
    entry(r, "pallets", "pal_2")["slots"]["peg_o1"] = [-98, 45]
    with pytest.raises(LayoutError, match="object 'peg_o1'.*outside the pallet"):
        layout_from_dict(r, "bad.json")
    r = raw()
    entry(r, "resources", "pal_sys")["center"] = [-340, 400]
    with pytest.raises(LayoutError, match="out of the robot's reach"):
        layout_from_dict(r, "bad.json")


@pytest.mark.parametrize("edit,needle", [
    (lambda r: r["tools"][0].update(place="fix_1"), "tool 'gp_1'"),
    (lambda r: r["objects"][0].update(type="gizmo"), "object 'sft_o1'.*gizmo"),
    (lambda r: r.pop("robot"), "missing key 'robot'"),
    (lambda r: r["presence_sensors"].append("nowhere"), "presence sensor 'nowhere'"),
    (lambda r: r["resources"][3].update(kind="teleporter"), "resource 'fix_1'.*unknown kind 'teleporter'"),
    (lambda r: r["part_types"]["side_plate"].update(size=[300, 80]), "resource 'feeder_sp'.*does not fit"),
    (lambda r: r["part_types"]["side_plate"]["holes"].update(pin_9=[150, 0, 5]), "hole 'pin_9'.*outside the part"),
    (lambda r: r["part_types"]["lock_pin"].update(grasp_width=30), "lock_pin.*grasp width 30 mm.*jaw range"),
    (lambda r: r["resources"][0].update(center="left"), "malformed entry"),
])
def test_malformed_layouts_name_the_entry(edit, needle):
    r = copy.deepcopy(raw())
    edit(r)
    with pytest.raises(LayoutError, match=needle):
        layout_from_dict(r, "bad.json")


def test_json_syntax_error_gives_line_and_column(tmp_path):
    p = tmp_path / "broken.json"
    p.write_text('{\n  "name": "x",\n  oops\n}')
    with pytest.raises(LayoutError, match=r"broken.json:3:3"):
        load_layout(p)
    p.write_text("[1, 2]")
    with pytest.raises(LayoutError, match="a layout is a JSON object"):
        load_layout(p)


def test_a_good_layout_file_from_disk_builds_a_cell(tmp_path):
    p = tmp_path / "cell.json"
    p.write_text(json.dumps(raw()))
    s = OperationalServer(load_layout(p))
    assert s.world.presence("toolp_1") and not s.world.presence("feeder_sp")
