"""The shipped Cranfield knowledge base (examples/cranfield/): it loads cleanly, its frames round
trip, relations, inheritance and methods behave as the seed describes, the product data matches
original-system.md, and every task-level operator can be grounded and expanded."""

from __future__ import annotations

from collections import Counter
from pathlib import Path

import networkx as nx
import pytest

from golog.kb import KnowledgeBase
from golog.terms import Struct, deref, list_items, make_list, rename, resolve
from golog.writer import term_to_text

ROOT = Path(__file__).resolve().parents[2]
KB_DIR = ROOT / "examples" / "cranfield"
ENTRY = KB_DIR / "cranfield.golog"
FIGURE6 = ROOT / "tests" / "golog" / "data" / "figure6.golog"

# The product model as original-system.md states it (independent of the knowledge base).
COMPONENT_PART = {
    "cranf_sp1": "side_plate", "cranf_sp2": "side_plate",
    **{f"cranf_peg{i}": "spacer_peg" for i in range(1, 5)},
    "cranf_sft1": "shaft", "cranf_lv1": "lever", "cranf_cb1": "cross_bar",
    **{f"cranf_p{i}": "lock_pin" for i in range(1, 9)},
}
MUST_FOLLOW = {
    "cranf_sp1": set(),
    **{f"cranf_peg{i}": {"cranf_sp1"} for i in range(1, 5)},
    "cranf_sft1": {"cranf_sp1"},
    "cranf_cb1": {"cranf_peg1", "cranf_peg2"},
    "cranf_lv1": {"cranf_sft1"},
    "cranf_sp2": {"cranf_cb1", "cranf_lv1", "cranf_peg3", "cranf_peg4"},
    "cranf_p1": {"cranf_peg1"}, "cranf_p2": {"cranf_peg2"},
    "cranf_p7": {"cranf_peg3"}, "cranf_p8": {"cranf_peg4"},
    **{f"cranf_p{i}": {"cranf_sp2"} for i in range(3, 7)},
}
PEGS = {f"cranf_peg{i}" for i in range(1, 5)}
CONTACT_ROWS = {   # the rows original-system.md gives; other components have none
    "cranf_sp1": PEGS | {"cranf_sft1", "cranf_cb1", "cranf_lv1", "cranf_p1", "cranf_p2", "cranf_p7", "cranf_p8"},
    "cranf_sp2": PEGS | {"cranf_cb1", "cranf_sft1", "cranf_lv1", "cranf_p3", "cranf_p4", "cranf_p5", "cranf_p6"},
    "cranf_peg1": {"cranf_sp1", "cranf_sp2", "cranf_p1", "cranf_p3", "cranf_cb1"},
    "cranf_peg2": {"cranf_sp1", "cranf_sp2", "cranf_p2", "cranf_p4", "cranf_cb1"},
    "cranf_peg3": {"cranf_sp1", "cranf_sp2", "cranf_p5", "cranf_p7"},
    "cranf_peg4": {"cranf_sp1", "cranf_sp2", "cranf_p6", "cranf_p8"},
    "cranf_sft1": {"cranf_sp1", "cranf_sp2", "cranf_lv1"},
}
PART_TOOL = {"side_plate": "gp_1", "cross_bar": "gp_2", "shaft": "gp_2", "lever": "gp_2",
             "spacer_peg": "gp_3", "lock_pin": "gp_3"}
PART_SOURCE = {"side_plate": "feeder_sp", "cross_bar": "feeder_cb", "shaft": "pal_1", "lever": "pal_1",
               "spacer_peg": "pal_2", "lock_pin": "pal_2"}
PALLET_OBJECTS = {
    "pal_1": {"sft_o1": "shaft", "lv_o1": "lever"},
    "pal_2": {**{f"peg_o{i}": "spacer_peg" for i in range(1, 5)}, **{f"p_o{i}": "lock_pin" for i in range(1, 9)}},
}
FEEDER_NAMES = {"feeder_sp": ["sp_o1", "sp_o2", "sp_o3", "sp_o4"], "feeder_cb": ["cb_o1", "cb_o2"]}
OBJECT_TYPE = {obj: part for objects in PALLET_OBJECTS.values() for obj, part in objects.items()}
OBJECT_TYPE.update({name: part for feeder, names in FEEDER_NAMES.items()
                    for part, source in PART_SOURCE.items() if source == feeder for name in names})
