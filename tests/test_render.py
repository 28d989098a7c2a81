"""Drawing motions: film strips, stroboscopic paths, GIF/MP4 animations, plots, and the data the
HTML player embeds. Sizes follow from the motion and the options (docs/rendering.md), the
figure's pixels are where the motion says, GIF frames are timed exactly, and the search's ghost
branches start where the motion is and end where their prune clause fired."""

from __future__ import annotations

import json
import math
import subprocess
import sys
import xml.etree.ElementTree as ET

import numpy as np
import pytest
from conftest import traced_plan_with_a_pruned_trial

import tumble

pytest.importorskip("matplotlib")
PIL = pytest.importorskip("PIL.Image")

from tumble.render import anim, film, ghosts, player, plots  # noqa: E402
from tumble.render.scene import Scene, Skeleton  # noqa: E402

FIGURE_RGB = np.array([27, 42, 65])
SKY_RGB = np.array([247, 249, 252])


@pytest.fixture(scope="module")
def planned() -> tumble.Motion:
    """A 2 s back-flip motion planned with a trace (the first seed that prunes a trial)."""
    return traced_plan_with_a_pruned_trial("flip", 2).motion


def synthetic(planned: tumble.Motion, x, theta, seconds: float = 1.0, contact_foot: bool = True) -> tumble.Motion:
    """A motion with known poses at 100 fps: the acrobot straight (waist 0), its foot at
    (x(t), 0), its leg at angle theta(t); the foot flagged in contact when contact_foot."""
    t = np.round(np.arange(int(round(seconds * 100)) + 1) / 100.0, 12)
    q = np.zeros((len(t), 4))
    q[:, 0] = x(t)
    q[:, 2] = theta(t)
    contact = np.zeros((len(t), 3), dtype=bool)
    contact[:, 0] = contact_foot
    meta = dict(planned.meta)
    meta["stage_starts"] = [float(s) for s in np.arange(0, seconds - 1e-9, 0.2)]
    meta.pop("trace", None)
    return tumble.Motion(meta, t, q, np.zeros_like(q), np.zeros((len(t), 1)), contact)


@pytest.fixture(scope="module")
def marching(planned) -> tumble.Motion:
    """Standing straight up and sliding right at 10 m/s: the pose at time t is the vertical
    segment from (10 t, 0) to (10 t, 2)."""
    return synthetic(planned, lambda t: 10.0 * t, lambda t: np.full_like(t, np.pi / 2))


@pytest.fixture(scope="module")
def swaying(planned) -> tumble.Motion:
    """Standing on the spot at x = 0, the straight figure swinging +-0.6 rad about upright once
    a second; in contact at the foot."""
    return synthetic(planned, lambda t: np.zeros_like(t), lambda t: np.pi / 2 + 0.6 * np.sin(2 * np.pi * t))


def rgb_at(img: np.ndarray, x: float, y: float) -> np.ndarray:
    return img[int(math.floor(y)), int(math.floor(x)), :3].astype(int)


def is_figure(c: np.ndarray) -> bool:
    """A pose's ink: every pose colour, from the lightest (169, 180, 196) to the figure's own."""
    return bool(c.mean() < 205 and c[2] >= c[0])


def is_sky(c: np.ndarray) -> bool:
    return bool(np.all(np.abs(c - SKY_RGB) < 12))


# -- geometry ------------------------------------------------------------------------------------

def test_skeleton_nodes_match_the_cores_named_points(planned):
    sk = Skeleton.from_figure(planned.figure)
    assert sk.names == ("foot", "joint", "head") and sk.segments == ((0, 1), (1, 2))
    nodes = sk.nodes_at(planned.q)
    for name in ("foot", "joint", "head"):
        np.testing.assert_allclose(nodes[:, sk.node_of(name)], planned.point(name), atol=1e-12)


def test_skeleton_of_a_pinned_figure_matches_the_simulator():
    fig = tumble.load_figure("acrobot-pinned")
    sk = Skeleton.from_figure(fig)
    q = np.random.default_rng(3).uniform(-3, 3, size=(50, 2))
    m = tumble.Simulator(fig).measure(q, np.zeros_like(q))
    nodes = sk.nodes_at(q)
    for name in ("foot", "joint", "head"):
        np.testing.assert_allclose(nodes[:, sk.node_of(name)], m.points[name][:, :2], atol=1e-12)
    assert sk.contact_nodes == ()


# -- film strips ---------------------------------------------------------------------------------

def test_film_strip_size_follows_the_motion_and_the_options(marching, tmp_path):
    # 1 s every 0.05 s: 21 poses; groups of 8: 3 panels (8, 8, 5). The widest group spans
    # 3.5 m of x, every group 2 m of y (ground to head).
    lay = film.film_strip(marching, tmp_path / "a.png", every=0.05, group=8, columns=2, scale=50, margin=0.3)
    pw, ph = math.ceil(50 * (3.5 + 0.6)), math.ceil(50 * (2.0 + 0.6))
    assert (lay.panel_w, lay.panel_h, lay.columns, lay.rows) == (pw, ph, 2, 2)
    with PIL.open(tmp_path / "a.png") as im:
        assert im.size == (2 * pw + 3 * film.GAP, film.TITLE + 2 * ph + 3 * film.GAP)
    # Every 0.1 s in fours, three to a row: 11 poses, 3 panels on one row, 3 m wide.
    lay = film.film_strip(marching, tmp_path / "b.png", every=0.1, group=4, columns=3, scale=50, margin=0.3)
    pw = math.ceil(50 * (3.0 + 0.6))
    with PIL.open(tmp_path / "b.png") as im:
        assert im.size == (3 * pw + 4 * film.GAP, film.TITLE + ph + 2 * film.GAP)
    assert [len(f) for f in lay.frames] == [4, 4, 3]
    # A longer motion makes more panels, one more row.
    lay = film.film_strip(marching, tmp_path / "c.png", every=0.025, group=8, columns=2, scale=50, margin=0.3)
    assert len(lay.frames) == math.ceil(41 / 8) and lay.rows == 3


def test_film_strip_draws_each_pose_where_the_motion_says(marching, tmp_path):
    scale, margin, gap, title = 50, 0.3, film.GAP, film.TITLE
    film.film_strip(marching, tmp_path / "f.png", every=0.05, group=8, columns=2, scale=scale, margin=margin)
    img = np.asarray(PIL.open(tmp_path / "f.png").convert("RGB"))
    pw, ph = math.ceil(scale * 4.1), math.ceil(scale * 2.6)
    for g, ks in enumerate([range(0, 8), range(8, 16), range(16, 21)]):
        xs = [0.5 * k for k in ks]  # the foot's x at t = 0.05 k
        col, row = g % 2, g // 2
        left, top = gap + col * (pw + gap), title + gap + row * (ph + gap)
        x0 = 0.5 * (xs[0] + xs[-1]) - 0.5 * pw / scale  # the panel is centred on its group
        y0 = 0.0 - margin

        def px(x, y):
            return left + (x - x0) * scale, top + ph - (y - y0) * scale

        for x in xs:
            for y in (0.5, 1.0, 1.5):  # on the leg and the body
                assert is_figure(rgb_at(img, *px(x, y))), (g, x, y)
            assert is_sky(rgb_at(img, *px(x + 0.25, 1.0))), (g, x)  # between two poses
            foot = rgb_at(img, *px(x, 0.0))
            assert foot[0] > 180 and foot[1] < 120, f"the foot in contact is marked red at x = {x}: {foot}"
        assert is_sky(rgb_at(img, *px(xs[-1], 2.15)))  # above the head (clear of the time label)


def test_film_strip_svg_has_the_same_size(marching, tmp_path):
    lay = film.film_strip(marching, tmp_path / "f.svg", every=0.05, group=8, columns=2, scale=50)
    root = ET.parse(tmp_path / "f.svg").getroot()
    assert root.tag.endswith("svg")
    assert float(root.get("width").removesuffix("pt")) == pytest.approx(lay.width * 72 / film.DPI)
    assert float(root.get("height").removesuffix("pt")) == pytest.approx(lay.height * 72 / film.DPI)
    assert (tmp_path / "f.svg").read_text().count("<path") > 21


