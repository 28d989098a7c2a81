"""The paper's acrobot experiments (Section 4): cartwheels, flips, forward flips, double and
triple flips, hops, the difficulty ordering of Figure 11, and the replay check of every motion.

Each experiment plans its task on every seed (``ctx.runs``), reads the motions' analyses
(docs/analysis.md) and returns claim rows; docs/reproduction.md says what each row checks. The
floors are stated for the full run (10 seeds, the lengths below); ``--quick`` plans shorter
motions on fewer seeds and scales count floors with the motion length and seed floors with the
number of seeds.
"""

from __future__ import annotations

import math

import numpy as np

from tumble.experiments.registry import Claim, Context, FigureFile, Outcome, Run, Table, experiment
from tumble.resources import save_figure

#: (task, full length s, quick length s) of every acrobot experiment.
LENGTHS = {
    "cartwheel": (20.0, 10.0),
    "flip": (60.0, 20.0),
    "forward-flip": (30.0, 15.0),
    "double-flip": (20.0, 20.0),
    "triple-flip": (20.0, 20.0),
    "hop": (30.0, 15.0),
}


# -- helpers -------------------------------------------------------------------------------

def kp_of(task: str) -> float:
    """The servo gain kp a built-in task sets (its [servo] table)."""
    from tumble import load_task

    return load_task(task).gains[0]


def runs_of(ctx: Context, task: str) -> list[Run]:
    full, quick = LENGTHS[task]
    return ctx.runs(task, ctx.length(full, quick))


def scale(ctx: Context, task: str) -> float:
    """The planned length over the full length (1 for the report, less with --quick)."""
    full, quick = LENGTHS[task]
    return ctx.length(full, quick) / full


def count_floor(ctx: Context, task: str, floor: float) -> int:
    """A count floor of the full run, scaled to the planned length (rounded up)."""
    return math.ceil(floor * scale(ctx, task) - 1e-9)


def seed_floor(ctx: Context, of_ten: int) -> int:
    """"In at least `of_ten` of 10 seeds", for the seeds of this run."""
    return math.ceil(of_ten * len(ctx.seeds) / 10 - 1e-9)


def med(values, fmt: str = "{:.1f}", unit: str = "") -> str:
    """'median M (range A to B)' of a list of numbers."""
    v = np.asarray(list(values), dtype=float)
    if len(v) == 0:
        return "no runs"
    m, a, b = (fmt.format(x) for x in (np.median(v), v.min(), v.max()))
    u = f" {unit}" if unit else ""
    return f"median {m}{u} (range {a} to {b})"


def completed(runs: list[Run]) -> str:
    return f"{sum(r.complete for r in runs)}/{len(runs)} complete"


def length_of(ctx: Context, task: str) -> str:
    return f"{ctx.length(*LENGTHS[task]):g} s"


#: The readings of back and forward a report row can give (docs/analysis.md): the analysis's
#: facing (+x), the motion's net travel, each flight's own travel.
READINGS = ("facing +x", "net travel", "own travel")


def directions(run: Run, reading: str) -> list[str | None]:
    """Each somersault's direction under a reading (None: the flight hardly travels)."""
    a = run.analysis
    som = a["somersaults"]["list"]
    if reading == "facing +x":
        return [x["direction"] for x in som]
    if reading == "own travel":
        return [x["by_travel"] for x in som]
    fast = abs(a["travel"]) >= a["settings"]["min_speed"] * a["duration"]
    face = (1 if a["travel"] > 0 else -1) if fast else 1
    return ["back" if x["rotation"] * face > 0 else "forward" for x in som]


def back_then_forward(run: Run, reading: str) -> int:
    """Somersaults followed at once (within follow_within) by the opposite under a reading."""
    som = run.analysis["somersaults"]["list"]
    d = directions(run, reading)
    window = run.analysis["settings"]["follow_within"]
    return sum(d[i] == "back" and d[i + 1] == "forward" and som[i + 1]["t0"] - som[i]["t1"] <= window
               for i in range(len(som) - 1))


# -- Section 4.1: the cartwheel ------------------------------------------------------------

