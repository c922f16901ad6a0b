"""Plan the Cranfield benchmark assembly from its knowledge base (seed 001: an optimal plan of
53 operations) and print the plan as task operations with their elementary operations.

    python examples/cranfield/plan.py                       # the plan and a summary
    python examples/cranfield/plan.py --json                # the DESIGN.md contract
    python examples/cranfield/plan.py --show 30             # task operation 30 as a frame (Figure 7)
    python examples/cranfield/plan.py --export-pddl out/    # the same ground problem as PDDL
    python examples/cranfield/plan.py --export-pddl out/ --strips   # ... as STRIPS, for pyperplan
    python examples/cranfield/plan.py --assembled cranf_sp1 --defective p_o3 --missing-tool gp_3
    python examples/cranfield/plan.py --knowledge none --heuristic lmcut --time-limit 60

Exit status 0 when a plan was found, 1 when not (unsolvable, out of budget, a bad variant).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections import Counter
from pathlib import Path

from golog.kb import KnowledgeBase, LoadError
from golog.terms import list_items
from golog.writer import term_to_text
from planner.errors import PlannerError
from planner.frame_plan import KNOWLEDGE, plan_problem, uses_estimate, uses_symmetry
from planner.heuristics import HEURISTICS
from planner.operation import store_plan, task_operations
from planner.pddl_writer import export_pddl
from planner.positive import without_negative_preconditions
from planner.search import SEARCHES
from planner.validate import validate_plan
from recovery_ebl.errors import ProfileError
from recovery_ebl.monitoring import Profiles, name_profiles

KB_FILE = Path(__file__).resolve().parent / "cranfield.golog"
PROBLEM = "cranfield_problem"
VARIANT = "cranfield_variant"
PLAN = "cranfield_plan"


class VariantError(ValueError):
    """A variant option that names something the knowledge base does not have."""


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        description=__doc__.splitlines()[0],
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument(
        "--show", type=int, metavar="N", help="print task operation N as a frame"
    )
    parser.add_argument(
        "--export-pddl", metavar="DIR", help="write the ground problem as PDDL"
    )
    parser.add_argument(
        "--strips",
        action="store_true",
        help="with --export-pddl: negative preconditions compiled away (for pyperplan)",
    )
    parser.add_argument("--search", choices=SEARCHES, default="astar")
    parser.add_argument(
        "--heuristic",
        choices=list(HEURISTICS),
        default="blind",
        help="domain-independent heuristic (combined by max with the estimate)",
    )
    parser.add_argument(
        "--knowledge",
        choices=KNOWLEDGE,
        default="all",
        help="domain knowledge from the knowledge base: the cost-to-go estimate, "
        "state equivalence, both or none",
    )
    parser.add_argument(
        "--time-limit", type=float, metavar="S", help="search time budget (s)"
    )
    parser.add_argument(
        "--memory-limit", type=float, metavar="MB", help="memory budget (MB)"
    )
    parser.add_argument(
        "--defective",
        action="append",
        default=[],
        metavar="OBJ",
        help="an object known to be defective (repeatable)",
    )
    parser.add_argument(
        "--assembled",
        action="append",
        default=[],
        metavar="COMP",
        help="a component already assembled, with those it follows (repeatable)",
    )
    parser.add_argument(
        "--missing-tool",
        action="append",
        default=[],
        metavar="T",
        help="a tool missing from the magazine (repeatable)",
    )
    parser.add_argument("--kb", default=str(KB_FILE), help="the knowledge base to load")
    return parser


# ---------------------------------------------------------------- variants


def _one(kb: KnowledgeBase, query: str) -> dict | None:
    return next(kb.query(query), None)


def _facts(kb: KnowledgeBase, slot: str) -> list:
    return [term_to_text(f) for f in list_items(kb.get_value(PROBLEM, slot))]


def make_variant(kb: KnowledgeBase, args) -> str:
    """The problem to plan: the benchmark, or a variant frame (isa cranfield_problem) whose
    initial state carries the options' facts. Returns the problem frame's name."""
    if not (args.defective or args.assembled or args.missing_tool):
        return PROBLEM
    initial = _facts(kb, "initial_state")
    goal = _facts(kb, "goal")
    for obj in args.defective:
        if _one(kb, f"object_type({obj}, _)") is None:
            raise VariantError(
                f"--defective {obj}: no object of that name (see object_type/2)"
            )
        initial.append(f"defective({obj})")
    for tool in args.missing_tool:
        place = next(
            (f for f in initial if f.startswith(f"tool_in_magazine({tool}, ")), None
        )
        if place is None:
            raise VariantError(
                f"--missing-tool {tool}: no tool of that name in the magazine"
            )
        initial.remove(place)
        initial.append(f"toolplace_empty({place.split(', ')[1].rstrip(')')})")
    for component in _with_preceding(kb, args.assembled):
        answer = _one(
            kb, f"mate(Prod, {component}, Part, _, _, _), product_fixture(Prod, Fix)"
        )
        prod, part, fix = (term_to_text(answer[k]) for k in ("Prod", "Part", "Fix"))
        obj = _take_object(kb, initial, part)
        initial.append(f"assembled({component}, {prod}, {fix})")
        initial.append(f"represented_by({component}, {obj})")
        if f"fixture_available({fix})" in initial:
            initial.remove(f"fixture_available({fix})")
            initial.append(f"fixture_with_product({fix}, {prod})")
    kb.load_text(
        f"Frame: {VARIANT} {{\nisa: {PROBLEM}\n"
        f"initial_state: [{', '.join(initial)}]\ngoal: [{', '.join(goal)}]\n}}\n",
        "<variant>",
    )
    return VARIANT


def _with_preceding(kb: KnowledgeBase, components: list[str]) -> list[str]:
    """The components and every component they must follow, earliest first."""
    ordered: list[str] = []

    def visit(component: str) -> None:
        answer = _one(kb, f"mate(_, {component}, _, _, Prec, _)")
        if answer is None:
            raise VariantError(
                f"--assembled {component}: not a component of the product"
            )
        for before in _items(answer["Prec"]):
            visit(before)
        if component not in ordered:
            ordered.append(component)

    for component in components:
        visit(component)
    return ordered


def _items(term) -> list[str]:
    return [term_to_text(t) for t in list_items(term) or []]


def _take_object(kb: KnowledgeBase, initial: list[str], part: str) -> str:
    """An object of type `part` taken from where the initial state has one: its pallet, or the
    feeder's next new object (the feeder then gives the following name)."""
    for fact in sorted(initial):
        if fact.startswith("part_in_pallet("):
            obj = fact[len("part_in_pallet(") :].split(",")[0]
            if (
                _one(kb, f"object_type({obj}, {part})") is not None
                and f"defective({obj})" not in initial
            ):
                initial.remove(fact)
                return obj
    for fact in sorted(initial):
        if fact.startswith("next_object_name("):
            feeder, obj = fact[len("next_object_name(") : -1].split(", ")
            answer = _one(
                kb,
                f"part_feeder({part}, {feeder}), feeder_new_object({feeder}, {obj}, N)",
            )
            if answer is not None and obj != "no_more_objects":
                initial.remove(fact)
                initial.append(
                    f"next_object_name({feeder}, {term_to_text(answer['N'])})"
                )
                return obj
    raise VariantError(
        f"no object of type {part} is left to represent an assembled component"
    )


