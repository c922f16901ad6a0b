"""`python -m planner frames KB... [--problem P] [--goal FACT]...`: plan a problem frame of a
knowledge base (its operators, objects and domain knowledge as frames) and print the plan as task
operations with their elementary operations.

    python -m planner frames examples/cranfield/cranfield.golog                  # plan and summary
    python -m planner frames examples/cranfield/cranfield.golog --json           # the DESIGN.md contract
    python -m planner frames KB --show 30            # task operation 30 as a frame (Figure 7)
    python -m planner frames KB --export-pddl out/ [--strips]    # the ground problem as PDDL
    python -m planner frames KB --assembled cranf_sp1 --defective p_o3 --missing-tool gp_3
    python -m planner frames KB --goal "assembled(cranf_sp1, cranfield_benchmark, fix_1)"

The problem is the knowledge base's one planning_problem frame unless --problem names another.
Exit status 0 when a plan was found, 1 when not (unsolvable, out of budget, a bad option or file).
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from collections import Counter
from collections.abc import Callable
from typing import NotRequired, TypedDict

from golog.errors import GologError
from golog.kb import KnowledgeBase
from golog.reader import default_reader
from golog.writer import term_to_text
from planner.errors import PlannerError
from planner.frame_plan import KNOWLEDGE, FramePlan, plan_problem, uses_estimate, uses_symmetry
from planner.heuristics import HEURISTICS
from planner.limits import LimitExceeded, Limits
from planner.operation import TaskOperation, store_plan, task_operations
from planner.pddl_writer import export_pddl
from planner.positive import without_negative_preconditions
from planner.search import SEARCHES
from planner.status import SearchStatus
from planner.validate import validate_plan
from planner.variants import frame_name, make_variant, missing_tool_note

PROBLEM_CLASS = "planning_problem"

# what a caller may do with the plan found before it is reported (the Cranfield example names each
# motion's monitoring profile); a PlannerError it raises is reported as the command's error
AfterPlan = Callable[[KnowledgeBase, FramePlan, list[TaskOperation]], None]


def build_parser(prog: str = "python -m planner frames", kb_default: str | None = None) -> argparse.ArgumentParser:
    """The command's options; with `kb_default`, the knowledge base is an option (--kb) with that
    default instead of the files given as arguments."""
    parser = argparse.ArgumentParser(prog=prog, description=__doc__.partition("\n\n")[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    if kb_default is None:
        parser.add_argument("kb", nargs="+", metavar="KB", help="knowledge-base files to load, in order")
    else:
        parser.add_argument("--kb", nargs="+", default=[kb_default], help="the knowledge base to load")
    parser.add_argument("--problem", help="the problem frame (default: the one planning_problem frame)")
    parser.add_argument("--goal", action="append", default=[], metavar="FACT",
                        help="a goal fact instead of the problem's goal (repeatable)")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--show", type=int, metavar="N", help="print task operation N as a frame")
    parser.add_argument("--export-pddl", metavar="DIR", help="write the ground problem as PDDL")
    parser.add_argument("--strips", action="store_true",
                        help="with --export-pddl: negative preconditions compiled away (for pyperplan)")
    parser.add_argument("--search", choices=SEARCHES, default="astar")
    parser.add_argument("--heuristic", choices=list(HEURISTICS), default="blind",
                        help="domain-independent heuristic (combined by max with the estimate)")
    parser.add_argument("--knowledge", choices=KNOWLEDGE, default="all",
                        help="domain knowledge from the knowledge base: the cost-to-go estimate, "
                             "state equivalence, both or none")
    parser.add_argument("--time-limit", type=float, metavar="S", help="search time budget (s)")
    parser.add_argument("--memory-limit", type=float, metavar="MB", help="memory budget (MB)")
    parser.add_argument("--defective", action="append", default=[], metavar="OBJ",
                        help="an object known to be defective (repeatable)")
    parser.add_argument("--assembled", action="append", default=[], metavar="COMP",
                        help="a component already assembled, with those it follows (repeatable)")
    parser.add_argument("--missing-tool", action="append", default=[], metavar="T",
                        help="a tool missing from the magazine (repeatable)")
    return parser


def problem_frame(kb: KnowledgeBase, name: str | None) -> str:
    """The problem to plan: `name`, which must be a planning_problem, or the knowledge base's only one."""
    frames = kb.frames
    if name is not None:
        if not frames.exists(name) or not frames.specialises(name, PROBLEM_CLASS):
            raise PlannerError(f"--problem {name}: not a {PROBLEM_CLASS} frame of the knowledge base")
        return name
    problems = sorted(str(p) for p in kb.get_values(PROBLEM_CLASS, "subtypes") or [])
    if len(problems) != 1:
        raise PlannerError(f"the knowledge base has {len(problems)} {PROBLEM_CLASS} frames"
                           f"{': ' + ', '.join(problems) if problems else ''}; name one with --problem")
    return problems[0]


