"""Stage throughput of the MuJoCo engine, against a bare ``mujoco.rollout`` of the same stages,
and of the native engine on the imported model (issue 14; docs/mujoco.md).

    python benches/bench_mujoco.py [--trials N] [--repeat R] [--model hopper.xml]

One task (the model's reference pose held, inputs drawn over each joint's range, a fall prune)
is planned for a fixed trial budget on each engine, R times; the bare rollout rolls the same
number of stages of the same length from the start state with random controls, one
``mujoco.rollout`` call each (what the engine calls, without the core's checks, the state
copies and the Python call around it). Medians of R runs; stages per second and MuJoCo steps
per second.
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np

import tumble
from tumble.mjcf.engine import MujocoEngine

TASK = """
name = "bench-{stem}"
figure = "mjcf:gymnasium:envs/mujoco/assets/{model}"
terrain = "flat"
duration = 2.0
score = "com.z + depth"
[servo]
kp = 300.0
kd = 30.0
[search]
stage = 0.1
[inputs]
{inputs}
[prune]
fell = "com.z < 0.3"
"""


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials", type=int, default=2000)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--model", default="hopper.xml")
    a = ap.parse_args()
    import mujoco
    from mujoco import rollout

    from tumble.mjcf import import_mjcf, resolve

    fig = import_mjcf(resolve(f"mjcf:gymnasium:envs/mujoco/assets/{a.model}"))
    import tomllib

    joints = [j for j in tomllib.loads(fig)["joint"]]
    m0 = mujoco.MjModel.from_xml_path(str(resolve(f"mjcf:gymnasium:envs/mujoco/assets/{a.model}")))
    inputs = []
    for j in joints:
        jid = mujoco.mj_name2id(m0, mujoco.mjtObj.mjOBJ_JOINT, j["name"])
        lo, hi = (float(v) for v in m0.jnt_range[jid]) if m0.jnt_limited[jid] else (-1.0, 1.0)
        inputs.append(f"{j['name']} = [{lo!r}, {hi!r}]")
    with tempfile.TemporaryDirectory() as d:
        f = Path(d) / "bench.toml"
        f.write_text(TASK.format(stem=Path(a.model).stem, model=a.model, inputs="\n".join(inputs)))
        rows = []
        for engine in ("mujoco", "native"):
            task = tumble.load_task(f, engine=engine)
            rates, steps_rates = [], []
            for r in range(a.repeat):
                p = tumble.plan(task, seed=r + 1, trials=a.trials)
                s = p.stats
                rates.append(s["trials"] / s["wall_seconds"])
                steps_rates.append(s["steps"] / s["wall_seconds"])
            rows.append((f"{engine} engine (plan)", statistics.median(rates), statistics.median(steps_rates), task.dt))
        task = tumble.load_task(f, engine="mujoco")
        eng = MujocoEngine(task)
        n = round(task.stage / task.dt)
        state, _ = eng.start(eng.model.qpos0, np.zeros(eng.model.nv))
        rng = np.random.default_rng(0)
        ctrls = [rng.uniform(-0.5, 0.5, (1, n, eng.model.nu)) for _ in range(a.trials)]
        d = mujoco.MjData(eng.model)
        rates = []
        for _ in range(a.repeat):
            t0 = time.perf_counter()
            for c in ctrls:
                rollout.rollout(eng.model, d, state[None, :], c, nstep=n)
            rates.append(a.trials / (time.perf_counter() - t0))
        bare = statistics.median(rates)
        rows.insert(1, ("bare mujoco.rollout", bare, bare * n, task.dt))
    print(f"{a.model}: {a.trials} stages of {task.stage} s, median of {a.repeat}, MuJoCo {mujoco.__version__}")
    print(f"{'':24} {'stages/s':>10} {'steps/s':>12} {'dt, s':>7}")
    for name, st, sp, dt in rows:
        print(f"{name:24} {st:10,.0f} {sp:12,.0f} {dt:7.3f}")
    mj, bare_r, native = rows[0][1], rows[1][1], rows[2][1]
    print(f"the MuJoCo engine runs {mj / bare_r:.0%} of bare rollout's stages per second; "
          f"the native engine {native / mj:.0f} times the MuJoCo engine's")


if __name__ == "__main__":
    main()
