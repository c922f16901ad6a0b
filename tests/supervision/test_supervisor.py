"""The whole Cranfield assembly executed in the cell under supervision."""
import hashlib
import json
import math
import subprocess
import sys

import pytest

from recovery_ebl.dispatch import StepStatus, Verdict
from recovery_ebl.supervisor import Supervisor

from .conftest import EXAMPLE, KB_FILE

RUN = EXAMPLE / "run.py"


def traces_digest(report) -> str:
    digest = hashlib.sha256()
    for step in report.steps:
        for result in step.results:
            digest.update(result.trace.tobytes())
    return digest.hexdigest()


@pytest.mark.slow
def test_the_whole_assembly_runs_and_the_bodies_show_the_product(nominal_run):
    supervisor, report = nominal_run
    assert report.completed, report.deviation and report.deviation.reason
    assert report.plan_length == 53 and len(report.steps) == 53 and report.elementary_operations == 191
    assert all(s.status is StepStatus.DONE for s in report.steps)
    # every observable goal of every task operation was verified by the sensors
    verdicts = [g.verdict for s in report.steps for g in s.goals]
    assert Verdict.CONTRADICTED not in verdicts and verdicts.count(Verdict.VERIFIED) == 102
    unobservable = {g.goal.split("(")[0] for s in report.steps for g in s.goals if g.verdict is Verdict.UNOBSERVABLE}
    assert unobservable == {"object_type", "next_object_name"}
    # the simulation's bodies: 17 components mated at the product's mating positions
    final = report.final
    assert final.components_in_place == len(final.components) == 17
    bodies = supervisor.cell.inspect()
    mated = {name for name, body in bodies.items() if body["state"] == "mated"}
    assert mated == {c.object for c in final.components}
    fixture = supervisor.cell.layout.resources["fix_1"]
    for c in final.components:
        x, y, z, _ = bodies[c.object]["bottom"]
        assert abs(x / 1000 - fixture.center[0]) < 0.1 and abs(y / 1000 - fixture.center[1]) < 0.05
        assert math.dist((x, y, z), c.expected[:3]) < 1.0
    assert final.goal_satisfied and final.frames_agree
    # no operation without its learned profile, and none left it
    assert report.unprofiled_operations == 0
    assert supervisor.cell.world.overlaps() == []


def test_task_operations_name_their_monitoring_profiles(nominal_run):
    supervisor, _ = nominal_run
    kb = supervisor.kb
    step = next(s for s in supervisor.steps if s.operator == "assemble_component" and "cranf_cb1" in s.text())
    text = kb.show_frame(step.name)
    assert "monitoring_profile: [\n  profile_transfer_gp_2_cross_bar,\n  profile_insert_gp_2_cross_bar," in text
    profile = kb.show_frame("profile_insert_gp_2_cross_bar")
    assert "isa: monitoring_profile" in profile and "profile_features: f2" in profile
    assert len(kb.frames.get_values("monitoring_profile", "subtypes")) == len(supervisor.profiles) > 40


@pytest.mark.slow
def test_the_same_seed_gives_the_same_traces_byte_for_byte(nominal_run):
    _, report = nominal_run
    again = Supervisor.from_file(KB_FILE, seed=1).run()
    assert traces_digest(again) == traces_digest(report)
    assert [s.observation for s in again.steps] == [s.observation for s in report.steps]
    other = Supervisor.from_file(KB_FILE, seed=2).run()
    assert other.completed and traces_digest(other) != traces_digest(report)


def run_cli(*args):
    done = subprocess.run([sys.executable, str(RUN), *args], capture_output=True, text=True, timeout=600)
    return done.returncode, done.stdout, done.stderr


@pytest.mark.slow
def test_run_py_keeps_the_design_contract(tmp_path):
    code, out, err = run_cli("--faults", "0", "--seed", "1", "--json", "--trace", str(tmp_path / "t.svg"),
                             "--trace-op", "20.2")
    assert code == 0, err
    report = json.loads(out)
    for key in ("completed", "faults_injected", "detected", "diagnosed_correctly", "recovered_by",
                "episodes_learned", "seconds"):
        assert key in report
    assert report["completed"] is True and report["task_operations"] == 53
    assert report["faults_injected"] == report["detected"] == report["episodes_learned"] == 0
    assert report["recovered_by"] == {"episode": 0, "replan": 0, "tutor": 0}
    assert report["final_check"]["components_in_place"] == 17
    trace = report["trace"]
    assert trace["operation"] == "insert(sony_scara, [-45, 405, 58, 0])"      # task operation 20: peg1
    assert trace["profile"] == "profile_insert_gp_3_spacer_peg" and trace["excursions"] == []
    svg = (tmp_path / "t.svg").read_text()
    assert "20.2 insert(sony_scara" in svg and "profile_insert_gp_3_spacer_peg" in svg


