"""Task operations (seed 001, Figure 7): each step of a plan with its operator, parameters,
ground preconditions and goals, monitoring profile and links to the next step; stored in the
knowledge base as `task_operation` frames of a `task_plan`, and expanded into elementary
operations through the operator's `get_op_expansion` method. An expansion is a list of
`cell.operation.ElementaryOperation` values, the vocabulary the simulated cell executes: the
method's terms `Operator(Resource, Args...)` with positions `[X, Y, Z, Roll]` as tuples of numbers
and names as strings.

The preconditions are those of the step in the state the plan reaches it in: Keep then Del, with
`all(C, List, Goal)` written out element by element, and an implication `[Conds] -> [Concls]`
inside it written as its conclusions for each way the conditions hold in that state (Figure 7:
`not(defective(o#15))` for the assembled neighbour peg1 represented by o#15).
"""

from __future__ import annotations

import itertools
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field

from cell.operation import Argument, ElementaryOperation, is_number
from golog.kb import KnowledgeBase
from golog.terms import Struct, Var, deref, list_items, make_list, resolve
from golog.terms import Term as LogicTerm
from golog.terms import Var as LogicVar
from golog.writer import term_to_text
from planner.errors import PlannerError
from planner.frames import (
    FrameTask,
    _is_negative,
    _is_quantified,
    conjunction,
    fact_of,
    fact_term,
)
from planner.ground import GroundOperator
from planner.task import Binding, Fact
from planner.validate import ValidationResult, validate_plan


@dataclass
class TaskOperation:
    """One step of a plan. Terms are golog terms; `state` is the set of facts it starts from."""

    name: str
    operator: str
    parameters: list[LogicTerm]
    preconditions: list[LogicTerm]
    goals: list[LogicTerm]
    elementary: list[ElementaryOperation] = field(default_factory=list)
    deletes: list[LogicTerm] = field(default_factory=list)      # the facts the operator deletes (Del-PC)
    next_operation: str | None = None
    monitoring_profile: object = None

    @property
    def head(self) -> Struct | str:
        return (
            Struct(self.operator, tuple(self.parameters))
            if self.parameters
            else self.operator
        )

    def text(self) -> str:
        return term_to_text(self.head)

    def after(self, state: Iterable[Fact]) -> set[Fact]:
        """The state this operation leads to from `state`: its deletes gone, its goals true."""
        return (set(state) - {fact_of(t) for t in self.deletes}) | {fact_of(g) for g in self.goals}


def _member(term: LogicTerm, facts: LogicTerm) -> Struct:
    return Struct("member", (term, facts))


def ground_conditions(
    frame_task: FrameTask, op: GroundOperator, state: set[Fact]
) -> tuple[LogicTerm, list[LogicTerm], list[LogicTerm]]:
    """(head, preconditions, goals) of ground operator `op` in `state`, as golog terms."""
    kb = frame_task.kb
    operator = frame_task.operators[op.schema].fresh()
    params = operator.parameters()
    if len(params) != len(op.args):
        raise PlannerError(
            f"{op.name}: {len(op.args)} arguments for {len(params)} parameters"
        )
    trail_goal = conjunction(
        [Struct("=", (v, a)) for v, a in zip(params, op.args)] + operator.info
    )
    facts = make_list([fact_term(f) for f in sorted(state)])
    for _ in kb.engine.solve(trail_goal):
        preconditions: list[LogicTerm] = []
        for condition in operator.keep:
            preconditions.extend(_written_out(kb, condition, facts))
        preconditions.extend(resolve(t) for t in operator.delete)
        goals = [resolve(t) for t in operator.add]
        return resolve(operator.head), preconditions, goals
    raise PlannerError(
        f"{op.name}: its operator's Info conditions fail for these parameters"
    )


def _written_out(kb: KnowledgeBase, condition: LogicTerm, facts: LogicTerm) -> list[LogicTerm]:
    condition = deref(condition)
    if not (isinstance(condition, Struct) and _is_quantified(condition)):
        return [resolve(condition)]
    variable, listed, goal = condition.args
    out: list[LogicTerm] = []
    for item in list_items(resolve(listed)) or []:
        variable = deref(variable)
        if not isinstance(variable, LogicVar):  # read_task refused such an operator already
            raise PlannerError(f"{term_to_text(condition)}: all(C, List, Goal) needs a variable C")
        variable.ref = item
        try:
            goal_now = deref(goal)
            if (
                isinstance(goal_now, Struct)
                and goal_now.name == "->"
                and len(goal_now.args) == 2
            ):
                conditions = list_items(goal_now.args[0]) or [goal_now.args[0]]
                conclusions = list_items(goal_now.args[1]) or [goal_now.args[1]]
                positive = [c for c in conditions if not _is_negative(c)]
                tests = [c for c in conditions if _is_negative(c)]
                query = conjunction([_member(c, facts) for c in positive] + tests)
                for _ in kb.engine.solve(query):
                    out.extend(resolve(c) for c in conclusions)
            else:
                out.append(resolve(goal))
        finally:
            variable.ref = None
    return out


def task_operations(
    frame_task: FrameTask, plan: Sequence[GroundOperator], plan_name: str = "plan"
) -> list[TaskOperation]:
    """The plan's steps as task operations, with their elementary expansions."""
    state = set(frame_task.initial)
    steps: list[TaskOperation] = []
    for index, op in enumerate(plan, 1):
        head, preconditions, goals = ground_conditions(frame_task, op, state)
        operator = op.schema
        name = f"{plan_name}_{index:02d}_{operator}"
        shown = deref(head)
        steps.append(
            TaskOperation(
                name,
                operator,
                list(shown.args) if isinstance(shown, Struct) else [],
                preconditions,
                goals,
                expand(frame_task, head),
                _terms(frame_task, op, "delete"),
            )
        )
        state = steps[-1].after(state)
    for step, following in itertools.pairwise(steps):
        step.next_operation = following.name
    return steps


