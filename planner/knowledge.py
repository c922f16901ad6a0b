"""Domain knowledge for A*, read from a knowledge base: a cost-to-go estimate and state
equivalence. The mechanisms are generic; what they know of a domain is data and rules of the
knowledge base (for the Cranfield benchmark, examples/cranfield/planning.golog):

- `goal_item(Done, Kind, Cost)`, `goal_precedence(Before, After)`: goal facts still to make true,
  what each consumes and costs, and the order they must be made true in;
- `sequential_resource(Name, Held, Value, Empty, Acquire, Release)`, `item_needs(Done, Name,
  Value)`: resources holding one value at a time (the robot's tool, the pallet in the pallet
  system), with what switching costs and which value an item needs;
- `object_kind(Obj, Kind)`, `object_place(Fact, Obj, Place)`, `new_objects(Kind, Cost)`,
  `fetch_cost(C)`, `buffer_cost(C)`: interchangeable objects, where state facts put them, and
  what bringing them costs.

`SequencingEstimate` is an admissible cost-to-go (the proof is in docs/cranfield.md);
`object_symmetry` gives canonical state keys under renamings of interchangeable objects.
"""

from __future__ import annotations

from collections.abc import Callable, Hashable
from dataclasses import dataclass, field

from golog.kb import KnowledgeBase
from golog.terms import Struct, Term, deref, resolve
from golog.terms import Var as LogicVar
from golog.writer import term_to_text
from planner.errors import PlannerError
from planner.frames import fact_of, fact_term
from planner.ground import GroundTask, bits
from planner.task import Fact

INF = float("inf")
NONE = "none"
PLACES = ("held", "loose", "used")  # and store(Resource, Value)

Store = tuple[str, str]  # (resource, value): the value the resource must hold to fetch from it
Stores = dict[str, frozenset[Store]]  # kind -> the stores its objects can be fetched from
Switching = dict[tuple[int, tuple[str, ...]], float]  # (items left, values held) -> cost


def _answers(kb: KnowledgeBase, goal: Struct) -> list[Struct]:
    """The goal term resolved under each of its solutions."""
    found = []
    for _ in kb.engine.solve(goal):
        found.append(resolve(goal))
    return found


def _call(kb: KnowledgeBase, name: str, *args: Term | None) -> list[tuple[Term, ...]]:
    """The resolved argument tuples of every solution of name(args...), unbound args as
    fresh variables."""
    terms = tuple(LogicVar(f"A{i}") if a is None else a for i, a in enumerate(args))
    return [answer.args for answer in _answers(kb, Struct(name, terms))]


def _number(kb_value: Term) -> float:
    value = deref(kb_value)
    if not isinstance(value, int | float):
        raise TypeError(f"expected a number, got {term_to_text(value)}")
    return value


@dataclass
class Resource:
    name: str
    values: dict[int, str]  # fact bit -> value held
    acquire: float
    release: float
    release_at_end: bool

    def current(self, state: int) -> str:
        for bit, value in self.values.items():
            if state >> bit & 1:
                return value
        return NONE

    def switch(self, held: str, wanted: str) -> float:
        if held == wanted:
            return 0
        return self.acquire + (0 if held == NONE else self.release)


@dataclass
class Item:
    done: Fact
    bit: int
    kind: str
    cost: float
    needs: dict[str, str] = field(default_factory=dict)  # resource name -> value
    before: int = 0  # mask of item indices that must be done first


@dataclass
class _Supply:
    """The usable objects of one kind in a state, and where they are."""

    objects: set[str] = field(default_factory=set)
    used: set[str] = field(default_factory=set)  # representing a component already
    held: int = 0  # in the robot
    loose: int = 0  # reachable without a resource
    stores: set[Store] = field(default_factory=set)  # the stores the others are in


