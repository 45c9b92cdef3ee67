"""The Pinocchio ↔ MuJoCo state mapping: round trips and name-based joint matching."""

from __future__ import annotations

import mujoco
import numpy as np

from conftest import desc, fresh_model, random_joints, random_quat_xyzw
from quadarm.sim.config import PlantConfig
from quadarm.sim.mapping import StateMap, quat_wxyz_to_xyzw, quat_xyzw_to_wxyz
from quadarm.sim.scene import build_model


def test_round_trips() -> None:
    robot = fresh_model()
    m = build_model(desc(), PlantConfig.ideal())
    smap = StateMap(robot, m)
    rng = np.random.default_rng(0)
    for _ in range(10):
        q = robot.q_from(random_joints(robot, rng), rng.normal(size=3), random_quat_xyzw(rng))
        v = rng.normal(size=robot.nv)
        assert np.allclose(smap.q_pin_from_mj(smap.qpos_mj_from_pin(q)), q)
        qpos = smap.qpos_mj_from_pin(q)
        assert np.allclose(smap.v_pin_from_mj(qpos, smap.qvel_mj_from_pin(q, v)), v)
        T = smap.velocity_transform(q)
        assert np.allclose(T @ smap.qvel_mj_from_pin(q, v), v)
    quat = rng.normal(size=4)
    assert np.allclose(quat_xyzw_to_wxyz(quat_wxyz_to_xyzw(quat)), quat)


def test_joints_matched_by_name_not_position() -> None:
    robot = fresh_model()
    m = build_model(desc(), PlantConfig.ideal())
    smap = StateMap(robot, m)
    # Pinocchio orders the arm first (alphabetical), MuJoCo the legs first: orders differ …
    assert not np.array_equal(robot.q_idx - 7, smap.mj_q_idx - 7)
    # … but every actuated joint maps onto the MuJoCo joint of the same name
    for k, name in enumerate(robot.desc.actuated_joints):
        jid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, name)
        assert m.jnt_qposadr[jid] == smap.mj_q_idx[k]
        assert robot.model.names[robot.model.getJointId(name)] == name
        assert robot.model.idx_qs[robot.model.getJointId(name)] == robot.q_idx[k]
        assert m.actuator(int(smap.mj_u_idx[k])).name == name
