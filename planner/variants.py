"""Variants of a planning problem frame: the same problem from a state the options describe (objects
known to be defective, components already assembled, tools missing from the magazine), as a new
frame that isa the problem and stores its own initial state and goal.

The options are read against the knowledge base's product model (object_type/2, mate/6,
product_fixture/2, part_feeder/2, feeder_new_object/3, part_tool/2), which planner/knowledge.py
reads too.
"""
from __future__ import annotations

from collections.abc import Iterable, Sequence

from golog.kb import KnowledgeBase
from golog.terms import Term, list_items
from golog.writer import term_to_text
from planner.errors import PlannerError


class VariantError(PlannerError):
    """A variant option that names something the knowledge base does not have."""


def frame_name(problem: str, role: str) -> str:
    """The frame of a problem's variant or plan: cranfield_problem -> cranfield_variant, cranfield_plan."""
    return f"{problem.removesuffix('_problem')}_{role}"


def make_variant(
    kb: KnowledgeBase,
    problem: str,
    defective: Sequence[str] = (),
    assembled: Sequence[str] = (),
    missing_tools: Sequence[str] = (),
) -> str:
    """The problem to plan: `problem` itself when no option is given, else a variant frame (isa
    `problem`) whose initial state carries the options' facts. Returns the frame's name."""
    if not (defective or assembled or missing_tools):
        return problem
    initial = _facts(kb, problem, "initial_state")
    goal = _facts(kb, problem, "goal")
    for obj in defective:
        if _one(kb, f"object_type({obj}, _)") is None:
            raise VariantError(f"--defective {obj}: no object of that name (see object_type/2)")
        initial.append(f"defective({obj})")
    for tool in missing_tools:
        place = next((f for f in initial if f.startswith(f"tool_in_magazine({tool}, ")), None)
        if place is None:
            raise VariantError(f"--missing-tool {tool}: no tool of that name in the magazine")
        initial.remove(place)
        initial.append(f"toolplace_empty({place.split(', ')[1].rstrip(')')})")
    for component in _with_preceding(kb, list(assembled)):
        answer = _one(kb, f"mate(Prod, {component}, Part, _, _, _), product_fixture(Prod, Fix)")
        if answer is None:
            raise VariantError(f"--assembled {component}: its product has no fixture (product_fixture/2)")
        prod, part, fix = (term_to_text(answer[k]) for k in ("Prod", "Part", "Fix"))
        obj = _take_object(kb, initial, part)
        initial.append(f"assembled({component}, {prod}, {fix})")
        initial.append(f"represented_by({component}, {obj})")
        if f"fixture_available({fix})" in initial:
            initial.remove(f"fixture_available({fix})")
            initial.append(f"fixture_with_product({fix}, {prod})")
    variant = frame_name(problem, "variant")
    if kb.frames.exists(variant):
        kb.frames.delete_frame(variant)
    kb.load_text(f"Frame: {variant} {{\nisa: {problem}\n"
                 f"initial_state: [{', '.join(initial)}]\ngoal: [{', '.join(goal)}]\n}}\n", "<variant>")
    return variant


def missing_tool_note(kb: KnowledgeBase, tools: Iterable[str]) -> str:
    """Which components need the missing tools (part_tool/2 of their part types), as the start of
    the reason a plan was not found."""
    notes = []
    for tool in tools:
        needing = sorted(term_to_text(a["C"]) for a in kb.query(f"part_tool(Part, {tool}), mate(_, C, Part, _, _, _)"))
        notes.append(f"{tool} is missing from the magazine and no operation can attach it; "
                     f"{', '.join(needing) or 'no component'} need it")
    return "; ".join(notes) + ": "


def _one(kb: KnowledgeBase, query: str) -> dict[str, Term] | None:
    return next(kb.query(query), None)


def _facts(kb: KnowledgeBase, problem: str, slot: str) -> list[str]:
    value = kb.get_value(problem, slot)  # None: no such slot
    return [term_to_text(f) for f in (list_items(value) if value is not None else None) or []]


def _with_preceding(kb: KnowledgeBase, components: list[str]) -> list[str]:
    """The components and every component they must follow, earliest first."""
    ordered: list[str] = []

    def visit(component: str) -> None:
        answer = _one(kb, f"mate(_, {component}, _, _, Prec, _)")
        if answer is None:
            raise VariantError(f"--assembled {component}: not a component of the product")
        for before in list_items(answer["Prec"]) or []:
            visit(term_to_text(before))
        if component not in ordered:
            ordered.append(component)

    for component in components:
        visit(component)
    return ordered


def _take_object(kb: KnowledgeBase, initial: list[str], part: str) -> str:
    """An object of type `part` taken from where the initial state has one: its pallet, or the
    feeder's next new object (the feeder then gives the following name)."""
    for fact in sorted(initial):
        if fact.startswith("part_in_pallet("):
            obj = fact[len("part_in_pallet("):].split(",")[0]
            if _one(kb, f"object_type({obj}, {part})") is not None and f"defective({obj})" not in initial:
                initial.remove(fact)
                return obj
    for fact in sorted(initial):
        if fact.startswith("next_object_name("):
            feeder, obj = fact[len("next_object_name("):-1].split(", ")
            answer = _one(kb, f"part_feeder({part}, {feeder}), feeder_new_object({feeder}, {obj}, N)")
            if answer is not None and obj != "no_more_objects":
                initial.remove(fact)
                initial.append(f"next_object_name({feeder}, {term_to_text(answer['N'])})")
                return obj
    raise VariantError(f"no object of type {part} is left to represent an assembled component")
