import builtins
import json

import numpy as np
import pytest

from skil.cli import main
from skil.data import write_examples


def _run(capsys, *argv):
    code = main([str(a) for a in argv])
    out = capsys.readouterr()
    return code, out.out, out.err


def test_evaluate_json(capsys, data_dir):
    code, out, _ = _run(capsys, "evaluate", data_dir / "lp1.data.txt", "--algorithm", "1nn", "--strategy", "F1",
                        "--traces", "6", "--json")
    report = json.loads(out)
    assert code == 0 and round(report["accuracy"], 1) == 86.4
    assert report["examples"] == 88 and report["features"] == 90 and report["seconds"] >= 0


def test_evaluate_several_files_is_several_attributes(capsys, tmp_path):
    rng = np.random.default_rng(0)
    traces = rng.integers(-50, 50, size=(40, 15, 6))
    traces[:20, :, 2] += 200
    write_examples(tmp_path / "lp2.data.txt", traces, ["up"] * 20 + ["down"] * 20)
    write_examples(tmp_path / "lp3.data.txt", traces, ["big", "small"] * 20)
    code, out, _ = _run(capsys, "evaluate", tmp_path / "lp2.data.txt", tmp_path / "lp3.data.txt",
                        "--algorithm", "skil", "--json")
    report = json.loads(out)
    assert code == 0 and set(report["accuracy"]) == {"lp2", "lp3", "all"} and report["accuracy"]["lp2"] == 100.0


def test_evaluate_hierarchy_text(capsys, data_dir):
    code, out, _ = _run(capsys, "evaluate", data_dir / "lp4.data.txt", "--algorithm", "skil", "--strategy", "F2",
                        "--spec", "approach_ungrasp")
    assert code == 0 and "accuracy behaviour" in out and "accuracy failure_type" in out


def test_bad_file_exit_1(capsys, tmp_path):
    bad = tmp_path / "bad.data"
    bad.write_text("normal\n\t1\t2\t3\n")
    code, _, err = _run(capsys, "evaluate", bad)
    assert code == 1 and f"{bad}:2" in err


def test_usage_error_exit_2(capsys):
    with pytest.raises(SystemExit) as caught:
        main(["evaluate", "x", "--traces", "7"])
    assert caught.value.code == 2


@pytest.mark.parametrize(
    "options, message",
    [
        (["--protocol", "honest"], "--protocol applies only with --interpolate"),
        (["--k", "3"], "--k applies only to --algorithm knn, not 1nn"),
        (["--algorithm", "knn", "--k", "0"], "--k must be at least 1"),
        (["--algorithm", "skil", "--trees", "5"], "--trees applies only to --algorithm forest"),
        (["--flat"], "--flat applies only to --algorithm skil or forest"),
        (["--algorithm", "skil", "--standardize"], "--standardize applies only to qstar"),
        (["--jobs", "0"], "--jobs must be at least 1"),
        (["--strategy", "F5"], "strategy 'F5': expected codes F1..F4"),
        (["--spec", "nosuch"], "no shipped specification 'nosuch'"),
        (["--jobs", "2"], "--jobs: 1-NN without --standardize runs as one vectorised pass"),
    ],
)
def test_options_that_would_be_ignored_are_usage_errors(capsys, options, message):
    # checked before any file is read, so the file need not exist
    with pytest.raises(SystemExit) as caught:
        main(["evaluate", "missing.data", *options])
    assert caught.value.code == 2
    assert message in capsys.readouterr().err


def test_more_neighbours_than_training_examples_is_refused(capsys, data_dir):
    code, _, err = _run(capsys, "evaluate", data_dir / "lp1.data.txt", "--algorithm", "knn", "--k", "100")
    assert code == 1 and "k = 100 is more than the 87 training examples" in err


def test_interpolation_gives_room_for_more_neighbours(capsys, data_dir):
    code, out, _ = _run(capsys, "evaluate", data_dir / "lp1.data.txt", "--algorithm", "knn", "--k", "100",
                        "--interpolate", "--json")
    assert code == 0 and json.loads(out)["training_examples"] > 100


