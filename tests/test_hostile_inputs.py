"""A hostile-input campaign over every ``quadarm`` command: wrong types, NaN, infinities, huge,
negative and zero values, empty and unicode strings, unknown choices and names, broken robot,
mount and config files, sweep parameters and scheduler addresses that cannot work, outputs that
cannot be written. Each input must be refused with exit code 2 and one line on stderr that
starts ``quadarm: error:`` and names what was wrong, with no traceback and nothing written.

The cases run in-process (``quadarm.cli.main``) in a temporary working folder (a default
``runs/`` folder would land there). What a command would run once it accepts its input (the
closed loop, a Dask cluster, the workspace sampling, the analyses, the benchmark, the stress
campaign, a viewer) is replaced by a stub that fails the test, so an input that is accepted
fails its case at once instead of starting a simulation. None of these inputs is in
``tests/test_refusals.py``.
"""

from __future__ import annotations

import functools
import os
import socket
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest

from conftest import assert_one_line_refusal
from quadarm.cli import main, one_line
from quadarm.commands import experiment

HERE = Path(__file__).resolve().parent
EXISTING_FILE = str(HERE / "conftest.py")  # an existing file: not a folder, not a config
LONG = "x" * 5000

# ------------------------------------------------------------------------- hostile files
#: name → content (bytes), or None for a folder of that name. Written into the case's
#: temporary folder; an argument ``@f:NAME`` is its path.
FILES: dict[str, bytes | None] = {
    # robot files
    "robot_empty.toml": b"",
    "robot_invalid.toml": b'base = "hyq\narm = [\n',
    "robot_base_number.toml": b'base = 3\narm = "z1"\n',
    "robot_bool_payload.toml": b'base = "b1"\narm = "z1"\n[overrides]\nrated_payload_kg = true\n',
    "robot_no_arm_key.toml": b'base = "b1"\n',
    "robot_extra_key.toml": b'base = "b1"\narm = "z1"\ncolour = "red"\n',
    "robot_folder.toml": None,
    "robot_binary.toml": bytes(range(256)) * 4,
    "robot_huge_mount.toml": b'base = "b1"\narm = "z1"\n[mount]\nxyz = [1e300, 0.0, 0.3]\n',
    "robot_unknown_base.toml": b'base = "hyq2"\narm = "z1"\n',
    "robot_mount_string.toml": b'base = "b1"\narm = "z1"\nmount = "front"\n',
    "robot_home_joint.toml": b'base = "b1"\narm = "z1"\n[home]\nnot_a_joint = 0.1\n',
    "robot_home_nan.toml": b'base = "b1"\narm = "z1"\n[home]\narm_joint1 = nan\n',
    "robot_base_table_empty.toml": b'arm = "z1"\n[base]\n',
    "robot_utf16.toml": 'base = "b1"\narm = "z1"\n'.encode("utf-16"),
    "robot_base_urdf_garbage.toml": (
        b'arm = "z1"\n[base]\nurdf = "garbage.urdf"\ntrunk_link = "t"\nfoot_radius = 0.02\n'
        b'leg_joints = {LF = ["a", "b", "c"], RF = ["a", "b", "c"], LH = ["a", "b", "c"], '
        b'RH = ["a", "b", "c"]}\nfeet = {LF = "f", RF = "f", LH = "f", RH = "f"}\n'
        b"trunk_box = [0.5, 0.3, 0.1]\nmount_xyz = [0.2, 0.0, 0.1]\n"
    ),
    "robot_arm_urdf_garbage.toml": (
        b'base = "b1"\n[arm]\nurdf = "garbage.urdf"\nbase_link = "b"\njoints = ["j1"]\n'
        b'tool_link = "t"\n'
    ),
    "garbage.urdf": b"<robot><link name=",
    "robot_name_number.toml": b'name = 3\nbase = "b1"\narm = "z1"\n',
    "robot_home_string.toml": b'base = "b1"\narm = "z1"\nhome = "up"\n',
    "robot_payload_huge.toml": b'base = "b1"\narm = "z1"\n[overrides]\nrated_payload_kg = 1e300\n',
    # mount files
    "mount_empty.toml": b"",
    "mount_invalid.json": b'{"xyz": [0, 0, 0.3], "rpy": [0, 0',
    "mount_bool.toml": b"xyz = [true, 0.0, 0.3]\nrpy = [0.0, 0.0, 0.0]\n",
    "mount_nan.json": b'{"xyz": [NaN, 0, 0.3], "rpy": [0, 0, 0]}',
    "mount_huge.json": b'{"xyz": [1e400, 0, 0.3], "rpy": [0, 0, 0]}',
    "mount_two_numbers.toml": b"xyz = [0.1, 0.3]\nrpy = [0.0, 0.0, 0.0]\n",
    "mount_extra.toml": b"xyz = [0.3, 0.0, 0.1]\nrpy = [0.0, 0.0, 0.0]\ncolour = 1\n",
    "mount_list.json": b"[0.3, 0.0, 0.1]",
    "mount_folder.json": None,
    "mount_binary.toml": b"\xff\xfe\x00\x01" * 64,
    "mount_strings.json": b'{"xyz": ["0.3", "0", "0.1"], "rpy": [0, 0, 0]}',
    "mount_rpy_huge.toml": b"xyz = [0.3, 0.0, 0.1]\nrpy = [1e300, 0.0, 0.0]\n",
    "mount_in_trunk.toml": b"xyz = [0.0, 0.0, 0.0]\nrpy = [0.0, 0.0, 0.0]\n",
    # config files (--config)
    "config_folder.toml": None,
    "config_invalid.toml": b"seed = = 3\n",
    "config_binary.toml": b"\x00\x9f\x92\x96" * 32,
    "config_unknown_key.toml": b"seeed = 3\n",
    "config_unknown_table.toml": b"[setupp]\nrobot = 'b1-z1'\n",
    "config_seed_string.toml": b'seed = "three"\n',
    "config_seed_negative.toml": b"seed = -4\n",
    "config_duration_bool.toml": b"duration_s = true\n",
    "config_duration_nan.toml": b"duration_s = nan\n",
    "config_duration_huge.toml": b"duration_s = 1e300\n",
    "config_speed_static.toml": b"speed_mps = 0.1\n",  # a walk key in a static-arm config
    "config_freq_walk.toml": b"freq_hz = 0.5\namplitude_rad = 0.5\n",  # static-arm's, for walk
    "config_robot_number.toml": b"[setup]\nrobot = 7\n",
    "config_robot_unknown.toml": b"[setup]\nrobot = 'hyq-hyarm-2'\n",
    "config_world_unknown.toml": b"[setup]\nworld = 'moon'\n",
    "config_friction_zero.toml": b"[setup]\nfloor_friction = 0.0\n",
    "config_fault_unknown.toml": b"[setup.plant.faults]\nlaser = 1\n",
    "config_fault_delay.toml": b"[setup.plant.faults]\nsensor_delay_s = 10.0\n",
    "config_setup_scalar.toml": b"setup = 3\n",
    "config_plant_dt.toml": b"[setup.plant]\ndt = -0.001\n",
    "config_array.toml": b"seed = [1, 2]\n",
    "config_unicode_key.toml": "[setup]\n\"robót\" = 'b1-z1'\n".encode(),
    "config_tare_string.toml": b'tare = "maybe"\n',
    "config_of_static_arm.toml": (  # another experiment's config.toml, given to walk
        b"freq_hz = 0.7\namplitude_rad = 0.5\nduration_s = 12.0\nseed = 0\n"
        b"[setup]\nrobot = 'hyq-hyarm'\n"
    ),
    # replay logs
    "log_garbage.h5": b"not an HDF5 file\n" * 20,
    "log_empty.h5": b"",
}


