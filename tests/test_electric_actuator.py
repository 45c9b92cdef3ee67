"""The electric gear-motor model against closed forms, the actuator factory, the hydraulic loop
unchanged, and the drive data against the example-robot-data URDFs."""

from __future__ import annotations

import dataclasses
import xml.etree.ElementTree as ET
from importlib import metadata
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from scipy.linalg import expm

from quadarm.errors import ConfigError, UnknownNameError
from quadarm.robots.actuator_data import (
    ACTUATORS,
    HYDRAULIC,
    GearMotorSpec,
    get_actuators,
)
from quadarm.sim.actuators import (
    CompositeActuator,
    HydraulicTorqueLoop,
    TorqueActuator,
    joint_armature,
    joint_friction,
    make_actuator,
)
from quadarm.sim.config import ActuatorConfig, ElectricActuatorConfig, PlantConfig
from quadarm.sim.electric import GearMotorActuator

DT = 1e-3


def _spec(**kw: float) -> GearMotorSpec:
    base = dict(peak_torque=20.0, no_load_speed=30.0, gear_ratio=6.0, rotor_inertia=1e-4)
    base.update(kw)
    return GearMotorSpec(**base)  # type: ignore[arg-type]


def _motor(n: int = 1, **kw: float) -> GearMotorActuator:
    spec = _spec(**kw)
    return GearMotorActuator([spec] * n, np.full(n, spec.peak_torque), DT)


# ------------------------------------------------------------------ the current loop
@pytest.mark.parametrize("bandwidth", [5.0, 50.0, 300.0])
def test_current_loop_step_is_first_order(bandwidth: float) -> None:
    act = _motor(2, current_bandwidth_hz=bandwidth)
    alpha = 1 - np.exp(-2 * np.pi * bandwidth * DT)
    u = np.array([10.0, -4.0])
    out = np.array([act.update(u, np.zeros(2)).copy() for _ in range(200)])
    k = np.arange(1, 201)
    y = 1 - (1 - alpha) ** k  # closed form of τ[k] = τ[k−1] + α(u − τ[k−1]), τ[0] = 0
    assert np.allclose(out, np.outer(y, u), rtol=0, atol=1e-12)
    # the continuous lag sampled: 1 − exp(−2π f t) at t = k·T_s, the same numbers
    assert np.allclose(y, 1 - np.exp(-2 * np.pi * bandwidth * k * DT), rtol=0, atol=1e-12)


def test_delay_shifts_the_step_per_joint() -> None:
    specs = [_spec(delay_s=0.0), _spec(delay_s=2e-3), _spec(delay_s=5e-3)]
    act = GearMotorActuator(specs, np.full(3, 20.0), DT)
    alpha = act.alpha[0]
    out = np.array([act.update(np.full(3, 8.0)).copy() for _ in range(40)])
    k = np.arange(1, 41)
    for j, d in enumerate((0, 2, 5)):
        y = np.where(k > d, 1 - (1 - alpha) ** np.clip(k - d, 0, None), 0.0)
        assert np.allclose(out[:, j], 8.0 * y, rtol=0, atol=1e-12)
    # the config's delay overrides every joint's
    act = GearMotorActuator(specs, np.full(3, 20.0), DT, ElectricActuatorConfig(delay_s=1e-3))
    assert act.delay_steps.tolist() == [1, 1, 1]


def test_command_saturates_at_the_peak() -> None:
    act = _motor(1, current_bandwidth_hz=1e4)
    out = [act.update(np.array([50.0]), np.zeros(1))[0] for _ in range(20)]
    assert out[-1] == 20.0 and max(out) == 20.0


# ------------------------------------------------------------------ torque–speed envelope
@pytest.mark.parametrize("speed", [0.0, 3.0, 7.5, 15.0, 29.0, 30.0, 45.0])
def test_motoring_torque_on_the_linear_envelope(speed: float) -> None:
    act = _motor(2, current_bandwidth_hz=2000.0)  # τ_peak 20 Nm, ω0 30 rad/s
    qd = np.array([speed, -speed])
    for _ in range(50):
        out = act.update(np.array([100.0, -100.0]), qd)
    expected = 20.0 * max(0.0, 1 - speed / 30.0)
    assert out[0] == pytest.approx(expected, abs=1e-12)
    assert out[1] == pytest.approx(-expected, abs=1e-12)
    if speed >= 30.0:
        assert out[0] == 0.0 and out[1] == 0.0


