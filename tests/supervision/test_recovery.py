"""Recovery in the loop: each path (tutor, episode, replanning), the safe stop, and the campaign's
contract. Faults are provoked at the plan's own places by seeded schedules."""
import json
import subprocess
import sys

import numpy as np
import pytest

from recovery_ebl.campaign import supervised_run
from recovery_ebl.faults import EVERY_FAULT, FaultSchedule, Provocation
from recovery_ebl.recovery import Recoverer, ScriptedTutor
from recovery_ebl.store import EpisodeStore
from recovery_ebl.supervisor import Supervisor

from .conftest import KB_FILE, copy_example, edit

RUN = [sys.executable, str(KB_FILE.parent / "run.py")]


class RefusingTutor(ScriptedTutor):
    """A person who gives no recovery plan, but clears the robot's way when a safe stop asks."""

    def recovery(self, recoverer, diagnosis):
        self.calls += 1
        return None


def supervise(kb, seed, provocations, store, tutor=True, learned=True, assume=True):
    """A run with the provoked faults (`tutor`: True for the scripted tutor, False for none, or a
    tutor class); without `learned`, failures are classified by their outcome; `assume`: the
    Recoverer's."""
    supervisor = Supervisor.from_file(kb, seed, diagnosis=learned)
    supervisor.make_plan()
    schedule = FaultSchedule(list(provocations), np.random.default_rng(seed), recoverable=True)
    tutor = (ScriptedTutor if tutor is True else tutor)(schedule) if tutor else None
    recoverer = Recoverer(supervisor, store, tutor, assume=assume)
    report = supervisor.run(faults=schedule, recoverer=recoverer)
    return supervisor, schedule, recoverer, report


DEFECTIVE = [Provocation(100, "insertion", "defective", 0.9)]


def recovered_by(recoverer):
    """How each failure was recovered, leaving out the deviations that were no failure (a step that
    went on: a recovery's own motion straying just outside a band, docs/supervisor.md)."""
    return [r.by for r in recoverer.records if r.by != "unconfirmed"]


def test_a_defective_part_is_recovered_by_the_tutor_then_by_the_episode_learned_from_it(tmp_path):
    """Without assumptions, the causes that disagree (the part or the plate it goes into) need the tutor."""
    store = EpisodeStore(tmp_path / "episodes.sqlite")
    supervisor, schedule, recoverer, report = supervise(KB_FILE, 1, DEFECTIVE, store, assume=False)
    assert schedule.injected and schedule.injected[0].fault.kind == "defective_part"
    bad = schedule.injected[0].fault.target
    assert recovered_by(recoverer) == ["tutor"]
    assert any(p.startswith(("discard_object(", "discard_displaced_object(")) and bad in p
               for p in recoverer.records[0].plan)
    assert report.completed and report.final.ok
    assert supervisor.account_parts() == []
    assert supervisor.cell.where(bad) == ("discarded", "bin_1")
    assert ("defective", bad) in supervisor.dispatcher.state and ("object_discarded", bad) in supervisor.dispatcher.state
    assert len(store) == 1
    # the next assembly meets the same failure: the episode recovers it, the tutor is not asked
    supervisor, schedule, recoverer, report = supervise(KB_FILE, 2, DEFECTIVE, store, assume=False)
    assert recovered_by(recoverer) == ["episode"] and recoverer.tutor.calls == 0
    assert report.completed and store.get(1).successes == 1


def test_when_the_sensors_cannot_tell_the_causes_apart_the_likeliest_is_assumed_and_the_redo_verifies_it():
    """Seed 001's spacer peg: the part or the plate it goes into may be defective, or something is in
    the way. The camera sees nothing in the way; the part being mated is assumed defective, replaced,
    and the mating done again confirms it; the episode learned keeps the assumption as its fact."""
    store = EpisodeStore()
    supervisor, schedule, recoverer, report = supervise(KB_FILE, 1, DEFECTIVE, store)
    bad = schedule.injected[0].fault.target
    diagnosis = recoverer.diagnoses[0]
    assert not diagnosis.unique and "the sensors rule out unexpected_object" in diagnosis.notes
    assert [c.name for c in diagnosis.causes][:2] == ["defective_part", "defective_host"]
    assert recovered_by(recoverer) == ["replan"] and recoverer.tutor.calls == 0
    assert recoverer.records[0].note == "assumed defective_part"
    # the part jammed may have moved in the jaws: it goes into the bin all the same
    assert ("object_displaced_in_robot", bad, supervisor.cell.robot) in diagnosis.state
    assert any(p.startswith("discard_displaced_object(") and bad in p for p in recoverer.records[0].plan)
    assert report.completed and report.final.ok and supervisor.account_parts() == []
    assert "defective(" in store.get(recoverer.records[0].learned).schema.text()


