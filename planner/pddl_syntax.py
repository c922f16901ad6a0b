"""PDDL S-expressions (`planner.sexpr`) to the definitions of a domain or a problem: the shape
of every section, typed lists, formulas, effects and numbers, and anything declared twice.
Whether the definitions fit together (types, arities, objects, variables in scope) is checked
by `planner.pddl`.

Every definition remembers where it was written: `places[(kind, name)]` for declarations,
`type_uses` for each type named in an annotation and, for formula nodes, `where[id(node)]`, so
that each error can name file:line:column (both places for a duplicate).
"""

from __future__ import annotations

import re
from collections.abc import Callable, Sequence

from planner.errors import PDDLError, PDDLSyntaxError
from planner.limits import UNLIMITED, Limits
from planner.sexpr import Group, Source, Word, read_sexpr
from planner.task import (
    ROOT_TYPE,
    TRUE,
    And,
    Atom,
    Cost,
    Effect,
    Equals,
    Exists,
    Forall,
    Formula,
    FunctionTerm,
    Imply,
    Location,
    Not,
    Or,
    Predicate,
    Term,
    Var,
)
from planner.value import Record

TYPE_CHECKING = False  # (not typing's: the planner's start-up does without importing typing)
if TYPE_CHECKING:
    from typing import TypeVar

    _Node = TypeVar("_Node")

Item = Word | Group  # what an S-expression holds
Places = dict[tuple[str, str], Location]  # (kind, name) -> where it is declared
Section = Callable[[Group], None]  # reads one section (:KEY ...) of a definition
CostIncrease = tuple[Cost, Location]  # (increase (total-cost) VALUE), and where

SUPPORTED_REQUIREMENTS = {
    ":strips",
    ":typing",
    ":negative-preconditions",
    ":disjunctive-preconditions",
    ":equality",
    ":existential-preconditions",
    ":universal-preconditions",
    ":quantified-preconditions",
    ":conditional-effects",
    ":adl",
    ":action-costs",
}
TOTAL_COST = "total-cost"
# Numbers are integers or decimals of magnitude at most 2**53: every such integer is exact as a
# float too (the compiled LM-cut adds costs in doubles), and the writer puts every such number
# in plain decimal notation, which reads back as the same value.
MAX_NUMBER = 2**53

NAME = re.compile(r"[a-z_][a-z0-9_\-]*")  # words are lower-cased
_VARIABLE = re.compile(r"\?[a-z_][a-z0-9_\-]*")
_NUMBER = re.compile(r"-?[0-9]+(\.[0-9]+)?")
_NUMERIC_EFFECTS = ("decrease", "assign", "scale-up", "scale-down")
# words that open a formula or an effect, so no predicate or function may be called so
KEYWORDS = frozenset(("and", "or", "not", "imply", "exists", "forall", "=", "when", "increase",
                      *_NUMERIC_EFFECTS))


class ActionDef(Record):
    """An action as written; `costs` holds the value of each (increase (total-cost) VALUE)."""

    __slots__ = ("name", "parameters", "precondition", "effects", "costs", "location")

    def __init__(
        self,
        name: str,
        parameters: list[tuple[Var, str, Location]],
        precondition: Formula,
        effects: list[Effect],
        costs: list[CostIncrease],
        location: Location,
    ) -> None:
        self.name = name
        self.parameters = parameters
        self.precondition = precondition
        self.effects = effects
        self.costs = costs
        self.location = location


class DomainDef(Record):
    """A domain as written: declarations by name, with their places."""

    __slots__ = ("name", "requirements", "types", "constants", "predicates", "functions",
                 "actions", "places", "type_uses")

    def __init__(self, name: str) -> None:
        self.name = name
        self.requirements: list[str] = []
        self.types: dict[str, str | None] = {ROOT_TYPE: None}
        self.constants: dict[str, str] = {}
        self.predicates: dict[str, Predicate] = {}
        self.functions: dict[str, int] = {}  # name -> arity
        self.actions: list[ActionDef] = []
        self.places: Places = {}
        self.type_uses: list[tuple[str, Location]] = []