def test_braking_allows_the_peak_even_above_no_load_speed() -> None:
    act = _motor(3, current_bandwidth_hz=2000.0)
    qd = np.array([10.0, 40.0, -25.0])
    for _ in range(50):
        out = act.update(np.array([-100.0, -100.0, 100.0]), qd)
    assert np.array_equal(out, [-20.0, -20.0, 20.0])
    # without regenerative braking the motoring envelope applies there too
    spec = _spec(current_bandwidth_hz=2000.0)
    cfg = ElectricActuatorConfig(braking_at_peak=False)
    act = GearMotorActuator([spec] * 3, np.full(3, 20.0), DT, cfg)
    for _ in range(50):
        out = act.update(np.array([-100.0, -100.0, 100.0]), qd)
    assert np.allclose(out, [-20 * (1 - 10 / 30), 0.0, 20 * (1 - 25 / 30)], rtol=0, atol=1e-12)


def test_no_speed_limit_without_velocities_or_when_switched_off() -> None:
    act = _motor(1, current_bandwidth_hz=2000.0)
    for _ in range(50):
        out = act.update(np.array([100.0]))
    assert out[0] == 20.0
    spec = _spec(current_bandwidth_hz=2000.0)
    cfg = ElectricActuatorConfig(torque_speed_limit=False)
    act = GearMotorActuator([spec], np.array([20.0]), DT, cfg)
    for _ in range(50):
        out = act.update(np.array([100.0]), np.array([29.0]))
    assert out[0] == 20.0
    ideal = GearMotorActuator([spec], np.array([20.0]), DT, ElectricActuatorConfig(enabled=False))
    assert ideal.update(np.array([12.0]), np.array([29.0]))[0] == 12.0
    assert ideal.update(np.array([-70.0]))[0] == -20.0


def _random_gear_motors(rng: np.random.Generator, n: int) -> list[GearMotorSpec]:
    """``n`` gear motors of random peak torque, speed, gear, rotor, bandwidth and delay."""
    return [
        GearMotorSpec(
            peak_torque=float(rng.uniform(5, 150)),
            no_load_speed=float(rng.uniform(1, 40)),
            gear_ratio=float(rng.uniform(1, 160)),
            rotor_inertia=float(rng.uniform(0, 1e-4)),
            current_bandwidth_hz=float(rng.uniform(20, 2000)),
            delay_s=float(rng.integers(0, 4)) * DT,
        )
        for _ in range(n)
    ]


def test_vectorised_matches_a_scalar_reference_for_many_joints() -> None:
    rng = np.random.default_rng(3)
    n, steps = 300, 60
    specs = _random_gear_motors(rng, n)
    effort = np.array([s.peak_torque for s in specs])
    act = GearMotorActuator(specs, effort, DT)
    cmds = rng.uniform(-1.5, 1.5, (steps, n)) * effort
    qds = rng.uniform(-1.2, 1.2, (steps, n)) * np.array([s.no_load_speed for s in specs])
    out = np.array([act.update(cmds[k], qds[k]).copy() for k in range(steps)])
    for j, s in enumerate(specs):  # one joint at a time, scalar arithmetic
        a = 1 - np.exp(-2 * np.pi * s.current_bandwidth_hz * DT)
        d = round(s.delay_s / DT)
        tau = 0.0
        for k in range(steps):
            u = cmds[k - d, j] if k >= d else 0.0
            u = min(max(u, -s.peak_torque), s.peak_torque)
            tau = tau + a * (u - tau)
            w = qds[k, j]
            avail = s.peak_torque * max(0.0, 1 - abs(w) / s.no_load_speed)
            hi = avail if w > 0 else s.peak_torque
            lo = -avail if w < 0 else -s.peak_torque
            tau = min(max(tau, lo), hi)
            assert out[k, j] == pytest.approx(tau, rel=1e-12, abs=1e-12)


