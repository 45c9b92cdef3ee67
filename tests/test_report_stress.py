"""The report's stress section (report/stress_section.py) and ``quadarm reproduce --stress``:
from a campaign's files written by the campaign's own writer (tests/stress_fixture.py), no
simulation. The figure table, the goals joining the report's counts, a failed campaign or part
counted as goals not met, a campaign already in ``stress/`` included without rerunning, and the
CLI's path with the campaign runner replaced by a stub."""

from __future__ import annotations

import contextlib
import io
import json
import shutil
from pathlib import Path
from typing import Any

import pytest

from quadarm.cli import main
from quadarm.report.build import write_report
from quadarm.report.stress_section import (
    figure_files,
    figure_rows,
    goal_rows,
    load_stress,
    markdown,
    rerun_command,
)
from quadarm.reproduce import ReproduceConfig, plan
from quadarm.stress.figures import FIGURES
from stress_fixture import write_fake_campaign

#: The fixture's goals: walking push 600 ≥ 300 met, friction told 0.3 ≤ 0.4 met, untold 0.5 ≤
#: 0.45 not met, slope ≥ 20° (range end) ≥ 10 met.
FIXTURE_GOALS = {
    "push_walking_min_survived_N [N]": True,
    "friction_walk_min": True,
    "friction_walk_min_untold": False,
    "slope_walk_max_deg [deg]": True,
}


def test_figure_table_and_goals_from_a_campaign(tmp_path: Path) -> None:
    summary = write_fake_campaign(tmp_path / "stress")
    run = load_stress(tmp_path / "stress", ran_here=False)
    assert run.summary == json.loads(json.dumps(summary, default=str)) and run.error is None
    rows = {r["figure"]: r for r in figure_rows(run)}
    assert list(rows) == [f.name for f in FIGURES]
    assert rows["push_walking_min_survived_N"] == {
        "figure": "push_walking_min_survived_N", "value": "600", "unit": "N",
        "resolution": "300", "limit": "bounded", "goal": "≥ 300 N", "met": "met",
    }  # fmt: skip
    assert rows["slope_walk_max_deg"]["value"] == "≥ 20"
    assert rows["slope_walk_max_deg"]["limit"] == "range end"
    assert rows["friction_walk_min_untold"]["met"] == "not met"
    assert rows["friction_walk_min_untold"]["goal"] == "≤ 0.45"
    assert rows["push_standing_max_N"]["goal"] == "—" == rows["push_standing_max_N"]["met"]
    assert rows["joint_failure_survived"]["value"].startswith("8 of 12: lf_haa_joint")
    assert rows["payload_drop_recovery_s"]["limit"] == "one run"
    for r in rows.values():  # no empty cell
        assert all(str(v).strip() not in ("", "None", "nan") for v in r.values()), r
    # the campaign's own judgement, one goal row per figure with a goal
    goals = goal_rows(run)
    assert {r["quantity"]: r["met"] for r in goals} == FIXTURE_GOALS
    assert all(r["experiment"] == "stress" for r in goals)
    # every plot, the conditions, where it comes from and the command that reruns it
    assert figure_files(run) == [f"stress/fig_{f.name}.png" for f in FIGURES]
    md = markdown(run)
    assert "## Stress campaign" in md and "already in stress/" in md and "not rerun" in md
    assert "Robot hyq-hyarm, realistic world, seed 0" in md
    assert "| `friction_walk_min_untold` | 0.5 | - | 0.2 | bounded | ≤ 0.45 | **not met** |" in md
    assert rerun_command(run) == f"quadarm stress --quick --out {tmp_path / 'stress'} --overwrite"
    assert f"Rerun: `{rerun_command(run)}`" in md
    assert md.count("![stress/fig_") == len(FIGURES)


def test_only_some_figures_rerun_with_only(tmp_path: Path) -> None:
    write_fake_campaign(tmp_path / "s", quick=False, only=("slope_walk_max_deg",))
    run = load_stress(tmp_path / "s", ran_here=True)
    assert rerun_command(run).startswith("quadarm stress --only slope_walk_max_deg --out")
    assert "Run by this reproduction" in markdown(run) and "full campaign" in markdown(run)


