"""Static walking (crawl), Section IV-B: one leg in swing at a time, the CoM shifted into the
support triangle of the three stance feet (with a margin) before each lift-off.

The sequence LH → LF → RH → RF swings both legs of one side back to back, so the CoM shifts
sideways only twice per cycle: before the left pair it moves to a point that lies inside *both*
support triangles of that pair (the second triangle uses the first leg's new foothold), then
stays while the two legs swing; the same on the other side. The target is the point of that
intersection, shrunk by the margin, nearest to the centroid of the four feet after the pair's
steps (a 2-D projection, :func:`~quadarm.planning.support.project_into`), so the CoM moves as
little as possible. All CoM quantities are the whole-body CoM (arm pose and payload estimate
included): the controller tracks it directly.

Swing feet follow a minimum-jerk horizontal path and a vertical bump of height ``clearance``:
position, velocity (and acceleration) are continuous and zero at lift-off and touchdown. A swing
foot touching the ground early (measured foot height within ``touchdown_threshold`` of the
ground after mid-swing while the plan still has it in the air) becomes a stance foot at once;
one still in the air at the end of its swing keeps descending (up to ``max_late_s``) while the
schedule waits.

Terrain (``follow_terrain``, on by default): the ground is estimated as the plane
``z = h + g_x x + g_y y`` fitted (least squares) to the four measured feet each time the CoM
shift of a pair begins and after every touchdown — the feet are the only terrain sensor the
robot has. Footholds are planned on that plane, a swing foot touches down where the plane puts
the ground under it (ground higher than predicted — the first step onto a slope — holds the foot
above its reference: when it is held ``blocked_touchdown_m`` above it, or the late-touchdown
rule ends the swing, it lands), stance feet keep the height
they landed at, the CoM keeps its initial height above the plane under it and the trunk turns to
the plane's pitch and roll. Height and attitude follow the plane's changes through a critically
damped second-order filter of ``terrain_filter_s``, so a new fit moves the references and their
rates continuously; the height's ramp while the CoM walks up a plane is fed forward (no lag). On
flat ground the plane is the floor, to the millimetre the feet are measured to; with
``follow_terrain`` off the planner assumes the flat floor at the initial feet's height, as the
first release did.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass

import numba as nb
import numpy as np

from quadarm.errors import ConfigError, check_range
from quadarm.interfaces import Reference
from quadarm.packs import Pack
from quadarm.planning import crawl_kernel
from quadarm.planning.support import project_into

LEG_INDEX = {"LF": 0, "RF": 1, "LH": 2, "RH": 3}
_KINDS = {"stand": crawl_kernel.STAND, "shift": crawl_kernel.SHIFT, "swing": crawl_kernel.SWING}


@dataclass(frozen=True)
class CrawlConfig:
    """Crawl gait parameters.

    Attributes:
        speed_mps: commanded forward speed [m/s].
        yaw_rate_rps: commanded yaw rate [rad/s].
        step_length_m: foot advance per cycle [m] (HyQ: at most ≈ 0.2 m).
        swing_s: duration of one foot's swing [s].
        clearance_m: swing-foot apex height above the line lift-off → touchdown [m].
        margin_m: distance the CoM target keeps from each support-triangle edge [m].
        touchdown_threshold_m: foot height above ground counted as contact [m].
        max_late_s: longest wait for a late touchdown [s].
        blocked_touchdown_m: a descending swing foot (after 60 % of its swing) held this far
            above its reference also touches down [m]: it stands on ground higher than the
            plane predicts. Measured reason: once the swing legs tracked their path (inertia
            feed-forward, docs/architecture.md), a foot meeting a 10° slope earlier than
            planned pushed on into it until the late-touchdown rule, the trunk was pushed back
            and the robot fell (realistic world, 20 s); with the rule it walked 1.78 m. On flat
            ground it never fires (HyQ, ANYmal: the same metrics with and without). 0: off.
        start_s: standing time before the first shift [s].
        sequence: swing order (left pair, then right pair).
        follow_terrain: estimate the ground plane from the feet and walk on it (module
            docstring); off: the flat floor of the initial feet.
        terrain_filter_s: time constant of the CoM height and trunk attitude following a new
            plane (both poles of a critically damped filter) [s].
        max_terrain_deg: steepest plane the fit accepts (a steeper fit is clipped) [deg].
    """

    speed_mps: float = 0.12
    yaw_rate_rps: float = 0.0
    step_length_m: float = 0.2
    swing_s: float = 0.2
    clearance_m: float = 0.08
    margin_m: float = 0.07
    touchdown_threshold_m: float = 0.006
    max_late_s: float = 0.3
    blocked_touchdown_m: float = 0.02
    start_s: float = 1.0
    sequence: tuple[str, str, str, str] = ("LH", "LF", "RH", "RF")
    follow_terrain: bool = True
    terrain_filter_s: float = 0.2
    max_terrain_deg: float = 30.0

    def __post_init__(self) -> None:
        check_range("speed_mps (--speed-mps)", self.speed_mps, 0.01, 0.5, "m/s")
        check_range("yaw_rate_rps", self.yaw_rate_rps, -0.5, 0.5, "rad/s")
        check_range("step_length_m", self.step_length_m, 0.02, 0.25, "m")
        check_range("swing_s", self.swing_s, 0.1, 2.0, "s")
        check_range("clearance_m", self.clearance_m, 0.01, 0.2, "m")
        check_range("margin_m", self.margin_m, 0.0, 0.15, "m")
        check_range("blocked_touchdown_m", self.blocked_touchdown_m, 0.0, 0.2, "m")
        check_range("start_s", self.start_s, 0.0, 60.0, "s")
        check_range("terrain_filter_s", self.terrain_filter_s, 0.01, 5.0, "s")
        check_range("max_terrain_deg", self.max_terrain_deg, 0.0, 45.0, "deg")
        if sorted(self.sequence) != sorted(LEG_INDEX) or {
            self.sequence[0][0],
            self.sequence[1][0],
        } != {self.sequence[0][0]}:
            raise ConfigError(
                f"sequence={self.sequence!r}; valid: the four legs, the two of one side first, "
                "e.g. ('LH', 'LF', 'RH', 'RF')"
            )
        if self.shift_s < 0.15:
            raise ConfigError(
                f"speed_mps={self.speed_mps} m/s with step_length_m={self.step_length_m} m leaves "
                f"{self.shift_s:.3f} s to shift the CoM (cycle {self.cycle_s:.2f} s − 4 swings of "
                f"{self.swing_s} s); valid: ≥ 0.15 s: lower the speed, lengthen the step or "
                "shorten the swing"
            )

    @property
    def cycle_s(self) -> float:
        """Duration of one gait cycle (four steps) [s]."""
        return self.step_length_m / self.speed_mps

    @property
    def shift_s(self) -> float:
        """Duration of each of the two CoM shifts per cycle [s]."""
        return self.cycle_s / 2 - 2 * self.swing_s


def min_jerk(tau: float) -> tuple[float, float, float]:
    """s, ds/dτ, d²s/dτ² of 10τ³ − 15τ⁴ + 6τ⁵ on [0, 1]."""
    t = min(max(tau, 0.0), 1.0)
    return (
        10 * t**3 - 15 * t**4 + 6 * t**5,
        30 * t**2 - 60 * t**3 + 30 * t**4,
        60 * t - 180 * t**2 + 120 * t**3,
    )


def swing_point(
    p0: np.ndarray, p1: np.ndarray, clearance: float, tau: float, duration: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Swing-foot position, velocity and acceleration at normalised time τ ∈ [0, 1] of a swing
    of ``duration`` [s]: min-jerk from p0 to p1 plus the bump ``64 h τ³ (1 − τ)³`` in z."""
    t = min(max(tau, 0.0), 1.0)
    s, ds, dds = min_jerk(t)
    # per coordinate in Python floats: the IEEE operations NumPy's element-wise ones perform,
    # in the same order, without a NumPy call per operation (three to four times cheaper)
    d2 = duration**2
    (ax, ay, az), (bx, by, bz) = p0.tolist(), p1.tolist()
    dx, dy, dz = bx - ax, by - ay, bz - az
    u = 1 - t
    h = clearance * 64
    pos = np.array((ax + dx * s, ay + dy * s, az + dz * s + h * t**3 * u**3))
    vel = np.array((
        dx * ds / duration, dy * ds / duration,
        dz * ds / duration + h * (3 * t**2 * u**3 - 3 * t**3 * u**2) / duration,
    ))  # fmt: skip
    acc = np.array((
        dx * dds / d2, dy * dds / d2,
        dz * dds / d2 + h * (6 * t * u**3 - 18 * t**2 * u**2 + 6 * t**3 * u) / d2,
    ))  # fmt: skip
    return pos, vel, acc


