"""skil's errors: one root class, `SkilError`."""
from __future__ import annotations


class SkilError(Exception):
    """Data, a specification or options that skil cannot learn from; the message names what."""


class ProblemTooLarge(SkilError, ValueError):
    """A problem whose evaluation would not fit in memory; the message gives its size and the limit."""
