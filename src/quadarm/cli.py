"""``quadarm`` command line. Each subcommand is a frozen dataclass (its fields are the flags).

Errors a user can cause (an unknown name, a value out of range, a file that does not parse)
end with one line on stderr and exit code 2, never a traceback.
"""

from __future__ import annotations

import json
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated

import tyro

from quadarm.errors import QuadarmError


@dataclass(frozen=True)
class ModelCmd:
    """Print the robot summary (masses, CoM, joints and limits); export its URDF or MJCF."""

    mount: str = "elbow-up"
    """arm mount: elbow-up, elbow-down-rotated, elbow-down-aligned, or a .toml/.json file"""
    payload_kg: float = 0.0
    """point mass at the end effector [kg], 0 … 10"""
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
        from quadarm.sim.plant import RATED_PAYLOAD_KG

        check_range("--payload-kg", self.payload_kg, 0.0, RATED_PAYLOAD_KG, "kg")
        desc = build_description(self.mount)
        summary = robot_summary(desc, self.payload_kg)
        if self.export_urdf is not None:
            desc.write_urdf(_writable(self.export_urdf))
        if self.export_mjcf is not None:
            from quadarm.sim.export import export_mjcf

            export_mjcf(desc, _writable(self.export_mjcf), payload_kg=self.payload_kg)
        if self.json:
            print(json.dumps(summary, indent=2))
        else:
            print_summary(summary)
            for label, path in (("URDF", self.export_urdf), ("MJCF", self.export_mjcf)):
                if path is not None:
                    print(f"wrote {label}: {path}")
        return 0


def _writable(path: Path) -> Path:
    if path.exists() and path.is_dir():
        raise QuadarmError(f"{path} is a directory; give a file path")
    if not path.parent.exists():
        raise QuadarmError(f"folder {path.parent} does not exist")
    return path


Commands = Annotated[ModelCmd, tyro.conf.subcommand("model")]


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``quadarm`` console script."""
    args = sys.argv[1:] if argv is None else argv
    cmd = tyro.extras.subcommand_cli_from_dict(
        {"model": ModelCmd},
        args=args,
        prog="quadarm",
        description="quadarm: HyQ + HyArm legged mobile manipulator, simulation and control",
    )
    try:
        return int(cmd.run())
    except QuadarmError as exc:
        print(f"quadarm: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("quadarm: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    raise SystemExit(main())
