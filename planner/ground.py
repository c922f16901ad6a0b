"""The ground task: interned facts, states as int bitsets, operators as precondition/effect masks.

A state is a Python `int` whose bit `i` is set when fact `i` holds: hashing, copying and the
applicability test `state & pos == pos and not state & neg` are single C-level operations, and a
state with 40 of 300 facts costs about 70 bytes (a frozenset of the same facts about 2 kB).

Preconditions are kept in disjunctive normal form: an operator is applicable when one of its
clauses holds (`clauses` has one element for STRIPS and conjunctive ADL operators).
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator, Sequence

from planner.limits import UNLIMITED, Limits
from planner.task import Fact, fact_str
from planner.value import Record, Value, set_field


class Clause(Value):
    """A conjunction of literals: facts in `pos` true and facts in `neg` false (bit masks)."""

    __slots__ = ("pos", "neg")
    pos: int
    neg: int

    def __init__(self, pos: int = 0, neg: int = 0) -> None:
        set_field(self, "pos", pos)
        set_field(self, "neg", neg)

    def holds(self, state: int) -> bool:
        return state & self.pos == self.pos and not state & self.neg


class ConditionalEffect(Value):
    """Adds `add` and deletes `delete` when `condition` holds in the state before the operator."""

    __slots__ = ("condition", "add", "delete")
    condition: Clause
    add: int
    delete: int

    def __init__(self, condition: Clause, add: int = 0, delete: int = 0) -> None:
        set_field(self, "condition", condition)
        set_field(self, "add", add)
        set_field(self, "delete", delete)


class GroundOperator:
    """A ground operator. `schema` and `args` name the schema instance it comes from; `index`
    is its place in its task's operators. Operators are equal only to themselves."""

    __slots__ = ("name", "schema", "args", "cost", "clauses", "add", "delete", "conditional",
                 "index")

    def __init__(
        self,
        name: str,
        schema: str,
        args: tuple[str, ...],
        cost: float,
        clauses: tuple[Clause, ...],
        add: int = 0,
        delete: int = 0,
        conditional: tuple[ConditionalEffect, ...] = (),
        index: int = -1,
    ) -> None:
        self.name = name
        self.schema = schema
        self.args = args
        self.cost = cost
        self.clauses = clauses
        self.add = add
        self.delete = delete
        self.conditional = conditional
        self.index = index

    def applicable(self, state: int) -> bool:
        for clause in self.clauses:
            if state & clause.pos == clause.pos and not state & clause.neg:
                return True
        return False

    def apply(self, state: int) -> int:
        """The successor state (PDDL semantics: conditions read before, deletes before adds)."""
        if not self.conditional:
            return (state & ~self.delete) | self.add
        add, delete = self.add, self.delete
        for effect in self.conditional:
            condition = effect.condition
            if state & condition.pos == condition.pos and not state & condition.neg:
                add |= effect.add
                delete |= effect.delete
        return (state & ~delete) | add

    def __repr__(self) -> str:
        return f"<GroundOperator {self.name}>"


def bits(mask: int) -> Iterator[int]:
    """The indices of the set bits of `mask`, lowest first."""
    while mask:
        low = mask & -mask
        yield low.bit_length() - 1
        mask ^= low


def mask_of(indices: Iterable[int]) -> int:
    mask = 0
    for i in indices:
        mask |= 1 << i
    return mask


class GroundTask(Record):
    """A ground task. `facts[i]` is the fact of bit `i`; `goal` is in DNF like preconditions;
    `unsolvable_reason` is set when grounding already proves the goal unreachable."""

    __slots__ = ("name", "facts", "operators", "init", "goal", "fact_index", "static_facts",
                 "unsolvable_reason", "_successors")

    def __init__(
        self,
        name: str,
        facts: list[Fact],
        operators: list[GroundOperator],
        init: int,
        goal: tuple[Clause, ...],
        fact_index: dict[Fact, int] | None = None,
        static_facts: frozenset[Fact] = frozenset(),
        unsolvable_reason: str | None = None,
    ) -> None:
        self.name = name
        self.facts = facts
        self.operators = operators
        self.init = init
        self.goal = goal
        self.fact_index = fact_index or {fact: i for i, fact in enumerate(facts)}
        self.static_facts = static_facts
        self.unsolvable_reason = unsolvable_reason
        self._successors: SuccessorGenerator | None = None
        for i, op in enumerate(operators):
            op.index = i

    def goal_reached(self, state: int) -> bool:
        for clause in self.goal:
            if state & clause.pos == clause.pos and not state & clause.neg:
                return True
        return False

    def state_facts(self, state: int) -> list[Fact]:
        facts = self.facts
        return [facts[i] for i in bits(state)]

    def state_of(self, facts: Iterable[Fact]) -> int:
        """The state in which exactly the given (fluent) facts hold; unknown facts are an error."""
        index = self.fact_index
        state = 0
        for fact in facts:
            fact = tuple(fact)
            if fact not in index:
                raise KeyError(f"{fact_str(fact)} is not a fact of the ground task")
            state |= 1 << index[fact]
        return state

    def describe(self, mask: int) -> str:
        return " ".join(fact_str(self.facts[i]) for i in bits(mask))

    def applicable(self, state: int) -> list[GroundOperator]:
        if self._successors is None:
            self._successors = SuccessorGenerator(self.operators)
        return self._successors.applicable(state)

    def build_successors(self, limits: Limits) -> None:
        """Build the successor generator now, within `limits` (a search calls this before its
        first `applicable`, which would build it unchecked; it takes seconds on large tasks)."""
        if self._successors is None:
            self._successors = SuccessorGenerator(self.operators, limits)

    def operator(self, name: str) -> GroundOperator:
        for op in self.operators:
            if op.name == name:
                return op
        raise KeyError(name)

    @property
    def unit_cost(self) -> bool:
        return all(op.cost == 1 for op in self.operators)


class SuccessorGenerator:
    """Finds the operators applicable in a state through a one-level match tree.

    Each operator clause is filed under its rarest positive precondition fact (the key); a state
    only tests the clauses whose key fact it holds, plus those without positive preconditions.
    Results keep the order of `operators`, so search is deterministic.
    """

    def __init__(self, operators: Sequence[GroundOperator], limits: Limits = UNLIMITED) -> None:
        usage: dict[int, int] = {}
        for op in operators:
            limits.check()
            for clause in op.clauses:
                for f in bits(clause.pos):
                    usage[f] = usage.get(f, 0) + 1
        groups: dict[int, list[tuple[int, int, int]]] = {}
        always: list[tuple[int, int, int]] = []
        for op in operators:
            limits.check()
            for clause in op.clauses:
                entry = (op.index, clause.pos, clause.neg)
                if clause.pos:
                    key = min(bits(clause.pos), key=lambda f: (usage[f], f))
                    groups.setdefault(key, []).append(entry)
                else:
                    always.append(entry)
        self._operators = list(operators)
        self._groups = [(1 << key, entries) for key, entries in sorted(groups.items())]
        self._always = always
        self._multi_clause = any(len(op.clauses) > 1 for op in operators)

    def applicable(self, state: int) -> list[GroundOperator]:
        found = [i for i, pos, neg in self._always if state & pos == pos and not state & neg]
        for bit, entries in self._groups:
            if state & bit:
                found.extend(i for i, pos, neg in entries if state & pos == pos and not state & neg)
        if self._multi_clause:
            found = list(dict.fromkeys(found))
        found.sort()
        operators = self._operators
        return [operators[i] for i in found]