# ------------------------------------------------------------------------- the cases
def ex(name: str, *args: str) -> list[str]:
    """``quadarm experiment NAME ARGS``."""
    return ["experiment", name, *args]


def sweep(*args: str) -> list[str]:
    """``quadarm sweep walk --param seed=1,2 ARGS``."""
    return ["sweep", "walk", "--param", "seed=1,2", *args]


#: Each case: the command line and a piece of text its refusal must contain (the value, the
#: flag or the file named). ``@f:NAME``: the path of FILES[NAME]; ``@out``: a folder that must
#: not be created; ``@full``: a folder holding one file, which must be left as it was; ``@tmp``:
#: the case's temporary folder.
CASES: list[tuple[list[str], str]] = [
    # ---- experiment static-arm: every numeric flag
    (ex("static-arm", "--freq-hz", "inf"), "freq_hz"),
    (ex("static-arm", "--amplitude-rad", "nan"), "amplitude_rad"),
    (ex("static-arm", "--duration-s", "inf"), "duration_s"),
    (ex("static-arm", "--motion-start-s", "nan"), "motion_start_s"),
    (ex("static-arm", "--settle-s", "nan"), "settle_s"),
    (ex("static-arm", "--seed", "1e3"), "--seed"),
    (ex("static-arm", "--arm-pose", "sideways"), "--arm-pose"),
    (ex("static-arm", "--optimization=maybe"), "maybe"),
    (ex("static-arm", "--amplitude-rad", ""), "--amplitude-rad"),
    (ex("static-arm", "--freq-hz", "0,7"), "--freq-hz"),
    (ex("static-arm", "--freq-hz", "٠٫٧"), "--freq-hz"),  # Arabic-Indic digits
    # ---- experiment table2
    (ex("table2", "--freqs-hz", "nan"), "freq"),
    (ex("table2", "--freqs-hz", "0.5", "-0.6"), "freq"),
    (ex("table2", "--freqs-hz", "0.5", "9"), "freq"),
    (ex("table2", "--freqs-hz"), "freqs"),
    (ex("table2", "--freqs-hz", "0.5", "0.5"), "0.5"),
    (ex("table2", "--freq-hz", "0.5"), "--freq-hz"),  # Table II sets it
    (ex("table2", "--optimization"), "--optimization"),
    (ex("table2", "--robot", "nope"), "nope"),
    (ex("table2", "--config", "@f:config_seed_negative.toml"), "seed"),
    (ex("table2", "--out", "@full"), "not empty"),
    (ex("table2", "--push-body", "nose"), "nose"),  # found only when the plant is built
    (ex("table2", "--joint-failure", "arm_nope"), "arm_nope"),
    # ---- experiment arm-tracking
    (ex("arm-tracking", "--duration-s", "nan"), "duration_s"),
    (ex("arm-tracking", "--motion-start-s", "nan"), "motion_start_s"),
    (ex("arm-tracking", "--settle-s", "inf"), "settle_s"),
    (ex("arm-tracking", "--motion-start-s", "-1"), "motion_start_s"),
    (ex("arm-tracking", "--settle-s", "-1"), "settle_s"),
    (ex("arm-tracking", "--controller", "PD"), "--controller"),
    (ex("arm-tracking", "--seed", "0x10"), "--seed"),
    # ---- experiment payload
    (ex("payload", "--mass-kg", "nan"), "mass_kg"),
    (ex("payload", "--attach-time-s", "nan"), "attach_time_s"),
    (ex("payload", "--attach-time-s", "50"), "duration_s"),  # after the run's end
    (ex("payload", "--duration-s", "0"), "duration_s"),
    (ex("payload", "--tare", "maybe"), "--tare"),
    # ---- experiment walk
    (ex("walk", "--speed-mps", "nan"), "speed_mps"),
    (ex("walk", "--speed-mps", "-0.1"), "speed_mps"),
    (ex("walk", "--yaw-rate-rps", "nan"), "yaw_rate_rps"),
    (ex("walk", "--attach-time-s", "nan"), "attach_time_s"),
    (ex("walk", "--duration-s", "1e12"), "duration_s"),
    (ex("walk", "--arm-motion", "wave"), "--arm-motion"),
    (ex("walk", "--estimate-payload", "1"), "1"),
    (ex("walk", "--seed", "1", "--seed", "-3"), "seed"),  # repeated: the last one counts
    (ex("walk", "extra"), "extra"),
    (ex("walk", "--", "--seed", "1"), "--seed"),
    # ---- experiment hand-hold
    (ex("hand-hold", "--speed-mps", "nan"), "speed_mps"),
    (ex("hand-hold", "--duration-s", "-1"), "duration_s"),
    # ---- experiment impedance
    (ex("impedance", "--stiffness-n-per-m", "0"), "stiffness_n_per_m"),
    (ex("impedance", "--damping-ns-per-m", "nan"), "damping_ns_per_m"),
    (ex("impedance", "--force-n", "nan"), "force_n"),
    (ex("impedance", "--push-force-n", "-1"), "push_force_n"),
    (ex("impedance", "--axes", "w"), "axes"),
    (ex("impedance", "--axes", ""), "axes"),
    # ---- experiment brace
    (ex("brace", "--leg", "LH"), "--leg"),
    (ex("brace", "--leg", "lf"), "--leg"),
    (ex("brace", "--duration-s", "nan"), "duration_s"),
    (ex("brace", "--hand-x-m", "nan"), "hand_x_m"),
    (ex("brace", "--hover-m", "-1"), "hover_m"),
    (ex("brace", "--press-m", "nan"), "press_m"),
    (ex("brace", "--lift-m", "0"), "lift_m"),
    (ex("brace", "--hand-x-m", "-5"), "hand_x_m"),
    (ex("brace", "--robot", "go2"), "go2"),
    (ex("brace", "--hand-support", "no"), "Unrecognized options: no"),
    # ---- the setup and the faults (every experiment shares them)
    (ex("walk", "--world", "moon"), "--world"),
    (ex("walk", "--model-error", "nan"), "model_error"),
    (ex("walk", "--base-state", "gps"), "--base-state"),
    (ex("walk", "--floor-friction", "0"), "floor_friction"),
    (ex("walk", "--terrain-slope-deg", "nan"), "terrain_slope_deg"),
    (ex("walk", "--terrain-slope-deg", "90"), "terrain_slope_deg"),
    (ex("walk", "--terrain-step-height-m", "-0.1"), "terrain_step_height_m"),
    (ex("walk", "--terrain-step-count", "100000"), "terrain_step_count"),
    (ex("walk", "--terrain-step-depth-m", "0"), "terrain_step_depth_m"),
    (ex("walk", "--terrain-rough-height-m", "nan"), "terrain_rough_height_m"),
    (ex("walk", "--terrain-rough-cell-m", "0"), "terrain_rough_cell_m"),
    (ex("walk", "--terrain-rough-cell-m", "1e-6"), "terrain_rough_cell_m"),
    (ex("walk", "--terrain-length-m", "1e9"), "terrain_length_m"),
    (ex("walk", "--terrain-rough-seed", "-1"), "terrain_rough_seed"),
    (ex("walk", "--terrain-start-m", "inf"), "terrain_start_m"),
    (ex("walk", "--terrain-length-m", "-1"), "terrain_length_m"),
    (ex("walk", "--terrain-width-m", "0"), "terrain_width_m"),
    (ex("walk", "--push", "1:0,0:0.1"), "push"),
    (ex("walk", "--push", "1:0,100,0:-0.1"), "push"),
    (ex("walk", "--push", "1:a,b,c:0.1"), "push"),
    (ex("static-arm", "--push", "2.0:0,300,0:0.1", "--push-body", "ロボット"), "ロボット"),
    (ex("walk", "--push-random-count", "3", "--push-random-force-n", "-5"), "push_random_force_n"),
    (ex("walk", "--push-random-duration-s", "0"), "push_random_duration_s"),
    (ex("walk", "--push-random-start-s", "5", "--push-random-end-s", "1"), "push_random_end_s"),
    (ex("walk", "--push-random-seed", "-1"), "push_random_seed"),
    (ex("walk", "--push-random-count", "1000000"), "push_random_count"),
    (ex("walk", "--foot-friction-lh", "inf"), "foot_friction_lh"),
    (ex("walk", "--sensor-noise-scale", "nan"), "sensor_noise_scale"),
    (ex("walk", "--sensor-delay-s", "-0.001"), "sensor_delay_s"),
    (ex("walk", "--actuator-delay-s", "10"), "actuator_delay_s"),
    (ex("walk", "--sensor-dropout-prob", "-0.1"), "sensor_dropout_prob"),
    (ex("walk", "--sensor-dropout-windows", "1:-0.5"), "duration=-0.5"),
    (ex("walk", "--sensor-dropout-windows", "nan:1"), "sensor_dropout_windows"),
    (ex("walk", "--sensor-dropout-sensors", ""), "sensor_dropout_sensors"),
    (ex("walk", "--sensor-dropout-sensors", "encoders,lidar"), "lidar"),
    (ex("walk", "--push", "1:0,100,0:0.1", "--push-body", "arm_nope"), "arm_nope"),
    (ex("walk", "--joint-failure", "arm_nope"), "arm_nope"),
    (ex("walk", "--joint-failure-time-s", "nan"), "joint_failure_time_s"),
    (ex("walk", "--payload-drop-time-s", "-5"), "payload_drop_time_s"),
    # ---- robots and mounts: names and files
    (ex("walk", "--robot", ""), "robot"),
    (ex("walk", "--robot", "HYQ-HYARM"), "HYQ-HYARM"),
    (ex("walk", "--robot", "hyq+"), "hyq+"),
    (ex("walk", "--robot", "b1+nope"), "nope"),
    (ex("walk", "--robot", "ロボット"), "ロボット"),
    (ex("walk", "--robot", LONG), "unknown robot"),
    (ex("walk", "--robot", "../../etc/passwd"), "../../etc/passwd"),
    (ex("walk", "--robot", "@tmp/missing.toml"), "missing"),
    (ex("arm-tracking", "--robot", "go2"), "go2"),  # a base alone: no arm to move
    (ex("walk", "--robot", "@f:robot_empty.toml"), "robot_empty.toml"),
    (ex("walk", "--robot", "@f:robot_invalid.toml"), "robot_invalid.toml"),
    (ex("walk", "--robot", "@f:robot_base_number.toml"), "base"),
    (ex("walk", "--robot", "@f:robot_bool_payload.toml"), "rated_payload_kg"),
    (ex("walk", "--robot", "@f:robot_no_arm_key.toml"), "arm"),
    (ex("walk", "--robot", "@f:robot_extra_key.toml"), "colour"),
    (ex("walk", "--robot", "@f:robot_folder.toml"), "robot_folder.toml"),
    (ex("walk", "--robot", "@f:robot_binary.toml"), "robot_binary.toml"),
    (ex("walk", "--robot", "@f:robot_huge_mount.toml"), "mount.xyz"),
    (ex("walk", "--robot", "@f:robot_unknown_base.toml"), "hyq2"),
    (ex("walk", "--robot", "@f:robot_mount_string.toml"), "mount"),
    (ex("walk", "--robot", "@f:robot_home_joint.toml"), "not_a_joint"),
    (ex("walk", "--robot", "@f:robot_home_nan.toml"), "home"),
    (ex("walk", "--robot", "@f:robot_base_table_empty.toml"), "base"),
    (ex("walk", "--robot", "@f:robot_utf16.toml"), "robot_utf16.toml"),
    (ex("walk", "--robot", "@f:robot_base_urdf_garbage.toml"), "robot_base_urdf_garbage.toml"),
    (ex("walk", "--robot", "@f:robot_arm_urdf_garbage.toml"), "robot_arm_urdf_garbage.toml"),
    (ex("walk", "--robot", "@f:robot_name_number.toml"), "name"),
    (ex("walk", "--robot", "@f:robot_home_string.toml"), "home"),
    (ex("walk", "--robot", "@f:robot_payload_huge.toml"), "rated_payload_kg"),
    (ex("hand-hold", "--robot", "go2"), "go2"),
    (ex("payload", "--robot", "go2"), "go2"),
    (ex("walk", "--mount", "ELBOW-UP"), "ELBOW-UP"),
    (ex("walk", "--robot", "b1-z1", "--mount", "elbow-up"), "--mount"),
    (ex("walk", "--mount", "@f:mount_empty.toml"), "mount_empty.toml"),
    (ex("walk", "--mount", "@f:mount_invalid.json"), "mount_invalid.json"),
    (ex("walk", "--mount", "@f:mount_bool.toml"), "xyz[0]"),
    (ex("walk", "--mount", "@f:mount_nan.json"), "xyz[0]"),
    (ex("walk", "--mount", "@f:mount_huge.json"), "xyz[0]"),
    (ex("walk", "--mount", "@f:mount_two_numbers.toml"), "xyz"),
    (ex("walk", "--mount", "@f:mount_extra.toml"), "colour"),
    (ex("walk", "--mount", "@f:mount_list.json"), "mount_list.json"),
    (ex("walk", "--mount", "@f:mount_folder.json"), "mount_folder.json"),
    (ex("walk", "--mount", "@f:mount_binary.toml"), "mount_binary.toml"),
    (ex("walk", "--mount", "@f:mount_strings.json"), "xyz[0]"),
    (ex("walk", "--mount", "@f:mount_rpy_huge.toml"), "rpy[0]"),
    (ex("walk", "--mount", "@f:mount_in_trunk.toml"), "mount"),
    # ---- --config files
    (ex("walk", "--config", "@f:config_folder.toml"), "config_folder.toml"),
    (ex("walk", "--config", "@f:config_invalid.toml"), "config_invalid.toml"),
    (ex("walk", "--config", "@f:config_binary.toml"), "config_binary.toml"),
    (ex("walk", "--config", "@f:config_unknown_key.toml"), "seeed"),
    (ex("walk", "--config", "@f:config_unknown_table.toml"), "setupp"),
    (ex("walk", "--config", "@f:config_seed_string.toml"), "seed"),
    (ex("static-arm", "--config", "@f:config_seed_negative.toml"), "seed"),
    (ex("walk", "--config", "@f:config_duration_bool.toml"), "duration_s"),
    (ex("payload", "--config", "@f:config_duration_nan.toml"), "duration_s"),
    (ex("arm-tracking", "--config", "@f:config_duration_huge.toml"), "duration_s"),
    (ex("static-arm", "--config", "@f:config_speed_static.toml"), "speed_mps"),
    (ex("walk", "--config", "@f:config_freq_walk.toml"), "freq_hz"),
    (ex("walk", "--config", "@f:config_robot_number.toml"), "robot"),
    (ex("walk", "--config", "@f:config_robot_unknown.toml"), "hyq-hyarm-2"),
    (ex("brace", "--config", "@f:config_world_unknown.toml"), "moon"),
    (ex("walk", "--config", "@f:config_friction_zero.toml"), "floor_friction"),
    (ex("walk", "--config", "@f:config_fault_unknown.toml"), "laser"),
    (ex("hand-hold", "--config", "@f:config_fault_delay.toml"), "sensor_delay_s"),
    (ex("walk", "--config", "@f:config_setup_scalar.toml"), "setup"),
    (ex("walk", "--config", "@f:config_plant_dt.toml"), "dt"),
    (ex("walk", "--config", "@f:config_array.toml"), "seed"),
    (ex("walk", "--config", "@f:config_unicode_key.toml"), "robót"),
    (ex("payload", "--config", "@f:config_tare_string.toml"), "tare"),
    (ex("walk", "--config", "@f:config_of_static_arm.toml"), "freq_hz"),
    (ex("walk", "--config", ""), "config"),
    # the file's bad seed is set over by --seed; the flag's duration is refused
    (
        ex("walk", "--seed", "2", "--duration-s", "0", "--config", "@f:config_seed_negative.toml"),
        "duration_s",
    ),
    # ---- outputs of the experiments
    (ex("walk", "--out", "/proc/quadarm-run"), "/proc/quadarm-run"),
    (ex("static-arm", "--out", EXISTING_FILE), "conftest.py"),
    (ex("payload", "--out", EXISTING_FILE + "/run"), "conftest.py"),
    (ex("walk", "--out", "@full"), "not empty"),
    (ex("hand-hold", "--out", "@full", "--no-overwrite"), "not empty"),
    (ex("walk", "--out", "/dev/null"), "/dev/null"),
    (ex("walk", "--video", "--out", "/proc/quadarm-video"), "/proc/quadarm-video"),
    # ---- sweep
    (["sweep", "nope", "--param", "seed=1,2"], "nope"),
    (["sweep", "table2", "--param", "seed=1,2"], "table2"),
    (["sweep", "walk", "--param", "=1,2"], "=1,2"),
    (["sweep", "walk", "--param", "seed="], "seed="),
    (["sweep", "walk", "--param", "seed=1,,2"], "seed=1,,2"),
    (["sweep", "walk", "--param", "seed=[1"], "seed=[1"),
    (["sweep", "walk", "--param", "seed=1]"], "seed"),
    (["sweep", "walk", "--param", "seed=1", "--param", "seed=2"], "seed"),
    (["sweep", "walk", "--param", "Seed=1,2"], "Seed"),
    (["sweep", "walk", "--param", "seed=a,b"], "seed"),
    (["sweep", "walk", "--param", "seed=0,-1"], "seed"),
    (["sweep", "walk", "--param", "duration_s=nan,10"], "duration_s"),
    (["sweep", "walk", "--param", "robot=hyq-hyarm,nope"], "nope"),
    (["sweep", "walk", "--param", "ロボット=1"], "ロボット"),
    (["sweep", "walk", "--param", "out=x,y"], "out"),
    (sweep("--workers", "-1"), "--workers"),
    (sweep("--workers", "100000"), "--workers"),
    (sweep("--scheduler", ""), "--scheduler"),
    (sweep("--scheduler", "tcp://"), "--scheduler"),
    (sweep("--scheduler", "tcp://127.0.0.1"), "--scheduler"),
    (sweep("--scheduler", "127.0.0.1:99999"), "--scheduler"),
    (sweep("--scheduler", "tcp://127.0.0.1:0"), "--scheduler"),
    (sweep("--scheduler", "http://127.0.0.1:8787"), "--scheduler"),
    (sweep("--scheduler", "tcp://127.0.0.1:@closed"), "--scheduler"),
    (sweep("--scheduler", "tcp://no-such-host.invalid:8786"), "--scheduler"),
    (sweep("--plot", "seed"), "--plot"),
    (sweep("--plot", ":seed"), "--plot"),
    (sweep("--plot", ":"), "--plot"),
    (["sweep", "walk", "--param", "robot=b1-z1", "--param", "mount=elbow-up"], "mount"),
    (sweep("--plot", "speed:duration_s"), "--plot"),
    (sweep("--config", "@f:config_invalid.toml"), "config_invalid.toml"),
    (sweep("--out", "@full"), "not empty"),
    (sweep("--out", "/proc/quadarm-sweep"), "/proc"),
    (["sweep", "walk", "static-arm"], "static-arm"),
    # ---- reproduce
    (["reproduce", "--workers", "0"], "workers"),
    (["reproduce", "--workers", "65"], "workers"),
    (["reproduce", "--seeds", "0"], "seeds"),
    (["reproduce", "--seeds", "101"], "seeds"),
    (["reproduce", "--seeds", "-1", "--out", "@out"], "seeds"),
    (["reproduce", "--world", "moon"], "--world"),
    (["reproduce", "--robot", "nope"], "nope"),
    (["reproduce", "--robots", "hyq-hyarm,nope"], "nope"),
    (["reproduce", "--robots", ","], "robot"),
    (["reproduce", "--robots", "all,nope"], "all"),
    (["reproduce", "--out", "@full"], "not empty"),
    (["reproduce", "--out", "/proc/quadarm-report"], "/proc"),
    (["reproduce", "--quick", "--workers", "x"], "--workers"),
    # ---- workspace
    (["workspace", "--samples", "-1000"], "samples"),
    (["workspace", "--samples", str(2**24 + 1)], "samples"),
    (["workspace", "--voxel", "inf"], "voxel"),
    (["workspace", "--voxel", "0.5"], "voxel"),
    (["workspace", "--mount", ""], "mount"),
    (["workspace", "--mount", "ロボット"], "ロボット"),
    (["workspace", "--mount", "@f:mount_invalid.json"], "mount_invalid.json"),
    (["workspace", "--robot", "go2"], "go2"),
    (["workspace", "--robot", "go2+nope"], "nope"),
    (["workspace", "--robot", "@f:robot_empty.toml"], "robot_empty.toml"),
    (["workspace", "--samples", "2000", "--out", "@full"], "not empty"),
    # ---- analyze
    (["analyze", "tde-stability", "--samples", "0"], "samples"),
    (["analyze", "tde-stability", "--samples", "-5"], "samples"),
    (["analyze", "tde-stability", "--samples", "100000000"], "samples"),
    (["analyze", "tde-stability", "--poses", "all"], "--poses"),
    (["analyze", "tde-stability", "--robot", "nope"], "nope"),
    (["analyze", "tde-stability", "--robot", "go2"], "go2"),
    (["analyze", "tde-stability", "--mount", "nope"], "nope"),
    (["analyze", "tde-stability", "--mount", "@f:mount_folder.json"], "mount_folder.json"),
    (["analyze", "tde-stability", "--robot", "@f:robot_extra_key.toml"], "colour"),
    (["analyze", "tde-stability", "--seed", "-1"], "seed"),
    (["analyze", "table2-sensitivity", "--amplitude-rad", "0"], "amplitude_rad"),
    (["analyze", "table2-sensitivity", "--amplitude-rad", "nan"], "amplitude_rad"),
    (["analyze", "table2-sensitivity", "--freq-hz", "inf"], "freq_hz"),
    (["analyze", "table2-sensitivity", "--centres", "1"], "centres"),
    (["analyze", "table2-sensitivity", "--closed-loop", "-1"], "closed_loop"),
    (["analyze", "table2-sensitivity", "--duration-s", "1"], "duration_s"),
    (["analyze", "table2-sensitivity", "--joint-samples", "1"], "joint_samples"),
    (["analyze", "table2-sensitivity", "--pose-samples", "-1"], "pose_samples"),
    (["analyze", "table2-sensitivity", "--world", "moon"], "--world"),
    (["analyze", "table2-sensitivity", "--robot", "nope", "--out", "@out"], "nope"),
    (["analyze", "table2-sensitivity", "--out", "@full"], "not empty"),
    (["analyze", "table2-sensitivity", "--centres", "many"], "--centres"),
    (["analyze", "tde-stability", "extra"], "extra"),
    # ---- model and robots
    (["model", "--robot", ""], "robot"),
    (["model", "--robot", "@f:robot_binary.toml"], "robot_binary.toml"),
    (["model", "--mount", "@f:mount_nan.json"], "xyz[0]"),
    (["model", "--payload-kg", "nan"], "payload"),
    (["model", "--payload-kg", "inf"], "payload"),
    (["model", "--payload-kg", "1e400"], "payload"),
    (["model", "--robot", "b1-z1", "--mount", "elbow-up"], "mount"),
    (["model", "--export-urdf", "@tmp"], "folder"),
    (["model", "--export-mjcf", ""], "folder"),
    (["model", "--export-urdf", "/proc/version"], "/proc/version"),
    (["robots", "extra"], "extra"),
    (["robots", "--json=maybe"], "maybe"),
    (["robots", "--all", "--json", "--json=2"], "Unrecognized options: 2"),
    # ---- view
    (["view", "--port", "-1"], "--port"),
    (["view", "--port", "65536"], "--port"),
    (["view", "--port", "1e4"], "--port"),
    (["view", "--host", ""], "--host"),
    (["view", "--host", "   "], "--host"),
    (["view", "--host", "no-such-host.invalid"], "no-such-host.invalid"),
    (["view", "--speed", "0"], "speed"),
    (["view", "--speed", "nan"], "speed"),
    (["view", "--speed", "-inf"], "speed"),
    (["view", "--duration", "0"], "duration"),
    (["view", "--duration", "nan"], "duration"),
    (["view", "--experiment", "nope"], "nope"),
    (["view", "--robot", "nope"], "nope"),
    (["view", "--mount", "nope"], "nope"),
    (["view", "--backend", "opengl"], "--backend"),
    (["view", "--replay", "@tmp/missing.h5"], "missing.h5"),
    (["view", "--replay", "@tmp"], "--replay"),
    (["view", "--replay", "/dev/null"], "/dev/null"),
    (["view", "--experiment", ""], "experiment"),
    (["view", "--replay", "@f:log_garbage.h5"], "log_garbage.h5"),
    (["view", "--replay", "@f:log_empty.h5"], "log_empty.h5"),
    (["view", "--no-wait", "--out", "@full"], "not empty"),
    # ---- bench
    (["bench", "--ticks", "0"], "ticks"),
    (["bench", "--ticks", "-1"], "ticks"),
    (["bench", "--ticks", "9"], "ticks"),
    (["bench", "--ticks", "1000001"], "ticks"),
    (["bench", "--ticks", "2k"], "--ticks"),
    (["bench", "--world", "moon"], "moon"),
    (["bench", "--world", ""], "world"),
    (["bench", "--robot", "nope"], "nope"),
    (["bench", "--robot", "@f:robot_folder.toml"], "robot_folder.toml"),
    (["bench", "--oracle", "maybe"], "maybe"),
    # ---- stress
    (["stress", "--workers", "0"], "workers"),
    (["stress", "--workers", "65"], "workers"),
    (["stress", "--only", "nope"], "nope"),
    (["stress", "--only", "push_standing_max_N,nope"], "nope"),
    (["stress", "--out", "@full"], "not empty"),
    (["stress", "--out", "/proc/quadarm-stress"], "/proc"),
    (["stress", "--quick=2"], "Unrecognized options: 2"),
    # ---- the command itself
    (["Experiment", "walk"], "Experiment"),
    (["experiment", "Walk"], "Walk"),
    (["experiment", "walk", "--seeds", "1"], "--seeds"),
    (["experiment", "ロボット"], "ロボット"),
    (["analyze", "tde"], "tde"),
    ([""], "valid: reproduce"),
    (["--version"], "--version"),
]


