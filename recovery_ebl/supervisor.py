"""The supervisor's main loop: plan from the knowledge base, build the cell from it, dispatch every
task operation under monitoring, and check at the end, on the simulation's bodies and in the
knowledge base, that the product was assembled.

    supervisor = Supervisor.from_file("examples/cranfield/cranfield.golog", seed=1)
    report = supervisor.run()
    report.completed, report.final.components_in_place, report.final.goal_satisfied
"""
from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import partial
from pathlib import Path
from typing import TYPE_CHECKING

from cell.server import OperationalServer
from cell.world import PartState
from golog.kb import KnowledgeBase
from golog.terms import list_items
from golog.writer import term_to_text
from planner.frame_plan import FramePlan, plan_problem
from planner.frames import fact_of
from planner.operation import TaskOperation, expand, store_plan, task_operations

from .classification import LearnedDiagnosis
from .dispatch import Deviation, Dispatcher, StepReport, StepStatus
from .errors import ProfileError, SupervisorError
from .monitoring import Profiles, name_profiles, profile_starts
from .world_model import HOLDING, build_cell, cell_digest, part_types, plain

if TYPE_CHECKING:
    from .faults import FaultSchedule
    from .recovery import Recoverer

PLACE_TOLERANCE_MM = 1.0
ANGLE_TOLERANCE_DEG = 1.0


@dataclass
class ComponentCheck:
    component: str
    object: str | None
    expected: list[float]         # the bottom centre [X, Y, Z, Roll] the knowledge base gives
    found: list[float] | None     # where the simulation has the object's bottom
    state: PartState | None
    ok: bool


@dataclass
class FinalCheck:
    components: list[ComponentCheck]
    goal_satisfied: bool          # the goal facts are in the knowledge base's world_state
    frames_agree: bool            # the frames' tool, held parts, pallet and fixture match the sensors
    disagreements: list[str] = field(default_factory=list)

    @property
    def components_in_place(self) -> int:
        return sum(c.ok for c in self.components)

    @property
    def ok(self) -> bool:
        return all(c.ok for c in self.components) and self.goal_satisfied and self.frames_agree


@dataclass
class RunReport:
    seed: int
    plan_length: int
    elementary_operations: int    # in the plan
    steps: list[StepReport]
    final: FinalCheck | None
    seconds: float
    planning_seconds: float
    simulated_seconds: float
    unprofiled_operations: int
    safe_stop: bool | None = None     # None: no safe stop was needed; else whether it got the robot safe

    @property
    def completed(self) -> bool:
        """The product was assembled: the last step done and the final check passed."""
        return self.final is not None and self.final.ok

    @property
    def executed_operations(self) -> int:
        """Elementary operations the cell ran."""
        return sum(len(s.results) for s in self.steps)

    @property
    def deviation(self) -> Deviation | None:
        """The first deviation of the run (None: there was none)."""
        return next((s.deviation for s in self.steps if s.deviation is not None), None)


