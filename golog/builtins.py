"""Built-in predicates of the solver (type tests, arithmetic, term construction, lists,
all-solutions, the database, output). List utilities written in Prolog are in library.pl."""

from __future__ import annotations

import functools
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import TYPE_CHECKING, NamedTuple

from golog.arithmetic import compare_numbers, evaluate
from golog.errors import (
    PrologError,
    domain_error,
    evaluation_error,
    instantiation_error,
    permission_error,
    representation_error,
    resource_error,
    syntax_error,
    type_error,
)
from golog.terms import (
    CONS,
    NIL,
    String,
    Struct,
    Term,
    Var,
    deref,
    is_ground,
    list_items,
    make_list,
    rename,
    resolve,
    same_term,
    term_variables,
)
from golog.writer import term_to_text

if TYPE_CHECKING:
    from golog.engine import Engine, Procedure

# standard order of terms


def _order_class(term: Term) -> int:
    if isinstance(term, Var):
        return 0
    if isinstance(term, (int, float)):
        return 1
    if isinstance(term, str):
        return 3
    if isinstance(term, String):
        return 4
    return 5


def compare_terms(a: Term, b: Term) -> int:
    """-1, 0 or 1 by the standard order of terms."""
    stack = [(a, b)]
    while stack:
        x, y = stack.pop()
        x, y = deref(x), deref(y)
        if x is y:
            continue
        cx, cy = _order_class(x), _order_class(y)
        if cx != cy:
            return -1 if cx < cy else 1
        # x and y are of one class: the checks of both only tell the type checker so
        if isinstance(x, Var) and isinstance(y, Var):
            return -1 if x.id < y.id else 1
        if isinstance(x, (int, float)) and isinstance(y, (int, float)):
            if x != y:
                return -1 if x < y else 1
            if type(x) is not type(y):
                return -1 if isinstance(x, float) else 1
            continue
        if isinstance(x, str) and isinstance(y, str):
            if x != y:
                return -1 if x < y else 1
            continue
        if isinstance(x, String) and isinstance(y, String):
            if x.value != y.value:
                return -1 if x.value < y.value else 1
            continue
        if not (isinstance(x, Struct) and isinstance(y, Struct)):   # the last class: compounds
            raise TypeError(f"not Prolog terms: {x!r}, {y!r}")
        if len(x.args) != len(y.args):
            return -1 if len(x.args) < len(y.args) else 1
        if x.name != y.name:
            return -1 if x.name < y.name else 1
        stack.extend(reversed(list(zip(x.args, y.args))))
    return 0


sort_key = functools.cmp_to_key(compare_terms)


def _text_of(term: Term, what: str = "atom") -> str:
    term = deref(term)
    if isinstance(term, Var):
        raise instantiation_error()
    if isinstance(term, str):
        return term
    if isinstance(term, String):
        return term.value
    if isinstance(term, (int, float)) and not isinstance(term, bool):
        return term_to_text(term)
    raise type_error(what, term)


#: The most list cells, arguments or characters that one call of a built-in makes: more is a
#: resource error, not minutes of work and gigabytes (SWI-Prolog's 1 GB stack stops near there).
BUILD_LIMIT = 10_000_000


def _buildable(count: int) -> int:
    """``count``, when a built-in may make that many cells or characters."""
    if count > BUILD_LIMIT:
        raise resource_error("memory")
    return count


def _list_parts(term: Term) -> tuple[list[Term], Term]:
    """The elements of a list or a partial list and its tail, ``[]`` or a variable (dereferenced);
    a type error for anything else."""
    items: list[Term] = []
    tail = deref(term)
    while isinstance(tail, Struct) and tail.name == CONS and len(tail.args) == 2:
        items.append(tail.args[0])
        tail = deref(tail.args[1])
    if not isinstance(tail, Var) and tail != NIL:
        raise type_error("list", term)
    return items, tail


def _proper_list(term: Term) -> list[Term]:
    """The elements of a list; an instantiation error for a partial list."""
    items, tail = _list_parts(term)
    if isinstance(tail, Var):
        raise instantiation_error()
    return items


def _list_or_partial(term: Term) -> Term:
    """``term``, when it is a list or a partial list (an argument that receives a list)."""
    _list_parts(term)
    return term


def _callable(term: Term) -> str | Struct:
    term = deref(term)
    if isinstance(term, Var):
        raise instantiation_error()
    if not isinstance(term, (str, Struct)):
        raise type_error("callable", term)
    return term


def _integer(term: Term) -> int:
    term = deref(term)
    if isinstance(term, Var):
        raise instantiation_error()
    if not isinstance(term, int) or isinstance(term, bool):
        raise type_error("integer", term)
    return term


def _nonnegative(term: Term) -> int:
    """An integer that counts something (an arity, a length)."""
    count = _integer(term)
    if count < 0:
        raise domain_error("not_less_than_zero", count)
    return count


def _optional_count(term: Term) -> int | None:
    """None for a variable, else what ``_nonnegative`` checks."""
    return None if isinstance(deref(term), Var) else _nonnegative(term)


def _optional_integer(term: Term) -> int | None:
    return None if isinstance(deref(term), Var) else _integer(term)


def _number(term: Term) -> int | float:
    term = deref(term)
    if isinstance(term, Var):
        raise instantiation_error()
    if not isinstance(term, (int, float)) or isinstance(term, bool):
        raise type_error("number", term)
    return term


