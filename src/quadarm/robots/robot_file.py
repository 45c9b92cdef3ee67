"""Robot files: a legged manipulator described in TOML, with no code.

A file names a base and an arm — registry parts or URDF files — and optionally the mount, the
home pose and overrides of derived values::

    name = "go1+kinova"                  # optional (default: the file's stem)
    base = "go1"                         # a base of `quadarm robots`, or a [base] table
    arm = "kinova"                       # an arm, or an [arm] table
    [mount]                              # optional (default: the base's front of the trunk, top)
    xyz = [0.12, 0.0, 0.057]             # arm base in the trunk frame [m]
    rpy = [0.0, 0.0, 0.0]                # [rad]
    [home]                               # optional: joint → angle [rad], over the derived pose
    arm_j2s6s200_joint_2 = 2.5
    [overrides]
    rated_payload_kg = 1.0               # the arm's rated payload [kg]

A base from a URDF: ``[base]`` with ``urdf`` (path), ``trunk_link``, ``leg_joints`` (LF RF LH
RH → [HAA, HFE, KFE]), ``feet`` (LF … → link), ``foot_radius`` [m], ``trunk_box`` [m],
``mount_xyz`` [m], optional ``standing`` (joint → angle seeding the standing pose), ``actuator``
(``electric`` | ``hydraulic``). An arm from a URDF: ``[arm]`` with ``urdf``, ``base_link``,
``joints``, ``tool_link``, optional ``tool_xyz`` [m], ``rated_payload_kg`` [kg].
Every key is checked: an unknown key, a wrong type (a boolean is not a number) or a missing
file ends with one line; the arm base must lie outside the trunk's collision box and within
0.25 m of it (:func:`~quadarm.robots.mounts.check_placement`).
"""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Any

from quadarm.errors import ConfigError
from quadarm.robots.mounts import Mount
from quadarm.robots.parts import ARMS, BASES, LEGS, ArmSpec, BaseSpec

_TOP = {"name", "base", "arm", "mount", "home", "overrides"}
_BASE_KEYS = {
    "urdf", "trunk_link", "leg_joints", "feet", "foot_radius", "trunk_box", "mount_xyz",
    "standing", "actuator", "imu_link", "title",
}  # fmt: skip
_ARM_KEYS = {"urdf", "base_link", "joints", "tool_link", "tool_xyz", "rated_payload_kg", "title"}
_OVERRIDES = {"rated_payload_kg"}


def _err(path: Path, msg: str) -> ConfigError:
    return ConfigError(f"robot file {str(path)!r}: {msg}")


def _num(path: Path, key: str, value: Any, lo: float, hi: float) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise _err(path, f"{key}={value!r} must be a number")
    if not (lo <= float(value) <= hi):
        raise _err(path, f"{key}={value!r} is out of range; valid: {lo:g} … {hi:g}")
    return float(value)


def _vec3(path: Path, key: str, value: Any, bound: float) -> tuple[float, float, float]:
    if not isinstance(value, list) or len(value) != 3:
        raise _err(path, f"{key}={value!r} must be 3 numbers")
    x, y, z = (_num(path, f"{key}[{i}]", v, -bound, bound) for i, v in enumerate(value))
    return (x, y, z)


def _str(path: Path, key: str, value: Any) -> str:
    if not isinstance(value, str) or not value:
        raise _err(path, f"{key}={value!r} must be a non-empty string")
    return value


def _file(path: Path, key: str, value: Any) -> str:
    p = Path(_str(path, key, value)).expanduser()
    if not p.is_absolute():
        p = (path.parent / p).resolve()
    if not p.exists():
        raise _err(path, f"{key}: file {str(p)!r} is missing")
    return str(p)


def _unknown(path: Path, table: str, data: dict[str, Any], valid: set[str]) -> None:
    bad = sorted(set(data) - valid)
    if bad:
        raise _err(path, f"unknown key {bad[0]!r} in {table}; valid: {', '.join(sorted(valid))}")


