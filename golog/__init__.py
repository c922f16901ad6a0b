"""Golog: a frame engine over a Prolog-style solver.

Frames with multi-valued slots, relations that are inheritance channels, automatic inverses,
methods and demons, as in the Golog frame engine of seed 001; underneath, Prolog terms,
unification and a backtracking solver that the planner uses for operator conditions.
"""
