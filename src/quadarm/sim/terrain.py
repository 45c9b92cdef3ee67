"""Terrain ahead of the robot: a slope, steps or a rough heightfield (none by default).

:class:`TerrainConfig`'s fields are scalars inherited by :class:`~quadarm.sim.faults.
FaultConfig`, so each is a CLI flag, a key of ``config.toml`` (``[setup.plant.faults]``) and a
sweep parameter under its own name, like the faults (docs/faults.md). The terrain begins at
``x = terrain_start_m`` in the world frame (the robot starts with its trunk over the origin,
heading +x) and spans ``terrain_length_m`` along x and ``terrain_width_m`` across, centred on
y = 0; the floor stays everywhere else. At most one kind is set at a time:

* **slope**: a plane rising at ``terrain_slope_deg`` along +x from the line ``x = start`` (a
  thin box, its top face through that line, so the floor and the slope meet without a step);
* **steps**: ``terrain_step_count`` steps up of ``terrain_step_height_m`` each, treads of
  ``terrain_step_depth_m``; the last one stays up to the terrain's end (a plateau);
* **rough**: a MuJoCo height field of grid spacing ``terrain_rough_cell_m`` whose elevations are
  uniform in ``[0, terrain_rough_height_m]``, drawn with ``terrain_rough_seed``; its first and
  last rows and columns are 0, so the floor meets it without a step. MuJoCo interpolates the
  grid linearly (two triangles per cell).

:func:`terrain_height` is the ground height the geometry has at a point (the slope and the steps
exactly; the heightfield exactly at its grid points and bilinearly between them, where MuJoCo's
two triangles per cell differ by less than the cell's elevation spread), used by the stress
campaign's metrics and by the tests against MuJoCo's ray casts. The controller is told nothing
about the terrain: the crawl planner plans on flat ground, and what the robot learns of the
terrain it learns through its feet.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from quadarm.errors import ConfigError, check_range

if TYPE_CHECKING:  # the config is imported by the command line, which loads no MuJoCo
    import mujoco

#: Geom names of the terrain in the MuJoCo model (the steps are ``terrain_step0`` …).
SLOPE_GEOM, STEP_GEOM, ROUGH_GEOM = "terrain_slope", "terrain_step", "terrain_rough"
#: Thickness of the slope's box and depth of the heightfield's base below its zero level [m].
SLAB_M = 0.1
#: Most grid points of the heightfield along one side.
MAX_HFIELD_POINTS = 1000


@dataclass(frozen=True)
class TerrainConfig:
    """Terrain ahead of the robot (see the module docstring; none by default).

    Attributes:
        terrain_slope_deg: slope rising along +x from ``terrain_start_m`` [deg] (0 … 30;
            0: none; uphill only, the floor stays at z = 0).
        terrain_step_height_m: rise of each step up at ``terrain_start_m`` [m] (0 … 0.4;
            0: none).
        terrain_step_count: number of steps [-] (1 … 20).
        terrain_step_depth_m: tread of each step [m] (0.1 … 5).
        terrain_rough_height_m: highest elevation of the rough heightfield [m] (0 … 0.2;
            0: none).
        terrain_rough_cell_m: grid spacing of the heightfield [m] (0.02 … 1).
        terrain_rough_seed: seed of the heightfield's elevations.
        terrain_start_m: x where the terrain begins, world frame [m] (−10 … 50).
        terrain_length_m: extent of the terrain along x [m] (0.5 … 50).
        terrain_width_m: extent of the terrain across, centred on y = 0 [m] (0.5 … 20).
    """

    terrain_slope_deg: float = 0.0
    terrain_step_height_m: float = 0.0
    terrain_step_count: int = 1
    terrain_step_depth_m: float = 0.4
    terrain_rough_height_m: float = 0.0
    terrain_rough_cell_m: float = 0.1
    terrain_rough_seed: int = 0
    terrain_start_m: float = 0.6
    terrain_length_m: float = 10.0
    terrain_width_m: float = 4.0

    def __post_init__(self) -> None:
        check_range("terrain_slope_deg", self.terrain_slope_deg, 0.0, 30.0, "deg")
        check_range("terrain_step_height_m", self.terrain_step_height_m, 0.0, 0.4, "m")
        if not 1 <= self.terrain_step_count <= 20:
            raise ConfigError(
                f"terrain_step_count={self.terrain_step_count!r} is out of range; valid: 1 … 20"
            )
        check_range("terrain_step_depth_m", self.terrain_step_depth_m, 0.1, 5.0, "m")
        check_range("terrain_rough_height_m", self.terrain_rough_height_m, 0.0, 0.2, "m")
        check_range("terrain_rough_cell_m", self.terrain_rough_cell_m, 0.02, 1.0, "m")
        if self.terrain_rough_seed < 0:
            raise ConfigError(f"terrain_rough_seed={self.terrain_rough_seed!r} must be ≥ 0")
        check_range("terrain_start_m", self.terrain_start_m, -10.0, 50.0, "m")
        check_range("terrain_length_m", self.terrain_length_m, 0.5, 50.0, "m")
        check_range("terrain_width_m", self.terrain_width_m, 0.5, 20.0, "m")
        kinds = [k for k, on in self._kinds().items() if on]
        if len(kinds) > 1:
            raise ConfigError(
                f"terrain: {' and '.join(kinds)} are both set; valid: at most one of "
                "terrain_slope_deg, terrain_step_height_m, terrain_rough_height_m"
            )
        rough = self.terrain_rough_height_m > 0.0
        points = max(self.terrain_length_m, self.terrain_width_m) / self.terrain_rough_cell_m
        if rough and points + 1 > MAX_HFIELD_POINTS:
            raise ConfigError(
                f"terrain_rough_cell_m={self.terrain_rough_cell_m!r} m makes {points + 1:.0f} "
                f"grid points along a side; valid: at most {MAX_HFIELD_POINTS} (a larger cell "
                "or a smaller terrain)"
            )
        if rough and 2 * self.terrain_rough_cell_m > min(
            self.terrain_length_m, self.terrain_width_m
        ):
            raise ConfigError(
                f"terrain_rough_cell_m={self.terrain_rough_cell_m!r} m leaves no grid point inside "
                "the terrain; valid: at most half of terrain_length_m and terrain_width_m"
            )
        steps_end = self.terrain_step_count * self.terrain_step_depth_m
        if self.terrain_step_height_m > 0.0 and steps_end > self.terrain_length_m:
            raise ConfigError(
                f"terrain_step_count × terrain_step_depth_m = {steps_end:g} m exceeds "
                f"terrain_length_m={self.terrain_length_m:g} m; valid: steps within the terrain"
            )

    def _kinds(self) -> dict[str, bool]:
        return {
            "terrain_slope_deg": self.terrain_slope_deg != 0.0,
            "terrain_step_height_m": self.terrain_step_height_m > 0.0,
            "terrain_rough_height_m": self.terrain_rough_height_m > 0.0,
        }

    @property
    def terrain_kind(self) -> str:
        """``none``, ``slope``, ``steps`` or ``rough``."""
        k = self._kinds()
        if k["terrain_slope_deg"]:
            return "slope"
        if k["terrain_step_height_m"]:
            return "steps"
        if k["terrain_rough_height_m"]:
            return "rough"
        return "none"

    def rough_grid(self) -> np.ndarray:
        """The heightfield's elevations [m], shape (rows along y, columns along x); zero on its
        border."""
        nx = round(self.terrain_length_m / self.terrain_rough_cell_m) + 1
        ny = round(self.terrain_width_m / self.terrain_rough_cell_m) + 1
        rng = np.random.default_rng(np.random.SeedSequence((self.terrain_rough_seed, 0x7E44)))
        z = rng.uniform(0.0, self.terrain_rough_height_m, (ny, nx))
        z[[0, -1], :] = 0.0
        z[:, [0, -1]] = 0.0
        return z


def terrain_height(t: TerrainConfig, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Ground height [m] at world points ``(x, y)`` [m] (arrays of one shape): the floor (0)
    or the terrain's top surface."""
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    u = x - t.terrain_start_m
    inside = (u >= 0.0) & (u <= t.terrain_length_m) & (np.abs(y) <= 0.5 * t.terrain_width_m)
    kind = t.terrain_kind
    if kind == "slope":
        h = np.tan(math.radians(t.terrain_slope_deg)) * u
        return np.where(inside, h, 0.0)
    if kind == "steps":
        n = np.clip(np.floor(u / t.terrain_step_depth_m) + 1, 0, t.terrain_step_count)
        return np.where(inside, n * t.terrain_step_height_m, 0.0)
    if kind == "rough":
        z = t.rough_grid()
        cell = t.terrain_rough_cell_m
        gx = np.clip(u / cell, 0.0, z.shape[1] - 1.0)
        gy = np.clip((y + 0.5 * t.terrain_width_m) / cell, 0.0, z.shape[0] - 1.0)
        i0 = np.minimum(np.floor(gy).astype(int), z.shape[0] - 2)
        j0 = np.minimum(np.floor(gx).astype(int), z.shape[1] - 2)
        fy, fx = gy - i0, gx - j0
        bilinear = (
            z[i0, j0] * (1 - fx) * (1 - fy)
            + z[i0, j0 + 1] * fx * (1 - fy)
            + z[i0 + 1, j0] * (1 - fx) * fy
            + z[i0 + 1, j0 + 1] * fx * fy
        )
        return np.where(inside, bilinear, 0.0)
    return np.zeros(np.broadcast(x, y).shape)


