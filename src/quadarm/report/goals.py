"""Each experiment's numbers against the paper's and against the project's goals.

A row is ``{experiment, quantity, ours, paper, goal, met}``; ``met`` is ``None`` where a row is
information only. A row whose goal a baseline or the plan meets by its construction carries a
``note`` saying so (the report prints it under the table). The goals are those of the project's
issues (stated in the README).
"""

from __future__ import annotations

import math
from typing import Any

Row = dict[str, Any]


#: The walk's torque goal: the QP's torque-limit rows bound the stance legs' whole command.
TORQUE_ROWS_NOTE = (
    "met by the controller's construction while its QP is feasible: the GRF QP's torque-limit "
    "rows bound each stance joint's feed-forward plus joint-PD torque to 0.9 of its limit "
    "(PlatformConfig.torque_limits_include_pd); a swing leg's PD and a QP fallback are not "
    "bounded, which is what this row can still catch"
)


#: Experiment B's PD baseline is eq. (17) without the disturbance estimate Ĥ and, like the TDE,
#: without gravity compensation: its error is mostly the arm's sag under gravity.
PD_BASELINE_NOTE = (
    "met by the baseline's construction: the PD baseline is the TDE without Ĥ and without "
    "gravity compensation, so it sags under gravity; the ratio shows what Ĥ rejects, the TDE's "
    "own error is judged by the row above"
)


def _row(
    exp: str, quantity: str, ours: Any, paper: Any, goal: str, met: bool | None,
    note: str | None = None,
) -> Row:  # fmt: skip
    row = {
        "experiment": exp,
        "quantity": quantity,
        "ours": ours,
        "paper": paper,
        "goal": goal,
        "met": met,
    }
    if note is not None:
        row["note"] = note
    return row


def _f(x: Any, nd: int = 4) -> str:
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, float):
        return "n/a" if math.isnan(x) else f"{x:.{nd}f}"
    return str(x)


def table2_goals(rows: list[dict[str, Any]]) -> list[Row]:
    out = []
    for r in rows:
        f = f"{r['freq_hz']:.1f} Hz"
        out.append(
            _row(
                "A",
                f"CoM-Y RMS p2p with optimization, {f} [m]",
                _f(r["with_opt_m"]),
                _f(r["paper_with_opt_m"]),
                "≤ paper",
                r["with_meets_paper"],
            )
        )
        out.append(
            _row(
                "A",
                f"CoM-Y RMS p2p without optimization, {f} [m]",
                _f(r["without_opt_m"]),
                _f(r["paper_without_opt_m"]),
                "—",
                None,
            )
        )
        out.append(
            _row(
                "A",
                f"ratio without / with, {f}",
                f"{r['ratio']:.1f}×",
                f"{r['paper_ratio']:.1f}×",
                "≥ 2×",
                r["at_most_half"],
            )
        )
        out.append(
            _row(
                "A",
                f"roll/pitch RMS with optimization, {f} [rad]",
                _f(r["roll_pitch_rms_rad"]),
                "—",
                "< 0.01",
                r["roll_pitch_rms_rad"] < 0.01,
            )
        )
        out.append(
            _row(
                "A",
                f"fell / QP failures, {f}",
                f"{_f(r['fell'])} / {r['qp_failures']}",
                "—",
                "no / 0",
                (not r["fell"]) and r["qp_failures"] == 0,
            )
        )
    return out


def tracking_goals(tde: dict[str, Any], pd: dict[str, Any]) -> list[Row]:
    """Rows for the three tracked joints (the HyArm's SAA, SFE, HR; another arm's first three)."""
    out = []
    names = list(tde["rms_error_rad"])
    tracked = [j for j in ("SAA", "SFE", "HR") if j in names] or names[:3]
    for j in tracked:
        e, p = tde["rms_error_rad"][j], pd["rms_error_rad"][j]
        out.append(
            _row(
                "B",
                f"{j} RMS tracking error, TDE [rad]",
                _f(e),
                "tracks (Fig. 9, no number)",
                "≤ 0.01",
                e <= 0.01,
            )
        )
        out.append(
            _row(
                "B",
                f"{j} PD / TDE error ratio",
                f"{p / max(e, 1e-12):.1f}×",
                "—",
                "≥ 5×",
                p >= 5 * e,
                PD_BASELINE_NOTE,
            )
        )
    out.append(_row("B", "fell", _f(tde["fell"]), "—", "no", not tde["fell"]))
    return out


def payload_goals(m: dict[str, Any]) -> list[Row]:
    return [
        _row(
            "C",
            "estimated mass [kg]",
            _f(m["estimated_mass_kg"], 3),
            "≈ 5 (error ≈ 0.5)",
            "—",
            None,
        ),
        _row(
            "C",
            "absolute error [kg]",
            _f(m["abs_error_kg"], 3),
            "≈ 0.5",
            "≤ 0.1",
            m["abs_error_kg"] <= 0.1,
        ),
        _row(
            "C",
            "settling time to 10 % [s]",
            _f(m["settling_time_s"], 2),
            "≈ 1 (Fig. 10)",
            "≤ 1.5",
            m["settling_time_s"] <= 1.5,
        ),
        _row(
            "C",
            "CoM used by the platform includes it",
            _f(m["com_updated"]),
            "yes",
            "yes",
            bool(m["com_updated"]),
        ),
        _row("C", "fell", _f(m["fell"]), "no", "no", not m["fell"]),
    ]


