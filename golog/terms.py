"""Prolog terms: atoms, numbers, strings, variables, compound terms and lists.

Atoms are Python ``str``; integers and floats are Python numbers; strings written in double
quotes are :class:`String`; compound terms are :class:`Struct`; a list is the usual chain of
``'.'/2`` cells ending in the atom ``'[]'``. Variables are :class:`Var` objects that the solver
binds destructively (their ``ref``); everything else is immutable.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Iterable, Iterator
from typing import TypeAlias, overload

NIL = "[]"
CONS = "."

_fresh_ids = itertools.count()


class Var:
    """A logic variable; ``ref`` is the term it is bound to, or None while unbound."""

    __slots__ = ("ref", "name", "id")

    def __init__(self, name: str | None = None) -> None:
        self.ref: Term | None = None
        self.name = name
        self.id = next(_fresh_ids)

    def __repr__(self) -> str:
        value = deref(self)
        if isinstance(value, Var):
            return value.name or f"_G{value.id}"
        return repr(value)


class String:
    """A double-quoted Prolog string."""

    __slots__ = ("value",)

    def __init__(self, value: str) -> None:
        self.value = value

    def __eq__(self, other: object) -> bool:
        return isinstance(other, String) and other.value == self.value

    def __hash__(self) -> int:
        return hash(("String", self.value))

    def __repr__(self) -> str:
        return f"String({self.value!r})"


class Struct:
    """A compound term ``name(args...)``."""

    __slots__ = ("name", "args")

    def __init__(self, name: str, args: tuple[Term, ...]) -> None:
        self.name = name
        self.args = args

    @property
    def indicator(self) -> tuple[str, int]:
        return (self.name, len(self.args))

    def __eq__(self, other: object) -> bool:
        """Structural equality of the dereferenced terms (variables by identity)."""
        return isinstance(other, Struct) and same_term(self, other)

    def __hash__(self) -> int:
        return hash((self.name, len(self.args)))

    def __repr__(self) -> str:
        from golog.writer import term_to_text

        return term_to_text(self, quoted=True)


#: A Prolog term: an atom (``str``), a number, a string, a variable or a compound term.
Term: TypeAlias = str | int | float | String | Var | Struct


def deref(term: Term) -> Term:
    """Follow variable bindings until an unbound variable or a non-variable term."""
    while isinstance(term, Var):
        ref = term.ref
        if ref is None:
            return term
        term = ref
    return term


def is_atom(term: Term) -> bool:
    return isinstance(term, str)


def is_number(term: Term) -> bool:
    return isinstance(term, (int, float)) and not isinstance(term, bool)


def is_callable(term: Term) -> bool:
    return isinstance(term, (str, Struct))


def make(name: str, *args: Term) -> Struct | str:
    """``make('f', a, b)`` is ``f(a, b)``; with no arguments, the atom itself."""
    return Struct(name, tuple(args)) if args else name


def make_list(items: Iterable[Term], tail: Term = NIL) -> Term:
    """A Prolog list of ``items`` ending in ``tail``."""
    result = tail
    for item in reversed(list(items)):
        result = Struct(CONS, (item, result))
    return result


def iter_list(term: Term) -> Iterator[Term]:
    """The elements of a proper list; raises ValueError on a partial or improper list."""
    term = deref(term)
    while isinstance(term, Struct) and term.name == CONS and len(term.args) == 2:
        yield term.args[0]
        term = deref(term.args[1])
    if term != NIL:
        raise ValueError("not a proper list")


def list_items(term: Term | None) -> list[Term] | None:
    """The elements of a proper list, or None when ``term`` is not one (or is None: a slot with no value)."""
    if term is None:
        return None
    try:
        return list(iter_list(term))
    except ValueError:
        return None


@overload
def resolve(term: Struct) -> Struct: ...
@overload
def resolve(term: Term) -> Term: ...
def resolve(term: Term) -> Term:
    """A copy of ``term`` with every bound variable replaced by its value."""
    return _rebuilt(term, lambda leaf: leaf)


def _rebuilt(term: Term, leaf: Callable[[Term], Term]) -> Term:
    """``term`` built anew with its bindings followed and ``leaf`` applied to each subterm that is
    not compound. Iterative: a term may nest deeper than Python recurses."""
    term = deref(term)
    if not isinstance(term, Struct):
        return leaf(term)
    stack: list[tuple[Struct, list[Term]]] = [(term, [])]    # a compound and its arguments built so far
    while True:
        node, done = stack[-1]
        if len(done) == len(node.args):
            stack.pop()
            built = Struct(node.name, tuple(done))
            if not stack:
                return built
            stack[-1][1].append(built)
            continue
        child = deref(node.args[len(done)])
        if isinstance(child, Struct):
            stack.append((child, []))
        else:
            done.append(leaf(child))


def term_variables(term: Term) -> list[Var]:
    """The distinct unbound variables of ``term``, depth-first left to right."""
    seen: dict[int, Var] = {}
    stack = [term]
    while stack:
        t = deref(stack.pop())
        if isinstance(t, Var):
            seen.setdefault(id(t), t)
        elif isinstance(t, Struct):
            stack.extend(reversed(t.args))
    return list(seen.values())


def is_ground(term: Term) -> bool:
    stack = [term]
    while stack:
        t = deref(stack.pop())
        if isinstance(t, Var):
            return False
        if isinstance(t, Struct):
            stack.extend(t.args)
    return True


@overload
def rename(term: Struct, mapping: dict[int, Var] | None = None) -> Struct: ...
@overload
def rename(term: Term, mapping: dict[int, Var] | None = None) -> Term: ...
def rename(term: Term, mapping: dict[int, Var] | None = None) -> Term:
    """A copy of ``term`` with fresh variables (renaming apart); ``mapping`` old id -> new Var."""
    mapping = {} if mapping is None else mapping

    def fresh(t: Term) -> Term:
        if isinstance(t, Var):
            new = mapping.get(id(t))
            if new is None:
                new = mapping[id(t)] = Var(t.name)
            return new
        return t

    return _rebuilt(term, fresh)


def same_term(a: Term, b: Term) -> bool:
    """``a == b`` in Prolog's sense: identical up to bindings, variables compared by identity."""
    stack = [(a, b)]
    while stack:
        x, y = stack.pop()
        x, y = deref(x), deref(y)
        if x is y:
            continue
        if isinstance(x, Struct):
            if not isinstance(y, Struct) or x.name != y.name or len(x.args) != len(y.args):
                return False
            stack.extend(zip(x.args, y.args))
        elif isinstance(x, Var) or isinstance(y, Var):
            return False
        elif type(x) is not type(y) or x != y:
            return False
    return True


