"""Courses for Luxo: rugged terrain generated from a seed, and courses an animator draws as a
list of points.

A course is a terrain (docs/terrains.md): a polyline of (x, y) vertices with x never going
back, level ground beyond its ends, steps as walls (two vertices at one x), slopes as slanted
segments and pits as deep drops. Luxo's tasks (docs/luxo.md) prune a base that sinks below
y = -0.4 m as a fall into a pit, so walkable ground of a course stays at or above -0.3 m and a
pit's floor is far below (-5 m here).

>>> src = generate(7)
>>> src.splitlines()[0]
'# A rugged course for Luxo, generated from seed 7 by tumble.terrain_gen (docs/luxo.md).'
>>> t = course_terrain(src)
>>> t.name, t.points[0]
('rugged-7', (0.0, 0.0))
"""

from __future__ import annotations

import json
import math
import random
from pathlib import Path

from tumble import _core
from tumble.errors import TerrainError
from tumble.resources import PathLike, builtin_source

#: Depth of a generated pit's floor, m.
PIT_FLOOR = -5.0
#: Walkable heights of a generated course stay within [LOW, HIGH], m.
LOW, HIGH = -0.3, 0.5
#: The longest course generated, m.
MAX_LENGTH = 10_000.0


def _features(rng: random.Random, length: float) -> list[tuple[float, float]]:
    """The polyline of a rugged course: level start, then random features each followed by a
    level tread, then a level finish; the last vertex is the course's end."""
    pts: list[tuple[float, float]] = [(0.0, 0.0)]
    x, y = round(1.0 + 0.4 * rng.random(), 3), 0.0
    pts.append((x, y))
    while x < length - 1.0:
        kind = rng.choices(["step", "slope", "pit", "bumps"], weights=[3, 3, 3, 1])[0]
        if kind == "step":
            # a riser of 4 to 12 cm, up or down, kept within the walkable band
            h = rng.uniform(0.04, 0.12) * rng.choice([-1.0, 1.0])
            if not LOW <= y + h <= HIGH:
                h = -h
            y = round(y + h, 3)
            pts.append((x, y))
        elif kind == "slope":
            # 5 to 15 degrees over 0.6 to 1.2 m
            run = rng.uniform(0.6, 1.2)
            rise = math.tan(math.radians(rng.uniform(5.0, 15.0))) * run * rng.choice([-1.0, 1.0])
            if not LOW <= y + rise <= HIGH:
                rise = -rise
            x, y = round(x + run, 3), round(y + rise, 3)
            pts.append((x, y))
        elif kind == "pit":
            # 15 to 25 cm wide: the long leap clears it from near the lip
            w = rng.uniform(0.15, 0.25)
            pts += [(x, PIT_FLOOR), (round(x + w, 3), PIT_FLOOR)]
            x = round(x + w, 3)
            pts.append((x, y))
        else:
            # a low hump: up 4 to 8 cm and back down over 0.6 m
            h = rng.uniform(0.04, 0.08)
            pts.append((round(x + 0.3, 3), round(y + h, 3)))
            x = round(x + 0.6, 3)
            pts.append((x, y))
        # a level tread of 0.6 to 1.1 m: two base lengths or more to land and take off
        x = round(x + rng.uniform(0.6, 1.1), 3)
        pts.append((x, y))
    x = round(max(x, length) + 0.5, 3)
    pts.append((x, y))
    return pts


def generate(seed: int, length: float = 6.0) -> str:
    """The TOML source of a rugged course from `seed`: about `length` m of steps, slopes, pits
    and humps between level treads. The same seed always gives the same course."""
    if not (math.isfinite(length) and 0 < length <= MAX_LENGTH):
        raise TerrainError(f"a course length must be positive and at most {MAX_LENGTH:g} m, got {length}")
    rng = random.Random(seed)
    pts = _features(rng, length)
    rows = ",\n".join(f"  [{x:g}, {y:g}]" for x, y in pts)
    return (
        f"# A rugged course for Luxo, generated from seed {seed} by tumble.terrain_gen (docs/luxo.md).\n"
        f"# Steps of 4-12 cm, slopes of 5-15 degrees, pits 15-25 cm wide and 5 m deep, low humps,\n"
        f"# each followed by 0.6-1.1 m of level ground; walkable heights within [{LOW:g}, {HIGH:g}] m.\n"
        f"# `tumble terrain --seed {seed}` writes it again; the course ends at x = {pts[-1][0]:g}.\n\n"
        f'name = "rugged-{seed}"\n'
        f'description = "A rugged course generated from seed {seed}"\n'
        f"points = [\n{rows},\n]\n"
    )


def points_to_toml(points: list[tuple[float, float]], name: str, description: str = "") -> str:
    """The TOML source of a terrain drawn as a list of (x, y) points."""
    rows = ",\n".join(f"  [{float(x)!r}, {float(y)!r}]" for x, y in points)
    return f"name = {json.dumps(name)}\ndescription = {json.dumps(description)}\npoints = [\n{rows},\n]\n"