def with_goal(kb: KnowledgeBase, problem: str, goals: list[str]) -> str:
    """`problem` with `goals` (fact texts) as its goal: a frame that isa it; `problem` when none."""
    if not goals:
        return problem
    facts = []
    for goal in goals:
        try:
            facts.append(term_to_text(default_reader().read_term(goal, "--goal")))
        except GologError as error:
            raise PlannerError(f"--goal {goal!r}: {error}") from None
    name = frame_name(problem, "goal")
    if kb.frames.exists(name):
        kb.frames.delete_frame(name)
    kb.load_text(f"Frame: {name} {{\nisa: {problem}\ngoal: [{', '.join(facts)}]\n}}\n", "--goal")
    return name


class Report(TypedDict):
    """What the command prints (as JSON with --json): the DESIGN.md keys and where the time went."""

    status: str  # a SearchStatus
    length: int | None
    cost: float | None
    optimal: bool
    expanded: int
    generated: int
    seconds: float
    elementary_operations: int
    plan: list[str]
    reason: str
    problem: str
    algorithm: str
    heuristic: str
    knowledge: str
    lower_bound: float | None
    estimate_at_start: float | None
    operator_counts: dict[str, int]
    facts: int
    ground_operators: int
    seconds_loading_kb: float
    seconds_reading_operators: float
    seconds_grounding: float
    seconds_domain_knowledge: float
    frame: NotRequired[str]  # with --show: the task operation's frame


def summary(plan: FramePlan, steps: list[TaskOperation], kb_seconds: float, knowledge: str) -> Report:
    """The report of a planning run (the DESIGN.md keys and where the time went)."""
    result = plan.result
    return {
        "status": result.status,
        "length": result.length if result.solved else None,
        "cost": result.cost,
        "optimal": result.optimal,
        "expanded": result.expanded,
        "generated": result.generated,
        "seconds": round(result.seconds, 4),
        "elementary_operations": sum(len(step.elementary) for step in steps),
        "plan": [step.text() for step in steps],
        "reason": result.reason,
        "problem": plan.frame_task.problem,
        "algorithm": result.algorithm,
        "heuristic": result.heuristic,
        "knowledge": knowledge,
        "lower_bound": result.lower_bound,
        "estimate_at_start": plan.estimate_at_start,
        "operator_counts": dict(sorted(Counter(step.operator for step in steps).items())),
        "facts": len(plan.ground.facts),
        "ground_operators": len(plan.ground.operators),
        "seconds_loading_kb": round(kb_seconds, 4),
        "seconds_reading_operators": round(plan.reading_seconds, 4),
        "seconds_grounding": round(plan.grounding_seconds, 4),
        "seconds_domain_knowledge": round(plan.knowledge_seconds, 4),
    }


def guidance(report: Report) -> str:
    """What guided the search and what it merged, in words."""
    guides = [] if report["heuristic"] in ("", "blind") else [report["heuristic"]]
    if uses_estimate(report["knowledge"]) and report["algorithm"] != "bfs":  # bfs takes no estimate
        guides.append("the sequencing estimate")
    text = "guided by " + " and ".join(guides) if guides else "unguided"
    return text + (", symmetric states merged" if uses_symmetry(report["knowledge"]) else "")


