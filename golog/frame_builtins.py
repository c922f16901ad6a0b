"""The Golog primitives as built-in predicates, so that knowledge can be written as ``:-``
directives in the original style and changed from the frame browser."""

from __future__ import annotations

import functools
from collections.abc import Callable, Iterable, Iterator
from pathlib import Path
from typing import TYPE_CHECKING, Any, TypeVar

from golog.errors import golog_error, instantiation_error
from golog.frames import FrameError, FrameStore
from golog.terms import Term, Var, deref, list_items, make_list

if TYPE_CHECKING:
    from golog.engine import Engine
    from golog.kb import KnowledgeBase

R = TypeVar("R")


def _frame_errors(function: Callable[..., R]) -> Callable[..., R]:
    @functools.wraps(function)
    def wrapped(*args: Any) -> R:
        try:
            return function(*args)
        except FrameError as error:
            raise golog_error(str(error)) from None

    return wrapped


def _frame_errors_in_generator(function: Callable[..., Iterable[bool]]) -> Callable[..., Iterator[bool]]:
    @functools.wraps(function)
    def wrapped(*args: Any) -> Iterator[bool]:
        try:
            yield from function(*args)
        except FrameError as error:
            raise golog_error(str(error)) from None

    return wrapped


def _succeeding(operation: Callable[..., None]) -> Callable[..., bool]:
    """A built-in that runs a frame operation returning nothing (it raises when it cannot be
    done) and succeeds."""
    def run(e: Engine, *args: Term) -> bool:
        operation(*args)
        return True

    return run


def _list(term: Term) -> list[Term]:
    items = list_items(term)
    if items is None:
        if isinstance(deref(term), Var):
            raise instantiation_error()
        raise golog_error("expected a list of values")
    return items


