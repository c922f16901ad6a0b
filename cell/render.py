"""Pictures: the cell seen from above (SVG natively, PNG with matplotlib), an animated operation (GIF,
matplotlib), and a force/torque trace against the nominal envelope (SVG or PNG)."""
from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType
from typing import TYPE_CHECKING
from xml.sax.saxutils import escape

import numpy as np

from golog.files import write_atomically
from skil.data import MEASURED_TRACES as CHANNELS
from skil.data import DataFormatError, read_examples
from skil.envelope import Envelope

from .errors import RenderError
from .layout import Layout, ResourceSpec

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from .monitor import Monitor
    from .world import World

UCI_SAMPLE_MS = 21  # the UCI sets' 15 samples cover 315 ms, as do the cell's datasets
PICTURE_SUFFIXES = (".svg", ".png")

COLOURS = {"resource": "#d9d9d9", "fixture": "#9ecae1", "feeder": "#a1d99b", "pallet_system": "#e0c9a6",
           "pallet": "#f3e2c3", "tool_place": "#cfcfcf", "stored_tool": "#fdae6b", "tool": "#e6550d",
           "finger": "#a63603", "side_plate": "#6baed6", "cross_bar": "#74c476", "shaft": "#9e9ac8",
           "lever": "#fd8d3c", "spacer_peg": "#969696", "lock_pin": "#525252", "obstacle": "#de2d26",
           "arm": "#3f3f3f", "buffer": "#f0f0e0", "discard_bin": "#e8d0d0"}


@dataclass
class Item:
    shape: str               # rect, circle, line, text
    xy: tuple[float, float]  # centre (rect, circle, text) or first point (line)
    size: tuple[float, ...] = ()     # rect (w, h); circle (r,)
    angle: float = 0.0
    colour: str = "#000000"
    label: str = ""
    width: float = 0.0       # line width (m)
    label_xy: tuple[float, float] | None = None   # where the label goes (default: the centre)
    points: tuple[tuple[float, float], ...] = ()   # a line's points


def scene(world: World) -> list[Item]:
    """What the cell looks like from above, lowest things first."""
    items = []
    lay = world.layout

    def above(c: Sequence[float], size: Sequence[float]) -> tuple[float, float]:
        return (c[0], c[1] + size[1] / 2 + 0.006)

    for magazine, places in _magazines(lay).items():
        x0 = min(r.center[0] - r.size[0] / 2 for r in places) - 0.01
        x1 = max(r.center[0] + r.size[0] / 2 for r in places) + 0.01
        y0 = min(r.center[1] - r.size[1] / 2 for r in places) - 0.01
        y1 = max(r.center[1] + r.size[1] / 2 for r in places) + 0.01
        centre, size = ((x0 + x1) / 2, (y0 + y1) / 2), (x1 - x0, y1 - y0)
        items.append(Item("rect", centre, size, 0.0, "#efefef", magazine, label_xy=above(centre, size)))
    for r in lay.resources.values():
        items.append(Item("rect", r.center, r.size, 0.0, COLOURS.get(r.kind, COLOURS["resource"]),
                          r.name if r.kind != "tool_place" else "", label_xy=above(r.center, r.size)))
    if world.pallet:
        sys = lay.pallet_system(world.pallet)
        size = lay.pallets[world.pallet].size
        items.append(Item("rect", sys.center, size, 0.0, COLOURS["pallet"], world.pallet,
                          label_xy=(sys.center[0], sys.center[1] - size[1] / 2 + 0.008)))
    for place, shape in world.stored_tool_shapes.items():
        items.append(Item("circle", (shape.offset.x, shape.offset.y), (shape.radius,), 0.0, COLOURS["stored_tool"],
                          world.tool_at[place] or "", label_xy=(shape.offset.x, shape.offset.y - 0.004)))
    bodies = sorted(list(world.parts.values()) + list(world.obstacles.values()), key=lambda p: p.entity.zhi)
    for p in bodies:
        colour = COLOURS["obstacle"] if p.entity.kind == "obstacle" else COLOURS.get(p.type.name, "#888888")
        if p.type.shape == "box":
            items.append(Item("rect", p.position, p.type.size, float(p.body.angle), colour))
        else:
            items.append(Item("circle", p.position, (p.type.size[0] / 2,), 0.0, colour))
    q1, q2 = world.joints()
    base = lay.robot.base
    elbow = world.kin.elbow(q1)
    tip = world.kin.forward(q1, q2)
    items.append(Item("line", base, (), 0.0, COLOURS["arm"], lay.robot.name, 0.03,
                      label_xy=(base[0], base[1] - 0.06), points=(base, elbow, tip)))
    items.append(Item("circle", base, (0.04,), 0.0, COLOURS["arm"]))
    if world.tool:
        for s in world.tool_shapes:
            c = world.wrist.local_to_world(s.offset)
            items.append(Item("circle", (c.x, c.y), (s.radius,), 0.0,
                              COLOURS["tool"] if s.entity.kind == "tool" else COLOURS["finger"],
                              world.tool.name if s.entity.kind == "tool" else ""))
        if world.held:
            p = world.held
            colour = COLOURS["obstacle"] if p.entity.kind == "obstacle" else COLOURS.get(p.type.name, "#888888")
            if p.type.shape == "box":
                items.append(Item("rect", p.position, p.type.size, float(p.body.angle), colour))
            else:
                items.append(Item("circle", p.position, (p.type.size[0] / 2,), 0.0, colour))
    return items


