"""DAQP's C solver called from compiled code: the GRF QP's solve without the Python call.

``daqp.solve`` (the package's Cython wrapper) checks its five arrays, makes the output arrays
and the settings, calls the C function ``daqp_quadprog`` and builds a dict of the results;
measured on this machine, the call costs ≈ 6.3 µs where DAQP's own work on the GRF QP is
≈ 2.4 µs (docs/architecture.md, "The GRF QP"). The wheel exports ``daqp_quadprog``, so a
compiled (Numba) call can reach the same C function with the same problem: this module finds
its address (:data:`QUADPROG`), describes the three C structs it takes (``DAQPProblem``,
``DAQPSettings``, ``DAQPResult``, as DAQP 0.11's ``types.h`` and ``api.h`` declare them) and
gives :func:`call3`, a Numba intrinsic that calls a ``void f(void*, void*, void*)`` through an
address. The settings are DAQP's defaults (``daqp_default_settings``, the values
``daqp.solve``'s keyword defaults take from the same constants), so the solver receives what
``daqp.solve`` gives it, and returns the same bits (tests/test_daqp_direct.py: random
problems, infeasible ones, random GRF problems on either call; tests/test_grf_fast.py's
recorded walk runs on this call).

The struct layouts are those of the versions in :data:`SUPPORTED_VERSIONS`; with any other
installed version :data:`QUADPROG` is ``None`` and the GRF path calls ``daqp.solve`` as before
(the layout of a C struct cannot be read from the wheel, and a wrong one would corrupt memory).
"""

from __future__ import annotations

import ctypes
from importlib import metadata

import numba as nb
import numpy as np
from llvmlite import ir
from numba import types
from numba.extending import intrinsic

__all__ = [
    "QUADPROG",
    "SUPPORTED_VERSIONS",
    "DaqpCall",
    "call3",
    "quadprog",
]

#: DAQP versions whose struct layouts below are checked (tests/test_daqp_direct.py)
SUPPORTED_VERSIONS = ("0.11.0",)


class Problem(ctypes.Structure):
    """``DAQPProblem`` (types.h): ``blower ≤ A x ≤ bupper``, the first ``ms`` rows simple
    bounds, ``sense`` the constraints' state (DAQP writes its working set there)."""

    _fields_ = [
        ("n", ctypes.c_int),
        ("m", ctypes.c_int),
        ("ms", ctypes.c_int),
        ("H", ctypes.c_void_p),
        ("f", ctypes.c_void_p),
        ("A", ctypes.c_void_p),
        ("bupper", ctypes.c_void_p),
        ("blower", ctypes.c_void_p),
        ("sense", ctypes.c_void_p),
        ("break_points", ctypes.c_void_p),
        ("nh", ctypes.c_int),
        ("problem_type", ctypes.c_int),
    ]


class Settings(ctypes.Structure):
    """``DAQPSettings`` (types.h)."""

    _fields_ = [
        ("primal_tol", ctypes.c_double),
        ("dual_tol", ctypes.c_double),
        ("zero_tol", ctypes.c_double),
        ("pivot_tol", ctypes.c_double),
        ("progress_tol", ctypes.c_double),
        ("cycle_tol", ctypes.c_int),
        ("iter_limit", ctypes.c_int),
        ("fval_bound", ctypes.c_double),
        ("eps_prox", ctypes.c_double),
        ("eta_prox", ctypes.c_double),
        ("rho_soft", ctypes.c_double),
        ("rel_subopt", ctypes.c_double),
        ("abs_subopt", ctypes.c_double),
        ("sing_tol", ctypes.c_double),
        ("refactor_tol", ctypes.c_double),
        ("time_limit", ctypes.c_double),
        ("w_soft", ctypes.c_double),
        ("eq_reduction", ctypes.c_int),
        ("presolve", ctypes.c_int),
    ]


class Result(ctypes.Structure):
    """``DAQPResult`` (api.h): the solver writes ``x``, ``lam`` (through the pointers) and the
    scalars."""

    _fields_ = [
        ("x", ctypes.c_void_p),
        ("lam", ctypes.c_void_p),
        ("fval", ctypes.c_double),
        ("soft_slack", ctypes.c_double),
        ("exitflag", ctypes.c_int),
        ("iter", ctypes.c_int),
        ("nodes", ctypes.c_int),
        ("solve_time", ctypes.c_double),
        ("setup_time", ctypes.c_double),
    ]


#: words (8 bytes) of each struct in :attr:`DaqpCall.words`
RES_WORDS, SET_WORDS, PROB_WORDS = 8, 17, 10
#: the live structs' words, then their templates (copied over them before each call)
N_LIVE = RES_WORDS + SET_WORDS + PROB_WORDS
#: ``exitflag``'s index in the words seen as int32 (byte offset 32 of the result)
EXITFLAG_I32 = Result.exitflag.offset // 4
#: ``fval``'s index in the words seen as float64
FVAL_F64 = Result.fval.offset // 8


def _find_quadprog() -> tuple[int | None, Settings | None]:
    """The address of ``daqp_quadprog`` and DAQP's default settings, or (None, None) where the
    installed DAQP is not a supported version or does not export them."""
    try:
        version = metadata.version("daqp")
    except metadata.PackageNotFoundError:
        return None, None
    sizes = (ctypes.sizeof(Result), ctypes.sizeof(Settings), ctypes.sizeof(Problem))
    if version not in SUPPORTED_VERSIONS or sizes != (8 * RES_WORDS, 8 * SET_WORDS, 8 * PROB_WORDS):
        return None, None  # another layout (or not an LP64 machine, where the sizes differ)
    import daqp

    try:
        lib = ctypes.CDLL(daqp.__file__)
        fn = lib.daqp_quadprog
        defaults = lib.daqp_default_settings
    except (OSError, AttributeError):
        return None, None
    address = ctypes.cast(fn, ctypes.c_void_p).value
    if not address:
        return None, None
    settings = Settings()
    defaults(ctypes.byref(settings))
    return int(address), settings


