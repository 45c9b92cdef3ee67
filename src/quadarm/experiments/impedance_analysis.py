"""The impedance experiment's metrics, figures and goals (docs/metrics.md, docs/impedance.md).

The closed-form reference of the free-space pushes is the commanded target dynamics
``M_d ë + D ė + K e = F(t)`` driven by the pushes' force along each axis (``scipy.signal.lsim``
of ``1 / (M_d s² + D s + K)``), against the plant's true hand position.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import numba as nb
import numpy as np

from quadarm.experiments.impedance import (
    CONTACT_PHASE_S,
    FORCE_RAMP_S,
    FORCE_SETTLE_S,
    GOAL_FORCE_RMS_N,
    GOAL_STIFFNESS_REL,
    STEADY_WINDOW_S,
    TARGET_MASS_KG,
    ImpedanceExperimentConfig,
    ImpedanceTask,
    push_times,
)

if TYPE_CHECKING:
    from quadarm.experiments.loop import LoopStats

AXIS_INDEX = {"x": 0, "y": 1, "z": 2}


def task_log(task: ImpedanceTask) -> dict[str, np.ndarray]:
    """The task's per-tick log as arrays: t, hand position (world, true) [m], contact force
    (plant) [N], commanded force [N], sensed contact force [N], mode (0 joint hold, 1
    impedance, 2 approach, 3 force control)."""
    a = np.array(task.log, dtype=float).reshape(-1, 8)
    return {
        "t": a[:, 0],
        "hand_W": a[:, 1:4],
        "contact_force_N": a[:, 4],
        "force_cmd_N": a[:, 5],
        "force_sensed_N": a[:, 6],
        "mode": a[:, 7],
    }


def closed_form(
    t: np.ndarray, force: np.ndarray, mass: float, damping: float, stiffness: float
) -> np.ndarray:
    """Displacement [m] of ``mass ë + damping ė + stiffness e = force(t)`` from rest, the
    force linear between samples: ``scipy.signal.lsim(([1], [mass, damping, stiffness]),
    force, t − t[0])``, whose per-sample Python loop is compiled here (:func:`_propagate`);
    the same values (tests/test_impedance.py, against ``lsim``), ≈ 5× faster on a push's
    window, where the fit calls it ≈ 25 times per axis."""
    from scipy import linalg
    from scipy.signal import lti

    ss = lti([1.0], [mass, damping, stiffness])._as_ss()
    A, B, C, D = (np.asarray(x) for x in (ss.A, ss.B, ss.C, ss.D))
    T = np.asarray(t, dtype=float) - t[0]
    n, ni = A.shape[0], B.shape[1]
    x = np.zeros((T.size, n), dtype=A.dtype)  # from rest at T[0] = 0
    U = np.asarray(force, dtype=float).reshape(-1, 1)
    if T.size < 2 or U.shape[0] != T.size:
        raise ValueError(f"{T.size} samples and {U.shape[0]} forces; valid: ≥ 2, as many")
    dt = T[1] - T[0]
    if not np.allclose(np.diff(T), dt):
        raise ValueError("the samples are not equally spaced")
    if np.any(U):
        # the state and a first-order hold of the input, exactly discretised over dt: the
        # exponential of the augmented matrix [[A dt, B dt, 0], [0, 0, I], [0, 0, 0]]
        M = np.zeros((n + 2 * ni, n + 2 * ni))
        M[:n, :n], M[:n, n : n + ni] = A * dt, B * dt
        M[n : n + ni, n + ni :] = np.identity(ni)
        E = linalg.expm(M.T)
        # contiguous copies: what np.dot inside the compiled loop would copy them to
        Ad, Bd1 = np.ascontiguousarray(E[:n, :n]), np.ascontiguousarray(E[n + ni :, :n])
        _propagate(x, U, Ad, np.ascontiguousarray(E[n : n + ni, :n] - Bd1), Bd1)
    else:
        _propagate_free(x, np.ascontiguousarray(linalg.expm(A.T * dt)))
    return np.asarray(np.squeeze(x @ C.T) + np.squeeze(U @ D.T), dtype=float)


@nb.njit(cache=True)
def _propagate(x, U, Ad, Bd0, Bd1):  # type: ignore[no-untyped-def]
    """``x[i] = x[i−1] Ad + U[i−1] Bd0 + U[i] Bd1``: the products ``np.dot`` on the BLAS
    routines NumPy's ``@`` calls on these shapes (the same bits)."""
    for i in range(1, x.shape[0]):
        x[i] = np.dot(x[i - 1], Ad) + np.dot(U[i - 1], Bd0) + np.dot(U[i], Bd1)


