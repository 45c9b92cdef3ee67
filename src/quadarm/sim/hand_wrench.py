"""Forces at the hand from the plant: the contact force between geoms (for metrics) and a wrist
force/torque sensor (for the hand's impedance and force control).

MuJoCo's ``mj_contactForce`` gives a contact's force in its contact frame, whose first axis is
the normal from ``geom1`` to ``geom2``; that force acts on ``geom2`` (and its opposite on
``geom1``). The contacts of one tick are selected in one compiled pass (:func:`_touching`);
only the few that match are read.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numba as nb
import numpy as np
from numpy.typing import NDArray

from quadarm.control.so3 import cross3, cross_rows
from quadarm.errors import check_range
from quadarm.sim.plant import Plant

FloatArray = NDArray[np.float64]


def contact_wrench_W(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    on: NDArray[np.bool_],
    by: NDArray[np.bool_] | None = None,
    point_W: FloatArray | None = None,
) -> FloatArray:
    """The contact force [N] and its torque about ``point_W`` [N·m] (6,), world frame, that the
    geoms ``by`` (a mask over the model's geoms; ``None``: every geom not in ``on``) exert on
    the geoms ``on`` (a mask), summed over the current contacts."""
    out = np.zeros(6)
    n = data.ncon
    if n == 0:
        return out
    contacts = data.contact
    index, negate = _touching(contacts.geom[:n], on, ~on if by is None else by)
    if index.size == 0:
        return out
    f6 = np.zeros(6)
    for i, neg in zip(index.tolist(), negate.tolist(), strict=True):
        mujoco.mj_contactForce(model, data, i, f6)
        frame = contacts.frame[i].reshape(3, 3)
        f = frame.T @ f6[:3]
        if neg:
            f = -f
        out[:3] += f
        if point_W is not None:
            out[3:] += cross3(contacts.pos[i] - point_W, f)
    return out


@nb.njit(cache=True)
def _touching(pairs, on, other):  # type: ignore[no-untyped-def]
    """The contacts (rows of ``pairs``, the geom pairs) between a geom ``on`` and a geom
    ``other`` (masks over the geoms), in order, and per contact whether the ``on`` geom is
    ``geom1`` (the contact's force then acts on it with the opposite sign)."""
    index = np.empty(pairs.shape[0], dtype=np.int64)
    negate = np.empty(pairs.shape[0], dtype=np.bool_)
    k = 0
    for i in range(pairs.shape[0]):
        g1, g2 = pairs[i, 0], pairs[i, 1]
        on1 = on[g1] and other[g2]  # force on geom1: −
        if (on[g2] and other[g1]) or on1:  # force on geom2: + the contact's force
            index[k] = i
            negate[k] = on1
            k += 1
    return index[:k], negate[:k]


def subtree_bodies(model: mujoco.MjModel, root: int) -> NDArray[np.bool_]:
    """Mask over bodies: ``root`` and every body below it."""
    mask = np.zeros(model.nbody, dtype=bool)
    mask[root] = True
    for b in range(root + 1, model.nbody):  # MuJoCo orders a child after its parent
        mask[b] = mask[model.body_parentid[b]]
    return mask


def hand_root_body(plant: Plant) -> int:
    """The hand's first body: the one the arm's last joint moves."""
    m = plant.model
    return int(m.jnt_bodyid[m.joint(plant.desc.arm_joints[-1]).id])


@dataclass(frozen=True)
class HandWrenchSensorConfig:
    """A wrist force/torque sensor.

    Attributes:
        force_std_N: white noise on each force axis [N] (0 … 50).
        torque_std_Nm: white noise on each torque axis [N·m] (0 … 5).
        seed: the noise generator's seed.
    """

    force_std_N: float = 0.0
    torque_std_Nm: float = 0.0
    seed: int = 0

    def __post_init__(self) -> None:
        check_range("force_std_N", self.force_std_N, 0.0, 50.0, "N")
        check_range("torque_std_Nm", self.torque_std_Nm, 0.0, 5.0, "N·m")


class HandWrenchSensor:
    """The external wrench on the hand, as a compensated wrist force/torque sensor between the
    arm's last joint and the hand reads it: force [N] and torque about the end-effector point
    [N·m], in the end-effector frame (6,), noise added.

    "The hand" is the last arm link (the body the arm's last joint moves) and every body below
    it (end effector, tool bodies fixed to it, payload). Not the end-effector frame's parent:
    where the robot file puts fixed bodies between the last link and the end effector (the
    Z1's ``gripperStator``) that parent has no geometry and the last link's own collision
    shape, which reaches lower than the tip, was left out (the impedance experiment's table
    then touched it unseen and the arm pushed to its torque limits, measured on b1-z1). What
    acts on it from outside: contacts with every geom that is not the hand's, and forces
    applied to its bodies (``xfrc_applied``, e.g. a
    :class:`~quadarm.experiments.events.BodyWrench` on the hand). Its own weight and inertia
    are not read (a sensor compensates its tool's; the payload's weight is not external).
    """

    def __init__(self, plant: Plant, config: HandWrenchSensorConfig | None = None) -> None:
        self.plant = plant
        self.config = config if config is not None else HandWrenchSensorConfig()
        m = plant.model
        self.bodies = subtree_bodies(m, hand_root_body(plant))
        self.body_ids = np.flatnonzero(self.bodies)
        self.geoms = self.bodies[m.geom_bodyid] & (m.geom_contype | m.geom_conaffinity > 0)
        self._rng = np.random.default_rng(self.config.seed)
        self._std = np.r_[
            np.full(3, self.config.force_std_N), np.full(3, self.config.torque_std_Nm)
        ]

    def wrench_W(self) -> FloatArray:
        """The true external wrench on the hand (world frame, torque about the hand point)."""
        p = self.plant
        d = p.data
        point = d.site_xpos[p.ee_site_id]
        w = contact_wrench_W(p.model, d, self.geoms, None, point)
        applied = d.xfrc_applied[self.body_ids]
        if np.any(applied):
            arm = d.xipos[self.body_ids] - point  # xfrc acts at each body's CoM
            w[:3] += applied[:, :3].sum(axis=0)
            w[3:] += applied[:, 3:].sum(axis=0) + cross_rows(arm, applied[:, :3]).sum(axis=0)
        return w

    def __call__(self) -> FloatArray:
        """The reading: the wrench in the end-effector frame, noise added."""
        d = self.plant.data
        R = d.site_xmat[self.plant.ee_site_id].reshape(3, 3)  # ee site: the ee frame's axes
        w = self.wrench_W()
        out = np.concatenate((R.T @ w[:3], R.T @ w[3:]))
        if self.config.force_std_N or self.config.torque_std_Nm:
            out += self._rng.normal(0.0, 1.0, 6) * self._std
        return out
