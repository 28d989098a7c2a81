"""The reproduction report: Markdown and HTML pages (pictures beside them as PNGs), the numbers
of every run as JSON, and the first seed's motions."""

from __future__ import annotations

import html
import json
import platform
from datetime import datetime, timezone
from pathlib import Path

from tumble.experiments.registry import Claim, Context, Experiment, Outcome
from tumble.resources import write_atomic

VERDICT = {True: "yes", False: "NO", None: "not checked"}


def claims_of(done: list[tuple[Experiment, Outcome, float]]) -> list[Claim]:
    return [c for _, out, _ in done for c in out.claims]


def _md_cell(s: str) -> str:
    return s.replace("|", "\\|").replace("\n", " ")


def _md_table(header: list[str], rows: list[list[str]]) -> list[str]:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(_md_cell(c) for c in r) + " |" for r in rows]
    return lines


def _claim_rows(claims: list[Claim]) -> list[list[str]]:
    return [[c.section, c.claim, c.measured, c.floor, VERDICT[c.holds]] for c in claims]


CLAIM_HEADER = ["§", "claim of the paper", "what we measured", "test", "holds"]


def header_facts(ctx: Context, command: str, seconds: float) -> list[tuple[str, str]]:
    import tumble

    return [
        ("command", command),
        ("run", "QUICK (fewer seeds, shorter motions, count floors scaled to the length): not the reproduction"
         if ctx.quick else "full"),
        ("seeds", ", ".join(map(str, ctx.seeds))),
        ("tumble", tumble.__version__),
        ("machine", f"{platform.machine()}, Python {platform.python_version()}"),
        ("finished", datetime.now(timezone.utc).strftime("%Y-%m-%d %H:%M UTC")),
        ("wall time", f"{seconds:.0f} s"),
    ]


def markdown(ctx: Context, done, command: str, seconds: float) -> str:
    claims = claims_of(done)
    held = sum(c.holds is True for c in claims)
    lines = ["# Reproducing Huang & van de Panne (1996), Sections 4 and 5", ""]
    lines += [f"- **{k}**: {v}" for k, v in header_facts(ctx, command, seconds)]
    lines += ["", f"**{held} of {len(claims)} claims hold.** docs/reproduction.md says what each row checks; "
              "docs/analysis.md defines flights, somersaults, cartwheels and hops.", "", "## Claims", ""]
    lines += _md_table(CLAIM_HEADER, _claim_rows(claims))
    differ = [c for c in claims if c.holds is False]
    if differ:
        lines += ["", "### Where we differ from the paper", ""]
        lines += [f"- {c.claim}: {c.measured}." + (f" {c.note}" if c.note else "") for c in differ]
    noted = [c for c in claims if c.note and c.holds is not False]
    if noted:
        lines += ["", "### Notes on the rows", ""]
        lines += [f"- {c.claim}: {c.note}" for c in noted]
    for e, out, secs in done:
        if not (out.tables or out.figures or out.notes):
            continue
        lines += ["", f"## {e.title}", ""]
        for t in out.tables:
            lines += [f"**{t.title}**", ""] + _md_table(t.header, t.rows) + ([""] + [t.note] if t.note else []) + [""]
        for f in out.figures:
            lines += [f"![{f.title}]({f.path.name})", "", f"*{f.title}.* {f.caption}", ""]
        lines += [n + "\n" for n in out.notes]
    return "\n".join(lines).rstrip() + "\n"


CSS = """
body { font: 15px/1.45 system-ui, sans-serif; color: #222; max-width: 1100px; margin: 2em auto; padding: 0 1em; }
table { border-collapse: collapse; margin: 0.6em 0 1.2em; font-size: 13.5px; }
th, td { border: 1px solid #d5d9e0; padding: 4px 8px; vertical-align: top; text-align: left; }
th { background: #f2f4f7; }
td.yes { background: #e5f5ea; font-weight: 600; } td.NO { background: #fde7e4; font-weight: 600; }
figure { margin: 1em 0 1.8em; } figure img { max-width: 100%; border: 1px solid #e3e6eb; }
figcaption { font-size: 13px; color: #555; } code { background: #f2f4f7; padding: 0 3px; }
pre { white-space: pre-wrap; font: 14px/1.45 system-ui, sans-serif; }
"""


def _html_table(header: list[str], rows: list[list[str]], verdict_col: int | None = None) -> str:
    out = ["<table><tr>" + "".join(f"<th>{html.escape(h)}</th>" for h in header) + "</tr>"]
    for r in rows:
        cells = []
        for i, c in enumerate(r):
            cls = f' class="{html.escape(c)}"' if i == verdict_col else ""
            cells.append(f"<td{cls}>{html.escape(c)}</td>")
        out.append("<tr>" + "".join(cells) + "</tr>")
    return "\n".join(out) + "</table>"