def _magazines(layout: Layout) -> dict[str, list[ResourceSpec]]:
    """The tool places of each magazine (a magazine is drawn round its places)."""
    out: dict[str, list[ResourceSpec]] = {}
    for r in layout.resources.values():
        if r.kind == "tool_place" and r.inside:
            out.setdefault(r.inside, []).append(r)
    return out


def _svg_scene(items: list[Item], layout: Layout, scale: float = 800.0) -> str:
    (x0, x1), (y0, y1) = _view(layout)
    w, h = (x1 - x0) * scale, (y1 - y0) * scale

    def X(x: float) -> float:
        return (x - x0) * scale

    def Y(y: float) -> float:
        return (y1 - y) * scale

    out = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{w:.0f}" height="{h:.0f}" '
           f'viewBox="0 0 {w:.0f} {h:.0f}" font-family="sans-serif" font-size="11">',
           f'<rect x="0" y="0" width="{w:.0f}" height="{h:.0f}" fill="#fbfbf8" stroke="#555"/>']
    labels = []
    for it in items:
        if it.shape == "rect":
            cx, cy = X(it.xy[0]), Y(it.xy[1])
            rw, rh = it.size[0] * scale, it.size[1] * scale
            out.append(f'<rect x="{cx - rw / 2:.1f}" y="{cy - rh / 2:.1f}" width="{rw:.1f}" height="{rh:.1f}" '
                       f'fill="{it.colour}" stroke="#444" stroke-width="0.6" '
                       f'transform="rotate({-math.degrees(it.angle):.2f} {cx:.1f} {cy:.1f})"/>')
        elif it.shape == "circle":
            out.append(f'<circle cx="{X(it.xy[0]):.1f}" cy="{Y(it.xy[1]):.1f}" r="{it.size[0] * scale:.1f}" '
                       f'fill="{it.colour}" stroke="#333" stroke-width="0.6" fill-opacity="0.9"/>')
        elif it.shape == "line":
            pts = " ".join(f"{X(x):.1f},{Y(y):.1f}" for x, y in it.points)
            out.append(f'<polyline points="{pts}" fill="none" stroke="{it.colour}" '
                       f'stroke-width="{it.width * scale:.1f}" stroke-linecap="round" stroke-linejoin="round" '
                       f'stroke-opacity="0.75"/>')
        if it.label:
            xy = it.label_xy or (it.points[1] if it.shape == "line" else it.xy)
            labels.append(f'<text x="{X(xy[0]):.1f}" y="{Y(xy[1]) - 4:.1f}" text-anchor="middle">'
                          f'{escape(it.label)}</text>')
    out += labels
    out.append("</svg>\n")
    return "\n".join(out)