def test_a_wrong_assumption_is_ruled_out_by_the_failed_redo(tmp_path):
    """Told to assume first that the plate lies a little out of place (nothing to change: the
    mating is tried again), the supervisor finds the mating fails again, rules that out, and then
    assumes the part defective."""
    kb = copy_example(tmp_path)
    edit(kb.with_name("diagnosis.golog"), "cause_preference([", "cause_preference([misplaced_part, ")
    supervisor, schedule, recoverer, report = supervise(kb, 1, DEFECTIVE, EpisodeStore(), learned=False)
    assert recoverer.diagnoses[0].causes[0].name == "misplaced_part"
    later = [d for d in recoverer.diagnoses[1:] if d is not None]
    assert later and "misplaced_part" not in {c.name for c in later[0].causes}
    assert any(n.startswith("ruled out by the failed recovery") and "misplaced_part" in n for n in later[0].notes)
    assert "assumed defective_part" in [r.note for r in recoverer.records]
    assert report.completed and supervisor.account_parts() == []


COLLISIONS = [Provocation(40, "approach-grasp", "collision", 0.9), Provocation(120, "approach-grasp", "collision", 0.9)]


def test_the_camera_rules_out_an_object_in_the_way_and_a_collision_is_recovered_without_the_tutor():
    """Classified by its outcome alone (a collision), the hit has causes that leave no trace and an
    object in the way; the camera sees no foreign object once the cell has settled."""
    supervisor, schedule, recoverer, report = supervise(KB_FILE, 1, COLLISIONS, EpisodeStore(), learned=False)
    assert len(schedule.injected) == 2
    first = recoverer.diagnoses[0]
    assert first.failure == "collision" and first.unique and "the sensors rule out unexpected_object" in first.notes
    assert recovered_by(recoverer) == ["replan", "episode"] and recoverer.tutor.calls == 0
    assert report.completed and supervisor.account_parts() == []


def test_an_object_left_standing_in_the_way_is_seen_and_taken_away_by_the_tutor():
    """Only a person can take away what the cell does not know: no plan is tried around it."""
    obstacle = [Provocation(13, "transfer", "front_col", 1.0)]
    supervisor, schedule, recoverer, report = supervise(KB_FILE, 1, obstacle, EpisodeStore(), learned=False)
    first = recoverer.diagnoses[0]
    assert [c.name for c in first.causes] == ["unexpected_object"] and "the sensors confirm unexpected_object" in first.notes
    assert recoverer.records[0].by == "tutor" and recoverer.records[0].note.startswith("took object_")
    assert report.completed and supervisor.account_parts() == []


def test_a_hit_while_carrying_moves_the_part_in_the_jaws_and_it_is_grasped_again_where_the_camera_sees_it():
    """Seed 000's example: an object hits the gripper during a transfer and the part moves without
    falling. The part is put down and grasped again (the grasp aimed where the camera sees it)."""
    hit = [Provocation(13, "transfer", "back_col", 0.9)]      # the transfer that carries the first side plate
    supervisor, schedule, recoverer, report = supervise(KB_FILE, 1, hit, EpisodeStore(), learned=False)
    held = "sp_o1"
    first = recoverer.diagnoses[0]
    assert ("object_displaced_in_robot", held, supervisor.cell.robot) in first.state
    record = recoverer.records[0]
    assert record.by == "replan" and record.plan[0] == f"putdown_displaced_object(sony_scara, gp_1, {held})"
    # grasped again where it lay, it was assembled where it belongs (the final check's tolerance)
    assert any(s.text.startswith(("pickup_object(", "pickup_part(")) and held in s.text for s in report.steps)
    assert report.completed and report.final.ok and supervisor.account_parts() == []


