"""Write the plant as a plain MJCF file that ``mujoco.MjModel.from_xml_path`` loads."""

from __future__ import annotations

from pathlib import Path

from quadarm.robots.description import RobotDescription
from quadarm.sim.config import PlantConfig
from quadarm.sim.plant import Plant


def export_mjcf(
    desc: RobotDescription, path: Path, config: PlantConfig | None = None, payload_kg: float = 0.0
) -> Path:
    """Compile the plant and save it (floor, actuators, sensors, ``home`` keyframe)."""
    plant = Plant(desc, config)
    spec = plant._spec
    spec.body("payload").mass = float(payload_kg)
    spec.compile()
    path.write_text(spec.to_xml())
    return path
