"""The frame browser: a Prolog top level over a knowledge base, with commands to browse frames.

Input is either a query (``?- goal.``, the ``?-`` optional, over several lines until the final
full stop), answered with its bindings and ``Yes`` or ``No`` as in seed 001's Figures 6 and 7,
or a command starting with ``:`` (see :data:`HELP`). At a terminal the browser prompts, asks
after each answer whether to look for another, completes frame and command names and keeps a
history; reading from a pipe it prints only the answers, all of them up to a limit.
"""

from __future__ import annotations

import fnmatch
import glob
import io
import os
import shlex
import sys
from collections.abc import Callable, Generator
from pathlib import Path
from typing import Protocol, TextIO

from golog.errors import PrologError
from golog.frames import FrameError, FrameStore
from golog.kb import KnowledgeBase, LoadError
from golog.operators import OperatorTable
from golog.reader import Directive, GologSyntaxError, Query
from golog.terms import Struct, Term, Var, deref
from golog.writer import Writer, term_to_text

#: Answers printed for one query when reading from a pipe.
ANSWER_LIMIT = 20
HISTORY_FILE = Path("~/.golog_history")


class _Readline(Protocol):
    """What the browser uses of the ``readline`` module."""

    def get_line_buffer(self) -> str: ...
    def get_begidx(self) -> int: ...
    def set_completer(self, function: Callable[[str, int], str | None] | None = ..., /) -> None: ...
    def set_completer_delims(self, string: str, /) -> None: ...
    def parse_and_bind(self, string: str, /) -> None: ...
    def set_history_length(self, length: int, /) -> None: ...
    def read_history_file(self, filename: str | os.PathLike[str] | None = ..., /) -> None: ...
    def write_history_file(self, filename: str | os.PathLike[str] | None = ..., /) -> None: ...
    def remove_history_item(self, pos: int, /) -> None: ...
    def get_current_history_length(self) -> int: ...
PROMPT, CONTINUATION = "?- ", "|    "
#: Width of a value column in ``:slots`` before it is cut short.
VALUE_WIDTH = 60
_INCOMPLETE = "unexpected end of text"

HELP = """\
Queries
  ?- Goal.            prove Goal; the ?- is optional, a query may span several lines
                      up to its final full stop. Answers print as X = value, then Yes or No.
                      At a terminal, type ; (then Enter) for another answer, Enter to stop.
                      From a pipe, every answer is printed (at most {limit}), each but the
                      last followed by ;
  ?- show_frame(F).   print frame F as a definition that loads back
Commands
  :tree [FRAME]       the taxonomy below FRAME (frames whose isa is FRAME, recursively);
                      without FRAME, every root. A frame with several parents is listed under
                      each; its subtree is shown once and marked (see above) elsewhere
  :slots FRAME        every slot FRAME has, the frame it is inherited from, and its values
  :frames [PATTERN]   the frame names matching a shell pattern (e.g. *gripper*)
  :load FILE...       load knowledge-base files; unless the browser runs --trusted, their
                      directives may write no file and consult only .golog and .pl files in
                      the file's directory or below
  :save FILE          save the whole knowledge base to FILE (atomically)
  :help               this text
  :quit               leave (as do end of input and halt.)"""


