"""The fixed operator table shared by the reader and the writer (a subset of ISO / SWI-Prolog)."""

from __future__ import annotations

# name -> {kind: (priority, type)}, kind in {"prefix", "infix"}
OPERATORS: dict[str, dict[str, tuple[int, str]]] = {}


def _declare(priority: int, type_: str, names: str) -> None:
    kind = "prefix" if type_ in ("fx", "fy") else "infix"
    for name in names.split():
        OPERATORS.setdefault(name, {})[kind] = (priority, type_)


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

def infix(name: str) -> tuple[int, str] | None:
    return OPERATORS.get(name, {}).get("infix")


def prefix(name: str) -> tuple[int, str] | None:
    return OPERATORS.get(name, {}).get("prefix")