class Supervisor:
    """Plans the knowledge base's problem and executes the plan in a cell built from the same frames."""

    def __init__(self, kb: KnowledgeBase, seed: int = 0, problem: str = "cranfield_problem",
                 plan_name: str = "cranfield_plan", monitoring: bool = True, source: str = "knowledge base",
                 kb_path: str | Path | None = None, diagnosis: bool = True) -> None:
        """`monitoring`: check every operation against the knowledge base's monitoring profiles
        (training runs without them); `source` names the knowledge base in messages; `kb_path`, the
        file it was loaded from, finds the learned diagnosis's training files (none, or `diagnosis`
        false: the failures are classified by their outcome alone)."""
        self.kb, self.seed, self.problem, self.plan_name = kb, seed, problem, plan_name
        self.cell = build_cell(kb, seed, source)
        self.part_of = part_types(kb)
        self.profiles = Profiles.from_kb(kb) if monitoring else Profiles()
        if self.profiles and self.profiles.layout != cell_digest(kb):
            raise ProfileError(f"{source}: the monitoring profiles were learned in another cell (layout "
                               f"{self.profiles.layout}, this one is {cell_digest(kb)}): train them again "
                               "(python -m recovery_ebl train --kb ...)")
        self.diagnoser = LearnedDiagnosis.from_kb(kb, kb_path) if kb_path is not None and diagnosis else None
        if self.diagnoser is not None and self.diagnoser.layout not in (None, cell_digest(kb)):
            raise ProfileError(f"{source}: the diagnosis was learned in another cell (layout {self.diagnoser.layout}, "
                               f"this one is {cell_digest(kb)}): train it again (python -m recovery_ebl "
                               "train-diagnosis --kb ...)")
        self.plan: FramePlan | None = None
        self.steps: list[TaskOperation] = []
        self.dispatcher: Dispatcher | None = None
        self.planning_seconds = 0.0
        self.loading_seconds = 0.0      # reading the knowledge base and building the cell (from_file)

    @classmethod
    def from_file(cls, path: str | Path, seed: int = 0, problem: str = "cranfield_problem",
                  plan_name: str = "cranfield_plan", monitoring: bool = True, diagnosis: bool = True) -> Supervisor:
        """A supervisor of the knowledge base in the file `path` (the other arguments: the constructor's)."""
        start = time.perf_counter()
        kb = KnowledgeBase()
        kb.load(path)
        supervisor = cls(kb, seed, problem, plan_name, monitoring, source=str(path), kb_path=path, diagnosis=diagnosis)
        supervisor.loading_seconds = time.perf_counter() - start
        return supervisor

    def make_plan(self) -> list[TaskOperation]:
        """Plan the problem (A* with the knowledge base's domain knowledge), store the plan's task
        operations as frames, each naming the monitoring profiles of its elementary operations, and
        make sure the cell can execute every elementary operation of it (DispatchError naming the
        first that it cannot, before anything moves)."""
        start = time.perf_counter()
        self.plan = plan = plan_problem(self.kb, self.problem)
        if not plan.result.solved:
            raise SupervisorError(f"no plan for {self.problem}: {plan.result.status}: {plan.result.reason}")
        self.steps = task_operations(plan.frame_task, plan.result.plan, self.plan_name)
        store_plan(plan.frame_task, self.steps, self.plan_name)
        name_profiles(self.kb, self.steps, plan.frame_task.initial, self.profiles)
        home = self.cell.layout.robot.home
        self.dispatcher = Dispatcher(self.kb, self.cell, plan.frame_task.initial, self.profiles,
                                     expand=partial(expand, plan.frame_task),
                                     starts=profile_starts(self.steps, plan.frame_task.initial, self.part_of,
                                                           (home[0] * 1000, home[1] * 1000)))
        for step in self.steps:
            self.dispatcher.check_static(step)
        self.planning_seconds = time.perf_counter() - start
        return self.steps

    def planned(self) -> tuple[FramePlan, Dispatcher]:
        """The plan made and the dispatcher executing it (SupervisorError before make_plan)."""
        if self.plan is None or self.dispatcher is None:
            raise SupervisorError(f"{self.problem}: no plan has been made yet (make_plan)")
        return self.plan, self.dispatcher

    def run(self, on_step: Callable[[int, TaskOperation], object] | None = None, faults: FaultSchedule | None = None,
            recoverer: Recoverer | None = None,
            on_report: Callable[[StepReport], object] | None = None) -> RunReport:
        """Execute the plan. Without a `recoverer` (recovery.Recoverer) it stops at the first
        deviation; with one, it recovers and goes on with the steps the recovery leaves, or ends in
        a safe stop. `faults` (faults.FaultSchedule) provokes faults before the operations it chooses;
        `on_step(index, step)` is called before each step, `on_report(report)` after each."""
        if not self.steps:
            self.make_plan()
        start = time.perf_counter()
        _, dispatcher = self.planned()
        if faults is not None:
            dispatcher.before_operation = partial(faults.before, self.cell)
        reports: list[StepReport] = []
        agenda, index, stopped = list(self.steps), 0, False
        safe_stop: bool | None = None
        while agenda:
            step = agenda.pop(0)
            index += 1
            if on_step is not None:
                on_step(index, step)
            before = set(dispatcher.state)
            try:
                report = dispatcher.execute(step, index)
            except SupervisorError:
                if recoverer is None:
                    raise
                safe_stop, stopped = recoverer.safe_stop(on_report), True
                break
            reports.append(report)
            if on_report is not None:
                on_report(report)
            if report.status is StepStatus.DONE:
                continue
            if recoverer is None:
                stopped = True
                break
            rest = recoverer.recover(step, report, before, on_report=on_report)
            if rest is None:
                safe_stop, stopped = recoverer.safe_stop(on_report), True
                break
            agenda = rest
        finished = not stopped
        final = self.final_check(dispatcher) if finished else None
        return RunReport(self.seed, len(self.steps), sum(len(s.elementary) for s in self.steps), reports, final,
                         time.perf_counter() - start + self.planning_seconds + self.loading_seconds,
                         self.planning_seconds,
                         self.cell.world.t, sum(r.unprofiled for r in reports), safe_stop=safe_stop)

    # ------------------------------------------------------------ the end
    def final_check(self, dispatcher: Dispatcher) -> FinalCheck:
        """The simulation's bodies against the product's mating positions, the knowledge base's state
        against the plan's goal, the frames against the sensors."""
        kb = self.kb
        state = {fact_of(t) for t in list_items(kb.get_value(dispatcher.cell_frame, "world_state")) or []}
        goal = set(self.planned()[0].frame_task.goal)
        bodies = self.cell.inspect()
        components = []
        for fact in sorted(goal):
            if fact[0] != "assembled":
                continue
            component, product = fact[1], fact[2]
            obj = next((f[2] for f in state if f[0] == "represented_by" and f[1] == component), None)
            answer = next(kb.query(f"component_base({product}, {component}, B)"))
            expected = plain(answer["B"])
            if not isinstance(expected, list):
                raise SupervisorError(f"component_base({product}, {component}, B): {expected!r} is not a position")
            body = bodies.get(obj) if obj else None
            found = body["bottom"] if body else None
            round_part = body is not None and self.cell.layout.part_types[body["type"]].shape == "cylinder"
            ok = body is not None and found is not None and body["state"] == PartState.MATED and \
                math.dist(found[:3], expected[:3]) <= PLACE_TOLERANCE_MM and \
                (round_part or abs((found[3] - expected[3] + 180) % 360 - 180) <= ANGLE_TOLERANCE_DEG)
            components.append(ComponentCheck(component, obj, expected, found, body["state"] if body else None, ok))
        disagreements = self._frames_against_sensors()
        return FinalCheck(components, goal <= state, not disagreements, disagreements)

    def account_parts(self) -> list[str]:
        """Every part must be in a feeder, a pallet, the gripper, the fixture, on the table (loose,
        where the camera sees it) or in the discard bin, in the cell and in the knowledge base's
        state, the two agreeing; what is not."""
        cell, state = self.cell, self.dispatcher.state if self.dispatcher else set()
        believed: dict[str, tuple[str, str | None]] = {}
        for fact in state:
            kind, args = fact[0], fact[1:]
            if kind == "part_in_pallet":
                believed[args[0]] = ("pallet", args[1])
            elif kind == "part_available_in_feeder":
                believed[args[0]] = ("feeder", args[1])
            elif kind in HOLDING:
                believed[args[0]] = ("gripper", None)
            elif kind == "represented_by":
                believed[args[1]] = ("fixture", None)
            elif kind == "object_discarded":
                believed[args[0]] = ("bin", None)
            elif kind in ("object_on_table", "object_in_the_way"):
                believed[args[0]] = ("table", None)
            elif kind == "missing":
                believed[args[0]] = ("missing", None)
        names = set(cell.world.parts) | set(cell.world.discarded) | \
            {n for items in cell.world.pallet_store.values() for n, *_ in items}
        out = []
        for name in sorted(names | set(believed)):
            where = cell.where(name)
            if where is None and believed.get(name, ("",))[0] == "missing":
                continue              # gone from the cell, and the knowledge base knows it
            seen = _place_kind(cell, where)
            if seen is None:
                out.append(f"{name}: {where[0]} at {where[1]} in the cell, which is not a place for parts" if where
                           else f"{name}: the knowledge base has it ({believed[name][0]}), the cell does not")
            elif believed.get(name) is None:
                out.append(f"{name}: in the {seen[0]} in the cell, the knowledge base does not know where")
            elif believed[name][0] != seen[0] or None not in (believed[name][1], seen[1]) and \
                    believed[name][1] != seen[1]:
                out.append(f"{name}: in the {_text(seen)} in the cell, in the {_text(believed[name])} for the "
                           "knowledge base")
        return out

    def _frames_against_sensors(self) -> list[str]:
        kb, seen = self.kb, self.cell.observe()
        robot = self.cell.robot
        out = []

        def value(frame: str, slot: str) -> str | None:
            v = kb.get_value(frame, slot)
            return None if v in (None, "nil") else term_to_text(v)

        if value(robot, "current_tool") != seen["tool_id"]:
            out.append(f"{robot}.current_tool is {value(robot, 'current_tool')}, the tool sensor reads {seen['tool_id']}")
        for tool in self.cell.layout.tools:
            held = seen["held"] if seen["tool_id"] == tool else None
            if value(tool, "current_part") != held:
                out.append(f"{tool}.current_part is {value(tool, 'current_part')}, the jaws hold {held}")
        for key, reading in seen.items():
            kind, _, resource = key.partition(":")
            slot = {"pallet": "current_pallet", "fixture": "fixture_product"}.get(kind)
            if slot and value(resource, slot) != reading:
                out.append(f"{resource}.{slot} is {value(resource, slot)}, its sensor reads {reading}")
        return out


def _place_kind(cell: OperationalServer, where: tuple[PartState, str] | None) -> tuple[str, str | None] | None:
    """What kind of place (pallet, feeder, gripper, fixture, table, bin) a part's (state, place) is."""
    if where is None:
        return None
    state, place = where
    if state == PartState.HELD:
        return "gripper", None
    if state == PartState.MATED:
        return "fixture", None
    resource = cell.layout.resources.get(place)
    if state == PartState.POCKET:
        if place in cell.layout.pallets:
            return "pallet", place
        if resource is not None and resource.kind == "feeder":
            return "feeder", place
    if state == PartState.DISCARDED or resource is not None and resource.kind == "discard_bin":
        return "bin", None
    if state in (PartState.FREE, PartState.FALLEN):
        return "table", None          # lying loose, where the camera sees it
    return None


def _text(place: tuple[str, str | None]) -> str:
    return place[0] + (f" {place[1]}" if place[1] else "")