def _matplotlib() -> ModuleType:
    """matplotlib.pyplot, on the Agg backend (RenderError where matplotlib is not installed)."""
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        raise RenderError("matplotlib is needed for PNG and GIF output: pip install 'learning-supervisor[plot]' "
                          "(SVG needs nothing)") from None
    return plt


def _draw(ax: Axes, items: list[Item], layout: Layout) -> None:
    from matplotlib import patches, transforms
    (x0, x1), (y0, y1) = layout.table
    ax.add_patch(patches.Rectangle((x0, y0), x1 - x0, y1 - y0, fc="#fbfbf8", ec="#555"))
    for it in items:
        if it.shape == "rect":
            w, h = it.size
            r = patches.Rectangle((it.xy[0] - w / 2, it.xy[1] - h / 2), w, h, fc=it.colour, ec="#444", lw=0.5)
            r.set_transform(transforms.Affine2D().rotate_around(it.xy[0], it.xy[1], it.angle) + ax.transData)
            ax.add_patch(r)
        elif it.shape == "circle":
            ax.add_patch(patches.Circle(it.xy, it.size[0], fc=it.colour, ec="#333", lw=0.5))
        elif it.shape == "line":
            xs, ys = zip(*it.points)
            ax.plot(xs, ys, color=it.colour, lw=6, alpha=0.75, solid_capstyle="round")
        if it.label:
            xy = it.label_xy or (it.points[1] if it.shape == "line" else it.xy)
            ax.text(xy[0], xy[1], it.label, ha="center", va="bottom", fontsize=6)
    (vx0, vx1), (vy0, vy1) = _view(layout)
    ax.set_xlim(vx0, vx1)
    ax.set_ylim(vy0, vy1)
    ax.set_aspect("equal")
    ax.axis("off")


def _view(layout: Layout, margin: float = 0.06) -> tuple[tuple[float, float], tuple[float, float]]:
    """The part of the table worth drawing: the stations and the robot's base, with a margin."""
    xs = [layout.robot.base[0]] + [r.center[0] + s * r.size[0] / 2 for r in layout.resources.values() for s in (-1, 1)]
    ys = [layout.robot.base[1]] + [r.center[1] + s * r.size[1] / 2 for r in layout.resources.values() for s in (-1, 1)]
    (x0, x1), (y0, y1) = layout.table
    return (max(x0, min(xs) - margin), min(x1, max(xs) + margin)), (max(y0, min(ys) - margin), min(y1, max(ys) + margin))


def render_cell(out: str | Path, world: World | None = None) -> dict[str, object]:
    """Draw the cell as it is (by default as the dataset scenes start: pal_2 in, a part at each
    feeder) to an .svg or .png file."""
    from .dataset import SCENE_FEED, SCENE_PALLET
    from .server import OperationalServer
    out = Path(out)
    if world is None:
        server = OperationalServer()
        server.stage(pallet=SCENE_PALLET, feed=SCENE_FEED, settle=0)
        world = server.world
    items = scene(world)
    if out.suffix.lower() == ".svg":
        _write(out, _svg_scene(items, world.layout))
    elif out.suffix.lower() == ".png":
        plt = _matplotlib()
        fig, ax = plt.subplots(figsize=(6.4, 5.2), dpi=110)
        _draw(ax, items, world.layout)
        _save_figure(fig, out)
        plt.close(fig)
    else:
        raise RenderError(f"{out}: use a .svg or .png file name")
    return {"file": str(out), "items": len(items)}


def _write(out: Path, text: str) -> None:
    try:
        write_atomically(out, text)
    except OSError as exc:
        raise RenderError(f"cannot write {out}: {exc.strerror}") from None