def test_reset_returns_to_a_steady_state() -> None:
    act = _motor(2, delay_s=3e-3)
    for _ in range(30):
        act.update(np.array([15.0, -9.0]), np.array([1.0, -1.0]))
    act.reset(np.array([5.0, 40.0]))
    assert np.array_equal(act.output, [5.0, 20.0])
    out = act.update(np.array([5.0, 20.0]), np.zeros(2))  # delayed commands are the reset value
    assert np.allclose(out, [5.0, 20.0], rtol=0, atol=1e-12)
    act.reset()
    assert np.array_equal(act.output, [0.0, 0.0])
    assert np.array_equal(act.update(np.array([7.0, 7.0]), np.zeros(2)), [0.0, 0.0])  # 3 ms late


# ------------------------------------------------------------------ joint properties
def test_armature_is_ratio_squared_times_rotor() -> None:
    go1 = get_actuators("go1")
    specs = go1.drives(["hip", "thigh", "calf"])
    act = GearMotorActuator(specs, np.array([23.7, 23.7, 35.55]), DT)  # type: ignore[arg-type]
    expected = np.array([6.33**2, 6.33**2, (6.33 * 1.5) ** 2]) * 1.11842e-4
    assert np.allclose(act.armature(), expected, rtol=1e-15, atol=0)
    assert act.armature()[0] == pytest.approx(0.004481, rel=1e-4)  # 40.07 × 1.11842e-4
    for part in ACTUATORS.values():
        for spec in part.roles.values():
            assert isinstance(spec, GearMotorSpec)
            assert spec.armature == spec.gear_ratio**2 * spec.rotor_inertia


def test_friction_opposes_motion() -> None:
    qd = np.array([-3.0, -1e-6, 0.0, 1e-6, 2.0])
    act = GearMotorActuator([_spec(coulomb=0.7, viscous=0.05)] * 5, np.full(5, 20.0), DT)
    f = act.friction_torque(qd)
    assert np.all(f * qd <= 0) and f[2] == 0.0
    assert np.allclose(np.abs(f), 0.7 * (qd != 0) + 0.05 * np.abs(qd), rtol=0, atol=1e-15)
    c, b = act.friction()
    assert np.array_equal(c, np.full(5, 0.7)) and np.array_equal(b, np.full(5, 0.05))


# ------------------------------------------------------------------ the hydraulic loop unchanged
def _hydraulic_reference(effort: np.ndarray, cfg: ActuatorConfig, cmds: np.ndarray) -> np.ndarray:
    """The hydraulic loop's formula as it was before electric drives were added."""
    w = 2 * np.pi * cfg.bandwidth_hz
    big = np.zeros((3, 3))
    big[:2, :2] = np.array([[0.0, 1.0], [-(w**2), -2 * cfg.zeta * w]]) * DT
    big[:2, 2] = np.array([0.0, w**2]) * DT
    E = expm(big)
    d = round(cfg.delay_s / DT)
    buf = np.zeros((max(d, 1), effort.size))
    head, tau, tau_dot, outs = 0, np.zeros(effort.size), np.zeros(effort.size), []
    for c in cmds:
        if d > 0:
            u = buf[head].copy()
            buf[head] = c
            head = (head + 1) % d
        else:
            u = c
        t = E[0, 0] * tau + E[0, 1] * tau_dot + E[0, 2] * u
        tau_dot = E[1, 0] * tau + E[1, 1] * tau_dot + E[1, 2] * u
        tau = np.clip(t, -effort, effort)
        outs.append(tau.copy())
    return np.array(outs)