def read_points(text: str, where: str = "<points>") -> list[tuple[float, float]]:
    """(x, y) pairs from plain text: one point a line, "x y" or "x, y" (CSV); blank lines,
    `#` comments and a header line of words are skipped. Every problem is a TerrainError
    naming the file and line: an empty file, no points, a line that is not two numbers, a
    number that is not finite, x going back."""
    if not text.strip():
        raise TerrainError(f"{where}: empty file: expected one point 'x y' a line")
    pts: list[tuple[float, float]] = []
    for n, line in enumerate(text.splitlines(), 1):
        s = line.split("#", 1)[0].strip()
        if not s:
            continue
        parts = s.replace(",", " ").replace(";", " ").split()
        try:
            vals = [float(p) for p in parts]
        except ValueError:
            if not pts and all(p.isidentifier() for p in parts):
                continue  # a header such as "x,y"
            raise TerrainError(f"{where}:{n}: expected two numbers 'x y', got {_clip(line.strip())}") from None
        if len(vals) != 2:
            raise TerrainError(f"{where}:{n}: expected two numbers 'x y', got {len(vals)}: {_clip(line.strip())}")
        x, y = vals
        if not (math.isfinite(x) and math.isfinite(y)):
            raise TerrainError(f"{where}:{n}: a point must be finite, got {_clip(line.strip())}")
        if pts and x < pts[-1][0]:
            raise TerrainError(f"{where}:{n}: x goes back, from {pts[-1][0]:g} to {x:g}: x must never decrease "
                               "(a wall is two points at one x)")
        pts.append((x, y))
    if not pts:
        raise TerrainError(f"{where}: no points: expected one point 'x y' a line")
    return pts


def _clip(s: str, n: int = 60) -> str:
    return repr(s if len(s) <= n else s[: n - 3] + "...")


def course_source(name_or_path: PathLike) -> tuple[str, str]:
    """(label, TOML source) of a course: a built-in terrain name, a terrain ``.toml`` file, or a
    plain text / CSV file of "x y" points (any other extension)."""
    s = str(name_or_path)
    p = Path(s)
    if not p.is_file():
        src = builtin_source("terrains", s)
        if src is not None:
            return s, src
        if p.is_dir():
            raise TerrainError(f"{p}: is a directory, not a course file")
        if p.exists():
            raise TerrainError(f"{p}: not a regular file")
        from tumble.resources import builtin_names

        raise TerrainError(f"no built-in terrain or file named '{s}' (built-ins: {', '.join(builtin_names('terrains'))})")
    try:
        text = p.read_text(encoding="utf-8")
    except UnicodeDecodeError:
        raise TerrainError(f"{p}: not a text file (not UTF-8)") from None
    except OSError as e:
        raise TerrainError(f"{p}: cannot read: {e.strerror or e}") from None
    if p.suffix == ".toml":
        if not text.strip():
            raise TerrainError(f"{p}: empty file: expected a terrain (name and points)")
        return str(p), text
    return str(p), points_to_toml(read_points(text, str(p)), p.stem, f"drawn in {p.name}")


def course_terrain(source: str, label: str = "<course>") -> _core.Terrain:
    """Parse a course's TOML source (checks it)."""
    return _core.Terrain.from_toml(source, label)


# -- the command line ---------------------------------------------------------------------

def cmd_terrain(a) -> int:
    from tumble.resources import write_atomic

    if a.points is not None:
        label, src = course_source(a.points)
    elif a.seed is not None:
        label, src = f"<rugged course of seed {a.seed}>", generate(a.seed, a.length)
    else:
        raise TerrainError("give --seed N to generate a course, or --points FILE to convert a drawn one")
    course_terrain(src, label)  # a broken course fails here, naming its file
    if a.output:
        out = Path(a.output)
        write_atomic(out, src)
        t = course_terrain(src, str(out))
        print(f"wrote {out}: {t.name}, {len(t.points)} points, ends at x = {t.points[-1][0]:g}")
    else:
        print(src, end="")
    return 0


def register(sub) -> None:
    from tumble import cli

    p = sub.add_parser("terrain", help="generate a rugged course from a seed, or convert a drawn one",
                       description="Write a terrain TOML file for Luxo's courses (docs/luxo.md): a rugged course "
                                   "generated from a seed, or a course drawn as a text file of 'x y' points. "
                                   "Plan across it with `tumble plan luxo --terrain FILE`.")
    p.add_argument("--seed", type=cli.seed, default=None, help="generate the rugged course of this seed")
    p.add_argument("--length", type=cli.positive, default=6.0,
                   help=f"length of a generated course, m (default 6, at most {MAX_LENGTH:g})")
    p.add_argument("--points", metavar="FILE", default=None, help="convert a text/CSV file of 'x y' points")
    p.add_argument("-o", "--output", help="file to write (default: print to stdout)")
    p.set_defaults(func=cmd_terrain)


__all__ = ["generate", "points_to_toml", "read_points", "course_source", "course_terrain"]
