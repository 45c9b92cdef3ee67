"""The realistic sensing's estimator tick as one compiled (Numba) call.

:meth:`quadarm.sim.sensing.EstimatedSensing.update` does, per tick, with NumPy and Pinocchio:
leg kinematics (feet, Jacobians, gravity torques: :class:`~quadarm.estimation.legs.LegKinematics`),
foot forces and contact (:class:`~quadarm.estimation.legs.ContactEstimator`), the stance feet's
motion (velocity over the ground for the slide check, the rolling of the foot spheres), then
:meth:`~quadarm.estimation.base_ekf.InvariantEkf.propagate` and ``correct``. That is ≈ 60 small
NumPy/LAPACK/Pinocchio calls (≈ 90 µs). :class:`FastTick` does the same arithmetic in one
Numba function on the EKF's own arrays (``T``, ``b``, ``P``, quaternion, R, contact: updated in
place, so the reference object stays the state's owner and its diagnostics, reset and estimate
work unchanged). It is tested against the reference to 1e-9 (``tests/test_sensing.py``).

What is the same and what is arranged differently (the mathematics is the reference's):

* leg kinematics: the fixed-trunk chains of the reduced Pinocchio model (joint placements,
  revolute axes, link masses and centres, the foot frames) are read once; per tick each leg's
  3 joints are composed as Pinocchio's ``oMi = oMi[parent] · jointPlacement · Rot(axis, q)``;
  linear/angular Jacobian columns ``a_k × (s − o_k)``, ``a_k`` (trunk frame); gravity torques
  ``g_k = −a_k · Σ_{b ≥ k} (c_b − o_k) × m_b g_B``;
* ``Φ P Φᵀ`` with the structure of Φ = I + N: N is non-zero only in its ξ_R, ξ_v and bias
  columns (``[g]× dt``, ``½[g]× dt²``, ``I dt``, ``−L R̂ dt``, ``−R̂ dt``), so
  ``M = P + N P`` and ``M + M Nᵀ`` touch only those 3×3 blocks (≈ 5 k multiply-adds instead of
  the dense 2 × 27³), in place (rows, then columns, from the last to the first);
* the correction: the reference solves all measured feet at once (``S`` up to 12×12, LAPACK's
  ``dposv``); the kernel takes them one after the other, which gives the same posterior
  because their noises are independent (the second foot's innovation is corrected by the
  first's ``H δ``; all innovations are formed at the prior, as in the batch). Per foot
  ``P Hᵀ`` is a difference of P's columns (H has only ±I blocks), ``S = C Cᵀ`` is 3×3, and
  with ``Y = C⁻¹ (P Hᵀ)ᵀ``: ``P ← P − Yᵀ Y`` (a symmetric product) and ``δ ← δ + Yᵀ C⁻¹ z'``;
* the quaternion steps repeat MuJoCo's ``mju_quatIntegrate`` / ``mju_quat2Mat``.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from quadarm import scratch
from quadarm.errors import SolverError
from quadarm.estimation.base_ekf import DIM, N_FEET, InvariantEkf
from quadarm.estimation.legs import GRAVITY_W, ContactEstimator, LegKinematics
from quadarm.interfaces import ImuMeasurement, Measurement
from quadarm.packs import Pack, b1, f1, f2, f3

# parameter vector
_THR, _FORCE, _RADIUS, _SLIDE, _ACC2, _BG2, _BA2, _SLIP2, _GYR2, _SIG = range(10)
N_PARAMS = _SIG + N_FEET
_MINVAL = 1e-15  # MuJoCo's mjMINVAL
#: The slide check keeps at least this many of the feet in contact (the slowest ones).
MIN_FEET = 2
#: the batch update's work arrays (DIM × 3, on the stack: quadarm.scratch)
DIM3 = DIM * 3


def leg_chains(kin: LegKinematics) -> np.ndarray | None:
    """The legs' chains as one array (4, 4, 19): per leg, rows 0–2 the joints in chain order
    (placement rotation (9, row-major), translation (3), axis (3), link mass, link centre (3));
    row 3 the foot frame's translation in the last joint's frame. ``None`` where the model is
    not four 3-joint revolute chains from the trunk in the actuated order (the reference runs)."""
    m = kin.model
    if kin.n_legs != N_FEET or len(kin.q_idx) != 3 * N_FEET or m.nq != m.nv:
        return None
    out = np.zeros((N_FEET, 4, 19))
    d = m.createData()
    import pinocchio as pin

    pin.forwardKinematics(m, d, pin.neutral(m))
    for leg in range(N_FEET):
        jids = [int(k) + 1 for k in kin.q_idx[3 * leg : 3 * leg + 3]]  # 1-dof joints: id = q + 1
        parent = 0
        for k, j in enumerate(jids):
            if (
                int(m.idx_qs[j]) != kin.q_idx[3 * leg + k]
                or m.nqs[j] != 1
                or m.parents[j] != parent
            ):
                return None
            S = np.asarray(d.joints[j].S).reshape(6)
            if np.abs(S[:3]).max() > 0.0 or abs(np.linalg.norm(S[3:]) - 1.0) > 1e-12:
                return None  # not a revolute joint
            if sorted(int(x) for x in m.subtrees[j]) != jids[k:]:
                return None
            pl = m.jointPlacements[j]
            inertia = m.inertias[j]
            out[leg, k, 0:9] = np.asarray(pl.rotation).ravel()
            out[leg, k, 9:12] = pl.translation
            out[leg, k, 12:15] = S[3:]
            out[leg, k, 15] = inertia.mass
            out[leg, k, 16:19] = inertia.lever
            parent = j
        frame = m.frames[kin.frame_ids[leg]]
        if frame.parentJoint != jids[-1]:
            return None
        out[leg, 3, 0:3] = frame.placement.translation
    return out


@nb.njit(cache=True)
def _cross(a: np.ndarray, b: np.ndarray, out: np.ndarray) -> None:
    out[0] = a[1] * b[2] - a[2] * b[1]
    out[1] = a[2] * b[0] - a[0] * b[2]
    out[2] = a[0] * b[1] - a[1] * b[0]


@nb.njit(cache=True)
def _quat_integrate(quat: np.ndarray, vel: np.ndarray, scale: float) -> None:
    """MuJoCo's ``mju_quatIntegrate`` (normalise3, axisAngle2Quat, normalise4, mulQuat)."""
    x, y, z = vel[0], vel[1], vel[2]
    norm = math.sqrt(x * x + y * y + z * z)
    if norm < _MINVAL:
        x, y, z = 1.0, 0.0, 0.0
    else:
        inv = 1.0 / norm
        x, y, z = x * inv, y * inv, z * inv
    angle = scale * norm
    if angle == 0.0:
        r0, r1, r2, r3 = 1.0, 0.0, 0.0, 0.0
    else:
        s = math.sin(angle * 0.5)
        r0, r1, r2, r3 = math.cos(angle * 0.5), x * s, y * s, z * s
    q0, q1, q2, q3 = quat[0], quat[1], quat[2], quat[3]
    n4 = math.sqrt(q0 * q0 + q1 * q1 + q2 * q2 + q3 * q3)
    if n4 < _MINVAL:
        q0, q1, q2, q3 = 1.0, 0.0, 0.0, 0.0
    elif abs(n4 - 1.0) > _MINVAL:
        inv = 1.0 / n4
        q0, q1, q2, q3 = q0 * inv, q1 * inv, q2 * inv, q3 * inv
    quat[0] = q0 * r0 - q1 * r1 - q2 * r2 - q3 * r3
    quat[1] = q0 * r1 + q1 * r0 + q2 * r3 - q3 * r2
    quat[2] = q0 * r2 - q1 * r3 + q2 * r0 + q3 * r1
    quat[3] = q0 * r3 + q1 * r2 - q2 * r1 + q3 * r0


