"""Loop rates: integer Hz that must divide exactly (checked, never rounded)."""

from __future__ import annotations

from dataclasses import dataclass

from quadtrack.errors import ConfigError


@dataclass(frozen=True)
class Rates:
    """Physics, control and camera rates in Hz; physics = k * control and control = j * camera."""

    physics_hz: int
    control_hz: int
    camera_hz: int

    def __post_init__(self) -> None:
        for name in ("physics_hz", "control_hz", "camera_hz"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value <= 0:
                raise ConfigError(f"must be a positive integer, got {value!r}", field=f"rates_hz.{name[:-3]}")
        if self.physics_hz % self.control_hz:
            raise ConfigError(
                f"physics rate {self.physics_hz} Hz is not an integer multiple of the control rate "
                f"{self.control_hz} Hz",
                field="rates_hz.physics",
            )
        if self.control_hz % self.camera_hz:
            raise ConfigError(
                f"control rate {self.control_hz} Hz is not an integer multiple of the camera rate {self.camera_hz} Hz",
                field="rates_hz.control",
            )

    @property
    def physics_per_control(self) -> int:
        return self.physics_hz // self.control_hz

    @property
    def control_per_camera(self) -> int:
        return self.control_hz // self.camera_hz

    @property
    def physics_dt(self) -> float:
        return 1.0 / self.physics_hz

    @property
    def control_dt(self) -> float:
        return 1.0 / self.control_hz
