"""The learned baseline (``examples/ppo``, issue 31): its weights are small numpy arrays, its observation is the same
function in training and in flight and does not depend on the direction of travel, and the training's frame
filter follows a car from the vector env's frames. (That it flies the paper suite within 5 cm is
``tests/test_examples.py``'s and the CI gate's.)"""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest
from quadtrack_ppo import Policy, PPOController, features
from quadtrack_ppo.policy import FEATURES, WEIGHTS

EXAMPLE = Path(__file__).resolve().parent.parent / "examples" / "ppo"


def _train_module():  # type: ignore[no-untyped-def]
    spec = importlib.util.spec_from_file_location("quadtrack_ppo_train", EXAMPLE / "train.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_committed_weights_are_a_small_numpy_file_of_the_policys_shape() -> None:
    assert WEIGHTS.stat().st_size <= 1_000_000
    policy = Policy.load()
    assert policy.weights[0].shape[1] == FEATURES and policy.weights[-1].shape[0] == 4
    with np.load(WEIGHTS) as data:
        assert all(data[k].dtype == np.float32 for k in data.files)
    rng = np.random.default_rng(0)
    obs = rng.normal(size=(100, FEATURES))
    actions = policy(obs)
    assert actions.shape == (100, 4) and np.all(np.abs(actions) <= 1.0)
    # the network flies back toward the target (a layer transposed or a feature out of order would not): from ahead
    # of it along the heading the pitch rate drops (the nose comes up), from its left the roll rate rises, from above
    # the collective drops
    zero = np.zeros(3)

    def act(error: list[float]) -> np.ndarray:
        return policy(features(np.array(error), zero, zero, zero, zero, zero, np.asarray(0.0)))

    at = act([0.0, 0.0, 0.0])
    assert act([0.5, 0.0, 0.0])[2] < at[2] - 0.3
    assert act([0.0, 0.5, 0.0])[1] > at[1] + 0.3
    assert act([0.0, 0.0, 0.5])[0] < at[0] - 0.3


def test_a_weights_file_of_another_shape_is_refused(tmp_path: Path) -> None:
    bad = tmp_path / "w.npz"
    Policy((np.zeros((8, 5)), np.zeros((4, 8))), (np.zeros(8), np.zeros(4))).save(bad)
    with pytest.raises(ValueError, match="takes 5 inputs"):
        Policy.load(bad)


def test_the_observation_is_the_same_in_every_direction_of_travel() -> None:
    rng = np.random.default_rng(1)
    p, v, rates = rng.normal(size=3), rng.normal(size=3), rng.normal(size=3)
    rpy = np.array([0.1, -0.05, 0.7])
    tp, tv, tyaw = rng.normal(size=3), rng.normal(size=3), np.asarray(-0.4)
    base = features(p, v, rpy, rates, tp, tv, tyaw)
    a = 2.1  # turn the whole world about z and shift it
    rot = np.array([[np.cos(a), -np.sin(a), 0.0], [np.sin(a), np.cos(a), 0.0], [0.0, 0.0, 1.0]])
    shift = np.array([5.0, -3.0, 0.0])
    turn = np.array([0.0, 0.0, a])
    turned = features(rot @ p + shift, rot @ v, rpy + turn, rates, rot @ tp + shift, rot @ tv, tyaw + a)
    np.testing.assert_allclose(turned, base, atol=1e-12)
    # 1 m ahead of the target along the quad's heading is +1 on the first feature, 1 m to its left +1 on the second
    yaw, zero = 0.9, np.zeros(3)

    def at(position: list[float]) -> np.ndarray:
        return features(np.array(position), zero, np.array([0.0, 0.0, yaw]), zero, zero, zero, np.asarray(yaw))

    np.testing.assert_allclose(at([np.cos(yaw), np.sin(yaw), 0.0])[0:3], [1.0, 0.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(at([-np.sin(yaw), np.cos(yaw), 0.0])[0:3], [0.0, 1.0, 0.0], atol=1e-12)


def test_the_training_filter_follows_a_car_from_late_noisy_frames() -> None:
    train = _train_module()
    n, dt, period, latency = 3, 0.02, 0.1, 0.04
    tracker = train.FrameTracker(n, dt, period)
    rng = np.random.default_rng(2)
    velocity = np.array([[1.25, 0.0, 0.0], [0.0, -0.75, 0.0], [0.3, 0.3, 0.0]])
    ids = np.arange(n)
    obs = np.zeros((n, 21))
    for k in range(250):
        t = k * dt
        obs[:, 13] = 0.0
        if k % 5 == 2:  # a frame taken 2 periods ago arrives
            capture = t - latency
            obs[:, 13] = obs[:, 14] = 1.0
            obs[:, 15:18] = velocity * capture + rng.normal(0.0, 0.01, (n, 3))
            obs[:, 19] = latency
        tracker.update(obs, ids)
    t = 249 * dt
    np.testing.assert_allclose(tracker.velocity, velocity, atol=0.1)  # its gains pass some of the noise
    np.testing.assert_allclose(tracker.position, velocity * t, atol=0.03)
    # what the policy sees before any frame: hold where the quad is
    fresh = train.FrameTracker(1, dt, period)
    quad = np.zeros((1, 21))
    quad[0, 0:3] = [1.0, 2.0, 3.0]
    np.testing.assert_allclose(fresh.observe(quad, np.arange(1))[0, 0:6], 0.0)


def test_the_controller_turns_the_action_into_the_envs_ctbr_wrench() -> None:
    from test_examples import _context  # the paper scenario's part context

    from quadtrack.contracts import FlightState, Reference
    from quadtrack.control.body_rates import ctbr_wrench

    ctx = _context()
    controller = PPOController(ctx)
    x = np.zeros(12)
    x[0:3] = [0.2, -0.1, 2.0]
    x[9:12] = [0.1, -0.2, 0.05]
    state = FlightState(0.0, x, np.zeros(4))
    ref = Reference.hold(np.array([0.0, 0.0, 2.0]), 0.0, 2)
    command, report = controller.control(state, ref)
    action = controller.policy(
        features(x[0:3], x[3:6], x[6:9], x[9:12], np.array([0, 0, 2.0]), np.zeros(3), np.asarray(0.0))
    )
    af = ctx.airframe
    lo, hi = float(np.sum(af.thrust_min_n)), float(np.sum(af.thrust_max_n))
    expected = ctbr_wrench(
        lo + 0.5 * (action[0] + 1) * (hi - lo),
        np.clip(action[1:4], -np.array([3, 3, 1.5]), np.array([3, 3, 1.5])),
        x[9:12],
        af.inertia_kgm2,
    )
    assert command.kind == "wrench" and not report.optimizes
    np.testing.assert_allclose(command.value, expected)