def _code_char(code: Term) -> str:
    """The character of a character code."""
    value = _integer(code)
    if not 0 <= value <= 0x10FFFF or 0xD800 <= value <= 0xDFFF:    # a surrogate: no UTF-8 text holds one
        raise representation_error("character_code")
    return chr(value)


def _char(term: Term) -> str:
    """A one-character atom."""
    term = deref(term)
    if isinstance(term, Var):
        raise instantiation_error()
    if not (isinstance(term, str) and len(term) == 1):
        raise type_error("character", term)
    return term


def _integer_value(expression: Term) -> int:
    """The value of an arithmetic expression that must be an integer (``tab/1``, ``~d``)."""
    value = evaluate(expression)
    if not isinstance(value, int):
        raise type_error("integer", value)
    return value


def _parse_number(text: str) -> int | float | None:
    from golog.reader import GologSyntaxError, read_term

    try:
        value = read_term(text)
    except GologSyntaxError:
        return None
    return value if isinstance(value, (int, float)) else None


def install(engine: Engine) -> None:
    from golog.engine import install_controls

    install_controls(engine)
    d = engine.define

    # control and type tests
    d("true", 0, lambda e: True)
    d("otherwise", 0, lambda e: True)
    d("fail", 0, lambda e: False)
    d("false", 0, lambda e: False)
    d("repeat", 0, _repeat, deterministic=False)
    d("var", 1, lambda e, x: isinstance(deref(x), Var))
    d("nonvar", 1, lambda e, x: not isinstance(deref(x), Var))
    d("atom", 1, lambda e, x: isinstance(deref(x), str))
    d("number", 1, lambda e, x: isinstance(deref(x), (int, float)))
    d("integer", 1, lambda e, x: isinstance(deref(x), int))
    d("float", 1, lambda e, x: isinstance(deref(x), float))
    d("atomic", 1, lambda e, x: isinstance(deref(x), (str, int, float, String)))
    d("compound", 1, lambda e, x: isinstance(deref(x), Struct))
    d("callable", 1, lambda e, x: isinstance(deref(x), (str, Struct)))
    d("is_list", 1, lambda e, x: list_items(x) is not None)
    d("string", 1, lambda e, x: isinstance(deref(x), String))
    d("ground", 1, lambda e, x: is_ground(x))

    # unification and comparison
    d("=", 2, lambda e, a, b: e.unify(a, b))
    d("\\=", 2, lambda e, a, b: not _unifiable(e, a, b))
    d("unify_with_occurs_check", 2, _unify_occurs)
    d("==", 2, lambda e, a, b: same_term(a, b))
    d("\\==", 2, lambda e, a, b: not same_term(a, b))
    d("@<", 2, lambda e, a, b: compare_terms(a, b) < 0)
    d("@>", 2, lambda e, a, b: compare_terms(a, b) > 0)
    d("@=<", 2, lambda e, a, b: compare_terms(a, b) <= 0)
    d("@>=", 2, lambda e, a, b: compare_terms(a, b) >= 0)
    d("compare", 3, _compare)

    # arithmetic
    d("is", 2, lambda e, x, expr: e.unify(x, evaluate(expr)))
    for op in ("<", ">", "=<", ">=", "=:=", "=\\="):
        d(op, 2, functools.partial(lambda op, e, a, b: compare_numbers(op, a, b), op))
    d("succ", 2, _succ)
    d("plus", 3, _plus)
    d("between", 3, _between, deterministic=False)

    # terms
    d("functor", 3, _functor)
    d("arg", 3, _arg, deterministic=False)
    d("=..", 2, _univ)
    d("copy_term", 2, lambda e, a, b: e.unify(b, rename(resolve(a))))
    d("term_variables", 2, lambda e, t, vs: e.unify(vs, make_list(term_variables(t))))

    # atoms and strings
    d("atom_codes", 2, lambda e, a, items: _text_convert(e, a, items, _ATOM_CODES))
    d("atom_chars", 2, lambda e, a, items: _text_convert(e, a, items, _ATOM_CHARS))
    d("char_code", 2, _char_code)
    d("atom_length", 2, lambda e, a, n: _text_length(e, a, n, "atom"))
    d("string_length", 2, lambda e, a, n: _text_length(e, a, n, "string"))
    d("atom_concat", 3, _atom_concat, deterministic=False)
    d("atom_number", 2, _atom_number)
    d("number_codes", 2, lambda e, n, items: _text_convert(e, n, items, _NUMBER_CODES))
    d("number_chars", 2, lambda e, n, items: _text_convert(e, n, items, _NUMBER_CHARS))
    d("atom_string", 2, _atom_string)
    d("string_concat", 3, lambda e, a, b, c: e.unify(c, String(_text_of(a) + _text_of(b))))
    d("term_to_atom", 2, _term_to_atom)
    d("upcase_atom", 2, lambda e, a, b: e.unify(b, _text_of(a).upper()))
    d("downcase_atom", 2, lambda e, a, b: e.unify(b, _text_of(a).lower()))
    d("atomic_list_concat", 2, lambda e, items, a: e.unify(a, "".join(_text_of(x) for x in _proper_list(items))))
    d("atomic_list_concat", 3, _atomic_list_concat)

    # lists
    d("length", 2, _length, deterministic=False)
    d("msort", 2, lambda e, items, s: _sort(e, items, s, unique=False))
    d("sort", 2, lambda e, items, s: _sort(e, items, s, unique=True))
    d("predsort", 3, _predsort)
    d("keysort", 2, _keysort)

    # all solutions
    d("findall", 3, lambda e, t, g, items: e.unify(_list_or_partial(items), make_list(_findall(e, t, g))))
    d("findall", 4, lambda e, t, g, items, tail: e.unify(items, make_list(_findall(e, t, g), tail)))
    d("forall", 2, _forall)
    d("all", 3, _all)
    d("aggregate_all", 3, _aggregate_all)
    d("bagof", 3, lambda e, t, g, items: _bagof(e, t, g, items, False), deterministic=False)
    d("setof", 3, lambda e, t, g, items: _bagof(e, t, g, items, True), deterministic=False)

    # database
    d("assert", 1, lambda e, c: _assert(e, c, True))
    d("assertz", 1, lambda e, c: _assert(e, c, True))
    d("asserta", 1, lambda e, c: _assert(e, c, False))
    d("retract", 1, _retract, deterministic=False)
    d("retractall", 1, _retractall)
    d("clause", 2, _clause, deterministic=False)
    d("dynamic", 1, _dynamic)
    d("discontiguous", 1, lambda e, spec: True)
    d("abolish", 1, _abolish)
    d("current_predicate", 1, _current_predicate, deterministic=False)

    # operators and flags
    d("op", 3, _op)
    d("current_op", 3, _current_op, deterministic=False)
    d("set_prolog_flag", 2, _set_prolog_flag)
    d("current_prolog_flag", 2, _current_prolog_flag, deterministic=False)

    # output
    d("write", 1, lambda e, t: _out(e, term_to_text(t, quoted=False, operators=e.operators)))
    d("print", 1, lambda e, t: _out(e, term_to_text(t, quoted=True, operators=e.operators)))
    d("writeq", 1, lambda e, t: _out(e, term_to_text(t, quoted=True, operators=e.operators)))
    d("write_canonical", 1, lambda e, t: _out(e, term_to_text(t, quoted=True, operators=e.operators)))
    d("writeln", 1, lambda e, t: _out(e, term_to_text(t, quoted=False, operators=e.operators) + "\n"))
    d("nl", 0, lambda e: _out(e, "\n"))
    d("tab", 1, lambda e, n: _out(e, " " * _buildable(_integer_value(n))))
    d("format", 1, lambda e, f: _out(e, _format(e, _text_of(f), [])))
    d("format", 2, lambda e, f, a: _out(e, _format(e, _text_of(f), _format_args(a))))
    d("format", 3, _format_to)

    for clause in _library():
        engine.add_clause(clause, fresh=True)      # read once, shared by every engine, never bound
    engine.library = frozenset(_library_keys())