TASK_OPERATORS = {"feed_pallet", "putaway_pallet", "get_tool", "store_tool", "pick_part_from_pallet",
                  "place_part_in_pallet", "pick_part_from_feeder", "feed_part", "putdown_object",
                  "pickup_object", "pickup_part", "set_fixture_for_product", "assemble_component",
                  "disassemble_component"}


def load() -> KnowledgeBase:
    kb = KnowledgeBase()
    kb.load(ENTRY)
    return kb


@pytest.fixture(scope="module")
def kb() -> KnowledgeBase:
    """A knowledge base for read-only tests."""
    return load()


@pytest.fixture
def fresh() -> KnowledgeBase:
    """A knowledge base a test may change."""
    return load()


def text(term) -> str:
    return term_to_text(term)


def answers(kb: KnowledgeBase, query: str) -> list[dict[str, str]]:
    return [{name: text(value) for name, value in answer.items()} for answer in kb.query(query)]


def one(kb: KnowledgeBase, query: str) -> dict[str, str]:
    found = answers(kb, query)
    assert len(found) == 1, f"{query}: {found}"
    return found[0]


def atoms(term) -> list[str]:
    return [deref(item) for item in list_items(term)]


def functionality(kb: KnowledgeBase, operator: str) -> list:
    """[Head, Info, Keep, Delete, Add] of a task-level operator, with fresh variables."""
    value = kb.get_value(operator, "op_functionality")
    parts = list_items(rename(value))
    assert parts is not None and len(parts) == 5, f"{operator}: op_functionality is not [Head, Info, Keep, Del, Add]"
    return parts


def conjunction(goals: list):
    if not goals:
        return "true"
    result = goals[-1]
    for goal in reversed(goals[:-1]):
        result = Struct(",", (goal, result))
    return result


# --- loading and round trips ---------------------------------------------------------------


def test_loads_without_warnings(capsys):
    kb = load()
    assert kb.warnings == []
    assert capsys.readouterr().err == ""
    assert len(kb.frames.frames) > 100


def test_whole_knowledge_base_saves_and_loads_back_equal(kb, tmp_path):
    path = tmp_path / "cranfield_saved.golog"
    kb.save(path)
    again = KnowledgeBase()
    again.load(path)
    assert again.warnings == []
    assert again.snapshot() == kb.snapshot()


@pytest.mark.parametrize("frame", ["sony_scara", "gp_1", "cranf_cb1", "assemble_component", "feed_part"])
def test_shown_frame_loads_back_equal(fresh, frame):
    shown = fresh.show_frame(frame)
    before = dict(fresh.frames.frame(frame).slots)
    fresh.load_text(shown, f"<show_frame({frame})>")
    assert fresh.show_frame(frame) == shown
    assert {slot: [text(v) for v in values] for slot, values in fresh.frames.frame(frame).slots.items()} == \
           {slot: [text(v) for v in values] for slot, values in before.items()}


def test_assemble_component_is_figure_6(kb):
    figure = KnowledgeBase()
    figure.load(KB_DIR / "taxonomy.golog")
    figure.load(FIGURE6)
    ours = kb.frames.frame("assemble_component").slots
    seed = figure.frames.frame("assemble_component").slots
    assert list(ours) == list(seed)
    for slot in seed:
        assert [text(v) for v in ours[slot]] == [text(v) for v in seed[slot]], slot


# --- taxonomy, relations, inheritance, methods -----------------------------------------------


