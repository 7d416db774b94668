"""The car's true motion: eq. 3 integrated exactly over a step of constant inputs, and the limits of a car that
shape those inputs. The ground truth's own code: it shares nothing with the estimator's motion models, so that
an error in either shows as a difference between them (the tests compare the two).

Eq. 3 with yaw rate w and acceleration a held over a step of length T, speed held in [0, v_max]:
x' = v cos(yaw), y' = v sin(yaw), yaw' = w, v' = a. The heading is linear in time, yaw(t) = yaw0 + w t, and the
speed is linear, v0 + a t, until it reaches 0 or v_max at t_s (where the step is split; the car then stops and
waits, or cruises at v_max). On a piece of length r with a linear speed, in complex form p = x + i y, about the
piece's midpoint (s = t - r/2, h = w r / 2, mid heading yaw_m, mid speed v_m):

    dp = e^{i yaw_m} integral_{-r/2}^{r/2} (v_m + a s) e^{i w s} ds
       = e^{i yaw_m} [ v_m r sinc(h) + i (a r^2 / 2) g(h) ],   g(h) = (sin h - h cos h) / h^2

(the odd part of e^{i w s} against s gives i (r^2/2) g(h), by parts). This is elementary: a Fresnel integral
would come only with a heading quadratic in time (a ramped yaw rate), which eq. 3's piecewise-constant u1 never
makes. The first term is the arc at the mid speed; the second, a w r^3 / 12 to the left of the mid heading at
first order, is what the mean-speed arc leaves out. sinc and g are evaluated by their Taylor series for
|h| < 0.01 (a physics step up to 570 deg/s), where g's closed form cancels, and by their closed forms otherwise.
"""

from __future__ import annotations

import math

# h^2 under which sinc and g use their series (truncated at 3e-16 relative); above it the closed forms, g's cancelling
# to 4e-12 relative at worst (it weighs a r^2 / 2: under 1e-18 m at the switch over a physics step)
_SERIES_BELOW_SQ = 1e-4


def _weights(h: float) -> tuple[float, float]:
    """sinc(h) = sin(h) / h and g(h) = (sin h - h cos h) / h^2 (the weight of the speed's ramp across the mid
    heading, h / 3 at first order)."""
    h2 = h * h
    if h2 < _SERIES_BELOW_SQ:
        return (
            1.0 - h2 / 6.0 * (1.0 - h2 / 20.0),
            h / 3.0 * (1.0 - h2 / 10.0 * (1.0 - h2 / 28.0)),
        )
    sin = math.sin(h)
    return sin / h, (sin - h * math.cos(h)) / h2


def drive_inputs(
    speed: float, yaw_rate: float, accel: float, max_speed: float, max_lateral_accel: float | None
) -> tuple[float, float]:
    """The inputs a car with limits carries out at ``speed``: standing, it waits for a positive acceleration (it
    neither reverses nor turns on the spot); at ``max_speed`` it does not accelerate; its lateral acceleration
    speed * |yaw rate| is at most ``max_lateral_accel`` (``None``: unbounded)."""
    if speed <= 0.0 and accel <= 0.0:
        return 0.0, 0.0
    if speed >= max_speed and accel > 0.0:
        accel = 0.0
    if max_lateral_accel is not None and speed > 0.0:
        bound = max_lateral_accel / speed
        if yaw_rate > bound:
            yaw_rate = bound
        elif yaw_rate < -bound:
            yaw_rate = -bound
    return yaw_rate, accel


def eq3_step(
    x: float, y: float, yaw: float, v: float, yaw_rate: float, accel: float, dt: float, max_speed: float = math.inf
) -> tuple[float, float, float, float]:
    """Exact solution of eq. 3 after ``dt`` with constant inputs, the speed held in [0, ``max_speed``] (a speed
    outside it starts at its bound). Returns ``(x, y, yaw, v)``; yaw is not wrapped."""
    v = 0.0 if v < 0.0 else (max_speed if v > max_speed else v)
    ramp, held = dt, 0.0  # how long the speed ramps, and the speed it is held at for the rest of the step
    v_end = v + accel * dt
    if v_end < 0.0:
        ramp, v_end = v / -accel, 0.0
    elif v_end > max_speed:
        ramp = (max_speed - v) / accel
        held = v_end = max_speed
    h = 0.5 * yaw_rate * ramp
    sinc, lateral = _weights(h)
    mid = yaw + h
    along = (v + 0.5 * accel * ramp) * ramp * sinc
    c, s = math.cos(mid), math.sin(mid)
    if accel == 0.0:
        dx, dy = along * c, along * s
    else:
        across = 0.5 * accel * ramp * ramp * lateral
        dx, dy = along * c - across * s, along * s + across * c
    rest = dt - ramp
    if held > 0.0 and rest > 0.0:  # cruising at the top speed after reaching it
        h = 0.5 * yaw_rate * rest
        mid = yaw + yaw_rate * ramp + h
        length = held * rest * _weights(h)[0]
        dx += length * math.cos(mid)
        dy += length * math.sin(mid)
    return x + dx, y + dy, yaw + yaw_rate * dt, v_end