def install(kb: KnowledgeBase) -> None:
    store, engine = kb.frames, kb.engine

    def det(name: str, arity: int, function: Callable[..., bool]) -> None:
        engine.define(name, arity, _frame_errors(function))

    def nondet(name: str, arity: int, function: Callable[..., Iterable[bool]]) -> None:
        engine.define(name, arity, _frame_errors_in_generator(function), deterministic=False)

    def unify_solutions(pairs: Iterable[tuple[Term, Term]]) -> Iterator[bool]:
        for target, value in pairs:
            mark = len(engine.trail)
            if engine.unify(target, value):
                yield True
            engine.undo(mark)

    det("new_frame", 1, lambda e, f: store.new_frame(f) is not None)
    det("delete_frame", 1, _succeeding(store.delete_frame))
    nondet("frame", 1, lambda e, f: unify_solutions((f, name) for name in list(store.frames)))
    det("frame_exists", 1, lambda e, f: store.exists(f))
    det("new_slot", 2, _succeeding(store.new_slot))
    det("new_slot", 3, _succeeding(store.new_slot))
    det("delete_slot", 2, _succeeding(store.delete_slot))
    det("new_value", 3, lambda e, f, s, v: store.new_value(f, s, v))
    det("add_value", 3, lambda e, f, s, v: store.add_value(f, s, v))
    det("new_values", 3, lambda e, f, s, vs: store.new_values(f, s, _list(vs), replace=True))
    det("add_values", 3, lambda e, f, s, vs: store.new_values(f, s, _list(vs), replace=False))
    det("delete_value", 3, lambda e, f, s, v: store.delete_value(f, s, v))
    det("delete_values", 2, lambda e, f, s: store.delete_values(f, s))

    def get_value(e: Engine, f: Term, s: Term, v: Term) -> bool:
        value = store.get_value(f, s)
        return value is not None and e.unify(v, value)

    def get_values(e: Engine, f: Term, s: Term, vs: Term) -> bool:
        values = store.get_values(f, s)
        return values is not None and e.unify(vs, make_list(values))

    det("get_value", 3, get_value)
    det("get_values", 3, get_values)
    det("get_local_slots", 2, lambda e, f, items: e.unify(items, make_list(store.local_slots(f))))
    det("get_all_slots", 2, lambda e, f, items: e.unify(items, make_list([s for s, _ in store.all_slots(f)])))
    det("slot_origin", 3, lambda e, f, s, o: e.unify(o, _origin(store, f, s)))

    def is_a(e: Engine, f: Term, c: Term) -> Iterator[bool]:
        f = deref(f)
        frames = [f] if isinstance(f, str) else list(store.frames)
        for name in frames:
            for ancestor in _ancestors(store, name):
                mark = len(e.trail)
                if e.unify(f, name) and e.unify(c, ancestor):
                    yield True
                e.undo(mark)

    nondet("is_a", 2, is_a)

    det("new_relation", 4, lambda e, r, t, sr, i: store.new_relation(r, t, sr, i) is not None)
    det("delete_relation", 1, _succeeding(store.delete_relation))

    def relation(e: Engine, r: Term, t: Term, sr: Term, i: Term) -> Iterator[bool]:
        for rel in list(store.relations.values()):
            mark = len(e.trail)
            if e.unify(r, rel.name) and e.unify(t, "transitive" if rel.transitive else "intransitive") \
                    and e.unify(sr, rel.restriction.to_term()) and e.unify(i, rel.inverse or "nil"):
                yield True
            e.undo(mark)

    nondet("relation", 4, relation)
    det("new_demon", 6, _succeeding(functools.partial(store.new_demon, replace=True)))
    det("add_demon", 6, _succeeding(functools.partial(store.new_demon, replace=False)))
    det("remove_demons", 2, _succeeding(store.remove_demons))
    def demons(enabled: bool) -> Callable[[Engine], bool]:
        def switch(e: Engine) -> bool:
            store.demons_enabled = enabled
            return True

        return switch

    det("enable_demons", 0, demons(True))
    det("disable_demons", 0, demons(False))

    nondet("call_method", 2, lambda e, f, s: store.call_method(f, s, []))
    nondet("call_method", 3, lambda e, f, s, args: store.call_method(f, s, _list(args)))
    for n in range(4):
        nondet(f"call_method_{n}", 2 + n, lambda e, f, s, *args: store.call_method(f, s, list(args)))

    def show_frame(e: Engine, f: Term) -> bool:
        e.write(kb.show_frame(f) + "\n")
        return True

    det("show_frame", 1, show_frame)

    # The only built-ins with effects outside the knowledge base: kb.check_file_access decides
    # whether the load whose directives call them may.
    def consulting(builtin: str) -> Callable[[Engine, Term], bool]:
        def consult(e: Engine, path: Term) -> bool:
            from golog.kb import LoadError
            from golog.reader import GologSyntaxError

            try:
                kb.consult(_path(path), builtin)
            except (LoadError, GologSyntaxError) as error:
                raise golog_error(str(error)) from None
            return True

        return consult

    def save(e: Engine, path: Term) -> bool:
        target = Path(_path(path))
        kb.check_file_access("save_knowledge_base/1", "write", target)
        try:
            kb.save(target)
        except OSError as error:
            raise golog_error(f"cannot save {target}: {error.strerror}") from None
        return True

    det("save_knowledge_base", 1, save)
    det("load_knowledge_base", 1, consulting("load_knowledge_base/1"))
    det("consult", 1, consulting("consult/1"))


def _path(term: Term) -> str:
    from golog.builtins import _text_of

    return _text_of(term)


def _origin(store: FrameStore, frame: Term, slot: Term) -> str:
    for name, origin in store.all_slots(frame):
        if name == deref(slot):
            return origin
    raise FrameError(f"frame {deref(frame)} has no slot {deref(slot)}")


def _ancestors(store: FrameStore, name: str) -> list[str]:
    """The frame and every frame it reaches through ``isa``, nearest first."""
    result: list[str] = []
    queue = [name]
    while queue:
        current = queue.pop(0)
        if current in result or current not in store.frames:
            continue
        result.append(current)
        queue.extend(v for v in store.frames[current].slots.get("isa", ()) if isinstance(v, str))
    return result

