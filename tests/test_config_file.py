"""``--config FILE``: a run's ``config.toml`` read back gives the same config and the same
metrics; flags beside it set over it; a bad file is one line, exit 2, nothing written."""

from __future__ import annotations

import dataclasses
import json
import tomllib
from pathlib import Path
from typing import Any

import pytest

from conftest import assert_one_line_refusal
from quadarm.cli import main
from quadarm.commands.experiment import parse
from quadarm.errors import ConfigError
from quadarm.experiments.common import RobotSetup, default_mount
from quadarm.experiments.registry import get_experiment, make_config, names, with_meshes
from quadarm.experiments.walk import WalkConfig
from quadarm.io.config_file import config_from_data, read_config
from quadarm.io.results import _plain, to_toml, write_config
from quadarm.sim.config import Push
from quadarm.sim.faults import FaultConfig
from quadarm.sweep.parsing import parse_params, validate
from quadarm.sweep.tables import WALL_CLOCK_FIELDS

FAULTS = {
    "push": "1.0:0,80,0:0.1; 1.5:10,-5,0:0.05",
    "push_random_count": 2,
    "push_random_force_n": 40.0,
    "foot_friction_lf": 0.5,
    "sensor_noise_scale": 2.0,
    "sensor_delay_s": 0.002,
    "actuator_delay_s": 0.001,
    "sensor_dropout_windows": "1.2:0.05",
    "sensor_dropout_sensors": "encoders+imu",
    "joint_failure": "arm_wfe",
    "joint_failure_time_s": 1.5,
}


def _with_pushes(config: WalkConfig) -> WalkConfig:
    plant = dataclasses.replace(
        config.setup.plant,
        pushes=(Push(1.0, 0.1, (0.0, 50.0, 0.0)), Push(2.0, 0.2, (0.0, -50.5, 0.0))),
    )
    return dataclasses.replace(config, setup=dataclasses.replace(config.setup, plant=plant))


@pytest.mark.parametrize("name", names())
def test_every_experiment_config_reads_back_equal(name: str) -> None:
    config = make_config(name, {"seed": 3, **FAULTS})
    if name == "walk":
        config = _with_pushes(config)
    text = to_toml(_plain(config))
    back = config_from_data(type(config), tomllib.loads(text))
    assert back == config
    assert to_toml(_plain(back)) == text  # and writes the same file again


def test_file_with_few_keys_keeps_the_defaults(tmp_path: Path) -> None:
    path = tmp_path / "c.toml"
    path.write_text("seed = 4\n[setup.plant.faults]\nsensor_delay_s = 0.003\n")
    config = read_config(path, WalkConfig)
    assert config == make_config("walk", {"seed": 4, "sensor_delay_s": 0.003})


def _run(argv: list[str]) -> dict:
    assert main(argv) == 0
    out = Path(argv[argv.index("--out") + 1])
    metrics = json.loads((out / "metrics.json").read_text())
    return {k: v for k, v in metrics.items() if k not in WALL_CLOCK_FIELDS}


