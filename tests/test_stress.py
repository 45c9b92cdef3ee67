"""The stress campaign's logic (stress/): bisection against a synthetic monotone predicate whose
limit is known, the summary and report of synthetic results, the probes' commands, the CLI's
refusals."""

from __future__ import annotations

import json

import numpy as np
import pytest

from quadarm.cli import main
from quadarm.errors import ConfigError
from quadarm.stress.bisect import Trial, bisect_limit
from quadarm.stress.campaign import summarise
from quadarm.stress.figures import BY_NAME, FIGURES, parts, probe_for, push_time
from quadarm.stress.probes import Conditions
from quadarm.stress.report import markdown


def _below(limit: float, calls: list[float]):  # type: ignore[no-untyped-def]
    def pred(x: float) -> Trial:
        calls.append(x)
        return Trial(x, x <= limit)

    return pred


@pytest.mark.parametrize("limit", [0.0, 17.3, 299.0, 300.0, 1234.5, 1599.0])
def test_largest_passing_value_within_resolution(limit: float) -> None:
    calls: list[float] = []
    b = bisect_limit(_below(limit, calls), 0.0, 1600.0, 25.0, known=True)
    assert b.bounded and b.value is not None and b.failed_at is not None
    assert b.value <= limit < b.failed_at and b.failed_at - b.value <= 25.0
    # 6 probes; the failing end is tried only when the bracket closed on it
    assert len(calls) == int(np.ceil(np.log2(1600 / 25))) + (b.failed_at == 1600.0)
    assert [t.value for t in b.trials] == calls


def test_smallest_passing_value_going_down() -> None:
    calls: list[float] = []
    b = bisect_limit(lambda x: (calls.append(x), Trial(x, x >= 0.37))[1], 0.9, 0.1, 0.025)
    assert b.value is not None and b.failed_at is not None
    assert b.failed_at < 0.37 <= b.value and b.value - b.failed_at <= 0.025 + 1e-12
    assert calls[0] == 0.9  # the passing end is checked when not known


def test_range_end_reported_as_unbounded_and_failing_start_as_none() -> None:
    b = bisect_limit(lambda x: Trial(x, True), 0.0, 100.0, 10.0, known=True)
    assert not b.bounded and b.value == 100.0 and b.failed_at is None
    assert b.trials[-1].value == 100.0  # the failing end was tried once
    c = bisect_limit(lambda x: Trial(x, x > 5.0), 0.0, 100.0, 10.0)
    assert c.value is None and len(c.trials) == 1


def test_bad_ranges_refused() -> None:
    with pytest.raises(ConfigError, match="resolution"):
        bisect_limit(lambda x: Trial(x, True), 0.0, 1.0, 0.0)
    with pytest.raises(ConfigError, match="empty"):
        bisect_limit(lambda x: Trial(x, True), 1.0, 1.0, 0.1)


def test_every_figure_of_the_issue_is_in_the_campaign() -> None:
    names = {f.name for f in FIGURES}
    assert names == {
        "push_standing_max_N", "push_walking_min_survived_N", "push_hand_max_N",
        "friction_walk_min", "friction_walk_min_untold", "slope_walk_max_deg",
        "step_height_max_m", "payload_drop_recovery_s", "noise_multiple_max",
        "sensor_delay_max_ms", "joint_failure_survived",
    }  # fmt: skip
    c = Conditions()
    assert parts(BY_NAME["push_walking_min_survived_N"], c, quick=False) == tuple(
        str(k) for k in range(8)
    )
    assert len(parts(BY_NAME["joint_failure_survived"], c, quick=False)) == 12


def test_probes_are_valid_experiment_runs() -> None:
    """Every probe's parameters make a config (the refusals would fire here) and its command
    names them; the walking pushes start one eighth of a cycle apart."""
    from quadarm.experiments.registry import make_config

    c = Conditions()
    for f in FIGURES:
        s = f.full
        value = s.failing if f.kind == "bisect" else 0.0
        for part in parts(f, c, quick=True):
            probe = probe_for(f.name, value, part, s, c)
            make_config(probe.experiment, {**c.overrides(), **dict(probe.params)})
            assert probe.command_line(c).startswith(f"quadarm experiment {probe.experiment}")
    untold = probe_for("friction_walk_min_untold", 0.4, "", BY_NAME["friction_walk_min"].full, c)
    assert untold.slip and untold.told_mu is None
    told = probe_for("friction_walk_min", 0.4, "", BY_NAME["friction_walk_min"].full, c)
    assert told.told_mu == 0.4 and not told.slip
    push = probe_for(
        "push_walking_min_survived_N", 300.0, "3", BY_NAME["friction_walk_min"].full, c
    )
    assert not push.distance and dict(push.params)["push"].startswith(f"{push_time(3, c):g}:0,300")
    times = np.array([push_time(k, c) for k in range(8)])
    np.testing.assert_allclose(np.diff(times), (times[1] - times[0]), atol=2e-3)


