"""Compiling clauses into Python functions.

A clause ``H :- B1, ..., Bn`` becomes a function ``try_clause(args, trail, cont, cb)`` that
unifies the head with the call's arguments (binding destructively, recording bindings on
``trail``) and returns the new continuation ``(proc, args, cb, (..., cont))`` with the body
goals pushed, or None when the head does not match. The generated source only ever refers to
the clause's constants and procedures by index (``K[i]``, ``P[i]``): no text of the knowledge
base is ever evaluated.
"""

from __future__ import annotations

import functools
import textwrap
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

from golog.terms import Struct, Term, Var, bind_unify, check_occurs, deref

if TYPE_CHECKING:
    from golog.engine import ClauseFunction, Procedure


class _Emitter:
    def __init__(self, occurs_check: bool | str = False) -> None:
        #: The ``occurs_check`` flag as ``bind_unify`` takes it: a binding of the head checks it.
        self.occurs_check = occurs_check
        self.lines: list[str] = []
        self.constants: list[Term] = []
        self.procedures: list[Procedure] = []
        self.names: dict[int, str] = {}   # id(Var) -> local name
        self.counter = 0

    def emit(self, depth: int, line: str) -> None:
        self.lines.append("    " * depth + line)

    def const(self, value: Term) -> str:
        self.constants.append(value)
        return f"K[{len(self.constants) - 1}]"

    def proc(self, procedure: Procedure) -> str:
        self.procedures.append(procedure)
        return f"P[{len(self.procedures) - 1}]"

    def local(self, prefix: str) -> str:
        self.counter += 1
        return f"{prefix}{self.counter}"


def _deref_lines(em: _Emitter, depth: int, x: str) -> None:
    em.emit(depth, f"while type({x}) is Var:")
    em.emit(depth + 1, f"_r = {x}.ref")
    em.emit(depth + 1, "if _r is None: break")
    em.emit(depth + 1, f"{x} = _r")


def _variable(em: _Emitter, var: Var, depth: int) -> str:
    """The local of ``var``, created here when it first occurs."""
    name = em.names.get(id(var))
    if name is None:
        name = em.names[id(var)] = em.local("v")
        em.emit(depth, f"{name} = Var({var.name!r})" if _plain_name(var.name) else f"{name} = Var()")
    return name


def _build(em: _Emitter, term: Term, depth: int) -> str:
    """An expression for ``term``: a constant where it is ground, else a local that statements
    build, one statement a compound (children first), first-occurrence variables created
    beforehand. Statements, not one nested expression: a term may nest deeper than Python
    parses, and the walk is iterative for the same reason."""
    term = deref(term)
    if isinstance(term, Var):
        return _variable(em, term, depth)
    if not isinstance(term, Struct):
        return em.const(term)
    ground: dict[int, bool] = {}          # id of each compound subterm -> whether it is ground
    order: list[Struct] = []              # the compound subterms, children before parents
    stack: list[tuple[Struct, bool]] = [(term, False)]
    while stack:
        node, children_done = stack.pop()
        if children_done:
            ground[id(node)] = all(not isinstance(a, Var) and (not isinstance(a, Struct) or ground[id(a)])
                                   for a in map(deref, node.args))
            order.append(node)
            continue
        if id(node) in ground:
            continue
        ground[id(node)] = False          # seen (a subterm shared within the term is walked once)
        stack.append((node, True))
        stack.extend((a, False) for a in map(deref, reversed(node.args)) if isinstance(a, Struct))
    built: dict[int, str] = {}
    for node in order:
        if ground[id(node)]:
            continue
        parts = []
        for arg in map(deref, node.args):
            if isinstance(arg, Var):
                parts.append(_variable(em, arg, depth))
            elif isinstance(arg, Struct) and not ground[id(arg)]:
                parts.append(built[id(arg)])
            else:
                parts.append(em.const(arg))
        local = built[id(node)] = em.local("t")
        em.emit(depth, f"{local} = Struct({em.const(node.name)}, ({', '.join(parts)},))")
    return em.const(term) if ground[id(term)] else built[id(term)]


def _plain_name(name: str | None) -> bool:
    return isinstance(name, str) and name.isidentifier()


#: Levels of a head argument matched by code of their own; deeper subterms are built and unified
#: with the general unification (the code nests a level a subterm, and Python allows a hundred).
HEAD_LEVELS = 8


