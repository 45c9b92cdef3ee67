"""The floor under the closed-loop tick: its compiled work with nothing in between.

    python benchmarks/compiled_floor.py [--robot NAME] [--world realistic|oracle]
                                        [--rounds 5] [--ticks 2000] [--json out.json]

How much of a tick is the compiled work it has to do, and how much the Python and the Numba
dispatch around it? For each scenario of ``quadarm bench`` (standing; walking with the arm
moving and the payload estimator on, one tick of a swing phase and one of a CoM shift) a
round:

1. runs the scenario as ``quadarm bench`` does (:func:`quadarm.bench.run_scenario`): the
   tick's median (``tick_us``, the experiment loop's tick timed whole) and bare ``mj_step``
   from the same states (``mj_step_us``), the goals' measure;
2. goes on with the experiment loop's tick (:meth:`Loop.tick`: ``run_closed_loop``'s body
   without plant events) to the tick wanted and records every compiled (Numba) call that tick
   makes, with its arguments, at Numba's dispatcher: the kernels on the arrays and packs the
   tick used;
3. replays the recorded calls one after another ``ticks`` times, from Python
   (``calls_from_python_us``: the compiled work with its dispatch, no other Python) and inside
   one compiled function that makes the same calls (``calls_compiled_us``: the compiled work
   alone);
4. ``floor_us`` = ``calls_compiled_us`` + ``mj_step_us``: a tick made of the same compiled
   calls and the physics with nothing in between, and its ratio to bare ``mj_step``;
5. ``with_physics_us``: the replay with the physics inside the same compiled function (the
   plant's state after the recorded tick set again, ``mj_setState``, and ``mj_step``, both
   called by their addresses in MuJoCo's library), against the same two calls alone
   (``physics_alone_us``), blocks of the three replays alternated: the controller's and the
   physics' code and data sharing the caches, as they would in one compiled loop;
6. where the rest of today's tick goes: the experiment loop's tick with nothing timed inside
   it (``loop_tick_us``: :meth:`Loop.tick`'s median over ``ticks`` ticks, before the tick
   wanted is sought) against each of its stages (sensing, reference, controller, apply, loop
   statistics, tail) called alone, repeated hot on the recorded tick's inputs (``hot_us``):
   of it the stage's recorded compiled calls, each timed hot with its dispatch
   (``calls_us``), and the rest, the stage's Python (``python_us``: its arguments built, its
   results made into objects); ``in_tick_extra_us`` = ``loop_tick_us`` − the stages' hot
   sum − bare ``mj_step``: what the stages and the physics cost inside the tick beyond their
   hot cost (the caches).

:class:`Loop` is the call-by-call tick, the reference of the experiment loop's compiled tick
(:mod:`quadarm.experiments.compiled_tick`), which makes every scenario here in one call: what
is measured is the work that call does and what the call-by-call tick spends around it.

The Numba calls and ``mj_step`` are the tick's compiled work: the Python functions a walking
tick runs (cProfile) call no other MuJoCo or Pinocchio function but the payload's inertia
update (a native call, ≈ 0.1 µs). NumPy's copies of a few small arrays are left with the
Python.

A round builds its scenario anew (the replays rewrite the estimator's, the planner's and the
recorder's buffers with the same inputs over and over, so the loop is not run after them), and
every ratio is taken within one round: this host's speed changes by up to 1.5× between
minutes. The figures are medians over ``rounds`` (``--json``: with their ranges and each
round's), the calls' list from the last round.

What the replay leaves out: the Python a compiled loop would still need at the gait's events
(a touchdown, the next phase) and at a log chunk's write, each once in hundreds of ticks; and
the caches: replayed back to back, the calls run with their code and data warm, as a tick in
one compiled call would, not as today's tick, whose interpreter work evicts them (each stage
costs ≈ 1.5× inside the tick what it costs alone, docs/benchmarks.md).
"""

from __future__ import annotations

import argparse
import ctypes
import json
import statistics
import time
from collections.abc import Callable
from pathlib import Path
from tempfile import TemporaryDirectory
from typing import Any

import mujoco
import numba as nb
import numpy as np
from llvmlite import ir
from numba import types
from numba.core import dispatcher
from numba.extending import intrinsic

