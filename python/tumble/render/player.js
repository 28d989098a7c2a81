// tumble's motion player: draws the embedded motion on a canvas and plays it. No network, no
// eval; every string from the data is set with textContent. window.player drives it from tests.
(function () {
  "use strict";

  const D = JSON.parse(document.getElementById("tumble-data").textContent);
  const $ = (id) => document.getElementById(id);
  const COLOR = {
    sky: "#f7f9fc", figure: "#1b2a41", contact: "#e03a2f", com: "#1f9e89", groundLine: "#6b5a48", push: "#f08c00",
    groundFill: "#e8e0d2", tick: "#b3a58f", text: "#333333", explored: "#3d7dd8", pruned: "#e4572e",
    commanded: "#e4572e", actual: "#1b2a41", grid: "#e3e6eb", figureLight: "#a9b4c4",
  };
  const SPEEDS = [0.1, 0.25, 0.5, 1, 2, 4];

  const F = D.t.length;
  const SK = D.skeleton;
  const N = SK.n;
  const C = SK.contact.length;
  const T0 = D.t[0];
  const T1 = D.t[F - 1];
  const DURATION = T1 - T0;

  const st = { frame: 0, time: T0, playing: false, speed: 1, loop: true, ghosts: true, trail: true };
  let last = null;
  let dirty = true;
  let hoverText = null;

  // ---- data access ------------------------------------------------------------------------
  function node(f, k) { const i = (f * N + k) * 2; return [D.nodes[i], D.nodes[i + 1]]; }
  function com(f) { return [D.com[2 * f], D.com[2 * f + 1]]; }
  function inContact(f, i) { return D.contact[f * C + i] === 1; }

  function nearestFrame(t) {
    let lo = 0, hi = F - 1;
    if (t <= D.t[0]) return 0;
    if (t >= D.t[hi]) return hi;
    while (hi - lo > 1) { const mid = (lo + hi) >> 1; if (D.t[mid] <= t) lo = mid; else hi = mid; }
    return (t - D.t[lo] <= D.t[hi] - t) ? lo : hi;
  }

  function stageAt(t) {
    const s = D.stage_starts;
    let k = 0;
    for (let i = 0; i < s.length; i++) if (s[i] <= t + 1e-9) k = i;
    return k;
  }

  function terrainHeight(x) {
    const p = D.terrain.points;
    if (x <= p[0][0]) return p[0][1];
    if (x >= p[p.length - 1][0]) return p[p.length - 1][1];
    for (let i = 0; i + 1 < p.length; i++) {
      const a = p[i], b = p[i + 1];
      if (x >= a[0] && x < b[0]) return a[1] + (b[1] - a[1]) * (x - a[0]) / (b[0] - a[0]);
    }
    return p[p.length - 1][1];
  }

  // ---- camera -----------------------------------------------------------------------------
  const view = $("view");
  const vctx = view.getContext("2d");
  const plotCanvas = $("plot");
  const pctx = plotCanvas.getContext("2d");
  const cam = { w: 0, h: 0, scale: 1, left: new Float64Array(F), bottom: D.view.ylo };
  const HEADER = 34;

  const smoothX = (function () {
    const k = Math.max(1, Math.round(D.fps));
    const out = new Float64Array(F);
    let sum = 0;
    const xs = new Float64Array(F);
    for (let f = 0; f < F; f++) xs[f] = D.com[2 * f];
    const at = (i) => xs[Math.min(F - 1, Math.max(0, i))];
    for (let i = -(k >> 1); i < k - (k >> 1); i++) sum += at(i);
    for (let f = 0; f < F; f++) {
      out[f] = sum / k;
      sum += at(f + k - (k >> 1)) - at(f - (k >> 1));
    }
    return out;
  })();

  function layout() {
    const dpr = window.devicePixelRatio || 1;
    for (const c of [view, plotCanvas]) {
      const w = Math.max(1, Math.round(c.clientWidth)), h = Math.max(1, Math.round(c.clientHeight));
      c.width = Math.round(w * dpr); c.height = Math.round(h * dpr);
      c.getContext("2d").setTransform(dpr, 0, 0, dpr, 0, 0);
    }
    cam.w = view.clientWidth; cam.h = view.clientHeight;
    cam.scale = (cam.h - HEADER) / (D.view.yhi - D.view.ylo);
    const vw = cam.w / cam.scale;
    const x0 = D.view.xlo, x1 = D.view.xhi;
    for (let f = 0; f < F; f++) {
      let c = 0.5 * (x0 + x1);
      if (x1 - x0 > vw) c = Math.min(Math.max(smoothX[f], x0 + 0.5 * vw), x1 - 0.5 * vw);
      cam.left[f] = c - 0.5 * vw;
    }
    dirty = true;
  }

  function toCanvas(x, y, f) {
    const fr = f === undefined ? st.frame : f;
    return [(x - cam.left[fr]) * cam.scale, cam.h - (y - cam.bottom) * cam.scale];
  }

  // ---- ghosts -----------------------------------------------------------------------------
  const G = D.ghosts;
  function visibleGhosts() {
    if (!G || !st.ghosts) return [];
    const t = st.time;
    const w = G.windows.find((win) => win.t0 !== null && t >= win.t0 - 1e-9 && t < win.t1 - 1e-9) ||
      (t >= T1 - 1e-9 ? G.windows[G.windows.length - 1] : null);
    if (!w) return [];
    return G.branches.filter((b) => b.depth === w.depth);
  }
  function currentWindow() {
    if (!G) return null;
    const t = st.time;
    return G.windows.find((win) => win.t0 !== null && t >= win.t0 - 1e-9 && t < win.t1 - 1e-9) || null;
  }
  function ghostSample(b) {
    const s = (st.time - b.t0) / G.sample;
    return Math.max(0, Math.min(b.nodes.length - 1, Math.round(s)));
  }
  function ghostPaths(b) {  // canvas polylines: the figure's free ends and the nodes a clause names
    const paths = [];
    const keys = SK.tips.concat((b.marks || []).filter((k) => SK.tips.indexOf(k) < 0));
    for (const k of keys) {
      const pts = [];
      for (const row of b.nodes) pts.push(toCanvas(row[2 * k], row[2 * k + 1]));
      paths.push(pts);
    }
    return paths;
  }

  // ---- drawing ----------------------------------------------------------------------------
  function drawGround(ctx, f) {
    if (!D.terrain) {  // a figure without contact points: no ground, only its pivot if pinned
      if (D.pin) {
        const [u, v] = toCanvas(D.pin[0], D.pin[1], f);
        ctx.fillStyle = COLOR.groundLine;
        ctx.beginPath(); ctx.moveTo(u, v); ctx.lineTo(u - 8, v + 13); ctx.lineTo(u + 8, v + 13); ctx.closePath(); ctx.fill();
      }
      return;
    }
    const x0 = cam.left[f] - 0.2, x1 = cam.left[f] + cam.w / cam.scale + 0.2;
    const pts = [[x0, terrainHeight(x0)]];
    for (const p of D.terrain.points) if (p[0] > x0 && p[0] < x1) pts.push(p);
    pts.push([x1, terrainHeight(x1)]);
    ctx.beginPath();
    pts.forEach((p, i) => { const [u, v] = toCanvas(p[0], p[1], f); if (i) ctx.lineTo(u, v); else ctx.moveTo(u, v); });
    ctx.lineTo(cam.w + 10, cam.h + 10); ctx.lineTo(-10, cam.h + 10); ctx.closePath();
    ctx.fillStyle = COLOR.groundFill; ctx.fill();
    ctx.beginPath();
    pts.forEach((p, i) => { const [u, v] = toCanvas(p[0], p[1], f); if (i) ctx.lineTo(u, v); else ctx.moveTo(u, v); });
    ctx.strokeStyle = COLOR.groundLine; ctx.lineWidth = 1.5; ctx.stroke();
    ctx.fillStyle = COLOR.tick; ctx.font = "10px system-ui, sans-serif"; ctx.textAlign = "center";
    for (let x = Math.ceil(x0); x <= Math.floor(x1); x++) {
      const h = terrainHeight(x);
      const [u, v] = toCanvas(x, h, f);
      ctx.fillRect(u - 0.5, v, 1, 7);
      ctx.fillText(x + " m", u, v + 18);
    }
  }

  // a MuJoCo model's geoms, projected on the x-z plane: each outline turned by its link's frame
  const SH = D.shapes;
  const HIDE = new Set(SH ? SH.hide_nodes : []);
  function drawShapes(ctx, f) {
    if (!SH) return;
    ctx.fillStyle = COLOR.figureLight; ctx.strokeStyle = COLOR.figure; ctx.lineWidth = 1.5;
    SH.links.forEach((link, s) => {
      const i = 3 * (f * SH.nlinks + link);
      const x0 = SH.frames[i], y0 = SH.frames[i + 1], c = Math.cos(SH.frames[i + 2]), sn = Math.sin(SH.frames[i + 2]);
      const pts = SH.outlines[s];
      ctx.beginPath();
      for (let k = 0; k < pts.length; k += 2) {
        const [u, v] = toCanvas(x0 + c * pts[k] - sn * pts[k + 1], y0 + sn * pts[k] + c * pts[k + 1], f);
        if (k) ctx.lineTo(u, v); else ctx.moveTo(u, v);
      }
      ctx.closePath(); ctx.fill(); ctx.stroke();
    });
  }

  function drawFigure(ctx, f, nodesOf, color, width, alpha) {
    ctx.globalAlpha = alpha;
    ctx.strokeStyle = color; ctx.fillStyle = color; ctx.lineWidth = width; ctx.lineCap = "round";
    ctx.beginPath();
    for (const [a, b] of SK.segments) {
      if (HIDE.has(a) || HIDE.has(b)) continue;  // a model's capsule ends: drawn as its shapes
      const pa = nodesOf(a), pb = nodesOf(b);
      const [ua, va] = toCanvas(pa[0], pa[1], f), [ub, vb] = toCanvas(pb[0], pb[1], f);
      ctx.moveTo(ua, va); ctx.lineTo(ub, vb);
    }
    ctx.stroke();
    ctx.globalAlpha = 1;
  }

  // A tracked motion's pushes: an arrow into the centre of mass from the side it came from,
  // its length growing with the impulse, shown while the push lasts and fading for 0.4 s after.
  function drawPushes(ctx, cu, cv) {
    for (const p of (D.pushes || [])) {
      const age = st.time - p.t;
      if (age < 0 || age > p.seconds + 0.4) continue;
      const alpha = age <= p.seconds ? 1 : 1 - (age - p.seconds) / 0.4;
      const dir = p.impulse > 0 ? 1 : -1;
      const len = Math.min(160, 40 + 2.5 * Math.abs(p.impulse));
      const tail = cu - dir * (len + 10), tip = cu - dir * 10;
      ctx.save();
      ctx.globalAlpha = alpha; ctx.strokeStyle = COLOR.push; ctx.fillStyle = COLOR.push; ctx.lineWidth = 4;
      ctx.beginPath(); ctx.moveTo(tail, cv); ctx.lineTo(tip - dir * 10, cv); ctx.stroke();
      ctx.beginPath(); ctx.moveTo(tip, cv); ctx.lineTo(tip - dir * 14, cv - 8); ctx.lineTo(tip - dir * 14, cv + 8); ctx.closePath(); ctx.fill();
      ctx.font = "12px sans-serif"; ctx.textAlign = "center";
      ctx.fillText(`${Math.abs(p.impulse).toFixed(0)} N s`, (tail + tip) / 2, cv - 10);
      ctx.restore();
    }
  }

  function drawView() {
    const ctx = vctx, f = st.frame;
    ctx.clearRect(0, 0, cam.w, cam.h);
    ctx.fillStyle = COLOR.sky; ctx.fillRect(0, 0, cam.w, cam.h);
    drawGround(ctx, f);

    if (st.trail) {  // the centre of mass over the last second
      const k0 = nearestFrame(st.time - 1.0);
      ctx.beginPath();
      for (let k = k0; k <= f; k++) {
        const [u, v] = toCanvas(D.com[2 * k], D.com[2 * k + 1], f);
        if (k === k0) ctx.moveTo(u, v); else ctx.lineTo(u, v);
      }
      ctx.strokeStyle = COLOR.com; ctx.globalAlpha = 0.45; ctx.lineWidth = 1.5; ctx.stroke(); ctx.globalAlpha = 1;
    }

    for (const b of visibleGhosts()) {
      const col = b.kind === "pruned" ? COLOR.pruned : COLOR.explored;
      ctx.strokeStyle = col; ctx.lineWidth = 1.2; ctx.globalAlpha = b.sibling ? 0.5 : 0.28;
      for (const pts of ghostPaths(b)) {
        ctx.beginPath();
        pts.forEach((p, i) => (i ? ctx.lineTo(p[0], p[1]) : ctx.moveTo(p[0], p[1])));
        ctx.stroke();
      }
      const row = b.nodes[ghostSample(b)];
      drawFigure(ctx, f, (k) => [row[2 * k], row[2 * k + 1]], col, 2.5, b.sibling ? 0.35 : 0.2);
      if (b.kind === "pruned") {  // a cross where the clause fired
        const endRow = b.nodes[b.nodes.length - 1];
        ctx.globalAlpha = 0.8; ctx.strokeStyle = COLOR.pruned; ctx.lineWidth = 1.5;
        for (const k of (b.marks.length ? b.marks : [N - 1])) {
          const [u, v] = toCanvas(endRow[2 * k], endRow[2 * k + 1]);
          ctx.beginPath(); ctx.moveTo(u - 4, v - 4); ctx.lineTo(u + 4, v + 4); ctx.moveTo(u + 4, v - 4); ctx.lineTo(u - 4, v + 4); ctx.stroke();
        }
        ctx.globalAlpha = 1;
      }
    }

    drawShapes(ctx, f);
    drawFigure(ctx, f, (k) => node(f, k), COLOR.figure, SH ? 2.5 : 4, 1);
    if (D.foot) {
      const i = 4 * f;
      const [ua, va] = toCanvas(D.foot[i], D.foot[i + 1]), [ub, vb] = toCanvas(D.foot[i + 2], D.foot[i + 3]);
      ctx.strokeStyle = COLOR.figure; ctx.lineWidth = 4; ctx.lineCap = "round";
      ctx.beginPath(); ctx.moveTo(ua, va); ctx.lineTo(ub, vb); ctx.stroke();
    }
    if (D.head) {  // the cosmetic head: centre and radius per frame
      const i = 3 * f;
      const [hu, hv] = toCanvas(D.head[i], D.head[i + 1]), [hu2] = toCanvas(D.head[i] + D.head[i + 2], D.head[i + 1]);
      ctx.beginPath(); ctx.arc(hu, hv, Math.abs(hu2 - hu), 0, 2 * Math.PI);
      ctx.fillStyle = COLOR.sky; ctx.fill();
      ctx.strokeStyle = COLOR.figure; ctx.lineWidth = 3; ctx.stroke();
    }
    ctx.fillStyle = COLOR.figure;
    for (let k = 0; k < N; k++) {
      if (HIDE.has(k)) continue;
      const [u, v] = toCanvas(...node(f, k));
      ctx.beginPath(); ctx.arc(u, v, 3.2, 0, 2 * Math.PI); ctx.fill();
    }
    for (let i = 0; i < C; i++) {
      // a model's many capsule-end points: only those touching the floor are marked
      if (SH && !inContact(f, i)) continue;
      const [u, v] = toCanvas(...node(f, SK.contact[i]));
      ctx.beginPath(); ctx.arc(u, v, 6, 0, 2 * Math.PI);
      if (inContact(f, i)) {
        ctx.save(); ctx.shadowColor = COLOR.contact; ctx.shadowBlur = 10;
        ctx.fillStyle = COLOR.contact; ctx.fill(); ctx.restore();
      } else {
        ctx.strokeStyle = "rgba(224, 58, 47, 0.35)"; ctx.lineWidth = 1.2; ctx.stroke();
      }
    }
    const [cu, cv] = toCanvas(...com(f));
    drawPushes(ctx, cu, cv);
    ctx.beginPath(); ctx.arc(cu, cv, 6, 0, 2 * Math.PI); ctx.fillStyle = "#ffffff"; ctx.fill();
    ctx.strokeStyle = COLOR.com; ctx.lineWidth = 1.5; ctx.stroke();
    ctx.fillStyle = COLOR.com;
    for (const a of [0, Math.PI]) {
      ctx.beginPath(); ctx.moveTo(cu, cv); ctx.arc(cu, cv, 6, a - Math.PI / 2, a); ctx.closePath(); ctx.fill();
    }

    ctx.fillStyle = "rgba(255, 255, 255, 0.9)"; ctx.fillRect(0, 0, cam.w, HEADER - 6);
    ctx.fillStyle = COLOR.text; ctx.textAlign = "left"; ctx.font = "600 15px system-ui, sans-serif";
    ctx.fillText("t = " + (st.time - T0).toFixed(2) + " s", 10, 19);
    ctx.font = "12px system-ui, sans-serif"; ctx.fillStyle = "#6b7280";
    ctx.fillText("stage " + (stageAt(st.time) + 1) + " of " + Math.max(1, D.stage_starts.length) +
      (st.speed !== 1 ? "   \u00b7   " + st.speed + "\u00d7" : ""), 110, 19);
  }

  function drawPlot() {
    const ctx = pctx, W = plotCanvas.clientWidth, H = plotCanvas.clientHeight;
    const L = 44, R = 12, TOP = 10, B = 22;
    ctx.clearRect(0, 0, W, H);
    const ins = D.inputs;
    let lo = Infinity, hi = -Infinity;
    for (const arr of ins.targets.concat(ins.actual)) for (const v of arr) { if (v < lo) lo = v; if (v > hi) hi = v; }
    if (!isFinite(lo)) { lo = -1; hi = 1; }
    if (hi - lo < 1e-6) { lo -= 1; hi += 1; }
    const pad = 0.08 * (hi - lo); lo -= pad; hi += pad;
    const X = (t) => L + (t - T0) / Math.max(DURATION, 1e-9) * (W - L - R);
    const Y = (v) => TOP + (hi - v) / (hi - lo) * (H - TOP - B);
    ctx.strokeStyle = COLOR.grid; ctx.lineWidth = 1;
    ctx.beginPath();
    for (const s of D.stage_starts) { ctx.moveTo(Math.round(X(s)) + 0.5, TOP); ctx.lineTo(Math.round(X(s)) + 0.5, H - B); }
    ctx.stroke();
    ctx.fillStyle = "#6b7280"; ctx.font = "10px system-ui, sans-serif"; ctx.textAlign = "right";
    const step = niceStep((hi - lo) / 4);
    for (let v = Math.ceil(lo / step) * step; v <= hi; v += step) {
      ctx.fillText(v.toFixed(step < 1 ? 1 : 0), L - 5, Y(v) + 3);
      ctx.fillRect(L - 3, Math.round(Y(v)), 3, 1);
    }
    ctx.textAlign = "center";
    const ts = niceStep(DURATION / 8 || 1);
    for (let t = 0; t <= DURATION + 1e-9; t += ts) ctx.fillText(t.toFixed(ts < 1 ? 1 : 0) + " s", X(T0 + t), H - 6);
    ctx.save(); ctx.translate(11, (TOP + H - B) / 2); ctx.rotate(-Math.PI / 2);
    ctx.fillText("rad", 0, 0); ctx.restore();

    const w = currentWindow();
    if (w && st.ghosts) {  // the inputs tried at this stage
      for (const b of G.branches) {
        if (b.depth !== w.depth || !b.u) continue;
        ctx.strokeStyle = b.kind === "pruned" ? COLOR.pruned : COLOR.explored;
        ctx.globalAlpha = 0.45; ctx.lineWidth = 1.5;
        ctx.beginPath();
        for (const u of b.u) { ctx.moveTo(X(w.t0), Y(u)); ctx.lineTo(X(w.t1), Y(u)); }
        ctx.stroke();
      }
      ctx.globalAlpha = 1;
    }
    const HUES = [[COLOR.commanded, COLOR.actual], ["#f4a261", "#2a9d8f"], ["#9b5de5", "#6b7280"]];
    ins.targets.forEach((arr, j) => {
      const [cmd, act_col] = HUES[j % HUES.length];
      ctx.strokeStyle = cmd; ctx.lineWidth = 1.5; ctx.beginPath();
      for (let f = 0; f < F; f++) {
        const u = X(D.t[f]), v = Y(arr[f]);
        if (f === 0) ctx.moveTo(u, v); else { ctx.lineTo(u, Y(arr[f - 1])); ctx.lineTo(u, v); }
      }
      ctx.stroke();
      const act = ins.actual[j];
      ctx.strokeStyle = act_col; ctx.lineWidth = 1.2; ctx.beginPath();
      for (let f = 0; f < F; f++) { const u = X(D.t[f]), v = Y(act[f]); if (f) ctx.lineTo(u, v); else ctx.moveTo(u, v); }
      ctx.stroke();
    });
    const cx = X(st.time);
    ctx.strokeStyle = "#111827"; ctx.lineWidth = 1; ctx.beginPath();
    ctx.moveTo(Math.round(cx) + 0.5, TOP - 4); ctx.lineTo(Math.round(cx) + 0.5, H - B + 2); ctx.stroke();
    ins.actual.forEach((act) => {
      ctx.fillStyle = COLOR.actual; ctx.beginPath(); ctx.arc(cx, Y(act[st.frame]), 3, 0, 2 * Math.PI); ctx.fill();
    });
    plotCanvas._x = X;
  }

  function niceStep(raw) {
    const p = Math.pow(10, Math.floor(Math.log10(raw)));
    for (const m of [1, 2, 5, 10]) if (m * p >= raw) return m * p;
    return 10 * p;
  }

  function updateText() {
    const stage = stageAt(st.time);
    $("clock").textContent = "t = " + (st.time - T0).toFixed(2) + " / " + DURATION.toFixed(2) + " s \u00b7 frame " +
      (st.frame + 1) + " / " + F;
    $("scrub").value = String(st.frame);
    $("play").innerHTML = st.playing ? "&#10073;&#10073;" : "&#9654;";
    $("speed").value = String(st.speed);
    $("loop").checked = st.loop; $("trail").checked = st.trail; $("ghosts").checked = st.ghosts;
    const info = $("ghostinfo");
    if (!G) {
      info.textContent = "This motion was planned without --trace, so the search is not recorded. " +
        "Plan with `tumble plan TASK --trace` to see the branches the planner explored and pruned.";
    } else {
      const w = currentWindow();
      const shown = visibleGhosts();
      const np = shown.filter((b) => b.kind === "pruned").length;
      info.textContent = w
        ? "Stage " + (stage + 1) + " (" + (w.t0 - T0).toFixed(2) + "\u2013" + (w.t1 - T0).toFixed(2) + " s): " +
          w.trials + " trials, " + w.pruned + " pruned. Showing " + shown.length + " (" + np + " pruned) as ghosts; " +
          "the brighter ones start from the figure's own state."
        : "No trials recorded for this time.";
    }
  }

  function render() {
    if (!dirty) return;
    dirty = false;
    drawView(); drawPlot(); updateText();
  }

  // ---- control ----------------------------------------------------------------------------
  function setFrame(f) {
    st.frame = Math.max(0, Math.min(F - 1, f | 0));
    st.time = D.t[st.frame];
    dirty = true;
  }
  function seek(t) {
    st.time = Math.max(T0, Math.min(T1, Number(t)));
    st.frame = nearestFrame(st.time);
    dirty = true;
  }
  function play() { if (st.frame >= F - 1) seek(T0); st.playing = true; last = null; dirty = true; }
  function pause() { st.playing = false; dirty = true; }
  function toggle() { if (st.playing) pause(); else play(); }
  function step(n) { pause(); setFrame(st.frame + n); }
  function stepStage(n) {
    pause();
    const s = D.stage_starts.concat([T1]);
    if (n > 0) { const nx = s.find((x) => x > st.time + 1e-9); seek(nx === undefined ? T1 : nx); }
    else { const pv = s.filter((x) => x < st.time - 1e-9); seek(pv.length ? pv[pv.length - 1] : T0); }
  }
  function setSpeed(s) { st.speed = Number(s) > 0 ? Number(s) : 1; dirty = true; }
  function bumpSpeed(d) {
    const i = SPEEDS.indexOf(st.speed);
    setSpeed(SPEEDS[Math.max(0, Math.min(SPEEDS.length - 1, (i < 0 ? 3 : i) + d))]);
  }

  function tick(now) {
    if (st.playing) {
      if (last !== null) {
        let t = st.time + (now - last) / 1000 * st.speed;
        if (t >= T1) {
          if (st.loop && DURATION > 0) t = T0 + ((t - T0) % DURATION);
          else { t = T1; st.playing = false; }
        }
        st.time = t; st.frame = nearestFrame(t); dirty = true;
      }
      last = now;
    }
    render();
    requestAnimationFrame(tick);
  }

  // ---- the page ---------------------------------------------------------------------------
  function fillMeta() {
    const m = D.meta;
    document.title = m.name + " \u00b7 tumble";
    $("title").textContent = m.name;
    $("subtitle").textContent = m.description || "";
    const dl = $("meta");
    const rows = [
      ["status", m.status], ["figure", m.figure], ["terrain", m.terrain], ["seed", m.seed],
      ["length", DURATION.toFixed(2) + " s, " + D.stage_starts.length + " stages"],
      ["trials", m.trials], ["pruned", Object.entries(m.pruned || {}).map(([k, v]) => k + " " + v).join(", ") || "none"],
      ["servo", m.settings.kp == null && m.settings.kd == null ? "the figure's gains"
        : "kp " + (m.settings.kp ?? "the figure's") + ", kd " + (m.settings.kd ?? "the figure's")],
      ["search", "stage " + m.settings.stage + " s, depth_max " + m.settings.depth_max + ", v_retry " + m.settings.v_retry
        + (m.settings.commit === "best" ? ", whole window" : "")
        + (m.bound_cuts ? "; branch and bound set aside " + m.bound_cuts + " nodes" : "")],
      ["score", m.score],
    ];
    for (const [name, expr] of m.prune) rows.push(["prune " + name, expr]);
    rows.push(["planner", m.planner], ["file", m.file], ["tumble", m.version]);
    for (const [k, v] of rows) {
      if (v === null || v === undefined || v === "") continue;
      const dt = document.createElement("dt"); dt.textContent = k;
      const dd = document.createElement("dd");
      if (k === "score" || k.startsWith("prune ")) { const c = document.createElement("code"); c.textContent = String(v); dd.appendChild(c); }
      else dd.textContent = String(v);
      dl.appendChild(dt); dl.appendChild(dd);
    }
    $("source").textContent = m.source || "";
    if (!G) { $("ghostlabel").style.display = "none"; $("ghostlegend").style.display = "none"; }
  }

  function hoverAt(px, py) {
    let best = null, bestD = 8;
    for (const b of visibleGhosts()) {
      for (const pts of ghostPaths(b)) {
        for (let i = 0; i + 1 < pts.length; i++) {
          const d = segDist(px, py, pts[i], pts[i + 1]);
          if (d < bestD || (d === bestD && best && best.kind !== "pruned" && b.kind === "pruned")) { bestD = d; best = b; }
        }
        if (pts.length === 1) { const d = Math.hypot(px - pts[0][0], py - pts[0][1]); if (d < bestD) { bestD = d; best = b; } }
      }
    }
    if (!best) return null;
    const from = best.sibling ? "from the figure's own state" : "from another node at this depth";
    if (best.kind === "pruned") {
      return "pruned by " + best.clause + ": " + best.expr + "\nat t = " + (best.t1 - T0).toFixed(3) + " s (trial " +
        best.trial + ", " + from + ")\ninput: " + best.input;
    }
    return "explored (trial " + best.trial + ", " + from + ")\ninput: " + best.input +
      (best.score !== null && best.score !== undefined ? "\nscore " + best.score.toFixed(2) : "");
  }
  function segDist(px, py, a, b) {
    const dx = b[0] - a[0], dy = b[1] - a[1];
    const l2 = dx * dx + dy * dy;
    let s = l2 > 0 ? ((px - a[0]) * dx + (py - a[1]) * dy) / l2 : 0;
    s = Math.max(0, Math.min(1, s));
    return Math.hypot(px - a[0] - s * dx, py - a[1] - s * dy);
  }

  function wire() {
    const scrub = $("scrub");
    scrub.max = String(F - 1);
    scrub.addEventListener("input", () => { pause(); setFrame(Number(scrub.value)); });
    $("play").addEventListener("click", toggle);
    $("back").addEventListener("click", () => step(-1));
    $("fwd").addEventListener("click", () => step(1));
    $("speed").addEventListener("change", (e) => setSpeed(e.target.value));
    $("loop").addEventListener("change", (e) => { st.loop = e.target.checked; dirty = true; });
    $("trail").addEventListener("change", (e) => { st.trail = e.target.checked; dirty = true; });
    $("ghosts").addEventListener("change", (e) => { st.ghosts = e.target.checked; dirty = true; });
    const tip = $("tip");
    view.addEventListener("mousemove", (e) => {
      const r = view.getBoundingClientRect();
      const x = e.clientX - r.left, y = e.clientY - r.top;
      hoverText = hoverAt(x, y);
      if (hoverText) {
        tip.textContent = hoverText; tip.style.display = "block";
        tip.style.left = Math.max(0, Math.min(x + 14, cam.w - 340)) + "px";
        tip.style.top = (y > cam.h - 100 ? y - 14 - tip.offsetHeight : y + 14) + "px";
      } else tip.style.display = "none";
    });
    view.addEventListener("mouseleave", () => { tip.style.display = "none"; hoverText = null; });
    view.addEventListener("click", () => view.focus());
    let dragging = false;
    const seekPlot = (e) => {
      const r = plotCanvas.getBoundingClientRect();
      const W = plotCanvas.clientWidth, L = 44, R = 12;
      pause(); seek(T0 + (e.clientX - r.left - L) / (W - L - R) * DURATION);
    };
    plotCanvas.addEventListener("mousedown", (e) => { dragging = true; seekPlot(e); });
    window.addEventListener("mousemove", (e) => { if (dragging) seekPlot(e); });
    window.addEventListener("mouseup", () => { dragging = false; });
    document.addEventListener("keydown", (e) => {
      if (e.target && e.target.tagName === "SELECT") return;
      let used = true;
      switch (e.key) {
        case " ": case "k": toggle(); break;
        case "ArrowLeft": if (e.shiftKey) stepStage(-1); else step(-1); break;
        case "ArrowRight": if (e.shiftKey) stepStage(1); else step(1); break;
        case "Home": pause(); setFrame(0); break;
        case "End": pause(); setFrame(F - 1); break;
        case "-": case "_": bumpSpeed(-1); break;
        case "+": case "=": bumpSpeed(1); break;
        case "g": st.ghosts = !st.ghosts; dirty = true; break;
        case "p": st.trail = !st.trail; dirty = true; break;
        case "l": st.loop = !st.loop; dirty = true; break;
        default: used = false;
      }
      if (used) e.preventDefault();
    });
    window.addEventListener("resize", layout);
  }

  window.player = {
    play, pause, toggle, seek, step, setSpeed,
    seekFrame: setFrame,
    stepStage,
    setGhosts(on) { st.ghosts = !!on; dirty = true; },
    get frame() { return st.frame; },
    get time() { return st.time; },
    get playing() { return st.playing; },
    get speed() { return st.speed; },
    get frames() { return F; },
    get duration() { return DURATION; },
    get hover() { return hoverText; },
    toCanvas(x, y) { return toCanvas(x, y); },
    hoverAt(px, py) { return hoverAt(px, py); },
    ghostsShown() {
      return visibleGhosts().map((b) => ({ trial: b.trial, kind: b.kind, clause: b.clause, sibling: b.sibling,
        paths: ghostPaths(b) }));
    },
    render() { dirty = true; render(); },
    state() {
      const f = st.frame, pts = {}, contact = {};
      SK.names.forEach((n, k) => { if (n) pts[n] = node(f, k); });
      D.skeleton.contact_names.forEach((n, i) => { contact[n] = inContact(f, i); });
      const shown = visibleGhosts();
      return { frame: f, time: st.time, playing: st.playing, speed: st.speed, frames: F, duration: DURATION,
        name: D.meta.name, points: pts, com: com(f), contact, stage: stageAt(st.time), stages: D.stage_starts.length,
        ghosts: { recorded: !!G, shown: shown.length, pruned: shown.filter((b) => b.kind === "pruned").length } };
    },
  };

  fillMeta();
  wire();
  layout();
  render();
  requestAnimationFrame(tick);
  window.player.ready = true;
})();
