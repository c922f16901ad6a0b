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


def supervise(kb, seed, provocations, store, tutor=True, learned=True):
    """A run with the provoked faults (`tutor`: True for the scripted tutor, False for none, or a
    tutor class); without `learned`, failures are classified by their outcome."""
    supervisor = Supervisor.from_file(kb, seed)
    if not learned:
        supervisor.diagnoser = None
    supervisor.make_plan()
    schedule = FaultSchedule(list(provocations), np.random.default_rng(seed), recoverable=True)
    tutor = (ScriptedTutor if tutor is True else tutor)(schedule) if tutor else None
    recoverer = Recoverer(supervisor, store, tutor)
    report = supervisor.run(faults=schedule, recoverer=recoverer)
    return supervisor, schedule, recoverer, report


def test_a_defective_part_is_recovered_by_the_tutor_then_by_the_episode_learned_from_it(tmp_path):
    store = EpisodeStore(tmp_path / "episodes.sqlite")
    defective = [Provocation(100, "insertion", "defective", 0.9)]
    supervisor, schedule, recoverer, report = supervise(KB_FILE, 1, defective, store)
    assert schedule.injected and schedule.injected[0].fault.kind == "defective_part"
    bad = schedule.injected[0].fault.target
    assert [r.by for r in recoverer.records] == ["tutor"]
    assert any(p.startswith("discard_object(") and bad in p for p in recoverer.records[0].plan)
    assert report.completed and report.final.ok
    assert supervisor.account_parts() == []
    assert supervisor.cell.where(bad) == ("discarded", "bin_1")
    assert ("defective", bad) in supervisor.dispatcher.state and ("object_discarded", bad) in supervisor.dispatcher.state
    assert len(store) == 1
    # the next assembly meets the same failure: the episode recovers it, the tutor is not asked
    supervisor, schedule, recoverer, report = supervise(KB_FILE, 2, defective, store)
    assert [r.by for r in recoverer.records] == ["episode"] and recoverer.tutor.calls == 0
    assert report.completed and store.get(1).successes == 1


COLLISIONS = [Provocation(40, "approach-grasp", "collision", 0.9), Provocation(120, "approach-grasp", "collision", 0.9)]


def test_a_collision_whose_causes_disagree_asks_the_tutor_and_the_same_collision_later_needs_no_one():
    supervisor, schedule, recoverer, report = supervise(KB_FILE, 1, COLLISIONS, EpisodeStore(), learned=False)
    assert len(schedule.injected) == 2
    assert [r.by for r in recoverer.records] == ["tutor", "episode"]
    assert recoverer.diagnoses[0].failure == "collision" and not recoverer.diagnoses[0].unique
    assert report.completed and supervisor.account_parts() == []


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
    assert [r.by for r in recoverer.records] == ["replan"] and recoverer.tutor.calls == 0
    assert report.completed


def test_what_cannot_be_recovered_ends_in_a_safe_stop_with_the_robot_parked_and_every_part_accounted_for():
    obstacle = [Provocation(40, "approach-grasp", "fr_collision", 1.0)]
    supervisor, schedule, recoverer, report = supervise(KB_FILE, 1, obstacle, EpisodeStore(), tutor=RefusingTutor)
    assert schedule.injected and not report.completed and recoverer.tutor.calls >= 1
    # doing the operation again did not help: the causes that leave no trace were ruled out
    assert any(d is not None and d.notes and d.notes[0].startswith("ruled out") for d in recoverer.diagnoses)
    assert report.safe_stop is True
    seen = supervisor.cell.observe()
    assert seen["tool_id"] is None and seen["held"] is None
    robot = supervisor.cell.robot
    assert {("robot_free", robot), ("no_tool_attached", robot)} <= supervisor.dispatcher.state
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
    recoverer = Recoverer(supervisor, store, tutor)
    bad = {}

    def script(diagnosis):
        nonlocal answers
        bad["object"] = diagnosis.held
        answers = iter(["operators", "plan", f"fact defective({diagnosis.held})", "not a term (",
                        f"discard_object(sony_scara, gp_1, {diagnosis.held})", ""])
    recoverer.on_diagnosis = script
    report = supervisor.run(faults=schedule, recoverer=recoverer)
    assert tutor.calls == 1 and [r.by for r in recoverer.records] == ["tutor"], [(r.operation, r.failure, r.by, r.plan, r.note) for r in recoverer.records]
    assert any(line.startswith("failure: mating_failure") for line in shown)
    assert any("discard_object" in line for line in shown if isinstance(line, str) and "," in line)
    assert any(str(line).startswith("not understood") for line in shown)
    assert recoverer.records[0].plan == [f"discard_object(sony_scara, gp_1, {bad['object']})"]
    assert report.completed and len(store) == 1
    assert store.all()[0].schema.facts[0].name == "defective"
