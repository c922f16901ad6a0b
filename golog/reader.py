"""Reading knowledge-base text: clauses, directives, queries and frame definitions.

A hand-written reader, in two steps. A tokenizer (one regular expression, below) cuts the text
into tokens an item at a time; an operator-precedence parser builds each item's terms, with the
priorities and types of an operator table (operators.py: the standard one, or an engine's, which
``op/3`` changes; prefix, infix and postfix operators). It reads in time and memory proportional
to the text, and terms nested to any depth.

The syntax is standard Prolog's (ISO 13211-1) with golog's additions:

- a name immediately followed by ``(`` is always a functor (``-(5, 2)``, ``=(a)``); a name
  separated from its ``(`` by white space is a functor too unless it is an operator
  (``assemble_component (R, T)``, as in seed 001's Figure 6; ``X is (1 + 2)``);
- arguments and list elements may be implications and disjunctions without parentheses
  (priority 1100, ``all(C, L, [Conds] -> [Conds])``): only the comma is reserved for separating
  them;
- frame definitions: ``Frame: name { slot: value, value ... }``.
"""

from __future__ import annotations

import re
import sys
from collections.abc import Iterator
from dataclasses import dataclass, field

from golog.errors import GologError
from golog.flags import PrologFlags
from golog.operators import STANDARD, OperatorTable
from golog.terms import NIL, String, Struct, Term, Var, make_list


class GologSyntaxError(GologError):
    """A syntax error with the file, line and column where it was found."""

    def __init__(self, message: str, filename: str, line: int, column: int, source_line: str):
        self.message, self.filename, self.line, self.column = message, filename, line, column
        self.source_line = source_line
        caret = " " * max(column - 1, 0) + "^"
        super().__init__(f"{filename}:{line}:{column}: syntax error: {message}\n  {source_line}\n  {caret}")


@dataclass
class Clause:
    head: Term
    body: Term
    line: int


@dataclass
class Directive:
    goal: Term
    line: int


@dataclass
class Query:
    goal: Term
    variables: dict[str, Var]
    line: int


@dataclass
class SlotDef:
    name: str
    values: list[Term]
    line: int


@dataclass
class FrameDef:
    name: str
    slots: list[SlotDef] = field(default_factory=list)
    line: int = 0


Item = Clause | Directive | Query | FrameDef

_ESCAPES = {"n": "\n", "t": "\t", "r": "\r", "a": "\a", "b": "\b", "f": "\f", "v": "\v",
            "0": "\0", "\\": "\\", "'": "'", '"': '"', "`": "`", "e": "\x1b", "s": " "}


# Per quote: an escape sequence (``\\x`` first, so that a malformed one is not read as ``x``), or
# the quote doubled.
_ESCAPE_SEQUENCES = {quote: re.compile(r"\\x([0-9a-fA-F]*)(\\?)|\\(.)|" + quote * 2, re.S) for quote in "'\""}


def _unescape(body: str, quote: str) -> str:
    """The text the body of a quoted token stands for; ValueError for a ``\\x`` escape that is
    not hexadecimal digits closed by a backslash."""
    return _ESCAPE_SEQUENCES[quote].sub(_unescaped, body)


def _unescaped(match: re.Match[str]) -> str:
    digits, closed, char = match.groups()
    if char is not None:
        return "" if char == "\n" else _ESCAPES.get(char, char)
    if digits is None:                      # the quote doubled
        return match.group()[0]
    code = int(digits, 16) if digits and closed else sys.maxunicode + 1
    if code > sys.maxunicode:
        raise ValueError(f"bad escape {match.group()}: \\x takes a character code in hexadecimal "
                         f"and a closing backslash, as in \\x41\\")
    return chr(code)


