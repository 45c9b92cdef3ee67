"""``quadarm reproduce --quick --no-video``: the report exists, every table cell is filled and
no figure is empty."""

from __future__ import annotations

import contextlib
import io
import json
import re
from pathlib import Path

import numpy as np
import pytest
from matplotlib.image import imread

from quadarm.cli import main


@pytest.fixture(scope="module")
def quick_report(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, str]:
    """``quadarm reproduce --quick --no-video``, once for this module: its folder and output."""
    out = tmp_path_factory.mktemp("reproduce") / "rep"
    with contextlib.redirect_stdout(io.StringIO()) as printed:
        code = main(["reproduce", "--quick", "--no-video", "--out", str(out)])
    assert code == 0, printed.getvalue()
    return out, printed.getvalue()


def test_quick_report_in_chromium(quick_report: tuple[Path, str]) -> None:
    """The whole quick report in headless Chromium: no error, every figure decodes."""
    from test_browser import check_report_page

    check_report_page(quick_report[0])


def test_quick_reproduction_report(quick_report: tuple[Path, str]) -> None:
    out, printed = quick_report
    assert "report:" in printed
    html = (out / "report.html").read_text()
    md = (out / "report.md").read_text()
    for title in ("Experiment A", "Experiment B", "Experiment C", "Experiment D", "Workspace",
                  "Beyond the paper", "Hand-hold", "Brace", "Impedance"):  # fmt: skip
        assert title in html and title in md
    assert md.index("Workspace of the three mounts") < md.index("## Beyond the paper")
    # every table cell is filled
    for cell in re.findall(r"<td[^>]*>(.*?)</td>", html):
        assert cell.strip() not in ("", "None", "nan"), cell
    for line in md.splitlines():
        if line.startswith("|") and not line.startswith("|---"):
            cells = [c.strip() for c in line.strip("|").split("|")]
            assert all(c not in ("", "None", "nan") for c in cells), line
    # the paper's Table II values are beside ours
    assert "0.0058" in html and "0.0144" in html
    # every embedded figure decodes and is not blank
    assert html.count("data:image/png;base64,") >= 8
    for png in sorted((out / "figures").glob("*.png")):
        img = imread(png)
        assert img.shape[0] > 100 and img.shape[1] > 100
        assert float(np.std(img[..., :3])) > 0.02, png.name
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["quick"] is True and not metrics["errors"]
    # the experiments' throughput: every run counted, timed by its worker
    rate = metrics["throughput"]
    assert rate["runs"] == len(metrics["experiments"]) and rate["workers"] == 2
    assert 0 < rate["busy_s"] <= rate["workers"] * rate["wall_s"] * 1.05
    assert rate["runs_per_minute"] == pytest.approx(60 * rate["runs"] / rate["wall_s"])
    assert f"{rate['runs_per_minute']:.2f} runs/min" in (out / "report.md").read_text()
    # every goal is judged, and only the known ones are not met in the quick run (realistic
    # world, seed 0): the shortened walks average < 0.10 m/s (the first half step weighs more;
    # the full 60 s meets it); the two workspace claims the model does not support
    # (docs/workspace.md)
    not_met = sorted(
        (r["experiment"], r["quantity"]) for r in metrics["goals"] if r["met"] is False
    )
    assert metrics["world"] == "realistic" and metrics["seeds"] == 1 and metrics["oracle"]
    assert "| oracle world |" in (out / "report.md").read_text()
    oracle_c = metrics["experiments"]["C@oracle"]
    assert oracle_c["world"] == "oracle" and oracle_c["base_state"] == "truth"
    d, d5 = "D (arm moving)", "D (arm moving, 5 kg payload)"
    assert not_met == sorted(
        [
            (d, "mean forward speed [m/s]"),
            (d5, "mean forward speed [m/s]"),
            ("workspace", "elbow-up uniform front/above/below (uniformity)"),
            ("workspace", "elbow-down-aligned larger in front than elbow-up [m³]"),
        ]
    ), not_met
    assert metrics["goals_met"] >= 66 and metrics["goals_not_met"] == len(not_met)
    assert len(metrics["table2"]) == 3
    for sub in ("A-table2", "B-tracking-tde", "C-payload", "D-walk", "workspace", "X-hand-hold"):
        assert (out / sub).is_dir()
    hand = [r for r in metrics["goals"] if r["experiment"].startswith("hand-hold")]
    assert [r["quantity"] for r in hand if r["met"] is not None] == [
        "hand position error RMS [m]", "hand position error max [m]", "fell"
    ]  # fmt: skip