class ProblemDef(Record):
    """A problem as written; `location` is the place of the name in its (:domain NAME), and
    `metric` whether it has (:metric minimize (total-cost)) (actions cost what they add to it)."""

    __slots__ = ("name", "domain_name", "location", "objects", "init", "function_values",
                 "goal", "metric", "places", "type_uses")

    def __init__(self, name: str, domain_name: str, location: Location) -> None:
        self.name = name
        self.domain_name = domain_name
        self.location = location
        self.objects: dict[str, str] = {}
        self.init: list[tuple[Atom, Location]] = []
        self.function_values: dict[FunctionTerm, int | float] = {}  # as written: checked by planner.pddl
        self.goal: Formula = TRUE
        self.metric = False
        self.places: Places = {}
        self.type_uses: list[tuple[str, Location]] = []


def read_domain(source: Source, where: dict[int, Location], limits: Limits = UNLIMITED) -> DomainDef:
    """The domain defined in `source`; formula places are added to `where`."""
    return _Reader(source, where, limits).domain(read_sexpr(source, limits))


def read_problem(source: Source, where: dict[int, Location], limits: Limits = UNLIMITED) -> ProblemDef:
    """The problem defined in `source`; formula places are added to `where`."""
    return _Reader(source, where, limits).problem(read_sexpr(source, limits))


def _shown(item: Item) -> str:
    return repr(str(item)) if isinstance(item, Word) else "a parenthesised list"