# ------------------------------------------------------------------------- running a case
class Accepted(BaseException):
    """An input got past validation: the stubbed work would have started."""


#: What each command does once its input is accepted.
WORK = (
    "quadarm.experiments.loop.run_closed_loop",
    "quadarm.sweep.dask_runner._client.__enter__",
    "quadarm.reproduce.reproduce",
    "quadarm.analysis.workspace.run_workspace",
    "quadarm.analysis.tde_stability.m22_samples",
    "quadarm.analysis.table2_sensitivity.analyze",
    "quadarm.analysis.table2_sensitivity.calibrate_centre",
    "quadarm.bench.run_scenario",
    "quadarm.stress.campaign.run_campaign",
    "quadarm.viz.viewer.run.open_viewer",
)


def _stub(target: str):  # type: ignore[no-untyped-def]
    def accepted(*args: object, **kwargs: object) -> None:
        raise Accepted(f"accepted, would run: {target}")

    return accepted


#: The experiments' command classes, built once (the classes each call would build again;
#: building them is most of an in-process refusal's time).
_experiment_commands = functools.cache(experiment.experiment_commands)


def _closed_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])  # closed once the socket is


def _resolve(arg: str, tmp: Path) -> str:
    if arg.startswith("@f:"):
        name = arg[3:]
        path = tmp / name
        content = FILES[name]
        if content is None:
            path.mkdir()
        else:
            path.write_bytes(content)
        return str(path)
    arg = arg.replace("@closed", str(_closed_port()))
    for token, value in (("@out", tmp / "out"), ("@full", tmp / "full"), ("@tmp", tmp)):
        arg = arg.replace(token, str(value))
    return arg


