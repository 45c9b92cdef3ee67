"""Arrays handed to a compiled call by address: a :class:`Pack`.

Numba's dispatcher unboxes every array argument of a call from Python on its own: hot, in
this host's faster phase, ≈ 0.06 µs an array of any dimension (read-only ≈ 0.085) and 0.02 µs
a float, on a call's own 0.08 µs (Numba 0.68; measured earlier, in slower phases, at 0.2 µs a
1-D array and 0.45 µs a 2-D one), so a kernel called every tick with forty arrays spends
≈ 2.5 µs before its first instruction (8–18 µs by the earlier figures). Most of
those arrays live as long as their controller does (work buffers, gains, the QP's buffers of a
stance set): a :class:`Pack` lists them once, each as its address and shape in one ``int64``
array, and the compiled side rebuilds each view (:func:`f1` … :func:`b1`) at no cost. The
arrays a tick makes anew (the measurement, the reference, the outputs) stay arguments.

A pack holds its arrays alive; whoever packs an array must keep it in place (written into, never
rebound) for as long as the pack is used. Nothing is computed differently: the kernels read and
write the same memory they did as arguments.
"""

from __future__ import annotations

from collections.abc import Sequence

import numba as nb
import numpy as np
from llvmlite import ir
from numba.core import types
from numba.extending import intrinsic

#: int64 words per array: the address and up to three extents
SLOT = 4

_KINDS = {
    np.dtype(np.float64): "f",
    np.dtype(np.int64): "i",
    np.dtype(np.int32): "c",
    np.dtype(np.uint64): "u",
    np.dtype(np.bool_): "b",
}


class Pack:
    """The addresses and shapes of ``arrays`` in order (C-contiguous; float64, int64, int32,
    uint64 or bool; 1 to 3 dimensions), as :attr:`slots`; ``kinds`` names each one's dtype and
    dimensions (``"f2"``: float64, 2-D), the reader the compiled side must use for that slot.

    ``expect``: the kinds the compiled side reads, space-separated (``"f1 i1 f3"``); a pack of
    other kinds is refused here (a reader of the wrong kind would read other memory)."""

    def __init__(self, arrays: Sequence[np.ndarray], expect: str | None = None) -> None:
        slots = np.zeros(SLOT * len(arrays), dtype=np.int64)
        kinds = []
        for i, a in enumerate(arrays):
            kind = _KINDS.get(a.dtype)
            if kind is None or not a.flags.c_contiguous or not 1 <= a.ndim <= 3:
                raise ValueError(
                    f"array {i}: {a.dtype} {a.shape} (C-contiguous: {a.flags.c_contiguous}); "
                    "valid: float64, int64, int32, uint64 or bool, C-contiguous, 1-3 dimensions"
                )
            slots[SLOT * i] = a.ctypes.data
            slots[SLOT * i + 1 : SLOT * i + 1 + a.ndim] = a.shape
            kinds.append(f"{kind}{a.ndim}")
        if expect is not None and tuple(expect.split()) != tuple(kinds):
            raise ValueError(f"pack of kinds {' '.join(kinds)}; the reader expects {expect}")
        self.slots = slots
        self.kinds = tuple(kinds)
        #: the arrays, in order (held alive while the addresses are used)
        self.arrays = tuple(arrays)

    def __len__(self) -> int:
        return len(self.arrays)


def _pointer_to(dtype: types.Type):  # type: ignore[no-untyped-def]
    """An intrinsic: an integer address as a typed pointer."""

    @intrinsic
    def as_pointer(typingctx, address):  # type: ignore[no-untyped-def]
        if not isinstance(address, types.Integer):
            return None
        sig = types.CPointer(dtype)(address)

        def codegen(context, builder, signature, args):  # type: ignore[no-untyped-def]
            target = context.get_value_type(signature.return_type)
            return builder.inttoptr(args[0], target)

        return sig, codegen

    return as_pointer


_f64 = _pointer_to(types.float64)
_i64 = _pointer_to(types.int64)
_i32 = _pointer_to(types.int32)
_u64 = _pointer_to(types.uint64)
_b = _pointer_to(types.boolean)
_ = ir  # llvmlite: the intrinsics' IR


@nb.njit(cache=True)
def f1(slots, i):  # type: ignore[no-untyped-def]
    """Slot ``i`` of a pack as a 1-D float64 array."""
    k = SLOT * i
    return nb.carray(_f64(slots[k]), (slots[k + 1],))


@nb.njit(cache=True)
def f2(slots, i):  # type: ignore[no-untyped-def]
    """Slot ``i`` as a 2-D float64 array."""
    k = SLOT * i
    return nb.carray(_f64(slots[k]), (slots[k + 1], slots[k + 2]))


@nb.njit(cache=True)
def f3(slots, i):  # type: ignore[no-untyped-def]
    """Slot ``i`` as a 3-D float64 array."""
    k = SLOT * i
    return nb.carray(_f64(slots[k]), (slots[k + 1], slots[k + 2], slots[k + 3]))


@nb.njit(cache=True)
def i1(slots, i):  # type: ignore[no-untyped-def]
    """Slot ``i`` as a 1-D int64 array."""
    k = SLOT * i
    return nb.carray(_i64(slots[k]), (slots[k + 1],))


@nb.njit(cache=True)
def c1(slots, i):  # type: ignore[no-untyped-def]
    """Slot ``i`` as a 1-D int32 array."""
    k = SLOT * i
    return nb.carray(_i32(slots[k]), (slots[k + 1],))


@nb.njit(cache=True)
def u1(slots, i):  # type: ignore[no-untyped-def]
    """Slot ``i`` as a 1-D uint64 array."""
    k = SLOT * i
    return nb.carray(_u64(slots[k]), (slots[k + 1],))


@nb.njit(cache=True)
def b1(slots, i):  # type: ignore[no-untyped-def]
    """Slot ``i`` as a 1-D bool array."""
    k = SLOT * i
    return nb.carray(_b(slots[k]), (slots[k + 1],))


__all__ = ["SLOT", "Pack", "b1", "c1", "f1", "f2", "f3", "i1", "u1"]
