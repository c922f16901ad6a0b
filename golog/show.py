"""Frame definitions as text, in the layout of seed 001's Figures 6 and 7 (which parses back)."""

from __future__ import annotations

from golog.frames import Frame, FrameStore
from golog.operators import OperatorTable
from golog.terms import Term, list_items
from golog.writer import Writer, atom_text

WIDTH = 78


def layout(term: Term, column: int = 0, depth: int = 0, operators: OperatorTable | None = None) -> str:
    """``term`` on one line when it fits from ``column``; else a long list one element per
    line, indented two spaces per nesting level as in Figure 7 (written with ``operators``,
    the standard table when None)."""
    writer = Writer(operators=operators)
    writer.prepare(term)
    return _layout(term, column, depth, writer)


def _layout(term: Term, column: int, depth: int, writer: Writer) -> str:
    flat = writer.write(term, 999)
    if column + len(flat) <= WIDTH:
        return flat
    items = list_items(term)
    if not items:
        return flat
    indent = 2 * (depth + 1)
    inner = [" " * indent + _layout(item, indent, depth + 1, writer) for item in items]
    return "[\n" + ",\n".join(inner) + " ]"


def slot_text(slot: str, values: list[Term], operators: OperatorTable | None = None) -> str:
    key = atom_text(slot, operators=operators) + ":"
    if not values:
        return key
    texts = [layout(v, len(key) + 1, operators=operators) for v in values]
    return key + " " + ", ".join(texts)


def frame_text(frame: Frame, operators: OperatorTable | None = None) -> str:
    """The definition of ``frame``: ``Frame: name {``, one line per slot, demons, ``}``; terms
    are written with ``operators`` (the standard table when None)."""
    lines = [f"Frame: {atom_text(frame.name, operators=operators)} {{"]
    lines.extend(slot_text(slot, values, operators) for slot, values in frame.slots.items())
    demons = [d.to_term(slot) for slot, listed in frame.demons.items() for d in listed]
    if demons:
        lines.append(slot_text("demons", demons, operators))
    lines.append("}")
    return "\n".join(lines)


def show_frame(store: FrameStore, name: Term) -> str:
    return frame_text(store.frame(name))
