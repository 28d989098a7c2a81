"""The main job (`make demo`, `tumble demo`): plan a back-flip motion and write it."""

from __future__ import annotations

from pathlib import Path


def run(out: Path) -> int:
    import tumble

    out.mkdir(parents=True, exist_ok=True)
    task = tumble.load_task("flip")
    print(f"planning 10 s of '{task.name}': {task.description}")
    p = tumble.plan(task, seconds=10, seed=1, progress=True)
    path = p.motion.save(out / "flip.json")
    print(p.summary())
    s = tumble.analyze(p.motion)
    print(f"the acrobot travelled {s['distance']:+.2f} m and turned {s['rotation_turns']:+.2f} times")
    v = tumble.replay(p.motion)
    print("replay: " + ("bit-identical, no prune clause violated" if v["identical"] and v["violation"] is None else f"FAILED {v}"))
    print(f"wrote {path}")
    return 0 if p.complete else 3