def walk_goals(m: dict[str, Any], label: str) -> list[Row]:
    e = f"D {label}"
    return [
        _row(
            e,
            "mean forward speed [m/s]",
            _f(m["mean_speed_mps"], 3),
            "slow (not given)",
            "≥ 0.10",
            m["mean_speed_mps"] >= 0.10,
        ),
        _row(e, "fell", _f(m["fell"]), "no", "no", not m["fell"]),
        _row(
            e,
            "min stability margin [m]",
            _f(m["min_stability_margin_m"], 3),
            "—",
            "≥ 0.02",
            m["min_stability_margin_m"] >= 0.02,
        ),
        _row(
            e,
            "max leg torque / limit",
            _f(m["max_leg_torque_ratio"], 3),
            "hips close to limits",
            "≤ 1.0",
            m["max_leg_torque_ratio"] <= 1.0,
            note=TORQUE_ROWS_NOTE,
        ),
        _row(
            e,
            "lateral drift [m]",
            _f(m["lateral_drift_m"], 3),
            "—",
            "≤ 0.1",
            m["lateral_drift_m"] <= 0.1,
        ),
        _row(e, "QP failures", str(m["qp_failures"]), "—", "0", m["qp_failures"] == 0),
        *estimator_goals(m, e),
    ]


def estimator_goals(m: dict[str, Any], e: str) -> list[Row]:
    """The base-state estimator's walking goals, where it ran (the realistic world): velocity
    RMSE ≤ 0.02 m/s, horizontal drift ≤ 2 % of the distance walked, yaw drift ≤ 0.02 rad/min."""
    if "base_velocity_rmse_mps" not in m:
        return []
    minutes = max(float(m.get("sim_time_s", 60.0)) / 60.0, 1e-9)
    yaw_rate = float(m["yaw_drift_rad"]) / minutes
    frac = float(m["base_position_drift_fraction"])
    return [
        _row(e, "estimator: base velocity RMSE [m/s]", _f(m["base_velocity_rmse_mps"], 4), "—",
             "≤ 0.02", m["base_velocity_rmse_mps"] <= 0.02),
        _row(e, "estimator: horizontal drift / distance walked", _f(frac, 3), "—", "≤ 0.02",
             frac <= 0.02),
        _row(e, "estimator: yaw drift [rad/min]", _f(yaw_rate, 4), "—", "≤ 0.02",
             yaw_rate <= 0.02),
    ]  # fmt: skip


def workspace_goals(ws: dict[str, dict[str, Any]]) -> list[Row]:
    up, rot, al = ws.get("elbow-up"), ws.get("elbow-down-rotated"), ws.get("elbow-down-aligned")
    if not (up and rot and al):
        return []
    return [
        _row(
            "workspace",
            "elbow-up reaches the ground (area m²)",
            f"{_f(up['reaches_ground'])} ({up['ground_reach_area_m2']:.3f})",
            "yes",
            "yes",
            bool(up["reaches_ground"]),
        ),
        _row(
            "workspace",
            "elbow-up uniform front/above/below (uniformity)",
            f"{up['uniformity']:.2f} (front {up['front_volume_m3']:.3f}, above "
            f"{up['above_volume_m3']:.3f}, below {up['below_volume_m3']:.3f} m³)",
            "uniform",
            "most uniform of the three",
            up["uniformity"] >= max(rot["uniformity"], al["uniformity"]),
        ),
        _row(
            "workspace",
            "elbow-down-rotated reaches the ground",
            f"{_f(rot['reaches_ground'])} ({rot['ground_reach_area_m2']:.3f} m²)",
            "yes",
            "yes",
            bool(rot["reaches_ground"]),
        ),
        _row(
            "workspace",
            "elbow-down-rotated left/right asymmetric (symmetry 0–1)",
            f"{rot['lateral_symmetry']:.2f}",
            "asymmetric",
            "< 0.5",
            rot["lateral_symmetry"] < 0.5,
        ),
        _row(
            "workspace",
            "elbow-down-aligned larger in front than elbow-up [m³]",
            f"{al['front_volume_m3']:.3f} vs {up['front_volume_m3']:.3f}",
            "larger",
            "larger",
            al["front_volume_m3"] > up["front_volume_m3"],
        ),
        _row(
            "workspace",
            "elbow-down-aligned larger above than elbow-up [m³]",
            f"{al['above_volume_m3']:.3f} vs {up['above_volume_m3']:.3f}",
            "larger",
            "larger",
            al["above_volume_m3"] > up["above_volume_m3"],
        ),
        _row(
            "workspace",
            "elbow-down-aligned does not reach the ground",
            _f(not al["reaches_ground"]),
            "yes",
            "yes",
            not al["reaches_ground"],
        ),
    ]