def _tree(folder: Path) -> dict[str, bytes]:
    return {str(p.relative_to(folder)): p.read_bytes() for p in folder.rglob("*") if p.is_file()}


def _ids() -> Iterator[str]:
    seen: dict[str, int] = {}
    for argv, _ in CASES:
        text = " ".join(a if len(a) < 40 else a[:20] + "…" for a in argv) or "(empty)"
        seen[text] = seen.get(text, 0) + 1
        yield text if seen[text] == 1 else f"{text} #{seen[text]}"


@pytest.mark.parametrize(("argv", "names"), CASES, ids=list(_ids()))
def test_hostile_input_refused_in_one_line(
    argv: list[str],
    names: str,
    tmp_path: Path,
    monkeypatch: pytest.MonkeyPatch,
    capsys: pytest.CaptureFixture[str],
) -> None:
    work = tmp_path / "cwd"
    work.mkdir()
    monkeypatch.chdir(work)  # a default runs/ folder would be made here
    full = tmp_path / "full"
    full.mkdir()
    (full / "keep.txt").write_text("an earlier run\n")
    for target in WORK:
        monkeypatch.setattr(target, _stub(target))
    monkeypatch.setattr(experiment, "experiment_commands", _experiment_commands)
    args = [_resolve(a, tmp_path) for a in argv]
    if argv[:1] == ["experiment"] and len(argv) > 2 and "--out" not in argv:
        args += ["--out", str(tmp_path / "out")]
    line = assert_one_line_refusal(main(args), capsys.readouterr().err)
    assert names in line, (names, line)
    assert "-----" not in line and "───" not in line, "the parser's box, not a line"
    assert not (tmp_path / "out").exists(), "a refused run made its --out folder"
    assert list(work.iterdir()) == [], "a refused run wrote into the working folder"
    assert _tree(full) == {"keep.txt": b"an earlier run\n"}, "a refused run changed --out"


