"""Reading knowledge-base text (clauses, directives, queries, frame definitions) with lark."""

from __future__ import annotations

import re
import sys
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path

from lark import Lark, Token, Transformer, v_args
from lark.exceptions import UnexpectedCharacters, UnexpectedEOF, UnexpectedInput, UnexpectedToken

from golog.errors import GologError
from golog.operators import TOKEN_TYPES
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


def _at(position: int | None) -> int:
    """A line, column or offset of a token: the lexer gives every token its position (lark
    types them optional, for tokens made by hand)."""
    return position if position is not None else 0


class _BadToken(Exception):
    """A token that matched its terminal but stands for no term (a bad escape in it)."""

    def __init__(self, token: Token, message: str):
        super().__init__(message)
        self.token, self.message = token, message


def _text_of(token: Token, text: str, quote: str = "'") -> str:
    """``text`` (from ``token``) unescaped when it is quoted with ``quote``."""
    if not text.startswith(quote):
        return text
    try:
        return _unescape(text[1:-1], quote)
    except ValueError as error:
        raise _BadToken(token, str(error)) from None


class _OperatorTokens:
    """Post-lexer: gives operator names their token types (see operators.py)."""

    always_accept = ("NAME", "SYMBOL", "FUNCTOR_WS", "UNCLOSED_COMMENT")

    def __init__(self) -> None:
        self.item_lines: list[int] = []   # the line where each item starts, in order
        self._in_frame = False

    def process(self, stream: Iterator[Token]) -> Iterator[Token]:
        starting, depth = True, 0
        for token in stream:
            if starting:
                self.item_lines.append(_at(token.line))
                starting = False
            if token.type == "END" and depth == 0:
                starting = True
            elif token.type == "LBRACE":
                depth += 1
            elif token.type == "RBRACE":
                depth -= 1
                starting = depth == 0 and self._in_frame
            if token.type == "FRAME_KW":
                self._in_frame = True
            elif starting:
                self._in_frame = False
            if token.type in ("NAME", "SYMBOL"):
                kind = TOKEN_TYPES.get(token.value)
                yield Token.new_borrow_pos(kind, token.value, token) if kind else token
            elif token.type == "FUNCTOR_WS":
                name = token.value[:-1].rstrip()
                kind = TOKEN_TYPES.get(name)
                if kind:  # `X is (A+B)`: an operator, then a parenthesis
                    yield Token.new_borrow_pos(kind, name, token)
                    end_pos, end_column = _at(token.end_pos), _at(token.end_column)
                    yield Token("LPAR", "(", end_pos - 1, token.end_line, end_column - 1,
                                token.end_line, end_column, end_pos)
                else:
                    yield Token.new_borrow_pos("FUNCTOR", name + "(", token)
            else:
                yield token


@v_args(inline=True)
class _Builder(Transformer):
    """Builds terms and items while the LALR parser reduces."""

    def __init__(self, item_lines: list[int]):
        super().__init__()
        self.scope: dict[str, Var] = {}
        self.item_lines = item_lines

    def _close_scope(self) -> dict[str, Var]:
        scope, self.scope = self.scope, {}
        return scope

    # items
    def clause(self, term: Term, _end: Token) -> Clause | Directive | Query:
        scope = self._close_scope()
        line = self.item_lines.pop(0) if self.item_lines else _at(_end.line)
        if isinstance(term, Struct) and len(term.args) == 1 and term.name in (":-", "?-"):
            if term.name == ":-":
                return Directive(term.args[0], line)
            return Query(term.args[0], {n: v for n, v in scope.items() if not n.startswith("_")}, line)
        if isinstance(term, Struct) and term.name == ":-" and len(term.args) == 2:
            return Clause(term.args[0], term.args[1], line)
        return Clause(term, "true", line)

    def frame(self, keyword: Token, name: str, *slots: SlotDef) -> FrameDef:
        if self.item_lines:
            self.item_lines.pop(0)
        return FrameDef(name, list(slots), _at(keyword.line))

    def frame_name(self, token: Token) -> str:
        return _text_of(token, str(token))

    def slot_entry(self, key: Token, *values: Term) -> SlotDef:
        name = str(key).rstrip()[:-1].rstrip()
        return SlotDef(_text_of(key, name), list(values), _at(key.line))

    def value(self, term: Term) -> Term:
        self._close_scope()
        return term

    def start(self, *items: Clause | Directive | Query | FrameDef) -> list[Clause | Directive | Query | FrameDef]:
        return list(items)

    # terms
    def infix(self, left: Term, op: Token, right: Term) -> Term:
        return Struct(str(op), (left, right))

    def prefix(self, op: Token, operand: Term) -> Term:
        if op.type == "MINUS" and isinstance(operand, (int, float)) and not isinstance(operand, bool) \
                and getattr(self, "_last_number_pos", None) == op.end_pos:
            return -operand
        return Struct(str(op), (operand,))

    def atom(self, token: Token) -> Term:
        return str(token)

    def quoted_atom(self, token: Token) -> Term:
        return _text_of(token, str(token))

    def operator_atom(self, token: Token) -> Term:
        return str(token)

    def cut(self) -> Term:
        return "!"

    def var(self, token: Token) -> Term:
        name = str(token)
        if name == "_":
            return Var("_")
        existing = self.scope.get(name)
        if existing is None:
            existing = self.scope[name] = Var(name)
        return existing

    def integer(self, token: Token) -> Term:
        self._last_number_pos = token.start_pos
        text = token.value
        if text.startswith("0'"):
            char = text[2:]
            return ord(_text_of(token, f"'{char}'")) if char != "''" else ord("'")
        if text[:2] in ("0x", "0o", "0b"):
            return int(text, 0)
        return int(text)

    def float(self, token: Token) -> Term:
        self._last_number_pos = token.start_pos
        return float(token.value)

    def string(self, token: Token) -> Term:
        return String(_text_of(token, token.value, '"'))

    def nil(self) -> Term:
        return NIL

    def empty_curly(self) -> Term:
        return "{}"

    def list(self, *parts: Term) -> Term:
        tail: Term = NIL
        if len(parts) >= 2 and isinstance(parts[-2], Token) and parts[-2].type == "BAR":
            parts, tail = parts[:-2], parts[-1]
        return make_list(parts, tail)

    def curly(self, term: Term) -> Term:
        return Struct("{}", (term,))

    def paren(self, term: Term) -> Term:
        return term

    def compound(self, functor: Token, *args: Term) -> Term:
        return Struct(_text_of(functor, str(functor)[:-1]), args)