class _Reader:
    def __init__(self, source: Source, where: dict[int, Location], limits: Limits) -> None:
        self.source = source
        self.where = where
        self.limits = limits
        self.type_uses: list[tuple[str, Location]] = []

    # ------------------------------------------------------------ places and errors

    def loc(self, item: Item) -> Location:
        return Location(self.source.name, item.line, item.column)

    def at(self, item: Item, node: _Node) -> _Node:
        """`node`, remembered as written at `item`."""
        self.where[id(node)] = self.loc(item)
        return node

    def error(self, item: Item, what: str) -> PDDLSyntaxError:
        return self.source.error(item, what)

    def declare(self, places: Places, kind: str, name: str, item: Item) -> None:
        """Record where `name` (a `kind`) is declared; a second declaration is an error."""
        first = places.get((kind, name))
        if first is not None:
            raise PDDLError(f"{self.loc(item)}: {kind} {name} is declared twice (first at {first})")
        places[(kind, name)] = self.loc(item)

    def arguments(self, group: Group, count: int) -> list[Item]:
        """The `count` items after the head of `group`, else an error."""
        if len(group) != count + 1:
            raise self.error(group, f"({group[0]} ...) takes {count} argument(s), not {len(group) - 1}")
        return group[1:]

    # ------------------------------------------------------------ words

    def name(self, item: Item, what: str = "a name") -> Word:
        if not isinstance(item, Word) or not NAME.fullmatch(item):
            raise self.error(item, f"expected {what}, not {_shown(item)}")
        return item

    def declared_name(self, item: Item, kind: str) -> Word:
        """The name of a predicate or function being declared: not a keyword."""
        name = self.name(item, f"a {kind} name")
        if name in KEYWORDS:
            raise self.error(item, f"{name} is a keyword of PDDL, so it cannot name a {kind}")
        return name

    def variable(self, item: Item) -> Word:
        if not isinstance(item, Word) or not _VARIABLE.fullmatch(item):
            raise self.error(item, f"expected a variable (?name), not {_shown(item)}")
        return item

    def number(self, item: Item) -> int | float:
        if not isinstance(item, Word) or not _NUMBER.fullmatch(item):
            raise self.error(item, f"expected a number, not {_shown(item)}")
        too_large = f"number out of range: its magnitude is above 2**53 ({MAX_NUMBER})"
        # 2**53 has 16 digits: a longer integer part is not even converted (Python converts no
        # integer of more than 4,300 digits)
        if len(item.lstrip("-").split(".")[0].lstrip("0")) > 16:
            raise self.error(item, too_large)
        value = float(item) if "." in item else int(item)
        if abs(value) > MAX_NUMBER:
            raise self.error(item, too_large)
        if value == 0 and item.strip("-0.") != "":
            raise self.error(item, "number out of range: it is too small to tell from 0")
        return value

    def term(self, item: Item) -> Term:
        """A constant (a plain str) or a `Var`."""
        if isinstance(item, Word) and item.startswith("?"):
            return self.at(item, Var(self.variable(item)[1:]))
        return str(self.name(item, "an object or a variable"))

    def group(self, item: Item, what: str) -> Group:
        if not isinstance(item, Group):
            raise self.error(item, f"expected {what}, not {_shown(item)}")
        return item

    # ------------------------------------------------------------ typed lists

    def typed(
        self, items: Sequence[Item], element: Callable[[Item], Word], either: bool = False
    ) -> list[tuple[Word, str]]:
        """`a b - t c` (element words, each checked by `element`) as [(word, type)]; untyped
        words are objects. `(either t1 t2)` is read as `object` where `either`."""
        out: list[tuple[Word, str]] = []
        pending: list[Word] = []
        i = 0
        while i < len(items):
            self.limits.check()  # an :objects list can hold a hundred thousand names
            item = items[i]
            if item != "-":
                pending.append(element(item))
                i += 1
                continue
            if not pending:
                raise self.error(item, "a type annotation with nothing before it")
            if i + 1 == len(items):
                raise self.error(item, "expected a type after '-'")
            type_name = self.type_name(items[i + 1], either)
            out.extend((word, type_name) for word in pending)
            pending = []
            i += 2
        out.extend((word, ROOT_TYPE) for word in pending)
        return out

    def type_name(self, item: Item, either: bool) -> str:
        """The type of an annotation; each type it names is recorded in `type_uses`."""
        if isinstance(item, Word):
            names = [self.name(item, "a type")]
        elif not item or item[0] != "either":
            raise self.error(item[0] if item else item,
                             f"expected 'either', as in (either TYPE ...), not {_shown(item[0]) if item else '()'}")
        elif len(item) < 2:
            raise self.error(item, "expected at least one type in (either ...)")
        elif not either:
            raise self.error(item, "(either ...) types are not supported here")
        else:
            names = [self.name(t, "a type") for t in item[1:]]
        self.type_uses.extend((str(t), self.loc(t)) for t in names)
        # a parameter of type (either a b) accepts any object: the operators' own typed
        # parameters make the check
        return str(names[0]) if len(names) == 1 else ROOT_TYPE

    def variables(self, item: Item) -> list[tuple[Var, str, Location]]:
        """A parenthesised typed list of variables; none declared twice."""
        entries = self.typed(self.group(item, "a list of variables"), self.variable)
        seen: Places = {}
        for word, _ in entries:
            self.declare(seen, "variable", word, word)
        return [(self.at(word, Var(word[1:])), t, self.loc(word)) for word, t in entries]

    # ------------------------------------------------------------ formulas and effects

    def formula(self, item: Item) -> Formula:
        self.limits.check()  # once per node: a goal can be a conjunction of every fact
        group = self.group(item, "a condition in parentheses")
        if not group:
            return self.at(group, And(()))
        head, args = group[0], group[1:]
        if head == "and":
            return self.at(group, And(tuple(self.formula(a) for a in args)))
        if head == "or":
            return self.at(group, Or(tuple(self.formula(a) for a in args)))
        if head == "not":
            return self.at(group, Not(self.formula(self.arguments(group, 1)[0])))
        if head == "imply":
            condition, consequence = self.arguments(group, 2)
            return self.at(group, Imply(self.formula(condition), self.formula(consequence)))
        if head in ("exists", "forall"):
            variables, body = self.arguments(group, 2)
            quantifier: type[Exists | Forall] = Exists if head == "exists" else Forall
            typed = tuple((v, t) for v, t, _ in self.variables(variables))
            return self.at(group, quantifier(typed, self.formula(body)))
        if head == "=":
            left, right = self.arguments(group, 2)
            return self.at(group, Equals(self.term(left), self.term(right)))
        return self.atom(group)

    def atom(self, item: Item) -> Atom:
        group = self.group(item, "an atom (predicate ...)")
        if not group:
            raise self.error(group, "expected an atom (predicate ...), not ()")
        predicate = self.name(group[0], "a predicate name")
        return self.at(group, Atom(str(predicate), tuple(self.term(t) for t in group[1:])))

    def effect(self, item: Item) -> list[Effect | CostIncrease]:
        """Literal effects, and (value, place) for each (increase (total-cost) value)."""
        self.limits.check()
        group = self.group(item, "an effect in parentheses")
        if not group:
            return []
        head = group[0]
        if head == "and":
            return [e for part in group[1:] for e in self.effect(part)]
        if head == "not":
            return [self.at(group, Effect(self.atom(self.arguments(group, 1)[0]), delete=True))]
        if head == "forall":
            variables, body = self.arguments(group, 2)
            typed = tuple((v, t) for v, t, _ in self.variables(variables))
            out: list[Effect | CostIncrease] = []
            for e in self.effect(body):
                if isinstance(e, tuple):
                    raise PDDLError(f"{e[1]}: cost increases inside forall are not supported")
                out.append(self.at(group, Effect(e.atom, e.delete, e.condition, typed + e.variables)))
            return out
        if head == "when":
            condition_item, body = self.arguments(group, 2)
            condition = self.formula(condition_item)
            out = []
            for e in self.effect(body):
                if isinstance(e, tuple):
                    raise PDDLError(f"{e[1]}: conditional cost increases are not supported")
                if e.variables:
                    raise PDDLError(f"{self.loc(group)}: forall inside when is not supported")
                joined = condition if e.condition == TRUE else And((condition, e.condition))
                out.append(self.at(group, Effect(e.atom, e.delete, joined)))
            return out
        if head == "increase":
            target, value = self.arguments(group, 2)
            function = self.function_head(target)
            if function.name != TOTAL_COST or function.args:
                raise self.error(target, f"only (increase (total-cost) ...) is supported, not {function}")
            amount = self.number(value) if isinstance(value, Word) else self.function_head(value)
            return [(amount, self.loc(group))]
        if head in _NUMERIC_EFFECTS:
            raise self.error(group, f"({head} ...): only (increase (total-cost) ...) is supported")
        return [self.at(group, Effect(self.atom(group)))]

    def function_head(self, item: Item) -> FunctionTerm:
        if isinstance(item, Word):
            return self.at(item, FunctionTerm(str(self.name(item, "a function"))))
        if not item:
            raise self.error(item, "expected a function (name ...), not ()")
        name = self.name(item[0], "a function name")
        return self.at(item, FunctionTerm(str(name), tuple(self.term(t) for t in item[1:])))

    # ------------------------------------------------------------ definitions

    def header(self, definition: Group, kind: str, other: str) -> Word:
        """The NAME of `(define (KIND NAME) ...)`."""
        if not definition or definition[0] != "define" or len(definition) < 2:
            raise self.error(definition, f"expected (define ({kind} NAME) ...)")
        head = definition[1]
        if isinstance(head, Group) and len(head) == 2 and head[0] == other:
            raise self.error(head, f"this is a {other}, not a {kind}")
        if not isinstance(head, Group) or len(head) != 2 or head[0] != kind:
            raise self.error(head, f"expected ({kind} NAME)")
        return self.name(head[1], f"a {kind} name")

    def sections(self, definition: Sequence[Item], handlers: dict[str, Section]) -> None:
        """Call the handler of each section `(:KEY ...)` with it; a section given twice (other
        than :action) is an error naming both."""
        seen: Places = {}
        for item in definition[2:]:
            self.limits.check()
            key = item[0] if isinstance(item, Group) and item else item
            # (a key that is a group is no section either: it is not looked up, groups are lists)
            if not isinstance(item, Group) or not isinstance(key, Word) or key not in handlers:
                raise self.error(
                    key, f"expected a section, one of {', '.join(handlers)}, not {_shown(key)}"
                )
            if key != ":action":
                self.declare(seen, "section", key, item)
            handlers[key](item)

    def requirements(self, item: Group, requirements: list[str]) -> None:
        for word in item[1:]:
            if not isinstance(word, Word) or word not in SUPPORTED_REQUIREMENTS:
                if isinstance(word, Word) and word.startswith(":"):
                    raise PDDLError(f"{self.loc(word)}: requirement {word} is not supported")
                raise self.error(word, f"expected a requirement such as :strips, not {_shown(word)}")
            requirements.append(str(word))

    def domain(self, definition: Group) -> DomainDef:
        name = self.header(definition, "domain", "problem")
        domain = DomainDef(str(name))
        places = domain.places
        places[("domain", domain.name)] = self.loc(name)

        def types(item: Group) -> None:
            for word, parent in self.typed(item[1:], lambda w: self.name(w, "a type")):
                if word == ROOT_TYPE:
                    continue  # `object - thing` would make the root a subtype; it stays the root
                self.declare(places, "type", word, word)
                domain.types[str(word)] = parent

        def constants(item: Group) -> None:
            for word, type_name in self.typed(item[1:], lambda w: self.name(w, "a constant")):
                self.declare(places, "constant", word, word)
                domain.constants[str(word)] = type_name

        def predicates(item: Group) -> None:
            for declaration in item[1:]:
                group = self.group(declaration, "a predicate declaration (name ?x ...)")
                if not group:
                    raise self.error(group, "expected a predicate declaration (name ?x ...)")
                name = self.declared_name(group[0], "predicate")
                self.declare(places, "predicate", name, name)
                parameters = self.typed(group[1:], self.variable, either=True)
                domain.predicates[str(name)] = Predicate(
                    str(name), tuple((Var(v[1:]), t) for v, t in parameters)
                )

        def functions(item: Group) -> None:
            parts = item[1:]
            for i, declaration in enumerate(parts):
                if declaration == "-" or (i and parts[i - 1] == "-"):
                    continue  # `- number`: the type of the functions before it
                group = self.group(declaration, "a function declaration (name ?x ...)")
                if not group:
                    raise self.error(group, "expected a function declaration (name ?x ...)")
                name = self.declared_name(group[0], "function")
                self.declare(places, "function", name, name)
                domain.functions[str(name)] = len(self.typed(group[1:], self.variable))

        def action(item: Group) -> None:
            domain.actions.append(self.action(item, places))

        self.sections(
            definition,
            {
                ":requirements": lambda item: self.requirements(item, domain.requirements),
                ":types": types,
                ":constants": constants,
                ":predicates": predicates,
                ":functions": functions,
                ":action": action,
            },
        )
        domain.type_uses = self.type_uses
        return domain

    def action(self, item: Group, places: Places) -> ActionDef:
        if len(item) < 2:
            raise self.error(item, "expected (:action NAME :parameters (...) ...)")
        name = self.name(item[1], "an action name")
        self.declare(places, "action", name, name)
        parts: dict[str, Item] = {}
        seen: Places = {}
        keys = (":parameters", ":precondition", ":effect")
        for i in range(2, len(item), 2):
            key = item[i]
            if not isinstance(key, Word) or key not in keys:
                raise self.error(key, f"expected one of {', '.join(keys)}, not {_shown(key)}")
            self.declare(seen, "part", key, key)
            if i + 1 == len(item):
                raise self.error(key, f"{key} needs a value after it")
            parts[key] = item[i + 1]
        parameters = self.variables(parts[":parameters"]) if ":parameters" in parts else []
        precondition = self.formula(parts[":precondition"]) if ":precondition" in parts else TRUE
        effects = self.effect(parts[":effect"]) if ":effect" in parts else []
        return ActionDef(
            str(name),
            parameters,
            precondition,
            [e for e in effects if isinstance(e, Effect)],
            [e for e in effects if isinstance(e, tuple)],
            self.loc(item),
        )

    def problem(self, definition: Group) -> ProblemDef:
        name = self.header(definition, "problem", "domain")
        if len(definition) < 3 or not isinstance(definition[2], Group) or not definition[2] or (
            definition[2][0] != ":domain"
        ):
            raise self.error(
                definition[2] if len(definition) > 2 else definition,
                "expected (:domain NAME) after the problem's name",
            )
        domain_name = self.name(self.arguments(definition[2], 1)[0], "a domain name")
        problem = ProblemDef(str(name), str(domain_name), self.loc(domain_name))
        places = problem.places

        def objects(item: Group) -> None:
            for word, type_name in self.typed(item[1:], lambda w: self.name(w, "an object")):
                self.declare(places, "object", word, word)
                problem.objects[str(word)] = type_name

        def init(item: Group) -> None:
            for element in item[1:]:
                self.limits.check()
                group = self.group(element, "a fact (predicate ...) or (= (function ...) number)")
                if group and group[0] == "=":
                    target, value = self.arguments(group, 2)
                    head = self.function_head(target)
                    self.declare(places, "value of", str(head), target)
                    number = self.number(value)
                    # plan costs count from 0: the initial total-cost is no cost of an action
                    if head.name != TOTAL_COST:
                        problem.function_values[head] = number
                else:
                    atom = self.atom(group)
                    problem.init.append((atom, self.where[id(atom)]))

        def goal(item: Group) -> None:
            problem.goal = self.formula(self.arguments(item, 1)[0])

        def metric(item: Group) -> None:
            optimization, target = self.arguments(item, 2)
            head = self.function_head(target)
            if optimization != "minimize" or head.name != TOTAL_COST or head.args:
                raise self.error(item, "only (:metric minimize (total-cost)) is supported")
            problem.metric = True

        self.sections(
            definition[1:],  # the (:domain NAME) is read: skip it like the header
            {
                ":requirements": lambda item: self.requirements(item, []),
                ":objects": objects,
                ":init": init,
                ":goal": goal,
                ":metric": metric,
            },
        )
        problem.type_uses = self.type_uses
        return problem