def stage_tracking(run: Run) -> tuple[float, float]:
    """(median of |error at stage end| / |error at stage start|, share of stages whose error
    shrinks) of the waist servo, over stages whose start error is at least 0.1 rad."""
    m = run.motion
    c = m.coord_names.index("waist")
    starts = [round(s * m.fps) for s in m.meta["stage_starts"]]
    ratios = []
    for k, a in enumerate(starts):
        b = starts[k + 1] if k + 1 < len(starts) else len(m.t) - 1
        target = m.targets[a, 0]
        e0, e1 = abs(target - m.q[a, c]), abs(target - m.q[b, c])
        if e0 >= 0.1:
            ratios.append(e1 / e0)
    r = np.asarray(ratios)
    return (float(np.median(r)), float(np.mean(r < 1.0))) if len(r) else (float("nan"), float("nan"))


def figure9(ctx: Context, run: Run) -> FigureFile:
    from matplotlib.figure import Figure

    m = run.motion
    c = m.coord_names.index("waist")
    end = min(8.0, m.duration)
    k = m.t <= end + 1e-9
    fig = Figure(figsize=(8, 3.2), dpi=120, layout="constrained")
    ax = fig.add_subplot()
    ax.step(m.t[k], m.targets[k, 0], where="post", color="#e4572e", lw=1.3, label="commanded (input)")
    ax.plot(m.t[k], m.q[k, c], color="#1b2a41", lw=1.1, label="actual $\\theta_2$ (waist)")
    ax.set_xlabel("time, s")
    ax.set_ylabel("joint angle, rad")
    ax.set_xlim(0, end)
    ax.legend(loc="upper right", fontsize=8, frameon=False, ncol=2)
    ax.set_title(f"Figure 9: control inputs to the joint angle (cartwheel, seed {run.seed})", fontsize=10)
    path = ctx.figure("figure9-cartwheel-joint")
    save_figure(fig, path)
    return FigureFile(path, "Figure 9: commanded and actual joint angle of a cartwheel",
                      f"The first {end:g} s of the cartwheel of seed {run.seed} (kp 50, kd 5): each 0.2 s stage holds "
                      "one commanded waist angle (a step function); the PD servo pulls the actual angle toward it.")


@experiment("cartwheel", "Section 4.1: the acrobot cartwheel (kp 50, kd 5)")
def cartwheel(ctx: Context) -> Outcome:
    runs = runs_of(ctx, "cartwheel")
    cw = [r.analysis["cartwheel"] for r in runs]
    turns_cw = [c["full_turns"] if c["direction"] == "clockwise" else -c["full_turns"] for c in cw]
    alts = [c["alternations"] for c in cw]
    t_floor, a_floor = count_floor(ctx, "cartwheel", 5), count_floor(ctx, "cartwheel", 10)
    all_complete = all(r.complete for r in runs)
    out = Outcome()
    out.claims.append(Claim(
        "4.1", "The cartwheel functions give \"a clockwise leg-over-arm motion\" (Figure 8)",
        f"{completed(runs)} ({length_of(ctx, 'cartwheel')}); full clockwise turns {med(turns_cw, '{:.0f}')}; "
        f"foot/head alternations {med(alts, '{:.0f}')}",
        all_complete and min(turns_cw) >= t_floor and min(alts) >= a_floor,
        f"every seed complete, >= {t_floor} full clockwise turns and >= {a_floor} alternations of support"))
    both = [c["both_ends_down"] for c in cw]
    out.claims.append(Claim(
        "4.1", "\"Only the end of one link may contact the ground at any instant\"",
        f"time with foot and head both down: {med(both, '{:.3f}', 's')}",
        max(both) == 0.0, "zero on every seed"))
    low = [c["min_middle_clearance"] for c in cw]
    joint_touch = [c["middle_contact"] for c in cw]
    out.claims.append(Claim(
        "4.1", "\"The joint [is] at least 0.2 m above the ground\"",
        f"lowest joint height {med(low, '{:.3f}', 'm')}; joint in contact {max(joint_touch):.3f} s at most",
        min(low) >= 0.2 and max(joint_touch) == 0.0, "the joint's lowest point >= 0.2 m on every seed"))
    track = [stage_tracking(r) for r in runs]
    ratio, share = [t[0] for t in track], [t[1] for t in track]
    out.claims.append(Claim(
        "4.1", "Figure 9: \"the control inputs define a step function, and the actual value of theta_2 is pulled "
               "toward the desired value by the PD-controller\"",
        f"waist error at a stage's end over its start {med(ratio, '{:.2f}')}; stages whose error shrinks "
        f"{med([100 * s for s in share], '{:.0f}', '%')}",
        max(ratio) < 1.0 and min(share) >= 0.75,
        "median ratio < 1 and the error shrinking in >= 75% of stages, every seed"))
    out.figures.append(figure9(ctx, runs[0]))
    return out


