"""The simulated robot: MuJoCo physics, hydraulic torque loops, sensors, payload and pushes.

Faults (``PlantConfig.faults``, :mod:`quadarm.sim.faults`) are applied here: pushes, foot
friction, the noise multiple, delayed or held readings, delayed commands, a failed joint, a
payload drop (:mod:`quadarm.sim.fault_runtime`; none by default).

The controller talks to it only through :class:`~quadarm.sim.measurement.Measurement` (what
sensors give) and torque commands in actuated order; it never reads MuJoCo's structures.
"""

from __future__ import annotations

from typing import NamedTuple

import mujoco
import numpy as np

from quadarm.errors import check_range
from quadarm.interfaces import GroundTruth, Measurement
from quadarm.model.robot_model import RobotModel
from quadarm.packs import Pack
from quadarm.robots.description import RobotDescription, build_description
from quadarm.robots.visuals import robot_visuals
from quadarm.sim import measure_kernel, truth_kernel
from quadarm.sim.actuators import make_actuator
from quadarm.sim.config import PlantConfig
from quadarm.sim.fault_runtime import (
    body_id,
    command_faults,
    push_schedule,
    sensor_stage,
    set_foot_friction,
)
from quadarm.sim.mapping import StateMap, quat_to_matrix_wxyz, quat_wxyz_to_xyzw
from quadarm.sim.measure_kernel import _add_noise
from quadarm.sim.model_error import ModelErrorDraw, perturb_model
from quadarm.sim.scene import (
    EE_SITE,
    PAYLOAD_BODY,
    add_home_keyframe,
    build_spec,
    foot_site,
    joint_drives,
)
from quadarm.sim.visuals import add_visuals

#: The HyArm's rated payload [kg] (paper, Section III-B). The plant refuses more than the
#: rating of its robot's arm (:attr:`RobotDescription.rated_payload_kg`).
RATED_PAYLOAD_KG = 10.0


#: Ticks of the oracle world's measurement noise drawn per call of the generator.
NOISE_BLOCK = 1000


class PlantPacks(NamedTuple):
    """:meth:`Plant.packs`: the ``MjData`` they are of; the oracle reading's arrays
    (:data:`~quadarm.sim.measure_kernel.READING_PACK`), the ground truth's
    (:data:`~quadarm.sim.truth_kernel.GATHER_PACK`) and ``qpos``, ``qvel``."""

    data: mujoco.MjData
    reading: Pack
    truth: Pack
    state: Pack