# Long text must read in time and memory proportional to its length. So quoted text and comments
# loop once per escape or star, not per character, and their loops are possessive (*+, ++), which
# keeps the regex engine from saving a state at each turn: a block comment's `(.|\n)*?` took
# 7.85 GB and 14 s to read a 50 MB comment. Giving back never makes these match (what follows a
# loop cannot start with what it takes), so they match what the plain loops would.
_NAME = r"[a-z][A-Za-z0-9_]*(?:#[A-Za-z0-9_]+)*"
_QUOTED = r"'[^'\\\n]*+(?:(?:\\.|'')[^'\\\n]*+)*+'"
_STRING = r'"[^"\\\n]*+(?:(?:\\.|"")[^"\\\n]*+)*+"'
_SYMBOL = r"[#$&*+\-./:<=>?@^~\\]+"
# White space, % comments and /* */ comments, skipped before each token.
_LAYOUT = r"(?:[ \t\f\r\n]++|%[^\n]*+|/\*[^*]*+\*++(?:[^*/][^*]*+\*++)*+/)*+"

# The token kinds. EOF and BAD stand for the end of the text and a character no token starts with.
EOF, FRAME, SLOT, END, FUNCTOR, FLOAT, INT, NAME, VAR, QUOTED, STRING, UNCLOSED, SYMBOL, PUNCT, \
    BAD = range(15)
# The alternatives of _TOKEN, tried in this order (the first that matches wins): a group each, the
# kind of token it reads. A name, a quoted atom and a symbol atom are followed by an optional group
# for what makes them a slot's name or a functor, so that the regex engine reads a name once
# (`lastindex`, the last group that matched, is then that group).
_ALTERNATIVES = (
    ((r"[,()\[\]{}|!]", PUNCT),),                                     # punctuation but ;
    ((_NAME, NAME), (r"[ \t]*:(?![-=:])|\(|\s+\(", SLOT)),              # a name; `name:`, `name(`
    ((r"Frame[ \t]*:(?![-=:])", FRAME),),                              # (before VAR, which it starts like)
    ((r"[A-Z_][A-Za-z0-9_]*", VAR),),
    ((r"\d+\.\d+(?:[eE][+-]?\d+)?|\d+[eE][+-]?\d+", FLOAT),),
    ((r"0'(?:\\.|''|[^\\'\n]|')|0x[0-9a-fA-F]+|0o[0-7]+|0b[01]+|\d+", INT),),
    ((r"\.(?=\s|%|\Z)", END),),                                        # a full stop before layout
    ((_QUOTED, QUOTED), (r"[ \t]*:(?![-=:])|\(", SLOT)),                # a quoted atom; `'a':`, `'a'(`
    ((_STRING, STRING),),
    ((r"/\*", UNCLOSED),),                                              # a comment never closed
    ((_SYMBOL + "|;", SYMBOL), (r"\(", FUNCTOR)),                        # a symbol atom; `-(`
)
_TOKEN = re.compile(_LAYOUT + "(?:" + "|".join(
    "".join(f"({pattern})" + ("?" if n else "") for n, (pattern, _) in enumerate(groups))
    for groups in _ALTERNATIVES) + ")?")
_KIND = (EOF,) + tuple(kind for groups in _ALTERNATIVES for _, kind in groups)   # by group number
_SUFFIX = {n for n, kind in enumerate(_KIND) if n and kind in (SLOT, FUNCTOR)}  # groups after an atom's


# Tokens after which no operand can follow: a prefix operator before one of them is an atom.
_CLOSING = {")", "]", "}", ",", "|"}


def _line_around(text: str, pos: int) -> str:
    """The line that holds position ``pos``, without its line break (lines are found from
    positions, never by splitting the text: a file may be large)."""
    end = text.find("\n", pos)
    return text[text.rfind("\n", 0, pos) + 1:end if end >= 0 else len(text)].rstrip("\r")


def _last_line(text: str) -> tuple[int, str]:
    """The number and text of the last line (a final line break ends it, it does not start one)."""
    end = len(text) - 1 if text.endswith("\n") else len(text)
    return text.count("\n", 0, end) + 1, _line_around(text, end)


