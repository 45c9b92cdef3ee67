"""Figures of the experiments (matplotlib, Agg backend): PNG and SVG side by side."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
from collections.abc import Mapping, Sequence

import matplotlib.pyplot as plt
import numpy as np


def _short(joint: str, leg: str) -> str:
    """A leg joint's label: ``lf_haa_joint`` of ``LF`` → ``HAA``."""
    return joint.removeprefix(f"{leg.lower()}_").removesuffix("_joint").upper()


def save(fig: plt.Figure, stem: Path) -> list[Path]:
    """Save ``stem.png`` and ``stem.svg``; returns the paths."""
    paths = [stem.with_suffix(".png"), stem.with_suffix(".svg")]
    fig.savefig(paths[0], dpi=120, bbox_inches="tight")
    fig.savefig(paths[1], bbox_inches="tight")
    plt.close(fig)
    return paths


def com_y_figure(
    runs: list[tuple[dict[str, np.ndarray], str]], stem: Path, sharey: bool = True
) -> list[Path]:
    """Like the paper's Fig. 8: CoM Y actual (blue) and desired (red), one panel per run."""
    fig, axes = plt.subplots(
        len(runs), 1, figsize=(8, 2.6 * len(runs)), sharex=True, sharey=sharey, squeeze=False
    )
    for ax, (log, title) in zip(axes[:, 0], runs, strict=True):
        t = log["t"]
        ax.plot(t, log["com_W"][:, 1], color="tab:blue", label="actual CoM Y")
        ax.plot(t, log["com_des_W"][:, 1], color="tab:red", label="desired CoM Y")
        ax.set_ylabel("CoM Y [m]")
        ax.set_title(title, fontsize=10)
        ax.grid(alpha=0.3)
        ax.legend(loc="upper right", fontsize=8)
    axes[-1, 0].set_xlabel("time [s]")
    fig.tight_layout()
    return save(fig, stem)


def tracking_figure(
    log: dict[str, np.ndarray], joints: list[int], names: list[str], stem: Path, arm_start: int
) -> list[Path]:
    """Like the paper's Fig. 9: desired (red, solid) and actual (blue, dotted) arm joints, and
    on a right-hand axis the tracking error (actual − desired, grey) in mrad, which at the
    angles' scale is too small to see.

    ``joints`` are arm joint indices, ``names`` the arm joints' labels, ``arm_start`` the column
    of the first arm joint in the logged ``q``.
    """
    fig, axes = plt.subplots(len(joints), 1, figsize=(8, 2.3 * len(joints)), sharex=True)
    axes = np.atleast_1d(axes)
    t = log["t"]
    for ax, j in zip(axes, joints, strict=True):
        ax.plot(t, log["arm_q_des"][:, j], color="tab:red", label="desired")
        ax.plot(
            t,
            log["q"][:, arm_start + j],
            color="tab:blue",
            linestyle=":",
            linewidth=2,
            label="actual",
        )
        ax.set_ylabel(f"{names[j]} [rad]")
        ax.grid(alpha=0.3)
        err = ax.twinx()
        err.plot(t, (log["q"][:, arm_start + j] - log["arm_q_des"][:, j]) * 1e3, color="0.5",
                 lw=0.6, label="error (right) [mrad]")  # fmt: skip
        err.set_ylabel("error [mrad]", color="0.4")
        err.tick_params(axis="y", colors="0.4")
        lines = ax.get_lines() + err.get_lines()
        ax.legend(lines, [str(ln.get_label()) for ln in lines], loc="upper right", fontsize=8)
    axes[-1].set_xlabel("time [s]")
    fig.tight_layout()
    return save(fig, stem)


def payload_figure(
    log: dict[str, np.ndarray],
    true_mass: float,
    stem: Path,
    tare: tuple[float, float] | None = None,
    bias_kg: float = 0.0,
) -> list[Path]:
    """Like the paper's Fig. 10: the estimated payload against the attached mass. With a
    ``tare`` window [s] (the estimator's bias ``bias_kg`` [kg] averaged there, subtracted from
    its end on), the window is shaded and the untared estimate drawn beside the tared one."""
    fig, ax = plt.subplots(figsize=(8, 3))
    t = log["t"]
    est = log["payload_est_kg"]
    ax.plot(t, log["payload_true_kg"], color="tab:red", label="attached mass")
    if tare is not None:
        ax.axvspan(tare[0], tare[1], color="0.85", lw=0, label="tare window (arm unloaded)")
        after = t >= tare[1]
        ax.plot(t[after], est[after] + bias_kg, color="tab:blue", lw=0.8, ls=":",
                label=f"untared (bias {bias_kg:+.3f} kg)")  # fmt: skip
    ax.plot(t, est, color="tab:blue", label="estimate (1 Hz Butterworth)" + (
        ", tared" if tare is not None else ""))  # fmt: skip
    ax.set_xlabel("time [s]")
    ax.set_ylabel("payload [kg]")
    ax.set_ylim(-0.5, max(true_mass, 1.0) * 1.3)
    ax.grid(alpha=0.3)
    ax.legend(loc="lower right", fontsize=8)
    fig.tight_layout()
    return save(fig, stem)


