"""Monitoring profiles: learned from nominal runs, stored as frames, read back, checked against."""
import json

import numpy as np
import pytest

from cell.operation import ElementaryOperation
from recovery_ebl.__main__ import main
from recovery_ebl.errors import ProfileError
from recovery_ebl.monitoring import FEATURE_NAMES, Context, Profiles, features, profile_key, profile_name

from .conftest import copy_example, edit, load


def test_an_operations_kind_follows_what_the_robot_carries():
    types = {"peg_o1": "spacer_peg"}.get
    ctx = Context()
    ops = [ElementaryOperation("attach_tool", "sony_scara", ("gp_3",)),
           ElementaryOperation("transfer", "sony_scara", ((0, 0, 200, 0),)),
           ElementaryOperation("grasp", "gp_3", ("peg_o1",)),
           ElementaryOperation("insert", "sony_scara", ((0, 0, 58, 0),)),
           ElementaryOperation("ungrasp", "gp_3", ("peg_o1",)),
           ElementaryOperation("detach_tool", "sony_scara", ("gp_3",)),
           ElementaryOperation("depart", "sony_scara", ((0, 0, 200, 0),))]
    names = []
    for op in ops:
        names.append(profile_name(profile_key(op, ctx, types)))
        ctx = ctx.advance(op)
    assert names == ["profile_attach_tool_gp_3_empty", "profile_transfer_gp_3_empty", "profile_grasp_gp_3_spacer_peg",
                     "profile_insert_gp_3_spacer_peg", "profile_ungrasp_gp_3_spacer_peg",
                     "profile_detach_tool_gp_3_empty", "profile_depart_bare_empty"]


def test_profiles_round_trip_through_the_knowledge_base():
    rng = np.random.default_rng(0)
    samples = {("insert", "gp_3", "lock_pin"): list(rng.normal(0, 1, (6, len(FEATURE_NAMES)))),
               ("grasp", "gp_1", "side_plate"): list(rng.normal(5, 2, (4, len(FEATURE_NAMES)))),
               ("feed", "bare", "empty"): [np.zeros(len(FEATURE_NAMES))]}            # seen once: no profile
    profiles = Profiles.fit(samples, k=3, min_width=0.5)
    assert set(profiles.envelopes) == {"profile_insert_gp_3_lock_pin", "profile_grasp_gp_1_side_plate"}
    kb = load()
    for name in list(kb.frames.get_values("monitoring_profile", "subtypes")):
        kb.frames.delete_frame(name)
    kb.load_text(profiles.frames_text(), "<profiles>")
    back = Profiles.from_kb(kb)
    assert back.keys == profiles.keys
    for name, env in profiles.envelopes.items():
        np.testing.assert_allclose(back.envelopes[name].low_, env.low_, atol=5e-4)
        np.testing.assert_allclose(back.envelopes[name].high_, env.high_, atol=5e-4)
    trace = np.zeros((15, 6))
    assert profiles.check("profile_none", trace) is None
    inside = profiles.envelopes["profile_insert_gp_3_lock_pin"].mean_
    assert back.envelopes["profile_insert_gp_3_lock_pin"].check(inside) == []
    assert features(np.ones((15, 6))).shape == (len(FEATURE_NAMES),)


@pytest.mark.parametrize("old,new,needle", [
    ("profile_k: 5\n", "profile_k: wide\n", "slot profile_k holds 'wide', not a number"),
    ("envelope_mean: [", "envelope_mean: [1, ", "slot envelope_mean holds .*not a list of 42 numbers"),
    ("profile_tool: bare\n", "profile_tool: 7\n", "slot profile_tool holds 7, not a name"),
])
def test_a_profile_frame_that_is_not_one_is_named(tmp_path, old, new, needle):
    entry = copy_example(tmp_path)
    path = entry.parent / "monitoring.golog"
    text = path.read_text()
    path.write_text(text.replace(old, new, 1))
    with pytest.raises(ProfileError, match="monitoring profile profile_approach_bare_empty: " + needle):
        Profiles.from_kb(load(entry))


@pytest.mark.slow
def test_training_writes_the_profiles_the_knowledge_base_then_uses(tmp_path, capsys):
    entry = copy_example(tmp_path)
    out = entry.parent / "monitoring.golog"
    assert main(["train", "--kb", str(entry), "--runs", "2", "--seed", "7", "--out", str(out), "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["runs"] == 2 and report["profiles"] > 40
    text = out.read_text()
    assert text.startswith("% Monitoring profiles") and "--runs 2 --seed 7" in text
    profiles = Profiles.from_kb(load(entry))
    assert len(profiles) == report["profiles"]
    assert profiles.envelopes["profile_insert_gp_3_lock_pin"].n_runs_ == 2 * 8     # eight pins a run
    # the same seeds give the same file
    again = tmp_path / "again.golog"
    assert main(["train", "--kb", str(entry), "--runs", "2", "--seed", "7", "--out", str(again), "--json"]) == 0
    assert again.read_text() == text


@pytest.mark.parametrize("args,needle", [(["train", "--runs", "1"], "must be at least 2"),
                                         (["train", "--k", "-1"], "must be above 0")])
def test_train_usage_errors(args, needle, capsys):
    with pytest.raises(SystemExit) as raised:
        main(args)
    assert raised.value.code == 2 and needle in capsys.readouterr().err


def test_training_a_knowledge_base_with_a_broken_plan_step_says_which(tmp_path, capsys):
    entry = copy_example(tmp_path)
    edit(entry.parent / "product.golog", "mate_offset: [0, 0, 0, 0]", "mate_offset: [500, 0, 0, 0]")
    assert main(["train", "--kb", str(entry), "--runs", "2", "--out", str(tmp_path / "p.golog")]) == 1
    assert "out of the arm's reach" in capsys.readouterr().err
    assert not (tmp_path / "p.golog").exists()
