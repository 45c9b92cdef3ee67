"""The two worlds: their defaults, the controller fed only by the estimator in the realistic one,
and the payload estimator's tare (a static pose with a known error: the bias is removed)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from quadarm.errors import ConfigError
from quadarm.estimation.online_payload import OnlinePayloadEstimator
from quadarm.experiments.common import RobotSetup
from quadarm.experiments.registry import run_experiment
from quadarm.interfaces import Measurement
from quadarm.io.recorder import read_log
from quadarm.model.robot_model import RobotModel
from quadarm.robots.description import build_description
from quadarm.sim.config import PlantConfig


def test_world_defaults_and_explicit_values() -> None:
    oracle = RobotSetup(world="oracle")
    assert oracle.plant_config() == PlantConfig()  # the first release's plant
    assert not oracle.uses_estimator
    real = RobotSetup()
    assert real.world == "realistic" and real.uses_estimator
    cfg = real.plant_config(seed=4)
    assert (cfg.model_error, cfg.floor_friction, cfg.seed) == (0.05, 0.9, 4)
    # an explicit value wins over the world's; so does one set in the plant config
    assert RobotSetup(model_error=0.0).plant_config().model_error == 0.0
    assert RobotSetup(floor_friction=0.4).plant_config().floor_friction == 0.4
    assert RobotSetup(plant=PlantConfig(floor_friction=0.3)).plant_config().floor_friction == 0.3
    assert not RobotSetup(base_state="truth").uses_estimator
    assert RobotSetup(world="oracle", base_state="estimator").uses_estimator
    for bad in ({"world": "real"}, {"base_state": "gps"}, {"model_error": 0.9},
                {"floor_friction": 0.0}):  # fmt: skip
        with pytest.raises(ConfigError):
            RobotSetup(**bad)  # type: ignore[arg-type]


def test_realistic_run_feeds_the_controller_the_estimate(tmp_path: Path) -> None:
    """2.5 s standing, realistic world: the logged estimate is not the plant's state (the
    controller saw the EKF's output) but close to it; the world's metrics are written."""
    m = run_experiment(
        "payload", {"mass_kg": 1.0, "attach_time_s": 1.0, "duration_s": 3.0}, tmp_path / "c"
    )
    assert (m["world"], m["base_state"], m["model_error"]) == ("realistic", "estimator", 0.05)
    assert m["model_max_mass_error"] <= 0.05 and m["model_mass_error_kg"] != 0.0
    log = read_log(tmp_path / "c" / "log.h5")
    err_p = np.linalg.norm(log["base_pos_est_W"] - log["base_pos_W"], axis=1)
    err_v = np.linalg.norm(log["base_vel_est_W"] - log["base_vel_W"], axis=1)
    assert err_p[1:].min() > 0.0 and err_v[1:].min() > 0.0  # an estimate, never the truth
    assert m["base_velocity_rmse_mps"] <= 0.01 and m["base_position_drift_m"] <= 0.01
    assert m["base_velocity_rmse_mps"] == pytest.approx(np.sqrt(np.mean(err_v**2)), rel=1e-9)
    # standing: every foot in contact once the torque loops carry the weight (at the first
    # ticks the actuators' outputs still rise from zero and no foot force is measured)
    assert log["contact_est"][log["t"] >= 0.5].all()


def _static_measurement(robot: RobotModel, tau_arm: np.ndarray, t: float) -> Measurement:
    q = robot.home_q()
    n = len(robot.desc.actuated_joints)
    tau = np.zeros(n)
    tau[robot.arm_slice] = tau_arm
    return Measurement(
        t=t, q=robot.joints_of(q), qd=np.zeros(n), tau=tau, p_base_W=np.asarray(q[:3]),
        quat_base_xyzw=np.asarray(q[3:7]), R_base_to_world=np.eye(3),
        v_base_W=np.zeros(3), w_base_B=np.zeros(3),
    )  # fmt: skip


def test_tare_removes_a_known_bias_at_a_static_pose() -> None:
    """The arm at rest at home; the torque sensors read the model's gravity torques plus a
    known constant error (the torques of 0.7 kg at the tip that the model does not have).
    Untared, the estimate is that error's mass; tared over 1–2 s (the 1 Hz filter settled from
    its start at 0), it is 0; a 3 kg payload attached at 2.5 s reads 3 kg."""
    desc = build_description()
    robot = RobotModel(desc)
    loaded = RobotModel(desc)
    q0 = robot.home_q()
    arm_v = robot.v_idx[robot.arm_slice]
    zero = np.zeros(robot.nv)

    def gravity(model: RobotModel) -> np.ndarray:
        return pin.rnea(model.model, model.data, q0, zero, zero)[arm_v].copy()

    loaded.set_payload(0.7)
    error = gravity(loaded) - gravity(robot)  # the known error: 0.7 kg's torques
    loaded.set_payload(3.0)
    payload = gravity(loaded) - gravity(robot)
    raw = OnlinePayloadEstimator(desc)
    tared = OnlinePayloadEstimator(desc, tare=(1.0, 2.0))
    dt = 1e-3
    for k in range(4500):
        t = k * dt
        tau = gravity(robot) + error + (payload if t >= 2.5 else 0.0)
        meas = _static_measurement(robot, tau, t)
        r, m = raw.update(robot, meas), tared.update(robot, meas)
        if k == 2499:
            assert r == pytest.approx(0.7, abs=1e-3)  # the bias, untared
            assert m == pytest.approx(0.0, abs=1e-3) and tared.tared
    assert tared.bias_kg == pytest.approx(0.7, abs=1e-3)
    assert r == pytest.approx(3.7, abs=2e-3) and m == pytest.approx(3.0, abs=2e-3)
    with pytest.raises(ConfigError):
        OnlinePayloadEstimator(desc, tare=(2.0, 1.0))


def test_tare_in_closed_loop_under_model_error(tmp_path: Path) -> None:
    """No payload, 10 % model error: the untared estimate reads the model error as a mass
    (measured 0.115 kg, seed 1); the tare removes at least 80 % of it."""
    m = run_experiment(
        "payload",
        {"mass_kg": 0.0, "attach_time_s": 2.0, "duration_s": 4.0, "model_error": 0.1, "seed": 1},
        tmp_path / "tare",
    )
    assert m["tare"] and m["abs_error_untared_kg"] >= 0.05
    assert m["abs_error_kg"] <= 0.2 * m["abs_error_untared_kg"]
