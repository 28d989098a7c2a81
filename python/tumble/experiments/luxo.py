"""The paper's Luxo experiment (Section 5): five jump primitives strung together by the same
search to cross rugged terrain, planning four jumps ahead, pruning falls; branch and bound;
generated courses. The rows come from :func:`tumble.luxo.experiment`; docs/luxo.md says what
each checks and why.
"""

from __future__ import annotations

import numpy as np

from tumble.experiments.registry import Claim, Context, FigureFile, Outcome, Table, experiment


def _pct(x: float) -> str:
    return f"{100 * x:.0f}%"


def strip(ctx: Context, task: str, seed: int) -> FigureFile | None:
    """Figure 2's picture of the gaps course: the leg every 0.1 s over the terrain."""
    import tumble

    try:
        from tumble import render
    except ImportError:
        return None
    p = tumble.plan(task, seed=seed)
    path = ctx.figure(f"figure2-{task}")
    render.strobe([p.motion], path, links=["leg"], whole="stages")
    return FigureFile(path, f"Figure 2: Luxo across the {task.removeprefix('luxo-')} course (seed {seed})",
                      "The leg every 0.1 s, the whole lamp at the start and the end (dark) and where each jump "
                      "begins; the terrain as drawn.")


@experiment("luxo", "Section 5: Luxo's jumps across rugged terrain (branch and bound, generated courses)")
def luxo_terrain(ctx: Context) -> Outcome:
    from tumble import luxo

    seeds = ctx.seeds[:5]
    rows = luxo.experiment(ctx.quick, seeds, pmap=ctx.map)
    out = Outcome()

    prims = rows["primitives"]
    d = [r["distance"] for r in prims]
    out.claims.append(Claim(
        "5", "\"A total of 5 different types of jumps\", each \"a sequential series of three states\" of 0.13 s "
             "holding the control inputs constant",
        f"{len(prims)} primitives of 3 x 0.13 s, {sum(r['clean'] for r in prims)}/{len(prims)} landing on the base "
        f"from a standing start; distances {d[0]:.2f} m to {d[-1]:.2f} m",
        len(prims) == 5 and all(r["clean"] for r in prims) and d == sorted(d),
        "5 primitives, each landing cleanly, distances increasing from a short hop to a long leap"))

    courses = rows["courses"]
    n = len(seeds)
    crossed = sum(c["crossed"] for c in courses)
    out.claims.append(Claim(
        "5", "The search \"produce[s] an ordered sequence of these 5 types of jumps which can successfully "
             "negotiate the terrain\" (built-in courses)",
        f"{crossed}/{n * len(courses)} plans crossed ({', '.join(c['course'] for c in courses)}; seeds "
        f"{seeds[0]}-{seeds[-1]}); no fall on any replay" if all(c["replay_ok"] for c in courses) else
        f"{crossed}/{n * len(courses)} crossed; a replay failed",
        crossed == n * len(courses) and all(c["replay_ok"] for c in courses),
        "every course crossed on every seed, every motion replayed bit for bit with no prune clause holding"))

    shares = [c["fall_share"] for c in courses]
    out.claims.append(Claim(
        "5", "\"The falls are sufficient to prune away 50 to 66% of the search tree\"",
        "share of trials pruned by falls, median over the seeds: "
        + ", ".join(f"{c['course']} {_pct(c['fall_share'])}" for c in courses),
        all(0.5 <= s <= 0.66 for s in shares), "each course's median share within 50-66%"))

    secs = [c["search_seconds"] for c in courses]
    ratio = np.median([c["sim_ratio"] for c in courses])
    out.notes.append(
        f"Planning time. The paper's motions \"took between 4.5 and 9.5 minutes to plan on a 90 MHz Pentium PC, where "
        f"the simulation itself requires 0.41 real seconds for every simulated second\". Here the search takes "
        f"{min(secs) * 1000:.0f} to {max(secs) * 1000:.0f} ms per course (median over the seeds) and the simulation "
        f"{ratio * 1000:.2f} ms per simulated second, on this machine; the two are not comparable across machines "
        "and no claim is checked.")

    gen = rows["generated"]
    ok = [g for g in gen if g["crossed"]]
    failed = [g for g in gen if not g["crossed"]]
    need = int(0.9 * len(gen) + 1e-9)  # 18 of 20
    note = "; ".join(f"{g['course']}: {g['status']}, crossed with depth_max 6: {g['remedy']}" for g in failed)
    out.claims.append(Claim(
        "5", "\"It is possible that no solutions will be found for certain instances of terrain\"; remedies include "
             "\"a larger planning window\" (generated courses)",
        f"{len(ok)}/{len(gen)} generated courses crossed (seed 1)" + (f"; {note}" if note else ""),
        len(ok) >= need and all(g["remedy"] for g in failed),
        f">= {need} of {len(gen)} crossed, and each failure crossed with the longer window"))

    bb = rows["branch_and_bound"][0]
    out.claims.append(Claim(
        "5", "Branch and bound: \"branches which could not possibly obtain the current maximum distance, even with "
             "future maximum-size jumps can then be pruned\"",
        f"trials {bb['trials_with']} with it, {bb['trials_without']} without ({_pct(bb['saved'])} saved) over "
        f"{bb['plans']} plans; {bb['nodes_set_aside']} nodes set aside; crossed {bb['crossed_with']}/{bb['plans']} with "
        f"it, {bb['crossed_without']}/{bb['plans']} without, none lost" if not bb["lost"] else
        f"trials {bb['trials_with']} with it, {bb['trials_without']} without; crossings lost: {bb['lost']}",
        bb["trials_with"] < bb["trials_without"] and not bb["lost"] and bb["bound_exceeded"] == 0,
        "fewer trials with it, no crossing lost, and no stage ever beating the bound"))
    out.notes.append(
        f"Branch and bound keeps the plan: {bb['identical']} of {bb['plans']} plans are the same stage for stage with "
        f"and without it, and {bb['same_until_goal']} agree but for the last window (the goal ends a plan at the first "
        "stage that reaches it, and which stage is first depends on the order that window was searched in and on the "
        "branches the bound set aside: the bound is on the distance, not on the goal). The "
        f"longest stage any search without it kept was {bb['largest_gain']:.2f} m; the bound allows 1 m.")
    from collections import Counter

    took = Counter(rows["gap_takeoff"].values())
    seeds_g = sorted(rows["gap_takeoff"])
    out.notes.append(
        f"Anticipation: over the `gap` pit (seeds {seeds_g[0]}-{seeds_g[-1]}) the jump running at take-off was "
        + ", ".join(f"the {k} {v} time{'s' if v > 1 else ''}" for k, v in took.most_common())
        + " (the stage running at the base's last touch before it passed the far lip). From a standing start only the "
          "leap clears the pit; in motion the planned jump is launched from the landing before it.")
    f5 = rows["figure5"][0]
    out.notes.append(
        "Figure 5's commitment rule (`commit = \"first\"`: commit as soon as one path is five jumps deep) on the "
        f"same {f5['plans']} plans: {f5['crossed_with']} crossed, {f5['trials_with']} trials "
        f"({f5['trials_without']} without the bound, {_pct(f5['saved'])} saved), median {f5['stages']:.0f} jumps per "
        f"crossing against {bb['stages']:.0f} for the whole-window search. The first path found is committed "
        "to, so branch and bound has little to cut, and a lamp blocked by a riser can hop in place: docs/luxo.md.")

    out.tables.append(Table(
        "Luxo's jump primitives, from a standing start on level ground",
        ["primitive", "crouch (hip, neck)", "extend", "tuck", "distance", "height", "air"],
        [[r["primitive"], *(f"{a:.2f}, {b:.2f}" for a, b in r["phases"]), f"{r['distance']:.2f} m",
          f"{r['height']:.2f} m", f"{r['air']:.2f} s"] for r in prims]))
    out.tables.append(Table(
        "Luxo's built-in courses",
        ["course", "crossed", "pruned by falls (range)", "trials", "jumps", "search", "plan"],
        [[c["course"], f"{c['crossed']}/{n}",
          f"{_pct(c['fall_share'])} ({_pct(c['fall_share_range'][0])}-{_pct(c['fall_share_range'][1])})",
          f"{c['trials']:.0f}", f"{c['stages']:.0f}", f"{c['search_seconds'] * 1000:.0f} ms",
          f"{c['seconds'] * 1000:.0f} ms"] for c in courses],
        "medians over the seeds; trials pruned by falls = fall, tilted and pit clauses"))
    out.tables.append(Table(
        "Generated rugged courses (`tumble terrain --seed N`), planned on seed 1",
        ["course", "crossed", "status", "trials", "pruned by falls", "depth_max 6"],
        [[g["course"], "yes" if g["crossed"] else "no", g["status"], str(g["trials"]), _pct(g["fall_share"]),
          "" if g["remedy"] is None else ("crossed" if g["remedy"] else "not crossed")] for g in gen]))
    fig = strip(ctx, "luxo-gaps", seeds[0])
    if fig is not None:
        out.figures.append(fig)
    return out