# -- Section 4.2: flips --------------------------------------------------------------------

def orientation_plot(ctx: Context, run: Run, name: str, title: str) -> FigureFile:
    from matplotlib.figure import Figure

    m = run.motion
    th = m.q[:, m.coord_names.index("theta")]
    fig = Figure(figsize=(9, 3.2), dpi=120, layout="constrained")
    ax = fig.add_subplot()
    ax.plot(m.t, (th - th[0]) / (2 * np.pi), color="#1b2a41", lw=1.0)
    colours = {"back": "#e4572e", "forward": "#3d7dd8"}
    for s in run.analysis["somersaults"]["list"]:
        ax.axvspan(s["t0"], s["t1"], color=colours[s["direction"]], alpha=0.25, lw=0)
    for d, col in colours.items():
        ax.axvspan(0, 0, color=col, alpha=0.25, label=f"{d} flip")
    ax.set_xlabel("time, s")
    ax.set_ylabel("leg rotation, turns (ccw +)")
    ax.set_xlim(m.t[0], m.t[-1])
    face = "+x" if run.analysis["facing"] > 0 else "-x"
    ax.legend(loc="best", fontsize=8, frameon=False)
    ax.set_title(f"{title} (seed {run.seed}, facing {face})", fontsize=10)
    path = ctx.figure(name)
    save_figure(fig, path)
    return FigureFile(path, title, "The root link's unwrapped angle in turns; shaded: somersaults (flights that land on "
                      "the foot after at least half a turn), back flips red, forward flips blue.")


def figure10(ctx: Context, runs: list[Run]) -> FigureFile | None:
    """A film strip of the first back flip followed at once by a forward flip (the paper's
    Figure 10), drawn by tumble.render when it is available."""
    try:
        from tumble.motion import Motion
        from tumble.render import film_strip
    except ImportError:
        return None
    for r in runs:
        pairs = r.analysis["somersaults"]["back_then_forward"]
        if not pairs:
            continue
        s = r.analysis["somersaults"]["list"]
        i, j = pairs[0]
        t0, t1 = max(0.0, s[i]["t0"] - 0.3), s[j]["t1"] + 0.3
        m = r.motion
        k = (m.t >= t0) & (m.t <= t1)
        part = Motion(m.meta, m.t[k], m.q[k], m.qd[k], m.targets[k], m.contact[k])
        path = ctx.figure("figure10-back-then-forward-flip")
        try:
            film_strip(part, path, every=0.05, group=8,
                       title=f"flip, seed {r.seed}: a back flip ({s[i]['t0']:.2f} s) then a forward flip ({s[j]['t0']:.2f} s)")
        except Exception:  # noqa: BLE001 - a picture is not worth losing the report
            return None
        return FigureFile(path, "Figure 10: a back flip followed immediately by a forward flip",
                          f"Seed {r.seed}, {t0:.2f} to {t1:.2f} s: a pose every 0.05 s, eight to a panel, read left to "
                          "right and top to bottom.")
    return None


