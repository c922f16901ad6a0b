"""Evaluating arithmetic expressions for ``is/2`` and the comparisons."""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import TypeAlias

from golog.errors import evaluation_error, instantiation_error, resource_error, type_error
from golog.terms import Struct, Term, Var, deref

#: The value of an arithmetic expression.
Number: TypeAlias = int | float


def _int_div(a: Number, b: Number) -> int:
    if not isinstance(a, int) or not isinstance(b, int):
        raise type_error("integer", a if not isinstance(a, int) else b)
    if b == 0:
        raise evaluation_error("zero_divisor")
    quotient = abs(a) // abs(b)
    return quotient if (a >= 0) == (b >= 0) else -quotient


def _divide(a: Number, b: Number) -> Number:
    if b == 0:
        raise evaluation_error("zero_divisor")
    if isinstance(a, int) and isinstance(b, int) and a % b == 0:
        return a // b
    return a / b


def _mod(a: Number, b: Number) -> int:
    if not isinstance(a, int) or not isinstance(b, int):
        raise type_error("integer", a if not isinstance(a, int) else b)
    if b == 0:
        raise evaluation_error("zero_divisor")
    return a % b


def _rem(a: Number, b: Number) -> Number:
    return a - _int_div(a, b) * b


def _floor_div(a: Number, b: Number) -> int:
    if not isinstance(a, int) or not isinstance(b, int):
        raise type_error("integer", a if not isinstance(a, int) else b)
    if b == 0:
        raise evaluation_error("zero_divisor")
    return a // b


#: The most bits of an integer that ``**``, ``^`` or ``<<`` computes: a larger one would take
#: minutes and gigabytes, so it is a resource error (2 ** 2 ** 40).
MAX_INTEGER_BITS = 1 << 24


def _bits_allowed(bits: int) -> None:
    if bits > MAX_INTEGER_BITS:
        raise resource_error("memory")


def _power(a: Number, b: Number) -> Number:
    if isinstance(a, int) and isinstance(b, int) and b >= 0:
        if abs(a) > 1:
            _bits_allowed(b * (abs(a).bit_length() - 1))
        return a ** b
    result = float(a) ** b
    if isinstance(result, complex):     # (-8.0) ** 0.5
        raise evaluation_error("undefined")
    return result


def _shift_left(a: int, b: int) -> int:
    if a:
        _bits_allowed(a.bit_length() + b)
    return a << b


def _integer_only(function: Callable[..., int]) -> Callable[..., int]:
    def checked(*values: Number) -> int:
        for value in values:
            if not isinstance(value, int):
                raise type_error("integer", value)
        return function(*values)

    return checked


def _sqrt(a: Number) -> float:
    if a < 0:
        raise evaluation_error("undefined")
    return math.sqrt(a)


def _log(a: Number) -> float:
    if a <= 0:
        raise evaluation_error("undefined")
    return math.log(a)


BINARY: dict[str, Callable[[Number, Number], Number]] = {
    "+": lambda a, b: a + b,
    "-": lambda a, b: a - b,
    "*": lambda a, b: a * b,
    "/": _divide,
    "//": _int_div,
    "div": _floor_div,
    "mod": _mod,
    "rem": _rem,
    "min": min,
    "max": max,
    "**": _power,
    "^": _power,
    "atan2": math.atan2,
    "atan": math.atan2,
    ">>": _integer_only(lambda a, b: a >> b),
    "<<": _integer_only(_shift_left),
    "/\\": _integer_only(lambda a, b: a & b),
    "\\/": _integer_only(lambda a, b: a | b),
    "xor": _integer_only(lambda a, b: a ^ b),
    "log": lambda a, b: math.log(b) / math.log(a),
    "copysign": math.copysign,
}

UNARY: dict[str, Callable[[Number], Number]] = {
    "-": lambda a: -a,
    "+": lambda a: a,
    "abs": abs,
    "sign": lambda a: (a > 0) - (a < 0) if isinstance(a, int) else math.copysign(1.0, a) if a else 0.0,
    "sqrt": _sqrt,
    "sin": math.sin,
    "cos": math.cos,
    "tan": math.tan,
    "asin": math.asin,
    "acos": math.acos,
    "atan": math.atan,
    "exp": math.exp,
    "log": _log,
    "float": float,
    "integer": lambda a: int(round(a)),
    "float_integer_part": lambda a: float(math.trunc(a)),
    "float_fractional_part": lambda a: a - math.trunc(a),
    "truncate": math.trunc,
    "round": lambda a: int(math.floor(a + 0.5)) if a >= 0 else -int(math.floor(-a + 0.5)),
    "ceiling": math.ceil,
    "floor": math.floor,
    "\\": _integer_only(lambda a: ~a),
    "msb": _integer_only(lambda a: a.bit_length() - 1),
}

CONSTANTS: dict[str, Number | None] = {
    "pi": math.pi, "e": math.e, "inf": math.inf, "nan": math.nan, "max_tagged_integer": (1 << 60) - 1,
    "epsilon": 2.220446049250313e-16, "random": None}


def evaluate(term: Term) -> Number:
    """The value of an arithmetic expression."""
    term = deref(term)
    if type(term) is int or type(term) is float:
        return term
    if isinstance(term, Var):
        raise instantiation_error()
    if isinstance(term, Struct):
        args = term.args
        if len(args) == 2:
            function = BINARY.get(term.name)
            if function is not None:
                return _checked(function, evaluate(args[0]), evaluate(args[1]))
        elif len(args) == 1:
            unary = UNARY.get(term.name)
            if unary is not None:
                return _checked(unary, evaluate(args[0]))
        raise type_error("evaluable", Struct("/", (term.name, len(args))))
    if isinstance(term, str):
        constant = CONSTANTS.get(term)
        if constant is not None:
            return constant
        if term == "[]":
            raise type_error("evaluable", term)
        raise type_error("evaluable", Struct("/", (term, 0)))
    raise type_error("evaluable", term)


def _checked(function: Callable[..., Number], *values: Number) -> Number:
    try:
        return function(*values)
    except ZeroDivisionError:
        raise evaluation_error("zero_divisor") from None
    except (OverflowError, ValueError):
        raise evaluation_error("undefined") from None


def compare_numbers(op: str, a: Term, b: Term) -> bool:
    x, y = evaluate(a), evaluate(b)
    if op == "<":
        return x < y
    if op == ">":
        return x > y
    if op == "=<":
        return x <= y
    if op == ">=":
        return x >= y
    if op == "=:=":
        return x == y
    return x != y
