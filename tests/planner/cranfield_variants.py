"""Reduced Cranfield variants for the tests: the benchmark's knowledge base with fewer
components and objects, built by editing its data (frames), never its operators."""

from __future__ import annotations

from pathlib import Path

from golog.kb import KnowledgeBase
from golog.terms import make_list

ENTRY = (
    Path(__file__).resolve().parents[2] / "examples" / "cranfield" / "cranfield.golog"
)

ALL_COMPONENTS = [
    "cranf_sp1",
    "cranf_peg1",
    "cranf_peg2",
    "cranf_peg3",
    "cranf_peg4",
    "cranf_sft1",
    "cranf_cb1",
    "cranf_lv1",
    "cranf_sp2",
    "cranf_p1",
    "cranf_p2",
    "cranf_p7",
    "cranf_p8",
    "cranf_p3",
    "cranf_p4",
    "cranf_p5",
    "cranf_p6",
]
ALL_OBJECTS = [
    "sft_o1",
    "lv_o1",
    "peg_o1",
    "peg_o2",
    "peg_o3",
    "peg_o4",
    *(f"p_o{i}" for i in range(1, 9)),
]


def load() -> KnowledgeBase:
    kb = KnowledgeBase()
    kb.load(ENTRY)
    return kb


def reduced(
    components: list[str], objects: list[str], side_plates: int = 4, cross_bars: int = 2
) -> KnowledgeBase:
    """The benchmark with only `components` (their precedence and contacts restricted to
    them), only `objects` in the pallets, and the feeders' supplies of new names cut."""
    kb = load()
    frames = kb.frames
    for component in ALL_COMPONENTS:
        if component not in components:
            frames.delete_frame(component)
    for obj in ALL_OBJECTS:
        if obj not in objects:
            frames.delete_frame(obj)
    frames.new_value(
        "feeder_sp",
        "new_object_names",
        make_list([f"sp_o{i}" for i in range(1, side_plates + 1)]),
    )
    frames.new_value(
        "feeder_cb",
        "new_object_names",
        make_list([f"cb_o{i}" for i in range(1, cross_bars + 1)]),
    )
    return kb
