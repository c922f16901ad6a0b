"""Monitoring profiles (seed 001: "a training phase may be necessary to determine the conditions to
be monitored during the execution. These conditions constitute the monitoring profile").

A profile is the nominal envelope (skil.envelope: mean ± k·sd, at least `min_widths` wide) of seed
000's F2 features (averages and slopes of three sub-intervals, and the monotonicity, of each of the
six force/torque traces) over the 15-sample trace of one kind of elementary operation in one
context: the operation, the tool on the flange and the part in (or going into) the jaws. Training
runs the nominal plan in the cell N times with different seeds and fits one envelope per kind; the
profiles are stored as `monitoring_profile` frames in the knowledge base, each task operation's
`monitoring_profile` slot names those of its elementary operations, and the supervisor checks
every executed operation against its profile.
"""
from __future__ import annotations

from collections.abc import Callable, Collection, Iterable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Literal, overload

import numpy as np
from numpy.typing import ArrayLike

from cell.operation import ElementaryOperation, goal_of, is_number
from golog.kb import KnowledgeBase
from golog.terms import make_list
from skil.data import SAMPLES_PER_TRACE
from skil.envelope import Envelope, Excursion
from skil.features import FeatureSpace

from .errors import ProfileError
from .world_model import held_in, part_types, plain

if TYPE_CHECKING:
    from cell.layout import Layout
    from cell.server import OperationalServer
    from planner.operation import TaskOperation

ProfileKey = tuple[str, str, str]      # operation, tool (or bare), part type (or empty)

TRAINING_FRAME = "monitoring_training"
FEATURES = FeatureSpace(("F2",), 6)
FEATURE_NAMES = tuple(FEATURES.feature_names())
DEFAULT_K = 5.0                  # no false alarm in 3,820 nominal operations (docs/supervisor.md)
DEFAULT_MIN_WIDTH = 2.0          # counts, counts per sample: the sensor's noise floor for averages and slopes
MONOTONICITY_MIN_WIDTH = 6.0     # steps: a flat, noisy trace's monotonicity wanders by several


@dataclass(frozen=True)
class Context:
    """What the robot carries when an elementary operation starts."""
    tool: str | None = None
    held: str | None = None          # the held object

    def advance(self, op: ElementaryOperation) -> Context:
        """The context after `op` (assuming it did what it was asked)."""
        if op.operation == "attach_tool":
            return Context(op.name_argument(), self.held)
        if op.operation == "detach_tool":
            return Context(None, self.held)
        if op.operation == "grasp":
            return Context(self.tool, op.name_argument())
        if op.operation == "ungrasp":
            return Context(self.tool, None)
        return self


def profile_key(op: ElementaryOperation, context: Context, part_of: Callable[[str], str]) -> ProfileKey:
    """The kind of `op` in `context`: (operation, tool or bare, type of the part held or grasped, or empty)."""
    held = op.name_argument() if op.operation == "grasp" else context.held
    tool = context.tool or (op.name_argument() if op.operation == "attach_tool" else "bare")
    return op.operation, tool, part_of(held) if held else "empty"


def profile_name(key: ProfileKey) -> str:
    return "profile_" + "_".join(key)


def min_widths(min_width: float) -> np.ndarray:
    """The least half-width of each F2 feature: `min_width` for the averages and slopes, at least
    MONOTONICITY_MIN_WIDTH for the monotonicity."""
    return np.array([max(min_width, MONOTONICITY_MIN_WIDTH) if name.endswith(".mono") else min_width
                     for name in FEATURE_NAMES])


def features(trace: ArrayLike) -> np.ndarray:
    """The F2 features of one 15-sample trace."""
    return FEATURES.transform(np.asarray(trace, dtype=float)[None])[0]


