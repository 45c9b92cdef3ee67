"""The report's "Stress campaign" section, from a campaign's ``stress.json``
(:func:`quadarm.stress.campaign.write_campaign`).

What it shows: where the campaign comes from (run by this reproduction, or found in
``stress/`` and included without rerunning it), its conditions (robot, world, seed; quick or
full), the command that reruns it, one row per figure (value, unit, resolution, whether a
bisection found a failure within its range or stopped at the range's end, the goal and whether
it is met: the campaign's own judgement), what each figure measures and each figure's plot
(``fig_<figure>.png``). Its goals join the report's goal rows and counts
(:func:`goal_rows`); a figure whose search failed in a part, or every figure of a campaign that
failed, counts as a goal not met, with the error, as a failed case of an experiment does.
"""

from __future__ import annotations

import html
import json
import shlex
from collections.abc import Callable
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from quadarm.report.goals import Row, _row

TITLE = "Stress campaign"
#: The goal rows' ``experiment``.
SECTION = "stress"


@dataclass(frozen=True)
class StressRun:
    """A stress campaign for the report.

    Attributes:
        folder: its folder (``stress/`` of the reproduction).
        summary: ``stress.json``'s content, ``None`` where the campaign failed.
        error: what stopped the campaign (or made its ``stress.json`` unreadable); ``None``.
        ran_here: run by this reproduction (else found in ``folder`` and included).
        written_utc: when ``stress.json`` was written (its file's time, UTC), or ``None``.
    """

    folder: Path
    summary: dict[str, Any] | None
    error: str | None
    ran_here: bool
    written_utc: str | None = None

    @property
    def details(self) -> dict[str, Any]:
        return {} if self.summary is None else dict(self.summary.get("details", {}))

    def part_errors(self) -> dict[str, list[str]]:
        """Each figure's failed parts: figure → ``part: error``."""
        errors = {} if self.summary is None else self.summary.get("errors", {})
        out: dict[str, list[str]] = {}
        for key, message in errors.items():
            name, _, part = key.partition("[")
            out.setdefault(name, []).append(f"{part.rstrip(']') or name}: {message}")
        return out


def load_stress(folder: Path, ran_here: bool, error: str | None = None) -> StressRun:
    """The campaign in ``folder``; ``error``: it failed (its ``stress.json`` is not read)."""
    path = folder / "stress.json"
    written = None
    if path.is_file():
        written = datetime.fromtimestamp(path.stat().st_mtime, UTC).strftime("%Y-%m-%d %H:%M UTC")
    if error is not None:
        return StressRun(folder, None, error, ran_here, written)
    try:
        summary = json.loads(path.read_text())
    except (OSError, ValueError) as exc:
        return StressRun(folder, None, f"stress.json unreadable: {exc}", ran_here, written)
    if not isinstance(summary, dict) or not isinstance(summary.get("details"), dict):
        return StressRun(folder, None, "stress.json has no figures (details)", ran_here, written)
    return StressRun(folder, summary, None, ran_here, written)


def _goal_text(goal: dict[str, Any] | tuple[str, float], unit: str) -> str:
    op, threshold = (goal["op"], goal["threshold"]) if isinstance(goal, dict) else goal
    sign = {">=": "≥", "<=": "≤"}.get(op, op)
    return f"{sign} {threshold:g}" + ("" if unit == "-" else f" {unit}")


def _value(name: str, d: dict[str, Any], value: Any) -> str:
    if d["kind"] == "sweep":
        items = list(value or [])
        return f"{len(items)} of {len(d['parts'])}: " + (", ".join(items) if items else "none")
    if value is None:
        return "none passed" if d["kind"] == "bisect" else "failed"
    text = f"{value:.4g}"
    return text if d["bounded"] else f"≥ {text}"


def _limit(d: dict[str, Any], value: Any) -> str:
    if d["kind"] == "sweep":
        return "sweep"
    if d["kind"] != "bisect":
        return "one run"
    if value is None:
        return "failed at the range's start"
    return "bounded" if d["bounded"] else "range end"


def figure_rows(run: StressRun) -> list[dict[str, str]]:
    """One row per figure of the campaign: figure, value, unit, resolution, limit, goal, met."""
    failed = run.part_errors()
    rows = []
    for name, d in run.details.items():
        value = run.summary[name] if run.summary is not None else None
        goal = d.get("goal")
        met = "—" if goal is None else ("met" if goal["met"] else "not met")
        shown = _value(name, d, value)
        limit = _limit(d, value)
        if name in failed:
            shown, met = "failed: " + "; ".join(failed[name]), "—" if goal is None else "not met"
            limit = "—"  # not searched to the end
        rows.append({
            "figure": name,
            "value": shown,
            "unit": d["unit"],
            "resolution": "—" if d["resolution"] is None else f"{d['resolution']:g}",
            "limit": limit,
            "goal": "—" if goal is None else _goal_text(goal, d["unit"]),
            "met": met,
        })  # fmt: skip
    return rows


