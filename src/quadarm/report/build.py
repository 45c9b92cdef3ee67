"""Assemble the reproduction report: tables against the paper, goals met or not, figures."""

from __future__ import annotations

import base64
import html
import json
import math
import shutil
import tempfile
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from quadarm.experiments.paper import NOT_APPLICABLE_KEY, CaseResult, PaperSection
from quadarm.experiments.registry import get_experiment
from quadarm.io.results import write_metrics
from quadarm.report import goals, stress_section
from quadarm.report.variants import annotate, mean_results, split_results
from quadarm.robots.registry import PAPER_ROBOT

WORKSPACE = PaperSection(
    key="workspace",
    title="Workspace of the three mounts (Figs. 3–4)",
    paper_text="Figs. 3–4 sketch the workspaces: elbow-down with the base rotated 90° reaches "
    "the ground but is inconsistent left/right; elbow-down aligned gives a larger workspace in "
    "front and above but no ground reach; elbow-up (chosen) gives a uniform workspace in front, "
    "below and above the trunk and can reach the ground.",
    figures=("workspace/workspace_comparison.png", "workspace/workspace_elbow-up.png"),
)

#: The introduction of the report's part beyond the paper.
BEYOND_TEXT = (
    "What the paper's Section VII promises as future work, built on the same controllers: the "
    "arm placing its hand in the world and as a fifth limb. The goals are quadarm's own (the "
    "paper has no numbers for them); each states its world and its robot."
)


@dataclass
class Section:
    """One section of the report: what ran, the paper, a table, goal rows, figures."""

    info: PaperSection
    tasks: list[Any]
    rows: list[dict[str, Any]] = field(default_factory=list)
    table_md: str | None = None


def _ok(r: dict[str, Any]) -> bool:
    return "error" not in r


def _cfg_lines(tasks: list[Any]) -> list[str]:
    return [f"`{t.name}` " + ", ".join(f"{k}={v}" for k, v in t.overrides) for t in tasks]


def _sections(
    out: Path, tasks: list[Any], results: dict[str, Any], summary: dict[str, Any]
) -> list[Section]:
    """Each paper experiment's section (its table written, its goals computed), the workspace's,
    then the sections beyond the paper; tables' rows go into ``summary``."""
    from quadarm.reproduce import REPORT_EXPERIMENTS

    sections = []
    for name in REPORT_EXPERIMENTS:
        experiment = get_experiment(name)
        info = experiment.paper
        assert info is not None, name
        mine = [t for t in tasks if t.kind == "experiment" and t.name == name]
        if not mine:  # left out of the plan (an arm experiment on a robot without an arm)
            continue
        cases = [CaseResult(t.case, results.get(t.key, {"error": "missing"}), t.out) for t in mine]
        skipped = [c for c in cases if c.not_applicable is not None]
        cases = [c for c in cases if c.not_applicable is None]
        if not cases:  # the robot can do none of them: the reason; no table, goals, figures
            section = Section(replace(info, figures=()), mine)
            section.rows = [_not_applicable_row(info.key, skipped[0].not_applicable or "")]
            sections.append(section)
            continue
        section = Section(info, mine)
        table = experiment.paper_table(cases, out / (info.folder or ""))
        if info.table is not None:
            summary[info.table] = table.rows if table is not None else []
        if table is not None:
            section.table_md = table.markdown
        # a case that failed counts as a goal not met, never as a missing row
        section.rows = (
            experiment.paper_goals(cases)
            + [_failed_row(info.key, c.case.key, c.metrics) for c in cases if not c.ok]
            + [_not_applicable_row(info.key, c.not_applicable or "", c.case.key) for c in skipped]
        )
        sections.append(section)
    ws = [t for t in tasks if t.kind == "workspace"]
    if not ws:  # left out of the plan, as an experiment's section is
        return sections
    section = Section(WORKSPACE, ws)
    result = results.get(ws[0].key, {"error": "missing"})
    section.rows = (
        goals.workspace_goals(result) if _ok(result) else [_failed_row("W", "workspace", result)]
    )
    first_beyond = next((i for i, s in enumerate(sections) if s.info.beyond), len(sections))
    sections.insert(first_beyond, section)  # the paper's sections, then those beyond it
    return sections


