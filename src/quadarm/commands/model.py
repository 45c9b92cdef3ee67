"""``quadarm model``."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

from quadarm.commands.paths import writing


@dataclass(frozen=True)
class ModelCmd:
    """Print the robot summary (masses, CoM, joints and limits); export its URDF or MJCF."""

    robot: str = "hyq-hyarm"
    """robot: a name of `quadarm robots` (hyq-hyarm, b1-z1, anymal-kinova, BASE+ARM) or .toml"""
    mount: str | None = None
    """arm mount (default: the robot's; hyq-hyarm: elbow-up, elbow-down-rotated,
    elbow-down-aligned; compositions: front-top), or a .toml/.json file"""
    payload_kg: float = 0.0
    """point mass at the end effector [kg], 0 … the arm's rated payload (HyArm: 10)"""
    json: bool = False
    """print the summary as JSON"""
    export_urdf: Path | None = None
    """write the composite URDF here"""
    export_mjcf: Path | None = None
    """write the MuJoCo plant (MJCF, with floor, actuators, sensors, home keyframe) here"""

    def run(self) -> int:
        from quadarm.errors import check_range
        from quadarm.robots.description import build_description
        from quadarm.robots.summary import print_summary, robot_summary

        desc = build_description(self.mount, robot=self.robot)
        check_range("--payload-kg", self.payload_kg, 0.0, desc.rated_payload_kg, "kg")
        summary = robot_summary(desc, self.payload_kg)
        if self.export_urdf is not None:
            with writing("--export-urdf", self.export_urdf) as urdf:
                desc.write_urdf(urdf)
        if self.export_mjcf is not None:
            from quadarm.sim.export import export_mjcf

            with writing("--export-mjcf", self.export_mjcf) as mjcf:
                export_mjcf(desc, mjcf, payload_kg=self.payload_kg)
        if self.json:
            print(json.dumps(summary, indent=2))
        else:
            print_summary(summary)
            for label, path in (("URDF", self.export_urdf), ("MJCF", self.export_mjcf)):
                if path is not None:
                    print(f"wrote {label}: {path}")
        return 0