def test_round_trip_run_config_run(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """run → config.toml → --config → the same config.toml and the same metrics."""
    first, second = tmp_path / "a", tmp_path / "b"
    flags = ["--duration-s", "1.5", "--no-meshes", "--seed", "2", "--push", "0.5:0,60,0:0.1"]
    flags += ["--sensor-delay-s", "0.002", "--sensor-dropout-windows", "0.8:0.03"]
    m1 = _run(["experiment", "walk", *flags, "--out", str(first)])
    m2 = _run(["experiment", "walk", "--config", str(first / "config.toml"), "--out", str(second)])
    capsys.readouterr()
    assert (second / "config.toml").read_text() == (first / "config.toml").read_text()
    assert m1 == m2
    assert read_config(first / "config.toml", WalkConfig).setup.plant.faults.sensor_delay_s == 0.002


def test_flags_beside_config_set_over_it(tmp_path: Path) -> None:
    base = make_config("walk", {"seed": 3, "speed_mps": 0.1, "push": "1:0,10,0:0.1"})
    path = tmp_path / "config.toml"
    write_config(path, base)
    cfg = parse(["walk", "--config", str(path), "--seed", "7", "--no-meshes"]).config()
    assert cfg.seed == 7 and cfg.speed_mps == 0.1  # the flag over the file, the file's rest
    assert cfg.setup.plant.faults.push == "1:0,10,0:0.1" and not cfg.setup.plant.meshes
    assert cfg == dataclasses.replace(
        base,
        seed=7,
        setup=dataclasses.replace(
            base.setup, plant=dataclasses.replace(base.setup.plant, meshes=False)
        ),
    )
    cfg = parse(["walk", "--config", str(path), "--sensor-delay-s=0.004"]).config()
    assert cfg.setup.plant.faults.sensor_delay_s == 0.004 and cfg.seed == 3
    assert cfg.setup.plant.meshes  # not given: the file's
    other = parse(["walk", "--config", str(path), "--robot", "b1-z1"]).config()
    assert other.setup.robot == "b1-z1"
    assert other.setup.mount == default_mount("b1-z1") != base.setup.mount  # its own mount


def test_sweep_over_a_config_file(tmp_path: Path) -> None:
    base = make_config("walk", {"seed": 5, "sensor_noise_scale": 2.0})
    params = parse_params(["push=[1:0,100,0:0.1],[1:0,200,0:0.1]", "foot_friction_rh=0.4,none"])
    combos = [
        dict(zip(params, c, strict=True))
        for c in [(a, b) for a in params["push"] for b in params["foot_friction_rh"]]
    ]
    configs = validate("walk", combos, base)
    assert [c.setup.plant.faults.push for c in configs] == ["1:0,100,0:0.1"] * 2 + [
        "1:0,200,0:0.1"
    ] * 2
    assert [c.setup.plant.faults.foot_friction_rh for c in configs] == [0.4, None, 0.4, None]
    assert all(c.seed == 5 and c.setup.plant.faults.sensor_noise_scale == 2.0 for c in configs)


BAD_FILES = {
    "unknown key": ("sede = 3\n", "unknown key 'sede'"),
    "unknown nested key": ("[setup.plant]\nfloor_fricton = 0.5\n", "setup.plant.floor_fricton"),
    "bool as number": ("[setup.plant]\nfloor_friction = true\n", "is a boolean"),
    "number as bool": ("estimate_payload = 1\n", "not a boolean"),
    "float as int": ("seed = 1.5\n", "not an integer"),
    "string as number": ('duration_s = "long"\n', "not a number"),
    "out of range": ("[setup.plant]\nfloor_friction = 9.0\n", "out of range; valid: 0.05"),
    "negative seed": ("seed = -1\n", "seed"),
    "unknown literal": ('arm_motion = "wave"\n', "valid: none, sine"),
    "wrong tuple length": ("[setup.plant]\npayload_offset_m = [0.0, 0.0]\n", "valid: 3"),
    "table as value": ("seed = {a = 1}\n", "not an integer"),
    "value as table": ("setup = 3\n", "must be a table"),
    "not toml": ("seed = = 3\n", "does not parse as TOML"),
    "bad fault": ('[setup.plant.faults]\npush = "soon"\n', "t:fx,fy,fz:duration"),
    "unknown robot": ('[setup]\nrobot = "nope"\n', "nope"),
    "unknown joint": ('[setup.plant.faults]\njoint_failure = "knee"\n', "knee"),
}


@pytest.mark.parametrize("case", list(BAD_FILES), ids=list(BAD_FILES))
def test_bad_config_file_is_one_line_and_writes_nothing(
    case: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    text, expected = BAD_FILES[case]
    path = tmp_path / "bad.toml"
    path.write_text(text)
    out = tmp_path / "run"
    code = main(["experiment", "walk", "--config", str(path), "--no-meshes", "--out", str(out)])
    err = assert_one_line_refusal(code, capsys.readouterr().err)
    assert expected in err, err
    assert not out.exists()


@pytest.mark.parametrize(
    "argv",
    [
        ["experiment", "walk", "--config", "/nonexistent/config.toml"],
        ["experiment", "table2", "--config", "/nonexistent/config.toml"],
        ["sweep", "walk", "--config", "/nonexistent/config.toml", "--param", "seed=1,2"],
        ["reproduce", "--config", "/nonexistent/config.toml"],
        ["experiment", "walk", "--config", "tests"],
    ],
)
def test_missing_config_file_is_called_missing(
    argv: list[str], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "run"
    assert main([*argv, "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and ("is missing" in err or "is not a file" in err), err
    assert not out.exists()


def test_sweep_refuses_a_bad_file_before_a_folder(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "bad.toml"
    path.write_text("[setup.plant.faults]\nsensor_delay_s = 5.0\n")
    out = tmp_path / "sweep"
    code = main(["sweep", "walk", "--config", str(path), "--param", "seed=1,2", "--out", str(out)])
    err = capsys.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1 and "sensor_delay_s" in err, err
    assert not out.exists()


def test_reader_message_names_file_key_and_valid() -> None:
    with pytest.raises(ConfigError) as exc:
        config_from_data(FaultConfig, {"sensor_delay_s": "x"}, "config file 'c.toml'")
    assert str(exc.value) == "config file 'c.toml': sensor_delay_s = 'x' is not a number"


# ``quadarm reproduce --config FILE`` (reproduce_config.py): the file's [setup] in every case


def _reproduce_setup_file(path: Path, meshes: bool = True, **overrides: object) -> RobotSetup:
    """What ``quadarm experiment walk`` writes as config.toml with these flags (the runner's
    own writer); returns the run's setup."""
    config = with_meshes(make_config("walk", dict(overrides)), meshes)
    write_config(path, config)
    return config.setup


def _captured(monkeypatch: pytest.MonkeyPatch) -> list[Any]:
    """``reproduce`` replaced by a stub that keeps its config (nothing runs)."""
    seen: list[Any] = []

    def fake(config: Any, show_progress: bool | None = None) -> dict[str, Any]:
        seen.append(config)
        return {"goals_met": 0, "goals_not_met": 0, "errors": {}}

    monkeypatch.setattr("quadarm.reproduce.reproduce", fake)
    return seen


def test_reproduce_takes_a_runs_config_toml(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    """A run's config.toml (its walk keys at their defaults) gives every case its [setup]; flags
    beside it set over it; one with a walk key changed is refused in one line, no folder."""
    flags = ["--floor-friction", "0.5", "--sensor-delay-s", "0.002", "--no-meshes"]
    run = tmp_path / "walk"
    assert main(["experiment", "walk", "--duration-s", "1.0", *flags, "--out", str(run)]) == 0
    expected = tmp_path / "expected.toml"
    _reproduce_setup_file(
        expected, duration_s=1.0, floor_friction=0.5, sensor_delay_s=0.002, meshes=False
    )
    assert (run / "config.toml").read_text() == expected.read_text()  # the run's own writer
    capsys.readouterr()
    out = tmp_path / "rep"
    assert main(["reproduce", "--config", str(run / "config.toml"), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "duration_s = 1.0 (walk's default: 60.0)" in err, err
    assert "cannot be honoured" in err and not out.exists()
    # the same run at the walk's default duration
    path = tmp_path / "config.toml"
    setup = _reproduce_setup_file(path, floor_friction=0.5, sensor_delay_s=0.002, meshes=False)
    seen = _captured(monkeypatch)
    assert main(["reproduce", "--quick", "--config", str(path), "--out", str(out)]) == 0
    cfg = seen[-1]
    assert cfg.setup == setup and cfg.config_file == path and cfg.world == "realistic"
    assert cfg.meshes is False  # the file's, no flag given
    assert main(["reproduce", "--config", str(path), "--meshes", "--world", "oracle",
                 "--out", str(tmp_path / "rep2")]) == 0  # fmt: skip
    assert seen[-1].meshes is True and seen[-1].world == seen[-1].setup.world == "oracle"
    assert seen[-1].setup.plant.faults.sensor_delay_s == 0.002
    other = main(["reproduce", "--config", str(path), "--robot", "b1-z1",
                  "--out", str(tmp_path / "rep3")])  # fmt: skip
    assert other == 0 and seen[-1].setup.robot == "b1-z1"
    assert seen[-1].setup.mount == default_mount("b1-z1")  # the robot's own mount
    assert seen[-1].setup.floor_friction == 0.5


def test_reproduce_cases_on_a_default_setup_are_the_default_cases(tmp_path: Path) -> None:
    """A default run's config.toml changes no case of the reproduction (quick, and full with
    its seeds and the oracle column); a changed one changes their setup alone."""
    from quadarm.reproduce import ReproduceConfig, case_config, plan
    from quadarm.reproduce_config import read_setup

    path = tmp_path / "config.toml"
    _reproduce_setup_file(path)
    setup = read_setup(path)
    for quick in (True, False):
        plain = [t for t in plan(ReproduceConfig(out=tmp_path, quick=quick))
                 if t.kind == "experiment"]  # fmt: skip
        filed = [t for t in plan(ReproduceConfig(out=tmp_path, quick=quick, setup=setup))
                 if t.kind == "experiment"]  # fmt: skip
        assert [t.key for t in filed] == [t.key for t in plain] and filed[0].setup == setup
        for a, b in zip(plain, filed, strict=True):
            assert case_config(a) == case_config(b), a.key
    hand = tmp_path / "hand.toml"
    hand.write_text(
        '[setup]\nfloor_friction = 0.7\n[setup.plant.faults]\npush = "1.0:0,80,0:0.1"\n'
    )
    setup = read_setup(hand)
    config = ReproduceConfig(out=tmp_path, quick=True, setup=setup, config_file=hand)
    for task in (t for t in plan(config) if t.kind == "experiment"):
        mine = case_config(task)
        plain = case_config(dataclasses.replace(task, setup=None))
        assert mine.setup.floor_friction == 0.7, task.key
        assert mine.setup.plant.faults.push == "1.0:0,80,0:0.1"
        assert mine.setup.world == plain.setup.world  # the case's world (oracle column …)
        assert dataclasses.replace(mine, setup=plain.setup) == plain  # only the setup differs


def test_reproduce_runs_its_cases_on_the_file_setup(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    """The whole path on a tiny plan (experiment C alone, 3 s in the oracle world): the case's
    own config.toml, written in its worker, has the file's setup; the report says so."""
    import quadarm.reproduce as reproduce

    real_plan = reproduce.plan

    def tiny(config: Any) -> list[Any]:
        task = next(t for t in real_plan(config) if t.key == "C")
        overrides = {**dict(task.overrides), "duration_s": 3.0, "attach_time_s": 1.0}
        return [dataclasses.replace(task, overrides=tuple(overrides.items()))]

    monkeypatch.setattr("quadarm.reproduce.plan", tiny)
    path = tmp_path / "setup.toml"
    path.write_text('[setup]\nworld = "oracle"\n[setup.plant.faults]\nsensor_delay_s = 0.003\n')
    out = tmp_path / "rep"
    argv = ["reproduce", "--quick", "--no-video", "--no-meshes", "--config", str(path)]
    assert main([*argv, "--out", str(out)]) == 0, capsys.readouterr()
    case = read_config(out / "C-payload" / "config.toml", get_experiment("payload").Config)
    assert case.setup.world == "oracle" and case.setup.plant.faults.sensor_delay_s == 0.003
    assert case.duration_s == 3.0
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["config_file"] == str(path)
    assert metrics["setup_differences"] == ["plant.faults.sensor_delay_s=0.003"]
    assert f"Setup: every case on the [setup] of {path}" in (out / "report.md").read_text()


REPRODUCE_BAD_FILES = {
    "unknown key": ("sede = 3\n", "unknown key 'sede'"),
    "unknown setup key": ("[setup.plant]\nfloor_fricton = 0.5\n", "setup.plant.floor_fricton"),
    "a seed": ("seed = 2\n", "seed = 2"),
    "a duration": ("duration_s = 7.5\n", "duration_s = 7.5"),
    "a walk gait": ("[gait]\nswing_s = 0.3\n", "[gait] (other than walk's default)"),
    "a plant seed": ("[setup.plant]\nseed = 3\n", "setup.plant.seed = 3"),
    "a sensor seed": ("[setup.sensing.sensors]\nseed = 1\n", "setup.sensing.sensors.seed"),
    "unknown robot": ('[setup]\nrobot = "nope"\n', "nope"),
    "out of range": ("[setup.plant.faults]\nsensor_delay_s = 5.0\n", "sensor_delay_s"),
    "wrong type": ("[setup]\nfloor_friction = true\n", "is a boolean"),
    "not toml": ("[setup\n", "does not parse as TOML"),
}


@pytest.mark.parametrize("case", list(REPRODUCE_BAD_FILES), ids=list(REPRODUCE_BAD_FILES))
def test_reproduce_refuses_a_bad_file_in_one_line(
    case: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    def ran(*args: Any, **kw: Any) -> None:
        raise AssertionError("the reproduction started")

    monkeypatch.setattr("quadarm.reproduce.reproduce", ran)
    text, expected = REPRODUCE_BAD_FILES[case]
    path = tmp_path / "bad.toml"
    path.write_text(text)
    out = tmp_path / "rep"
    code = main(["reproduce", "--quick", "--config", str(path), "--out", str(out)])
    err = assert_one_line_refusal(code, capsys.readouterr().err)
    assert expected in err, err
    if case in ("a seed", "a duration", "a walk gait", "a plant seed", "a sensor seed"):
        assert "cannot be honoured by reproduce" in err, err
    assert not out.exists()
