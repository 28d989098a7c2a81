"""A controller learned from plans: the paper's future work ("using the successful solutions as
training data for producing a true closed-loop controller").

:func:`learn` plans a task for many seeds, gathers (state at a stage's start, the input the plan
committed there) pairs, and fits a small feed-forward network in numpy: two tanh layers, Adam,
and a softmax head per input joint over `bins` equal bins of its range (cross-entropy; the policy
takes the most likely bin's centre), or one over the primitives of a discrete task. The planner's
choices are many (any input that survives is as good to the search): a squared-error fit
averages them into inputs no plan chose, the most likely bin is one plans did choose. ``bins=0``
gives the squared-error regression instead. ``dagger`` rounds then run the fitted policy closed loop, label the states
it reaches with the input a replan from each would commit, and fit again (DAgger, Ross, Gordon
and Bagnell 2011: learn from the states the controller itself meets, labelled by the expert,
here the planner), which a policy fitted to planned paths alone never sees. A :class:`Policy` then runs
closed loop with no search: ``tumble track TASK --policy policy.npz``.

The features are the state without what the task does not care about: the root's horizontal
position is left out (a hop is the same hop a metre further on) and the root's angle enters as
its sine and cosine (a somersault later is the same pose).

>>> import tumble
>>> from tumble.learn import learn
>>> pol = learn("hop", seeds=[1, 2], seconds=2, epochs=5)
>>> pol.meta["fit"]["plans"]
2
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from tumble import _core
from tumble.errors import InputError
from tumble.resources import PathLike, write_atomic
from tumble.task import load_task

FORMAT = "tumble-policy"
VERSION = 1


def features(task: _core.Task, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
    """The policy's view of states (rows of q, qd): for a free root, q without x and with the
    root angle as (sin, cos), then qd; for a pinned root, the joint angles as they are."""
    q = np.atleast_2d(np.asarray(q, dtype=np.float64))
    qd = np.atleast_2d(np.asarray(qd, dtype=np.float64))
    if task.figure.pinned is None:
        # coordinates x, y, theta_root, joints...
        th = q[:, 2:3]
        return np.hstack([q[:, 1:2], np.sin(th), np.cos(th), q[:, 3:], qd])
    return np.hstack([q, qd])


class Policy:
    """A feed-forward policy: ``features -> tanh -> tanh -> input``."""

    def __init__(self, weights: dict[str, np.ndarray], meta: dict) -> None:
        self.w = weights
        self.meta = meta

    @property
    def discrete(self) -> bool:
        return self.meta["kind"] == "discrete"

    @property
    def heads(self) -> tuple[int, int]:
        """(heads, classes) of a classifying policy: one head over the primitives, or a head of
        `bins` classes per input joint; (0, 0) for a regression."""
        kind = self.meta["kind"]
        if kind == "discrete":
            return 1, int(self.w["W3"].shape[1])
        if kind == "binned":
            b = int(self.meta["bins"])
            return int(self.w["W3"].shape[1]) // b, b
        return 0, 0

    def raw(self, x: np.ndarray) -> np.ndarray:
        w = self.w
        z = (x - w["mean"]) / w["std"]
        h = np.tanh(z @ w["W1"] + w["b1"])
        h = np.tanh(h @ w["W2"] + w["b2"])
        return h @ w["W3"] + w["b3"]

    def classes(self, x: np.ndarray) -> np.ndarray:
        """The most likely class of each head for rows of features: (rows, heads)."""
        k, b = self.heads
        return np.argmax(self.raw(x).reshape(len(x), k, b), axis=2)

    def act(self, task: _core.Task, q: np.ndarray, qd: np.ndarray) -> Any:
        """The input for one state: a list of targets, or a primitive's index."""
        x = features(task, q, qd)
        kind = self.meta["kind"]
        if kind == "discrete":
            return int(self.classes(x)[0, 0])
        lo, hi = self.w["lo"], self.w["hi"]
        if kind == "binned":
            u = self.classes(x)[0] / (self.meta["bins"] - 1) * 2.0 - 1.0
        else:
            u = np.clip(self.raw(x)[0], -1.0, 1.0)
        return (lo + (u + 1.0) * 0.5 * (hi - lo)).tolist()

    def controller(self, task: _core.Task):
        """A callable ``(k, t, q, qd) -> input`` for :func:`tumble.track`."""
        if task.input_joints != self.meta["input_joints"] or task.primitives != self.meta["primitives"]:
            raise InputError(f"this policy was learned for task '{self.meta['task']}' (inputs {self.meta['input_joints'] or self.meta['primitives']}), "
                             f"not for '{task.name}'")

        def policy(k: int, t: float, q: np.ndarray, qd: np.ndarray) -> Any:
            return self.act(task, q, qd)

        policy.__name__ = "policy"
        return policy

    def save(self, path: PathLike) -> Path:
        import io

        buf = io.BytesIO()
        np.savez(buf, metadata=np.array(json.dumps({"format": FORMAT, "version": VERSION, **self.meta})), **self.w)
        p = Path(path)
        write_atomic(p, buf.getvalue())
        return p

    @classmethod
    def load(cls, path: PathLike) -> "Policy":
        p = Path(path)
        try:
            z = np.load(p, allow_pickle=False)
            meta = json.loads(str(z["metadata"]))
            weights = {k: z[k] for k in z.files if k != "metadata"}
        except FileNotFoundError:
            raise InputError(f"{p}: no such policy file") from None
        except Exception as e:  # noqa: BLE001 - numpy and zipfile raise many kinds
            raise InputError(f"{p}: not a tumble policy file ({type(e).__name__})") from None
        if not isinstance(meta, dict) or meta.get("format") != FORMAT:
            raise InputError(f"{p}: not a tumble policy file")
        if meta.get("version") != VERSION:
            raise InputError(f"{p}: policy format version {meta.get('version')!r} is not supported (reads {VERSION})")
        missing = [k for k in ("W1", "b1", "W2", "b2", "W3", "b3", "mean", "std") if k not in weights]
        if missing:
            raise InputError(f"{p}: policy file without {', '.join(missing)}")
        meta = {k: v for k, v in meta.items() if k not in ("format", "version")}
        return cls(weights, meta)


