"""Frames: relations as inheritance channels, inverses, defaults, demons and methods."""

import pytest

from golog.errors import PrologError
from golog.frames import FrameError
from golog.kb import KnowledgeBase
from golog.terms import make_list

TAXONOMY = """
:- new_relation(isa, transitive, exclusion([subtypes]), subtypes).
:- new_relation(operators, intransitive, inclusion([isa, op_execute]), performed_by).
:- new_relation(current_tool, intransitive, inclusion([tcp_location]), in_robot).
Frame: entity { colour: grey  weight: 1 }
Frame: resource { isa: entity  colour: blue }
Frame: machine { isa: entity  colour: red  weight: 5 }
Frame: robot { isa: resource, machine  velocity: 10  current_tool: }
Frame: gripper { isa: resource  tcp_location: [0, 0, 0] }
Frame: gp_1 { isa: gripper  tcp_location: [0, 0, -80] }
Frame: gp_2 { isa: gripper }
Frame: sony { isa: robot }
Frame: robot_operator { isa: entity  op_implementation: move_mth  op_execute: run_mth }
Frame: transfer { isa: robot_operator  performed_by: robot }
"""


@pytest.fixture
def kb():
    kb = KnowledgeBase()
    kb.load_text(TAXONOMY)
    return kb


def one(kb, query):
    answers = list(kb.query(query))
    assert len(answers) == 1, (query, answers)
    return answers[0]


def test_values_are_inherited_through_transitive_relations_with_local_override(kb):
    assert kb.get_values("sony", "velocity") == [10]
    assert kb.get_value("gp_2", "tcp_location") == make_list([0, 0, 0])
    assert kb.get_value("gp_1", "tcp_location") == make_list([0, 0, -80])


def test_several_parents_are_tried_alphabetically_depth_first(kb):
    # robot isa resource, machine: machine comes first alphabetically, so red and 5
    assert kb.get_value("sony", "colour") == "red"
    assert kb.get_value("sony", "weight") == 5
    kb.frames.delete_value("machine", "colour", "red")
    # machine still has the slot, with no value: the search stops there (original behaviour)
    assert kb.get_values("sony", "colour") == []
    kb.frames.delete_slot("machine", "colour")
    assert kb.get_values("sony", "colour") == ["grey"]     # machine -> entity comes before resource


def test_a_local_declaration_without_values_hides_inherited_ones(kb):
    kb.frames.new_slot("gp_2", "tcp_location")
    assert kb.get_values("gp_2", "tcp_location") == []
    assert kb.get_value("gp_2", "tcp_location") == "nil"


def test_exclusion_keeps_subtypes_from_being_inherited(kb):
    assert kb.get_values("resource", "subtypes") == ["robot", "gripper"]
    assert kb.get_values("gp_1", "subtypes") is None


def test_intransitive_relations_give_one_hop_restricted_by_inclusion(kb):
    assert kb.get_value("sony", "tcp_location") is None
    assert kb.frames.new_value("sony", "current_tool", "gp_1")
    assert kb.get_value("sony", "tcp_location") == make_list([0, 0, -80])
    # weight is not in the inclusion list of current_tool
    assert kb.get_value("sony", "weight") == 5
    assert dict(kb.frames.all_slots("sony"))["tcp_location"] == "gp_1"


def test_inverses_follow_additions_and_deletions(kb):
    assert kb.get_values("robot", "operators") == ["transfer"]
    kb.frames.new_value("sony", "current_tool", "gp_1")
    assert kb.get_values("gp_1", "in_robot") == ["sony"]
    kb.frames.new_value("sony", "current_tool", "gp_2")
    assert kb.get_values("gp_1", "in_robot") == []
    assert kb.get_values("gp_2", "in_robot") == ["sony"]
    kb.frames.delete_value("gp_2", "in_robot", "sony")
    assert kb.frames.frames["sony"].slots["current_tool"] == []


def test_frames_and_slots_are_facts_for_the_solver(kb):
    kb.frames.new_value("sony", "current_tool", "gp_1")
    assert one(kb, "isa(X, robot), current_tool(X, T)") == {"X": "sony", "T": "gp_1"}
    assert [a["X"] for a in kb.query("is_a(sony, X)")] == ["sony", "robot", "resource", "machine", "entity"]
    assert one(kb, "colour(sony, C)") == {"C": "red"}
    assert sorted(a["F"] for a in kb.query("tcp_location(F, _)")) == ["gp_1", "gp_2", "gripper", "sony"]


