"""Assemble the reproduction report: tables against the paper, goals met or not, figures."""

from __future__ import annotations

import base64
import html
import json
import math
import shutil
from pathlib import Path
from typing import Any

from quadarm.experiments.table2 import table2_markdown, table2_rows
from quadarm.io.recorder import read_log
from quadarm.io.results import write_metrics
from quadarm.report import goals
from quadarm.report.figures import com_y_figure

PAPER_TEXT = {
    "A": "Fig. 8 shows CoM Y (actual in blue, desired in red) while SAA follows a 0.5 rad "
    "sinusoid at 0.7 Hz, with and without the mobile platform controller; Table II gives the RMS "
    "of the peak-to-peak CoM-Y oscillation at 0.5 / 0.6 / 0.7 Hz: 0.0058 / 0.0060 / 0.0070 m "
    "with and 0.0141 / 0.0142 / 0.0144 m without GRF optimization.",
    "B": "Fig. 9 shows SAA, SFE and HR tracking sinusoids of different frequencies with the "
    "time-delay controller and no gravity compensation; the paper states that gravity is "
    "rejected and tracking is not disturbed (no number is given).",
    "C": "Fig. 10 shows the estimate of a 5 kg mass attached at the arm tip at 3.75 s, filtered "
    "by a first-order 1 Hz Butterworth; the estimation error is about 0.5 kg.",
    "D": "Walking (static crawl) with the arm moving is shown only in the video; the paper had to "
    "walk slowly because the hip joints came very close to their torque limits under the arm's "
    "unbalanced load.",
    "workspace": "Figs. 3–4 sketch the workspaces: elbow-down with the base rotated 90° reaches "
    "the ground but is inconsistent left/right; elbow-down aligned gives a larger workspace in "
    "front and above but no ground reach; elbow-up (chosen) gives a uniform workspace in front, "
    "below and above the trunk and can reach the ground.",
}

SECTIONS = [
    ("A", "Experiment A — static base, moving arm (Table II, Fig. 8)", ["A-table2/fig8_com_y.png"]),
    (
        "B",
        "Experiment B — arm tracking (Fig. 9)",
        ["B-tracking-tde/fig9_tracking.png", "B-tracking-pd/fig9_tracking.png"],
    ),
    ("C", "Experiment C — payload estimation (Fig. 10)", ["C-payload/fig10_payload.png"]),
    (
        "D",
        "Experiment D — walking with the arm moving",
        ["D-walk/fig_walk.png", "D-walk-payload/fig_walk.png"],
    ),
    (
        "workspace",
        "Workspace of the three mounts (Figs. 3–4)",
        ["workspace/workspace_comparison.png", "workspace/workspace_elbow-up.png"],
    ),
]


def _ok(r: dict[str, Any]) -> bool:
    return "error" not in r


def _cfg_lines(tasks: list[Any], prefix: str) -> list[str]:
    return [
        f"`{t.name}` " + ", ".join(f"{k}={v}" for k, v in t.overrides)
        for t in tasks
        if t.key.startswith(prefix)
    ]


