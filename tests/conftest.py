"""Shared, cached builders: descriptions and models are immutable, so tests can share them."""

from __future__ import annotations

import functools
import os

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np

from quadarm.model.robot_model import RobotModel
from quadarm.robots.description import RobotDescription, build_description
from quadarm.robots.registry import registry_robots

#: Every robot the registry-wide tests run on: the built-ins and the listed compositions, so
#: a robot is tested by being registered.
ROBOTS = registry_robots()
#: … those with an arm.
ARM_ROBOTS = [r for r in ROBOTS if build_description(None, robot=r).n_arm > 0]


@functools.cache
def desc(mount: str | None = "elbow-up", robot: str = "hyq-hyarm") -> RobotDescription:
    return build_description(None if robot != "hyq-hyarm" else mount, robot=robot)


def fresh_model(
    mount: str | None = "elbow-up", free_flyer: bool = True, robot: str = "hyq-hyarm"
) -> RobotModel:
    return RobotModel(desc(mount, robot), free_flyer=free_flyer)


def random_joints(robot: RobotModel, rng: np.random.Generator, margin: float = 0.02) -> np.ndarray:
    """Uniform joint angles within the limits (a small margin inside)."""
    return rng.uniform(robot.lower + margin, robot.upper - margin)


def random_quat_xyzw(rng: np.random.Generator) -> np.ndarray:
    q = rng.normal(size=4)
    return q / np.linalg.norm(q)


def assert_one_line_refusal(code: int, err: str) -> str:
    """A refusal as the CLI promises it: exit 2 and one stderr line starting
    ``quadarm: error:``, no traceback. Returns that line."""
    lines = err.strip().splitlines()
    assert code == 2, (code, err)
    assert len(lines) == 1, err
    assert lines[0].startswith("quadarm: error: "), err
    assert "Traceback" not in err
    return lines[0]
