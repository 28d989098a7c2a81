"""Motion analysis: contact timelines, flights, somersaults (direction and turns), cartwheels
and hops, computed in the Rust core (``tumble._core.analyze``). docs/analysis.md defines every
quantity.

A motion is analysed on its full-rate replay (every 1 ms simulation step, re-simulated from the
motion's inputs), so no short contact or flight falls between two frames; when the replay
cannot reproduce the stored frames (or the motion has no inputs), on the stored frames.

>>> import tumble
>>> a = tumble.analyze(tumble.plan("flip", seconds=4, seed=1).motion)
>>> a["source"], a["samples"]
('replay', 4001)
"""

from __future__ import annotations

import json
from typing import Any, Sequence

import numpy as np

from tumble import _core
from tumble.errors import InputError
from tumble.motion import Motion, frame_rows

#: The analysis settings and their defaults (docs/analysis.md).
DEFAULTS: dict[str, Any] = {
    "min_flight": 0.02,
    "somersault_turns": 0.5,
    "facing": "+x",
    "min_speed": 0.1,
    "follow_within": 3.0,
    "hop_point": None,
    "ends": None,
}


def samples(motion: Motion, full_rate: bool = True) -> tuple[dict[str, np.ndarray], str]:
    """The samples to analyse: ``({"t", "q", "qd", "contact"}, source)`` where source is
    ``"replay"`` (every simulation step) or ``"frames"`` (the motion's stored frames)."""
    frames = {"t": motion.t, "q": motion.q, "qd": motion.qd, "contact": motion.contact}
    if not full_rate or not motion.inputs:
        return frames, "frames"
    r = _core.replay(motion.task, json.dumps(motion.inputs))
    every = motion.meta.get("frames", {}).get("every")
    if r["fault"] is not None or every is None:
        return frames, "frames"
    rows = frame_rows(len(r["t"]) - 1, every)
    if len(rows) != len(motion.t) or not np.array_equal(r["q"][rows], motion.q):
        return frames, "frames"
    return {"t": r["t"], "q": r["q"], "qd": r["qd"], "contact": r["contact"]}, "replay"


def analyze_samples(
    task: _core.Task,
    t: Sequence[float] | np.ndarray,
    q: np.ndarray,
    qd: np.ndarray,
    contact: np.ndarray,
    **settings: Any,
) -> dict:
    """Analyse samples of ``task``'s figure on its terrain: ``t`` (rows,), ``q`` and ``qd``
    (rows, nq), ``contact`` (rows, contact points) flags. ``settings`` override
    :data:`DEFAULTS`. Returns the core's analysis as a dict (see :func:`analyze`)."""
    unknown = set(settings) - set(DEFAULTS)
    if unknown:
        raise InputError(f"unknown analysis settings: {', '.join(sorted(unknown))} (known: {', '.join(DEFAULTS)})")
    given = {k: v for k, v in settings.items() if v is not None}
    if given.get("facing", "+x") not in ("+x", "-x", "travel"):
        raise InputError(f"analysis setting facing must be '+x', '-x' or 'travel', got {given['facing']!r}")
    if "ends" in given:
        given["ends"] = list(given["ends"])
    raw = _core.analyze(
        task,
        np.ascontiguousarray(t, dtype=np.float64),
        np.ascontiguousarray(q, dtype=np.float64),
        np.ascontiguousarray(qd, dtype=np.float64),
        np.ascontiguousarray(contact, dtype=bool),
        json.dumps(given),
    )
    a = json.loads(raw)
    a["somersaults"]["by_turns"] = {int(k): v for k, v in a["somersaults"]["by_turns"].items()}
    return a