def _annotate_sections(
    sections: list[Section],
    tasks: list[Any],
    main: dict[str, Any],
    variants: dict[str, dict[str, Any]],
    seeds: int,
) -> None:
    """Each goal row's spread over the seeds and the oracle world's value (report/variants.py);
    the per-seed and oracle tables' figures go to a scratch folder. The workspace runs once
    (it does not depend on the world or the seed): its rows get neither."""

    def rows_of(results: dict[str, Any], tmp: Path) -> list[list[dict[str, Any]]]:
        return [sec.rows for sec in _sections(tmp, tasks, results, {})]

    with tempfile.TemporaryDirectory(prefix="quadarm-report-") as tmp:
        per_seed = [rows_of(main, Path(tmp))]
        per_seed += [rows_of(variants.get(f"seed{s}", {}), Path(tmp)) for s in range(1, seeds)]
        oracle = rows_of(variants["oracle"], Path(tmp)) if "oracle" in variants else None
    for i, sec in enumerate(sections):
        annotate(sec.rows, [rows[i] for rows in per_seed], None if oracle is None else oracle[i])


def _not_applicable_row(section: str, reason: str, key: str = "") -> dict[str, Any]:
    """A row for cases the robot cannot do: the reason, no goal judged (met is None)."""
    what = f"run {key}" if key else "runs on this robot"
    return goals._row(section, what, f"not applicable: {reason}", "—", "—", None)


def _failed_row(section: str, key: str, result: dict[str, Any]) -> dict[str, Any]:
    """A goal row for a run that failed: not met, with the error."""
    return goals._row(
        section, f"run {key} completed", f"failed: {result.get('error', 'missing')}", "—",
        "the run completes", False,
    )  # fmt: skip