@pytest.mark.parametrize("cfg", [ActuatorConfig(), ActuatorConfig(delay_s=0.0, zeta=1.1)])
def test_hydraulic_loop_is_bit_identical(cfg: ActuatorConfig) -> None:
    rng = np.random.default_rng(7)
    effort = np.array([120.0, 150.0, 150.0, 60.0])
    cmds = rng.uniform(-200, 200, (300, 4))
    ref = _hydraulic_reference(effort, cfg, cmds)
    loop = HydraulicTorqueLoop(effort, DT, cfg)
    assert np.array_equal(np.array([loop.update(c).copy() for c in cmds]), ref)
    made = make_actuator([HYDRAULIC] * 4, effort, DT, cfg)
    assert type(made) is HydraulicTorqueLoop
    qd = rng.normal(size=4)
    assert np.array_equal(np.array([made.update(c, qd).copy() for c in cmds]), ref)


# ------------------------------------------------------------------ the factory
def test_factory_builds_the_right_model_and_mixes_kinds() -> None:
    z1 = get_actuators("z1").drives(range(1, 7))
    effort = np.array([150.0, 150.0, 30.0, 60.0, 30.0, 30.0, 30.0, 30.0])  # HyQ HFE ×2, Z1
    assert isinstance(make_actuator(z1, effort[2:], DT), GearMotorActuator)
    mixed = make_actuator([HYDRAULIC, HYDRAULIC, *z1], effort, DT)
    assert isinstance(mixed, CompositeActuator)
    for act in (mixed, HydraulicTorqueLoop(effort, DT, ActuatorConfig())):
        assert isinstance(act, TorqueActuator)
    alone_h = HydraulicTorqueLoop(effort[:2], DT, ActuatorConfig())
    alone_e = GearMotorActuator(z1, effort[2:], DT)  # type: ignore[arg-type]
    rng = np.random.default_rng(1)
    for _ in range(50):
        u, qd = rng.uniform(-80, 80, 8), rng.uniform(-3, 3, 8)
        out = mixed.update(u, qd)
        assert np.array_equal(out[:2], alone_h.update(u[:2], qd[:2]))
        assert np.array_equal(out[2:], alone_e.update(u[2:], qd[2:]))
    mixed.reset(np.full(8, 10.0))
    assert np.array_equal(mixed.output, np.full(8, 10.0))
    with pytest.raises(ConfigError, match="joint drives for 8"):
        make_actuator(z1, effort, DT)
    with pytest.raises(ConfigError, match="joint drive 'hydraulic' is unknown"):
        make_actuator(["hydraulic"] * 8, effort, DT)  # type: ignore[list-item]


def test_scene_helpers_fill_hydraulic_joints_with_the_plant_values() -> None:
    drives = [HYDRAULIC, *get_actuators("panda").drives(["1", "7"])]
    assert np.allclose(joint_armature(drives, 0.01), [0.01, 100**2 * 1e-5, 100**2 * 2.5e-6])
    c, b = joint_friction(drives, np.array([2.0, 2.0, 2.0]), 0.5)
    assert np.allclose(c, [2.0, 0.54615 / 2, 0.56489 / 2]) and np.allclose(b, [0.5, 0.0, 0.0])


def test_plant_config_ideal_switches_the_electric_model_off() -> None:
    assert PlantConfig().electric == ElectricActuatorConfig()
    assert not PlantConfig.ideal().electric.enabled


# ------------------------------------------------------------------ the data
def _erd_file(relative: str) -> Path:
    dist = metadata.distribution("example-robot-data")
    for f in dist.files or ():
        if str(f).endswith(relative):
            return Path(str(dist.locate_file(f)))
    raise FileNotFoundError(relative)


def _leg(leg: str) -> list[str]:
    return [f"{leg}_{role}_joint" for role in ("hip", "thigh", "calf")]