@functools.lru_cache(maxsize=1)
def _library() -> tuple:
    """The clauses of library.pl, read once per process."""
    from golog.reader import Clause, parse

    text = Path(__file__).with_name("library.pl").read_text()
    return tuple(Struct(":-", (item.head, item.body)) for item in parse(text, "golog/library.pl")
                 if isinstance(item, Clause))   # it holds only clauses


def _repeat(engine: Engine) -> Iterator[bool]:
    """``repeat/0``: succeeds again each time it is backtracked into."""
    while True:
        yield True


@functools.lru_cache(maxsize=1)
def _library_keys() -> frozenset[tuple[str, int]]:
    """The name and arity of each predicate of library.pl."""
    return frozenset(_key(_clause_parts(clause)[0]) for clause in _library())


def _unifiable(engine: Engine, a: Term, b: Term) -> bool:
    from golog.terms import bind_unify, undo

    mark = len(engine.trail)
    try:
        return bind_unify(a, b, engine.trail, engine.occurs)
    finally:
        undo(engine.trail, mark)


def _unify_occurs(engine: Engine, a: Term, b: Term) -> bool:
    from golog.terms import bind_unify, undo

    mark = len(engine.trail)
    if bind_unify(a, b, engine.trail, occurs_check=True):
        return True
    undo(engine.trail, mark)
    return False


def _compare(engine: Engine, order: Term, a: Term, b: Term) -> bool:
    given = deref(order)
    if not isinstance(given, Var):
        if not isinstance(given, str):
            raise type_error("atom", given)
        if given not in _ORDERS:
            raise domain_error("order", given)
    return engine.unify(order, "<=>"[compare_terms(a, b) + 1])


def _succ(engine: Engine, a: Term, b: Term) -> bool:
    n, m = _optional_integer(a), _optional_integer(b)
    for value in (n, m):
        if value is not None and value < 0:
            raise type_error("not_less_than_zero", value)     # SWI-Prolog's error term
    if n is not None:
        return engine.unify(b, n + 1)
    if m is None:
        raise instantiation_error()
    return m > 0 and engine.unify(a, m - 1)


def _plus(engine: Engine, a: Term, b: Term, c: Term) -> bool:
    x, y, z = _optional_integer(a), _optional_integer(b), _optional_integer(c)
    if x is not None and y is not None:
        return engine.unify(c, x + y)
    if x is not None and z is not None:
        return engine.unify(b, z - x)
    if y is not None and z is not None:
        return engine.unify(a, z - y)
    raise instantiation_error()


def _between(engine: Engine, low: Term, high: Term, x: Term) -> Iterator[bool]:
    low = _integer(low)
    high = deref(high)
    limit = None if high in ("inf", "infinite") else _integer(high)
    x = deref(x)
    if isinstance(x, int):
        if low <= x and (limit is None or x <= limit):
            yield True
        return
    if not isinstance(x, Var):
        raise type_error("integer", x)
    value = low
    while limit is None or value <= limit:
        mark = len(engine.trail)
        if engine.unify(x, value):
            yield True
            engine.undo(mark)
        value += 1