def html_page(ctx: Context, done, command: str, seconds: float) -> str:
    claims = claims_of(done)
    held = sum(c.holds is True for c in claims)
    parts = [f"<!doctype html><html><head><meta charset='utf-8'><title>tumble: reproduction report</title>"
             f"<style>{CSS}</style></head><body>",
             "<h1>Reproducing Huang &amp; van de Panne (1996), Sections 4 and 5</h1><ul>"]
    parts += [f"<li><b>{html.escape(k)}</b>: {html.escape(v)}</li>" for k, v in header_facts(ctx, command, seconds)]
    parts += ["</ul>", f"<p><b>{held} of {len(claims)} claims hold.</b> docs/reproduction.md says what each row "
              "checks; docs/analysis.md defines flights, somersaults, cartwheels and hops.</p>", "<h2>Claims</h2>",
              _html_table(CLAIM_HEADER, _claim_rows(claims), verdict_col=4)]
    differ = [c for c in claims if c.holds is False]
    if differ:
        parts.append("<h3>Where we differ from the paper</h3><ul>")
        parts += [f"<li>{html.escape(c.claim)}: {html.escape(c.measured)}. {html.escape(c.note)}</li>" for c in differ]
        parts.append("</ul>")
    noted = [c for c in claims if c.note and c.holds is not False]
    if noted:
        parts.append("<h3>Notes on the rows</h3><ul>")
        parts += [f"<li>{html.escape(c.claim)}: {html.escape(c.note)}</li>" for c in noted]
        parts.append("</ul>")
    for e, out, secs in done:
        if not (out.tables or out.figures or out.notes):
            continue
        parts.append(f"<h2>{html.escape(e.title)}</h2>")
        for t in out.tables:
            parts.append(f"<p><b>{html.escape(t.title)}</b></p>" + _html_table(t.header, t.rows))
            if t.note:
                parts.append(f"<p>{html.escape(t.note)}</p>")
        for f in out.figures:
            parts.append(f"<figure><img src='{html.escape(f.path.name)}' alt='{html.escape(f.title)}'>"
                         f"<figcaption><b>{html.escape(f.title)}.</b> {html.escape(f.caption)}</figcaption></figure>")
        parts += [f"<pre>{html.escape(n)}</pre>" for n in out.notes]
    parts.append("</body></html>")
    return "\n".join(parts) + "\n"


def results(ctx: Context, done) -> dict:
    runs = []
    for r in ctx.all_runs():
        a = r.analysis
        runs.append({
            "task": r.task, "space": r.space, "seed": r.seed, "seconds": r.seconds, "status": r.status,
            "trials": r.stats["trials"], "steps": r.stats["steps"], "wall_seconds": r.stats["wall_seconds"],
            "pruned": r.stats["pruned"], "travel": a["travel"], "rotation": a["rotation"], "facing": a["facing"],
            "somersaults": {k: a["somersaults"][k] for k in ("count", "back", "forward", "by_turns", "max_rotation")},
            "back_then_forward": len(a["somersaults"]["back_then_forward"]),
            "max_flight_rotation": a["max_flight_rotation"],
            "cartwheel": {k: v for k, v in (a["cartwheel"] or {}).items()},
            "hops": {k: v for k, v in (a["hops"] or {}).items() if k != "list"},
            "replay": {"identical": r.replay["identical"], "violation": r.replay["violation"]},
            "gymnastics": {k: v["success"] for k, v in (a.get("gymnastics") or {}).items()
                           if isinstance(v, dict) and "success" in v} or None,
        })
    claims = [{"section": c.section, "claim": c.claim, "measured": c.measured, "test": c.floor, "holds": c.holds,
               "note": c.note} for c in claims_of(done)]
    return {"quick": ctx.quick, "seeds": ctx.seeds, "claims": claims, "runs": runs}


def write(ctx: Context, done, command: str, seconds: float) -> dict[str, Path]:
    """Write report.md, report.html, results.json and motions/ (the first seed's motion of
    every task) into ctx.out; returns their paths."""
    out = ctx.out
    out.mkdir(parents=True, exist_ok=True)
    paths = {"markdown": out / "report.md", "html": out / "report.html", "results": out / "results.json"}
    write_atomic(paths["markdown"], markdown(ctx, done, command, seconds))
    write_atomic(paths["html"], html_page(ctx, done, command, seconds))
    write_atomic(paths["results"], json.dumps(results(ctx, done), indent=1))
    motions = out / "motions"
    motions.mkdir(exist_ok=True)
    first = ctx.seeds[0]
    for r in ctx.all_runs():
        if r.seed == first:
            space = f"-{r.space}" if r.space else ""
            r.motion.save(motions / f"{r.task}{space}-{r.seconds:g}s-seed{r.seed}.json")
    paths["motions"] = motions
    return paths
