"""Terrain (sim/terrain.py): the geometry MuJoCo builds against the closed-form heights (ray
casts straight down), refusals in one line, the default adding nothing, the fields reachable
as experiment parameters."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from quadarm.errors import ConfigError
from quadarm.experiments.registry import make_config
from quadarm.sim.config import PlantConfig
from quadarm.sim.faults import FaultConfig
from quadarm.sim.plant import Plant
from quadarm.sim.terrain import terrain_height


def _plant(**terrain: object) -> Plant:
    faults = FaultConfig(**terrain)  # type: ignore[arg-type]
    return Plant(config=PlantConfig(meshes=False, faults=faults))


def _ray_heights(plant: Plant, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Height of the first surface under each point (a ray from z = 3 m down; the points lie
    beside the robot)."""
    geom = np.array([-1], dtype=np.int32)
    out = []
    for xi, yi in zip(x, y, strict=True):
        start = np.array([xi, yi, 3.0])
        d = mujoco.mj_ray(plant.model, plant.data, start, np.array([0, 0, -1.0]), None, 1, -1, geom)
        out.append(3.0 - d)
    return np.array(out)


def test_slope_rises_at_its_angle_from_its_start() -> None:
    plant = _plant(terrain_slope_deg=10.0, terrain_start_m=0.8)
    x = np.linspace(1.0, 9.0, 9)
    h = _ray_heights(plant, x, np.ones_like(x))
    np.testing.assert_allclose(h, (x - 0.8) * math.tan(math.radians(10.0)), atol=1e-9)
    # before its start the floor (z = 0), and the closed form agrees with the rays everywhere
    assert _ray_heights(plant, np.array([0.75]), np.array([1.0]))[0] == pytest.approx(0.0)
    f = plant.config.faults
    np.testing.assert_allclose(terrain_height(f, x, 1 + 0 * x), h, atol=1e-9)


def test_steps_are_boxes_of_the_rise_and_tread() -> None:
    plant = _plant(terrain_step_height_m=0.07, terrain_step_count=3, terrain_step_depth_m=0.5)
    x = np.array([0.5, 0.65, 1.05, 1.15, 1.55, 1.65, 5.0])
    h = _ray_heights(plant, x, np.ones_like(x))
    np.testing.assert_allclose(h, [0, 0.07, 0.07, 0.14, 0.14, 0.21, 0.21], atol=1e-9)
    assert sum(plant.model.geom(i).name.startswith("terrain_step") for i in range(5000)
               if i < plant.model.ngeom) == 3  # fmt: skip


def test_rough_heightfield_is_seeded_zero_on_its_border_and_as_drawn() -> None:
    kw = {"terrain_rough_height_m": 0.06, "terrain_rough_cell_m": 0.1, "terrain_length_m": 2.0}
    plant = _plant(**kw, terrain_rough_seed=3)
    f = plant.config.faults
    z = f.rough_grid()
    assert z.shape == (41, 21) and z.max() <= 0.06 and z.max() > 0.05
    assert not z[[0, -1]].any() and not z[:, [0, -1]].any()
    np.testing.assert_array_equal(z, FaultConfig(**kw, terrain_rough_seed=3).rough_grid())
    assert not np.array_equal(z, FaultConfig(**kw, terrain_rough_seed=4).rough_grid())
    rows, cols = np.meshgrid(np.arange(1, 14, 3), np.arange(1, 20, 3), indexing="ij")
    x = 0.6 + 0.1 * cols.ravel()
    y = -2.0 + 0.1 * rows.ravel()
    np.testing.assert_allclose(_ray_heights(plant, x, y), z[rows, cols].ravel(), atol=1e-6)
    np.testing.assert_allclose(terrain_height(f, x, y), z[rows, cols].ravel(), atol=1e-12)


def test_default_adds_no_geom_and_leaves_the_model_as_it_was() -> None:
    plain = Plant(config=PlantConfig(meshes=False))
    far = _plant(terrain_step_height_m=0.1, terrain_start_m=40.0)
    assert far.model.ngeom == plain.model.ngeom + 1
    assert not any(plain.model.geom(i).name.startswith("terrain") for i in range(plain.model.ngeom))
    assert plain.model.nhfield == 0


@pytest.mark.parametrize(
    ("kw", "text"),
    [
        ({"terrain_slope_deg": -5.0}, "terrain_slope_deg"),
        ({"terrain_slope_deg": 5.0, "terrain_step_height_m": 0.1}, "at most one"),
        ({"terrain_step_height_m": 0.5}, "terrain_step_height_m"),
        ({"terrain_step_height_m": 0.1, "terrain_step_count": 30}, "terrain_step_count"),
        ({"terrain_step_height_m": 0.1, "terrain_step_count": 20, "terrain_step_depth_m": 1.0},
         "within the terrain"),
        ({"terrain_rough_height_m": 0.05, "terrain_rough_cell_m": 0.02, "terrain_length_m": 30.0},
         "grid points"),
        ({"terrain_rough_height_m": 0.05, "terrain_rough_cell_m": 0.6, "terrain_width_m": 1.0},
         "no grid point"),
        ({"terrain_rough_seed": -1}, "terrain_rough_seed"),
        ({"terrain_width_m": 0.1}, "terrain_width_m"),
    ],
)  # fmt: skip
def test_bad_terrain_refused_in_one_line(kw: dict[str, object], text: str) -> None:
    with pytest.raises(ConfigError, match=text) as exc:
        FaultConfig(**kw)  # type: ignore[arg-type]
    assert "\n" not in str(exc.value)


def test_terrain_fields_are_experiment_parameters() -> None:
    cfg = make_config("walk", {"terrain_slope_deg": "7.5", "terrain_start_m": "1.0"})
    faults = cfg.setup.plant.faults
    assert faults.terrain_slope_deg == 7.5 and faults.terrain_kind == "slope"
    with pytest.raises(ConfigError, match="terrain_rough_height_m"):
        make_config("walk", {"terrain_rough_height_m": "0.3"})
