"""Prolog exceptions as Python exceptions, with ISO-style error terms."""

from __future__ import annotations

from golog.terms import Struct, Term, Var, resolve


class GologError(Exception):
    """The root of golog's errors: syntax, loading, frames and Prolog exceptions."""


class PrologError(GologError):
    """A Prolog exception; ``term`` is the thrown ball."""

    def __init__(self, term: Term) -> None:
        self.term = resolve(term)
        super().__init__(describe(self.term))


def _error(formal: Term, context: Term | None = None) -> PrologError:
    return PrologError(Struct("error", (formal, context if context is not None else Var())))


def instantiation_error() -> PrologError:
    return _error("instantiation_error")


def type_error(expected: str, culprit: Term) -> PrologError:
    return _error(Struct("type_error", (expected, culprit)))


def domain_error(domain: str, culprit: Term) -> PrologError:
    return _error(Struct("domain_error", (domain, culprit)))


def existence_error(kind: str, what: Term) -> PrologError:
    return _error(Struct("existence_error", (kind, what)))


def evaluation_error(what: str) -> PrologError:
    return _error(Struct("evaluation_error", (what,)))


def representation_error(what: str) -> PrologError:
    return _error(Struct("representation_error", (what,)))


def resource_error(what: str) -> PrologError:
    return _error(Struct("resource_error", (what,)))


def syntax_error(what: str) -> PrologError:
    return _error(Struct("syntax_error", (what,)))


def permission_error(action: str, kind: str, what: Term, context: Term | None = None) -> PrologError:
    """ISO's ``permission_error(Action, Type, Culprit)``; ``context``, when given, is the error's
    second argument, ``context(Name/Arity, Message)``."""
    return _error(Struct("permission_error", (action, kind, what)), context)


def system_error(name: str, arity: int, error: Exception) -> PrologError:
    """A Python exception raised inside the built-in or procedure ``name/arity``."""
    from golog.terms import String

    message = f"{name}/{arity} raised {type(error).__name__}: {error}"
    return _error(Struct("system_error", (String(message),)))


def golog_error(message: str, *culprits: Term) -> PrologError:
    """An error of the frame engine: ``error(golog_error(Message, Culprits), _)``."""
    from golog.terms import String, make_list

    return _error(Struct("golog_error", (String(message), make_list(culprits))))


def describe(ball: Term) -> str:
    """A readable sentence for an error term; a message in its context, ``context(_, Message)``,
    follows after a colon."""
    from golog.terms import String, deref
    from golog.writer import term_to_text

    ball = deref(ball)
    if not (isinstance(ball, Struct) and ball.name == "error" and len(ball.args) == 2):
        return "unhandled exception: " + term_to_text(ball)
    text = _formal_text(deref(ball.args[0]))
    context = deref(ball.args[1])
    if isinstance(context, Struct) and context.name == "context" and len(context.args) == 2:
        message = deref(context.args[1])
        if isinstance(message, (str, String)):
            return f"{text}: {message if isinstance(message, str) else message.value}"
    return text


#: The sentence for each formal error term, its arguments written in the places {0}, {1}, ...
_SENTENCES = {
    ("type_error", 2): "type error: expected {0}, found {1}",
    ("domain_error", 2): "domain error: {1} is not in the domain {0}",
    ("existence_error", 2): "existence error: unknown {0} {1}",
    ("evaluation_error", 1): "evaluation error: {0}",
    ("representation_error", 1): "representation error: out of the range of {0}",
    ("resource_error", 1): "resource error: out of {0}",
    ("syntax_error", 1): "syntax error: {0}",
    ("permission_error", 3): "permission error: cannot {0} {1} {2}",
    ("occurs_check", 2): "occurs check: {0} cannot be bound to {1}, which contains it",
}


def _formal_text(formal: Term) -> str:
    """A sentence for the formal part of an error term, ``error(Formal, Context)``."""
    from golog.terms import String, deref
    from golog.writer import term_to_text

    if formal == "instantiation_error":
        return "instantiation error: an argument is unbound where a value is needed"
    if isinstance(formal, Struct):
        args = [deref(a) for a in formal.args]
        if formal.name in ("system_error", "golog_error") and args:
            return args[0].value if isinstance(args[0], String) else term_to_text(args[0])
        sentence = _SENTENCES.get((formal.name, len(args)))
        if sentence is not None:
            return sentence.format(*(term_to_text(a) for a in args))
    return "error: " + term_to_text(formal)
