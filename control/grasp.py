"""Picking a payload off the moving car: the autopilot's grasp phases and the reference they give the MPC.

Like the landing (``control.landing``; the descent they share: ``control.descent``), everything here comes from the
autopilot's own sensing: its state measurement, the car's estimate, the time since the last camera frame, the
contact switches in its landing gear and the one in its gripper's pad. It knows what it was sent to pick up (the
payload's height, on the pad's centre) and its own geometry (how far below its centre of mass the gripper's face
is), not where the payload is now. Heights are of the quad's centre of mass above the car's origin, the frame of the
tracking offset.

Phases: ``track`` (the tracking offset, until the mission's start), ``approach`` (the offset's height over the
car's centre, until the quad has been over it for ``settle_s``), ``descend`` (down at ``descent_speed_mps``, then
at ``final_speed_mps`` over the last ``slow_from_m`` above the contact height and on ``probe_m`` below it, until
the gripper's switch closes), ``grip`` (the switch closed: the gripper on, the height held ``press_m`` below the
contact for ``grip_s`` with the switch closed throughout), ``lift`` (up at ``lift_speed_mps`` to the tracking
height, the switch checked all the way: an open switch means the payload did not come along) and ``carry`` (the
tracking offset with the payload). A miss climbs back (``climb``, gripper off) and approaches again: a switch that
opens for ``grip_lost_s`` in ``grip`` or ``lift``, a gear switch in the descent (a foot met the payload or the
pad), the quad off the car's centre by more than ``abort_m`` lower than ``abort_above_m`` above the contact height,
no camera frame for ``frame_timeout_s``, or ``probe_wait_s`` at the descent's end without a contact. A payload lost
while carried is not gone after again (it fell off the car, or out of reach): the quad tracks on.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Annotated

import numpy as np

from quadtrack.contracts import CAR_ROOF_M, GRIPPER_BELOW_M, Phase
from quadtrack.control.descent import MissionPlanner, rise
from quadtrack.geometry import FloatArray
from quadtrack.settings import MAX_DURATION_S, Setting


@dataclass(frozen=True)
class GraspConfig:
    """When and how to pick the payload up (SI units; heights of the centre of mass above the car's origin).

    Attributes:
        pad_height_m: the car pad's surface above the car's origin (its roof).
        object_height_m: the payload's height (what the quad was sent for).
        gripper_below_m: the gripper's face below the quad's centre of mass (its own geometry).
        descent_speed_mps, final_speed_mps: the planned sink rate, and the rate over the last ``slow_from_m``
            above the contact height (the gripper meets the payload at this speed).
        probe_m, probe_wait_s: the planned height goes on down this far below the contact height; reaching it
            without a contact, the quad waits ``probe_wait_s`` and climbs away.
        align_m, settle_s: a descent starts after ``settle_s`` within ``align_m`` of the car's centre.
        abort_m, abort_above_m: lower than ``abort_above_m`` above the contact height, a descent more than
            ``abort_m`` off the car's centre aborts.
        hold_m, hold_speed_mps: there, the descent pauses while the quad is more than ``hold_m`` off the centre or
            moves faster than ``hold_speed_mps`` relative to the car (until both are back within 60 % of that).
        frame_timeout_s: no descent (and an abort) without a camera frame for this long.
        grip_s, press_m: the gripper on, the height is held ``press_m`` below where the contact closed for
            ``grip_s`` (the switch closed throughout) before the lift.
        lift_speed_mps: the planned rise with the payload.
        grip_lost_s: the gripper's switch open this long in ``grip``, ``lift`` or ``carry``: the payload is not
            held.
        climb_speed_mps: the planned rise of an aborted attempt.
    """

    start_s: Annotated[
        float,
        Setting("s", "the mission begins then (tracking until then)", ge=0, le=MAX_DURATION_S),
    ] = 8.0
    pad_height_m: float = CAR_ROOF_M
    object_height_m: float = 0.08
    gripper_below_m: float = GRIPPER_BELOW_M
    descent_speed_mps: float = 0.5
    final_speed_mps: float = 0.2
    slow_from_m: float = 0.15
    probe_m: float = 0.03
    probe_wait_s: float = 0.5
    align_m: float = 0.04
    settle_s: float = 0.5
    abort_m: float = 0.08
    abort_above_m: float = 0.2
    hold_m: float = 0.04
    hold_speed_mps: float = 0.15
    frame_timeout_s: float = 0.5
    grip_s: float = 0.3
    press_m: float = 0.01
    lift_speed_mps: float = 0.3
    grip_lost_s: float = 0.1
    climb_speed_mps: float = 0.5

    @property
    def contact_height_m(self) -> float:
        """The centre of mass above the car's origin when the gripper's face meets the payload's top."""
        return self.pad_height_m + self.object_height_m + self.gripper_below_m


@dataclass(frozen=True, eq=False)
class GraspPlan:
    """One step's plan: the phase, the quad's height above the car's origin at the horizon's instants (P,) with
    its rate (P,), the altitude floor above the car's origin (P,), the gripper on or off, and whether the quad
    flies over the car's centre (the payload's place) rather than at the tracking offset."""

    phase: Phase
    heights: FloatArray
    rates: FloatArray
    floors: FloatArray
    grip: bool
    centred: bool


class GraspPlanner(MissionPlanner):
    """The grasp phases of one flight. ``step`` once per control period, with the car estimated."""

    def __init__(self, config: GraspConfig, track_height_m: float, floor_height_m: float, dt: float, horizon: int):
        super().__init__(config, config.contact_height_m, track_height_m, floor_height_m, dt, horizon)
        self.config = config
        self._since: float = 0.0  # when the phase began
        self._given_up = False  # a payload lost while carried is not gone after again
        self.misses: list[tuple[float, str]] = []  # (time, why) of each attempt that climbed away

    def _enter(self, phase: Phase, t: float) -> None:
        self.phase = phase
        self._since = t
        self._open_since = None

    def _abort(self, t: float, own_height: float, why: str) -> None:
        """A miss: the gripper off, back up to the tracking height, then approach again."""
        self.misses.append((t, why))
        self._enter("climb", t)
        self._height = max(self._height, own_height)

    def _lost(self, t: float, closed: bool) -> bool:
        """Whether the gripper's switch has now been open for ``grip_lost_s``."""
        if closed:
            self._open_since = None
            return False
        self._open_since = t if self._open_since is None else self._open_since
        return t - self._open_since >= self.config.grip_lost_s - 1e-9

    def step(
        self,
        t: float,
        own_position: FloatArray,
        car_position: FloatArray,
        frame_age_s: float,
        gear_contact: bool,
        gripper_contact: bool,
        relative_speed_mps: float = 0.0,
    ) -> GraspPlan:
        """The plan at time ``t`` from the quad's own position (3,), the car's estimated position now (3,), the
        time since the last camera frame, the gear's and the gripper's switches and the quad's horizontal speed
        relative to the car's estimate."""
        c = self.config
        horizontal = float(np.hypot(*(own_position[0:2] - car_position[0:2])))
        own_height = float(own_position[2] - car_position[2])
        above_contact = own_height - c.contact_height_m
        aligned = horizontal <= c.align_m
        fresh = frame_age_s <= c.frame_timeout_s
        low = above_contact < c.abort_above_m
        scale = 0.6 if self._hold else 1.0
        self._hold = low and (horizontal > scale * c.hold_m or relative_speed_mps > scale * c.hold_speed_mps)
        if self.phase == "track" and t >= c.start_s and not self._given_up:
            self._enter("approach", t)
        if self.phase == "approach":
            self._aligned_since = (self._aligned_since if self._aligned_since is not None else t) if aligned else None
            if self._aligned_since is not None and t - self._aligned_since >= c.settle_s and fresh:
                self._enter("descend", t)
                self.attempts += 1
                self._height = self.track_height
                self._at_end_since = None
        elif self.phase == "descend":
            at_end = self._height <= self._end_height() + 1e-9
            self._at_end_since = (self._at_end_since if self._at_end_since is not None else t) if at_end else None
            probed = self._at_end_since is not None and t - self._at_end_since >= c.probe_wait_s
            if gripper_contact and not gear_contact:
                self._enter("grip", t)
                self._height = own_height - c.press_m
            elif gear_contact or not fresh or (horizontal > c.abort_m and low) or probed:
                why = (
                    "a foot touched"
                    if gear_contact
                    else "no camera frame"
                    if not fresh
                    else "no contact at the descent's end"
                    if probed
                    else "off the centre"
                )
                self._abort(t, own_height, why)
        elif self.phase == "grip":
            if self._lost(t, gripper_contact):
                self._abort(t, own_height, "the contact opened")
            elif t - self._since >= c.grip_s - 1e-9:
                self._enter("lift", t)
        elif self.phase == "lift":
            if self._lost(t, gripper_contact):
                self._abort(t, own_height, "the payload did not come along")
            elif self._height >= self.track_height - 1e-9:
                self._enter("carry", t)
        elif self.phase == "carry":
            if self._lost(t, gripper_contact):
                self._given_up = True
                self._enter("track", t)
        elif self.phase == "climb" and self._height >= self.track_height - 1e-9 and aligned:
            self._enter("approach", t)
            self._aligned_since = None
        return self._plan()

    def _plan(self) -> GraspPlan:
        c = self.config
        k = self._k
        n = k.size
        if self.phase == "descend":
            if self._hold:
                heights, rates = np.full(n, self._height), np.zeros(n)
            else:
                heights, rates = self._descent(k)
                self._height = float(self._descent(np.array([self.dt]))[0][0])
            return GraspPlan(self.phase, heights, rates, heights - 0.05, False, True)
        if self.phase == "grip":
            h = np.full(n, self._height)
            return GraspPlan(self.phase, h, np.zeros(n), h - 0.05, True, True)
        if self.phase in ("lift", "climb"):
            speed = c.lift_speed_mps if self.phase == "lift" else c.climb_speed_mps
            heights, rates = rise(self._height, self.track_height, speed, k)
            self._height = min(self.track_height, self._height + speed * self.dt)
            floors = np.minimum(self.floor_height, heights - 0.05)
            return GraspPlan(self.phase, heights, rates, floors, self.phase == "lift", True)
        h = np.full(n, self.track_height)
        centred = self.phase == "approach"
        return GraspPlan(self.phase, h, np.zeros(n), np.full(n, self.floor_height), self.phase == "carry", centred)
