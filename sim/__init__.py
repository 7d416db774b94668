"""The simulated world: MuJoCo, the camera shim, the closed loop, scenarios, recording, CLI and benchmark."""

__version__ = "0.1.0"
