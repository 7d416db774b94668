"""The simulated world: MuJoCo, the camera shim, the closed loop, scenarios, recording, CLI and benchmark."""

import os
import sys

__version__ = "0.1.0"

# Offscreen rendering on a Linux machine without a display needs EGL, chosen before mujoco is first imported.
# A user's own MUJOCO_GL, or a display, wins.
if sys.platform.startswith("linux") and not os.environ.get("DISPLAY"):
    os.environ.setdefault("MUJOCO_GL", "egl")
