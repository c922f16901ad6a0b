"""Base classes for the planner's data classes, in place of `dataclasses`: importing that module
(with `inspect` and `ast`) and generating the methods of each class cost about 30 ms of CPU at
every start, about as much as pyperplan's whole start-up above a bare interpreter.

A subclass names its fields in `__slots__` and sets them in its own `__init__` (a subclass of
such a subclass would hide its fields: there is none). Instances
compare equal to an instance of the same class with equal fields and show as
`Class(field=value, ...)`, as dataclasses do. `Record`s are mutable and unhashable; `Value`s are
immutable and hashable (formulas, atoms, clauses: they are shared and used as keys).
"""

from __future__ import annotations

set_field = object.__setattr__  # how a Value's __init__ sets its fields


class Record:
    """Mutable: equality and repr by fields."""

    __slots__: tuple[str, ...] = ()
    __hash__ = None  # type: ignore[assignment]  # mutable, so unhashable (as a dataclass)

    def _fields(self) -> tuple[object, ...]:
        return tuple(getattr(self, name) for name in self.__slots__)

    def __eq__(self, other: object) -> bool:
        if other.__class__ is not self.__class__ or not isinstance(other, Record):
            return NotImplemented
        return self._fields() == other._fields()

    def __repr__(self) -> str:
        fields = ", ".join(f"{name}={getattr(self, name)!r}" for name in self.__slots__)
        return f"{type(self).__name__}({fields})"


class Value(Record):
    """Immutable: also hashable by fields; copied and pickled through `__init__`."""

    __slots__ = ()

    def __hash__(self) -> int:  # type: ignore[override]  # Record's None: unhashable
        return hash(self._fields())

    def __setattr__(self, name: str, value: object) -> None:
        raise AttributeError(f"{type(self).__name__} is immutable: cannot set {name}")

    def __delattr__(self, name: str) -> None:
        raise AttributeError(f"{type(self).__name__} is immutable: cannot delete {name}")

    def __reduce__(self) -> tuple[type[Value], tuple[object, ...]]:
        return self.__class__, self._fields()
