"""Writing terms back in Prolog syntax that the reader parses to an equal term."""

from __future__ import annotations

import functools
import re

from golog.operators import STANDARD, OperatorTable
from golog.terms import CONS, NIL, String, Struct, Term, Var, deref

_LETTER_ATOM = re.compile(r"[a-z][A-Za-z0-9_]*(#[A-Za-z0-9_]+)*\Z")
_SYMBOL_ATOM = re.compile(r"[#$&*+\-./:<=>?@^~\\]+\Z")
_SOLO = {"[]", "!", "{}", ";"}
_NO_SPACE_INFIX = {"^", "**"}


def atom_text(name: str, quoted: bool = True, operand: bool = True, operators: OperatorTable | None = None) -> str:
    """An atom as it must be written to read back as the same atom (with ``operators``, the
    standard table when None)."""
    if not quoted or not operand:
        return name
    is_operator = name in (operators if operators is not None else STANDARD) or name == "|"
    if name in _SOLO and name != ";":
        return name
    if (_LETTER_ATOM.match(name) or _SYMBOL_ATOM.match(name)) and not (operand and is_operator) \
            and not name.endswith("."):
        return name
    return _quote(name)


def integer_text(n: int) -> str:
    """The decimal digits of ``n``, of any length (``str`` refuses more than 4,300 of them)."""
    if n < 0:
        return "-" + integer_text(-n)
    if n.bit_length() <= 14_000:       # at most 4,215 digits
        return str(n)
    half = int(n.bit_length() * 0.30103) // 2      # about half its digits (log10 2 = 0.30103)
    high, low = divmod(n, 10 ** half)
    return integer_text(high) + integer_text(low).zfill(half)


def _quote(name: str) -> str:
    escaped = name.replace("\\", "\\\\").replace("'", "\\'").replace("\n", "\\n").replace("\t", "\\t")
    return f"'{escaped}'"


class _Namer:
    """Gives each distinct unbound variable of one printed term a distinct name."""

    def __init__(self, names: dict[Var, str] | None = None) -> None:
        self.by_id: dict[int, str] = {}
        self.taken: set[str] = set()
        if names:
            for var, name in names.items():
                self.by_id[id(var)] = name
                self.taken.add(name)

    def name(self, var: Var, singleton: bool) -> str:
        known = self.by_id.get(id(var))
        if known is not None:
            return known
        base = var.name or f"_G{var.id}"
        if base == "_" or (singleton and base.startswith("_")):
            base = "_" if singleton else f"_G{var.id}"
            if base == "_":
                return "_"
        name, suffix = base, 1
        while name in self.taken:
            suffix += 1
            name = f"{base}_{suffix}"
        self.taken.add(name)
        self.by_id[id(var)] = name
        return name


def _count_vars(term: Term, counts: dict[int, int]) -> None:
    stack = [term]
    while stack:
        t = deref(stack.pop())
        if isinstance(t, Var):
            counts[id(t)] = counts.get(id(t), 0) + 1
        elif isinstance(t, Struct):
            stack.extend(t.args)


