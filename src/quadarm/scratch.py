"""Work arrays on a compiled function's own stack: :func:`f8`, :func:`i8`, :func:`b1`.

Every ``np.empty`` in a Numba function is a heap allocation with its reference-counted
descriptor, and its release at the end: ≈ 30 µs per thousand here (measured alone: three small
``np.empty`` in a loop, ≈ 95 ns an iteration against < 1 ns for the same arrays on the stack).
The closed-loop tick's compiled calls made ≈ 100 of them a tick, most of them fixed-size work
arrays of a few numbers (the legs' chain products, the EKF's 3×3 blocks).

``nb.carray(f8(9), (3, 3))`` is such an array in the frame of the function that writes it:
``f8(n)`` reserves ``n`` float64 in the function's entry block (LLVM's ``alloca``, aligned to
32 bytes as Numba's heap arrays are), and :func:`numba.carray` views them without a
descriptor, so nothing is allocated, counted or freed. The contents start undefined, as
``np.empty``'s. ``n`` must be a literal integer.

Such an array lives until its function returns: it must not be returned, stored in an array or
object that outlives the call, or handed to code that keeps it. Passing it to a function that
only reads and writes it during the call (the kernels here) is what it is for. The arithmetic
on it is the arithmetic on the heap array it replaces, so the results are the same bits.

:func:`dot_into` is ``out[:] = np.dot(a, b)`` the same way: the product into such an array,
then copied, which is what Numba's ``np.dot(a, b)`` does with its own result (``np.empty``, then
the three-argument ``np.dot``), so the same BLAS routine sees the same shapes and alignment.
"""

from __future__ import annotations

import numba as nb
import numpy as np
from numba import types
from numba.core import cgutils
from numba.extending import intrinsic

#: the alignment [bytes] of the reserved memory: Numba's own for array data
ALIGN = 32


def _stack_of(dtype: types.Type):  # type: ignore[no-untyped-def]
    """An intrinsic: ``n`` (a literal integer) elements of ``dtype`` on the caller's stack, as
    a typed pointer."""

    @intrinsic
    def reserve(typingctx, n):  # type: ignore[no-untyped-def]
        if not isinstance(n, types.IntegerLiteral) or n.literal_value < 1:
            return None
        size = int(n.literal_value)
        sig = types.CPointer(dtype)(n)

        def codegen(context, builder, signature, args):  # type: ignore[no-untyped-def]
            ptr = cgutils.alloca_once(builder, context.get_data_type(dtype), size=size)
            ptr.align = ALIGN
            return ptr

        return sig, codegen

    return reserve


f8 = _stack_of(types.float64)
"""``f8(n)``: ``n`` float64 on the calling compiled function's stack (a pointer for
:func:`numba.carray`)."""
i8 = _stack_of(types.int64)
"""``i8(n)``: ``n`` int64 on the caller's stack."""
b1 = _stack_of(types.boolean)
"""``b1(n)``: ``n`` booleans on the caller's stack."""

#: :func:`dot_into`'s products of up to this many values are made on the stack (the GRF QP's
#: 12 × 12 Hessian of four stance feet; larger: NumPy's heap result)
DOT_CAP = 144


@nb.njit(cache=True)
def dot_into(a, b, out):  # type: ignore[no-untyped-def]
    """``out[:] = np.dot(a, b)``, the product made in an aligned work array on this call's
    stack (up to :data:`DOT_CAP` values) and copied (module doc)."""
    n = out.size
    if n > DOT_CAP:
        out[:] = np.dot(a, b)
        return
    t = nb.carray(f8(DOT_CAP), (DOT_CAP,))[:n].reshape(out.shape)
    np.dot(a, b, t)
    out[:] = t


__all__ = ["ALIGN", "DOT_CAP", "b1", "dot_into", "f8", "i8"]
