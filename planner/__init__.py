"""Task planning: task-level operators as frames or PDDL, grounding, A* and friends, heuristics."""