class Browser:
    """A read-answer loop over ``kb``: input lines from ``stdin``, answers to ``stdout``, error
    messages to ``stderr``. ``interactive`` turns on the prompts and the question after each
    answer; ``use_readline`` (only sensible at a terminal) turns on completion and history."""

    def __init__(self, kb: KnowledgeBase, stdin: TextIO, stdout: TextIO, stderr: TextIO,
                 interactive: bool = False, use_readline: bool = False,
                 answer_limit: int = ANSWER_LIMIT, source: str = "<stdin>", trusted: bool = False):
        self.kb, self.stdin, self.err = kb, stdin, stderr
        self.trusted = trusted      # how :load loads (what the user types is the user's own)
        self.out = _LineTracker(stdout)
        self.interactive, self.answer_limit, self.source = interactive, answer_limit, source
        self.readline = _load_readline() if use_readline else None
        self.kb.engine.output = self.out
        self.line_number = 0
        self.errors = 0  # error messages given (a query that fails is an answer, not an error)
        self.finished = False
        #: command name -> the method that runs it with the rest of the line
        self.commands: dict[str, Callable[[str], None]] = {
            "tree": self.show_tree, "slots": self.show_slots, "frames": self.list_frames,
            "load": self.load, "save": self.save, "help": self.help, "quit": self.quit,
        }

    # the loop
    def run(self) -> int:
        """Read and answer until end of input or ``:quit``; the exit status: 1 when input that
        is not from a terminal gave an error (so scripts can tell), else 0."""
        if self.readline is not None:
            self._start_readline()
        try:
            if self.interactive:
                self._say(f"Golog frame browser: {len(self.kb.frames.frames)} frames. "
                          f"Type :help for help, :quit to leave.")
            self._loop()
        finally:
            if self.readline is not None:
                self._save_history()
        return 1 if self.errors and not self.interactive else 0

    def _loop(self) -> None:
        pending: list[str] = []
        first_line = 0
        while not self.finished:
            try:
                line = self._read_line(CONTINUATION if pending else PROMPT)
            except KeyboardInterrupt:
                self._say("")
                pending = []
                continue
            if line is None:
                break
            if not pending:
                stripped = line.strip()
                if not stripped:
                    continue
                if _is_command(stripped):
                    self.command(stripped[1:])
                    continue
                first_line = self.line_number
            pending.append(line)
            if "." not in line:
                continue
            items = self._parse("\n".join(pending), first_line, at_end=False)
            if items is None:
                continue
            pending = []
            for item in items:
                if not self.finished:
                    self.answer(item)
        if pending:
            self._parse("\n".join(pending), first_line, at_end=True)

    def _read_line(self, prompt: str) -> str | None:
        """The next input line without its newline, or None at end of input."""
        if self.readline is not None:
            try:
                line = input(prompt)
            except EOFError:
                self._say("")
                return None
        else:
            if self.interactive:
                self.out.write(prompt)
                self.out.flush()
            line = self.stdin.readline()
            if not line:
                return None
        self.line_number += 1
        if self.interactive:
            self.out.at_line_start = True       # the Enter that ended the line moved on
        return line.rstrip("\n")

    # queries
    def _parse(self, text: str, first_line: int, at_end: bool) -> list | None:
        """The items of one input; None when it is incomplete; an empty list when it is wrong
        (the error is reported)."""
        prefix = "" if text.lstrip().startswith(("?-", ":-")) else "?- "
        try:
            return self.kb.reader.parse(prefix + text, self.source)
        except GologSyntaxError as error:
            if error.message.startswith(_INCOMPLETE) and not at_end:
                return None
            lines = text.splitlines() or [""]
            line = min(error.line, len(lines))
            column = error.column - (len(prefix) if line == 1 else 0)
            self._error(syntax_error_text(error.message, self.source, first_line + line - 1,
                                          column, lines[line - 1]))
            return []

    def answer(self, item: object) -> None:
        """Prove one query or directive and print its answers."""
        goal = deref(item.goal) if isinstance(item, (Query, Directive)) else None
        if goal is None or isinstance(goal, Struct) and goal.name == ":-" and len(goal.args) == 2:
            self._error("error: that is a clause, and the prompt answers queries "
                        "(add clauses with assertz/1, or write them in a file and :load it)")
            return
        if goal == "halt":
            self.finished = True
            return
        variables = item.variables if isinstance(item, Query) else {}
        try:
            if self.interactive:
                found = self._ask_each(goal, variables)
            else:
                found = self._print_all(goal, variables)
        except (PrologError, FrameError) as error:
            self._error(f"error: {error}")
            return
        except KeyboardInterrupt:
            self._error("interrupted")
            return
        except RecursionError:
            self._error("error: the query nests too deeply for the solver")
            return
        except Exception as error:      # a bug below must not end the session with a traceback
            self._error(f"internal error: {type(error).__name__}: {error}")
            return
        self._say("Yes" if found else "No")

    def _answers(self, goal: Term, variables: dict[str, Var]) -> Generator[list[str], None, None]:
        """The binding lines of each answer (``true`` when none is bound), computed before the
        next answer undoes them; a query without variables is proved once, with no lines."""
        solutions = self.kb.engine.solve(goal)
        try:
            for _ in solutions:
                if not variables:
                    yield []
                    return
                yield binding_lines(variables, self.kb.engine.operators) or ["true"]
        finally:
            solutions.close()

    def _ask_each(self, goal: Term, variables: dict[str, Var]) -> bool:
        """Answers one at a time, asking after each whether to go on; False when the last
        request found no answer."""
        answers = self._answers(goal, variables)
        try:
            for lines in answers:
                if not lines:
                    return True
                self.out.write("\n".join(lines))
                self.out.flush()
                reply = self._read_line(" ")
                if reply and self.readline is not None:     # a reply is not worth recalling
                    self.readline.remove_history_item(self.readline.get_current_history_length() - 1)
                if reply is None or not reply.strip().startswith(";"):
                    return True
            return False
        finally:
            answers.close()

    def _print_all(self, goal: Term, variables: dict[str, Var]) -> bool:
        """Every answer up to the limit, each but the last followed by ``;``. To know whether
        an answer is the last, the next one is searched for before it is printed; what that
        search writes is held back until after the answer, the order a terminal would show."""
        answers = self._answers(goal, variables)
        try:
            current = next(answers, None)
            if current is None:
                return False
            count = 1
            while current:
                following, held, error = self._next_held(answers)
                self._say("\n".join(current) + (" ;" if following is not None else ""))
                self.out.write(held)
                if error is not None:
                    raise error
                if following is None:
                    break
                if count == self.answer_limit:
                    self._say(f"% stopped after {count} answers; there are more")
                    break
                current, count = following, count + 1
            return True
        finally:
            answers.close()

    def _next_held(self, answers: Generator[list[str], None, None]) -> tuple[list[str] | None, str, Exception | None]:
        """(next answer or None, the output its search wrote, the exception it raised or None)."""
        stream, at_line_start = self.out.stream, self.out.at_line_start
        held = io.StringIO()
        self.out.stream = held
        try:
            return next(answers, None), held.getvalue(), None
        except Exception as error:    # reported after the answer that precedes it
            return None, held.getvalue(), error
        finally:
            self.out.stream, self.out.at_line_start = stream, at_line_start

    # commands
    def command(self, text: str) -> None:
        name, _, argument = text.strip().partition(" ")
        found = self.commands.get(name)
        if found is None:
            self._error(f"error: unknown command :{name} (:help lists the commands)")
            return
        try:
            found(argument.strip())
        except (FrameError, PrologError) as error:
            self._error(f"error: {error}")
        except Exception as error:      # a bug below must not end the session with a traceback
            self._error(f"internal error: {type(error).__name__}: {error}")

    def show_tree(self, argument: str) -> None:
        if argument:
            self.kb.frames.frame(argument)      # an unknown frame is an error
        self._say("\n".join(taxonomy_lines(self.kb.frames, argument or None)))

    def show_slots(self, argument: str) -> None:
        if not argument:
            self._error("usage: :slots FRAME")
            return
        self._say("\n".join(slot_lines(self.kb.frames, argument, self.kb.engine.operators)))

    def list_frames(self, argument: str) -> None:
        pattern = argument or "*"
        names = sorted(name for name in self.kb.frames.frames if fnmatch.fnmatchcase(name, pattern))
        self._say("\n".join(names) if names else f"(no frame matches {pattern})")

    def load(self, argument: str) -> None:
        paths = self._paths(argument, ":load FILE...")
        for path in paths:
            try:
                self.kb.load(path, trusted=self.trusted)
            except GologSyntaxError as error:  # file:line:column: syntax error, as for queries
                self._error(str(error))
                return
            except LoadError as error:
                self._error(f"error: {error}")
                return
            self._say(f"loaded {path}")

    def save(self, argument: str) -> None:
        paths = self._paths(argument, ":save FILE")
        if len(paths) != 1:
            if paths:
                self._error("usage: :save FILE")
            return
        try:
            self.kb.save(paths[0])
        except OSError as error:
            self._error(f"error: cannot save {paths[0]}: {error.strerror or error}")
            return
        self._say(f"saved {paths[0]}")

    def _paths(self, argument: str, usage: str) -> list[str]:
        try:
            paths = shlex.split(argument)
        except ValueError as error:
            self._error(f"error: {error}")
            return []
        if not paths:
            self._error(f"usage: {usage}")
        return [os.path.expanduser(path) for path in paths]

    def help(self, argument: str) -> None:
        self._say(HELP.format(limit=self.answer_limit))

    def quit(self, argument: str) -> None:
        self.finished = True

    # completion and history
    def completions(self, line: str, begin: int, text: str) -> list[str]:
        """The words that can complete ``text``, which starts at ``begin`` in ``line``."""
        before = line[:begin].strip()
        if not before and text.startswith(":"):     # a command name and the space after it
            return sorted(f":{name} " for name in self.commands if f":{name}".startswith(text))
        if before in (":load", ":save") or before.startswith((":load ", ":save ")):
            return sorted(path + ("/" if os.path.isdir(path) else "")
                          for path in glob.glob(os.path.expanduser(text) + "*"))
        return sorted(name for name in self.kb.frames.frames if name.startswith(text))

    def _complete(self, text: str, state: int) -> str | None:
        readline = self.readline
        if readline is None:
            return None
        if state == 0:
            self._matches = self.completions(readline.get_line_buffer(), readline.get_begidx(), text)
        return self._matches[state] if state < len(self._matches) else None

    def _start_readline(self) -> None:
        readline = self.readline
        if readline is None:
            return
        readline.set_completer(self._complete)
        readline.set_completer_delims(" \t\n()[]{},;|='\"")
        readline.parse_and_bind("tab: complete")
        readline.set_history_length(1000)
        try:
            readline.read_history_file(HISTORY_FILE.expanduser())
        except OSError:
            pass

    def _save_history(self) -> None:
        if self.readline is None:
            return
        try:
            self.readline.write_history_file(HISTORY_FILE.expanduser())
        except OSError:
            pass

    # output
    def _say(self, text: str) -> None:
        """A line of the browser's own; it starts on a new line after a query's ``write``."""
        if not self.out.at_line_start:
            self.out.write("\n")
        self.out.write(text + "\n")
        self.out.flush()

    def _error(self, text: str) -> None:
        self.errors += 1
        self.out.flush()
        self.err.write(text + "\n")
        self.err.flush()


