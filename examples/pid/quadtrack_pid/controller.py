"""The cascaded controller PX4 flies (``mc_pos_control``'s PositionControl, ``mc_att_control``'s
AttitudeControl, ``mc_rate_control``'s RateControl) as a ``quadtrack.contracts.Controller``.

1. position P: ``vel_sp = MPC_*_P (pos_sp - pos) + vel_ff``, the horizontal part limited to ``MPC_XY_VEL_MAX``
   with the position term first, the vertical to ``MPC_Z_VEL_MAX_UP`` / ``MPC_Z_VEL_MAX_DN``;
2. velocity PID: ``acc_sp = P (vel_sp - vel) + I - D vel_dot + acc_ff`` (D on the low-passed measured
   acceleration), turned into a thrust vector (normalized by the hover thrust, as PX4's ``hover_scale``): the
   body z axis tilted at most ``MPC_TILTMAX_AIR``, the vertical thrust within ``MPC_THR_MIN``..``MPC_THR_MAX``
   and the horizontal within what is left of ``MPC_THR_MAX``; anti-windup: the vertical integrator stops while the
   thrust is saturated in the error's direction, the horizontal one is tracking anti-windup (Rundqwist);
3. attitude P on the quaternion error, roll and pitch first (the reduced attitude) and yaw weighted by
   ``MC_YAW_WEIGHT``, rate setpoints limited by ``MC_*RATE_MAX``, the heading rate fed forward;
4. rate PID: ``P (rate_sp - rate) + I - D rate_dot + FF rate_sp``, the integrator faded for large errors and
   limited by ``MC_R*_INT_LIM``, frozen while the wrench is saturated in the error's direction.

The rate loop's output is an angular acceleration (rad/s^2), times the inertia a torque: the rate gains here are
in rad/s^2 per rad/s (PX4's are normalized torques, per airframe), so their values differ from PX4's defaults;
the position, velocity and attitude gains are PX4's defaults or near them. PX4 runs the loops at 50 Hz
(position), 250 Hz (attitude) and 1 kHz (rates); quadtrack calls a controller at its control rate, so all four run
at that rate here, which bounds the rate loop's gains. The wrench is made deliverable as PX4's mixer does
without airmode (roll and pitch first, then collective, then yaw).
"""

from __future__ import annotations

import math

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from quadtrack.contracts import (
    ATT,
    POS,
    RATE,
    VEL,
    Command,
    ControllerReport,
    FlightState,
    FloatArray,
    PartContext,
    Reference,
    rpy_to_matrix,
)
from quadtrack.control.saturation import WrenchLimiter

from .quaternion import (
    canonical,
    matrix_to_quat,
    quat_inverse,
    quat_multiply,
    shortest_rotation,
)