from quadarm import bench
from quadarm.experiments.loop import FALL_CHECK_TICKS, TickRecord, signals, torque_ratios
from quadarm.io.recorder import Recorder
from quadarm.robots.registry import DEFAULT_ROBOT

_CALL = dispatcher._DispatcherBase.__mro__[1].__call__  # the C dispatcher's own call
_REPLAYS: dict[tuple[Any, ...], Any] = {}


def _mujoco_functions() -> tuple[int, int]:
    """The addresses of MuJoCo's ``mj_setState`` and ``mj_step`` in the library the
    bindings load (0, 0: not found)."""
    lib = next(Path(mujoco.__file__).parent.glob("libmujoco.so*"), None)
    if lib is None:
        return 0, 0
    dll = ctypes.CDLL(str(lib))
    return tuple(
        int(ctypes.cast(f, ctypes.c_void_p).value or 0) for f in (dll.mj_setState, dll.mj_step)
    )  # type: ignore[return-value]


SET_STATE, STEP = _mujoco_functions()


@intrinsic
def _physics(typingctx, set_state, step, m, d, state, spec):  # type: ignore[no-untyped-def]
    """``mj_setState(m, d, state, spec); mj_step(m, d)`` by the functions' addresses."""
    sig = types.void(set_state, step, m, d, state, spec)

    def codegen(context, builder, signature, args):  # type: ignore[no-untyped-def]
        p8, i32 = ir.IntType(8).as_pointer(), ir.IntType(32)
        set_ty = ir.FunctionType(ir.VoidType(), [p8, p8, p8, i32])
        step_ty = ir.FunctionType(ir.VoidType(), [p8, p8])
        fs, fp, m, d, x, spec = args
        m, d, x = (builder.inttoptr(v, p8) for v in (m, d, x))
        builder.call(builder.inttoptr(fs, set_ty.as_pointer()), [m, d, x, builder.trunc(spec, i32)])
        builder.call(builder.inttoptr(fp, step_ty.as_pointer()), [m, d])
        return context.get_dummy_value()

    return sig, codegen


@nb.njit
def physics_alone(n, set_state, step, m, d, state, spec):  # type: ignore[no-untyped-def]
    """``n`` times the state set and one step, as :func:`_replay_function`'s replays make
    them."""
    for _ in range(n):
        _physics(set_state, step, m, d, state, spec)


class Recording:
    """The compiled calls made while :attr:`on`, as (dispatcher, arguments)."""

    def __init__(self) -> None:
        self.on = False
        self.calls: list[tuple[Any, tuple[Any, ...]]] = []

    def __enter__(self) -> Recording:
        rec = self

        def call(self: Any, *args: Any, **kwargs: Any) -> Any:
            if rec.on:
                if kwargs:
                    raise TypeError("a compiled call with keywords cannot be replayed")
                rec.calls.append((self, args))
            return _CALL(self, *args, **kwargs)

        setattr(dispatcher.Dispatcher, "__call__", call)  # noqa: B010 - a method replaced
        return self

    def __exit__(self, *exc: object) -> None:
        del dispatcher.Dispatcher.__call__


