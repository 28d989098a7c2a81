"""The ``render``, ``plot`` and ``view`` subcommands of the ``tumble`` command line."""

from __future__ import annotations

import argparse
from pathlib import Path

from tumble.cli import U64_MAX, positive as _positive, whole
from tumble.errors import InputError


#: The largest animation side, pixels.
MAX_SIDE = 4096

_count = whole(1, U64_MAX, "a count")


def _size(x: str) -> tuple[int, int]:
    try:
        w, h = (int(v, 10) for v in x.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"a size is WIDTHxHEIGHT in pixels, e.g. 720x400, not '{x}'") from None
    if not (1 <= w <= MAX_SIDE and 1 <= h <= MAX_SIDE):
        raise argparse.ArgumentTypeError(f"a size's sides must be 1 to {MAX_SIDE} pixels, got '{x}'")
    return w, h


def _load(paths: list[str]):
    import tumble

    return [tumble.Motion.load(p) for p in paths]


def cmd_render(a: argparse.Namespace) -> int:
    from tumble import render

    out = Path(a.output)
    ext = out.suffix.lower()
    motions = _load(a.motion)
    if ext in (".gif", ".mp4"):
        if len(motions) > 1:
            raise InputError("an animation shows one motion; give one MOTION")
        r = render.animate(motions[0], out, fps=a.fps if a.fps else 25.0, speed=a.speed, size=a.size)
        print(f"wrote {out}: {len(r.frames)} frames at {r.fps:g} fps, {r.seconds:.2f} s "
              f"({'real time' if a.speed == 1 else f'{a.speed:g}x real time'})")
        return 0
    if a.strobe:
        lay = render.strobe(motions, out, every=a.every if a.every else 0.1, links=a.link or None,
                            scale=a.scale, whole=a.whole)
    else:
        if len(motions) > 1:
            raise InputError("a film strip shows one motion; give one MOTION (or use --strobe)")
        lay = render.film_strip(motions[0], out, every=a.every if a.every else 0.05, group=a.group,
                                columns=a.columns, scale=a.scale)
    print(f"wrote {out}: {lay.width} x {lay.height} px")
    return 0


def cmd_plot(a: argparse.Namespace) -> int:
    from tumble import render

    motions = _load(a.motion)
    out = Path(a.output)
    render.plot(motions if a.what == "progress" else motions if len(motions) > 1 else motions[0], a.what, out)
    print(f"wrote {out}")
    return 0


def cmd_view(a: argparse.Namespace) -> int:
    from tumble import render

    (motion,) = _load([a.motion])
    out = Path(a.output) if a.output else Path(a.motion).with_suffix(".html")
    render.write_player(motion, out, ghosts=a.ghosts)
    print(f"wrote {out}")
    if a.open:
        import webbrowser

        webbrowser.open(out.resolve().as_uri())
    return 0


def register(sub) -> None:
    p = sub.add_parser("render", help="draw a motion: a film strip or strobe (.png/.svg/.pdf) or an animation (.gif/.mp4)",
                       description="Film strips like the paper's Figures 1, 8 and 10, stroboscopic paths like "
                                   "its Figure 2, and animations. The output's extension picks the kind.")
    p.add_argument("motion", nargs="+", help="motion file(s); --strobe stacks several")
    p.add_argument("-o", "--output", required=True, help="film.png | film.svg | film.pdf | anim.gif | anim.mp4")
    p.add_argument("--every", type=_positive, default=None,
                   help="seconds between poses (default 0.05; 0.1 with --strobe)")
    p.add_argument("--group", type=_count, default=8, help="poses to a panel of the film strip (default 8)")
    p.add_argument("--columns", type=_count, default=None, help="panels to a row (default: as fit in 1600 px)")
    p.add_argument("--scale", type=_positive, default=None,
                   help="pixels per metre of a still (default: a film strip's figure about 120 px tall, a strobe about 1600 px wide; 60 to 250)")
    p.add_argument("--strobe", action="store_true",
                   help="a stroboscopic path (Figure 2): the figure every 0.1 s over the terrain")
    p.add_argument("--link", action="append", help="with --strobe: draw only this link every step (repeatable)")
    p.add_argument("--whole", choices=("ends", "stages"), default="ends",
                   help="with --strobe: draw the whole figure at the start and end (default) or also where each "
                        "stage begins (each jump of a task of primitives)")
    p.add_argument("--fps", type=_positive, default=None,
                   help="animation frame rate (default 25; a GIF's must be 100/n: 50, 25, 20, 12.5, 10 ...)")
    p.add_argument("--speed", type=_positive, default=1.0, help="animation speed, times real time (default 1)")
    p.add_argument("--size", type=_size, default=(720, 400), help="animation size WIDTHxHEIGHT (default 720x400)")
    p.set_defaults(func=cmd_render)

    p = sub.add_parser("plot", help="plot a motion's controls, search progress, energy or contacts")
    p.add_argument("motion", nargs="+", help="motion file(s); progress draws several together")
    p.add_argument("--what", required=True, choices=["controls", "progress", "energy", "contacts", "all"],
                   help="controls: commanded vs actual joint angle (Figure 9); progress: depth per trial "
                        "(Figure 11); energy; contacts: contact timeline; all: the four")
    p.add_argument("-o", "--output", required=True, help="a .png, .svg or .pdf file")
    p.set_defaults(func=cmd_plot)

    p = sub.add_parser("view", help="write a self-contained HTML player for a motion")
    p.add_argument("motion")
    p.add_argument("-o", "--output", help="the .html file (default: the motion's name with .html)")
    p.add_argument("--open", action="store_true", help="open it in the web browser")
    p.add_argument("--ghosts", type=whole(0, U64_MAX, "a number of ghosts"), default=12,
                   help="search branches shown per stage for a motion planned with --trace (default 12; 0: none)")
    p.set_defaults(func=cmd_view)
