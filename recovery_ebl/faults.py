"""Faults provoked at the plan's own places: seed 000's four learning problems (approach-grasp,
transfer, approach-ungrasp, motion-with-part) met where the plan really approaches, transfers and
carries, and the part faults (a defective part at an insertion, a missing part at a grasp).

A `Provocation` says which fault to provoke and from which elementary operation on (counted over
everything the cell executes, recoveries included); the `FaultSchedule` fires it before the first
operation from there on whose situation suits it, so faults can meet a recovery as well as the
nominal plan, and several can meet the same step.
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field, replace

import numpy as np

from cell.dataset import PROBLEMS, fault_for
from cell.faults import Fault, inject
from cell.kinematics import Pose
from cell.operation import MOTIONS, ElementaryOperation
from cell.server import SPEED, OperationalServer

from .monitoring import Context

# situations beyond seed 000's four problems, with their classes (a recovery motion: a motion-level
# recovery's follow, where a person may walk into the arm too)
PART_PROBLEMS = {"insertion": ("normal", "defective"), "grasp": ("normal", "missing"),
                 "recovery_motion": ("normal", "bump")}

# (problem, label): the faults a campaign provokes by default, those the cell can come back from
# without a person's hands: a thrown object that is gone after the hit (a hit while carrying may
# move the part in the jaws: it is put down and grasped again where the camera sees it), a
# defective part that has a spare. A schedule made with `recoverable` (the default for these)
# provokes defective parts only where a feeder has a spare and the part fits into (or over)
# another there, so that the defect shows at once (a defective part that shows only when the next
# one will not go in needs a disassembly). Obstacles left standing, missing parts and the like need
# the tutor or end in a safe stop.
RECOVERABLE = (("approach-grasp", "collision"), ("transfer", "back_col"), ("transfer", "left_col"),
               ("transfer", "right_col"), ("insertion", "defective"))
EVERY_FAULT = RECOVERABLE + (("motion-with-part", "slip"), ("approach-grasp", "fr_collision"),
                             ("approach-grasp", "obstruction"),
                             ("transfer", "front_col"), ("approach-ungrasp", "collision"),
                             ("approach-ungrasp", "obstruction"), ("motion-with-part", "collision_in_tool"),
                             ("motion-with-part", "collision_in_part"), ("grasp", "missing"))


# seed 002's anomalies inside motions, as the faults that provoke them (adaptive.ANOMALIES names
# the types): a person's push while the arm moves, down to a pick or during a recovery motion; a
# finger on something beside the part at a pick; the held part slipping. (No object, the part to
# pick taken away, is no motion's anomaly: the jaws close on nothing, and the task level recovers
# it; EVERY_FAULT provokes it, as ("grasp", "missing").)
ADAPTIVE_FAULTS = (("transfer", "bump"), ("approach-grasp", "bump"), ("approach-grasp", "obstruction"),
                   ("motion-with-part", "slip"), ("recovery_motion", "bump"))
ANOMALY_OF = {("transfer", "bump"): "human_collision", ("approach-grasp", "bump"): "human_collision",
              ("recovery_motion", "bump"): "human_collision", ("motion-with-part", "bump"): "human_collision",
              ("approach-grasp", "obstruction"): "tool_collision", ("approach-grasp", "fr_collision"): "tool_collision",
              ("approach-grasp", "collision"): "human_collision", ("motion-with-part", "slip"): "object_slip",
              ("transfer", "slip"): "object_slip", ("grasp", "missing"): "no_object",
              ("transfer", "front_col"): "wall_collision", ("transfer", "back_col"): "human_collision",
              ("transfer", "left_col"): "human_collision", ("transfer", "right_col"): "human_collision",
              ("approach-ungrasp", "obstruction"): "wall_collision",
              ("motion-with-part", "bottom_collision"): "wall_collision"}


def situation(op: ElementaryOperation, context: Context, following: ElementaryOperation | None) -> set[str]:
    """The problems an elementary operation belongs to, in the context it starts in."""
    if op.operation == "follow":
        return {"recovery_motion"}
    after = following.operation if following is not None else None
    if op.operation == "approach":
        if context.held is None and after == "grasp":
            return {"approach-grasp"}
        if context.held is not None and after == "ungrasp":
            return {"approach-ungrasp"}
    elif op.operation == "transfer":
        return {"transfer", "motion-with-part"} if context.held is not None else {"transfer"}
    elif op.operation == "insert" and context.held is not None:
        return {"insertion"}
    elif op.operation == "grasp" and context.tool is not None:
        return {"grasp"}
    return set()


@dataclass(frozen=True)
class Provocation:
    """A fault of class `label` of `problem`, of graded `magnitude`, provoked at the first suitable
    elementary operation once `after` operations have been executed."""
    after: int
    problem: str
    label: str
    magnitude: float = 1.0

    def __post_init__(self) -> None:
        classes = PART_PROBLEMS.get(self.problem) or (tuple(PROBLEMS[self.problem].classes) + ("slip", "bump")
                                                      if self.problem in PROBLEMS else None)
        if classes is None:
            raise ValueError(f"unknown problem '{self.problem}' "
                             f"(problems: {', '.join(list(PROBLEMS) + list(PART_PROBLEMS))})")
        if self.label not in classes or self.label == "normal":
            raise ValueError(f"problem '{self.problem}' has no fault '{self.label}' (faults: "
                             f"{', '.join(c for c in classes if c != 'normal')})")


@dataclass
class Injected:
    """A fault provoked in the cell: where, what, and what the cell made of it (for the record and
    for the scripted tutor, who saw it happen)."""
    provocation: Provocation
    executed: int                 # how many elementary operations the cell had executed before it
    operation: ElementaryOperation
    fault: Fault
    info: dict[str, object]
    step: str | None = None       # the task operation it met (set by the supervisor)
    detected: bool = False
    diagnosis: str | None = None

    @property
    def truth(self) -> str:
        """The failure class the fault should be diagnosed as (the label of its problem)."""
        return self.provocation.label


@dataclass
class FaultSchedule:
    """Provocations waiting for their place, and the faults provoked so far."""
    pending: list[Provocation]
    rng: np.random.Generator
    recoverable: bool = False     # defective parts only with a spare
    injected: list[Injected] = field(default_factory=list)

    @classmethod
    def random(cls, n: int, operations: int, seed: int | Sequence[int],
               faults: Sequence[tuple[str, str]] = RECOVERABLE, magnitude: tuple[float, float] = (0.6, 1.0),
               recoverable: bool | None = None) -> FaultSchedule:
        """n faults drawn from `faults` ((problem, label) pairs), each waiting from a random point
        among the first `operations` elementary operations (`recoverable`: by default when `faults`
        is RECOVERABLE)."""
        rng = np.random.default_rng(seed)
        picks = rng.integers(len(faults), size=n)
        afters = np.sort(rng.integers(operations, size=n))
        mags = rng.uniform(*magnitude, size=n)
        return cls([Provocation(int(a), *faults[int(i)], magnitude=float(m)) for a, i, m in zip(afters, picks, mags)], rng,
                   faults is RECOVERABLE if recoverable is None else recoverable)

    def before(self, cell: OperationalServer, op: ElementaryOperation, context: Context,
               following: ElementaryOperation | None, executed: int) -> Injected | None:
        """Provoke the first pending fault that is due and suits `op` (at most one per operation)."""
        here = situation(op, context, following)
        for provocation in self.pending:
            if provocation.after > executed or provocation.problem not in here:
                continue
            fault = self._fault(provocation, cell, op, context)
            if fault is None:
                continue
            goals = cell.path(op.operation, op.arguments[0]) if op.operation in MOTIONS else []
            speed = SPEED.get(op.operation, SPEED["transfer"])
            info = inject(cell, fault, goals, self.rng, speed)
            self.pending.remove(provocation)
            injected = Injected(provocation, executed, op, fault, info)
            self.injected.append(injected)
            return injected
        return None

    def _fault(self, provocation: Provocation, cell: OperationalServer, op: ElementaryOperation,
               context: Context) -> Fault | None:
        m = provocation.magnitude
        if provocation.problem == "insertion":
            if self.recoverable and not (_has_spare(cell, context.held) and
                                         cell.matings_at(Pose.from_position(op.position_argument()))):
                return None        # no spare, or nothing it fits into here to show the defect
            return Fault("defective_part", m, target=context.held)
        if provocation.problem == "grasp":
            target = op.arguments[0] if op.arguments else None
            return Fault("missing_part", m, target=target) \
                if isinstance(target, str) and target in cell.world.parts else None
        if provocation.problem == "recovery_motion":
            return Fault("bump", m, at=float(self.rng.uniform(0.2, 0.6)))
        if cell.world.tool is None:
            return None            # seed 000's problems are all met with a gripper on the flange
        fault = fault_for(provocation.problem, provocation.label, m, self.rng)
        if fault is None:
            return None            # a normal run (no provocation is one)
        if fault.kind == "slip" and cell.world.held is None:
            return None
        if fault.kind == "collision" and fault.where != "tool" and cell.world.held is None:
            fault = replace(fault, where="tool")
        return fault


def _has_spare(cell: OperationalServer, obj: str | None) -> bool:
    """Whether a feeder of the object's part type has parts left."""
    part = cell.world.parts.get(obj) if obj else None
    return part is not None and any(r.kind == "feeder" and r.part_type == part.type.name and
                                    cell.world.feeder_stock.get(r.name, 0) > 0
                                    for r in cell.layout.resources.values())
