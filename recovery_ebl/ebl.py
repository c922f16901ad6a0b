"""Explanation-based generalisation of recovery episodes (seed 001, section 4; original-system.md,
"Learned recovery").

An episode is the failed task operation, its diagnosis and the recovery plan that worked. It is
replayed twice in lock-step: once concrete (the ground operations as executed) and once with every
operator taken with fresh variables. Each precondition of each recovery step is matched to the most
recent fact that supported it: a fact the failed operation relied on or the diagnosis identified
(the failure's supports: the original over-generalised without them), or a fact an earlier step
added. Only those supports unify variables, so a constant that plays one role becomes one variable
and constants that merely coincide stay apart. Preconditions nothing in the episode supported become
the schema's conditions, checked against the state when the schema is reused.

A `Schema` is one golog term, episode(Failed, Failure, Facts, Conditions, Steps), so that its
variables are shared across the parts; abstraction through the operator taxonomy gives its skeleton.
"""
from __future__ import annotations

from dataclasses import dataclass

from golog.errors import PrologError
from golog.kb import KnowledgeBase
from golog.reader import read_term
from golog.terms import Struct, Term, Var, bind_unify, list_items, make_list, rename, resolve, term_variables, undo
from golog.writer import term_to_text
from planner.frames import FrameOperator, FrameTask, _is_negative, _is_quantified, conjunction, fact_of, fact_term
from planner.operation import TaskOperation

from .errors import SupervisorError

# what abstraction drops (seed 001: "the use of a taxonomy of operators ... enables to ignore some
# parameters and some operations"): tool and pallet handling
HANDLING = ("get_tool", "store_tool", "feed_pallet", "putaway_pallet")


@dataclass
class Schema:
    """A generalised recovery episode."""
    failed: Term                  # the failed operator's head, with variables
    failure: str                  # the execution failure class
    facts: list[Term]             # what the diagnosis identified (defective(Obj), ...), with variables
    conditions: list[Term]        # what must hold when the schema is reused
    steps: list[Term]             # the recovery's operator heads, with variables

    @property
    def operator(self) -> str:
        return _functor(self.failed)

    def term(self) -> Struct:
        return Struct("episode", (self.failed, self.failure, make_list(self.facts), make_list(self.conditions),
                                  make_list(self.steps)))

    def text(self) -> str:
        return term_to_text(self.term(), quoted=True)

    @classmethod
    def from_text(cls, text: str) -> Schema:
        term = read_term(text)
        if not (isinstance(term, Struct) and term.name == "episode" and len(term.args) == 5):
            raise SupervisorError(f"not an episode schema: {text[:80]}")
        failed, failure, facts, conditions, steps = term.args
        fact_items, condition_items, step_items = (list_items(p) for p in (facts, conditions, steps))
        if fact_items is None or condition_items is None or step_items is None or not isinstance(failure, str):
            raise SupervisorError(f"not an episode schema: {text[:80]}")
        return cls(failed, failure, fact_items, condition_items, step_items)

    def fresh(self) -> Schema:
        return Schema(*_fresh_parts(self))

    def skeleton(self, kb: KnowledgeBase | None = None) -> list[str]:
        """The abstract plan: the steps without tool and pallet handling, each by its abstract
        operator (the operator frame's abstract_operator slot, else its own name), repeats grouped."""
        out: list[str] = []
        for step in self.steps:
            name = _functor(step)
            if name in HANDLING:
                continue
            abstract = kb.get_value(name, "abstract_operator") if kb is not None else None
            name = str(abstract) if abstract not in (None, "nil") else name
            if out and out[-1].split("*")[0] == name:
                count = int(out[-1].split("*")[1]) + 1 if "*" in out[-1] else 2
                out[-1] = f"{name}*{count}"
            else:
                out.append(name)
        return out


# a schema's parts: the failed head, the failure class, the facts, the conditions, the steps
SchemaParts = tuple[Term, str, list[Term], list[Term], list[Term]]


def _fresh_parts(schema: Schema) -> SchemaParts:
    failed, _, facts, conditions, steps = rename(schema.term()).args   # one term: the sharing stays
    return failed, schema.failure, _items(facts), _items(conditions), _items(steps)


def _items(term: Term) -> list[Term]:
    """The items of a golog list (one of those a schema is made of)."""
    items = list_items(term)
    if items is None:
        raise SupervisorError(f"{term_to_text(term)} is not a list")
    return items


def _functor(term: Term) -> str:
    return term.name if isinstance(term, Struct) else str(term)


