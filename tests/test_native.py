"""The compiled kernels (``quadarm_native``, model/native.py) against the Python path.

Each kernel runs the same Pinocchio algorithms as the bindings' path on the same objects, so
every output must be the Python path's to the bit, and the Data the kernel leaves behind the
same. Where the extension is not built these tests skip, except :func:`test_native_in_use`
under ``QUADARM_REQUIRE_NATIVE=1`` (the Makefile sets it: the tests then cover the kernels).
"""

from __future__ import annotations

import os
import sys
import types

import numpy as np
import pinocchio as pin
import pytest

from conftest import ARM_ROBOTS, ROBOTS
from quadarm.control import state
from quadarm.control.state import StateBuffers, _model_state_py, model_state
from quadarm.errors import ConfigError
from quadarm.estimation.online_payload import OnlinePayloadEstimator
from quadarm.interfaces import Measurement
from quadarm.model import native
from quadarm.model.robot_model import RobotModel
from quadarm.robots.description import build_description

needs_native = pytest.mark.skipif(not native.available(), reason=native.STATUS)
LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


def test_native_in_use() -> None:
    if os.environ.get("QUADARM_REQUIRE_NATIVE") != "1":
        pytest.skip("QUADARM_REQUIRE_NATIVE is not 1")
    assert native.available(), native.STATUS


def _measurement(robot: RobotModel, rng: np.random.Generator) -> Measurement:
    """A random measurement: joints within ±1 rad of home, any orientation, any rates."""
    n = robot.n_joints
    quat = rng.normal(size=4)
    quat /= np.linalg.norm(quat)
    R = pin.Quaternion(quat[3], *quat[:3]).toRotationMatrix()
    q_home = robot.joints_of(robot.home_q())
    return Measurement(
        t=0.0, q=q_home + rng.uniform(-1, 1, n), qd=rng.normal(size=n), tau=rng.normal(size=n),
        p_base_W=rng.normal(size=3), quat_base_xyzw=quat, R_base_to_world=R,
        v_base_W=rng.normal(size=3), w_base_B=rng.normal(size=3),
    )  # fmt: skip


def _same(a: np.ndarray, b: np.ndarray) -> bool:
    return a.shape == b.shape and a.tobytes() == b.tobytes()