def test_strobe_shows_whole_figures_at_the_ends(marching, swaying, tmp_path):
    lay = film.strobe([marching, swaying], tmp_path / "s.png", every=0.1, scale=40, margin=0.3)
    # one panel per motion, stacked; each as wide as its own x range
    assert lay.rows == 2 and lay.panel_w_each == [math.ceil(40 * (10.0 + 0.6)), lay.panel_w_each[1]]
    # strobe poses skip 0.2 s next to each end: 0.2 .. 0.8 s, plus the two ends
    assert lay.frames[0] == [0, 20, 30, 40, 50, 60, 70, 80, 100]
    img = np.asarray(PIL.open(tmp_path / "s.png").convert("RGB"))
    for x in (0.0, 10.0):  # the whole figure, dark, at the start and the end
        c = rgb_at(img, *lay.to_pixel(0, x, 1.5))
        assert np.all(np.abs(c - FIGURE_RGB) < 40), c
    light = rgb_at(img, *lay.to_pixel(0, 5.0, 1.5))  # a strobe pose, light
    assert is_figure(light) and light.mean() > 120
    assert is_sky(rgb_at(img, *lay.to_pixel(0, 1.0, 1.5)))  # skipped next to the start
    with PIL.open(tmp_path / "s.png") as im:
        assert im.size == (lay.width, lay.height)


def test_strobe_can_draw_the_whole_figure_where_each_stage_begins(marching, tmp_path):
    # marching's stages begin every 0.2 s: whole figures at 0.2, 0.4, 0.6, 0.8 s, a shade
    # between the strobe poses' and the ends'
    lay = film.strobe(marching, tmp_path / "s.png", every=0.1, scale=40, whole="stages")
    assert lay.frames[0] == [0, 20, 30, 40, 50, 60, 70, 80, 100]
    img = np.asarray(PIL.open(tmp_path / "s.png").convert("RGB"))
    end = rgb_at(img, *lay.to_pixel(0, 0.0, 1.5))
    stage = rgb_at(img, *lay.to_pixel(0, 4.0, 1.5))
    light = rgb_at(img, *lay.to_pixel(0, 5.0, 1.5))
    assert all(is_figure(c) for c in (end, stage, light))
    assert end.mean() + 30 < stage.mean() < light.mean() - 30, (end, stage, light)
    with pytest.raises(tumble.InputError, match="whole must be"):
        film.strobe(marching, tmp_path / "t.png", whole="jumps")


def test_a_film_strip_fits_its_scale_to_the_figure(marching, tmp_path):
    # the straight acrobot is 2 m tall: 60 px/m; Luxo, about 0.8 m, larger; a pit under it is
    # cut off at half its height
    assert film.film_strip(marching, tmp_path / "a.png").scale == 60
    lamp = tumble.plan("luxo-gap", seed=1).motion
    lay = film.film_strip(lamp, tmp_path / "l.png")
    size = film.Scene.of(lamp).size
    assert 0.5 < size < 1.0 and lay.scale == pytest.approx(film.FIGURE_PX / size)
    assert lay.panel_h < lay.scale * (size + 0.5 * size + 2 * 0.3) + 1


def test_a_strobe_is_about_1600_px_wide_unless_scaled(marching, swaying, tmp_path):
    wide = film.strobe(marching, tmp_path / "w.png")  # 10 m of motion + margins: 150 px/m
    assert wide.scale == pytest.approx(1600 / 10.6) and wide.panel_w == 1600
    small = film.strobe(swaying, tmp_path / "n.png")  # a short one stops at 250 px/m
    assert small.scale == 250


def test_stills_refuse_unknown_formats_and_bad_options(marching, tmp_path):
    with pytest.raises(tumble.InputError, match=r"\.png, \.svg or \.pdf"):
        film.film_strip(marching, tmp_path / "f.bmp")
    with pytest.raises(tumble.InputError, match="every must be positive"):
        film.film_strip(marching, tmp_path / "f.png", every=0)
    with pytest.raises(tumble.InputError, match="no link 'arm'"):
        film.strobe(marching, tmp_path / "s.png", links=["arm"])
    assert not (tmp_path / "s.png").exists()


# -- animations ----------------------------------------------------------------------------------

