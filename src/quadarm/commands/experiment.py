"""``quadarm experiment …``: the paper's experiments.

Each command's flags are generated from its experiment's config: every parameter of
:func:`quadarm.experiments.registry.parameters` (the scalar config fields, ``--robot`` and
``--mount``) under its own name in kebab case (``freq_hz`` → ``--freq-hz``, the name a sweep
uses too), plus ``--no-meshes`` (the plant without its visual meshes: faster to build, the same
physics; the video then shows the collision shapes), ``--video``, ``--out`` and ``--config FILE``
(a run's ``config.toml``, :mod:`quadarm.io.config_file`: the run's config, the flags given beside
it set over it). The flag names of earlier releases (``--freq``, ``--mass`` …, each
experiment's ``deprecated_flags``) still work, with a note on stderr.
"""

from __future__ import annotations

import dataclasses
import json
import sys
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Annotated, Any, ClassVar

import tyro

from quadarm.experiments.registry import (
    Parameter,
    get_experiment,
    make_config,
    names,
    parameters,
    with_meshes,
)

_OVERWRITE_HELP = "clear a non-empty --out first (without it such a folder is refused)"
_VIDEO_HELP = "also render the run to video.mp4 (offscreen, tracking camera)"
_CONFIG_HELP = (
    "a run's config.toml (or any part of it): its values are the run's, the flags given "
    "beside it set over them"
)
_MESHES_HELP = (
    "dress the robot in its visual meshes (--no-meshes: collision shapes only, faster to "
    "build; the same physics and metrics)"
)
#: Table II's own flags beside the static-arm ones (which set every case but these).
TABLE2_FIXED = ("freq_hz", "optimization")
TABLE2_DEPRECATED = {"--duration": "duration_s"}


def _print_metrics(metrics: Mapping[str, Any], video: bool = False, meshes: bool = True) -> None:
    shown = {k: v for k, v in metrics.items() if not isinstance(v, dict | list)}
    print(json.dumps(shown, indent=2))
    for k, v in metrics.items():
        if isinstance(v, dict) and all(isinstance(x, float) for x in v.values()):
            print(f"{k}:", json.dumps({name: round(x, 5) for name, x in v.items()}))
    if video:
        from quadarm.viz.render import render_log_video

        out = Path(str(metrics["out_dir"]))
        info = render_log_video(out / "log.h5", out / "video.mp4", meshes=meshes)
        print(f"video: {info.path} ({info.frames} frames, rendered at {info.render_fps:.0f} fps)")


def read_base(name: str, path: Path | None) -> Any:
    """The config of experiment ``name`` in the file ``path`` (``None``: no file)."""
    if path is None:
        return None
    from quadarm.io.config_file import read_config

    return read_config(path, get_experiment(name).Config)


def _given_params(names: Sequence[str], given: Sequence[str]) -> list[str]:
    """The parameters among ``names`` whose flag is in ``given`` (``--seed``, ``--no-x``)."""
    flags = set(given)
    out = []
    for name in names:
        flag = name.replace("_", "-")
        if f"--{flag}" in flags or f"--no-{flag}" in flags:
            out.append(name)
    return out


def given_flags(args: Sequence[str]) -> tuple[str, ...]:
    """The flags on a command line (``--seed 3`` and ``--seed=3`` → ``--seed``; ``_`` as
    ``-``)."""
    return tuple(
        a.partition("=")[0].replace("_", "-") for a in args if a.startswith("--") and a != "--"
    )


