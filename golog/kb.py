"""A knowledge base: frames and clauses, loaded from and saved to text."""

from __future__ import annotations

import os
import sys
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TypeAlias, TypeVar

from golog.engine import ClauseEntry, Engine, Procedure, TextOutput
from golog.errors import GologError, PrologError, describe, permission_error
from golog.files import write_atomically
from golog.frames import Demon, FrameError, FrameStore
from golog.operators import STANDARD, OperatorTable
from golog.reader import Clause, Directive, FrameDef, GologSyntaxError, Query, Reader
from golog.show import frame_text
from golog.terms import String, Struct, Term, Var, deref, list_items, make_list, resolve, term_variables
from golog.writer import Writer, atom_text, term_to_text

#: What an untrusted load may consult: knowledge-base files, below the directory of its first file.
CONSULTABLE_SUFFIXES = (".golog", ".pl")
_HOW_TO_TRUST = "load it with trusted=True (python -m golog --trusted) to allow"

#: A Python procedure for methods and demons, called as ``function(kb, *args)``: it returns a
#: bool (None counts as failure), or an iterable that yields once per solution.
PythonProcedure: TypeAlias = Callable[..., "bool | Iterable[object] | None"]
R = TypeVar("R")


class LoadError(GologError):
    """A file that could not be loaded; the knowledge base is as it was before."""

    def __init__(self, filename: str, line: int, message: str):
        self.filename, self.line, self.message = filename, line, message
        super().__init__(f"{filename}:{line}: {message}" if line else f"{filename}: {message}")


@dataclass(frozen=True)
class _Load:
    """A load in progress: its file (None for text), whether its directives may touch files, and
    for an untrusted file, the directory below which it may consult files."""

    path: Path | None
    trusted: bool
    root: Path | None = None


