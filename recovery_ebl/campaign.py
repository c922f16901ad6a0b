"""Campaigns: supervised assemblies with faults provoked at random places, recovered by episode,
replanning or the tutor, the episode store kept from one run to the next so that the cell needs the
tutor less each time (seed 001: "progressive independence of the human operator").

    store = EpisodeStore("episodes.sqlite")
    for seed in range(1, 21):
        run = supervised_run("examples/cranfield/cranfield.golog", seed, faults=5, store=store)
        run.summary()["recovered_by"], run.tutor_calls
"""
from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import NotRequired, TypedDict

import numpy as np

from cell.operation import ElementaryOperation
from golog.kb import KnowledgeBase
from golog.terms import Struct, Var, resolve

from .adaptive import MOTION_RECOVERIES, AdaptiveSetup, MotionEvent, MotionRecoveredBy, MotionRecovery
from .diagnosis import Diagnosis
from .dispatch import StepReport
from .faults import ANOMALY_OF, RECOVERABLE, FaultSchedule, Injected
from .nodes import TaskGraph
from .recovery import RecoveredBy, Recoverer, Recovery, ScriptedTutor, Tutor
from .store import EpisodeStore
from .supervisor import RunReport, Supervisor

RECOVERY_KINDS = (RecoveredBy.EPISODE, RecoveredBy.REPLAN, RecoveredBy.TUTOR)


class FaultRecord(TypedDict):
    """A provoked fault in a run's summary."""
    problem: str
    fault: str
    operation: str
    magnitude: float
    detected: bool
    diagnosis: str | None


class RecoveryRecord(TypedDict):
    """A recovery in a run's summary."""
    task_operation: str
    failure: str | None
    by: str                      # a RecoveredBy value
    plan: list[str]
    depth: int
    note: NotRequired[str]


class FinalCheckRecord(TypedDict):
    components_in_place: int
    components: int
    goal_satisfied: bool
    frames_agree: bool


class MotionEventRecord(TypedDict):
    key: list[int | str]
    operation: str
    depth: int
    truth: str | None
    recovered_by: str            # a MotionRecoveredBy value
    adaptive_node: int | None
    again: bool


class MotionSummary(TypedDict):
    """The anomalies a run met inside motions, and what became of them."""
    anomalies: int
    classified_correctly: int
    with_truth: int
    during_recoveries: int
    recovered_by: dict[str, int]
    demonstrations: int
    events: list[MotionEventRecord]


class RunSummary(TypedDict):
    """One supervised run in the DESIGN.md keys (the JSON the campaigns print)."""
    completed: bool
    faults_injected: int
    detected: int
    diagnosed_correctly: int
    recovered_by: dict[str, int]
    episodes_learned: int
    tutor_calls: int
    seconds: float
    seed: int
    parts_unaccounted: list[str]
    faults: list[FaultRecord]
    recoveries: list[RecoveryRecord]
    final_check: NotRequired[FinalCheckRecord]
    safe_stop: NotRequired[bool]
    robot_safe: NotRequired[bool]
    motion_level: NotRequired[MotionSummary]


class CampaignSummary(TypedDict):
    """The DESIGN.md keys summed over a campaign, with each run's summary."""
    completed: bool
    runs_completed: int
    faults_injected: int
    detected: int
    diagnosed_correctly: int
    episodes_learned: int
    tutor_calls: int
    recovered_by: dict[str, int]
    safe_stops: int
    parts_unaccounted: int
    seconds: float
    runs: list[RunSummary]


