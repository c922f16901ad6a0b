"""One world model: the cell is built from the knowledge base's frames, and only from them."""
import json
from importlib import resources

import pytest

from cell.errors import LayoutError
from recovery_ebl.__main__ import main
from recovery_ebl.errors import ProfileError, WorldModelError
from recovery_ebl.supervisor import Supervisor
from recovery_ebl.world_model import build_cell, cell_description, cell_layout, layout_text

from .conftest import copy_example, edit, load


def test_the_packaged_layout_is_the_knowledge_bases_cell():
    packaged = resources.files("cell").joinpath("layouts/cranfield.json").read_text()
    assert packaged == layout_text(load()), "run: python -m recovery_ebl layout"
    assert main(["layout", "--check"]) == 0


def test_the_cell_is_built_from_every_kind_of_frame():
    kb = load()
    description = cell_description(kb)
    assert description["robot"]["name"] == "sony_scara" and description["sensor"]["name"] == "ft_wrist"
    assert {t["name"]: t["place"] for t in description["tools"]} == {"gp_1": "toolp_1", "gp_2": "toolp_2",
                                                                      "gp_3": "toolp_3"}
    kinds = {r["name"]: r["kind"] for r in description["resources"]}
    assert kinds == {"toolp_1": "tool_place", "toolp_2": "tool_place", "toolp_3": "tool_place", "fix_1": "fixture",
                     "feeder_sp": "feeder", "feeder_cb": "feeder", "pal_sys": "pallet_system", "table_1": "buffer",
                     "bin_1": "discard_bin"}
    assert set(description["part_types"]) == {"side_plate", "cross_bar", "shaft", "lever", "spacer_peg", "lock_pin"}
    assert {o["name"] for o in description["objects"]} == {"sft_o1", "lv_o1"} | {f"peg_o{i}" for i in range(1, 5)} | \
        {f"p_o{i}" for i in range(1, 9)}
    assert set(description["presence_sensors"]) == {"feeder_sp", "feeder_cb", "pal_sys", "fix_1", "toolp_1",
                                                    "toolp_2", "toolp_3"}
    # the values are the frames' own
    layout = cell_layout(kb)
    assert layout.resources["feeder_sp"].center == pytest.approx((0.330, 0.250))
    assert layout.tools["gp_2"].tcp == pytest.approx(0.070)
    assert layout.part_types["side_plate"].holes["peg_3"].depth == pytest.approx(0.010)


def _expansion(supervisor, operator):
    step = next(s for s in supervisor.steps if s.operator == operator)
    return step.elementary


@pytest.mark.slow
def test_a_feeder_moved_in_the_knowledge_base_moves_in_the_simulation_and_the_plan(tmp_path):
    entry = copy_example(tmp_path)
    edit(entry.parent / "cell.golog", "resource_location: [330, 250]", "resource_location: [300, 220]")
    with pytest.raises(ProfileError, match="the monitoring profiles were learned in another cell.*train them again"):
        Supervisor.from_file(entry, seed=1)
    with pytest.raises(ProfileError, match="the diagnosis was learned in another cell.*train it again"):
        Supervisor.from_file(entry, seed=1, monitoring=False)
    # profiles and diagnosis belong to the old layout
    moved = Supervisor.from_file(entry, seed=1, monitoring=False, diagnosis=False)
    assert moved.cell.layout.resources["feeder_sp"].center == pytest.approx((0.300, 0.220))
    moved.make_plan()
    picks = [s for s in moved.steps if s.operator == "pick_part_from_feeder" and "feeder_sp" in s.text()]
    for step in picks:
        approach = next(op for op in step.elementary if op.operation == "approach")
        assert approach.arguments[0][:2] == (300, 220)
    # and the assembly still runs, the side plates picked where the feeder now is
    report = moved.run()
    assert report.completed, report.deviation and report.deviation.reason
    grasps = [r for s in report.steps for r in s.results if r.operation == "grasp" and r.sensors["held"] in
              ("sp_o1", "sp_o2")]
    assert len(grasps) == 2 and all(abs(r.pose.x - 0.300) < 1e-3 and abs(r.pose.y - 0.220) < 1e-3 for r in grasps)


@pytest.mark.parametrize("file,old,new,needle", [
    ("cell.golog", "resource_location: [370, 60]", "resource_location: [330, 240]",
     "resource 'feeder_cb': its footprint overlaps that of 'feeder_sp'"),
    ("product.golog", "location_in_pallet: [-75, 45]", "location_in_pallet: [-96, 45]",
     "object 'peg_o1'.*outside the pallet"),
    ("cell.golog", "resource_location: [-250, 330]", "resource_location: [-250, 560]", "resource 'pal_sys'.*reach"),
])
def test_a_knowledge_base_that_describes_an_impossible_cell_is_refused_naming_the_frame(tmp_path, file, old, new,
                                                                                       needle):
    entry = copy_example(tmp_path)
    edit(entry.parent / file, old, new)
    with pytest.raises(LayoutError, match=needle):
        build_cell(load(entry))


@pytest.mark.parametrize("old,new,needle", [
    ("tool_mass: 0.95\n", "", "frame 'gp_2' has no tool_mass"),
    ("footprint: [230, 100]\nresource_height: 25", "footprint: wide\nresource_height: 25",
     "frame 'feeder_sp', slot footprint: wide is not a list of two numbers"),
    ("travel_height: 200", "travel_height: high", "frame 'sony_scara', slot travel_height: high is not a number"),
])
def test_a_frame_missing_what_the_cell_needs_is_named(tmp_path, old, new, needle):
    entry = copy_example(tmp_path)
    edit(entry.parent / "cell.golog", old, new)
    with pytest.raises(WorldModelError, match=needle):
        cell_description(load(entry))


def test_the_layout_command_writes_and_checks(tmp_path, capsys):
    out = tmp_path / "layout.json"
    assert main(["layout", "--out", str(out)]) == 0
    assert json.loads(out.read_text())["robot"]["name"] == "sony_scara"
    out.write_text("{}")
    assert main(["layout", "--out", str(out), "--check"]) == 1
    assert "is not the layout" in capsys.readouterr().err
    assert main(["layout", "--kb", str(tmp_path / "missing.golog")]) == 1
    assert "missing.golog" in capsys.readouterr().err


@pytest.mark.parametrize("command", [["layout"], ["train"], ["train-diagnosis"], ["train-detectors"], ["train-adaptive"]])
def test_an_installed_library_without_the_example_asks_for_the_knowledge_base(monkeypatch, tmp_path, capsys, command):
    # a regular install has no examples/: the defaults that live there are a usage error, not a traceback
    import recovery_ebl.__main__ as cli
    monkeypatch.setattr(cli, "ROOT", tmp_path)
    monkeypatch.setattr(cli, "KB", tmp_path / "examples" / "cranfield" / "cranfield.golog")
    monkeypatch.setattr(cli, "ADAPTIVE", tmp_path / "examples" / "cranfield" / "adaptive")
    with pytest.raises(SystemExit) as raised:
        main(command)
    assert raised.value.code == 2
    assert "is needed: the default, examples/cranfield/" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []
