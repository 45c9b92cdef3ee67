"""Arm joint reference trajectories: position, velocity and acceleration at time t."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba as nb
import numpy as np

from quadarm.errors import ConfigError


@dataclass(frozen=True)
class JointSine:
    """One joint following ``q0 + A (1 − cos 2πf(t − t0))`` from ``t0`` on (``q0`` before).

    The motion starts at rest at ``q0`` and oscillates with amplitude ``A`` around ``q0 + A``:
    a sinusoid of amplitude A and frequency f with continuous position and velocity at the
    start. (The SAA range of Table I, −1.57 … 0.52 rad with forward at −π/2, only allows the
    arm to swing to one side of forward.)

    Attributes:
        joint: index in the arm (0 = SAA … 5 = WFE).
        amplitude: A [rad] (negative swings the other way).
        freq_hz: f [Hz].
        t0: start time [s].
    """

    joint: int
    amplitude: float
    freq_hz: float
    t0: float = 0.0


@dataclass(frozen=True)
class Approach:
    """A move from ``q_start`` at t = 0 to the hold pose at ``t_end`` [s]: the quintic
    ``s(τ) = 10τ³ − 15τ⁴ + 6τ⁵`` (τ = t / t_end), at rest (zero velocity and acceleration) at
    both ends. Peak speed 1.875 |Δq| / t_end, peak acceleration 5.77 |Δq| / t_end².

    Attributes:
        q_start: the pose at t = 0 [rad] (n_arm,).
        t_end: when the hold pose is reached [s] (> 0).
    """

    q_start: tuple[float, ...]
    t_end: float


class ArmTrajectory:
    """Hold pose ``q_hold`` (n_arm,) with :class:`JointSine` motions added on some joints;
    with ``approach``, the arm first moves from ``approach.q_start`` to ``q_hold`` (the
    sinusoids must start at or after ``approach.t_end``)."""

    def __init__(
        self,
        q_hold: np.ndarray,
        sines: tuple[JointSine, ...] = (),
        approach: Approach | None = None,
    ) -> None:
        self.q_hold = np.asarray(q_hold, dtype=float).copy()
        self.sines = sines
        n = len(q_hold)
        # per sinusoid: joint, start, A, ω, A ω, A ω ω (the products in the order they are
        # applied, computed once)
        self._terms = []
        for s in sines:
            w = 2 * np.pi * s.freq_hz
            self._terms.append(
                (s.joint, s.t0, s.amplitude, w, s.amplitude * w, s.amplitude * w * w)
            )
        self.approach = approach
        if approach is not None:
            if len(approach.q_start) != n or not approach.t_end > 0:
                raise ConfigError(f"approach {approach}: needs {n} start angles and t_end > 0 s")
            if any(s.t0 < approach.t_end for s in sines):
                raise ConfigError(
                    f"a sinusoid starts before the approach ends at {approach.t_end} s; valid: "
                    "start times ≥ the approach's end"
                )
            self._dq = self.q_hold - np.asarray(approach.q_start, dtype=float)
        #: the terms as one array for the compiled path (:func:`_hold_and_sines`)
        self._term_rows = np.array(self._terms, dtype=float).reshape(-1, 6)
        #: after the approach, one compiled call where a sinusoid moves the arm (the same
        #: operations; a held pose is cheaper in NumPy; False: the Python path, its reference,
        #: tests/test_arm_trajectories.py)
        self.compiled = bool(self._terms)

    def __call__(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Position, velocity and acceleration at ``t`` [s] (new arrays, n_arm each)."""
        a = self.approach
        n = self.q_hold.shape[0]
        if self.compiled and (a is None or t >= a.t_end):
            q, qd, qdd = np.empty(n), np.empty(n), np.empty(n)
            _hold_and_sines(float(t), self.q_hold, self._term_rows, q, qd, qdd)
            return q, qd, qdd
        q = self.q_hold.copy()
        if a is not None and t < a.t_end:
            tau = max(t, 0.0) / a.t_end
            p = tau**3 * (10 - 15 * tau + 6 * tau**2)
            ds = 30 * tau**2 * (1 - tau) ** 2 / a.t_end
            dds = 60 * tau * (1 - tau) * (1 - 2 * tau) / a.t_end**2
            q -= (1 - p) * self._dq
            qd = ds * self._dq
            qdd = dds * self._dq
        else:
            qd, qdd = np.zeros(n), np.zeros(n)
        for j, t0, amp, w, amp_w, amp_ww in self._terms:
            if t < t0:
                continue
            wt = w * (t - t0)
            # libm's cos and sin through math: NumPy's scalar calls give the same bits here
            # (tests/test_arm_trajectories.py) at ≈ 10 times their cost
            c = math.cos(wt)  # once for q and q̈
            q[j] += amp * (1 - c)
            qd[j] += amp_w * math.sin(wt)
            qdd[j] += amp_ww * c
        return q, qd, qdd