@experiment("flip", "Section 4.2: flips (kp 200, kd 20)")
def flip(ctx: Context) -> Outcome:
    runs = runs_of(ctx, "flip")
    som = [r.analysis["somersaults"] for r in runs]
    counts = [s["count"] for s in som]
    n_floor = count_floor(ctx, "flip", 8)
    out = Outcome()
    out.claims.append(Claim(
        "4.2", "\"The flips naturally occur\"; \"the flipping motions can be sustained indefinitely\"",
        f"{completed(runs)} ({length_of(ctx, 'flip')}); somersaults per seed {med(counts, '{:.0f}')}; "
        f"back {sum(s['back'] for s in som)}, forward {sum(s['forward'] for s in som)} in all",
        all(r.complete for r in runs) and min(counts) >= n_floor,
        f"every seed complete with >= {n_floor} somersaults"))
    big = [f for r in runs for f in r.analysis["flights"] if abs(f["rotation"]) >= 0.5 and f["landing"] is not None]
    on_foot = [f["landing"] == ["foot"] for f in big]
    low_head = [next(c for c in r.analysis["contacts"] if c["name"] == "head")["min_clearance"] for r in runs]
    out.claims.append(Claim(
        "4.2", "\"Successful landing\": the centre-of-mass term drives the foot under the centre of mass",
        f"{sum(on_foot)}/{len(big)} flights of half a turn or more land on the foot alone; lowest head "
        f"{med(low_head, '{:.2f}', 'm')}",
        bool(big) and all(on_foot) and all(r.complete for r in runs),
        "every such flight lands on the foot and the motion goes on"))
    have = [len(s["back_then_forward"]) > 0 for s in som]
    k_floor = seed_floor(ctx, 8)
    other = {g: sum(back_then_forward(r, g) > 0 for r in runs) for g in READINGS[1:]}
    out.claims.append(Claim(
        "4.2", "Figure 10: \"a back-flip followed immediately by a forward-flip\"",
        f"in {sum(have)}/{len(runs)} seeds (pairs per seed {med([len(s['back_then_forward']) for s in som], '{:.0f}')}); "
        f"reading back and forward by the net travel: {other['net travel']}/{len(runs)}, by each flight's own "
        f"travel: {other['own travel']}/{len(runs)}",
        sum(have) >= k_floor,
        f">= {k_floor} seeds where the somersault after a back flip, within 3 s, is a forward flip (facing +x)"))
    out.figures.append(orientation_plot(ctx, runs[0], "flip-rotation", "Flips: rotation against time"))
    f10 = figure10(ctx, runs)
    if f10 is not None:
        out.figures.append(f10)
    return out


@experiment("forward-flip", "Section 4.2: forward flips only")
def forward_flip(ctx: Context) -> Outcome:
    runs = runs_of(ctx, "forward-flip")
    som = [r.analysis["somersaults"] for r in runs]
    counts = [s["count"] for s in som]
    back = sum(s["back"] for s in som)
    n_floor = count_floor(ctx, "forward-flip", 3)
    net = [r for r in runs if "back" in directions(r, "net travel")]
    own = sum(d == "back" for r in runs for d in directions(r, "own travel"))
    unclear = sum(d is None for r in runs for d in directions(r, "own travel"))
    out = Outcome()
    out.claims.append(Claim(
        "4.2", "\"A motion with only forward flips\": the flip task plus \"whenever the foot is above 0.5 m, the "
               "angular momentum l must be positive\" (the formula prunes l > 0)",
        f"{completed(runs)} ({length_of(ctx, 'forward-flip')}); somersaults per seed {med(counts, '{:.0f}')}; "
        f"{back} back flips facing +x; reading back and forward by the net travel, "
        f"back flips in {len(net)}/{len(runs)} seeds; by each flight's own travel, {own} of {sum(counts)} back "
        f"({unclear} hardly travel)",
        all(r.complete for r in runs) and back == 0 and min(counts) >= n_floor,
        f"every seed complete, every somersault forward (facing +x: clockwise), >= {n_floor} per seed",
        "" if not net else "Facing the net travel instead, " + ", ".join(
            f"seed {r.seed} (net travel {r.analysis['travel']:+.1f} m)" for r in net) + " would count back flips."))
    out.figures.append(orientation_plot(ctx, runs[0], "forward-flip-rotation", "Forward flips: rotation against time"))
    return out