@dataclass
class SequencingEstimate:
    """h(s) = the costs every remaining goal item needs on its own (its operations, the new
    objects it needs) + the cheapest cost of switching the sequential resources over an order
    of the remaining items that respects goal precedence (dynamic programming over the sets of
    items done), where an item whose object waits in a store needs that store's resource to
    hold it at the item's turn, or pays the buffer cost to have it fetched earlier."""

    ground: GroundTask
    items: list[Item]
    resources: list[Resource]
    kinds: dict[str, list[str]]  # kind -> objects usable for its items
    all_kinds: dict[str, str]  # object -> kind
    places: dict[
        int, tuple[str, str, str | None, str | None]
    ]  # bit -> (object, place, resource, value)
    new_cost: dict[str, float]
    fetch_cost: float
    buffer_cost: float
    # the stores of the kinds -> memo of `_switching`
    _memo: dict[tuple[tuple[str, frozenset[Store]], ...], Switching] = field(default_factory=dict)

    @classmethod
    def from_knowledge(
        cls, kb: KnowledgeBase, ground: GroundTask
    ) -> SequencingEstimate:
        index = ground.fact_index
        goal_facts = (
            set(ground.state_facts(ground.goal[0].pos)) if ground.goal else set()
        )
        items: list[Item] = []
        for done, kind, cost in _call(kb, "goal_item", None, None, None):
            fact = fact_of(done)
            if fact in goal_facts and fact in index:
                items.append(Item(fact, index[fact], str(deref(kind)), _number(cost)))
        position = {item.done: i for i, item in enumerate(items)}
        for before, after in _call(kb, "goal_precedence", None, None):
            b, a = fact_of(before), fact_of(after)
            if b in position and a in position:
                items[position[a]].before |= 1 << position[b]
        resources = []
        for name, held, value, empty, acquire, release in _call(
            kb, "sequential_resource", None, None, None, None, None, None
        ):
            values: dict[int, str] = {}
            for bit, fact in enumerate(ground.facts):
                for _ in kb.engine.solve(Struct("=", (held, fact_term(fact)))):
                    values[bit] = str(deref(value))
            empty_fact = fact_of(empty)
            resources.append(
                Resource(
                    term_to_text(name),
                    values,
                    _number(acquire),
                    _number(release),
                    empty_fact in goal_facts,
                )
            )
        for done, name, value in _call(kb, "item_needs", None, None, None):
            fact = fact_of(done)
            if fact in position:
                items[position[fact]].needs[term_to_text(name)] = str(deref(value))
        kind_of = {
            str(deref(o)): str(deref(k))
            for o, k in _call(kb, "object_kind", None, None)
        }
        # an object is usable for a kind's items when some operator making an item true names it
        usable: dict[str, set[str]] = {}
        done_bits = {item.bit: item.kind for item in items}
        for op in ground.operators:
            for bit in bits(op.add):
                made = done_bits.get(bit)
                if made is not None:
                    usable.setdefault(made, set()).update(
                        a for a in op.args if kind_of.get(a) == made
                    )
        places: dict[int, tuple[str, str, str | None, str | None]] = {}
        resource_names = {r.name for r in resources}
        for bit, fact in enumerate(ground.facts):
            for _, obj_term, place_term in _call(kb, "object_place", fact_term(fact), None, None):
                obj, place = str(deref(obj_term)), deref(place_term)
                if isinstance(place, Struct) and place.name == "store" and len(place.args) == 2:
                    store = term_to_text(place.args[0])
                    if store not in resource_names:
                        raise PlannerError(
                            f"object_place: {obj} in store({store}, ...), but {store} is no "
                            f"sequential_resource"
                        )
                    places[bit] = (obj, "store", store, str(deref(place.args[1])))
                elif str(place) in PLACES:
                    places[bit] = (obj, str(place), None, None)
                else:
                    raise PlannerError(
                        f"object_place: {term_to_text(place)} (for {obj}) is not a place: "
                        f"held, loose, used or store(Resource, Value)"
                    )
        new_cost = {
            str(deref(k)): _number(c) for k, c in _call(kb, "new_objects", None, None)
        }
        ((fetch,), *_), ((buffer,), *_) = (
            _call(kb, "fetch_cost", None),
            _call(kb, "buffer_cost", None),
        )
        return cls(
            ground,
            items,
            resources,
            {k: sorted(v) for k, v in usable.items()},
            kind_of,
            places,
            new_cost,
            _number(fetch),
            _number(buffer),
        )

    # ------------------------------------------------------------ evaluation

    def __call__(self, state: int) -> float:
        return self.estimate(state)[0]

    def estimate(self, state: int) -> tuple[float, str]:
        """The estimate and, when it is infinite, why."""
        remaining = [
            i for i, item in enumerate(self.items) if not state >> item.bit & 1
        ]
        if not remaining:
            return sum(
                r.release
                for r in self.resources
                if r.release_at_end and r.current(state) != NONE
            ), ""
        free: dict[str, _Supply] = {}  # kind -> where its usable objects are
        for bit in bits(state & self._place_mask):
            obj, place, resource, value = self.places[bit]
            kind = self._kind_of.get(obj)
            if kind is None or obj not in self._usable.get(kind, ()):
                continue
            entry = free.get(kind)
            if entry is None:
                entry = free[kind] = _Supply()
            entry.objects.add(obj)
            if place == "used":
                entry.used.add(obj)
            elif place == "held":
                entry.held += 1
            elif place == "loose":
                entry.loose += 1
            elif resource is not None and value is not None:  # in a store
                entry.stores.add((resource, value))
        total = 0.0
        needed: dict[str, int] = {}
        for i in remaining:
            item = self.items[i]
            total += item.cost
            if item.kind != NONE:
                needed[item.kind] = needed.get(item.kind, 0) + 1
        stores: Stores = {}
        for kind, count in needed.items():
            supply = free.get(kind)
            existing = supply.objects if supply else set()
            available = len(existing - supply.used) if supply else 0
            creatable = (
                len(self._usable.get(kind, set()) - existing)
                if kind in self.new_cost
                else 0
            )
            if available + creatable < count:
                unusable = sorted(
                    o
                    for o, k in self._all_kinds.items()
                    if k == kind and o not in self._usable.get(kind, ())
                )
                return INF, (
                    f"{count} goal items need an object of kind {kind}, but only "
                    f"{available + creatable} usable ones are left"
                    + (f" ({', '.join(unusable)} cannot be used)" if unusable else "")
                )
            total += max(0, count - available) * self.new_cost.get(kind, 0)
            if supply and supply.held:
                total -= self.fetch_cost
            if kind in self.new_cost or (supply and (supply.held or supply.loose)):
                continue  # some object of the kind can be had without a store
            stores[kind] = frozenset(supply.stores) if supply else frozenset()
        mask = 0
        for i in remaining:
            mask |= 1 << i
        held = tuple(r.current(state) for r in self.resources)
        signature = tuple(sorted(stores.items()))
        memo = self._memo.setdefault(signature, {})
        return total + self._switching(mask, held, stores, memo), ""

    def _switching(self, mask: int, held: tuple[str, ...], stores: Stores, memo: Switching) -> float:
        """The cheapest resource switching to make the items of `mask` true from `held`."""
        key = (mask, held)
        cached = memo.get(key)
        if cached is not None:
            return cached
        if not mask:
            result = sum(
                r.release
                for r, value in zip(self.resources, held)
                if r.release_at_end and value != NONE
            )
            memo[key] = result
            return result
        best = INF
        for i in bits(mask):
            item = self.items[i]
            if item.before & mask:
                continue
            base = 0.0
            after = list(held)
            for k, resource in enumerate(self.resources):
                wanted = item.needs.get(resource.name)
                if wanted is not None:
                    base += resource.switch(after[k], wanted)
                    after[k] = wanted
            options = [(base, tuple(after))]
            allowed = stores.get(item.kind)
            if allowed is not None:
                options = [(base + self.buffer_cost, tuple(after))]
                for resource_name, value in allowed:
                    k = self._resource_index[resource_name]
                    moved = list(after)
                    moved[k] = value
                    options.append(
                        (base + self.resources[k].switch(after[k], value), tuple(moved))
                    )
            rest = mask & ~(1 << i)
            for cost, state in options:
                if cost < best:
                    best = min(best, cost + self._switching(rest, state, stores, memo))
        memo[key] = best
        return best

    def __post_init__(self) -> None:
        self._place_mask = 0
        for bit in self.places:
            self._place_mask |= 1 << bit
        self._usable = {k: set(v) for k, v in self.kinds.items()}
        self._kind_of = {obj: kind for kind, objs in self.kinds.items() for obj in objs}
        self._all_kinds = self.all_kinds
        self._resource_index = {r.name: k for k, r in enumerate(self.resources)}


