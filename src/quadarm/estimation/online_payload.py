"""Eq. (20) on the running robot: the payload estimator fed from each tick's measurement.

It keeps its own model of the robot *without* payload for ``τ_ID`` (the torques the model
predicts to hold the current state): the trunk and the arm alone, whose arm torques and
Jacobian are the whole robot's to the bit at half the cost
(:class:`~quadarm.model.arm_on_trunk.ArmOnTrunk`). It takes the arm's end-effector Jacobian
from it, and hands
the 6×6 arm block, the measured arm torques and the trunk orientation to
:class:`~quadarm.estimation.payload.PayloadEstimator` (1 Hz Butterworth on the mass). With the
compiled kernels (:mod:`quadarm.model.native`) a tick is one compiled call,
:func:`_fused_update`, the same calls in the same order; the call-by-call path stays its
reference (``OnlinePayloadEstimator.fused = False``).
"""

from __future__ import annotations

import numba as nb
import numpy as np
import pinocchio as pin

from quadarm.errors import ConfigError, SolverError
from quadarm.estimation.filters import _iir_channel
from quadarm.estimation.payload import (
    PayloadConfig,
    PayloadEstimate,
    PayloadEstimator,
    _arm_wrench6,
    _sigma_min6,
)
from quadarm.interfaces import Measurement
from quadarm.model import native
from quadarm.model.arm_on_trunk import ArmOnTrunk
from quadarm.model.robot_model import RobotModel
from quadarm.model.state_vectors import assemble_qv
from quadarm.packs import Pack, f1, f2, i1
from quadarm.robots.description import RobotDescription

LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
#: :func:`_fused_update`'s pack, as the kinds it reads (:class:`~quadarm.packs.Pack`)
_UPDATE_PACK = "f1 i1 i1 f1 f1 f1 f2 f2 f1 f1 f1 f2 f1"


@nb.njit(cache=True)
def _fused_update(  # type: ignore[no-untyped-def]
    fn, kernel, addrs, P, joints, j0, p_W, quat, qd, R, v_W, w_B, tau_arm, sigma_threshold,
    damping_max, g, hold,
):  # fmt: skip
    """One tick of :meth:`OnlinePayloadEstimator.update` in one compiled call, the calls its
    Python path makes in their order: ``q``, ``v`` (``assemble_qv`` of the arm's angles and
    rates, ``joints[j0:]`` and ``qd[j0:]``, into the buffers the kernel's addresses name), the
    C++ kernel's ``τ_ID`` and Jacobian (``native.call_kernel``),
    eq. (20) (``_arm_wrench6``) and the 1 Hz filter's sample (``_iir_channel``; held near a
    singularity when ``hold``). ``P``: the estimator's pack (:class:`~quadarm.packs.Pack`) of
    the model's neutral ``q`` and index arrays, the ``q``, ``v``, ``τ_ID`` and Jacobian
    buffers, the arm-base Jacobian, both wrenches and the filter's coefficients, state and
    output, in that order. Returns ``(σ_min, raw mass, filtered mass, ok)``; ``ok`` False
    where Pinocchio threw; ``σ_min`` NaN where it is at least ``σ_0`` and was not computed
    (:func:`~quadarm.estimation.payload._wrench6`)."""
    q_neutral, q_idx, v_idx = f1(P, 0), i1(P, 1), i1(P, 2)
    q, v, tau_id, J_W = f1(P, 3), f1(P, 4), f1(P, 5), f2(P, 6)
    J_B, wrench_B, wrench_W = f2(P, 7), f1(P, 8), f1(P, 9)
    c, z, y = f1(P, 10), f2(P, 11), f1(P, 12)
    assemble_qv(q_neutral, q_idx, v_idx, joints[j0:], p_W, quat, qd[j0:], R, v_W, w_B, q, v)
    if native.call_kernel(fn, kernel, addrs) != 0:  # type: ignore[call-arg]
        return np.nan, np.nan, np.nan, False
    sigma_min = _arm_wrench6(
        J_W[:3], J_W[3:], R, tau_id, tau_arm, sigma_threshold, damping_max, J_B, wrench_B,
        wrench_W,
    )  # fmt: skip
    raw = -wrench_W[2] / g
    if sigma_min < sigma_threshold and hold:
        mass = y[0]
    else:
        mass = _iir_channel(raw, c, z, 0)
        y[0] = mass
    return sigma_min, raw, mass, True