def test_a_part_that_falls_from_the_jaws_onto_a_station_is_cleared_to_the_buffer_first():
    slip = [Provocation(71, "motion-with-part", "slip", 0.9)]
    supervisor, schedule, recoverer, report = supervise(KB_FILE, 1, slip, EpisodeStore(), learned=False)
    first = recoverer.diagnoses[0]
    fallen = next(f[1] for f in first.state if f[0] == "object_in_the_way")
    # the jaws no longer hold the part the robot carried: a lost part, whatever the insert reported
    assert first.failure == "part_lost" and f"the jaws do not hold {fallen}: the camera sees it lying loose" in first.notes
    assert recoverer.records[0].by == "replan" and recoverer.records[0].plan[0].startswith("clear_object(")
    assert fallen in recoverer.records[0].plan[0]
    assert report.completed and report.final.ok and supervisor.account_parts() == []


def test_the_learned_classification_names_the_collision_and_lets_the_supervisor_replan():
    supervisor, schedule, recoverer, report = supervise(KB_FILE, 1, COLLISIONS, EpisodeStore())
    diagnoses = [d for d in recoverer.diagnoses if d is not None]
    assert diagnoses and all(d.problem == "approach-grasp" and d.learned for d in diagnoses)
    # a moving object hitting from a side (the UCI class "collision") leaves nothing in the state
    for diagnosis, record in zip(diagnoses, recoverer.records):
        if diagnosis.learned["behaviour"] == "collision":
            assert diagnosis.failure == "side_collision" and diagnosis.unique and record.by in ("replan", "episode")
    assert "replan" in [r.by for r in recoverer.records] and report.completed


def test_when_no_cause_leaves_a_trace_the_supervisor_replans_without_the_tutor(tmp_path):
    kb = copy_example(tmp_path)
    edit(kb.with_name("diagnosis.golog"), "cause_fact(unexpected_object, _, unexpected_object_present).\n", "")
    supervisor, schedule, recoverer, report = supervise(kb, 1, [Provocation(40, "approach-grasp", "collision", 0.9)],
                                                        EpisodeStore())
    assert recoverer.diagnoses[0].unique
    assert recovered_by(recoverer) == ["replan"] and recoverer.tutor.calls == 0
    assert report.completed


def test_what_cannot_be_recovered_ends_in_a_safe_stop_with_the_robot_parked_and_every_part_accounted_for():
    obstacle = [Provocation(40, "approach-grasp", "fr_collision", 1.0)]
    supervisor, schedule, recoverer, report = supervise(KB_FILE, 1, obstacle, EpisodeStore(), tutor=RefusingTutor)
    assert schedule.injected and not report.completed and recoverer.tutor.calls >= 1
    # the camera sees the object: no plan is tried round it, and the tutor gives none
    assert "the sensors confirm unexpected_object" in recoverer.diagnoses[0].notes
    assert recoverer.records[0].by == "none"
    assert report.safe_stop is True
    seen = supervisor.cell.observe()
    assert seen["tool_id"] is None and seen["held"] is None
    robot = supervisor.cell.robot
    assert {("robot_free", robot), ("no_tool_attached", robot)} <= supervisor.dispatcher.state
    assert supervisor.account_parts() == []


def test_a_part_missing_from_its_feeder_is_replaced_by_the_next_the_feeder_presents():
    """A feeder's faults explain a part missing at a feeder; the jaws that closed on nothing rule
    out a broken tool, the tool sensor a missing one."""
    supervisor, schedule, recoverer, report = supervise(KB_FILE, 1, [Provocation(1, "grasp", "missing", 0.9)],
                                                        EpisodeStore())
    diagnosis = recoverer.diagnoses[0]
    assert diagnosis.step.operator == "pick_part_from_feeder" and diagnosis.failure == "grasp_failure"
    assert [c.name for c in diagnosis.causes] == ["missing_part", "feeder_jammed", "misplaced_part", "feeder_stock_empty"]
    assert {"the sensors rule out tool_breakdown", "the sensors rule out missing_tool"} <= set(diagnosis.notes)
    assert recovered_by(recoverer) == ["replan"] and recoverer.records[0].plan[0].startswith("feed_part(")
    assert report.completed and supervisor.account_parts() == []