_UR5_JOINTS = ["shoulder_pan", "shoulder_lift", "elbow", "wrist_1", "wrist_2", "wrist_3"]
#: part → (URDF in example-robot-data, joints to check, whether ω0 is the URDF's velocity)
_URDFS = {
    "b1": ("b1_description/urdf/b1.urdf", _leg("FR"), True),
    "go2": ("go2_description/urdf/go2.urdf", _leg("RL"), True),
    "go1": ("go1_description/urdf/go1.urdf", _leg("FL"), True),
    "a1": ("a1_description/urdf/a1.urdf", _leg("RR"), True),
    "z1": ("z1_description/urdf/z1.urdf", [f"joint{i}" for i in range(1, 7)], True),
    "anymal": ("anymal_b_simple_description/robots/anymal.urdf", ["LF_HAA", "RH_KFE"], False),
    "anymal_c": ("anymal_c_simple_description/urdf/anymal.urdf", ["LF_HAA", "RF_KFE"], True),
    "kinova": (
        "kinova_description/robots/kinova.urdf",
        [f"j2s6s200_joint_{i}" for i in range(1, 7)],
        True,
    ),
    "panda": ("panda_description/urdf/panda.urdf", [f"panda_joint{i}" for i in range(1, 8)], True),
    "ur5": ("ur_description/urdf/ur5_robot.urdf", [f"{j}_joint" for j in _UR5_JOINTS], True),
}


@pytest.mark.parametrize("part", list(_URDFS))
def test_peak_torques_are_the_urdf_efforts(part: str) -> None:
    path, joints, speed_from_urdf = _URDFS[part]
    root = ET.parse(_erd_file(path)).getroot()
    limits = {j.get("name"): j.find("limit") for j in root.iter("joint") if j.get("type")}
    drives = get_actuators(part).drives_for_joints(joints)
    for name, spec in zip(joints, drives, strict=True):
        assert isinstance(spec, GearMotorSpec)
        limit = limits[name]
        assert limit is not None
        assert spec.peak_torque == float(limit.get("effort", "nan")), name
        if speed_from_urdf:
            assert spec.no_load_speed == pytest.approx(
                float(limit.get("velocity", "nan")), rel=1e-9
            )


def test_every_set_has_sources_and_valid_estimate_names() -> None:
    assert set(ACTUATORS) >= {"b1", "go2", "go1", "a1", "z1", "anymal", "anymal_c", "kinova"}
    assert get_actuators("hyq").kind == "hydraulic" and get_actuators("hyarm").drive(3) is HYDRAULIC
    fields = {f.name for f in dataclasses.fields(GearMotorSpec)}
    for part in ACTUATORS.values():
        for spec in part.roles.values():
            assert isinstance(spec, GearMotorSpec) and spec.source
            assert set(spec.estimated) <= fields


def test_bad_names_and_values_raise_one_line_errors() -> None:
    with pytest.raises(UnknownNameError, match="actuator set 'spot' is unknown; valid: b1, go2"):
        get_actuators("spot")
    with pytest.raises(UnknownNameError, match="joint role 'knee' of Unitree B1 is unknown"):
        get_actuators("b1").drive("knee")
    with pytest.raises(UnknownNameError, match="matches no single role"):
        get_actuators("go2").role_of("FR_foot_fixed")
    with pytest.raises(ConfigError, match=r"no_load_speed=0\.0 rad/s must be a finite positive"):
        _spec(no_load_speed=0.0)
    with pytest.raises(ConfigError, match="estimated field 'speed' is not a field"):
        GearMotorSpec(1.0, 1.0, 1.0, 0.0, estimated=("speed",))
    with pytest.raises(ConfigError, match=r"electric\.delay_s=0\.1 s is out of range"):
        ElectricActuatorConfig(delay_s=0.1)
    with pytest.raises(ConfigError, match="2 gear-motor specs for 3 joints"):
        GearMotorActuator([_spec()] * 2, np.ones(3), DT)


