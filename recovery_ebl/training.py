"""Training: the monitoring profiles from the nominal plan run N times in the cell (seed 001: "the
human will carry out an initial training phase for the nominal plan execution"), and the diagnosis
from failures provoked at the plan's own places ("the human operator may decide to provoke typical
errors, in order to collect raw data in error situations").

    python -m recovery_ebl train --runs 20 --seed 1000      # writes examples/cranfield/monitoring.golog
    python -m recovery_ebl train-diagnosis --runs 30        # writes examples/cranfield/diagnosis_training.golog
"""
from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np

from cell.dataset import ATTRIBUTES, PROBLEMS, labels_of, part_status
from cell.operation import ElementaryOperation
from cell.server import OperationalServer
from golog.files import write_atomically
from skil.data import SAMPLES_PER_TRACE

from .classification import (
    CARRYING,
    NOT_APPLICABLE,
    TRAINING_FRAME,
    LearnedDiagnosis,
    ProblemExamples,
    concept_frames,
    write_examples_files,
)
from .dispatch import StepReport, StepStatus
from .errors import SupervisorError
from .faults import FaultSchedule, situation
from .monitoring import DEFAULT_K, DEFAULT_MIN_WIDTH, Context, Profiles, collect
from .recovery import Recoverer, ScriptedTutor
from .supervisor import Supervisor
from .world_model import cell_digest, cell_layout


def collect_node_signals(kb_path: str | Path, runs: int = 6, seed: int = 1000,
                         on_run: Callable[[int, int], object] | None = None) -> dict[int, list[np.ndarray]]:
    """Each motion node's multimodal features (adaptive.node_features) over `runs` nominal
    assemblies (seeds seed, seed+1, ...): what the nodes' anomaly detectors learn nominal from."""
    from .adaptive import AnomalyClassifier, MotionRecovery
    from .nodes import Adaptations, TaskGraph
    recording: dict[int, list[np.ndarray]] = {}
    for run_seed in range(seed, seed + runs):
        supervisor = Supervisor.from_file(kb_path, run_seed)
        steps = supervisor.make_plan()
        supervisor.planned()[1].motion = MotionRecovery(TaskGraph(steps), Adaptations(), AnomalyClassifier(),
                                                        recording=recording)
        report = supervisor.run()
        if not report.completed:
            raise SupervisorError(f"the nominal run with seed {run_seed} did not complete: "
                                  f"{report.deviation.reason if report.deviation else 'its final check failed'}")
        if on_run is not None:
            on_run(run_seed, sum(len(v) for v in recording.values()))
    return recording


DIAGNOSIS_DIRECTORY = "diagnosis"                 # beside the knowledge base
DIAGNOSIS_FILE = "diagnosis_training.golog"


def train_profiles(kb_path: str | Path, runs: int = 20, seed: int = 1000, k: float = DEFAULT_K,
                   min_width: float = DEFAULT_MIN_WIDTH,
                   on_run: Callable[[int, OperationalServer], object] | None = None) -> Profiles:
    """Plan the knowledge base's problem, run the plan nominally `runs` times (seeds seed, seed+1, ...)
    and fit one profile per kind of elementary operation."""
    supervisor = Supervisor.from_file(kb_path, seed, monitoring=False, diagnosis=False)
    steps = supervisor.make_plan()
    samples = collect(cell_layout(supervisor.kb), steps, supervisor.planned()[0].frame_task.initial,
                      supervisor.part_of, range(seed, seed + runs), on_run)
    profiles = Profiles.fit(samples, k, min_width)
    profiles.layout = cell_digest(supervisor.kb)
    return profiles


def write_profiles(profiles: Profiles, out: str | Path, runs: int, seed: int, k: float = DEFAULT_K,
                   min_width: float = DEFAULT_MIN_WIDTH) -> None:
    """The profiles as a golog file the knowledge base consults (written atomically)."""
    header = (f"% Monitoring profiles of the cell's elementary operations: the envelopes of the F2 features of\n"
              f"% their force/torque traces over {runs} nominal runs of the plan (seeds {seed} to {seed + runs - 1}).\n"
              f"% Written by `python -m recovery_ebl train --runs {runs} --seed {seed} --k {k:g} --min-width "
              f"{min_width:g}`;\n% train again rather than edit (recovery_ebl/monitoring.py says what the slots hold).\n")
    write_atomically(out, profiles.frames_text(header))


# ---------------------------------------------------------------- diagnosis
# the classes of seed 000's four problems that training provokes (the UCI files' labels)
DIAGNOSIS_FAULTS = tuple((problem, label) for problem, spec in PROBLEMS.items()
                         for label in spec.classes if label != "normal")


