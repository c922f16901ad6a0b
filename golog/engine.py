"""The solver: a backtracking SLD machine over compiled clauses and built-in predicates.

The machine keeps its continuation as a linked list of frames ``(proc, args, cut_barrier,
next)`` and its choicepoints on an explicit stack, so deep recursion never grows the Python
stack, and answers come one at a time from a generator.
"""

from __future__ import annotations

import sys
from collections.abc import Callable, Generator, Iterable, Iterator
from typing import Any, NoReturn, Protocol, TypeAlias, cast

from golog.compiler import compile_clause
from golog.errors import PrologError, existence_error, instantiation_error, permission_error, resource_error, type_error
from golog.flags import PrologFlags
from golog.operators import STANDARD
from golog.terms import NIL, String, Struct, Term, Var, bind_unify, deref, rename, resolve, undo

#: A continuation: the frame ``(procedure, arguments, cut barrier, next continuation)``, ended by
#: the empty continuation ``_END``. The arguments are the goal's (terms), except in the machine's
#: own control frames, where they are a choicepoint height or a choicepoint: hence ``Any``.
Continuation: TypeAlias = "tuple[Procedure, tuple[Any, ...], int, Continuation]"
#: A choicepoint: a mutable record whose first item is its kind (``_CLAUSES``, ...) and second
#: the trail mark; the rest depends on the kind (see ``_backtrack``).
Choicepoint: TypeAlias = "list[Any]"
#: A compiled clause: ``try_clause(args, trail, cont, cut_barrier)`` gives the continuation with
#: the body pushed, or None when the head does not match.
ClauseFunction: TypeAlias = "Callable[[tuple[Term, ...], list[Var], Continuation, int], Continuation | None]"
#: A Python built-in, called as ``function(engine, *args)``: it returns a bool when it is
#: deterministic, else an iterable that yields once per solution.
BuiltIn: TypeAlias = Callable[..., Any]
#: A control construct: ``control(engine, args, cut_barrier, cont, choicepoints)`` gives the new
#: continuation (``_FAILED`` to backtrack).
Control: TypeAlias = "Callable[[Engine, tuple[Any, ...], int, Continuation, list[Choicepoint]], Continuation]"
#: The first-argument key of a clause: an atom, a name and arity, or a number's type and value.
ClauseKey: TypeAlias = "str | tuple[str, int] | tuple[type, Term | None]"
#: The goals the engine falls back on for an undefined procedure (see ``Engine.fallback``).
Fallback: TypeAlias = "Callable[[str, tuple[Term, ...]], Iterable[object] | None]"

class TextOutput(Protocol):
    """Where ``write/1`` and the other output built-ins write: a text stream, or anything with
    its ``write``."""

    def write(self, text: str, /) -> object: ...


# Procedure kinds
USER, DETERMINISTIC, NONDETERMINISTIC, CONTROL = range(4)
# Choicepoint kinds
_CLAUSES, _GENERATOR, _ALTERNATIVE, _CATCH, _REACTIVATE, _DEAD = range(6)


class Procedure:
    """A predicate: user clauses, a Python built-in, or a control construct of the machine."""

    __slots__ = ("name", "arity", "kind", "clauses", "function", "dynamic", "_index", "_all", "order")

    def __init__(self, name: str, arity: int, kind: int = USER, function: BuiltIn | None = None) -> None:
        self.name, self.arity, self.kind = name, arity, kind
        #: The Python function of a built-in (a procedure of another kind never calls it).
        self.function: BuiltIn = function if function is not None else _no_function
        self.clauses: list[ClauseEntry] = []
        self.dynamic = False
        self._index: dict[ClauseKey | None, list[ClauseFunction]] | None = None
        self._all: list[ClauseFunction] = []
        #: When the procedure got its first clause or was declared dynamic (for listing in
        #: definition order; a body goal creates its procedure earlier, on first reference).
        self.order: int | None = None

    @property
    def indicator(self) -> Struct:
        return Struct("/", (self.name, self.arity))

    @property
    def defined(self) -> bool:
        return self.kind != USER or bool(self.clauses) or self.dynamic

    def changed(self) -> None:
        self._index = None

    def candidates(self, first: Term | None) -> list[ClauseFunction]:
        """The compiled clauses whose first argument can match ``first`` (dereferenced)."""
        index = self._index
        if index is None:
            index = self._build_index()
        if type(first) is Var:
            return self._all
        key: ClauseKey | None = first if type(first) is str else \
            (first.name, len(first.args)) if type(first) is Struct else (type(first), first)
        found = index.get(key)
        return found if found is not None else index[None]

    def _build_index(self) -> dict[ClauseKey | None, list[ClauseFunction]]:
        # One pass (a comprehension per key would be quadratic in a large fact table): each
        # key's list holds, in clause order, its own clauses and those with no key.
        self._all = [c.function for c in self.clauses]
        index: dict[ClauseKey | None, list[ClauseFunction]] = {}
        unkeyed: list[ClauseFunction] = []
        for clause in self.clauses:
            if clause.key is None:
                unkeyed.append(clause.function)
                for functions in index.values():
                    functions.append(clause.function)
            else:
                keyed = index.get(clause.key)
                if keyed is None:
                    keyed = index[clause.key] = list(unkeyed)
                keyed.append(clause.function)
        index[None] = unkeyed
        self._index = index
        return index