def _pairs(task: _core.Task, motion) -> tuple[np.ndarray, np.ndarray]:
    """(features, inputs) at every stage start of a motion."""
    states = motion.meta.get("stage_states") or []
    n = min(len(states), len(motion.inputs))
    if n == 0:
        return np.zeros((0, 0)), np.zeros((0,))
    q = np.array([states[k]["q"] for k in range(n)], dtype=np.float64)
    qd = np.array([states[k]["qd"] for k in range(n)], dtype=np.float64)
    x = features(task, q, qd)
    ins = motion.inputs[:n]
    if "primitive" in ins[0]:
        y = np.array([i["primitive"] for i in ins], dtype=np.int64)
    else:
        y = np.array([i["targets"] for i in ins], dtype=np.float64)
    return x, y


def _dagger_labels(tk: _core.Task, pol: "Policy", seeds: list[int], secs: float, push: float, rnd: int,
                   workers: int | None) -> tuple[np.ndarray, Any, float]:
    """The states the policy reaches closed loop (stage starts) and the replanner's input at
    each, where the replan finds a path at least a few stages long; and the median time the
    policy lasted."""
    from concurrent.futures import ThreadPoolExecutor

    from tumble.motion import state_from_dict
    from tumble.planning import default_workers
    from tumble.track import track

    horizon = (tk.depth_max + 1) * tk.stage
    total = tk.stages_for(secs)
    xs, ys, lasted = [], [], []
    for s in seeds:
        r = track(tk, seconds=secs, seed=1_000_003 * (rnd + 1) + s, push=push, policy=pol, open_loop=False)
        lasted.append(r.closed_loop["seconds"])
        states = r.motion.meta["stage_states"]

        def label(k: int):
            st = state_from_dict(states[k])
            rp = _core.replan(tk, st, k, horizon, seed=7919 * s + k)
            return rp["inputs"][0] if len(rp["inputs"]) >= min(5, total - k) else None

        with ThreadPoolExecutor(max_workers=workers or default_workers()) as ex:
            labels = list(ex.map(label, range(len(states))))
        q = np.array([st["q"] for st in states], dtype=np.float64)
        qd = np.array([st["qd"] for st in states], dtype=np.float64)
        keep = [k for k, lab in enumerate(labels) if lab is not None]
        if not keep:
            continue
        xs.append(features(tk, q[keep], qd[keep]))
        ins = [labels[k] for k in keep]
        ys.append(np.array([i["primitive"] for i in ins]) if "primitive" in ins[0] else np.array([i["targets"] for i in ins]))
    if not xs:
        return np.zeros((0, 0)), np.zeros(0), float(np.median(lasted))
    return np.vstack(xs), np.concatenate(ys) if ys[0].ndim == 1 else np.vstack(ys), float(np.median(lasted))


