"""``quadarm`` command line. Each subcommand is a frozen dataclass (its fields are the flags).

Errors a user can cause (an unknown name, a value out of range, a file that does not parse)
end with one line on stderr and exit code 2, never a traceback.
"""

from __future__ import annotations

import sys
from typing import Any

import tyro

from quadarm.commands.experiment import Experiment
from quadarm.commands.model import ModelCmd
from quadarm.errors import QuadarmError

COMMANDS: dict[str, object] = {"model": ModelCmd, "experiment": Experiment}


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``quadarm`` console script."""
    args = sys.argv[1:] if argv is None else argv
    try:
        cmd: Any = tyro.extras.subcommand_cli_from_dict(
            COMMANDS,  # type: ignore[arg-type]
            args=args,
            prog="quadarm",
            description="quadarm: HyQ + HyArm legged mobile manipulator, simulation and control",
        )
        return int(cmd.run())
    except QuadarmError as exc:
        print(f"quadarm: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("quadarm: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    raise SystemExit(main())