def test_taxonomy_of_figure_2(kb):
    expected_ancestors = {
        "sony_scara": ["robot", "operational_resource", "assembly_resource", "physical_entity"],
        "gp_2": ["gripper", "robot_tool", "operational_resource"],
        "fix_1": ["fixture", "materials_handling_resource", "operational_resource"],
        "pal_sys": ["pallet_system", "operational_resource"],
        "ps_feeder_sp": ["presence_sensor", "sensorial_resource", "assembly_resource"],
        "ft_wrist": ["force_torque_sensor", "sensorial_resource"],
        "magazine_1": ["magazine", "resource_storage", "assembly_resource"],
        "toolp_1": ["tool_place", "resource_storage"],
        "peg_o1": ["spacer_peg", "assembly_part", "artifact", "physical_entity"],
        "cranfield_benchmark": ["assembled_product", "artifact"],
        "cranf_p5": ["assembly_component", "logical_entity", "assembly_entity"],
        "transfer": ["resource_operator", "assembly_operator", "logical_entity"],
        "assemble_component": ["tasklevel_operator", "assembly_operator"],
        "unexpected_object": ["external_exception", "error"],
        "front_collision": ["collision", "execution_failure", "error"],
        "feeder_jammed": ["system_fault", "error"],
    }
    for frame, ancestors in expected_ancestors.items():
        found = {a["C"] for a in answers(kb, f"is_a({frame}, C)")}
        assert set(ancestors) <= found, frame
        assert "assembly_entity" in found
    assert {a["P"] for a in answers(kb, "isa(P, assembly_part)")} == set(PART_TOOL)
    assert {a["X"] for a in answers(kb, "isa(X, artifact)")} == {"assembly_part", "assembled_product", "unknown_object"}
    assert {a["X"] for a in answers(kb, "isa(X, assembly_resource)")} == \
           {"operational_resource", "sensorial_resource", "resource_storage"}
    assert {a["X"] for a in answers(kb, "isa(X, error)")} == {"execution_failure", "external_exception", "system_fault"}
    assert {a["X"] for a in answers(kb, "isa(X, tasklevel_operator)")} == TASK_OPERATORS


def test_subtypes_is_the_inverse_of_isa(fresh):
    assert atoms(fresh.query("get_values(gripper, subtypes, L)").__next__()["L"]) == ["gp_1", "gp_2", "gp_3"]
    fresh.ask("delete_value(gp_3, isa, gripper)")
    assert one(fresh, "get_values(gripper, subtypes, L)")["L"] == "[gp_1, gp_2]"


def test_robot_and_tool_through_current_tool(fresh):
    assert answers(fresh, "isa(X, robot), current_tool(X, T)") == []
    assert answers(fresh, "get_value(sony_scara, tcp_location, L)") == []     # no tool: no such slot
    assert fresh.ask("new_value(sony_scara, current_tool, gp_1)")
    assert answers(fresh, "isa(X, robot), current_tool(X, T)") == [{"X": "sony_scara", "T": "gp_1"}]
    assert one(fresh, "get_value(sony_scara, tcp_location, L)")["L"] == "[0, 0, -80, 0]"
    assert one(fresh, "get_values(gp_1, in_robot, L)")["L"] == "[sony_scara]"
    assert one(fresh, "slot_origin(sony_scara, tcp_location, F)")["F"] == "gp_1"
    # only the slots the relation lets through: the tool's maker is not the robot's
    assert one(fresh, "get_value(sony_scara, entity_made_by, M)")["M"] == "'SONY'"
    assert fresh.ask("new_value(sony_scara, current_tool, gp_3)")
    assert one(fresh, "get_value(sony_scara, tcp_location, L)")["L"] == "[0, 0, -60, 0]"
    assert one(fresh, "get_values(gp_1, in_robot, L)")["L"] == "[]"


def test_operators_are_the_inverse_of_performed_by(fresh):
    expected = {"robot": {"transfer", "approach", "depart", "insert", "attach_tool", "detach_tool"},
                "gripper": {"grasp", "ungrasp"}, "feeder": {"feed"},
                "pallet_system": {"load_pallet", "unload_pallet"}, "fixture": {"configure_fixture"},
                "presence_sensor": {"check_presence"}, "force_torque_sensor": {"read_wrench"}}
    for resource, operators in expected.items():
        assert set(atoms(next(fresh.query(f"get_values({resource}, operators, Ops)"))["Ops"])) == operators
        for operator in operators:
            assert resource in atoms(next(fresh.query(f"get_values({operator}, performed_by, R)"))["R"])
    # each resource of the cell was given its class's operators, so Owner^Slot calls reach them
    assert set(atoms(next(fresh.query("get_values(sony_scara, operators, Ops)"))["Ops"])) == expected["robot"]
    assert set(atoms(next(fresh.query("get_values(transfer, performed_by, R)"))["R"])) == {"robot", "sony_scara"}
    assert fresh.ask("delete_value(transfer, performed_by, robot)")
    assert "transfer" not in atoms(next(fresh.query("get_values(robot, operators, Ops)"))["Ops"])


