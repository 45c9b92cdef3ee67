"""``quadarm reproduce --config FILE``: the robot setup every case of a reproduction runs with.

A reproduce config is a TOML file with a ``[setup]`` table: the
:class:`~quadarm.experiments.common.RobotSetup` every experiment's config shares (``robot``,
``mount``, ``world``, ``model_error``, ``base_state``, ``floor_friction``; ``[setup.plant]``
with its faults ``[setup.plant.faults]``, friction, actuators, sensors and pushes;
``[setup.platform]``, ``[setup.tde]``, ``[setup.sensing]``), read with the strict reader of
:mod:`quadarm.io.config_file`. Every case runs with it (:func:`with_setup`): the case's own
parameters (durations, frequencies, payloads …) and its world (the oracle column, a case stated
for one world) set over it, as they set over the defaults; ``--robot``, ``--world`` and
``--meshes``/``--no-meshes`` given beside the file set over its values (a robot other than the
file's takes its own mount). Values the setup states explicitly (``model_error``,
``base_state``, ``floor_friction``) hold in every case, the oracle world's included.

A run's ``config.toml`` may be given as it is. Its other keys are its experiment's own
parameters (walk's ``duration_s``, ``gait`` …), which every case of the reproduction sets
itself: they are accepted at that experiment's defaults on the file's robot (what ``quadarm
experiment NAME`` writes where no flag set them) and a value that differs — it would be lost —
is refused (``seed = 2``, ``duration_s = 10``). So is a nonzero ``setup.plant.seed`` or
``setup.sensing.sensors.seed``: the seeds are the reproduction's (0 … N−1, ``--seeds``). Every
refusal is one line, before a folder is made.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from quadarm.errors import ConfigError
from quadarm.experiments.common import RobotSetup
from quadarm.experiments.world import World


@dataclass(frozen=True)
class ReproduceFile:
    """What a reproduce config file sets.

    Attributes:
        setup: the robot setup of every case.
    """

    setup: RobotSetup = field(default_factory=RobotSetup)


def read_setup(path: Path | str) -> RobotSetup:
    """The setup a reproduce config file gives (see the module docstring); refuses in one line
    a file with a key the reproduction cannot honour."""
    from quadarm.io.config_file import config_from_data, read_toml

    data, where = read_toml(path)
    setup = config_from_data(ReproduceFile, {"setup": data.get("setup", {})}, where).setup
    for key, value in (
        ("setup.plant.seed", setup.plant.seed),
        ("setup.sensing.sensors.seed", setup.sensing.sensors.seed),
    ):
        if value != 0:
            raise ConfigError(
                f"{where}: {key} = {value} cannot be honoured by reproduce: the seeds are the "
                "reproduction's (0 … N−1, --seeds); valid: 0"
            )
    rest = {k: v for k, v in data.items() if k != "setup"}
    if rest:
        _check_run_keys(data, rest, where)
    return setup


def _check_run_keys(data: dict[str, Any], rest: dict[str, Any], where: str) -> str:
    """The experiment whose run wrote ``data`` with its own keys (``rest``) at their defaults,
    or a one-line refusal."""
    from quadarm.experiments.registry import get_experiment, names
    from quadarm.io.config_file import config_from_data

    own = {n: {f.name for f in dataclasses.fields(get_experiment(n).Config)} - {"setup"}
           for n in names()}  # fmt: skip
    candidates = [n for n in names() if set(rest) <= own[n]]
    if not candidates:
        known = set().union(*own.values())
        key = next(k for k in rest if k not in known) if set(rest) - known else next(iter(rest))
        raise ConfigError(
            f"{where}: unknown key {key!r}; valid: setup (a [setup] table), or a run's "
            "config.toml whose other keys are one experiment's own, at their defaults"
        )
    first: ConfigError | None = None
    for name in candidates:
        cls = get_experiment(name).Config
        try:
            config: Any = config_from_data(cls, data, where)
        except ConfigError as exc:
            first = first or exc
            continue
        default: Any = config_from_data(cls, {"setup": data.get("setup", {})}, where)
        differ = [k for k in rest if getattr(config, k) != getattr(default, k)]
        if not differ:
            return name
        key = differ[0]
        value, was = getattr(config, key), getattr(default, key)
        shown = (
            f"[{key}] (other than {name}'s default)"
            if dataclasses.is_dataclass(value)
            else f"{key} = {value!r} ({name}'s default: {was!r})"
        )
        why = (
            "the seeds are the reproduction's (0 … N−1, --seeds)"
            if key == "seed"
            else "each case of the reproduction sets its experiment's own parameters"
        )
        first = first or ConfigError(
            f"{where}: {shown} cannot be honoured by reproduce: {why}; valid: a [setup] table "
            "(a run's other keys at their defaults)"
        )
    assert first is not None
    raise first


def setup_for(setup: RobotSetup, robot: str, world: World) -> RobotSetup:
    """``setup`` on ``robot`` (another robot than the file's takes its own mount) in ``world``."""
    if robot == setup.robot and world == setup.world:
        return setup
    mount = setup.mount if robot == setup.robot else None
    return replace(setup, robot=robot, mount=mount, world=world)


def with_setup(config: Any, setup: RobotSetup, overrides: dict[str, Any]) -> Any:
    """A case's ``config`` (made from its ``overrides``) on ``setup``: the setup and fault
    parameters among the overrides (its world) set over ``setup``, the robot and mount being
    ``setup``'s."""
    from quadarm.experiments.registry import FAULT_PARAMETERS, SETUP_PARAMETERS

    made = config.setup
    values = {k: getattr(made, k) for k in SETUP_PARAMETERS if k in overrides}
    values.pop("mount", None)
    if values.pop("robot", setup.robot) != setup.robot:
        raise ConfigError(f"case robot {made.robot!r} is not the setup's {setup.robot!r}")
    faults = {k: getattr(made.plant.faults, k) for k in FAULT_PARAMETERS if k in overrides}
    out = replace(setup, **values) if values else setup
    if faults:
        plant = replace(out.plant, faults=replace(out.plant.faults, **faults))
        out = replace(out, plant=plant)
    return replace(config, setup=out)


def differences(setup: RobotSetup) -> list[str]:
    """``key=value`` of every field of ``setup`` away from the defaults of its robot and world
    (nested keys dotted: ``plant.faults.sensor_delay_s=0.01``), for the report."""
    from quadarm.io.results import _plain

    def flat(d: Any, prefix: str = "") -> dict[str, Any]:
        out: dict[str, Any] = {}
        for k, v in d.items():
            key = f"{prefix}{k}"
            out.update(flat(v, key + ".") if isinstance(v, dict) else {key: v})
        return out

    mine = flat(_plain(setup))
    default = flat(_plain(RobotSetup(robot=setup.robot, world=setup.world)))
    return [f"{k}={v}" for k, v in mine.items() if default.get(k) != v]


__all__ = ["ReproduceFile", "differences", "read_setup", "setup_for", "with_setup"]