class Profiles:
    """Envelopes by profile name; `check` says which features of an operation's trace left it."""

    def __init__(self, envelopes: dict[str, Envelope] | None = None, keys: dict[str, ProfileKey] | None = None,
                 layout: str | None = None) -> None:
        """`layout`: the digest of the cell layout the profiles were learned in (cell_digest)."""
        self.envelopes = envelopes or {}
        self.keys = keys or {}
        self.layout = layout

    def __contains__(self, name: str) -> bool:
        return name in self.envelopes

    def __len__(self) -> int:
        return len(self.envelopes)

    @classmethod
    def fit(cls, samples: dict[ProfileKey, list[np.ndarray]], k: float = DEFAULT_K,
            min_width: float = DEFAULT_MIN_WIDTH) -> Profiles:
        """One envelope per kind of operation from its nominal feature vectors (kinds seen fewer than
        twice are left out: no spread to learn)."""
        envelopes: dict[str, Envelope] = {}
        keys: dict[str, ProfileKey] = {}
        for key in sorted(samples):
            if len(samples[key]) >= 2:
                name = profile_name(key)
                envelopes[name] = Envelope(k, min_widths(min_width), FEATURE_NAMES).fit(np.array(samples[key]))
                keys[name] = key
        return cls(envelopes, keys)

    def check(self, name: str, trace: np.ndarray) -> list[Excursion] | None:
        """The excursions of the trace's features from profile `name` (None: no such profile, or a
        trace too short to judge: an operation shorter than the 15 samples the profiles are of)."""
        envelope = self.envelopes.get(name)
        if envelope is None or len(trace) < SAMPLES_PER_TRACE:
            return None
        return envelope.check(features(trace))

    # ------------------------------------------------------------ the knowledge base
    def frames_text(self, header: str = "") -> str:
        """The profiles as golog frames (a file the knowledge base consults), with the frame
        monitoring_training saying which cell layout they were learned in."""
        lines = [header] if header else []
        if self.layout:
            lines.append(f"% The profiles belong to the cell they were learned in: the digest of its layout.\n"
                         f"Frame: {TRAINING_FRAME} {{\nisa: logical_entity\ntrained_layout: '{self.layout}'\n}}\n")
        for name, env in self.envelopes.items():
            operation, tool, part = self.keys[name]
            lines.append(f"Frame: {name} {{\nisa: monitoring_profile\nprofile_operation: {operation}\n"
                         f"profile_tool: {tool}\nprofile_part: {part}\nprofile_features: f2\n"
                         f"profile_k: {env.k:g}\nprofile_min_width: {_numbers(env.min_width)}\n"
                         f"profile_samples: {env.n_runs_}\n"
                         f"envelope_mean: {_numbers(env.mean_)}\nenvelope_low: {_numbers(env.low_)}\n"
                         f"envelope_high: {_numbers(env.high_)}\n}}\n")
        return "\n".join(lines)

    @classmethod
    def from_kb(cls, kb: KnowledgeBase) -> Profiles:
        """The profiles stored in the knowledge base (the frames that are a monitoring_profile);
        ProfileError naming the frame and slot for one that is not a profile."""
        envelopes: dict[str, Envelope] = {}
        keys: dict[str, ProfileKey] = {}
        for name in (str(n) for n in kb.frames.get_values("monitoring_profile", "subtypes") or []):
            env = Envelope(float(_slot(kb, name, "profile_k", "number")),
                           np.array(_slot(kb, name, "profile_min_width", "envelope"), dtype=float), FEATURE_NAMES)
            env.mean_, env.low_, env.high_ = (np.array(_slot(kb, name, s, "envelope"), dtype=float)
                                              for s in ("envelope_mean", "envelope_low", "envelope_high"))
            env.n_runs_ = int(_slot(kb, name, "profile_samples", "number"))
            envelopes[name] = env
            keys[name] = (_slot(kb, name, "profile_operation", "name"), _slot(kb, name, "profile_tool", "name"),
                          _slot(kb, name, "profile_part", "name"))
        layout = kb.get_value(TRAINING_FRAME, "trained_layout") if kb.frames.exists(TRAINING_FRAME) else None
        return cls(envelopes, keys, str(layout) if layout not in (None, "nil") else None)


@overload
def _slot(kb: KnowledgeBase, name: str, s: str, kind: Literal["name"]) -> str: ...


@overload
def _slot(kb: KnowledgeBase, name: str, s: str, kind: Literal["number"]) -> float: ...


@overload
def _slot(kb: KnowledgeBase, name: str, s: str, kind: Literal["envelope"]) -> list[float]: ...