def rotation_histogram(ctx: Context, groups: dict[str, list[Run]]) -> FigureFile:
    from matplotlib.figure import Figure

    fig = Figure(figsize=(8, 3.2), dpi=120, layout="constrained")
    ax = fig.add_subplot()
    bins = np.arange(0.5, 4.51, 0.1)
    data = [[abs(f["rotation"]) for r in rs for f in r.analysis["flights"] if abs(f["rotation"]) >= 0.5] for rs in groups.values()]
    ax.hist(data, bins=bins, stacked=False, label=list(groups), color=["#3d7dd8", "#2a9d8f", "#e4572e"][: len(data)])
    for x in (1.75, 2.75):
        ax.axvline(x, color="#888888", lw=0.8, ls="--")
    ax.set_xlabel("|rotation| of a flight, turns")
    ax.set_ylabel("flights (all seeds)")
    ax.legend(fontsize=8, frameon=False)
    ax.set_title("Higher-order flips: rotation per flight as kp rises", fontsize=10)
    path = ctx.figure("higher-order-flips")
    save_figure(fig, path)
    kps = ", ".join(f"{t} (kp {kp_of(t):g})" for t in groups)
    return FigureFile(path, f"Rotation per flight: {kps}",
                      "Flights of at least half a turn, every seed; dashed: the 1.75 and 2.75 turn floors.")


@experiment("higher-order-flips", "Section 4.2: double and triple flips by raising kp")
def higher_order(ctx: Context) -> Outcome:
    double, triple = runs_of(ctx, "double-flip"), runs_of(ctx, "triple-flip")
    out = Outcome()
    for task, runs, turns, of_ten in (("double-flip", double, 1.75, 8), ("triple-flip", triple, 2.75, 1)):
        kp = f"{kp_of(task):g}"
        most = [r.analysis["max_flight_rotation"] for r in runs]
        have = sum(m >= turns for m in most)
        need = seed_floor(ctx, of_ten) if of_ten > 1 else 1
        out.claims.append(Claim(
            "4.2", f"\"Higher-order flips (double, triple, etc.) are achievable by simply increasing the kp\": "
                   f"{task}, kp {kp}, kd 20",
            f"{completed(runs)} ({length_of(ctx, task)}); the most turns in one flight {med(most, '{:.2f}')}; "
            f">= {turns} turns in {have}/{len(runs)} seeds",
            have >= need, f"a flight of >= {turns} turns in >= {need} seeds"))
    out.figures.append(rotation_histogram(ctx, {"flip": runs_of(ctx, "flip"), "double-flip": double, "triple-flip": triple}))
    return out


# -- Section 4.3: the hop ------------------------------------------------------------------

@experiment("hop", "Section 4.3: the acrobot hop (kp 200, kd 20)")
def hop(ctx: Context) -> Outcome:
    runs = runs_of(ctx, "hop")
    hops = [r.analysis["hops"] for r in runs]
    counts = [h["count"] for h in hops]
    progress = [h["progress"] for h in hops]
    n_floor, d_floor = count_floor(ctx, "hop", 15), 5.0 * scale(ctx, "hop")
    out = Outcome()
    out.claims.append(Claim(
        "4.3", "\"The hopping motion can be indefinitely sustained\"",
        f"{completed(runs)} ({length_of(ctx, 'hop')}); hops (flights between foot-only stances) {med(counts, '{:.0f}')}",
        all(r.complete for r in runs) and min(counts) >= n_floor, f"every seed complete with >= {n_floor} hops"))
    out.claims.append(Claim(
        "4.3", "The pruning \"permits only small backward velocities when the foot is in the air\": the hop travels forward",
        f"forward progress of the foot {med(progress, '{:.1f}', 'm')}",
        min(progress) >= d_floor, f">= {d_floor:g} m on every seed"))
    net = [abs(r.analysis["rotation"]) for r in runs]
    most = [r.analysis["max_flight_rotation"] for r in runs]
    waist = [max(abs(j["min"]), abs(j["max"])) for r in runs for j in r.analysis["joints"] if j["name"] == "waist"]
    out.claims.append(Claim(
        "6", "\"The first successful hop control strategy for the acrobot that does not require over-rotation of one "
             "of the links\"",
        f"|net rotation| {med(net, '{:.2f}', 'turns')}; the most any flight turns {med(most, '{:.2f}', 'turns')}; "
        f"|waist| at most {max(waist):.2f} rad",
        max(net) < 0.5 and max(most) <= 0.25, "net rotation under half a turn and no flight over a quarter turn, every seed"))
    out.figures.append(orientation_plot(ctx, runs[0], "hop-rotation", "Hops: rotation against time"))
    return out


