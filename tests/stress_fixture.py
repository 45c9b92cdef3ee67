"""A stress campaign's files without its simulations: every figure's parts with hand-made trials,
written by the campaign's own writer (``stress.campaign.write_campaign``: ``stress.json``,
``stress.md``, ``fig_<figure>.png``), so the schema is the real one."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from quadarm.stress.campaign import write_campaign
from quadarm.stress.figures import FIGURES, parts
from quadarm.stress.probes import Conditions


def _trial(value: float, passed: bool) -> dict[str, Any]:
    return {"value": value, "passed": passed, "detail": {"command": "quadarm experiment walk"}}


def _bisection(passing: float, failing: float, bounded: bool = True) -> dict[str, Any]:
    trials = [_trial(passing, True)] + ([_trial(failing, False)] if bounded else [])
    return {"value": passing, "failed_at": failing if bounded else None, "bounded": bounded,
            "resolution": abs(failing - passing), "trials": trials}  # fmt: skip


#: Each bisected figure's passing and failing value in the fixture (the goals: walking push
#: ≥ 300 N met, friction told ≤ 0.4 met, untold ≤ 0.45 not met, slope ≥ 10° at its range end).
VALUES = {
    "push_standing_max_N": (1200.0, 1600.0),
    "push_walking_min_survived_N": (600.0, 900.0),
    "push_hand_max_N": (800.0, 1200.0),
    "friction_walk_min": (0.3, 0.1),
    "friction_walk_min_untold": (0.5, 0.3),
    "slope_walk_max_deg": (20.0, 20.0),
    "step_height_max_m": (0.1, 0.2),
    "noise_multiple_max": (13.0, 25.0),
    "sensor_delay_max_ms": (12.0, 24.0),
}


def write_fake_campaign(
    out: Path, quick: bool = True, errors: dict[str, str] | None = None,
    only: tuple[str, ...] = (),
) -> dict[str, Any]:  # fmt: skip
    """Write a campaign into ``out`` (made if missing); returns ``stress.json``'s content."""
    out.mkdir(parents=True, exist_ok=True)
    c = Conditions()
    results: dict[str, list[dict[str, Any]]] = {}
    for f in FIGURES:
        if only and f.name not in only:
            continue
        found = []
        for part in parts(f, c, quick):
            if errors and (f"{f.name}[{part}]" if part else f.name) in errors:
                continue  # a failed part has no result, as in run_campaign
            if f.kind == "bisect":
                ok, bad = VALUES[f.name]
                found.append({"part": part, "bisection": _bisection(ok, bad, ok != bad)})
            elif f.kind == "sweep":
                found.append({"part": part, "trial": _trial(0.0, "kfe" not in part)})
            else:
                found.append({"part": part, "trial": _trial(0.5, True)})
        results[f.name] = found
    return write_campaign(out, results, dict(errors or {}), quick, c, 12.3, 2)