def test_resource_operator_methods_update_the_world_model(fresh):
    assert fresh.ask("call_method(sony_scara, transfer^op_implementation, [[25, 405, 0, 0]])")
    assert one(fresh, "get_value(sony_scara, current_arm_pos, P)")["P"] == "[25, 405, 0, 0]"
    assert not fresh.ask("call_method(sony_scara, approach^op_implementation, [[25, 405]])")
    assert fresh.ask("call_method(sony_scara, attach_tool^op_implementation, [gp_2])")
    assert not fresh.ask("call_method(sony_scara, attach_tool^op_implementation, [gp_1])")   # one tool at a time
    assert fresh.ask("call_method(gp_2, grasp^op_implementation, [cb_o1])")
    assert one(fresh, "get_value(sony_scara, current_part, O)")["O"] == "cb_o1"     # seen through current_tool
    assert one(fresh, "get_value(sony_scara, tcp_location, L)")["L"] == "[0, 0, -70, 0]"
    assert fresh.ask("call_method(gp_2, ungrasp^op_implementation, [cb_o1])")
    assert fresh.ask("call_method(sony_scara, detach_tool^op_implementation, [gp_2])")
    assert one(fresh, "get_value(sony_scara, current_tool, T)")["T"] == "nil"
    assert fresh.ask("call_method(pal_sys, load_pallet^op_implementation, [pal_2])")
    assert not fresh.ask("call_method(pal_sys, load_pallet^op_implementation, [pal_1])")     # one pallet at a time
    with pytest.raises(Exception, match="not related to transfer"):
        fresh.ask("call_method(feeder_sp, transfer^op_implementation, [[0, 0, 0, 0]])")


def test_cell_resources(kb):
    assert one(kb, "get_values(magazine_1, places, L)")["L"] == "[toolp_1, toolp_2, toolp_3]"
    for index, y in enumerate((0, 90, 180), start=1):
        assert one(kb, f"get_value(toolp_{index}, resource_location, L)")["L"] == f"[-300, {y}]"
        assert one(kb, f"get_values(gp_{index}, in_tool_place, P)")["P"] == f"[toolp_{index}]"
        tcp = 90 - 10 * index
        # the flange comes down on the tool's top to attach it; the tool's bottom on the place to leave it
        assert one(kb, f"toolplace_position(toolp_{index}, gp_{index}, attach, P)")["P"] == f"[-300, {y}, {40 + tcp}, 0]"
        assert one(kb, f"toolplace_position(toolp_{index}, gp_{index}, detach, P)")["P"] == f"[-300, {y}, 40, 0]"
    assert [one(kb, f"get_value(gp_{i}, tcp_location, L)")["L"] for i in (1, 2, 3)] == \
           ["[0, 0, -80, 0]", "[0, 0, -70, 0]", "[0, 0, -60, 0]"]
    assert one(kb, "get_values(pal_sys, pallets, L)")["L"] == "[pal_1, pal_2]"
    sensed = {a["R"] for a in answers(kb, "isa(S, presence_sensor), in_resource(S, R)")}
    assert sensed == {"feeder_sp", "feeder_cb", "pal_sys", "fix_1", "toolp_1", "toolp_2", "toolp_3"}
    assert one(kb, "in_resource(S, sony_scara)")["S"] == "ft_wrist"
    # a pallet object is grasped at its slot in the pallet on the pallet system, at its grasp height
    assert one(kb, "pallet_object(pal_2, peg_o1, P)")["P"] == "[-325, 375, 63, 0]"
    assert one(kb, "feeder_part_position(feeder_sp, sp_o1, P)")["P"] == "[330, 250, 30, 0]"


# --- the product -------------------------------------------------------------------------------


def test_components_and_their_part_types(kb):
    assert set(atoms(next(kb.query("get_values(cranfield_benchmark, components, L)"))["L"])) == set(COMPONENT_PART)
    for component, part in COMPONENT_PART.items():
        assert one(kb, f"get_value({component}, part_type, P)")["P"] == part
        assert one(kb, f"in_product({component}, P)")["P"] == "cranfield_benchmark"
    assert one(kb, "product_fixture(cranfield_benchmark, F)")["F"] == "fix_1"
    for part, tool in PART_TOOL.items():
        assert one(kb, f"part_tool({part}, T)")["T"] == tool
        assert one(kb, f"part_source({part}, S)")["S"] == PART_SOURCE[part]
    assert {(a["P"], a["F"]) for a in answers(kb, "part_feeder(P, F)")} == \
           {("side_plate", "feeder_sp"), ("cross_bar", "feeder_cb")}