def _save_figure(fig: Figure, out: Path) -> None:
    import io
    buf = io.BytesIO()
    fig.savefig(buf, format=out.suffix.lstrip(".").lower(), bbox_inches="tight")
    try:
        write_atomically(out, buf.getvalue())
    except OSError as exc:
        raise RenderError(f"cannot write {out}: {exc.strerror}") from None


ANIMATION_SUFFIXES = (".gif", ".mp4")


def write_animation(frames: list[tuple[str, list[Item]]], layout: Layout, out: str | Path, fps: float) -> dict[str, object]:
    """Animate scenes (a title and the items of each frame) into a GIF, or an MP4 where matplotlib
    finds ffmpeg; written atomically."""
    out = Path(out)
    suffix = out.suffix.lower()
    if suffix not in ANIMATION_SUFFIXES:
        raise RenderError(f"{out}: animations are written as .gif or .mp4")
    if not frames:
        raise RenderError(f"{out}: nothing to animate")
    plt = _matplotlib()
    from matplotlib import animation
    # matplotlib annotates the writers' fps as int; they take any frame rate (PillowWriter makes each
    # frame last 1000 / fps ms), and the cell's animations run at fractional ones (1.59 frames a second)
    writer: animation.AbstractMovieWriter
    if suffix == ".mp4":
        if not animation.writers.is_available("ffmpeg"):
            raise RenderError(f"{out}: an MP4 needs ffmpeg, which matplotlib does not find; write a .gif instead")
        writer = animation.FFMpegWriter(fps=fps)  # type: ignore[arg-type]  # a fractional frame rate: see above
    else:
        writer = animation.PillowWriter(fps=fps)  # type: ignore[arg-type]  # a fractional frame rate: see above
    fig, ax = plt.subplots(figsize=(6.4, 5.2), dpi=100)
    fig.subplots_adjust(left=0.01, right=0.99, bottom=0.01, top=0.92)

    def draw(i: int) -> None:
        ax.clear()
        _draw(ax, frames[i][1], layout)
        ax.set_title(frames[i][0], fontsize=8)

    anim = animation.FuncAnimation(fig, draw, frames=len(frames))
    import tempfile
    try:
        with tempfile.TemporaryDirectory() as scratch:
            scratch_file = Path(scratch) / f"animation{suffix}"
            anim.save(scratch_file, writer=writer)
            write_atomically(out, scratch_file.read_bytes())
    except OSError as exc:
        raise RenderError(f"cannot write {out}: {exc.strerror}") from None
    finally:
        plt.close(fig)
    return {"file": str(out), "frames": len(frames)}


def render_animation(out: str | Path, problem: str, seed: int = 0, label: str = "normal",
                     magnitude: float = 0.9, every: int = 2) -> dict:
    """Animate one example of a learning problem (with the fault `label`) into a GIF."""
    from .dataset import PROBLEMS, run_example
    if problem not in PROBLEMS:
        raise RenderError(f"unknown problem '{problem}'")
    if label not in PROBLEMS[problem].classes:
        raise RenderError(f"problem '{problem}' has no class '{label}' (classes: {', '.join(PROBLEMS[problem].classes)})")
    frames: list[tuple[str, list[Item]]] = []
    layout: list[Layout] = []

    def grab(monitor: Monitor) -> None:
        if monitor.count % every == 0:
            frames.append((f"{problem}: {label}  t = {monitor.world.t:.2f} s", scene(monitor.world)))
            layout[:] = [monitor.world.layout]

    example = run_example(problem, label, magnitude, seed, on_sample=grab)
    info = write_animation(frames, layout[0], out, int(round(1.0 / (every * 0.021))))
    return {**info, "detected": example.detected}


