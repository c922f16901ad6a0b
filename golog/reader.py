"""Reading knowledge-base text (clauses, directives, queries, frame definitions) with lark."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from lark import Lark, Token, Transformer, v_args
from lark.exceptions import UnexpectedCharacters, UnexpectedEOF, UnexpectedInput, UnexpectedToken

from golog.errors import GologError
from golog.operators import TOKEN_TYPES
from golog.terms import NIL, String, Struct, Var, make_list


class GologSyntaxError(GologError):
    """A syntax error with the file, line and column where it was found."""

    def __init__(self, message: str, filename: str, line: int, column: int, source_line: str):
        self.message, self.filename, self.line, self.column = message, filename, line, column
        self.source_line = source_line
        caret = " " * max(column - 1, 0) + "^"
        super().__init__(f"{filename}:{line}:{column}: syntax error: {message}\n  {source_line}\n  {caret}")


@dataclass
class Clause:
    head: object
    body: object
    line: int


@dataclass
class Directive:
    goal: object
    line: int


@dataclass
class Query:
    goal: object
    variables: dict[str, Var]
    line: int


@dataclass
class SlotDef:
    name: str
    values: list
    line: int


@dataclass
class FrameDef:
    name: str
    slots: list[SlotDef] = field(default_factory=list)
    line: int = 0


_ESCAPES = {"n": "\n", "t": "\t", "r": "\r", "a": "\a", "b": "\b", "f": "\f", "v": "\v",
            "0": "\0", "\\": "\\", "'": "'", '"': '"', "`": "`", "e": "\x1b", "s": " "}


def _unescape(body: str, quote: str) -> str:
    out, i = [], 0
    while i < len(body):
        char = body[i]
        if char == "\\" and i + 1 < len(body):
            nxt = body[i + 1]
            if nxt == "x":
                end = body.index("\\", i + 2)
                out.append(chr(int(body[i + 2:end], 16)))
                i = end + 1
                continue
            if nxt == "\n":
                i += 2
                continue
            out.append(_ESCAPES.get(nxt, nxt))
            i += 2
        elif char == quote and body[i + 1:i + 2] == quote:
            out.append(quote)
            i += 2
        else:
            out.append(char)
            i += 1
    return "".join(out)


def _atom_text(token: str) -> str:
    return _unescape(token[1:-1], "'") if token.startswith("'") else token


class _OperatorTokens:
    """Post-lexer: gives operator names their token types (see operators.py)."""

    always_accept = ("NAME", "SYMBOL", "FUNCTOR_WS")

    def __init__(self):
        self.item_lines: list[int] = []   # the line where each item starts, in order

    def process(self, stream):
        starting, depth = True, 0
        for token in stream:
            if starting:
                self.item_lines.append(token.line)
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
                    yield Token("LPAR", "(", token.end_pos - 1, token.end_line, token.end_column - 1,
                                token.end_line, token.end_column, token.end_pos)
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
    def clause(self, term, _end):
        scope = self._close_scope()
        line = self.item_lines.pop(0) if self.item_lines else _end.line
        if isinstance(term, Struct) and len(term.args) == 1 and term.name in (":-", "?-"):
            if term.name == ":-":
                return Directive(term.args[0], line)
            return Query(term.args[0], {n: v for n, v in scope.items() if not n.startswith("_")}, line)
        if isinstance(term, Struct) and term.name == ":-" and len(term.args) == 2:
            return Clause(term.args[0], term.args[1], line)
        return Clause(term, "true", line)

    def frame(self, keyword, name, *slots):
        if self.item_lines:
            self.item_lines.pop(0)
        return FrameDef(name, list(slots), keyword.line)

    def frame_name(self, token):
        return _atom_text(str(token))

    def slot_entry(self, key, *values):
        name = str(key).rstrip()[:-1].rstrip()
        return SlotDef(_atom_text(name), list(values), key.line)

    def value(self, term):
        self._close_scope()
        return term

    def start(self, *items):
        return list(items)

    # terms
    def infix(self, left, op, right):
        return Struct(str(op), (left, right))

    def prefix(self, op, operand):
        if op.type == "MINUS" and isinstance(operand, (int, float)) and not isinstance(operand, bool) \
                and getattr(self, "_last_number_pos", None) == op.end_pos:
            return -operand
        return Struct(str(op), (operand,))

    def atom(self, token):
        return str(token)

    def quoted_atom(self, token):
        return _atom_text(str(token))

    def operator_atom(self, token):
        return str(token)

    def cut(self):
        return "!"

    def var(self, token):
        name = str(token)
        if name == "_":
            return Var("_")
        existing = self.scope.get(name)
        if existing is None:
            existing = self.scope[name] = Var(name)
        return existing

    def integer(self, token):
        self._last_number_pos = token.start_pos
        text = token.value
        if text.startswith("0'"):
            char = text[2:]
            return ord(_unescape(char, "'")) if char != "''" else ord("'")
        if text[:2] in ("0x", "0o", "0b"):
            return int(text, 0)
        return int(text)

    def float(self, token):
        self._last_number_pos = token.start_pos
        return float(token.value)

    def string(self, token):
        return String(_unescape(token.value[1:-1], '"'))

    def nil(self):
        return NIL

    def empty_curly(self):
        return "{}"

    def list(self, *parts):
        tail = NIL
        if len(parts) >= 2 and isinstance(parts[-2], Token) and parts[-2].type == "BAR":
            parts, tail = parts[:-2], parts[-1]
        return make_list(parts, tail)

    def curly(self, term):
        return Struct("{}", (term,))

    def paren(self, term):
        return term

    def compound(self, functor, *args):
        return Struct(_atom_text(str(functor)[:-1]), args)


_GRAMMAR = Path(__file__).with_name("grammar.lark").read_text()


class Reader:
    """Parses knowledge-base text; one instance is reusable (the parser is built once)."""

    def __init__(self):
        postlex = _OperatorTokens()
        postlex._in_frame = False
        self._builder = _Builder(postlex.item_lines)
        self._postlex = postlex
        self._parser = Lark(_GRAMMAR, parser="lalr", lexer="basic", postlex=postlex,
                            transformer=self._builder, maybe_placeholders=False, propagate_positions=True)

    def parse(self, text: str, filename: str = "<text>") -> list:
        """All items of ``text``: Clause, Directive, Query and FrameDef objects."""
        self._builder.scope = {}
        self._postlex.item_lines = self._builder.item_lines = []
        try:
            return self._parser.parse(text)
        except UnexpectedInput as error:
            raise _syntax_error(error, text, filename) from None

    def read_term(self, text: str, filename: str = "<text>"):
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
    lines = text.splitlines() or [""]
    if isinstance(error, UnexpectedEOF) or getattr(error, "line", -1) in (None, -1):
        line = len(lines)
        return GologSyntaxError("unexpected end of text (a missing '.' or closing bracket?)",
                                filename, line, len(lines[-1]) + 1, lines[-1])
    line, column = error.line, error.column
    source = lines[line - 1] if 0 < line <= len(lines) else ""
    if isinstance(error, UnexpectedCharacters):
        message = f"unexpected character {text[error.pos_in_stream]!r}"
    elif isinstance(error, UnexpectedToken):
        token = error.token
        if token.type == "$END":
            line = len(lines)
            return GologSyntaxError("unexpected end of text (a missing '.' or closing bracket?)",
                                    filename, line, len(lines[-1]) + 1, lines[-1])
        expected = _describe_expected(error.expected)
        message = f"unexpected {token.value!r}" + (f", expected {expected}" if expected else "")
    else:
        message = str(error).splitlines()[0]
    return GologSyntaxError(message, filename, line, column, source)


_NICE = {"END": "'.'", "RPAR": "')'", "RSQB": "']'", "RBRACE": "'}'", "COMMA": "','",
         "BAR": "'|'"}


def _describe_expected(expected) -> str:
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


def read_term(text: str):
    return default_reader().read_term(text)


def parse(text: str, filename: str = "<text>") -> list:
    return default_reader().parse(text, filename)