class _ItemParser:
    """Reads the items of one text, in order: the tokens of an item, then its terms."""

    def __init__(self, text: str, filename: str, operators: OperatorTable, flags: PrologFlags | None = None) -> None:
        self.text, self.filename = text, filename
        #: The operators the terms are read with, and the flags (``double_quotes``): a directive
        #: of the text may change them.
        self.operators = operators
        self.flags = flags
        self.pos = 0                         # where the next item's tokens start
        self.line, self.line_pos = 1, 0      # the line number at offset line_pos
        self.kinds: list[int] = []
        self.values: list[str] = []
        self.starts: list[int] = []
        self.i = 0                           # the next token of the item
        self.scope: dict[str, Var] = {}

    # errors
    def error(self, message: str, pos: int) -> GologSyntaxError:
        text = self.text
        line = text.count("\n", 0, pos) + 1
        column = pos - (text.rfind("\n", 0, pos) + 1) + 1
        return GologSyntaxError(message, self.filename, line, column, _line_around(text, pos))

    def unexpected(self, expected: str = "") -> GologSyntaxError:
        i = self.i
        kind, value, start = self.kinds[i], self.values[i], self.starts[i]
        if kind == EOF:
            line, source = _last_line(self.text)
            return GologSyntaxError("unexpected end of text (a missing '.' or closing bracket?)",
                                    self.filename, line, len(source) + 1, source)
        if kind == BAD:
            return self.error(f"unexpected character {value!r}", start)
        if kind == UNCLOSED:
            return self.error("a comment that is never closed: no */ after this /*", start)
        if kind == SLOT or kind == FRAME:
            value = value.rstrip(": \t")
        return self.error(f"unexpected {value!r}" + (f", expected {expected}" if expected else ""), start)

    def unquoted(self, body: str, quote: str, start: int) -> str:
        """The text of a quoted token's body; a syntax error for a bad escape."""
        try:
            return _unescape(body, quote)
        except ValueError as error:
            raise self.error(str(error), start) from None

    # tokens
    def tokenize_item(self) -> bool:
        """The tokens of the next item, ending with its full stop (or a frame's closing brace, or
        EOF, or a character no token starts with); False at the end of the text."""
        text, pos, match = self.text, self.pos, _TOKEN.match
        kinds, values, starts = self.kinds, self.values, self.starts
        kinds.clear()
        values.clear()
        starts.clear()
        braces = -1                              # a frame's depth of braces; -1 outside frames
        while True:
            found = match(text, pos)             # never None: all of the pattern is optional
            group = found.lastindex              # type: ignore[union-attr]
            if group is None:
                pos = found.end()                # type: ignore[union-attr]
                if pos < len(text):
                    kinds.append(BAD)
                    values.append(text[pos])
                    starts.append(pos)
                elif not kinds:
                    self.pos = pos
                    return False
                else:
                    kinds.append(EOF)
                    values.append("")
                    starts.append(pos)
                self.pos = len(text)
                break
            if group in _SUFFIX:                 # an atom and what follows it: a slot's name or a functor
                start, pos = found.start(group - 1), found.end()    # type: ignore[union-attr]
                value = text[start:pos]
                if value[-1] == ":":
                    kind = SLOT
                elif len(found.group(group)) == 1:                  # type: ignore[union-attr]
                    kind = FUNCTOR
                else:                            # `name (`: a functor, unless the name is an operator
                    name = found.group(group - 1)                   # type: ignore[union-attr]
                    if name in self.operators:     # `X is (A+B)`: an operator, then a parenthesis
                        kinds.append(NAME)
                        values.append(name)
                        starts.append(start)
                        kind, value, start = PUNCT, "(", pos - 1
                    else:
                        kind, value = FUNCTOR, name + "("
            else:
                kind = _KIND[group]
                start, pos = found.span(group)   # type: ignore[union-attr]
                value = text[start:pos]
            kinds.append(kind)
            values.append(value)
            starts.append(start)
            if kind == END and braces <= 0:
                break
            if kind == PUNCT and braces >= 0:
                if value == "{":
                    braces += 1
                elif value == "}":
                    braces -= 1
                    if braces == 0:
                        break
            elif kind == FRAME and len(kinds) == 1:
                braces = 0
        self.pos = pos
        self.i = 0
        return True

    def line_of(self, pos: int) -> int:
        """The line of offset ``pos``, at or after the last one asked for."""
        self.line += self.text.count("\n", self.line_pos, pos)
        self.line_pos = pos
        return self.line

    # items
    def items(self) -> list[Item]:
        items: list[Item] = []
        while (item := self.next_item()) is not None:
            items.append(item)
        return items

    def next_item(self) -> Item | None:
        """The next item, read with the operators as they are now; None at the end of the text."""
        if not self.tokenize_item():
            return None
        line = self.line_of(self.starts[0])
        if self.kinds[0] == FRAME:
            return self.frame(line)
        self.scope = {}
        term = self.term(1200, False)
        if self.kinds[self.i] != END:
            raise self.unexpected("an operator or '.'")
        return self.item(term, line)

    def item(self, term: Term, line: int) -> Clause | Directive | Query:
        if isinstance(term, Struct) and len(term.args) == 1 and term.name == ":-":
            return Directive(term.args[0], line)
        if isinstance(term, Struct) and len(term.args) == 1 and term.name == "?-":
            return Query(term.args[0], {n: v for n, v in self.scope.items() if not n.startswith("_")}, line)
        if isinstance(term, Struct) and len(term.args) == 2 and term.name == ":-":
            return Clause(term.args[0], term.args[1], line)
        return Clause(term, "true", line)

    def frame(self, line: int) -> FrameDef:
        kinds, values, starts = self.kinds, self.values, self.starts
        self.i = 1
        if kinds[1] == NAME:
            name = values[1]
        elif kinds[1] == QUOTED:
            name = self.unquoted(values[1][1:-1], "'", starts[1])
        else:
            raise self.unexpected("the frame's name")
        if values[2] != "{" or kinds[2] != PUNCT:
            self.i = 2
            raise self.unexpected("'{'")
        self.i = 3
        definition = FrameDef(name, [], line)
        while kinds[self.i] == SLOT:
            key, start = values[self.i].rstrip(": \t"), starts[self.i]
            slot = SlotDef(self.unquoted(key[1:-1], "'", start) if key.startswith("'") else key, [],
                           self.line_of(start))
            definition.slots.append(slot)
            self.i += 1
            if kinds[self.i] == SLOT or (kinds[self.i] == PUNCT and values[self.i] == "}"):
                continue                         # a slot with no values
            while True:
                self.scope = {}                  # each value has its own variables
                slot.values.append(self.term(1100, True))
                if kinds[self.i] != PUNCT or values[self.i] != ",":
                    break
                self.i += 1
        if kinds[self.i] != PUNCT or values[self.i] != "}":
            raise self.unexpected("'}'")
        return definition

    # terms
    def term(self, max_priority: int, argument: bool) -> Term:
        """The term at the next token, of priority at most ``max_priority``; an ``argument``
        (or list element) ends at a comma or a bar."""
        left, priority = self.primary(max_priority, argument)
        kinds, values = self.kinds, self.values
        while True:
            i = self.i
            kind, name = kinds[i], values[i]
            if kind == FUNCTOR:                  # `N-(1)`: an infix operator, then a parenthesis
                name = name[:-1]
            elif kind == PUNCT:
                if argument and (name == "," or name == "|") or name not in (",", "|", ";"):
                    break
            elif kind != NAME and kind != SYMBOL:
                break
            op = self.operators.infix(name)
            if op is None:
                op = self.operators.postfix(name) if kind == NAME or kind == SYMBOL else None
                if op is None:
                    break
                op_priority, op_type = op        # a postfix operator: `X is_true`
                if op_priority > max_priority or priority > (op_priority if op_type == "yf" else op_priority - 1):
                    break
                self.i = i + 1
                left, priority = Struct(name, (left,)), op_priority
                continue
            op_priority, op_type = op
            if op_priority > max_priority or priority > (op_priority if op_type == "yfx" else op_priority - 1):
                break
            if kind == FUNCTOR:                  # the ( opens the right operand
                kinds[i], values[i] = PUNCT, "("
                self.starts[i] += len(name)
            else:
                self.i = i + 1
            right = self.term(op_priority if op_type == "xfy" else op_priority - 1, argument)
            left, priority = Struct(name, (left, right)), op_priority
        return left

    def primary(self, max_priority: int, argument: bool) -> tuple[Term, int]:
        """The term that starts at the next token and its priority (0 but for a prefix operator's)."""
        i = self.i
        kind, value = self.kinds[i], self.values[i]
        self.i = i + 1
        if kind == VAR:
            if value == "_":
                return Var("_"), 0
            var = self.scope.get(value)
            if var is None:
                var = self.scope[value] = Var(value)
            return var, 0
        if kind == NAME or kind == SYMBOL:
            return self.name(value, max_priority, argument)
        if kind == INT:
            if value.startswith("0'"):
                return self._code(value, self.starts[i]), 0
            return int(value, 0) if value[:2] in ("0x", "0o", "0b") else int(value), 0
        if kind == FLOAT:
            return float(value), 0
        if kind == FUNCTOR:
            functor = value[:-1]
            if functor.startswith("'"):
                functor = self.unquoted(functor[1:-1], "'", self.starts[i])
            return Struct(functor, self.arguments()), 0
        if kind == QUOTED:
            return self.unquoted(value[1:-1], "'", self.starts[i]), 0
        if kind == STRING:
            return self.double_quoted(self.unquoted(value[1:-1], '"', self.starts[i])), 0
        if kind == PUNCT:
            if value == "(":
                return self.parenthesized(), 0
            if value == "[":
                return self.list(), 0
            if value == "{":
                if self.kinds[i + 1] == PUNCT and self.values[i + 1] == "}":
                    self.i = i + 2
                    return "{}", 0
                term = self.term(1200, False)
                self.expect("}", "'}'")
                return Struct("{}", (term,)), 0
            if value == "!":
                return value, 0
            if value == ";":
                return self.name(value, max_priority, argument)
        self.i = i
        raise self.unexpected("a term")

    def double_quoted(self, text: str) -> Term:
        """What double-quoted text stands for, as the ``double_quotes`` flag says."""
        mode = self.flags["double_quotes"] if self.flags is not None else "string"
        if mode == "codes":
            return make_list([ord(c) for c in text])
        if mode == "chars":
            return make_list(list(text))
        if mode == "atom":
            return text
        return String(text)

    def _code(self, token: str, start: int) -> int:
        """The character code a ``0'c`` token stands for."""
        char = token[2:]
        return ord(self.unquoted(char, "'", start)) if char != "''" else 39

    def name(self, name: str, max_priority: int, argument: bool) -> tuple[Term, int]:
        """An atom, a negative number, or a prefix operator applied to its operand."""
        i = self.i                               # the token after the name
        kind, value = self.kinds[i], self.values[i]
        if name == "-" and (kind == INT or kind == FLOAT) and self.starts[i] == self.starts[i - 1] + 1:
            self.i = i + 1                           # a negative number: "-" written against it
            return -(int(value, 0) if value[:2] in ("0x", "0o", "0b") else
                     self._code(value, self.starts[i]) if value.startswith("0'") else
                     int(value) if kind == INT else float(value)), 0
        op = self.operators.prefix(name)
        if kind == END or kind == SLOT or kind == PUNCT and value in _CLOSING:
            return name, 0                       # an atom, even an operator's: `f(-, +)`, `X = (is)`
        if op is None:
            if self.operators.infix(name) is None and self.operators.postfix(name) is None:
                return name, 0
            self.i = i - 1                       # `X = / a`: an operator as an operand of another
            raise self.unexpected("a term (an operator is an atom alone between brackets or "
                                  "commas: `(is)`, `f(-, +)`)")
        op_priority, op_type = op
        operand_max = op_priority if op_type == "fy" else op_priority - 1
        if op_priority > max_priority:
            if op_priority > 999:                # `f(:- a)`: most likely a bracket left open before
                self.i = i - 1
                raise self.unexpected("a term")
            # as SWI-Prolog reads them: `X = \+ a` is `X = (\+ a)`, `2 ** -X` is `2 ** (-X)`
            op_priority, operand_max = max_priority, min(operand_max, max_priority)
        return Struct(name, (self.term(operand_max, argument),)), op_priority

    def parenthesized(self) -> Term:
        i = self.i
        kind, value = self.kinds[i], self.values[i]
        if kind in (NAME, SYMBOL, PUNCT) and self.kinds[i + 1] == PUNCT and self.values[i + 1] == ")" \
                and value in self.operators:  # `(,)`, `(-)`: an operator as an atom
            self.i = i + 2
            return value
        term = self.term(1200, False)
        self.expect(")", "')'")
        return term

    def arguments(self) -> tuple[Term, ...]:
        kinds, values = self.kinds, self.values
        args = [self.term(1100, True)]
        while kinds[self.i] == PUNCT:
            value = values[self.i]
            if value == ")":
                self.i += 1
                return tuple(args)
            if value != ",":
                break
            self.i += 1
            args.append(self.term(1100, True))
        raise self.unexpected("')' or ','")

    def list(self) -> Term:
        kinds, values = self.kinds, self.values
        if kinds[self.i] == PUNCT and values[self.i] == "]":
            self.i += 1
            return NIL
        items = [self.term(1100, True)]
        tail: Term = NIL
        while kinds[self.i] == PUNCT and values[self.i] == ",":
            self.i += 1
            items.append(self.term(1100, True))
        if kinds[self.i] == PUNCT and values[self.i] == "|":
            self.i += 1
            tail = self.term(1100, True)
        self.expect("]", "',' or ']' or '|'")
        return make_list(items, tail)

    def expect(self, value: str, described: str) -> None:
        if self.kinds[self.i] != PUNCT or self.values[self.i] != value:
            raise self.unexpected(described)
        self.i += 1


