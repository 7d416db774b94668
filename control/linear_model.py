"""The quadrotor's hover linearization (paper eqs. 14-21), written for MuJoCo's z-up world frame.

State (12,): ``[x y z | vx vy vz | roll pitch yaw | p q r]``, read through the named slices below: world
position and velocity, ZYX Euler angles, body angular rates (equal to the Euler rates at hover).
Input (4,): ``[Fz, tau_x, tau_y, tau_z]``, total thrust along body +z and body torques.

With a rotor lag tau the state gains the delivered wrench's deviation from hover (4,, ``LAG``): the rotors all
lag alike, so the wrench does, w' = (u - w) / tau, and the commanded wrench u becomes the input (16 states).

Conversion from the paper's NED (eq. 14): there z points down, gravity is +g and thrust -Fz/m. Here z points
up and the body frame is x forward, y left, z up, so with R = Rz(yaw) Ry(pitch) Rx(roll),

    a = (Fz / m) R e_z - g e_z,

whose first-order expansion at hover (roll = pitch = 0, Fz = m g, any yaw psi) is

    ax = g (pitch cos psi + roll sin psi),  ay = g (pitch sin psi - roll cos psi),  az = dFz / m,
    dp/dt = tau_x / Ix,  dq/dt = tau_y / Iy,  dr/dt = tau_z / Iz

(the gyroscopic products of eq. 14 vanish at hover). Discretization is exact zero-order hold (eq. 21).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from quadtrack.contracts import Airframe
from quadtrack.geometry import FloatArray, wrap_angle

STATE_DIM = 12
INPUT_DIM = 4
POS = slice(0, 3)
VEL = slice(3, 6)
ATT = slice(6, 9)
RATE = slice(9, 12)
X, Y, Z = 0, 1, 2
VX, VY, VZ = 3, 4, 5
ROLL, PITCH, YAW = 6, 7, 8
THRUST = 0
TORQUE = slice(1, 4)
LAG = slice(12, 16)  # with a rotor lag: the delivered wrench's deviation from hover
LAGGED_STATE_DIM = 16
# The hover model is linearized at a heading, and made again at the quad's once that is this far from it: the linear
# MPC's rule (``MPCConfig.relinearize_deg``), which the autopilot's own propagation follows (the one statement).
RELINEARIZE_DEG = 3.0


def state_dim(rotor_tau: float) -> int:
    """12, or 16 with a rotor lag in the model."""
    return LAGGED_STATE_DIM if rotor_tau > 0.0 else STATE_DIM


def state_vector(position: FloatArray, velocity: FloatArray, rpy: FloatArray, body_rates: FloatArray) -> FloatArray:
    x = np.empty(STATE_DIM)
    x[POS], x[VEL], x[ATT], x[RATE] = position, velocity, rpy, body_rates
    return x


def hover_continuous(airframe: Airframe, yaw: float, rotor_tau: float = 0.0) -> tuple[FloatArray, FloatArray]:
    """Continuous-time (A_c, B_c) of eq. 20 at hover with heading ``yaw``, with the rotor lag's states if
    ``rotor_tau`` > 0."""
    g = airframe.gravity_mps2
    c, s = math.cos(yaw), math.sin(yaw)
    a = np.zeros((STATE_DIM, STATE_DIM))
    a[POS, VEL] = np.eye(3)
    a[ATT, RATE] = np.eye(3)
    a[VX, ROLL], a[VX, PITCH] = g * s, g * c
    a[VY, ROLL], a[VY, PITCH] = -g * c, g * s
    b = np.zeros((STATE_DIM, INPUT_DIM))
    b[VZ, THRUST] = 1.0 / airframe.mass_kg
    b[RATE, TORQUE] = np.diag(1.0 / airframe.inertia_kgm2)
    if rotor_tau <= 0.0:
        return a, b
    n = LAGGED_STATE_DIM
    a_lag = np.zeros((n, n))
    a_lag[:STATE_DIM, :STATE_DIM] = a
    a_lag[:STATE_DIM, LAG] = b  # the delivered wrench drives the body
    a_lag[LAG, LAG] = -np.eye(INPUT_DIM) / rotor_tau
    b_lag = np.zeros((n, INPUT_DIM))
    b_lag[LAG, :] = np.eye(INPUT_DIM) / rotor_tau
    return a_lag, b_lag


def discretize(a: FloatArray, b: FloatArray, dt: float) -> tuple[FloatArray, FloatArray]:
    """Exact zero-order-hold discretization via the matrix exponential of [[A, B], [0, 0]] dt."""
    from scipy.linalg import expm  # here, not at the top: `quadtrack check` reads the configs and solves nothing

    n, m = b.shape
    block = np.zeros((n + m, n + m))
    block[:n, :n] = a
    block[:n, n:] = b
    e = expm(block * dt)
    return e[:n, :n], e[:n, n:]


@dataclass(frozen=True, eq=False)
class HoverModel:
    """x~(k+1) = A x~(k) + B u~(k) about hover at heading ``yaw``, with x~ = x - x_bar and u~ = u - u_bar.

    ``x_bar`` is zero except its yaw (position does not enter the dynamics), ``u_bar = [m g, 0, 0, 0]``.
    """

    a: FloatArray
    b: FloatArray
    bd: FloatArray  # (12, 3): a constant acceleration disturbance (world frame) over one step
    dt: float
    yaw: float
    hover_input: FloatArray

    @classmethod
    def at(cls, airframe: Airframe, yaw: float, dt: float, rotor_tau: float = 0.0) -> HoverModel:
        a_c, b_c = hover_continuous(airframe, yaw, rotor_tau)
        bd_c = np.zeros((a_c.shape[0], 3))
        bd_c[VEL, :] = np.eye(3)
        a, b_all = discretize(a_c, np.hstack([b_c, bd_c]), dt)
        return cls(a, b_all[:, :INPUT_DIM], b_all[:, INPUT_DIM:], dt, yaw, np.array([airframe.weight_n, 0.0, 0.0, 0.0]))

    def deviation(self, x: FloatArray) -> FloatArray:
        """x~ of a full state: its yaw relative to the linearization heading, wrapped to (-pi, pi]."""
        d = np.array(x, dtype=float)
        d[YAW] = wrap_angle(d[YAW] - self.yaw)
        return d