def test_precedence_is_an_acyclic_graph_of_17_components(kb):
    graph = nx.DiGraph()
    for component in COMPONENT_PART:
        graph.add_node(component)
        for before in atoms(next(kb.query(f"get_values({component}, previous_mates, L)"))["L"]):
            graph.add_edge(before, component)
    assert graph.number_of_nodes() == 17
    assert nx.is_directed_acyclic_graph(graph)
    assert {c: set(graph.predecessors(c)) for c in graph} == MUST_FOLLOW
    for component in COMPONENT_PART:   # next_mates is the engine-kept inverse
        assert set(atoms(next(kb.query(f"following_components({component}, L)"))["L"])) == set(graph.successors(component))
    assert list(nx.topological_sort(graph))[0] == "cranf_sp1"


def test_contacts_are_the_data_of_original_system_md(kb):
    for component in COMPONENT_PART:
        listed = set(atoms(next(kb.query(f"get_values({component}, contacts, L)"))["L"]))
        assert listed == CONTACT_ROWS.get(component, set()), component
    # where original-system.md gives both rows of a pair, the pair is listed both ways
    for a, row in CONTACT_ROWS.items():
        for b in row:
            if b in CONTACT_ROWS:
                assert a in CONTACT_ROWS[b], (a, b)


def test_component_contacts_is_the_undirected_contact_graph(kb):
    graph = nx.Graph()
    graph.add_nodes_from(COMPONENT_PART)
    graph.add_edges_from((a, b) for a, row in CONTACT_ROWS.items() for b in row)
    contacts = {c: set(atoms(next(kb.query(f"component_contacts({c}, L)"))["L"])) for c in COMPONENT_PART}
    assert contacts == {c: set(graph.neighbors(c)) for c in COMPONENT_PART}
    assert all(a in contacts[b] for a in contacts for b in contacts[a])   # symmetric
    # seed 001, Figure 7: assembling cb1 checks that peg1, peg2 and sp1 are not defective
    assert {"cranf_peg1", "cranf_peg2", "cranf_sp1"} <= contacts["cranf_cb1"]
    assert contacts["cranf_p7"] == {"cranf_sp1", "cranf_peg3"}


def test_objects_and_their_types(kb):
    for pallet, objects in PALLET_OBJECTS.items():
        assert set(atoms(next(kb.query(f"get_values({pallet}, pallet_objects, L)"))["L"])) == set(objects)
        for part in objects.values():
            assert PART_SOURCE[part] == pallet
    assert {(a["O"], a["P"]) for a in answers(kb, "object_type(O, P)")} == set(OBJECT_TYPE.items())
    assert {(a["O"], a["T"]) for a in answers(kb, "object_tool(O, T)")} == \
           {(obj, PART_TOOL[part]) for obj, part in OBJECT_TYPE.items()}
    for feeder, names in FEEDER_NAMES.items():
        chain = [(a["O"], a["N"]) for a in answers(kb, f"feeder_new_object({feeder}, O, N)")]
        assert chain == list(zip(names, names[1:] + ["no_more_objects"]))


def test_mate_of_figure_6(kb):
    answer = one(kb, "mate(cranfield_benchmark, cranf_cb1, Part, Pos, Prec, Approach)")
    # the cross bar lies on the first plate (10 mm above the fixture's top at 30 mm), grasped 7 mm above
    # its bottom, approached from straight above at the travel height
    assert answer == {"Part": "cross_bar", "Pos": "[25, 405, 47, 0]", "Prec": "[cranf_peg1, cranf_peg2]",
                      "Approach": "[25, 405, 200, 0]"}
    assert one(kb, "mate(cranfield_benchmark, cranf_peg1, _, Pos, _, _)")["Pos"] == "[-45, 405, 58, 0]"
    assert len(answers(kb, "mate(cranfield_benchmark, C, lock_pin, _, _, _)")) == 8


