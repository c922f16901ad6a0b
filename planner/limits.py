"""Time and memory limits of a planning run: one `Limits` object, started once and passed to
every phase (parsing, grounding, heuristic set-up, search, validation), which call `check()` in
their loops.

`check()` reads the monotonic clock (about 0.1 µs) and, at most every `MEMORY_PERIOD` seconds,
the resident memory of the process (about 10 µs on Linux), so it can be called once per
iteration of any loop whose body costs a microsecond or more. A phase that spends long in one
call checks inside it: the compiled LM-cut compares `deadline` with the same clock every cut.
"""

from __future__ import annotations

import resource
import time

from planner.errors import PlannerError
from planner.status import SearchStatus

TYPE_CHECKING = False  # (not typing's: the planner's start-up does without importing typing)
if TYPE_CHECKING:
    from typing import Final, Literal, TypeAlias

    LimitStatus: TypeAlias = Literal[SearchStatus.OUT_OF_TIME, SearchStatus.OUT_OF_MEMORY]

OUT_OF_TIME: Final = SearchStatus.OUT_OF_TIME
OUT_OF_MEMORY: Final = SearchStatus.OUT_OF_MEMORY
MEMORY_PERIOD = 0.01  # seconds between two readings of the resident memory
_PAGE_SIZE = resource.getpagesize()


class LimitExceeded(PlannerError):
    """A run passed its time or memory limit; `status` is OUT_OF_TIME or OUT_OF_MEMORY."""

    def __init__(self, status: LimitStatus, reason: str) -> None:
        super().__init__(reason)
        self.status = status
        self.reason = reason


class Limits:
    """Limits counted from creation: `time_limit` seconds, `memory_limit` resident MB of the
    process; None is unlimited. `deadline` is on the clock of `time.monotonic()`."""

    def __init__(self, time_limit: float | None = None, memory_limit: float | None = None) -> None:
        for name, value in (("time limit", time_limit), ("memory limit", memory_limit)):
            if value is not None and not value >= 0:  # also refuses NaN
                raise ValueError(f"the {name} must be a number >= 0, not {value}")
        self.start = time.monotonic()
        self.time_limit = time_limit
        self.memory_limit = memory_limit
        self.deadline = float("inf") if time_limit is None else self.start + time_limit
        self._next_memory_check = self.start

    def elapsed(self) -> float:
        return time.monotonic() - self.start

    def check(self) -> None:
        """Raise `LimitExceeded` when a limit is passed."""
        now = time.monotonic()
        if now > self.deadline:
            raise self.out_of_time()
        if self.memory_limit is not None and now >= self._next_memory_check:
            self._next_memory_check = now + MEMORY_PERIOD
            used = resident_mb()
            if used > self.memory_limit:
                raise LimitExceeded(
                    OUT_OF_MEMORY,
                    f"memory limit of {self.memory_limit:g} MB reached ({used:.0f} MB in use)",
                )

    def out_of_time(self) -> LimitExceeded:
        return LimitExceeded(OUT_OF_TIME, f"time limit of {self.time_limit:g} s reached")

    def out_of_memory(self) -> LimitExceeded:
        """What a `MemoryError` is reported as: Python could not allocate any more."""
        limit = f" (limit {self.memory_limit:g} MB)" if self.memory_limit is not None else ""
        return LimitExceeded(OUT_OF_MEMORY, f"out of memory{limit}")


UNLIMITED = Limits()  # checks nothing that can fail: no time limit, no memory limit


def peak_mb() -> float:
    """The most resident memory this process has had, in MB (Linux's VmHWM, which starts anew
    at exec, unlike `ru_maxrss`, which keeps the high-water mark of the process that forked)."""
    try:
        with open("/proc/self/status") as status:
            for line in status:
                if line.startswith("VmHWM:"):
                    return int(line.split()[1]) / 1024
    except OSError:
        pass
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def resident_mb() -> float:
    """The resident memory of this process in MB (on Linux; elsewhere its peak so far)."""
    try:
        with open("/proc/self/statm") as statm:
            pages = int(statm.read().split()[1])
        return pages * _PAGE_SIZE / 2**20
    except OSError:
        return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024