def _functor(engine: Engine, term: Term, name: Term, arity: Term) -> bool:
    term = deref(term)
    if isinstance(term, Struct):
        return engine.unify(name, term.name) and engine.unify(arity, len(term.args))
    if not isinstance(term, Var):
        return engine.unify(name, term) and engine.unify(arity, 0)
    name = deref(name)
    if isinstance(name, Var):
        raise instantiation_error()
    if isinstance(name, Struct):
        raise type_error("atomic", name)
    count = _nonnegative(arity)
    if count == 0:
        return engine.unify(term, name)
    if not isinstance(name, str):
        raise type_error("atom", name)
    return engine.unify(term, Struct(name, tuple(Var() for _ in range(_buildable(count)))))


def _arg(engine: Engine, n: Term, term: Term, value: Term) -> Iterator[bool]:
    term = deref(term)
    if isinstance(term, Var):
        raise instantiation_error()
    if not isinstance(term, Struct):
        raise type_error("compound", term)
    if not isinstance(deref(n), Var):
        index = _integer(n)
        if index < 0:
            raise domain_error("not_less_than_zero", index)     # as SWI-Prolog; 0 and too large fail
        if 1 <= index <= len(term.args) and engine.unify(value, term.args[index - 1]):
            yield True
        return
    for i, arg in enumerate(term.args, start=1):
        mark = len(engine.trail)
        if engine.unify(n, i) and engine.unify(value, arg):
            yield True
        engine.undo(mark)


def _univ(engine: Engine, term: Term, parts: Term) -> bool:
    term = deref(term)
    if isinstance(term, Struct):
        return engine.unify(_list_or_partial(parts), make_list([term.name, *term.args]))
    if not isinstance(term, Var):
        return engine.unify(_list_or_partial(parts), make_list([term]))
    items = _proper_list(parts)
    if not items:
        raise domain_error("non_empty_list", NIL)
    head = deref(items[0])
    if isinstance(head, Var):
        raise instantiation_error()
    if len(items) == 1:
        if isinstance(head, Struct):
            raise type_error("atomic", head)
        return engine.unify(term, head)
    if not isinstance(head, str):
        raise type_error("atom", head)
    return engine.unify(term, Struct(head, tuple(items[1:])))


class _TextForm(NamedTuple):
    """How ``atom_codes/2``, ``atom_chars/2``, ``number_codes/2`` or ``number_chars/2`` relates a
    value to a list."""

    #: The value, checked, as the term its text parses to, and its text.
    of: Callable[[Term], tuple[Term, str]]
    #: The list of a text.
    items: Callable[[str], list[Term]]
    #: The text of one element of the list, checked.
    item_text: Callable[[Term], str]
    #: The value a text denotes.
    parse: Callable[[str], Term]


def _atom_form(value: Term) -> tuple[Term, str]:
    text = _text_of(value)
    return text, text


def _number_form(value: Term) -> tuple[Term, str]:
    number = _number(value)
    return number, term_to_text(number)


def _number_of_text(text: str) -> int | float:
    value = _parse_number(text)
    if value is None:
        raise syntax_error("illegal_number")
    return value


def _codes(text: str) -> list[Term]:
    return [ord(c) for c in text]


_ATOM_CODES = _TextForm(_atom_form, _codes, _code_char, str)
_ATOM_CHARS = _TextForm(_atom_form, list, _char, str)
_NUMBER_CODES = _TextForm(_number_form, _codes, _code_char, _number_of_text)
_NUMBER_CHARS = _TextForm(_number_form, list, _char, _number_of_text)


def _given_text(listed: Term, item_text: Callable[[Term], str]) -> str | None:
    """The text of a list of codes or characters, or of a string; None when the list is
    partial or holds a variable."""
    listed = deref(listed)
    if isinstance(listed, String):
        return listed.value
    items, tail = _list_parts(listed)
    if isinstance(tail, Var) or any(isinstance(deref(item), Var) for item in items):
        return None
    return "".join(item_text(item) for item in items)


def _text_convert(engine: Engine, value: Term, listed: Term, form: _TextForm) -> bool:
    """A value and the list of its text: a complete list is parsed (and checked), else the
    value's text is listed."""
    known = None if isinstance(deref(value), Var) else form.of(value)
    given = _given_text(listed, form.item_text)
    if given is not None:
        return engine.unify(value if known is None else known[0], form.parse(given))
    if known is None:
        raise instantiation_error()
    return engine.unify(listed, make_list(form.items(known[1])))


def _char_code(engine: Engine, char: Term, code: Term) -> bool:
    if isinstance(deref(char), Var):
        return engine.unify(char, _code_char(code))
    text = _char(char)
    if isinstance(deref(code), Var):
        return engine.unify(code, ord(text))
    return _code_char(code) == text


def _text_length(engine: Engine, text: Term, length: Term, what: str) -> bool:
    count = len(_text_of(text, what))
    _optional_count(length)      # a length given must be an integer, and not negative
    return engine.unify(length, count)


def _atom_concat(engine: Engine, a: Term, b: Term, c: Term) -> Iterator[bool]:
    known = [_text_of(part) for part in (a, b) if not isinstance(deref(part), Var)]
    if len(known) == 2:
        if engine.unify(c, known[0] + known[1]):
            yield True
        return
    whole = _text_of(c)
    for i in range(len(whole) + 1):
        mark = len(engine.trail)
        if engine.unify(a, whole[:i]) and engine.unify(b, whole[i:]):
            yield True
        engine.undo(mark)