class ClauseEntry:
    """One stored clause: its terms (for listing and ``clause/2``) and its compiled function,
    compiled the first time the clause is tried (loading a big file compiles nothing)."""

    __slots__ = ("head", "body", "key", "_function", "_compile")

    def __init__(self, head: Term, body: Term, key: ClauseKey | None,
                 compile: Callable[[Term, Term], ClauseFunction]) -> None:
        self.head, self.body, self.key = head, body, key
        self._function: ClauseFunction | None = None
        self._compile = compile

    @property
    def function(self) -> ClauseFunction:
        function = self._function
        if function is None:
            function = self._function = self._compile(self.head, self.body)
        return function

    def forget(self) -> None:
        """Drop the compiled function: the clause compiles again when it is next tried."""
        self._function = None


def first_argument_key(head: Term) -> ClauseKey | None:
    head = deref(head)
    if not isinstance(head, Struct):
        return None
    first = deref(head.args[0])
    if isinstance(first, Var):
        return None
    if isinstance(first, str):
        return first
    if isinstance(first, Struct):
        return (first.name, len(first.args))
    return (type(first), first)


def goal_parts(goal: Term) -> tuple[str, tuple[Term, ...]]:
    goal = deref(goal)
    if isinstance(goal, str):
        return goal, ()
    if isinstance(goal, Struct):
        return goal.name, goal.args
    if isinstance(goal, Var):
        raise instantiation_error()
    raise type_error("callable", goal)


#: The control constructs whose arguments are goals of the same body (ISO 7.6.2).
_BODY_CONTROLS = frozenset({(",", 2), (";", 2), ("|", 2), ("->", 2), ("*->", 2)})


def body_goal(body: Term) -> tuple[Term, Term | None]:
    """``body`` converted to a goal as ISO 7.6.2 does, and its first part that is not callable
    (None when every part is): a variable among the goals of the control constructs becomes
    ``call(V)``, so that it is opaque to cut and bound only when it runs."""
    body = deref(body)
    if type(body) is str:
        return body, None
    stack: list[tuple[Term, bool]] = [(body, False)]
    built: list[Term] = []      # the converted goals, the arguments of a control after it
    while stack:       # iterative: a body may nest deeper than Python recurses
        node, children_done = stack.pop()
        if isinstance(node, Var):
            built.append(Struct("call", (node,)))
        elif isinstance(node, Struct) and (node.name, len(node.args)) in _BODY_CONTROLS:
            left, right = deref(node.args[0]), deref(node.args[1])
            if children_done:
                new_right, new_left = built.pop(), built.pop()
                unchanged = new_left is left and new_right is right
                built.append(node if unchanged else Struct(node.name, (new_left, new_right)))
            else:
                stack.extend(((node, True), (right, False), (left, False)))
        elif isinstance(node, (str, Struct)):
            built.append(node)
        else:
            return body, node
    return built[0], None