def print_report(report: Report, steps: list[TaskOperation]) -> None:
    for number, step in enumerate(steps, 1):
        print(f"{number:2d}. {step.text()}")
        for operation in step.elementary:
            print(f"      {operation}")
    print()
    if report["status"] == SearchStatus.SOLVED:
        counts = ", ".join(f"{n} {op}" for op, n in report["operator_counts"].items())
        print(f"{report['length']} task operations (cost {report['cost']:g}, "
              f"{'optimal' if report['optimal'] else 'not proven optimal'}), "
              f"{report['elementary_operations']} elementary operations: {counts}")
    else:
        bound = report["lower_bound"]
        proven = f"; the optimal cost is at least {bound:g}" if bound is not None else ""
        print(f"no plan: {report['status']}: {report['reason']}{proven}")
    print(f"search: {report['algorithm']} {guidance(report)}, {report['expanded']} states expanded, "
          f"{report['generated']} generated, {report['seconds']:.3f} s "
          f"(knowledge base {report['seconds_loading_kb']:.2f} s, operators "
          f"{report['seconds_reading_operators']:.2f} s, grounding {report['seconds_grounding']:.2f} s, "
          f"domain knowledge {report['seconds_domain_knowledge']:.2f} s)")


def run(args: argparse.Namespace, after_plan: AfterPlan | None = None) -> int:
    """Plan as the parsed options say, print the report; the exit status."""
    start = time.perf_counter()
    try:
        limits = Limits(args.time_limit, args.memory_limit)   # counted from here, the loading included
    except ValueError as error:                               # a negative or NaN limit: a clear error
        return _fail(args, str(error))
    kb = KnowledgeBase()
    try:
        for path in args.kb:
            kb.load(path)
        kb_seconds = time.perf_counter() - start
        problem = problem_frame(kb, args.problem)
        problem = make_variant(kb, problem, args.defective, args.assembled, args.missing_tool)
        problem = with_goal(kb, problem, args.goal)
        plan = plan_problem(kb, problem, args.search, args.heuristic, args.knowledge, limits=limits)
    except LimitExceeded as stop:       # before the search: a result all the same, with its status
        return _fail(args, f"while grounding: {stop.reason}", stop.status.value)
    except (GologError, PlannerError) as error:
        return _fail(args, str(error))
    steps: list[TaskOperation] = []
    if not plan.result.solved and args.missing_tool:
        plan.result.reason = missing_tool_note(kb, args.missing_tool) + plan.result.reason
    if plan.result.solved:
        check = validate_plan(plan.frame_task.task, plan.result.plan_strings())
        if not check.valid:
            return _fail(args, f"the plan found does not validate: {check.message}")
        try:
            steps = task_operations(plan.frame_task, plan.result.plan, frame_name(problem, "plan"))
            store_plan(plan.frame_task, steps, frame_name(problem, "plan"))
            if after_plan is not None:
                after_plan(kb, plan, steps)
        except PlannerError as error:
            return _fail(args, str(error))
    if args.export_pddl:
        try:
            ground = without_negative_preconditions(plan.ground) if args.strips else plan.ground
            export_pddl(ground, args.export_pddl)
        except (OSError, ValueError, PlannerError) as error:
            return _fail(args, f"--export-pddl {args.export_pddl}: {error}")
    report = summary(plan, steps, kb_seconds, args.knowledge)
    if args.show is not None:
        if not 1 <= args.show <= len(steps):
            return _fail(args, f"--show {args.show}: the plan has {len(steps)} task operations")
        report["frame"] = kb.show_frame(steps[args.show - 1].name)
    if args.json:
        print(json.dumps(report))
    elif args.show is not None:
        print(report["frame"])
    else:
        print_report(report, steps)
        if args.export_pddl:
            print(f"wrote {args.export_pddl}/domain.pddl and {args.export_pddl}/problem.pddl")
    return 0 if plan.result.solved else 1


def main(argv: list[str] | None = None) -> int:
    return run(build_parser().parse_args(argv))


def _fail(args: argparse.Namespace, message: str, status: str = "error") -> int:
    if args.json:
        print(json.dumps({"status": status, "reason": message}))
    else:
        print(f"{status.replace('_', ' ')}: {message}", file=sys.stderr)
    return 1
