"""``quadarm workspace``: the arm mounts' workspaces compared (paper Section III-C)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path


@dataclass(frozen=True)
class WorkspaceCmd:
    """Sample the arm's joint space per mount, drop collisions with trunk, legs and ground, and
    compare voxelised workspace metrics; writes metrics.json and Fig. 4-style figures."""

    mount: str = "all"
    """a paper mount, a .toml/.json mount file (xyz, rpy), or all"""
    samples: int | None = None
    """joint-space samples per mount (default 2**21, converged to < 2 %)"""
    voxel: float = 0.02
    """voxel edge [m]"""
    seed: int = 0
    """sampling seed"""
    out: Path | None = None
    """output folder (default runs/workspace-<UTC time>)"""

    def run(self) -> int:
        from quadarm.analysis.workspace import (
            DEFAULT_SAMPLES,
            WorkspaceConfig,
            ranking_table,
            run_workspace,
        )
        from quadarm.io.results import run_dir

        out = run_dir("workspace", self.out)
        cfg = WorkspaceConfig(
            mount=self.mount,
            samples=DEFAULT_SAMPLES if self.samples is None else self.samples,
            voxel=self.voxel,
            out=out,
            seed=self.seed,
        )
        metrics = run_workspace(cfg)
        print(ranking_table(metrics))
        print(f"results in {out}")
        return 0
