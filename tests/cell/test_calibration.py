"""The calibration file: what the cell reads, the refusals, and datasets that stay deterministic per seed."""
import json

import numpy as np
import pytest

from cell import calibration
from cell.calibration import CalibrationError
from cell.dataset import generate
from cell.server import OperationalServer

from .conftest import DATA


def test_the_packaged_file_is_what_a_new_cell_uses():
    packaged = calibration.load()
    assert calibration.current() == packaged
    world = OperationalServer(seed=0).world
    assert world.cal == packaged and world.wrist_k == packaged.wrist_stiffness


def test_a_cell_built_inside_using_takes_that_calibration():
    stiff = calibration.load().with_values({"wrist_stiffness": 8000.0})
    with calibration.using(stiff):
        assert OperationalServer(seed=0).world.wrist_k == 8000.0
    assert OperationalServer(seed=0).world.cal == calibration.load()


@pytest.mark.parametrize("problem", ["approach-grasp", "approach-ungrasp"])
def test_a_dataset_with_other_parameters_is_deterministic_per_seed_and_differs(problem):
    other = calibration.load().with_values({"wrist_damping_ratio": 0.3, "collision_mass_span": 1.0,
                                            "obstruction_log_k_min": 4.0})
    with calibration.using(other):
        a = [e.trace for e in generate(problem, 12, seed=3)]
        b = [e.trace for e in generate(problem, 12, seed=3)]
    c = [e.trace for e in generate(problem, 12, seed=3)]
    assert all(np.array_equal(x, y) for x, y in zip(a, b))
    assert not all(np.array_equal(x, y) for x, y in zip(a, c))


def write(tmp_path, parameters):
    path = tmp_path / "calibration.json"
    path.write_text(json.dumps({"parameters": parameters}))
    return path


def test_bad_files_are_refused_naming_file_and_parameter(tmp_path):
    good = calibration.load().as_dict()
    cases = [({k: v for k, v in good.items() if k != "servo_kp"}, "parameter 'servo_kp' is missing"),
             ({**good, "servo_kp": "stiff"}, "'servo_kp' must be a finite number >= 0, not 'stiff'"),
             ({**good, "servo_kp": -1.0}, "'servo_kp' must be a finite number >= 0, not -1.0"),
             ({**good, "wrist_mass": 1.0}, "unknown calibration parameter 'wrist_mass'"),
             ({**good, "band_low": 0.9, "band_high": 0.5}, "band_low (0.9) <= band_high (0.5)")]
    for parameters, message in cases:
        path = write(tmp_path, parameters)
        with pytest.raises(CalibrationError) as e:
            calibration.load(path)
        assert str(path) in str(e.value) and message in str(e.value)
    path = tmp_path / "broken.json"
    path.write_text('{"parameters": {\n  "servo_kp": ,\n}}')
    with pytest.raises(CalibrationError, match=r"broken.json:2:15: not JSON"):
        calibration.load(path)
    with pytest.raises(CalibrationError, match="cannot read"):
        calibration.load(tmp_path / "missing.json")


def test_save_then_load_gives_the_same_calibration(tmp_path):
    cal = calibration.load().with_values({"wrist_damping_ratio": 0.25})
    calibration.save(cal, {"method": "test"}, tmp_path / "c.json")
    assert calibration.load(tmp_path / "c.json") == cal
    assert json.loads((tmp_path / "c.json").read_text())["fit"] == {"method": "test"}


def test_the_benchmarks_refuse_a_real_file_of_another_problem(tmp_path, capsys):
    from benchmarks import calibrate
    lp4 = DATA / "lp4.data.txt"
    if not lp4.exists():
        pytest.skip(f"real data not found at {lp4}")
    out = tmp_path / "calibration.json"
    calibration.save(calibration.load(), {"method": "test"}, out)
    before = out.read_bytes()
    assert calibrate.main(["--real", f"approach-grasp={lp4}", "--out", str(out), "--evaluations", "0"]) == 2
    err = capsys.readouterr().err
    assert "lp4.data.txt" in err and "no example of class 'fr_collision'" in err
    assert out.read_bytes() == before


def test_the_fit_leaves_the_file_alone_unless_the_objective_improved(tmp_path, capsys):
    from benchmarks import calibrate
    if not (DATA / "lp1.data.txt").exists():
        pytest.skip(f"real data not found at {DATA}")
    out = tmp_path / "calibration.json"
    calibration.save(calibration.load(), {"method": "test"}, out)
    before = out.read_bytes()
    assert calibrate.main(["--data", str(DATA), "--out", str(out), "--evaluations", "0", "--examples", "10"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["improved"] is False and report["written"] is False and out.read_bytes() == before


def test_sim_to_real_draws_each_problem_s_class_envelopes(tmp_path, capsys):
    import xml.etree.ElementTree as ET

    from benchmarks import sim_to_real
    if not (DATA / "lp4.data.txt").exists():
        pytest.skip(f"real data not found at {DATA}")
    assert sim_to_real.main(["--data", str(DATA), "--problems", "approach-ungrasp", "--examples", "12",
                             "--no-skil", "--figures", str(tmp_path)]) == 0
    report = json.loads(capsys.readouterr().out)
    figure = tmp_path / "sim_to_real_approach-ungrasp.svg"
    assert report["problems"]["approach-ungrasp"]["figure"] == str(figure)
    texts = [t.text for t in ET.parse(figure).getroot().iter("{http://www.w3.org/2000/svg}text")]
    assert {"normal", "collision", "obstruction", "Fz", "Tx"} <= set(texts)


def test_class_envelopes_show_both_sets_on_each_panel_s_own_scale(tmp_path):
    import xml.etree.ElementTree as ET

    from cell.errors import RenderError
    from cell.render import draw_class_envelopes
    rng = np.random.default_rng(0)
    small, large = rng.normal(0, 1, (5, 15, 6)), rng.normal(-3000, 100, (7, 15, 6))
    out = tmp_path / "e.svg"
    draw_class_envelopes(out, [("quiet", small, small + 1), ("pressed", large, large), ("one set", small, small[:0])],
                         "test")
    root = ET.parse(out).getroot()
    ns = "{http://www.w3.org/2000/svg}"
    assert len(root.findall(f"{ns}polygon")) == 6 * (2 + 2 + 1)      # a band per set and panel
    texts = [t.text for t in root.iter(f"{ns}text")]
    assert "5 / 5" in texts and "7 / 7" in texts and "5 / 0" in texts
    assert any(t.startswith("-3") for t in texts if t and t[1:].isdigit())   # the pressed row's own scale
    with pytest.raises(RenderError, match="svg"):
        draw_class_envelopes(tmp_path / "e.png", [("quiet", small, small)], "test")
    with pytest.raises(RenderError, match="no classes"):
        draw_class_envelopes(out, [], "test")