@dataclass
class CampaignRun:
    """One supervised assembly with provoked faults."""
    report: RunReport
    injected: list[Injected]
    recoveries: list[Recovery]
    episodes_learned: int
    tutor_calls: int
    parts: list[str]                       # parts the cell and the knowledge base disagree about
    seconds: float
    diagnoses: list[Diagnosis] = field(default_factory=list)
    met: list[tuple[str, np.ndarray, str]] = field(default_factory=list)   # (problem, 15-sample trace, class) of
    # each detected fault of a learned problem, at the operation it was provoked in
    motion_events: list[MotionEvent] = field(default_factory=list)    # anomalies met at the motion level

    @property
    def detected(self) -> int:
        return sum(f.detected for f in self.injected)

    @property
    def diagnosed_correctly(self) -> int:
        return sum(f.diagnosis == "correct" for f in self.injected)

    def recovered_by(self) -> dict[str, int]:
        return {kind.value: sum(r.by is kind for r in self.recoveries) for kind in RECOVERY_KINDS}

    def summary(self) -> RunSummary:
        """The DESIGN.md keys of one run, and what was met."""
        report = self.report
        out: RunSummary = {"completed": report.completed, "faults_injected": len(self.injected), "detected": self.detected,
               "diagnosed_correctly": self.diagnosed_correctly, "recovered_by": self.recovered_by(),
               "episodes_learned": self.episodes_learned, "tutor_calls": self.tutor_calls,
               "seconds": round(self.seconds, 3), "seed": report.seed,
               "parts_unaccounted": self.parts,
               "faults": [{"problem": f.provocation.problem, "fault": f.truth, "operation": str(f.operation),
                           "magnitude": round(f.provocation.magnitude, 3), "detected": f.detected,
                           "diagnosis": f.diagnosis} for f in self.injected],
               "recoveries": [_recovery_record(r) for r in self.recoveries]}
        if report.final is not None:
            out["final_check"] = {"components_in_place": report.final.components_in_place,
                                  "components": len(report.final.components),
                                  "goal_satisfied": report.final.goal_satisfied, "frames_agree": report.final.frames_agree}
        if report.safe_stop is not None:
            out["safe_stop"] = True
            out["robot_safe"] = report.safe_stop
        if self.motion_events:
            out["motion_level"] = motion_summary(self.motion_events)
        return out


def _recovery_record(recovery: Recovery) -> RecoveryRecord:
    record: RecoveryRecord = {"task_operation": recovery.operation, "failure": recovery.failure,
                              "by": recovery.by.value, "plan": recovery.plan, "depth": recovery.depth}
    if recovery.note:
        record["note"] = recovery.note
    return record


def motion_summary(events: list[MotionEvent]) -> MotionSummary:
    """The anomalies met inside motions: how many, classified right, and what recovered each (the
    nested ones are counted in the anomaly that started them)."""
    first = [e for e in events if e.depth == 1]
    return {"anomalies": len(events), "classified_correctly": sum(e.truth == e.key[1] for e in events),
            "with_truth": sum(e.truth is not None for e in events),
            "during_recoveries": sum(e.depth > 1 for e in events),
            "recovered_by": {kind.value: sum(e.recovered_by is kind for e in first) for kind in MOTION_RECOVERIES},
            "demonstrations": sum(e.recovered_by is MotionRecoveredBy.DEMONSTRATION for e in events),
            "events": [{"key": list(e.key), "operation": e.operation, "depth": e.depth, "truth": e.truth,
                        "recovered_by": e.recovered_by.value, "adaptive_node": e.adaptive_node, "again": e.again}
                       for e in events]}


def truth_failure(kb: KnowledgeBase, injected: Injected) -> str | None:
    """The failure class a provoked fault should be diagnosed as."""
    problem, label = injected.provocation.problem, injected.provocation.label
    if problem == "insertion":
        return "mating_failure"
    if problem == "grasp":
        return "grasp_failure"
    failure = Var("F")
    for _ in kb.engine.solve(Struct("learned_failure", (problem, label, failure))):
        return str(resolve(failure))
    return None