class Plant:
    """One simulated legged manipulator on flat ground.

    Args:
        desc: robot description (default: HyQ + HyArm, elbow-up mount).
        config: plant configuration (default: the estimated hydraulic robot).
    """

    def __init__(self, desc: RobotDescription | None = None, config: PlantConfig | None = None):
        self.desc = desc if desc is not None else build_description()
        self.config = config if config is not None else PlantConfig()
        self.robot = RobotModel(self.desc)  # used only to build the keyframe and the mapping
        spec = build_spec(self.desc, self.config)
        self._spec = spec
        model0 = spec.compile()
        self.map = StateMap(self.robot, model0)
        add_home_keyframe(spec, self.map.qpos_mj_from_pin(self.robot.home_q()))
        if self.config.meshes:  # visual only: masses, inertias and contacts are unchanged
            add_visuals(spec, robot_visuals(self.desc))
        self.model = spec.compile()
        self.data = mujoco.MjData(self.model)
        self._scratch = mujoco.MjData(self.model)
        self.payload_id = self.model.body(PAYLOAD_BODY).id
        #: what the model-error draw changed (``None``: the plant is the controller's model)
        self.model_error: ModelErrorDraw | None = None
        if self.config.model_error > 0.0:
            self.model_error = perturb_model(
                self.model, self.config.model_error, self.config.seed, skip=(self.payload_id,)
            )
            mujoco.mj_setConst(self.model, self._scratch)
        m = self.model
        self.dt = float(m.opt.timestep)
        self.n = len(self.desc.actuated_joints)
        self.effort = np.array([self.desc.limits[n].effort for n in self.desc.actuated_joints])
        self.drives = joint_drives(self.desc)
        self.actuator = make_actuator(
            self.drives, self.effort, self.dt, self.config.actuator, self.config.electric
        )
        #: apply through the actuator's update with the write into ``ctrl`` in one compiled
        #: call, where it has one (the hydraulic loop's and the gear motors' ``apply_into``);
        #: False: the update, then NumPy's write, the reference (tests/test_actuators.py,
        #: tests/test_electric_actuator.py)
        self.compiled_apply = True
        # the gear motors' envelope reads the joints' velocities: their apply_into takes qvel
        self._apply_qd = bool(getattr(self.actuator, "apply_reads_velocities", False))
        self._rng = np.random.default_rng(self.config.seed)
        self.trunk_id = m.body(self.desc.trunk_link).id
        self.payload_geom = m.geom("payload").id
        self.floor_geom = m.geom("floor").id
        self._is_trunk_geom = m.geom_bodyid == self.trunk_id
        names = [m.geom(i).name for i in range(m.ngeom)]  # the floor and the terrain are ground
        self._is_ground_geom = np.array([n == "floor" or n.startswith("terrain") for n in names])
        # contact pairs (geom, geom) between the trunk and the ground, as one lookup table
        ground, trunk = self._is_ground_geom, self._is_trunk_geom
        self._trunk_ground_pair = (ground[:, None] | ground[None, :]) & (
            trunk[:, None] | trunk[None, :]
        )
        self.foot_site_ids = np.array([m.site(foot_site(leg)).id for leg in self.desc.legs])
        self.ee_site_id = m.site(EE_SITE).id
        self._sens = {
            name: (m.sensor(name).adr[0], m.sensor(name).dim[0])
            for name in ("imu_quat", "imu_gyro", "imu_acc")
        }
        sc = self.config.sensors
        faults = self.config.faults
        k = faults.sensor_noise_scale  # the faults' noise multiple (1: as configured)
        from quadarm.sim.sensors import HYQ_TORQUE_NOISE_NM, torque_error_std

        self._torque_std = k * torque_error_std(HYQ_TORQUE_NOISE_NM, sc.torque_std_legs_nm,
                                                sc.torque_std_arm_nm, self.effort,
                                                self.desc.n_leg_joints)  # fmt: skip
        self._std = (
            sc.encoder_std_rad * k,
            sc.encoder_rate_std_rad_s * k,
            sc.gyro_std_rad_s * k,
            sc.orientation_std_rad * k,
        )
        self._noise = sc.enabled
        self._z_block = np.empty((0, 3 * self.n + 6))  # the noise's standard normals, in blocks
        self._k_noise = 0
        self._no_normals = np.zeros(3 * self.n + 6)  # the compiled reading's z without noise
        #: measure in one compiled call (sim/measure_kernel.py) where MuJoCo's functions were
        #: found and no sensor fault applies; False: the Python path, the reference
        self.compiled_measure = measure_kernel.available()
        #: ground_truth's copies in one compiled call (sim/truth_kernel.py); False: NumPy's
        self.compiled_truth = True
        self._packs: PlantPacks | None = None  # see packs
        # faults (quadarm.sim.fault_runtime): none by default, then nothing below runs per tick
        set_foot_friction(m, dict(self.desc.foot_frames), faults.foot_friction)
        pushed = body_id(m, faults.push_body, self.trunk_id)
        self._pushes = push_schedule(self.config.pushes, self.trunk_id, pushed, faults)
        self._commands = command_faults(faults, self.desc.actuated_joints, self.dt)
        groups = ["encoders"] * (2 * self.n) + ["torque"] * self.n + ["imu"] * 13
        self._sensor_faults = sensor_stage(faults, groups, self.dt, self.config.seed)
        self._drop_t = faults.payload_drop_time_s
        self._dropped = False
        #: the joints' true torque is the actuator output minus this [Nm, actuated order]: a
        #: torque loop closed on an offset sensor (set by :class:`~quadarm.sim.sensors.RealSensors`)
        self.torque_error = np.zeros(self.n)
        self.reset()

    # ------------------------------------------------------------------ state
    def reset(self, keyframe: str = "home") -> None:
        """Reset to a keyframe, zero torques, no payload."""
        mujoco.mj_resetDataKeyframe(self.model, self.data, self.model.key(keyframe).id)
        self.set_payload(0.0)
        self.actuator.reset()
        self._dropped = False
        for stage in (self._commands, self._sensor_faults):
            if stage is not None:
                stage.reset()
        mujoco.mj_forward(self.model, self.data)

    @property
    def time(self) -> float:
        return float(self.data.time)

    def set_payload(self, mass_kg: float) -> None:
        """Set the payload rigidly attached at the end effector [kg], during a run too: a point
        mass at the tip (as in the controller's model), or a solid cube of
        ``config.payload_size_m`` at ``config.payload_offset_m`` from the tip."""
        check_range("payload mass", float(mass_kg), 0.0, self.desc.rated_payload_kg, "kg")
        m = self.model
        m.body_mass[self.payload_id] = mass_kg
        m.body_ipos[self.payload_id] = self.config.payload_offset_m
        m.body_inertia[self.payload_id] = mass_kg * self.config.payload_size_m**2 / 6.0
        m.geom_pos[self.payload_geom] = self.config.payload_offset_m  # the marker with it
        m.geom_rgba[self.payload_geom, 3] = 0.9 if mass_kg > 0 else 0.0
        mujoco.mj_setConst(m, self._scratch)  # refresh derived constants (subtree masses …)

    @property
    def payload_kg(self) -> float:
        return float(self.model.body_mass[self.payload_id])

    # ------------------------------------------------------------------ control cycle
    def measure(self) -> Measurement:
        """Sensor readings at the current time (noise added when enabled)."""
        if self.compiled_measure and self._sensor_faults is None:
            return self._measure_compiled()
        d = self.data
        q = d.qpos[self.map.mj_q_idx].copy()
        qd = d.qvel[self.map.mj_v_idx].copy()
        tau = self.actuator.output.copy()
        a, n = self._sens["imu_quat"]
        quat_wxyz = d.sensordata[a : a + n].copy()
        a, n = self._sens["imu_gyro"]
        gyro = d.sensordata[a : a + n].copy()
        if self._noise:
            # this tick's standard normals: the stream of rng.normal(0, σ, n) for the
            # encoders, rates, torques (n each), gyro and orientation (3 each), drawn in blocks
            z = self._next_normals()
            rv = np.empty(3)
            _add_noise(z, *self._std, self._torque_std, q, qd, tau, gyro, rv)
            mujoco.mju_quatIntegrate(quat_wxyz, rv, 1.0)
        p, v = d.qpos[:3].copy(), d.qvel[:3].copy()
        if self._sensor_faults is not None:  # delayed or held readings (faults)
            packed = np.concatenate([q, qd, tau, p, quat_wxyz, v, gyro])
            x = self._sensor_faults(packed, d.time).copy()  # one copy; the fields view it
            n = self.n
            q, qd, tau = x[:n], x[n : 2 * n], x[2 * n : 3 * n]
            p, quat_wxyz = x[3 * n : 3 * n + 3], x[3 * n + 3 : 3 * n + 7]
            v, gyro = x[3 * n + 7 : 3 * n + 10], x[3 * n + 10 :]
        R = quat_to_matrix_wxyz(quat_wxyz)
        return Measurement(
            t=float(d.time),
            q=q,
            qd=qd,
            tau=tau,
            p_base_W=p,
            quat_base_xyzw=quat_wxyz_to_xyzw(quat_wxyz),
            R_base_to_world=R,
            v_base_W=v,
            w_base_B=gyro,
        )

    def _next_normals(self) -> np.ndarray:
        """This tick's standard normals (3n + 6), from the generator in blocks (the stream of
        ``rng.normal(0, σ, n)`` for the encoders, rates, torques, gyro and orientation)."""
        if self._k_noise >= len(self._z_block):
            self._z_block = self._rng.standard_normal((NOISE_BLOCK, 3 * self.n + 6))
            self._k_noise = 0
        z = self._z_block[self._k_noise]
        self._k_noise += 1
        return z

    def _measure_compiled(self) -> Measurement:
        """:meth:`measure` in one compiled call (sim/measure_kernel.py); no sensor faults."""
        d = self.data
        n = self.n
        z = self._next_normals() if self._noise else self._no_normals
        out = np.empty(3 * n + measure_kernel.EXTRA)  # one buffer per tick; the fields view it
        a_quat, a_gyro = self._sens["imu_quat"][0], self._sens["imu_gyro"][0]
        measure_kernel.oracle_reading_packed(
            self.packs().reading.slots, a_quat, a_gyro, self._noise, z, *self._std,
            measure_kernel.QUAT_INTEGRATE, measure_kernel.QUAT2MAT, out,
        )  # fmt: skip
        e = 3 * n
        k = measure_kernel
        # positional, in the fields' order (interfaces.py): keywords cost ≈ 0.5 µs more a call
        return Measurement(
            float(d.time),  # t
            out[:n],  # q
            out[n : 2 * n],  # qd
            out[2 * n : e],  # tau
            out[e + k.P : e + k.P + 3],  # p_base_W
            out[e + k.QUAT : e + k.QUAT + 4],  # quat_base_xyzw
            out[e + k.R : e + k.R + 9].reshape(3, 3),  # R_base_to_world
            out[e + k.V : e + k.V + 3],  # v_base_W
            out[e + k.GYRO : e + k.GYRO + 3],  # w_base_B
        )

    def packs(self) -> PlantPacks:
        """MuJoCo's arrays for compiled calls (:class:`~quadarm.packs.Pack`): they keep their
        memory for the life of ``data``, so the packs are made once per ``MjData``."""
        d, m = self.data, self.map
        packs = self._packs
        if packs is None or packs.data is not d:
            q_idx, v_idx = (np.asarray(i, dtype=np.int64) for i in (m.mj_q_idx, m.mj_v_idx))
            reading = Pack(
                [d.qpos, d.qvel, d.sensordata, q_idx, v_idx, self.actuator.output,
                 self._torque_std],
                measure_kernel.READING_PACK,
            )  # fmt: skip
            feet = np.asarray(self.foot_site_ids, dtype=np.int64)
            truth = Pack(
                [d.subtree_com, d.qpos, d.xmat, d.site_xpos, feet], truth_kernel.GATHER_PACK
            )
            packs = self._packs = PlantPacks(d, reading, truth, Pack([d.qpos, d.qvel], "f1 f1"))
        return packs

    def apply(self, tau_command: np.ndarray) -> np.ndarray:
        """Send torque commands [Nm] (actuated order); returns the actuator output torques
        (the joints get the output − :attr:`torque_error`)."""
        into = getattr(self.actuator, "apply_into", None) if self.compiled_apply else None
        if into is not None and self._commands is None:
            # the actuator's update and the write into MuJoCo's controls in one compiled call
            if self._apply_qd:
                d = self.data
                done = into(
                    tau_command, d.ctrl, self.map.mj_u_idx, self.torque_error, d.qvel,
                    self.map.mj_v_idx,
                )  # fmt: skip
            else:
                done = into(tau_command, self.data.ctrl, self.map.mj_u_idx, self.torque_error)
            if done:
                return self.actuator.output
        qd = self.data.qvel[self.map.mj_v_idx]  # the motors' speed (torque–speed envelope)
        command = np.asarray(tau_command, dtype=float)
        if self._commands is not None:  # delayed commands, a failed joint (faults)
            command = self._commands(command, self.data.time)
        out = self.actuator.update(command, qd)
        self.data.ctrl[self.map.mj_u_idx] = out - self.torque_error
        return out

    def step(self, n: int = 1) -> None:
        """Advance the physics by ``n`` periods, applying the scheduled pushes (and a payload
        drop)."""
        for _ in range(n):
            if self._pushes is not None:
                self._pushes.apply(self.data.time, self.data.xfrc_applied)
            if self._drop_t is not None and not self._dropped and self.data.time >= self._drop_t:
                self._dropped = True
                self.set_payload(0.0)  # the payload detached (faults)
            mujoco.mj_step(self.model, self.data)

    # ------------------------------------------------------------------ ground truth
    def ground_truth(self, contacts: bool = True) -> GroundTruth:
        """Whole-body CoM (trunk subtree: legs, arm, payload), base pose, feet, contacts.

        ``contacts=False`` leaves the trunk-on-ground test out (``trunk_on_ground`` is
        ``None``): the experiment loop reads it only on its fall checks, every 20 ticks."""
        d = self.data
        tid = self.trunk_id
        if self.compiled_truth:  # one compiled gather into one buffer the fields view
            out = np.empty(truth_kernel.FEET + 3 * len(self.foot_site_ids))
            truth_kernel.gather_packed(self.packs().truth.slots, tid, out)
            k = truth_kernel
            return GroundTruth(  # positional, in the fields' order (as measure's)
                float(d.time),  # t
                out[k.COM : k.COM + 3],  # com_W
                out[k.P : k.P + 3],  # p_base_W
                out[k.R : k.R + 9].reshape(3, 3),  # R_base_to_world
                out[k.FEET :].reshape(-1, 3),  # feet_W
                self.payload_kg,  # payload_kg
                self._trunk_touches_floor() if contacts else None,  # trunk_on_ground
            )
        return GroundTruth(
            t=float(d.time),
            com_W=d.subtree_com[tid].copy(),
            p_base_W=d.qpos[:3].copy(),
            R_base_to_world=d.xmat[tid].reshape(3, 3).copy(),
            feet_W=d.site_xpos[self.foot_site_ids].copy(),
            payload_kg=self.payload_kg,
            trunk_on_ground=self._trunk_touches_floor() if contacts else None,
        )

    def _trunk_touches_floor(self) -> bool:
        d = self.data
        if d.ncon == 0:
            return False
        pairs = d.contact.geom[: d.ncon]  # a contact with ground on one side, trunk on one
        return bool(self._trunk_ground_pair[pairs[:, 0], pairs[:, 1]].any())

    def ee_position_W(self) -> np.ndarray:
        return self.data.site_xpos[self.ee_site_id].copy()

    @property
    def total_mass(self) -> float:
        return float(self.model.body_subtreemass[self.trunk_id])