def _fit(x: np.ndarray, y: np.ndarray, classes: int, n_out: int, hidden: int, epochs: int, seed: int,
         test: np.ndarray) -> tuple[dict, float, float]:
    """Adam on minibatches; returns the weights and the train and held-out errors. With
    `classes` > 0, `y` is (rows, heads) class indices and each head of `classes` outputs is a
    softmax (cross-entropy; the error is the share of heads misclassified); with 0, `y` is the
    targets scaled to [-1, 1] (squared error)."""
    rng = np.random.default_rng(seed)
    mean = x.mean(axis=0)
    std = x.std(axis=0) + 1e-6
    d = x.shape[1]
    w = {
        "W1": rng.normal(0, 1 / math.sqrt(d), (d, hidden)), "b1": np.zeros(hidden),
        "W2": rng.normal(0, 1 / math.sqrt(hidden), (hidden, hidden)), "b2": np.zeros(hidden),
        "W3": rng.normal(0, 1 / math.sqrt(hidden), (hidden, n_out)) * 0.1, "b3": np.zeros(n_out),
    }
    m = {k: np.zeros_like(v) for k, v in w.items()}
    v = {k: np.zeros_like(a) for k, a in w.items()}
    train = ~test
    xt, yt = (x[train] - mean) / std, y[train]
    lr, b1, b2, step = 3e-3, 0.9, 0.999, 0
    batch = min(256, max(1, len(xt)))
    for _ in range(epochs):
        order = rng.permutation(len(xt))
        for s in range(0, len(xt), batch):
            idx = order[s:s + batch]
            z = xt[idx]
            h1 = np.tanh(z @ w["W1"] + w["b1"])
            h2 = np.tanh(h1 @ w["W2"] + w["b2"])
            out = h2 @ w["W3"] + w["b3"]
            if classes:
                o = out.reshape(len(idx), -1, classes)
                p = np.exp(o - o.max(axis=2, keepdims=True))
                p /= p.sum(axis=2, keepdims=True)
                rows, heads = np.meshgrid(np.arange(len(idx)), np.arange(o.shape[1]), indexing="ij")
                p[rows, heads, yt[idx]] -= 1.0
                g = p.reshape(len(idx), -1) / len(idx)
            else:
                g = 2.0 * (out - yt[idx]) / len(idx)
            grads = {"W3": h2.T @ g, "b3": g.sum(0)}
            g2 = (g @ w["W3"].T) * (1 - h2 ** 2)
            grads["W2"], grads["b2"] = h1.T @ g2, g2.sum(0)
            g1 = (g2 @ w["W2"].T) * (1 - h1 ** 2)
            grads["W1"], grads["b1"] = z.T @ g1, g1.sum(0)
            step += 1
            for k in w:
                m[k] = b1 * m[k] + (1 - b1) * grads[k]
                v[k] = b2 * v[k] + (1 - b2) * grads[k] ** 2
                w[k] -= lr * (m[k] / (1 - b1 ** step)) / (np.sqrt(v[k] / (1 - b2 ** step)) + 1e-8)
    w["mean"], w["std"] = mean, std

    def error(mask: np.ndarray) -> float:
        if not mask.any():
            return float("nan")
        out = Policy(w, {"kind": "continuous"}).raw(x[mask])
        if classes:
            guess = np.argmax(out.reshape(int(mask.sum()), -1, classes), axis=2)
            return float(np.mean(guess != y[mask]))
        return float(np.mean((np.clip(out, -1, 1) - y[mask]) ** 2))

    return w, error(train), error(test)