# --- the task-level operators --------------------------------------------------------------------


def test_every_operator_has_figure_6_format(kb):
    for operator in TASK_OPERATORS:
        assert kb.get_value(operator, "op_cost") == 1
        head, *lists = functionality(kb, operator)
        assert deref(head).name == operator
        assert all(list_items(part) is not None for part in lists)
        method = kb.get_value(operator, "get_op_expansion")
        assert isinstance(method, str) and method.endswith("_expansion_mth")


def _info_bindings(kb: KnowledgeBase, operator: str) -> list[tuple]:
    """The distinct bindings of the head's variables that the Info conditions give."""
    head, info, *_ = functionality(kb, operator)
    variables = [a for a in deref(head).args if not isinstance(deref(a), (str, int, float))]
    found = []
    for _ in kb.engine.solve(conjunction(list_items(info))):
        found.append(tuple(text(resolve(v)) for v in variables))
    return found


def _pairs_of_same_type() -> int:
    objects = Counter(OBJECT_TYPE.values())
    components = Counter(COMPONENT_PART.values())
    return sum(objects[part] * components[part] for part in components)


def test_info_conditions_bind_the_expected_parameters(kb):
    objects = len(OBJECT_TYPE)
    expected = {"feed_pallet": 1, "putaway_pallet": 1, "putdown_object": 1,          # Info: []
                "get_tool": 3, "store_tool": 3,                                       # one per tool place
                "pick_part_from_pallet": objects,
                # back into its own pocket: the objects that have one, those of the pallets
                "place_part_in_pallet": objects - sum(len(names) for names in FEEDER_NAMES.values()),
                "pick_part_from_feeder": objects, "pickup_part": objects, "pickup_object": objects,
                "feed_part": sum(len(names) for names in FEEDER_NAMES.values()),
                "set_fixture_for_product": 1,
                "assemble_component": _pairs_of_same_type(), "disassemble_component": _pairs_of_same_type()}
    assert expected["assemble_component"] == 92
    for operator, count in expected.items():
        bindings = _info_bindings(kb, operator)
        assert len(bindings) == count, operator
        assert len(set(bindings)) == count, f"{operator}: duplicate bindings"


def test_assemble_component_info_pairs_objects_with_components_of_their_type(kb):
    head, info, *_ = functionality(kb, "assemble_component")
    _, tool, obj, comp, part, prod, _ = deref(head).args
    pairs = set()
    for _ in kb.engine.solve(conjunction(list_items(info))):
        assert COMPONENT_PART[resolve(comp)] == OBJECT_TYPE[resolve(obj)] == resolve(part)
        assert resolve(tool) == PART_TOOL[resolve(part)] and resolve(prod) == "cranfield_benchmark"
        pairs.add((resolve(obj), resolve(comp)))
    assert pairs == {(o, c) for o, p in OBJECT_TYPE.items() for c, q in COMPONENT_PART.items() if p == q}


SAMPLE_OPERATIONS = [
    "feed_pallet(pal_2, pal_sys)", "putaway_pallet(pal_1, pal_sys)",
    "get_tool(sony_scara, gp_1, toolp_1)", "store_tool(sony_scara, gp_3, toolp_3)",
    "pick_part_from_pallet(sony_scara, gp_3, p_o4, lock_pin, pal_2, pal_sys)",
    "place_part_in_pallet(sony_scara, gp_2, sft_o1, shaft, pal_1, pal_sys)",
    "pick_part_from_feeder(sony_scara, gp_1, sp_o1, side_plate, feeder_sp)",
    "feed_part(feeder_cb, cb_o1, cross_bar)", "putdown_object(sony_scara, gp_3, peg_o2)",
    "pickup_object(sony_scara, gp_3, peg_o2)", "pickup_part(sony_scara, gp_1, sp_o2, side_plate)",
    "set_fixture_for_product(fix_1, cranfield_benchmark)",
    "assemble_component(sony_scara, gp_2, cb_o1, cranf_cb1, cross_bar, cranfield_benchmark, fix_1)",
    "disassemble_component(sony_scara, gp_3, p_o1, cranf_p1, lock_pin, cranfield_benchmark, fix_1)",
]


