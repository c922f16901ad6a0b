"""Negative preconditions compiled away, for planners that read STRIPS only (pyperplan).

Each fact f that some precondition or the goal needs false gets a complement fact `not_f`, true
exactly when f is false: it holds initially when f does not, every operator that adds f deletes
it and every operator that deletes f adds it. A precondition `(not f)` becomes `not_f`. The
compiled task has the same plans with the same costs (the classic compilation, Gazen and
Knoblock 1997).
"""

from __future__ import annotations

from planner.ground import Clause, GroundOperator, GroundTask, bits


def without_negative_preconditions(task: GroundTask) -> GroundTask:
    """The same task with complement facts instead of negative preconditions; operators must
    have one precondition clause and no conditional effects (a `ValueError` says which not)."""
    for op in task.operators:
        if len(op.clauses) != 1 or op.conditional:
            raise ValueError(
                f"{op.name}: only one precondition clause and no conditional "
                f"effects can be compiled to STRIPS"
            )
    if len(task.goal) != 1:
        raise ValueError("the goal must be one conjunction")
    negated = 0
    for op in task.operators:
        negated |= op.clauses[0].neg
    negated |= task.goal[0].neg
    facts = list(task.facts)
    complement: dict[int, int] = {}
    for i in bits(negated):
        complement[i] = len(facts)
        facts.append(("not_" + task.facts[i][0], *task.facts[i][1:]))

    def positive(mask: int) -> int:
        out = 0
        for i in bits(mask):
            out |= 1 << complement[i]
        return out

    def flipped(mask: int) -> int:
        out = 0
        for i in bits(mask):
            if i in complement:
                out |= 1 << complement[i]
        return out

    operators = []
    for op in task.operators:
        clause = op.clauses[0]
        operators.append(
            GroundOperator(
                op.name,
                op.schema,
                op.args,
                op.cost,
                (Clause(clause.pos | positive(clause.neg), 0),),
                op.add | flipped(op.delete & ~op.add),
                op.delete | flipped(op.add),
            )
        )
    init = task.init
    for i, j in complement.items():
        if not init >> i & 1:
            init |= 1 << j
    goal = (Clause(task.goal[0].pos | positive(task.goal[0].neg), 0),)
    return GroundTask(
        task.name,
        facts,
        operators,
        init,
        goal,
        static_facts=task.static_facts,
        unsolvable_reason=task.unsolvable_reason,
    )