@nb.njit(cache=True)
def _propagate_free(x, Ad):  # type: ignore[no-untyped-def]
    """``x[i] = x[i−1] Ad`` (no input)."""
    for i in range(1, x.shape[0]):
        x[i] = np.dot(x[i - 1], Ad)


def _fit(
    t: np.ndarray, force: np.ndarray, x: np.ndarray, k0: float, d0: float
) -> tuple[float, float]:
    """Stiffness [N/m] and damping [N·s/m] of the closed form (with the target mass) that fit
    the displacement best (least squares)."""
    from scipy.optimize import least_squares

    def resid(p: np.ndarray) -> np.ndarray:
        return closed_form(t, force, TARGET_MASS_KG, p[1] * d0, p[0] * k0) - x

    res = least_squares(resid, np.array([1.0, 1.0]), bounds=([0.05, 0.01], [20.0, 20.0]))
    return float(res.x[0] * k0), float(res.x[1] * d0)


def free_space(config: ImpedanceExperimentConfig, log: dict[str, np.ndarray]) -> dict[str, Any]:
    """Per pushed axis: apparent (static) stiffness, fitted stiffness and damping, and the
    displacement's RMS difference to the commanded closed form."""
    imp = config.impedance()
    K, D = float(imp.K[0]), float(imp.D[0])
    t, hand = log["t"], log["hand_W"]
    out: dict[str, Any] = {}
    F = config.push_force_n
    for axis, t_on, t_off in push_times(config):
        i = AXIS_INDEX[axis]
        before = (t >= t_on - STEADY_WINDOW_S) & (t < t_on)
        steady = (t >= t_off - STEADY_WINDOW_S) & (t < t_off)
        if not before.any() or not steady.any():
            continue
        x_rest = float(hand[before, i].mean())
        dx = float(hand[steady, i].mean()) - x_rest
        window = (t >= t_on - 0.1) & (t < t_off + 0.9)
        tw = t[window]
        force = np.where((tw >= t_on) & (tw < t_off), F, 0.0)
        x = hand[window, i] - x_rest
        ref = closed_form(tw, force, TARGET_MASS_KG, D, K)
        k_fit, d_fit = _fit(tw, force, x, K, D)
        out[axis] = {
            "stiffness": F / dx if abs(dx) > 1e-9 else float("inf"),
            "stiffness_fit": k_fit,
            "damping_fit": d_fit,
            "rms_vs_closed_form_m": float(np.sqrt(np.mean((x - ref) ** 2))),
        }
    return out


