"""Figures of the experiments (matplotlib, Agg backend): PNG and SVG side by side."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np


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
