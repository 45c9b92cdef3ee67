"""The plant's ground truth: the trunk-on-ground test (the loop's fall check) against MuJoCo's
contact list, the oracle world's noise stream, and the compiled gather against NumPy's copies."""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np
import pytest

from conftest import desc
from quadarm.sim.config import PlantConfig
from quadarm.sim.plant import Plant


def _reference(plant: Plant) -> bool:
    """Any contact with a ground geom (floor, terrain) on one side and a trunk geom on the
    other: the definition, over MuJoCo's contact list, geom by geom."""
    m, d = plant.model, plant.data
    for c in d.contact[: d.ncon]:
        names = [m.geom(int(g)).name for g in c.geom]
        bodies = [int(m.geom_bodyid[int(g)]) for g in c.geom]
        ground = any(n == "floor" or n.startswith("terrain") for n in names)
        if ground and plant.trunk_id in bodies:
            return True
    return False


def test_trunk_on_ground_matches_the_contact_list() -> None:
    plant = Plant(desc(), PlantConfig(meshes=False))
    plant.reset()
    mujoco.mj_forward(plant.model, plant.data)
    standing = plant.ground_truth()
    assert standing.trunk_on_ground is False and _reference(plant) is False
    assert plant.ground_truth(contacts=False).trunk_on_ground is None  # not checked
    np.testing.assert_array_equal(plant.ground_truth(contacts=False).com_W, standing.com_W)
    plant.data.qpos[2] = 0.05  # the trunk lowered onto the floor
    mujoco.mj_forward(plant.model, plant.data)
    assert plant.data.ncon > 0
    assert plant.ground_truth().trunk_on_ground is True and _reference(plant) is True


def test_oracle_noise_is_generator_normals_stream() -> None:
    """The oracle world's measurement noise, drawn in blocks, against rng.normal per tick as
    the plant drew it before (the same generator, seed and order), to the bit, across a block."""
    from quadarm.sim.plant import NOISE_BLOCK

    plant = Plant(desc(), PlantConfig(meshes=False, seed=7))
    plant.reset()
    rng = np.random.default_rng(7)  # the plant's generator: PlantConfig.seed
    enc_std, rate_std, gyro_std, orientation_std = plant._std
    d, n = plant.data, plant.n
    zero = np.zeros(n)
    for _ in range(NOISE_BLOCK + 50):
        plant.apply(zero)
        plant.step()
        m = plant.measure()
        q = d.qpos[plant.map.mj_q_idx] + rng.normal(0.0, enc_std, n)
        qd = d.qvel[plant.map.mj_v_idx] + rng.normal(0.0, rate_std, n)
        tau = plant.actuator.output + rng.normal(0.0, 1.0, n) * plant._torque_std
        a, k = plant._sens["imu_gyro"]
        gyro = d.sensordata[a : a + k] + rng.normal(0.0, gyro_std, 3)
        a, k = plant._sens["imu_quat"]
        quat = d.sensordata[a : a + k].copy()
        mujoco.mju_quatIntegrate(quat, rng.normal(0.0, orientation_std, 3), 1.0)
        assert np.array_equal(m.q, q) and np.array_equal(m.qd, qd)
        assert np.array_equal(m.tau, tau) and np.array_equal(m.w_base_B, gyro)
        assert np.array_equal(m.quat_base_xyzw, np.r_[quat[1:], quat[0]])


@pytest.mark.parametrize("robot", ["hyq-hyarm", "b1-z1"])
def test_the_compiled_gather_gives_numpys_copies(robot: str) -> None:
    """``Plant.ground_truth`` gathered in one compiled call (sim/truth_kernel.py) against
    NumPy's copies, every field to the bit, on a plant moving under random torques (the feet
    and the trunk moving, the trunk's contacts asked for on some ticks)."""
    plant = Plant(desc(robot=robot))
    rng = np.random.default_rng(0)
    for k in range(300):
        plant.apply(rng.normal(0.0, 0.3, plant.n) * plant.effort)
        plant.step()
        contacts = k % 7 == 0
        plant.compiled_truth = True
        got = plant.ground_truth(contacts)
        plant.compiled_truth = False
        want = plant.ground_truth(contacts)
        for f in dataclasses.fields(want):
            a, b = getattr(got, f.name), getattr(want, f.name)
            if isinstance(b, np.ndarray):
                assert a.shape == b.shape, f.name
                np.testing.assert_array_equal(a, b, err_msg=f.name)
            else:
                assert a == b, f.name
    assert np.abs(got.p_base_W - plant.data.qpos[:3]).max() == 0.0