def test_a_pin_missing_from_its_pallet_without_a_spare_ends_in_a_safe_stop_that_knows_it_missing():
    """No feeder's fault explains a pin missing from its pallet. With no spare pin, the supervisor
    assumes it lies a little out of place and grasps again; the jaws close on nothing again, the
    pin is missing, and the safe stop's state says so (the grasp tried, not a peek at the cell)."""
    supervisor, schedule, recoverer, report = supervise(KB_FILE, 1, [Provocation(150, "grasp", "missing", 0.9)],
                                                        EpisodeStore())
    pin = schedule.injected[0].fault.target
    first, second = (d for d in recoverer.diagnoses if d is not None)
    assert first.step.operator == "pick_part_from_pallet" and pin.startswith("p_o")
    assert [c.name for c in first.causes] == ["missing_part", "misplaced_part"]
    assert "the sensors rule out pallet_system_breakdown" in first.notes
    assert [c.name for c in second.causes] == ["missing_part"] and second.unique
    assert recoverer.records[-1].note == "assumed misplaced_part; done again, it failed"
    assert not report.completed and report.safe_stop
    assert ("missing", pin) in supervisor.dispatcher.state
    assert not any(f[0] == "part_in_pallet" and f[1] == pin for f in supervisor.dispatcher.state)
    assert supervisor.account_parts() == []


def test_a_part_gone_from_the_product_leaves_its_component_unassembled_and_is_not_taken_apart_again():
    """Soak seed 634: a side plate vanished from the fixture while a recovery took the product
    apart. Assumed missing, it must also stop being the component it was: else the plan from that
    state disassembles it again, the jaws close on nothing once more, and the safe stop's knowledge
    base still has it in the fixture."""
    supervisor = Supervisor.from_file(KB_FILE, 1)
    supervisor.make_plan()
    recoverer = Recoverer(supervisor, EpisodeStore(), None)
    state = set(supervisor.dispatcher.state)
    state |= {("assembled", "cranf_sp1", "cranfield_benchmark", "fix_1"), ("represented_by", "cranf_sp1", "sp_o1"),
              ("assembled", "cranf_peg1", "cranfield_benchmark", "fix_1"), ("represented_by", "cranf_peg1", "peg_o1")}
    recoverer._set_state(state | {("missing", "sp_o1")})
    told = supervisor.dispatcher.state
    assert ("missing", "sp_o1") in told
    assert not any(fact[0] in ("assembled", "represented_by") and "cranf_sp1" in fact for fact in told)
    assert {("assembled", "cranf_peg1", "cranfield_benchmark", "fix_1"), ("represented_by", "cranf_peg1", "peg_o1")} <= told


def test_a_plan_out_of_time_while_grounding_is_no_plan_not_a_crash():
    """Soak seed 99: the planning limit ran out while grounding (the limits now hold there too), and
    the LimitExceeded came out of the supervisor."""
    supervisor = Supervisor.from_file(KB_FILE, 1)
    supervisor.make_plan()
    recoverer = Recoverer(supervisor, EpisodeStore(), None)
    recoverer.planning_limit = 0
    assert recoverer.plan_from(set(supervisor.dispatcher.state)) is None


def test_a_recovery_that_gives_up_leaves_the_likeliest_cause_in_the_state(monkeypatch):
    """Too deep to try anything, the causes disagreeing: the safe stop's state is the likeliest
    cause's (the pin missing), not the pin at its place where the jaws closed on nothing."""
    monkeypatch.setattr("recovery_ebl.recovery.MAX_DEPTH", -1)
    supervisor, schedule, recoverer, report = supervise(KB_FILE, 1, [Provocation(150, "grasp", "missing", 0.9)],
                                                        EpisodeStore())
    pin = schedule.injected[0].fault.target
    assert not recoverer.diagnoses[0].unique
    assert [(r.by, r.note) for r in recoverer.records] == [("none", "recovery nested too deep")]
    assert report.safe_stop and ("missing", pin) in supervisor.dispatcher.state
    assert supervisor.account_parts() == []


def test_a_supervised_run_reports_the_design_keys():
    run = supervised_run(KB_FILE, 3, 3, EpisodeStore())
    summary = run.summary()
    for key in ("completed", "faults_injected", "detected", "diagnosed_correctly", "recovered_by",
                "episodes_learned", "seconds"):
        assert key in summary
    assert set(summary["recovered_by"]) == {"episode", "replan", "tutor"}
    assert summary["faults_injected"] == len(run.injected) and summary["detected"] <= summary["faults_injected"]


