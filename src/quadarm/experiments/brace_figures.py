"""The brace experiment's figure: CoM path with the support polygons, hand force, leg torques."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from quadarm.experiments.brace import BraceConfig, BraceReference


def brace_figure(
    config: BraceConfig, log: dict[str, Any], ref: BraceReference, effort_legs: np.ndarray,
    out_dir: Path,
) -> None:  # fmt: skip
    """``fig_brace.png``: (a) the plant's CoM path (x, y) with the four feet's polygon and the
    polygon after lift-off (with the hand's point when braced), (b) the hand's normal force
    (QP and measured on the floor), (c) each leg's largest torque ratio |τ|/limit over time."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from quadarm.planning.support import convex_hull_2d

    t = log["t"]
    com = log["com_W"]
    T = ref.times
    fig, ax = plt.subplots(1, 3, figsize=(15, 4.5))
    for pts, style, label in (
        (ref.support_points_xy(lifted=False), "k--", "before lift-off"),
        (ref.support_points_xy(lifted=True), "g-", "after lift-off"),
    ):
        hull = convex_hull_2d(pts)
        closed = np.vstack((hull, hull[:1]))
        ax[0].plot(closed[:, 0], closed[:, 1], style, label=label)
    ax[0].plot(com[:, 0], com[:, 1], "b-", lw=1.5, label="CoM (plant)")
    i_lift = min(int(np.searchsorted(t, T.lift)), len(t) - 1)
    ax[0].plot(com[i_lift, 0], com[i_lift, 1], "ro", label="CoM at lift-off")
    if ref.support:
        ax[0].plot(ref.ground_W[0], ref.ground_W[1], "m*", ms=12, label="hand")
    ax[0].set_aspect("equal")
    ax[0].set_xlabel("x [m]")
    ax[0].set_ylabel("y [m]")
    ax[0].legend(fontsize=7)
    ax[0].set_title("CoM and support polygons")

    smp = np.array(ref.samples).reshape(-1, 8)
    ax[1].plot(smp[:, 0], smp[:, 4], label="measured (floor on arm)")
    ax[1].plot(smp[:, 0], smp[:, 7], "--", label="GRF QP (normal)")
    for x in (T.contact, T.lift):
        ax[1].axvline(x, color="0.6", lw=0.8)
    ax[1].set_xlabel("t [s]")
    ax[1].set_ylabel("hand normal force [N]")
    ax[1].legend(fontsize=7)
    ax[1].set_title("hand force")

    n = len(effort_legs)
    ratio = np.abs(log["tau_cmd"][:, :n]) / effort_legs
    names = ("LF", "RF", "LH", "RH")
    for k in range(n // 3):
        ax[2].plot(t, ratio[:, 3 * k : 3 * k + 3].max(axis=1), lw=0.8, label=names[k % 4])
    ax[2].axvline(T.lift, color="0.6", lw=0.8)
    ax[2].set_xlabel("t [s]")
    ax[2].set_ylabel("max |τ| / limit per leg")
    ax[2].legend(fontsize=7)
    ax[2].set_title("leg torques")
    support = "hand support" if config.hand_support else "no hand support"
    fig.suptitle(f"brace, {config.setup.robot}, {config.leg} lifted, {support}")
    fig.tight_layout()
    fig.savefig(out_dir / "fig_brace.png", dpi=110)
    plt.close(fig)