def _atom_number(engine: Engine, atom: Term, number: Term) -> bool:
    if isinstance(deref(atom), Var):
        return engine.unify(atom, term_to_text(_number(number)))
    value = _parse_number(_text_of(atom))
    return value is not None and engine.unify(number, value)


def _atom_string(engine: Engine, atom: Term, string: Term) -> bool:
    atom = deref(atom)
    if not isinstance(atom, Var):
        return engine.unify(string, String(_text_of(atom)))
    return engine.unify(atom, _text_of(string, "string"))


def _term_to_atom(engine: Engine, term: Term, atom: Term) -> bool:
    term = deref(term)
    if not isinstance(term, Var):
        return engine.unify(atom, term_to_text(term, operators=engine.operators))
    from golog.reader import GologSyntaxError, Reader

    try:
        return engine.unify(term, Reader(engine.operators, engine.flags).read_term(_text_of(atom)))
    except GologSyntaxError as error:
        raise syntax_error(error.message) from None


def _atomic_list_concat(engine: Engine, items: Term, separator: Term, atom: Term) -> bool:
    separator = _text_of(separator)
    listed = list_items(items)
    if listed is not None and all(not isinstance(deref(x), Var) for x in listed):
        return engine.unify(atom, separator.join(_text_of(x) for x in listed))
    if not separator:
        raise domain_error("non_empty_atom", separator)
    return engine.unify(items, make_list(_text_of(atom).split(separator)))


def _length(engine: Engine, listed: Term, n: Term) -> Iterator[bool]:
    items, tail = _list_parts(listed)
    count = _optional_count(n)
    if tail == NIL:
        if engine.unify(n, len(items)):
            yield True
        return
    if count is not None:
        if count >= len(items) and engine.unify(tail, make_list([Var() for _ in range(_buildable(count - len(items)))])):
            yield True
        return
    if deref(n) is tail:        # length(L, L): no list is its own length; it fails, as in SWI-Prolog
        return
    extra = 0
    while True:
        mark = len(engine.trail)
        if engine.unify(tail, make_list([Var() for _ in range(_buildable(extra))])) and \
                engine.unify(n, len(items) + extra):
            yield True
        engine.undo(mark)
        extra += 1


def _sort(engine: Engine, listed: Term, sorted_: Term, unique: bool) -> bool:
    items = sorted(_proper_list(listed), key=sort_key)
    return engine.unify(_list_or_partial(sorted_), make_list(_dedup(items) if unique else items))


def _dedup(items: list[Term]) -> list[Term]:
    result: list[Term] = []
    for item in items:
        if not result or compare_terms(result[-1], item) != 0:
            result.append(item)
    return result


_ORDERS: dict[Term, int] = {"<": -1, "=": 0, ">": 1}


class _Unordered(Exception):
    """The predicate of ``predsort/3`` failed or gave no order: ``predsort/3`` fails."""


def _predsort(engine: Engine, pred: Term, listed: Term, sorted_: Term) -> bool:
    def order(a: Term, b: Term) -> int:
        o = Var()
        for _ in engine.sub_solutions(Struct("call", (pred, o, a, b))):
            value = deref(o)
            if isinstance(value, str) and value in _ORDERS:
                return _ORDERS[value]
            break
        raise _Unordered

    try:
        items = sorted(_proper_list(listed), key=functools.cmp_to_key(order))
        result: list[Term] = []
        for item in items:
            if not result or order(result[-1], item) != 0:
                result.append(item)
    except _Unordered:
        return False
    return engine.unify(_list_or_partial(sorted_), make_list(result))


def _keysort(engine: Engine, listed: Term, sorted_: Term) -> bool:
    pairs = []
    for item in _proper_list(listed):
        item = deref(item)
        if isinstance(item, Var):
            raise instantiation_error()
        if not (isinstance(item, Struct) and item.name == "-" and len(item.args) == 2):
            raise type_error("pair", item)
        pairs.append(item)
    pairs.sort(key=lambda p: sort_key(p.args[0]))
    return engine.unify(_list_or_partial(sorted_), make_list(pairs))


def _findall(engine: Engine, template: Term, goal: Term) -> list[Term]:
    goal = _callable(goal)
    return [rename(resolve(template)) for _ in engine.sub_solutions(goal)]


def _forall(engine: Engine, condition: Term, action: Term) -> bool:
    _callable(action)
    for _ in engine.sub_solutions(condition):
        if not _succeeds(engine, action):
            return False
    return True


def _succeeds(engine: Engine, goal: Term) -> bool:
    for _ in engine.sub_solutions(goal):
        return True
    return False


def _conjunction_of(goals: Term) -> Term:
    """A list of goals as their conjunction (seed 001 writes conditions as lists)."""
    items = list_items(goals)
    if items is None:
        return goals
    result: Term = "true"
    for goal in reversed(items):
        result = goal if result == "true" else Struct(",", (goal, result))
    return result


def universal_goal(goal: Term) -> Term:
    """The goal that ``all/3`` proves for one element: an implication ``[Conds] -> [Concls]``
    holds when every solution of the conditions satisfies the conclusions."""
    goal = deref(goal)
    if isinstance(goal, Struct) and goal.name == "->" and len(goal.args) == 2:
        condition, conclusion = (_conjunction_of(g) for g in goal.args)
        return Struct("forall", (condition, conclusion))
    return _conjunction_of(goal)