def generalise(frame_task: FrameTask, failed: TaskOperation, failure: str, facts: list[tuple],
               recovery: list[TaskOperation]) -> Schema:
    """The schema of an episode: the failed task operation, the failure class, the facts the
    diagnosis identified (ground tuples) and the recovery's task operations in the order they
    were executed."""
    trail: list = []
    try:
        variable = frame_task.operators[failed.operator].fresh()
        concrete = frame_task.operators[failed.operator].fresh()
        if not bind_unify(concrete.head, failed.head, trail):
            raise SupervisorError(f"{failed.text()} is not an instance of its operator {failed.operator}")
        # the failure's supports: what the failed operation relied on, and what the diagnosis found
        supports: list[tuple[tuple, object]] = []
        for ct, vt in zip(concrete.keep + concrete.delete, variable.keep + variable.delete):
            if _is_state_fact(ct):
                supports.append((fact_of(resolve(ct)), vt))
        generalised_facts = []
        for fact in facts:
            term = _variablise(fact, failed.head, variable.head)
            generalised_facts.append(term)
            supports.append((fact, term))
        conditions = []
        steps = []
        for step in recovery:
            v = frame_task.operators[step.operator].fresh()
            c = frame_task.operators[step.operator].fresh()
            if not bind_operator(frame_task.kb, c, step.head, trail):
                raise SupervisorError(f"{step.text()} is not an instance of its operator {step.operator}")
            conditions.extend(v.info)
            for cp, vp in zip(c.keep + c.delete, v.keep + v.delete):
                if not _is_state_fact(cp):
                    conditions.append(_on_state(vp))
                    continue
                fact = fact_of(resolve(cp))
                support = next((s for s in reversed(supports) if s[0] == fact), None)
                if support is None:
                    conditions.append(Struct("holds", (vp,)))
                elif not bind_unify(vp, support[1], trail):
                    raise SupervisorError(f"{step.text()}: its precondition {term_to_text(resolve(cp))} does not "
                                          "unify with the fact that supported it")
            deleted = {fact_of(resolve(t)) for t in c.delete if _is_state_fact(t)}
            supports = [s for s in supports if s[0] not in deleted]
            supports.extend((fact_of(resolve(ca)), va) for ca, va in zip(c.add, v.add))
            steps.append(v.head)
        schema_term = resolve(Struct("episode", (variable.head, failure, make_list(generalised_facts),
                                                 make_list(_unique(conditions)), make_list(steps))))
    finally:
        undo(trail, 0)
    failed_head, _, facts_term, conditions_term, steps_term = schema_term.args
    return Schema(failed_head, failure, _items(facts_term), _items(conditions_term), _items(steps_term))


def bind_operator(kb: KnowledgeBase, operator: FrameOperator, head: Term, trail: list,
                  state: set[tuple] | None = None) -> bool:
    """Bind a fresh operator copy to a ground head, then its other parameters: from the facts of
    `state` that match its state literals, and by its Info conditions in the knowledge base (the
    next object name of feed_part). False if some parameter stays unbound."""
    parameters = operator.parameters()
    if not bind_unify(operator.head, head, trail):
        return False
    for literal in operator.keep + operator.delete if state else []:
        if not _is_state_fact(literal) or not term_variables(literal):
            continue
        for fact in sorted(state or ()):
            mark = len(trail)
            if fact[0] == _functor(resolve(literal)) and bind_unify(literal, fact_term(fact), trail):
                break
            undo(trail, mark)
    for _ in kb.engine.solve(conjunction(operator.info)):
        if not any(term_variables(resolve(v)) for v in parameters):
            # keep the bindings of this solution: copy them onto the trail's variables
            values = [resolve(v) for v in parameters]
            break
    else:
        return False
    return all(bind_unify(v, value, trail) for v, value in zip(parameters, values))


def _on_state(literal: Term) -> Term:
    """A negative or quantified state literal with its facts read from the state: F as holds(F),
    not(F) as not(holds(F)), all(C, List, G) as all(C, List, G') with G's facts read so too, and
    so for the lists and implications (A -> B) inside it (a quantified precondition, all(C, Prec,
    assembled(C, Prod, Fix)), is about the state, not a procedure of the knowledge base)."""
    literal = resolve(literal)
    items = list_items(literal) if not isinstance(literal, str) or literal == "[]" else None
    if items is not None:
        return make_list([_on_state(item) for item in items])
    if isinstance(literal, Struct) and _is_negative(literal):
        return Struct("not", (_on_state(literal.args[0]),))
    if isinstance(literal, Struct) and _is_quantified(literal):
        variable, listed, goal = literal.args
        return Struct("all", (variable, listed, _on_state(goal)))
    if isinstance(literal, Struct) and literal.name == "->" and len(literal.args) == 2:
        return Struct("->", (_on_state(literal.args[0]), _on_state(literal.args[1])))
    return Struct("holds", (literal,))