@nb.njit(cache=True)
def _quat2mat(quat: np.ndarray, R: np.ndarray) -> None:
    """MuJoCo's ``mju_quat2Mat`` into the flat (9,) ``R``."""
    q0, q1, q2, q3 = quat[0], quat[1], quat[2], quat[3]
    if q0 == 1.0 and q1 == 0.0 and q2 == 0.0 and q3 == 0.0:
        for i in range(9):
            R[i] = 0.0
        R[0] = R[4] = R[8] = 1.0
        return
    q00, q01, q02, q03 = q0 * q0, q0 * q1, q0 * q2, q0 * q3
    q11, q12, q13 = q1 * q1, q1 * q2, q1 * q3
    q22, q23, q33 = q2 * q2, q2 * q3, q3 * q3
    R[0] = q00 + q11 - q22 - q33
    R[4] = q00 - q11 + q22 - q33
    R[8] = q00 - q11 - q22 + q33
    R[1] = 2 * (q12 - q03)
    R[2] = 2 * (q13 + q02)
    R[3] = 2 * (q12 + q03)
    R[5] = 2 * (q23 - q01)
    R[6] = 2 * (q13 - q02)
    R[7] = 2 * (q23 + q01)


@nb.njit(cache=True)
def _legs(chain, q, g_B, feet, J, Jw, g_leg):
    """Feet (4, 3), Jacobians J, J_ω (4, 3, 3) and gravity torques (12,) in the trunk frame."""
    Rk = nb.carray(scratch.f8(27), (3, 3, 3))  # joint frames' rotations
    ok = nb.carray(scratch.f8(9), (3, 3))  # joint origins
    ak = nb.carray(scratch.f8(9), (3, 3))  # joint axes (trunk frame)
    ck = nb.carray(scratch.f8(9), (3, 3))  # link centres
    Rp = nb.carray(scratch.f8(9), (3, 3))
    A = nb.carray(scratch.f8(9), (3, 3))
    Rot = nb.carray(scratch.f8(9), (3, 3))
    op = nb.carray(scratch.f8(3), (3,))
    for leg in range(4):
        for i in range(3):
            for j in range(3):
                Rp[i, j] = 1.0 if i == j else 0.0
        for i in range(3):
            op[i] = 0.0
        for k in range(3):
            row = chain[leg, k]
            # origin: o_k = o_parent + R_parent · p_placement
            for i in range(3):
                ok[k, i] = op[i] + (Rp[i, 0] * row[9] + Rp[i, 1] * row[10] + Rp[i, 2] * row[11])
            # A = R_parent · R_placement
            for i in range(3):
                for j in range(3):
                    A[i, j] = Rp[i, 0] * row[j] + Rp[i, 1] * row[3 + j] + Rp[i, 2] * row[6 + j]
            # Rot(axis, q) (Rodrigues)
            x, y, z = row[12], row[13], row[14]
            s, c = math.sin(q[3 * leg + k]), math.cos(q[3 * leg + k])
            t = 1.0 - c
            Rot[0, 0] = c + t * x * x
            Rot[0, 1] = t * x * y - s * z
            Rot[0, 2] = t * x * z + s * y
            Rot[1, 0] = t * x * y + s * z
            Rot[1, 1] = c + t * y * y
            Rot[1, 2] = t * y * z - s * x
            Rot[2, 0] = t * x * z - s * y
            Rot[2, 1] = t * y * z + s * x
            Rot[2, 2] = c + t * z * z
            for i in range(3):
                ak[k, i] = A[i, 0] * x + A[i, 1] * y + A[i, 2] * z
                for j in range(3):
                    Rk[k, i, j] = A[i, 0] * Rot[0, j] + A[i, 1] * Rot[1, j] + A[i, 2] * Rot[2, j]
            for i in range(3):
                ck[k, i] = ok[k, i] + (
                    Rk[k, i, 0] * row[16] + Rk[k, i, 1] * row[17] + Rk[k, i, 2] * row[18]
                )
            for i in range(3):
                for j in range(3):
                    Rp[i, j] = Rk[k, i, j]
            for i in range(3):
                op[i] = ok[k, i]
        pf = chain[leg, 3]
        for i in range(3):
            feet[leg, i] = (
                ok[2, i] + Rk[2, i, 0] * pf[0] + Rk[2, i, 1] * pf[1] + Rk[2, i, 2] * pf[2]
            )
        for k in range(3):
            d0 = feet[leg, 0] - ok[k, 0]
            d1 = feet[leg, 1] - ok[k, 1]
            d2 = feet[leg, 2] - ok[k, 2]
            a0, a1, a2 = ak[k, 0], ak[k, 1], ak[k, 2]
            J[leg, 0, k] = a1 * d2 - a2 * d1
            J[leg, 1, k] = a2 * d0 - a0 * d2
            J[leg, 2, k] = a0 * d1 - a1 * d0
            Jw[leg, 0, k] = a0
            Jw[leg, 1, k] = a1
            Jw[leg, 2, k] = a2
            # g_k = −a_k · Σ_{b ≥ k} (c_b − o_k) × m_b g_B
            m0, m1, m2 = 0.0, 0.0, 0.0
            for b in range(k, 3):
                mass = chain[leg, b, 15]
                r0 = ck[b, 0] - ok[k, 0]
                r1 = ck[b, 1] - ok[k, 1]
                r2 = ck[b, 2] - ok[k, 2]
                m0 += mass * (r1 * g_B[2] - r2 * g_B[1])
                m1 += mass * (r2 * g_B[0] - r0 * g_B[2])
                m2 += mass * (r0 * g_B[1] - r1 * g_B[0])
            g_leg[3 * leg + k] = -(a0 * m0 + a1 * m1 + a2 * m2)