class _LineTracker:
    """An output stream that remembers whether the last text written ended a line."""

    def __init__(self, stream: TextIO):
        self.stream = stream
        self.at_line_start = True

    def write(self, text: str) -> int:
        if text:
            self.at_line_start = text.endswith("\n")
        return self.stream.write(text)

    def flush(self) -> None:
        self.stream.flush()


def _is_command(text: str) -> bool:
    return len(text) > 1 and text[0] == ":" and text[1].isalpha()


def _load_readline() -> _Readline | None:
    try:
        import readline
    except ImportError:       # not every Python has it; the browser works without
        return None
    return readline


def syntax_error_text(message: str, filename: str, line: int, column: int, source_line: str) -> str:
    """A syntax error as ``file:line:column: syntax error: ...`` with the line and a caret."""
    caret = " " * max(column - 1, 0) + "^"
    return f"{filename}:{line}:{column}: syntax error: {message}\n  {source_line}\n  {caret}"


def binding_lines(variables: dict[str, Var], operators: OperatorTable | None = None) -> list[str]:
    """``Name = value`` for each query variable that is bound, in the query's order; unbound
    variables print by their query names, fresh ones as ``_`` (or ``_G``n when shared). Values
    are written with ``operators`` (the standard table when None)."""
    writer = Writer(names={var: name for name, var in variables.items()}, operators=operators)
    bound = [(name, var) for name, var in variables.items() if deref(var) is not var]
    cyclic = {name for name, var in bound if is_cyclic(var)}
    for name, var in bound:
        if name not in cyclic:
            writer.prepare(var)
    return [f"{name} = ...  % a cyclic term (bound without the occurs check)" if name in cyclic
            else f"{name} = {writer.write(var, 699)}" for name, var in bound]