@pytest.mark.parametrize("fps, speed", [(25.0, 1.0), (20.0, 0.5), (50.0, 2.0)])
def test_gif_frames_and_delays_match_the_motion(swaying, tmp_path, fps, speed):
    out = tmp_path / "a.gif"
    a = anim.animate(swaying, out, fps=fps, speed=speed, size=(240, 160))
    n = math.floor(1.0 * fps / speed + 1e-9) + 1
    with PIL.open(out) as im:
        assert im.size == (240, 160)
        assert im.n_frames == n == len(a.frames)
        delays = []
        for k in range(im.n_frames):
            im.seek(k)
            delays.append(im.info["duration"])
    assert delays == [1000 / fps] * n
    # frame k shows the motion at k * speed / fps
    np.testing.assert_allclose(swaying.t[a.frames], np.arange(n) * speed / fps, atol=0.005 + 1e-9)
    assert sum(delays) / 1000 == pytest.approx(1.0 / speed + 1 / fps)


def test_gif_draws_the_pose_of_each_frame(swaying, tmp_path):
    out = tmp_path / "a.gif"
    a = anim.animate(swaying, out, fps=25, size=(320, 240))
    cam = a.camera
    assert np.all(cam.x_left == cam.x_left[0]), "a motion that fits stands the camera still"
    head = swaying.point("head")
    mid = 0.5 * (swaying.point("joint") + head)
    with PIL.open(out) as im:
        for k, other in ((6, 19), (19, 6)):  # leaning left at 0.24 s, right at 0.76 s
            im.seek(k)
            img = np.asarray(im.convert("RGB"))
            f, g = a.frames[k], a.frames[other]
            assert is_figure(rgb_at(img, *cam.to_pixel(k, *mid[f]))), k
            assert is_sky(rgb_at(img, *cam.to_pixel(k, *mid[g]))), k
            foot = rgb_at(img, *cam.to_pixel(k, 0.0, 0.0))
            assert foot[0] > 180 and foot[1] < 120, "the foot in contact is lit"
        im.seek(0)
        img = np.asarray(im.convert("RGB"))
        u, v = cam.to_pixel(0, 0.6, 0.0)  # the ground line runs through y = 0
        assert np.abs(rgb_at(img, u, v) - np.array([107, 90, 72])).max() < 40


def test_gif_refuses_a_rate_it_cannot_time(swaying, tmp_path):
    for fps in (30, 100, 7):
        with pytest.raises(tumble.InputError, match="hundredths of a second"):
            anim.animate(swaying, tmp_path / "a.gif", fps=fps)
    with pytest.raises(tumble.InputError, match=r"\.gif or \.mp4"):
        anim.animate(swaying, tmp_path / "a.avi")


def test_mp4_has_one_frame_per_step(swaying, tmp_path):
    imageio_ffmpeg = pytest.importorskip("imageio_ffmpeg")
    out = tmp_path / "a.mp4"
    a = anim.animate(swaying, out, fps=25, size=(241, 160))
    frames, seconds = imageio_ffmpeg.count_frames_and_secs(str(out))
    assert frames == len(a.frames) == 26
    assert seconds == pytest.approx(26 / 25, abs=0.05)
    reader = imageio_ffmpeg.read_frames(str(out))
    info = next(reader)
    assert tuple(info["size"]) == (242, 160)  # even sides for yuv420p
    reader.close()


# -- plots ---------------------------------------------------------------------------------------

@pytest.mark.parametrize("what", ["controls", "progress", "energy", "contacts", "all"])
def test_plots_write_an_image(planned, tmp_path, what):
    out = plots.plot(planned, what, tmp_path / f"{what}.png")
    with PIL.open(out) as im:
        w, h = im.size
    assert w > 300 and h > 150


def test_plot_progress_draws_every_trial_depth(planned, tmp_path):
    from matplotlib.figure import Figure

    ax = Figure().add_subplot()
    plots.progress(ax, planned)
    (line,) = ax.get_lines()
    np.testing.assert_array_equal(line.get_ydata(), planned.stats["trial_depths"])
    np.testing.assert_array_equal(line.get_xdata(), np.arange(planned.stats["trials"]))


def test_plot_controls_draws_the_commanded_steps_and_the_actual_angle(planned):
    from matplotlib.figure import Figure

    ax = Figure().add_subplot()
    plots.controls(ax, planned)
    commanded, actual = ax.get_lines()[-2:]
    np.testing.assert_array_equal(commanded.get_ydata(), planned.targets[:, 0])
    np.testing.assert_array_equal(actual.get_ydata(), planned.q[:, 3])
    assert commanded.get_drawstyle() == "steps-post"
    # each stage commands one target: the steps change only at stage starts
    changes = planned.t[1:][np.diff(planned.targets[:, 0]) != 0]
    starts = np.array(planned.meta["stage_starts"])
    assert all(np.min(np.abs(starts - c)) < 0.011 for c in changes)