@nb.njit(cache=True)
def _solve3t(J, r, out):
    """``out = J⁻ᵀ r`` for a 3×3 J (cofactors)."""
    # M = Jᵀ
    m00, m01, m02 = J[0, 0], J[1, 0], J[2, 0]
    m10, m11, m12 = J[0, 1], J[1, 1], J[2, 1]
    m20, m21, m22 = J[0, 2], J[1, 2], J[2, 2]
    c00 = m11 * m22 - m12 * m21
    c01 = m12 * m20 - m10 * m22
    c02 = m10 * m21 - m11 * m20
    det = m00 * c00 + m01 * c01 + m02 * c02
    inv = 1.0 / det
    out[0] = (c00 * r[0] + (m02 * m21 - m01 * m22) * r[1] + (m01 * m12 - m02 * m11) * r[2]) * inv
    out[1] = (c01 * r[0] + (m00 * m22 - m02 * m20) * r[1] + (m02 * m10 - m00 * m12) * r[2]) * inv
    out[2] = (c02 * r[0] + (m01 * m20 - m00 * m21) * r[1] + (m00 * m11 - m01 * m10) * r[2]) * inv


@nb.njit(cache=True)
def _propagate(T, b, P, quat, Rf, cont, gyro, acc, dt, drift, prm):
    """InvariantEkf.propagate with the foot model inputs (the reference's arithmetic)."""
    R = Rf.reshape(3, 3)
    g = -9.81
    # gx = [g]× for g = (0, 0, g): [[0, −g, 0], [g, 0, 0], [0, 0, 0]]
    G1 = nb.carray(scratch.f8(9), (3, 3))
    G1[:] = 0.0
    G1[0, 1] = -g * dt
    G1[1, 0] = g * dt
    G2 = nb.carray(scratch.f8(9), (3, 3))
    for i in range(3):
        for j in range(3):
            G2[i, j] = 0.5 * G1[i, j] * dt
    Rm = nb.carray(scratch.f8(9), (3, 3))
    for i in range(3):
        for j in range(3):
            Rm[i, j] = R[i, j] * -dt
    # L = [I; [v]×; [p]×; [d_i]×] (21 × 3) and B = L Rm: the ξ rows of Φ's gyro-bias columns
    L = nb.carray(scratch.f8(63), (21, 3))
    L[:] = 0.0
    L[0, 0] = L[1, 1] = L[2, 2] = 1.0
    for blk in range(6):
        x, y, z = T[blk, 0], T[blk, 1], T[blk, 2]
        r = 3 + 3 * blk
        L[r, 1], L[r, 2] = -z, y
        L[r + 1, 0], L[r + 1, 2] = z, -x
        L[r + 2, 0], L[r + 2, 1] = -y, x
    B = nb.carray(scratch.f8(63), (21, 3))
    for i in range(21):
        for j in range(3):
            B[i, j] = L[i, 0] * Rm[0, j] + L[i, 1] * Rm[1, j] + L[i, 2] * Rm[2, j]
    # P ← Φ P = P + N P: rows 0..20 change; a row needs the ξ_R, ξ_v and bias rows of the
    # prior, so the rows are updated from the last to the first, in place
    for i in range(20, -1, -1):
        for j in range(DIM):
            acc_ = B[i, 0] * P[21, j] + B[i, 1] * P[22, j] + B[i, 2] * P[23, j]
            if 3 <= i < 6:  # ξ_v rows: [g]× dt ξ_R − R̂ dt ζ_a
                a = i - 3
                acc_ += G1[a, 0] * P[0, j] + G1[a, 1] * P[1, j] + G1[a, 2] * P[2, j]
                acc_ += Rm[a, 0] * P[24, j] + Rm[a, 1] * P[25, j] + Rm[a, 2] * P[26, j]
            elif 6 <= i < 9:  # ξ_p rows: ½[g]× dt² ξ_R + dt ξ_v
                a = i - 6
                acc_ += G2[a, 0] * P[0, j] + G2[a, 1] * P[1, j] + G2[a, 2] * P[2, j]
                acc_ += dt * P[3 + a, j]
            P[i, j] += acc_
    # P ← (Φ P) Φᵀ = M + M Nᵀ: columns 0..20 change, from the last to the first
    for i in range(DIM):
        m21, m22, m23 = P[i, 21], P[i, 22], P[i, 23]
        for j in range(20, -1, -1):
            acc_ = m21 * B[j, 0] + m22 * B[j, 1] + m23 * B[j, 2]
            if 3 <= j < 6:
                a = j - 3
                acc_ += P[i, 0] * G1[a, 0] + P[i, 1] * G1[a, 1] + P[i, 2] * G1[a, 2]
                acc_ += P[i, 24] * Rm[a, 0] + P[i, 25] * Rm[a, 1] + P[i, 26] * Rm[a, 2]
            elif 6 <= j < 9:
                a = j - 6
                acc_ += P[i, 0] * G2[a, 0] + P[i, 1] * G2[a, 1] + P[i, 2] * G2[a, 2]
                acc_ += dt * P[i, 3 + a]
            P[i, j] += acc_
    # G Q Gᵀ of the gyro noise on the ξ block: σ_g² dt L Lᵀ
    qg = prm[_GYR2] * dt
    for i in range(21):
        for j in range(21):
            P[i, j] += qg * (L[i, 0] * L[j, 0] + L[i, 1] * L[j, 1] + L[i, 2] * L[j, 2])
    for a in range(3):
        P[3 + a, 3 + a] += prm[_ACC2] * dt
        P[21 + a, 21 + a] += prm[_BG2] * dt
        P[24 + a, 24 + a] += prm[_BA2] * dt
    for f in range(4):
        if cont[f]:
            for a in range(3):
                P[9 + 3 * f + a, 9 + 3 * f + a] += prm[_SLIP2] * dt
    # mean: v⁺ = v + dt (R f + g), p⁺ = p + dt v⁺, d⁺ = d + dt u, R⁺ = R Exp(ω dt)
    f0 = (acc[0] - b[3]) * dt
    f1 = (acc[1] - b[4]) * dt
    f2 = (acc[2] - b[5]) * dt
    gdt = (0.0 * dt, 0.0 * dt, g * dt)
    for i in range(3):
        T[0, i] += (R[i, 0] * f0 + R[i, 1] * f1 + R[i, 2] * f2) + gdt[i]
    for i in range(3):
        T[1, i] += dt * T[0, i]
    for f in range(4):
        if cont[f]:
            for i in range(3):
                T[2 + f, i] += drift[f, i] * dt
    w = nb.carray(scratch.f8(3), (3,))
    for i in range(3):
        w[i] = gyro[i] - b[i]
    _quat_integrate(quat, w, dt)
    _quat2mat(quat, Rf)


@nb.njit(cache=True)
def _correct(T, b, P, quat, Rf, cont, c, feet, prm):
    """InvariantEkf.correct (touchdowns, then the batch update of the measured feet)."""
    R = Rf.reshape(3, 3)
    measured = nb.carray(scratch.b1(4), (4,))
    measured[:] = False
    changed = False
    for f in range(4):
        if c[f] != cont[f]:
            changed = True
    for f in range(4):
        measured[f] = c[f]
    if changed:
        for f in range(4):
            if c[f] and not cont[f]:  # touchdown: d̂ = p̂ + R̂ s̃, P rows/cols copy ξ_p's
                for i in range(3):
                    T[2 + f, i] = T[1, i] + (
                        R[i, 0] * feet[f, 0] + R[i, 1] * feet[f, 1] + R[i, 2] * feet[f, 2]
                    )
                r = 9 + 3 * f
                for a in range(3):
                    for j in range(DIM):
                        P[r + a, j] = P[6 + a, j]
                for a in range(3):
                    for i in range(DIM):
                        P[i, r + a] = P[i, 6 + a]
                for a in range(3):
                    for e in range(3):
                        P[r + a, r + e] = P[6 + a, 6 + e] + (prm[_SIG + f] if a == e else 0.0)
                measured[f] = False
                cont[f] = True
        for f in range(4):
            cont[f] = c[f]
    idx = nb.carray(scratch.i8(4), (4,))
    m = 0
    for f in range(4):
        if measured[f]:
            idx[m] = f
            m += 1
    if m == 0:
        return
    # innovations at the prior: z_i = R̂ s̃_i − (d̂_i − p̂)
    z = nb.carray(scratch.f8(12), (4, 3))
    for r in range(m):
        f = idx[r]
        for a in range(3):
            zi = feet[f, 0] * R[a, 0] + feet[f, 1] * R[a, 1] + feet[f, 2] * R[a, 2]
            zi -= T[2 + f, a]
            zi += T[1, a]
            z[r, a] = zi
    # one foot after the other (independent noises: the batch update's result): with
    # U = P H_iᵀ (ξ_p's columns − ξ_d,i's), S = H_i U + σ_s² I = C Cᵀ and Y = C⁻¹ Uᵀ:
    # P ← P − Yᵀ Y, δ ← δ + Yᵀ C⁻¹ (z_i − H_i δ)
    delta = nb.carray(scratch.f8(DIM), (DIM,))
    delta[:] = 0.0
    U = nb.carray(scratch.f8(DIM3), (DIM, 3))
    Y = nb.carray(scratch.f8(DIM3), (3, DIM))
    C = nb.carray(scratch.f8(9), (3, 3))
    y = nb.carray(scratch.f8(3), (3,))
    for r in range(m):
        f = idx[r]
        col = 9 + 3 * f
        for i in range(DIM):
            for a in range(3):
                U[i, a] = P[i, 6 + a] - P[i, col + a]
        for a in range(3):
            for e in range(a + 1):  # Cholesky of S (lower triangle)
                s = U[6 + a, e] - U[col + a, e] + (prm[_SIG + f] if a == e else 0.0)
                for k in range(e):
                    s -= C[a, k] * C[e, k]
                if a == e:
                    if s <= 0.0:
                        raise ValueError("innovation covariance not positive")
                    C[a, a] = math.sqrt(s)
                else:
                    C[a, e] = s / C[e, e]
        for a in range(3):
            s = z[r, a] - (delta[6 + a] - delta[col + a])
            for k in range(a):
                s -= C[a, k] * y[k]
            y[a] = s / C[a, a]
        for i in range(DIM):
            for a in range(3):
                s = U[i, a]
                for k in range(a):
                    s -= C[a, k] * Y[k, i]
                Y[a, i] = s / C[a, a]
        for i in range(DIM):
            y0, y1, y2 = Y[0, i], Y[1, i], Y[2, i]
            delta[i] += y0 * y[0] + y1 * y[1] + y2 * y[2]
            for j in range(i, DIM):
                P[i, j] -= y0 * Y[0, j] + y1 * Y[1, j] + y2 * Y[2, j]
                if j != i:
                    P[j, i] = P[i, j]
    # X̂ ← exp(−δ_ξ) X̂
    R0 = nb.carray(scratch.f8(9), (3, 3))
    for i in range(3):
        for j in range(3):
            R0[i, j] = R[i, j]
    v = nb.carray(scratch.f8(3), (3,))
    for i in range(3):
        v[i] = -(R0[0, i] * delta[0] + R0[1, i] * delta[1] + R0[2, i] * delta[2])
    _quat_integrate(quat, v, 1.0)
    _quat2mat(quat, Rf)
    Mr = nb.carray(scratch.f8(9), (3, 3))  # R0 R⁺ᵀ
    for i in range(3):
        for j in range(3):
            Mr[i, j] = R0[i, 0] * R[j, 0] + R0[i, 1] * R[j, 1] + R0[i, 2] * R[j, 2]
    K = nb.carray(scratch.f8(9), (3, 3))  # [δ_R]×
    K[:] = 0.0
    K[0, 1], K[0, 2] = -delta[2], delta[1]
    K[1, 0], K[1, 2] = delta[2], -delta[0]
    K[2, 0], K[2, 1] = -delta[1], delta[0]
    row = nb.carray(scratch.f8(3), (3,))
    for blk in range(6):
        for j in range(3):
            row[j] = T[blk, 0] * Mr[0, j] + T[blk, 1] * Mr[1, j] + T[blk, 2] * Mr[2, j]
        for j in range(3):
            dxK = 0.0
            for k in range(3):
                dxK += delta[3 + 3 * blk + k] * K[k, j]
            T[blk, j] = row[j] - delta[3 + 3 * blk + j] - 0.5 * dxK
    for i in range(6):
        b[i] -= delta[21 + i]