def _payload_report(out: Path, stress: Any = None) -> dict[str, Any]:
    """The report of a reproduction whose one case (C) failed, with or without ``stress``."""
    config = ReproduceConfig(out=out, quick=True, video=False)
    tasks = [t for t in plan(config) if t.name == "payload"]
    results = {t.key: {"error": "ConfigError: not run"} for t in tasks}
    return write_report(config, tasks, results, {}, 1.0, stress)


def test_stress_goals_join_the_report_counts(tmp_path: Path) -> None:
    without = _payload_report(tmp_path / "a")
    write_fake_campaign(tmp_path / "b" / "stress")
    run = load_stress(tmp_path / "b" / "stress", ran_here=False)
    summary = _payload_report(tmp_path / "b", run)
    assert summary["goals_met"] == without["goals_met"] + 3
    assert summary["goals_not_met"] == without["goals_not_met"] + 1
    assert summary["goals"][: len(without["goals"])] == without["goals"]
    assert summary["stress"]["folder"] == "stress" and not summary["stress"]["ran_here"]
    md = (tmp_path / "b" / "report.md").read_text()
    html = (tmp_path / "b" / "report.html").read_text()
    n_met, n_not = summary["goals_met"], summary["goals_not_met"]
    assert f"Goals: {n_met} met, {n_not} not met." in md
    assert f"<b>{n_met} met</b>, <b>{n_not} not met</b>" in html
    assert (
        "<h2>Stress campaign</h2>" in html
        and "Stress campaign" not in (tmp_path / "a" / "report.html").read_text()
    )
    # the plots are embedded and copied beside the experiments' figures
    assert html.count('alt="fig_') == len(FIGURES)
    copied = sorted(p.name for p in (tmp_path / "b" / "figures").glob("stress_fig_*.png"))
    assert copied == sorted(f"stress_fig_{f.name}.png" for f in FIGURES)
    assert set(summary["figures"]) >= {f"figures/{n}" for n in copied}


def test_a_failed_campaign_counts_its_goals_not_met(tmp_path: Path) -> None:
    (tmp_path / "stress").mkdir()
    run = load_stress(tmp_path / "stress", ran_here=True, error="RuntimeError: boom")
    goals = goal_rows(run)
    assert len(goals) == sum(1 for f in FIGURES if f.goal is not None)
    assert all(r["met"] is False and "boom" in r["ours"] for r in goals)
    summary = write_report(ReproduceConfig(out=tmp_path, quick=True), [], {}, {}, 1.0, run)
    assert summary["goals_not_met"] == len(goals) and summary["goals_met"] == 0
    assert summary["errors"] == {"stress": "RuntimeError: boom"}
    assert "The campaign failed: RuntimeError: boom" in (tmp_path / "report.md").read_text()


def test_an_unreadable_campaign_counts_its_goals_not_met(tmp_path: Path) -> None:
    (tmp_path / "stress").mkdir()
    (tmp_path / "stress" / "stress.json").write_text("{")
    run = load_stress(tmp_path / "stress", ran_here=False)
    assert run.summary is None and "unreadable" in str(run.error)
    assert all(r["met"] is False for r in goal_rows(run))


def test_a_failed_part_fails_its_figures_goal(tmp_path: Path) -> None:
    """Phase 4 of the walking push failed: neither the campaign (stress.json) nor the report
    takes phase 0 alone as the figure, and the goal is not met."""
    errors = {"push_walking_min_survived_N[4]": "SolverError: no CoM target"}
    summary = write_fake_campaign(tmp_path / "stress", errors=errors)
    push = summary["details"]["push_walking_min_survived_N"]
    assert push["goal"]["met"] is False and push["failed_parts"] == ["4"]
    assert summary["push_walking_min_survived_N"] is None
    run = load_stress(tmp_path / "stress", ran_here=True)
    row = next(r for r in goal_rows(run) if r["quantity"].startswith("push_walking"))
    assert row["met"] is False and row["ours"] == "failed: 4: SolverError: no CoM target"
    table = {r["figure"]: r for r in figure_rows(run)}
    assert table["push_walking_min_survived_N"]["met"] == "not met"
    assert table["push_walking_min_survived_N"]["limit"] == "—"
    assert table["friction_walk_min"]["met"] == "met"  # the others as judged
    report = write_report(ReproduceConfig(out=tmp_path, quick=True), [], {}, {}, 1.0, run)
    assert report["errors"] == {"stress: push_walking_min_survived_N": row["ours"][8:]}


