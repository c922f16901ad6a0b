"""Shared helpers for the planner tests: the PDDL tasks under tests/planner/pddl."""

from pathlib import Path

from planner.grounding import ground_task
from planner.pddl import parse_task

PDDL = Path(__file__).parent / "pddl"

# (domain folder, problem file, optimal cost); the costs are checked against breadth-first or
# uniform-cost search in test_search.py, never only taken from here.
STRIPS_TASKS = [
    ("gripper", "p02.pddl"),
    ("gripper", "p03.pddl"),
    ("gripper", "p04.pddl"),
    ("blocks", "p04-0.pddl"),
    ("blocks", "p05-0.pddl"),
    ("blocks", "p06-0.pddl"),
    ("logistics", "p01.pddl"),
    ("logistics", "p02.pddl"),
    ("depot", "p01.pddl"),
]
ADL_TASKS = [
    ("assembly", "p01.pddl"),
    ("assembly", "p02.pddl"),
    ("briefcase", "p01.pddl"),
    ("transport", "p01.pddl"),
]


def paths(domain: str, problem: str) -> tuple[Path, Path]:
    return PDDL / domain / "domain.pddl", PDDL / domain / problem


def load(domain: str, problem: str):
    """(lifted task, ground task)."""
    task = parse_task(*paths(domain, problem))
    return task, ground_task(task)