def supervised_run(kb_path: str | Path, seed: int, faults: int, store: EpisodeStore | None = None,
                   menu: Sequence[tuple[str, str]] = RECOVERABLE, tutor: Tutor | None = None,
                   on_report: Callable[[StepReport], object] | None = None, assume: bool = True,
                   adaptive: AdaptiveSetup | None = None) -> CampaignRun:
    """Plan and execute one assembly with `faults` faults drawn from `menu` ((problem, label)
    pairs), recovering from them with `store`'s episodes, replanning and `tutor` (by default the
    scripted tutor, who saw the faults happen); `assume`: the Recoverer's. With `adaptive`, anomalies
    inside motions are first recovered at the motion level (its adaptive nodes and demonstrator),
    faults may strike recovery motions too, and what the motion level cannot recover goes on to the
    task level."""
    start = time.perf_counter()
    store = store if store is not None else EpisodeStore()
    supervisor = Supervisor.from_file(kb_path, seed)
    steps = supervisor.make_plan()
    schedule = FaultSchedule.random(faults, sum(len(s.elementary) for s in steps), seed, menu)
    tutor = tutor if tutor is not None else ScriptedTutor(schedule)
    known = len(store)
    motion: MotionRecovery | None = None
    if adaptive is not None:
        motion = adaptive.recovery(TaskGraph(steps))
        _, dispatcher = supervisor.planned()

        def before_follow(follow: ElementaryOperation) -> None:
            schedule.before(supervisor.cell, follow, dispatcher.context, None, dispatcher.executed)

        motion.before_operation = before_follow

        def anomaly_met(event: MotionEvent) -> None:
            fault = next((f for f in reversed(schedule.injected) if not f.detected), None)
            if fault is not None:
                fault.detected = True
                event.truth = ANOMALY_OF.get((fault.provocation.problem, fault.provocation.label))
                fault.diagnosis = "correct" if event.truth == event.key[1] else event.key[1]
        motion.on_event = anomaly_met
        dispatcher.motion = motion

    def attribute(diagnosis: Diagnosis | None) -> None:
        """The latest provoked fault not yet detected is what this deviation shows."""
        fault = next((f for f in reversed(schedule.injected) if not f.detected), None)
        if fault is None:
            return
        fault.detected = True
        truth = truth_failure(supervisor.kb, fault)
        if diagnosis is None:
            fault.diagnosis = "none"
        elif diagnosis.failure == truth and (fault.provocation.problem != "insertion" or
                                             "defective_part" in {c.name for c in diagnosis.causes}):
            fault.diagnosis = "correct"
        else:
            fault.diagnosis = diagnosis.failure
    met: list[tuple[str, np.ndarray, str]] = []

    def attribute_and_keep(diagnosis: Diagnosis | None) -> None:
        fault = next((f for f in reversed(schedule.injected) if not f.detected), None)
        attribute(diagnosis)
        result = diagnosis.deviation.result if diagnosis is not None else None
        if fault is not None and diagnosis is not None and diagnosis.problem == fault.provocation.problem and \
                result is not None and diagnosis.deviation.elementary is fault.operation:
            met.append((fault.provocation.problem, result.event_trace(), fault.truth))
    recoverer = Recoverer(supervisor, store, tutor, on_diagnosis=attribute_and_keep, assume=assume)
    report = supervisor.run(faults=schedule, recoverer=recoverer, on_report=on_report)
    learned = len(store) - known
    store.forget_unprofitable()
    return CampaignRun(report, list(schedule.injected), recoverer.records, learned,
                       getattr(tutor, "calls", 0), supervisor.account_parts(), time.perf_counter() - start,
                       [d for d in recoverer.diagnoses if d is not None], met,
                       motion.events if motion is not None else [])


def campaign_summary(runs: list[CampaignRun]) -> CampaignSummary:
    """The DESIGN.md keys summed over a campaign, with `runs`, one object per run."""
    rows = [r.summary() for r in runs]
    return {"completed": all(r["completed"] for r in rows), "runs_completed": sum(r["completed"] for r in rows),
            "faults_injected": sum(r["faults_injected"] for r in rows), "detected": sum(r["detected"] for r in rows),
            "diagnosed_correctly": sum(r["diagnosed_correctly"] for r in rows),
            "episodes_learned": sum(r["episodes_learned"] for r in rows),
            "tutor_calls": sum(r["tutor_calls"] for r in rows),
            "recovered_by": {k.value: sum(r["recovered_by"][k.value] for r in rows) for k in RECOVERY_KINDS},
            "safe_stops": sum(bool(r.get("safe_stop")) for r in rows),
            "parts_unaccounted": sum(len(r["parts_unaccounted"]) for r in rows),
            "seconds": round(sum(r["seconds"] for r in rows), 3),
            "runs": rows}