def _missing_tool_note(kb: KnowledgeBase, tools: list[str]) -> str:
    """Which components need the missing tools (part_tool/2 of their part types)."""
    notes = []
    for tool in tools:
        needing = sorted(
            term_to_text(a["C"])
            for a in kb.query(f"part_tool(Part, {tool}), mate(_, C, Part, _, _, _)")
        )
        notes.append(
            f"{tool} is missing from the magazine and no operation can attach it; "
            f"{', '.join(needing) or 'no component'} need it"
        )
    return "; ".join(notes) + ": "


# ---------------------------------------------------------------- report


def summary(plan, steps, kb_seconds: float, knowledge: str) -> dict:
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
        "operator_counts": dict(
            sorted(Counter(step.operator for step in steps).items())
        ),
        "facts": len(plan.ground.facts),
        "ground_operators": len(plan.ground.operators),
        "seconds_loading_kb": round(kb_seconds, 4),
        "seconds_reading_operators": round(plan.reading_seconds, 4),
        "seconds_grounding": round(plan.grounding_seconds, 4),
        "seconds_domain_knowledge": round(plan.knowledge_seconds, 4),
    }


def guidance(report: dict) -> str:
    """What guided the search and what it merged, in words."""
    guides = [] if report["heuristic"] in ("", "blind") else [report["heuristic"]]
    if uses_estimate(report["knowledge"]) and report["algorithm"] != "bfs":  # bfs takes no estimate
        guides.append("the sequencing estimate")
    text = "guided by " + " and ".join(guides) if guides else "unguided"
    return text + (", symmetric states merged" if uses_symmetry(report["knowledge"]) else "")