def render_trace(file: str | Path, out: str | Path, index: int = 0, nominal: str | Path | None = None, k: float = 1.0,
                 label: str | None = None) -> dict[str, object]:
    """Plot example `index` of a UCI file (or the index-th one labelled `label`) against the envelope
    of the 'normal' examples of `nominal` (default: the same file)."""
    if index < 0:
        raise RenderError(f"example index {index}: counts from 0")
    if not (0 < k < math.inf):
        raise RenderError(f"k = {k}: the envelope's half-width must be a positive number")
    labels, traces = _read(file)
    if label is not None:
        chosen = [i for i, lab in enumerate(labels) if lab == label]
        if not chosen:
            raise RenderError(f"{file}: no example labelled '{label}'; "
                              f"its labels: {', '.join(sorted(set(labels)))}")
        if index >= len(chosen):
            raise RenderError(f"{file}: only {len(chosen)} examples labelled '{label}', "
                              f"so no --index {index}")
        index = chosen[index]
    if not 0 <= index < len(labels):
        raise RenderError(f"{file}: no example {index} (it holds {len(labels)})")
    nlabels, ntraces = _read(nominal) if nominal else (labels, traces)
    normal = ntraces[[i for i, lab in enumerate(nlabels) if lab == "normal"]]
    if len(normal) < 2:
        raise RenderError(f"{nominal or file}: fewer than two 'normal' examples to make an envelope from")
    env = Envelope(k).fit(normal)
    trace = traces[index]
    band = f"nominal: mean ± {k:g} sd of {len(normal)} runs"
    info = draw_trace(out, trace, env.mean_, env.low_, env.high_, f"{Path(file).name} #{index}: {labels[index]}",
                      band, labels[index])
    return {**info, "index": index, "label": labels[index], "nominal_runs": len(normal), "k": k}


def draw_trace(out: str | Path, trace: np.ndarray, mean: np.ndarray, low: np.ndarray, high: np.ndarray, title: str,
               band: str, label: str) -> dict[str, object]:
    """Draw a 15-sample force/torque trace (6 channels) against a band (low, high, mean: 15 x 6
    arrays) to an .svg or .png file; says how many of its values lie outside the band."""
    trace, mean, low, high = (np.asarray(a, dtype=float) for a in (trace, mean, low, high))
    outside = int(((trace < low) | (trace > high)).sum())
    out = Path(out)
    if out.suffix.lower() == ".svg":
        legend = (f"blue: {band} (line: mean); red: this run ({label}); "
                  f"x: sample, one per {UCI_SAMPLE_MS} ms; y: sensor counts")
        _write(out, _svg_trace(trace, mean, low, high, title, legend))
    elif out.suffix.lower() == ".png":
        plt = _matplotlib()
        fig, axes = plt.subplots(2, 3, figsize=(9, 4.8), dpi=110, sharex=True)
        samples = range(len(trace))
        for c, ax in enumerate(axes.ravel()):
            ax.fill_between(samples, low[:, c], high[:, c], color="#c6dbef", label=band, step="mid")
            ax.plot(mean[:, c], color="#6baed6", lw=0.8, label="nominal mean", drawstyle="steps-mid")
            ax.plot(trace[:, c], color="#de2d26", lw=1.4, marker=".", label=f"this run: {label}")
            ax.set_title(CHANNELS[c], fontsize=8)
            ax.set_xticks(range(0, len(trace), 2))
            ax.tick_params(labelsize=6)
        for ax in axes[1]:
            ax.set_xlabel(f"sample (one per {UCI_SAMPLE_MS} ms)", fontsize=7)
        for ax in axes[:, 0]:
            ax.set_ylabel(f"{'force' if ax is axes[0, 0] else 'torque'} (sensor counts)", fontsize=7)
        handles, names = axes[0, 0].get_legend_handles_labels()
        fig.legend(handles, names, loc="lower center", ncol=3, fontsize=7, frameon=False)
        fig.suptitle(title, fontsize=9)
        fig.tight_layout(rect=(0, 0.07, 1, 0.95))
        _save_figure(fig, out)
        plt.close(fig)
    else:
        raise RenderError(f"{out}: use a .svg or .png file name")
    return {"file": str(out), "outside": outside}


