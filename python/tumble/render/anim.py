"""Animations of a motion: GIF (Pillow) and MP4 (imageio-ffmpeg's bundled ffmpeg), at real time
or ``speed`` times it, with the time shown.

Timing. Animation frame k shows the motion at ``t0 + k * speed / fps`` (the stored frame
nearest to it), for ``k = 0 .. floor(duration * fps / speed)``: so an animation lasts
``duration / speed`` seconds, one frame per ``1 / fps`` s. GIF delays are whole hundredths of a
second, and browsers slow delays under 2/100 s down, so a GIF's ``fps`` must be 100 / n for a
whole n >= 2 (50, 25, 20, 12.5, 10 ...): its frames are then timed exactly. The default is 25.

Camera. The view is fitted to the motion's height (its lowest point or the ground under it, to
its highest point); when the whole motion's x range fits at that scale the camera stands still,
otherwise it follows the centre of mass, smoothed over a second. Frames are drawn at twice the
size and halved, for smooth lines; the text is drawn at full size.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from tumble.errors import InputError
from tumble.resources import atomic_write, require
from tumble.render.scene import PALETTE, Scene, rgb, terrain_outline

ANIM_FORMATS = (".gif", ".mp4")
#: Pixels at the top of each frame kept for the text.
HEADER = 30
#: Supersampling factor of the drawing.
SS = 2
#: The largest side, pixels, and the most frames of an animation (a GIF is built in memory).
MAX_SIDE = 4096
MAX_FRAMES = {".gif": 3000, ".mp4": 100_000}


@dataclass
class Camera:
    """Maps world points to pixels of animation frame k: ``to_pixel(k, x, y)`` (origin top
    left, y down, fractional)."""

    width: int
    height: int
    scale: float  # px per m
    x_left: np.ndarray  # (animation frames,), world x at the left edge, m
    y_bottom: float  # world y at the bottom edge, m

    def to_pixel(self, k: int, x, y):
        return (np.asarray(x) - self.x_left[k]) * self.scale, self.height - (np.asarray(y) - self.y_bottom) * self.scale


@dataclass
class Animation:
    """What :func:`animate` wrote: the stored motion frame shown in each animation frame, the
    frame rate, the delay of each frame in ms, and the camera."""

    path: Path
    frames: np.ndarray
    fps: float
    speed: float
    delay_ms: float
    camera: Camera

    @property
    def seconds(self) -> float:
        """Playing time, s."""
        return len(self.frames) / self.fps


def frame_count(t: np.ndarray, fps: float, speed: float) -> float:
    """How many frames :func:`animation_frames` gives (a float: it may be huge)."""
    if len(t) == 0:
        return 0.0
    n = (float(t[-1]) - float(t[0])) * fps / speed
    return math.floor(n + 1e-9) + 1.0 if math.isfinite(n) else math.inf


def animation_frames(t: np.ndarray, fps: float, speed: float) -> np.ndarray:
    """The stored frame shown in each animation frame (see the module's docstring)."""
    t = np.asarray(t, dtype=np.float64)
    if len(t) == 0:
        return np.zeros(0, dtype=np.int64)
    step = speed / fps
    n = int(math.floor((t[-1] - t[0]) / step + 1e-9)) + 1
    want = t[0] + step * np.arange(n)
    idx = np.clip(np.searchsorted(t, want), 0, len(t) - 1)
    prev = np.clip(idx - 1, 0, len(t) - 1)
    return np.where(np.abs(t[prev] - want) <= np.abs(t[idx] - want), prev, idx).astype(np.int64)


def gif_delay_cs(fps: float) -> int:
    """A GIF frame's delay in hundredths of a second, or InputError when ``fps`` has none."""
    n = 100.0 / fps
    if abs(n - round(n)) > 1e-9 or round(n) < 2:
        raise InputError(
            f"a GIF times frames in whole hundredths of a second (at least 2): fps must be 100 / n, "
            f"e.g. 50, 25, 20, 12.5 or 10, not {fps:g}")
    return int(round(n))


def make_camera(scene: Scene, frames: np.ndarray, width: int, height: int) -> Camera:
    nodes = scene.nodes
    lo = scene.floor(nodes) - 0.25
    hi = float(nodes[..., 1].max()) + 0.35
    scale = (height - HEADER) / (hi - lo)
    view_w = width / scale
    x0, x1 = float(nodes[..., 0].min()) - 0.5, float(nodes[..., 0].max()) + 0.5
    if x1 - x0 <= view_w:
        left = np.full(len(frames), 0.5 * (x0 + x1) - 0.5 * view_w)
    else:
        fps = 1.0 / np.median(np.diff(scene.t)) if len(scene.t) > 1 else 1.0
        k = max(1, int(round(fps)))  # a one-second moving average of the centre of mass
        cx = scene.com[:, 0]
        pad = np.pad(cx, (k // 2, k - 1 - k // 2), mode="edge")
        smooth = np.convolve(pad, np.ones(k) / k, mode="valid")
        centre = np.clip(smooth[frames], x0 + 0.5 * view_w, x1 - 0.5 * view_w)
        left = centre - 0.5 * view_w
    return Camera(width, height, scale, left, lo)


def _font(size: int):
    ImageFont = require("PIL.ImageFont", purpose="animation")
    try:
        font_manager = require("matplotlib.font_manager")
        return ImageFont.truetype(font_manager.findfont("DejaVu Sans"), size)
    except Exception:  # noqa: BLE001 - any font trouble: Pillow's own font
        return ImageFont.load_default()


class _Painter:
    """Draws one animation frame."""

    def __init__(self, scene: Scene, camera: Camera, title: str) -> None:
        self.scene, self.cam, self.title = scene, camera, title
        self.font = _font(13)
        self.small = _font(10)

    def frame(self, k: int, f: int, label: str):
        Image = require("PIL.Image", purpose="animation")
        ImageDraw = require("PIL.ImageDraw", purpose="animation")

        cam, sc = self.cam, self.scene
        W, H = cam.width * SS, cam.height * SS
        img = Image.new("RGB", (W, H), rgb("sky"))
        d = ImageDraw.Draw(img)

        def px(x, y):
            u, v = cam.to_pixel(k, x, y)
            return u * SS, v * SS

        x0 = cam.x_left[k]
        x1 = x0 + cam.width / cam.scale
        labels = []  # a tick every metre, labelled after the halving (crisp text)
        if sc.grounded:
            line = terrain_outline(sc.terrain, x0 - 0.1, x1 + 0.1)
            pts = [px(x, y) for x, y in line]
            d.polygon(pts + [(pts[-1][0], H + 10), (pts[0][0], H + 10)], fill=rgb("ground_fill"))
            d.line(pts, fill=rgb("ground_line"), width=3 * SS // 2 + 1)
        elif sc.pin is not None:  # the pivot a pinned figure hangs from
            u, v = px(*sc.pin)
            r = 7 * SS
            d.polygon([(u, v), (u - r, v + 1.6 * r), (u + r, v + 1.6 * r)], fill=rgb("ground_line"))
        for xm in range(math.ceil(x0), math.floor(x1) + 1) if sc.grounded else ():
            h = sc.terrain.height(float(xm))
            (u, v), (_, v2) = px(xm, h), px(xm, h - 0.1)
            d.line([(u, v), (u, v2)], fill=rgb("tick"), width=SS * 2)
            labels.append((u / SS, v2 / SS + 2, f"{xm} m"))

        nodes = sc.nodes[f]
        col = rgb("figure")
        lw = 4 * SS
        segments = sc.skeleton.segments
        if sc.shapes is not None:
            # a MuJoCo model: its geoms on the x-z plane; its capsule-end points are not stubs
            fill = tuple(int(round(0.45 * c + 0.55 * s)) for c, s in zip(col, rgb("sky")))
            for outline in sc.shapes:
                d.polygon([px(*p) for p in outline[f]], fill=fill, outline=col, width=2 * SS)
            ends = set(sc.skeleton.contact_nodes)
            segments = [s for s in segments if not (ends & set(s))]
        segs = [(nodes[a], nodes[b]) for a, b in segments]
        if sc.foot is not None:
            segs.append(tuple(sc.foot[f]))
        for a, b in segs:
            pa, pb = px(*a), px(*b)
            d.line([pa, pb], fill=col, width=lw)
            for p in (pa, pb):
                d.ellipse([p[0] - lw / 2, p[1] - lw / 2, p[0] + lw / 2, p[1] + lw / 2], fill=col)
        if sc.head is not None:
            cx, cy, rh = sc.head[f]
            (u, v), (u2, _) = px(cx, cy), px(cx + rh, cy)
            r = abs(u2 - u)
            d.ellipse([u - r, v - r, u + r, v + r], fill=rgb("sky"), outline=col, width=3 * SS)
        for i, n in enumerate(sc.skeleton.contact_nodes):
            if sc.contact.shape[1] and sc.contact[f, i]:
                u, v = px(*nodes[n])
                r = 6 * SS
                d.ellipse([u - r, v - r, u + r, v + r], fill=rgb("contact"))
        u, v = px(*sc.com[f])
        r = 5 * SS
        d.ellipse([u - r, v - r, u + r, v + r], fill=(255, 255, 255), outline=rgb("com"), width=2 * SS)
        d.pieslice([u - r, v - r, u + r, v + r], 0, 90, fill=rgb("com"))
        d.pieslice([u - r, v - r, u + r, v + r], 180, 270, fill=rgb("com"))

        img = img.reduce(SS)
        d = ImageDraw.Draw(img)
        for u, v, text in labels:
            if v < cam.height - 4:
                d.text((u, v), text, fill=rgb("tick"), font=self.small, anchor="mt")
        d.rectangle([0, 0, cam.width, HEADER - 1], fill=rgb("background"))
        d.line([(0, HEADER - 1), (cam.width, HEADER - 1)], fill=(220, 224, 230))
        d.text((8, HEADER // 2), label, fill=rgb("text"), font=self.font, anchor="lm")
        d.text((cam.width - 8, HEADER // 2), self.title, fill=rgb("text"), font=self.small, anchor="rm")
        return img


def animate(motion, path, *, fps: float = 25.0, speed: float = 1.0, size: tuple[int, int] = (720, 400),
            title: str | None = None) -> Animation:
    """Write ``motion`` as a GIF or MP4 animation (by the extension of ``path``).

    >>> import tumble
    >>> from tumble.render import animate
    >>> a = animate(tumble.plan("flip", seconds=1, seed=1).motion, "/tmp/flip.gif")
    >>> len(a.frames), a.delay_ms
    (26, 40.0)
    """
    path = Path(path)
    ext = path.suffix.lower()
    if ext not in ANIM_FORMATS:
        raise InputError(f"{path}: an animation is .gif or .mp4, not '{ext or 'no extension'}'")
    if not (math.isfinite(fps) and fps > 0):
        raise InputError(f"fps must be a positive finite number, got {fps}")
    if not (math.isfinite(speed) and speed > 0):
        raise InputError(f"speed must be a positive finite number, got {speed}")
    width, height = int(size[0]), int(size[1])
    if ext == ".mp4":  # yuv420p wants even sides
        width, height = width + width % 2, height + height % 2
    if width < 64 or height < HEADER + 32:
        raise InputError(f"an animation needs at least 64 x {HEADER + 32} pixels, got {width} x {height}")
    if width > MAX_SIDE or height > MAX_SIDE:
        raise InputError(f"an animation is at most {MAX_SIDE} x {MAX_SIDE} pixels, got {width} x {height}")
    delay_cs = gif_delay_cs(fps) if ext == ".gif" else None
    scene = Scene.of(motion)
    n = frame_count(scene.t, fps, speed)
    if n > MAX_FRAMES[ext]:
        raise InputError(f"{n:.4g} frames ({scene.t[-1] - scene.t[0]:g} s at {fps:g} fps, {speed:g}x real time): "
                         f"a {ext[1:].upper()} has at most {MAX_FRAMES[ext]}; raise the speed or lower the fps")
    frames = animation_frames(scene.t, fps, speed)
    cam = make_camera(scene, frames, width, height)
    rate = "real time" if speed == 1 else f"{speed:g}x real time"
    painter = _Painter(scene, cam, title if title is not None else f"{scene.name} ({rate})")
    t0 = scene.t[0] if len(scene.t) else 0.0
    images = (painter.frame(k, int(f), f"t = {scene.t[f] - t0:5.2f} s") for k, f in enumerate(frames))
    if ext == ".mp4":
        require("imageio_ffmpeg", purpose="MP4")  # before the drawing
    with atomic_write(path) as tmp:
        if ext == ".gif":
            _write_gif(tmp, list(images), delay_cs)
            delay = 10.0 * delay_cs
        else:
            _write_mp4(tmp, images, (width, height), fps)
            delay = 1000.0 / fps
    return Animation(path, frames, fps, speed, delay, cam)


def _write_gif(path: Path, images: list, delay_cs: int) -> None:
    Image = require("PIL.Image", purpose="animation")

    # One palette for every frame, taken from a few frames side by side.
    picks = images[:: max(1, len(images) // 6)][:6]
    w, h = picks[0].size
    sheet = Image.new("RGB", (w * len(picks), h))
    for i, im in enumerate(picks):
        sheet.paste(im, (i * w, 0))
    pal = sheet.quantize(colors=96, method=Image.Quantize.MEDIANCUT)
    frames = [im.quantize(palette=pal, dither=Image.Dither.NONE) for im in images]
    frames[0].save(path, format="GIF", save_all=True, append_images=frames[1:], duration=delay_cs * 10, loop=0,
                   optimize=False, disposal=1)


def _write_mp4(path: Path, images, size: tuple[int, int], fps: float) -> None:
    imageio_ffmpeg = require("imageio_ffmpeg", purpose="MP4")
    # the container is named: the temporary file's name does not end in .mp4
    w = imageio_ffmpeg.write_frames(str(path), size, fps=fps, codec="libx264", pix_fmt_in="rgb24",
                                    pix_fmt_out="yuv420p", quality=7, macro_block_size=1,
                                    ffmpeg_log_level="error", output_params=["-movflags", "+faststart", "-f", "mp4"])
    w.send(None)
    try:
        for im in images:
            w.send(np.ascontiguousarray(np.asarray(im, dtype=np.uint8)).tobytes())
    finally:
        w.close()
