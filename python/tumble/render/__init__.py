"""Seeing motions: film strips and stroboscopic paths (PNG, SVG), animations (GIF, MP4), plots,
and a self-contained HTML player. See docs/rendering.md.

The drawing libraries (matplotlib and Pillow, installed with tumble; imageio-ffmpeg for MP4,
the ``render`` extra) are imported only when something is drawn, so ``import tumble`` stays
light; a missing one is a one-line error naming the extra (``tumble.resources.require``).

>>> import tumble
>>> from tumble import render
>>> m = tumble.plan("flip", seconds=2, seed=1, trace=True).motion
>>> _ = render.film_strip(m, "/tmp/flip.png")
>>> _ = render.animate(m, "/tmp/flip.gif")
>>> _ = render.plot(m, "controls", "/tmp/controls.png")
>>> _ = render.write_player(m, "/tmp/flip.html")
"""

from __future__ import annotations


def film_strip(motion, path, **options):
    """A film strip like the paper's Figures 1, 8 and 10 (see :mod:`tumble.render.film`)."""
    from tumble.render.film import film_strip as f

    return f(motion, path, **options)


def strobe(motions, path, **options):
    """A stroboscopic path like the paper's Figure 2 (see :mod:`tumble.render.film`)."""
    from tumble.render.film import strobe as f

    return f(motions, path, **options)


def animate(motion, path, **options):
    """A GIF or MP4 animation (see :mod:`tumble.render.anim`)."""
    from tumble.render.anim import animate as f

    return f(motion, path, **options)


def plot(motion, what, path, **options):
    """A plot: ``controls``, ``progress``, ``energy``, ``contacts`` or ``all``
    (see :mod:`tumble.render.plots`)."""
    from tumble.render.plots import plot as f

    return f(motion, what, path, **options)


def write_player(motion, path, **options):
    """The self-contained HTML player (see :mod:`tumble.render.player`)."""
    from tumble.render.player import write_player as f

    return f(motion, path, **options)


__all__ = ["film_strip", "strobe", "animate", "plot", "write_player"]