def test_plan_comes_from_the_experiments_paper_cases(tmp_path) -> None:
    """The runs and folders of a reproduction, as the report and earlier releases lay them out;
    the report reads each case's metrics fields, so a failed case drops only its own goals."""
    from quadarm.experiments.paper import CaseResult
    from quadarm.experiments.registry import get_experiment
    from quadarm.reproduce import ReproduceConfig, plan, video_plan

    cfg = ReproduceConfig(out=tmp_path, quick=True, video=True)
    tasks = plan(cfg)
    folders = {t.key: str(t.out.relative_to(tmp_path)) for t in tasks}
    cases = {
        "D": "D-walk", "D-payload": "D-walk-payload",
        **{f"A-{f}-{w}": f"A-table2/{f}hz-{w}" for f in ("0.5", "0.6", "0.7")
           for w in ("with", "without")},
        "B-tde": "B-tracking-tde", "B-pd": "B-tracking-pd", "C": "C-payload",
    }  # fmt: skip
    beyond = {
        "hand-hold": "X-hand-hold",
        **{f"brace-{leg}{t}": f"brace-{leg}{t}" for leg in ("LF", "RF") for t in ("", "-none")},
        **{f"impedance-{k}": f"impedance/k{k}" for k in (200, 500, 1000)},
    }
    fixed = {"hand-hold", "impedance-200", "impedance-500", "impedance-1000"}  # oracle, once
    # quick: one seed in the realistic world, then the oracle world's column
    assert folders == {
        **cases,
        **beyond,
        **{f"{k}@oracle": f"oracle/{v}" for k, v in {**cases, **beyond}.items() if k not in fixed},
        "workspace": "workspace",
    }
    oracle = [t for t in tasks if t.variant == "oracle"]
    assert all(dict(t.overrides)["world"] == "oracle" for t in oracle)
    hand = next(t for t in tasks if t.key == "hand-hold")
    assert dict(hand.overrides)["world"] == "oracle" and len(hand.overrides) == 3
    # the full run: five seeds (seed 0 in the main folders), each seed in its own folder
    full = plan(ReproduceConfig(out=tmp_path, quick=False, video=False))
    seeds = sorted({dict(t.overrides).get("seed", 0) for t in full if t.variant != "oracle"
                    and t.kind == "experiment"})  # fmt: skip
    assert seeds == [0, 1, 2, 3, 4]
    c3 = next(t for t in full if t.key == "C@seed3")
    assert c3.out == tmp_path / "seeds" / "seed3" / "C-payload"
    assert dict(c3.overrides)["seed"] == 3 and dict(c3.overrides)["world"] == "realistic"
    assert (
        len(plan(ReproduceConfig(out=tmp_path, quick=True, oracle=False)))
        == len(cases) + len(beyond) + 1
    )
    assert not [t for t in full if t.variant and t.key.partition("@")[0] in fixed]
    # a robot without an arm: the arm experiments are left out, not run into their refusal
    bare = plan(ReproduceConfig(out=tmp_path, quick=True, oracle=False, robot="go2"))
    assert {t.name for t in bare} == {"static-arm", "walk"}
    assert dict(tasks[0].overrides) == {
        "duration_s": 10.0,
        "arm_motion": "sine",
        "world": "realistic",
    }
    videos = {v.key: [str(Path(p).relative_to(tmp_path)) for p in dict(v.overrides)["logs"]]
              for v in video_plan(cfg, tasks)}  # fmt: skip
    assert videos == {
        "video-A": ["A-table2/0.7hz-with/log.h5", "A-table2/0.7hz-without/log.h5"],
        "video-D": ["D-walk/log.h5"],
        "video-hand-hold": ["X-hand-hold/log.h5"],
        "video-brace": ["brace-LF/log.h5", "brace-LF-none/log.h5"],
        "video-impedance": ["impedance/k500/log.h5"],
    }
    walk = get_experiment("walk")
    ok = {"mean_speed_mps": 0.11, "fell": False, "min_stability_margin_m": 0.03,
          "max_leg_torque_ratio": 0.8, "lateral_drift_m": 0.01, "qp_failures": 0}  # fmt: skip
    d, d_payload = (t for t in tasks if t.name == "walk" and not t.variant)
    rows = walk.paper_goals(
        [CaseResult(d.case, {"error": "boom"}, d.out), CaseResult(d_payload.case, ok, d.out)]
    )
    assert {r["experiment"] for r in rows} == {"D (arm moving, 5 kg payload)"}
    assert all(r["met"] for r in rows)