@nb.njit(cache=True)
def _select_rows(
    stance: np.ndarray,
    feet: np.ndarray,
    swing_feet: np.ndarray,
    swing_vel: np.ndarray,
    swing_acc: np.ndarray,
    p_out: np.ndarray,
    v_out: np.ndarray,
    a_out: np.ndarray,
) -> None:
    """Per foot: ``feet`` and zero velocity and acceleration in stance, else the swing
    path's row (``np.where(stance[:, None], …)`` for the three, in one call)."""
    for k in range(stance.shape[0]):
        for j in range(feet.shape[1]):
            if stance[k]:
                p_out[k, j] = feet[k, j]
                v_out[k, j] = 0.0
                a_out[k, j] = 0.0
            else:
                p_out[k, j] = swing_feet[k, j]
                v_out[k, j] = swing_vel[k, j]
                a_out[k, j] = swing_acc[k, j]


def _rz(yaw: float) -> np.ndarray:
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def attitude(yaw: float, pitch: float, roll: float) -> np.ndarray:
    """Rotation ``Rz(yaw) Ry(pitch) Rx(roll)`` (trunk to world)."""
    # libm's cos and sin (``math``'s), the functions the compiled planner calls: NumPy's
    # ufuncs may take their own SIMD versions on some processors (AVX-512: its tan, arctan,
    # exp, log and arctan2 differ from libm's in the last bit), so the reference path
    # uses the same calls as the compiled one on every host; then the same IEEE products
    cy, cp, cr = math.cos(yaw), math.cos(pitch), math.cos(roll)
    sy, sp, sr = math.sin(yaw), math.sin(pitch), math.sin(roll)
    return np.array([
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ])  # fmt: skip