def write_report(config, tasks, results, videos, wall_time_s: float) -> dict[str, Any]:  # type: ignore[no-untyped-def]
    out: Path = config.out
    rows_goal: list[dict[str, Any]] = []
    errors = {k: v["error"] for k, v in results.items() if not _ok(v)}
    tables: dict[str, str] = {}

    # A: Table II and Fig. 8
    a_ok = all(
        _ok(results.get(f"A-{f:.1f}-{w}", {"error": "missing"}))
        for f in (0.5, 0.6, 0.7)
        for w in ("with", "without")
    )
    table2: list[dict[str, Any]] = []
    if a_ok:
        rows = [
            {
                "freq_hz": f,
                "with": results[f"A-{f:.1f}-with"],
                "without": results[f"A-{f:.1f}-without"],
            }
            for f in (0.5, 0.6, 0.7)
        ]
        table2 = table2_rows(rows)
        tables["A"] = table2_markdown(table2)
        (out / "A-table2" / "table2.md").write_text(tables["A"])
        logs = [
            (read_log(out / "A-table2" / f"0.7hz-{w}" / "log.h5"), f"0.7 Hz, {w} optimization")
            for w in ("with", "without")
        ]
        com_y_figure(logs, out / "A-table2" / "fig8_com_y")
        rows_goal += goals.table2_goals(table2)
    if _ok(results.get("B-tde", {"error": ""})) and _ok(results.get("B-pd", {"error": ""})):
        rows_goal += goals.tracking_goals(results["B-tde"], results["B-pd"])
    if _ok(results.get("C", {"error": ""})):
        rows_goal += goals.payload_goals(results["C"])
    if _ok(results.get("D", {"error": ""})):
        rows_goal += goals.walk_goals(results["D"], "(arm moving)")
    if _ok(results.get("D-payload", {"error": ""})):
        rows_goal += goals.walk_goals(results["D-payload"], "(arm moving, 5 kg payload)")
    if _ok(results.get("workspace", {"error": ""})):
        rows_goal += goals.workspace_goals(results["workspace"])

    folders = sorted({(out / t.out.relative_to(out).parts[0]) for t in tasks})
    folders += [p for p in (out / "A-table2").glob("*hz-*") if p.is_dir()]
    figures = copy_figures([out / "A-table2", *folders], out / "figures")

    summary = {
        "quick": config.quick,
        "wall_time_s": wall_time_s,
        "experiments": results,
        "table2": table2,
        "goals": rows_goal,
        "goals_met": sum(1 for r in rows_goal if r["met"] is True),
        "goals_not_met": sum(1 for r in rows_goal if r["met"] is False),
        "videos": videos,
        "errors": errors,
        "figures": [str(p.relative_to(out)) for p in figures],
    }
    write_metrics(out / "metrics.json", summary)
    md = _markdown(config, tasks, results, rows_goal, tables, videos, errors, wall_time_s)
    (out / "report.md").write_text(md)
    (out / "report.html").write_text(
        _html(config, tasks, results, rows_goal, tables, videos, errors, wall_time_s)
    )
    return summary


def copy_figures(src_dirs: list[Path], dst: Path) -> list[Path]:
    """Copy every PNG/SVG of the experiment folders into ``dst`` (prefixed by folder name)."""
    dst.mkdir(parents=True, exist_ok=True)
    copied = []
    for d in src_dirs:
        for f in sorted(d.glob("*.png")) + sorted(d.glob("*.svg")):
            target = dst / f"{d.name}_{f.name}"
            shutil.copyfile(f, target)
            copied.append(target)
    return copied


def _goal_table_md(rows: list[dict[str, Any]]) -> str:
    lines = ["| quantity | ours | paper | goal | met |", "|---|---|---|---|---|"]
    for r in rows:
        met = "—" if r["met"] is None else ("met" if r["met"] else "**not met**")
        lines.append(f"| {r['quantity']} | {r['ours']} | {r['paper']} | {r['goal']} | {met} |")
    return "\n".join(lines) + "\n"


def _markdown(config, tasks, results, rows, tables, videos, errors, wall) -> str:  # type: ignore[no-untyped-def]
    mode = "quick (shortened durations)" if config.quick else "full"
    met = sum(1 for r in rows if r["met"] is True)
    not_met = sum(1 for r in rows if r["met"] is False)
    parts = [
        "# quadarm: reproduction of *Towards a Multi-legged Mobile Manipulator*\n\n",
        f"Run: {mode}, wall time {wall:.0f} s. Goals: {met} met, {not_met} not met.\n",
    ]
    if errors:
        parts.append("**Failed:** " + "; ".join(f"{k}: {v}" for k, v in errors.items()) + "\n")
    for key, title, figs in SECTIONS:
        parts.append(f"\n## {title}\n\n")
        parts.append("**What was run:** " + "; ".join(_cfg_lines(tasks, key)) + ".\n\n")
        parts.append(f"**Paper:** {PAPER_TEXT[key]}\n")
        if key in tables:
            parts.append("\n" + tables[key])
        sec_rows = [r for r in rows if r["experiment"].split(" ")[0] == key]
        if sec_rows:
            parts.append("\n" + _goal_table_md(sec_rows))
        for f in figs:
            parts.append(f"\n![{f}]({f})\n")
    if videos:
        parts.append("\n## Videos\n")
        for k, v in videos.items():
            parts.append(f"- {k}: {v.get('path', v.get('error'))}\n")
    return "".join(parts)