class Writer:
    """Formats terms; ``quoted`` writes atoms and strings so that they read back unchanged, with
    the operators of ``operators`` (the standard table when None)."""

    def __init__(self, quoted: bool = True, names: dict[Var, str] | None = None,
                 operators: OperatorTable | None = None) -> None:
        self.quoted = quoted
        self.operators = operators if operators is not None else STANDARD
        self.namer = _Namer(names)
        self.counts: dict[int, int] = {}

    def text(self, term: Term, priority: int = 1200) -> str:
        """``term`` as text; its variables are counted first, so singletons print as ``_``."""
        self.prepare(term)
        return self._write(term, priority)

    def prepare(self, term: Term) -> None:
        _count_vars(term, self.counts)

    def write(self, term: Term, priority: int = 1200) -> str:
        """A part of a term already passed to :meth:`prepare`."""
        return self._write(term, priority)

    def _write(self, term: Term, priority: int) -> str:
        term = deref(term)
        if isinstance(term, Var):
            return self.namer.name(term, self.counts.get(id(term), 0) <= 1)
        if isinstance(term, str):
            return atom_text(term, self.quoted, operators=self.operators)
        if isinstance(term, bool):
            raise TypeError("booleans are not Prolog terms")
        if isinstance(term, int):
            return integer_text(term)
        if isinstance(term, float):
            return repr(term) if term == term and term not in (float("inf"), float("-inf")) else \
                ("inf" if term > 0 else "nan" if term != term else "-inf")
        if isinstance(term, String):
            if not self.quoted:
                return term.value
            escaped = term.value.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n")
            return f'"{escaped}"'
        if isinstance(term, Struct):
            return self._write_struct(term, priority)
        raise TypeError(f"not a Prolog term: {term!r}")

    def _write_struct(self, term: Struct, priority: int) -> str:
        name, args = term.name, term.args
        if name == CONS and len(args) == 2:
            return self._write_list(term)
        if name == "{}" and len(args) == 1:
            return "{" + self._write(args[0], 1200) + "}"
        if len(args) == 2 and (op := self.operators.infix(name)) and _operator_name(name):
            op_priority, kind = op
            left_max = op_priority if kind == "yfx" else op_priority - 1
            right_max = op_priority if kind == "xfy" else op_priority - 1
            left = self._write(args[0], left_max)
            right = self._write(args[1], right_max)
            symbol = atom_text(name, self.quoted, operand=False)
            if name == ",":
                text = f"{left}, {right}"
            elif name in _NO_SPACE_INFIX:
                text = f"{left}{symbol}{right}"
            else:
                text = f"{left} {symbol} {right}"
            return f"({text})" if op_priority > priority else text
        if len(args) == 1 and (op := self.operators.prefix(name)) and not _is_number(deref(args[0])) \
                and _operator_name(name):
            op_priority, kind = op
            operand_max = op_priority if kind == "fy" else op_priority - 1
            operand = self._write(args[0], operand_max)
            symbol = atom_text(name, self.quoted, operand=False)
            # `- 2**3`: written against the minus, the digit would make a negative number, (-2)**3
            joiner = " " if (symbol[-1].isalpha() or not operand[:1].isalnum() or name == "\\+"
                             or name == "-" and operand[:1].isdigit()) else ""
            if operand.startswith("("):
                joiner = " "
            text = f"{symbol}{joiner}{operand}"
            return f"({text})" if op_priority > priority else text
        if len(args) == 1 and (op := self.operators.postfix(name)) and _operator_name(name):
            op_priority, kind = op
            operand = self._write(args[0], op_priority if kind == "yf" else op_priority - 1)
            text = f"{operand} {atom_text(name, self.quoted, operand=False)}"
            return f"({text})" if op_priority > priority else text
        functor = name if not self.quoted or _LETTER_ATOM.match(name) else _quote(name)
        return functor + "(" + ", ".join(self._write(a, 999) for a in args) + ")"

    def _write_list(self, term: Struct) -> str:
        items = []
        while True:
            items.append(self._write(term.args[0], 999))
            tail = deref(term.args[1])
            if isinstance(tail, Struct) and tail.name == CONS and len(tail.args) == 2:
                term = tail
                continue
            break
        if tail == NIL:
            return "[" + ", ".join(items) + "]"
        return "[" + ", ".join(items) + "|" + self._write(tail, 999) + "]"


@functools.lru_cache(maxsize=4096)
def _operator_name(name: str) -> bool:
    """True when the reader takes ``name`` as an operator: a name or a symbol atom written
    unquoted, or the comma, bar or semicolon (an operator declared with another name, as
    ``op(700, xfx, 'my op')``, is written in canonical form)."""
    return bool(_LETTER_ATOM.match(name) or _SYMBOL_ATOM.match(name)) or name in (",", "|", ";")


def _is_number(term: Term) -> bool:
    return isinstance(term, (int, float)) and not isinstance(term, bool)


def term_to_text(term: Term, quoted: bool = True, names: dict[Var, str] | None = None, priority: int = 1200,
                 operators: OperatorTable | None = None) -> str:
    """``term`` in Prolog syntax; ``names`` maps variables to the names to print them with;
    ``operators`` is the table to write operators with (the standard one when None)."""
    return Writer(quoted, names, operators).text(term, priority)