class ExperimentCommand:
    """Base of the generated ``quadarm experiment NAME`` commands (frozen dataclasses)."""

    experiment_name: ClassVar[str]
    out: Path | None
    overwrite: bool
    video: bool
    meshes: bool
    config_file: Path | None
    given: tuple[str, ...]
    notes: tuple[str, ...]

    def overrides(self) -> dict[str, Any]:
        """The parameters as given: every one (defaults included), or with ``--config`` only
        those whose flags are on the command line."""
        params = parameters(get_experiment(self.experiment_name).Config)
        names = list(params)
        if self.config_file is not None:
            names = _given_params(names, self.given)
        return {name: getattr(self, name) for name in names}

    def config(self) -> Any:
        """The experiment's config from the flags (over ``--config``'s file)."""
        base = read_base(self.experiment_name, self.config_file)
        config = make_config(self.experiment_name, self.overrides(), base)
        if base is None or _given_params(["meshes"], self.given):
            config = with_meshes(config, self.meshes)
        return config

    def run(self) -> int:
        from quadarm.experiments.runner import run

        experiment = get_experiment(self.experiment_name)
        config = self.config()
        print_notes(self.notes)
        metrics = run(experiment, config, self.out, overwrite=self.overwrite)
        _print_metrics(metrics, self.video, self.meshes)
        return 0


class Table2Command:
    """Base of ``quadarm experiment table2``: every static-arm flag but those Table II sets."""

    freqs_hz: tuple[float, ...]
    out: Path | None
    overwrite: bool
    meshes: bool
    config_file: Path | None
    given: tuple[str, ...]
    notes: tuple[str, ...]

    def config(self) -> Any:
        from quadarm.experiments.table2 import Table2Config

        params = [
            n for n in parameters(get_experiment("static-arm").Config) if n not in TABLE2_FIXED
        ]
        file = read_base("static-arm", self.config_file)  # a static-arm case's config.toml
        if file is not None:
            params = _given_params(params, self.given)
        config = make_config("static-arm", {n: getattr(self, n) for n in params}, file)
        if file is None or _given_params(["meshes"], self.given):
            config = with_meshes(config, self.meshes)
        return Table2Config(freqs_hz=tuple(self.freqs_hz), base=config)

    def run(self) -> int:
        from quadarm.experiments.table2 import run

        config = self.config()
        print_notes(self.notes)
        res = run(config, self.out, overwrite=self.overwrite)
        print((Path(res["out_dir"]) / "table2.md").read_text())
        print(f"results in {res['out_dir']}")
        return 0


def _fields(params: Sequence[Parameter]) -> list[tuple[str, Any, Any]]:
    return [
        (
            p.name,
            Annotated[p.type, tyro.conf.arg(help=p.help)],
            dataclasses.field(default=p.default),
        )
        for p in params
    ]


def _meshes_field() -> tuple[str, Any, Any]:
    return (
        "meshes",
        Annotated[bool, tyro.conf.arg(help=_MESHES_HELP)],
        dataclasses.field(default=True),
    )


def _overwrite_field() -> tuple[str, Any, Any]:
    return (
        "overwrite",
        Annotated[bool, tyro.conf.arg(help=_OVERWRITE_HELP)],
        dataclasses.field(default=False),
    )


def _config_fields(help_text: str = _CONFIG_HELP) -> list[tuple[str, Any, Any]]:
    """``--config FILE`` and the flags given on the command line (set by :func:`parse`)."""
    return [
        (
            "config_file",
            Annotated[Path | None, tyro.conf.arg(name="config", help=help_text, metavar="FILE")],
            dataclasses.field(default=None),
        ),
        (
            "given",
            Annotated[tuple[str, ...], tyro.conf.Suppress],
            dataclasses.field(default=()),
        ),
        (
            "notes",
            Annotated[tuple[str, ...], tyro.conf.Suppress],
            dataclasses.field(default=()),
        ),
    ]


def print_notes(notes: Sequence[str]) -> None:
    """The deprecated flags' notes, on stderr: printed once the config is valid, so that a bad
    value ends with its one error line and nothing else."""
    for note in notes:
        print(note, file=sys.stderr)


def _out_field(name: str) -> tuple[str, Any, Any]:
    help_text = f"output folder (default runs/{name}-<UTC time>)"
    return (
        "out",
        Annotated[Path | None, tyro.conf.arg(help=help_text)],
        dataclasses.field(default=None),
    )