def add_terrain(
    spec: mujoco.MjSpec,
    t: TerrainConfig,
    friction: float,
    contype: int,
    conaffinity: int,
    solref: tuple[float, ...],
    solimp: tuple[float, ...],
) -> None:
    """Add the terrain's geoms to the world body of ``spec`` with the floor's ``friction``,
    collision classes and contact parameters (none: the spec is unchanged)."""
    import mujoco

    kind = t.terrain_kind
    if kind == "none":
        return
    common = {
        "friction": [friction, 0.005, 0.0001],
        "contype": contype,
        "conaffinity": conaffinity,
        "condim": 3,
        "solref": list(solref),
        "solimp": list(solimp),
        "rgba": [0.5, 0.47, 0.4, 1.0],
    }
    x0, length, width = t.terrain_start_m, t.terrain_length_m, t.terrain_width_m
    if kind == "slope":
        th = math.radians(t.terrain_slope_deg)
        # the box's top face passes through (x0, ·, 0) and rises at θ along +x
        top_centre = np.array([x0 + 0.5 * length * math.cos(th), 0.0, 0.5 * length * math.sin(th)])
        normal = np.array([-math.sin(th), 0.0, math.cos(th)])
        centre = top_centre - 0.5 * SLAB_M * normal
        half = -0.5 * th  # rotation about +y by −θ raises +x
        spec.worldbody.add_geom(
            name=SLOPE_GEOM,
            type=mujoco.mjtGeom.mjGEOM_BOX,
            size=[0.5 * length, 0.5 * width, 0.5 * SLAB_M],
            pos=list(map(float, centre)),
            quat=[math.cos(half), 0.0, math.sin(half), 0.0],
            **common,
        )
    elif kind == "steps":
        h, d = t.terrain_step_height_m, t.terrain_step_depth_m
        for i in range(t.terrain_step_count):
            start = x0 + i * d
            top = (i + 1) * h
            spec.worldbody.add_geom(
                name=f"{STEP_GEOM}{i}",
                type=mujoco.mjtGeom.mjGEOM_BOX,
                size=[0.5 * (x0 + length - start), 0.5 * width, 0.5 * top],
                pos=[0.5 * (start + x0 + length), 0.0, 0.5 * top],
                **common,
            )
    else:
        z = t.rough_grid()
        top = float(z.max())  # MuJoCo normalises the elevations to a maximum of 1
        spec.add_hfield(
            name=ROUGH_GEOM,
            size=[0.5 * length, 0.5 * width, top, SLAB_M],
            nrow=z.shape[0],
            ncol=z.shape[1],
            userdata=list(map(float, (z / top).ravel())),
        )
        spec.worldbody.add_geom(
            name=ROUGH_GEOM,
            type=mujoco.mjtGeom.mjGEOM_HFIELD,
            hfieldname=ROUGH_GEOM,
            pos=[x0 + 0.5 * length, 0.0, 0.0],
            **common,
        )


__all__ = ["TerrainConfig", "add_terrain", "terrain_height"]
