"""The HTML player in a real browser: headless Chromium (Debian's ``chromium``, installed by
.ci/run) driven by Playwright, opened from a file:// URL. It loads without console errors, plays,
scrubs, draws the figure where the motion says, shows the search's ghost branches for a traced
plan (with the prune clause on hover), and a task name that tries to inject a script runs
nothing."""

from __future__ import annotations

import math
import os

import numpy as np
import pytest

import tumble

CHROMIUM = "/usr/bin/chromium"
ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
        "--disable-component-update", "--disable-sync", "--no-first-run"]

sync_api = pytest.importorskip("playwright.sync_api")
pytest.importorskip("matplotlib")
if not os.path.exists(CHROMIUM):
    pytest.skip(f"the player tests need Chromium at {CHROMIUM} (.ci/run installs it)", allow_module_level=True)

from tumble.render import player as player_mod  # noqa: E402

FIGURE_RGB = np.array([27, 42, 65])
INJECTION = "</script><script>window.__pwned = 1; alert(1)</script>"


@pytest.fixture(scope="module")
def browser():
    with sync_api.sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, args=ARGS)
        yield b
        b.close()


@pytest.fixture(scope="module")
def traced() -> tumble.Motion:
    """3 s of back-flips planned with a trace (seed 1)."""
    return tumble.plan("flip", seconds=3, seed=1, trace=True).motion


@pytest.fixture(scope="module")
def pages(traced, tmp_path_factory):
    """Player files: the traced motion, the same without its trace, and one whose task name and
    description try to inject scripts."""
    d = tmp_path_factory.mktemp("player")
    plain_meta = {k: v for k, v in traced.meta.items() if k != "trace"}
    plain = tumble.Motion(plain_meta, traced.t, traced.q, traced.qd, traced.targets, traced.contact)
    evil_meta = dict(plain_meta)
    evil_meta["task"] = dict(plain_meta["task"], name=INJECTION,
                             description='<img src=x onerror="window.__pwned = 2"> & \u2028 <!--')
    evil = tumble.Motion(evil_meta, traced.t, traced.q, traced.qd, traced.targets, traced.contact)
    return {
        "traced": player_mod.write_player(traced, d / "traced.html", ghosts=8),
        "plain": player_mod.write_player(plain, d / "plain.html"),
        "evil": player_mod.write_player(evil, d / "evil.html"),
    }


class Opened:
    def __init__(self, page, messages, dialogs):
        self.page, self.messages, self.dialogs = page, messages, dialogs

    def js(self, expr: str):
        return self.page.evaluate(expr)

    def wait_until(self, expr: str, timeout: float = 5.0):
        """Poll ``expr`` until it is truthy (the page's CSP forbids Playwright's eval-based
        wait_for_function)."""
        import time

        end = time.monotonic() + timeout
        while not self.js(expr):
            if time.monotonic() > end:
                raise AssertionError(f"timed out waiting for {expr}")
            self.page.wait_for_timeout(20)

    def errors(self):
        return [m for m in self.messages if m[0] in ("error", "pageerror")]

    def screenshot(self) -> np.ndarray:
        from io import BytesIO

        from PIL import Image

        self.js("player.render()")
        png = self.page.locator("#view").screenshot()
        return np.asarray(Image.open(BytesIO(png)).convert("RGB"))


@pytest.fixture
def open_page(browser):
    contexts = []

    def go(path) -> Opened:
        ctx = browser.new_context(viewport={"width": 1280, "height": 900}, device_scale_factor=1)
        contexts.append(ctx)
        page = ctx.new_page()
        messages, dialogs = [], []
        page.on("console", lambda m: messages.append((m.type, m.text)))
        page.on("pageerror", lambda e: messages.append(("pageerror", str(e))))
        page.on("dialog", lambda dlg: (dialogs.append(dlg.message), dlg.dismiss()))
        page.on("request", lambda r: messages.append(("error", f"fetched {r.url}")) if r.url != page_url else None)
        page_url = path.resolve().as_uri()
        page.goto(page_url)
        opened = Opened(page, messages, dialogs)
        opened.wait_until("window.player !== undefined && window.player.ready === true")
        return opened

    yield go
    for c in contexts:
        c.close()


def test_loads_without_console_errors_and_fetches_nothing(open_page, pages):
    for name in ("traced", "plain"):
        p = open_page(pages[name])
        p.js("player.play()")
        p.page.wait_for_timeout(300)
        p.js("player.seek(player.duration / 2)")
        p.js("player.render()")
        assert p.errors() == [], p.messages
        assert p.dialogs == []