def command_class(name: str) -> type:
    """The command dataclass of experiment ``name`` (its fields are the flags)."""
    experiment = get_experiment(name)
    fields = _fields(list(parameters(experiment.Config).values()))
    fields.append(
        (
            "video",
            Annotated[bool, tyro.conf.arg(help=_VIDEO_HELP)],
            dataclasses.field(default=False),
        )
    )
    fields.append(_meshes_field())
    fields.append(_out_field(name))
    fields.append(_overwrite_field())
    fields.extend(_config_fields())
    cls_name = "".join(part.capitalize() for part in name.split("-")) + "Cmd"
    return dataclasses.make_dataclass(
        cls_name, fields, bases=(ExperimentCommand,), frozen=True,
        namespace={"__doc__": experiment.description, "experiment_name": name},
    )  # fmt: skip


def table2_command_class() -> type:
    """``quadarm experiment table2``: Table II's cases, with the static-arm flags."""
    from quadarm.experiments.static_arm import PAPER_FREQS_HZ

    params = parameters(get_experiment("static-arm").Config)
    fields = _fields([p for n, p in params.items() if n not in TABLE2_FIXED])
    freqs_help = "SAA sinusoid frequencies [Hz], each run with and without optimization"
    freqs = Annotated[tuple[float, ...], tyro.conf.arg(help=freqs_help)]
    fields.insert(0, ("freqs_hz", freqs, dataclasses.field(default=PAPER_FREQS_HZ)))
    fields.append(_meshes_field())
    fields.append(_out_field("table2"))
    fields.append(_overwrite_field())
    fields.extend(_config_fields("a static-arm run's config.toml: the base of every case"))
    doc = "Table II: experiment A at 0.5, 0.6, 0.7 Hz with and without optimization."
    return dataclasses.make_dataclass(
        "Table2Cmd", fields, bases=(Table2Command,), frozen=True, namespace={"__doc__": doc}
    )


def experiment_commands() -> dict[str, type]:
    """``quadarm experiment NAME`` → its command class (table2 after static-arm)."""
    commands: dict[str, type] = {}
    for name in names():
        commands[name] = command_class(name)
        if name == "static-arm":
            commands["table2"] = table2_command_class()
    return commands


def deprecated_flags(name: str) -> dict[str, str]:
    """Old flag → new flag of command ``name``."""
    if name == "table2":
        old = TABLE2_DEPRECATED
    elif name in names():
        old = dict(get_experiment(name).deprecated_flags)
    else:
        return {}
    return {flag: "--" + field.replace("_", "-") for flag, field in old.items()}


def rewrite_deprecated(
    args: Sequence[str], aliases: Mapping[str, str], notes: list[str]
) -> list[str]:
    """``args`` with every old flag (``--freq 0.5`` or ``--freq=0.5``) renamed; one note per
    old flag appended to ``notes`` (printed by :func:`print_notes` once the config is valid)."""
    out = []
    noted: set[str] = set()
    for arg in args:
        flag, eq, value = arg.partition("=")
        if flag in aliases:
            if flag not in noted:
                notes.append(f"quadarm: deprecated: {flag}, use {aliases[flag]}")
                noted.add(flag)
            arg = aliases[flag] + eq + value
        out.append(arg)
    return out


def parse(args: Sequence[str]) -> Any:
    """Parse ``quadarm experiment …`` (the arguments after ``experiment``): the command."""
    args = list(args)
    notes: list[str] = []
    if args:
        args = [args[0], *rewrite_deprecated(args[1:], deprecated_flags(args[0]), notes)]
    cmd = tyro.extras.subcommand_cli_from_dict(
        experiment_commands(),  # type: ignore[arg-type]
        args=args,
        prog="quadarm experiment",
    )
    if dataclasses.is_dataclass(cmd) and hasattr(cmd, "given"):
        cmd = dataclasses.replace(  # type: ignore[type-var]
            cmd, given=given_flags(args[1:]), notes=tuple(notes)
        )
    else:
        print_notes(notes)  # not an experiment run (help, an error): as before
    return cmd