@nb.njit(cache=True)
def tick(q, qd, tau, gyro, acc, w_meas, dt, sched, T, b, P, quat, Rf, cont, out_c, out, chain, prm):
    """One estimator tick (see the module docstring); the state arrays are updated in place,
    ``out_c`` receives the contact used and ``out`` (22,) the estimate: p, quaternion (x y z w),
    R (row-major), v, and the bias-corrected rate ``w_meas − b̂_g``."""
    R = Rf.reshape(3, 3)
    feet = nb.carray(scratch.f8(12), (4, 3))
    J = nb.carray(scratch.f8(36), (4, 3, 3))
    Jw = nb.carray(scratch.f8(36), (4, 3, 3))
    g_leg = nb.carray(scratch.f8(12), (12,))
    g_B = nb.carray(scratch.f8(3), (3,))
    for i in range(3):
        g_B[i] = R[2, i] * -9.81  # Rᵀ g with g = (0, 0, −9.81)
    _legs(chain, q, g_B, feet, J, Jw, g_leg)
    # foot forces f = −J⁻ᵀ (τ − g_leg) (trunk frame) → world; contact
    fB = nb.carray(scratch.f8(3), (3,))
    r = nb.carray(scratch.f8(3), (3,))
    fW = nb.carray(scratch.f8(12), (4, 3))
    for f in range(4):
        for k in range(3):
            r[k] = tau[3 * f + k] - g_leg[3 * f + k]
        _solve3t(J[f], r, fB)
        for i in range(3):
            fW[f, i] = -(R[i, 0] * fB[0] + R[i, 1] * fB[1] + R[i, 2] * fB[2])
        out_c[f] = sched[f] and (prm[_FORCE] == 0.0 or fW[f, 2] >= prm[_THR])
    # the stance feet's motion: velocity over the ground, rolling; the slide check
    w = nb.carray(scratch.f8(3), (3,))
    for i in range(3):
        w[i] = gyro[i] - b[i]
    drift = nb.carray(scratch.f8(12), (4, 3))
    drift[:] = 0.0
    slide = nb.carray(scratch.f8(4), (4,))  # speed over the ground less the rolling
    ws = nb.carray(scratch.f8(3), (3,))
    wW = nb.carray(scratch.f8(3), (3,))
    vr = nb.carray(scratch.f8(3), (3,))
    for f in range(4):
        vr[0] = w[1] * feet[f, 2] - w[2] * feet[f, 1]
        vr[1] = w[2] * feet[f, 0] - w[0] * feet[f, 2]
        vr[2] = w[0] * feet[f, 1] - w[1] * feet[f, 0]
        for i in range(3):
            for k in range(3):
                vr[i] += J[f, i, k] * qd[3 * f + k]
            ws[i] = w[i] + (
                Jw[f, i, 0] * qd[3 * f] + Jw[f, i, 1] * qd[3 * f + 1] + Jw[f, i, 2] * qd[3 * f + 2]
            )
        for i in range(3):
            wW[i] = ws[0] * R[i, 0] + ws[1] * R[i, 1] + ws[2] * R[i, 2]
        drift[f, 0] = prm[_RADIUS] * wW[1]
        drift[f, 1] = -prm[_RADIUS] * wW[0]
        s2 = 0.0
        for i in range(3):  # v̂ + R̂ v_rel − rolling
            e = T[0, i] + (vr[0] * R[i, 0] + vr[1] * R[i, 1] + vr[2] * R[i, 2]) - drift[f, i]
            s2 += e * e
        slide[f] = math.sqrt(s2)
    if prm[_SLIDE] > 0.0:  # drop the sliding feet, but keep the MIN_FEET slowest in contact
        n_keep = 0
        for f in range(4):
            if out_c[f] and slide[f] <= prm[_SLIDE]:
                n_keep += 1
        if n_keep >= MIN_FEET:
            for f in range(4):
                out_c[f] = out_c[f] and slide[f] <= prm[_SLIDE]
        else:
            keep = nb.carray(scratch.b1(4), (4,))
            keep[:] = False
            for _ in range(MIN_FEET):  # the slowest not yet kept (the first of equals)
                best = -1
                for f in range(4):
                    if out_c[f] and not keep[f] and (best < 0 or slide[f] < slide[best]):
                        best = f
                if best >= 0:
                    keep[best] = True
            for f in range(4):
                out_c[f] = out_c[f] and (keep[f] or slide[f] <= prm[_SLIDE])
    _propagate(T, b, P, quat, Rf, cont, gyro, acc, dt, drift, prm)
    _correct(T, b, P, quat, Rf, cont, out_c, feet, prm)
    for i in range(3):
        out[i] = T[1, i]
        out[16 + i] = T[0, i]
        out[19 + i] = w_meas[i] - b[i]
    out[3], out[4], out[5], out[6] = quat[1], quat[2], quat[3], quat[0]
    for i in range(9):
        out[7 + i] = Rf[i]