class Loop:
    """The experiment loop's tick (``run_closed_loop``'s body, without plant events and the
    progress bar) on a bench scenario, from its current state."""

    def __init__(self, sc: bench.Scenario, log: Path) -> None:
        self.sc = sc
        self.rec = Recorder(log, signals(sc.plant, sc.sensing is not None))
        self.tail = TickRecord(self.rec, sc.plant, sc.sensing, sc.stability_margin)
        self.stance: np.ndarray | None = None
        self.k = 1  # the loop's tick count; k % FALL_CHECK_TICKS == 0: a fall check
        self.max_ratio = 0.0
        self.last: tuple[Any, ...] = ()  # the last tick's time, measurement, reference, output

    def tick(self, mark: Callable[[str], None] | None = None) -> None:
        """One tick; ``mark(stage)`` after each of :data:`STAGES` (None: no marks)."""
        sc, plant, ctrl = self.sc, self.sc.plant, self.sc.controller
        t = plant.time
        if sc.sensing is None:
            meas = plant.measure()
        else:
            meas = sc.sensing.measure(plant, self.stance)
        if mark:
            mark("sensing")
        ref = sc.reference(t, meas)
        self.stance = ref.stance
        if mark:
            mark("reference")
        out = ctrl.compute(meas, ref)
        if mark:
            mark("controller")
        plant.apply(out.tau)
        if mark:
            mark("apply")
        top, _ = torque_ratios(out.tau, plant.effort, int(ctrl.robot.leg_slice.stop))
        self.max_ratio = max(self.max_ratio, top)
        if mark:
            mark("loop_stats")
        check = self.k % FALL_CHECK_TICKS == 0
        self.tail(t, meas, ref, out, ctrl.payload_estimate_kg, check)
        if mark:
            mark("tail")
        plant.step()
        self.k += 1
        self.last = (t, meas, ref, out)

    def stage_functions(self) -> dict[str, Callable[[], Any]]:
        """Each of :data:`STAGES` as a call on the last tick's inputs (timed hot, repeated:
        the stages' own state moves on as they are called, the plant does not)."""
        sc, plant, ctrl = self.sc, self.sc.plant, self.sc.controller
        t, meas, ref, out = self.last
        n_legs = int(ctrl.robot.leg_slice.stop)
        sensing = sc.sensing
        return {
            "sensing": (
                plant.measure if sensing is None else lambda: sensing.measure(plant, ref.stance)
            ),
            "reference": lambda: sc.reference(t, meas),
            "controller": lambda: ctrl.compute(meas, ref),
            "apply": lambda: plant.apply(out.tau),
            "loop_stats": lambda: torque_ratios(out.tau, plant.effort, n_legs),
            "tail": lambda: self.tail(t, meas, ref, out, ctrl.payload_estimate_kg, False),
        }


#: The stages of :meth:`Loop.tick` before the physics, as marked
STAGES = ("sensing", "reference", "controller", "apply", "loop_stats", "tail")


def _replay_function(calls: list[tuple[Any, tuple[Any, ...]]]) -> Any:
    """A compiled ``replay(n, physics, set_state, step, m, d, state, spec, a0, a1, …)`` that
    makes the calls ``K0(*a0)``, ``K1(*a1)`` … in order and, where ``physics``, sets the
    plant's state ``state`` and steps it (:func:`_physics`), ``n`` times (one per sequence of
    dispatchers: Numba compiles it once per argument types)."""
    key = tuple(f for f, _ in calls)
    fn = _REPLAYS.get(key)
    if fn is None:
        names = [f"a{i}" for i in range(len(calls))]
        body = "\n".join(f"        K{i}(*{a})" for i, a in enumerate(names))
        src = (
            f"def replay(n, physics, set_state, step, m, d, state, spec, {', '.join(names)}):\n"
            f"    for _ in range(n):\n{body}\n"
            "        if physics:\n"
            "            _physics(set_state, step, m, d, state, spec)\n"
        )
        scope: dict[str, Any] = {f"K{i}": f for i, (f, _) in enumerate(calls)}
        scope["_physics"] = _physics
        exec(src, scope)  # the source: the calls' names, built here
        fn = _REPLAYS[key] = nb.njit(scope["replay"])
    return fn


def _median_call_us(fn: Any, n: int) -> float:
    times = np.empty(n)
    clock = time.perf_counter_ns
    for i in range(n):
        t0 = clock()
        fn()
        times[i] = clock() - t0
    return float(np.median(times)) * 1e-3


def _name(f: Any) -> str:
    py = f.py_func
    return f"{py.__module__.rsplit('.', 1)[-1]}.{py.__name__}"


def _wanted(kind: str, sc: bench.Scenario) -> bool:
    """Whether the next tick is of the kind asked for (standing: any; walking: the planner's
    phase)."""
    if kind == "stand":
        return True
    planner = sc.reference.planner  # type: ignore[attr-defined]
    return planner._phase.kind == kind