def test_samples_cover_every_operator():
    assert {operation.split("(")[0] for operation in SAMPLE_OPERATIONS} == TASK_OPERATORS


def _performer_classes(kb: KnowledgeBase, operator: str) -> set[str]:
    return set(atoms(next(kb.query(f"get_values({operator}, performed_by, R)"))["R"]))


@pytest.mark.parametrize("operation", SAMPLE_OPERATIONS)
def test_expansion_is_a_list_of_resource_operations(kb, operation):
    expansion = list_items(next(kb.query(f"task_expansion({operation}, E)"))["E"])
    assert expansion, operation
    for step in expansion:
        step = deref(step)
        assert kb.frames.specialises(step.name, "resource_operator"), text(step)
        resource = deref(step.args[0])
        classes = {a["C"] for a in answers(kb, f"is_a({resource}, C)")}
        assert classes & _performer_classes(kb, step.name), text(step)
        assert resource in _performer_classes(kb, step.name)       # callable as Owner^op_implementation


def test_task_operation_frame_expands_through_its_operator(fresh):
    fresh.load_text("""
Frame: cranfield_plan {
isa: task_plan
}
Frame: assemble_cb1 {
isa: task_operation
in_plan: cranfield_plan
operator: assemble_component
parameters:
 [sony_scara, gp_2, cb_o1, cranf_cb1, cross_bar, cranfield_benchmark, fix_1]
monitoring_profile: % only after training
}
""")
    by_frame = one(fresh, "call_method(assemble_cb1, get_op_expansion, [E])")["E"]
    by_head = one(fresh, "task_expansion(assemble_component(sony_scara, gp_2, cb_o1, cranf_cb1, cross_bar, "
                         "cranfield_benchmark, fix_1), E)")["E"]
    assert by_frame == by_head == ("[transfer(sony_scara, [25, 405, 200, 0]), insert(sony_scara, [25, 405, 47, 0]), "
                                   "ungrasp(gp_2, cb_o1), depart(sony_scara, [25, 405, 200, 0])]")
    assert one(fresh, "get_value(assemble_cb1, op_cost, C)")["C"] == "1"      # through operator
    assert one(fresh, "get_values(cranfield_plan, plan_operations, L)")["L"] == "[assemble_cb1]"


# --- the planning problem ---------------------------------------------------------------------


def test_initial_state_and_goal(kb):
    initial = {text(f) for f in list_items(kb.get_value("cranfield_problem", "initial_state"))}
    expected = {"fixture_available(fix_1)", "no_pallet_available(pal_sys)",
                "pallet_in_system(pal_1, pal_sys)", "pallet_in_system(pal_2, pal_sys)",
                *(f"tool_in_magazine(gp_{i}, toolp_{i})" for i in (1, 2, 3)),
                "no_tool_attached(sony_scara)", "robot_free(sony_scara)",
                "no_part_available_in_feeder(feeder_sp)", "no_part_available_in_feeder(feeder_cb)",
                "next_object_name(feeder_sp, sp_o1)", "next_object_name(feeder_cb, cb_o1)",
                *(f"part_in_pallet({o}, {p})" for p, objects in PALLET_OBJECTS.items() for o in objects)}
    assert initial == expected
    goal = {text(f) for f in list_items(kb.get_value("cranfield_problem", "goal"))}
    assert goal == {"fixture_with_product(fix_1, cranfield_benchmark)", "no_tool_attached(sony_scara)",
                    *(f"assembled({c}, cranfield_benchmark, fix_1)" for c in COMPONENT_PART)}


def test_a_stored_initial_state_overrides_the_derived_one(fresh):
    fresh.load_text("""
Frame: cranfield_without_gp_3 {
isa: cranfield_problem
}
""")
    derived = list_items(fresh.get_value("cranfield_without_gp_3", "initial_state"))
    assert len(derived) == len(list_items(fresh.get_value("cranfield_problem", "initial_state")))
    variant = [f for f in derived if text(f) != "tool_in_magazine(gp_3, toolp_3)"]
    fresh.frames.new_value("cranfield_without_gp_3", "initial_state", make_list(variant))
    stored = {text(f) for f in list_items(fresh.get_value("cranfield_without_gp_3", "initial_state"))}
    assert "tool_in_magazine(gp_3, toolp_3)" not in stored and len(stored) == len(derived) - 1