class Engine:
    """A Prolog database and the machine that proves goals against it."""

    def __init__(self, output: TextOutput | None = None) -> None:
        self.procedures: dict[tuple[str, int], Procedure] = {}
        self.trail: list[Var] = []
        self.output: TextOutput = output if output is not None else sys.stdout
        #: Called as ``fallback(name, args)`` for a goal with no definition; returns a
        #: generator of solutions, or None to raise the usual existence error.
        self.fallback: Fallback | None = None
        self.inferences = 0
        self._definitions = 0
        #: The operators of this engine's reader and writer: the standard ones, until ``op/3``.
        self.operators = STANDARD.copy()
        #: The Prolog flags (``set_prolog_flag/2``); ``occurs`` is the ``occurs_check`` flag as
        #: ``bind_unify`` takes it: False, True or "error".
        self.flags = PrologFlags()
        self.flags.on_change = self._flag_changed
        self.occurs: bool | str = False
        #: The predicates of the library (library.pl): the solver's, not the user's.
        self.library: frozenset[tuple[str, int]] = frozenset()
        from golog import builtins

        builtins.install(self)

    # database
    def procedure(self, name: str, arity: int) -> Procedure:
        key = (name, arity)
        proc = self.procedures.get(key)
        if proc is None:
            proc = self.procedures[key] = Procedure(name, arity)
        return proc

    def define(self, name: str, arity: int, function: BuiltIn, deterministic: bool = True) -> None:
        """Register a Python built-in: ``function(engine, *args)`` returns a bool when
        deterministic, else an iterator that yields once per solution."""
        proc = self.procedure(name, arity)
        proc.kind = DETERMINISTIC if deterministic else NONDETERMINISTIC
        proc.function = function

    def define_control(self, name: str, arity: int) -> Procedure:
        proc = self.procedure(name, arity)
        proc.kind = CONTROL
        return proc

    def _compile(self, head: Term, body: Term) -> ClauseFunction:
        return compile_clause(head, body, self.procedure, self.procedure("call", 1), self.occurs)

    def _flag_changed(self, name: str) -> None:
        if name != "occurs_check":
            return
        modes: dict[str, bool | str] = {"true": True, "error": "error"}
        self.occurs = modes.get(str(self.flags["occurs_check"]), False)
        for proc in self.procedures.values():     # compiled heads unify as the flag says
            for entry in proc.clauses:
                entry.forget()
            proc.changed()

    def add_clause(self, clause: Term, at_end: bool = True, fresh: bool = False) -> None:
        """Add ``Head :- Body`` (or a fact) to the database: a copy of it, unless it is ``fresh``
        (its variables bound nowhere and its terms shared with nothing, as the reader's are)."""
        if not fresh:
            clause = rename(resolve(clause))
        head: Term = clause
        body: Term = "true"
        if isinstance(clause, Struct) and clause.name == ":-" and len(clause.args) == 2:
            head, body = clause.args
        head = deref(head)
        name, args = goal_parts(head)
        proc = self.procedure(name, len(args))
        if proc.kind != USER:
            raise permission_error("modify", "static_procedure", proc.indicator)
        body, culprit = body_goal(body)
        if culprit is not None:
            raise type_error("callable", culprit)
        entry = ClauseEntry(head, body, first_argument_key(head), self._compile)
        self.mark_defined(proc)
        if at_end:
            proc.clauses.append(entry)
        else:
            proc.clauses.insert(0, entry)
        proc.changed()

    def mark_defined(self, proc: Procedure) -> None:
        if proc.order is None:
            self._definitions += 1
            proc.order = self._definitions

    def remove_clause(self, proc: Procedure, entry: ClauseEntry) -> None:
        proc.clauses = [c for c in proc.clauses if c is not entry]
        proc.changed()

    # solving
    def solve(self, goal: Term, depth_limit: int | None = None) -> Generator[bool, None, None]:
        """Prove ``goal``; yields once per solution with the bindings in place, and undoes
        them when the generator is exhausted or closed."""
        mark = len(self.trail)
        try:
            yield from self._run(*self._called(goal))
        finally:
            undo(self.trail, mark)

    def once(self, goal: Term) -> bool:
        """True when ``goal`` has a solution; its bindings stay in place (on failure, none do)."""
        mark = len(self.trail)
        for _ in self._run(*self._called(goal)):
            return True
        undo(self.trail, mark)
        return False

    def _resolved(self, goal: Term) -> tuple[Procedure, tuple[Term, ...]]:
        """The procedure and arguments of a goal inside a body already converted (``body_goal``)."""
        name, args = goal_parts(goal)
        return self.procedure(name, len(args)), args

    def _called(self, goal: Term) -> tuple[Procedure, tuple[Term, ...]]:
        """The procedure and arguments of ``goal`` called as by ``call/1``: converted to a
        goal first, a type error naming the whole goal when a part of it is not callable."""
        goal = deref(goal)
        if type(goal) is Struct and (goal.name, len(goal.args)) not in _BODY_CONTROLS:
            return self.procedure(goal.name, len(goal.args)), goal.args     # the common case, at once
        if isinstance(goal, Var):
            raise instantiation_error()
        converted, culprit = body_goal(goal)
        if culprit is not None:
            raise type_error("callable", goal)
        return self._resolved(converted)

    def _run(self, proc: Procedure, args: tuple[Any, ...]) -> Iterator[bool]:
        trail = self.trail
        chps: list[Choicepoint] = []
        cont: Continuation = (proc, args, 0, _END)
        while True:
            try:
                while cont is not _END:
                    proc, args, cb, cont = cont
                    kind = proc.kind
                    if kind == USER:
                        self.inferences += 1
                        if not proc.clauses:
                            cont = self._backtrack(chps) if proc.dynamic else \
                                self._undefined(proc, args, chps, cont)
                            if cont is _FAILED:
                                return
                            continue
                        if args:
                            first = args[0]
                            while type(first) is Var:
                                ref = first.ref
                                if ref is None:
                                    break
                                first = ref
                            clauses = proc.candidates(first)
                        else:
                            clauses = proc.candidates(None)
                        mark = len(trail)
                        height = len(chps)
                        count = len(clauses)
                        for i in range(count):
                            new = clauses[i](args, trail, cont, height)
                            if new is not None:
                                if i + 1 < count:
                                    chps.append([_CLAUSES, mark, args, clauses, i + 1, cont, height])
                                cont = new
                                break
                            undo(trail, mark)
                        else:
                            cont = self._backtrack(chps)
                            if cont is _FAILED:
                                return
                    elif kind == DETERMINISTIC:
                        mark = len(trail)
                        if not proc.function(self, *args):
                            undo(trail, mark)
                            cont = self._backtrack(chps)
                            if cont is _FAILED:
                                return
                    elif kind == NONDETERMINISTIC:
                        generator = iter(proc.function(self, *args))
                        chps.append([_GENERATOR, len(trail), generator, cont])
                        cont = self._next_from_generator(chps)
                        if cont is _FAILED:
                            return
                    else:
                        cont = _CONTROLS[proc.name, proc.arity](self, args, cb, cont, chps)
                        if cont is _FAILED:
                            cont = self._backtrack(chps)
                            if cont is _FAILED:
                                return
                yield True
                cont = self._backtrack(chps)
                if cont is _FAILED:
                    return
            except PrologError as error:
                cont = self._handle(error, chps)
            except RecursionError:
                raise resource_error("memory") from None
            except Exception as error:  # a Python built-in or procedure that raised
                from golog.errors import system_error

                cont = self._handle(system_error(proc.name, proc.arity, error), chps)

    def _undefined(self, proc: Procedure, args: tuple[Term, ...], chps: list[Choicepoint],
                   cont: Continuation) -> Continuation:
        if self.fallback is not None:
            solutions = self.fallback(proc.name, args)
            if solutions is not None:
                chps.append([_GENERATOR, len(self.trail), iter(solutions), cont])
                return self._next_from_generator(chps)
        unknown = self.flags["unknown"]          # ISO 7.7.7: error, fail, or warn and fail
        if unknown == "error":
            raise existence_error("procedure", proc.indicator)
        if unknown == "warning":
            print(f"warning: unknown procedure {proc.name}/{proc.arity} (the unknown flag is warning: "
                  f"the call fails)", file=sys.stderr)
        return self._backtrack(chps)

    def _next_from_generator(self, chps: list[Choicepoint]) -> Continuation:
        """Resume the generator on top of the choicepoint stack; it undoes its own bindings
        between solutions, the machine only what the continuation bound after a solution."""
        entry = chps[-1]
        for _ in entry[2]:
            entry[1] = len(self.trail)
            return entry[3]
        chps.pop()
        return self._backtrack(chps)

    def _backtrack(self, chps: list[Choicepoint]) -> Continuation:
        trail = self.trail
        while chps:
            entry = chps[-1]
            kind = entry[0]
            undo(trail, entry[1])
            if kind == _CLAUSES:
                _, mark, args, clauses, start, cont, height = entry
                count = len(clauses)
                for i in range(start, count):
                    new = clauses[i](args, trail, cont, height)
                    if new is not None:
                        if i + 1 < count:
                            entry[4] = i + 1
                        else:
                            chps.pop()
                        return new
                    undo(trail, mark)
                chps.pop()
            elif kind == _GENERATOR:
                for _ in entry[2]:
                    entry[1] = len(trail)
                    return entry[3]
                chps.pop()
            elif kind == _ALTERNATIVE:
                chps.pop()
                _, _, proc, args, cb, cont = entry
                alternative: Continuation = (proc, args, cb, cont)
                return alternative
            elif kind == _REACTIVATE:
                entry[2][6] = True
                chps.pop()
            else:  # a catch frame or a disabled alternative
                chps.pop()
        return _FAILED

    def _handle(self, error: PrologError, chps: list[Choicepoint]) -> Continuation:
        ball = error.term
        while chps:
            entry = chps.pop()
            if entry[0] == _CATCH and entry[6]:
                undo(self.trail, entry[1])
                mark = len(self.trail)
                if bind_unify(entry[2], ball, self.trail, bool(self.occurs)):   # a catcher fails, never raises
                    _, _, _, recovery, cb, cont, _ = entry
                    proc, args = self._called(recovery)
                    return (proc, args, cb, cont)
                undo(self.trail, mark)
            elif entry[0] == _GENERATOR:
                close = getattr(entry[2], "close", None)
                if close:
                    close()
        raise error

    # helpers for built-ins
    def sub_solutions(self, goal: Term) -> Generator[bool, None, None]:
        """Solutions of ``goal`` in a sub-machine (findall, forall, ...); bindings are undone."""
        mark = len(self.trail)
        try:
            yield from self._run(*self._called(goal))
        finally:
            undo(self.trail, mark)

    def undo(self, mark: int) -> None:
        undo(self.trail, mark)

    def unify(self, a: Term, b: Term) -> bool:
        """Unify, keeping the bindings on success and undoing partial ones on failure."""
        mark = len(self.trail)
        if bind_unify(a, b, self.trail, self.occurs):
            return True
        undo(self.trail, mark)
        return False

    def write(self, text: str) -> None:
        self.output.write(text)


