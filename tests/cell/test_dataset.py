import json
from collections import Counter

import numpy as np
import pytest

from cell.__main__ import main
from cell.dataset import ATTRIBUTES, PROBLEMS, attribute_path, generate
from skil.data import format_examples as uci_text

from .conftest import parse_uci

N = 48
_CACHE = {}


def dataset(problem, faint=False):
    """Generated once per session: N examples at the default magnitudes, or with faint faults."""
    key = (problem, faint)
    if key not in _CACHE:
        _CACHE[key] = generate(problem, N, seed=12 if faint else 11,
                               magnitude=(0.0, 0.12) if faint else (0.3, 1.0))
    return _CACHE[key]


@pytest.fixture(params=sorted(PROBLEMS))
def examples(request):
    return request.param, dataset(request.param)


@pytest.fixture(params=sorted(PROBLEMS))
def faint(request):
    return request.param, dataset(request.param, faint=True)


def loo_1nn(examples, attribute="behaviour"):
    from sklearn.model_selection import LeaveOneOut, cross_val_score
    from sklearn.neighbors import KNeighborsClassifier
    X = np.array([e.trace.ravel() for e in examples], float)
    y = [e.labels[attribute] for e in examples]
    acc = cross_val_score(KNeighborsClassifier(n_neighbors=1), X, y, cv=LeaveOneOut()).mean()
    majority = Counter(y).most_common(1)[0][1] / len(y)
    return acc, majority


def test_generated_files_have_the_uci_layout_and_the_problem_labels(examples):
    problem, ex = examples
    text = uci_text([e.trace for e in ex], [e.labels["behaviour"] for e in ex])
    labels, traces = parse_uci(text)
    assert len(labels) == N and set(labels) <= set(PROBLEMS[problem].classes)
    assert all(len(t) == 15 and all(len(r) == 6 for r in t) for t in traces)
    assert np.array_equal(np.array(traces), np.array([e.trace for e in ex]))
    assert "\n\n\n" in text and not text.endswith("\n\n")


@pytest.mark.parametrize("problem", ["approach-ungrasp", "transfer"])
def test_a_normal_run_carrying_a_part_to_a_clear_spot_touches_nothing(problem):
    """The spots a part is carried to are clear of every resource for every carried part (a side
    plate put down at (200, 160) used to rest its end on the side-plate feeder: 5 of 60 normal
    approaches to ungrasp tripped the guard)."""
    runs = generate(problem, 40, 5, classes=["normal"])
    assert [e.info["result"] for e in runs if e.detected] == []


def test_normal_traces_look_like_the_real_ones(examples, real_lp1):
    """Counts of the same order as the UCI data, quiet lateral channels, and Fz near the empty
    gripper's weight (about 60, lp1) on the way to a grasp; carrying a part, near the part's weight
    alone (the sensor is zeroed as the jaws close on it: 6 to 23 counts in the real lp4)."""
    problem, ex = examples
    normal = np.array([e.trace for e in ex if e.labels["behaviour"] == "normal"])
    assert len(normal)
    fz = normal[:, :, 2].mean()
    assert np.abs(np.median(normal[:, :, [0, 1, 3, 4, 5]], axis=(0, 1))).max() < 8
    if problem != "approach-grasp":
        assert 3 < np.median(normal[:, :, 2]) < 30
        return
    assert 45 < fz < 100
    labels, traces = parse_uci(real_lp1)
    real = np.array([t for t, lab in zip(traces, labels) if lab == "normal"])
    assert abs(np.median(real[:, :, 2]) - np.median(normal[:, :, 2])) < 30


@pytest.mark.slow
def test_one_nn_scores_well_above_the_majority_class(examples):
    problem, ex = examples
    acc, majority = loo_1nn(ex)
    assert acc >= majority + 0.15, (problem, acc, majority)


@pytest.mark.slow
def test_faint_faults_are_hard_to_tell_from_normal(faint):
    problem, ex = faint
    acc, majority = loo_1nn(ex)
    assert acc < 0.95, (problem, acc)


@pytest.mark.slow
def test_grading_faults_down_lowers_the_accuracy():
    strong = np.mean([loo_1nn(dataset(p))[0] for p in PROBLEMS])
    weak = np.mean([loo_1nn(dataset(p, faint=True))[0] for p in PROBLEMS])
    assert weak < strong - 0.1, (weak, strong)


@pytest.mark.slow
@pytest.mark.parametrize("problem", sorted(PROBLEMS))
def test_no_part_tunnels_or_leaves_the_table(problem):
    for ex in (dataset(problem), dataset(problem, faint=True)):
        for e in ex:
            assert e.info["checks"] == {"overlaps": [], "off_table": []}, e.info


def test_attributes_label_the_same_traces(examples):
    problem, ex = examples
    values = {"failure_type": {"normal", "collision", "obstruction"},
              "collision_type": {"none", "front", "back", "left", "right", "tool", "part", "bottom"},
              "part_status": {"none", "ok", "slightly_moved", "moved", "lost"}}
    for e in ex:
        for a in ATTRIBUTES:
            assert e.labels[a] in values[a]
        assert (e.labels["behaviour"] == "normal") == (e.labels["failure_type"] == "normal")
    if problem == "approach-grasp":
        assert {e.labels["part_status"] for e in ex} == {"none"}


def test_cli_same_seed_same_bytes_and_json_report(tmp_path, capsys):
    a, b, c = tmp_path / "a.data.txt", tmp_path / "b.data.txt", tmp_path / "c.data.txt"
    for out, seed in ((a, 5), (b, 5), (c, 6)):
        assert main(["dataset", "--problem", "transfer", "--examples", "12", "--seed", str(seed),
                     "--out", str(out), "--attributes", "--json"]) == 0
    report = json.loads(capsys.readouterr().out.strip().splitlines()[0])
    assert {"examples", "classes", "seconds"} <= set(report)
    assert report["examples"] == 12 and sum(report["classes"].values()) == 12
    assert a.read_bytes() == b.read_bytes() and a.read_bytes() != c.read_bytes()
    for attr in ATTRIBUTES:
        pa, pb = attribute_path(a, attr), attribute_path(b, attr)
        assert pa.read_bytes() == pb.read_bytes()
        la, ta = parse_uci(pa.read_text())
        lb, tb = parse_uci(a.read_text())
        assert ta == tb and len(la) == 12           # same traces, same order, other labels
    assert attribute_path(a, "part_status").name == "a.part_status.data.txt"
    assert sorted(p.name for p in tmp_path.iterdir() if p.name.startswith(".")) == []   # no temp files


def test_cli_errors(tmp_path, capsys):
    with pytest.raises(SystemExit) as exc:
        main(["dataset", "--problem", "juggling", "--examples", "3", "--out", str(tmp_path / "x")])
    assert exc.value.code == 2
    with pytest.raises(SystemExit) as exc:
        main(["dataset", "--problem", "transfer", "--examples", "0", "--out", str(tmp_path / "x")])
    assert exc.value.code == 2
    with pytest.raises(SystemExit) as exc:
        main(["dataset", "--problem", "transfer", "--examples", "2", "--magnitude", "0.9-0.1",
              "--out", str(tmp_path / "x")])
    assert exc.value.code == 2
    assert main(["dataset", "--problem", "transfer", "--examples", "1",
                 "--out", str(tmp_path / "missing" / "x.txt")]) == 1
    assert "cannot write" in capsys.readouterr().err