def _base(path: Path, raw: Any) -> tuple[BaseSpec, dict[str, float]]:
    if isinstance(raw, str):
        if raw not in BASES:
            raise _err(path, f"unknown base {raw!r}; valid: {', '.join(BASES)} or a [base] table")
        return BASES[raw], {}
    if not isinstance(raw, dict):
        raise _err(path, f"base={raw!r} must be a base name or a table")
    _unknown(path, "[base]", raw, _BASE_KEYS)
    for key in ("urdf", "trunk_link", "leg_joints", "feet", "foot_radius", "trunk_box"):
        if key not in raw:
            raise _err(path, f"[base] needs {key!r}")
    legs = raw["leg_joints"]
    feet = raw["feet"]
    if not isinstance(legs, dict) or sorted(legs) != sorted(LEGS):
        raise _err(path, f"[base] leg_joints needs the legs {', '.join(LEGS)}")
    if not isinstance(feet, dict) or sorted(feet) != sorted(LEGS):
        raise _err(path, f"[base] feet needs the legs {', '.join(LEGS)}")
    leg_joints: dict[str, tuple[str, str, str]] = {}
    for leg in LEGS:
        names = legs[leg]
        if not isinstance(names, list) or len(names) != 3:
            raise _err(path, f"[base] leg_joints.{leg} must be 3 joint names (HAA, HFE, KFE)")
        a, b, c = (_str(path, f"leg_joints.{leg}", n) for n in names)
        leg_joints[leg] = (a, b, c)
    actuator = raw.get("actuator", "electric")
    if actuator not in ("electric", "hydraulic"):
        raise _err(path, f"actuator={actuator!r}; valid: electric, hydraulic")
    standing = raw.get("standing", {})
    if not isinstance(standing, dict):
        raise _err(path, "[base] standing must be a table joint = angle")
    seed = {k: _num(path, f"standing.{k}", v, -10.0, 10.0) for k, v in standing.items()}
    spec = BaseSpec(
        name=path.stem,
        title=_str(path, "title", raw.get("title", path.stem)),
        urdf=_file(path, "urdf", raw["urdf"]),
        srdf="",
        standing_state="",
        trunk_link=_str(path, "trunk_link", raw["trunk_link"]),
        leg_joints=leg_joints,
        feet={leg: _str(path, f"feet.{leg}", feet[leg]) for leg in LEGS},
        foot_radius=_num(path, "foot_radius", raw["foot_radius"], 1e-3, 0.2),
        trunk_box=_vec3(path, "trunk_box", raw["trunk_box"], 3.0),
        mount_xyz=_vec3(path, "mount_xyz", raw.get("mount_xyz", [0.0, 0.0, 0.0]), 2.0),
        actuator=actuator,
        imu_link=_str(path, "imu_link", raw["imu_link"]) if "imu_link" in raw else "",
        source=f"robot file {path.name}",
    )
    return spec, seed


def _arm(path: Path, raw: Any) -> ArmSpec:
    if isinstance(raw, str):
        if raw not in ARMS:
            raise _err(path, f"unknown arm {raw!r}; valid: {', '.join(ARMS)} or an [arm] table")
        return ARMS[raw]
    if not isinstance(raw, dict):
        raise _err(path, f"arm={raw!r} must be an arm name or a table")
    _unknown(path, "[arm]", raw, _ARM_KEYS)
    for key in ("urdf", "base_link", "joints", "tool_link", "rated_payload_kg"):
        if key not in raw:
            raise _err(path, f"[arm] needs {key!r}")
    joints = raw["joints"]
    if not isinstance(joints, list) or not joints:
        raise _err(path, "[arm] joints must be a list of joint names")
    return ArmSpec(
        name=path.stem + "_arm",
        title=_str(path, "title", raw.get("title", path.stem + " arm")),
        urdf=_file(path, "urdf", raw["urdf"]),
        base_link=_str(path, "base_link", raw["base_link"]),
        joints=tuple(_str(path, "joints", j) for j in joints),
        tool_link=_str(path, "tool_link", raw["tool_link"]),
        tool_xyz=_vec3(path, "tool_xyz", raw.get("tool_xyz", [0.0, 0.0, 0.0]), 1.0),
        rated_payload_kg=_num(path, "rated_payload_kg", raw["rated_payload_kg"], 0.01, 100.0),
        payload_source=f"robot file {path.name}",
    )


def load_robot_file(path: Path, mount: str | Mount | None = None):  # type: ignore[no-untyped-def]
    """The description a robot file gives (see the module docstring)."""
    from quadarm.robots.compose import compose
    from quadarm.robots.registry import finish

    if not path.exists():
        raise ConfigError(f"robot file {str(path)!r} is missing")
    try:
        data = tomllib.loads(path.read_text())
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
        raise _err(path, f"does not parse: {exc}") from exc
    _unknown(path, "the file", data, _TOP)
    for key in ("base", "arm"):
        if key not in data:
            raise _err(path, f"needs {key!r} (a registry name or a table)")
    base, seed = _base(path, data["base"])
    arm = _arm(path, data["arm"])
    name = _str(path, "name", data.get("name", path.stem))
    if mount is None and "mount" in data:
        m = data["mount"]
        if not isinstance(m, dict):
            raise _err(path, "[mount] must be a table with xyz and rpy")
        _unknown(path, "[mount]", m, {"xyz", "rpy"})
        mount = Mount(
            "file",
            _vec3(path, "mount.xyz", m.get("xyz", list(base.mount_xyz)), 2.0),
            _vec3(path, "mount.rpy", m.get("rpy", [0.0, 0.0, 0.0]), 7.0),
            f"from {path.name}",
        )
    if mount is None or isinstance(mount, str):
        from quadarm.robots.registry import RobotEntry, _mount_for

        entry = RobotEntry(name, base.name, arm.name, "")
        mount = _mount_for(entry, base, arm, mount)
    home = data.get("home", {})
    if not isinstance(home, dict):
        raise _err(path, "[home] must be a table joint = angle")
    home = {k: _num(path, f"home.{k}", v, -10.0, 10.0) for k, v in home.items()}
    overrides = data.get("overrides", {})
    if not isinstance(overrides, dict):
        raise _err(path, "[overrides] must be a table")
    _unknown(path, "[overrides]", overrides, _OVERRIDES)
    if "rated_payload_kg" in overrides:
        _num(path, "rated_payload_kg", overrides["rated_payload_kg"], 0.0, 100.0)
    comp = compose(base, arm, mount)
    known = {j for leg in LEGS for j in comp.leg_joints[leg]} | set(comp.arm_joints)
    for k in home:
        if k not in known:
            raise _err(path, f"[home] joint {k!r} is not a leg or arm joint of the robot")
    return finish(name, comp, base, arm, mount, home, overrides, seed_legs=seed)
