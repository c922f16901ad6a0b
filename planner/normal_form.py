"""Ground formulas: instantiate a lifted formula under a binding, simplify, convert to DNF.

A ground formula is `True`, `False`, `("lit", fact, positive)`, `("and", parts)` or
`("or", parts)`, in negation normal form. Static facts are decided while instantiating, so what
is left mentions fluent facts only; quantifiers are expanded over the typed domains.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from itertools import product

from planner.errors import PlannerError
from planner.limits import UNLIMITED, Limits
from planner.task import And, Atom, Equals, Exists, Fact, Forall, Formula, Imply, Not, Or, Task, Term, Var

TYPE_CHECKING = False  # (not typing's: the planner's start-up does without importing typing)
if TYPE_CHECKING:
    from typing import Literal, TypeAlias

    GroundLiteral: TypeAlias = tuple[Literal["lit"], Fact, bool]
    GroundJunction: TypeAlias = tuple[Literal["and", "or"], list["GroundFormula"]]
    GroundFormula: TypeAlias = bool | GroundLiteral | GroundJunction
    # a clause of a DNF: (positive facts, negative facts)
    DNFClause: TypeAlias = tuple[frozenset[Fact], frozenset[Fact]]


class GroundingError(PlannerError, ValueError):
    """A task that cannot be grounded: unbound variable, unknown object, normal form too large."""


def ground_term(term: Term, binding: Mapping[str, str], where: str) -> str:
    if isinstance(term, Var):
        try:
            return binding[term.name]
        except KeyError:
            raise GroundingError(f"{where}: variable {term} is not bound") from None
    return term


def ground_atom(atom: Atom, binding: Mapping[str, str], where: str) -> Fact:
    return (atom.predicate, *(ground_term(t, binding, where) for t in atom.args))


class Instantiator:
    """Grounds formulas of one task; `is_static(predicate)` and the static facts decide atoms."""

    def __init__(
        self,
        task: Task,
        is_static: Callable[[str], bool],
        static_facts: set[Fact],
        limits: Limits = UNLIMITED,
    ) -> None:
        self.task = task
        self.limits = limits
        self.is_static = is_static
        self.static_facts = static_facts
        self._domains: dict[str, list[str]] = {}
        self._domain_sets: dict[str, frozenset[str]] = {}

    def domain(self, type_name: str) -> list[str]:
        """The objects of a type, sorted."""
        if type_name not in self._domains:
            self._domains[type_name] = self.task.objects_of_type(type_name)
            self._domain_sets[type_name] = frozenset(self._domains[type_name])
        return self._domains[type_name]

    def in_domain(self, value: str, type_name: str) -> bool:
        self.domain(type_name)
        return value in self._domain_sets[type_name]

    def bindings(
        self, variables: Sequence[tuple[Var, str]], binding: Mapping[str, str]
    ) -> Iterator[dict[str, str]]:
        """Every extension of `binding` over the typed `variables`, in a fixed order (each
        checks the limits: quantifiers and parameters are where grounding multiplies)."""
        names = [v.name for v, _ in variables]
        check = self.limits.check
        for values in product(*(self.domain(t) for _, t in variables)):
            check()
            extended = dict(binding)
            extended.update(zip(names, values))
            yield extended

    def ground(
        self, formula: Formula, binding: Mapping[str, str], where: str, positive: bool = True
    ) -> GroundFormula:
        """The ground NNF of `formula` (of its negation when `positive` is False)."""
        if isinstance(formula, Atom):
            fact = ground_atom(formula, binding, where)
            if self.is_static(formula.predicate):
                return (fact in self.static_facts) == positive
            return ("lit", fact, positive)
        if isinstance(formula, Equals):
            same = ground_term(formula.left, binding, where) == ground_term(
                formula.right, binding, where
            )
            return same == positive
        if isinstance(formula, Not):
            return self.ground(formula.body, binding, where, not positive)
        if isinstance(formula, And | Or):
            parts = [self.ground(p, binding, where, positive) for p in formula.parts]
            conjunctive = isinstance(formula, And) == positive
            return conjoin(parts) if conjunctive else disjoin(parts)
        if isinstance(formula, Imply):
            # a -> b  is  (not a) or b
            parts = [
                self.ground(formula.condition, binding, where, not positive),
                self.ground(formula.consequence, binding, where, positive),
            ]
            return disjoin(parts) if positive else conjoin(parts)
        if isinstance(formula, Forall | Exists):
            parts = [
                self.ground(formula.body, b, where, positive)
                for b in self.bindings(formula.variables, binding)
            ]
            conjunctive = isinstance(formula, Forall) == positive
            return conjoin(parts) if conjunctive else disjoin(parts)
        raise GroundingError(f"{where}: not a formula: {formula!r}")


def conjoin(parts: Iterable[GroundFormula]) -> GroundFormula:
    return _junction(parts, "and", absorbing=False)


def disjoin(parts: Iterable[GroundFormula]) -> GroundFormula:
    return _junction(parts, "or", absorbing=True)


def _junction(parts: Iterable[GroundFormula], name: Literal["and", "or"], absorbing: bool) -> GroundFormula:
    """The flattened ``and``/``or`` of ``parts``; ``absorbing`` is the constant that decides it
    (False for a conjunction, True for a disjunction), its negation is dropped."""
    kept: list[GroundFormula] = []
    for part in parts:
        if part is True or part is False:
            if part is absorbing:
                return absorbing
            continue
        if part[0] == "lit" or part[0] != name:
            kept.append(part)
        else:
            kept.extend(part[1])
    if not kept:
        return not absorbing
    return kept[0] if len(kept) == 1 else (name, kept)


def dnf(
    formula: GroundFormula, limit: int, where: str, limits: Limits = UNLIMITED
) -> list[DNFClause]:
    """The clauses `(positive facts, negative facts)` of the DNF; contradictory ones dropped.

    Clauses subsumed by another clause are removed, so the result is small where it can be.
    """
    if formula is True:
        return [(frozenset(), frozenset())]
    if formula is False:
        return []
    if formula[0] == "lit":
        _, fact, positive = formula
        return (
            [(frozenset([fact]), frozenset())] if positive else [(frozenset(), frozenset([fact]))]
        )
    children = [dnf(part, limit, where, limits) for part in formula[1]]
    if formula[0] == "or":
        clauses = [c for child in children for c in child]
    else:
        clauses = [(frozenset(), frozenset())]
        for child in sorted(children, key=len):
            limits.check()
            merged: list[DNFClause] = []
            for pos, neg in clauses:
                for cpos, cneg in child:
                    npos, nneg = pos | cpos, neg | cneg
                    if not npos & nneg:
                        merged.append((npos, nneg))
            clauses = merged
            if len(clauses) > limit:
                raise GroundingError(
                    f"{where}: the disjunctive normal form has more than {limit} clauses"
                )
    return _minimal(clauses, limits)


def _minimal(clauses: list[DNFClause], limits: Limits) -> list[DNFClause]:
    unique = sorted(set(clauses), key=lambda c: (len(c[0]) + len(c[1]), sorted(c[0]), sorted(c[1])))
    kept: list[DNFClause] = []
    for pos, neg in unique:
        limits.check()  # the subsumption test is quadratic in the clauses
        if not any(kpos <= pos and kneg <= neg for kpos, kneg in kept):
            kept.append((pos, neg))
    return kept