def test_an_unreadable_file_is_named_without_a_line(capsys, tmp_path):
    code, _, err = _run(capsys, "evaluate", tmp_path / "missing.data")
    assert code == 1 and err.strip() == f"error: {tmp_path / 'missing.data'}: cannot read (No such file or directory)"


def test_a_specification_of_another_problem_is_named(capsys, data_dir):
    code, _, err = _run(capsys, "evaluate", data_dir / "lp1.data.txt", "--algorithm", "skil",
                        "--spec", "approach_ungrasp")
    assert code == 1 and "lp1.data.txt: class labels" in err and "specification approach-ungrasp" in err


def test_rules(capsys, data_dir):
    code, out, _ = _run(capsys, "rules", data_dir / "lp1.data.txt", "--spec", "approach_grasp", "--json")
    report = json.loads(out)
    assert code == 0 and report["rules"] and all("behaviour" in r["then"] for r in report["rules"])


def test_tables_on_a_small_directory(capsys, tmp_path):
    rng = np.random.default_rng(1)
    traces = rng.integers(-20, 20, size=(10, 15, 6))
    traces[:5, :, 0] += 100
    write_examples(tmp_path / "tiny.data.txt", traces, ["a"] * 5 + ["b"] * 5)
    code, out, _ = _run(capsys, "tables", tmp_path, "--table", "I", "--jobs", "1", "--json")
    rows = json.loads(out)["rows"]
    assert code == 0 and len(rows) == 45 and all(r["seed_accuracy"] is None for r in rows)
    code, out, _ = _run(capsys, "tables", tmp_path, "--table", "I", "--jobs", "1")
    assert "Table I" in out and "tiny.data.txt" in out


def test_plot(capsys, data_dir, tmp_path):
    out_file = tmp_path / "map.png"
    code, out, _ = _run(capsys, "plot", data_dir / "lp1.data.txt", "--out", out_file)
    assert code == 0 and out_file.read_bytes()[:4] == b"\x89PNG"


def test_plot_without_matplotlib(capsys, data_dir, tmp_path, monkeypatch):
    real_import = builtins.__import__

    def no_matplotlib(name, *args, **kwargs):
        if name.startswith("matplotlib"):
            raise ImportError(name)
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_matplotlib)
    code, _, err = _run(capsys, "plot", data_dir / "lp1.data.txt", "--out", tmp_path / "x.png")
    assert code == 1 and "matplotlib" in err


def test_figure8_has_one_legend_below_the_panels():
    plt = pytest.importorskip("matplotlib.pyplot")
    from skil.plots import ALGORITHM_TITLES, figure8

    rows = []
    for file in ("lp1", "lp3"):
        for algorithm in ALGORITHM_TITLES:
            for i, strategy in enumerate(("F1", "F2", "F3", "F4")):
                common = dict(file=file, algorithm=algorithm, traces=6, strategy=strategy)
                rows.append(dict(common, table="I", protocol=None, accuracy=70.0 + i))
                rows.append(dict(common, table="II", protocol="honest", accuracy=90.0 + i))
    figure = figure8({"rows": rows}, plt)
    try:
        assert all(axis.get_legend() is None for axis in figure.axes)
        (legend,) = figure.legends
        assert [t.get_text() for t in legend.get_texts()] == list(ALGORITHM_TITLES.values())
        bars = [patch for patch in figure.axes[0].patches]
        assert max(bar.get_height() for bar in bars) == 92.0  # d: mean of the best three, 91-93
    finally:
        plt.close(figure)


def test_a_problem_too_large_for_memory_is_refused_with_its_size(capsys, data_dir, monkeypatch):
    from skil import evaluation
    monkeypatch.setattr(evaluation, "POOL_VALUES", 5000)
    code, _, err = _run(capsys, "evaluate", data_dir / "lp1.data.txt", "--algorithm", "skil")
    assert code == 1 and "88 examples of 90 features are 7920 values, more than the 5000" in err