def learn(
    task: _core.Task | PathLike,
    *,
    seeds: Sequence[int] = tuple(range(1, 201)),
    seconds: float | None = None,
    hidden: int = 64,
    epochs: int = 300,
    workers: int | None = None,
    dagger: int = 0,
    dagger_runs: int = 10,
    push: float = 5.0,
    bins: int = 11,
    ray: str | None = None,
) -> Policy:
    """Plan `task` for every seed and fit a policy to the (state, committed input) pairs of the
    complete plans; then, `dagger` times, run the policy closed loop (on the first
    `dagger_runs` seeds, under pushes of `push` N s), label every state it reached at a stage
    start with the input a replan from there commits, add those pairs and fit again (DAgger:
    Ross, Gordon and Bagnell 2011). Deterministic for its arguments. The plans go on `workers`
    threads, or with `ray` as Ray tasks on that cluster (the DAgger rounds run here)."""
    from tumble.planning import plan_many

    tk = load_task(task)
    seeds = list(seeds)
    if not seeds:
        raise InputError("learn needs at least one seed")
    secs = tk.duration if seconds is None else float(seconds)
    plans = plan_many(seeds, task=tk, seconds=secs, workers=workers, ray=ray)
    xs, ys, groups = [], [], []
    used = 0
    for i, p in enumerate(plans):
        if p.status != "complete":
            continue
        used += 1
        x, y = _pairs(tk, p.motion)
        xs.append(x)
        ys.append(y)
        groups += [i] * len(x)
    if not xs or sum(len(x) for x in xs) == 0:
        raise InputError(f"task '{tk.name}': no complete plan among {len(seeds)} seeds to learn from")
    x = np.vstack(xs)
    discrete = bool(tk.primitives)
    if discrete:
        kind, classes, n_out = "discrete", len(tk.primitives), len(tk.primitives)
        lo = hi = np.zeros(0)
    else:
        space = json.loads(tk.control_space)["continuous"]
        lo, hi = np.asarray(space["lo"], dtype=np.float64), np.asarray(space["hi"], dtype=np.float64)
        kind, classes = ("binned", bins) if bins else ("continuous", 0)
        n_out = len(lo) * (bins or 1)

    def scaled(rows: list) -> np.ndarray:
        """The labels: primitive indices, bin indices per joint, or targets scaled to [-1, 1]."""
        if discrete:
            return np.concatenate(rows).astype(np.int64).reshape(-1, 1)
        u = (2.0 * (np.vstack(rows) - lo) / np.where(hi > lo, hi - lo, 1.0)) - 1.0
        if bins:
            return np.clip(np.round((u + 1.0) * 0.5 * (bins - 1)), 0, bins - 1).astype(np.int64)
        return u

    y = scaled(ys)

    def fit(x: np.ndarray, y: np.ndarray, groups: list[int]) -> tuple[dict, float, float]:
        g = np.asarray(groups)
        # one plan in ten is held out (every plan's stages together)
        test = (g % 10) == 9 if len(set(groups)) >= 10 else np.zeros(len(g), dtype=bool)
        w, tr, te = _fit(x, y, classes, n_out, hidden, epochs, seed=seeds[0], test=test)
        w["lo"], w["hi"] = lo, hi
        return w, tr, te

    w, train_err, test_err = fit(x, y, groups)
    rounds = []
    for rnd in range(dagger):
        # DAgger: where the policy itself goes, the replanner says what it should have done
        pol = Policy(w, {"kind": kind, "bins": bins, "input_joints": list(tk.input_joints),
                         "primitives": list(tk.primitives), "task": tk.name})
        run_seeds = seeds[: max(1, min(len(seeds), dagger_runs))]
        dx, dy, reach = _dagger_labels(tk, pol, run_seeds, secs, push, rnd, workers)
        if len(dx):
            xs.append(dx)
            ys.append(dy)
            groups += [len(seeds) + rnd] * len(dx)
            x = np.vstack(xs)
            y = scaled(ys)
            w, train_err, test_err = fit(x, y, groups)
        rounds.append({"states": int(len(dx)), "policy_seconds_median": reach})
    meta = {
        "task": tk.name,
        "kind": kind,
        "bins": bins if kind == "binned" else None,
        "input_joints": list(tk.input_joints),
        "primitives": list(tk.primitives),
        "features": "free root: y, sin(theta), cos(theta), joint angles, all rates" if tk.figure.pinned is None else "q, qd",
        "fit": {
            "plans": used, "seeds": len(seeds), "pairs": int(len(x)), "dagger": rounds, "hidden": hidden,
            "epochs": epochs, "train_error": train_err, "test_error": test_err,
            "error_is": "mean squared error of the targets scaled to [-1, 1]" if kind == "continuous"
                        else "misclassified share" + (f" of the {bins} bins of each joint" if kind == "binned" else ""),
        },
    }
    return Policy(w, meta)


__all__ = ["Policy", "learn", "features"]
