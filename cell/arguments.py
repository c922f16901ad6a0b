"""Command-line argument types shared by the project's commands."""
from __future__ import annotations

import argparse
import math
from collections.abc import Callable
from typing import TypeVar

N = TypeVar("N", int, float)


def number(kind: type[N], low: float, strict: bool = False) -> Callable[[str], N]:
    """An argparse type: a finite number of `kind` (int or float) >= `low` (> `low` if strict)."""
    def parse(text: str) -> N:
        try:
            value = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"'{text}' is not {'an integer' if kind is int else 'a number'}") from None
        if not math.isfinite(value):
            raise argparse.ArgumentTypeError(f"'{text}' is not a finite number")
        if value < low or (strict and value == low):
            raise argparse.ArgumentTypeError(f"'{text}' must be {'above' if strict else 'at least'} {low}")
        return value
    return parse