class GroundPlane:
    """The ground as the plane ``z = h + g · (x, y)`` (world frame, foot-centre heights).

    Args:
        height: the initial plane's height ``h`` (level: ``g = 0``) [m].
        max_deg: steepest plane accepted; a steeper fit keeps its direction, clipped [deg].
    """

    def __init__(self, height: float, max_deg: float = 30.0) -> None:
        self.h = float(height)
        self.g = np.zeros(2)
        self.max_gradient = float(np.tan(np.radians(max_deg)))

    def fit(self, points_W: np.ndarray) -> None:
        """Least-squares plane through ``points_W`` (n ≥ 3, 3): it passes through their
        centroid; its gradient is clipped to :attr:`max_gradient`."""
        pts = np.asarray(points_W, dtype=float)
        centre = pts.mean(axis=0)
        d = pts - centre
        g, *_ = np.linalg.lstsq(d[:, :2], d[:, 2], rcond=None)
        norm = float(np.hypot(g[0], g[1]))
        if norm > self.max_gradient:
            g = g * (self.max_gradient / norm)
        self.g = g
        self.h = float(centre[2] - g @ centre[:2])

    @property
    def g(self) -> np.ndarray:
        """The plane's gradient ``(∂z/∂x, ∂z/∂y)`` (2,)."""
        return self._g_array

    @g.setter
    def g(self, value: np.ndarray) -> None:
        self._g_array = np.array(value, dtype=float).reshape(2)
        self._g_array.flags.writeable = False  # set whole (fit), so that _g stays its copy
        self._g = tuple(self._g_array.tolist())  # as Python floats, for the per-tick products

    def height(self, xy: np.ndarray) -> float:
        """The plane's height at the horizontal point ``xy`` [m]."""
        g0, g1 = self._g
        x, y = xy[0], xy[1]
        return self.h + (g0 * float(x) + g1 * float(y))

    @property
    def gradient(self) -> tuple[float, float]:
        """:attr:`g` as two Python floats."""
        return self._g

    def rate(self, vxy: np.ndarray) -> float:
        """The plane's height rate under a horizontal velocity ``vxy`` [m/s]: ``g · vxy``,
        accumulated from 0.0 as BLAS's ``ddot`` does (the bits of ``g @ vxy[:2]``)."""
        g0, g1 = self._g
        return 0.0 + g0 * float(vxy[0]) + g1 * float(vxy[1])

    def slope_deg(self) -> float:
        """The plane's inclination [deg]."""
        return float(np.degrees(np.arctan(np.hypot(self.g[0], self.g[1]))))