def test_the_campaign_is_large_and_new() -> None:
    from test_refusals import BAD

    assert len(CASES) >= 150
    argvs = [tuple(argv) for argv, _ in CASES]
    assert len(set(argvs)) == len(argvs), "a case is listed twice"
    assert not set(argvs) & {tuple(b) for b in BAD}, "a case of test_refusals.py"
    commands = {argv[0] if argv[0] != "experiment" else argv[1] for argv, _ in CASES if argv}
    expected = {"experiment", "sweep", "reproduce", "workspace", "analyze", "model", "robots"}
    assert {"view", "bench", "stress", "table2"} | (expected - {"experiment"}) <= commands


def test_a_real_process_gets_one_line_in_an_ascii_terminal(tmp_path: Path) -> None:
    """A parser error reaches a real process as one line where stdout's encoding is ASCII
    too (the parser's box is drawn with ``-`` then)."""
    env = {**os.environ, "PYTHONIOENCODING": "ascii"}
    res = subprocess.run(
        [sys.executable, "-m", "quadarm.cli", "experiment", "walk", "--seed", "nan"],
        capture_output=True, text=True, check=False, env=env, cwd=tmp_path,
    )  # fmt: skip
    lines = res.stderr.strip().splitlines()
    assert res.returncode == 2 and len(lines) == 1 and "Traceback" not in res.stderr
    assert lines[0].startswith("quadarm: error: --seed: invalid literal"), lines[0]
    assert "valid: --seed INT" in lines[0] and "helptext" not in lines[0]


def test_ascii_box_reduced_to_flag_and_valid_form() -> None:
    box = (
        " Value error                                        \n"
        " -------------------------------------------------- \n"
        "  Error parsing --seed: invalid literal for int() with base 10: 'x'  \n"
        "  --------------------------------------------------\n"
        "  Argument helptext:                                \n"
        "      --seed INT                                    \n"
        "      sensor-noise seed. (default: 0)               \n"
        "  --------------------------------------------------\n"
        "  For full helptext, see quadarm experiment --help  \n"
    )
    line = one_line(box)
    assert (
        line
        == "--seed: invalid literal for int() with base 10: 'x'; valid: --seed INT (see --help)"
    )


def test_unknown_command_lists_the_commands() -> None:
    box = (
        " Unrecognized options                         \n"
        " -------------------------------------------- \n"
        "  Unrecognized options: nope                  \n"
        "  --------------------------------------------\n"
        "  Available subcommands: reproduce, experiment,\n"
        "  model, robots                               \n"
        "  --------------------------------------------\n"
        "  For full helptext, run quadarm --help       \n"
    )
    assert one_line(box) == (
        "Unrecognized options: nope; valid: reproduce, experiment, model, robots (see --help)"
    )
