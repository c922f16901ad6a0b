"""Problem specifications for SKIL: classification attributes, their values, enabling triples.

A specification says which attributes are considered from the start (`roots`), which attributes an
attribute value brings in (the triples (A, value, {B, ...}) of seed 000, section 3.2 and Figure 9),
and optionally how each class label of a data file decomposes into attribute values.
"""
from __future__ import annotations

import json
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from .errors import SkilError


class SpecError(SkilError, ValueError):
    """An inconsistent or unreadable problem specification."""


@dataclass(frozen=True)
class EnablingTriple:
    attribute: str
    value: str
    enabled: tuple[str, ...]


@dataclass
class ProblemSpec:
    attributes: dict[str, tuple[str, ...]]
    roots: tuple[str, ...]
    enabling: tuple[EnablingTriple, ...] = ()
    label_map: dict[str, dict[str, str]] = field(default_factory=dict)
    name: str = ""

    def __post_init__(self) -> None:
        self.attributes = {a: tuple(v) for a, v in self.attributes.items()}
        self.roots = tuple(self.roots)
        self.enabling = tuple(t if isinstance(t, EnablingTriple) else EnablingTriple(t[0], t[1], tuple(t[2]))
                              for t in self.enabling)
        for root in self.roots:
            self._check_attribute(root, "root")
        for triple in self.enabling:
            self._check_attribute(triple.attribute, "enabling triple")
            if triple.value not in self.attributes[triple.attribute]:
                raise SpecError(f"enabling triple: {triple.value!r} is not a value of {triple.attribute!r}")
            for enabled in triple.enabled:
                self._check_attribute(enabled, "enabling triple")
        for label, values in self.label_map.items():
            for attribute, value in values.items():
                self._check_attribute(attribute, f"label {label!r}")
                if value not in self.attributes[attribute]:
                    raise SpecError(f"label {label!r}: {value!r} is not a value of {attribute!r}")

    def _check_attribute(self, attribute: str, where: str) -> None:
        if attribute not in self.attributes:
            raise SpecError(f"{where}: unknown attribute {attribute!r}")

    def enabled_by(self, attribute: str, value: str | None) -> tuple[str, ...]:
        return tuple(b for t in self.enabling if t.attribute == attribute and t.value == value for b in t.enabled)

    @classmethod
    def flat(cls, attributes: dict[str, tuple[str, ...]]) -> ProblemSpec:
        """Independent attributes, all considered from the start, no triples."""
        return cls(dict(attributes), tuple(attributes))

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> ProblemSpec:
        try:
            return cls(attributes={a: tuple(v) for a, v in data["attributes"].items()},
                       roots=tuple(data.get("roots", data["attributes"])),
                       enabling=tuple(EnablingTriple(a, v, tuple(b)) for a, v, b in data.get("enabling", ())),
                       label_map={k: dict(v) for k, v in data.get("labels", {}).items()},
                       name=data.get("name", ""))
        except (KeyError, TypeError, ValueError, AttributeError) as error:
            if isinstance(error, SpecError):
                raise
            raise SpecError('malformed specification: expected {"attributes": {name: [values]}, '
                            '"enabling": [[attribute, value, [attributes]]], ...} ' + f"({error!r})") from None

    @classmethod
    def load(cls, path: str | Path) -> ProblemSpec:
        try:
            data = json.loads(Path(path).read_text())
        except (OSError, json.JSONDecodeError) as error:
            raise SpecError(f"{path}: {error}") from None
        try:
            return cls.from_dict(data)
        except SpecError as error:
            raise SpecError(f"{path}: {error}") from None

    def decompose(self, labels: npt.ArrayLike) -> dict[str, npt.NDArray[np.object_]]:
        """Attribute values of each example from its class label (None where an attribute does not apply)."""
        labels = np.asarray(labels, dtype=object)
        unknown = sorted(set(labels.tolist()) - set(self.label_map))
        if unknown:
            raise SpecError(f"class labels {unknown} are not in the label map")
        return {a: np.array([self.label_map[label].get(a) for label in labels], dtype=object)
                for a in self.attributes}


PROBLEMS_DIR = Path(__file__).parent / "problems"


def builtin_spec(name: str) -> ProblemSpec:
    """A specification shipped with the package (skil/problems/NAME.json)."""
    path = PROBLEMS_DIR / f"{name}.json"
    if not path.exists():
        known = sorted(p.stem for p in PROBLEMS_DIR.glob("*.json"))
        raise SpecError(f"no shipped specification {name!r}; known: {known}")
    return ProblemSpec.load(path)
