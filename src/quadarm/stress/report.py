"""The stress campaign's outputs beside ``stress.json``: a figure per search
(``fig_<name>.png``: every trial's value, passed or failed, per part) and ``stress.md``, a
section a report can include (every figure, its resolution, goal and conditions)."""

from __future__ import annotations

from pathlib import Path
from typing import Any


def write_outputs(out: Path, summary: dict[str, Any]) -> None:
    """Write the figures and ``stress.md`` into ``out``."""
    for name, d in summary["details"].items():
        if d["parts"]:
            _figure(out / f"fig_{name}.png", name, d)
    (out / "stress.md").write_text(markdown(summary))


def _figure(path: Path, name: str, d: dict[str, Any]) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 3.2))
    labels = []
    for i, part in enumerate(d["parts"]):
        trials = part["bisection"]["trials"] if "bisection" in part else [part["trial"]]
        for k, t in enumerate(trials):
            ax.scatter(i, t["value"], marker="o" if t["passed"] else "x",
                       color="tab:green" if t["passed"] else "tab:red", zorder=3)  # fmt: skip
            if "bisection" in part:
                ax.annotate(str(k + 1), (i, t["value"]), textcoords="offset points",
                            xytext=(6, -3), fontsize=6)  # fmt: skip
        if "bisection" in part and part["bisection"]["value"] is not None:
            ax.hlines(part["bisection"]["value"], i - 0.3, i + 0.3, color="tab:green")
        labels.append(part["part"] or name)
    if d["goal"] is not None:
        ax.axhline(d["goal"]["threshold"], color="k", ls="--", lw=0.8, label="goal")
        ax.legend(loc="best", fontsize=7)
    ax.set_xticks(range(len(labels)), labels, rotation=45 if len(labels) > 8 else 0, fontsize=7)
    ax.set_ylabel(f"{name} [{d['unit']}]", fontsize=8)
    ax.set_title(f"{name}: o passed, x failed (numbers: bisection order)", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _value(v: Any, unit: str) -> str:
    if v is None:
        return "none passed"
    if isinstance(v, list):
        return ", ".join(v) if v else "none"
    return f"{v:.4g} {unit}".strip()


def markdown(summary: dict[str, Any]) -> str:
    """``stress.md``: the figures' table, then how each was measured."""
    c = summary["conditions"]
    mode = "quick (shortened probes, coarse resolution)" if summary["quick"] else "full"
    rows = [
        "## Stress campaign",
        "",
        f"Robot {c['robot']}, {c['world']} world, seed {c['seed']}; {mode} campaign "
        f"(`quadarm stress{' --quick' if summary['quick'] else ''}`), "
        f"{summary.get('workers', 2)} workers, {summary.get('wall_time_s', 0):.0f} s.",
        "",
        "| figure | value | resolution | goal | met |",
        "|---|---|---|---|---|",
    ]
    for name, d in summary["details"].items():
        value = _value(summary[name], d["unit"] if d["unit"] != "-" else "")
        if d.get("failed_parts"):  # an incomplete search has no value
            value = "not measured: part " + ", ".join(p or name for p in d["failed_parts"])
            value += " failed (below)"
        elif not d["bounded"]:
            value = f"≥ {value} (range end)"
        res = "" if d["resolution"] is None else f"{d['resolution']:g} {d['unit']}"
        goal = d["goal"]
        gtext = "" if goal is None else f"{goal['op']} {goal['threshold']:g}"
        met = "" if goal is None else ("yes" if goal["met"] else "**no**")
        rows.append(f"| `{name}` | {value} | {res} | {gtext} | {met} |")
    rows += ["", "How each is measured:", ""]
    for name, d in summary["details"].items():
        rows.append(f"- `{name}`: {d['what']}; each probe {d['probe_duration_s']:g} s.")
        if name == "push_walking_min_survived_N":
            per = [
                f"phase {p['part']}/8: {_value(p['bisection']['value'], 'N')}" for p in d["parts"]
            ]
            rows.append(f"  Per gait phase: {'; '.join(per)}.")
        if name == "joint_failure_survived":
            failed = [p["part"] for p in d["parts"] if not p["trial"]["passed"]]
            rows.append(f"  Fell after losing: {', '.join(failed) if failed else 'none'}.")
    if summary.get("errors"):
        rows += [
            "",
            "Failed parts: " + "; ".join(f"{k}: {v}" for k, v in summary["errors"].items()),
        ]
    return "\n".join(rows) + "\n"


__all__ = ["markdown", "write_outputs"]
