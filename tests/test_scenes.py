"""Every scene loads, steps 2 s from ``home`` with zero command and with a PD hold: no MuJoCo
warning, no NaN, and the held robot stays standing."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from conftest import desc
from quadarm.robots.mounts import MOUNTS
from quadarm.sim.config import PlantConfig, Push
from quadarm.sim.plant import Plant

KP = np.r_[np.full(12, 400.0), np.full(6, 300.0)]  # [Nm/rad]
KD = np.r_[np.full(12, 6.0), np.full(6, 5.0)]  # [Nm·s/rad]


def _no_warnings(plant: Plant) -> None:
    counts = [int(w.number) for w in plant.data.warning]
    assert sum(counts) == 0, {mujoco.mjtWarning(i).name: c for i, c in enumerate(counts) if c}
    assert np.all(np.isfinite(plant.data.qpos)) and np.all(np.isfinite(plant.data.qvel))


@pytest.mark.parametrize("mount", list(MOUNTS))
@pytest.mark.parametrize("hold", [False, True])
def test_scene_steps_two_seconds(mount: str, hold: bool) -> None:
    plant = Plant(desc(mount))
    q0 = plant.measure().q
    for _ in range(2000):
        m = plant.measure()
        plant.apply(KP * (q0 - m.q) - KD * m.qd if hold else np.zeros(plant.n))
        plant.step()
    _no_warnings(plant)
    gt = plant.ground_truth()
    if hold:
        assert gt.p_base_W[2] > 0.5  # standing: trunk near its 0.6 m home height
        assert not gt.trunk_on_ground
        tilt = np.arccos(np.clip(gt.R_base_to_world[2, 2], -1, 1))
        assert tilt < np.deg2rad(5)
    else:
        assert gt.p_base_W[2] < 0.5  # without torque it sinks: the check above can fail


def test_pushes_move_the_trunk_and_only_while_active() -> None:
    push = Push(t_start=0.2, duration=0.1, force_W=(0.0, 300.0, 0.0))
    plant = Plant(desc(), PlantConfig(pushes=(push,)))
    ref = Plant(desc())
    for p in (plant, ref):
        q0 = p.measure().q
        for _ in range(600):
            m = p.measure()
            p.apply(KP * (q0 - m.q) - KD * m.qd)
            p.step()
            if p is plant and abs(p.time - 0.25) < 5e-4:
                assert np.allclose(p.data.xfrc_applied[p.trunk_id, :3], push.force_W)
    assert np.allclose(plant.data.xfrc_applied[plant.trunk_id], 0.0)
    dy = plant.ground_truth().p_base_W[1] - ref.ground_truth().p_base_W[1]
    assert dy > 0.005


def test_payload_set_during_a_run() -> None:
    plant = Plant(desc())
    q0 = plant.measure().q
    z_ee = []
    for k in range(1500):
        if k == 500:
            plant.set_payload(8.0)
        m = plant.measure()
        plant.apply(KP * (q0 - m.q) - KD * m.qd)
        plant.step()
        z_ee.append(plant.ee_position_W()[2])
    _no_warnings(plant)
    assert plant.total_mass == pytest.approx(99.773 + 8.0, abs=1e-6)
    assert z_ee[-1] < z_ee[499] - 0.005  # the arm sags under the new weight (PD only)


def test_bad_payload_is_refused() -> None:
    from quadarm.errors import ConfigError

    plant = Plant(desc())
    with pytest.raises(ConfigError, match=r"payload mass=12\.0 kg is out of range"):
        plant.set_payload(12.0)


def test_sensor_noise_is_seeded() -> None:
    a, b, c = (Plant(desc(), PlantConfig(seed=s)) for s in (1, 1, 2))
    ma, mb, mc = a.measure(), b.measure(), c.measure()
    assert np.array_equal(ma.q, mb.q) and np.array_equal(ma.tau, mb.tau)
    assert not np.array_equal(ma.q, mc.q)
    ideal = Plant(desc(), PlantConfig.ideal())
    truth = ideal.data.qpos[ideal.map.mj_q_idx]
    assert np.array_equal(ideal.measure().q, truth)
    assert 0 < np.std(ma.q - truth) < 1e-3
