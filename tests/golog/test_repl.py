"""The frame browser: queries, answers, commands, errors, completion, and the pipe contract."""

from __future__ import annotations

import io
import re
import subprocess
import sys
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from golog.frames import FrameStore
from golog.kb import KnowledgeBase
from golog.repl import Browser, main, taxonomy_lines

ROOT = Path(__file__).resolve().parents[2]

TAXONOMY = """
:- new_relation(isa, transitive, exclusion([subtypes]), subtypes).

Frame: entity {
colour: grey
}
Frame: tool {
mass: 2
}
Frame: resource {
isa: entity
}
Frame: robot {
isa: resource
speed: 3
}
Frame: gripper {
isa: resource, tool
}
Frame: gp1 {
isa: gripper
colour: red
}
Frame: gp2 {
isa: gripper
}
Frame: sony {
isa: robot
current_tool: gp1
}

parent(ann, bob).
parent(bob, cid).
parent(bob, dot).
grandparent(X, Z) :- parent(X, Y), parent(Y, Z).
"""

EMPTY = KnowledgeBase()        # for tests whose queries leave the knowledge base as it was
FIGURE6 = (ROOT / "tests" / "golog" / "data" / "figure6.golog").read_text()


def browse(text: str, kb_text: str = TAXONOMY, interactive: bool = False, kb=None, **options):
    """Run the browser over ``text``; (stdout, stderr, knowledge base)."""
    if kb is None:
        kb = KnowledgeBase()
        kb.load_text(kb_text, "test.golog")
    out, err = io.StringIO(), io.StringIO()
    status = Browser(kb, io.StringIO(text), out, err, interactive=interactive, **options).run()
    # from a pipe, any error message makes the exit status 1; at a terminal it stays 0
    assert status == (1 if err.getvalue() and not interactive else 0)
    return out.getvalue(), err.getvalue(), kb


def test_query_with_bindings_then_yes():
    out, err, _ = browse("?- grandparent(ann, Who).\n")
    assert out == "Who = cid ;\nWho = dot\nYes\n"
    assert err == ""


def test_question_mark_dash_is_optional_and_failure_says_no():
    out, _, _ = browse("grandparent(cid, W).\nparent(ann, bob).\n")
    assert out == "No\nYes\n"


def test_bindings_follow_the_query_variable_order():
    out, _, _ = browse("?- parent(P, C), P = bob.\n?- parent(bob, C), P = C.\n")
    assert out.splitlines() == ["P = bob", "C = cid ;", "P = bob", "C = dot", "Yes",
                                "C = cid", "P = cid ;", "C = dot", "P = dot", "Yes"]


def test_unbound_and_shared_variables():
    out, _, _ = browse("?- X = f(Y, A, A, _B).\n?- X = Y.\n?- length(L, 2).\n")
    lines = out.splitlines()
    assert lines[0] == "X = f(Y, A, A, _)"
    assert lines[1] == "Yes"
    assert lines[2] in ("X = Y", "Y = X")
    assert re.fullmatch(r"L = \[_G\d+, _G\d+\]|L = \[_, _\]", lines[4])


def test_a_cyclic_binding_is_named_not_printed_forever():
    out, _, _ = browse("?- X = f(X), Y = g(a).\n?- A = f(B, B), B = h(C, C), C = k.\n")
    assert out.splitlines() == ["X = ...  % a cyclic term (bound without the occurs check)", "Y = g(a)",
                                "Yes", "A = f(h(k, k), h(k, k))", "B = h(k, k)", "C = k", "Yes"]


def test_operators_and_strings_print_back_as_syntax():
    out, _, _ = browse('?- X = (a :- b, c), Y = "two words", Z = o#21, W = transfer^op_implementation.\n')
    assert out.splitlines()[:4] == ["X = (a :- b, c)", 'Y = "two words"', "Z = o#21",
                                    "W = transfer^op_implementation"]