def variant(a: Term, b: Term) -> bool:
    """True when ``a`` and ``b`` are equal up to a consistent renaming of variables."""
    left: dict[int, int] = {}
    right: dict[int, int] = {}
    stack = [(a, b)]
    while stack:
        x, y = stack.pop()
        x, y = deref(x), deref(y)
        if isinstance(x, Var) and isinstance(y, Var):
            if left.setdefault(id(x), id(y)) != id(y) or right.setdefault(id(y), id(x)) != id(x):
                return False
        elif isinstance(x, Struct) and isinstance(y, Struct):
            if x.name != y.name or len(x.args) != len(y.args):
                return False
            stack.extend(zip(x.args, y.args))
        elif isinstance(x, (Var, Struct)) or isinstance(y, (Var, Struct)):
            return False
        elif type(x) is not type(y) or x != y:
            return False
    return True


def occurs_in(var: Var, term: Term) -> bool:
    stack = [term]
    while stack:
        t = deref(stack.pop())
        if t is var:
            return True
        if isinstance(t, Struct):
            stack.extend(t.args)
    return False


def check_occurs(var: Var, term: Term, mode: bool | str = True) -> bool:
    """True when ``var`` occurs in ``term``; in mode ``"error"`` that raises SWI-Prolog's
    ``error(occurs_check(Var, Term), _)`` instead."""
    if not occurs_in(var, term):
        return False
    if mode == "error":
        from golog.errors import PrologError

        raise PrologError(Struct("error", (Struct("occurs_check", (var, term)), Var())))
    return True


def bind_unify(a: Term, b: Term, trail: list[Var], occurs_check: bool | str = False) -> bool:
    """Unify destructively, recording bound variables on ``trail``; False leaves partial bindings
    on the trail for the caller to undo. ``occurs_check``: True fails where a variable would be
    bound to a term that contains it, ``"error"`` raises ``occurs_check(Var, Term)`` there (as
    SWI-Prolog's flag does)."""
    stack = [(a, b)]
    while stack:
        x, y = stack.pop()
        x, y = deref(x), deref(y)
        if x is y:
            continue
        if isinstance(x, Var):
            if occurs_check and check_occurs(x, y, occurs_check):
                return False
            x.ref = y
            trail.append(x)
        elif isinstance(y, Var):
            if occurs_check and check_occurs(y, x, occurs_check):
                return False
            y.ref = x
            trail.append(y)
        elif isinstance(x, Struct):
            if not isinstance(y, Struct) or x.name != y.name or len(x.args) != len(y.args):
                return False
            stack.extend(zip(x.args, y.args))
        elif type(x) is not type(y) or x != y:
            return False
    return True


def undo(trail: list[Var], mark: int) -> None:
    """Unbind every variable recorded on ``trail`` after position ``mark``."""
    while len(trail) > mark:
        trail.pop().ref = None


def unify(a: Term, b: Term, occurs_check: bool = False) -> dict[Var, Term] | None:
    """The most general unifier of ``a`` and ``b`` as a substitution, or None.

    The terms are left unbound afterwards; apply the result with :func:`substitute`. With the
    occurs check the values are fully resolved; without it a binding may be cyclic (``X = f(X)``),
    so the substitution is returned in triangular form (values may mention other bound variables).
    """
    trail: list[Var] = []
    try:
        if not bind_unify(a, b, trail, occurs_check):
            return None
        if occurs_check:
            return {var: resolve(ref) for var in trail if (ref := var.ref) is not None}
        return {var: ref for var in trail if (ref := var.ref) is not None}
    finally:
        undo(trail, 0)


def substitute(term: Term, substitution: dict[Var, Term]) -> Term:
    """``term`` with the variables of ``substitution`` replaced by their values."""
    trail: list[Var] = []
    for var, value in substitution.items():
        if deref(var) is var:
            var.ref = value
            trail.append(var)
    try:
        return resolve(term)
    finally:
        undo(trail, 0)