# -- Figure 11 and the difficulty ordering -------------------------------------------------

def figure11(ctx: Context, groups: dict[str, Run]) -> FigureFile:
    from matplotlib.figure import Figure

    fig = Figure(figsize=(11, 3.2), dpi=120, layout="constrained")
    axes = fig.subplots(1, len(groups))
    for ax, (task, r) in zip(np.atleast_1d(axes), groups.items()):
        d = np.asarray(r.stats["trial_depths"], dtype=float) * r.motion.meta["task"]["settings"]["stage"]
        ax.plot(np.arange(1, len(d) + 1), d, color="#3d7dd8", lw=0.5)
        ax.set_title(f"{task} (seed {r.seed}): {len(d):,} trials", fontsize=9)
        ax.set_xlabel("trial")
        ax.set_ylabel("depth of the trial, s of motion")
        ax.set_xlim(0, len(d))
        ax.set_ylim(0, r.seconds * 1.03)
    fig.suptitle("Figure 11: progress depth per trial for different locomotion modes", fontsize=10)
    path = ctx.figure("figure11-depth-per-trial")
    save_figure(fig, path)
    return FigureFile(path, "Figure 11: depth of each trial against trial number",
                      "The depth (time into the motion) of the node each trial made; a steep rise is an easy motion "
                      "to plan, a fall is back-tracking.")


#: The common length of the difficulty comparison (the cartwheel's), full and quick.
EQUAL_LENGTH = (20.0, 10.0)
DIFFICULTY_TASKS = ["flip", "forward-flip", "double-flip", "triple-flip", "cartwheel", "hop"]
#: The difficulty medians are over this many times the run's seeds.
DIFFICULTY_SEED_FACTOR = 3


def difficulty_table(ctx: Context, title: str, groups: dict[str, list[Run]]) -> Table:
    rows = []
    for task, runs in groups.items():
        tps = [r.per_second("trials") for r in runs]
        rows.append([
            task, f"{runs[0].seconds:g} s", str(len(runs[0].motion.meta["task"]["prune"])),
            f"{sum(r.complete for r in runs)}/{len(runs)}", f"{np.median(tps):,.0f}", f"{min(tps):,.0f} to {max(tps):,.0f}",
            f"{np.median([r.per_second('wall_seconds') for r in runs]):.3f}",
            f"{np.median([r.per_second('steps') for r in runs]):,.0f}",
        ])
    return Table(title, ["task", "length", "prune clauses", "complete", "trials / s", "trials / s, range", "wall s / s",
                         "simulated steps / s"], rows,
                 "Trials, wall time and simulation steps divided by the seconds of motion planned; the median over seeds. "
                 "Wall time depends on the machine (and on what else runs on it); trials and steps do not.")