def test_methods_are_called_with_the_frame_as_self(kb):
    kb.load_text("""
        move_mth(Self, To, moved(Self, To)).
        run_mth(Self, done(Self)).
    """)
    assert one(kb, "call_method(transfer, op_implementation, [here, R])")["R"].args == ("transfer", "here")
    # through performed_by / operators, the robot calls the operator's method as its own
    kb.frames.add_value("sony", "operators", "transfer")
    answer = one(kb, "call_method(sony, transfer^op_implementation, [here, R])")
    assert answer["R"].args == ("sony", "here")
    with pytest.raises(PrologError, match="not related"):
        list(kb.query("call_method(gp_1, transfer^op_implementation, [here, R])"))


def test_python_procedures_registered_by_name(kb):
    calls = []
    kb.register("move_mth", lambda kb_, self, to, out: calls.append((self, to)) or kb_.engine.unify(out, "ok"))
    assert one(kb, "call_method(transfer, op_implementation, [dock, R])") == {"R": "ok"}
    assert calls == [("transfer", "dock")]


def test_demons_compute_transform_and_veto(kb):
    kb.load_text("""
        double(_F, _S, In, Out) :- Out is In * 2.
        only_positive(_F, _S, [V], _) :- V > 0.
        computed(F, _S, nil, area(F)).
        log_write(F, S, V, _) :- assertz(written(F, S, V)).
        :- dynamic written/3.
    """)
    store = kb.frames
    store.new_demon("robot", "velocity", "double", "if_read", "after", "alter_value")
    assert kb.get_value("sony", "velocity") == 20           # inherited demon
    store.new_demon("sony", "velocity", "only_positive", "if_write", "before", "side_effect")
    assert kb.get_value("sony", "velocity") == 10           # the most specific frame's demons win
    assert store.new_value("sony", "velocity", -3) is False  # vetoed
    assert store.frames["sony"].slots.get("velocity") is None
    assert store.new_value("sony", "velocity", 3) is True
    store.new_slot("gp_2", "area")
    store.new_demon("gp_2", "area", "computed", "if_read", "after", "alter_value")
    assert kb.get_value("gp_2", "area").args == ("gp_2",)    # if-needed
    store.new_demon("robot", "velocity", "log_write", "if_write", "after", "side_effect", replace=False)
    store.new_value("robot", "velocity", 12)
    assert one(kb, "written(robot, velocity, V)")["V"] == make_list([12])
    store.demons_enabled = False
    assert kb.get_value("robot", "velocity") == 12


def test_errors_say_what_and_leave_the_store_unchanged(kb):
    store = kb.frames
    before = kb.snapshot()
    with pytest.raises(FrameError, match="unknown frame nowhere"):
        store.new_value("nowhere", "colour", "red")
    with pytest.raises(FrameError, match="has no slot size"):
        store.new_value("sony", "size", 3)
    with pytest.raises(FrameError, match="cycle in isa"):
        store.add_value("entity", "isa", "sony")
    with pytest.raises(FrameError, match="already declared with other inheritance"):
        store.new_relation("isa", "intransitive", "all", "subtypes")
    with pytest.raises(FrameError, match="is not a frame"):
        store.new_value("sony", "current_tool", "hammer")
    kb.load_text("boom(_, _, _, _) :- X is 1 / 0.")
    store.new_demon("sony", "velocity", "boom", "if_write", "after", "side_effect")
    with pytest.raises(FrameError, match="demon boom .* raised"):
        store.new_value("sony", "velocity", 99)
    store.remove_demons("sony", "velocity")
    kb.engine.procedures[("boom", 4)].clauses.clear()
    kb.engine.procedures[("boom", 4)].changed()
    assert kb.get_values("sony", "velocity") == [10]
    assert kb.snapshot()[1] == before[1]


def test_errors_reach_prolog_as_exceptions_that_catch_can_handle(kb):
    assert one(kb, "catch(new_value(nowhere, c, r), error(golog_error(M, _), _), true)")["M"].value == \
        "unknown frame nowhere"


def test_execute_demons_guard_and_observe_method_calls(kb):
    kb.load_text("""
        move_mth(Self, To, moved(Self, To)).
        :- dynamic called/1.
        not_to_mars(_F, _S, [mars|_], _) :- !, fail.
        not_to_mars(_, _, _, _).
        note_call(F, _S, Args, _) :- assertz(called(F-Args)).
    """)
    kb.frames.new_demon("robot_operator", "op_implementation", "not_to_mars", "if_execute", "before", "side_effect")
    kb.frames.new_demon("robot_operator", "op_implementation", "note_call", "if_execute", "after", "side_effect",
                        replace=False)
    assert one(kb, "call_method(transfer, op_implementation, [dock, R])")["R"].args == ("transfer", "dock")
    assert list(kb.query("call_method(transfer, op_implementation, [mars, R])")) == []
    assert [a["X"].args[0] for a in kb.query("called(X)")] == ["transfer"]
