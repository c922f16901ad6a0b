"""Reading and writing text: round trips, the seed's figures, errors that point at the text."""

import random

import pytest
from hypothesis import given, settings

from golog.reader import Clause, Directive, FrameDef, GologSyntaxError, Query, parse, read_term
from golog.terms import String, Struct, Var, variant
from golog.writer import term_to_text

from .strategies import terms


@settings(max_examples=500, deadline=None)
@given(terms())
def test_written_terms_read_back_equal(term):
    text = term_to_text(term)
    assert variant(read_term(text), term), text


@pytest.mark.parametrize("text, expected", [
    ("X is Y + 1 * 2 - -3", "is(X, '-'('+'(Y, '*'(1, 2)), -3))"),
    ("a :- b, c ; d -> e", "':-'(a, ';'(','(b, c), '->'(d, e)))"),
    ("\\+ a, b", "','((\\+ a), b)"),
    ("- 1", "'-'(1)"),
    ("-1", "-1"),
    ("a - -1", "'-'(a, -1)"),
    ("2 ^ 3 ^ 4", "'^'(2, '^'(3, 4))"),
    ("1 - 2 - 3", "'-'('-'(1, 2), 3)"),
    ("transfer^op_implementation", "'^'(transfer, op_implementation)"),
    ("o#21", "'o#21'"),
    ("[a, b|T]", "'.'(a, '.'(b, T))"),
    ("{a, b}", "'{}'(','(a, b))"),
    ("f((a :- b), (c, d))", "f(':-'(a, b), ','(c, d))"),
    ("X = \"it's\"", "'='(X, \"it's\")"),
    ("0'a + 0x1F", "'+'(97, 31)"),
    ("all(C, L, [a(C)] -> [b(C)])", "all(C, L, '->'('.'(a(C), []), '.'(b(C), [])))"),
])
def test_operators_and_special_syntax(text, expected):
    assert variant(read_term(text), _canonical(expected))


def _canonical(text):
    """Parse a term written in canonical form with the same reader."""
    return read_term(text)


def test_a_functor_may_be_separated_from_its_arguments_by_white_space():
    assert variant(read_term("assemble_component\n  (R, T)"), read_term("assemble_component(R, T)"))
    # but an operator followed by a parenthesis stays an operator
    assert variant(read_term("X is (1 + 2)"), Struct("is", (Var("X"), Struct("+", (1, 2)))))


def test_items_of_a_file():
    items = parse(":- dynamic foo/1.\nfoo(1).\nbar(X) :- foo(X).\n?- bar(Y).\nFrame: f {\nisa: g\n}\n")
    assert [type(i) for i in items] == [Directive, Clause, Clause, Query, FrameDef]
    assert items[3].variables.keys() == {"Y"}
    assert items[4].name == "f" and items[4].slots[0].name == "isa"


def test_variables_are_scoped_per_clause_and_per_slot_value():
    items = parse("p(X) :- q(X).\nr(X).\nFrame: f {\ns: g(X), h(X)\n}\n")
    first, second = items[0], items[1]
    assert first.head.args[0] is first.body.args[0]
    assert first.head.args[0] is not second.head.args[0]
    g, h = items[2].slots[0].values
    assert g.args[0] is not h.args[0]


@pytest.mark.parametrize("text, line, column, fragment", [
    ("foo(a.\n", 1, 6, "foo(a."),
    ("ok.\nfoo(,).\n", 2, 5, "foo(,)."),
    ("ok.\nbad(X Y).\n", 2, 7, "bad(X Y)."),
    ("a :- b\n", 1, 7, "a :- b"),
    ("Frame: f {\nisa g h\n}\n", 2, 1, "isa g h"),
    ("p :- X = 'unterminated.\n", 1, 10, "p :- X = 'unterminated."),
])
def test_syntax_errors_name_line_and_column_and_show_the_line(text, line, column, fragment):
    with pytest.raises(GologSyntaxError) as caught:
        parse(text, "kb.golog")
    error = caught.value
    assert (error.filename, error.line) == ("kb.golog", line)
    assert error.column == column
    assert fragment in str(error) and f"kb.golog:{line}:{column}" in str(error)


@pytest.mark.parametrize("text, expected", [
    (r"'\x41\b'", "Ab"), (r"'it''s'", "it's"), (r"'a\nb'", "a\nb"), (r"'\\'", "\\"), (r"'\'\"'", "'\""),
    (r'"say ""hi"""', String('say "hi"')), (r'"a\x263a\ b"', String("a\u263a b")), (r"0'\\", 92), ("0'''", 39),
])
def test_escapes_and_doubled_quotes(text, expected):
    assert read_term(text) == expected


@pytest.mark.parametrize("text, column, escape", [
    (r"p :- X = '\x41'.", 10, r"\x41"),
    (r'p(ok, f("\xZZ\\")).', 9, r"\x"),
    (r"p(0'\x).", 3, r"\x"),
    (r"'\x110000\ '(a) :- true.", 1, "\\x110000\\"),
])
def test_a_bad_escape_is_a_syntax_error_at_its_token(text, column, escape):
    with pytest.raises(GologSyntaxError) as caught:
        parse("ok.\n" + text + "\n", "kb.golog")
    assert (caught.value.line, caught.value.column) == (2, column)
    assert str(caught.value).startswith(f"kb.golog:2:{column}: syntax error: bad escape {escape}:")
    assert caught.value.source_line == text