def _all(engine: Engine, variable: Term, listed: Term, goal: Term) -> bool:
    """``all(X, List, Goal)``: Goal holds for every element X of List (seed 001, Figure 6)."""
    checked = universal_goal(goal)
    for item in _proper_list(listed):
        instance = rename(resolve(Struct("-", (variable, checked))))
        if not engine.unify(instance.args[0], item):
            return False
        ok = _succeeds(engine, instance.args[1])
        if not ok:
            return False
    return True


def _aggregate_all(engine: Engine, spec: Term, goal: Term, result: Term) -> bool:
    spec = deref(spec)
    if isinstance(spec, Var):
        raise instantiation_error()
    if spec == "count":
        return engine.unify(result, sum(1 for _ in engine.sub_solutions(goal)))
    if not isinstance(spec, Struct) or len(spec.args) != 1:
        raise domain_error("aggregate_spec", spec)
    values = _findall(engine, spec.args[0], goal)
    if spec.name == "count":
        return engine.unify(result, len(values))
    if spec.name == "bag":
        return engine.unify(result, make_list(values))
    if spec.name == "set":
        return engine.unify(result, make_list(_dedup(sorted(values, key=sort_key))))
    numbers = [evaluate(v) for v in values]
    if spec.name == "sum":
        total: int | float = 0
        for number in numbers:     # added as is/2 adds: an int too large for a float is an evaluation error
            total = evaluate(Struct("+", (total, number)))
        return engine.unify(result, total)
    if spec.name == "max":
        return bool(numbers) and engine.unify(result, max(numbers))
    if spec.name == "min":
        return bool(numbers) and engine.unify(result, min(numbers))
    raise domain_error("aggregate_spec", spec)


def _bagof(engine: Engine, template: Term, goal: Term, result: Term, as_set: bool) -> Iterator[bool]:
    goal = deref(goal)
    existential = {id(v) for v in term_variables(template)}
    while isinstance(goal, Struct) and goal.name == "^" and len(goal.args) == 2:
        existential |= {id(v) for v in term_variables(goal.args[0])}
        goal = deref(goal.args[1])
    witness_vars = [v for v in term_variables(goal) if id(v) not in existential]
    witness = make_list(witness_vars)
    pair_template = Struct("-", (witness, template))
    _callable(goal)
    _list_or_partial(result)
    pairs = [rename(resolve(pair_template)) for _ in engine.sub_solutions(goal)]   # _findall's, as compounds
    if not pairs:
        return
    # A group: the witnesses of its solutions, variants of each other, and the instances.
    groups: list[tuple[list[Term], list[Term]]] = []
    for pair in pairs:
        key, value = pair.args
        for keys, values in groups:
            if _variant_key(keys[0], key):
                keys.append(key)
                values.append(value)
                break
        else:
            groups.append(([key], [value]))
    if witness_vars:
        groups.sort(key=lambda g: sort_key(g[0][0]))
    for keys, values in groups:
        mark = len(engine.trail)
        # the witness unified with every solution's, as ISO says: bagof(X, (X = Y ; X = Z), L) gives [Y, Z]
        if all(engine.unify(witness, key) for key in keys):
            instances = _dedup(sorted(values, key=sort_key)) if as_set else values
            if engine.unify(result, make_list(instances)):
                yield True
        engine.undo(mark)


def _variant_key(a: Term, b: Term) -> bool:
    from golog.terms import variant

    return variant(a, b)


def _clause_parts(clause: Term) -> tuple[Term, Term]:
    clause = deref(clause)
    if isinstance(clause, Struct) and clause.name == ":-" and len(clause.args) == 2:
        return deref(clause.args[0]), clause.args[1]
    return clause, "true"


def _key(head: Term) -> tuple[str, int]:
    """The name and arity of the procedure of a clause head."""
    head = _callable(head)
    return (head, 0) if isinstance(head, str) else (head.name, len(head.args))


#: What ISO calls a built-in's procedure when its clauses are to be modified or read.
_PROTECTED = {"modify": "static_procedure", "access": "private_procedure"}


def _unprotected(proc: Procedure, action: str = "modify") -> Procedure:
    """``proc``, when ``action`` may touch its clauses (it is not a built-in or control construct)."""
    from golog.engine import USER

    if proc.kind != USER:
        raise permission_error(action, _PROTECTED[action], proc.indicator)
    return proc


def _assert(engine: Engine, clause: Term, at_end: bool) -> bool:
    head, _ = _clause_parts(clause)
    proc = _unprotected(engine.procedure(*_key(head)))
    engine.add_clause(clause, at_end)
    proc.dynamic = True
    return True


def _retract(engine: Engine, clause: Term) -> Iterator[bool]:
    head, body = _clause_parts(clause)
    proc = engine.procedures.get(_key(head))
    if proc is None:
        return
    for entry in list(_unprotected(proc).clauses):
        stored = rename(Struct(":-", (entry.head, entry.body)))
        if engine.unify(Struct(":-", (head, body)), stored):
            engine.remove_clause(proc, entry)
            yield True
            return


def _retractall(engine: Engine, head: Term) -> bool:
    proc = _unprotected(engine.procedure(*_key(head)))
    proc.dynamic = True
    from golog.terms import bind_unify, undo

    keep = []
    for entry in proc.clauses:
        mark = len(engine.trail)
        if not bind_unify(head, rename(entry.head), engine.trail, engine.occurs):
            keep.append(entry)
        undo(engine.trail, mark)
    proc.clauses = keep
    proc.changed()
    return True


