"""Knowledge bases: the seed's figures, text round trips, atomic saving, all-or-nothing loading."""

from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from golog.kb import KnowledgeBase, LoadError
from golog.reader import GologSyntaxError
from golog.terms import Struct, make_list

from .strategies import terms

DATA = Path(__file__).parent / "data"


@pytest.mark.parametrize("figure, frame", [("figure6.golog", "assemble_component"),
                                           ("figure7.golog", "assemble_cb1")])
def test_the_seed_figures_load_as_written_and_show_again_equal(figure, frame):
    kb = KnowledgeBase()
    kb.load(DATA / figure)
    shown = kb.show_frame(frame)
    assert shown.startswith(f"Frame: {frame} {{\n") and shown.endswith("\n}")
    again = KnowledgeBase()
    again.load_text(shown)
    assert again.snapshot() == kb.snapshot()
    assert again.show_frame(frame) == shown


def test_figure_6_reads_into_the_operator_structure():
    kb = KnowledgeBase()
    kb.load(DATA / "figure6.golog")
    (functionality,) = kb.get_values("assemble_component", "op_functionality")
    head, info, keep, delete, add = list(_items(functionality))
    assert head.name == "assemble_component" and len(head.args) == 7
    assert [c.name for c in _items(info)] == ["object_type", "part_tool", "component_contacts", "mate"]
    assert len(list(_items(keep))) == 8 and [c.name for c in _items(delete)] == ["object_in_robot"]
    implication = list(_items(keep))[-1].args[2]
    assert implication.name == "->"
    assert kb.get_value("assemble_component", "get_op_expansion") == "get_assemb_expansion_mth"


def _items(term):
    from golog.terms import iter_list

    return iter_list(term)


def test_directive_style_knowledge_bases_load_in_order():
    kb = KnowledgeBase()
    kb.load_text("""
        :- new_relation(isa, transitive, exclusion([subtypes]), subtypes).
        :- new_frame(robot), new_slot(robot, velocity, 10), new_slot(robot, entity_name).
        :- new_frame(sony_scara),
           new_slot(sony_scara, isa, robot),
           new_value(sony_scara, entity_name, 'SRX-4CH').
    """)
    assert kb.get_value("sony_scara", "velocity") == 10
    assert kb.get_value("sony_scara", "entity_name") == "SRX-4CH"
    assert kb.get_values("robot", "subtypes") == ["sony_scara"]


def test_a_failing_directive_is_a_warning_and_an_error_undoes_the_whole_file():
    kb = KnowledgeBase()
    kb.load_text(":- new_frame(a).\n:- fail.\n")
    assert kb.warnings and "2: warning: directive failed" in kb.warnings[-1]
    before = kb.snapshot()
    with pytest.raises(LoadError) as caught:
        kb.load_text("p(1).\n:- new_frame(b).\nFrame: c { isa: b }\n:- new_value(zzz, s, 1).\n", "bad.golog")
    assert caught.value.filename == "bad.golog" and caught.value.line == 4
    assert "unknown frame zzz" in str(caught.value)
    assert kb.snapshot() == before
    assert not kb.ask("catch(p(1), _, fail)")


def test_syntax_errors_leave_the_knowledge_base_as_it_was(tmp_path):
    kb = KnowledgeBase()
    kb.load_text("Frame: a { s: 1 }")
    before = kb.snapshot()
    path = tmp_path / "broken.golog"
    path.write_text("Frame: b { s: 2 }\nFrame: c { s: [1, 2 }\n")
    with pytest.raises(GologSyntaxError) as caught:
        kb.load(path)
    assert caught.value.line == 2 and str(path) in str(caught.value)
    assert kb.snapshot() == before


def test_bad_frame_text_errors_name_the_place():
    kb = KnowledgeBase()
    kb.load_text(":- new_relation(isa, transitive, exclusion([subtypes]), subtypes).")
    with pytest.raises(LoadError, match=r"kb.golog:3: .*b\.isa: nothing is not a frame"):
        kb.load_text("Frame: a { }\nFrame: b {\nisa: nothing\n}\n", "kb.golog")
    with pytest.raises(LoadError, match="cycle in isa"):
        kb.load_text("Frame: a { isa: b }\nFrame: b { isa: a }\n", "kb.golog")
    with pytest.raises(LoadError, match="defined twice"):
        kb.load_text("Frame: a { }\nFrame: a { }\n", "kb.golog")


def test_save_is_atomic(tmp_path, monkeypatch):
    kb = KnowledgeBase()
    kb.load_text("Frame: a { s: 1 }")
    path = tmp_path / "kb.golog"
    kb.save(path)
    saved = path.read_text()
    kb.load_text("Frame: b { s: 2 }")

    def crash(*args):
        raise OSError("disk on fire")

    import golog.kb

    monkeypatch.setattr(golog.kb.os, "replace", crash)
    with pytest.raises(OSError):
        kb.save(path)
    assert path.read_text() == saved
    assert [p.name for p in tmp_path.iterdir()] == ["kb.golog"]


names = st.sampled_from(["a", "b", "c", "robot", "o#1", "tool place", "x_1"])


@st.composite
def knowledge_bases(draw):
    kb = KnowledgeBase()
    kb.load_text(":- new_relation(isa, transitive, exclusion([subtypes]), subtypes).\n"
                 ":- new_relation(uses, intransitive, inclusion([size]), used_by).\n"
                 "double(_, _, In, Out) :- Out = twice(In).\n")
    frames = draw(st.lists(names, min_size=1, max_size=6, unique=True))
    store = kb.frames
    for name in frames:
        store.new_frame(name)
    for index, name in enumerate(frames):
        if index and draw(st.booleans()):
            store.new_slot(name, "isa", frames[draw(st.integers(0, index - 1))])
        for slot in draw(st.lists(st.sampled_from(["size", "colour", "label", "parts"]), max_size=3, unique=True)):
            store.new_slot(name, slot)
            for value in draw(st.lists(terms(6), max_size=3)):
                store.add_value(name, slot, value)
        if draw(st.booleans()):
            store.add_value(name, "uses", draw(st.sampled_from(frames)))
        if draw(st.booleans()):
            store.new_demon(name, "size", "double", "if_read", "after", "alter_value")
    for _ in range(draw(st.integers(0, 3))):
        kb.add_clause(Struct("fact", (draw(terms(5)), make_list([draw(terms(4))]))))
    return kb


@settings(max_examples=60, deadline=None)
@given(knowledge_bases())
def test_a_knowledge_base_saves_to_text_and_loads_back_equal(kb):
    text = kb.to_text()
    again = KnowledgeBase()
    again.load_text(text)
    assert again.snapshot() == kb.snapshot()
    assert again.to_text() == text


def test_a_file_that_is_not_utf8_is_a_load_error_naming_the_line(tmp_path):
    path = tmp_path / "latin1.golog"
    path.write_bytes(b"p(1).\n% caf\xe9\n")
    with pytest.raises(LoadError, match=r"latin1.golog:2: not UTF-8 text"):
        KnowledgeBase().load(path)


def test_a_save_that_cannot_be_written_names_the_file_not_a_temporary(tmp_path):
    import pytest as _pytest

    from golog.files import write_atomically
    with _pytest.raises(OSError) as raised:
        write_atomically(tmp_path / "missing" / "kb.golog", "x")
    assert raised.value.filename == str(tmp_path / "missing" / "kb.golog")
    assert list(tmp_path.iterdir()) == []