_GRAMMAR = Path(__file__).with_name("grammar.lark").read_text()


class Reader:
    """Parses knowledge-base text; one instance is reusable (the parser is built once)."""

    def __init__(self) -> None:
        postlex = _OperatorTokens()
        self._builder = _Builder(postlex.item_lines)
        self._postlex = postlex
        self._parser = Lark(_GRAMMAR, parser="lalr", lexer="basic", postlex=postlex,
                            transformer=self._builder, maybe_placeholders=False)

    def parse(self, text: str, filename: str = "<text>") -> list[Clause | Directive | Query | FrameDef]:
        """All items of ``text``: Clause, Directive, Query and FrameDef objects."""
        self._builder.scope = {}
        self._postlex.item_lines = self._builder.item_lines = []
        try:
            # lark types parse() as giving a Tree; with a transformer it gives what the transformer's
            # start() builds, the list of items
            return self._parser.parse(text)  # type: ignore[return-value]
        except UnexpectedInput as error:
            raise _syntax_error(error, text, filename) from None
        except _BadToken as error:
            token = error.token
            raise GologSyntaxError(error.message, filename, _at(token.line), _at(token.column),
                                   _line_around(text, _at(token.start_pos))) from None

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


def _syntax_error(error: UnexpectedInput, text: str, filename: str) -> GologSyntaxError:
    if isinstance(error, UnexpectedEOF) or getattr(error, "line", -1) in (None, -1) \
            or isinstance(error, UnexpectedToken) and error.token.type == "$END":
        line, source = _last_line(text)
        return GologSyntaxError("unexpected end of text (a missing '.' or closing bracket?)",
                                filename, line, len(source) + 1, source)
    pos = getattr(error, "pos_in_stream", None)
    source = _line_around(text, pos) if pos is not None and pos >= 0 else ""
    if isinstance(error, UnexpectedCharacters) and pos is not None:
        message = f"unexpected character {text[pos]!r}"
    elif isinstance(error, UnexpectedToken) and error.token.type == "UNCLOSED_COMMENT":
        message = "a comment that is never closed: no */ after this /*"
    elif isinstance(error, UnexpectedToken):
        expected = _describe_expected(error.expected)
        message = f"unexpected {error.token.value!r}" + (f", expected {expected}" if expected else "")
    else:
        message = str(error).splitlines()[0]
    return GologSyntaxError(message, filename, error.line, error.column, source)


# Lines are found from positions, never by splitting the text: a file may be large.
def _line_around(text: str, pos: int) -> str:
    """The line that holds position ``pos``, without its line break."""
    end = text.find("\n", pos)
    return text[text.rfind("\n", 0, pos) + 1:end if end >= 0 else len(text)].rstrip("\r")


def _last_line(text: str) -> tuple[int, str]:
    """The number and text of the last line (a final line break ends it, it does not start one)."""
    end = len(text) - 1 if text.endswith("\n") else len(text)
    return text.count("\n", 0, end) + 1, _line_around(text, end)


_NICE = {"END": "'.'", "RPAR": "')'", "RSQB": "']'", "RBRACE": "'}'", "COMMA": "','",
         "BAR": "'|'"}


def _describe_expected(expected: Iterable[str]) -> str:
    names = sorted(_NICE[name] for name in expected if name in _NICE)
    if not names and expected:
        return "a term"
    return " or ".join(names)


_default_reader: Reader | None = None


def default_reader() -> Reader:
    global _default_reader
    if _default_reader is None:
        _default_reader = Reader()
    return _default_reader


def read_term(text: str) -> Term:
    return default_reader().read_term(text)


def parse(text: str, filename: str = "<text>") -> list[Clause | Directive | Query | FrameDef]:
    return default_reader().parse(text, filename)