def _clause(engine: Engine, head: Term, body: Term) -> Iterator[bool]:
    key = _key(head)
    if not isinstance(deref(body), Var):
        _callable(body)
    proc = engine.procedures.get(key)
    if proc is None:
        return
    for entry in list(_unprotected(proc, "access").clauses):
        stored = rename(Struct("-", (entry.head, entry.body)))
        mark = len(engine.trail)
        if engine.unify(head, stored.args[0]) and engine.unify(body, stored.args[1]):
            yield True
        engine.undo(mark)


def _indicators(spec: Term) -> list[tuple[str, int]]:
    """The predicate indicators ``Name/Arity`` of one, a list or a conjunction of them."""
    found = []
    stack = [spec]
    while stack:
        spec = deref(stack.pop())
        if isinstance(spec, Var):
            raise instantiation_error()
        if isinstance(spec, Struct) and spec.name == "," and len(spec.args) == 2:
            stack.extend(reversed(spec.args))
        elif isinstance(spec, Struct) and spec.name == CONS and len(spec.args) == 2:
            stack.extend(reversed(_proper_list(spec)))
        elif isinstance(spec, Struct) and spec.name == "/" and len(spec.args) == 2:
            name, arity = deref(spec.args[0]), deref(spec.args[1])
            if isinstance(name, Var) or isinstance(arity, Var):
                raise instantiation_error()
            if not isinstance(name, str):
                raise type_error("atom", name)
            found.append((name, _nonnegative(arity)))
        else:
            raise type_error("predicate_indicator", spec)
    return found


def _dynamic(engine: Engine, spec: Term) -> bool:
    for name, arity in _indicators(spec):
        proc = _unprotected(engine.procedure(name, arity))
        proc.dynamic = True
        engine.mark_defined(proc)
    return True


def _abolish(engine: Engine, spec: Term) -> bool:
    for key in _indicators(spec):
        proc = engine.procedures.get(key)
        if proc is not None:
            _unprotected(proc).clauses = []
            proc.dynamic = False        # gone, as ISO says: calling it is an existence error again
            proc.changed()
    return True


def _current_predicate(engine: Engine, spec: Term) -> Iterator[bool]:
    """``current_predicate/1``: the user's predicates, ``Name/Arity`` (or ``Name//Arity``, a
    grammar rule's, two arguments fewer), on backtracking: those with clauses or declared
    dynamic, not built-ins nor the library's (ISO 8.8.2). Its checks are SWI-Prolog's."""
    pattern = deref(spec)
    if isinstance(pattern, Var):
        pattern = Struct("/", (Var(), Var()))      # bound to spec with each answer
    if not isinstance(pattern, Struct) or not _indicator_pattern(pattern):
        raise type_error("predicate_indicator", pattern)
    name, arity = deref(pattern.args[0]), deref(pattern.args[1])
    if isinstance(arity, int) and arity < 0:
        raise domain_error("not_less_than_zero", arity)
    extra = 2 if pattern.name == "//" else 0
    from golog.engine import USER

    if isinstance(name, str) and isinstance(arity, int):
        candidates = [((name, arity + extra), engine.procedures.get((name, arity + extra)))]
    else:
        candidates = sorted(engine.procedures.items(), key=lambda item: item[0])
    for (pname, parity), proc in candidates:
        if proc is None or proc.kind != USER or not (proc.clauses or proc.dynamic) or parity < extra \
                or pname.startswith("$") or (pname, parity) in engine.library:
            continue
        mark = len(engine.trail)
        if engine.unify(spec, pattern) and engine.unify(name, pname) and engine.unify(arity, parity - extra):
            yield True
        engine.undo(mark)


def _op(engine: Engine, priority: Term, specifier: Term, operator: Term) -> bool:
    """``op/3``: declare (or, with priority 0, remove) operators of the engine's table, with
    ISO's checks (8.14.3.3 and Cor. 2) in ISO's order; every name is checked before any changes."""
    from golog.operators import KINDS

    if any(isinstance(deref(term), Var) for term in (priority, specifier, operator)):
        raise instantiation_error()
    value = _integer(priority)
    if not 0 <= value <= 1200:
        raise domain_error("operator_priority", value)
    type_ = deref(specifier)
    if not isinstance(type_, str):
        raise type_error("atom", type_)
    kind = KINDS.get(type_)
    if kind is None:
        raise domain_error("operator_specifier", type_)
    names = _operator_names(operator)
    table = engine.operators
    for name in names:
        if name == ",":
            raise permission_error("modify", "operator", name)
        if name == "{}" or name == "|" and (kind != "infix" or 0 < value < 1001):
            raise permission_error("create", "operator", name)
        # ISO 6.3.4.2: no name is both an infix and a postfix operator
        other = {"infix": "postfix", "postfix": "infix"}.get(kind)
        if value > 0 and other is not None and table.get(other, name) is not None:
            raise permission_error("create", "operator", name)
    for name in names:
        table.add(value, type_, name)
    return True


def _operator_names(operator: Term) -> list[str]:
    """The names of ``op/3``'s third argument: an atom or a list of atoms (``[]`` is the
    empty list, as in SWI-Prolog 7 and later)."""
    operator = deref(operator)
    if isinstance(operator, str) and operator != NIL:
        return [operator]
    if not isinstance(operator, (str, Struct)):
        raise type_error("list", operator)
    items, tail = _list_parts(operator)         # a type error for what is not a list
    if isinstance(tail, Var):
        raise instantiation_error()
    names = []
    for item in map(deref, items):
        if isinstance(item, Var):
            raise instantiation_error()
        if not isinstance(item, str):
            raise type_error("atom", item)
        names.append(item)
    return names


