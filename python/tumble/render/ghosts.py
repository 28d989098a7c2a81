"""The search behind a motion, made drawable: the branches a traced plan explored and pruned,
each re-simulated into a short trajectory (a "ghost") for the player.

A trace (``Motion.meta["trace"]``, written by ``tumble plan --trace``) records every trial: the
node it expanded (id and depth), the input it drew and its outcome (survived as a new node, or
pruned by a clause). A node's state is the replay of its path's inputs from the start, so a
trial's stage is re-simulated by ``_core.replay(task, path + [input])``: its last stage is the
branch, and a pruned branch ends at the step where its clause fired (the replay's
``violation``).

What is kept is bounded: for every depth (stage window) at most ``per_stage`` trials, chosen
first among the siblings of the motion itself (trials from the very node the motion passes
through, so they start where the figure is), then from other nodes at that depth, in each group
half pruned and half explored where there are enough; every branch is sampled every
``sample`` seconds (and at its end), positions rounded to 1 mm.
"""

from __future__ import annotations

import json
import os
import re
from collections import defaultdict
from concurrent.futures import ThreadPoolExecutor

import numpy as np

from tumble import _core
from tumble.render.scene import Skeleton


def _path_inputs(node: int, parent_of: dict, input_of: dict) -> list:
    path = []
    while node != 0:
        path.append(input_of[node])
        node = parent_of[node]
    path.reverse()
    return path


def final_path(trials: list[dict], inputs: list[dict]) -> list[int]:
    """Node ids along the motion: the start (0), then the child made by each of its inputs."""
    children = defaultdict(list)
    for tr in trials:
        if tr["outcome"]["kind"] == "survived":
            children[tr["parent"]].append((tr["input"], tr["outcome"]["child"]))
    path = [0]
    for inp in inputs:
        nxt = [c for i, c in children[path[-1]] if i == inp]
        if not nxt:
            break
        path.append(nxt[0])
    return path


