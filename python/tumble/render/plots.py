"""Plots of a motion (matplotlib, Agg): ``controls`` (the paper's Figure 9: each commanded
joint target, a step function, against the actual joint angle), ``progress`` (Figure 11: the
depth of every trial against the trial number), ``energy`` (kinetic, potential and total) and
``contacts`` (a timeline of which contact points touch the ground). ``all`` puts the four on
one page.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from tumble.errors import InputError
from tumble.resources import require, save_figure
from tumble.render.scene import PALETTE

KINDS = ("controls", "progress", "energy", "contacts")
FORMATS = (".png", ".svg", ".pdf")


def _legend(ax, ncol: int) -> None:
    ax.legend(loc="lower left", bbox_to_anchor=(0.0, 1.0), fontsize=8, frameon=False, ncol=ncol,
              borderaxespad=0.2, handlelength=1.5)


def _stage_lines(ax, motion, **kw) -> None:
    for s in motion.meta.get("stage_starts", [])[1:]:
        ax.axvline(s, color="#e3e6eb", lw=0.6, zorder=0, **kw)


def controls(ax, motion) -> None:
    """Commanded target (steps) and actual angle of every input joint, rad, against time."""
    names = motion.meta["task"]["input_joints"] or motion.meta["figure"]["joint_names"]
    joints = motion.meta["figure"]["joint_names"]
    coords = motion.coord_names
    colours = ["#e4572e", "#3d7dd8", "#2a9d8f", "#9b5de5", "#f4a261"]
    _stage_lines(ax, motion)
    for i, name in enumerate(names):
        j, c = joints.index(name), coords.index(name)
        col = colours[i % len(colours)]
        ax.step(motion.t, motion.targets[:, j], where="post", color=col, lw=1.3, label=f"{name}: commanded")
        ax.plot(motion.t, motion.q[:, c], color=PALETTE["actual"] if len(names) == 1 else col, lw=1.1,
                ls="-" if len(names) == 1 else "--", label=f"{name}: actual")
    ax.set_xlabel("time, s")
    ax.set_ylabel("joint angle, rad")
    ax.set_title("Control inputs to the joint angle", pad=18)
    _legend(ax, ncol=2)
    ax.set_xlim(motion.t[0], motion.t[-1])


def progress(ax, motion) -> None:
    """Depth of every trial (the depth of the node it made) against the trial number; several
    motions (a list) are drawn together, as in the paper's Figure 11."""
    motions = motion if isinstance(motion, (list, tuple)) else [motion]
    colours = [PALETTE["explored"], PALETTE["pruned"], "#2a9d8f", "#9b5de5", "#f4a261", PALETTE["figure"]]
    top, n_max = 0, 1
    for i, m in enumerate(motions):
        depths = np.asarray(m.stats.get("trial_depths", []))
        if len(depths):
            ax.plot(np.arange(len(depths)), depths, color=colours[i % len(colours)], lw=0.8, label=m.name)
            top, n_max = max(top, int(depths.max())), max(n_max, len(depths) - 1)
    if top == 0:
        ax.text(0.5, 0.5, "no trials recorded", ha="center", va="center", transform=ax.transAxes)
    else:
        ax.set_xlim(0, n_max)
        ax.set_ylim(0, top * 1.05 + 0.5)
    stages = {m.meta["task"]["settings"]["stage"] for m in motions}
    if top and len(stages) == 1:
        stage = stages.pop()
        sec = ax.secondary_yaxis("right", functions=(lambda d: d * stage, lambda s: s / stage))
        sec.set_ylabel("motion time, s")
    if len(motions) > 1:
        _legend(ax, ncol=len(motions))
    ax.set_xlabel("trial")
    ax.set_ylabel("depth of the trial, stages")
    ax.set_title("Progress depth per trial" + (f": {motions[0].name}" if len(motions) == 1 else ""),
                 pad=18 if len(motions) > 1 else 6)


