"""The oracle world's compiled measurement (sim/measure_kernel.py) against Plant.measure's
Python path: every field to the bit, tick after tick of a moving plant, with and without noise."""

from __future__ import annotations

from dataclasses import fields

import numpy as np
import pytest

from quadarm.robots.description import build_description
from quadarm.sim import measure_kernel
from quadarm.sim.config import PlantConfig
from quadarm.sim.faults import FaultConfig
from quadarm.sim.plant import Plant

needs_mujoco_c = pytest.mark.skipif(
    not measure_kernel.available(), reason="MuJoCo's C functions not found in libmujoco"
)


def _both(plant: Plant):  # type: ignore[no-untyped-def]
    """The compiled and the Python reading of one tick, from the same noise draws."""
    state = (plant._k_noise, plant._z_block, plant._rng.bit_generator.state)
    plant.compiled_measure = True
    fast = plant.measure()
    plant._k_noise, plant._z_block = state[0], state[1]
    plant._rng.bit_generator.state = state[2]
    plant.compiled_measure = False
    ref = plant.measure()
    return fast, ref


@needs_mujoco_c
@pytest.mark.parametrize(
    ("robot", "config"),
    [
        ("hyq-hyarm", PlantConfig(seed=4)),
        ("hyq-hyarm", PlantConfig.ideal()),
        ("b1-z1", PlantConfig(seed=1, meshes=False)),
    ],
)
def test_compiled_measure_gives_the_python_bits(robot: str, config: PlantConfig) -> None:
    plant = Plant(build_description(None, robot=robot), config)
    rng = np.random.default_rng(0)
    for _ in range(1200):  # past a noise block (NOISE_BLOCK ticks) while the robot sags
        fast, ref = _both(plant)
        for f in fields(ref):
            a, b = np.asarray(getattr(fast, f.name)), np.asarray(getattr(ref, f.name))
            assert a.shape == b.shape and a.tobytes() == b.tobytes(), f.name
        plant.apply(rng.normal(0.0, 5.0, plant.n))
        plant.step()
    assert fast.R_base_to_world.flags.c_contiguous


def test_sensor_faults_keep_the_python_path() -> None:
    """With delayed or held readings the plant measures in Python (the faults' stage)."""
    faults = FaultConfig(sensor_delay_s=0.002)
    plant = Plant(config=PlantConfig(seed=0, meshes=False, faults=faults))
    called = []
    plant._measure_compiled = lambda: called.append(1)  # type: ignore[method-assign]
    plant.measure()
    assert called == [] and plant._sensor_faults is not None