def contact(config: ImpedanceExperimentConfig, log: dict[str, np.ndarray]) -> dict[str, Any]:
    """The contact phase: when contact was made, and the contact force's mean, RMS error to
    the command and maximum over the hold (from ``FORCE_SETTLE_S`` after the ramp)."""
    t, f, mode = log["t"], log["contact_force_N"], log["mode"]
    in_force = mode >= 3.0
    nan = float("nan")
    if not in_force.any():
        return {"contact_time_s": nan, "contact_force_mean_N": nan,
                "contact_force_rms_error_N": nan, "contact_force_max_N": nan,
                "contact_hold_s": 0.0, "sensed_force_rms_error_N": nan}  # fmt: skip
    t_contact = float(t[np.argmax(in_force)])
    hold = t >= t_contact + FORCE_RAMP_S + FORCE_SETTLE_S
    held = f[hold]
    err = held - config.force_n
    sensed = log["force_sensed_N"][hold] - f[hold]
    return {
        "contact_time_s": t_contact,
        "contact_force_mean_N": float(held.mean()) if held.size else nan,
        "contact_force_rms_error_N": float(np.sqrt(np.mean(err**2))) if held.size else nan,
        "contact_force_max_N": float(f[in_force].max()),
        "contact_hold_s": float(held.size * (t[1] - t[0])) if held.size else 0.0,
        "sensed_force_rms_error_N": float(np.sqrt(np.mean(sensed**2))) if held.size else nan,
    }


def impedance_metrics(
    config: ImpedanceExperimentConfig,
    log: dict[str, Any],
    stats: LoopStats,
    task: ImpedanceTask,
) -> dict[str, Any]:
    """The run's metrics (definitions in docs/metrics.md)."""
    tl = task_log(task)
    imp = config.impedance()
    K, D = float(imp.K[0]), float(imp.D[0])
    free = free_space(config, tl)
    nan = float("nan")
    k_app = [free[a]["stiffness"] for a in config.axes if a in free]
    rel = [abs(k / K - 1.0) for k in k_app]
    d_fit = [free[a]["damping_fit"] for a in config.axes if a in free]
    out: dict[str, Any] = {
        "experiment": "impedance",
        "stiffness_cmd_N_per_m": K,
        "damping_cmd_Ns_per_m": D,
        "target_mass_kg": TARGET_MASS_KG,
        "force_cmd_N": config.force_n,
        "push_force_N": config.push_force_n,
        "axes": config.axes,
        "apparent_stiffness_N_per_m": float(np.mean(k_app)) if k_app else nan,
        "stiffness_error_rel": float(max(rel)) if rel else nan,
        "apparent_damping_Ns_per_m": float(np.mean(d_fit)) if d_fit else nan,
        "damping_error_rel": float(max(abs(d / D - 1.0) for d in d_fit)) if d_fit else nan,
        "displacement_rms_vs_closed_form_m": float(
            np.sqrt(np.mean([free[a]["rms_vs_closed_form_m"] ** 2 for a in free]))
        )
        if free
        else nan,
    }
    for a in config.axes:
        if a in free:
            out[f"apparent_stiffness_{a}_N_per_m"] = free[a]["stiffness"]
            out[f"fitted_stiffness_{a}_N_per_m"] = free[a]["stiffness_fit"]
            out[f"apparent_damping_{a}_Ns_per_m"] = free[a]["damping_fit"]
    out.update(contact(config, tl))
    rpy = log["base_rpy"]
    margins = log["stability_margin_m"]
    base = log["base_pos_W"]
    out.update(
        {
            **stats.metrics(),
            "min_stability_margin_m": float(np.nanmin(margins)) if margins.size else nan,
            "max_base_tilt_rad": float(np.max(np.hypot(rpy[:, 0], rpy[:, 1]))),
            "max_base_shift_m": float(np.max(np.linalg.norm(base - base[0], axis=1))),
            "max_leg_torque_ratio": stats.max_torque_ratio_legs,
            "contact_phase_s": CONTACT_PHASE_S,
            "seed": config.seed,
        }
    )
    return out