class PX4Params(BaseModel):
    """PX4's parameters by their names (velocity gains in m/s^2 per m/s, as PX4's ``*_ACC`` parameters; rate
    gains in rad/s^2 per rad/s, see the module's docstring)."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    MPC_XY_P: float = Field(default=0.95, ge=0.0, description="horizontal position gain (1/s)")
    MPC_Z_P: float = Field(default=1.0, ge=0.0, description="vertical position gain (1/s)")
    MPC_XY_VEL_P_ACC: float = Field(default=1.8, gt=0.0, description="horizontal velocity P (m/s^2 per m/s)")
    MPC_XY_VEL_I_ACC: float = Field(default=0.4, ge=0.0, description="horizontal velocity I (m/s^2 per m)")
    MPC_XY_VEL_D_ACC: float = Field(default=0.2, ge=0.0, description="horizontal velocity D (m/s^2 per m/s^2)")
    MPC_Z_VEL_P_ACC: float = Field(default=4.0, gt=0.0, description="vertical velocity P (m/s^2 per m/s)")
    MPC_Z_VEL_I_ACC: float = Field(default=2.0, ge=0.0, description="vertical velocity I (m/s^2 per m)")
    MPC_Z_VEL_D_ACC: float = Field(default=0.0, ge=0.0, description="vertical velocity D (m/s^2 per m/s^2)")
    MPC_XY_VEL_MAX: float = Field(
        default=20.0, gt=0.0, description="horizontal speed limit (m/s; PX4's default is 12, the highway car drives 14)"
    )
    MPC_Z_VEL_MAX_UP: float = Field(default=3.0, gt=0.0, description="climb rate limit (m/s)")
    MPC_Z_VEL_MAX_DN: float = Field(default=1.5, gt=0.0, description="descent rate limit (m/s)")
    MPC_TILTMAX_AIR: float = Field(default=45.0, gt=0.0, lt=90.0, description="tilt limit (deg)")
    MPC_THR_MIN: float = Field(
        default=0.12, ge=0.0, lt=1.0, description="least collective thrust (fraction of the rotors')"
    )
    MPC_THR_MAX: float = Field(
        default=1.0, gt=0.0, le=1.0, description="most collective thrust (fraction of the rotors')"
    )
    MPC_THR_HOVER: float | None = Field(
        default=None, gt=0.0, lt=1.0, description="hover thrust fraction; none: the airframe's weight over its thrust"
    )
    MPC_VELD_LP: float = Field(default=5.0, gt=0.0, description="low-pass cutoff of the velocity derivative (Hz)")
    MC_ROLL_P: float = Field(default=6.5, ge=0.0, description="roll attitude gain (rad/s per rad)")
    MC_PITCH_P: float = Field(default=6.5, ge=0.0, description="pitch attitude gain (rad/s per rad)")
    MC_YAW_P: float = Field(default=2.8, ge=0.0, description="yaw attitude gain (rad/s per rad)")
    MC_YAW_WEIGHT: float = Field(default=0.4, ge=0.0, le=1.0, description="weight of yaw against roll and pitch")
    MC_ROLLRATE_MAX: float = Field(default=220.0, gt=0.0, description="roll rate limit (deg/s)")
    MC_PITCHRATE_MAX: float = Field(default=220.0, gt=0.0, description="pitch rate limit (deg/s)")
    MC_YAWRATE_MAX: float = Field(default=200.0, gt=0.0, description="yaw rate limit (deg/s)")
    MC_ROLLRATE_P: float = Field(default=20.0, ge=0.0, description="roll rate P (rad/s^2 per rad/s)")
    MC_ROLLRATE_I: float = Field(default=5.0, ge=0.0, description="roll rate I (rad/s^2 per rad)")
    MC_ROLLRATE_D: float = Field(default=0.0, ge=0.0, description="roll rate D (rad/s^2 per rad/s^2)")
    MC_ROLLRATE_FF: float = Field(default=0.0, ge=0.0, description="roll rate feedforward (rad/s^2 per rad/s)")
    MC_RR_INT_LIM: float = Field(default=30.0, ge=0.0, description="roll rate integrator limit (rad/s^2)")
    MC_PITCHRATE_P: float = Field(default=20.0, ge=0.0, description="pitch rate P (rad/s^2 per rad/s)")
    MC_PITCHRATE_I: float = Field(default=5.0, ge=0.0, description="pitch rate I (rad/s^2 per rad)")
    MC_PITCHRATE_D: float = Field(default=0.0, ge=0.0, description="pitch rate D (rad/s^2 per rad/s^2)")
    MC_PITCHRATE_FF: float = Field(default=0.0, ge=0.0, description="pitch rate feedforward (rad/s^2 per rad/s)")
    MC_PR_INT_LIM: float = Field(default=30.0, ge=0.0, description="pitch rate integrator limit (rad/s^2)")
    MC_YAWRATE_P: float = Field(default=8.0, ge=0.0, description="yaw rate P (rad/s^2 per rad/s)")
    MC_YAWRATE_I: float = Field(default=2.0, ge=0.0, description="yaw rate I (rad/s^2 per rad)")
    MC_YAWRATE_D: float = Field(default=0.0, ge=0.0, description="yaw rate D (rad/s^2 per rad/s^2)")
    MC_YAWRATE_FF: float = Field(default=0.0, ge=0.0, description="yaw rate feedforward (rad/s^2 per rad/s)")
    MC_YR_INT_LIM: float = Field(default=10.0, ge=0.0, description="yaw rate integrator limit (rad/s^2)")
    MC_DTERM_CUTOFF: float = Field(default=10.0, gt=0.0, description="low-pass cutoff of the rate derivative (Hz)")
    feedforward: bool = Field(
        default=True, description="feed the reference's velocity, acceleration and heading rate forward"
    )
    use_disturbance: bool = Field(
        default=False, description="add the autopilot's disturbance estimate (PX4 has none: its integrators take it)"
    )
    horizon_steps: int = Field(default=5, ge=2, description="reference instants asked for (one control period apart)")


def _lowpass_gain(cutoff_hz: float, dt: float) -> float:
    rc = 1.0 / (2.0 * math.pi * cutoff_hz)
    return dt / (dt + rc)


def _constrain_xy(v0: FloatArray, v1: FloatArray, vmax: float) -> FloatArray:
    """PX4's ControlMath::constrainXY: ``v0 + v1`` limited to ``vmax``, ``v0`` (the position term) first."""
    total = v0 + v1
    if float(np.linalg.norm(total)) <= vmax:
        return total
    n0 = float(np.linalg.norm(v0))
    if n0 >= vmax:
        return v0 / n0 * vmax
    if float(np.linalg.norm(v1)) < 1e-9:
        return total / float(np.linalg.norm(total)) * vmax
    # the largest s with |v0 + s v1| = vmax
    a, b, c = float(v1 @ v1), 2.0 * float(v0 @ v1), n0 * n0 - vmax * vmax
    s = (-b + math.sqrt(b * b - 4.0 * a * c)) / (2.0 * a)
    return v0 + s * v1


