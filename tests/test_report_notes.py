"""A goal that a baseline or the plan meets by its construction says so in the report."""

from __future__ import annotations

from pathlib import Path

from quadarm.experiments.brace_metrics import brace_goals
from quadarm.experiments.paper import CaseResult, PaperCase
from quadarm.report.build import _goal_table_md
from quadarm.report.goals import tracking_goals


def test_pd_ratio_rows_say_the_baseline_meets_them_by_construction() -> None:
    tde = {"rms_error_rad": {"SAA": 0.001, "SFE": 0.001, "HR": 0.002}, "fell": False}
    pd = {"rms_error_rad": {"SAA": 0.02, "SFE": 0.2, "HR": 0.05}, "fell": False}
    rows = tracking_goals(tde, pd)
    noted = [r["quantity"] for r in rows if "note" in r]
    assert noted == ["SAA PD / TDE error ratio", "SFE PD / TDE error ratio",
                     "HR PD / TDE error ratio"]  # fmt: skip
    md = _goal_table_md(rows)
    assert md.count("≥ 5× †") == 3 and md.count("\n† ") == 3
    assert "gravity compensation" in md


def _brace(planned: float) -> list[CaseResult]:
    common = {"leg": "LF", "max_leg_torque_ratio": 0.6, "min_stability_margin_m": 0.1,
              "hand_slip_m": 0.001, "hand_force_N": 300.0, "fell": False}  # fmt: skip
    w = {**common, "hand_support": True, "com_shift_m": 0.002, "com_shift_planned_m": planned}
    n = {**common, "hand_support": False, "com_shift_m": 0.16, "max_leg_torque_ratio": 1.0}
    case = PaperCase("brace-LF", (), "brace-LF", "")
    return [CaseResult(case, w, Path(".")), CaseResult(case, n, Path("."))]


def test_brace_shift_row_says_the_plan_meets_it_only_where_it_does() -> None:
    row = brace_goals(_brace(0.0))[0]
    assert row["met"] and "planned shift is 0.000 m" in row["note"]
    row = brace_goals(_brace(0.1))[0]  # a plan that shifts: the measured shift is the test
    assert row["met"] and "note" not in row
