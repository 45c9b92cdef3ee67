"""Mount and robot files: strict types, the arm base on the trunk (outside its collision box,
within 0.25 m of it), a missing file called missing; each refusal one line on the CLI."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from conftest import assert_one_line_refusal
from quadarm.cli import main
from quadarm.errors import ConfigError
from quadarm.robots.mounts import MAX_MOUNT_DISTANCE_M, MOUNTS, Mount, check_placement, load_mount
from quadarm.robots.parts import BASES
from quadarm.robots.registry import load_robot

HYQ_BOX = BASES["hyq"].trunk_box  # (0.93, 0.36, 0.20) m, full extents


def _box_distance(xyz: tuple[float, float, float], box: tuple[float, float, float]) -> float:
    """Independently: the distance from a point to a centred box by sampling the box's
    surface finely (negative inside: minus the distance to the nearest face)."""
    half = np.array(box) / 2
    p = np.array(xyz)
    if np.all(np.abs(p) < half):
        return -float(np.min(half - np.abs(p)))
    g = np.linspace(-1.0, 1.0, 201)
    a, b = np.meshgrid(g, g)
    best = np.inf
    for axis in range(3):
        for sign in (-1.0, 1.0):
            pts = np.zeros((a.size, 3))
            others = [i for i in range(3) if i != axis]
            pts[:, others[0]] = a.ravel() * half[others[0]]
            pts[:, others[1]] = b.ravel() * half[others[1]]
            pts[:, axis] = sign * half[axis]
            best = min(best, float(np.min(np.linalg.norm(pts - p, axis=1))))
    return best


@pytest.mark.parametrize(
    "xyz",
    [(0.55, 0.0, 0.0), (0.465, 0.0, 0.1), (0.0, 0.0, 0.1), (0.7, 0.1, 0.0), (0.6, 0.3, 0.2)],
)
def test_placements_on_or_near_the_trunk_pass(xyz: tuple[float, float, float]) -> None:
    assert 0.0 <= _box_distance(xyz, HYQ_BOX) <= MAX_MOUNT_DISTANCE_M + 1e-2
    check_placement(Mount("m", xyz, (0.0, 0.0, 0.0)), HYQ_BOX, "hyq-hyarm")


@pytest.mark.parametrize(
    ("xyz", "text"),
    [
        ((0.0, 0.0, 0.0), "inside"),
        ((0.4, 0.1, 0.05), "inside"),
        ((0.55, 0.0, -2.0), "valid: within 0.25 m"),
        ((0.75, 0.0, 0.0), "valid: within 0.25 m"),
        ((0.5, 0.0, 0.35), "valid: within 0.25 m"),
    ],
)
def test_placements_inside_or_far_are_refused(xyz: tuple[float, float, float], text: str) -> None:
    d = _box_distance(xyz, HYQ_BOX)
    assert d < 0 or d > MAX_MOUNT_DISTANCE_M  # the reference agrees that it is bad
    with pytest.raises(ConfigError, match=text) as exc:
        check_placement(Mount("m", xyz, (0.0, 0.0, 0.0)), HYQ_BOX, "hyq-hyarm")
    assert "\n" not in str(exc.value)


def test_every_shipped_mount_is_placed_validly() -> None:
    for mount in MOUNTS.values():
        check_placement(mount, HYQ_BOX, "hyq-hyarm")
    for base in BASES.values():  # the compositions' front-top: flush on the top face
        check_placement(Mount("front-top", base.mount_xyz, (0, 0, 0)), base.trunk_box, base.name)


BAD_MOUNT_FILES = {
    "boolean coordinate": ("xyz = [true, 0.0, 0.0]\nrpy = [0.0, 0.0, 0.0]\n", "is a boolean"),
    "string coordinate": ('xyz = ["0.6", 0.0, 0.0]\nrpy = [0.0, 0.0, 0.0]\n', "finite number"),
    "two numbers": ("xyz = [0.6, 0.0]\nrpy = [0.0, 0.0, 0.0]\n", "must be 3 numbers"),
    "no rpy": ("xyz = [0.6, 0.0, 0.0]\n", "rpy is missing"),
    "unknown key": ("xyz = [0.6, 0, 0]\nrpy = [0, 0, 0]\ncolour = 1\n", "unknown key 'colour'"),
    "name not a string": ("name = 3\nxyz = [0.6, 0, 0]\nrpy = [0, 0, 0]\n", "name=3"),
    "at the trunk centre": ("xyz = [0.0, 0.0, 0.0]\nrpy = [0, 0, 0]\n", "inside"),
    "2 m below": ("xyz = [0.55, 0.0, -2.0]\nrpy = [0, 0, 0]\n", "within 0.25 m"),
    "not toml": ("xyz = = 1\n", "does not parse"),
}


@pytest.mark.parametrize("case", list(BAD_MOUNT_FILES), ids=list(BAD_MOUNT_FILES))
@pytest.mark.parametrize("robot", ["hyq-hyarm", "go1+kinova"])
def test_bad_mount_files_are_one_line(
    case: str, robot: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    text, expected = BAD_MOUNT_FILES[case]
    path = tmp_path / "mount.toml"
    path.write_text(text)
    code = main(["model", "--robot", robot, "--mount", str(path)])
    err = assert_one_line_refusal(code, capsys.readouterr().err)
    assert expected in err, err


@pytest.mark.parametrize("robot", ["hyq-hyarm", "go1+kinova"])
@pytest.mark.parametrize("name", ["nope.toml", "nope.json"])
def test_a_missing_mount_file_is_called_missing(
    robot: str, name: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["model", "--robot", robot, "--mount", str(tmp_path / name)]) == 2
    err = capsys.readouterr().err.strip()
    assert "is missing" in err and "unknown mount" not in err, err


def test_a_valid_mount_file_loads(tmp_path: Path) -> None:
    path = tmp_path / "ahead.json"
    path.write_text('{"xyz": [0.6, 0, 0.05], "rpy": [-3.14159, 0, -1.5708], "name": "ahead"}')
    assert load_mount(path) == Mount("ahead", (0.6, 0.0, 0.05), (-3.14159, 0.0, -1.5708),
                                     "user mount from ahead.json")  # fmt: skip
    assert load_robot("hyq-hyarm", str(path)).mount.xyz == (0.6, 0.0, 0.05)


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ('base = "go1"\narm = "kinova"\n[mount]\nxyz = [0.0, 0.0, 0.0]\n', "inside"),
        ('base = "go1"\narm = "kinova"\n[mount]\nxyz = [0.12, 0.0, 1.5]\n', "within 0.25 m"),
        ('base = "go1"\narm = "kinova"\n[mount]\nxyz = [0.12, false, 0.057]\n', "number"),
        ('base = "go1"\narm = "kinova"\nname = 7\n', "name=7"),
    ],
)
def test_robot_file_mounts_are_checked(tmp_path: Path, text: str, expected: str) -> None:
    path = tmp_path / "robot.toml"
    path.write_text(text)
    with pytest.raises(ConfigError, match=expected) as exc:
        load_robot(str(path))
    assert "\n" not in str(exc.value)
