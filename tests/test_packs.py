"""quadarm.packs: arrays handed to compiled calls by address."""

from __future__ import annotations

import gc

import numba as nb
import numpy as np
import pytest

from quadarm.packs import Pack, b1, c1, f1, f2, f3, i1, u1


@nb.njit(cache=True)
def _read_and_write(slots):  # type: ignore[no-untyped-def]
    """Each slot read back as its kind; writes through the 1-, 2- and 3-D views."""
    x, y, z = f1(slots, 0), f2(slots, 1), f3(slots, 2)
    x[1] = -1.0
    y[1, 2] = -2.0
    z[1, 2, 3] = -3.0
    return (
        x.sum(), y.sum(), z.sum(), i1(slots, 3).sum(), c1(slots, 4).sum(), u1(slots, 5).sum(),
        b1(slots, 6).sum(), y.shape[0], y.shape[1], z.shape[2],
    )  # fmt: skip


def test_every_kind_reads_the_arrays_and_writes_into_them() -> None:
    a = np.arange(3.0)
    b = np.arange(6.0).reshape(2, 3)
    c = np.arange(24.0).reshape(2, 3, 4)
    d = np.arange(5)
    e = np.arange(4, dtype=np.int32)
    f = np.arange(3, dtype=np.uint64)
    g = np.array([True, False, True])
    pack = Pack([a, b, c, d, e, f, g])
    assert pack.kinds == ("f1", "f2", "f3", "i1", "c1", "u1", "b1") and len(pack) == 7
    sums = _read_and_write(pack.slots)
    # the writes landed in the arrays themselves, and the sums saw them
    assert (a[1], b[1, 2], c[1, 2, 3]) == (-1.0, -2.0, -3.0)
    assert sums[:3] == (a.sum(), b.sum(), c.sum())
    assert sums[3:7] == (10, 6, 3, 2)
    assert sums[7:] == (2, 3, 4)


def test_a_pack_keeps_its_arrays_alive() -> None:
    pack = Pack([np.full(4, 2.5)])  # no other reference to the array
    gc.collect()
    junk = [np.zeros(4) for _ in range(100)]  # would reuse freed memory
    assert _sum1(pack.slots) == 10.0
    del junk


@nb.njit(cache=True)
def _sum1(slots):  # type: ignore[no-untyped-def]
    return f1(slots, 0).sum()


@pytest.mark.parametrize(
    "array",
    [
        np.zeros(3, dtype=np.float32),
        np.zeros((3, 4))[:, ::2],
        np.zeros((2, 2, 2, 2)),
        np.float64(1.0) * np.ones(()),
    ],
    ids=["float32", "strided", "4-D", "0-D"],
)
def test_arrays_a_view_cannot_be_made_of_are_refused(array: np.ndarray) -> None:
    with pytest.raises(ValueError, match=r"array 1: .*valid: float64, int64, int32"):
        Pack([np.zeros(2), array])


def test_a_pack_of_other_kinds_than_its_reader_expects_is_refused() -> None:
    """An index array of MuJoCo's (int32) where the reader takes int64 would be read as other
    memory: the pack refuses it where it is made."""
    Pack([np.zeros(3), np.zeros(2, dtype=np.int64)], "f1 i1")  # as expected
    with pytest.raises(ValueError, match="pack of kinds f1 c1; the reader expects f1 i1"):
        Pack([np.zeros(3), np.zeros(2, dtype=np.int32)], "f1 i1")
    with pytest.raises(ValueError, match="expects f1"):
        Pack([np.zeros(3), np.zeros(3)], "f1")
