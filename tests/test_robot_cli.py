"""``--robot`` everywhere: the TDE stability condition on any robot, the viewer on the robot a
log names, ``--no-meshes`` down to the plant, and bad robots refused with one line, exit 2."""

from __future__ import annotations

import dataclasses
import json
import re
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from quadarm.analysis.tde_stability import TdeStabilityConfig, analyze, m22_samples
from quadarm.cli import main
from quadarm.commands.experiment import parse
from quadarm.control.tuning import tuning
from quadarm.errors import ConfigError
from quadarm.experiments.registry import get_experiment, make_config, with_meshes
from quadarm.io.recorder import Recorder
from quadarm.robots.description import build_description
from quadarm.sim.config import PlantConfig
from quadarm.sim.plant import Plant

#: MuJoCo geom group of the visual meshes (sim/visuals.py).
VISUAL_GROUP = 2


def _visual_geoms(model: Any) -> int:
    return int(np.count_nonzero(model.geom_group == VISUAL_GROUP))


# --------------------------------------------------------------------------- tde-stability


def test_tde_stability_on_another_robot(capsys: pytest.CaptureFixture[str]) -> None:
    """go2+z1: its own M̄ and rated payload; the reported norm is the spectral radius of
    I − (M₂₂^fl)⁻¹ M̄ (eigenvalues, an independent formula) over the samples."""
    args = ["analyze", "tde-stability", "--robot", "go2+z1", "--samples", "200", "--json"]
    assert main(args) in (0, 1)
    res = json.loads(capsys.readouterr().out)
    desc = build_description(robot="go2+z1")
    assert res["robot"] == "go2+z1" and res["mount"] == "front-top"
    assert res["max_payload_kg"] == desc.rated_payload_kg
    np.testing.assert_array_equal(res["m_bar"], tuning(desc).tde.m_bar)
    m22, payloads = m22_samples(TdeStabilityConfig(samples=200, robot="go2+z1"), 0.01)
    assert m22.shape == (200, desc.n_arm, desc.n_arm)
    assert payloads.max() <= desc.rated_payload_kg and payloads.max() > 0.9 * desc.rated_payload_kg
    m_bar = np.diag(res["m_bar"])
    radius = max(
        float(np.abs(np.linalg.eigvals(np.eye(desc.n_arm) - np.linalg.solve(m, m_bar))).max())
        for m in m22
    )
    assert res["max_norm"] == pytest.approx(radius, rel=1e-9)
    assert res["condition_holds"] == (radius < 1.0)


def test_tde_stability_within_the_envelope() -> None:
    """``--poses envelope``: the region the derived M̄ is chosen for, where it holds."""
    res = analyze(TdeStabilityConfig(robot="go2+z1", poses="envelope", samples=300))
    assert res["poses"] == "envelope" and res["condition_holds"]
    assert main(["analyze", "tde-stability", "--robot", "go2+z1", "--poses", "envelope",
                 "--samples", "100"]) == 0  # fmt: skip


def test_tde_stability_of_the_paper_robot() -> None:
    """HyQ + HyArm with the defaults: the derived M̄ meets the condition where the arm
    operates and fails it with the elbow nearly straight (EFE < 1 rad), as documented in
    docs/arm-controller.md (measured 0.918 and 1.765 over 2000 samples)."""
    res = analyze(TdeStabilityConfig())
    assert res["robot"] == "hyq-hyarm" and res["mount"] == "elbow-up"
    assert res["max_payload_kg"] == 10.0 and res["samples"] == 2000
    assert not res["condition_holds"] and res["max_norm"] > 1.0
    res = analyze(TdeStabilityConfig(poses="envelope"))
    assert res["condition_holds"] and res["max_norm"] < 1.0


def test_tde_stability_payload_over_rating() -> None:
    with pytest.raises(ConfigError, match="max_payload_kg"):
        analyze(TdeStabilityConfig(robot="go2+z1", max_payload_kg=5.0, samples=10))


# --------------------------------------------------------------------------- --no-meshes


@pytest.mark.parametrize("name", ["static-arm", "arm-tracking", "payload", "walk"])
def test_no_meshes_flag_reaches_the_config(name: str) -> None:
    assert parse([name]).config().setup.plant.meshes is True
    assert parse([name, "--no-meshes"]).config().setup.plant.meshes is False
    assert parse(["table2", "--no-meshes"]).config().base.setup.plant.meshes is False