def _bis(value: float | None, bounded: bool = True) -> dict[str, object]:
    trials = [] if value is None else [{"value": value, "passed": True, "detail": {}}]
    return {"value": value, "failed_at": None, "bounded": bounded, "resolution": 1.0,
            "trials": trials}  # fmt: skip


def test_summary_takes_the_weakest_phase_and_judges_goals() -> None:
    results = {
        "push_walking_min_survived_N": [
            {"part": str(k), "bisection": _bis(400.0 - 30 * k)} for k in range(8)
        ],
        "friction_walk_min": [{"part": "", "bisection": _bis(0.425)}],
        "joint_failure_survived": [
            {"part": "lf_kfe_joint", "trial": {"value": 0.0, "passed": False, "detail": {}}},
            {"part": "lf_haa_joint", "trial": {"value": 0.0, "passed": True, "detail": {}}},
        ],
        "slope_walk_max_deg": [{"part": "", "bisection": _bis(30.0, bounded=False)}],
    }
    s = summarise(results, quick=False, c=Conditions())
    assert s["push_walking_min_survived_N"] == 190.0  # phase 7's, the weakest
    assert s["details"]["push_walking_min_survived_N"]["goal"]["met"] is False
    assert s["friction_walk_min"] == 0.425
    assert s["details"]["friction_walk_min"]["goal"]["met"] is False  # goal: ≤ 0.4
    assert s["joint_failure_survived"] == ["lf_haa_joint"]
    md = markdown({**s, "errors": {}})
    assert "| `push_walking_min_survived_N` | 190 N | 50 N | >= 300 | **no** |" in md
    assert "≥ 30 deg (range end)" in md and "Fell after losing: lf_kfe_joint" in md
    json.dumps(s)


def test_stress_command_refuses_in_one_line(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["stress", "--only", "push_everything"]) == 2
    err = capsys.readouterr().err.strip()
    assert "push_everything" in err and "valid:" in err and "\n" not in err
    assert main(["stress", "--workers", "0"]) == 2


def test_a_failed_part_leaves_the_figure_without_a_value() -> None:
    """Phase 3's search raised: the seven phases that ran (all ≥ 400 N) do not make the goal
    of ≥ 300 N met — the missing phase may be the weakest."""
    results = {
        "push_walking_min_survived_N": [
            {"part": str(k), "bisection": _bis(400.0)} for k in range(8) if k != 3
        ],
        "friction_walk_min": [{"part": "", "bisection": _bis(0.3)}],
    }
    errors = {"push_walking_min_survived_N[3]": "RuntimeError: boom"}
    s = summarise(results, quick=False, c=Conditions(), errors=errors)
    d = s["details"]["push_walking_min_survived_N"]
    assert s["push_walking_min_survived_N"] is None and d["goal"]["met"] is False
    assert d["failed_parts"] == ["3"]
    assert s["friction_walk_min"] == 0.3 and s["details"]["friction_walk_min"]["goal"]["met"]
    assert s["details"]["friction_walk_min"]["failed_parts"] == []
    md = markdown({**s, "errors": errors})
    assert "| `push_walking_min_survived_N` | not measured: part 3 failed (below) |" in md
    assert "RuntimeError: boom" in md
    s_ok = summarise(results, quick=False, c=Conditions())  # without the error: the parts' min
    assert s_ok["push_walking_min_survived_N"] == 400.0


def test_weakest_part_decides_whether_the_figure_is_bounded() -> None:
    results = {
        "push_walking_min_survived_N": [
            {"part": "0", "bisection": _bis(300.0)},
            {"part": "4", "bisection": _bis(1200.0, bounded=False)},
        ]
    }
    s = summarise(results, quick=True, c=Conditions())
    assert s["push_walking_min_survived_N"] == 300.0
    assert s["details"]["push_walking_min_survived_N"]["bounded"]