@nb.njit(cache=True)
def _hold_and_sines(
    t: float,
    q_hold: np.ndarray,
    terms: np.ndarray,  # (k, 6): joint, start, A, ω, A ω, A ω ω
    q: np.ndarray,
    qd: np.ndarray,
    qdd: np.ndarray,
) -> None:
    """:meth:`ArmTrajectory.__call__` after the approach: the hold pose, zero rates, then each
    started sinusoid added as the Python path adds it (libm's ``cos`` and ``sin``, the same
    products and sums in the same order)."""
    q[:] = q_hold
    qd[:] = 0.0
    qdd[:] = 0.0
    for k in range(terms.shape[0]):
        t0 = terms[k, 1]
        if t < t0:
            continue
        j = int(terms[k, 0])
        wt = terms[k, 3] * (t - t0)
        c = math.cos(wt)
        q[j] += terms[k, 2] * (1 - c)
        qd[j] += terms[k, 4] * math.sin(wt)
        qdd[j] += terms[k, 5] * c


#: :func:`fit_sine` keeps this distance from a joint limit [rad] …
FIT_MARGIN_RAD = 0.02
#: … and a peak speed of at most this fraction of the joint's velocity limit.
FIT_SPEED_FRACTION = 0.5


def fit_sine(sine: JointSine, q0: float, lower: float, upper: float, v_max: float) -> JointSine:
    """The sinusoid ``sine`` made feasible for a joint at ``q0`` with range [lower, upper] and
    speed limit ``v_max`` [rad/s]: the swing ``q0 … q0 + 2A`` turned to the side with room (if
    its own side has less), its amplitude reduced to the room left ``FIT_MARGIN_RAD`` from the
    limit and to a peak speed ``2πfA ≤ FIT_SPEED_FRACTION · v_max``. A sinusoid that fits is
    returned unchanged (HyArm's experiments A, B and D all fit: tests/test_arm_trajectories)."""
    a = sine.amplitude
    room_up = max(upper - FIT_MARGIN_RAD - q0, 0.0)
    room_down = max(q0 - (lower + FIT_MARGIN_RAD), 0.0)
    room = room_up if a >= 0 else room_down
    if 2 * abs(a) > room and (room_down if a >= 0 else room_up) > room:
        a, room = -a, (room_down if a >= 0 else room_up)
    limit = min(room / 2, FIT_SPEED_FRACTION * v_max / (2 * np.pi * sine.freq_hz))
    if abs(a) <= limit:
        return sine if a == sine.amplitude else JointSine(sine.joint, a, sine.freq_hz, sine.t0)
    return JointSine(sine.joint, float(np.copysign(limit, a)), sine.freq_hz, sine.t0)


def fit_sines(sines: tuple[JointSine, ...], desc) -> tuple[JointSine, ...]:  # type: ignore[no-untyped-def]
    """:func:`fit_sine` for each sinusoid on ``desc``'s arm (joint index → arm joint)."""
    out = []
    for s in sines:
        name = desc.arm_joints[s.joint]
        lim = desc.limits[name]
        out.append(fit_sine(s, desc.home[name], lim.lower, lim.upper, lim.velocity))
    return tuple(out)