def energy(ax, motion) -> None:
    """Kinetic, potential and total mechanical energy, J, against time."""
    m = motion.measures()
    _stage_lines(ax, motion)
    ke, pe = np.asarray(m.kinetic_energy), np.asarray(m.potential_energy)
    ax.plot(motion.t, ke, color=PALETTE["pruned"], lw=1.1, label="kinetic")
    ax.plot(motion.t, pe, color=PALETTE["explored"], lw=1.1, label="potential")
    ax.plot(motion.t, ke + pe, color=PALETTE["figure"], lw=1.4, label="total")
    ax.set_xlabel("time, s")
    ax.set_ylabel("energy, J")
    ax.set_title("Energy", pad=18)
    _legend(ax, ncol=3)
    ax.set_xlim(motion.t[0], motion.t[-1])


def contact_spans(t: np.ndarray, on: np.ndarray) -> list[tuple[float, float]]:
    """(start, length) of each run of frames in contact, a frame lasting until the next."""
    spans = []
    if len(t) == 0:
        return spans
    dt = float(np.median(np.diff(t))) if len(t) > 1 else 0.0
    edges = np.diff(np.concatenate([[0], on.astype(np.int8), [0]]))
    for a, b in zip(np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)):
        end = t[b] if b < len(t) else t[-1] + dt
        spans.append((float(t[a]), float(end - t[a])))
    return spans


def contacts(ax, motion) -> None:
    """One row per contact point, a bar wherever it is in contact."""
    names = motion.contact_names
    _stage_lines(ax, motion)
    for i, name in enumerate(names):
        spans = contact_spans(motion.t, motion.contact[:, i])
        ax.broken_barh(spans, (i - 0.35, 0.7), color=PALETTE["contact"])
    ax.set_yticks(range(len(names)), names)
    ax.set_ylim(-0.7, len(names) - 0.3)
    ax.invert_yaxis()
    ax.set_xlim(motion.t[0], motion.t[-1])
    ax.set_xlabel("time, s")
    ax.set_title("Contact with the ground")


def plot(motion, what: str, path, *, size: tuple[float, float] | None = None, dpi: int = 120) -> Path:
    """Draw one plot (``what`` in controls, progress, energy, contacts, all) into ``path``
    (.png, .svg or .pdf). ``progress`` also takes a list of motions, drawn together."""
    path = Path(path)
    if isinstance(motion, (list, tuple)):
        if what != "progress" and len(motion) > 1:
            raise InputError(f"only the progress plot draws several motions; '{what}' takes one")
        motion = motion if what == "progress" else motion[0]
    first = motion[0] if isinstance(motion, (list, tuple)) else motion
    ext = path.suffix.lower()
    if ext not in FORMATS:
        raise InputError(f"{path}: a plot is .png, .svg or .pdf, not '{ext or 'no extension'}'")
    kinds = KINDS if what == "all" else (what,)
    for k in kinds:
        if k not in KINDS:
            raise InputError(f"no plot '{what}' (plots: {', '.join(KINDS)}, all)")
    if size is None:
        size = (12.0, 7.5) if what == "all" else (8.0, 3.6 if what != "contacts" else 2.0 + 0.35 * len(first.contact_names))
    Figure = require("matplotlib.figure", purpose="plotting").Figure
    fig = Figure(figsize=size, dpi=dpi, layout="constrained")
    axes = fig.subplots(2, 2).ravel() if what == "all" else [fig.add_subplot()]
    draw = {"controls": controls, "progress": progress, "energy": energy, "contacts": contacts}
    for ax, k in zip(axes, kinds):
        draw[k](ax, motion)
        for s in ("top", "right"):
            if k != "progress" or s == "top":
                ax.spines[s].set_visible(False)
    meta = {".png": {"Software": None}, ".svg": {"Date": None}, ".pdf": {"CreationDate": None}}[ext]
    save_figure(fig, path, format=ext[1:], dpi=dpi, metadata=meta)
    return path