def write_report(  # type: ignore[no-untyped-def]
    config, tasks, results, videos, wall_time_s: float, stress=None, throughput=None
) -> dict[str, Any]:
    """report.html, report.md and metrics.json of a reproduction; ``stress``: a stress campaign
    (:class:`~quadarm.report.stress_section.StressRun`) for the report's section;
    ``throughput``: the experiments' :class:`~quadarm.throughput.Throughput`."""
    out: Path = config.out
    errors = {k: v["error"] for k, v in results.items() if not _ok(v)}
    not_applicable = {
        k: v[NOT_APPLICABLE_KEY] for k, v in results.items() if NOT_APPLICABLE_KEY in v
    }
    tables: dict[str, Any] = {}
    seeds = int(getattr(config, "n_seeds", 1))
    main, variants = split_results(results)
    tasks = [t for t in tasks if not getattr(t, "variant", "")]  # seed 0: folders, figures
    sections = _sections(out, tasks, mean_results(main, variants, seeds), tables)
    if seeds > 1 or "oracle" in variants:
        _annotate_sections(sections, tasks, main, variants, seeds)
    robot = getattr(config, "robot", PAPER_ROBOT)
    if robot != PAPER_ROBOT:  # the paper's values and goals are the paper robot's
        for s in sections:
            s.info = replace(
                s.info, figures=tuple(f for f in s.info.figures if "workspace" not in f)
            )
            if s.info.beyond and (s.info.goal_robots is None or robot in s.info.goal_robots):
                continue  # quadarm's own goals, stated for this robot by the experiment
            for r in s.rows:
                r["paper"], r["goal"], r["met"] = "—", f"({PAPER_ROBOT} only)", None
                r.pop("note", None)
        sections = [s for s in sections if s.info.title != WORKSPACE.title]
        for s in sections:
            if s.table_md is not None:
                s.table_md = drop_paper_columns(s.table_md)
    rows_goal = [r for s in sections for r in s.rows]
    if stress is not None:  # the campaign's goals count with the experiments'
        rows_goal += stress_section.goal_rows(stress)
        if stress.error is not None:
            errors["stress"] = stress.error
        for name, failed in stress.part_errors().items():
            errors[f"stress: {name}"] = "; ".join(failed)

    tops = sorted({out / t.out.relative_to(out).parts[0] for t in tasks})
    nested = sorted({t.out for t in tasks} - set(tops))
    figures = copy_figures([*tops, *nested], out / "figures")
    if stress is not None:  # its plots beside the experiments' (stress_fig_<figure>.png)
        figures += copy_figures([stress.folder], out / "figures")

    summary = {
        "robot": robot,
        "world": getattr(config, "world", "realistic"),
        "seeds": seeds,
        "oracle": "oracle" in variants,
        "quick": config.quick,
        "sections": list(getattr(config, "experiments", ())) or "all",
        "wall_time_s": wall_time_s,
        **({} if throughput is None else {"throughput": throughput.as_dict()}),
        "experiments": results,
        **tables,
        "goals": rows_goal,
        "goals_met": sum(1 for r in rows_goal if r["met"] is True),
        "goals_not_met": sum(1 for r in rows_goal if r["met"] is False),
        "videos": videos,
        "errors": errors,
        "not_applicable": not_applicable,
        "figures": [str(p.relative_to(out)) for p in figures],
    }
    if getattr(config, "config_file", None) is not None:
        summary["config_file"] = str(config.config_file)
        summary["setup_differences"] = _setup_differences(config)
    if stress is not None:
        summary["stress"] = {
            "folder": str(stress.folder.relative_to(out)),
            "ran_here": stress.ran_here,
            "written_utc": stress.written_utc,
            "error": stress.error,
            "figures": stress_section.figure_rows(stress),
        }
    write_metrics(out / "metrics.json", summary)
    (out / "report.md").write_text(
        _markdown(config, sections, rows_goal, videos, errors, wall_time_s, stress, throughput)
    )
    (out / "report.html").write_text(
        _html(config, sections, rows_goal, videos, errors, wall_time_s, stress, throughput)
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


def _goal_columns(rows: list[dict[str, Any]]) -> list[tuple[str, str]]:
    """(header, row key) of a goal table: ours, its spread over seeds and the oracle world's
    value where the rows have them, the paper, the goal, met."""
    cols = [("quantity", "quantity"), ("ours", "ours")]
    if any("spread" in r for r in rows):
        cols.append(("spread over seeds", "spread"))
    if any("oracle" in r for r in rows):
        cols.append(("oracle world", "oracle"))
    return [*cols, ("paper", "paper"), ("goal", "goal"), ("met", "met")]


def _met_text(met: bool | None, bold: str = "**") -> str:
    return "—" if met is None else ("met" if met else f"{bold}not met{bold}")


#: Marks a goal that a baseline or the plan meets by its construction (its note under the table).
NOTE_MARK = " †"


def _goal_text(r: dict[str, Any]) -> str:
    return str(r.get("goal", "")) + (NOTE_MARK if r.get("note") else "")


def _notes(rows: list[dict[str, Any]]) -> list[str]:
    """The notes of the rows that have one, as ``quantity: note``."""
    return [f"{r['quantity']}: {r['note']}" for r in rows if r.get("note")]


def _goal_table_md(rows: list[dict[str, Any]]) -> str:
    cols = _goal_columns(rows)
    lines = ["| " + " | ".join(h for h, _ in cols) + " |", "|" + "---|" * len(cols)]
    for r in rows:
        cells = [
            _met_text(r["met"]) if k == "met" else _goal_text(r) if k == "goal" else
            str(r.get(k, ""))
            for _, k in cols
        ]  # fmt: skip
        lines.append("| " + " | ".join(cells) + " |")
    notes = "".join(f"\n† {n}\n" for n in _notes(rows))
    return "\n".join(lines) + "\n" + notes


def drop_paper_columns(md: str) -> str:
    """A Markdown table without the columns that hold or use the paper's values."""
    lines = md.strip().splitlines()
    rows = [ln for ln in lines if ln.startswith("|")]
    if len(rows) < 2:
        return md
    head = [c.strip() for c in rows[0].strip().strip("|").split("|")]
    keep = [i for i, h in enumerate(head) if "paper" not in h]
    out = []
    for ln in lines:
        if not ln.startswith("|"):
            out.append(ln)
            continue
        cells = ln.strip().strip("|").split("|")
        out.append("| " + " | ".join(cells[i].strip() for i in keep if i < len(cells)) + " |")
    return "\n".join(out) + "\n"


def _mode(config: Any) -> str:
    """The run line's mode: full or quick, and the sections when ``--experiments`` chose some."""
    mode = "quick (shortened durations)" if config.quick else "full"
    chosen = tuple(getattr(config, "experiments", ()))
    return mode + (f", these sections only: {', '.join(chosen)}" if chosen else "")


def _world_line(config: Any) -> str:
    if getattr(config, "world", "realistic") == "oracle":
        text = (
            "oracle — the controller is given the plant's base pose and velocity, and the "
            "plant is the controller's model (the first release's conditions; docs/worlds.md)"
        )
    else:
        text = (
            "realistic — base state from the invariant EKF on real sensors (IMU, quantised "
            "encoders, torque sensors), plant links ±5 % off the controller's model, floor "
            "friction 0.9 against the QP's 0.6, payload estimator tared (docs/worlds.md)"
        )
    n = int(getattr(config, "n_seeds", 1))
    text += (
        f". Seeds 0–{n - 1}: tables and goals from the mean over the seeds, the spread is their "
        "standard deviation; figures and videos show seed 0"
        if n > 1
        else ". Seed 0"
    )
    if getattr(config, "with_oracle", False):
        text += "; the oracle world's value (seed 0) beside each goal"
    return text + "."


def _setup_differences(config: Any) -> list[str]:
    from quadarm.reproduce_config import differences

    return differences(config.setup) if config.setup is not None else []


def _setup_line(config: Any) -> str | None:
    """Where the cases' setup comes from (``--config``), or ``None`` (the defaults)."""
    path = getattr(config, "config_file", None)
    if path is None:
        return None
    diffs = _setup_differences(config)
    changed = "; ".join(diffs) if diffs else "none"
    return (
        f"every case on the [setup] of {path} (robot {config.setup.robot}, mount "
        f"{config.setup.mount}); away from the defaults: {changed}"
    )


def _robot_line(config: Any) -> str:
    robot = getattr(config, "robot", PAPER_ROBOT)
    if robot == PAPER_ROBOT:
        return "hyq-hyarm (HyQ + HyArm, the paper's robot)"
    return (
        f"{robot}; the paper's values and goals apply to hyq-hyarm only: this report shows "
        "the robot's numbers unjudged (payloads at the arm's rating, walks at its derived speed)"
    )


def _rate_line(throughput) -> str:  # type: ignore[no-untyped-def]
    """The experiments' throughput, one sentence (empty without one)."""
    if throughput is None:
        return ""
    return (
        f" Experiments: {throughput.runs} runs on {throughput.workers} workers in "
        f"{throughput.wall_s:.0f} s, {throughput.runs_per_minute:.2f} runs/min, workers busy "
        f"{100 * throughput.worker_utilisation:.0f} % of the time."
    )


def _markdown(  # type: ignore[no-untyped-def]
    config, sections: list[Section], rows, videos, errors, wall, stress=None, throughput=None
) -> str:
    mode = _mode(config)
    met = sum(1 for r in rows if r["met"] is True)
    not_met = sum(1 for r in rows if r["met"] is False)
    parts = [
        "# quadarm: reproduction of *Towards a Multi-legged Mobile Manipulator*\n\n",
        f"Robot: {_robot_line(config)}\n\n",
        f"World: {_world_line(config)}\n\n",
        *([f"Setup: {line}.\n\n"] if (line := _setup_line(config)) else []),
        f"Run: {mode}, wall time {wall:.0f} s. Goals: {met} met, {not_met} not met."
        f"{_rate_line(throughput)}\n",
    ]
    if errors:
        parts.append("**Failed:** " + "; ".join(f"{k}: {v}" for k, v in errors.items()) + "\n")
    beyond = False
    for sec in sections:
        if sec.info.beyond and not beyond:
            beyond = True
            parts.append(f"\n## Beyond the paper\n\n{BEYOND_TEXT}\n")
        parts.append(f"\n{'###' if beyond else '##'} {sec.info.title}\n\n")
        parts.append("**What was run:** " + "; ".join(_cfg_lines(sec.tasks)) + ".\n\n")
        label = "The paper's future work" if sec.info.beyond else "Paper"
        parts.append(f"**{label}:** {sec.info.paper_text}\n")
        if sec.table_md is not None:
            parts.append("\n" + sec.table_md)
        if sec.rows:
            parts.append("\n" + _goal_table_md(sec.rows))
        for f in sec.info.figures:
            parts.append(f"\n![{f}]({f})\n")
    if stress is not None:
        parts.append(stress_section.markdown(stress))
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


def _html(  # type: ignore[no-untyped-def]
    config, sections: list[Section], rows, videos, errors, wall, stress=None, throughput=None
) -> str:
    out: Path = config.out
    mode = _mode(config)
    met = sum(1 for r in rows if r["met"] is True)
    not_met = sum(1 for r in rows if r["met"] is False)
    body = [
        "<h1>quadarm: reproduction of <em>Towards a Multi-legged Mobile Manipulator</em></h1>",
        f"<p>Robot: {html.escape(_robot_line(config))}</p>",
        f"<p>World: {html.escape(_world_line(config))}</p>",
        *([f"<p>Setup: {html.escape(line)}.</p>"] if (line := _setup_line(config)) else []),
        f"<p>Run: {mode}; wall time {wall:.0f} s. Goals: <b>{met} met</b>, "
        f"<b>{not_met} not met</b>.{html.escape(_rate_line(throughput))}</p>",
    ]
    if errors:
        body.append("<p class=bad>Failed: " + html.escape(json.dumps(errors)) + "</p>")
    beyond = False
    for section in sections:
        info = section.info
        if info.beyond and not beyond:
            beyond = True
            body.append(f"<h2>Beyond the paper</h2><p>{html.escape(BEYOND_TEXT)}</p>")
        h = "h3" if beyond else "h2"
        body.append(f"<{h}>{html.escape(info.title)}</{h}>")
        body.append(
            "<p><b>What was run:</b> "
            + html.escape("; ".join(_cfg_lines(section.tasks)).replace("`", ""))
            + "</p>"
        )
        label = "The paper's future work" if info.beyond else "Paper"
        body.append(f"<p><b>{label}:</b> {html.escape(info.paper_text)}</p>")
        if section.table_md is not None:
            body.append(_table_html(section.table_md))
        sec = section.rows
        if sec:
            cols = _goal_columns(sec)
            body.append(
                "<table><tr>" + "".join(f"<th>{html.escape(h)}</th>" for h, _ in cols) + "</tr>"
            )
            for r in sec:
                cls = "" if r["met"] is None else ("ok" if r["met"] else "bad")
                cells = [
                    f"<td class={cls}>{_met_text(r['met'], '')}</td>"
                    if k == "met"
                    else f"<td>{_cell(_goal_text(r) if k == 'goal' else r.get(k, ''))}</td>"
                    for _, k in cols
                ]
                body.append("<tr>" + "".join(cells) + "</tr>")
            body.append("</table>")
            body += [f"<p class=note>† {html.escape(n)}</p>" for n in _notes(sec)]
        body.append('<div class="figs">' + "".join(_img(out / f) for f in info.figures) + "</div>")
    if stress is not None:
        body.append(stress_section.html_section(stress, _img, out))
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


def _table_html(md: str) -> str:
    lines = [ln for ln in md.strip().splitlines() if ln.startswith("|")]
    head = [c.strip() for c in lines[0].strip("|").split("|")]
    rows = [[c.strip() for c in ln.strip("|").split("|")] for ln in lines[2:]]
    out = ["<table><tr>" + "".join(f"<th>{html.escape(h)}</th>" for h in head) + "</tr>"]
    for r in rows:
        out.append("<tr>" + "".join(f"<td>{html.escape(c)}</td>" for c in r) + "</tr>")
    return "".join(out) + "</table>"