def test_no_meshes_reaches_the_plant() -> None:
    """The experiment's plant, the videos' and the viewer's models: no visual geoms without
    meshes, the same bodies, masses and collision geoms either way."""
    from quadarm.viz.render import plant_model

    config = parse(["static-arm", "--no-meshes"]).config()
    bare = get_experiment("static-arm").build(config).plant.model
    dressed_cfg = dataclasses.replace(config.setup.plant_config(seed=config.seed), meshes=True)
    dressed = Plant(build_description(), dressed_cfg).model
    assert _visual_geoms(bare) == 0 and _visual_geoms(dressed) > 0
    np.testing.assert_array_equal(bare.body_mass, dressed.body_mass)
    assert _visual_geoms(plant_model(meshes=False)) == 0
    assert _visual_geoms(plant_model()) > 0
    default = make_config("static-arm", {})
    assert with_meshes(default, True) is default  # nothing changes when meshes stay on


def test_no_meshes_reaches_the_video(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    import quadarm.commands.experiment as experiment_cmd
    import quadarm.viz.render as render

    seen: dict[str, Any] = {}

    def fake_video(log: Path, out: Path, **kwargs: Any) -> Any:
        seen.update(kwargs)
        raise SystemExit(0)

    monkeypatch.setattr(render, "render_log_video", fake_video)
    with pytest.raises(SystemExit):
        experiment_cmd._print_metrics({"out_dir": str(tmp_path)}, video=True, meshes=False)
    assert seen == {"meshes": False}


def test_reproduce_passes_no_meshes_to_every_task(tmp_path: Path) -> None:
    from quadarm.reproduce import ReproduceConfig, plan, video_plan

    config = ReproduceConfig(out=tmp_path, quick=True, meshes=False)
    tasks = [t for t in plan(config) if t.kind == "experiment"]
    assert tasks and all(not t.meshes for t in tasks + video_plan(config, tasks))
    assert all(t.meshes for t in plan(ReproduceConfig(out=tmp_path, quick=True)))


# --------------------------------------------------------------------------- the viewer


class _Sink:
    def __init__(self) -> None:
        self.frames = 0

    def show(self, qpos: np.ndarray, payload_kg: float = 0.0) -> None:
        self.frames += 1

    def is_running(self) -> bool:
        return True

    def hold(self) -> None:
        pass

    def close(self) -> None:
        pass


def _fake_viewer(monkeypatch: pytest.MonkeyPatch) -> list[Any]:
    """Replace the viewer by a sink that counts frames; returns the models it was opened on."""
    import quadarm.viz.viewer.run as run

    opened: list[Any] = []

    def fake_open(model: Any, **kwargs: Any) -> Any:
        opened.append(model)
        return run.Viewer(_Sink(), None, "fake")

    monkeypatch.setattr(run, "open_viewer", fake_open)
    return opened


def test_replay_shows_the_robot_the_log_names(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from quadarm.viz.viewer import replay

    plant = Plant(build_description(robot="go2+z1"), PlantConfig(meshes=False))
    signals = {"t": (), "qpos_true": (plant.model.nq,), "payload_true_kg": ()}
    path = tmp_path / "log.h5"
    with Recorder(path, signals, chunk=50, attrs={"robot": "go2+z1", "mount": "front-top"}) as rec:
        for _ in range(50):
            rec.record(t=plant.time, qpos_true=plant.data.qpos, payload_true_kg=0.0)
            plant.step()
    opened = _fake_viewer(monkeypatch)
    assert replay(path, speed=50.0, meshes=False) > 0
    (model,) = opened
    assert model.nq == plant.model.nq and _visual_geoms(model) == 0
    bodies = {model.body(i).name for i in range(model.nbody)}
    assert "FL_foot" in bodies and "lf_foot" not in bodies  # Go2's, not the default HyQ


def test_logged_model_of_a_base_alone() -> None:
    """A log of ``go2`` (no arm; its setup's mount is ``none``) replays on the Go2."""
    from quadarm.viz.render import logged_model
    from quadarm.viz.runlog import RunLog

    run = RunLog(np.zeros(1), np.zeros((1, 19)), np.zeros(1), {"robot": "go2", "mount": "none"})
    go2 = Plant(build_description(robot="go2"), PlantConfig(meshes=False)).model
    assert logged_model(run, meshes=False).nq == go2.nq == 7 + 12


def test_live_view_on_another_robot(monkeypatch: pytest.MonkeyPatch) -> None:
    from quadarm.viz.viewer import view_live

    opened = _fake_viewer(monkeypatch)
    over = {"duration_s": 3.0, "motion_start_s": 0.5, "settle_s": 1.0, "robot": "go2+z1"}
    metrics = view_live("static-arm", over, speed=50.0, meshes=False)
    (model,) = opened
    assert metrics["sim_time_s"] == pytest.approx(3.0)
    assert model.nq == Plant(build_description(robot="go2+z1"), PlantConfig(meshes=False)).model.nq
    assert _visual_geoms(model) == 0


def test_view_command_names_the_robot() -> None:
    from quadarm.commands.view import ViewCmd

    over = ViewCmd(robot="b1-z1", duration=4.0)._overrides()
    assert over == {"duration_s": 4.0, "robot": "b1-z1"}
    assert ViewCmd(mount="elbow-down-aligned")._overrides()["mount"] == "elbow-down-aligned"


# --------------------------------------------------------------------------- bad input, exit 2


def _robot_files(folder: Path) -> dict[str, tuple[str, str]]:
    """name → (robot file, what the error line must say)."""
    files = {
        "not-toml": ("base = \n", "does not parse"),
        "unknown-key": ('base = "go2"\narm = "z1"\ncolour = "red"\n', "unknown key 'colour'"),
        "missing-urdf": (
            'base = "go2"\n[arm]\nurdf = "no-such-arm.urdf"\nbase_link = "b"\njoints = ["j1"]\n'
            'tool_link = "t"\nrated_payload_kg = 1.0\n',
            "no-such-arm.urdf' is missing",
        ),
    }
    out = {}
    for name, (text, expect) in files.items():
        path = folder / f"{name}.toml"
        path.write_text(text)
        out[name] = (str(path), expect)
    out["missing-file"] = (str(folder / "no-such-robot.toml"), "no-such-robot.toml' is missing")
    return out


#: Every command that takes a robot, with the robot in its place.
COMMANDS: dict[str, list[str]] = {
    "model": ["model", "--robot", "{robot}"],
    "static-arm": ["experiment", "static-arm", "--robot", "{robot}"],
    "table2": ["experiment", "table2", "--robot", "{robot}"],
    "arm-tracking": ["experiment", "arm-tracking", "--robot", "{robot}"],
    "payload": ["experiment", "payload", "--robot", "{robot}"],
    "walk": ["experiment", "walk", "--robot", "{robot}"],
    "workspace": ["workspace", "--robot", "{robot}", "--out", "{tmp}/ws"],
    "tde-stability": ["analyze", "tde-stability", "--robot", "{robot}"],
    "view": ["view", "--robot", "{robot}", "--port", "0", "--no-wait", "--no-hold"],
    "sweep": ["sweep", "static-arm", "--param", "robot=hyq-hyarm,{robot}", "--out", "{tmp}/sw"],
    "reproduce": ["reproduce", "--robot", "{robot}", "--out", "{tmp}/rep"],
    "reproduce-robots": ["reproduce", "--robots", "hyq-hyarm,{robot}", "--out", "{tmp}/reps"],
}
#: (case, command, robot or robot-file case, what the error line must say)
CASES = [(f"unknown-{c}", c, "b2-z9", "unknown robot 'b2-z9'") for c in COMMANDS]
CASES += [(f"{f}-{c}", c, f, "") for f, c in (("not-toml", "model"), ("unknown-key", "walk"),
          ("missing-urdf", "model"), ("missing-file", "workspace"))]  # fmt: skip
CASES += [(f"too-heavy-{c}", c, "go2+ur5", "") for c in ("model", "walk")]
CASES += [(f"no-arm-{c}", c, "go2", "robot 'go2' has no arm") for c in ("workspace",
          "tde-stability")]  # fmt: skip
HEAVY = re.compile(r"joint \S+ would need \d+% of its torque limit to stand")


@pytest.fixture(scope="module")
def bad_runs(tmp_path_factory: pytest.TempPathFactory) -> dict[str, tuple[Any, str]]:
    """Every case of :data:`CASES` run as ``python -m quadarm.cli …``, four at a time."""
    tmp = tmp_path_factory.mktemp("bad")
    files = _robot_files(tmp)

    def one(case: tuple[str, str, str, str]) -> tuple[str, tuple[Any, str]]:
        key, command, robot, expect = case
        path, file_expect = files.get(robot, (robot, expect))
        args = [a.format(robot=path, tmp=tmp) for a in COMMANDS[command]]
        res = subprocess.run([sys.executable, "-m", "quadarm.cli", *args], capture_output=True,
                             text=True, check=False, timeout=120)  # fmt: skip
        return key, (res, file_expect or expect)

    with ThreadPoolExecutor(4) as pool:
        return dict(pool.map(one, CASES))


@pytest.mark.parametrize("key", [c[0] for c in CASES])
def test_bad_robot_one_line_exit_2(key: str, bad_runs: dict[str, tuple[Any, str]]) -> None:
    res, expect = bad_runs[key]
    lines = res.stderr.strip().splitlines()
    assert res.returncode == 2, res.stderr
    assert len(lines) == 1 and lines[0].startswith("quadarm: error: "), res.stderr
    if key.startswith("too-heavy"):
        assert "go2+ur5" in lines[0] and HEAVY.search(lines[0]), lines[0]
    else:
        assert expect in lines[0], lines[0]
    assert "Traceback" not in res.stderr
