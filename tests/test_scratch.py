"""Work arrays on a compiled function's stack (quadarm.scratch): they hold what is written,
do not overlap, are aligned as Numba's heap arrays are, refuse a size that is not a literal,
and the kernels of the tick that use them allocate nothing on the heap per call (counted by
Numba's own allocation statistics, so the count is the runtime's, not ours)."""

from __future__ import annotations

import numba as nb
import numpy as np
import pytest
from numba.core.errors import TypingError

from conftest import ROBOTS, desc, heap_allocations_per_call
from quadarm import scratch


@nb.njit
def _fill_two() -> tuple[float, float, int, bool, int, int]:
    a = nb.carray(scratch.f8(9), (3, 3))
    b = nb.carray(scratch.f8(4), (4,))
    i = nb.carray(scratch.i8(3), (3,))
    f = nb.carray(scratch.b1(2), (2,))
    for r in range(3):
        for c in range(3):
            a[r, c] = 10.0 * r + c
        i[r] = -r
    b[:] = 7.5
    f[0], f[1] = True, False
    return a.sum(), b.sum(), i.sum(), f[0] and not f[1], a.ctypes.data, b.ctypes.data


def test_scratch_arrays_hold_their_values_apart_and_aligned() -> None:
    sa, sb, si, flags, pa, pb = _fill_two()
    assert sa == sum(10.0 * r + c for r in range(3) for c in range(3))
    assert sb == 30.0 and si == -3 and flags
    assert pa % scratch.ALIGN == 0 and pb % scratch.ALIGN == 0
    assert abs(pa - pb) >= 4 * 8  # b's four doubles do not overlap a's nine


def test_scratch_refuses_a_size_that_is_not_a_literal() -> None:
    @nb.njit
    def dynamic(n):  # type: ignore[no-untyped-def]
        return nb.carray(scratch.f8(n), (n,)).shape[0]

    with pytest.raises(TypingError):
        dynamic(3)


def test_scratch_does_not_allocate() -> None:
    @nb.njit
    def stack(x):  # type: ignore[no-untyped-def]
        a = nb.carray(scratch.f8(3), (3,))
        for k in range(3):
            a[k] = x[k] * 2.0
        x[0] = a[0] + a[1] + a[2]

    @nb.njit
    def heap(x):  # type: ignore[no-untyped-def]
        a = np.empty(3)
        for k in range(3):
            a[k] = x[k] * 2.0
        x[0] = a[0] + a[1] + a[2]

    x = np.ones(3)
    assert heap_allocations_per_call(heap, x) == 1.0  # the count sees a heap array
    assert heap_allocations_per_call(stack, x) == 0.0


@pytest.mark.parametrize("robot", ROBOTS)
def test_leg_chains_and_ik_allocate_nothing(robot: str) -> None:
    """The legs' chain products (the EKF's, the IK's and the feet's FK), the IK's Newton
    steps and its rates: no heap array per call."""
    from quadarm.control import leg_ik_kernel
    from quadarm.control.leg_ik import LegIK
    from quadarm.estimation.ekf_kernel import _legs

    ik = LegIK(desc(None, robot))
    if ik.chain is None:
        pytest.skip(f"{robot}: legs not taken by the compiled path")
    d = desc(None, robot)
    q = np.array([[d.home.get(j, 0.0) for j in d.leg_joints[leg]] for leg in d.legs])
    feet, J, Jw, g = np.empty((4, 3)), np.empty((4, 3, 3)), np.empty((4, 3, 3)), np.empty(12)
    g_B = np.array([0.0, 0.0, -9.81])
    assert heap_allocations_per_call(_legs, ik.chain, q.ravel().copy(), g_B, feet, J, Jw, g) == 0
    target = ik.foot_positions_B(q) + 0.01
    sol = q.copy()
    args = (ik.chain, target, sol, ik.lower, ik.upper, ik.damping, 2, ik._kq, ik._kfeet, ik._J,
            ik._kJw, ik._kg, ik._kg0)  # fmt: skip
    assert heap_allocations_per_call(leg_ik_kernel.solve, *args) == 0
    out = np.empty((4, 3))
    assert heap_allocations_per_call(leg_ik_kernel.rates, ik._J, np.ones((4, 3)), 1e-6, out) == 0
