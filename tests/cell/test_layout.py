import copy
import json

import pytest

from cell.layout import LayoutError, layout_from_dict, load_layout
from cell.server import OperationalServer
from cell.world import World


def raw():
    from importlib import resources
    return json.loads(resources.files("cell").joinpath("layouts/cranfield.json").read_text())


def test_packaged_layout_has_the_original_resources():
    lay = load_layout()
    assert lay.robot.name == "sony_scara"
    assert {t: lay.tools[t].place for t in lay.tools} == {"gp_1": "toolp_1", "gp_2": "toolp_2", "gp_3": "toolp_3"}
    assert all(lay.resources[f"toolp_{i}"].inside == "magazine_1" for i in (1, 2, 3))
    for name in ("fix_1", "feeder_sp", "feeder_cb", "pal_sys", "magazine_1"):
        assert name in lay.resources
    assert set(lay.resources["pal_sys"].pallets) == {"pal_1", "pal_2"}
    assert set(lay.pallets["pal_1"].slots) == {"sft_o1", "lv_o1"}
    slots = set(lay.pallets["pal_2"].slots)
    assert slots == {f"peg_o{i}" for i in range(1, 5)} | {f"p_o{i}" for i in range(1, 9)}
    assert ("spacer_peg", "side_plate") in lay.fits and ("lock_pin", "spacer_peg") in lay.fits
    # tool centre points 80, 70, 60 mm below the flange
    assert [round(lay.tools[t].tcp * 1000) for t in ("gp_1", "gp_2", "gp_3")] == [80, 70, 60]


def test_world_places_every_object_of_the_current_pallet_and_feeders():
    w = World(load_layout())
    assert w.pallet == "pal_2"
    assert {"sp_o1", "cb_o1", "peg_o1", "p_o8"} <= set(w.parts)
    assert "sft_o1" not in w.parts           # pal_1 is outside the cell
    assert w.presence("feeder_sp") and w.presence("pal_sys") and not w.presence("fix_1")
    assert w.overlaps() == []


def test_parts_inside_each_other_are_refused_naming_both():
    r = raw()
    r["objects"].append({"name": "sp_o9", "type": "side_plate", "at": "feeder_sp"})
    with pytest.raises(LayoutError, match="sp_o9.*sp_o1|sp_o1.*sp_o9"):
        World(layout_from_dict(r, "bad.json"))


def test_resource_out_of_reach_is_refused_naming_it():
    r = raw()
    next(e for e in r["resources"] if e["name"] == "fix_1")["center"] = [560, 600]
    with pytest.raises(LayoutError, match="bad.json: resource 'fix_1'.*reach"):
        layout_from_dict(r, "bad.json")


def test_slot_out_of_reach_is_refused_naming_the_object():
    r = raw()
    next(p for p in r["pallets"] if p["name"] == "pal_2")["slots"]["peg_o1"] = [-400, 300]
    with pytest.raises(LayoutError, match="peg_o1.*out of reach"):
        World(layout_from_dict(r, "bad.json"))


@pytest.mark.parametrize("edit,needle", [
    (lambda r: r["tools"][0].update(place="fix_1"), "tool 'gp_1'"),
    (lambda r: r["objects"][0].update(type="gizmo"), "object 'sp_o1'.*gizmo"),
    (lambda r: r.pop("robot"), "missing key 'robot'"),
    (lambda r: r["presence_sensors"].append("nowhere"), "presence sensor 'nowhere'"),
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


def test_a_good_layout_file_from_disk_builds_a_cell(tmp_path):
    p = tmp_path / "cell.json"
    p.write_text(json.dumps(raw()))
    s = OperationalServer(load_layout(p))
    assert s.world.presence("feeder_sp")
