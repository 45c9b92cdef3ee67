"""``quadarm stress``: the robustness campaign (docs/stress.md)."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path


@dataclass(frozen=True)
class StressCmd:
    """Robustness campaign on the default robot (hyq-hyarm, realistic world): pushes standing,
    walking and on the hand, the lowest floor friction walked (told and not), slope, step,
    payload drop, sensor noise and delay, joint failures; writes stress.json, stress.md and a
    figure per search (docs/stress.md)."""

    out: Path | None = None
    """output folder (default runs/stress-<UTC time>)"""
    overwrite: bool = False
    """clear a non-empty --out first (without it such a folder is refused)"""
    quick: bool = False
    """shortened probes and coarse resolutions (a few minutes)"""
    json: bool = False
    """print stress.json's figures on stdout instead of the table"""
    workers: int = 2
    """worker processes"""
    only: str = ""
    """a comma-separated list of figures to run (default: all)"""

    def run(self) -> int:
        from quadarm.errors import ConfigError
        from quadarm.io.results import run_dir
        from quadarm.stress.campaign import run_campaign
        from quadarm.stress.figures import BY_NAME

        only = tuple(n for n in self.only.split(",") if n)
        for name in only:
            if name not in BY_NAME:
                raise ConfigError(f"--only {name!r} is not a figure; valid: {', '.join(BY_NAME)}")
        if not 1 <= self.workers <= 64:
            raise ConfigError(f"--workers {self.workers!r} is out of range; valid: 1 … 64")
        out = run_dir("stress", self.out, self.overwrite)
        summary = run_campaign(out.resolve(), self.quick, self.workers, only=only)
        if self.json:
            keys = [k for k in summary if k in BY_NAME]
            print(json.dumps({k: summary[k] for k in keys}, indent=2))
        else:
            print((out / "stress.md").read_text())
            print(f"stress: {out / 'stress.json'}")
        return 0 if not summary["errors"] else 1