@pytest.mark.slow
def test_run_py_campaign_and_animation(tmp_path):
    pytest.importorskip("matplotlib")
    gif = tmp_path / "a.gif"
    code, out, err = run_cli("--seed", "4", "--runs", "2", "--json", "--animate", str(gif), "--every", "600")
    assert code == 0, err
    report = json.loads(out)
    assert report["runs_completed"] == 2 and [r["seed"] for r in report["runs"]] == [4, 5]
    assert report["animation"]["frames"] > 10 and gif.read_bytes()[:3] == b"GIF"


@pytest.mark.parametrize("args,needle", [
    (["--faults", "2", "--animate", "x.gif"], "--animate, --trace and --show draw a fault-free run"),
    (["--plot", "x.svg"], "--plot draws a campaign"),
    (["--animate", "x.txt"], "use a .gif or .mp4"),
    (["--trace-op", "3.1"], "--trace-op needs --trace"),
    (["--trace", "t.png", "--trace-op", "0.1"], "count from 1"),
    (["--runs", "0"], "must be at least 1"),
])
def test_run_py_usage_errors(args, needle):
    code, _, err = run_cli(*args)
    assert code == 2 and needle in err


def test_run_py_names_a_knowledge_base_it_cannot_load(tmp_path):
    code, out, err = run_cli("--kb", str(tmp_path / "nothing.golog"), "--json")
    assert code == 1 and "nothing.golog" in json.loads(out)["error"]


def test_run_py_shows_a_task_operation_after_planning_only():
    code, out, err = run_cli("--show", "30", "--json")
    assert code == 0, err
    frame = json.loads(out)["frame"]
    assert frame.startswith("Frame: cranfield_plan_30_assemble_component {") and "monitoring_profile: [" in frame


@pytest.mark.parametrize("args,needle", [(["--show", "99"], "--show 99: the plan has 53 task operations"),
                                         (["--trace", "t.png", "--trace-op", "20.9"],
                                          "--trace-op 20.9: task operation 20 (assemble_component("),
                                         (["--trace", "/no/such/dir/t.png"], "there is no directory /no/such/dir"),
                                         (["--seed", "-3"], "must be at least 0")])
def test_run_py_refuses_operations_the_plan_does_not_have(args, needle):
    code, _, err = run_cli(*args)
    assert code == 2 and needle in err


def test_run_py_names_the_frame_of_an_impossible_cell_in_one_line(tmp_path):
    from .conftest import copy_example, edit
    entry = copy_example(tmp_path)
    edit(entry.parent / "cell.golog", "resource_location: [370, 60]", "resource_location: [330, 240]")
    code, out, err = run_cli("--kb", str(entry))
    assert code == 1 and "Traceback" not in err and len(err.strip().splitlines()) == 1
    assert f"{entry}: resource 'feeder_cb': its footprint overlaps that of 'feeder_sp'" in err


@pytest.mark.slow
def test_the_reported_seconds_are_the_wall_time_of_the_run(nominal_run):
    import time
    start = time.perf_counter()
    report = Supervisor.from_file(KB_FILE, seed=3).run()
    wall = time.perf_counter() - start
    assert report.completed and 0.9 * wall <= report.seconds <= wall
    assert report.planning_seconds < report.seconds


def test_the_final_check_minds_the_turn_of_a_plate_not_of_a_round_pin(nominal_run):
    supervisor, _ = nominal_run
    world = supervisor.cell.world
    for name, ok in (("p_o1", True), ("sp_o1", False)):
        body = world.parts[name].body
        angle = body.angle
        body.angle = angle + math.radians(5)
        try:
            check = supervisor.final_check(supervisor.dispatcher)
        finally:
            body.angle = angle
        assert next(c for c in check.components if c.object == name).ok is ok
