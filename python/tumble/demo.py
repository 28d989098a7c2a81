"""The main job (`make demo`, `tumble demo`): plan a back-flip motion, write it, and draw it: the
HTML player (with the search's ghost branches), a GIF and a film strip like the paper's Figure 1."""

from __future__ import annotations

from pathlib import Path


def run(out: Path) -> int:
    import tumble

    out.mkdir(parents=True, exist_ok=True)
    task = tumble.load_task("flip")
    print(f"planning 10 s of '{task.name}': {task.description}")
    p = tumble.plan(task, seconds=10, seed=1, progress=True, trace=True)
    path = p.motion.save(out / "flip.json")
    print(p.summary())
    s = tumble.analyze(p.motion)
    print(f"the acrobot travelled {s['distance']:+.2f} m and turned {s['rotation_turns']:+.2f} times")
    v = tumble.replay(p.motion)
    print("replay: " + ("bit-identical, no prune clause violated" if v["identical"] and v["violation"] is None else f"FAILED {v}"))
    print(f"wrote {path}")

    from tumble import render

    player = render.write_player(p.motion, out / "flip.html")
    print(f"wrote {player}  (the player: open it in a browser; space plays, arrows step, hover the ghosts)")
    gif = render.animate(p.motion, out / "flip.gif")
    print(f"wrote {gif.path}  ({len(gif.frames)} frames, {gif.seconds:.2f} s at real time)")
    film = out / "flip-film.png"
    lay = render.film_strip(p.motion, film)
    print(f"wrote {film}  (film strip: a pose every 0.05 s, 8 to a panel, {lay.width} x {lay.height} px)")
    return 0 if p.complete else 3