def impedance_figures(config: ImpedanceExperimentConfig, task: ImpedanceTask, out: Path) -> None:
    """``fig_impedance_displacement.png``: each push's displacement against the closed form;
    ``fig_impedance_contact_force.png``: the contact force against the command."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    tl = task_log(task)
    t, hand = tl["t"], tl["hand_W"]
    imp = config.impedance()
    K, D = float(imp.K[0]), float(imp.D[0])
    # the pushes the run reached (one that fell stops early): each a window and a rest before
    pushes = [
        (axis, t_on, t_off) for axis, t_on, t_off in push_times(config)
        if t.size > 1 and t[-1] >= t_off
    ]  # fmt: skip
    fig, axs = plt.subplots(
        max(len(pushes), 1), 1, figsize=(7, 2.4 * max(len(pushes), 1)), squeeze=False
    )
    if not pushes:
        axs[0, 0].text(0.5, 0.5, "the run stopped before the first push ended", ha="center",
                       transform=axs[0, 0].transAxes)  # fmt: skip
    for ax, (axis, t_on, t_off) in zip(axs[:, 0], pushes, strict=False):
        i = AXIS_INDEX[axis]
        w = (t >= t_on - 0.2) & (t < t_off + 0.9)
        before = (t >= t_on - STEADY_WINDOW_S) & (t < t_on)
        x = (hand[w, i] - hand[before, i].mean()) * 1e3
        force = np.where((t[w] >= t_on) & (t[w] < t_off), config.push_force_n, 0.0)
        ref = closed_form(t[w], force, TARGET_MASS_KG, D, K) * 1e3
        ax.plot(t[w], x, label="hand (plant)")
        ax.plot(t[w], ref, "--", label=f"closed form, K {K:g} N/m, D {D:.0f} N·s/m")
        ax.set_ylabel(f"{axis} displacement [mm]")
        ax.legend(fontsize=8)
    axs[-1, 0].set_xlabel("t [s]")
    fig.suptitle(f"impedance, {config.setup.robot}: {config.push_force_n:g} N on the hand")
    fig.tight_layout()
    fig.savefig(out / "fig_impedance_displacement.png", dpi=110)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(7, 3))
    sel = t >= config.contact_start_s - 0.2
    ax.plot(t[sel], tl["contact_force_N"][sel], label="contact force (plant)")
    ax.plot(t[sel], tl["force_sensed_N"][sel], alpha=0.5, label="wrist sensor")
    ax.plot(t[sel], tl["force_cmd_N"][sel], "--", label="commanded")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("normal force [N]")
    ax.legend(fontsize=8)
    fig.suptitle(f"hand on the surface, {config.force_n:g} N commanded")
    fig.tight_layout()
    fig.savefig(out / "fig_impedance_contact_force.png", dpi=110)
    plt.close(fig)


def impedance_goals(m: dict[str, Any]) -> list[dict[str, Any]]:
    """Goal rows (``report.goals``' form) of one run: stiffness, contact force, balance."""
    k = m.get("stiffness_cmd_N_per_m", float("nan"))
    tag = f"K {k:g} N/m"

    def row(quantity: str, ours: str, goal: str, met: bool | None) -> dict[str, Any]:
        return {"experiment": "impedance", "quantity": quantity, "ours": ours, "paper": "—",
                "goal": goal, "met": met}  # fmt: skip

    rel = float(m.get("stiffness_error_rel", float("nan")))
    rms = float(m.get("contact_force_rms_error_N", float("nan")))
    fell = bool(m.get("fell", True))
    margin = float(m.get("min_stability_margin_m", float("nan")))
    return [
        row(f"apparent stiffness, {tag} [N/m]", f"{m.get('apparent_stiffness_N_per_m'):.0f}",
            f"within {GOAL_STIFFNESS_REL:.0%} of {k:g}", rel <= GOAL_STIFFNESS_REL),
        row(f"contact force RMS error, {m.get('force_cmd_N'):g} N, {tag} [N]", f"{rms:.2f}",
            f"≤ {GOAL_FORCE_RMS_N:g}", rms <= GOAL_FORCE_RMS_N),
        row(f"contact force mean, {tag} [N]", f"{m.get('contact_force_mean_N'):.2f}", "—",
            None),
        row(f"trunk balanced (no fall, margin > 0), {tag}",
            f"{'fell' if fell else 'yes'}, {margin:.3f} m", "no fall, margin > 0",
            (not fell) and margin > 0),
    ]  # fmt: skip
