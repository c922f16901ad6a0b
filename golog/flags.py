"""The Prolog flags of an engine (ISO 7.11): ``set_prolog_flag/2`` and ``current_prolog_flag/2``.

Each engine has its own flags, as it has its own operators. The flags golog has, and what they do:

* ``bounded`` (``false``), ``max_integer`` and ``min_integer`` (SWI-Prolog's 64-bit limits;
  golog's integers, Python's, are unbounded, as SWI-Prolog's are with GMP: the two only say
  where integers stop being small), ``max_arity`` (``unbounded``) and
  ``integer_rounding_function`` (``toward_zero``, what ``//`` does): read-only;
* ``unknown`` (``error``, ``fail``, ``warning``): what calling an unknown procedure does;
* ``double_quotes`` (``codes``, ``chars``, ``atom``, ``string``): what the reader makes of
  double-quoted text;
* ``occurs_check`` (``false``, ``true``, ``error``): whether unification checks that a variable
  is not bound to a term that contains it, and fails or raises when it is.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass

from golog.errors import domain_error, permission_error
from golog.terms import Struct, Term

#: SWI-Prolog's integer limits on 64-bit machines, reported though golog's integers have none.
MAX_INTEGER = 2 ** 63 - 1
MIN_INTEGER = -(2 ** 63)


@dataclass(frozen=True)
class Flag:
    """A flag: its initial value, the values it takes (None: any integer) and whether
    ``set_prolog_flag/2`` may change it."""

    default: Term
    values: tuple[str, ...] | None
    writable: bool


FLAGS: dict[str, Flag] = {
    "bounded": Flag("false", ("true", "false"), False),
    "max_integer": Flag(MAX_INTEGER, None, False),
    "min_integer": Flag(MIN_INTEGER, None, False),
    "integer_rounding_function": Flag("toward_zero", ("down", "toward_zero"), False),
    "max_arity": Flag("unbounded", ("unbounded",), False),
    "unknown": Flag("error", ("error", "fail", "warning"), True),
    "double_quotes": Flag("string", ("codes", "chars", "atom", "string"), True),
    "occurs_check": Flag("false", ("false", "true", "error"), True),
}


class PrologFlags:
    """The values of the flags of one engine; ``on_change(name)`` is called after a flag
    changes (the engine recompiles its clauses when ``occurs_check`` does)."""

    def __init__(self) -> None:
        self.values: dict[str, Term] = {name: flag.default for name, flag in FLAGS.items()}
        self.on_change: Callable[[str], None] | None = None

    def __getitem__(self, name: str) -> Term:
        return self.values[name]

    def __iter__(self) -> Iterator[tuple[str, Term]]:
        return iter(list(self.values.items()))

    def set(self, name: str, value: Term) -> None:
        """What ``set_prolog_flag(Name, Value)`` does once both are known to be bound and the
        name an atom: ISO's domain and permission errors, else the change."""
        flag = FLAGS.get(name)
        if flag is None:
            raise domain_error("prolog_flag", name)
        if not flag.writable:
            raise permission_error("modify", "flag", name)
        if not _admissible(flag, value):
            raise domain_error("flag_value", Struct("+", (name, value)))
        self._change(name, value)

    def copy(self) -> dict[str, Term]:
        return dict(self.values)

    def restore(self, saved: dict[str, Term]) -> None:
        for name, value in saved.items():
            if self.values[name] != value:
                self._change(name, value)

    def _change(self, name: str, value: Term) -> None:
        if self.values[name] == value:
            return
        self.values[name] = value
        if self.on_change is not None:
            self.on_change(name)


def _admissible(flag: Flag, value: Term) -> bool:
    if flag.values is None:
        return isinstance(value, int) and not isinstance(value, bool)
    return isinstance(value, str) and value in flag.values
