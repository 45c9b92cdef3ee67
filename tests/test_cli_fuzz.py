"""Fuzzing ``quadarm experiment static-arm/payload/walk``: random values for every flag, and
random ``--config`` files, end in exit 0 or in one line on stderr with exit 2, never a
traceback. The closed loop is replaced by a stub that builds the run (every value checked) but
does not simulate, so that each example takes milliseconds."""

from __future__ import annotations

import io
from contextlib import redirect_stderr, redirect_stdout
from pathlib import Path
from typing import Any
from unittest import mock

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from quadarm.cli import main
from quadarm.experiments.registry import get_experiment, parameters

NAMES = ("static-arm", "payload", "walk")

_number = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.integers(-(10**12), 10**12).map(str),
    st.sampled_from(["0", "-0", "1e400", "nan", "inf", "-inf", "0x10", "1_000"]),
)
_text = st.text(
    alphabet=st.characters(blacklist_categories=("Cs",), blacklist_characters="\x00"),
    max_size=12,
)
_value = st.one_of(_number, _text, st.sampled_from(["true", "false", "none", "None", "x.toml"]))


@st.composite
def command_lines(draw: st.DrawFn) -> list[str]:
    name = draw(st.sampled_from(NAMES))
    flags = [p.flag for p in parameters(get_experiment(name).Config).values()]
    flags += ["--bogus", "--meshes", "--no-meshes"]
    chosen = draw(st.lists(st.sampled_from(flags), max_size=4, unique=True))
    argv = ["experiment", name]
    for flag in chosen:
        argv.append(flag)
        if draw(st.integers(0, 5)):  # now and then a flag without its value
            argv.append(draw(_value))
    return argv


def _stub_run(out: Path) -> Any:
    def run(experiment: Any, config: Any, out_arg: Any = None, *a: Any, **k: Any) -> dict:
        experiment.build(config)
        return {"out_dir": str(out), "ok": 1.0}

    return run


@settings(
    max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(argv=command_lines())
def test_random_flags_exit_0_or_one_line_2(argv: list[str], tmp_path: Path) -> None:
    err, out = io.StringIO(), io.StringIO()
    with (
        mock.patch("quadarm.experiments.runner.run", _stub_run(tmp_path)),
        redirect_stderr(err),
        redirect_stdout(out),
    ):
        code = main([*argv, "--no-video", "--out", str(tmp_path / "run")])
    text = err.getvalue()
    assert "Traceback" not in text, (argv, text)
    refusals = [row for row in text.splitlines() if not row.startswith("quadarm: deprecated:")]
    if code == 0:
        assert not refusals, (argv, text)
    else:
        assert code == 2, (argv, code, text)
        assert len(refusals) == 1 and refusals[0].startswith("quadarm: error: "), (argv, text)


def test_valid_flags_pass_the_stub(tmp_path: Path) -> None:
    """The stub accepts a valid line (so the fuzz test sees both outcomes)."""
    with (
        mock.patch("quadarm.experiments.runner.run", _stub_run(tmp_path)),
        redirect_stdout(io.StringIO()),
    ):
        assert main(["experiment", "walk", "--seed", "3", "--no-video"]) == 0


# ---------------------------------------------------------------------- --config files
_KEYS = st.sampled_from(
    ["seed", "duration_s", "speed_mps", "arm_motion", "payload_kg", "estimate_payload", "nope"]
)
_TABLES = st.sampled_from(["", "setup", "setup.plant", "setup.plant.faults", "gait", "x.y"])
_SUBKEYS = st.sampled_from(
    ["robot", "world", "floor_friction", "dt", "push", "sensor_delay_s", "foot_friction_lf",
     "joint_failure", "payload_drop_time_s", "speed_mps", "pushes", "meshes", "zzz"]
)  # fmt: skip
_TOML_VALUE = st.one_of(
    st.booleans().map(lambda b: "true" if b else "false"),
    st.integers(-(10**6), 10**6).map(str),
    st.floats(allow_nan=False, allow_infinity=False).map(repr),
    st.sampled_from(["nan", "inf", "-inf", "1e400", "-0.0", "0.0"]),
    _text.map(lambda s: '"' + s.replace("\\", "\\\\").replace('"', '\\"') + '"'),
    st.sampled_from(['"none"', "[]", "[1, 2, 3]", '["a"]', "{a = 1}", '"1.0:0,50,0:0.1"']),
)


@st.composite
def config_files(draw: st.DrawFn) -> str:
    """TOML text (usually valid TOML) with known and unknown keys and values of any type."""
    keys = draw(st.lists(_KEYS, max_size=2, unique=True))
    lines = [f"{k} = {draw(_TOML_VALUE)}" for k in keys]
    for table in draw(st.lists(_TABLES, max_size=2, unique=True)):
        if table:
            lines.append(f"[{table}]")
        keys = draw(st.lists(_SUBKEYS, max_size=3, unique=True))
        lines += [f"{k} = {draw(_TOML_VALUE)}" for k in keys]
    if draw(st.integers(0, 9)) == 0:
        lines.append(draw(_text))  # now and then not TOML at all
    return "\n".join(lines) + "\n"


@settings(
    max_examples=120, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(text=config_files(), name=st.sampled_from(NAMES))
def test_random_config_files_exit_0_or_one_line_2(text: str, name: str, tmp_path: Path) -> None:
    path = tmp_path / "fuzz.toml"
    path.write_text(text)
    err, out = io.StringIO(), io.StringIO()
    with (
        mock.patch("quadarm.experiments.runner.run", _stub_run(tmp_path)),
        redirect_stderr(err),
        redirect_stdout(out),
    ):
        code = main(["experiment", name, "--config", str(path), "--out", str(tmp_path / "r")])
    stderr = err.getvalue()
    assert "Traceback" not in stderr, (text, stderr)
    if code != 0:
        lines = stderr.strip().splitlines()
        assert code == 2, (text, code, stderr)
        assert len(lines) == 1 and lines[0].startswith("quadarm: error: "), (text, stderr)