def _head_arg(em: _Emitter, term: Term, x: str, depth: int, level: int = 0) -> None:
    """Code that unifies the clause term ``term`` with the runtime term held in local ``x``."""
    term = deref(term)
    if isinstance(term, Var):
        name = em.names.get(id(term))
        if name is None:
            em.names[id(term)] = x
        else:
            em.emit(depth, f"if not unify({name}, {x}, trail): return None")
        return
    if level >= HEAD_LEVELS and isinstance(term, Struct):
        em.emit(depth, f"if not unify({x}, {_build(em, term, depth)}, trail): return None")
        return
    _deref_lines(em, depth, x)
    if not isinstance(term, Struct):
        k = em.const(term)
        em.emit(depth, f"if type({x}) is Var:")
        em.emit(depth + 1, f"{x}.ref = {k}; trail.append({x})")
        em.emit(depth, f"elif type({x}) is not type({k}) or {x} != {k}: return None")
        return
    # Both branches below must bind the same locals: write mode first creates every variable
    # that first occurs inside ``term``; read mode assigns them from the runtime subterms.
    before = set(em.names)
    saved = dict(em.names)
    em.emit(depth, f"if type({x}) is Var:")
    built = _build(em, term, depth + 1)
    if em.occurs_check:     # the term built may hold the variable (`p(X, f(X))` called as `p(Y, Y)`)
        em.emit(depth + 1, f"if occurs({x}, {built}): return None")
    em.emit(depth + 1, f"{x}.ref = {built}; trail.append({x})")
    write_names = em.names
    em.names = saved
    name_k = em.const(term.name)
    em.emit(depth, f"elif type({x}) is Struct and {x}.name == {name_k} and len({x}.args) == {len(term.args)}:")
    subs = [em.local("s") for _ in term.args]
    em.emit(depth + 1, f"{', '.join(subs)}{',' if len(subs) == 1 else ''} = {x}.args")
    for sub, arg in zip(subs, term.args):
        _head_arg(em, arg, sub, depth + 1, level + 1)
    # Align locals: a variable first seen here may have different names in the two branches.
    for key, read_name in em.names.items():
        write_name = write_names.get(key)
        if key not in before and write_name is not None and write_name != read_name:
            em.emit(depth + 1, f"{write_name} = {read_name}")
    em.names = {**em.names, **{k: v for k, v in write_names.items() if k not in before}}
    em.emit(depth, "else: return None")


def flatten_conjunction(body: Term) -> list[Term]:
    """The goals of a body ``A, (B, C)`` as ``[A, B, C]``; ``true`` is dropped."""
    goals: list[Term] = []
    stack = [body]
    while stack:
        goal = deref(stack.pop())
        if isinstance(goal, Struct) and goal.name == "," and len(goal.args) == 2:
            stack.append(goal.args[1])
            stack.append(goal.args[0])
        elif goal != "true":
            goals.append(goal)
    return goals


@functools.lru_cache(maxsize=4096)
def _clause_maker(source: str, occurs_check: bool | str = False
                  ) -> Callable[[tuple[Term, ...], tuple[Procedure, ...]], ClauseFunction]:
    """Clauses of the same shape (a table of facts) share one code object: the function returned
    makes a clause's function from its constants ``K`` and procedures ``P``. They reach it as a
    closure's cells, cheaper than a namespace dictionary for each clause. ``occurs_check`` is
    the mode the head's unifications check in."""
    unify = functools.partial(bind_unify, occurs_check=occurs_check) if occurs_check else bind_unify
    namespace: dict[str, Any] = {"Var": Var, "Struct": Struct, "unify": unify,
                                 "occurs": functools.partial(check_occurs, mode=occurs_check)}
    maker = "def make(K, P):\n" + textwrap.indent(source, "    ") + "\n    return try_clause\n"
    exec(compile(maker, "<golog clause>", "exec"), namespace)  # noqa: S102 - generated code
    return namespace["make"]


def compile_clause(head: Term, body: Term, resolve_procedure: Callable[[str, int], Procedure],
                   call_procedure: Procedure, occurs_check: bool | str = False) -> ClauseFunction:
    """The Python function for clause ``head :- body``.

    ``resolve_procedure(name, arity)`` gives the procedure object for a body goal;
    ``call_procedure`` is the procedure of ``call/1`` used for variable goals; the head
    unifies with the occurs check when ``occurs_check`` is True (fails) or ``"error"`` (raises).
    """
    em = _Emitter(occurs_check)
    head = deref(head)
    args = head.args if isinstance(head, Struct) else ()
    em.emit(0, "def try_clause(args, trail, cont, cb):")
    if args:
        locals_ = [f"a{i}" for i in range(len(args))]
        em.emit(1, f"{', '.join(locals_)}{',' if len(args) == 1 else ''} = args")
        for local, arg in zip(locals_, args):
            _head_arg(em, arg, local, 1)
    goals = flatten_conjunction(body)
    frames: list[tuple[str, str]] = []
    for goal in goals:
        if isinstance(goal, Var):
            frames.append((em.proc(call_procedure), f"({_build(em, goal, 1)},)"))
            continue
        if not isinstance(goal, (str, Struct)):   # checked first: a number has no name
            from golog.errors import type_error

            raise type_error("callable", goal)
        name, goal_args = (goal, ()) if isinstance(goal, str) else (goal.name, goal.args)
        proc = em.proc(resolve_procedure(name, len(goal_args)))
        built = [_build(em, a, 1) for a in goal_args]
        frames.append((proc, "(" + "".join(f"{b}, " for b in built) + ")"))
    # The continuation, last goal first: a statement a goal (a body may be long).
    if not frames:
        em.emit(1, "return cont")
    for i, (proc, built_args) in enumerate(reversed(frames)):
        rest = "cont" if i == 0 else "c"
        em.emit(1, f"{'return' if i == len(frames) - 1 else 'c ='} ({proc}, {built_args}, cb, {rest})")
    return _clause_maker("\n".join(em.lines), occurs_check)(tuple(em.constants), tuple(em.procedures))