def _no_function(engine: Engine, *args: Term) -> NoReturn:
    raise TypeError("a user procedure or control construct has no Python function")


# The two sentinels are only ever compared by identity, never unpacked: typed as continuations so
# that the machine's loops need no check (the casts run once, at import).
_FAILED = cast(Continuation, object())
#: The empty continuation: reaching it is a solution.
_END = cast(Continuation, ("$end",))


# control constructs: each takes (engine, args, cb, cont, chps) and returns the new continuation

def _call_goal(engine: Engine, goal: Term, cont: Continuation, barrier: int) -> Continuation:
    """The frame that calls ``goal`` as ``call/1`` does (converted, cut local to it)."""
    proc, args = engine._called(goal)
    return (proc, args, barrier, cont)


def _body_frame(engine: Engine, goal: Term, cont: Continuation, barrier: int) -> Continuation:
    """The frame of a goal of a converted body."""
    proc, args = engine._resolved(goal)
    return (proc, args, barrier, cont)


def _conjunction(engine: Engine, args: tuple[Any, ...], cb: int, cont: Continuation,
        chps: list[Choicepoint]) -> Continuation:
    first, second = args
    proc2, args2 = engine._resolved(second)
    proc1, args1 = engine._resolved(first)
    return (proc1, args1, cb, (proc2, args2, cb, cont))


