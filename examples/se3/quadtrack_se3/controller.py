"""The geometric tracking controller on SE(3) of T. Lee, M. Leok and N. H. McClamroch, "Geometric tracking
control of a quadrotor UAV on SE(3)", IEEE CDC 2010, as a ``quadtrack.contracts.Controller``.

The law (the paper's eqs. 15-19, written z up, gains per unit mass and inertia):

    e_x = x - x_d,  e_v = v - v_d
    a   = -k_x e_x - k_v e_v + a_d - d                     (d: the autopilot's disturbance estimate, if any)
    b3_d = (a + g e3) / |a + g e3|,  b2_d = b3_d x b1_c / |.|,  b1_d = b2_d x b3_d,  R_d = [b1_d b2_d b3_d]
    f   = m (a + g e3) . R e3
    e_R = vee(R_d^T R - R^T R_d) / 2,  e_W = W - R^T R_d W_d
    M   = J (-k_R e_R - k_W e_W) + W x J W - J (hat(W) R^T R_d W_d)

with b1_c the reference heading. The reference is quadtrack's predicted one, read at the controller's own
``horizon_times``: position and velocity at now (the first instant carried back by its velocity), the
feedforward acceleration by finite differences of the reference velocities, the heading rate from its headings.

The saturation (``saturation``): far from the reference the position error is limited (it asks for at most
``max_closing_speed_mps`` towards it, so the quad never closes in faster than it can brake); the commanded
acceleration is limited with the vertical first (the collective
thrust the rotors can give, less a margin kept for the torques), then its horizontal part to a tilt limit; the
collective is clipped to the same range; and the wrench is made deliverable (roll and pitch torque first, then
collective, then yaw). Without it the plain law flips this airframe (thrust to weight 2) when the first frames
put the car 1-2 m away.
"""

from __future__ import annotations

import math

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from quadtrack.contracts import (
    POS,
    RATE,
    VEL,
    Command,
    ControllerReport,
    FlightState,
    FloatArray,
    PartContext,
    Reference,
)
from quadtrack.control.saturation import WrenchLimiter, limit_acceleration

Vec3 = tuple[float, float, float]


