"""PDDL text to S-expressions that know where they were written: the first step of the PDDL
reader (`planner.pddl_syntax` reads them as a domain or a problem).

A `Word` is a `str` (in lower case: PDDL names are case-insensitive) with its line and column;
a `Group` is a list of words and groups with the line and column of its '('. Reading is a loop
over the tokens with a stack of open groups, so no depth of nesting can exhaust Python's stack;
nesting deeper than MAX_NESTING is an error all the same, because every later step (formulas,
grounding, validation, writing) walks formulas recursively.
"""

from __future__ import annotations

import re

from planner.errors import PDDLSyntaxError
from planner.limits import UNLIMITED, Limits

MAX_NESTING = 100  # parentheses, counted from the file's outermost one

# every character belongs to one alternative, so the matches tile the text: 1 '(', 2 ')',
# 3 a word, 4 a newline; blanks and comments have no group
_TOKEN = re.compile(r"(\()|(\))|([^\s();]+)|(\n)|[^\S\n]+|;[^\n]*")
_CHECK_PERIOD = 1024  # tokens between two checks of the limits


class Word(str):
    """A word of the text, lower-cased, with its place."""

    line: int
    column: int

    def __new__(cls, text: str, line: int, column: int) -> Word:
        word = super().__new__(cls, text.lower())
        word.line, word.column = line, column
        return word


class Group(list["Word | Group"]):
    """A parenthesised list of words and groups, with the place of its '('."""

    __slots__ = ("line", "column")

    def __init__(self, line: int, column: int) -> None:
        super().__init__()
        self.line, self.column = line, column


class Source:
    """A text and the name it is known by (its file), for messages that point into it."""

    def __init__(self, name: str, text: str) -> None:
        self.name = name
        self.text = text

    def place(self, item: Word | Group) -> str:
        return f"{self.name}:{item.line}:{item.column}"

    def error(self, item: Word | Group, what: str) -> PDDLSyntaxError:
        """`what` is wrong at `item`: the message names the place and shows the line."""
        return self.error_at(item.line, item.column, what)

    def error_at(self, line: int, column: int, what: str) -> PDDLSyntaxError:
        lines = self.text.splitlines()
        shown = lines[line - 1] if 0 < line <= len(lines) else ""
        return PDDLSyntaxError(
            f"{self.name}:{line}:{column}: {what}\n    {shown}\n    {' ' * (column - 1)}^"
        )


def read_sexpr(source: Source, limits: Limits = UNLIMITED) -> Group:
    """The one parenthesised list that a PDDL file holds."""
    text = source.text
    top: list[Word | Group] = []
    open_groups: list[Group] = []
    line, line_start = 1, 0
    for count, match in enumerate(_TOKEN.finditer(text)):
        if count % _CHECK_PERIOD == 0:
            limits.check()
        kind = match.lastindex
        if kind is None:
            continue
        if kind == 4:
            line, line_start = line + 1, match.end()
            continue
        column = match.start() - line_start + 1
        if kind == 1:
            if len(open_groups) == MAX_NESTING:
                raise source.error_at(
                    line, column, f"nested more than {MAX_NESTING} parentheses deep"
                )
            open_groups.append(Group(line, column))
        elif kind == 2:
            if not open_groups:
                raise source.error_at(line, column, "unexpected ')': no '(' is open here")
            group = open_groups.pop()
            (open_groups[-1] if open_groups else top).append(group)
        else:
            (open_groups[-1] if open_groups else top).append(Word(match.group(3), line, column))
    if open_groups:
        innermost = open_groups[-1]
        lines = text.splitlines() or [""]
        raise source.error_at(
            len(lines),
            len(lines[-1]) + 1,
            f"unexpected end of file: the '(' at {source.place(innermost)} is not closed",
        )
    if not top:
        raise PDDLSyntaxError(
            f"{source.name}:1:1: the file is empty (it holds no PDDL, only blanks or comments)"
        )
    if len(top) > 1 or not isinstance(top[0], Group):
        stray = top[1] if isinstance(top[0], Group) else top[0]
        raise source.error(stray, "a PDDL file holds one parenthesised definition, and only it")
    return top[0]
