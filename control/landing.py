"""Landing on the moving car: the autopilot's phases and the reference they give the MPC.

Everything here comes from the autopilot's own estimates: its state measurement, the car's estimate and
predicted path, the time since the last camera frame, and the contact switches in its landing gear. Heights
are of the quad's centre of mass above the car's origin (on the ground under the car), the frame the tracking
offset is given in.

Phases: ``track`` (the tracking offset, until the mission's start), ``approach`` (the offset, until the quad has
been over the car's centre for ``settle_s``), ``descend`` (the planned height goes down at ``descent_speed_mps``,
then at ``final_speed_mps`` over the last ``slow_from_m`` and on below the estimated touchdown height until the
feet meet the pad), ``landed`` (a gear switch closed for ``touchdown_steps`` control steps, the quad level: rotors
idle) and ``climb`` (an aborted descent: back up to the offset, then approach again). A descent aborts when the
quad is off the car's centre by more than ``abort_m`` below ``abort_below_m`` above the pad, when no camera frame
has come for ``frame_timeout_s``, when it touches down tilted, or when it has gone ``probe_m`` below the estimated
touchdown height without meeting the pad; a landed quad whose switches stay open for ``lost_contact_s`` (it
bounced or slid off) climbs too.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Annotated

import numpy as np

from quadtrack.contracts import CAR_ROOF_M, GEAR_HEIGHT_M, Phase
from quadtrack.control.descent import MissionPlanner, rise
from quadtrack.geometry import FloatArray
from quadtrack.settings import MAX_DURATION_S, Setting


@dataclass(frozen=True)
class LandingConfig:
    """When and how to land (SI units; heights of the centre of mass above the car's origin).

    Attributes:
        pad_height_m: the landing pad's surface above the car's origin (the car's roof).
        gear_height_m: the centre of mass above the feet's bottom (the quad's own geometry).
        descent_speed_mps, final_speed_mps: the planned sink rate, and the rate over the last ``slow_from_m``
            above touchdown (the touchdown speed).
        slow_from_m: where the final rate begins, above the touchdown height.
        probe_m: the planned height goes on down at the final speed this far below the estimated touchdown
            height (the pad's height comes from the car's estimate, which may be off); reaching it without a
            touchdown, the quad waits ``probe_wait_s`` there and then aborts.
        probe_wait_s: see ``probe_m``.
        align_m: the horizontal distance from the car's centre within which a descent starts.
        settle_s: how long the quad must stay aligned before it descends.
        abort_m, abort_below_m: a descent aborts when the quad is this far off the car's centre lower than
            ``abort_below_m`` above the pad.
        hold_m, hold_speed_mps: lower than ``abort_below_m`` above the pad, the descent pauses while the quad
            is more than ``hold_m`` off the centre or moves faster than ``hold_speed_mps`` relative to the car
            (until both are back within 60 % of that).
        hold_tilt_deg: a touchdown more tilted than this climbs away instead of cutting the rotors (which
            would tip the quad over).
        frame_timeout_s: a descent aborts when no camera frame has come for this long.
        climb_speed_mps: the planned rise of an aborted descent.
        touchdown_steps: control steps with a gear switch closed that mean the quad stands on the pad.
        lost_contact_s: a landed quad whose switches stay open this long is off the pad again.
    """

    start_s: Annotated[
        float,
        Setting("s", "the landing begins then (tracking until then)", ge=0, le=MAX_DURATION_S),
    ] = 8.0
    pad_height_m: float = CAR_ROOF_M
    gear_height_m: float = GEAR_HEIGHT_M
    descent_speed_mps: float = 0.5
    final_speed_mps: float = 0.3
    slow_from_m: float = 0.15
    probe_m: float = 0.15
    probe_wait_s: float = 0.5
    align_m: float = 0.05
    settle_s: float = 0.5
    abort_m: float = 0.12
    abort_below_m: float = 0.3
    hold_m: float = 0.04
    hold_speed_mps: float = 0.15
    hold_tilt_deg: float = 15.0
    frame_timeout_s: float = 0.5
    climb_speed_mps: float = 0.5
    touchdown_steps: int = 2
    lost_contact_s: float = 0.3

    @property
    def touchdown_height_m(self) -> float:
        """The centre of mass above the car's origin when the feet rest on the pad."""
        return self.pad_height_m + self.gear_height_m


@dataclass(frozen=True, eq=False)
class LandingPlan:
    """One step's plan: the phase, the quad's height above the car's origin at the horizon's instants (P,)
    with its rate (P,), the altitude floor above the car's origin (P,), and whether the rotors idle."""

    phase: Phase
    heights: FloatArray
    rates: FloatArray
    floors: FloatArray
    idle: bool


class LandingPlanner(MissionPlanner):
    """The landing phases of one flight. ``step`` once per control period, with the car estimated."""

    def __init__(self, config: LandingConfig, track_height_m: float, floor_height_m: float, dt: float, horizon: int):
        super().__init__(config, config.touchdown_height_m, track_height_m, floor_height_m, dt, horizon)
        self.config = config
        self._touching = 0

    def step(
        self,
        t: float,
        own_position: FloatArray,
        car_position: FloatArray,
        frame_age_s: float,
        gear_contact: bool,
        tilt_rad: float = 0.0,
        relative_speed_mps: float = 0.0,
    ) -> LandingPlan:
        """The plan at time ``t`` from the quad's own position (3,), the car's estimated position now (3,),
        the time since the last camera frame, the gear's switches, the quad's tilt (from vertical) and its
        horizontal speed relative to the car's estimate."""
        c = self.config
        horizontal = float(np.hypot(*(own_position[0:2] - car_position[0:2])))
        above_pad = float(own_position[2] - car_position[2]) - c.pad_height_m
        aligned = horizontal <= c.align_m
        level = math.degrees(tilt_rad) <= c.hold_tilt_deg
        low = above_pad < c.abort_below_m
        # pause above the pad while off its centre; go on once well back (hysteresis: no flicker of the plan)
        scale = 0.6 if self._hold else 1.0
        self._hold = low and (horizontal > scale * c.hold_m or relative_speed_mps > scale * c.hold_speed_mps)
        self._touching = self._touching + 1 if gear_contact else 0
        if self.phase == "track" and t >= c.start_s:
            self.phase = "approach"
        if self.phase == "approach":
            self._aligned_since = (self._aligned_since if self._aligned_since is not None else t) if aligned else None
            fresh = frame_age_s <= c.frame_timeout_s  # no descent on an old view of the car
            if self._aligned_since is not None and t - self._aligned_since >= c.settle_s and fresh:
                self.phase = "descend"
                self.attempts += 1
                self._height = self.track_height
        elif self.phase == "descend":
            at_end = self._height <= self._end_height() + 1e-9 and not self._touching
            self._at_end_since = (self._at_end_since if self._at_end_since is not None else t) if at_end else None
            probed = self._at_end_since is not None and t - self._at_end_since >= c.probe_wait_s
            if self._touching >= c.touchdown_steps and level:
                self.phase = "landed"
                self._open_since = None
            elif (
                (self._touching and not level)  # touched down askew: cutting the rotors would tip it over
                or frame_age_s > c.frame_timeout_s
                or (horizontal > c.abort_m and above_pad < c.abort_below_m)
                or probed  # no pad where the car's estimate put it
            ):
                self.phase = "climb"
                self._height = max(self._height, float(own_position[2] - car_position[2]))
        elif self.phase == "landed":
            if gear_contact:
                self._open_since = None
            else:
                self._open_since = t if self._open_since is None else self._open_since
                if t - self._open_since >= c.lost_contact_s:
                    self.phase = "climb"
                    self._height = float(own_position[2] - car_position[2])
        elif self.phase == "climb" and self._height >= self.track_height - 1e-9 and aligned:
            self.phase = "approach"
            self._aligned_since = None
        return self._plan()

    def _plan(self) -> LandingPlan:
        c = self.config
        k = self._k
        n = k.size
        if self.phase == "descend":
            if self._hold:  # pause: hold the planned height until the quad is over the centre and still again
                heights, rates = np.full(n, self._height), np.zeros(n)
            else:
                heights, rates = self._descent(k)
                self._height = float(self._descent(np.array([self.dt]))[0][0])
            return LandingPlan(self.phase, heights, rates, heights - 0.05, False)
        if self.phase == "landed":
            h = np.full(n, c.touchdown_height_m)
            return LandingPlan(self.phase, h, np.zeros(n), h - 0.05, True)
        if self.phase == "climb":
            heights, rates = rise(self._height, self.track_height, c.climb_speed_mps, k)
            self._height = min(self.track_height, self._height + c.climb_speed_mps * self.dt)
            return LandingPlan(self.phase, heights, rates, np.minimum(self.floor_height, heights - 0.05), False)
        h = np.full(n, self.track_height)
        return LandingPlan(self.phase, h, np.zeros(n), np.full(n, self.floor_height), False)
