"""A body-rate controller: collective thrust and body rates in, a body wrench out (numpy only, no state).

What a flight controller's inner loop does with a CTBR command (collective thrust, body rates), as PX4's rate
controller or Betaflight's do: the torque that drives each body rate to its command at the rate the gains set,
with the gyroscopic term of the rigid body cancelled,

    tau = J (K (omega_cmd - omega)) + omega x (J omega),

J the principal inertia, K the proportional gains (1/s). With no other term it is a first-order response of
time constant 1/K on each axis (the rotors' lag aside). ``quadtrack.envs.track``'s ``ctbr`` action mode flies it,
the measured body rates fed back. The wrench goes to the rotors through ``quadtrack.control.allocation`` as any
other command (clipped to each rotor's range).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from quadtrack.contracts import FloatArray


@dataclass(frozen=True)
class RateGains:
    """Proportional gains (1/s) on the body-rate error about body x, y, z. The defaults, 20/s on roll and pitch
    and 10/s on yaw (time constants of 50 and 100 ms, 2.5 and 5 control periods at 50 Hz), settle a rate step
    within 2 % in 0.2 s without overshoot on quadtrack's airframe with instant rotors; with a rotor lag
    (``quad.rotor_time_constant_s``) of 30 ms the roll and pitch responses overshoot by about 15 % (12/s: 3 %,
    30/s: 27 %), so lower them for slow rotors."""

    roll_per_s: float = 20.0
    pitch_per_s: float = 20.0
    yaw_per_s: float = 10.0

    @property
    def vector(self) -> FloatArray:
        return np.array([self.roll_per_s, self.pitch_per_s, self.yaw_per_s])


DEFAULT_GAINS = RateGains()


def rate_torque(
    rates_cmd_rps: FloatArray, rates_rps: FloatArray, inertia_kgm2: FloatArray, gains: RateGains = DEFAULT_GAINS
) -> FloatArray:
    """The body torque (3,) N m that drives the body rates ``rates_rps`` (3,) to ``rates_cmd_rps`` (3,):
    ``J K (omega_cmd - omega) + omega x J omega`` with ``inertia_kgm2`` (3,) the principal moments."""
    omega = np.asarray(rates_rps, dtype=float)
    inertia = np.asarray(inertia_kgm2, dtype=float)
    error = np.asarray(rates_cmd_rps, dtype=float) - omega
    return inertia * (gains.vector * error) + np.cross(omega, inertia * omega)


def ctbr_wrench(
    collective_n: float,
    rates_cmd_rps: FloatArray,
    rates_rps: FloatArray,
    inertia_kgm2: FloatArray,
    gains: RateGains = DEFAULT_GAINS,
) -> FloatArray:
    """The body wrench ``[Fz, tau_x, tau_y, tau_z]`` (4,) of a CTBR command: the collective thrust (N) along
    body z and the torque of ``rate_torque``."""
    wrench = np.empty(4)
    wrench[0] = collective_n
    wrench[1:4] = rate_torque(rates_cmd_rps, rates_rps, inertia_kgm2, gains)
    return wrench
