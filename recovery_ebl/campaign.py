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
from dataclasses import dataclass, field
from pathlib import Path

from golog.terms import Struct, Var, resolve

from .adaptive import MOTION_RECOVERIES, AdaptiveSetup, MotionEvent
from .diagnosis import Diagnosis
from .faults import ANOMALY_OF, RECOVERABLE, FaultSchedule, Injected
from .nodes import TaskGraph
from .recovery import Recoverer, Recovery, ScriptedTutor, Tutor
from .store import EpisodeStore
from .supervisor import RunReport, Supervisor

RECOVERY_KINDS = ("episode", "replan", "tutor")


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
    met: list[tuple[str, object, str]] = field(default_factory=list)   # (problem, 15-sample trace, class) of
    # each detected fault of a learned problem, at the operation it was provoked in
    motion_events: list[MotionEvent] = field(default_factory=list)    # anomalies met at the motion level

    @property
    def detected(self) -> int:
        return sum(f.detected for f in self.injected)

    @property
    def diagnosed_correctly(self) -> int:
        return sum(f.diagnosis == "correct" for f in self.injected)

    def recovered_by(self) -> dict[str, int]:
        return {kind: sum(r.by == kind for r in self.recoveries) for kind in RECOVERY_KINDS}

    def summary(self) -> dict:
        """The DESIGN.md keys of one run, and what was met."""
        report = self.report
        out = {"completed": report.completed, "faults_injected": len(self.injected), "detected": self.detected,
               "diagnosed_correctly": self.diagnosed_correctly, "recovered_by": self.recovered_by(),
               "episodes_learned": self.episodes_learned, "tutor_calls": self.tutor_calls,
               "seconds": round(self.seconds, 3), "seed": report.seed,
               "parts_unaccounted": self.parts,
               "faults": [{"problem": f.provocation.problem, "fault": f.truth, "operation": str(f.operation),
                           "magnitude": round(f.provocation.magnitude, 3), "detected": f.detected,
                           "diagnosis": f.diagnosis} for f in self.injected],
               "recoveries": [{"task_operation": r.operation, "failure": r.failure, "by": r.by, "plan": r.plan,
                               "depth": r.depth, **({"note": r.note} if r.note else {})} for r in self.recoveries]}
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


def motion_summary(events: list[MotionEvent]) -> dict:
    """The anomalies met inside motions: how many, classified right, and what recovered each (the
    nested ones are counted in the anomaly that started them)."""
    first = [e for e in events if e.depth == 1]
    return {"anomalies": len(events), "classified_correctly": sum(e.truth == e.key[1] for e in events),
            "with_truth": sum(e.truth is not None for e in events),
            "during_recoveries": sum(e.depth > 1 for e in events),
            "recovered_by": {kind: sum(e.recovered_by == kind for e in first) for kind in MOTION_RECOVERIES},
            "demonstrations": sum(e.recovered_by == "demonstration" for e in events),
            "events": [{"key": list(e.key), "operation": e.operation, "depth": e.depth, "truth": e.truth,
                        "recovered_by": e.recovered_by, "adaptive_node": e.adaptive_node, "again": e.again}
                       for e in events]}


def truth_failure(kb, injected: Injected) -> str | None:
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
                   menu=RECOVERABLE, tutor: Tutor | None = None, on_report=None, assume: bool = True,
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
    motion = None
    if adaptive is not None:
        motion = adaptive.recovery(TaskGraph(steps))
        dispatcher = supervisor.dispatcher
        motion.before_operation = lambda follow: schedule.before(supervisor.cell, follow, dispatcher.context, None,
                                                                 dispatcher.executed)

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
    met = []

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


def campaign_summary(runs: list[CampaignRun]) -> dict:
    """The DESIGN.md keys summed over a campaign, with `runs`, one object per run."""
    rows = [r.summary() for r in runs]
    out = {"completed": all(r["completed"] for r in rows), "runs_completed": sum(r["completed"] for r in rows)}
    for key in ("faults_injected", "detected", "diagnosed_correctly", "episodes_learned", "tutor_calls"):
        out[key] = sum(r[key] for r in rows)
    out["recovered_by"] = {k: sum(r["recovered_by"][k] for r in rows) for k in RECOVERY_KINDS}
    out["safe_stops"] = sum(bool(r.get("safe_stop")) for r in rows)
    out["parts_unaccounted"] = sum(len(r["parts_unaccounted"]) for r in rows)
    out["seconds"] = round(sum(r["seconds"] for r in rows), 3)
    out["runs"] = rows
    return out