@pytest.mark.parametrize(
    "cfg",
    [
        ElectricActuatorConfig(),
        ElectricActuatorConfig(braking_at_peak=False),
        ElectricActuatorConfig(torque_speed_limit=False),
        ElectricActuatorConfig(delay_s=0.0),  # no delay line
        ElectricActuatorConfig(delay_s=3e-3),
    ],
    ids=["default", "motoring-envelope-braking", "no-envelope", "no-delay", "delay-3"],
)
def test_compiled_apply_gives_the_numpy_updates_bits(cfg: ElectricActuatorConfig) -> None:
    """``apply_into`` (one compiled call: the update and the write into the controls) against
    :meth:`GearMotorActuator.update` and NumPy's write, to the last bit, on two actuators fed
    the same commands beyond the peak and velocities beyond the no-load speed (both signs,
    zeros of both signs, exactly the no-load speed), then a NaN velocity; a command of
    another length or dtype takes no compiled step."""
    rng = np.random.default_rng(11)
    n = 40
    specs = _random_gear_motors(rng, n)
    effort = np.array([s.peak_torque for s in specs])
    w0 = np.array([s.no_load_speed for s in specs])
    fast, ref = (GearMotorActuator(specs, effort, DT, cfg) for _ in range(2))
    tau0 = rng.uniform(-0.5, 0.5, n) * effort
    for a in (fast, ref):
        a.reset(tau0)
    m = 2 * n + 5  # MuJoCo-like arrays: the joints' entries at scattered indices
    u_idx, v_idx = rng.permutation(m)[:n], rng.permutation(m)[:n]
    ctrl_fast, ctrl_ref = np.zeros(m), np.zeros(m)
    qvel = np.zeros(m)
    torque_error = rng.normal(0.0, 0.5, n)
    clipped = 0
    for k in range(400):
        command = rng.uniform(-1.6, 1.6, n) * effort
        qd = rng.uniform(-1.3, 1.3, n) * w0
        qd[:4] = (0.0, -0.0, w0[2], -w0[3])
        if k == 399:
            qd[5] = np.nan
        qvel[v_idx] = qd
        assert fast.apply_into(command, ctrl_fast, u_idx, torque_error, qvel, v_idx)
        out = ref.update(command, qvel[v_idx])
        ctrl_ref[u_idx] = out - torque_error
        for name in ("output", "tau", "_buffer", "_head"):
            np.testing.assert_array_equal(
                getattr(fast, name).view(np.int64), getattr(ref, name).view(np.int64), name
            )  # the bits (a NaN's too; -0.0 is not 0.0)
        np.testing.assert_array_equal(ctrl_fast.view(np.int64), ctrl_ref.view(np.int64))
        lo, hi = ref.torque_limits(qvel[v_idx])
        clipped += int(np.sum((out == lo) | (out == hi)))
    # the limits were reached on many joints and ticks (without the envelope only the peak
    # bounds the lagged torque, which the lag reaches less often)
    assert clipped > (100 if cfg.torque_speed_limit else 10)
    # the NaN velocity reached the output through the envelope (without it, nothing reads q̇)
    assert bool(np.isnan(fast.output[5])) == cfg.torque_speed_limit
    assert not fast.apply_into(np.zeros(n + 1), ctrl_fast, u_idx, torque_error, qvel, v_idx)
    assert not fast.apply_into(np.zeros(n, np.float32), ctrl_fast, u_idx, torque_error, qvel, v_idx)
    ideal = GearMotorActuator(specs, effort, DT, ElectricActuatorConfig(enabled=False))
    assert not ideal.apply_into(np.zeros(n), ctrl_fast, u_idx, torque_error, qvel, v_idx)


def _count_compiled(actuator: Any) -> tuple[list[int], Any]:
    """Wrap ``actuator.apply_into`` to count the ticks it did (``[count]``, updated in
    place); returns the count and the unwrapped method."""
    calls = [0]
    apply_into = actuator.apply_into

    def counted(*args):  # type: ignore[no-untyped-def]
        done = apply_into(*args)
        calls[0] += int(done)
        return done

    actuator.apply_into = counted
    return calls, apply_into


def _electric_robots() -> list[str]:
    """The registered robots whose every joint is electric (a gear-motor model alone)."""
    from conftest import ROBOTS
    from quadarm.robots.description import build_description

    kinds = {r: set(build_description(None, robot=r).actuators.values()) - {"none"} for r in ROBOTS}
    return [r for r, k in kinds.items() if k == {"electric"}]