def _slot(kb: KnowledgeBase, name: str, s: str, kind: Literal["name", "number", "envelope"]) -> object:
    """Slot `s` of monitoring profile `name`, checked to be of `kind` (ProfileError if it is not)."""
    value = plain(kb.get_value(name, s))
    ok = isinstance(value, str) if kind == "name" else is_number(value) if kind == "number" else \
        isinstance(value, list) and len(value) == len(FEATURE_NAMES) and all(is_number(v) for v in value)
    if not ok:
        what = {"name": "a name", "number": "a number",
                "envelope": f"a list of {len(FEATURE_NAMES)} numbers (the F2 features)"}[kind]
        raise ProfileError(f"monitoring profile {name}: slot {s} holds {value!r}, not {what}")
    return value


def _numbers(values: ArrayLike) -> str:
    return "[" + ", ".join(f"{round(float(v), 3) + 0.0:g}" for v in np.ravel(values)) + "]"   # no -0


def step_profiles(steps: Iterable[TaskOperation], initial_state: Collection[tuple],
                  part_of: Callable[[str], str]) -> list[list[str]]:
    """For each task operation, the profile names of its elementary operations, following the
    robot's context (tool, held object) from the initial state through the plan."""
    context = initial_context(initial_state)
    out = []
    for step in steps:
        names = []
        for op in step.elementary:
            names.append(profile_name(profile_key(op, context, part_of)))
            context = context.advance(op)
        out.append(names)
    return out


def profile_starts(steps: Iterable[TaskOperation], initial_state: Collection[tuple], part_of: Callable[[str], str],
                   home: Sequence[float]) -> dict[str, set[tuple[int, int]]]:
    """Where the robot stands (x, y in whole mm) when the plan starts each profile's operations, from
    `home` (mm) on: the profiles are learned on motions from there, and judge no other."""
    context = initial_context(initial_state)
    at = (round(home[0]), round(home[1]))
    starts: dict[str, set[tuple[int, int]]] = {}
    for step in steps:
        for op in step.elementary:
            starts.setdefault(profile_name(profile_key(op, context, part_of)), set()).add(at)
            context = context.advance(op)
            goal = goal_of(op)
            if goal is not None:
                at = (round(goal[0]), round(goal[1]))
    return starts


def initial_context(state: Collection[tuple]) -> Context:
    """The robot's context in a planning state (its current_tool, the object it holds)."""
    tool = next((f[2] for f in state if f[0] == "current_tool"), None)
    return Context(tool, held_in(state))


def collect(layout: Layout, steps: Sequence[TaskOperation], initial_state: Collection[tuple],
            part_of: Callable[[str], str], seeds: Iterable[int],
            on_run: Callable[[int, OperationalServer], object] | None = None) -> dict[ProfileKey, list[np.ndarray]]:
    """Run the plan's elementary operations nominally in a fresh cell per seed and gather the F2
    features of each operation's trace by kind (a run where an operation fails is an error: the
    nominal plan must run)."""
    from cell.server import OperationalServer
    samples: dict[ProfileKey, list[np.ndarray]] = {}
    for seed in seeds:
        cell = OperationalServer(layout, seed=int(seed))
        context = initial_context(initial_state)
        for step in steps:
            for op in step.elementary:
                key = profile_key(op, context, part_of)
                result = cell.run(op)
                if not result.ok:
                    raise RuntimeError(f"training run with seed {seed}: {step.text()}: {op} did not succeed "
                                       f"({result.reason})")
                samples.setdefault(key, []).append(features(result.event_trace()))
                context = context.advance(op)
        if on_run is not None:
            on_run(seed, cell)
    return samples


def name_profiles(kb: KnowledgeBase, steps: Sequence[TaskOperation], initial_state: Collection[tuple],
                  profiles: Profiles) -> list[list[str]]:
    """Fill each task operation frame's monitoring_profile slot with the profiles (of those the
    knowledge base has) of its elementary operations; returns them per step."""
    named = [[p for p in dict.fromkeys(names) if p in profiles]
             for names in step_profiles(steps, initial_state, part_types(kb))]
    for step, names in zip(steps, named):
        kb.frames.new_values(step.name, "monitoring_profile", [make_list(names)])
    return named
