"""The plant's ground truth (:meth:`~quadarm.sim.plant.Plant.ground_truth`) gathered in one
compiled call: the trunk subtree's CoM, the base position, the trunk's rotation matrix and the
feet's sites, copied from MuJoCo's arrays into one buffer whose slices the fields view. Copies
only, so the Python path's values (tests/test_ground_truth.py compares the two on a walk)."""

from __future__ import annotations

import numba as nb
import numpy as np

from quadarm.packs import f1, f2, i1

#: The buffer's segments: CoM (3), base position (3), rotation (9), then the feet (3 each).
COM, P, R, FEET = 0, 3, 6, 15


@nb.njit(cache=True)
def gather(
    subtree_com: np.ndarray,  # (nbody, 3) MuJoCo's data.subtree_com
    qpos: np.ndarray,
    xmat: np.ndarray,  # (nbody, 9)
    site_xpos: np.ndarray,  # (nsite, 3)
    trunk: int,
    feet: np.ndarray,  # (n_feet,) site ids
    out: np.ndarray,  # (15 + 3 n_feet,)
) -> None:
    """``subtree_com[trunk]``, ``qpos[:3]``, ``xmat[trunk]`` and ``site_xpos[feet]`` into
    ``out`` (the segments above)."""
    for i in range(3):
        out[COM + i] = subtree_com[trunk, i]
        out[P + i] = qpos[i]
    for i in range(9):
        out[R + i] = xmat[trunk, i]
    for k in range(feet.shape[0]):
        for i in range(3):
            out[FEET + 3 * k + i] = site_xpos[feet[k], i]


#: :func:`gather_packed`'s pack, as the kinds it reads (:class:`~quadarm.packs.Pack`)
GATHER_PACK = "f2 f1 f2 f2 i1"


@nb.njit(cache=True)
def gather_packed(P, trunk, out):  # type: ignore[no-untyped-def]
    """:func:`gather` with the plant's arrays from its pack ``P`` (:class:`~quadarm.packs.Pack`
    of MuJoCo's ``subtree_com``, ``qpos``, ``xmat`` and ``site_xpos`` and the feet's site ids,
    in that order)."""
    gather(f2(P, 0), f1(P, 1), f2(P, 2), f2(P, 3), trunk, i1(P, 4), out)
