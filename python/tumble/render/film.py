"""Still pictures of a motion: film strips (the paper's Figures 1, 8 and 10) and stroboscopic
paths (Figure 2), as PNG, SVG or PDF through matplotlib's non-interactive backends.

Film strip: a pose every ``every`` seconds, ``group`` poses to a panel, the panels read left to
right and top to bottom. Every panel has the same size and scale and shows its group at the
figure's own position: the window follows the group along x and stands on the group's own
ground (its baseline). Within a group the poses darken with time, so the order reads at a
glance; contact points in contact are marked in red.

Sizes, in pixels (``scale`` pixels per metre, ``margin`` metres around the poses):

    panel_w = ceil(scale * (widest group's x span + 2 margin))
    panel_h = ceil(scale * (tallest group's y span + 2 margin))   # y span down to its ground
    width   = columns * panel_w + (columns + 1) * GAP
    height  = TITLE + rows * panel_h + (rows + 1) * GAP

with ``groups = ceil(poses / group)``, ``poses = floor(duration / every) + 1`` and
``rows = ceil(groups / columns)``. A group's y span runs from the lower of its lowest node and
the terrain under it (at most half the figure's height, and at least 0.25 m, below the lowest
node: ``Scene.floor``) to its highest node. The default scale makes the figure about
``FIGURE_PX`` pixels tall.

Stroboscopic path: one panel per motion, stacked, over the motion's whole x range: the links
(all, or the ones named) every ``every`` seconds in a light colour, and the whole figure, dark,
at the start and the end (and, with ``whole="stages"``, where each planned stage begins);
strobe poses closer than ``buffer`` seconds to either end are skipped so the two whole figures
stand clear (the paper's "buffered by several skipped frames"). By default a strobe is about
``STROBE_WIDTH`` pixels wide.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Sequence

import numpy as np

from tumble.errors import InputError
from tumble.resources import require, save_figure
from tumble.render.scene import PALETTE, Scene, mix, nearest_frames, sample_times, terrain_outline

#: Pixels between panels and around the edge; height of the title strip.
GAP = 6
TITLE = 26
#: Matplotlib's resolution: 1 figure inch = DPI pixels.
DPI = 100
#: Widest film strip chosen automatically (more columns are allowed with ``columns=``).
AUTO_WIDTH = 1600

STILL_FORMATS = (".png", ".svg", ".pdf")
#: The largest side of a still, pixels (matplotlib's raster limit is 2^16).
MAX_PX = 60000


@dataclass
class Layout:
    """Where every panel sits. ``to_pixel(panel, x, y)`` maps a world point (m) to image pixels
    (origin top left, y down, fractional: pixel (i, j) covers [i, i + 1) x [j, j + 1))."""

    scale: float
    panel_w: int
    panel_h: int
    columns: int
    rows: int
    title: int
    origins: list[tuple[float, float]] = field(default_factory=list)  # world (x0, y0) of each panel's lower left
    frames: list[list[int]] = field(default_factory=list)  # frame indices drawn in each panel
    panel_w_each: list[int] | None = None  # per-panel widths, when they differ (strobe)

    @property
    def width(self) -> int:
        return self.columns * self.panel_w + (self.columns + 1) * GAP

    @property
    def height(self) -> int:
        return self.title + self.rows * self.panel_h + (self.rows + 1) * GAP

    def box(self, panel: int) -> tuple[int, int, int, int]:
        """(left, top, width, height) in pixels of a panel."""
        c, r = panel % self.columns, panel // self.columns
        w = self.panel_w if self.panel_w_each is None else self.panel_w_each[panel]
        return GAP + c * (self.panel_w + GAP), self.title + GAP + r * (self.panel_h + GAP), w, self.panel_h

    def to_pixel(self, panel: int, x: float, y: float) -> tuple[float, float]:
        left, top, _, h = self.box(panel)
        x0, y0 = self.origins[panel]
        return left + (x - x0) * self.scale, top + h - (y - y0) * self.scale


def _check_format(path: Path) -> str:
    ext = path.suffix.lower()
    if ext not in STILL_FORMATS:
        raise InputError(f"{path}: a still picture is .png, .svg or .pdf, not '{ext or 'no extension'}'")
    return ext[1:]


def _figure(layout: Layout):
    FigureCanvasAgg = require("matplotlib.backends.backend_agg", purpose="drawing").FigureCanvasAgg
    Figure = require("matplotlib.figure", purpose="drawing").Figure
    if layout.width > MAX_PX or layout.height > MAX_PX:
        raise InputError(f"the picture would be {layout.width} x {layout.height} pixels, more than {MAX_PX} a side: "
                         "use a smaller scale (or, for a film strip, fewer columns)")
    fig = Figure(figsize=(layout.width / DPI, layout.height / DPI), dpi=DPI, facecolor=PALETTE["background"])
    FigureCanvasAgg(fig)
    return fig


def _title(fig, layout: Layout, text: str, short: str | None = None) -> None:
    """The title in the strip at the top, shrunk to fit the picture's width; when even 7 pt is
    too wide, the `short` one (then shrunk down to 5 pt)."""
    t = fig.text(GAP / layout.width, 1 - (TITLE / 2) / layout.height, text, va="center", ha="left", fontsize=10,
                 color=PALETTE["text"])
    room = 0.96 * (layout.width - 2 * GAP)
    width = t.get_window_extent(renderer=fig.canvas.get_renderer()).width
    if short is not None and 10.0 * room / width < 7.0:
        t.set_text(short)
        width = t.get_window_extent(renderer=fig.canvas.get_renderer()).width
    if width > room:
        t.set_fontsize(max(5.0, 10.0 * room / width))


def _axes(fig, layout: Layout, panel: int):
    left, top, w, h = layout.box(panel)
    W, H = layout.width, layout.height
    ax = fig.add_axes((left / W, 1 - (top + h) / H, w / W, h / H))
    x0, y0 = layout.origins[panel]
    ax.set_xlim(x0, x0 + w / layout.scale)
    ax.set_ylim(y0, y0 + h / layout.scale)
    ax.set_xticks([])
    ax.set_yticks([])
    ax.set_facecolor(PALETTE["sky"])
    for s in ax.spines.values():
        s.set_color("#c9ced6")
        s.set_linewidth(0.6)
    return ax


def _px(px: float) -> float:
    """A length in pixels as matplotlib points."""
    return px * 72.0 / DPI


def _draw_ground(ax, scene: Scene, x0: float, x1: float, y0: float) -> None:
    if not scene.grounded:
        if scene.pin is not None:  # the pivot a pinned figure hangs from
            ax.scatter([scene.pin[0]], [scene.pin[1]], s=_px(9) ** 2, marker="^", color=PALETTE["ground_line"],
                       zorder=40, lw=0)
        return
    line = terrain_outline(scene.terrain, x0, x1)
    bottom = y0 - 1.0
    poly = np.vstack([line, [(x1, bottom), (x0, bottom)]])
    ax.fill(poly[:, 0], poly[:, 1], color=PALETTE["ground_fill"], lw=0, zorder=1)
    ax.plot(line[:, 0], line[:, 1], color=PALETTE["ground_line"], lw=_px(1.5), zorder=2, solid_joinstyle="miter")
    for x in range(math.ceil(x0), math.floor(x1) + 1):  # a tick every metre shows travel
        h = scene.terrain.height(float(x))
        ax.plot([x, x], [h, h - 0.08], color=PALETTE["tick"], lw=_px(1.0), zorder=2)


def _draw_pose(ax, scene: Scene, frame: int, color: str, lw_px: float, z: float, segments=None,
               contact: bool = True, joints: bool = True) -> None:
    sk = scene.skeleton
    nodes = scene.nodes[frame]
    segs = sk.segments if segments is None else segments
    if scene.shapes is not None and segments is None:
        # a MuJoCo model: its geoms, projected on the x-z plane, behind its skeleton's axes
        for outline in scene.shapes:
            p = outline[frame]
            ax.fill(p[:, 0], p[:, 1], facecolor=mix(color, "sky", 0.55), edgecolor=color, lw=_px(lw_px * 0.5),
                    zorder=z - 0.002)
        # its many capsule-end contact points are drawn as the shapes, not as stubs to each
        ends = set(sk.contact_nodes)
        segs = [s for s in sk.segments if not (ends & set(s))]
    if segs:  # one collection of the pose's segments: the look of a line each, at a fraction of the cost
        LineCollection = require("matplotlib.collections", purpose="drawing").LineCollection
        ax.add_collection(LineCollection([nodes[[a, b], :2] for a, b in segs], colors=color, linewidths=_px(lw_px),
                                         capstyle="round", zorder=z), autolim=False)
    if scene.foot is not None and segments is None:
        heel, toe = scene.foot[frame]
        ax.plot([heel[0], toe[0]], [heel[1], toe[1]], color=color, lw=_px(lw_px), solid_capstyle="round", zorder=z)
    if scene.head is not None and segments is None:
        cx, cy, r = scene.head[frame]
        Circle = require("matplotlib.patches", purpose="drawing").Circle
        ax.add_patch(Circle((cx, cy), r, facecolor=PALETTE["sky"], edgecolor=color, lw=_px(lw_px * 0.75), zorder=z + 0.005))
    if joints:
        used = sorted({n for seg in segs for n in seg})
        _dots(ax, nodes[used], _px(lw_px * 1.6), color, z + 0.01)
    if contact and scene.contact.shape[1]:
        on = [sk.contact_nodes[i] for i in np.flatnonzero(scene.contact[frame])]
        if on:
            _dots(ax, nodes[on], _px(6.5), PALETTE["contact"], 50)


def _dots(ax, points, size: float, color: str, z: float) -> None:
    """Round dots `size` points across at `points` (markers of one line: a scatter's look, drawn
    several times faster)."""
    ax.plot(points[:, 0], points[:, 1], ls="none", marker="o", ms=size, mfc=color, mec="none", zorder=z)


#: A film strip's default size: the figure about this many pixels tall, at 60 to 250 pixels
#: per metre (the acrobot, 2 m tall, at 60).
FIGURE_PX = 120


def film_layout(scene: Scene, *, every: float = 0.05, group: int = 8, columns: int | None = None,
                scale: float | None = None, margin: float = 0.3) -> Layout:
    """The film strip's panels, sizes and world windows (see the module's docstring). Without
    a `scale`, the figure is about `FIGURE_PX` pixels tall (60 to 250 pixels per metre)."""
    if scale is None:
        scale = min(250.0, max(60.0, FIGURE_PX / scene.size)) if scene.size > 0 else 60.0
    if not every > 0:
        raise InputError(f"every must be positive, got {every}")
    if group < 1:
        raise InputError(f"group must be at least 1, got {group}")
    if not scale > 0:
        raise InputError(f"scale must be positive, got {scale}")
    frames = sample_times(scene.t, every)
    groups = [list(map(int, frames[i:i + group])) for i in range(0, len(frames), group)]
    spans = []
    for g in groups:
        n = scene.nodes[g]
        lo = scene.floor(n)
        spans.append((float(n[..., 0].min()), float(n[..., 0].max()), lo, float(n[..., 1].max())))
    w_world = max(x1 - x0 for x0, x1, _, _ in spans) + 2 * margin
    h_world = max(y1 - y0 for _, _, y0, y1 in spans) + 2 * margin
    pw, ph = _pixels(scale * w_world), _pixels(scale * h_world)
    if columns is None:
        columns = max(1, min(len(groups), (AUTO_WIDTH - GAP) // (pw + GAP)))
    elif columns < 1:
        raise InputError(f"columns must be at least 1, got {columns}")
    columns = min(columns, len(groups))
    rows = math.ceil(len(groups) / columns)
    origins = []
    for x0, x1, y0, _ in spans:
        cx = 0.5 * (x0 + x1)
        origins.append((cx - 0.5 * pw / scale, y0 - margin))
    return Layout(scale, pw, ph, columns, rows, TITLE, origins, groups)


def film_strip(motion, path, *, every: float = 0.05, group: int = 8, columns: int | None = None,
               scale: float | None = None, margin: float = 0.3, title: str | None = None) -> Layout:
    """Draw a film strip of ``motion`` into ``path`` (.png, .svg or .pdf) and return its layout.

    >>> import tumble
    >>> from tumble.render import film_strip
    >>> m = tumble.plan("flip", seconds=1, seed=1).motion
    >>> film_strip(m, "/tmp/flip.png").columns
    3
    """
    path = Path(path)
    fmt = _check_format(path)
    scene = Scene.of(motion)
    lay = film_layout(scene, every=every, group=group, columns=columns, scale=scale, margin=margin)
    fig = _figure(lay)
    head = title if title is not None else (
        f"{scene.name}: a pose every {every:g} s, {group} to a panel; read left to right, top to bottom")
    _title(fig, lay, head)
    for p, frames in enumerate(lay.frames):
        ax = _axes(fig, lay, p)
        x0, y0 = lay.origins[p]
        _draw_ground(ax, scene, x0, x0 + lay.panel_w / lay.scale, y0)
        n = len(frames)
        for k, f in enumerate(frames):
            color = mix(PALETTE["figure_light"], PALETTE["figure"], (k + 1) / n if n > 1 else 1.0)
            _draw_pose(ax, scene, f, color, 2.4, 10 + k)
        t0, t1 = scene.t[frames[0]], scene.t[frames[-1]]
        label = f"{t0:.2f} s" if n == 1 else f"{t0:.2f}\u2013{t1:.2f} s"
        ax.text(0.03, 0.97, label, transform=ax.transAxes, va="top", ha="left", fontsize=7.5,
                color=PALETTE["text"], zorder=60)
    _save(fig, path, fmt)
    return lay


#: A strobe's default size: about this many pixels wide, at 60 to 250 pixels per metre.
STROBE_WIDTH = 1600


def strobe_layout(scenes: Sequence[Scene], *, scale: float | None = None, margin: float = 0.3) -> Layout:
    """One panel per motion, stacked: each as wide as its motion's x range, all as tall as the
    tallest (see the module's docstring). Without a `scale`, the widest panel is about
    `STROBE_WIDTH` pixels (60 to 250 pixels per metre)."""
    spans = []
    for s in scenes:
        spans.append((float(s.nodes[..., 0].min()), float(s.nodes[..., 0].max()), s.floor(s.nodes),
                      float(s.nodes[..., 1].max())))
    if scale is None:
        widest = max(x1 - x0 + 2 * margin for x0, x1, _, _ in spans)
        scale = min(250.0, max(60.0, STROBE_WIDTH / widest))
    if not scale > 0:
        raise InputError(f"scale must be positive, got {scale}")
    widths = [_pixels(scale * (x1 - x0 + 2 * margin)) for x0, x1, _, _ in spans]
    ph = _pixels(scale * (max(y1 - y0 for _, _, y0, y1 in spans) + 2 * margin))
    origins = [(x0 - margin, y0 - margin) for x0, _, y0, _ in spans]
    return Layout(scale, max(widths), ph, 1, len(scenes), TITLE, origins, [[] for _ in scenes], widths)


def strobe(motions, path, *, every: float = 0.1, links: Sequence[str] | None = None, buffer: float = 0.2,
           scale: float | None = None, margin: float = 0.3, title: str | None = None,
           whole: str = "ends") -> Layout:
    """Draw the stroboscopic path of one motion or several (one panel each, stacked) into
    ``path`` (.png, .svg or .pdf) and return its layout.

    Every `every` s the figure (or only `links`) is drawn light, skipping `buffer` s next to
    each end; the whole figure is drawn dark at the start and the end (``whole="ends"``), and
    with ``whole="stages"`` also, a shade lighter, where each planned stage begins (for a task
    of primitives: the start and end of each jump, as the paper's Figure 2)."""
    path = Path(path)
    fmt = _check_format(path)
    if not every > 0:
        raise InputError(f"every must be positive, got {every}")
    if whole not in ("ends", "stages"):
        raise InputError(f"whole must be 'ends' or 'stages', got {whole!r}")
    if not isinstance(motions, (list, tuple)):
        motions = [motions]
    scenes = [Scene.of(m) for m in motions]
    lay = strobe_layout(scenes, scale=scale, margin=margin)
    scale = lay.scale
    fig = _figure(lay)
    what = (f"the link{'s' if len(links) > 1 else ''} " + ", ".join(links)) if links else "the figure"
    where = "each stage" if whole == "stages" else "start and end"
    names = " / ".join(s.name for s in scenes)
    head = title if title is not None else f"{names}: {what} every {every:g} s, the whole figure at {where}"
    _title(fig, lay, head, short=None if title is not None else f"{names}: {what} every {every:g} s")
    for p, scene in enumerate(scenes):
        sk = scene.skeleton
        if links:
            unknown = [n for n in links if n not in sk.link_names]
            if unknown:
                raise InputError(f"no link '{unknown[0]}' in figure (links: {', '.join(sk.link_names)})")
            chosen = {sk.link_names.index(n) for n in links}
            segs = [s for s, link in zip(sk.segments, sk.segment_links) if link in chosen]
        else:
            segs = list(sk.segments)
        ax = _axes(fig, lay, p)
        x0, y0 = lay.origins[p]
        _draw_ground(ax, scene, x0, x0 + lay.box(p)[2] / scale, y0)
        t = scene.t
        first, last = 0, len(t) - 1
        frames = [int(f) for f in sample_times(t, every)
                  if t[f] - t[first] >= buffer - 1e-9 and t[last] - t[f] >= buffer - 1e-9]
        stages = []
        if whole == "stages" and scene.stage_starts:
            stages = sorted({int(f) for f in nearest_frames(t, scene.stage_starts)} - {first, last})
        lay.frames[p] = sorted({first, *frames, *stages, last})
        for k, f in enumerate(frames):
            _draw_pose(ax, scene, f, PALETTE["figure_light"], 1.4, 10 + k * 1e-3, segments=segs, joints=False)
        for k, f in enumerate(stages):
            _draw_pose(ax, scene, f, PALETTE["figure_mid"], 1.8, 15 + k * 1e-3)
        for f in (first, last):
            _draw_pose(ax, scene, f, PALETTE["figure"], 2.6, 20)
        ax.text(0.005, 0.97, f"{scene.name}, {t[last] - t[first]:.2f} s", transform=ax.transAxes, va="top",
                ha="left", fontsize=7.5, color=PALETTE["text"], zorder=60)
    _save(fig, path, fmt)
    return lay


def _pixels(v: float) -> int:
    """A length in whole pixels; InputError past MAX_PX (a scale far too large)."""
    if not v <= MAX_PX:
        raise InputError(f"a panel would be {v:.3g} pixels, more than {MAX_PX}: use a smaller scale")
    return math.ceil(v - 1e-9)


def _save(fig, path: Path, fmt: str) -> None:
    meta = {"png": {"Software": None}, "svg": {"Date": None}, "pdf": {"CreationDate": None}}[fmt]
    save_figure(fig, path, format=fmt, dpi=DPI, facecolor=fig.get_facecolor(), metadata=meta)
