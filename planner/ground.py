"""The ground task: interned facts, states as int bitsets, operators as precondition/effect masks.

A state is a Python `int` whose bit `i` is set when fact `i` holds: hashing, copying and the
applicability test `state & pos == pos and not state & neg` are single C-level operations, and a
state with 40 of 300 facts costs about 70 bytes (a frozenset of the same facts about 2 kB).

Preconditions are kept in disjunctive normal form: an operator is applicable when one of its
clauses holds (`clauses` has one element for STRIPS and conjunctive ADL operators).
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass, field

from planner.task import Fact, fact_str


@dataclass(frozen=True, slots=True)
class Clause:
    """A conjunction of literals: facts in `pos` true and facts in `neg` false (bit masks)."""

    pos: int = 0
    neg: int = 0

    def holds(self, state: int) -> bool:
        return state & self.pos == self.pos and not state & self.neg


@dataclass(frozen=True, slots=True)
class ConditionalEffect:
    """Adds `add` and deletes `delete` when `condition` holds in the state before the operator."""

    condition: Clause
    add: int = 0
    delete: int = 0


@dataclass(slots=True, eq=False)
class GroundOperator:
    """A ground operator. `schema` and `args` name the schema instance it comes from."""

    name: str
    schema: str
    args: tuple[str, ...]
    cost: float
    clauses: tuple[Clause, ...]
    add: int = 0
    delete: int = 0
    conditional: tuple[ConditionalEffect, ...] = ()
    index: int = -1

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


@dataclass(slots=True)
class GroundTask:
    """A ground task. `facts[i]` is the fact of bit `i`; `goal` is in DNF like preconditions."""

    name: str
    facts: list[Fact]
    operators: list[GroundOperator]
    init: int
    goal: tuple[Clause, ...]
    fact_index: dict[Fact, int] = field(default_factory=dict)
    static_facts: frozenset = frozenset()
    unsolvable_reason: str | None = None  # set when grounding already proves the goal unreachable
    _successors: "SuccessorGenerator | None" = None

    def __post_init__(self) -> None:
        if not self.fact_index:
            self.fact_index = {fact: i for i, fact in enumerate(self.facts)}
        for i, op in enumerate(self.operators):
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

    def __init__(self, operators: Sequence[GroundOperator]) -> None:
        usage: dict[int, int] = {}
        for op in operators:
            for clause in op.clauses:
                for f in bits(clause.pos):
                    usage[f] = usage.get(f, 0) + 1
        groups: dict[int, list[tuple[int, int, int]]] = {}
        always: list[tuple[int, int, int]] = []
        for op in operators:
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