def goal_rows(run: StressRun) -> list[Row]:
    """The campaign's goals as report goal rows: the campaign's judgement; not met with the
    error where the figure's search failed in a part, or for every goal where the campaign
    failed."""
    from quadarm.stress.figures import FIGURES

    if run.summary is None:
        return [
            _row(SECTION, f"{f.name} [{f.unit}]", f"failed: {run.error}", "—",
                 _goal_text(f.goal, f.unit), False)
            for f in FIGURES if f.goal is not None
        ]  # fmt: skip
    failed = run.part_errors()
    rows = []
    for name, d in run.details.items():
        goal = d.get("goal")
        if goal is None:
            continue
        ours = _value(name, d, run.summary[name])
        met = bool(goal["met"])
        if name in failed:
            ours, met = "failed: " + "; ".join(failed[name]), False
        unit = "" if d["unit"] == "-" else f" [{d['unit']}]"
        rows.append(_row(SECTION, name + unit, ours, "—", _goal_text(goal, d["unit"]), met))
    return rows


def figure_files(run: StressRun) -> list[str]:
    """The plots of the campaign's searches, relative to the reproduction's folder."""
    return [
        f"{run.folder.name}/fig_{name}.png"
        for name in run.details
        if (run.folder / f"fig_{name}.png").is_file()
    ]


def rerun_command(run: StressRun) -> str:
    """The command that reruns the campaign into its folder."""
    from quadarm.stress.figures import FIGURES

    quick = bool(run.summary.get("quick")) if run.summary is not None else False
    args = ["quadarm", "stress", *(["--quick"] if quick else [])]
    names = list(run.details)
    if names and len(names) < len(FIGURES):
        args += ["--only", ",".join(names)]
    return shlex.join([*args, "--out", str(run.folder), "--overwrite"])


def _source(run: StressRun) -> str:
    s = run.summary or {}
    how = (
        f"{'quick (shortened probes, coarse resolutions)' if s.get('quick') else 'full'} "
        f"campaign, {s.get('workers', '?')} workers, {float(s.get('wall_time_s', 0.0)):.0f} s"
    )
    where = f"{run.folder.name}/"
    if run.ran_here:
        text = f"Run by this reproduction (--stress) into {where}"
    else:
        when = f" (its stress.json written {run.written_utc})" if run.written_utc else ""
        text = (
            f"From the campaign that was already in {where} when this reproduction started"
            f"{when}: included, not rerun"
        )
    if run.summary is None:
        return f"{text}. The campaign failed: {run.error}; its goals count as not met."
    c = s.get("conditions", {})
    cond = (
        f"Robot {c.get('robot', '?')}, {c.get('world', '?')} world, seed {c.get('seed', '?')} "
        "(the campaign's own conditions, whatever the reproduction's world, seeds or setup)"
    )
    files = (
        f"Every trial, with its command, is in {where}stress.json; the per-part notes in "
        f"{where}stress.md"
    )
    return f"{text}; {how}. {cond}. {files}."


_COLUMNS = ("figure", "value", "unit", "resolution", "limit", "goal", "met")


def markdown(run: StressRun) -> str:
    """The section in Markdown (figures as ``stress/fig_<figure>.png``)."""
    parts = [f"\n## {TITLE}\n\n", _source(run), "\n\n", f"Rerun: `{rerun_command(run)}`.\n"]
    rows = figure_rows(run)
    if rows:
        parts.append("\n| " + " | ".join(_COLUMNS) + " |\n|" + "---|" * len(_COLUMNS) + "\n")
        for r in rows:
            met = f"**{r['met']}**" if r["met"] == "not met" else r["met"]
            cells = [f"`{r['figure']}`", *(r[k] for k in _COLUMNS[1:-1]), met]
            parts.append("| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |\n")
        parts.append("\nHow each is measured (docs/stress.md):\n\n")
        for name, d in run.details.items():
            parts.append(f"- `{name}`: {d['what']}; each probe {d['probe_duration_s']:g} s.\n")
    for f in figure_files(run):
        parts.append(f"\n![{f}]({f})\n")
    return "".join(parts)


def html_section(run: StressRun, img: Callable[[Path], str], out: Path) -> str:
    """The section in HTML; ``img`` embeds a figure file (``out``: the reproduction's folder)."""
    e = html.escape
    body = [f"<h2>{TITLE}</h2>", f"<p>{e(_source(run))}</p>",
            f"<p>Rerun: <code>{e(rerun_command(run))}</code></p>"]  # fmt: skip
    rows = figure_rows(run)
    if rows:
        body.append("<table><tr>" + "".join(f"<th>{c}</th>" for c in _COLUMNS) + "</tr>")
        for r in rows:
            cls = {"met": "ok", "not met": "bad"}.get(r["met"], "")
            cells = [f"<td>{e(r[k])}</td>" for k in _COLUMNS[:-1]]
            body.append("<tr>" + "".join(cells) + f"<td class={cls}>{e(r['met'])}</td></tr>")
        body.append("</table><ul>")
        for name, d in run.details.items():
            what = f"{d['what']}; each probe {d['probe_duration_s']:g} s"
            body.append(f"<li><code>{e(name)}</code>: {e(what)}.</li>")
        body.append("</ul>")
    body.append('<div class="figs">' + "".join(img(out / f) for f in figure_files(run)) + "</div>")
    return "\n".join(body)


__all__ = [
    "TITLE",
    "StressRun",
    "figure_files",
    "figure_rows",
    "goal_rows",
    "html_section",
    "load_stress",
    "markdown",
    "rerun_command",
]
