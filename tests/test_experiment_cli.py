"""Experiments as objects: flags generated from the configs (old spellings as deprecated
aliases), parameters shared with sweeps, the robot in the setup, scheduled plant events."""

from __future__ import annotations

import dataclasses
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from quadarm.cli import main
from quadarm.commands.experiment import experiment_commands, parse
from quadarm.errors import ConfigError, UnknownNameError
from quadarm.experiments.arm_tracking import ArmTrackingConfig
from quadarm.experiments.common import RobotSetup, describe
from quadarm.experiments.events import EventQueue, PayloadAttach, push_events
from quadarm.experiments.loop import fall_height_m, signals
from quadarm.experiments.payload import PayloadExperimentConfig
from quadarm.experiments.registry import get_experiment, make_config, names, parameters
from quadarm.experiments.static_arm import StaticArmConfig
from quadarm.experiments.table2 import Table2Config
from quadarm.experiments.walk import WalkConfig
from quadarm.planning.crawl import CrawlConfig
from quadarm.robots.description import build_description
from quadarm.sim.config import PlantConfig, Push
from quadarm.sim.faults import FaultConfig
from quadarm.sim.plant import Plant

# (old spelling, new spelling, the config both must give, built directly)
SPELLINGS = [
    (
        ["static-arm", "--freq", "0.5", "--amplitude", "0.3", "--duration", "8",
         "--no-optimization", "--seed", "3"],
        ["static-arm", "--freq-hz", "0.5", "--amplitude-rad", "0.3", "--duration-s", "8",
         "--no-optimization", "--seed", "3"],
        StaticArmConfig(freq_hz=0.5, amplitude_rad=0.3, duration_s=8.0, optimization=False,
                        seed=3),
    ),
    (
        ["arm-tracking", "--duration", "6", "--controller", "pd"],
        ["arm-tracking", "--duration-s", "6", "--controller", "pd"],
        ArmTrackingConfig(duration_s=6.0, controller="pd"),
    ),
    (
        ["payload", "--mass=2.5", "--attach-time", "1.5", "--duration", "4"],
        ["payload", "--mass-kg=2.5", "--attach-time-s", "1.5", "--duration-s", "4"],
        PayloadExperimentConfig(mass_kg=2.5, attach_time_s=1.5, duration_s=4.0),
    ),
    (
        ["walk", "--speed", "0.1", "--yaw-rate", "0.05", "--duration", "20", "--arm-motion",
         "none", "--payload-kg", "3", "--attach-time", "7"],
        ["walk", "--speed-mps", "0.1", "--yaw-rate-rps", "0.05", "--duration-s", "20",
         "--arm-motion", "none", "--payload-kg", "3", "--attach-time-s", "7"],
        WalkConfig(speed_mps=0.1, yaw_rate_rps=0.05, duration_s=20.0, arm_motion="none",
                   payload_kg=3.0, attach_time_s=7.0),
    ),
    (
        ["table2", "--duration", "7"],
        ["table2", "--duration-s", "7"],
        Table2Config(base=StaticArmConfig(duration_s=7.0)),
    ),
]  # fmt: skip


@pytest.mark.parametrize(("old", "new", "expected"), SPELLINGS, ids=[s[0][0] for s in SPELLINGS])
def test_old_and_new_flags_give_the_same_config(old, new, expected, capsys) -> None:  # type: ignore[no-untyped-def]
    cmd_old = parse(old)
    from_old, from_new = cmd_old.config(), parse(new).config()
    assert from_old == from_new == expected
    assert capsys.readouterr().err == ""  # the notes wait until the config is valid
    err = "\n".join(cmd_old.notes)
    olds = [a.partition("=")[0] for a in old if a.startswith("--") and a not in new]
    assert err.count("deprecated") == len(olds) > 0
    for flag in olds:
        assert f"deprecated: {flag}, use --" in err