def test_query_over_several_lines_and_several_queries_on_one_line():
    out, _, _ = browse("?- parent(ann,\n      X),\n   X = bob.\n?- X = 1. ?- Y = 2.\n")
    assert out == "X = bob\nYes\nX = 1\nYes\nY = 2\nYes\n"


def test_answers_from_a_pipe_stop_at_the_limit():
    out, _, _ = browse("?- between(1, 100, X).\n", answer_limit=5)
    assert out.splitlines() == ["X = 1 ;", "X = 2 ;", "X = 3 ;", "X = 4 ;", "X = 5 ;",
                                "% stopped after 5 answers; there are more", "Yes"]


@given(st.lists(st.integers(-50, 50), max_size=30), st.integers(1, 25))
@settings(max_examples=40, deadline=None)
def test_piped_answers_are_the_solutions_in_order(items, limit):
    kb = EMPTY
    query = f"?- member(X, [{', '.join(map(str, items))}]).\n"
    out, _, _ = browse(query, kb=kb, answer_limit=limit)
    lines = out.splitlines()
    shown = items[:limit]
    expected = [f"X = {v}" + (" ;" if i < len(items) - 1 else "") for i, v in enumerate(shown)]
    if len(items) > limit:
        expected.append(f"% stopped after {limit} answers; there are more")
    expected.append("Yes" if items else "No")
    assert lines == expected


def test_answers_start_on_a_new_line_after_output():
    out, _, _ = browse("?- write(hello).\n?- member(X, [1, 2]), write(X).\n?- write(done), nl.\n")
    assert out == "hello\nYes\n1\nX = 1 ;\n2\nX = 2\nYes\ndone\nYes\n"


def test_an_error_while_looking_for_the_next_answer_comes_after_the_answer():
    out, err, _ = browse("?- member(X, [1, 2, 3]), write(X), nl, X >= 2, Y is 1 / (X - 3).\n")
    assert out == "1\n2\nX = 2\nY = -1\n3\n"
    assert err == "error: evaluation error: zero_divisor\n"


def test_a_query_without_variables_is_proved_once():
    out, _, _ = browse("?- member(a, [a, a, a]).\n?- between(1, 3, _), write(hello), nl.\n")
    assert out == "Yes\nhello\nYes\n"


def test_interactive_asks_after_each_answer():
    # ; asks for another answer, Enter stops; after the last, ; finds none: No.
    text = "?- member(X, [a, b, c]).\n;\n\n?- member(X, [a]).\n;\n:quit\n?- never_run.\n"
    out, err, _ = browse(text, interactive=True)
    assert err == ""
    assert "?- X = a X = b Yes\n" in out
    assert "?- X = a No\n" in out
    assert out.startswith("Golog frame browser: 8 frames.")
    assert out.endswith("?- ")


def test_interactive_continuation_prompt():
    out, _, _ = browse("?- parent(ann,\nX).\n\n", interactive=True)
    assert "?- |    X = bob Yes" in out


def test_show_frame_prints_the_seed_figure_then_yes():
    kb = KnowledgeBase()
    kb.load_text(FIGURE6, "figure6.golog")
    out, err, _ = browse("?- show_frame(assemble_component).\n", kb=kb)
    assert err == ""
    assert out.startswith("Frame: assemble_component {\nisa: tasklevel_operator\nop_cost: 1\n")
    assert out.endswith("get_op_expansion: get_assemb_expansion_mth\n}\nYes\n")
    again = KnowledgeBase()
    again.load_text(out[: -len("Yes\n")], "shown.golog")
    assert again.snapshot() == kb.snapshot()


def test_tree_lists_each_frame_under_every_parent_and_marks_repeats():
    out, _, _ = browse(":tree\n")
    assert out.splitlines() == [
        "entity",
        "  resource",
        "    robot",
        "      sony",
        "    gripper  (also isa tool)",
        "      gp1",
        "      gp2",
        "tool",
        "  gripper  (see above)",
    ]
    out, _, _ = browse(":tree robot\n")
    assert out == "robot\n  sony\n"