def _limit_tilt(body_z: FloatArray, max_tilt: float) -> FloatArray:
    """PX4's ControlMath::limitTilt about world z (z up)."""
    dot = min(1.0, max(-1.0, float(body_z[2])))
    angle = math.acos(dot)
    if angle <= max_tilt:
        return body_z
    rejection = body_z - dot * np.array([0.0, 0.0, 1.0])
    norm = float(np.linalg.norm(rejection))
    if norm < 1e-9:
        rejection, norm = np.array([1.0, 0.0, 0.0]), 1.0
    return math.cos(max_tilt) * np.array([0.0, 0.0, 1.0]) + math.sin(max_tilt) * rejection / norm


def _bodyz_to_rotation(body_z: FloatArray, yaw: float) -> FloatArray:
    """PX4's ControlMath::bodyzToAttitude (z up): body x from the heading, orthogonal to body z."""
    y_c = np.array([-math.sin(yaw), math.cos(yaw), 0.0])
    body_x = np.cross(y_c, body_z)
    body_x /= np.linalg.norm(body_x)
    body_y = np.cross(body_z, body_x)
    return np.column_stack([body_x, body_y, body_z])


class PX4Cascade:
    """PX4's position P -> velocity PID -> attitude P (quaternion) -> rate PID; a body wrench out."""

    Params = PX4Params

    def __init__(self, context: PartContext, params: PX4Params | None = None) -> None:
        self.params = p = params if params is not None else PX4Params()
        af = context.airframe
        self.airframe = af
        self.dt = context.control_dt
        self.inertia = np.asarray(af.inertia_kgm2, dtype=float)
        self.gravity = af.gravity_mps2
        self.max_force = float(np.sum(af.thrust_max_n))  # a thrust of 1: every rotor at its most
        self.hover = p.MPC_THR_HOVER if p.MPC_THR_HOVER is not None else af.weight_n / self.max_force
        if not p.MPC_THR_MIN < self.hover < p.MPC_THR_MAX:
            raise ValueError(f"the hover thrust {self.hover:.2f} is outside MPC_THR_MIN..MPC_THR_MAX")
        self._times = np.arange(1, p.horizon_steps + 1, dtype=float) * self.dt
        self._pos_p = np.array([p.MPC_XY_P, p.MPC_XY_P, p.MPC_Z_P])
        self._vel_p = np.array([p.MPC_XY_VEL_P_ACC, p.MPC_XY_VEL_P_ACC, p.MPC_Z_VEL_P_ACC])
        self._vel_i = np.array([p.MPC_XY_VEL_I_ACC, p.MPC_XY_VEL_I_ACC, p.MPC_Z_VEL_I_ACC])
        self._vel_d = np.array([p.MPC_XY_VEL_D_ACC, p.MPC_XY_VEL_D_ACC, p.MPC_Z_VEL_D_ACC])
        self._tilt = math.radians(p.MPC_TILTMAX_AIR)
        yaw_w = p.MC_YAW_WEIGHT
        self._att_p = np.array([p.MC_ROLL_P, p.MC_PITCH_P, p.MC_YAW_P / yaw_w if yaw_w > 1e-4 else p.MC_YAW_P])
        self._rate_max = np.radians([p.MC_ROLLRATE_MAX, p.MC_PITCHRATE_MAX, p.MC_YAWRATE_MAX])
        self._rate_p = np.array([p.MC_ROLLRATE_P, p.MC_PITCHRATE_P, p.MC_YAWRATE_P])
        self._rate_i = np.array([p.MC_ROLLRATE_I, p.MC_PITCHRATE_I, p.MC_YAWRATE_I])
        self._rate_d = np.array([p.MC_ROLLRATE_D, p.MC_PITCHRATE_D, p.MC_YAWRATE_D])
        self._rate_ff = np.array([p.MC_ROLLRATE_FF, p.MC_PITCHRATE_FF, p.MC_YAWRATE_FF])
        self._rate_int_lim = np.array([p.MC_RR_INT_LIM, p.MC_PR_INT_LIM, p.MC_YR_INT_LIM])
        self._veld_alpha = _lowpass_gain(p.MPC_VELD_LP, self.dt)
        self._rated_alpha = _lowpass_gain(p.MC_DTERM_CUTOFF, self.dt)
        self.limiter = WrenchLimiter(af)
        self.reset()

    @property
    def horizon_times(self) -> FloatArray:
        return self._times

    def reset(self) -> None:
        self._vel_int = np.zeros(3)
        self._rate_int = np.zeros(3)
        self._last_vel: FloatArray | None = None
        self._last_rate: FloatArray | None = None
        self._vel_dot = np.zeros(3)
        self._rate_dot = np.zeros(3)
        self._saturated = np.zeros(3)  # the sign of each torque axis the last wrench was cut on (0: none)

    def _reference_now(self, ref: Reference) -> tuple[FloatArray, FloatArray, FloatArray, float, float]:
        t0, t1 = float(self._times[0]), float(self._times[1])
        v0, v1 = ref.velocities[0], ref.velocities[1]
        accel = (v1 - v0) / (t1 - t0)
        velocity = v0 - accel * t0
        position = ref.positions[0] - 0.5 * (v0 + velocity) * t0
        yaw_rate = float(ref.yaw[1] - ref.yaw[0]) / (t1 - t0)
        return position, velocity, accel, float(ref.yaw[0]) - yaw_rate * t0, yaw_rate

    def _filtered_derivatives(self, vel: FloatArray, rate: FloatArray) -> None:
        if self._last_vel is not None and self._last_rate is not None:
            self._vel_dot += self._veld_alpha * ((vel - self._last_vel) / self.dt - self._vel_dot)
            self._rate_dot += self._rated_alpha * ((rate - self._last_rate) / self.dt - self._rate_dot)
        self._last_vel, self._last_rate = vel.copy(), rate.copy()

    def _position_velocity(
        self, x: FloatArray, ref: Reference, disturbance: FloatArray | None
    ) -> tuple[FloatArray, float, float]:
        """PositionControl: the thrust vector (world, z up, a fraction of the rotors' most), the heading and
        heading rate wanted."""
        p, g = self.params, self.gravity
        pos_sp, vel_ff, acc_ff, yaw_sp, yawspeed_sp = self._reference_now(ref)
        if not p.feedforward:
            vel_ff, acc_ff, yawspeed_sp = np.zeros(3), np.zeros(3), 0.0
        # _positionControl
        vel_sp_position = (pos_sp - x[POS]) * self._pos_p
        vel_sp = np.empty(3)
        vel_sp[0:2] = _constrain_xy(vel_sp_position[0:2], vel_ff[0:2], p.MPC_XY_VEL_MAX)
        vel_sp[2] = min(max(vel_sp_position[2] + vel_ff[2], -p.MPC_Z_VEL_MAX_DN), p.MPC_Z_VEL_MAX_UP)
        # _velocityControl
        vel = x[VEL]
        vel_error = vel_sp - vel
        acc_sp_velocity = vel_error * self._vel_p + self._vel_int - self._vel_dot * self._vel_d
        acc_sp = acc_sp_velocity + acc_ff
        if disturbance is not None and p.use_disturbance:
            acc_sp = acc_sp - np.asarray(disturbance, dtype=float)
        # _accelerationControl (z up: body z along (a_x, a_y, g))
        body_z = np.array([acc_sp[0], acc_sp[1], g])
        body_z = _limit_tilt(body_z / np.linalg.norm(body_z), self._tilt)
        collective = (acc_sp[2] + g) * (self.hover / g) / float(body_z[2])
        thr_sp = body_z * collective
        # anti-windup in z: no integration while saturated in the error's direction
        if (thr_sp[2] <= p.MPC_THR_MIN and vel_error[2] <= 0.0) or (thr_sp[2] >= p.MPC_THR_MAX and vel_error[2] >= 0.0):
            vel_error[2] = 0.0
        thr_sp[2] = min(max(thr_sp[2], p.MPC_THR_MIN), p.MPC_THR_MAX)
        room = p.MPC_THR_MAX**2 - thr_sp[2] ** 2
        thrust_max_xy = math.sqrt(room) if room > 0.0 else 0.0
        thr_xy = thr_sp[0:2].copy()
        norm_xy = float(np.linalg.norm(thr_xy))
        if norm_xy > thrust_max_xy:
            thr_xy *= thrust_max_xy / norm_xy
        # tracking anti-windup in xy (the produced acceleration against the wanted one)
        arw_gain = 2.0 / float(self._vel_p[0])
        vel_error[0:2] -= arw_gain * (thr_sp[0:2] - thr_xy) * (g / self.hover)
        thr_sp[0:2] = thr_xy
        self._vel_int += vel_error * self._vel_i * self.dt
        self._vel_int[2] = min(max(self._vel_int[2], -g), g)
        return thr_sp, yaw_sp, yawspeed_sp

    def _attitude(self, rot: FloatArray, rot_sp: FloatArray, yawspeed_sp: float) -> FloatArray:
        """AttitudeControl::update: the body-rate setpoint."""
        q, qd = matrix_to_quat(rot), matrix_to_quat(rot_sp)
        e_z, e_z_d = rot[:, 2], rot_sp[:, 2]
        qd_red = shortest_rotation(e_z, e_z_d)
        if abs(qd_red[1]) > 1.0 - 1e-5 or abs(qd_red[2]) > 1.0 - 1e-5:
            qd_red = qd  # roll or pitch near 180 deg: the full attitude
        else:
            qd_red = quat_multiply(qd_red, q)
        q_mix = canonical(quat_multiply(quat_inverse(qd_red), qd))
        w = self.params.MC_YAW_WEIGHT
        c0, c3 = min(max(q_mix[0], -1.0), 1.0), min(max(q_mix[3], -1.0), 1.0)
        qd = quat_multiply(qd_red, np.array([math.cos(w * math.acos(c0)), 0.0, 0.0, math.sin(w * math.asin(c3))]))
        qe = canonical(quat_multiply(quat_inverse(q), qd))
        rate_sp = 2.0 * qe[1:4] * self._att_p
        rate_sp += rot.T[:, 2] * yawspeed_sp  # the heading rate (about world z) in body axes
        return np.clip(rate_sp, -self._rate_max, self._rate_max)

    def _rates(self, rate_sp: FloatArray, rate: FloatArray) -> FloatArray:
        """RateControl::update: the angular acceleration wanted (rad/s^2)."""
        error = rate_sp - rate
        out = self._rate_p * error + self._rate_int - self._rate_d * self._rate_dot + self._rate_ff * rate_sp
        # the integrator: frozen on an axis the wrench was cut on in the error's direction, faded for large errors
        i_factor = np.maximum(0.0, 1.0 - (error / math.radians(400.0)) ** 2)
        frozen = self._saturated * error > 0.0
        grow = np.where(frozen, 0.0, i_factor * self._rate_i * error * self.dt)
        self._rate_int = np.clip(self._rate_int + grow, -self._rate_int_lim, self._rate_int_lim)
        return out

    def control(
        self, state: FlightState, reference: Reference, disturbance: FloatArray | None = None
    ) -> tuple[Command, ControllerReport]:
        x = state.x
        self._filtered_derivatives(x[VEL], x[RATE])
        thr_sp, yaw_sp, yawspeed_sp = self._position_velocity(x, reference, disturbance)
        thrust = float(np.linalg.norm(thr_sp))
        rot = rpy_to_matrix(*(float(v) for v in x[ATT]))
        rot_sp = _bodyz_to_rotation(thr_sp / thrust, yaw_sp)
        rate_sp = self._attitude(rot, rot_sp, yawspeed_sp)
        torque = self.inertia * self._rates(rate_sp, x[RATE])
        # PX4 commands the thrust along body z (thrust_body = -|thr_sp|), not projected
        wanted = np.r_[thrust * self.max_force, torque]
        wrench = self.limiter.limit(wanted)
        cut = np.abs(wrench[1:4]) < np.abs(wanted[1:4]) - 1e-9
        self._saturated = np.where(cut, np.sign(wanted[1:4]), 0.0)
        return Command.wrench(wrench), ControllerReport(optimizes=False)


__all__ = ["PX4Cascade", "PX4Params"]