def test_the_workspace_goes_to_the_workers_first(tmp_path) -> None:
    """The long workspace task is submitted first (else it ran alone at the end), the others
    in the plan's order; nothing added or lost."""
    from quadarm.reproduce import ReproduceConfig, plan, submission_order

    tasks = plan(ReproduceConfig(out=tmp_path, quick=True, video=False))
    order = submission_order(tasks)
    assert tasks[-1].kind == "workspace" and order[0].kind == "workspace"
    assert [t.key for t in order[1:]] == [t.key for t in tasks if t.kind != "workspace"]


def test_experiments_selects_the_sections(tmp_path) -> None:
    """``experiments`` (``--experiments``) runs the named sections only, in every variant;
    an unknown name is refused in one line naming the valid ones, before anything is made."""
    from quadarm.errors import ConfigError
    from quadarm.reproduce import SECTIONS, ReproduceConfig, plan, video_plan

    every = plan(ReproduceConfig(out=tmp_path, quick=True))
    some = ReproduceConfig(out=tmp_path, quick=True, experiments=("payload", "workspace"))
    tasks = plan(some)
    assert (
        [t.key for t in tasks]
        == [t.key for t in every if t.name in ("payload", "workspace")]
        == ["C", "C@oracle", "workspace"]
    )
    assert video_plan(some, tasks) == []  # no selected section has a video
    walks = plan(ReproduceConfig(out=tmp_path, quick=True, oracle=False, experiments=("walk",)))
    assert {t.name for t in walks} == {"walk"} and len(walks) == 2
    assert set(SECTIONS) == {t.name for t in every}
    with pytest.raises(ConfigError, match=r"unknown section 'wlak'.*valid: static-arm"):
        ReproduceConfig(out=tmp_path, experiments=("wlak",))
    out = tmp_path / "never"
    printed = io.StringIO()
    with contextlib.redirect_stderr(printed), contextlib.redirect_stdout(printed):
        code = main(["reproduce", "--experiments", "payload,wlak", "--out", str(out)])
    assert code != 0 and not out.exists()
    assert "unknown section 'wlak'" in printed.getvalue()
    assert "Traceback" not in printed.getvalue()


def test_one_section_reproduced(tmp_path) -> None:
    """``--experiments payload``: the report has experiment C only and says so."""
    out = tmp_path / "rep"
    with contextlib.redirect_stdout(io.StringIO()) as printed:
        code = main(["reproduce", "--quick", "--no-video", "--no-oracle", "--no-meshes",
                     "--experiments", "payload", "--out", str(out)])  # fmt: skip
    assert code == 0, printed.getvalue()
    metrics = json.loads((out / "metrics.json").read_text())
    assert list(metrics["experiments"]) == ["C"] and metrics["sections"] == ["payload"]
    assert {r["experiment"] for r in metrics["goals"]} == {"C"}
    md = (out / "report.md").read_text()
    assert "these sections only: payload" in md and "Experiment C" in md
    assert "Experiment D" not in md and "Workspace" not in md
