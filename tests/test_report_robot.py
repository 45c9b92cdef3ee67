"""The report of another robot shows its numbers without the paper's columns."""

from __future__ import annotations

from quadarm.report.build import _table_html, drop_paper_columns

TABLE = (
    "| frequency | with [m] | paper | without [m] | paper | ratio (paper) | ≤ paper "
    "| ≤ ½ without |\n"
    "|---|---|---|---|---|---|---|---|\n"
    "| 0.5 Hz | 0.0031 | 0.0058 | 0.0804 | 0.0141 | 26.0× (2.4×) | met | met |\n"
)


def test_paper_columns_are_dropped_and_the_rest_kept() -> None:
    md = drop_paper_columns(TABLE)
    assert "paper" not in md and "0.0058" not in md and "0.0141" not in md
    assert "| 0.5 Hz | 0.0031 | 0.0804 | met |" in md
    html = _table_html(md)
    assert html.count("<th>") == 4 and "0.0804" in html


def test_a_failed_case_counts_as_a_goal_not_met(tmp_path) -> None:  # type: ignore[no-untyped-def]
    from quadarm.report.build import write_report
    from quadarm.reproduce import ReproduceConfig, plan

    config = ReproduceConfig(out=tmp_path, quick=True, video=False)
    tasks = [t for t in plan(config) if t.name == "payload"]  # C alone, and it "failed"
    summary = write_report(config, tasks, {"C": {"error": "ConfigError: boom"}}, {}, 1.0)
    failed = [r for r in summary["goals"] if r["met"] is False]
    assert any("C" in r["quantity"] and "boom" in r["ours"] for r in failed)
    assert summary["goals_not_met"] >= 1


def test_a_case_the_robot_cannot_do_is_listed_not_failed(tmp_path) -> None:  # type: ignore[no-untyped-def]
    """The brace on b1-z1 (its Z1 does not reach the floor): the runner turns the experiment's
    NotApplicable into the case's reason; the report lists it beside no goal, and it is not an
    error (the command then exits 0)."""
    from quadarm.experiments.paper import NOT_APPLICABLE_KEY
    from quadarm.report.build import write_report
    from quadarm.reproduce import ReproduceConfig, _run_all, plan

    config = ReproduceConfig(
        out=tmp_path, quick=True, video=False, robot="b1-z1", seeds=1, oracle=False
    )
    tasks = [t for t in plan(config) if t.name == "brace"]
    assert len(tasks) == 4
    ran = _run_all(tasks[:1], 1, "brace", False)
    (reason,) = [r[NOT_APPLICABLE_KEY] for r in ran.values()]
    assert "b1-z1" in reason and "does not reach" in reason and "\n" not in reason
    results = {t.key: {NOT_APPLICABLE_KEY: reason} for t in tasks}
    summary = write_report(config, tasks, results, {}, 1.0)
    assert summary["errors"] == {} and set(summary["not_applicable"]) == set(results)
    rows = [r for r in summary["goals"] if str(r["ours"]).startswith("not applicable")]
    assert rows and all(r["met"] is None for r in rows)
    assert summary["goals_not_met"] == 0
    md = (tmp_path / "report.md").read_text()
    assert "not applicable: b1-z1" in md and "fig_brace.png" not in md  # no figure it lacks
