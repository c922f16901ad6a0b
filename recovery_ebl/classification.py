"""Learned failure classification (seed 000): for each of the four learning problems met in the
plan (approach-grasp, transfer, approach-ungrasp, motion-with-part), a classifier of the 15-sample
force/torque window after a detection, trained on failures provoked at the plan's own places
(training.collect_failures) with several classification attributes: the behaviour (the UCI class),
the failure type, the collision type and the part status, the last two enabled where they apply
(seed 000, section 3: failure type enables collision type where it is a collision; part status is
learned where a part is carried).

The training examples are kept as UCI-format files beside the knowledge base; the frame
`diagnosis_training` names them, and the learned taxonomy of each problem is written as frames
(`learned_concept`, linked by isa as Figure 10 draws it) so that show_frame and the browser show it.
The classifiers are induced again from the files when a supervisor starts (SKIL is deterministic).
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike

from cell.dataset import ATTRIBUTES, attribute_path
from golog.kb import KnowledgeBase
from golog.terms import list_items
from skil.data import Problem, read_examples
from skil.diagnoser import TraceClassifier
from skil.evaluation import leave_one_out
from skil.induction import SKIL
from skil.spec import EnablingTriple, ProblemSpec

from .errors import SupervisorError

TRAINING_FRAME = "diagnosis_training"
LEARNERS = ("skil", "qstar", "1nn")           # the seed's learners, side by side
STRATEGY, TRACES = "F2+F3", 14                # TraceClassifier's defaults: seed 000's best feature space
NOT_APPLICABLE = "none"
CARRYING = ("transfer", "approach-ungrasp", "motion-with-part")


@dataclass
class ProblemExamples:
    """The training examples of one problem: traces (n x 15 x 6) and labels per attribute."""
    problem: str
    traces: np.ndarray
    labels: dict[str, list[str]]

    def spec(self) -> ProblemSpec:
        """Behaviour and failure type from the start; collision type enabled by a collision; part
        status from the start where a part is carried."""
        values = {a: tuple(sorted({v for v in self.labels[a] if v != NOT_APPLICABLE})) for a in self.labels}
        attributes = {a: v for a, v in values.items() if v}
        roots: list[str] = [a for a in ("behaviour", "failure_type") if a in attributes]
        if self.problem in CARRYING and "part_status" in attributes:
            roots.append("part_status")
        enabling = []
        if "collision_type" in attributes and "collision" in attributes.get("failure_type", ()):
            enabling.append(EnablingTriple("failure_type", "collision", ("collision_type",)))
        return ProblemSpec({a: attributes[a] for a in roots + [e.enabled[0] for e in enabling]}, tuple(roots),
                           tuple(enabling), name=self.problem)

    def target(self, spec: ProblemSpec) -> dict[str, np.ndarray]:
        return {a: np.array([None if v == NOT_APPLICABLE else v for v in self.labels[a]], dtype=object)
                for a in spec.attributes}


def data_path(directory: Path, problem: str) -> Path:
    return directory / f"{problem}.data.txt"


def write_examples_files(directory: Path, examples: ProblemExamples) -> list[Path]:
    """The problem's examples as UCI files: behaviour labels, and one file per attribute."""
    from skil.data import write_examples
    out = data_path(directory, examples.problem)
    write_examples(out, examples.traces, examples.labels["behaviour"])
    files = [out]
    for attribute in ATTRIBUTES:
        path = attribute_path(out, attribute)
        write_examples(path, examples.traces, examples.labels[attribute])
        files.append(path)
    return files


def read_examples_files(directory: Path, problem: str) -> ProblemExamples:
    out = data_path(directory, problem)
    traces, behaviour = read_examples(out)
    labels = {"behaviour": list(behaviour)}
    for attribute in ATTRIBUTES:
        other, values = read_examples(attribute_path(out, attribute))
        if other.shape != traces.shape or not np.array_equal(other, traces):
            raise SupervisorError(f"{attribute_path(out, attribute)}: its traces are not those of {out}")
        labels[attribute] = list(values)
    return ProblemExamples(problem, traces, labels)