class KnowledgeBase:
    """Frames (a :class:`FrameStore`) and Prolog clauses (an :class:`Engine`) together.

    Frames and slots are visible to the solver as facts ``Slot(Frame, Value)``, and the Golog
    primitives (``new_frame``, ``get_value``, ``call_method``, ...) are built-in predicates.
    """

    def __init__(self, output: TextOutput | None = None) -> None:
        self.engine = Engine(output)
        self.frames = FrameStore(call=self._call_procedure)
        #: Reads with the engine's operators and flags: a file's ``:- op(...)`` (or
        #: ``set_prolog_flag(double_quotes, ...)``) changes how the rest of it reads.
        self.reader = Reader(self.engine.operators, self.engine.flags)
        self.procedures: dict[str, PythonProcedure] = {}
        self.warnings: list[str] = []
        self._loads: list[_Load] = []    # innermost last
        self._system = set(self.engine.procedures)
        self.engine.fallback = self._slot_facts
        from golog import frame_builtins

        frame_builtins.install(self)
        self._system = set(self.engine.procedures)

    # procedures for methods and demons
    def register(self, name: str, function: PythonProcedure) -> None:
        """Make ``function(kb, *args)`` callable by name as a method or demon; it returns a
        bool, or an iterable that yields once per solution."""
        self.procedures[name] = function

    def _call_procedure(self, name: str, args: tuple[Term, ...]) -> Iterator[bool]:
        function = self.procedures.get(name)
        if function is None:
            yield from self.engine.sub_solutions(Struct(name, tuple(args)) if args else name)
            return
        try:
            result = function(self, *args)
            if isinstance(result, bool) or result is None:
                if result:
                    yield True
            else:
                for _ in result:
                    yield True
        except (FrameError, PrologError):
            raise
        except Exception as error:
            raise FrameError(f"procedure {name} raised {type(error).__name__}: {error}") from error

    # the solver's view of frames
    def _slot_facts(self, name: str, args: tuple[Term, ...]) -> Iterator[bool] | None:
        if len(args) != 2 or name not in self.frames.slot_names():
            return None
        return self._slot_solutions(name, args[0], args[1])

    def _slot_solutions(self, slot: str, frame: Term, value: Term) -> Iterator[bool]:
        frame = deref(frame)
        names = [frame] if isinstance(frame, str) else list(self.frames.frames) if isinstance(frame, Var) else []
        for name in names:
            if name not in self.frames.frames:
                continue
            try:
                values = self.frames.get_values(name, slot)
            except FrameError as error:
                raise _prolog(error) from None
            for item in values or ():
                mark = len(self.engine.trail)
                if self.engine.unify(frame, name) and self.engine.unify(value, item):
                    yield True
                self.engine.undo(mark)

    # queries
    def query(self, text: str) -> Iterator[dict[str, Term]]:
        """The answers to a query as dictionaries from variable names to (resolved) values."""
        parsed = self.reader.read_query(text)
        for _ in self.engine.solve(parsed.goal):
            yield {name: resolve(var) for name, var in parsed.variables.items()}

    def ask(self, goal: Term) -> bool:
        """True when the goal (a term or text) has a solution."""
        if isinstance(goal, str) and not goal.isidentifier():
            goal = self.reader.read_query(goal).goal
        for _ in self.engine.solve(goal):
            return True
        return False

    def add_clause(self, clause: Term) -> None:
        if isinstance(clause, str):
            clause = self.reader.read_term(clause)
        self.engine.add_clause(clause)

    # frames
    def get_value(self, frame: str, slot: str) -> Term | None:
        return self.frames.get_value(frame, slot)

    def get_values(self, frame: str, slot: str) -> list[Term] | None:
        return self.frames.get_values(frame, slot)

    def show_frame(self, name: Term) -> str:
        return frame_text(self.frames.frame(name), self.engine.operators)

    # loading
    def load(self, path: str | os.PathLike, trusted: bool = False) -> None:
        """Load a file of clauses, ``:-`` directives and frame definitions; on any error nothing
        of it stays loaded. Unless ``trusted``, its directives may write no file and read only
        knowledge-base files in its directory or below (see :meth:`check_file_access`)."""
        path = Path(path)
        self._load_file(path, _Load(path, trusted, None if trusted else path.parent.resolve()))

    def load_text(self, text: str, filename: str = "<text>", trusted: bool = False) -> None:
        """Load knowledge-base text; on any error nothing of it stays loaded. Unless ``trusted``,
        its directives may neither write nor read files."""
        self._load_text(text, filename, _Load(None, trusted))

    def consult(self, path: str | os.PathLike, builtin: str = "consult/1") -> None:
        """What ``consult/1`` (or ``builtin``) does: load ``path`` (relative to the file being
        loaded) as trusted as the load that asks; outside any load (a query), as :meth:`load`."""
        path = Path(path)
        outer = self._loads[-1] if self._loads else None
        if outer is None:
            self.load(path)
            return
        directory = next((load.path.parent for load in reversed(self._loads) if load.path), None)
        if not path.is_absolute() and directory is not None:
            path = directory / path
        self.check_file_access(builtin, "read", path)
        self._load_file(path, _Load(path, outer.trusted, outer.root))

    def check_file_access(self, indicator: str, action: str, path: Path) -> None:
        """Raise ISO's ``permission_error(Action, file, Path)`` when the directives of an
        untrusted load ask for what they may not do: ``write`` any file, or ``read`` a file
        that is not a knowledge-base file below the directory of the load's first file.
        ``indicator`` names the built-in that asks."""
        load = self._loads[-1] if self._loads else None
        if load is None or load.trusted:
            return
        if action == "read" and load.root is not None:
            resolved = path.resolve()       # what a link names: its own name may end in .golog
            if resolved.suffix in CONSULTABLE_SUFFIXES and resolved.is_relative_to(load.root):
                return
            may = f"may read only {' and '.join(CONSULTABLE_SUFFIXES)} files under {load.root}"
        else:
            may = f"may not {action} files"
        name, _, arity = indicator.rpartition("/")
        message = f"{indicator} in {'text' if load.path is None else 'a file'} loaded untrusted {may}; {_HOW_TO_TRUST}"
        context = Struct("context", (Struct("/", (name, int(arity))), String(message)))
        raise permission_error(action, "file", str(path), context)

    def _load_file(self, path: Path, load: _Load) -> None:
        try:
            text = path.read_text()
        except OSError as error:
            raise LoadError(str(path), 0, f"cannot read: {error.strerror}") from None
        except UnicodeDecodeError as error:
            data = path.read_bytes()
            line = data.count(b"\n", 0, error.start) + 1
            raise LoadError(str(path), line, f"not UTF-8 text (byte {error.start})") from None
        self._load_text(text, str(path), load)

    def _load_text(self, text: str, filename: str, load: _Load) -> None:
        # Each item is read after the directives before it ran: `:- op(...)` changes how the
        # rest of the file reads. A syntax error further on undoes what they did, as any error
        # does (the operators and the flags too).
        items = self.reader.iter_parse(text, filename)
        saved = self._clause_snapshot()
        operators, flags = self.engine.operators.copy(), self.engine.flags.copy()
        self._loads.append(load)
        try:
            with self.frames.transaction():
                self._load_items(items, filename)
        except BaseException:
            self._restore_clauses(saved)
            self.engine.operators.restore(operators)
            self.engine.flags.restore(flags)
            raise
        finally:
            self._loads.pop()

    def _load_items(self, items: Iterable[Clause | Directive | Query | FrameDef], filename: str) -> None:
        defined: dict[str, int] = {}
        pending: list[FrameDef] = []
        for item in items:
            if isinstance(item, FrameDef):
                if item.name in defined:
                    raise LoadError(filename, item.line, f"frame {item.name} is defined twice "
                                                         f"(first at line {defined[item.name]})")
                defined[item.name] = item.line
                pending.append(item)
                continue
            self._define_frames(pending, filename)
            pending = []
            if isinstance(item, Clause):
                self._guard(filename, item.line, self.engine.add_clause, Struct(":-", (item.head, item.body)),
                            True, True)   # at the end; fresh from the reader
            else:
                self._run_directive(item, filename)
        self._define_frames(pending, filename)

    def _guard(self, filename: str, line: int, function: Callable[..., R], *args: Any) -> R:
        try:
            return function(*args)
        except (FrameError, PrologError) as error:
            raise LoadError(filename, line, str(error)) from None

    def _run_directive(self, item: Directive | Query, filename: str) -> None:
        try:
            ok = self.engine.once(item.goal)
        except (FrameError, PrologError) as error:
            raise LoadError(filename, item.line, f"directive {term_to_text(item.goal)}: {error}") from None
        if not ok:
            warning = f"{filename}:{item.line}: warning: directive failed: {term_to_text(item.goal)}"
            self.warnings.append(warning)
            print(warning, file=sys.stderr)

    def _define_frames(self, definitions: list[FrameDef], filename: str) -> None:
        """Frames of one block of definitions: all are created before any slot is filled, so
        they may refer to each other; inverses are completed last."""
        store = self.frames
        for definition in definitions:
            if store.exists(definition.name):
                self._guard(filename, definition.line, store.delete_frame, definition.name)
            self._guard(filename, definition.line, store.new_frame, definition.name)
        for definition in definitions:
            frame = store.frames[definition.name]
            for slot in definition.slots:
                if slot.name == "demons":
                    for demon in slot.values:
                        self._guard(filename, slot.line, self._define_demon, definition.name, demon)
                    continue
                if slot.name in frame.slots:
                    raise LoadError(filename, slot.line, f"frame {definition.name} lists slot {slot.name} twice")
                self._guard(filename, slot.line, store.define_slot, frame.name, slot.name, slot.values)
        for definition in definitions:
            self._guard(filename, definition.line, store.complete_inverses, definition.name)

    def _define_demon(self, frame: str, term: Term) -> None:
        term = deref(term)
        if not (isinstance(term, Struct) and term.name == "demon" and len(term.args) == 5):
            raise FrameError(f"demons are written demon(Slot, Procedure, Access, When, Effect), "
                             f"not {term_to_text(term)}")
        slot, procedure, access, when, effect = term.args
        self.frames.new_demon(frame, slot, procedure, access, when, effect, replace=False)

    def _clause_snapshot(self) -> dict[tuple[str, int], tuple[list[ClauseEntry], bool]]:
        return {key: (list(proc.clauses), proc.dynamic) for key, proc in self.engine.procedures.items()}

    def _restore_clauses(self, saved: dict[tuple[str, int], tuple[list[ClauseEntry], bool]]) -> None:
        for key, proc in list(self.engine.procedures.items()):
            clauses, dynamic = saved.get(key, ([], False))
            if proc.clauses != clauses or proc.dynamic != dynamic:
                proc.clauses, proc.dynamic = clauses, dynamic
                proc.changed()

    # saving
    def user_procedures(self) -> list[Procedure]:
        """The knowledge base's own predicates, in the order they were defined."""
        defined = [p for key, p in self.engine.procedures.items()
                   if key not in self._system and (p.clauses or p.dynamic)]
        return sorted(defined, key=lambda p: p.order or 0)

    def to_text(self) -> str:
        """The whole knowledge base as text that :meth:`load_text` reads back equal."""
        operators = self.engine.operators
        parts = ["% Golog knowledge base"]
        changes = operators.changes_from(STANDARD)      # first: the rest is written with them
        if changes:
            parts.append("\n".join(f":- op({p}, {t}, {atom_text(n)})." for p, t, n in changes))
        relations = [r for r in self.frames.relations.values() if not r.implicit]
        if relations:
            parts.append("\n".join(
                f":- new_relation({atom_text(r.name, operators=operators)}, "
                f"{'transitive' if r.transitive else 'intransitive'}, "
                f"{term_to_text(r.restriction.to_term(), operators=operators)}, "
                f"{atom_text(r.inverse, operators=operators) if r.inverse else 'nil'})."
                for r in relations))
        parts.extend(frame_text(frame, operators) for frame in self.frames.frames.values())
        clauses = []
        for proc in self.user_procedures():
            if proc.dynamic:
                clauses.append(f":- dynamic {atom_text(proc.name, operators=operators)}/{proc.arity}.")
            for entry in proc.clauses:
                clauses.append(clause_text(entry.head, entry.body, operators))
        if clauses:
            parts.append("\n".join(clauses))
        if not self.frames.demons_enabled:
            parts.append(":- disable_demons.")
        return "\n\n".join(parts) + "\n"

    def save(self, path: str | os.PathLike) -> None:
        """Write the knowledge base to ``path`` atomically."""
        write_atomically(Path(path), self.to_text())

    def snapshot(self) -> tuple[object, ...]:
        """A comparable picture of the knowledge base (for equality after a round trip)."""
        relations = tuple(sorted((r.name, r.transitive, r.restriction, r.inverse)
                                 for r in self.frames.relations.values()))
        frames = tuple((f.name, tuple((s, tuple(_canonical(v) for v in vs)) for s, vs in f.slots.items()),
                        tuple((s, tuple(ds)) for s, ds in f.demons.items()))
                       for f in self.frames.frames.values())
        clauses = tuple((p.name, p.arity, p.dynamic,
                         tuple(_canonical(Struct(":-", (c.head, c.body))) for c in p.clauses))
                        for p in self.user_procedures())
        return relations, frames, clauses


def clause_text(head: Term, body: Term, operators: OperatorTable | None = None) -> str:
    """A clause as text, one body goal per line, written with ``operators`` (the standard
    table when None)."""
    writer = Writer(operators=operators)
    body = deref(body)
    writer.prepare(Struct(":-", (head, body)))
    if body == "true":
        return writer.write(head, 1199) + "."
    goals = []
    while isinstance(body, Struct) and body.name == "," and len(body.args) == 2:
        goals.append(writer.write(body.args[0], 999))
        body = deref(body.args[1])
    goals.append(writer.write(body, 999))
    return writer.write(head, 1199) + " :-\n    " + ",\n    ".join(goals) + "."


def _canonical(term: Term) -> str:
    variables = term_variables(term)
    return term_to_text(term, names={v: f"_{i}" for i, v in enumerate(variables)})


def _prolog(error: FrameError) -> PrologError:
    from golog.errors import golog_error

    return golog_error(str(error))


__all__ = ["KnowledgeBase", "GologError", "LoadError", "GologSyntaxError", "FrameError", "PrologError", "Demon",
           "describe", "make_list", "list_items"]