@needs_native
@pytest.mark.parametrize("path", ["one-compiled-call", "kernel-run", "buffers"])
@pytest.mark.parametrize("name", ROBOTS)
def test_model_state_kernel_gives_the_python_bits(
    name: str, path: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    """model_state with the C++ kernel, called from compiled code through its C entry point
    (``state.FUSED``) or through its ``run``, and the controller's StateBuffers (the same
    call into arrays made once, by pack), against the bindings' path through payload
    changes: every field and the Data behind it to the bit; the buffers' arrays the same
    ones every tick."""
    monkeypatch.setattr(state, "FUSED", path != "kernel-run")
    desc = build_description(None, robot=name)
    nat, ref = RobotModel(desc), RobotModel(desc)
    ref.state_kernel = None
    buffers = StateBuffers(nat)
    rng = np.random.default_rng(3)
    first = None
    for i in range(40):
        meas = _measurement(nat, rng)
        payload = 0.0 if i % 2 else rng.uniform(0, nat.max_payload_kg)
        nat.set_payload(payload)
        ref.set_payload(payload)
        a = buffers(meas) if path == "buffers" else model_state(nat, meas)
        q, v = ref.qv_from(meas)
        b = _model_state_py(ref, meas, meas.R_base_to_world, q, v)
        for field in ("q", "v", "com_W", "com_vel_W", "R", "w_W", "feet_W", "Jc", "I_G"):
            assert _same(getattr(a, field), getattr(b, field)), (name, i, field)
        assert a.mass == b.mass
        # the Data behind: what later stages read (the hand's Jacobian, the frames)
        assert _same(nat.data.J, ref.data.J)
        for fid in range(nat.model.nframes):
            assert _same(nat.data.oMf[fid].homogeneous, ref.data.oMf[fid].homogeneous)
        if path == "buffers":  # written in place
            if first is None:
                fields = ("q", "v", "com_W", "w_W", "feet_W", "Jc", "I_G")
                first = {f: getattr(a, f) for f in fields}
            assert all(getattr(a, f) is arr for f, arr in first.items())


def test_state_buffers_fall_back_without_the_fused_call(monkeypatch: pytest.MonkeyPatch) -> None:
    """With ``state.FUSED`` off, StateBuffers returns model_state's fresh state (the same
    values as the buffered one)."""
    robot = RobotModel(build_description(None, robot=ROBOTS[0]))
    buffers = StateBuffers(robot)
    meas = _measurement(robot, np.random.default_rng(6))
    packed = buffers(meas)
    kept = {f: getattr(packed, f).copy() for f in ("q", "com_W", "Jc")}
    monkeypatch.setattr(state, "FUSED", False)
    fresh = buffers(meas)
    assert fresh is not buffers.state
    for f, arr in kept.items():
        assert _same(getattr(fresh, f), arr), f


@needs_native
@pytest.mark.parametrize("name", ARM_ROBOTS)
def test_payload_kernel_gives_the_python_bits(name: str) -> None:
    desc = build_description(None, robot=name)
    fused, calls, ref = (OnlinePayloadEstimator(desc, tare=(0.0, 0.02)) for _ in range(3))
    assert fused.fused == (fused.model.desc.n_arm == 6)
    calls.fused = False  # the kernel's run() then the compiled eq. (20), call by call
    ref.fused, ref.kernel = False, None  # Pinocchio's bindings
    robot = RobotModel(desc)  # the measurements' joints (the estimator's model has no legs)
    rng = np.random.default_rng(4)
    for i in range(40):
        meas = _measurement(robot, rng)
        meas.t = 0.001 * i  # through the tare window
        masses = [e.update(e.model, meas) for e in (fused, calls, ref)]
        assert masses[0] == masses[1] == masses[2], (name, i)
        for e in (fused, calls):
            a, b = e.last, ref.last
            assert a is not None and b is not None
            assert _same(a.wrench_W, b.wrench_W) and a.raw_mass_kg == b.raw_mass_kg, (name, i)
            assert a.mass_kg == b.mass_kg and a.sigma_min == b.sigma_min
            assert a.near_singular == b.near_singular
            assert _same(e._J_B, ref._J_B)
            assert e.bias_kg == ref.bias_kg and e.tared == ref.tared


@needs_native
@pytest.mark.parametrize("name", ROBOTS)
def test_gravity_kernel_gives_the_python_bits(name: str) -> None:
    robot = RobotModel(build_description(None, robot=name))
    legs = robot.v_idx[robot.leg_slice]
    kernel = native.gravity_kernel(robot.model, robot.data, legs)
    rng = np.random.default_rng(5)
    for _ in range(40):
        q, _v = robot.qv_from(_measurement(robot, rng))
        g_full, g_legs = np.empty(robot.nv), np.empty(len(legs))
        kernel.run(q, g_full, g_legs)
        ref = pin.computeGeneralizedGravity(robot.model, robot.model.createData(), q)
        assert _same(g_full, ref) and _same(g_legs, ref[legs])


@needs_native
@pytest.mark.parametrize("name", ROBOTS)
def test_payload_point_gives_the_python_bits(name: str) -> None:
    """set_payload through ``PayloadPoint``: the hand joint's inertia (mass, lever, rotational
    inertia) the bindings' ``Inertia`` sum gives, for masses across the model's range, and the
    model state that follows; a bad mass refused with set_payload's message."""
    desc = build_description(None, robot=name)
    nat, ref = RobotModel(desc), RobotModel(desc)
    assert nat.payload_point is not None
    ref.payload_point = None
    j = nat._wfe_joint_id
    free = nat.model.inertias[j].copy()
    rng = np.random.default_rng(9)
    top = nat.max_payload_kg  # 0 on a robot without an arm
    masses = [0.0, *[m for m in (1e-12, 0.5) if m <= top], top, *rng.uniform(0, top, 40), 0.0]
    for mass in masses:
        nat.set_payload(mass)
        ref.set_payload(mass)
        a, b = nat.model.inertias[j], ref.model.inertias[j]
        assert a.mass == b.mass and nat.payload_kg == ref.payload_kg == mass
        assert _same(a.lever, b.lever) and _same(a.inertia, b.inertia)
    meas = _measurement(nat, rng)
    nat.set_payload(0.25 * top)
    ref.set_payload(0.25 * top)
    s_nat, s_ref = model_state(nat, meas), model_state(ref, meas)
    assert _same(s_nat.com_W, s_ref.com_W) and _same(s_nat.I_G, s_ref.I_G)
    assert nat.model.inertias[j].mass == free.mass + 0.25 * top
    with pytest.raises(ConfigError, match="payload mass=nan kg is out of range"):
        nat.set_payload(float("nan"))
    with pytest.raises(ConfigError, match=r"payload mass=-1\.0 kg is out of range"):
        nat.set_payload(-1.0)


@needs_native
def test_kernels_reject_bad_arrays_and_objects() -> None:
    robot = RobotModel(build_description(None, robot="hyq-hyarm"))
    k = robot.state_kernel
    q, v = robot.home_q(), np.zeros(robot.nv)
    nf = len(robot.foot_frame_ids)
    out = [
        np.empty(3),
        np.empty((3, 3)),
        np.empty(3),
        np.empty((nf, 3)),
        np.empty((3 * nf, robot.nv)),
    ]
    with pytest.raises(ValueError, match=r"^q has 3 elements; valid: 25$"):
        k.run(np.zeros(3), v, 1.0, *out)
    with pytest.raises(ValueError, match=r"^Jc has"):
        k.run(q, v, 1.0, *out[:4], np.empty((3, robot.nv)))
    with pytest.raises(
        TypeError
    ):  # not contiguous: refused, never copied (an output would be lost)
        k.run(q, v, 1.0, *out[:4], np.empty((3 * nf, 2 * robot.nv))[:, ::2])
    with pytest.raises(TypeError):  # float32: refused, not converted
        k.run(q.astype(np.float32), v, 1.0, *out)
    with pytest.raises(TypeError, match="not a pinocchio object"):
        native.NATIVE.StateKernel(robot.data, robot.data, robot.foot_frame_ids)
    with pytest.raises(ValueError, match="frame id 9999 out of range"):
        native.NATIVE.StateKernel(robot.model, robot.data, [9999])
    with pytest.raises(ValueError, match="velocity index -1 out of range"):
        native.NATIVE.PayloadKernel(robot.model, robot.data, robot.ee_frame_id, [-1])


def test_load_refuses_another_pinocchio_and_honours_the_switch(monkeypatch) -> None:
    fake = types.SimpleNamespace(API_VERSION=native.API_VERSION, PINOCCHIO_PY_VERSION="0.0.1")
    monkeypatch.setitem(sys.modules, "quadarm_native", fake)
    mod, status = native._load()
    assert mod is None and status.startswith("built for pinocchio 0.0.1, running ")
    stale = types.SimpleNamespace(PINOCCHIO_PY_VERSION=pin.__version__)  # no API_VERSION
    monkeypatch.setitem(sys.modules, "quadarm_native", stale)
    mod, status = native._load()
    assert mod is None and status.startswith("built from another quadarm (interface 1")
    monkeypatch.setitem(sys.modules, "quadarm_native", None)  # import fails
    mod, status = native._load()
    assert mod is None and status.startswith("not installed")
    monkeypatch.setenv(native.ENV, "0")
    mod, status = native._load()
    assert mod is None and status.startswith("off (QUADARM_NATIVE=0)")


@needs_native
@pytest.mark.parametrize("name", ARM_ROBOTS)
def test_arm_kernel_gives_the_python_bits(name: str) -> None:
    from quadarm.control.impedance import ArmKinematics

    desc = build_description(None, robot=name)
    nat, ref = ArmKinematics.from_description(desc), ArmKinematics.from_description(desc)
    assert nat.kernel is not None
    ref.kernel = None
    rng = np.random.default_rng(6)
    for i in range(40):
        q, qd = rng.uniform(-1.5, 1.5, nat.n), rng.normal(size=nat.n)
        for a, b in zip(nat.update(q, qd), ref.update(q, qd), strict=True):
            assert _same(a, b), (name, i)
            # the layout too: the products that use J reach BLAS kernels by it
            assert a.flags.c_contiguous == b.flags.c_contiguous
            assert a.flags.f_contiguous == b.flags.f_contiguous
        assert _same(nat._q, ref._q) and _same(nat._v, ref._v)
        assert _same(nat.data.J, ref.data.J)


@needs_native
def test_state_kernel_c_entry_point_is_run() -> None:
    """``qn_state_call`` through :func:`native.call_kernel` from compiled code: ``run``'s bits."""
    import numba as nb

    @nb.njit
    def call(fn, kernel, addrs):  # type: ignore[no-untyped-def]
        return native.call_kernel(fn, kernel, addrs)

    robot = RobotModel(build_description(None, robot="hyq-hyarm"))
    k, nf, nv = robot.state_kernel, len(robot.foot_frame_ids), robot.nv
    q, v = robot.qv_from(_measurement(robot, np.random.default_rng(11)))
    mass = np.array([robot.total_mass])
    outs = [np.empty(3), np.empty(9), np.empty(3), np.empty(3 * nf), np.empty(3 * nf * nv)]
    addrs = native.addresses(
        [("q", q, robot.nq), ("v", v, nv), ("mass", mass, 1)]
        + [(f"out{i}", o, o.size) for i, o in enumerate(outs)]
    )
    assert call(native.STATE_CALL, k.address, addrs.ctypes.data) == 0
    ref = [np.empty(3), np.empty((3, 3)), np.empty(3), np.empty((nf, 3)), np.empty((3 * nf, nv))]
    k.run(q, v, robot.total_mass, *ref)
    for a, b in zip(outs, ref, strict=True):
        assert _same(a, b.ravel())
    with pytest.raises(ValueError, match=r"^q: float64 \(3,\)"):
        native.addresses([("q", np.zeros(3), robot.nq)])