#: :func:`tick_packed`'s pack, as the kinds it reads (:class:`~quadarm.packs.Pack`): the
#: filter's T, b, P, quaternion, flat R and contact set, the estimate's buffer, the legs'
#: chains and the parameters
TICK_PACK = "f2 f1 f2 f1 f1 b1 f1 f3 f1"


@nb.njit(cache=True)
def tick_packed(P, q, qd, tau, gyro, acc, w_meas, dt, sched, out_c):  # type: ignore[no-untyped-def]
    """:func:`tick` with the filter's arrays from its pack ``P`` (:data:`TICK_PACK`)."""
    tick(
        q, qd, tau, gyro, acc, w_meas, dt, sched, f2(P, 0), f1(P, 1), f2(P, 2), f1(P, 3),
        f1(P, 4), b1(P, 5), out_c, f1(P, 6), f3(P, 7), f1(P, 8),
    )  # fmt: skip


class FastTick:
    """The compiled tick on an :class:`InvariantEkf`'s arrays and a
    :class:`ContactEstimator`'s model (see the module docstring).

    Args:
        ekf: the filter whose state is advanced (it keeps owning it: reset it as usual).
        contact: the contact estimator (threshold, kinematic model).
        chain: :func:`leg_chains` of its kinematics.
        force_contact: confirm the schedule with the foot force.
        radius_m: foot radius for the rolling (0: none).
        slide_mps: the slide check's speed (0: none), as in
            :class:`~quadarm.sim.sensing.SensingConfig`.
    """

    def __init__(
        self,
        ekf: InvariantEkf,
        contact: ContactEstimator,
        chain: np.ndarray,
        force_contact: bool,
        radius_m: float,
        slide_mps: float,
    ) -> None:
        if not np.array_equal(GRAVITY_W, [0.0, 0.0, -9.81]):
            raise AssertionError("the kernel assumes gravity (0, 0, −9.81)")
        cfg = ekf.config
        self.ekf = ekf
        self.chain = chain
        prm = np.zeros(N_PARAMS)
        prm[_THR] = contact.threshold_N
        prm[_FORCE] = 1.0 if force_contact else 0.0
        prm[_RADIUS] = radius_m
        prm[_SLIDE] = slide_mps
        prm[_ACC2] = cfg.acc_noise**2
        prm[_BG2] = cfg.gyro_bias_walk**2
        prm[_BA2] = cfg.acc_bias_walk**2
        prm[_SLIP2] = cfg.foot_slip**2
        prm[_GYR2] = cfg.gyro_noise**2
        self.prm = prm
        self._sigma: np.ndarray | None = None
        self.out = np.zeros(22)
        #: tick_packed's pack, with the filter's P and contact arrays it was made of (the
        #: filter's Python path replaces them)
        self._pack: tuple[np.ndarray, np.ndarray, Pack] | None = None

    def step(self, raw: ImuMeasurement, sched: np.ndarray, out_contact: np.ndarray) -> Measurement:
        """One tick on the reading ``raw`` with the schedule's stance ``sched`` (4,) bool; the
        contact used goes to ``out_contact``; returns what ``InvariantEkf.estimate`` would."""
        imu = raw.imu
        slots = self.slots()
        try:
            tick_packed(
                slots, raw.q, raw.qd, raw.tau, imu.gyro_B, imu.acc_B, raw.w_base_B, imu.dt,
                sched, out_contact,
            )  # fmt: skip
        except ValueError as exc:  # the Cholesky factorisation's refusal
            raise SolverError(f"FastTick: {exc}") from exc
        return self.estimate(raw.t, raw.q, raw.qd, raw.tau)

    def slots(self) -> np.ndarray:
        """This tick's :func:`tick_packed` pack (the filter's noise parameters and arrays as
        they are now: a reset replaces them)."""
        ekf = self.ekf
        if ekf._sigma_s2 is not self._sigma:  # the filter's reset sets it
            self._sigma = ekf._sigma_s2
            self.prm[_SIG:] = self._sigma
        pack = self._pack
        if pack is None or pack[0] is not ekf.P or pack[1] is not ekf.contact:
            arrays = [ekf.T, ekf.b, ekf.P, ekf._quat, ekf._R_flat, ekf.contact, self.out]
            pack = self._pack = (
                ekf.P,
                ekf.contact,
                Pack([*arrays, self.chain, self.prm], TICK_PACK),
            )
        return pack[2].slots

    def estimate(self, t: float, q: np.ndarray, qd: np.ndarray, tau: np.ndarray) -> Measurement:
        """The :class:`Measurement` of the tick just run: the joints' readings ``q``, ``qd``,
        ``tau`` (kept, not copied) and the estimate, copied out of the kernel's buffer."""
        o = self.out.copy()  # one fresh buffer per tick; the fields are views of it
        # positional, in the fields' order (t, q, qd, tau, p_base_W, quat_base_xyzw,
        # R_base_to_world, v_base_W, w_base_B): keywords cost ≈ 0.5 µs more a call
        return Measurement(t, q, qd, tau, o[0:3], o[3:7], o[7:16].reshape(3, 3), o[16:19], o[19:22])


__all__ = ["MIN_FEET", "TICK_PACK", "FastTick", "leg_chains", "tick", "tick_packed"]