@st.composite
def taxonomies(draw):
    """Random isa DAGs: frame i may only have parents among frames 0..i-1."""
    size = draw(st.integers(1, 12))
    parents = [draw(st.lists(st.integers(0, i - 1), unique=True, max_size=3)) if i else []
               for i in range(size)]
    return parents


@given(taxonomies())
@settings(max_examples=60, deadline=None)
def test_tree_shows_every_isa_edge_once(parents):
    store = FrameStore()
    for i, ps in enumerate(parents):
        store.new_frame(f"f{i}")
        if ps:
            store.new_slot(f"f{i}", "isa", *(f"f{p}" for p in ps))
    lines = taxonomy_lines(store)
    edges, stack, expanded = set(), [], []
    for line in lines:
        depth = (len(line) - len(line.lstrip())) // 2
        name = line.split()[0]
        del stack[depth:]
        if stack:
            edges.add((stack[-1], name))
        stack.append(name)
        if not line.endswith("(see above)"):
            expanded.append(name)
    assert sorted(expanded) == sorted(f"f{i}" for i in range(len(parents)))    # once each
    assert edges == {(f"f{p}", f"f{i}") for i, ps in enumerate(parents) for p in ps}
    roots = [line for line in lines if not line.startswith(" ")]
    assert roots == [f"f{i}" for i, ps in enumerate(parents) if not ps]


def test_slots_with_the_frame_each_comes_from():
    out, _, _ = browse(":slots gp1\n:slots sony\n")
    rows = [line.split(None, 2) for line in out.splitlines()]
    assert rows[0] == ["slot", "from", "values"]
    assert rows[1:4] == [["isa", "local", "gripper"], ["colour", "local", "red"], ["mass", "tool", "2"]]
    sony = rows[5:]
    assert ["speed", "robot", "3"] in sony and ["colour", "entity", "grey"] in sony
    assert ["current_tool", "local", "gp1"] in sony


def test_slots_show_values_computed_by_an_if_needed_demon():
    kb = KnowledgeBase()
    kb.load_text(TAXONOMY + """
    default_speed(_Frame, _Slot, _Old, 7).
    :- new_slot(gp2, speed), new_demon(gp2, speed, default_speed, if_read, after, alter_value).
    """)
    out, _, _ = browse(":slots gp2\n", kb=kb)
    assert ["speed", "local", "7"] in [line.split(None, 2) for line in out.splitlines()]


def test_frames_with_a_pattern():
    out, _, _ = browse(":frames gp*\n:frames\n:frames zz*\n")
    assert out.splitlines() == ["gp1", "gp2", "entity", "gp1", "gp2", "gripper", "resource", "robot",
                                "sony", "tool", "(no frame matches zz*)"]


def test_save_then_load_round_trip(tmp_path):
    target = tmp_path / "saved.golog"
    text = f"?- new_frame(gp3), add_value(gp3, isa, gripper).\n:save {target}\n"
    out, err, kb = browse(text)
    assert err == "" and out == f"Yes\nsaved {target}\n"
    out, err, fresh = browse(f":load {target}\n?- isa(gp3, P), mass(gp3, M).\n:tree tool\n", kb_text="")
    assert err == ""
    assert out.splitlines()[:3] == [f"loaded {target}", "P = gripper", "M = 2"]
    assert out.splitlines()[3:] == ["Yes", "tool", "  gripper  (also isa resource)", "    gp1", "    gp2", "    gp3"]
    assert fresh.snapshot() == kb.snapshot()
    assert [p.name for p in tmp_path.iterdir()] == ["saved.golog"]        # no temporary left


def test_save_to_a_missing_directory_is_an_error(tmp_path):
    out, err, _ = browse(f":save {tmp_path}/no/such/dir/kb.golog\n")
    assert out == ""
    assert err.startswith(f"error: cannot save {tmp_path}/no/such/dir/kb.golog")


