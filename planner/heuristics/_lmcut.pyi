"""The compiled LM-cut kernel (planner/heuristics/_lmcut.c): its interface, for type checkers."""

from collections.abc import Sequence
from typing import overload

class Kernel:
    def __init__(
        self,
        num_facts: int,
        true_fact: int,
        goal_fact: int,
        pre: Sequence[Sequence[int]],
        eff: Sequence[Sequence[int]],
        owner: Sequence[int],
        owner_cost: Sequence[float],
    ) -> None: ...
    @overload
    def evaluate(self, state: bytes, /) -> float: ...
    @overload
    def evaluate(self, state: bytes, seconds: float, /) -> float | None:
        """The LM-cut value of a little-endian fact bitset; None when it takes more than
        `seconds`."""