@experiment("difficulty", "Figure 11: how hard each motion is to plan")
def difficulty(ctx: Context) -> Outcome:
    length = ctx.length(*EQUAL_LENGTH)
    # the hop's trials spread widely from seed to seed (about 10,000 to 55,000 at 20 s), so the
    # medians are compared over three times the run's seeds
    seeds = ctx.more_seeds(DIFFICULTY_SEED_FACTOR)
    equal = {t: ctx.runs(t, length, seeds=seeds) for t in DIFFICULTY_TASKS}
    own = {t: runs_of(ctx, t) for t in DIFFICULTY_TASKS}
    med_of = {t: {k: float(np.median([r.per_second(k) for r in rs])) for k in ("trials", "steps", "wall_seconds")}
              for t, rs in equal.items()}
    out = Outcome()
    out.tables.append(difficulty_table(ctx, f"Difficulty: every task planned for {length:g} s, per planned second, "
                                            f"median over {len(seeds)} seeds ({seeds[0]}-{seeds[-1]})", equal))
    out.tables.append(difficulty_table(ctx, "Difficulty at each experiment's own length", own))
    paper = ["flip", "cartwheel", "hop"]
    by = {k: sorted(paper, key=lambda t: med_of[t][k]) for k in ("trials", "steps", "wall_seconds")}
    nums = ", ".join(f"{t} {med_of[t]['trials']:,.0f}" for t in paper)
    steps = ", ".join(f"{t} {med_of[t]['steps']:,.0f}" for t in paper)
    note = ""
    if by["trials"] != paper:
        note = f"Our order by trials differs from the paper's: {' < '.join(by['trials'])} ({nums})."
    if by["steps"] != by["trials"]:
        note += (f" By simulated steps per planned second the order is {' < '.join(by['steps'])} ({steps}): "
                 "a pruned trial stops at the step that breaks a clause, and the hop's trials are pruned early.")
    out.claims.append(Claim(
        "4.3", "\"Flip motions are the easiest to generate, followed by the cartwheel in difficulty, and then the hop\"",
        f"median trials per planned second at {length:g} s over {len(seeds)} seeds: {nums}; "
        f"our order: {' < '.join(by['trials'])}; "
        f"by simulated steps: {' < '.join(by['steps'])}; by wall time: {' < '.join(by['wall_seconds'])}",
        by["trials"] == paper, "median trials per planned second (what Figure 11 counts): flip < cartwheel < hop",
        note.strip()))
    ff, fl = med_of["forward-flip"]["trials"], med_of["flip"]["trials"]
    out.claims.append(Claim(
        "4.3", "\"An increase in the number of pruning constraints has the effect of slowing down the search\"",
        f"median trials per planned second at {length:g} s over {len(seeds)} seeds: flip (2 clauses) {fl:,.0f}, "
        f"forward-flip (the same 2 "
        f"plus 1) {ff:,.0f}; hop (4 clauses) {med_of['hop']['trials']:,.0f}",
        ff > fl, "forward-flip, the flip task plus one clause, needs more trials per planned second than flip",
        "" if ff > fl else "Adding the forward-flip clause to the flip task does not slow the search down here "
                           f"({ff:,.0f} against {fl:,.0f} trials per planned second); the hop, with the most clauses, "
                           "is the slowest."))
    out.figures.append(figure11(ctx, {t: equal[t][0] for t in paper}))
    return out


# -- every motion: replay ------------------------------------------------------------------

@experiment("replay", "Every motion replays bit for bit and violates no prune clause")
def replay(ctx: Context) -> Outcome:
    runs = ctx.all_runs()
    same = [r for r in runs if r.replay["identical"]]
    clean = [r for r in runs if r.replay["violation"] is None]
    bad = [f"{r.task} seed {r.seed}: clause '{r.replay['violation'][1]}' holds at {r.replay['violation'][0]:.3f} s"
           for r in runs if r.replay["violation"] is not None]
    bad += [f"{r.task} seed {r.seed}: replay differs ({r.replay['mismatch']}, fault {r.replay['fault']})" for r in runs if not r.replay["identical"]]
    out = Outcome()
    out.claims.append(Claim(
        "-", "Every planned motion replays bit for bit from its inputs and violates no prune clause at any step "
             "(tumble's own guarantee: the motion is the search's path)",
        f"{len(same)}/{len(runs)} bit-identical; {len(clean)}/{len(runs)} free of prune violations",
        len(same) == len(runs) and len(clean) == len(runs), "every motion of every experiment",
        "; ".join(bad[:6]) + (f"; and {len(bad) - 6} more" if len(bad) > 6 else "")))
    return out
