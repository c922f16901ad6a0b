"""Planning a problem of a golog knowledge base: read the operator frames, ground, add the
knowledge base's domain knowledge (cost-to-go estimate, state equivalence) and search."""

from __future__ import annotations

import time
from dataclasses import dataclass

from golog.kb import KnowledgeBase
from planner.frames import FrameTask, read_task
from planner.ground import GroundTask
from planner.grounding import ground_task
from planner.knowledge import SequencingEstimate, object_symmetry
from planner.limits import Limits
from planner.search import SearchResult, solve
from planner.search.result import UNSOLVABLE

KNOWLEDGE = ("all", "estimate", "symmetry", "none")


@dataclass
class FramePlan:
    """A search result with the task it was found for and where the time went."""

    frame_task: FrameTask
    ground: GroundTask
    result: SearchResult
    reading_seconds: float
    grounding_seconds: float
    knowledge_seconds: float
    estimate_at_start: float | None = None


def uses_estimate(knowledge: str) -> bool:
    """Whether the `knowledge` setting (one of KNOWLEDGE) uses the sequencing estimate."""
    return knowledge in ("all", "estimate")


def uses_symmetry(knowledge: str) -> bool:
    """Whether the `knowledge` setting (one of KNOWLEDGE) merges symmetric states."""
    return knowledge in ("all", "symmetry")


def plan_problem(
    kb: KnowledgeBase,
    problem: str = "cranfield_problem",
    search: str = "astar",
    heuristic: str = "blind",
    knowledge: str = "all",
    time_limit: float | None = None,
    memory_limit: float | None = None,
    limits: Limits | None = None,
) -> FramePlan:
    """Plan `problem` (a planning_problem frame) with the search and heuristic named;
    `knowledge` says which of the knowledge base's domain knowledge to use. The limits are
    `limits` (a `Limits` already running, e.g. since the knowledge base was loaded) or
    `time_limit` seconds and `memory_limit` MB from the call: grounding past them raises
    `LimitExceeded`, a search past them gives a result with status OUT_OF_TIME or OUT_OF_MEMORY."""
    if knowledge not in KNOWLEDGE:
        raise ValueError(
            f"unknown knowledge {knowledge!r}; choose from {', '.join(KNOWLEDGE)}"
        )
    start = time.perf_counter()
    if limits is None:
        limits = Limits(time_limit, memory_limit)
    elif time_limit is not None or memory_limit is not None:
        raise ValueError("give either limits or time_limit and memory_limit, not both")
    frame_task = read_task(kb, problem)
    read = time.perf_counter()
    ground = ground_task(frame_task.task, limits=limits)
    grounded = time.perf_counter()
    estimate = equivalence = None
    if uses_estimate(knowledge):
        estimate = SequencingEstimate.from_knowledge(kb, ground)
    if uses_symmetry(knowledge):
        equivalence = object_symmetry(kb, ground)
    prepared = time.perf_counter()
    at_start = None
    why = ""
    if estimate is not None and not ground.unsolvable_reason:
        at_start, why = estimate.estimate(ground.init)
    if why:
        result = SearchResult(UNSOLVABLE, reason=f"the domain knowledge proves it: {why}", evaluated=1,
                              algorithm=search)
    else:
        result = solve(ground, search, heuristic, cost_to_go=estimate, equivalence=equivalence, limits=limits)
    return FramePlan(frame_task, ground, result, read - start, grounded - read, prepared - grounded, at_start)
