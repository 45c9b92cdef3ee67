"""``quadarm`` command line. Each subcommand is a frozen dataclass (its fields are the flags).

Errors a user can cause (an unknown name, a value out of range, a file that does not parse)
end with one line on stderr and exit code 2, never a traceback.
"""

from __future__ import annotations

import sys
from typing import Any

import tyro

from quadarm.commands.analyze import ANALYSES
from quadarm.commands.experiment import Experiment
from quadarm.commands.model import ModelCmd
from quadarm.commands.reproduce import ReproduceCmd
from quadarm.commands.sweep import SweepCmd
from quadarm.commands.view import ViewCmd
from quadarm.commands.workspace import WorkspaceCmd
from quadarm.errors import QuadarmError

COMMANDS: dict[str, object] = {
    "reproduce": ReproduceCmd,
    "model": ModelCmd,
    "experiment": Experiment,
    "workspace": WorkspaceCmd,
    "sweep": SweepCmd,
    "view": ViewCmd,
}
#: Command groups with a single member are dispatched here (tyro needs ≥ 2 for a union).
GROUPS: dict[str, dict[str, type]] = {"analyze": ANALYSES}
DESCRIPTION = (
    "quadarm: HyQ + HyArm legged mobile manipulator, simulation and control. "
    "Also: `quadarm analyze tde-stability`."
)


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``quadarm`` console script."""
    args = sys.argv[1:] if argv is None else argv
    try:
        if args and args[0] in GROUPS:
            cmd: Any = tyro.extras.subcommand_cli_from_dict(
                GROUPS[args[0]],  # type: ignore[arg-type]
                args=args[1:],
                prog=f"quadarm {args[0]}",
            )
        else:
            cmd = tyro.extras.subcommand_cli_from_dict(
                COMMANDS,  # type: ignore[arg-type]
                args=args,
                prog="quadarm",
                description=DESCRIPTION,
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
