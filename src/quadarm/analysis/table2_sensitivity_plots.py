"""The figure of :mod:`quadarm.analysis.table2_sensitivity` (``table2_sensitivity.png/svg``)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from quadarm.report.figures import save


def sensitivity_figure(res: dict[str, Any], stem: Path) -> list[Path]:
    """(a) CoM-Y peak to peak against the SAA centre: rigid trunk for the experiment pose and
    its one-joint variants (dotted where the arm comes within the floor clearance), closed-loop
    points with and without optimization, the paper's values, the chosen and the ``home``
    centres; (b) rigid trunk against each held joint at the pose's centre."""
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(13, 5))
    c = np.asarray(res["centres_rad"])
    clear = res["floor_clearance_m"]
    for name, row in res["rigid_by_centre"].items():
        y = 1e3 * np.asarray(row["p2p_m"])
        ok = np.asarray(row["clearance_m"]) >= clear
        main = name == "experiment pose"
        style = {"color": "k", "lw": 2.2} if main else {"lw": 0.9, "alpha": 0.8}
        (line,) = ax.plot(c, np.where(ok, y, np.nan), label=f"rigid trunk, {name}", **style)
        ax.plot(c, np.where(ok, np.nan, y), ls=":", color=line.get_color(), lw=style["lw"])
    if res["closed_loop"]:
        cl = res["closed_loop"]
        xc = [r["centre_rad"] for r in cl]
        ax.plot(
            xc,
            [1e3 * r["without"] for r in cl],
            "s-",
            color="tab:red",
            ms=6,
            label=f"closed loop without optimization, {res['freq_hz']} Hz",
        )
        ax.plot(
            xc,
            [1e3 * r["with"] for r in cl],
            "o-",
            color="tab:blue",
            ms=6,
            label=f"closed loop with optimization, {res['freq_hz']} Hz",
        )
    small = res.get("smallest_rigid_at_home_centre")
    if small and small["pose_rad"]:
        ax.plot(
            small["centre_rad"],
            1e3 * small["p2p_m"],
            "kx",
            ms=9,
            mew=2,
            label="rigid trunk, smallest over random held poses clear of the floor",
        )
    if res["paper_without_m"] is not None:
        ax.axhline(
            1e3 * res["paper_without_m"],
            color="tab:red",
            ls="--",
            lw=1,
            label="paper, without optimization",
        )
        ax.axhline(
            1e3 * res["paper_with_m"],
            color="tab:blue",
            ls="--",
            lw=1,
            label="paper, with optimization",
        )
    saa = res["saa"]
    ax.axvline(
        res["pose_rad"][saa],
        color="k",
        ls="-.",
        lw=1,
        label=f"experiment pose's centre {res['pose_rad'][saa]:.2f} rad",
    )
    ax.axvline(
        res["home_variant_centre_rad"],
        color="0.5",
        ls="-.",
        lw=1,
        label=f"home variant's centre {res['home_variant_centre_rad']:.2f} rad",
    )
    ax.set_xlabel(f"{saa} swing centre [rad] (swing ±{res['amplitude_rad']} rad)")
    ax.set_ylabel("CoM-Y peak to peak [mm]")
    ax.set_title(f"(a) {res['robot']}: against the swing centre", fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=6.5, loc="upper right")
    for name, row in res["rigid_by_joint"].items():
        x = np.asarray(row["angle_rad"]) - row["held_rad"]
        y = 1e3 * np.asarray(row["p2p_m"])
        ok = np.asarray(row["clearance_m"]) >= clear
        (line,) = bx.plot(x, np.where(ok, y, np.nan), label=f"{name} (held {row['held_rad']:.2f})")
        bx.plot(x, np.where(ok, np.nan, y), ls=":", color=line.get_color())
    bx.set_xlabel("held joint − its angle in the experiment pose [rad] (dotted: arm near floor)")
    bx.set_ylabel("rigid-trunk CoM-Y peak to peak [mm]")
    bx.set_title(f"(b) against each held joint, centre {res['pose_rad'][saa]:.2f} rad", fontsize=10)
    bx.grid(alpha=0.3)
    bx.legend(fontsize=7)
    fig.tight_layout()
    return save(fig, stem)