def test_a_comment_never_closed_is_an_error_where_it_opens():
    with pytest.raises(GologSyntaxError, match=r"^kb.golog:2:4: syntax error: a comment that is never closed"):
        parse("p.\nq. /* a comment\nr.\n", "kb.golog")
    assert len(parse("p. /**/ q. /***/ r. /* * / */ s. % /* not a comment here\nt.")) == 5


SAMPLES = [
    "p(X, Y) :- q(X, [a, b|T]), \\+ r(Y), X is Y * 2 + 1, !.\n",
    ":- new_relation(isa, transitive, exclusion([subtypes]), subtypes).\n",
    "Frame: sony {\nisa: robot\ntcp: [0, 0, -80, 0]\nlabel: 'SRX-4CH', \"s\"\n}\n",
    "?- findall(X, member(X, [1,2,3]), L).\n",
]


@pytest.mark.parametrize("seed", range(40))
def test_mutated_text_gives_only_our_syntax_errors(seed):
    rng = random.Random(seed)
    text = list(rng.choice(SAMPLES))
    for _ in range(rng.randint(1, 4)):
        position = rng.randrange(len(text))
        action = rng.random()
        if action < 0.4:
            del text[position]
        elif action < 0.8:
            text.insert(position, rng.choice("()[]{},.;:|'\"%\\-+ \nXa0#"))
        else:
            text[position] = rng.choice("()[]{},.;'\"a ")
    try:
        parse("".join(text), "fuzz.golog")
    except GologSyntaxError as error:
        assert error.filename == "fuzz.golog" and error.line >= 1


@pytest.mark.parametrize("text, expected", [
    ("X is -(5, 2)", Struct("is", (Var("X"), Struct("-", (5, 2))))),
    ("Z = +(a, b)", Struct("=", (Var("Z"), Struct("+", ("a", "b"))))),
    ("maplist(=(a), L)", Struct("maplist", (Struct("=", ("a",)), Var("L")))),
    ("=(a, b)", Struct("=", ("a", "b"))),
    ("-(1)", Struct("-", (1,))),
    ("- (1)", Struct("-", (1,))),
    ("N1 is N-(1)", Struct("is", (Var("N1"), Struct("-", (Var("N"), 1))))),
    ("a=(b)", Struct("=", ("a", "b"))),
    ("f(-, +)", Struct("f", ("-", "+"))),
    ("[-|T]", Struct(".", ("-", Var("T")))),
    ("X = (is)", Struct("=", (Var("X"), "is"))),
    ("(,)", ","),
    ("X = \\+ a", Struct("=", (Var("X"), Struct("\\+", ("a",))))),
    ("2 ** -X", Struct("**", (2, Struct("-", (Var("X"),))))),
    ("- - 1", Struct("-", (Struct("-", (1,)),))),
])
def test_a_name_against_a_parenthesis_is_a_functor_and_operators_may_stand_alone(text, expected):
    assert variant(read_term(text), expected)


@pytest.mark.parametrize("text, column, message", [
    ("p :- X = / a.", 10, "unexpected '/', expected a term (an operator is an atom alone"),
    ("p :- f(a, :- b).", 11, "unexpected ':-', expected a term"),
    ("p :- ; a.", 6, "unexpected ';', expected a term"),
])
def test_an_operator_where_an_operand_must_be_is_an_error_at_the_operator(text, column, message):
    with pytest.raises(GologSyntaxError) as caught:
        parse(text, "kb.golog")
    assert caught.value.column == column and caught.value.message.startswith(message)


def test_terms_nested_deeper_than_the_recursion_limit_read():
    depth = 20_000
    for text, levels in [("f(" * depth + "a" + ")" * depth, depth), ("(" * depth + "a" + ")" * depth, 0),
                         ("- " * depth + "a", depth), ("[" * depth + "]" * depth, depth - 1)]:
        term = read_term(text)
        for _ in range(levels):
            term = term.args[0]
        assert term == ("[]" if text.startswith("[") else "a")


def test_a_list_of_a_hundred_thousand_elements_reads():
    term = read_term("[" + ", ".join(map(str, range(100_000))) + "]")
    count = 0
    while isinstance(term, Struct):
        assert term.args[0] == count
        term, count = term.args[1], count + 1
    assert count == 100_000 and term == "[]"


@pytest.mark.parametrize("term", [
    Struct("-", (Struct("**", (2, 3)),)),      # was written -2**3, which reads as (-2)**3
    Struct("-", (Struct("^", (2.5, 3)),)),
    Struct("-", (Struct("^", ("a", 3)),)),
])
def test_a_minus_before_a_term_that_starts_with_a_digit_is_no_negative_number(term):
    text = term_to_text(term)
    assert read_term(text) == term, text
