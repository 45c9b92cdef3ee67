"""The report over several seeds and the oracle world: means, spreads, matching rows."""

from __future__ import annotations

import math

import pytest

from quadarm.report.variants import (
    annotate,
    first_number,
    mean_metrics,
    mean_results,
    split_results,
)


def test_split_and_mean_over_seeds() -> None:
    results = {
        "C": {"abs_error_kg": 0.1, "fell": False, "qp_failures": 0, "rms": {"SAA": 1.0}},
        "C@seed1": {"abs_error_kg": 0.3, "fell": False, "qp_failures": 0, "rms": {"SAA": 3.0}},
        "C@oracle": {"abs_error_kg": 0.01},
        "workspace": {"volume": 1.0},
    }
    main, variants = split_results(results)
    assert set(main) == {"C", "workspace"} and set(variants) == {"seed1", "oracle"}
    mean = mean_results(main, variants, seeds=2)
    assert mean["C"]["abs_error_kg"] == pytest.approx(0.2)
    assert mean["C"]["rms"]["SAA"] == pytest.approx(2.0)
    assert mean["C"]["fell"] is False and mean["C"]["qp_failures"] == 0
    assert isinstance(mean["C"]["qp_failures"], int)
    assert mean["workspace"] == {"volume": 1.0}  # run once, kept
    # a failed seed makes the case failed (a goal not met), never silently averaged away
    variants["seed1"]["C"] = {"error": "ConfigError: x"}
    assert mean_results(main, variants, seeds=2)["C"] == {"error": "ConfigError: x"}
    assert mean_metrics([{"a": 1, "b": "x"}, {"a": 2, "b": "y"}]) == {"a": 1.5, "b": "x"}


def test_first_number() -> None:
    assert first_number("14.4×") == 14.4
    assert first_number("0.0035") == 0.0035
    assert math.isnan(first_number("—"))  # no number
    assert first_number(3) == 3.0
    assert first_number("no / 0") == 0.0  # the count


def test_annotate_matches_rows_by_quantity_and_occurrence() -> None:
    def row(q: str, ours: str) -> dict:
        return {"experiment": "D", "quantity": q, "ours": ours, "met": True}

    rows = [row("speed", "0.10"), row("speed", "0.20"), row("fell", "no"), row("same", "0.112")]
    seeds = [
        [row("speed", "0.09"), row("speed", "0.19"), row("fell", "no"), row("same", "0.112")],
        [row("speed", "0.11"), row("speed", "0.21"), row("fell", "no"), row("same", "0.112")],
    ]
    oracle = [row("speed", "0.12"), row("speed", "0.22")]
    annotate(rows, seeds, oracle)
    assert rows[0]["spread"] == "± 0.01 (2 seeds)" and rows[1]["spread"] == "± 0.01 (2 seeds)"
    assert "spread" not in rows[2]  # no number to spread
    assert rows[3]["spread"] == "± 0 (2 seeds)"  # equal values: no rounding noise
    assert [r["oracle"] for r in rows] == ["0.12", "0.22", "—", "—"]