def test_an_old_flag_with_a_bad_value_ends_in_one_line(capsys, tmp_path) -> None:  # type: ignore[no-untyped-def]
    """The old flag's note is not printed when its value is refused: one error line, exit 2,
    nothing written."""
    out = tmp_path / "run"
    assert main(["experiment", "walk", "--duration", "-5", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "duration" in err and "valid:" in err and "deprecated" not in err
    assert not out.exists()


def test_a_deprecation_note_once_per_flag(capsys) -> None:  # type: ignore[no-untyped-def]
    cmd = parse(["static-arm", "--freq", "0.5", "--freq", "0.6"])
    assert cmd.config().freq_hz == 0.6
    assert len(cmd.notes) == 1 and "deprecated" in cmd.notes[0]


def _scalar_fields(config_cls: type) -> set[str]:
    """Independently of the registry: fields whose default is a bool, int, float or str."""
    out = set()
    for f in dataclasses.fields(config_cls):
        default = f.default if f.default is not dataclasses.MISSING else f.default_factory()  # type: ignore[misc]
        if isinstance(default, bool | int | float | str):
            out.add(f.name)
        elif default is None and str(f.type).endswith("| None"):  # left to the world
            out.add(f.name)
    return out


@pytest.mark.parametrize("name", names())
def test_every_config_field_has_a_flag(name: str, capsys) -> None:  # type: ignore[no-untyped-def]
    config_cls = get_experiment(name).Config
    setup = {"robot", "mount", "world", "model_error", "base_state", "floor_friction"}
    expected = _scalar_fields(config_cls) | setup | _scalar_fields(FaultConfig)
    assert set(parameters(config_cls)) == expected
    command = experiment_commands()[name]
    flags = {"video", "meshes", "out", "overwrite", "config_file", "given", "notes"}
    assert {f.name for f in dataclasses.fields(command)} == expected | flags
    with pytest.raises(SystemExit) as exc:
        main(["experiment", name, "--help"])
    assert exc.value.code == 0
    text = capsys.readouterr().out
    for field_name in expected:
        assert "--" + field_name.replace("_", "-") in text, field_name
    for old in get_experiment(name).deprecated_flags:
        assert old not in text.replace(old + "-", "")  # aliases are not advertised


def test_walk_help_lists_its_flags(capsys) -> None:  # type: ignore[no-untyped-def]
    with pytest.raises(SystemExit) as exc:
        main(["experiment", "walk", "--help"])
    assert exc.value.code == 0
    text = capsys.readouterr().out
    flags = ("--speed-mps", "--yaw-rate-rps", "--duration-s", "--payload-kg", "--attach-time-s",
             "--arm-motion", "--robot", "--mount", "--video", "--out")  # fmt: skip
    for flag in flags:
        assert flag in text


def test_walk_gait_carries_the_commanded_speed_and_yaw_rate() -> None:
    """What the old command built (the gait given both) is what the config holds."""
    cfg = WalkConfig(speed_mps=0.1, yaw_rate_rps=0.05)
    assert cfg.gait == CrawlConfig(speed_mps=0.1, yaw_rate_rps=0.05) == cfg.crawl


def test_sweep_names_are_the_flag_names() -> None:
    """``mass_kg=`` in a sweep and ``--mass-kg`` on the command line set the same field."""
    by_flag = parse(["payload", "--mass-kg", "7", "--seed", "2"]).config()
    by_name = make_config("payload", {"mass_kg": "7", "seed": "2"})
    assert by_flag == by_name == PayloadExperimentConfig(mass_kg=7.0, seed=2)


def test_robot_and_mount_set_the_setup() -> None:
    cfg = parse(["static-arm", "--mount", "elbow-down-aligned"]).config()
    assert cfg.setup == RobotSetup(mount="elbow-down-aligned")
    assert cfg == make_config("static-arm", {"mount": "elbow-down-aligned"})
    assert describe(cfg.setup).mount.name == "elbow-down-aligned"
    assert RobotSetup().mount == "elbow-up" == RobotSetup(mount=None).mount  # the default
    assert make_config("walk", {"robot": "hyq-hyarm", "mount": "none"}).setup == RobotSetup()


def test_unknown_robot_is_one_line() -> None:
    with pytest.raises(UnknownNameError, match="hyq-hyarm"):
        RobotSetup(robot="spot-x")
    assert RobotSetup(robot="b1-z1").mount == "file"  # a registered robot is accepted
    res = subprocess.run(
        [sys.executable, "-m", "quadarm.cli", "experiment", "walk", "--robot", "spot-x"],
        capture_output=True, text=True, check=False,
    )  # fmt: skip
    assert res.returncode == 2
    assert res.stderr.count("\n") == 1 and "spot-x" in res.stderr and "hyq-hyarm" in res.stderr


def test_unknown_parameter_lists_the_valid_ones() -> None:
    with pytest.raises(UnknownNameError, match=r"mass_kg.*robot, mount"):
        make_config("payload", {"mass": "5"})
    with pytest.raises(ConfigError, match="not a number"):
        make_config("payload", {"mass_kg": "five"})


def test_rated_payload_bounds_both_payload_experiments() -> None:
    builders = (lambda m: PayloadExperimentConfig(mass_kg=m), lambda m: WalkConfig(payload_kg=m))
    for build in builders:
        build(10.0)
        with pytest.raises(ConfigError, match=r"10\.0 kg"):
            build(10.01)


def test_payload_mass_defaults_to_the_papers_or_the_arms_rating() -> None:
    """Experiment C without --mass-kg: the paper's 5 kg where the arm is rated for it, else
    the arm's rating (before, any arm rated below 5 kg refused its own default)."""
    from conftest import ARM_ROBOTS
    from quadarm.experiments.common import rated_payload_kg

    assert PayloadExperimentConfig().mass_kg == 5.0  # hyq-hyarm: the paper's case
    for name in ARM_ROBOTS:
        cfg = PayloadExperimentConfig(setup=RobotSetup(robot=name))
        rated = rated_payload_kg(describe(cfg.setup))
        assert cfg.mass_kg == min(5.0, rated), name
    assert PayloadExperimentConfig(mass_kg=1.0).mass_kg == 1.0


def test_runner_refuses_another_experiments_config(tmp_path: Path) -> None:
    from quadarm.experiments.runner import run

    with pytest.raises(ConfigError, match=r"takes a PayloadExperimentConfig"):
        run(get_experiment("payload"), StaticArmConfig(), tmp_path)


# ------------------------------------------------------------------ the loop and its events


def test_shapes_and_fall_height_come_from_the_plant() -> None:
    plant = Plant(build_description())
    shapes = signals(plant)
    meas, gt = plant.measure(), plant.ground_truth()
    assert shapes["q"] == meas.q.shape and shapes["tau_meas"] == meas.tau.shape
    assert shapes["qpos_true"] == plant.data.qpos.shape
    assert shapes["feet_W"] == gt.feet_W.ravel().shape
    assert shapes["stance"] == (gt.feet_W.shape[0],)
    # HyQ + HyArm keeps the threshold of earlier releases exactly
    assert fall_height_m(plant.data.qpos[2]) == 0.35
    assert fall_height_m(1.0) == pytest.approx(0.584, abs=1e-3)


def test_payload_attaches_on_the_first_tick_at_or_after_its_time(tmp_path: Path) -> None:
    from quadarm.experiments.common import StandingReference, build_system, home_arm
    from quadarm.experiments.loop import run_closed_loop
    from quadarm.io.recorder import read_log
    from quadarm.planning.arm_trajectories import ArmTrajectory

    plant, robot, wbc = build_system(RobotSetup())
    ref = StandingReference(robot, plant.measure(), ArmTrajectory(home_arm(robot)))
    t_s = 0.1234
    run_closed_loop(plant, wbc, ref, 0.2, tmp_path / "log.h5",
                    events=(PayloadAttach(t_s, 4.0),), progress=False)  # fmt: skip
    log = read_log(tmp_path / "log.h5")
    first = int(np.flatnonzero(log["t"] >= t_s)[0])
    assert np.all(log["payload_true_kg"][:first] == 0.0)
    assert np.all(log["payload_true_kg"][first:] == 4.0)


def test_push_events_match_the_plants_own_push() -> None:
    push = Push(t_start=0.05, duration=0.03, force_W=(0.0, 300.0, 0.0), torque_W=(5.0, 0.0, 0.0))
    own = Plant(build_description(), PlantConfig.ideal(pushes=(push,)))
    evented = Plant(build_description(), PlantConfig.ideal())
    queue = EventQueue(push_events(push))
    y0 = own.data.qpos[1]
    for _ in range(150):
        queue.apply_due(evented.time, evented)
        own.step()
        evented.step()
        assert np.array_equal(own.data.qpos, evented.data.qpos)
    assert queue.pending == 0
    assert own.data.qpos[1] - y0 > 1e-3  # the push moved the trunk sideways
