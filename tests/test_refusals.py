"""Every refusal is one line on stderr and exit code 2: the argument parser's errors, bad
values, outputs that cannot be written; and nothing is written before a value is refused."""

from __future__ import annotations

from pathlib import Path

import pytest

from conftest import assert_one_line_refusal
from quadarm.cli import main, one_line

FILE = "tests/conftest.py"  # an existing file: a path under it cannot be a folder

BAD: list[list[str]] = [
    # the argument parser: unknown commands and flags, wrong types, missing values
    ["nope"],
    ["--nope"],
    ["experiment"],
    ["experiment", "nope"],
    ["experiment", "walk", "--bogus", "1"],
    ["experiment", "walk", "--seed", "abc"],
    ["experiment", "walk", "--seed"],
    ["experiment", "walk", "--seed", "1.5"],
    ["experiment", "walk", "--duration-s", "fast"],
    ["experiment", "walk", "--controller", "xyz"],
    ["experiment", "static-arm", "--freq-hz", "x"],
    ["experiment", "static-arm", "--optimization", "maybe"],
    ["experiment", "payload", "--mass-kg", "heavy"],
    ["experiment", "table2", "--freqs-hz", "a", "b"],
    ["experiment", "arm-tracking", "--duration-s"],
    ["workspace", "--nope"],
    ["workspace", "--samples", "many"],
    ["workspace", "--voxel", "big"],
    ["workspace", "--seed", "-x"],
    ["analyze"],
    ["analyze", "nope"],
    ["analyze", "tde-stability", "--samples", "x"],
    ["model", "--payload-kg", "x"],
    ["model", "--json", "yes"],
    ["robots", "--nope"],
    ["sweep"],
    ["sweep", "walk", "--workers", "two"],
    ["view", "--port", "http"],
    ["reproduce", "--quick", "maybe"],
    # values out of range or unknown names
    ["experiment", "walk", "--seed", "-1"],
    ["experiment", "walk", "--duration-s", "0"],
    ["experiment", "walk", "--duration-s", "nan"],
    ["experiment", "walk", "--duration-s", "-inf"],
    ["experiment", "walk", "--robot", "nope"],
    ["experiment", "walk", "--mount", "nope"],
    ["experiment", "static-arm", "--freq-hz", "-1"],
    ["experiment", "payload", "--mass-kg", "-3"],
    ["workspace", "--samples", "5"],
    ["workspace", "--voxel", "0"],
    ["workspace", "--voxel", "nan"],
    ["workspace", "--mount", "nope"],
    ["workspace", "--robot", "nope"],
    ["workspace", "--seed", "-1"],
    ["model", "--robot", "nope"],
    ["model", "--payload-kg", "-1"],
    ["sweep", "walk", "--param", "seed"],
    ["sweep", "walk", "--param", "nope=1"],
    ["sweep", "walk", "--param", "seed=1,1"],
    ["sweep", "walk", "--workers", "0"],
    ["view", "nope-experiment"],
    # faults and config files
    ["experiment", "walk", "--push", "soon"],
    ["experiment", "walk", "--push", "1:0,1e9,0:0.1"],
    ["experiment", "walk", "--push-body", "nose"],
    ["experiment", "walk", "--push-random-count", "-2"],
    ["experiment", "walk", "--foot-friction-lf", "0"],
    ["experiment", "walk", "--foot-friction-rh", "maybe"],
    ["experiment", "walk", "--sensor-noise-scale", "-1"],
    ["experiment", "walk", "--sensor-delay-s", "1"],
    ["experiment", "walk", "--actuator-delay-s", "nan"],
    ["experiment", "walk", "--sensor-dropout-prob", "2"],
    ["experiment", "walk", "--sensor-dropout-windows", "3-4"],
    ["experiment", "walk", "--sensor-dropout-sensors", "lidar"],
    ["experiment", "walk", "--joint-failure", "knee"],
    ["experiment", "walk", "--payload-drop-time-s", "-1"],
    ["experiment", "walk", "--config", "/nonexistent/config.toml"],
    ["experiment", "walk", "--config", FILE],
    ["sweep", "walk", "--param", "push=[1:0,1,0:0.1"],
    ["sweep", "walk", "--param", "sensor_delay_s=0,5"],
    ["model", "--mount", "/nonexistent/mount.toml"],
    # outputs that cannot be written
    ["workspace", "--samples", "1000", "--out", "/proc/quadarm"],
    ["workspace", "--samples", "1000", "--out", f"{FILE}/sub"],
    ["workspace", "--samples", "1000", "--out", FILE],
    ["model", "--export-urdf", "/proc/quadarm/x.urdf"],
    ["model", "--export-mjcf", "/nonexistent-folder/x.xml"],
]


@pytest.mark.parametrize("argv", BAD, ids=[" ".join(a) for a in BAD])
def test_bad_input_is_one_line_exit_2(argv: list[str], capsys: pytest.CaptureFixture[str]) -> None:
    assert_one_line_refusal(main(argv), capsys.readouterr().err)


def test_enough_bad_inputs() -> None:
    assert len(BAD) >= 40


def test_parser_box_reduced_to_flag_and_valid_form() -> None:
    box = (
        "╭─ Value error ──────────────╮\n"
        "│ Error parsing --seed: invalid literal for int() with base 10: 'abc' │\n"
        "│ ─────────────────────────── │\n"
        "│ Argument helptext:          │\n"
        "│     --seed INT              │\n"
        "│     sensor-noise seed.      │\n"
        "╰────────────────────────────╯\n"
    )
    line = one_line(box)
    assert "\n" not in line
    assert line.startswith("--seed: invalid literal") and "'abc'" in line
    assert "valid: --seed INT" in line


def test_rejected_seed_writes_nothing(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "run"
    assert main(["experiment", "walk", "--seed", "-1", "--out", str(out)]) == 2
    assert "seed" in capsys.readouterr().err
    assert not out.exists()


@pytest.mark.parametrize("flag", [["--samples", "5"], ["--voxel", "1"], ["--mount", "nope"]])
def test_rejected_workspace_value_makes_no_folder(
    flag: list[str], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "ws"
    assert main(["workspace", *flag, "--out", str(out)]) == 2
    assert not out.exists()