def test_load_of_a_bad_file_names_file_line_and_column(tmp_path):
    bad = tmp_path / "bad.golog"
    bad.write_text("fact(a).\nrule(X) :- fact(X)), other.\n")
    out, err, kb = browse(f":load {bad}\n?- rule(X).\n")
    assert err.startswith(f"{bad}:2:19: syntax error: unexpected ')'")
    assert "  rule(X) :- fact(X)), other.\n" in err
    assert "\n  " + " " * 18 + "^\n" in err
    assert "Traceback" not in err
    assert "existence error" in err               # nothing of the bad file was loaded


def test_syntax_error_in_a_query_names_line_and_column():
    out, err, _ = browse("?- parent(ann, X).\n?- parent(ann\n   X).\n?- parent(ann, X).\n")
    assert out == "X = bob\nYes\nX = bob\nYes\n"
    first, source, caret = err.splitlines()
    assert first.startswith("<stdin>:3:4: syntax error: unexpected 'X', expected ')' or ','")
    assert (source, caret) == ("     X).", "     ^")


def test_syntax_error_column_without_the_question_mark_dash():
    _, err, _ = browse("parent(ann X).\n")
    assert err.splitlines()[0].startswith("<stdin>:1:12: syntax error: unexpected 'X', expected ')' or ','")
    assert err.splitlines()[2] == "  " + " " * 11 + "^"


def test_missing_full_stop_at_end_of_input():
    out, err, _ = browse("?- parent(ann, X)")
    assert out == ""
    assert err.startswith("<stdin>:1:18: syntax error: unexpected end of text")


def test_prolog_errors_are_described_without_traceback():
    out, err, _ = browse("?- X is 1 / 0.\n?- undefined_thing(X).\n?- atom_length(X, L).\n?- throw(oops).\n")
    assert out == ""
    assert err.splitlines() == ["error: evaluation error: zero_divisor",
                                "error: existence error: unknown procedure undefined_thing / 1",
                                "error: instantiation error: an argument is unbound where a value is needed",
                                "error: unhandled exception: oops"]


def test_errors_from_the_frame_engine():
    text = ("?- new_frame(robot).\n?- show_frame(nosuch).\n:slots nosuch\n:tree nosuch\n"
            "?- add_value(robot, isa, sony).\n?- speed(sony, S).\n")
    out, err, _ = browse(text)
    assert err.splitlines() == ["error: frame robot already exists",
                                "error: unknown frame nosuch",
                                "error: unknown frame nosuch",
                                "error: unknown frame nosuch",
                                "error: robot isa sony would make a cycle in isa"]
    assert out == "S = 3\nYes\n"           # the knowledge base is unchanged after the errors


def test_a_python_exception_below_is_reported_and_the_session_goes_on():
    kb = KnowledgeBase()
    kb.load_text(TAXONOMY)
    kb.engine.define("broken", 0, lambda engine: 1 / 0)
    out, err, _ = browse("?- broken.\n?- parent(ann, X).\n", kb=kb)
    assert err == "error: broken/0 raised ZeroDivisionError: division by zero\n"
    assert out == "X = bob\nYes\n"


def test_clauses_at_the_prompt_are_refused_with_advice():
    _, err, _ = browse("likes(X, Y) :- parent(X, Y).\n")
    assert err.startswith("error: that is a clause")
    assert "assertz" in err


def test_help_unknown_command_and_quit():
    out, err, _ = browse(":help\n:nonsense\n:quit\n?- parent(ann, X).\n")
    for command in (":tree", ":slots", ":frames", ":load", ":save", ":help", ":quit"):
        assert command in out
    assert "at most 20" in out
    assert err == "error: unknown command :nonsense (:help lists the commands)\n"
    assert "X = bob" not in out
    out, _, _ = browse("halt.\n?- parent(ann, X).\n")
    assert out == ""


def test_completion_of_commands_frames_and_files(tmp_path):
    kb = KnowledgeBase()
    kb.load_text(TAXONOMY)
    browser = Browser(kb, io.StringIO(), io.StringIO(), io.StringIO())
    assert browser.completions(":s", 0, ":s") == [":save ", ":slots "]
    assert browser.completions(":slots g", 7, "g") == ["gp1", "gp2", "gripper"]
    assert browser.completions("?- show_frame(ro", 14, "ro") == ["robot"]
    (tmp_path / "kb1.golog").write_text("")
    assert browser.completions(f":load {tmp_path}/k", 6, f"{tmp_path}/k") == [f"{tmp_path}/kb1.golog"]