def _read(file: str | Path) -> tuple[list[str], np.ndarray]:
    try:
        traces, labels = read_examples(file)
    except DataFormatError as exc:
        raise RenderError(str(exc)) from None
    return labels, traces


def _svg_trace(trace: np.ndarray, mean: np.ndarray, lo: np.ndarray, hi: np.ndarray, title: str, legend: str) -> str:
    pw, ph, m = 230, 130, 34
    out = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{3 * pw + 20}" height="{2 * ph + 64}" '
           'font-family="sans-serif" font-size="10">',
           f'<text x="10" y="16" font-size="12">{escape(title)}</text>']
    for c in range(6):
        ox, oy = 10 + (c % 3) * pw, 28 + (c // 3) * ph
        vals = np.concatenate([trace[:, c], lo[:, c], hi[:, c]])
        vmin, vmax = float(vals.min()), float(vals.max())
        if vmax - vmin < 4:
            vmin, vmax = vmin - 2, vmax + 2

        def P(i: int, v: float, ox: float = ox, oy: float = oy, vmin: float = vmin,
              vmax: float = vmax) -> tuple[float, float]:
            return ox + m + i * (pw - m - 10) / 14, oy + ph - 20 - (v - vmin) / (vmax - vmin) * (ph - 34)

        band = [P(i, hi[i, c]) for i in range(15)] + [P(i, lo[i, c]) for i in reversed(range(15))]
        out.append(f'<rect x="{ox + m}" y="{oy + 12}" width="{pw - m - 10}" height="{ph - 32}" fill="none" stroke="#999"/>')
        out.append('<polygon points="' + " ".join(f"{x:.1f},{y:.1f}" for x, y in band) + '" fill="#c6dbef"/>')
        out.append('<polyline points="' + " ".join(f"{x:.1f},{y:.1f}" for x, y in (P(i, mean[i, c]) for i in range(15)))
                   + '" fill="none" stroke="#6baed6" stroke-width="1"/>')
        out.append('<polyline points="' + " ".join(f"{x:.1f},{y:.1f}" for x, y in (P(i, trace[i, c]) for i in range(15)))
                   + '" fill="none" stroke="#de2d26" stroke-width="1.8"/>')
        out.append(f'<text x="{ox + m + 4}" y="{oy + 24}">{CHANNELS[c]}</text>')
        out.append(f'<text x="{ox + m - 3}" y="{oy + 16}" text-anchor="end">{vmax:.0f}</text>')
        out.append(f'<text x="{ox + m - 3}" y="{oy + ph - 20}" text-anchor="end">{vmin:.0f}</text>')
        if vmin < 0 < vmax:  # the zero line, as a reference
            x0, y0 = P(0, 0)
            x1, _ = P(14, 0)
            out.append(f'<line x1="{x0:.1f}" y1="{y0:.1f}" x2="{x1:.1f}" y2="{y0:.1f}" stroke="#bbb" '
                       'stroke-dasharray="3,3"/>')
            out.append(f'<text x="{ox + m - 3}" y="{y0 + 3:.1f}" text-anchor="end">0</text>')
        for i in (0, 7, 14):  # sample numbers under the panel
            x, _ = P(i, vmin)
            out.append(f'<text x="{x:.1f}" y="{oy + ph - 8}" text-anchor="middle">{i}</text>')
    out.append(f'<text x="10" y="{2 * ph + 52}">{escape(legend)}</text>')
    out.append("</svg>\n")
    return "\n".join(out)


SERIES_COLOURS = ("#de2d26", "#3182bd", "#31a354", "#756bb1", "#e6550d", "#636363")


def draw_series(out: str | Path, panels: list[tuple[str, dict[str, list[float]]]], xlabel: str,
                title: str) -> dict[str, object]:
    """Line charts of series against their index (1, 2, ...), one panel per (y label, {name:
    values}), to an .svg or .png file (a campaign's tutor calls and recoveries against the run)."""
    out = Path(out)
    if out.suffix.lower() == ".svg":
        _write(out, _svg_series(panels, xlabel, title))
    elif out.suffix.lower() == ".png":
        plt = _matplotlib()
        fig, axes = plt.subplots(len(panels), 1, figsize=(7, 2.4 * len(panels)), dpi=110, sharex=True, squeeze=False)
        for ax, (ylabel, series) in zip(axes[:, 0], panels):
            for colour, (name, values) in zip(SERIES_COLOURS, series.items()):
                ax.plot(range(1, len(values) + 1), values, marker="o", ms=3, lw=1.4, color=colour, label=name)
            ax.set_ylabel(ylabel, fontsize=8)
            ax.set_ylim(bottom=0, top=max(1.0, max((v for vs in series.values() for v in vs), default=0)) * 1.05)
            ax.tick_params(labelsize=7)
            ax.legend(fontsize=7, frameon=False)
            ax.grid(alpha=0.3)
        axes[-1, 0].set_xlabel(xlabel, fontsize=8)
        fig.suptitle(title, fontsize=9)
        fig.tight_layout()
        _save_figure(fig, out)
        plt.close(fig)
    else:
        raise RenderError(f"{out}: use a .svg or .png file name")
    return {"file": str(out)}


def _svg_series(panels: list[tuple[str, dict[str, list[float]]]], xlabel: str, title: str) -> str:
    pw, ph, left = 560, 150, 50
    out = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{pw + left + 200}" height="{len(panels) * (ph + 30) + 50}" '
           'font-family="sans-serif" font-size="10">', f'<text x="10" y="16" font-size="12">{escape(title)}</text>']
    for p, (ylabel, series) in enumerate(panels):
        oy = 30 + p * (ph + 30)
        values = [v for vs in series.values() for v in vs] or [0.0]
        n = max((len(vs) for vs in series.values()), default=1)
        vmax = max(max(values), 1.0) * 1.05        # at least 0..1 (a share, or a count that stayed 0)

        def P(i: int, v: float, oy: float = oy, vmax: float = vmax, n: int = n) -> tuple[float, float]:
            return left + (i / max(n - 1, 1)) * pw, oy + ph - v / vmax * ph

        out.append(f'<rect x="{left}" y="{oy}" width="{pw}" height="{ph}" fill="none" stroke="#999"/>')
        out.append(f'<text x="{left - 4}" y="{oy + 8}" text-anchor="end">{vmax / 1.05:.3g}</text>')
        out.append(f'<text x="{left - 4}" y="{oy + ph}" text-anchor="end">0</text>')
        out.append(f'<text x="12" y="{oy + ph / 2}" transform="rotate(-90 12 {oy + ph / 2})" '
                   f'text-anchor="middle">{escape(ylabel)}</text>')
        for k, (colour, (name, vs)) in enumerate(zip(SERIES_COLOURS, series.items())):
            points = " ".join(f"{x:.1f},{y:.1f}" for x, y in (P(i, v) for i, v in enumerate(vs)))
            out.append(f'<polyline points="{points}" fill="none" stroke="{colour}" stroke-width="1.6"/>')
            out.extend(f'<circle cx="{x:.1f}" cy="{y:.1f}" r="2.2" fill="{colour}"/>' for x, y in
                       (P(i, v) for i, v in enumerate(vs)))
            out.append(f'<text x="{left + pw + 10}" y="{oy + 14 + 14 * k}" fill="{colour}">{escape(name)}</text>')
        for i in range(n):
            if n <= 25 or i % 5 == 4 or i == 0:
                x, _ = P(i, 0)
                out.append(f'<text x="{x:.1f}" y="{oy + ph + 12}" text-anchor="middle">{i + 1}</text>')
    out.append(f'<text x="{left + pw / 2}" y="{len(panels) * (ph + 30) + 40}" text-anchor="middle">{escape(xlabel)}</text>')
    out.append("</svg>\n")
    return "\n".join(out)