def test_contact_spans_cover_the_frames_in_contact():
    t = np.arange(10) / 100
    on = np.array([0, 1, 1, 0, 0, 1, 0, 0, 1, 1], dtype=bool)
    np.testing.assert_allclose(plots.contact_spans(t, on), [(0.01, 0.02), (0.05, 0.01), (0.08, 0.02)], atol=1e-12)


def test_plot_refuses_an_unknown_kind(planned, tmp_path):
    with pytest.raises(tumble.InputError, match="no plot 'speed'"):
        plots.plot(planned, "speed", tmp_path / "x.png")


# -- ghosts and the player's data ------------------------------------------------------------------

def test_ghosts_are_bounded_start_at_the_motion_and_end_where_pruned(planned):
    g = ghosts.ghost_branches(planned, per_stage=6)
    assert g is not None and g["branches"]
    scene = Scene.of(planned)
    sk = scene.skeleton
    by_depth = {}
    for b in g["branches"]:
        by_depth.setdefault(b["depth"], []).append(b)
    assert all(len(bs) <= 6 for bs in by_depth.values())
    trials = {t["trial"]: t for t in planned.meta["trace"]["trials"]}
    kinds = set()
    for b in g["branches"]:
        rows = np.array(b["nodes"]).reshape(len(b["nodes"]), -1, 2)
        kinds.add(b["kind"])
        assert b["depth"] == trials[b["trial"]]["parent_depth"]
        if b["sibling"]:  # a sibling starts from the motion's own state at the stage start
            f = int(round(b["t0"] * 100))
            np.testing.assert_allclose(rows[0], scene.nodes[f], atol=1e-3)
        if b["kind"] == "pruned":
            point = {"joint_low": ("joint", 0.2), "head_low": ("head", 0.4)}[b["clause"]]
            y = rows[:, sk.node_of(point[0]), 1]
            assert y[-1] < point[1] + 1e-3, "a pruned branch ends where its clause fired"
            assert np.all(y[:-1] >= point[1] - 1e-3), "and not before"
            assert b["t1"] < b["t0"] + 0.2 + 1e-9
            assert b["marks"] == [sk.node_of(point[0])]
        else:
            assert b["t1"] == pytest.approx(b["t0"] + 0.2)
    assert kinds == {"explored", "pruned"}
    chosen = set(ghosts.final_path(list(trials.values()), planned.inputs))
    assert not any(trials[b["trial"]]["outcome"].get("child") in chosen for b in g["branches"]), \
        "the motion's own stages are not ghosts"


def test_no_trace_no_ghosts(marching):
    assert ghosts.ghost_branches(marching) is None
    assert player.player_data(marching)["ghosts"] is None


def test_embedded_json_cannot_close_its_script_tag():
    evil = {"name": "</script><script>alert(1)</script>", "s": "<!-- & \u2028 \u2029 -->"}
    text = player.embed_json(evil)
    assert not any(c in text for c in "<>&\u2028\u2029")
    assert json.loads(text) == evil


def test_player_page_embeds_its_data_and_fetches_nothing(planned, tmp_path):
    m = tumble.Motion(dict(planned.meta), planned.t, planned.q, planned.qd, planned.targets, planned.contact)
    m.meta["task"] = dict(m.meta["task"], name="</script><script>alert(1)</script>")
    out = player.write_player(m, tmp_path / "p.html", ghosts=4)
    page = out.read_text(encoding="utf-8")
    assert page.count("<script") == 2 and page.count("</script>") == 2
    assert "alert(1)" in page and "<script>alert(1)" not in page
    assert "http://" not in page and "https://" not in page and "src=" not in page
    data = json.loads(page.split('id="tumble-data">', 1)[1].split("</script>", 1)[0])
    assert data["meta"]["name"] == "</script><script>alert(1)</script>"
    assert len(data["t"]) == len(planned.t) and len(data["nodes"]) == len(planned.t) * 3 * 2
    assert "default-src 'none'" in page


# -- the command line ----------------------------------------------------------------------------

def run(*args):
    return subprocess.run([sys.executable, "-m", "tumble", *args], capture_output=True, text=True, timeout=120)