#: ``daqp_quadprog``'s address (None: call ``daqp.solve``), and the settings it gets
QUADPROG, DEFAULT_SETTINGS = _find_quadprog()


class DaqpCall:
    """What one QP's compiled DAQP call reads and writes, for fixed arrays.

    ``words`` holds the result, settings and problem structs (the live ones, then templates
    the compiled call copies over them first, as ``daqp.solve`` makes them fresh each call);
    ``sense`` the constraints' states, zeroed before each call: a cold start, as
    ``daqp.solve`` without a warm start gives (DAQP 0.11 copies it and leaves it unchanged;
    the zeroing keeps the cold start whatever a version does with it); ``x`` and ``lam`` the
    solution and its duals; ``ptrs`` the addresses the compiled call passes. ``H`` (k × k),
    ``f`` (k,), ``A`` (p × k) and ``lower``/``upper`` (p,) must be C-contiguous float64
    arrays that live as long as this object (the structs hold their addresses).
    """

    def __init__(
        self,
        H: np.ndarray,
        f: np.ndarray,
        A: np.ndarray,
        upper: np.ndarray,
        lower: np.ndarray,
    ) -> None:
        if DEFAULT_SETTINGS is None:
            raise RuntimeError("the installed DAQP has no supported direct call")
        for name, a in (("H", H), ("f", f), ("A", A), ("upper", upper), ("lower", lower)):
            if a.dtype != np.float64 or not a.flags.c_contiguous:
                raise ValueError(f"{name} must be a C-contiguous float64 array")
        k = f.shape[0]
        p = upper.shape[0]
        if H.shape != (k, k) or A.shape[1] != k or lower.shape != (p,) or A.shape[0] > p:
            raise ValueError("H, f, A, upper, lower: shapes do not make one QP")
        self._keep = (H, f, A, upper, lower)
        self.sense = np.zeros(p, dtype=np.intc)
        self.x = np.empty(k)
        self.lam = np.empty(p)
        self.words = np.zeros(2 * N_LIVE, dtype=np.uint64)
        result = Result(self.x.ctypes.data, self.lam.ctypes.data if p else None)
        problem = Problem(
            k, p, p - A.shape[0], H.ctypes.data, f.ctypes.data,
            A.ctypes.data if A.shape[0] else None, upper.ctypes.data if p else None,
            lower.ctypes.data if p else None, self.sense.ctypes.data if p else None, None, 0, 0,
        )  # fmt: skip
        template = self.words[N_LIVE:]
        template[:RES_WORDS] = np.frombuffer(bytes(result), dtype=np.uint64)
        template[RES_WORDS : RES_WORDS + SET_WORDS] = np.frombuffer(
            bytes(DEFAULT_SETTINGS), dtype=np.uint64
        )
        template[RES_WORDS + SET_WORDS :] = np.frombuffer(bytes(problem), dtype=np.uint64)
        live = self.words.ctypes.data
        #: the function and the live structs' addresses, in ``daqp_quadprog``'s argument
        #: order (result, problem, settings)
        self.ptrs = np.array(
            [QUADPROG, live, live + 8 * (RES_WORDS + SET_WORDS), live + 8 * RES_WORDS],
            dtype=np.int64,
        )

    def solve(self) -> tuple[np.ndarray, float, int, np.ndarray]:
        """``daqp.solve``'s ``x``, ``fval``, ``exitflag`` and ``info["lam"]`` (copies; ``x``
        and ``lam`` as DAQP left them where it found no solution)."""
        flag = quadprog(self.ptrs, self.words, self.sense)
        fval = float(self.words[:N_LIVE].view(np.float64)[FVAL_F64])
        return self.x.copy(), fval, int(flag), self.lam.copy()


@intrinsic
def call3(typingctx, fn, a, b, c):  # type: ignore[no-untyped-def]
    """``((void (*)(void*, void*, void*)) fn)(a, b, c)`` for integer addresses (compiled
    code only)."""
    if not all(isinstance(t, types.Integer) for t in (fn, a, b, c)):
        return None
    sig = types.void(fn, a, b, c)

    def codegen(context, builder, signature, args):  # type: ignore[no-untyped-def]
        p8 = ir.IntType(8).as_pointer()
        fnty = ir.FunctionType(ir.VoidType(), [p8, p8, p8])
        target = builder.inttoptr(args[0], fnty.as_pointer())
        builder.call(target, [builder.inttoptr(v, p8) for v in args[1:]])
        return context.get_dummy_value()

    return sig, codegen


@nb.njit(cache=True)
def quadprog(ptrs: np.ndarray, words: np.ndarray, sense: np.ndarray) -> int:
    """``daqp_quadprog`` on the QP of one :class:`DaqpCall` (its ``ptrs``, ``words``,
    ``sense``): the templates copied over the live structs and ``sense`` zeroed, as
    ``daqp.solve`` makes them; returns the exit flag."""
    words[:N_LIVE] = words[N_LIVE:]
    sense[:] = 0
    call3(ptrs[0], ptrs[1], ptrs[2], ptrs[3])  # type: ignore[call-arg]
    return int(words.view(np.int32)[EXITFLAG_I32])