def _terms(frame_task: FrameTask, op: GroundOperator, part: str) -> list[LogicTerm]:
    operator = frame_task.operators[op.schema].fresh()
    for v, a in zip(operator.parameters(), op.args):
        v.ref = a  # (the parameters are unbound variables)
    try:
        return [resolve(t) for t in getattr(operator, part)]
    finally:
        for v in operator.parameters():
            v.ref = None


def expand(frame_task: FrameTask, head: LogicTerm) -> list[ElementaryOperation]:
    """The elementary operations of a task operation (its operator's get_op_expansion)."""
    expansion = LogicVar("E")
    goal = Struct("task_expansion", (head, expansion))
    for _ in frame_task.kb.engine.solve(goal):
        return [elementary_operation(t, head) for t in list_items(resolve(expansion)) or []]
    raise PlannerError(f"{term_to_text(head)}: get_op_expansion gives no expansion")


def elementary_operation(term: LogicTerm, head: LogicTerm | None = None) -> ElementaryOperation:
    """`Operator(Resource, Args...)` as an ElementaryOperation; PlannerError naming the term (and
    the task operation `head`) when it is not one."""
    term = deref(term)
    where = f"{term_to_text(head)}: " if head is not None else ""
    resource = deref(term.args[0]) if isinstance(term, Struct) else None
    if not isinstance(term, Struct) or not isinstance(resource, str):
        raise PlannerError(f"{where}{term_to_text(term)} is not an elementary operation Operator(Resource, Args...)")
    arguments: list[Argument] = []
    for argument in term.args[1:]:
        argument = deref(argument)
        items = list_items(argument)
        position = _numbers(items) if items else None
        if isinstance(argument, str):
            arguments.append(argument)
        elif isinstance(argument, int | float) and is_number(argument):
            arguments.append(argument)
        elif position is not None:
            arguments.append(position)
        else:
            kind = "an unbound variable" if isinstance(argument, Var) else "neither a name, a number nor a position"
            raise PlannerError(f"{where}{term_to_text(term)}: argument {term_to_text(argument)} is {kind}")
    return ElementaryOperation(term.name, resource, tuple(arguments))


def _numbers(items: list[LogicTerm]) -> tuple[float, ...] | None:
    """The items as a tuple of numbers; None when one is not a number."""
    values: list[float] = []
    for item in items:
        value = deref(item)
        if not (isinstance(value, int | float) and is_number(value)):
            return None
        values.append(value)
    return tuple(values)


def store_plan(
    frame_task: FrameTask, steps: Sequence[TaskOperation], plan_name: str = "plan"
) -> None:
    """Store the plan in the knowledge base: a task_plan frame and one task_operation frame
    per step (in_plan, next_operation and the inverses the relations keep)."""
    frames = frame_task.kb.frames
    if frames.exists(plan_name):
        for old in list(frames.get_values(plan_name, "plan_operations") or []):
            frames.delete_frame(str(old))  # the names of the plan's task_operation frames
        frames.delete_frame(plan_name)
    frames.new_frame(plan_name)
    frames.new_value(plan_name, "isa", "task_plan")
    for step in steps:
        if frames.exists(step.name):
            frames.delete_frame(step.name)
        frames.new_frame(step.name)
        frames.new_value(step.name, "isa", "task_operation")
        frames.new_value(step.name, "in_plan", plan_name)
        frames.new_value(step.name, "operator", step.operator)
        frames.new_value(step.name, "parameters", make_list(step.parameters))
        frames.new_value(step.name, "preconditions", make_list(step.preconditions))
        frames.new_value(step.name, "goals", make_list(step.goals))
        frames.new_values(step.name, "monitoring_profile", [])
    for step in reversed(
        steps
    ):  # each frame's next_operation before its previous_operation
        if step.next_operation:
            frames.new_value(step.name, "next_operation", step.next_operation)


def step_names(frame_task: FrameTask, heads: Sequence[str]) -> list[str]:
    """Plan steps written as operator heads (`get_tool(sony_scara, gp_1, toolp_1)`) as the
    planner's step names, completing the parameters the head does not show (feed_part's next
    object name) from the operator's instances."""
    names = []
    for text in heads:
        term = deref(frame_task.kb.reader.read_term(text))
        args: tuple[str, ...] = ()
        if isinstance(term, Struct):
            schema, args = term.name, tuple(str(deref(a)) for a in term.args)
        else:  # an atom, or not an operator head (a number, a variable): no operator of the task
            schema = term if isinstance(term, str) else term_to_text(term)
        try:
            task_schema = frame_task.task.schema(schema)
        except KeyError:
            names.append(f"({schema} {' '.join(args)})")
            continue
        order = [v.name for v, _ in task_schema.parameters]
        full = args
        binder = task_schema.binder
        for binding in binder(frame_task.task, task_schema) if binder is not None else ():
            bound = binding.values if isinstance(binding, Binding) else binding
            values = tuple(bound[n] for n in order)
            if values[: len(args)] == args:
                full = values
                break
        names.append("(" + " ".join((schema, *full)) + ")")
    return names


def check_plan(frame_task: FrameTask, heads: Sequence[str]) -> ValidationResult:
    """Re-execute a plan written as operator heads; says which step and precondition failed."""
    return validate_plan(frame_task.task, step_names(frame_task, heads))