def _disjunction(engine: Engine, args: tuple[Any, ...], cb: int, cont: Continuation,
        chps: list[Choicepoint]) -> Continuation:
    left, right = deref(args[0]), args[1]
    proc_r, args_r = engine._resolved(right)
    height = len(chps)
    if isinstance(left, Struct) and len(left.args) == 2 and left.name in ("->", "*->"):
        condition, then = left.args
        entry = [_ALTERNATIVE, len(engine.trail), proc_r, args_r, cb, cont]
        chps.append(entry)
        proc_t, args_t = engine._resolved(then)
        after: Continuation
        if left.name == "->":
            after = (_CUT_TO, (height,), cb, (proc_t, args_t, cb, cont))
        else:
            after = (_SOFT_CUT, (entry,), cb, (proc_t, args_t, cb, cont))
        return _body_frame(engine, condition, after, len(chps))
    chps.append([_ALTERNATIVE, len(engine.trail), proc_r, args_r, cb, cont])
    return _body_frame(engine, left, cont, cb)


def _if_then(engine: Engine, args: tuple[Any, ...], cb: int, cont: Continuation,
        chps: list[Choicepoint]) -> Continuation:
    return _disjunction(engine, (Struct("->", args), "fail"), cb, cont, chps)


def _soft_if_then(engine: Engine, args: tuple[Any, ...], cb: int, cont: Continuation,
        chps: list[Choicepoint]) -> Continuation:
    return _disjunction(engine, (Struct("*->", args), "fail"), cb, cont, chps)


