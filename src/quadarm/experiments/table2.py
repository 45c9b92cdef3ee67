"""Table II: experiment A at 0.5, 0.6 and 0.7 Hz, with and without GRF optimization, beside the
paper's values; plus the Fig. 8 comparison at 0.7 Hz."""

from __future__ import annotations

import csv
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from quadarm.experiments.static_arm import PAPER_TABLE_II, StaticArmConfig
from quadarm.experiments.static_arm import run as run_static_arm
from quadarm.io.recorder import read_log
from quadarm.io.results import run_dir, write_metrics


@dataclass(frozen=True)
class Table2Config:
    """The six cases of Table II (``base`` sets everything but frequency and optimization)."""

    freqs_hz: tuple[float, ...] = (0.5, 0.6, 0.7)
    base: StaticArmConfig = field(default_factory=StaticArmConfig)


def run(
    config: Table2Config, out: Path | None = None, progress: bool | None = None
) -> dict[str, Any]:
    """Run the cases into ``out/<freq>-<with|without>/`` and write table2.md, table2.csv,
    metrics.json and fig8_com_y.png/svg."""
    out_dir = run_dir("table2", out)
    rows = []
    cases: dict[str, dict[str, Any]] = {}
    for f in config.freqs_hz:
        row: dict[str, Any] = {"freq_hz": f}
        for opt in (True, False):
            name = f"{f:.1f}hz-{'with' if opt else 'without'}"
            cfg = replace(config.base, freq_hz=f, optimization=opt)
            m = run_static_arm(cfg, out_dir / name, progress=progress)
            cases[name] = m
            row["with" if opt else "without"] = m
        rows.append(row)
    table = table2_rows(rows)
    (out_dir / "table2.md").write_text(table2_markdown(table))
    with (out_dir / "table2.csv").open("w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(table[0]))
        writer.writeheader()
        writer.writerows(table)
    from quadarm.report.figures import com_y_figure

    f_fig = max(config.freqs_hz)
    logs = [
        (read_log(out_dir / f"{f_fig:.1f}hz-{w}" / "log.h5"), f"{f_fig} Hz, {w} optimization")
        for w in ("with", "without")
    ]
    com_y_figure(logs, out_dir / "fig8_com_y")
    summary = {"experiment": "table2", "rows": table, "cases": cases}
    write_metrics(out_dir / "metrics.json", summary)
    summary["out_dir"] = str(out_dir)
    return summary


def table2_rows(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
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