def _is_state_fact(term: Term) -> bool:
    return not _is_negative(term) and not _is_quantified(term)


def _variablise(fact: tuple, concrete_head: Term, variable_head: Term) -> Term:
    """A diagnosis fact with each constant that is an argument of the failed operation replaced by
    that argument's variable (other constants stay: they are not linked to the plan)."""
    values = list(concrete_head.args) if isinstance(concrete_head, Struct) else []
    variables = list(resolve(variable_head).args) if isinstance(variable_head, Struct) else []
    args = []
    for value in fact[1:]:
        args.append(variables[values.index(value)] if value in values else value)
    return Struct(fact[0], tuple(args)) if args else fact[0]


def _unique(terms: list[Term]) -> list[Term]:
    seen: set[str] = set()
    out: list[Term] = []
    for t in terms:
        key = term_to_text(resolve(t))
        if key not in seen:
            seen.add(key)
            out.append(t)
    return out


def instantiate(kb: KnowledgeBase, schema: Schema, failed: TaskOperation, failure: str,
                state: set[tuple], on_state: bool = True) -> tuple[list[Term], list[tuple]] | None:
    """The schema applied to a failure: (the recovery's ground operator heads, the facts it assumes),
    or None when it does not apply (another failure, a head that does not unify, a condition that
    does not hold). A condition holds(F) is a fact of `state`, the others are asked of the
    knowledge base; without `on_state`, only the conditions on the failure's own objects (those of
    the failed operation and the diagnosis's facts) are asked, none of the state, and the steps keep
    the variables the others would bind (they are then adapted to the state by planning along
    them, which binds them step by step)."""
    if schema.failure != failure:
        return None
    fresh = schema.fresh()
    facts_list = make_list([fact_term(f) for f in sorted(state)])
    own = {id(v) for v in term_variables(Struct("own", (fresh.failed, make_list(fresh.facts))))}
    conditions = fresh.conditions if on_state else \
        [c for c in fresh.conditions if not _on_state_condition(c) and all(id(v) in own for v in term_variables(c))]
    goals = [Struct("=", (fresh.failed, failed.head))] + [_condition_goal(c, facts_list) for c in conditions]
    answer = Var("Answer")
    goals.append(Struct("=", (answer, make_list([make_list(fresh.steps), make_list(fresh.facts)]))))
    try:
        for _ in kb.engine.solve(conjunction(goals)):
            steps_term, facts_term = _items(resolve(answer))
            steps = _items(steps_term)
            if on_state and any(_has_variables(s) for s in steps):
                continue
            return steps, [fact_of(f) for f in _items(facts_term)]
    except PrologError as error:
        raise SupervisorError(f"the episode's conditions cannot be evaluated in this knowledge base: {error}") \
            from None
    return None


def _condition_goal(condition: Term, facts_list: Term) -> Term:
    """A condition as a goal: holds(F) a member of the state's facts, not(holds(F)) not one,
    all(C, List, G) with G read so, a list the conjunction of its items, A -> B as not (A and not B)."""
    condition = resolve(condition)
    items = list_items(condition) if not isinstance(condition, str) or condition == "[]" else None
    if items is not None:
        return conjunction([_condition_goal(item, facts_list) for item in items]) if items else "true"
    if isinstance(condition, Struct) and condition.name == "holds" and len(condition.args) == 1:
        return Struct("member", (condition.args[0], facts_list))
    if isinstance(condition, Struct) and _is_negative(condition):
        return Struct("\\+", (_condition_goal(condition.args[0], facts_list),))
    if isinstance(condition, Struct) and _is_quantified(condition):
        variable, listed, goal = condition.args
        return Struct("all", (variable, listed, _condition_goal(goal, facts_list)))
    if isinstance(condition, Struct) and condition.name == "->" and len(condition.args) == 2:
        # an implication holds unless its premise holds and its conclusion does not
        premise, conclusion = (_condition_goal(c, facts_list) for c in condition.args)
        return Struct("\\+", (Struct(",", (premise, Struct("\\+", (conclusion,)))),))
    return condition


def _on_state_condition(condition: Term) -> bool:
    """Whether a schema condition is about the state (holds(F), not(holds(F)), all/3 over them)."""
    condition = resolve(condition)
    if isinstance(condition, Struct) and _is_negative(condition):
        return _on_state_condition(condition.args[0])
    if isinstance(condition, Struct) and _is_quantified(condition):
        return _on_state_condition(condition.args[2])
    return isinstance(condition, Struct) and condition.name == "holds" and len(condition.args) == 1


def _has_variables(term: Term) -> bool:
    return bool(term_variables(term))
