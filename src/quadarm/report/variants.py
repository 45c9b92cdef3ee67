"""Several runs of one case in the report: the mean over seeds, the spread of a goal's value,
and the oracle world's value beside it.

A reproduction runs each paper case with seeds 0 … N−1 in its world (keys ``C``, ``C@seed1`` …)
and once in the oracle world (``C@oracle``). The report's tables and goals are computed from the
*mean* metrics of the seeds (:func:`mean_metrics`: numeric leaves averaged, the rest taken from
seed 0), so a goal is judged on the mean; each goal row then gets the standard deviation of its
value over the seeds (``spread``) and the oracle world's value (``oracle``), by computing the
rows of every seed and of the oracle run the same way and matching them by experiment and
quantity.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping, Sequence
from typing import Any

from quadarm.experiments.paper import NOT_APPLICABLE_KEY

_NUMBER = re.compile(r"[-+]?\d+(?:\.\d+)?(?:[eE][-+]?\d+)?")


def split_results(results: Mapping[str, Any]) -> tuple[dict[str, Any], dict[str, dict[str, Any]]]:
    """``(main, variants)``: the main world's seed-0 results, and each variant's (``seed1`` …,
    ``oracle``) results under the case keys."""
    main: dict[str, Any] = {}
    variants: dict[str, dict[str, Any]] = {}
    for key, value in results.items():
        case, sep, variant = key.partition("@")
        if sep:
            variants.setdefault(variant, {})[case] = value
        else:
            main[key] = value
    return main, variants


def _is_number(x: Any) -> bool:
    return isinstance(x, int | float) and not isinstance(x, bool)


def mean_metrics(runs: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """Numeric leaves averaged over ``runs`` (nested dicts recursively; a leaf that is not a
    number in every run, or a list, is seed 0's)."""
    first = runs[0]
    out: dict[str, Any] = {}
    for key, value in first.items():
        values = [r.get(key) for r in runs]
        if isinstance(value, Mapping) and all(isinstance(v, Mapping) for v in values):
            out[key] = mean_metrics(values)  # type: ignore[arg-type]
        elif all(_is_number(v) for v in values):
            nums = [float(v) for v in values]  # type: ignore[arg-type]
            mean = math.fsum(nums) / len(nums)
            # counts stay counts where the mean is whole (QP failures 0 over every seed)
            whole = all(isinstance(v, int) for v in values) and mean.is_integer()
            out[key] = int(mean) if whole else mean
        else:
            out[key] = value
    return out


def mean_results(
    main: Mapping[str, Any], variants: Mapping[str, Mapping[str, Any]], seeds: int
) -> dict[str, Any]:
    """Per case, the mean metrics over seeds 0 … seeds−1; a case with a failed seed is that
    seed's error (a goal not met), one the robot cannot do its reason. A result no seed
    variant has (the workspace, run once) is kept as it is."""
    out: dict[str, Any] = {}
    for key, first in main.items():
        if not any(key in v for name, v in variants.items() if name.startswith("seed")):
            out[key] = first  # run once for every seed (the workspace)
            continue
        runs = [first] + [variants.get(f"seed{s}", {}).get(key, {"error": "missing"})
                          for s in range(1, seeds)]  # fmt: skip
        failed = [r for r in runs if "error" in r or NOT_APPLICABLE_KEY in r]
        out[key] = failed[0] if failed else (mean_metrics(runs) if len(runs) > 1 else first)
    return out


def first_number(text: Any) -> float:
    """The first number in a goal row's value (``'0.0035'``, ``'14.4×'``, ``'5.015 kg'``)."""
    if _is_number(text):
        return float(text)
    m = _NUMBER.search(str(text))
    return float(m.group()) if m else math.nan


def _index(rows: Sequence[Any]) -> dict[tuple[str, str, int], Any]:
    seen: dict[tuple[str, str], int] = {}
    out = {}
    for r in rows:
        k = (str(r["experiment"]), str(r["quantity"]))
        n = seen.get(k, 0)
        seen[k] = n + 1
        out[(*k, n)] = r
    return out


def annotate(
    rows: list[dict[str, Any]],
    seed_rows: Sequence[Sequence[Mapping[str, Any]]],
    oracle_rows: Sequence[Mapping[str, Any]] | None,
) -> None:
    """Add ``spread`` (the std of the row's value over the seeds' rows, where there are two or
    more) and ``oracle`` (the oracle run's value) to each row, in place."""
    seed_idx = [_index(r) for r in seed_rows]
    oracle_idx = _index(oracle_rows) if oracle_rows is not None else None
    for key, row in _index(rows).items():
        if len(seed_idx) > 1:
            vals = [first_number(i[key]["ours"]) for i in seed_idx if key in i]
            vals = [v for v in vals if not math.isnan(v)]
            if len(vals) > 1:
                mean = math.fsum(vals) / len(vals)
                std = math.sqrt(math.fsum((v - mean) ** 2 for v in vals) / len(vals))
                std = 0.0 if std <= 1e-9 * max(1.0, abs(mean)) else std  # rounding noise
                row["spread"] = f"± {std:.2g} ({len(vals)} seeds)"
        if oracle_idx is not None:
            other = oracle_idx.get(key)
            row["oracle"] = other["ours"] if other is not None else "—"


__all__ = ["annotate", "first_number", "mean_metrics", "mean_results", "split_results"]