def test_play_advances_time_and_pause_stops_it(open_page, pages, traced):
    p = open_page(pages["traced"])
    assert p.js("player.time") == 0 and p.js("player.playing") is False
    assert p.js("player.frames") == len(traced.t)
    p.js("player.play()")
    p.wait_until("player.time > 0.3")
    assert p.js("player.playing") is True
    p.js("player.pause()")
    t = p.js("player.time")
    p.page.wait_for_timeout(200)
    assert p.js("player.time") == t and p.js("player.playing") is False
    # the keyboard: space plays and pauses, arrows step one frame
    p.js("player.seekFrame(10)")
    p.page.locator("#view").click()
    p.page.keyboard.press("ArrowRight")
    assert p.js("player.frame") == 11
    p.page.keyboard.press("ArrowLeft")
    p.page.keyboard.press("ArrowLeft")
    assert p.js("player.frame") == 9
    p.page.keyboard.press("Space")
    assert p.js("player.playing") is True
    p.page.keyboard.press("Space")
    assert p.js("player.playing") is False
    p.page.keyboard.press("End")
    assert p.js("player.frame") == len(traced.t) - 1
    p.page.keyboard.press("Shift+ArrowLeft")  # back to the last stage's start
    assert p.js("player.time") == pytest.approx(traced.meta["stage_starts"][-1], abs=1e-6)
    p.page.keyboard.press("-")
    assert p.js("player.speed") == 0.5
    p.wait_until("document.getElementById('speed').value === '0.5'")


def test_scrubbing_to_the_middle_shows_the_middle_frame(open_page, pages, traced):
    p = open_page(pages["traced"])
    mid = len(traced.t) // 2
    p.page.locator("#scrub").evaluate(
        "(el, v) => { el.value = String(v); el.dispatchEvent(new Event('input', {bubbles: true})); }", mid)
    s = p.js("player.state()")
    assert s["frame"] == mid and s["time"] == pytest.approx(traced.t[mid])
    for name in ("foot", "joint", "head"):
        np.testing.assert_allclose(s["points"][name], traced.point(name)[mid], atol=1e-4)
    assert s["contact"] == dict(zip(traced.contact_names, map(bool, traced.contact[mid])))
    p.wait_until(f"document.getElementById('clock').textContent.includes('{traced.t[mid]:.2f} / ')")
    assert f"{traced.t[mid]:.2f} / {traced.duration:.2f} s" in p.page.locator("#clock").text_content()
    # and the canvas shows that frame's pose: the middle of the body is inked
    p.js("player.setGhosts(false)")
    img = p.screenshot()
    x, y = 0.5 * (traced.point("joint")[mid] + traced.point("head")[mid])
    u, v = p.js(f"player.toCanvas({x}, {y})")
    assert np.abs(img[int(round(v)), int(round(u))].astype(int) - FIGURE_RGB).max() < 40


