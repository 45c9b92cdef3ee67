"""Leg inverse kinematics: joint angles that put each foot at a point given in the trunk frame.

Used for the joint-PD references of the stance legs (feet held where they are while the trunk
follows its reference) and of swing legs (their foot trajectory). Each HyQ leg has 3 joints for a
3-D foot position, so a few damped Newton steps on the 3×3 leg Jacobian converge; the solver is
warm-started with the previous solution, which makes one or two steps per tick enough.

Where the legs are four 3-joint revolute chains from the trunk (every built-in robot) the steps
run compiled (:mod:`quadarm.control.leg_ik_kernel`); elsewhere, or with ``compiled=False``,
through Pinocchio — the reference the compiled path is tested against.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from quadarm.robots.description import RobotDescription

LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


class LegIK:
    """Per-leg IK on a fixed-trunk Pinocchio model of the legs.

    Args:
        desc: robot description.
        iterations: Newton steps per call (1 at 1 kHz with warm start: the targets move little
            between ticks, so the error stays far below a millimetre).
        damping: Levenberg–Marquardt damping of the 3×3 solve [m²].
        compiled: use the compiled steps where the legs allow them (default); False: always
            Pinocchio's (the reference).
    """

    def __init__(
        self,
        desc: RobotDescription,
        iterations: int = 1,
        damping: float = 1e-6,
        compiled: bool = True,
    ):
        self.model = pin.buildModelFromXML(desc.urdf)  # fixed trunk: frames are in B
        self.data = self.model.createData()
        m = self.model
        self.legs = desc.legs
        self.frame_ids = [int(m.getFrameId(desc.foot_frames[leg])) for leg in desc.legs]
        self.q_idx = np.array(
            [[m.idx_qs[m.getJointId(j)] for j in desc.leg_joints[leg]] for leg in desc.legs]
        )
        self.v_cols = np.array(
            [[m.idx_vs[m.getJointId(j)] for j in desc.leg_joints[leg]] for leg in desc.legs]
        )
        names = [desc.leg_joints[leg] for leg in desc.legs]
        self.lower = np.array([[desc.limits[j].lower for j in row] for row in names])
        self.upper = np.array([[desc.limits[j].upper for j in row] for row in names])
        self.iterations = iterations
        self.damping = damping
        self._q = pin.neutral(m)
        self._flat_q = self.q_idx.ravel()
        n = len(desc.legs)
        self._J = np.zeros((n, 3, 3))
        self._e = np.zeros((n, 3))
        self._eye = damping * np.eye(3)
        #: The legs' chains for the compiled steps (``None``: the Pinocchio path runs).
        self.chain: np.ndarray | None = None
        if compiled:  # Numba is imported only here: a model-only user does not pay for it
            from quadarm.control import leg_ik_kernel
            from quadarm.estimation.ekf_kernel import leg_chains
            from quadarm.estimation.legs import LegKinematics

            self.chain = leg_chains(LegKinematics(desc))
            self._kernel = leg_ik_kernel
        self._kq = np.zeros(3 * n)
        self._kfeet = np.zeros((n, 3))
        self._kJw = np.zeros((n, 3, 3))
        self._kg = np.zeros(3 * n)
        self._kg0 = np.zeros(3)
        self._kJ2 = np.zeros((n, 3, 3))  # foot_positions_B's, so that joint_rates keeps _J
        self._kfeet_B = np.zeros((n, 3))  # foot_positions_W's trunk-frame feet
        if self.chain is not None:  # foot_positions_W's arrays in one argument
            from quadarm.packs import Pack

            self._feet_pack = Pack(
                [self.chain, self._kq, self._kfeet_B, self._kJ2, self._kJw, self._kg, self._kg0],
                leg_ik_kernel.FEET_PACK,
            )

    def foot_positions_W(self, leg_q: np.ndarray, R: np.ndarray, p: np.ndarray) -> np.ndarray:
        """Foot positions (4, 3) in the world frame for leg angles (4, 3) and the trunk pose
        (``R`` trunk to world, ``p`` its origin): ``p + feet_B Rᵀ``, in one compiled call on
        the compiled chain (the same bits as the NumPy expression on
        :meth:`foot_positions_B`, tests/test_leg_ik.py)."""
        if self.chain is None:
            return p + self.foot_positions_B(leg_q) @ R.T
        out = np.empty((len(self.legs), 3))
        self._kernel.feet_world_packed(self._feet_pack.slots, leg_q, R, p, out)
        return out

    def foot_positions_B(self, leg_q: np.ndarray) -> np.ndarray:
        """Foot positions (4, 3) in the trunk frame for leg angles (4, 3)."""
        if self.chain is not None:
            out = np.empty((len(self.legs), 3))
            k = self._kernel
            k.feet(self.chain, leg_q, self._kq, out, self._kJ2, self._kJw, self._kg, self._kg0)
            return out
        self._q[self.q_idx.ravel()] = leg_q.ravel()
        pin.framesForwardKinematics(self.model, self.data, self._q)
        return np.array([self.data.oMf[f].translation for f in self.frame_ids])

    def solve(
        self, p_feet_B: np.ndarray, guess: np.ndarray, iterations: int | None = None
    ) -> tuple[np.ndarray, float]:
        """Leg angles (4, 3) putting the feet at ``p_feet_B`` (4, 3).

        Returns the angles and the largest foot position error [m] before the last step. Each
        iteration solves the four 3×3 damped systems in one batched call.
        """
        q = self._q
        sol = np.array(guess, dtype=float, copy=True)
        err = np.inf
        n_iter = self.iterations if iterations is None else iterations
        J = self._J
        if self.chain is not None:
            err = self._kernel.solve(
                self.chain, np.ascontiguousarray(p_feet_B, dtype=float), sol, self.lower,
                self.upper, self.damping, n_iter, self._kq, self._kfeet, J, self._kJw, self._kg,
                self._kg0,
            )  # fmt: skip
            return sol, float(err)
        e = self._e
        for _ in range(n_iter):
            q[self._flat_q] = sol.ravel()
            pin.computeJointJacobians(self.model, self.data, q)
            pin.updateFramePlacements(self.model, self.data)
            for k, f in enumerate(self.frame_ids):
                e[k] = p_feet_B[k] - self.data.oMf[f].translation
                J[k] = pin.getFrameJacobian(self.model, self.data, f, LWA)[:3, self.v_cols[k]]
            err = float(np.abs(e).max())
            Jt = np.transpose(J, (0, 2, 1))
            step = np.linalg.solve(Jt @ J + self._eye, (Jt @ e[:, :, None]))[:, :, 0]
            sol += step
            np.clip(sol, self.lower, self.upper, out=sol)
        return sol, err

    def joint_rates(self, v_feet_B: np.ndarray) -> np.ndarray:
        """Leg joint rates (4, 3) giving foot velocities ``v_feet_B`` (4, 3) in the trunk frame,
        with the Jacobians of the last :meth:`solve`."""
        if self.chain is not None:
            out = np.empty((len(self.legs), 3))
            self._kernel.rates(
                self._J, np.ascontiguousarray(v_feet_B, dtype=float), self.damping, out
            )
            return out
        Jt = np.transpose(self._J, (0, 2, 1))
        return np.linalg.solve(Jt @ self._J + self._eye, (Jt @ v_feet_B[:, :, None]))[:, :, 0]
