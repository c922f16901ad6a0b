"""Frames, relations, inheritance, demons and methods (the Golog frame engine of seed 001).

A frame is a named object with multi-valued slots; classes and instances are both frames.
Every relation is an inheritance channel: it is transitive or not, it lets all, none, an
inclusion list or all but an exclusion list of the related frame's slots through, and it may
have an inverse that the store keeps in step. Slot lookup follows the original engine (see
docs/golog.md): local slots; then transitive relations, recursively, parents in alphabetical
order, depth first; then one hop through an intransitive relation, after which only transitive
relations are followed. The first frame on the path that has the slot gives it; its values come
from the first frame on the path that has values for it.

Procedures (methods and demons) are called through ``call(name, args)``, supplied by the
knowledge base, which yields once per solution with the bindings in place.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field

from golog.errors import GologError
from golog.terms import NIL, Struct, Term, Var, deref, resolve, same_term, unify

ACCESS = ("if_read", "if_write", "if_delete", "if_execute")
WHEN = ("before", "after")
EFFECT = ("side_effect", "alter_value")
RESERVED_SLOTS = ("demons",)


class FrameError(GologError):
    """A frame operation that cannot be done; the store is left as it was."""


@dataclass(frozen=True)
class Restriction:
    """Which slots of a related frame a relation lets through."""

    kind: str                      # all | none | inclusion | exclusion
    slots: tuple[str, ...] = ()

    def lets_through(self, slot: str) -> bool:
        if self.kind == "all":
            return True
        if self.kind == "none":
            return False
        if self.kind == "inclusion":
            return slot in self.slots
        return slot not in self.slots

    def to_term(self) -> Term:
        from golog.terms import make_list

        if self.kind in ("all", "none"):
            return self.kind
        return Struct(self.kind, (make_list(self.slots),))


@dataclass
class Relation:
    name: str
    transitive: bool
    restriction: Restriction
    inverse: str | None
    implicit: bool = False    # created only as the inverse of another declaration

    def same_inheritance(self, other: Relation) -> bool:
        return (self.transitive, self.restriction, self.inverse) == \
            (other.transitive, other.restriction, other.inverse)


@dataclass(frozen=True)
class Demon:
    procedure: str
    access: str
    when: str
    effect: str

    def to_term(self, slot: str) -> Term:
        return Struct("demon", (slot, self.procedure, self.access, self.when, self.effect))


@dataclass
class Frame:
    name: str
    slots: dict[str, list[Term]] = field(default_factory=dict)     # local slots, in order
    demons: dict[str, list[Demon]] = field(default_factory=dict)


def _contains(values: list[Term], value: Term) -> bool:
    return any(same_term(v, value) for v in values)


@dataclass
class _Read:
    """What a read through the demons gives: the first value, or all of them."""

    value: Term = "nil"
    values: list[Term] = field(default_factory=list)


class FrameStore:
    """All frames and relations of a knowledge base."""

    def __init__(self, call: Callable[[str, tuple[Term, ...]], Iterator[bool]] | None = None) -> None:
        self.frames: dict[str, Frame] = {}
        self.relations: dict[str, Relation] = {}
        self.call = call
        self.demons_enabled = True
        self._log: list[Callable[[], object]] = []
        self._depth = 0
        #: Incremented on every change, so that derived views can be cached.
        self.version = 0

    # transactions: every public operation is all or nothing
    @contextmanager
    def transaction(self) -> Iterator[None]:
        savepoint = len(self._log)
        self._depth += 1
        try:
            yield
        except BaseException:
            while len(self._log) > savepoint:
                self._log.pop()()
            raise
        finally:
            self._depth -= 1
            if self._depth == 0:
                self._log.clear()

    def _record(self, undo: Callable[[], object]) -> None:
        self.version += 1
        if self._depth:
            self._log.append(undo)

    def _set_values(self, frame: Frame, slot: str, values: list[Term] | None) -> None:
        old = frame.slots.get(slot)      # None when the frame had no such slot
        order = list(frame.slots)

        def restore() -> None:
            if old is not None:
                frame.slots[slot] = old
                if list(frame.slots) != order:   # keep the original slot order
                    frame.slots = {name: frame.slots[name] for name in order if name in frame.slots}
            else:
                frame.slots.pop(slot, None)

        self._record(restore)
        if values is None:
            frame.slots.pop(slot, None)
        else:
            frame.slots[slot] = values

    # frames
    def frame(self, name: Term) -> Frame:
        name = deref(name)
        found = self.frames.get(name) if isinstance(name, str) else None
        if found is None:
            raise FrameError(f"unknown frame {_show(name)}")
        return found

    def exists(self, name: Term) -> bool:
        name = deref(name)
        return isinstance(name, str) and name in self.frames

    def new_frame(self, name: str) -> Frame:
        name = _atom(name, "frame name")
        if name in self.frames:
            raise FrameError(f"frame {name} already exists")
        frame = self.frames[name] = Frame(name)
        self._record(lambda: self.frames.pop(name, None))
        return frame

    def slot_names(self) -> set[str]:
        """Every slot name some frame has, and every relation name."""
        if getattr(self, "_names_version", None) != self.version:
            names = set(self.relations)
            for frame in self.frames.values():
                names.update(frame.slots)
            self._names, self._names_version = names, self.version
        return self._names

    def delete_frame(self, name: str) -> None:
        with self.transaction():
            frame = self.frame(name)
            for slot in list(frame.slots):
                if slot in self.relations:
                    self._unlink_all(frame, slot)
            for other in self.frames.values():
                for slot, values in list(other.slots.items()):
                    if slot in self.relations and _contains(values, frame.name):
                        self._set_values(other, slot, [v for v in values if v != frame.name])
            self.frames.pop(frame.name)
            self._record(lambda: self.frames.__setitem__(frame.name, frame))

    # relations
    def new_relation(self, name: Term, transitivity: Term, restriction: Term, inverse: Term) -> Relation:
        name = _atom(name, "relation name")
        transitivity = deref(transitivity)
        if transitivity not in ("transitive", "intransitive"):
            raise FrameError(f"relation {name}: transitivity must be transitive or intransitive, not {_show(transitivity)}")
        relation = Relation(name, transitivity == "transitive", _restriction(restriction, name),
                            None if deref(inverse) in ("nil", "none", None) else _atom(inverse, "inverse"))
        with self.transaction():
            existing = self.relations.get(name)
            if existing is not None and not existing.implicit:
                if not existing.same_inheritance(relation):
                    raise FrameError(f"relation {name} is already declared with other inheritance "
                                     f"({_describe_relation(existing)})")
                return existing
            if existing is None:
                self._refuse_data_slot(name)
            self._put_relation(relation)
            if relation.inverse is not None:
                partner = self.relations.get(relation.inverse)
                if partner is None:
                    self._refuse_data_slot(relation.inverse)
                    self._put_relation(Relation(relation.inverse, False, Restriction("none"), name, implicit=True))
                elif partner.inverse not in (None, name) and not partner.implicit:
                    raise FrameError(f"relation {name}: its inverse {relation.inverse} is the inverse of "
                                     f"{partner.inverse}")
            return relation

    def _refuse_data_slot(self, name: str) -> None:
        for frame in self.frames.values():
            if frame.slots.get(name):
                raise FrameError(f"cannot declare relation {name}: frame {frame.name} holds data in a slot of that name")

    def _put_relation(self, relation: Relation) -> None:
        old = self.relations.get(relation.name)

        def restore() -> None:
            if old is None:
                self.relations.pop(relation.name, None)
            else:
                self.relations[relation.name] = old

        self._record(restore)
        self.relations[relation.name] = relation

    def delete_relation(self, name: Term) -> None:
        name = _atom(name, "relation name")
        if name not in self.relations:
            raise FrameError(f"unknown relation {name}")
        for frame in self.frames.values():
            if frame.slots.get(name):
                raise FrameError(f"relation {name} is still used by frame {frame.name}")
        with self.transaction():
            relation = self.relations[name]
            self._record(lambda: self.relations.__setitem__(name, relation))
            del self.relations[name]

    # lookup
    def slot_path(self, frame_name: Term, slot: str) -> list[str] | None:
        """The frames from ``frame_name`` to the one that has ``slot``, or None."""
        frame = self.frame(frame_name)
        return self._search(frame, slot, Restriction("all"), True, (frame.name,))

    def _search(self, frame: Frame, slot: str, restriction: Restriction, may_hop: bool,
                path: tuple[str, ...]) -> list[str] | None:
        if slot in frame.slots and restriction.lets_through(slot):
            return list(path)
        for transitive in (True, False) if may_hop else (True,):
            for parent, relation in self._parents(frame, slot, restriction, transitive):
                if parent in path:
                    continue
                found = self._search(self.frames[parent], slot, relation.restriction,
                                     may_hop and transitive, path + (parent,))
                if found is not None:
                    return found
        return None

    def _parents(self, frame: Frame, slot: str, restriction: Restriction, transitive: bool) -> list[tuple[str, Relation]]:
        parents: list[tuple[str, Relation]] = []
        for name, values in frame.slots.items():
            relation = self.relations.get(name)
            if relation is None or relation.transitive != transitive or relation.inverse == slot \
                    or not restriction.lets_through(name):
                continue
            parents.extend((v, relation) for v in values if isinstance(v, str) and v in self.frames)
        parents.sort(key=lambda pair: (pair[0], pair[1].name))
        return parents

    def _found(self, frame_name: Term, slot: Term) -> tuple[list[str], list[Term], list[Demon]] | None:
        slot = _atom(slot, "slot name")
        path = self.slot_path(frame_name, slot)
        if path is None:
            return None
        values: list[Term] = []
        for name in path:
            local = self.frames[name].slots.get(slot)
            if local:
                values = local
                break
        demons: list[Demon] = []
        for name in path:
            found = self.frames[name].demons.get(slot)
            if found:
                demons = found
                break
        return path, values, demons

    def has_slot(self, frame_name: Term, slot: Term) -> bool:
        return self.slot_path(frame_name, _atom(slot, "slot name")) is not None

    def raw_values(self, frame_name: Term, slot: Term) -> list[Term] | None:
        """The values ``frame_name`` has for ``slot`` by inheritance, demons aside; None if
        the frame has no such slot."""
        found = self._found(frame_name, slot)
        return None if found is None else list(found[1])

    def get_values(self, frame_name: Term, slot: Term) -> list[Term] | None:
        """The values by inheritance, through the read demons; None when the frame has no
        such slot or a before-demon vetoes the read."""
        found = self._read(frame_name, slot, first=False)
        return found if found is None else found.values

    def get_value(self, frame_name: Term, slot: Term) -> Term | None:
        """The first value (``nil`` when there is none), through the read demons; None when the
        frame has no such slot or a before-demon vetoes the read."""
        found = self._read(frame_name, slot, first=True)
        return found if found is None else found.value

    def _read(self, frame_name: Term, slot: Term, first: bool) -> _Read | None:
        found = self._found(frame_name, slot)
        if found is None:
            return None
        _, values, demons = found
        name = self.frame(frame_name).name
        if not self._side_effects(demons, "if_read", "before", name, slot, list(values)):
            return None
        result = _Read()
        if first:
            result.value = self._alter(demons, "if_read", "after", name, slot, values[0] if values else "nil")
        elif not values and self._has(demons, "if_read", "after", "alter_value"):
            computed = self._alter(demons, "if_read", "after", name, slot, "nil")
            result.values = [] if computed == "nil" else [computed]
        else:
            result.values = [self._alter(demons, "if_read", "after", name, slot, v) for v in values]
        self._side_effects(demons, "if_read", "after", name, slot, list(values))
        return result

    def local_slots(self, frame_name: Term) -> list[str]:
        return list(self.frame(frame_name).slots)

    def all_slots(self, frame_name: Term) -> list[tuple[str, str]]:
        """Every slot visible from the frame with the frame it comes from, local ones first."""
        frame = self.frame(frame_name)
        seen: dict[str, str] = {}
        self._collect(frame, Restriction("all"), True, (frame.name,), seen, None)
        return [(slot, origin) for slot, origin in seen.items() if self.slot_path(frame.name, slot)]

    def _collect(self, frame: Frame, restriction: Restriction, may_hop: bool, path: tuple[str, ...],
                 seen: dict[str, str], inverse: str | None) -> None:
        for slot in frame.slots:
            if restriction.lets_through(slot) and slot not in seen and slot != inverse:
                seen[slot] = frame.name
        for transitive in (True, False) if may_hop else (True,):
            for parent, relation in self._parents(frame, "", restriction, transitive):
                if parent not in path:
                    self._collect(self.frames[parent], relation.restriction, may_hop and transitive,
                                  path + (parent,), seen, relation.inverse)

    def specialises(self, frame_name: Term, ancestor: Term) -> bool:
        """True when ``ancestor`` is the frame itself or reached from it through ``isa``."""
        frame_name, ancestor = deref(frame_name), deref(ancestor)
        seen, stack = set(), [frame_name]
        while stack:
            name = stack.pop()
            if name == ancestor:
                return True
            if not isinstance(name, str) or name in seen or name not in self.frames:
                continue
            seen.add(name)
            stack.extend(v for v in self.frames[name].slots.get("isa", ()) if isinstance(v, str))
        return False

    # writing
    def new_slot(self, frame_name: Term, slot: Term, *values: Term) -> None:
        with self.transaction():
            frame = self.frame(frame_name)
            slot = _slot_name(slot)
            if slot in frame.slots:
                raise FrameError(f"frame {frame.name} already has a slot {slot}")
            self._set_values(frame, slot, [])
            for value in values:
                self._store(frame, slot, value)

    def delete_slot(self, frame_name: Term, slot: Term) -> None:
        with self.transaction():
            frame = self.frame(frame_name)
            slot = _atom(slot, "slot name")
            if slot not in frame.slots:
                raise FrameError(f"frame {frame.name} has no local slot {slot}")
            if slot in self.relations:
                self._unlink_all(frame, slot)
            self._set_values(frame, slot, None)
            self._set_demons(frame, slot, None)

    def _writable(self, frame_name: Term, slot: Term) -> tuple[Frame, str, list[Demon]]:
        frame = self.frame(frame_name)
        slot = _slot_name(slot)
        found = self._found(frame.name, slot)
        if found is None:
            if slot in self.relations:
                return frame, slot, []
            raise FrameError(f"frame {frame.name} has no slot {slot} (declare it with new_slot)")
        return frame, slot, found[2]

    def new_values(self, frame_name: Term, slot: Term, values: list[Term], replace: bool = True) -> bool:
        """Store ``values`` in the slot (replacing the old ones when ``replace``); False when a
        before-demon vetoes the write."""
        with self.transaction():
            frame, slot, demons = self._writable(frame_name, slot)
            values = [resolve(v) for v in values]
            if not self._side_effects(demons, "if_write", "before", frame.name, slot, values):
                return False
            stored = [self._alter(demons, "if_write", "before", frame.name, slot, v) for v in values]
            if replace:
                if slot in self.relations:
                    self._unlink_all(frame, slot)
                self._set_values(frame, slot, [])
            for value in stored:
                self._store(frame, slot, value)
            self._side_effects(demons, "if_write", "after", frame.name, slot, values)
            return True

    def new_value(self, frame_name: Term, slot: Term, value: Term) -> bool:
        return self.new_values(frame_name, slot, [value], replace=True)

    def add_value(self, frame_name: Term, slot: Term, value: Term) -> bool:
        return self.new_values(frame_name, slot, [value], replace=False)

    def delete_value(self, frame_name: Term, slot: Term, value: Term) -> bool:
        """Remove the local values that unify with ``value``; False on a veto."""
        with self.transaction():
            frame, slot, demons = self._writable(frame_name, slot)
            if not self._side_effects(demons, "if_delete", "before", frame.name, slot, resolve(value)):
                return False
            value = self._alter(demons, "if_delete", "before", frame.name, slot, resolve(value))
            removed = [v for v in frame.slots.get(slot, []) if unify(v, value) is not None]
            if slot in frame.slots:
                self._set_values(frame, slot, [v for v in frame.slots[slot] if not any(v is r for r in removed)])
            if slot in self.relations:
                for other in removed:
                    self._unlink_inverse(frame.name, slot, other)
            self._side_effects(demons, "if_delete", "after", frame.name, slot, resolve(value))
            return True

    def delete_values(self, frame_name: Term, slot: Term) -> bool:
        with self.transaction():
            frame, slot, demons = self._writable(frame_name, slot)
            old = list(frame.slots.get(slot, []))
            if not self._side_effects(demons, "if_delete", "before", frame.name, slot, old):
                return False
            if slot in self.relations:
                self._unlink_all(frame, slot)
            if slot in frame.slots:
                self._set_values(frame, slot, [])
            self._side_effects(demons, "if_delete", "after", frame.name, slot, old)
            return True

    def _store(self, frame: Frame, slot: str, value: Term) -> None:
        relation = self.relations.get(slot)
        values = list(frame.slots.get(slot, []))
        if relation is None:
            self._set_values(frame, slot, values + [value])
            return
        target = self._related_frame(frame, slot, value)
        if target not in values:
            self._set_values(frame, slot, values + [target])
        if relation.inverse is not None:
            self._link_inverse(frame.name, relation, target)

    def _related_frame(self, frame: Frame, slot: str, value: Term) -> str:
        """``value`` checked as a value of the relation ``slot`` of ``frame``."""
        target = deref(value)
        if not (isinstance(target, str) and target in self.frames):
            raise FrameError(f"{frame.name}.{slot}: {_show(target)} is not a frame "
                             f"({slot} is a relation, its values must be frames)")
        if slot == "isa" and self.specialises(target, frame.name):
            raise FrameError(f"{frame.name} isa {target} would make a cycle in isa")
        return target

    def _link_inverse(self, frame_name: str, relation: Relation, target: str) -> None:
        inverse = relation.inverse
        if inverse is None:
            return
        other = self.frames[target]
        back = list(other.slots.get(inverse, []))
        if frame_name not in back:
            self._set_values(other, inverse, back + [frame_name])

    def define_slot(self, frame_name: Term, slot: Term, values: list[Term]) -> None:
        """Set a slot's values as written in a frame definition: no demons fire and inverses
        are left to :meth:`complete_inverses` (so that a saved text loads back in its order)."""
        frame = self.frame(frame_name)
        slot = _slot_name(slot)
        if slot in self.relations:
            values = [self._related_frame(frame, slot, v) for v in values]
        self._set_values(frame, slot, list(values))

    def complete_inverses(self, frame_name: Term) -> None:
        """Add the inverse of every relation value of the frame that lacks it."""
        frame = self.frame(frame_name)
        for slot, values in list(frame.slots.items()):
            relation = self.relations.get(slot)
            if relation is not None and relation.inverse is not None:
                for target in values:
                    if isinstance(target, str):    # always: a relation's values are frame names
                        self._link_inverse(frame.name, relation, target)

    def _unlink_inverse(self, frame_name: str, slot: str, other: Term) -> None:
        relation = self.relations[slot]
        if relation.inverse is None or not isinstance(other, str) or other not in self.frames:
            return
        target = self.frames[other]
        back = target.slots.get(relation.inverse)
        if back is not None:
            self._set_values(target, relation.inverse, [v for v in back if v != frame_name])

    def _unlink_all(self, frame: Frame, slot: str) -> None:
        for other in frame.slots.get(slot, []):
            self._unlink_inverse(frame.name, slot, other)

    # demons
    def new_demon(self, frame_name: Term, slot: Term, procedure: Term, access: Term, when: Term, effect: Term,
                  replace: bool = True) -> None:
        with self.transaction():
            frame = self.frame(frame_name)
            slot = _atom(slot, "slot name")
            demon = Demon(_atom(procedure, "demon procedure"), _choice(access, ACCESS, "access"),
                          _choice(when, WHEN, "moment"), _choice(effect, EFFECT, "effect"))
            current = [] if replace else list(frame.demons.get(slot, []))
            self._set_demons(frame, slot, current + [demon])

    def remove_demons(self, frame_name: Term, slot: Term) -> None:
        with self.transaction():
            self._set_demons(self.frame(frame_name), _atom(slot, "slot name"), None)

    def _set_demons(self, frame: Frame, slot: str, demons: list[Demon] | None) -> None:
        old = frame.demons.get(slot)
        self._record(lambda: frame.demons.__setitem__(slot, old) if old is not None else frame.demons.pop(slot, None))
        if demons is None:
            frame.demons.pop(slot, None)
        else:
            frame.demons[slot] = demons

    @staticmethod
    def _has(demons: list[Demon], access: str, when: str, effect: str) -> bool:
        return any(d.access == access and d.when == when and d.effect == effect for d in demons)

    def _side_effects(self, demons: list[Demon], access: str, when: str, frame: str, slot: Term,
                      value: Term | list[Term]) -> bool:
        """Run the side-effect demons; False when a before-demon fails (a veto)."""
        if not self.demons_enabled:
            return True
        for demon in demons:
            if demon.access == access and demon.when == when and demon.effect == "side_effect":
                ok = self._succeeds(demon, (frame, slot, _term(value), Var()))
                if not ok and when == "before":
                    return False
        return True

    def _alter(self, demons: list[Demon], access: str, when: str, frame: str, slot: Term, value: Term) -> Term:
        if not self.demons_enabled:
            return value
        for demon in demons:
            if demon.access == access and demon.when == when and demon.effect == "alter_value":
                out = Var()
                for _ in self._calls(demon, (frame, slot, _term(value), out)):
                    value = resolve(out)
                    break
        return value

    def _succeeds(self, demon: Demon, args: tuple[Term, ...]) -> bool:
        for _ in self._calls(demon, args):
            return True
        return False

    def _calls(self, demon: Demon, args: tuple[Term, ...]) -> Iterator[bool]:
        if self.call is None:
            raise FrameError("no procedures can be called: the store has no knowledge base")
        try:
            yield from self.call(demon.procedure, args)
        except FrameError:
            raise
        except Exception as error:
            raise FrameError(f"demon {demon.procedure} ({demon.access}, {demon.when}, {demon.effect}) "
                             f"on {args[0]}.{args[1]} raised: {error}") from error

    # methods
    def method(self, frame_name: Term, selector: Term) -> tuple[str, str, list[Demon]]:
        """The procedure a method call runs: ``(self frame, procedure, demons)``."""
        frame = self.frame(frame_name)
        selector = deref(selector)
        if isinstance(selector, Struct) and selector.name == "^" and len(selector.args) == 2:
            owner, slot = (_atom(deref(a), "method owner or slot") for a in selector.args)
            self.frame(owner)
            if not self._inherits_through(frame, owner, slot):
                raise FrameError(f"{frame.name} is not related to {owner} through a relation that lets {slot} through")
            found = self._found(owner, slot)
        else:
            slot = _atom(selector, "method slot")
            found = self._found(frame.name, slot)
        if found is None or not found[1]:
            raise FrameError(f"frame {frame.name} has no method {_show(selector)}")
        procedure = deref(found[1][0])
        if not isinstance(procedure, str):
            raise FrameError(f"method {_show(selector)} of {frame.name} is {_show(procedure)}, not a procedure name")
        return frame.name, procedure, found[2]

    def _inherits_through(self, frame: Frame, owner: str, slot: str) -> bool:
        owner_path = self.slot_path(owner, slot)
        for name, values in frame.slots.items():
            relation = self.relations.get(name)
            if relation is None or owner not in values:
                continue
            if relation.restriction.lets_through(slot) and owner_path == [owner]:
                return True
            if owner_path and len(owner_path) > 1:
                first_hop = [rel for rel, vals in self.frames[owner].slots.items()
                             if rel in self.relations and owner_path[1] in vals]
                if any(relation.restriction.lets_through(rel) for rel in first_hop):
                    return True
        return False

    def call_method(self, frame_name: Term, selector: Term, args: list[Term]) -> Iterator[bool]:
        """Solutions of the method: the procedure called with the frame as self, then ``args``."""
        self_name, procedure, demons = self.method(frame_name, selector)
        selected = deref(selector)
        slot = selected.args[1] if isinstance(selected, Struct) else selected
        from golog.terms import make_list

        listed = make_list(args)
        if not self._side_effects(demons, "if_execute", "before", self_name, slot, listed):
            return
        altered = self._alter(demons, "if_execute", "before", self_name, slot, listed)
        from golog.terms import list_items

        altered_args = list_items(altered)
        call_args = altered_args if altered_args is not None else args
        if self.call is None:
            raise FrameError("no procedures can be called: the store has no knowledge base")
        for _ in self.call(procedure, (self_name, *call_args)):
            self._side_effects(demons, "if_execute", "after", self_name, slot, listed)
            yield True


def _term(value: Term | list[Term]) -> Term:
    from golog.terms import make_list

    return make_list(value) if isinstance(value, list) else value


def _show(term: Term) -> str:
    from golog.writer import term_to_text

    return term_to_text(term)


def _atom(term: Term, what: str) -> str:
    term = deref(term)
    if not isinstance(term, str):
        if isinstance(term, Var):
            raise FrameError(f"the {what} is unbound")
        raise FrameError(f"the {what} must be an atom, not {_show(term)}")
    return term


def _slot_name(term: Term) -> str:
    name = _atom(term, "slot name")
    if name in RESERVED_SLOTS:
        raise FrameError(f"{name} is reserved for the demons of a frame definition")
    return name


def _choice(term: Term, allowed: tuple[str, ...], what: str) -> str:
    term = deref(term)
    if not isinstance(term, str) or term not in allowed:
        raise FrameError(f"demon {what} must be one of {', '.join(allowed)}, not {_show(term)}")
    return term


def _restriction(term: Term, relation: str) -> Restriction:
    from golog.terms import list_items

    term = deref(term)
    if isinstance(term, str) and term in ("all", "none"):
        return Restriction(term)
    if isinstance(term, Struct) and term.name in ("inclusion", "exclusion") and len(term.args) == 1:
        slots = list_items(term.args[0])
        names = [] if slots is None else [deref(s) for s in slots]
        if slots is not None and all(isinstance(name, str) for name in names):
            return Restriction(term.name, tuple(name for name in names if isinstance(name, str)))
    raise FrameError(f"relation {relation}: restriction must be all, none, inclusion([Slots]) or "
                     f"exclusion([Slots]), not {_show(term)}")


def _describe_relation(relation: Relation) -> str:
    return (f"{'transitive' if relation.transitive else 'intransitive'}, "
            f"{_show(relation.restriction.to_term())}, inverse {relation.inverse or 'nil'}")


__all__ = ["FrameStore", "FrameError", "Frame", "Relation", "Restriction", "Demon", "NIL"]
