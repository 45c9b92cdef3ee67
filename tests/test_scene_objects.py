"""Scene boxes (PlantConfig.objects), wrench events on any body and the wrist sensor."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from conftest import desc
from quadarm.errors import ConfigError, UnknownNameError
from quadarm.experiments.events import BodyWrench, EventQueue, TrunkWrench
from quadarm.sim.config import PlantConfig, SceneBox
from quadarm.sim.hand_wrench import HandWrenchSensor, contact_wrench_W
from quadarm.sim.plant import Plant
from quadarm.sim.scene import scene_geom

KP = np.r_[np.full(12, 400.0), np.full(6, 300.0)]  # [Nm/rad]
KD = np.r_[np.full(12, 6.0), np.full(6, 5.0)]  # [Nm·s/rad]


def _hold(plant: Plant, ticks: int, events: tuple[BodyWrench, ...] = ()) -> None:
    """Joint PD hold of the initial pose for ``ticks`` steps, applying ``events``."""
    q0 = plant.measure().q
    queue = EventQueue(events)
    for _ in range(ticks):
        queue.apply_due(plant.time, plant)
        m = plant.measure()
        plant.apply(KP * (q0 - m.q) - KD * m.qd)
        plant.step()


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"name": "floor"}, r"name 'floor' is not valid; valid: letters"),
        ({"name": "a b"}, r"name 'a b' is not valid"),
        ({"center_m": (0.0, np.nan, 0.0)}, r"center_m=.* must be 3 finite numbers within ±100"),
        ({"center_m": (0.0, 0.0)}, r"center_m=.* must be 3 finite numbers"),
        ({"size_m": (1.0, 0.0, 1.0)}, r"size_m=.* each 0\.001 … 50 m"),
        ({"size_m": (1.0, 1.0, 60.0)}, r"size_m=.* each 0\.001 … 50 m"),
        ({"yaw_rad": 4.0}, r"yaw_rad=4\.0 rad is out of range; valid: -3\.14159 … 3\.14159"),
        ({"friction": 0.0}, r"friction=0\.0 is out of range; valid: 0\.05 … 3"),
    ],
)
def test_bad_box_is_refused_in_one_line(kwargs: dict[str, object], match: str) -> None:
    args: dict[str, object] = {"name": "wall", "center_m": (1.0, 0.0, 0.5),
                               "size_m": (0.1, 1.0, 1.0), **kwargs}  # fmt: skip
    with pytest.raises(ConfigError, match=match) as err:
        SceneBox(**args)  # type: ignore[arg-type]
    assert "\n" not in str(err.value)


def test_plant_refuses_duplicate_names_and_other_objects() -> None:
    box = SceneBox("wall", (1.0, 0.0, 0.5), (0.1, 1.0, 1.0))
    with pytest.raises(ConfigError, match=r"name 'wall' is used twice; valid: unique names"):
        PlantConfig(objects=(box, box))
    with pytest.raises(ConfigError, match=r"objects holds .*; valid: SceneBox values"):
        PlantConfig(objects=("wall",))  # type: ignore[arg-type]


def test_far_box_adds_one_geom_and_changes_nothing_else() -> None:
    """A box far from the robot: one more geom, every robot quantity and a 300-step trajectory
    bit-identical; with no box the model is the default one."""
    base, far = PlantConfig(meshes=False), PlantConfig(meshes=False, objects=(
        SceneBox("far", (50.0, 50.0, 0.5), (1.0, 1.0, 1.0), yaw_rad=0.7),))  # fmt: skip
    a, b = Plant(desc(), base), Plant(desc(), far)
    assert b.model.ngeom == a.model.ngeom + 1 and b.model.nbody == a.model.nbody
    assert np.array_equal(a.model.body_mass, b.model.body_mass)
    for p in (a, b):
        _hold(p, 300)
    assert np.array_equal(a.data.qpos, b.data.qpos) and np.array_equal(a.data.qvel, b.data.qvel)
    g = b.model.geom(scene_geom("far"))
    R = b.data.geom_xmat[g.id].reshape(3, 3)
    assert np.allclose(R[:2, 0], [np.cos(0.7), np.sin(0.7)]) and g.priority[0] == 1


def test_limp_robot_comes_to_rest_on_a_box() -> None:
    """Zero torque for 2 s: the robot collapses (its trunk falls to ≈ 0.24 m, test_scenes);
    with a stool under the trunk (top 0.40 m) it rests on it: the trunk's underside stays
    above the top (less than 2 mm into it) and the stool carries much of the weight."""
    top = 0.40
    stool = SceneBox("stool", (0.0, 0.0, top / 2), (0.5, 0.3, top), friction=1.0)
    free = Plant(desc(), PlantConfig(meshes=False))
    held = Plant(desc(), PlantConfig(meshes=False, objects=(stool,)))
    for p in (free, held):
        for _ in range(2000):
            p.apply(np.zeros(p.n))
            p.step()
    half = float(held.model.geom("trunk_box").size[2])  # the trunk box's half height
    assert free.data.qpos[2] - half < top - 0.05
    assert held.data.qpos[2] - half > top - 0.002
    m = held.model
    trunk = m.geom_bodyid == held.trunk_id
    box = np.zeros(m.ngeom, dtype=bool)
    box[m.geom(scene_geom("stool")).id] = True
    f = contact_wrench_W(m, held.data, trunk, box)[:3]
    weight = held.total_mass * 9.81
    assert 0.3 * weight < f[2] < 1.05 * weight and np.hypot(f[0], f[1]) < 0.2 * f[2]


def test_wrench_on_the_hand_moves_it_and_the_sensor_reads_it() -> None:
    plant = Plant(desc(), PlantConfig.ideal(meshes=False))
    ref = Plant(desc(), PlantConfig.ideal(meshes=False))
    assert np.allclose(plant.data.xipos[plant.payload_id], plant.ee_position_W())  # the point
    event = BodyWrench(0.0, (0.0, 30.0, 0.0), body="hand")
    _hold(plant, 500, (event,))
    _hold(ref, 500)
    assert plant.ee_position_W()[1] - ref.ee_position_W()[1] > 0.005
    R = plant.data.site_xmat[plant.ee_site_id].reshape(3, 3)
    reading = HandWrenchSensor(plant)()
    assert np.allclose(R @ reading[:3], [0.0, 30.0, 0.0]) and np.allclose(reading[3:], 0.0)


def test_body_names_and_the_trunk_wrench_of_earlier_releases() -> None:
    plant = Plant(desc(), PlantConfig(meshes=False))
    with pytest.raises(UnknownNameError, match=r"unknown body 'elbow'.*valid: trunk, hand, trunk"):
        BodyWrench(0.0, (1.0, 0.0, 0.0), body="elbow").apply(plant)
    TrunkWrench(0.0, (0.0, 5.0, 0.0)).apply(plant)
    BodyWrench(0.0, (0.0, 0.0, 2.0), body="arm_elbow_fe").apply(plant)
    assert np.allclose(plant.data.xfrc_applied[plant.trunk_id, :3], [0.0, 5.0, 0.0])
    assert plant.data.xfrc_applied[plant.model.body("arm_elbow_fe").id, 2] == 2.0
    with pytest.raises(ConfigError, match=r"TrunkWrench acts on the trunk, not 'hand'"):
        TrunkWrench(0.0, body="hand")
    mujoco.mj_step(plant.model, plant.data)


def test_contact_selection_is_numpys() -> None:
    """The compiled contact selection against the NumPy masks it replaced: the same contacts in
    the same order, the same sign, random pairs and masks (``by`` given and not)."""
    from quadarm.sim.hand_wrench import _touching

    rng = np.random.default_rng(9)
    for _ in range(500):
        n_geom, n = int(rng.integers(2, 40)), int(rng.integers(0, 30))
        pairs = rng.integers(0, n_geom, (n, 2)).astype(np.int32)
        on = rng.uniform(size=n_geom) < 0.3
        other = ~on if rng.uniform() < 0.5 else rng.uniform(size=n_geom) < 0.5
        g1, g2 = pairs[:, 0], pairs[:, 1]
        on2, on1 = on[g2] & other[g1], on[g1] & other[g2]
        expected = np.flatnonzero(on1 | on2)
        index, negate = _touching(pairs, on, other)
        assert index.tolist() == expected.tolist()
        assert negate.tolist() == on1[expected].tolist()