def _stub_campaign(calls: list[dict[str, Any]]):  # type: ignore[no-untyped-def]
    def run_campaign(out: Path, quick: bool = False, workers: int = 2, **kw: Any) -> Any:
        calls.append({"out": out, "quick": quick, "workers": workers, **kw})
        return write_fake_campaign(out, quick=quick)

    return run_campaign


def _reproduce(argv: list[str]) -> tuple[int, str, str]:
    err = io.StringIO()
    with contextlib.redirect_stdout(io.StringIO()) as out, contextlib.redirect_stderr(err):
        code = main(["reproduce", "--no-video", "--no-oracle", *argv])
    return code, out.getvalue(), err.getvalue()


def test_reproduce_stress_runs_the_campaign_into_its_folder(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """``quadarm reproduce --stress --quick``: the campaign runs (a stub here) quick into
    <out>/stress/ after the cases (none here: the plan is emptied), the report has its section
    and counts its goals."""
    calls: list[dict[str, Any]] = []
    monkeypatch.setattr("quadarm.stress.campaign.run_campaign", _stub_campaign(calls))
    monkeypatch.setattr("quadarm.reproduce.plan", lambda config: [])
    out = tmp_path / "rep"
    code, printed, err = _reproduce(["--quick", "--stress", "--workers", "1", "--out", str(out)])
    assert code == 0, err
    assert [(c["out"], c["quick"], c["workers"]) for c in calls] == [(out / "stress", True, 1)]
    assert "goals: 3 met, 1 not met" in printed
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["stress"]["ran_here"] and metrics["goals_not_met"] == 1
    html = (out / "report.html").read_text()
    assert "Run by this reproduction (--stress) into stress/" in html
    assert html.count('alt="fig_') == len(FIGURES)


def test_reproduce_includes_an_earlier_campaign_without_rerunning(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """``quadarm stress --out DIR/stress`` first (its files here), then ``quadarm reproduce
    --out DIR``, with or without --stress: the folder is accepted, the campaign not rerun."""
    calls: list[dict[str, Any]] = []
    monkeypatch.setattr("quadarm.stress.campaign.run_campaign", _stub_campaign(calls))
    monkeypatch.setattr("quadarm.reproduce.plan", lambda config: [])
    out = tmp_path / "rep"
    write_fake_campaign(out / "stress", quick=False)
    before = (out / "stress" / "stress.json").read_text()
    for flags in ([], ["--stress"]):
        code, printed, err = _reproduce(["--quick", *flags, "--out", str(out)])
        assert code == 0, err
        assert calls == [] and (out / "stress" / "stress.json").read_text() == before
        md = (out / "report.md").read_text()
        assert "already in stress/ when this reproduction started" in md and "full campaign" in md
        assert "goals: 3 met, 1 not met" in printed
        for f in out.iterdir():  # the next run: the campaign alone again
            if f.is_dir() and f.name != "stress":
                shutil.rmtree(f)
            elif f.is_file():
                f.unlink()
    # anything else beside it: the usual refusal, in one line, nothing written
    (out / "notes.txt").write_text("x")
    code, _, err = _reproduce(["--quick", "--out", str(out)])
    assert code == 2 and "is not empty" in err and len(err.strip().splitlines()) == 1
    assert sorted(p.name for p in out.iterdir()) == ["notes.txt", "stress"]


@pytest.mark.parametrize(
    "argv, expected",
    [
        (["--stress", "--robot", "b1-z1"], "runs on hyq-hyarm only"),
        (["--stress", "--robots", "hyq-hyarm,b1-z1"], "--stress with --robots"),
    ],
)
def test_stress_on_another_robot_is_refused(argv: list[str], expected: str, tmp_path: Path) -> None:
    out = tmp_path / "rep"
    code, _, err = _reproduce([*argv, "--out", str(out)])
    assert code == 2 and expected in err and len(err.strip().splitlines()) == 1, err
    assert not out.exists()