@dataclass
class _Phase:
    kind: str  # "stand" | "shift" | "swing"
    duration: float
    leg: int = -1
    t0: float = 0.0
    late: float = 0.0


class CrawlPlanner:
    """Reference generator of the crawl: call :meth:`reference` once per tick.

    Args:
        config: gait parameters.
        com_W: initial whole-body CoM [m]; its height above the ground (plane) is held.
        feet_W: initial foot positions (4, 3), legs LF RF LH RH [m].
        yaw: initial trunk yaw [rad].
        foot_radius: foot sphere radius [m] (foot centres touch the ground at this height).
        arm: ``t → (q, qd, qdd)`` of the arm.
    """

    def __init__(
        self,
        config: CrawlConfig,
        com_W: np.ndarray,
        feet_W: np.ndarray,
        yaw: float,
        foot_radius: float,
        arm,  # type: ignore[no-untyped-def]
    ) -> None:
        self.config = config
        self.feet = np.array(feet_W, dtype=float)
        self.feet[:, 2] = foot_radius
        self.ground_z = foot_radius
        self._planned = self.feet.copy()  # open-loop footholds
        self._pairs_planned = 0
        self.stance = np.ones(4, dtype=bool)
        self.yaw0 = float(yaw)
        self.arm = arm
        self.com = np.array(com_W, dtype=float)
        self.com_vel = np.zeros(3)
        self._shift_from = self.com.copy()
        self._shift_to = self.com.copy()
        self._shift_d = self._shift_to - self._shift_from
        self._footholds = self.feet.copy()
        self._swing_from = self.feet.copy()
        self.swing_feet = self.feet.copy()
        self.swing_vel = np.zeros((4, 3))
        self.swing_acc = np.zeros((4, 3))
        self.steps = 0
        self.touchdowns: list[tuple[float, int, np.ndarray]] = []
        self.liftoffs: list[tuple[float, int, np.ndarray, np.ndarray]] = []
        self._phases = self._schedule()
        self._phase = _Phase("stand", config.start_s)
        self._walk_t = 0.0  # time since walking started [s] (drives the heading)
        # terrain (follow_terrain): the plane, the CoM's height above it, the filtered attitude
        self.ground = GroundPlane(foot_radius, config.max_terrain_deg)
        self._com_height = float(self.com[2] - foot_radius)
        # filtered CoM height, pitch, roll (rows) and their rates
        self._filt = np.array([(float(self.com[2]), 0.0), (0.0, 0.0), (0.0, 0.0)])
        self._meas = self.feet.copy()  # the latest measured feet
        self._pending: list[int] = []  # legs of the current pair not yet landed
        self.terrain_log: list[tuple[float, float, float]] = []  # (t, h, slope°) per fit
        #: crawl_kernel.tick's pack: the arrays above that the compiled tick reads and writes
        #: (each one written in place from here on, never rebound)
        self._pack = Pack([
            self._shift_from, self._shift_d, self.com, self.com_vel, self._filt,
            self._swing_from, self._footholds, self.swing_feet, self.swing_vel, self.swing_acc,
            self.stance, self.feet,
        ], crawl_kernel.PACK)  # fmt: skip

    # ---------------------------------------------------------------- schedule
    def _schedule(self) -> Iterator[_Phase]:
        c = self.config
        seq = [LEG_INDEX[name] for name in c.sequence]
        while True:
            for pair in (seq[:2], seq[2:]):
                yield _Phase("shift", c.shift_s, leg=pair[0] * 10 + pair[1])
                for leg in pair:
                    yield _Phase("swing", c.swing_s, leg=leg)

    def _heading(self) -> float:
        return self.yaw0 + self.config.yaw_rate_rps * self._walk_t

    def _plan_pair(self, legs: tuple[int, int]) -> None:
        """Footholds of the two legs of the coming pair and the CoM target for them.

        Footholds are planned open loop: each leg's next foothold is its previous *planned*
        foothold advanced by the step ``L h`` (and turned with the commanded yaw about the
        planned footprint's centre), so landing errors (slip, tracking) never accumulate into a
        drifting or shrinking stance. The very first pair takes half a step, which makes the
        footprint alternate symmetrically (one side half a step ahead) from then on.
        """
        c = self.config
        dyaw = c.yaw_rate_rps * c.cycle_s
        yaw_end = self._heading() + dyaw
        h = np.array([np.cos(yaw_end), np.sin(yaw_end), 0.0])
        length = c.step_length_m * (0.5 if self._pairs_planned == 0 else 1.0)
        self._pairs_planned += 1
        centre = self._planned.mean(axis=0)
        R = _rz(dyaw / 2)
        follow = c.follow_terrain
        if follow:
            self._fit_ground()
        for leg in legs:
            self._planned[leg] = centre + R @ (self._planned[leg] - centre) + length * h
            self._planned[leg, 2] = (
                self.ground.height(self._planned[leg, :2]) if follow else self.ground_z
            )
        self._pending = list(legs)
        planned = self.feet.copy()
        planned[list(legs)] = self._planned[list(legs)]
        self._footholds[:] = planned  # in place: the planner's pack holds the arrays
        first, second = legs
        tri1 = np.delete(self.feet, first, axis=0)
        after_first = self.feet.copy()
        after_first[first] = planned[first]
        tri2 = np.delete(after_first, second, axis=0)
        nominal = planned.mean(axis=0)
        target_xy = project_into(nominal[:2], [tri1[:, :2], tri2[:, :2]], c.margin_m)
        self._shift_from[:] = self.com
        self._shift_to = np.array([target_xy[0], target_xy[1], self.com[2]])
        self._shift_d[:] = self._shift_to - self._shift_from

    def _next_phase(self, t: float) -> None:
        self._phase = next(self._phases)
        self._phase.t0 = t
        ph = self._phase
        if ph.kind == "shift":
            self._plan_pair((ph.leg // 10, ph.leg % 10))
        elif ph.kind == "swing":
            self.stance[ph.leg] = False
            self._swing_from[ph.leg] = self._meas[ph.leg]  # where the foot is (it rolls)
            self.swing_feet[ph.leg] = self._swing_from[ph.leg]  # this tick's target: no stale
            self.swing_vel[ph.leg] = self.swing_acc[ph.leg] = 0.0  # one from the last swing
            self.liftoffs.append(
                (t, ph.leg, self.feet[self.stance].copy(), self._footholds[ph.leg].copy())
            )

    def _touchdown(self, t: float, leg: int, p_meas: np.ndarray) -> None:
        self.stance[leg] = True
        self.feet[leg] = p_meas
        self.swing_vel[leg] = 0.0
        self.swing_acc[leg] = 0.0
        self.steps += 1
        if leg in self._pending:
            self._pending.remove(leg)
        if self.config.follow_terrain:  # the landed foot tells the plane; re-plan the next
            self._fit_ground(t)
            for other in self._pending:
                z = self.ground.height(self._planned[other, :2])
                self._planned[other, 2] = self._footholds[other, 2] = z
        else:
            self.feet[leg, 2] = self.ground_z
        self.touchdowns.append((t, leg, self.feet[leg].copy()))

    def _follow(
        self, i: int, target: float, dt: float, target_rate: float = 0.0
    ) -> tuple[float, float]:
        """One tick of the critically damped second-order filter (both poles at
        ``−1/terrain_filter_s``) taking row ``i`` of the filtered height/pitch/roll to
        ``target`` moving at ``target_rate``: value and rate stay continuous when a new plane
        moves the target, and a target moving steadily (the CoM walking up a plane) is
        followed without lag."""
        w = 1.0 / self.config.terrain_filter_s
        x, v = self._filt[i].tolist()  # Python floats: the same IEEE operations, no wrapping
        v += (w * w * (float(target) - x) + 2.0 * w * (float(target_rate) - v)) * dt
        x += v * dt
        self._filt[i] = (x, v)
        return x, v

    def _fit_ground(self, t: float | None = None) -> None:
        """Fit :attr:`ground` to the latest measured feet."""
        self.ground.fit(self._meas)
        when = self._phase.t0 if t is None else t
        self.terrain_log.append((when, self.ground.h, self.ground.slope_deg()))

    # ---------------------------------------------------------------- per tick
    #: Whether :meth:`reference` makes its per-tick arithmetic in two compiled calls
    #: (planning/crawl_kernel.py; the same bits); False: the Python path, the reference.
    compiled = True

    def reference(self, t: float, feet_meas_W: np.ndarray, dt: float) -> Reference:
        """The reference at time ``t`` given the measured foot positions (4, 3)."""
        if not self.compiled:
            return self._reference_py(t, feet_meas_W, dt)
        c = self.config
        ph = self._phase
        follow = c.follow_terrain
        self._meas = feet_meas_W
        if ph.kind != "stand":
            self._walk_t += dt
        g0, g1 = self.ground.gradient
        shape = self.feet.shape
        feet_ref, vel_ref, acc_ref = np.empty(shape), np.empty(shape), np.empty(shape)
        R_ref, w_ref = np.empty((3, 3)), np.empty(3)
        event, ph.late = crawl_kernel.tick(
            self._pack.slots, _KINDS[ph.kind], t - ph.t0, ph.duration, ph.leg, ph.late, follow,
            self.ground.h, g0, g1, self._com_height, c.terrain_filter_s, dt, c.clearance_m,
            feet_meas_W, c.touchdown_threshold_m, c.blocked_touchdown_m, c.max_late_s,
            self.ground_z, crawl_kernel.POW, self._heading(),
            c.yaw_rate_rps if ph.kind != "stand" else 0.0, feet_ref, vel_ref, acc_ref, R_ref,
            w_ref,
        )  # fmt: skip
        return self.after_tick(event, t, feet_meas_W, dt, feet_ref, vel_ref, acc_ref, R_ref, w_ref)

    def after_tick(
        self,
        event: int,
        t: float,
        feet_meas_W: np.ndarray,
        dt: float,
        feet_ref: np.ndarray,
        vel_ref: np.ndarray,
        acc_ref: np.ndarray,
        R_ref: np.ndarray,
        w_ref: np.ndarray,
    ) -> Reference:
        """:meth:`reference` after its compiled call (:func:`~quadarm.planning.crawl_kernel.
        tick`, which returned ``event`` and filled the other arrays): the gait's event and the
        tick's :class:`Reference`. Also the end of a tick whose call ran inside a larger
        compiled one (:mod:`~quadarm.experiments.compiled_tick`, at a gait event)."""
        c = self.config
        ph = self._phase
        follow = c.follow_terrain
        if event != crawl_kernel.NONE:  # the gait's event, then the orientation alone
            if event == crawl_kernel.TOUCHDOWN:
                self._touchdown(t, ph.leg, feet_meas_W[ph.leg])
            self._next_phase(t)
            yaw_rate = c.yaw_rate_rps if ph.kind != "stand" else 0.0  # the tick's phase
            g0, g1 = self.ground.gradient  # a touchdown may have fitted the plane again
            crawl_kernel.orient(
                follow, self._heading(), yaw_rate, g0, g1, self._filt, c.terrain_filter_s, dt,
                self.stance, self.feet, self.swing_feet, self.swing_vel, self.swing_acc,
                feet_ref, vel_ref, acc_ref, R_ref, w_ref,
            )  # fmt: skip
        return self._reference(t, R_ref, w_ref, feet_ref, vel_ref, acc_ref)

    def _reference(
        self,
        t: float,
        R_ref: np.ndarray,
        w_ref: np.ndarray,
        feet_ref: np.ndarray,
        vel_ref: np.ndarray,
        acc_ref: np.ndarray,
    ) -> Reference:
        """The tick's :class:`Reference`: the CoM and stance (copied), the arm's trajectory at
        ``t``, the trunk's orientation and the feet's rows."""
        arm_q, arm_qd, arm_qdd = self.arm(t)
        # positional, in the fields' order (interfaces.py): keywords cost ≈ 0.6 µs more a call
        return Reference(
            self.com.copy(),  # com_W
            self.com_vel.copy(),  # com_vel_W
            R_ref,  # R_base_W
            w_ref,  # w_base_W
            arm_q,
            arm_qd,
            arm_qdd,
            self.stance.copy(),  # stance
            feet_ref,  # feet_W
            vel_ref,  # feet_vel_W
            acc_ref,  # feet_acc_W
        )

    def _reference_py(self, t: float, feet_meas_W: np.ndarray, dt: float) -> Reference:
        """:meth:`reference` in Python floats and NumPy: the reference the compiled calls are
        tested against (tests/test_crawl_kernel.py)."""
        c = self.config
        ph = self._phase
        elapsed = t - ph.t0
        follow = c.follow_terrain
        self._meas = feet_meas_W
        if ph.kind != "stand":
            self._walk_t += dt
        if ph.kind == "shift":
            s, ds, _ = min_jerk(elapsed / ph.duration)
            self.com[:] = self._shift_from + self._shift_d * s  # in place (the pack's)
            self.com_vel[:] = self._shift_d * ds / ph.duration
        else:
            self.com_vel[:] = 0.0
        if follow:  # height above the plane under the CoM, through the filter
            target = self.ground.height(self.com[:2]) + self._com_height
            rate = self.ground.rate(self.com_vel)  # the target moves with the CoM
            self.com[2], self.com_vel[2] = self._follow(0, target, dt, rate)
        if ph.kind == "swing":
            leg = ph.leg
            tau = elapsed / ph.duration
            p, v, a = swing_point(
                self._swing_from[leg], self._footholds[leg], c.clearance_m, tau, ph.duration
            )
            if tau >= 1.0:  # late: keep descending slowly while the schedule waits
                ph.late = elapsed - ph.duration
                p = self._footholds[leg].copy()
                p[2] -= 0.1 * ph.late
                v = np.array([0.0, 0.0, -0.1])
                a = np.zeros(3)
            self.swing_feet[leg] = p
            self.swing_vel[leg] = v
            self.swing_acc[leg] = a
            foot = feet_meas_W[leg]
            if follow:
                ground, ground_ref = self.ground.height(foot), self.ground.height(p)
            else:
                ground = ground_ref = self.ground_z
            contact = foot[2] - ground <= c.touchdown_threshold_m
            if c.blocked_touchdown_m > 0 and tau > 0.6 and v[2] < 0.0:
                # blocked: held above its descending reference, the foot stands on something
                # the plane does not predict (the first step onto a slope)
                contact = contact or foot[2] - p[2] > c.blocked_touchdown_m
            planned_air = p[2] - ground_ref > 2 * c.touchdown_threshold_m
            early = tau > 0.5 and contact and planned_air  # touched while the plan is in the air
            on_time = tau >= 1.0 and (contact or ph.late >= c.max_late_s)
            if early or on_time:
                self._touchdown(t, leg, feet_meas_W[leg])
                self._next_phase(t)
        elif elapsed >= ph.duration:
            self._next_phase(t)
        # stance feet where they stand, at rest; swing feet on their paths (np.where's rows)
        shape = self.feet.shape
        feet_ref, vel_ref, acc_ref = np.empty(shape), np.empty(shape), np.empty(shape)
        _select_rows(
            self.stance, self.feet, self.swing_feet, self.swing_vel, self.swing_acc, feet_ref,
            vel_ref, acc_ref,
        )  # fmt: skip
        yaw = self._heading()
        yaw_rate = c.yaw_rate_rps if ph.kind != "stand" else 0.0
        if follow:  # the trunk turned to the plane's pitch and roll along the heading
            cy, sy = math.cos(yaw), math.sin(yaw)  # libm's, as the compiled path (attitude)
            g0, g1 = self.ground.gradient
            slope_pitch = math.atan(g0 * cy + g1 * sy)
            slope_roll = math.atan(-g0 * sy + g1 * cy)
            pitch, pitch_rate = self._follow(1, -slope_pitch, dt)
            roll, roll_rate = self._follow(2, slope_roll, dt)
            R_ref = attitude(yaw, pitch, roll)
            w_ref = np.array([cy * roll_rate - sy * pitch_rate,
                              sy * roll_rate + cy * pitch_rate, yaw_rate])  # fmt: skip
        else:
            R_ref = _rz(yaw)
            w_ref = np.array([0.0, 0.0, yaw_rate])
        return self._reference(t, R_ref, w_ref, feet_ref, vel_ref, acc_ref)