def is_cyclic(term: Term) -> bool:
    """True when ``term`` contains itself (``X = f(X)`` without the occurs check)."""
    on_path: set[int] = set()
    done: set[int] = set()
    stack = [(deref(term), False)]
    while stack:
        node, leaving = stack.pop()
        if leaving:
            on_path.discard(id(node))
            done.add(id(node))
            continue
        if not isinstance(node, Struct) or id(node) in done:
            continue
        on_path.add(id(node))
        stack.append((node, True))
        for arg in node.args:
            child = deref(arg)
            if isinstance(child, Struct):
                if id(child) in on_path:
                    return True
                stack.append((child, False))
    return False


def taxonomy_lines(store: FrameStore, root: str | None = None) -> list[str]:
    """The isa tree below ``root`` (every root frame when None), indented two spaces a level."""
    frames = store.frames
    parents = {name: [p for p in frame.slots.get("isa", ()) if isinstance(p, str) and p in frames]
               for name, frame in frames.items()}
    children: dict[str, list[str]] = {name: [] for name in frames}
    for name, ups in parents.items():
        for up in ups:
            children[up].append(name)
    roots = [root] if root is not None else [name for name, ups in parents.items() if not ups]
    lines: list[str] = []
    shown: set[str] = set()
    stack: list[tuple[str, int, str | None]] = [(name, 0, None) for name in reversed(roots)]
    while stack:
        name, depth, parent = stack.pop()
        others = [p for p in parents[name] if p != parent]
        label = "  " * depth + name
        if name in shown:
            lines.append(label + "  (see above)")
            continue
        shown.add(name)
        if others and parent is not None:
            label += f"  (also isa {', '.join(others)})"
        lines.append(label)
        stack.extend((child, depth + 1, name) for child in reversed(children[name]))
    return lines


