"""The soft contacts' creep of feet loaded tangentially inside their friction cone, and the
plant's two remedies: MuJoCo's noslip solver (``PlantConfig.noslip_iterations``, off by
default) and the contacts' friction impedance (``PlantConfig.impratio``, 100 by default): each
set on the model, refused outside its range, and each stops the creep that MuJoCo's defaults
(no noslip, impratio 1) show."""

from __future__ import annotations

import numpy as np
import pytest

from quadarm.control.arm import make_arm_controller
from quadarm.control.platform import PlatformController
from quadarm.control.tuning import tuning
from quadarm.control.wholebody import WholeBodyController
from quadarm.errors import ConfigError
from quadarm.experiments.common import StandingReference, home_arm
from quadarm.model.robot_model import RobotModel
from quadarm.planning.arm_trajectories import ArmTrajectory
from quadarm.robots.registry import load_robot
from quadarm.sim.config import PlantConfig, Push
from quadarm.sim.plant import Plant


def test_noslip_iterations_reach_the_model_and_bad_values_are_refused() -> None:
    desc = load_robot("hyq-hyarm")
    assert Plant(desc, PlantConfig(noslip_iterations=10)).model.opt.noslip_iterations == 10
    assert Plant(desc).model.opt.noslip_iterations == 0
    for bad in (-1, 101, 2.5, True):
        with pytest.raises(ConfigError, match="noslip_iterations"):
            PlantConfig(noslip_iterations=bad)  # type: ignore[arg-type]


def _creep(noslip: int, impratio: float = 1.0) -> float:
    """Standing HyQ pushed sideways by 150 N from 0.5 s (the QP's tangential forces ≈ 0.15 of
    the normal ones, well inside μ = 1): the largest horizontal drift of a foot [m] over the
    push's last 2 s (the trunk's sideways step and the feet's settling done)."""
    desc = load_robot("hyq-hyarm")
    tu = tuning(desc)
    push = Push(t_start=0.5, duration=3.0, force_W=(0.0, 150.0, 0.0))
    config = PlantConfig(pushes=(push,), noslip_iterations=noslip, impratio=impratio, meshes=False)
    plant = Plant(desc, config)
    robot = RobotModel(desc)
    ctrl = WholeBodyController(
        robot, PlatformController(robot, tu.platform), make_arm_controller("tde", tu.tde), None
    )
    ref = StandingReference(robot, plant.measure(), ArmTrajectory(home_arm(robot)))
    ctrl.reset(plant.measure())
    feet0 = None
    for k in range(round(3.5 / plant.dt)):
        meas = plant.measure()
        plant.apply(ctrl.compute(meas, ref(plant.time, meas)).tau)
        plant.step()
        if k == round(1.5 / plant.dt):
            feet0 = plant.ground_truth().feet_W[:, :2].copy()
    assert feet0 is not None and not plant.ground_truth().trunk_on_ground
    return float(np.linalg.norm(plant.ground_truth().feet_W[:, :2] - feet0, axis=1).max())


def test_noslip_stops_the_feet_creeping() -> None:
    """The soft contacts alone let the pushed feet creep steadily (measured 13 mm/s: > 10 mm in
    2 s); with 10 noslip iterations they stay within 1 mm (measured 0.1–0.7 mm)."""
    creep, held = _creep(0), _creep(10)
    assert creep > 10e-3, f"creep without noslip {creep * 1e3:.2f} mm"
    assert held < 1e-3, f"creep with noslip {held * 1e3:.2f} mm"


def test_impratio_reaches_the_model_and_stiffens_the_contacts_friction() -> None:
    """A contacts-only remedy, the plant's default: impratio 100 holds the pushed feet within
    1 mm in 2 s (measured 0.5 mm; 33 mm at MuJoCo's default of 1, test above), without the
    noslip pass."""
    desc = load_robot("hyq-hyarm")
    assert Plant(desc, PlantConfig(impratio=1.0)).model.opt.impratio == 1.0
    assert Plant(desc).model.opt.impratio == 100.0
    for bad in (0.5, 2000.0, float("nan")):
        with pytest.raises(ConfigError, match="impratio"):
            PlantConfig(impratio=bad)
    held = _creep(0, impratio=100.0)
    assert held < 1e-3, f"creep with impratio 100 {held * 1e3:.2f} mm"