class Reader:
    """Parses knowledge-base text with the operators of ``operators`` (the standard table when
    None) and the ``double_quotes`` flag of ``flags`` (a String for each double-quoted text when
    None): an engine's, which ``op/3`` and ``set_prolog_flag/2`` change, for a reader of its
    knowledge base."""

    def __init__(self, operators: OperatorTable | None = None, flags: PrologFlags | None = None) -> None:
        self.operators = operators if operators is not None else STANDARD
        self.flags = flags

    def parse(self, text: str, filename: str = "<text>") -> list[Item]:
        """All items of ``text``: Clause, Directive, Query and FrameDef objects."""
        limit = sys.getrecursionlimit()
        # The parser recurses once per level of nesting; Python (3.11 on) runs such pure-Python
        # recursion without growing the C stack, so a deep term needs only a higher limit.
        sys.setrecursionlimit(max(limit, 1_000_000))
        try:
            return _ItemParser(text, filename, self.operators, self.flags).items()
        finally:
            sys.setrecursionlimit(limit)

    def iter_parse(self, text: str, filename: str = "<text>") -> Iterator[Item]:
        """The items of ``text`` one at a time, each read when it is asked for: with the
        operators (and flags) that the directives before it left, as a file loads."""
        parser = _ItemParser(text, filename, self.operators, self.flags)
        while True:
            limit = sys.getrecursionlimit()
            sys.setrecursionlimit(max(limit, 1_000_000))     # as parse does, for one item
            try:
                item = parser.next_item()
            finally:
                sys.setrecursionlimit(limit)
            if item is None:
                return
            yield item

    def read_term(self, text: str, filename: str = "<text>") -> Term:
        """One term; a final full stop is optional."""
        items = self.parse(_with_full_stop(text), filename)
        if len(items) != 1 or isinstance(items[0], FrameDef):
            raise GologSyntaxError("expected exactly one term", filename, 1, 1, text.splitlines()[0] if text else "")
        item = items[0]
        if isinstance(item, Directive):
            return Struct(":-", (item.goal,))
        if isinstance(item, Query):
            return Struct("?-", (item.goal,))
        return item.head if item.body == "true" else Struct(":-", (item.head, item.body))

    def read_query(self, text: str, filename: str = "<query>") -> Query:
        """A goal, with or without the leading ``?-`` and final full stop."""
        stripped = text.strip()
        if not stripped.startswith("?-"):
            stripped = "?- " + stripped
        items = self.parse(_with_full_stop(stripped), filename)
        if len(items) != 1 or not isinstance(items[0], Query):
            raise GologSyntaxError("expected one query", filename, 1, 1, text)
        return items[0]


def _with_full_stop(text: str) -> str:
    stripped = text.rstrip()
    return stripped if stripped.endswith(".") and not stripped.endswith("..") else stripped + " ."


_default_reader: Reader | None = None


def default_reader() -> Reader:
    global _default_reader
    if _default_reader is None:
        _default_reader = Reader()
    return _default_reader


def read_term(text: str) -> Term:
    return default_reader().read_term(text)


def parse(text: str, filename: str = "<text>") -> list[Item]:
    return default_reader().parse(text, filename)