@dataclass
class LearnedDiagnosis:
    """A classifier per problem (`algorithm`: one of LEARNERS), trained by `fit`."""
    algorithm: str = "skil"
    layout: str | None = None      # the digest of the cell layout the examples were recorded in
    classifiers_: dict[str, TraceClassifier] = field(default_factory=dict)
    examples_: dict[str, ProblemExamples] = field(default_factory=dict)

    def fit(self, examples: dict[str, ProblemExamples]) -> LearnedDiagnosis:
        for problem, data in examples.items():
            if len(set(data.labels["behaviour"])) < 2:
                continue              # one class: nothing to tell apart
            spec = data.spec()
            hierarchical = self.algorithm == "skil"
            classifier = TraceClassifier(self.algorithm, STRATEGY, TRACES, spec=spec if hierarchical else None)
            target = data.target(spec)
            classifier.fit(data.traces, target if hierarchical else _joint(target))
            self.classifiers_[problem] = classifier
            self.examples_[problem] = data
        return self

    def __contains__(self, problem: str) -> bool:
        return problem in self.classifiers_

    def classify(self, problem: str, trace: ArrayLike) -> dict[str, str] | None:
        """The attribute values of one trace (None: no classifier for the problem)."""
        classifier = self.classifiers_.get(problem)
        if classifier is None:
            return None
        predicted = classifier.predict_one(np.asarray(trace, dtype=float))
        if isinstance(predicted, dict):
            return {a: v for a, v in predicted.items() if v is not None}
        names = list(self.examples_[problem].spec().attributes)
        return {a: v for a, v in zip(names, str(predicted).split("|")) if v != "None"}

    @classmethod
    def from_kb(cls, kb: KnowledgeBase, kb_path: str | Path, algorithm: str = "skil") -> LearnedDiagnosis:
        """Induce the classifiers from the training files the knowledge base names (none: empty)."""
        if not kb.frames.exists(TRAINING_FRAME):
            return cls(algorithm)
        directory = Path(kb_path).parent / str(kb.get_value(TRAINING_FRAME, "training_directory"))
        problems = [str(p) for p in list_items(kb.get_value(TRAINING_FRAME, "problems")) or []]
        layout = kb.get_value(TRAINING_FRAME, "trained_layout")
        try:
            return cls(algorithm, None if layout in (None, "nil") else str(layout)).fit(
                {p: read_examples_files(directory, p) for p in problems})
        except (OSError, ValueError) as error:
            raise SupervisorError(f"{kb_path}: the diagnosis training data cannot be read: {error}") from None


def _joint(target: dict[str, np.ndarray]) -> np.ndarray:
    names = list(target)
    return np.array(["|".join(str(target[a][i]) for a in names) for i in range(len(target[names[0]]))], dtype=object)


def accuracy_table(examples: dict[str, ProblemExamples],
                   learners: Sequence[str] = LEARNERS) -> dict[str, dict[str, float]]:
    """Leave-one-out accuracy (percent, behaviour and all attributes right) per problem and learner."""
    table: dict[str, dict[str, float]] = {}
    for problem, data in examples.items():
        if len(set(data.labels["behaviour"])) < 2 or len(data.traces) < 3:
            continue
        spec = data.spec()
        target = data.target(spec)
        row: dict[str, float] = {}
        for learner in learners:
            evaluation = leave_one_out(Problem(data.traces, target), learner, STRATEGY, TRACES, spec=spec,
                                       hierarchical=learner == "skil")
            accuracy = evaluation.accuracy
            row[learner] = round(accuracy.get("behaviour", next(iter(accuracy.values()))), 1)
            if "all" in accuracy or len(accuracy) > 1:
                row[f"{learner}_all"] = round(accuracy.get("whole", accuracy.get("all", 0.0)), 1)
        table[problem] = row
    return table


def concept_frames(diagnosis: LearnedDiagnosis) -> str:
    """The learned SKIL taxonomies as frames: one learned_concept frame per node, a child isa its
    parent, with the test that leads to it, what it fixes and how many training examples it holds."""
    lines: list[str] = []
    for problem, classifier in diagnosis.classifiers_.items():
        model = classifier.model_
        if not isinstance(model, SKIL) or not hasattr(model, "nodes_"):
            continue
        _concept_frames(model, problem, 0, None, "", "concept_" + problem.replace("-", "_"), lines)
    return "\n".join(lines)


def _concept_frames(model: SKIL, problem: str, index: int, parent: str | None, condition: str, name: str,
                    lines: list[str]) -> None:
    """The frames of node `index` of a SKIL taxonomy and of the nodes under it, appended to `lines`."""
    node = model.nodes_[index]
    known = ", ".join(f"{a}={v}" for a, v in node.known.items())
    lines.append(f"Frame: {name} {{\nisa: {parent or 'learned_concept'}\n"
                 f"concept_problem: '{problem}'\n"
                 + (f"concept_test: '{condition}'\n" if condition else "")
                 + (f"concept_known: '{known}'\n" if known else "")
                 + f"concept_examples: {node.size}\n}}\n")
    for branch, child in enumerate(node.children):
        _concept_frames(model, problem, child, name, model._condition(node, branch), f"{name}_{branch + 1}", lines)