def test_the_screenshot_has_the_figure_where_the_motion_says(open_page, pages, traced):
    p = open_page(pages["traced"])
    p.js("player.setGhosts(false)")
    foot, joint, head = (traced.point(n) for n in ("foot", "joint", "head"))
    for f in (0, len(traced.t) // 3, 2 * len(traced.t) // 3):
        p.js(f"player.seekFrame({f})")
        img = p.screenshot()
        h, w, _ = img.shape
        for a, b in ((foot[f], joint[f]), (joint[f], head[f])):
            for s in (0.3, 0.5, 0.7):  # along the leg and the body
                x, y = a + s * (b - a)
                u, v = p.js(f"player.toCanvas({x}, {y})")
                assert 0 <= u < w and 0 <= v < h
                c = img[int(round(v)), int(round(u))].astype(int)
                assert np.abs(c - FIGURE_RGB).max() < 40, (f, s, c)
        # and not where the figure is at another time, a second away
        g = (f + 100) % len(traced.t)
        x, y = 0.5 * (joint[g] + head[g])
        if min(np.hypot(*(np.array([x, y]) - (joint[f] + s * (head[f] - joint[f])))) for s in np.linspace(0, 1, 21)) > 0.3:
            u, v = p.js(f"player.toCanvas({x}, {y})")
            c = img[int(round(v)), int(round(u))].astype(int)
            assert np.abs(c - FIGURE_RGB).max() > 60, (f, g, c)


def test_ghost_branches_appear_with_a_trace(open_page, pages, traced):
    p = open_page(pages["traced"])
    clauses = set(traced.meta["task"]["prune"])
    found = None
    for t in np.arange(0.1, traced.duration, 0.2):  # a stage whose ghosts include a pruned one
        p.js(f"player.seek({t})")
        shown = p.js("player.ghostsShown()")
        assert len(shown) <= 8
        pruned = [g for g in shown if g["kind"] == "pruned"]
        if pruned:
            found = (t, shown, pruned[0])
            break
    assert found, "some stage shows a pruned branch"
    t, shown, branch = found
    assert branch["clause"] in clauses
    # the ghosts are drawn: switching them off changes the pixels on a ghost's path
    u, v = branch["paths"][0][len(branch["paths"][0]) // 2]
    with_ghosts = p.screenshot()
    p.js("player.setGhosts(false)")
    without = p.screenshot()
    assert np.abs(with_ghosts.astype(int) - without.astype(int)).sum() > 0
    p.js("player.setGhosts(true)")
    assert p.js("player.state().ghosts.shown") == len(shown)
    # hovering a pruned branch's path tells which clause killed it
    text = None
    for k in range(len(branch["paths"][0])):
        u, v = branch["paths"][0][k]
        box = p.page.locator("#view").bounding_box()
        p.page.mouse.move(box["x"] + u, box["y"] + v)
        text = p.js("player.hover")
        if text and text.startswith("pruned by " + branch["clause"]):
            break
    assert text and text.startswith("pruned by " + branch["clause"]), text
    assert p.page.locator("#tip").is_visible()
    assert branch["clause"] in p.page.locator("#tip").text_content()
    assert p.errors() == []


def test_without_a_trace_there_are_no_ghosts(open_page, pages, traced):
    p = open_page(pages["plain"])
    p.js(f"player.seek({traced.duration / 2})")
    assert p.js("player.ghostsShown()") == []
    assert p.js("player.state().ghosts.recorded") is False
    assert "--trace" in p.page.locator("#ghostinfo").text_content()


def test_a_script_in_the_task_name_runs_nothing(open_page, pages):
    p = open_page(pages["evil"])
    p.js("player.play()")
    p.page.wait_for_timeout(200)
    assert p.dialogs == []
    assert p.js("window.__pwned === undefined")
    assert p.page.locator("#title").text_content() == INJECTION
    assert p.js("document.title").startswith(INJECTION)
    assert p.page.locator("#subtitle").text_content().startswith('<img src=x onerror="window.__pwned = 2">')
    assert p.js("document.querySelectorAll('script').length") == 2
    assert p.js("document.querySelectorAll('img').length") == 0
    assert p.errors() == []


def test_metadata_and_inputs_plot_are_shown(open_page, pages, traced):
    p = open_page(pages["traced"])
    meta = p.page.locator("#meta").text_content()
    for needed in ("complete", "acrobot", "kp 200", "joint.y < 0.2", "head.y < 0.4", str(traced.stats["trials"])):
        assert needed in meta, needed
    # clicking the plot seeks to the time under the pointer
    box = p.page.locator("#plot").bounding_box()
    left, right = 44, 12
    p.page.mouse.click(box["x"] + left + 0.5 * (box["width"] - left - right), box["y"] + box["height"] / 2)
    assert p.js("player.time") == pytest.approx(traced.duration / 2, abs=0.02)
    assert math.isclose(p.js("player.time"), traced.t[p.js("player.frame")], abs_tol=0.006)


@pytest.fixture(scope="module")
def luxo_page(tmp_path_factory):
    """Luxo across the one-pit course, planned with a trace (seed 1), in the player."""
    m = tumble.plan("luxo-gap", seed=1, trace=True).motion
    return m, player_mod.write_player(m, tmp_path_factory.mktemp("luxo") / "luxo.html", ghosts=8)


def test_a_luxo_course_shows_its_terrain_jumps_and_ghosts(open_page, luxo_page):
    motion, path = luxo_page
    p = open_page(path)
    p.js("player.setGhosts(false)")
    p.js("player.seekFrame(0)")
    img = p.screenshot()
    ground = np.array([0xe8, 0xe0, 0xd2])

    def pixel(x, y):
        u, v = p.js(f"player.toCanvas({x}, {y})")
        return img[int(round(v)), int(round(u))].astype(int)

    # the ground before the pit is filled, the pit (x 1.5 to 1.82) is open sky
    assert np.abs(pixel(1.0, -0.2) - ground).max() < 12
    assert np.abs(pixel(1.66, -0.2) - ground).max() > 12
    # the lamp stands at the start: the middle of its leg is drawn in the figure's colour
    hip = motion.point("belly")[0]
    nape = motion.point("nape")[0]
    assert np.abs(pixel(*(0.5 * (hip + nape))) - FIGURE_RGB).max() < 40
    # every stage is one jump of the search; a stage shows the jumps it tried, some pruned by falls
    assert p.js("player.state().stages") == len(motion.meta["stage_starts"])
    p.js("player.setGhosts(true)")
    kinds = set()
    for t in motion.meta["stage_starts"]:
        p.js(f"player.seek({t + 0.05})")
        for g in p.js("player.ghostsShown()"):
            kinds.add(g["kind"])
            if g["kind"] == "pruned":
                assert g["clause"] in ("fall", "tilted", "pit")
    assert kinds == {"explored", "pruned"}
    assert "whole window" in p.page.locator("#meta").text_content()
    assert p.errors() == []


def test_a_tracked_motion_shows_its_pushes_as_arrows(open_page, tmp_path):
    r = tumble.track("forward-flip", seconds=4, seed=1, push=15)
    assert r.pushes
    p = open_page(player_mod.write_player(r.motion, tmp_path / "tracked.html"))
    orange = np.array([240, 140, 0])

    def orange_pixels(t: float) -> int:
        k = int(round(t * r.motion.fps))
        p.page.locator("#scrub").evaluate(
            "(el, v) => { el.value = String(v); el.dispatchEvent(new Event('input', {bubbles: true})); }", k)
        img = p.screenshot().astype(int)
        return int((np.abs(img - orange).max(axis=2) < 40).sum())

    push = r.pushes[0]
    assert orange_pixels(push["t"] + 0.02) > 100
    before = push["t"] - 0.3
    if before > 0 and not any(abs(q["t"] - before) < 0.5 for q in r.pushes[1:]):
        assert orange_pixels(before) == 0
    assert not p.errors()