class OnlinePayloadEstimator:
    """Per-tick payload estimate from encoders, torque sensors and the IMU."""

    def __init__(
        self,
        desc: RobotDescription,
        config: PayloadConfig | None = None,
        tare: tuple[float, float] | None = None,
    ) -> None:
        if tare is not None and not (0.0 <= tare[0] < tare[1]):
            raise ConfigError(f"tare window {tare!r} must be 0 ≤ start < end [s]")
        self.tare = tare
        self._clear_tare()
        #: payload 0: τ_ID is "the arm without payload"; the trunk and the arm alone, whose
        #: torques and Jacobian are the whole robot's bits (model/arm_on_trunk.py)
        self.model = ArmOnTrunk(desc)
        self.estimator = PayloadEstimator(
            config if config is not None else PayloadConfig(rated_payload_kg=desc.rated_payload_kg)
        )
        self.arm_v = self.model.v_idx
        self.arm = self.model.arm_slice
        self._last: PayloadEstimate | None = None
        self._last_fused: tuple[float, float, float] | None = None  # made into _last when read
        self._J_B = np.zeros((6, len(self.arm_v)))
        self._zero_a = np.zeros(self.model.nv)  # rnea's joint accelerations (read only)
        self._zero_a.flags.writeable = False
        #: τ_ID and the Jacobian in one compiled call (None: the bindings; model/native.py)
        self.kernel = native.payload_kernel(
            self.model.model, self.model.data, self.model.ee_frame_id, self.arm_v
        )
        #: the whole update in one compiled call (:func:`_fused_update`) where the kernel is
        #: there and the estimator's compiled path applies (``compiled_for``); False: the calls
        #: one by one (the reference, tests/test_native.py)
        self.fused = False
        e, n = self.estimator, len(self.arm_v)
        if self.kernel is not None and e.compiled_for(n) and self.model.free_flyer:
            self._q = np.empty(self.model.nq)
            self._v = np.empty(self.model.nv)
            self._tau_id = np.empty(n)
            self._J_W = np.empty((6, n))
            self._addrs = native.addresses([
                ("q", self._q, self.model.nq), ("v", self._v, self.model.nv),
                ("tau_id", self._tau_id, n), ("J_W", self._J_W, 6 * n),
            ])  # fmt: skip
            self._call = (native.PAYLOAD_CALL, self.kernel.address, self._addrs.ctypes.data)
            f, r = e._filter, self.model
            self._pack = Pack([
                r._q_neutral, r.q_idx, r.v_idx, self._q, self._v, self._tau_id, self._J_W,
                self._J_B, e._wrench_B, e._wrench_W, f._c, f._z, f._y,
            ], _UPDATE_PACK)  # fmt: skip
            self.fused = True

    def reset(self, mass_kg: float = 0.0) -> None:
        self.estimator.reset(mass_kg)
        self._clear_tare()

    @property
    def last(self) -> PayloadEstimate | None:
        """The last update's :class:`PayloadEstimate` (None before the first). The fused
        update keeps its three numbers and makes the estimate when it is read (its wrench and
        the Jacobian of its ``σ_min``: the estimator's, as the last update left them), not
        every tick."""
        if self._last_fused is not None:
            mass, raw, sigma_min = self._last_fused
            if sigma_min != sigma_min:  # screened (≥ σ_0): from the Jacobian the update left
                sigma_min = float(_sigma_min6(self._J_B))
            self._last = self.estimator._result(mass, raw, sigma_min)
            self._last_fused = None
        return self._last

    def _clear_tare(self) -> None:
        self.bias_kg = 0.0  # subtracted once the tare window has ended
        self._tare_sum = 0.0
        self._tare_n = 0
        self._tared = False

    @property
    def tared(self) -> bool:
        """Whether the tare's bias is being subtracted."""
        return self._tared

    def update(self, _robot: RobotModel, meas: Measurement) -> float:
        """New filtered estimate [kg] (the controller's model is updated by the caller)."""
        r = self.model
        R = meas.R_base_to_world
        if self.fused:
            c = self.estimator.config
            sigma_min, raw, mass, ok = _fused_update(
                *self._call, self._pack.slots, meas.q, self.arm.start, meas.p_base_W,
                meas.quat_base_xyzw, meas.qd, R, meas.v_base_W, meas.w_base_B,
                meas.tau[self.arm], c.sigma_threshold, c.damping_max, c.gravity,
                c.hold_when_singular,
            )  # fmt: skip
            if not ok:
                raise SolverError("the payload estimator's Pinocchio kernel failed")
            self._last_fused = (mass, raw, sigma_min)
            return self._tared_mass(meas.t, mass)
        q, v = r.qv_from(meas)  # q_from and v_from (with Rᵀ v_W) in one call
        if self.kernel is not None:  # the same Pinocchio calls, in one C++ call
            tau_id, J_W = np.empty(len(self.arm_v)), np.empty((6, len(self.arm_v)))
            self.kernel.run(q, v, tau_id, J_W)
        else:
            tau_id = pin.rnea(r.model, r.data, q, v, self._zero_a)[self.arm_v]
            pin.computeJointJacobians(r.model, r.data, q)
            pin.updateFramePlacements(r.model, r.data)
            # the arm's columns, C-ordered (take: a third of fancy indexing's cost, whose
            # result is F-ordered and would make the compiled products copy their rows first)
            J_W = pin.getFrameJacobian(r.model, r.data, r.ee_frame_id, LWA).take(self.arm_v, axis=1)
        # the arm-base-frame Jacobian (into _J_B), eq. (20) and its filter
        last = self._last = self.estimator.update_world(
            J_W[:3], J_W[3:], R, tau_id, meas.tau[self.arm], self._J_B
        )
        self._last_fused = None
        return self._tared_mass(meas.t, float(last.mass_kg))

    def _tared_mass(self, t: float, mass: float) -> float:
        """The tare's bookkeeping at time ``t`` [s]; the filtered mass less the bias [kg]."""
        if self.tare is not None and not self._tared:
            if t >= self.tare[1] and self._tare_n > 0:
                self.bias_kg = self._tare_sum / self._tare_n
                self._tared = True
            elif t >= self.tare[0]:
                self._tare_sum += mass
                self._tare_n += 1
        return mass - self.bias_kg