def test_cli_render_plot_view(planned, tmp_path):
    motion = tmp_path / "m.json"
    planned.save(motion)
    r = run("render", str(motion), "-o", str(tmp_path / "f.png"), "--every", "0.1", "--group", "4", "--columns", "2")
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "f.png").exists() and "wrote" in r.stdout
    r = run("render", str(motion), "--strobe", "-o", str(tmp_path / "s.svg"))
    assert r.returncode == 0, r.stderr
    r = run("render", str(motion), "-o", str(tmp_path / "a.gif"), "--speed", "2", "--size", "160x120")
    assert r.returncode == 0, r.stderr
    assert "26 frames at 25 fps" in r.stdout
    r = run("plot", str(motion), "--what", "progress", "-o", str(tmp_path / "p.png"))
    assert r.returncode == 0, r.stderr
    r = run("view", str(motion))
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "m.html").exists()


def test_cli_bad_render_inputs_exit_2(planned, tmp_path):
    motion = tmp_path / "m.json"
    planned.save(motion)
    for args in (["render", str(motion), "-o", str(tmp_path / "a.gif"), "--fps", "30"],
                 ["render", str(motion), "-o", str(tmp_path / "a.tiff")],
                 ["render", str(tmp_path / "missing.json"), "-o", str(tmp_path / "a.png")],
                 ["plot", str(motion), "--what", "speed", "-o", str(tmp_path / "p.png")]):
        r = run(*args)
        assert r.returncode == 2, (args, r.stderr)
        assert r.stderr.strip().splitlines()[-1].startswith("tumble: error:"), r.stderr


SWING = """
name = "swing"
description = "the pinned acrobot swinging"
figure = "acrobot-pinned"
score = "com.y + depth"
[servo]
kp = 200.0
kd = 20.0
[start]
q = ["-pi / 2", 0.0]
[inputs]
waist = [-2.5, 2.5]
"""


def test_a_figure_that_cannot_touch_the_ground_is_drawn_without_it(write_toml, tmp_path):
    m = tumble.plan(tumble.load_task(write_toml(SWING, "swing.toml")), seconds=1, seed=1).motion
    scene = Scene.of(m)
    assert not scene.grounded and scene.pin == (0.0, 0.0) and scene.foot is None
    lay = film.film_strip(m, tmp_path / "s.png", every=0.1, group=4, columns=3)
    img = np.asarray(PIL.open(tmp_path / "s.png").convert("RGB"))
    # the figure hangs below its pin, where flat ground at y = 0 would have been filled in
    lowest = min(float(scene.nodes[f][:, 1].min()) for f in lay.frames[0])
    assert lowest < -1.0
    x = float(scene.nodes[lay.frames[0][0]][:, 0].min()) - 0.2
    assert is_sky(rgb_at(img, *lay.to_pixel(0, x, -0.5)))
    pin = rgb_at(img, *lay.to_pixel(0, 0.0, 0.0))
    assert np.abs(pin - np.array([107, 90, 72])).max() < 40, "the pivot is marked"
    assert player.player_data(m, ghosts=0)["terrain"] is None


def test_the_gymnast_is_drawn_with_a_head_and_the_others_without():
    from tumble.render.scene import HEAD, cosmetic_head

    g = tumble.plan("gymnast-kip-up", seed=1, trials=200)
    sc = Scene.of(g.motion)
    assert sc.head is not None and sc.head.shape == (len(g.motion.t), 3)
    d = g.motion.figure.to_dict()
    trunk = next(link for link in d["links"] if link["name"] == "trunk")
    r = HEAD * trunk["length"]
    assert np.allclose(sc.head[:, 2], r)
    # the circle sits just inside the top of the head: its centre is r from the point `head`
    top = g.motion.point("head")
    assert np.allclose(np.hypot(*(sc.head[:, :2] - top).T), r, atol=1e-9)
    for name in ("flip", "luxo-gaps"):
        m = tumble.plan(name, seconds=0.4, seed=1).motion
        assert cosmetic_head(Skeleton.from_figure(m.figure), m.figure, m.q) is None
    # the player carries it for its canvas, and none for Luxo
    assert len(player.player_data(g.motion)["head"]) == 3 * len(g.motion.t)
    assert player.player_data(m)["head"] is None