def _img(path: Path) -> str:
    if not path.exists():
        return f"<p><em>missing figure {html.escape(path.name)}</em></p>"
    data = base64.b64encode(path.read_bytes()).decode()
    return (
        f'<figure><img alt="{html.escape(path.name)}" src="data:image/png;base64,{data}"></figure>'
    )


def _cell(x: Any) -> str:
    if isinstance(x, float) and math.isnan(x):
        return "n/a"
    return html.escape(str(x))


def _html(config, tasks, results, rows, tables, videos, errors, wall) -> str:  # type: ignore[no-untyped-def]
    out: Path = config.out
    mode = "quick (shortened durations)" if config.quick else "full"
    met = sum(1 for r in rows if r["met"] is True)
    not_met = sum(1 for r in rows if r["met"] is False)
    body = [
        "<h1>quadarm: reproduction of <em>Towards a Multi-legged Mobile Manipulator</em></h1>",
        f"<p>Run: {mode}; wall time {wall:.0f} s. Goals: <b>{met} met</b>, "
        f"<b>{not_met} not met</b>.</p>",
    ]
    if errors:
        body.append("<p class=bad>Failed: " + html.escape(json.dumps(errors)) + "</p>")
    for key, title, figs in SECTIONS:
        body.append(f"<h2>{html.escape(title)}</h2>")
        body.append(
            "<p><b>What was run:</b> "
            + html.escape("; ".join(_cfg_lines(tasks, key)).replace("`", ""))
            + "</p>"
        )
        body.append(f"<p><b>Paper:</b> {html.escape(PAPER_TEXT[key])}</p>")
        if key == "A" and "A" in tables:
            body.append(_table2_html(tables["A"]))
        sec = [r for r in rows if r["experiment"].split(" ")[0] == key]
        if sec:
            body.append(
                "<table><tr><th>quantity</th><th>ours</th><th>paper</th><th>goal</th>"
                "<th>met</th></tr>"
            )
            for r in sec:
                cls = "" if r["met"] is None else ("ok" if r["met"] else "bad")
                met_s = "—" if r["met"] is None else ("met" if r["met"] else "not met")
                body.append(
                    f"<tr><td>{_cell(r['quantity'])}</td><td>{_cell(r['ours'])}</td>"
                    f"<td>{_cell(r['paper'])}</td><td>{_cell(r['goal'])}</td>"
                    f"<td class={cls}>{met_s}</td></tr>"
                )
            body.append("</table>")
        body.append('<div class="figs">' + "".join(_img(out / f) for f in figs) + "</div>")
    if videos:
        body.append("<h2>Videos</h2><ul>")
        for k, v in videos.items():
            p = v.get("path")
            link = html.escape(str(Path(p).relative_to(out))) if p else ""
            body.append(
                f"<li>{html.escape(k)}: "
                + (f'<a href="{link}">{link}</a>' if p else html.escape(str(v.get("error"))))
                + "</li>"
            )
        body.append("</ul>")
    style = (
        "body{font-family:system-ui,sans-serif;max-width:1100px;margin:2em auto;padding:0 1em;"
        "color:#222}table{border-collapse:collapse;margin:1em 0}td,th{border:1px solid #ccc;"
        "padding:4px 8px;font-size:14px}th{background:#f3f3f3}.ok{color:#15701a;font-weight:600}"
        ".bad{color:#b00020;font-weight:600}img{max-width:100%;border:1px solid #eee}"
        "figure{margin:1em 0}"
    )
    return (
        "<!doctype html><html lang=en><head><meta charset=utf-8><title>quadarm report</title>"
        f"<style>{style}</style></head><body>" + "\n".join(body) + "</body></html>\n"
    )


def _table2_html(md: str) -> str:
    lines = [ln for ln in md.strip().splitlines() if ln.startswith("|")]
    head = [c.strip() for c in lines[0].strip("|").split("|")]
    rows = [[c.strip() for c in ln.strip("|").split("|")] for ln in lines[2:]]
    out = ["<table><tr>" + "".join(f"<th>{html.escape(h)}</th>" for h in head) + "</tr>"]
    for r in rows:
        out.append("<tr>" + "".join(f"<td>{html.escape(c)}</td>" for c in r) + "</tr>")
    return "".join(out) + "</table>"
