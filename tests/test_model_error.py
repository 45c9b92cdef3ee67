"""Model error: every draw physically valid, reproducible from its seed, the model nominal."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from quadarm.errors import ConfigError
from quadarm.robots.description import build_description
from quadarm.sim.config import PlantConfig
from quadarm.sim.model_error import perturb_model
from quadarm.sim.plant import Plant


@pytest.fixture(scope="module")
def desc():
    return build_description()


def _full_inertia(model: mujoco.MjModel, b: int) -> np.ndarray:
    R = np.zeros(9)
    mujoco.mju_quat2Mat(R, model.body_iquat[b])
    R = R.reshape(3, 3)
    return R @ np.diag(model.body_inertia[b]) @ R.T


def test_draw_is_valid_reproducible_and_bounded(desc):
    nominal = Plant(desc, PlantConfig(meshes=False)).model
    for seed in range(20):
        a = Plant(desc, PlantConfig(meshes=False, model_error=0.2, seed=seed))
        draw = a.model_error
        assert draw is not None
        ids = draw.body_ids
        assert len(ids) >= 19  # trunk, 12 leg links, the arm's links
        m0, m1 = nominal.body_mass[ids], a.model.body_mass[ids]
        assert np.all(m1 > 0) and np.all(np.abs(m1 / m0 - 1) <= 0.2 + 1e-12)
        for b in ids:
            eig = np.linalg.eigvalsh(_full_inertia(a.model, b))
            assert eig.min() >= 0.0  # positive semi-definite …
            assert 2 * eig.max() <= eig.sum() * (1 + 1e-9)  # … and the triangle inequality
        # shape kept: inertia scaled with the mass
        np.testing.assert_allclose(
            a.model.body_inertia[ids], nominal.body_inertia[ids] * (m1 / m0)[:, None], rtol=1e-12
        )
        # CoM moved by F × the radius of gyration
        r = np.sqrt(nominal.body_inertia[ids].sum(axis=1) / (2 * m0))
        shift = np.linalg.norm(a.model.body_ipos[ids] - nominal.body_ipos[ids], axis=1)
        np.testing.assert_allclose(shift, 0.2 * r, rtol=1e-9, atol=1e-15)
        assert a.model.body_mass[a.payload_id] == 0.0  # the payload is not a link
    same = Plant(desc, PlantConfig(meshes=False, model_error=0.2, seed=7)).model
    again = Plant(desc, PlantConfig(meshes=False, model_error=0.2, seed=7)).model
    other = Plant(desc, PlantConfig(meshes=False, model_error=0.2, seed=8)).model
    for field in ("body_mass", "body_inertia", "body_ipos"):
        np.testing.assert_array_equal(getattr(same, field), getattr(again, field))
        assert not np.array_equal(getattr(same, field), getattr(other, field))


def test_zero_error_is_the_model_and_the_controller_stays_nominal(desc):
    nominal = Plant(desc, PlantConfig(meshes=False))
    assert nominal.model_error is None
    perturbed = Plant(desc, PlantConfig(meshes=False, model_error=0.05, seed=3))
    # the plant's mass differs from the description's …
    assert perturbed.total_mass != pytest.approx(nominal.total_mass, abs=1e-6)
    assert perturbed.total_mass - nominal.total_mass == pytest.approx(
        perturbed.model_error.mass_error_kg, abs=1e-9
    )
    # … while the controller's model (built from the description) is the nominal one
    assert perturbed.robot.total_mass == pytest.approx(nominal.total_mass, rel=1e-8)


def test_rigid_payload_body(desc):
    cfg = PlantConfig(meshes=False, payload_offset_m=(0.0, 0.0, 0.05), payload_size_m=0.1)
    plant = Plant(desc, cfg)
    plant.set_payload(5.0)
    b = plant.payload_id
    np.testing.assert_allclose(plant.model.body_ipos[b], (0.0, 0.0, 0.05))
    np.testing.assert_allclose(plant.model.body_inertia[b], 5.0 * 0.1**2 / 6.0)
    mujoco.mj_forward(plant.model, plant.data)
    ee = plant.data.xpos[plant.model.body(desc.ee_frame).id]
    R = plant.data.xmat[plant.model.body(desc.ee_frame).id].reshape(3, 3)
    np.testing.assert_allclose(plant.data.xipos[b], ee + R @ (0.0, 0.0, 0.05), atol=1e-12)


@pytest.mark.parametrize(
    "kw",
    [{"model_error": -0.1}, {"model_error": 0.8}, {"payload_size_m": -1.0},
     {"payload_offset_m": (0.0, 0.0)}, {"payload_offset_m": (1.0, 0.0, 0.0)}],
)  # fmt: skip
def test_bad_values_refused(kw):
    with pytest.raises(ConfigError):
        PlantConfig(**kw)


def test_perturb_refuses_out_of_range(desc):
    model = Plant(desc, PlantConfig(meshes=False)).model
    with pytest.raises(ConfigError):
        perturb_model(model, 0.9, 0)