def one_round(robot: str, world: str, kind: str, ticks: int) -> dict[str, Any]:
    """One round of one scenario (module doc): the bench's tick and bare ``mj_step``, then
    one tick's compiled calls replayed."""
    walking = kind != "stand"
    make = bench.walk_scenario if walking else bench.stand_scenario
    sc = make(robot, world)
    summary = bench.run_scenario(sc, ticks, bench.WARMUP_TICKS).summary()
    with TemporaryDirectory(prefix="quadarm-floor-") as tmp, Recording() as rec:
        loop = Loop(sc, Path(tmp) / "log.h5")
        loop_us = _median_call_us(loop.tick, ticks)  # the loop's own tick, nothing timed inside
        for _ in range(20_000):  # to a tick of the kind wanted, not a fall check
            if loop.k % FALL_CHECK_TICKS != 0 and _wanted(kind, sc):
                break
            loop.tick()
        else:
            raise RuntimeError(f"no {kind} tick in 20 s of walking")
        marks: dict[str, int] = {}
        rec.on = True
        loop.tick(lambda stage: marks.__setitem__(stage, len(rec.calls)))
        rec.on = False
        calls = rec.calls
        each = [
            (_name(f), _median_call_us(lambda f=f, a=a: _CALL(f, *a), ticks), len(a),
             sum(isinstance(x, np.ndarray) for x in a))
            for f, a in calls
        ]  # fmt: skip

        def from_python() -> None:
            for f, a in calls:
                _CALL(f, *a)

        py_us = _median_call_us(from_python, ticks)
        # the plant's state after the recorded tick's step, set again before each replayed
        # step (a plant stepped on with the tick's controls would drift into other contacts)
        model, data = sc.plant.model, sc.plant.data
        spec = int(mujoco.mjtState.mjSTATE_INTEGRATION)
        state = np.empty(mujoco.mj_stateSize(model, spec))
        mujoco.mj_getState(model, data, state, spec)
        physics = (SET_STATE, STEP, model._address, data._address, state.ctypes.data, spec)
        replay = _replay_function(calls)
        args = [a for _, a in calls]
        has_physics = bool(SET_STATE and STEP)  # MuJoCo's library found by its file name
        per_block = max(ticks // 10, 1)
        replay(1, False, *physics, *args)  # compiles (the first round)
        runs = [("calls", lambda: replay(per_block, False, *physics, *args))]
        if has_physics:
            physics_alone(1, *physics)
            runs += [
                ("with", lambda: replay(per_block, True, *physics, *args)),
                ("physics", lambda: physics_alone(per_block, *physics)),
            ]
        blocks: dict[str, list[float]] = {"calls": [], "with": [], "physics": []}
        for _ in range(10):  # alternated blocks
            for name, run in runs:
                t0 = time.perf_counter_ns()
                run()
                blocks[name].append((time.perf_counter_ns() - t0) / per_block * 1e-3)
        stages = _stages_hot(loop, marks, each, ticks)
        loop.rec.close()
    compiled_us = statistics.median(blocks["calls"])
    with_us = statistics.median(blocks["with"]) if has_physics else float("nan")
    physics_us = statistics.median(blocks["physics"]) if has_physics else float("nan")
    mj = summary["mj_step_median_us"]
    hot = sum(st["hot_us"] for st in stages.values())
    return {
        "loop_tick_us": loop_us,
        "stages_hot_us": hot,
        "in_tick_extra_us": loop_us - hot - mj,
        "stages": stages,
        "tick_us": summary["tick_median_us"],
        "mj_step_us": mj,
        "calls_from_python_us": py_us,
        "calls_compiled_us": compiled_us,
        "floor_us": compiled_us + mj,
        "tick_ratio": summary["tick_median_us"] / mj,
        "floor_ratio": (compiled_us + mj) / mj,
        "with_physics_us": with_us,
        "physics_alone_us": physics_us,
        "with_physics_ratio": with_us / physics_us,
        "calls": [
            {"call": n, "median_us": us, "arguments": na, "arrays": nr} for n, us, na, nr in each
        ],
    }


def _stages_hot(
    loop: Loop, marks: dict[str, int], each: list[tuple[str, float, int, int]], ticks: int
) -> dict[str, dict[str, float]]:
    """Each stage of the recorded tick timed hot on its inputs (``hot_us``), the hot times of
    its recorded calls with their dispatch (``calls_us``) and the rest, the stage's Python
    (``python_us``: building arguments and results, the objects between the calls)."""
    out: dict[str, dict[str, float]] = {}
    start = 0
    fns = loop.stage_functions()
    for stage in STAGES:
        end = marks[stage]
        calls_us = sum(us for _, us, _, _ in each[start:end])
        hot = _median_call_us(fns[stage], ticks)
        out[stage] = {"hot_us": hot, "calls_us": calls_us, "python_us": hot - calls_us,
                      "calls": end - start}  # fmt: skip
        start = end
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--robot", default=DEFAULT_ROBOT)
    ap.add_argument("--world", default="realistic", choices=("realistic", "oracle"))
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--ticks", type=int, default=2000)
    ap.add_argument("--json", default=None)
    a = ap.parse_args()
    if a.rounds < 1 or a.ticks < 10:
        ap.error(f"--rounds {a.rounds} --ticks {a.ticks}: valid: rounds ≥ 1, ticks ≥ 10")
    result: dict[str, Any] = {
        "robot": a.robot, "world": a.world, "rounds": a.rounds, "ticks": a.ticks,
        "machine": bench.machine(), "scenarios": {},
    }  # fmt: skip
    keys = ("tick_us", "mj_step_us", "calls_from_python_us", "calls_compiled_us", "floor_us",
            "tick_ratio", "floor_ratio", "with_physics_us", "physics_alone_us",
            "with_physics_ratio", "loop_tick_us", "stages_hot_us", "in_tick_extra_us")  # fmt: skip
    for kind, label in (("stand", "stand"), ("swing", "walk, swing"), ("shift", "walk, shift")):
        rounds = [one_round(a.robot, a.world, kind, a.ticks) for _ in range(a.rounds)]
        med = {k: statistics.median(r[k] for r in rounds) for k in keys}
        med["ranges"] = {k: [min(r[k] for r in rounds), max(r[k] for r in rounds)] for k in keys}
        med["per_round"] = [{k: r[k] for k in keys} for r in rounds]
        med["calls"] = rounds[-1]["calls"]
        med["stages"] = {
            st: {k: statistics.median(r["stages"][st][k] for r in rounds)
                 for k in ("hot_us", "calls_us", "python_us", "calls")}
            for st in STAGES
        }  # fmt: skip
        result["scenarios"][kind] = med
        print(
            f"{label:12s} tick {med['tick_us']:6.1f} µs ({med['tick_ratio']:.1f}×)   "
            f"its compiled calls from Python {med['calls_from_python_us']:5.1f}, "
            f"in one compiled call {med['calls_compiled_us']:5.1f}   "
            f"+ bare mj_step {med['mj_step_us']:5.1f} = floor {med['floor_us']:5.1f} µs "
            f"({med['floor_ratio']:.1f}×)\n{'':12s} the calls and the physics in one compiled call "
            f"{med['with_physics_us']:5.1f} µs against the physics alone "
            f"{med['physics_alone_us']:5.1f} ({med['with_physics_ratio']:.1f}×)"
        )
        for c in med["calls"]:
            print(f"    {c['call']:36s} {c['median_us']:6.2f} µs  {c['arrays']:2d} arrays "
                  f"of {c['arguments']} arguments")  # fmt: skip
        print(
            f"{'':12s} the loop's tick, nothing timed inside it {med['loop_tick_us']:5.1f} µs = "
            f"its stages, each hot alone, {med['stages_hot_us']:5.1f} + bare mj_step "
            f"{med['mj_step_us']:5.1f} + {med['in_tick_extra_us']:5.1f} (the stages' cost "
            "inside the tick beyond their hot cost, the physics' beyond bare)"
        )
        for st, v in med["stages"].items():
            print(f"    {st:12s} hot {v['hot_us']:6.2f} µs = its {v['calls']:.0f} compiled "
                  f"calls {v['calls_us']:6.2f} + Python {v['python_us']:6.2f}")  # fmt: skip
    if a.json:
        Path(a.json).write_text(json.dumps(result, indent=1))


if __name__ == "__main__":
    main()