@pytest.mark.slow
def test_a_campaign_from_the_command_line_keeps_its_episodes_and_the_store_can_be_inspected(tmp_path):
    store = tmp_path / "episodes.sqlite"
    done = subprocess.run(RUN + ["--faults", "3", "--seed", "5", "--runs", "2", "--store", str(store), "--json",
                                 "--plot", str(tmp_path / "autonomy.svg")], capture_output=True, text=True, timeout=600)
    assert done.returncode in (0, 1), done.stderr
    summary = json.loads(done.stdout)
    assert len(summary["runs"]) == 2
    for key in ("completed", "faults_injected", "detected", "diagnosed_correctly", "recovered_by",
                "episodes_learned", "seconds"):
        assert key in summary and all(key in run for run in summary["runs"])
    assert summary["episodes_learned"] == sum(r["episodes_learned"] for r in summary["runs"])
    assert (tmp_path / "autonomy.svg").read_text().startswith("<svg")
    listed = subprocess.run([sys.executable, "-m", "recovery_ebl", "episodes", "list", "--store", str(store), "--json"],
                            capture_output=True, text=True, timeout=60)
    episodes = json.loads(listed.stdout)["episodes"]
    assert len(episodes) == summary["episodes_learned"] > 0
    shown = subprocess.run([sys.executable, "-m", "recovery_ebl", "episodes", "show", str(episodes[0]["id"]),
                            "--store", str(store)], capture_output=True, text=True, timeout=60)
    assert shown.stdout.startswith(f"Frame: episode_{episodes[0]['id']} {{") and "episode_schema: episode(" in shown.stdout
    gone = subprocess.run([sys.executable, "-m", "recovery_ebl", "episodes", "forget", str(episodes[0]["id"]),
                           "--store", str(store)], capture_output=True, text=True, timeout=60)
    assert gone.returncode == 0
    missing = subprocess.run([sys.executable, "-m", "recovery_ebl", "episodes", "show", str(episodes[0]["id"]),
                              "--store", str(store)], capture_output=True, text=True, timeout=60)
    assert missing.returncode == 1 and "no episode" in missing.stderr


def test_every_fault_menu_names_known_classes():
    for problem, label in EVERY_FAULT:
        Provocation(0, problem, label)
    with pytest.raises(ValueError, match="has no fault 'sideways'"):
        Provocation(0, "transfer", "sideways")


def test_a_person_at_the_prompt_gives_the_recovery_and_it_is_learned():
    """The person asks for the planner's suggestion, states the fact they see, types the plan."""
    from recovery_ebl.recovery import PromptTutor
    supervisor = Supervisor.from_file(KB_FILE, 1)
    supervisor.make_plan()
    schedule = FaultSchedule([Provocation(100, "insertion", "defective", 0.9)], np.random.default_rng(1),
                             recoverable=True)
    shown, answers = [], iter([])

    def read(prompt):
        shown.append(prompt)
        return next(answers)

    tutor = PromptTutor(read, shown.append)
    store = EpisodeStore()
    recoverer = Recoverer(supervisor, store, tutor, assume=False)
    bad = {}

    def script(diagnosis):
        nonlocal answers
        bad["object"] = diagnosis.held
        answers = iter(["operators", "plan", f"fact defective({diagnosis.held})", "not a term (",
                        f"discard_displaced_object(sony_scara, gp_1, {diagnosis.held})", ""])
    recoverer.on_diagnosis = script
    report = supervisor.run(faults=schedule, recoverer=recoverer)
    assert tutor.calls == 1 and recovered_by(recoverer) == ["tutor"], \
        [(r.operation, r.failure, r.by, r.plan, r.note) for r in recoverer.records]
    assert any(line.startswith("failure: mating_failure") for line in shown)
    assert any("discard_displaced_object" in line for line in shown if isinstance(line, str) and "," in line)
    assert any(str(line).startswith("not understood") for line in shown)
    assert recoverer.records[0].plan == [f"discard_displaced_object(sony_scara, gp_1, {bad['object']})"]
    assert report.completed and len(store) == 1
    assert store.all()[0].schema.facts[0].name == "defective"