def collect_failures(kb_path: str | Path, runs: int = 30, seed: int = 2000, faults_per_run: int = 6,
                     magnitude: tuple[float, float] = (0.3, 1.0), on_run: Callable[[int, int, int], object] | None = None
                     ) -> tuple[dict[str, ProblemExamples], dict[str, int]]:
    """Provoke the four problems' faults at their places in the plan, `faults_per_run` a run, each
    run supervised and recovered with the scripted tutor so that one assembly meets several; keep
    the 15-sample window of every fault the monitor detected at the operation it was provoked in,
    labelled with its class and attributes, and nominal windows of the same situations in the share
    the problem's UCI file has. Returns the examples by problem and counts (provoked, detected)."""
    failures: dict[str, list[tuple[np.ndarray, dict[str, str]]]] = {p: [] for p in PROBLEMS}
    nominal: dict[str, list[np.ndarray]] = {p: [] for p in PROBLEMS}
    provoked = 0
    for run in range(runs):
        # what is being learned is not used: the failures met on the way are classified by their outcome
        supervisor = Supervisor.from_file(kb_path, seed + run, diagnosis=False)
        steps = supervisor.make_plan()
        operations = sum(len(s.elementary) for s in steps)
        schedule = FaultSchedule.random(faults_per_run, operations, [seed, run], DIAGNOSIS_FAULTS, magnitude)
        recoverer = Recoverer(supervisor, tutor=ScriptedTutor(schedule))
        situations: list[set[str]] = []

        def before(op: ElementaryOperation, context: Context, following: ElementaryOperation | None, executed: int,
                   schedule: FaultSchedule = schedule, supervisor: Supervisor = supervisor,
                   situations: list[set[str]] = situations) -> None:
            situations.append(situation(op, context, following))
            schedule.before(supervisor.cell, op, context, following, executed)

        def seen(report: StepReport, supervisor: Supervisor = supervisor, schedule: FaultSchedule = schedule,
                 situations: list[set[str]] = situations) -> None:
            if report.status is StepStatus.DONE:
                for result, here in zip(report.results, situations[-len(report.results):]):
                    for problem in here & set(PROBLEMS):
                        if len(result.event_trace()) == SAMPLES_PER_TRACE:   # shorter motions: no window
                            nominal[problem].append(result.event_trace())
                return
            deviation = report.deviation
            fault = schedule.injected[-1] if schedule.injected else None
            if deviation is None or deviation.result is None or fault is None or \
                    len(deviation.result.event_trace()) != SAMPLES_PER_TRACE or \
                    fault.executed != supervisor.planned()[1].executed - 1 or fault.provocation.problem not in PROBLEMS:
                return
            problem = fault.provocation.problem
            status = part_status(supervisor.cell) if problem in CARRYING else NOT_APPLICABLE
            labels = {"behaviour": fault.truth, **labels_of(problem, fault.fault, status)}
            failures[problem].append((deviation.result.event_trace(), labels))

        supervisor.planned()[1].before_operation = before
        supervisor.run(recoverer=recoverer, on_report=seen)
        provoked += len(schedule.injected)
        if on_run is not None:
            on_run(seed + run, len(schedule.injected), sum(len(v) for v in failures.values()))
    rng = np.random.default_rng([seed, runs])
    examples = {}
    for problem, found in failures.items():
        if not found:
            continue
        share = PROBLEMS[problem].classes["normal"]
        wanted = min(len(nominal[problem]), int(round(share / (1 - share) * len(found))))
        picked: np.ndarray | list[int] = rng.choice(len(nominal[problem]), size=wanted, replace=False) if wanted else []
        rows = found + [(nominal[problem][i], {"behaviour": "normal", **labels_of(problem, None, "ok" if problem in
                                               CARRYING else NOT_APPLICABLE)}) for i in picked]
        order = rng.permutation(len(rows))
        traces = np.array([np.asarray(rows[i][0], dtype=float) for i in order])
        labels = {a: [rows[i][1][a] for i in order] for a in ("behaviour",) + ATTRIBUTES}
        examples[problem] = ProblemExamples(problem, traces, labels)
    return examples, {"provoked": provoked, "detected": sum(len(v) for v in failures.values())}


def write_diagnosis(examples: dict[str, ProblemExamples], kb_path: str | Path, runs: int, seed: int,
                    faults_per_run: int, digest: str) -> Path:
    """The training files (a directory beside the knowledge base) and the golog file that names
    them and holds the learned taxonomies as frames; the path of that file."""
    directory = Path(kb_path).parent / DIAGNOSIS_DIRECTORY
    directory.mkdir(exist_ok=True)
    for data in examples.values():
        write_examples_files(directory, data)
    learned = LearnedDiagnosis().fit(examples)
    problems = ", ".join(f"'{p}'" for p in examples)
    text = (f"% Learned diagnosis: SKIL taxonomies of the failures provoked at the plan's places in {runs} supervised\n"
            f"% runs ({faults_per_run} faults each, seeds {seed} to {seed + runs - 1}); the examples are in "
            f"{DIAGNOSIS_DIRECTORY}/.\n% Written by `python -m recovery_ebl train-diagnosis --runs {runs} --seed {seed} "
            f"--faults {faults_per_run}`;\n% train again rather than edit (recovery_ebl/classification.py).\n\n"
            f"Frame: {TRAINING_FRAME} {{\nisa: logical_entity\ntrained_layout: '{digest}'\n"
            f"training_directory: '{DIAGNOSIS_DIRECTORY}'\nproblems: [{problems}]\n}}\n\n" + concept_frames(learned))
    out = Path(kb_path).with_name(DIAGNOSIS_FILE)
    write_atomically(out, text)
    return out
