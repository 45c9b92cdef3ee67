"""Pinocchio (controller model) against MuJoCo (plant) on the same URDF.

The plant's extras (armature, friction, actuator lag, noise) are switched off, so both engines
must compute the same rigid-body dynamics. MuJoCo's free-joint velocity has its linear part in
the *world* frame and Pinocchio's in the *trunk* frame: with ``v_pin = T(q) qvel`` one has
``M_mj = Tᵀ M_pin T``, ``J_mj = J_pin T`` and ``bias_mj = Tᵀ (h_pin + M_pin Ṫ qvel)`` where
``Ṫ qvel`` has only a base-linear part, ``−ω_B × v_B``.
"""

from __future__ import annotations

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from conftest import ROBOTS, desc, fresh_model, random_joints, random_quat_xyzw, repaired_robots
from quadarm.sim.config import PlantConfig
from quadarm.sim.mapping import StateMap
from quadarm.sim.scene import EE_SITE, build_model, foot_site

N_CONFIGS = 25
REL = 1e-6


def _rel_err(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.linalg.norm(a - b) / max(np.linalg.norm(b), 1e-12))


CASES = (
    [("hyq-hyarm", "elbow-up"), ("hyq-hyarm", "elbow-down-rotated")]
    + [(name, None) for name in ROBOTS if name != "hyq-hyarm"]
    + [(name, None) for name in repaired_robots()]  # their files repaired by urdf_prep
)


@pytest.fixture(scope="module", params=CASES, ids=[f"{r}-{m or 'default'}" for r, m in CASES])
def engines(request):
    name, mount = request.param
    robot = fresh_model(mount, robot=name)
    mj_model = build_model(desc(mount, name), PlantConfig.ideal())
    return robot, mj_model, mujoco.MjData(mj_model), StateMap(robot, mj_model)


def _states(robot, n: int, seed: int):
    rng = np.random.default_rng(seed)
    for _ in range(n):
        q = robot.q_from(random_joints(robot, rng), rng.normal(size=3), random_quat_xyzw(rng))
        v = rng.normal(size=robot.nv)
        yield q, v


def test_total_mass_and_com(engines) -> None:
    robot, m, d, smap = engines
    assert float(np.sum(m.body_mass)) == pytest.approx(robot.total_mass, rel=1e-12)
    for q, _ in _states(robot, N_CONFIGS, 1):
        d.qpos[:] = smap.qpos_mj_from_pin(q)
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        com_pin, _ = robot.com(q)
        trunk = m.body(robot.desc.trunk_link).id
        assert np.linalg.norm(d.subtree_com[trunk] - com_pin) < 1e-9


def test_mass_matrix_and_bias(engines) -> None:
    robot, m, d, smap = engines
    M_mj = np.zeros((m.nv, m.nv))
    for q, v in _states(robot, N_CONFIGS, 2):
        d.qpos[:] = smap.qpos_mj_from_pin(q)
        d.qvel[:] = smap.qvel_mj_from_pin(q, v)
        mujoco.mj_forward(m, d)
        mujoco.mj_fullM(m, d, M_mj)
        T = smap.velocity_transform(q)
        M_pin = robot.crba(q)
        assert _rel_err(M_mj, T.T @ M_pin @ T) < REL
        a_extra = np.zeros(robot.nv)
        a_extra[:3] = -np.cross(v[3:6], v[:3])  # Ṫ qvel
        bias_pin = robot.bias(q, v) + M_pin @ a_extra
        assert _rel_err(d.qfrc_bias, T.T @ bias_pin) < REL


def test_feet_and_end_effector_positions_and_jacobians(engines) -> None:
    robot, m, d, smap = engines
    jacp = np.zeros((3, m.nv))
    jacr = np.zeros((3, m.nv))
    sites = [foot_site(leg) for leg in robot.desc.legs]
    for q, _ in _states(robot, N_CONFIGS, 3):
        d.qpos[:] = smap.qpos_mj_from_pin(q)
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        T = smap.velocity_transform(q)
        feet = robot.foot_positions(q)
        Jc = robot.foot_jacobians(q)
        for k, site in enumerate(sites):
            sid = m.site(site).id
            assert np.linalg.norm(d.site_xpos[sid] - feet[k]) < 1e-9
            mujoco.mj_jacSite(m, d, jacp, jacr, sid)
            assert _rel_err(jacp, Jc[3 * k : 3 * k + 3] @ T) < REL
        sid = m.site(EE_SITE).id
        oMee = robot.ee_pose(q)
        assert np.linalg.norm(d.site_xpos[sid] - oMee.translation) < 1e-9
        mujoco.mj_jacSite(m, d, jacp, jacr, sid)
        J = robot.ee_jacobian(q)
        assert _rel_err(jacp, J[:3] @ T) < REL
        assert _rel_err(jacr, J[3:] @ T) < REL


def test_payload_changes_both_engines_alike() -> None:
    from quadarm.sim.plant import Plant

    plant = Plant(desc(), PlantConfig.ideal())
    robot = fresh_model()
    for mass in (0.0, 2.5, 10.0):
        plant.set_payload(mass)
        robot.set_payload(mass)
        q = robot.home_q()
        plant.data.qpos[:] = plant.map.qpos_mj_from_pin(q)
        plant.data.qvel[:] = 0
        mujoco.mj_forward(plant.model, plant.data)
        assert plant.total_mass == pytest.approx(robot.total_mass, rel=1e-12)
        assert np.linalg.norm(plant.ground_truth().com_W - robot.com(q)[0]) < 1e-9
        # inverse dynamics agree too: static gravity torques at the arm joints
        g_pin = robot.gravity_torques(q)
        arm_v = robot.v_idx[robot.arm_slice]
        arm_mj = plant.map.mj_v_idx[robot.arm_slice]
        assert np.allclose(plant.data.qfrc_bias[arm_mj], g_pin[arm_v], rtol=1e-8, atol=1e-8)
    assert robot.payload_kg == 10.0


def test_quaternion_convention_is_checked_by_orientation() -> None:
    robot = fresh_model()
    m = build_model(desc(), PlantConfig.ideal())
    d = mujoco.MjData(m)
    smap = StateMap(robot, m)
    quat_xyzw = np.array([0.0, 0.0, np.sin(0.3), np.cos(0.3)])  # yaw 0.6 rad
    q = robot.q_from(robot.joints_of(robot.home_q()), np.zeros(3), quat_xyzw)
    d.qpos[:] = smap.qpos_mj_from_pin(q)
    mujoco.mj_kinematics(m, d)
    trunk = m.body(robot.desc.trunk_link).id
    R_pin = pin.Quaternion(quat_xyzw).toRotationMatrix()
    assert np.allclose(d.xmat[trunk].reshape(3, 3), R_pin, atol=1e-12)