def walk_figure(  # type: ignore[no-untyped-def]
    log: dict[str, np.ndarray],
    planner,
    effort: np.ndarray,
    stem: Path,
    leg_joints: Mapping[str, Sequence[str]],
) -> list[Path]:
    """Top view (CoM, support triangles at each lift-off, footholds); leg torques against their
    limits as one envelope per leg over the run (the largest |τ|/limit of the leg's joints,
    max over 0.25 s windows) and every leg joint over two gait cycles in the middle of the run
    (coloured by leg, each leg's swings shaded);
    with the base-state estimator, its errors over time.

    ``effort`` holds the leg joints' torque limits [Nm] and ``leg_joints`` their names per leg,
    in the logged order (legs first in ``tau_cmd``).
    """
    estimator = "base_pos_est_W" in log
    rows = 4 if estimator else 3
    fig, axes = plt.subplots(
        rows, 1, figsize=(9, 3.2 * rows), gridspec_kw={"height_ratios": [1.2] + [1] * (rows - 1)}
    )
    ax = axes[0]
    com = log["com_W"]
    ax.plot(com[:, 0], com[:, 1], color="tab:blue", lw=1.2, label="CoM (actual)")
    ax.plot(log["com_des_W"][:, 0], log["com_des_W"][:, 1], color="tab:red", lw=0.8, ls="--",
            label="CoM (desired)")  # fmt: skip
    for _t, _leg, stance_feet, _target in planner.liftoffs:
        tri = np.vstack([stance_feet[:, :2], stance_feet[:1, :2]])
        ax.plot(tri[:, 0], tri[:, 1], color="0.75", lw=0.4)
    if planner.touchdowns:
        td = np.array([p for _, _, p in planner.touchdowns])
        ax.scatter(td[:, 0], td[:, 1], s=10, color="k", marker="x", label="footholds")
    ax.set_aspect("equal", adjustable="datalim")  # fill the panel rather than pad it
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title("top view: CoM and support triangles at each lift-off", fontsize=10)
    ax.legend(loc="upper left", fontsize=8)
    ax.grid(alpha=0.3)
    t = log["t"]
    ratio = np.abs(log["tau_cmd"][:, : effort.size]) / effort
    sizes = [len(j) for j in leg_joints.values()]
    bounds = np.cumsum([0, *sizes])
    # envelope per leg: max over the leg's joints, then over 0.25 s windows
    dt = float(t[1] - t[0]) if t.size > 1 else 1e-3
    w = max(1, round(0.25 / dt))
    n_win = max(1, t.size // w)
    ax2 = axes[1]
    for i, leg in enumerate(leg_joints):
        leg_max = ratio[:, bounds[i] : bounds[i + 1]].max(axis=1)
        env = leg_max[: n_win * w].reshape(n_win, w).max(axis=1)
        ax2.step(t[: n_win * w : w], env, where="post", lw=0.9, label=leg)
    ax2.axhline(1.0, color="r", lw=1, ls="--", label="limit")
    ax2.set_xlabel("time [s]")
    ax2.set_ylabel("max |τ| / limit")
    ax2.set_title("leg torques against their limits: envelope per leg (commanded)", fontsize=10)
    ax2.legend(loc="lower right", fontsize=7, ncol=5)
    ax2.grid(alpha=0.3)
    ax3 = axes[2]
    cycle = float(planner.config.cycle_s)
    mid = 0.5 * (t[0] + t[-1]) if t.size else 0.0
    t0, t1 = mid - cycle, mid + cycle
    zoom = (t >= t0) & (t <= t1)
    # a leg's colour as in the envelope above, a joint's line style by its place in the leg;
    # the leg's swings shaded in its colour (lift-off to the leg's next touchdown)
    styles = ("-", "--", ":", "-.")
    for i, (leg, joints) in enumerate(leg_joints.items()):
        colour = f"C{i}"
        for j, joint in enumerate(joints):
            k = bounds[i] + j
            ax3.plot(t[zoom], ratio[zoom, k], lw=0.8, color=colour, ls=styles[j % len(styles)],
                     label=f"{leg} {_short(joint, leg)}")  # fmt: skip
        downs = sorted(td_t for td_t, td_leg, _ in planner.touchdowns if td_leg == i)
        for lo_t, lo_leg, _, _ in planner.liftoffs:
            if lo_leg != i or lo_t > t1:
                continue
            end = next((d for d in downs if d > lo_t), t1)
            if end >= t0:
                ax3.axvspan(max(lo_t, t0), min(end, t1), color=colour, alpha=0.12, lw=0)
    ax3.axhline(1.0, color="r", lw=1, ls="--")
    ax3.set_xlim(t0, t1)
    # room above the limit line for the legend
    ax3.set_ylim(0.0, max(1.4, 1.05 * float(ratio[zoom].max())) if zoom.any() else 1.4)
    ax3.set_xlabel("time [s]")
    ax3.set_ylabel("|τ| / limit")
    ax3.set_title(
        f"every leg joint over two gait cycles ({2 * cycle:.1f} s; shaded: that leg's swing)",
        fontsize=10,
    )
    ax3.legend(loc="upper right", fontsize=6, ncol=len(leg_joints))
    ax3.grid(alpha=0.3)
    if estimator:
        ax4 = axes[3]
        v_err = np.linalg.norm(log["base_vel_est_W"] - log["base_vel_W"], axis=1)
        p_err = np.linalg.norm(log["base_pos_est_W"][:, :2] - log["base_pos_W"][:, :2], axis=1)
        ax4.plot(t, v_err * 1e3, lw=0.5, color="tab:orange", label="‖v̂ − v‖ [mm/s]")
        ax4.set_ylabel("velocity error [mm/s]")
        ax4b = ax4.twinx()
        ax4b.plot(t, p_err * 1e3, lw=1.2, color="tab:purple", label="horizontal ‖p̂ − p‖ [mm]")
        ax4b.set_ylabel("position drift [mm]")
        ax4.set_xlabel("time [s]")
        ax4.set_title("base-state estimator against the plant", fontsize=10)
        lines = ax4.get_lines() + ax4b.get_lines()
        ax4.legend(lines, [str(ln.get_label()) for ln in lines], loc="upper right", fontsize=8)
        ax4.grid(alpha=0.3)
    fig.tight_layout()
    return save(fig, stem)