def test_main_loads_files_and_reports_bad_ones(tmp_path):
    good = tmp_path / "good.golog"
    good.write_text("colour(sky, blue).\n")
    out, err = io.StringIO(), io.StringIO()
    assert main([str(good)], io.StringIO("?- colour(sky, C).\n"), out, err) == 0
    assert out.getvalue() == "C = blue\nYes\n"
    bad = tmp_path / "bad.golog"
    bad.write_text("Frame: x {\nisa: [\n}\n")
    out, err = io.StringIO(), io.StringIO()
    assert main([str(good), str(bad)], io.StringIO("?- true.\n"), out, err) == 1
    assert re.match(rf"{re.escape(str(bad))}:3:1: syntax error", err.getvalue())
    assert out.getvalue() == ""
    out, err = io.StringIO(), io.StringIO()
    assert main([str(tmp_path / "missing.golog")], io.StringIO(""), out, err) == 1
    assert "missing.golog" in err.getvalue() and "cannot read" in err.getvalue()


def test_through_a_pipe_as_a_subprocess(tmp_path):
    kb = tmp_path / "figure6.golog"
    kb.write_text(FIGURE6)
    script = "?- show_frame(assemble_component).\n:frames\n?- op_cost(F, C).\n?- foo(.\n"
    done = subprocess.run([sys.executable, "-m", "golog", str(kb)], input=script, text=True,
                          capture_output=True, cwd=ROOT, timeout=60)
    assert done.returncode == 1  # the syntax error on line 4; the other lines were answered
    assert done.stdout.startswith("Frame: assemble_component {\n")
    assert done.stdout.endswith("}\nYes\nassemble_component\nF = assemble_component\nC = 1\nYes\n")
    assert "?-" not in done.stdout.replace("?- show", "")         # no prompt, no banner
    assert done.stderr.startswith("<stdin>:4:8: syntax error")
    assert "Traceback" not in done.stderr


def test_at_a_terminal_answers_one_at_a_time_completes_and_keeps_history(tmp_path):
    pty = pytest.importorskip("pty")
    pytest.importorskip("readline")
    import os
    import select
    import time

    kb = tmp_path / "taxonomy.golog"
    kb.write_text(TAXONOMY)
    master, slave = pty.openpty()
    env = {**os.environ, "HOME": str(tmp_path), "TERM": "dumb"}
    process = subprocess.Popen([sys.executable, "-m", "golog", str(kb)], stdin=slave, stdout=slave,
                               stderr=slave, env=env, cwd=ROOT)
    os.close(slave)

    def read_until(marker: str) -> str:
        seen, deadline = b"", time.time() + 30
        while marker.encode() not in seen and time.time() < deadline:
            if select.select([master], [], [], 0.1)[0]:
                try:
                    seen += os.read(master, 4096)
                except OSError:
                    break
        text = seen.decode(errors="replace")
        assert marker in text, text
        return text

    try:
        assert "Golog frame browser: 8 frames" in read_until("?- ")
        os.write(master, b"isa(X, gripper).\n")
        read_until("X = gp1")
        os.write(master, b";\n")
        read_until("X = gp2")
        os.write(master, b"\n")
        read_until("Yes")
        os.write(master, b":sl\tsony\n")                       # Tab completes :slots
        assert "current_tool" in read_until("speed")
        os.write(master, b":quit\n")
        assert process.wait(timeout=30) == 0
    finally:
        if process.poll() is None:
            process.kill()
        os.close(master)
    history = (tmp_path / ".golog_history").read_text().splitlines()
    assert [line for line in history if not line.startswith("_HiStOrY_V2_")] == \
        ["isa(X, gripper).", ":slots sony", ":quit"]
