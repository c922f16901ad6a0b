"""Operator tables for the reader and the writer (the standard one a subset of ISO / SWI-Prolog).

``STANDARD`` is the table golog starts from. Each engine (and so each knowledge base) has its
own copy, which ``op/3`` changes: an operator declared by one knowledge base is no operator of
another. ``STANDARD`` itself is never changed.
"""

from __future__ import annotations

from collections.abc import Iterator

#: An operator's priority (1..1200) and type (``xfx``, ``fy``, ...).
Operator = tuple[int, str]

#: The operator types of each kind.
KINDS = {"xfx": "infix", "xfy": "infix", "yfx": "infix", "fy": "prefix", "fx": "prefix",
         "xf": "postfix", "yf": "postfix"}


class OperatorTable:
    """The operators of one engine: for each name, at most one prefix, one infix and one
    postfix definition."""

    __slots__ = ("_prefix", "_infix", "_postfix", "_by_kind", "infix", "prefix", "postfix")

    def __init__(self) -> None:
        self._prefix: dict[str, Operator] = {}
        self._infix: dict[str, Operator] = {}
        self._postfix: dict[str, Operator] = {}
        self._by_kind = {"prefix": self._prefix, "infix": self._infix, "postfix": self._postfix}
        #: ``infix(name)``: the infix definition of ``name``, or None (``prefix``, ``postfix``
        #: alike): the dictionaries' own ``get``, which the reader calls once per token.
        self.infix = self._infix.get
        self.prefix = self._prefix.get
        self.postfix = self._postfix.get

    def __contains__(self, name: object) -> bool:
        return name in self._infix or name in self._prefix or name in self._postfix

    def add(self, priority: int, type_: str, name: str) -> None:
        """Declare ``name`` an operator of ``type_`` (its kind's previous definition goes);
        priority 0 removes the definition of that kind, as ``op/3`` does."""
        table = self._by_kind[KINDS[type_]]
        if priority == 0:
            table.pop(name, None)
        else:
            table[name] = (priority, type_)

    def get(self, kind: str, name: str) -> Operator | None:
        """The definition of ``name`` of ``kind`` (``prefix``, ``infix`` or ``postfix``)."""
        return self._by_kind[kind].get(name)

    def operators(self) -> Iterator[tuple[int, str, str]]:
        """Every definition as ``(priority, type, name)``, prefix ones first."""
        for table in (self._prefix, self._infix, self._postfix):
            for name, (priority, type_) in list(table.items()):
                yield priority, type_, name

    def copy(self) -> OperatorTable:
        table = OperatorTable()
        table.restore(self)
        return table

    def restore(self, other: OperatorTable) -> None:
        """Make this table hold what ``other`` holds (in place: readers that hold it see the change)."""
        for kind, table in self._by_kind.items():
            table.clear()
            table.update(other._by_kind[kind])

    def changes_from(self, base: OperatorTable) -> list[tuple[int, str, str]]:
        """The ``op/3`` calls, as ``(priority, type, name)``, that turn ``base`` into this table."""
        removed: list[tuple[int, str, str]] = []
        added: list[tuple[int, str, str]] = []
        for kind, table in self._by_kind.items():
            old = base._by_kind[kind]
            removed.extend((0, type_, name) for name, (_, type_) in old.items() if name not in table)
            added.extend((priority, type_, name) for name, (priority, type_) in table.items()
                         if old.get(name) != (priority, type_))
        return removed + added      # removals first: an infix op may replace a postfix one


STANDARD = OperatorTable()


def _declare(priority: int, type_: str, names: str) -> None:
    for name in names.split():
        STANDARD.add(priority, type_, name)


_declare(1200, "xfx", ":- -->")
_declare(1200, "fx", ":-")
# fy, where ISO has fx: the prompt reads `?- Clause` whole, to answer that it takes queries only.
_declare(1200, "fy", "?-")
_declare(1150, "fx", "dynamic discontiguous")
_declare(1100, "xfy", "; |")
_declare(1050, "xfy", "-> *->")
_declare(1000, "xfy", ",")
_declare(900, "fy", "\\+")
_declare(700, "xfx", "= \\= == \\== @< @> @=< @>= =.. is =:= =\\= < > =< >=")
_declare(500, "yfx", "+ - /\\ \\/ xor")
_declare(400, "yfx", "* / // rem mod div << >>")
_declare(200, "xfx", "**")
_declare(200, "xfy", "^")
_declare(200, "fy", "- + \\")

#: The standard table's infix and prefix definitions, for code that knows no engine.
infix = STANDARD.infix
prefix = STANDARD.prefix
