"""Table II: experiment A at 0.5, 0.6 and 0.7 Hz, with and without GRF optimization, beside the
paper's values; plus the Fig. 8 comparison at 0.7 Hz."""

from __future__ import annotations

import csv
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from quadarm.errors import ConfigError
from quadarm.experiments.paper import CaseResult, PaperCase
from quadarm.experiments.static_arm import (
    EXPERIMENT as STATIC_ARM,
)
from quadarm.experiments.static_arm import (
    PAPER_FREQS_HZ,
    PAPER_TABLE_II,
    StaticArmConfig,
    case_folder,
    case_label,
)


@dataclass(frozen=True)
class Table2Config:
    """The cases of Table II: each frequency with and without the GRF optimization.

    Attributes:
        freqs_hz: SAA sinusoid frequencies [Hz] (paper: 0.5, 0.6, 0.7).
        base: everything else of each case (its ``freq_hz`` and ``optimization`` are replaced).
    """

    freqs_hz: tuple[float, ...] = PAPER_FREQS_HZ
    base: StaticArmConfig = field(default_factory=StaticArmConfig)

    def __post_init__(self) -> None:
        if not self.freqs_hz:
            raise ConfigError("freqs_hz (--freqs-hz) is empty; valid: one or more of 0.05 … 2.0 Hz")
        folders: dict[str, float] = {}
        for f in self.freqs_hz:
            folder = case_folder(f, True)
            if folder in folders:
                raise ConfigError(
                    f"freqs_hz (--freqs-hz) {folders[folder]!r} and {f!r} Hz share the case folder "
                    f"{folder!r}; valid: frequencies distinct to one decimal"
                )
            folders[folder] = f
            try:  # every case's config is checked before a folder is made
                replace(self.base, freq_hz=f)
            except ConfigError as exc:
                raise ConfigError(f"--freqs-hz {f!r}: {exc}") from exc

    def cases(self) -> list[tuple[PaperCase, StaticArmConfig]]:
        """Each case and its config, frequency by frequency, with optimization first."""
        return [
            (
                PaperCase(case_folder(f, opt), (("freq_hz", f), ("optimization", opt)),
                          case_folder(f, opt), case_label(f, opt)),
                replace(self.base, freq_hz=f, optimization=opt),
            )
            for f in self.freqs_hz
            for opt in (True, False)
        ]  # fmt: skip


def run(
    config: Table2Config,
    out: Path | None = None,
    progress: bool | None = None,
    overwrite: bool = False,
) -> dict[str, Any]:
    """Run the cases into ``out/<freq>hz-<with|without>/`` and write table2.md, table2.csv,
    metrics.json and fig8_com_y.png/svg."""
    from quadarm.experiments.runner import run as run_experiment
    from quadarm.io.results import run_dir, write_metrics

    cases = config.cases()
    # what only a build checks (body and joint names …) before a folder is made; the cases
    # differ in their frequency and optimization only
    STATIC_ARM.build(cases[0][1])
    out_dir = run_dir("table2", out, overwrite)
    results = []
    for case, cfg in cases:
        metrics = run_experiment(STATIC_ARM, cfg, out_dir / case.folder, progress=progress)
        results.append(CaseResult(case, metrics, out_dir / case.folder))
    table = STATIC_ARM.paper_table(results, out_dir)
    assert table is not None  # every case ran
    with (out_dir / "table2.csv").open("w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(table.rows[0]))
        writer.writeheader()
        writer.writerows(table.rows)
    summary = {
        "experiment": "table2",
        "rows": table.rows,
        "cases": {r.case.key: r.metrics for r in results},
    }
    write_metrics(out_dir / "metrics.json", summary)
    summary["out_dir"] = str(out_dir)
    return summary


def table2_rows(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Table II's rows from ``{freq_hz, with, without}`` (the two cases' metrics)."""
    table = []
    for row in rows:
        f = row["freq_hz"]
        w, wo = row["with"], row["without"]
        paper = PAPER_TABLE_II.get(round(f, 1), (float("nan"), float("nan")))
        ratio = wo["com_y_rms_p2p_m"] / max(w["com_y_rms_p2p_m"], 1e-12)
        table.append(
            {
                "freq_hz": f,
                "with_opt_m": w["com_y_rms_p2p_m"],
                "paper_with_opt_m": paper[0],
                "without_opt_m": wo["com_y_rms_p2p_m"],
                "paper_without_opt_m": paper[1],
                "ratio": ratio,
                "paper_ratio": paper[1] / paper[0],
                "with_meets_paper": bool(w["com_y_rms_p2p_m"] <= paper[0]),
                "at_most_half": bool(w["com_y_rms_p2p_m"] <= 0.5 * wo["com_y_rms_p2p_m"]),
                "roll_pitch_rms_rad": w["base_roll_pitch_rms_rad"],
                "fell": bool(w["fell"] or wo["fell"]),
                "qp_failures": w["qp_failures"],
            }
        )
    return table


def table2_markdown(table: list[dict[str, Any]]) -> str:
    """Table II in Markdown, ours beside the paper's."""
    head = (
        "| frequency | with optimization [m] | paper | without optimization [m] | paper "
        "| ratio (paper) | ≤ paper | ≤ ½ without | roll/pitch RMS [rad] | QP failures |\n"
        "|---|---|---|---|---|---|---|---|---|---|\n"
    )
    lines = [
        f"| {r['freq_hz']:.1f} Hz | {r['with_opt_m']:.4f} | {r['paper_with_opt_m']:.4f} "
        f"| {r['without_opt_m']:.4f} | {r['paper_without_opt_m']:.4f} "
        f"| {r['ratio']:.1f}× ({r['paper_ratio']:.1f}×) "
        f"| {'met' if r['with_meets_paper'] else 'not met'} "
        f"| {'met' if r['at_most_half'] else 'not met'} | {r['roll_pitch_rms_rad']:.4f} "
        f"| {r['qp_failures']} |"
        for r in table
    ]
    return head + "\n".join(lines) + "\n"