def slot_lines(store: FrameStore, frame: str, operators: OperatorTable | None = None) -> list[str]:
    """A table of the slots ``frame`` has: name, the frame it comes from, its values (written
    with ``operators``, the standard table when None)."""
    name = store.frame(frame).name
    rows = []
    for slot, origin in store.all_slots(name):
        try:
            values = store.get_values(name, slot)
            text = "(read vetoed by a demon)" if values is None else \
                ", ".join(term_to_text(value, operators=operators) for value in values)
        except (FrameError, PrologError) as error:
            text = f"(error: {error})"
        text = " ".join(text.split())
        if len(text) > VALUE_WIDTH:
            text = text[:VALUE_WIDTH - 4] + " ..."
        rows.append((slot, "local" if origin == name else origin, text))
    if not rows:
        return [f"{name} has no slots"]
    header = ("slot", "from", "values")
    widths = [max(len(row[i]) for row in rows + [header]) for i in range(2)]
    return [f"{row[0]:<{widths[0]}}  {row[1]:<{widths[1]}}  {row[2]}".rstrip() for row in [header] + rows]


def main(argv: list[str] | None = None, stdin: TextIO | None = None, stdout: TextIO | None = None,
         stderr: TextIO | None = None) -> int:
    """``python -m golog [FILES]``: load the files, then browse."""
    import argparse

    parser = argparse.ArgumentParser(prog="python -m golog", description="The Golog frame browser.")
    parser.add_argument("files", nargs="*", metavar="FILE", help="knowledge-base files to load")
    parser.add_argument("--max-answers", type=int, default=ANSWER_LIMIT, metavar="N",
                        help=f"answers printed per query when not at a terminal (default {ANSWER_LIMIT})")
    parser.add_argument("--trusted", action="store_true",
                        help="let the directives of the files loaded (here and by :load) write and read any "
                             "file; without it they may only consult .golog and .pl files in the file's "
                             "directory or below")
    options = parser.parse_args(argv)
    stdin, stdout, stderr = stdin or sys.stdin, stdout or sys.stdout, stderr or sys.stderr
    if options.max_answers < 1:
        parser.error("--max-answers must be at least 1")
    kb = KnowledgeBase(output=stdout)
    for path in options.files:
        try:
            kb.load(path, trusted=options.trusted)
        except (LoadError, GologSyntaxError) as error:
            stderr.write(f"{error}\n")
            return 1
    interactive = stdin.isatty()
    browser = Browser(kb, stdin, stdout, stderr, interactive=interactive, use_readline=interactive,
                      answer_limit=options.max_answers, trusted=options.trusted)
    return browser.run()