def _pick(cands: list[dict], n: int) -> list[dict]:
    """Up to n trials, half pruned and half explored when both are plentiful, in trial order."""
    pruned = [c for c in cands if c["outcome"]["kind"] == "pruned"]
    explored = [c for c in cands if c["outcome"]["kind"] == "survived"]
    k_p = min(len(pruned), max(n - len(explored), n // 2))
    k_e = min(len(explored), n - k_p)
    return sorted(_spread(pruned, k_p) + _spread(explored, k_e), key=lambda c: c["trial"])


def _spread(items: list, k: int) -> list:
    """k items spread evenly over the list (so late and early trials both show)."""
    if k >= len(items):
        return list(items)
    if k <= 0:
        return []
    idx = np.unique(np.round(np.linspace(0, len(items) - 1, k)).astype(int))
    return [items[i] for i in idx]


def _describe(inp: dict, task) -> str:
    if "primitive" in inp:
        names = task.primitives
        k = inp["primitive"]
        return f"primitive {names[k] if k < len(names) else k}"
    return ", ".join(f"{j} \u2192 {v:+.2f} rad" for j, v in zip(task.input_joints, inp["targets"]))


def ghost_branches(motion, *, per_stage: int = 12, sample: float = 0.02, skeleton: Skeleton | None = None) -> dict | None:
    """Ghost data for the player, or None when the motion carries no trace.

    Returns ``{"per_stage", "sample", "windows": [{depth, t0, t1, trials, pruned, shown}],
    "branches": [{trial, depth, t0, t1, kind ("explored" | "pruned"), clause, expr, sibling,
    input, u, marks, score, nodes}]}``: ``input`` in words, ``u`` the targets (None for a
    primitive), ``marks`` the nodes a pruned branch's clause names, ``nodes`` the (samples,
    nodes, 2) positions flattened per sample, m.
    """
    trace = motion.meta.get("trace")
    if not trace or not trace.get("trials"):
        return None
    task = motion.task
    sk = skeleton or Skeleton.from_figure(motion.figure)
    trials = trace["trials"]
    parent_of: dict[int, int] = {}
    input_of: dict[int, dict] = {}
    for tr in trials:
        if tr["outcome"]["kind"] == "survived":
            parent_of[tr["outcome"]["child"]] = tr["parent"]
            input_of[tr["outcome"]["child"]] = tr["input"]
    on_path = final_path(trials, motion.inputs)
    by_depth: dict[int, list[dict]] = defaultdict(list)
    for tr in trials:
        by_depth[tr["parent_depth"]].append(tr)
    starts = list(motion.meta.get("stage_starts", []))
    end_t = float(motion.t[-1]) if len(motion.t) else 0.0
    prune = list(task.prune)
    every = max(1, int(round(sample / task.dt)))
    windows, jobs = [], []
    for depth in sorted(by_depth):
        cands = by_depth[depth]
        chosen_child = on_path[depth + 1] if depth + 1 < len(on_path) else None
        cands = [c for c in cands if c["outcome"].get("child") != chosen_child or chosen_child is None]
        here = on_path[depth] if depth < len(on_path) else None
        siblings = [c for c in cands if c["parent"] == here]
        others = [c for c in cands if c["parent"] != here]
        picked = _pick(siblings, per_stage)
        picked += _pick(others, per_stage - len(picked))
        t0 = starts[depth] if depth < len(starts) else None
        t1 = starts[depth + 1] if depth + 1 < len(starts) else (end_t if t0 is not None else None)
        win = {"depth": depth, "t0": t0, "t1": t1, "trials": len(by_depth[depth]),
               "pruned": sum(c["outcome"]["kind"] == "pruned" for c in by_depth[depth]), "shown": 0}
        windows.append(win)
        jobs += [(win, c, c["parent"] == here) for c in picked]

    def simulate(job):
        _, c, _ = job
        return _branch(task, sk, c, _path_inputs(c["parent"], parent_of, input_of), every, prune)

    # Each replay releases the GIL: run them on every core, keep the order.
    with ThreadPoolExecutor(max_workers=min(8, os.cpu_count() or 1)) as pool:
        results = list(pool.map(simulate, jobs))
    branches = []
    for (win, _, sibling), b in zip(jobs, results):
        if b is None:
            continue
        b["sibling"] = sibling
        if win["t0"] is None:
            win["t0"] = b["t0"]
            win["t1"] = b["t0"] + task.stage
        branches.append(b)
        win["shown"] += 1
    return {"per_stage": per_stage, "sample": every * task.dt, "windows": windows, "branches": branches}


def _branch(task, sk: Skeleton, trial: dict, path: list, every: int, prune: list) -> dict | None:
    r = _core.replay(task, json.dumps(path + [trial["input"]]))
    if not r["stage_starts"]:
        return None
    start = r["stage_starts"][-1]
    end = len(r["t"]) - 1
    kind = "explored"
    clause = expr = None
    if trial["outcome"]["kind"] == "pruned":
        kind = "pruned"
        name, expr = prune[trial["outcome"]["clause"]]
        clause = name
        if r["violation"] is not None and r["violation"][0] >= start:
            end = int(r["violation"][0])
    elif trial["outcome"]["kind"] != "survived":
        kind = "failed"
    if r["fault"] is not None:
        end = min(end, max(start, int(r["fault"][0]) - 1))
    # The nodes a clause names (``head.y < 0.4`` names head): where the player marks the fall.
    marks = [k for k, n in enumerate(sk.names) if n and expr and re.search(rf"\b{re.escape(n)}\.", expr)]
    rows = list(range(start, end + 1, every))
    if rows[-1] != end:
        rows.append(end)
    nodes = np.round(sk.nodes_at(r["q"][rows]), 3)
    if not np.all(np.isfinite(nodes)):
        return None
    return {
        "trial": trial["trial"],
        "depth": trial["parent_depth"],
        "t0": float(r["t"][start]),
        "t1": float(r["t"][end]),
        "kind": kind,
        "clause": clause,
        "expr": expr,
        "input": _describe(trial["input"], task),
        "u": trial["input"].get("targets"),
        "marks": marks,
        "score": trial["outcome"].get("score"),
        "nodes": nodes.reshape(len(rows), -1).tolist(),
    }