def _current_op(engine: Engine, priority: Term, specifier: Term, operator: Term) -> Iterator[bool]:
    """``current_op/3``: the operators of the engine's table, on backtracking; its checks are
    SWI-Prolog's (a priority must be an integer and a specifier an atom; ISO asks domain errors)."""
    from golog.operators import KINDS

    name = deref(operator)
    if not isinstance(name, (Var, str)):
        raise type_error("atom", name)
    _optional_integer(priority)
    type_ = deref(specifier)
    if not isinstance(type_, Var):
        if not isinstance(type_, str):
            raise type_error("atom", type_)
        if type_ not in KINDS:
            raise domain_error("operator_specifier", type_)
    for p, t, n in list(engine.operators.operators()):
        if isinstance(name, str) and n != name:
            continue
        mark = len(engine.trail)
        if engine.unify(operator, n) and engine.unify(priority, p) and engine.unify(specifier, t):
            yield True
        engine.undo(mark)


def _set_prolog_flag(engine: Engine, flag: Term, value: Term) -> bool:
    """``set_prolog_flag/2`` with ISO's errors (8.17.1.3); a read-only flag is a permission
    error whatever the value, as in SWI-Prolog."""
    name, value = deref(flag), deref(value)
    if isinstance(name, Var) or isinstance(value, Var):
        raise instantiation_error()
    if not isinstance(name, str):
        raise type_error("atom", name)
    engine.flags.set(name, value)
    return True


def _current_prolog_flag(engine: Engine, flag: Term, value: Term) -> Iterator[bool]:
    """``current_prolog_flag/2``: the flags and their values, on backtracking when the flag is
    unbound; an atom that names no flag fails, as in SWI-Prolog (ISO: a domain error)."""
    name = deref(flag)
    if not isinstance(name, (Var, str)):
        raise type_error("atom", name)
    for key, current in engine.flags:
        if isinstance(name, str) and key != name:
            continue
        mark = len(engine.trail)
        if engine.unify(flag, key) and engine.unify(value, current):
            yield True
        engine.undo(mark)


def _indicator_pattern(term: Term) -> bool:
    """True for ``Name/Arity`` (or ``Name//Arity``) with each part unbound or of its type."""
    if not (isinstance(term, Struct) and term.name in ("/", "//") and len(term.args) == 2):
        return False
    name, arity = deref(term.args[0]), deref(term.args[1])
    return isinstance(name, (Var, str)) and isinstance(arity, (Var, int))


def _out(engine: Engine, text: str) -> bool:
    engine.write(text)
    return True


def _format_args(args: Term) -> list[Term]:
    items = list_items(args)
    return items if items is not None else [args]


def _format(engine: Engine, fmt: str, args: list[Term]) -> str:
    """The text of ``format/2``; terms are written with the engine's operators."""
    operators = engine.operators
    out, i, args = [], 0, list(args)

    def take() -> Term:
        if not args:
            raise PrologError(Struct("error", (Struct("format", (String("not enough arguments"),)), Var())))
        return args.pop(0)

    while i < len(fmt):
        char = fmt[i]
        if char != "~":
            out.append(char)
            i += 1
            continue
        i += 1
        number = ""
        while i < len(fmt) and fmt[i].isdigit():
            number += fmt[i]
            i += 1
        directive = fmt[i] if i < len(fmt) else ""
        i += 1
        if directive == "w":
            out.append(term_to_text(take(), quoted=False, operators=operators))
        elif directive in ("q", "p"):
            out.append(term_to_text(take(), quoted=True, operators=operators))
        elif directive == "a":
            out.append(_text_of(take()))
        elif directive == "d":
            out.append(term_to_text(_integer_value(take())))
        elif directive == "f":
            out.append(f"{_float_value(take()):.{_numeric_argument(number, 6)}f}")
        elif directive == "e":
            out.append(f"{_float_value(take()):e}")
        elif directive == "s":
            text = _given_text(take(), _code_char)
            if text is None:
                raise instantiation_error()
            out.append(text)
        elif directive == "n":
            out.append("\n" * _numeric_argument(number, 1))
        elif directive == "~":
            out.append("~")
        elif directive == "t" or directive == "|" or directive == "+":
            pass  # column stops: accepted, output left unaligned (no column layout here)
        else:
            raise domain_error("format_directive", "~" + directive)
    return "".join(out)


def _numeric_argument(digits: str, default: int) -> int:
    """The numeric argument of a directive (``~3f``, ``~2n``), ``default`` when it has none."""
    if not digits:
        return default
    return _buildable(int(digits) if len(digits) <= 9 else BUILD_LIMIT + 1)   # int() refuses 4,300 digits


def _float_value(expression: Term) -> float:
    """The value of an arithmetic expression as a float (``~e``, ``~f``)."""
    value = evaluate(expression)
    try:
        return float(value)
    except OverflowError:
        raise evaluation_error("float_overflow") from None


def _format_to(engine: Engine, sink: Term, fmt: Term, args: Term) -> bool:
    sink = deref(sink)
    if isinstance(sink, Var):
        raise instantiation_error()
    text = _format(engine, _text_of(fmt), _format_args(args))
    if isinstance(sink, Struct) and len(sink.args) == 1 and sink.name in ("atom", "string", "codes"):
        values: dict[str, Term] = {"atom": text, "string": String(text), "codes": make_list([ord(c) for c in text])}
        value = values[sink.name]
        return engine.unify(sink.args[0], value)
    raise domain_error("output_sink", sink)

