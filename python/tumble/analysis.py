"""Motion analysis: contact timelines, flights, somersaults (direction and turns), cartwheels,
hops, gymnastics judged (back tuck, back handspring, kip-up, flips) and limits reached, computed
in the Rust core (``tumble._core.analyze``). docs/analysis.md defines every quantity.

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
    "back_turns": 0.9,
    "upright_tolerance": 0.35,
    "still_speed": 0.2,
    "stand_time": 1.0,
    "lying_tolerance": 0.5,
    "min_flips": 3,
    "planned_duration": None,
}


def samples(motion: Motion, full_rate: bool = True) -> tuple[dict[str, np.ndarray], str]:
    """The samples to analyse: ``({"t", "q", "qd", "contact", "targets"}, source)`` where source
    is ``"replay"`` (every simulation step) or ``"frames"`` (the motion's stored frames)."""
    frames = {"t": motion.t, "q": motion.q, "qd": motion.qd, "contact": motion.contact, "targets": motion.targets}
    if not full_rate or not motion.inputs:
        return frames, "frames"
    from tumble.engines import engine_for

    r = _core.replay(motion.task, json.dumps(motion.inputs), engine=engine_for(motion.task))
    every = motion.meta.get("frames", {}).get("every")
    if r["fault"] is not None or every is None:
        return frames, "frames"
    rows = frame_rows(len(r["t"]) - 1, every)
    if len(rows) != len(motion.t) or not np.array_equal(r["q"][rows], motion.q):
        return frames, "frames"
    return {"t": r["t"], "q": r["q"], "qd": r["qd"], "contact": r["contact"], "targets": r["targets"]}, "replay"


def analyze_samples(
    task: _core.Task,
    t: Sequence[float] | np.ndarray,
    q: np.ndarray,
    qd: np.ndarray,
    contact: np.ndarray,
    targets: np.ndarray | None = None,
    **settings: Any,
) -> dict:
    """Analyse samples of ``task``'s figure on its terrain: ``t`` (rows,), ``q`` and ``qd``
    (rows, nq), ``contact`` (rows, contact points) flags and, for the servo torques in
    ``limits``, ``targets`` (rows, joints): the servo targets in force from each row to the next
    (None: torques not reported). ``settings`` override :data:`DEFAULTS`. Returns the core's
    analysis as a dict (see :func:`analyze`)."""
    unknown = set(settings) - set(DEFAULTS)
    if unknown:
        raise InputError(f"unknown analysis settings: {', '.join(sorted(unknown))} (known: {', '.join(DEFAULTS)})")
    given = {k: v for k, v in settings.items() if v is not None}
    if given.get("facing", "+x") not in ("+x", "-x", "travel"):
        raise InputError(f"analysis setting facing must be '+x', '-x' or 'travel', got {given['facing']!r}")
    if "ends" in given:
        given["ends"] = list(given["ends"])
    if targets is not None:
        targets = np.ascontiguousarray(np.asarray(targets, dtype=np.float64).reshape(len(t), -1))
    raw = _core.analyze(
        task,
        np.ascontiguousarray(t, dtype=np.float64),
        np.ascontiguousarray(q, dtype=np.float64),
        np.ascontiguousarray(qd, dtype=np.float64),
        np.ascontiguousarray(contact, dtype=bool),
        json.dumps(given),
        targets,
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
    ``joints`` (angle ranges), ``gymnastics`` (for figures with heel, toe and hand: ``standing``,
    ``back_tuck``, ``back_handspring``, ``kip_up`` and ``flips``, each with ``success``, the
    numbers that decided it and a ``reason`` when it fails; else None) and ``limits``
    (``angles``: per joint with limits ``max_excess`` and ``time_beyond``; ``torques``: per
    joint with a torque limit ``max_torque``, ``max_demand`` before clamping and
    ``time_saturated``; ``reached``: the joints that reached either).

    Args:
        motion: the motion.
        full_rate: analyse the full-rate replay (default) rather than the stored frames.
        settings: ``min_flight`` (s), ``somersault_turns`` (turns), ``facing`` ("+x", "-x" or
            "travel"), ``min_speed`` (m/s), ``follow_within`` (s), ``hop_point`` (a contact
            point name), ``ends`` (two names), ``back_turns`` (turns), ``upright_tolerance``
            (rad), ``still_speed`` (m/s), ``stand_time`` (s), ``lying_tolerance`` (rad),
            ``min_flips``, ``planned_duration`` (s; default the seconds the motion was planned
            for, from its file).
    """
    data, source = samples(motion, full_rate)
    if settings.get("planned_duration") is None:
        settings["planned_duration"] = (motion.meta.get("plan") or {}).get("seconds")
    a = analyze_samples(motion.task, data["t"], data["q"], data["qd"], data["contact"], data["targets"], **settings)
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
        geoms=geom_contact(motion.task.figure.source, a["contacts"], a["duration"]),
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
        f"rotation ({a['body']}) {a['rotation']:+.2f} turns",
    ]
    parts = []
    geoms = a.get("geoms")
    if geoms:  # a MuJoCo model's points are its geoms' ends: say it by geom
        for g, share in geoms.items():
            parts.append(f"{g} {100 * share:.0f}%")
    else:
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
    if h is not None and a.get("models") is None:  # a model's hopping is judged below
        lines.append(
            f"  hops ({h['point']}): {h['count']}, {h['distance']:+.2f} m in the air, progress {h['progress']:+.2f} m, "
            f"largest rotation in a hop {h['max_rotation']:.2f} turns"
        )
    if a.get("gymnastics") is not None:
        lines.extend(describe_gymnastics(a["gymnastics"]))
    if a.get("models") is not None:
        lines.extend(describe_models(a["models"]))
    lines.append(describe_limits(a["limits"]))
    return "\n".join(lines)


def _verdict(j: dict, detail: str) -> str:
    return f"yes ({detail})" if j["success"] else f"no: {j['reason']}"


def describe_gymnastics(g: dict) -> list[str]:
    """Lines for people: the gymnastics judgments (docs/analysis.md)."""
    st, bt, hs, k, f = g["standing"], g["back_tuck"], g["back_handspring"], g["kip_up"], g["flips"]
    turns = "no" if bt["back_turns"] is None else f"{bt['back_turns']:.2f}"
    planned = "" if f["planned_duration"] is None else f" of {f['planned_duration']:.2f} s planned"
    details = [
        ("standing at the end", st, f"for {st['duration']:.2f} s"),
        ("back tuck", bt, f"{turns} backward turns in its flight, then standing {bt['standing']:.2f} s"),
        ("back handspring", hs, f"{', '.join(hs['sequence'])}, {hs['back_turns']:.2f} backward turns, {hs['hands_time']:.2f} s on the hands"),
        ("kip-up", k, f"risen at {k['rise']:.2f} s, then standing {k['standing']:.2f} s" if k["rise"] is not None else ""),
        ("flips", f, f"{f['landed']} back somersaults landed on the feet in {f['duration']:.2f} s{planned}"),
    ]
    return ["  gymnastics:"] + [f"    {name}: {_verdict(j, d)}" for name, j, d in details]


def describe_models(m: dict) -> list[str]:
    """Lines for people: a MuJoCo model's judgments (docs/mujoco.md)."""
    b, h = m["backflip"], m["hopping"]
    return [f"  MuJoCo model (feet: {', '.join(m['feet']) or 'none'}):",
            f"    backflip: {'yes' if b['done'] else 'no'} ({b['why']})",
            f"    hopping: {'yes' if h['done'] else 'no'} ({h['why']})"]


def geom_contact(figure_source: str, contacts: list[dict], duration: float) -> dict[str, float] | None:
    """Share of the time each geom of an imported figure touches the floor (any of its points)."""
    import tomllib

    geoms = tomllib.loads(figure_source).get("mjcf", {}).get("geoms")
    if not geoms or duration <= 0:
        return None
    by_name = {c["name"]: c for c in contacts}
    out = {}
    for g, pts in geoms.items():
        spans = sorted(tuple(iv) for p in pts if p in by_name for iv in by_name[p]["intervals"])
        total, end = 0.0, -float("inf")
        for t0, t1 in spans:
            if t1 > end:
                total += t1 - max(t0, end)
                end = t1
        out[g] = total / duration
    return out


def describe_limits(lim: dict) -> str:
    """One line for people: the joint limits and torque limits reached."""
    parts = []
    for x in lim["angles"]:
        if x["first"] is not None:
            parts.append(f"{x['joint']} beyond its {x['side']} limit by up to {x['max_excess']:.3f} rad for {x['time_beyond']:.3f} s")
    for x in lim["torques"] or []:
        if x["first"] is not None:
            parts.append(
                f"{x['joint']} servo saturated {x['time_saturated']:.3f} s (limit {x['limit']:g} N m, asked up to {x['max_demand']:.0f})"
            )
    if lim["torques"] is None:
        checked = f"{len(lim['angles'])} joint limits checked; no servo targets, so torques unknown"
    else:
        checked = f"{len(lim['angles'])} joint limits and {len(lim['torques'])} torque limits checked"
    return f"  limits reached: {'; '.join(parts) if parts else 'none'} ({checked})"


__all__ = ["analyze", "analyze_samples", "summary", "describe", "describe_gymnastics", "describe_limits", "samples", "DEFAULTS"]
