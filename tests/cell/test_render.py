import json
import xml.etree.ElementTree as ET

import pytest

from cell.__main__ import main
from cell.dataset import generate, write


def test_cell_svg_shows_every_resource(tmp_path, capsys):
    out = tmp_path / "cell.svg"
    assert main(["render", "--out", str(out)]) == 0
    root = ET.fromstring(out.read_text())
    texts = {t.text for t in root.iter("{http://www.w3.org/2000/svg}text")}
    assert {"fix_1", "feeder_sp", "feeder_cb", "pal_sys", "pal_2", "magazine_1", "sony_scara",
            "gp_1", "gp_2", "gp_3"} <= texts
    assert len(list(root.iter("{http://www.w3.org/2000/svg}circle"))) >= 12 + 3     # pegs, pins, tools


def test_cell_png_and_trace_pictures(tmp_path, capsys):
    pytest.importorskip("matplotlib")
    assert main(["render", "--out", str(tmp_path / "cell.png")]) == 0
    assert (tmp_path / "cell.png").read_bytes()[:4] == b"\x89PNG"
    data = tmp_path / "lp1.data.txt"
    write(generate("approach-grasp", 12, seed=3), data)
    assert main(["trace", str(data), "--index", "1", "--out", str(tmp_path / "t.png"), "--json"]) == 0
    info = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert info["nominal_runs"] >= 2 and 0 <= info["outside"] <= 90
    assert (tmp_path / "t.png").stat().st_size < 200_000


def test_trace_svg_against_the_real_data(tmp_path, capsys, real_lp1):
    data = tmp_path / "lp1.data.txt"
    data.write_text(real_lp1)
    out = tmp_path / "t.svg"
    assert main(["trace", str(data), "--index", "30", "--out", str(out), "--k", "2", "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["nominal_runs"] == 21 and info["label"] != "normal"
    assert info["outside"] > 20          # a failure leaves the nominal envelope
    texts = [t.text for t in ET.fromstring(out.read_text()).iter("{http://www.w3.org/2000/svg}text")]
    legend = texts[-1]                   # what the colours and axes mean
    assert "mean ± 2 sd of 21 runs" in legend and info["label"] in legend
    assert "sensor counts" in legend


def test_trace_errors_name_the_file(tmp_path, capsys):
    bad = tmp_path / "bad.txt"
    bad.write_text("normal\n\t1\t2\n")
    assert main(["trace", str(bad), "--out", str(tmp_path / "t.svg")]) == 1
    assert "bad.txt:2:2: expected 6 values, found 2" in capsys.readouterr().err
    assert main(["trace", str(tmp_path / "nope.txt"), "--out", str(tmp_path / "t.svg")]) == 1
    assert "nope.txt: cannot read" in capsys.readouterr().err
    assert main(["render", "--out", str(tmp_path / "cell.bmp")]) == 1
    assert "use a .svg or .png" in capsys.readouterr().err


def test_trace_usage_and_label_errors(tmp_path, capsys, real_lp1):
    data = tmp_path / "lp1.data.txt"
    data.write_text(real_lp1)
    for options, message in (
        (["--out", str(tmp_path / "t.jpg")], "use a .svg or .png file name"),
        (["--k", "-1"], "'-1' must be above 0"),
        (["--k", "inf"], "'inf' is not a finite number"),
        (["--label", "collision", "--index", "-1"], "'-1' must be at least 0"),
    ):
        with pytest.raises(SystemExit) as caught:
            main(["trace", str(data), *options])
        assert caught.value.code == 2 and message in capsys.readouterr().err
    out = str(tmp_path / "t.svg")
    assert main(["trace", str(data), "--label", "nosuch", "--out", out]) == 1
    assert "no example labelled 'nosuch'; its labels: collision, fr_collision" in capsys.readouterr().err
    assert main(["trace", str(data), "--label", "collision", "--index", "40", "--out", out]) == 1
    assert "only 17 examples labelled 'collision', so no --index 40" in capsys.readouterr().err


@pytest.mark.slow
def test_animation_gif(tmp_path):
    pytest.importorskip("matplotlib")
    out = tmp_path / "a.gif"
    assert main(["render", "--animate", str(out), "--operation", "approach-grasp", "--fault", "obstruction"]) == 0
    assert out.read_bytes()[:3] == b"GIF"
    assert main(["render", "--animate", str(out), "--operation", "transfer", "--fault", "meteor"]) == 1