def analyze(motion: Motion, *, full_rate: bool = True, **settings: Any) -> dict:
    """Analyse a motion (docs/analysis.md defines every quantity).

    Returns a dict with, among others: ``duration``, ``samples``, ``source`` ("replay" or
    "frames"), ``travel`` (centre of mass, x, m) and ``distance`` (the same), ``rotation``
    and ``rotation_turns`` (root link, turns, counter-clockwise positive), ``facing`` (+1 or
    -1), ``contacts`` (per point: intervals, time, share, min_clearance), ``contact_share``,
    ``flights`` (t0, t1, rotation, travel, takeoff, landing), ``bounces``, ``stances``,
    ``somersaults`` (count, back, forward, by_turns, max_rotation, back_then_forward, list),
    ``cartwheel`` (alternations, full_turns, direction, both_ends_down, middle_contact,
    min_middle_clearance), ``hops`` (count, distance, progress, max_rotation, list) and
    ``joints`` (angle ranges).

    Args:
        motion: the motion.
        full_rate: analyse the full-rate replay (default) rather than the stored frames.
        settings: ``min_flight`` (s), ``somersault_turns`` (turns), ``facing`` ("+x", "-x" or
            "travel"), ``min_speed`` (m/s), ``follow_within`` (s), ``hop_point`` (a contact
            point name), ``ends`` (two names).
    """
    data, source = samples(motion, full_rate)
    a = analyze_samples(motion.task, data["t"], data["q"], data["qd"], data["contact"], **settings)
    com_x = motion.point("com")[:, 0]
    a.update(
        name=motion.name,
        status=motion.status,
        stages=len(motion.inputs),
        source=source,
        distance=a["travel"],
        path_length=float(np.sum(np.abs(np.diff(com_x)))) if len(com_x) > 1 else 0.0,
        rotation_turns=a["rotation"],
        contact_share={c["name"]: c["share"] for c in a["contacts"]},
    )
    return a


#: Kept for callers of the first version: the same as :func:`analyze`.
summary = analyze

_TURN_NAMES = {1: "single", 2: "double", 3: "triple", 4: "quadruple"}


def turn_name(turns: int) -> str:
    return _TURN_NAMES.get(turns, f"{turns}-turn")


def describe(a: dict, somersault_lines: int = 12) -> str:
    """A few lines of text for people: what :func:`analyze` found."""
    rate = f"{1 / a['dt']:.0f} Hz" if a["dt"] > 0 else "one sample"
    source = "full-rate replay" if a["source"] == "replay" else "stored frames"
    face = "+x" if a["facing"] > 0 else "-x"
    why = {"setting": "as set", "travel": "the way it travels", "default": "no travel to go by"}[a["facing_from"]]
    lines = [
        f"{a['name']} ({a['status']}): {a['duration']:.2f} s, {a['stages']} stages, analysed at {rate} ({source})",
        f"  travel (centre of mass, x): {a['travel']:+.2f} m; facing {face} ({why}); "
        f"rotation (root link) {a['rotation']:+.2f} turns",
    ]
    parts = []
    for c in a["contacts"]:
        parts.append(f"{c['name']} {100 * c['share']:.0f}% ({len(c['intervals'])} intervals, lowest {c['min_clearance']:+.3f} m)")
    lines.append("  time in contact: " + "; ".join(parts))
    lines.append(
        f"  flights: {len(a['flights'])} (and {a['bounces']} bounce{'' if a['bounces'] == 1 else 's'} under "
        f"{a['settings']['min_flight']:g} s); "
        f"largest rotation in a flight {a['max_flight_rotation']:.2f} turns"
    )
    s = a["somersaults"]
    kinds = ", ".join(f"{n} {turn_name(k)}" for k, n in sorted(s["by_turns"].items()))
    lines.append(
        f"  somersaults: {s['count']} ({s['forward']} forward, {s['back']} back{'; ' + kinds if kinds else ''}); "
        f"a back flip followed at once by a forward flip: {len(s['back_then_forward'])} times"
    )
    for x in s["list"][:somersault_lines]:
        lines.append(
            f"    {x['t0']:7.2f}-{x['t1']:6.2f} s  {x['direction']:<7} {turn_name(x['turns']):<7} "
            f"{x['rotation']:+.2f} turns, travel {x['travel']:+.2f} m"
        )
    if len(s["list"]) > somersault_lines:
        lines.append(f"    ... {len(s['list']) - somersault_lines} more")
    c = a["cartwheel"]
    if c is not None and c["alternations"] > 0:
        mid = ", ".join(c["middle"]) or "no middle point"
        low = f", lowest {c['min_middle_clearance']:.2f} m" if c["min_middle_clearance"] is not None else ""
        lines.append(
            f"  cartwheel ({c['ends'][0]}/{c['ends'][1]}): {c['alternations']} alternations, {c['full_turns']} full "
            f"turns {c['direction']}, both ends down {c['both_ends_down']:.3f} s, {mid} in contact "
            f"{c['middle_contact']:.3f} s{low}"
        )
    h = a["hops"]
    if h is not None:
        lines.append(
            f"  hops ({h['point']}): {h['count']}, {h['distance']:+.2f} m in the air, progress {h['progress']:+.2f} m, "
            f"largest rotation in a hop {h['max_rotation']:.2f} turns"
        )
    return "\n".join(lines)


__all__ = ["analyze", "analyze_samples", "summary", "describe", "samples", "DEFAULTS"]