class SE3Params(BaseModel):
    """The gains (per unit mass: k_x / m, k_v / m; per unit inertia: k_R / J, k_W / J) and the saturation."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    kp_pos: Vec3 = Field(default=(6.5, 6.5, 15.0), description="k_x / m, position gain (1/s^2) per world axis")
    kd_vel: Vec3 = Field(default=(4.5, 4.5, 7.5), description="k_v / m, velocity gain (1/s) per world axis")
    k_att: Vec3 = Field(default=(110.0, 110.0, 16.0), description="k_R / J, attitude gain (1/s^2) per body axis")
    k_rate: Vec3 = Field(default=(21.0, 21.0, 8.0), description="k_W / J, body-rate gain (1/s) per body axis")
    max_tilt_deg: float = Field(
        default=35.0, gt=0.0, lt=90.0, description="tilt limit of the commanded thrust direction"
    )
    thrust_margin: float = Field(
        default=0.15,
        ge=0.0,
        lt=0.5,
        description="fraction of the rotors' thrust range kept from the collective for torques",
    )
    max_closing_speed_mps: float = Field(
        default=5.0,
        gt=0.0,
        description="the position error is limited so that it asks for at most this speed towards the reference",
    )
    max_accel_mps2: float = Field(default=8.0, gt=0.0, description="bound on the position loop's acceleration (m/s^2)")
    feedforward: bool = Field(default=True, description="feed the reference's acceleration and heading rate forward")
    use_disturbance: bool = Field(default=True, description="cancel the autopilot's disturbance estimate")
    horizon_steps: int = Field(default=5, ge=2, description="reference instants asked for (one control period apart)")


def vee(m: FloatArray) -> FloatArray:
    return np.array([m[2, 1], m[0, 2], m[1, 0]])


def hat(w: FloatArray) -> FloatArray:
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


class SE3Controller:
    """Lee, Leok and McClamroch's geometric controller with a practitioner's saturation; a body wrench out."""

    Params = SE3Params

    def __init__(self, context: PartContext, params: SE3Params | None = None) -> None:
        self.params = params if params is not None else SE3Params()
        p = self.params
        af = context.airframe
        self.airframe = af
        self.mass = af.mass_kg
        self.gravity = af.gravity_mps2
        self.inertia = np.asarray(af.inertia_kgm2, dtype=float)
        self._times = np.arange(1, p.horizon_steps + 1, dtype=float) * context.control_dt
        self._kx, self._kv = np.array(p.kp_pos), np.array(p.kd_vel)
        self._kr, self._kw = np.array(p.k_att), np.array(p.k_rate)
        self._tilt = math.radians(p.max_tilt_deg)
        self.limiter = WrenchLimiter(af)
        span = float(np.sum(af.thrust_max_n) - np.sum(af.thrust_min_n))
        self.force_min = float(np.sum(af.thrust_min_n)) + p.thrust_margin * span
        self.force_max = float(np.sum(af.thrust_max_n)) - p.thrust_margin * span
        if not self.force_min < af.weight_n < self.force_max:
            raise ValueError("the thrust margin leaves no collective range around the hover thrust")

    @property
    def horizon_times(self) -> FloatArray:
        return self._times

    def _reference_now(self, ref: Reference) -> tuple[FloatArray, FloatArray, FloatArray, float, float]:
        """Position, velocity, acceleration, heading and heading rate wanted now."""
        t0, t1 = float(self._times[0]), float(self._times[1])
        p0, v0, v1 = ref.positions[0], ref.velocities[0], ref.velocities[1]
        accel = (v1 - v0) / (t1 - t0)
        velocity = v0 - accel * t0
        position = p0 - 0.5 * (v0 + velocity) * t0
        yaw_rate = float(ref.yaw[1] - ref.yaw[0]) / (t1 - t0)
        yaw = float(ref.yaw[0]) - yaw_rate * t0
        if not self.params.feedforward:
            accel, yaw_rate = np.zeros(3), 0.0
        return position, velocity, accel, yaw, yaw_rate

    def control(
        self, state: FlightState, reference: Reference, disturbance: FloatArray | None = None
    ) -> tuple[Command, ControllerReport]:
        p, g, m = self.params, self.gravity, self.mass
        x = state.x
        x_d, v_d, a_d, yaw_d, yaw_rate_d = self._reference_now(reference)
        a_d = np.clip(a_d, -p.max_accel_mps2, p.max_accel_mps2)
        e_x, e_v = x[POS] - x_d, x[VEL] - v_d
        # far from the reference the position error is limited: k_x e_x / k_v (the speed at which the linear law
        # closes in) at most max_closing_speed_mps, so that the quad never closes in faster than it can brake
        closing = float(np.linalg.norm(self._kx * e_x / self._kv))
        if closing > p.max_closing_speed_mps:
            e_x = e_x * (p.max_closing_speed_mps / closing)
        a = np.clip(-self._kx * e_x - self._kv * e_v, -p.max_accel_mps2, p.max_accel_mps2) + a_d
        if disturbance is not None and p.use_disturbance:
            a = a - np.asarray(disturbance, dtype=float)
        az_range = (self.force_min / m - g, self.force_max / m - g)
        a = limit_acceleration(a, g, self._tilt, az_range, self.force_max / m)
        thrust_vector = m * (a + np.array([0.0, 0.0, g]))

        rot = state.rotation  # body to world
        b3_d = thrust_vector / max(float(np.linalg.norm(thrust_vector)), 1e-9)
        b1_c = np.array([math.cos(yaw_d), math.sin(yaw_d), 0.0])
        b2_d = np.cross(b3_d, b1_c)
        b2_d /= np.linalg.norm(b2_d)
        b1_d = np.cross(b2_d, b3_d)
        rot_d = np.column_stack([b1_d, b2_d, b3_d])
        force = float(thrust_vector @ rot[:, 2])
        force = min(max(force, self.force_min), self.force_max)

        w = x[RATE]
        w_d = np.array([0.0, 0.0, yaw_rate_d * b3_d[2]])  # the heading rate about the desired body z
        relative = rot.T @ rot_d
        e_r = 0.5 * vee(rot_d.T @ rot - relative)
        e_w = w - relative @ w_d
        j = self.inertia
        torque = j * (-self._kr * e_r - self._kw * e_w) + np.cross(w, j * w) - j * (hat(w) @ relative @ w_d)
        wrench = self.limiter.limit(np.r_[force, torque])
        return Command.wrench(wrench), ControllerReport(optimizes=False)

    def reset(self) -> None:
        return None
