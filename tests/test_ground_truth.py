"""The plant's trunk-on-ground test (the loop's fall check) against MuJoCo's contact list."""

from __future__ import annotations

import mujoco
import numpy as np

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