@pytest.mark.parametrize("robot", _electric_robots())
def test_the_plants_compiled_apply_for_gear_motors(robot: str) -> None:
    """``Plant.apply`` on every registered all-electric robot with the compiled apply against
    the Python path (``compiled_apply`` off) on two plants fed the same commands and joint
    velocities: the same outputs, model states and MuJoCo controls to the bit, every tick
    through the compiled call."""
    from quadarm.robots.description import build_description
    from quadarm.sim.plant import Plant

    desc = build_description(None, robot=robot)
    plants = [Plant(desc), Plant(desc)]
    plants[1].compiled_apply = False
    assert isinstance(plants[0].actuator, GearMotorActuator)
    rng = np.random.default_rng(5)
    for p in plants:
        p.torque_error = np.linspace(-1.0, 1.0, p.n)
    calls, _ = _count_compiled(plants[0].actuator)
    w0 = plants[0].actuator.no_load_speed
    for _ in range(300):
        command = rng.normal(0.0, 1.2, plants[0].n) * plants[0].effort
        qd = rng.uniform(-1.2, 1.2, plants[0].n) * w0
        for p in plants:
            p.data.qvel[p.map.mj_v_idx] = qd
        got, want = (p.apply(command.copy()) for p in plants)
        np.testing.assert_array_equal(got, want)
        np.testing.assert_array_equal(plants[0].data.ctrl, plants[1].data.ctrl)
        a, b = plants[0].actuator, plants[1].actuator
        for name in ("tau", "_buffer", "_head"):
            np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)
    assert calls[0] == 300


def _mixed_robot() -> str:
    """The first composition of a hydraulic base and an electric arm (or the other way)."""
    from quadarm.robots.description import build_description
    from quadarm.robots.registry import robot_names

    for name in robot_names():
        if "+" in name:
            kinds = set(build_description(None, robot=name).actuators.values())
            if kinds == {"hydraulic", "electric"}:
                return name
    raise AssertionError("no composition mixes hydraulic and electric drives")


def test_the_plants_compiled_apply_for_a_mixed_robot() -> None:
    """``Plant.apply`` with a :class:`CompositeActuator` (a hydraulic loop and gear motors)
    through its one compiled call against the Python path (each part's NumPy update, then
    NumPy's write): the same outputs, both parts' states and MuJoCo controls to the bit, every
    tick through the compiled call; a command of another length or dtype takes none."""
    from quadarm.robots.description import build_description
    from quadarm.sim.plant import Plant

    desc = build_description(None, robot=_mixed_robot())
    plants = [Plant(desc), Plant(desc)]
    plants[1].compiled_apply = False
    composite = plants[0].actuator
    assert isinstance(composite, CompositeActuator)
    rng = np.random.default_rng(8)
    for p in plants:
        p.torque_error = np.linspace(-1.0, 1.0, p.n)
    calls, apply_into = _count_compiled(composite)
    for _ in range(300):
        command = rng.normal(0.0, 1.2, plants[0].n) * plants[0].effort
        qd = rng.normal(0.0, 4.0, plants[0].n)
        for p in plants:
            p.data.qvel[p.map.mj_v_idx] = qd
        got, want = (p.apply(command.copy()) for p in plants)
        np.testing.assert_array_equal(got, want)
        np.testing.assert_array_equal(plants[0].data.ctrl, plants[1].data.ctrl)
        for (_, a), (_, b) in zip(composite.parts, plants[1].actuator.parts, strict=True):
            for name in ("tau", "_buffer", "_head", "output"):
                np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)
    assert calls[0] == 300
    p = plants[0]
    args = (p.data.ctrl, p.map.mj_u_idx, p.torque_error, p.data.qvel, p.map.mj_v_idx)
    assert not apply_into(np.zeros(p.n + 1), *args)  # nothing done: the Python path's
    assert not apply_into(np.zeros(p.n, np.float32), *args)
    # one value for every joint: the Python path broadcasts it, as a single model's update does
    got, want = (q.apply(np.full(1, 3.0)) for q in plants)
    np.testing.assert_array_equal(got, want)
    assert calls[0] == 300
