"""Settings that can only fail are refused at load, each with one line naming the field (issue: impossible
settings): a tracking offset inside the car, under the MPC's floor or over its ceiling, a view cone that cannot
see the car from the offset, a landing on a car faster than the quad can fly."""

from __future__ import annotations

import math

import pytest

import quadtrack.world.vehicles as vehicles
from quadtrack.errors import ConfigError
from quadtrack.scenario import validate
from quadtrack.world.scene import describe, load_model, read_airframe

REALISTIC_LANDING = {
    "seed": 0,
    "duration_s": 20,
    "preset": "realistic",
    "car": {"start": {"speed_mps": 5.0}},
    "quad": {"mission": {"kind": "land", "start_s": 8}},
}


def _problem(data: dict) -> str:
    with pytest.raises(ConfigError) as info:
        validate(data, "s.yaml")
    return str(info.value)


def test_the_vehicle_facts_are_the_mjcf_s() -> None:
    model = load_model(500)
    scene, airframe = describe(model), read_airframe(model)
    assert pytest.approx(scene.car_roof_m) == vehicles.CAR_ROOF_M
    assert pytest.approx(scene.gear_height_m, abs=5e-4) == vehicles.GEAR_HEIGHT_M
    assert pytest.approx(airframe.mass_kg) == vehicles.QUAD_MASS_KG
    assert pytest.approx(float(airframe.thrust_max_n.sum())) == vehicles.ROTORS * vehicles.ROTOR_THRUST_MAX_N
    assert pytest.approx(airframe.gravity_mps2) == vehicles.GRAVITY_MPS2
    assert pytest.approx(-float(scene.camera_position_body_m[2])) == vehicles.CAMERA_BELOW_CENTRE_M
    pad = scene.pad_half_size_m
    assert math.hypot(vehicles.CAR_HALF_LENGTH_M, vehicles.CAR_HALF_WIDTH_M) > math.hypot(*pad)


@pytest.mark.parametrize(
    ("offset", "words"),
    [
        ([0, 0, 0.1], "at or below its roof"),  # inside the car
        ([0.3, 0.2, 0.3], "at or below its roof"),  # over its edge
        ([0, 0, 0.4], "below the MPC's floor"),  # feet above the roof, but under the floor the MPC keeps
    ],
)
def test_an_offset_the_quad_cannot_fly_at_is_refused(offset: list[float], words: str) -> None:
    message = _problem({"seed": 0, "duration_s": 5, "quad": {"offset_m": offset}})
    assert message.startswith("s.yaml: quad.offset_m: ") and words in message and "\n" not in message


def test_an_offset_beside_the_car_may_be_low_and_the_default_passes() -> None:
    validate({"seed": 0, "duration_s": 5, "quad": {"offset_m": [2.0, 0.0, 0.6]}}, "s.yaml")
    validate({"seed": 0, "duration_s": 5}, "s.yaml")
    validate({"seed": 0, "duration_s": 5, "quad": {"offset_m": [0, 0, 0.4]}, "mpc": {"floor_margin_m": 0.1}}, "s")


def test_an_offset_over_the_ceiling_or_out_of_view_is_refused() -> None:
    assert "mpc.ceiling_m" in _problem({"seed": 0, "duration_s": 5, "mpc": {"ceiling_m": 1.0}})
    message = _problem(
        {"seed": 0, "duration_s": 5, "quad": {"offset_m": [2, 0, 1]}, "camera": {"fov_half_angle_deg": 40}}
    )
    assert (
        "camera.fov_half_angle_deg" in message
        and "65 deg" in message
        and "s.yaml: camera.fov_half_angle_deg: 40 deg" in message
    )


def test_a_landing_on_a_car_faster_than_the_quad_can_fly_is_refused() -> None:
    validate(REALISTIC_LANDING, "s.yaml")  # 5 m/s: fine (scenarios/landing/real_straight_5.yaml)
    fast = {**REALISTIC_LANDING, "car": {"start": {"speed_mps": 5.0}, "program": [{"until_s": 12, "accel_mps2": 4}]}}
    message = _problem(fast)  # 5 m/s + 4 m/s^2 for 12 s: 53 m/s against 3 m/s of wind
    assert message.startswith("s.yaml: quad.mission: ") and "53.0 m/s" in message and "headwind" not in message
    # before the landing begins the car may be fast: it is slow again by then
    braking = {
        **REALISTIC_LANDING,
        "car": {"start": {"speed_mps": 40.0}, "program": [{"until_s": 7, "accel_mps2": -5}]},
    }
    validate(braking, "s.yaml")
    # without drag the quad can match any speed
    ideal = {**fast, "preset": None}
    validate({k: v for k, v in ideal.items() if k != "preset"}, "s.yaml")


def test_only_a_wind_against_a_car_that_keeps_its_heading_counts() -> None:
    """The realistic preset's 3 m/s wind blows along +x: against a car driving along -x, with one along +x."""
    top = vehicles.top_airspeed_mps(1.44, math.radians(35.0), 0.12, 0.01)  # 20 % heavier, the preset's drag
    car = {"start": {"speed_mps": round(top - 1.5, 1), "yaw_deg": 180.0}}
    message = _problem({**REALISTIC_LANDING, "car": car})
    assert message.startswith("s.yaml: quad.mission: ") and "3.0 m/s headwind" in message
    validate({**REALISTIC_LANDING, "car": {"start": {**car["start"], "yaw_deg": 0.0}}}, "s.yaml")  # a tailwind
    # a wind that turns against the car only after the landing: counts; one before it: does not
    late = {"mean_mps": [0.0, 0.0, 0.0], "changes": [{"from_s": 12.0, "mean_mps": [3.0, 0.0, 0.0]}]}
    early = {"mean_mps": [3.0, 0.0, 0.0], "changes": [{"from_s": 6.0, "mean_mps": [0.0, 0.0, 0.0]}]}
    assert "headwind" in _problem({**REALISTIC_LANDING, "car": car, "world": {"wind": late}})
    validate({**REALISTIC_LANDING, "car": car, "world": {"wind": early}}, "s.yaml")


def test_the_quad_s_top_speed_comes_from_its_tilt_thrust_and_drag() -> None:
    tilt = vehicles.max_tilt_rad(1.2, 35.0)
    assert tilt == pytest.approx(math.radians(35.0))
    assert vehicles.max_tilt_rad(1.2, 80.0) == pytest.approx(math.acos(1.2 * 9.81 / 24.0))  # thrust-limited
    v = vehicles.top_airspeed_mps(1.2, tilt, 0.12, 0.01)
    assert 0.12 * v + 0.01 * v * v == pytest.approx(1.2 * 9.81 * math.tan(tilt))
    assert vehicles.top_airspeed_mps(1.2, tilt, 0.0, 0.0) == math.inf
