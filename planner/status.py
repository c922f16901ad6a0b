"""How a planning run ended: `SearchStatus`, the `status` of a `SearchResult` (and of a
`LimitExceeded`). A `StrEnum`: each member is its string, so JSON reports and printed text
show "solved", "unsolvable", "out_of_time" and "out_of_memory" as before."""

from __future__ import annotations

from enum import StrEnum


class SearchStatus(StrEnum):
    SOLVED = "solved"
    UNSOLVABLE = "unsolvable"  # proven: no plan exists
    OUT_OF_TIME = "out_of_time"  # the time limit was reached first
    OUT_OF_MEMORY = "out_of_memory"  # the memory limit was reached, or memory ran out, first