def draw_class_envelopes(out: str | Path, rows: Sequence[tuple[str, np.ndarray, np.ndarray]], title: str,
                         first: str = "real", second: str = "simulated") -> dict[str, object]:
    """Per class (a row: label, traces of the first set, traces of the second; traces are examples x
    15 x 6) and channel (a column), the band of mean ± sd over the samples of the first set (grey)
    with that of the second (blue) and both means, to an .svg file: how far simulated classes look
    like real ones. Each panel has its own scale, given by its top and bottom values."""
    out = Path(out)
    if out.suffix.lower() != ".svg":
        raise RenderError(f"{out}: class envelopes are drawn as .svg")
    if not rows:
        raise RenderError(f"{out}: no classes to draw")
    pw, ph, gap, left, top = 128, 84, 18, 96, 44
    width, height = left + len(CHANNELS) * (pw + gap), top + len(rows) * (ph + gap) + 24
    svg = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" font-family="sans-serif" '
           'font-size="9">', f'<text x="8" y="14" font-size="12">{escape(title)}</text>',
           f'<rect x="{left}" y="22" width="10" height="8" fill="#bdbdbd"/>'
           f'<text x="{left + 14}" y="30">{escape(first)} (mean ± sd)</text>',
           f'<rect x="{left + 150}" y="22" width="10" height="8" fill="#9ecae1" fill-opacity="0.7"/>'
           f'<text x="{left + 164}" y="30">{escape(second)} (mean ± sd)</text>']
    for r, (label, a, b) in enumerate(rows):
        oy = top + r * (ph + gap)
        svg.append(f'<text x="8" y="{oy + ph / 2}">{escape(label)}</text>')
        svg.append(f'<text x="8" y="{oy + ph / 2 + 11}" fill="#636363">{len(a)} / {len(b)}</text>')
        bands = [(np.asarray(t, float).mean(0), np.asarray(t, float).std(0)) for t in (a, b) if len(t)]
        for c, channel in enumerate(CHANNELS):
            ox = left + c * (pw + gap)
            lo = min(float((m[:, c] - s[:, c]).min()) for m, s in bands)
            hi = max(float((m[:, c] + s[:, c]).max()) for m, s in bands)
            span = max(hi - lo, 1.0)

            def P(i: int, v: float, ox: float = ox, oy: float = oy, lo: float = lo, span: float = span) -> str:
                return f"{ox + i / 14 * pw:.1f},{oy + ph - (v - lo) / span * ph:.1f}"
            svg.append(f'<rect x="{ox}" y="{oy}" width="{pw}" height="{ph}" fill="none" stroke="#999"/>')
            if r == 0:
                svg.append(f'<text x="{ox + pw / 2}" y="{oy - 4}" text-anchor="middle">{escape(channel)}</text>')
            svg.append(f'<text x="{ox + 2}" y="{oy + 9}" fill="#636363">{hi:.0f}</text>')
            svg.append(f'<text x="{ox + 2}" y="{oy + ph - 2}" fill="#636363">{lo:.0f}</text>')
            for (m, s), fill, line in zip(bands, ("#bdbdbd", "#9ecae1"), ("#525252", "#3182bd")):
                n = len(m)
                edge = [P(i, m[i, c] + s[i, c]) for i in range(n)] + [P(i, m[i, c] - s[i, c]) for i in reversed(range(n))]
                svg.append(f'<polygon points="{" ".join(edge)}" fill="{fill}" fill-opacity="0.6" stroke="none"/>')
                svg.append(f'<polyline points="{" ".join(P(i, m[i, c]) for i in range(n))}" fill="none" '
                           f'stroke="{line}" stroke-width="1.2"/>')
    svg.append(f'<text x="{left}" y="{height - 6}" fill="#636363">samples 1 to 15 ({UCI_SAMPLE_MS} ms apart) after '
               'the detection; counts; the figures beside a class: examples of each set</text>')
    svg.append("</svg>\n")
    _write(out, "\n".join(svg))
    return {"file": str(out)}
