"""A kinematic bicycle as a quadtrack car model (``car: {kind: bicycle, params: {...}}``)."""

from quadtrack_bicycle.car import BicycleCar, BicycleParams, SteerStep

__all__ = ["BicycleCar", "BicycleParams", "SteerStep"]
