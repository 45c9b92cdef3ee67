"""The brace experiment's metrics (docs/metrics.md) and its goals (the fifth-limb issue)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from quadarm.experiments.paper import CaseResult

if TYPE_CHECKING:
    from quadarm.experiments.base import Log
    from quadarm.experiments.brace import BraceConfig, BraceReference
    from quadarm.experiments.loop import LoopStats

LEGS = ("LF", "RF")
#: The hand counts as touching the floor above this normal force [N] (for the slip).
TOUCH_N = 10.0


def brace_metrics(
    config: BraceConfig, log: Log, stats: LoopStats, ref: BraceReference
) -> dict[str, Any]:
    """The brace's metrics (docs/metrics.md) from the log and the reference's hand samples."""
    T = ref.times
    t = log["t"]
    com = log["com_W"]
    # the CoM's shift from the shift's start to the lift-off; NaN where the run stopped before
    # the lift (a fall): the shift was not completed
    if t.size and t[-1] >= T.lift:
        i_shift = int(np.searchsorted(t, T.shift))
        i_lift = min(int(np.searchsorted(t, T.lift)), len(t) - 1)
        com_shift = float(np.linalg.norm(com[i_lift, :2] - com[i_shift, :2]))
    else:
        com_shift = float("nan")
    lifted = t >= T.lift
    margins = log["stability_margin_m"][lifted]
    smp = np.array(ref.samples).reshape(-1, 8)
    ts = smp[:, 0]
    braced = ts >= T.contact if ref.support else np.zeros(len(ts), dtype=bool)
    held = ts >= T.lift
    free = ts < T.descend if ref.support else np.ones(len(ts), dtype=bool)  # must not touch
    shifting = (ts >= T.shift) & (ts < T.lift) if ref.support else np.zeros(len(ts), dtype=bool)
    slip = float("nan")
    force = force_qp = float("nan")
    touching = braced & (smp[:, 4] > TOUCH_N)
    if ref.support and touching.any():  # from touchdown on, the samples in contact
        xy = smp[touching, 1:3]
        slip = float(np.max(np.linalg.norm(xy - xy[0], axis=1)))
    if ref.support and (braced & held).any():
        force = float(np.mean(smp[braced & held, 4]))
        force_qp = float(np.mean(smp[braced & held, 7]))
    legs = slice(0, ref.controller.robot.n_legs)
    tau = np.abs(log["tau_cmd"][:, legs]) / ref.plant.effort[legs]
    return {
        "experiment": "brace",
        "leg": config.leg,
        "hand_support": config.hand_support,
        "hand_point_m": list(ref.point_m),
        "min_stability_margin_m": float(np.nanmin(margins)) if margins.size else float("nan"),
        "max_leg_torque_ratio": stats.max_torque_ratio_legs,
        "max_leg_torque_ratio_lifted": float(tau[lifted].max()) if lifted.any() else float("nan"),
        "com_shift_m": com_shift,
        "com_shift_planned_m": float(np.linalg.norm(ref.com_target_W[:2] - ref.com0_W[:2])),
        "hand_force_N": force,
        "hand_force_qp_N": force_qp,
        "hand_slip_m": slip,
        # the floor's largest force on the arm where the hand should not touch (no support)
        "hand_unplanned_contact_N": float(np.max(smp[free, 4])) if free.any() else 0.0,
        # the floor's mean force on the hand while the CoM shifts (≈ 0: the hand never landed)
        "hand_force_shift_N": float(np.mean(smp[shifting, 4])) if shifting.any() else float("nan"),
        "descent_ik_error_m": ref.descent_ik_error_m,
        "lift_time_s": T.lift,
        "hold_s": config.duration_s,
        **stats.metrics(),
        "seed": config.seed,
    }


#: The issue's goals: with hand support the CoM shift ≥ 50 % smaller and the leg torque ratio
#: ≥ 20 % lower than without; margin ≥ 0.03 m; hand slip ≤ 5 mm; no fall.
GOAL_SHIFT_REDUCTION = 0.5
GOAL_TORQUE_REDUCTION = 0.2
GOAL_MARGIN_M = 0.03
GOAL_SLIP_M = 0.005


def brace_goal_checks(with_hand: dict[str, Any], without: dict[str, Any]) -> dict[str, bool]:
    """Each goal of one leg, met or not, from the metrics with and without hand support."""
    shift_w, shift_0 = with_hand["com_shift_m"], without["com_shift_m"]
    tau_w, tau_0 = with_hand["max_leg_torque_ratio"], without["max_leg_torque_ratio"]
    return {
        "com_shift": bool(shift_w <= (1.0 - GOAL_SHIFT_REDUCTION) * shift_0),
        "leg_torque": bool(tau_w <= (1.0 - GOAL_TORQUE_REDUCTION) * tau_0),
        "margin": bool(with_hand["min_stability_margin_m"] >= GOAL_MARGIN_M),
        "slip": bool(with_hand["hand_slip_m"] <= GOAL_SLIP_M),
        "no_fall": bool(not with_hand["fell"]),
    }


#: Braced, the CoM already lies inside the support polygon of the three feet and the hand, so
#: the plan moves it by (almost) nothing: the smaller shift is the plan's, by its construction.
SHIFT_NOTE = (
    "met by the plan's construction: braced, the CoM already lies inside the polygon of the "
    "three feet and the hand, so the planned shift is {planned}; the row measures that the "
    "trunk follows the plan"
)


def _shift_note(with_hand: dict[str, Any], without: dict[str, Any]) -> dict[str, str]:
    """The note of the CoM shift row, where the plan alone meets its goal."""
    planned = with_hand.get("com_shift_planned_m")
    if planned is None or planned > (1.0 - GOAL_SHIFT_REDUCTION) * without["com_shift_m"]:
        return {}
    return {"note": SHIFT_NOTE.format(planned=f"{planned:.3f} m")}


def brace_goals(results: Sequence[CaseResult]) -> list[dict[str, Any]]:
    """Goal rows (:mod:`quadarm.report.goals`' format, experiment ``brace``) for each leg whose
    runs with and without hand support both succeeded."""
    by = {(r.metrics.get("leg"), r.metrics.get("hand_support")): r.metrics for r in results if r.ok}
    rows: list[dict[str, Any]] = []

    def row(quantity: str, ours: str, goal: str, met: bool | None, **note: str) -> None:
        rows.append(
            {"experiment": "brace", "quantity": quantity, "ours": ours, "paper": "—",
             "goal": goal, "met": met, **note}
        )  # fmt: skip

    for leg in LEGS:
        w, n = by.get((leg, True)), by.get((leg, False))
        if w is None or n is None:
            continue
        ok = brace_goal_checks(w, n)
        row(
            f"{leg}: CoM shift before lift-off, hand / none [m]",
            f"{w['com_shift_m']:.3f} / {n['com_shift_m']:.3f}",
            "≥ 50 % smaller",
            ok["com_shift"],
            **_shift_note(w, n),
        )
        row(
            f"{leg}: max leg torque ratio, hand / none",
            f"{w['max_leg_torque_ratio']:.3f} / {n['max_leg_torque_ratio']:.3f}",
            "≥ 20 % lower",
            ok["leg_torque"],
        )
        row(
            f"{leg}: min stability margin with the hand [m]",
            f"{w['min_stability_margin_m']:.3f}",
            "≥ 0.03",
            ok["margin"],
        )
        row(f"{leg}: hand slip [m]", f"{w['hand_slip_m']:.4f}", "≤ 0.005", ok["slip"])
        row(f"{leg}: mean hand normal force [N]", f"{w['hand_force_N']:.0f}", "—", None)
        row(
            f"{leg}: fell with the hand (without)",
            f"{w['fell']} ({n['fell']})",
            "no",
            ok["no_fall"],
        )
    return rows
