import os

# MuJoCo picks its OpenGL backend when first imported: choose EGL (offscreen) before anything imports it, as
# ``sim/__init__.py`` does for the CLI (tests import mujoco directly, sometimes before sim).
if not os.environ.get("DISPLAY"):
    os.environ.setdefault("MUJOCO_GL", "egl")

import mujoco
import numpy as np
import pytest

from quadtrack.world.scene import World, load_model


@pytest.fixture
def world() -> World:
    return World(load_model(500))


def mujoco_warnings(data: mujoco.MjData) -> dict[str, int]:
    """Names and counts of every MuJoCo warning raised so far."""
    return {
        mujoco.mjtWarning(i).name: int(data.warning[i].number)
        for i in range(len(data.warning))
        if data.warning[i].number > 0
    }


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(1234)