def _negation(engine: Engine, args: tuple[Any, ...], cb: int, cont: Continuation,
        chps: list[Choicepoint]) -> Continuation:
    height = len(chps)
    chps.append([_ALTERNATIVE, len(engine.trail), engine.procedure("true", 0), (), cb, cont])
    after = (_CUT_TO, (height,), cb, (engine.procedure("fail", 0), (), cb, _END))
    return _call_goal(engine, args[0], after, len(chps))


def _cut(engine: Engine, args: tuple[Any, ...], cb: int, cont: Continuation,
        chps: list[Choicepoint]) -> Continuation:
    del chps[cb:]
    return cont


def _cut_to(engine: Engine, args: tuple[Any, ...], cb: int, cont: Continuation,
        chps: list[Choicepoint]) -> Continuation:
    del chps[args[0]:]
    return cont


def _soft_cut(engine: Engine, args: tuple[Any, ...], cb: int, cont: Continuation,
        chps: list[Choicepoint]) -> Continuation:
    args[0][0] = _DEAD
    return cont


def _call(engine: Engine, args: tuple[Any, ...], cb: int, cont: Continuation,
        chps: list[Choicepoint]) -> Continuation:
    goal = deref(args[0])
    if len(args) > 1:
        name, goal_args = goal_parts(goal)
        goal = Struct(name, tuple(goal_args) + tuple(args[1:]))
    return _call_goal(engine, goal, cont, len(chps))


def _catch(engine: Engine, args: tuple[Any, ...], cb: int, cont: Continuation,
        chps: list[Choicepoint]) -> Continuation:
    goal, catcher, recovery = args
    entry = [_CATCH, len(engine.trail), catcher, recovery, cb, cont, True]
    chps.append(entry)
    return _call_goal(engine, goal, (_EXIT_CATCH, (entry,), cb, cont), len(chps))


def _exit_catch(engine: Engine, args: tuple[Any, ...], cb: int, cont: Continuation,
        chps: list[Choicepoint]) -> Continuation:
    entry = args[0]
    entry[6] = False
    chps.append([_REACTIVATE, len(engine.trail), entry])
    return cont


def _throw(engine: Engine, args: tuple[Any, ...], cb: int, cont: Continuation,
        chps: list[Choicepoint]) -> Continuation:
    ball = deref(args[0])
    if isinstance(ball, Var):
        raise instantiation_error()
    raise PrologError(rename(resolve(ball)))


_CUT_TO = Procedure("$cut_to", 1, CONTROL)
_SOFT_CUT = Procedure("$soft_cut", 1, CONTROL)
_EXIT_CATCH = Procedure("$exit_catch", 1, CONTROL)

_CONTROLS: dict[tuple[str, int], Control] = {
    (",", 2): _conjunction,
    (";", 2): _disjunction,
    ("|", 2): _disjunction,
    ("->", 2): _if_then,
    ("*->", 2): _soft_if_then,
    ("\\+", 1): _negation,
    ("not", 1): _negation,
    ("!", 0): _cut,
    ("$cut_to", 1): _cut_to,
    ("$soft_cut", 1): _soft_cut,
    ("$exit_catch", 1): _exit_catch,
    ("catch", 3): _catch,
    ("throw", 1): _throw,
    **{("call", n): _call for n in range(1, 9)},
}


def install_controls(engine: Engine) -> None:
    for name, arity in _CONTROLS:
        if not name.startswith("$"):
            engine.define_control(name, arity)


__all__ = ["Engine", "Procedure", "PrologError", "String", "NIL"]
