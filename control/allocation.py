"""Rotor allocation (mixing): the 4x4 map between the body wrench [Fz, tau_x, tau_y, tau_z] and the rotor thrusts,
and a ``Command`` (either) turned into the rotor thrusts to apply. Part of quadtrack's documented API
(``quadtrack.contracts.PUBLIC_MODULES``; numpy and ``quadtrack.contracts`` only): a controller that speaks rotor
thrusts mixes its wrench here, one that speaks rotor speeds converts them with the ``Airframe``
(``rotor_speeds``, ``rotor_thrusts``).
"""

from __future__ import annotations

import numpy as np

from quadtrack.contracts import Airframe, Command, FloatArray

__all__ = ["Allocator"]


class Allocator:
    """Both directions of the wrench <-> thrust map, with the inverse computed once."""

    def __init__(self, airframe: Airframe) -> None:
        self.airframe = airframe
        self.matrix = airframe.allocation
        if abs(np.linalg.det(self.matrix)) < 1e-12:
            raise ValueError("rotor geometry gives a singular allocation matrix")
        self.inverse = np.linalg.inv(self.matrix)

    def thrusts_to_wrench(self, thrusts: FloatArray) -> FloatArray:
        return self.matrix @ np.asarray(thrusts, dtype=float)

    def wrench_to_thrusts(self, wrench: FloatArray) -> FloatArray:
        return self.inverse @ np.asarray(wrench, dtype=float)

    @property
    def hover_wrench(self) -> FloatArray:
        return self.airframe.hover_wrench

    def command_wrench(self, command: Command) -> FloatArray:
        """The wrench [Fz, tau] (4,) a command asks for: a wrench as given, thrusts mapped (unclipped)."""
        return command.value if command.kind == "wrench" else self.thrusts_to_wrench(command.value)

    def requested_thrusts(self, command: Command) -> FloatArray:
        """The rotor thrusts (4,) a command asks for, unclipped: a wrench allocated, thrusts as given."""
        return self.wrench_to_thrusts(command.value) if command.kind == "wrench" else np.asarray(command.value)

    def clip(self, thrusts: FloatArray) -> FloatArray:
        """Thrusts clipped to each rotor's range."""
        return np.clip(thrusts, self.airframe.thrust_min_n, self.airframe.thrust_max_n)

    def command_thrusts(self, command: Command) -> FloatArray:
        """The rotor thrusts (4,) a command asks for, clipped to each rotor's range."""
        return self.clip(self.requested_thrusts(command))