def print_report(report: dict, steps) -> None:
    for number, step in enumerate(steps, 1):
        print(f"{number:2d}. {step.text()}")
        for operation in step.elementary:
            print(f"      {operation}")
    print()
    if report["status"] == "solved":
        counts = ", ".join(f"{n} {op}" for op, n in report["operator_counts"].items())
        print(
            f"{report['length']} task operations (cost {report['cost']:g}, "
            f"{'optimal' if report['optimal'] else 'not proven optimal'}), "
            f"{report['elementary_operations']} elementary operations: {counts}"
        )
    else:
        bound = report["lower_bound"]
        proven = f"; the optimal cost is at least {bound:g}" if bound is not None else ""
        print(f"no plan: {report['status']}: {report['reason']}{proven}")
    print(
        f"search: {report['algorithm']} {guidance(report)}, "
        f"{report['expanded']} states expanded, "
        f"{report['generated']} generated, {report['seconds']:.3f} s "
        f"(knowledge base {report['seconds_loading_kb']:.2f} s, operators "
        f"{report['seconds_reading_operators']:.2f} s, grounding {report['seconds_grounding']:.2f} s, "
        f"domain knowledge {report['seconds_domain_knowledge']:.2f} s)"
    )


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    start = time.perf_counter()
    kb = KnowledgeBase()
    try:
        kb.load(args.kb)
        kb_seconds = time.perf_counter() - start
        problem = make_variant(kb, args)
        plan = plan_problem(
            kb,
            problem,
            args.search,
            args.heuristic,
            args.knowledge,
            args.time_limit,
            args.memory_limit,
        )
    except (LoadError, PlannerError, VariantError) as error:
        return _fail(args, str(error))
    steps = []
    if not plan.result.solved and args.missing_tool:
        plan.result.reason = (
            _missing_tool_note(kb, args.missing_tool) + plan.result.reason
        )
    if plan.result.solved:
        check = validate_plan(plan.frame_task.task, plan.result.plan_strings())
        if not check.valid:
            return _fail(args, f"the plan found does not validate: {check.message}")
        try:
            steps = task_operations(plan.frame_task, plan.result.plan, PLAN)
            store_plan(plan.frame_task, steps, PLAN)
            name_profiles(kb, steps, plan.frame_task.initial, Profiles.from_kb(kb))
        except (PlannerError, ProfileError) as error:
            return _fail(args, str(error))
    if args.export_pddl:
        try:
            ground = (
                without_negative_preconditions(plan.ground)
                if args.strips
                else plan.ground
            )
            export_pddl(ground, args.export_pddl)
        except (OSError, ValueError) as error:
            return _fail(args, f"--export-pddl {args.export_pddl}: {error}")
    report = summary(plan, steps, kb_seconds, args.knowledge)
    if args.show is not None:
        if not 1 <= args.show <= len(steps):
            return _fail(
                args, f"--show {args.show}: the plan has {len(steps)} task operations"
            )
        frame = kb.show_frame(steps[args.show - 1].name)
        report["frame"] = frame
    if args.json:
        print(json.dumps(report))
    elif args.show is not None:
        print(report["frame"])
    else:
        print_report(report, steps)
        if args.export_pddl:
            print(
                f"wrote {args.export_pddl}/domain.pddl and {args.export_pddl}/problem.pddl"
            )
    return 0 if plan.result.solved else 1


def _fail(args, message: str) -> int:
    if args.json:
        print(json.dumps({"status": "error", "reason": message}))
    else:
        print(f"error: {message}", file=sys.stderr)
    return 1


if __name__ == "__main__":
    sys.exit(main())
