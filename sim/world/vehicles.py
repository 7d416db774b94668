"""What a scenario's checks know of the two vehicles without compiling the MJCF (loading a scenario never imports
MuJoCo): the numbers below are the models' in ``assets/``, and ``tests/test_scenario_rules.py`` reads them back
from the compiled model, so the two cannot drift apart."""

from __future__ import annotations

import math

# the car's roof and the quad's gear, stated once (quadtrack.contracts)
from quadtrack.contracts import CAR_ROOF_M as CAR_ROOF_M
from quadtrack.contracts import GEAR_HEIGHT_M as GEAR_HEIGHT_M

CAR_HALF_LENGTH_M = 0.31  # the chassis and nose, from the origin forward and back
CAR_HALF_WIDTH_M = 0.205  # to the wheels' outer faces
QUAD_MASS_KG = 1.2  # the MJCF's nominal total mass
QUAD_RADIUS_M = 0.255  # the rotor guards' outer reach from the centre, horizontally
ROTOR_THRUST_MAX_N = 6.0  # each of the four rotors' ctrlrange top
ROTORS = 4
GRAVITY_MPS2 = 9.81
CAMERA_BELOW_CENTRE_M = 0.05  # the down camera quad_down under the centre of mass


def over_the_car(offset_xy_m: float) -> bool:
    """Whether a quad this far (horizontally) from the car's origin can be above the car's body, whatever the
    car's heading."""
    return offset_xy_m < math.hypot(CAR_HALF_LENGTH_M, CAR_HALF_WIDTH_M) + QUAD_RADIUS_M


def max_tilt_rad(mass_kg: float, tilt_limit_deg: float) -> float:
    """The tilt the quad can hold at constant altitude: the MPC's limit, or less where the rotors' total thrust
    cannot carry the weight at that tilt (thrust cos(tilt) = weight)."""
    weight = mass_kg * GRAVITY_MPS2
    by_thrust = math.acos(min(1.0, weight / (ROTORS * ROTOR_THRUST_MAX_N)))
    return min(math.radians(tilt_limit_deg), by_thrust)


def top_airspeed_mps(mass_kg: float, tilt_rad: float, linear_nspm: float, quadratic_nspm2: float) -> float:
    """The airspeed at which drag c1 v + c2 v^2 takes all the horizontal thrust m g tan(tilt) the quad has at that
    tilt (infinite without drag)."""
    push = mass_kg * GRAVITY_MPS2 * math.tan(tilt_rad)
    if quadratic_nspm2 > 0.0:
        return (-linear_nspm + math.sqrt(linear_nspm**2 + 4.0 * quadratic_nspm2 * push)) / (2.0 * quadratic_nspm2)
    return push / linear_nspm if linear_nspm > 0.0 else math.inf