# ---------------------------------------------------------------- state equivalence


def object_symmetry(kb: KnowledgeBase, ground: GroundTask) -> Callable[[int], Hashable]:
    """A canonical key: states that differ only by a renaming of interchangeable objects (same
    `object_kind`, same static facts, never two in one fact) get the same key."""
    kind_of = {
        str(deref(o)): str(deref(k)) for o, k in _call(kb, "object_kind", None, None)
    }
    static_signature: dict[str, list[Fact]] = {}
    for fact in sorted(ground.static_facts):
        for obj in set(fact[1:]) & kind_of.keys():
            static_signature.setdefault(obj, []).append(
                tuple("*" if a == obj else a for a in fact)
            )
    mentions: dict[int, list[str]] = {}
    for bit, fact in enumerate(ground.facts):
        mentions[bit] = [a for a in fact[1:] if a in kind_of]
    together = {o for objs in mentions.values() if len(objs) > 1 for o in objs}
    group_of = {
        obj: (kind, tuple(static_signature.get(obj, ())))
        for obj, kind in kind_of.items()
        if obj not in together
    }
    groups = sorted(set(group_of.values()))
    group_index = {g: i for i, g in enumerate(groups)}
    pattern_ids: dict[Fact, int] = {}
    per_bit: dict[int, tuple[str, int, int]] = {}
    for bit, objs in mentions.items():
        if len(objs) == 1 and objs[0] in group_of:
            obj = objs[0]
            pattern = tuple("*" if a == obj else a for a in ground.facts[bit])
            pid = pattern_ids.setdefault(pattern, len(pattern_ids))
            per_bit[bit] = (obj, group_index[group_of[obj]], pid)
    object_mask = 0
    for bit in per_bit:
        object_mask |= 1 << bit
    literal_mask = ~object_mask

    def key(state: int) -> Hashable:
        signatures: dict[str, list[int]] = {}
        for bit in bits(state & object_mask):
            obj, _, pid = per_bit[bit]
            signatures.setdefault(obj, []).append(pid)
        by_group: list[list[tuple[int, ...]]] = [[] for _ in groups]
        for obj, pids in signatures.items():
            by_group[group_index[group_of[obj]]].append(tuple(sorted(pids)))
        return state & literal_mask, tuple(tuple(sorted(g)) for g in by_group)

    return key
