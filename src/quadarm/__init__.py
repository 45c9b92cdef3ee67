"""quadarm: simulation and control of legged mobile manipulators (HyQ with the HyArm).

The public API, for scripts that write the 1 kHz loop themselves::

    from quadarm import (Plant, PlatformController, RobotModel, WholeBodyController,
                         build_description, make_arm_controller)

    desc = build_description("elbow-up")       # one description …
    plant, robot = Plant(desc), RobotModel(desc)  # … the MuJoCo plant, the Pinocchio model
    controller = WholeBodyController(robot, PlatformController(robot), make_arm_controller("tde"))

or that run the paper's experiments by name (:func:`run_experiment`) and read their logs
(:func:`read_log`). Every name in :data:`__all__` is imported on first use (PEP 562), so
``import quadarm`` loads neither NumPy, Pinocchio nor MuJoCo; deeper modules
(``quadarm.control.grf``, ``quadarm.viz.render`` …) stay importable as before.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any


def _check_kernel_cache() -> None:
    """Numba's cache files of kernels whose sources, or whose imports' sources, changed are
    removed before any is loaded (quadarm/kernel_cache.py; ≈ 2.5 ms when nothing changed)."""
    from quadarm.kernel_cache import check

    check()


_check_kernel_cache()

#: The version when quadarm runs from a source tree that is not installed (keep it equal to
#: pyproject.toml's ``[project] version``; installed, the package metadata is read instead).
_SOURCE_VERSION = "0.1.0"

#: Public name → the module that defines it.
_EXPORTS: dict[str, str] = {
    "QuadarmError": "quadarm.errors",
    "RobotDescription": "quadarm.robots.description",
    "build_description": "quadarm.robots.description",
    "load_robot": "quadarm.robots.registry",
    "robot_names": "quadarm.robots.registry",
    "tuning": "quadarm.control.tuning",
    "Plant": "quadarm.sim.plant",
    "PlantConfig": "quadarm.sim.config",
    "RobotModel": "quadarm.model.robot_model",
    "WholeBodyController": "quadarm.control.wholebody",
    "PlatformController": "quadarm.control.platform",
    "PlatformConfig": "quadarm.control.platform",
    "make_arm_controller": "quadarm.control.arm",
    "TdeConfig": "quadarm.control.tde",
    "OnlinePayloadEstimator": "quadarm.estimation.online_payload",
    "StandingReference": "quadarm.experiments.common",
    "home_arm": "quadarm.experiments.common",
    "ArmTrajectory": "quadarm.planning.arm_trajectories",
    "JointSine": "quadarm.planning.arm_trajectories",
    "run_closed_loop": "quadarm.experiments.loop",
    "run_experiment": "quadarm.experiments.registry",
    "read_log": "quadarm.io.recorder",
}

#: The value objects between plant, estimators and controllers: from ``quadarm.interfaces``
#: where it defines them, else from the modules that held them before it.
_INTERFACES: dict[str, str] = {
    "Measurement": "quadarm.sim.measurement",
    "GroundTruth": "quadarm.sim.measurement",
    "Reference": "quadarm.control.types",
    "ControlOutput": "quadarm.control.types",
}

__all__ = [
    "ArmTrajectory",
    "ControlOutput",
    "GroundTruth",
    "JointSine",
    "Measurement",
    "OnlinePayloadEstimator",
    "Plant",
    "PlantConfig",
    "PlatformConfig",
    "PlatformController",
    "QuadarmError",
    "Reference",
    "RobotDescription",
    "RobotModel",
    "StandingReference",
    "TdeConfig",
    "WholeBodyController",
    "__version__",
    "build_description",
    "home_arm",
    "load_robot",
    "make_arm_controller",
    "read_log",
    "robot_names",
    "run_closed_loop",
    "run_experiment",
    "tuning",
]


def _interface(name: str) -> Any:
    try:
        interfaces = importlib.import_module("quadarm.interfaces")
    except ModuleNotFoundError as exc:
        if exc.name != "quadarm.interfaces":
            raise  # the module exists but an import inside it failed: say so
    else:
        if hasattr(interfaces, name):
            return getattr(interfaces, name)
    return getattr(importlib.import_module(_INTERFACES[name]), name)


def _version() -> str:
    from importlib import metadata  # ≈ 25 ms: only when asked

    try:
        return metadata.version("quadarm")
    except metadata.PackageNotFoundError:  # a source tree on sys.path, not installed
        return _SOURCE_VERSION


def __getattr__(name: str) -> Any:
    """Import a public name on first use (PEP 562) and keep it in the module."""
    if name == "__version__":
        value: Any = _version()
    elif name in _INTERFACES:
        value = _interface(name)
    elif name in _EXPORTS:
        value = getattr(importlib.import_module(_EXPORTS[name]), name)
    else:
        raise AttributeError(f"module 'quadarm' has no attribute {name!r}")
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *__all__})


if TYPE_CHECKING:  # what static checkers see; at run time __getattr__ imports these
    __version__: str
    from quadarm.control.arm import make_arm_controller
    from quadarm.control.platform import PlatformConfig, PlatformController
    from quadarm.control.tde import TdeConfig
    from quadarm.control.tuning import tuning
    from quadarm.control.wholebody import WholeBodyController
    from quadarm.errors import QuadarmError
    from quadarm.estimation.online_payload import OnlinePayloadEstimator
    from quadarm.experiments.common import StandingReference, home_arm
    from quadarm.experiments.loop import run_closed_loop
    from quadarm.experiments.registry import run_experiment
    from quadarm.interfaces import ControlOutput, GroundTruth, Measurement, Reference
    from quadarm.io.recorder import read_log
    from quadarm.model.robot_model import RobotModel
    from quadarm.planning.arm_trajectories import ArmTrajectory, JointSine
    from quadarm.robots.description import RobotDescription, build_description
    from quadarm.robots.registry import load_robot, robot_names
    from quadarm.sim.config import PlantConfig
    from quadarm.sim.plant import Plant
