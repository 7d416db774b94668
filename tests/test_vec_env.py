"""The vector environment (``quadtrack.envs.track.TrackVecEnv`` over ``quadtrack.envs.vector.Worlds``): N worlds, each
``Track-v0``'s episode of its seed, bit for bit."""

import warnings

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")

from quadtrack.envs.track import ENV_ID, TrackEnv, TrackVecEnv  # noqa: E402
from quadtrack.errors import ConfigError  # noqa: E402
from quadtrack.paths import SCENARIOS  # noqa: E402

PAPER = SCENARIOS / "paper" / "straight_1.25.yaml"
HARD = SCENARIOS / "hard" / "latency_fov.yaml"
OUTLIERS = SCENARIOS / "hard" / "outliers.yaml"
WIND = [
    "world.wind.mean_mps=[2.0, -1.0, 0.0]",
    "world.wind.gust_sd_mps=[0.5, 0.5, 0.2]",
    "world.drag.linear_nspm=[0.1, 0.1, 0.2]",
]


SLOW = pytest.mark.slow
SHORT = ["duration_s=1.5"]
LAND = ["duration_s=2", "quad.start.x_m=0.0", "quad.start.y_m=0.0", "quad.start.z_m=0.62", "car.start.speed_mps=0.3"]
CITY = SCENARIOS / "traffic" / "random_city.yaml"


def _actions(action: str, steps: int, n: int, seed: int, spread: float, base: float | None = None) -> np.ndarray:
    """Actions about ``base`` (default: near hover, so the quad flies a while): the four thrusts, or the
    collective and small body rates."""
    rng = np.random.default_rng(seed)
    level = 2 * (1.2 * 9.81 / 4) / 4.0 - 1 if base is None else base
    centre = np.array([level] * 4) if action == "thrusts" else np.array([level, 0.0, 0.0, 0.0])
    return (centre + spread * rng.uniform(-1, 1, (steps, n, 4))).astype(np.float32)


def _single(scenario, overrides, action, seed, actions):
    env = TrackEnv(scenario, overrides, action=action)
    obs, _ = env.reset(seed=seed)
    rows = [(obs, 0.0, False, False)]
    for a in actions:
        obs, reward, terminated, truncated, _ = env.step(a)
        rows.append((obs, reward, terminated, truncated))
        if terminated or truncated:
            break
    env.close()
    return rows


@pytest.mark.parametrize(
    ("scenario", "overrides", "action", "spread", "base", "ending"),
    [
        (PAPER, ["duration_s=1.5"], "thrusts", 0.3, None, "truncated"),
        (PAPER, ["duration_s=1.5"], "ctbr", 0.5, None, "truncated"),
        # 100 ms late frames, a 35 deg view cone
        pytest.param(HARD, ["duration_s=1.5"], "ctbr", 0.5, None, "truncated", marks=SLOW),
        # frames in the camera's frame, 30 % dropped, 5 % gross errors
        pytest.param(
            OUTLIERS, [*SHORT, "camera.frame=body", "camera.dropout_prob=0.3"], "thrusts", 0.3, None, "any", marks=SLOW
        ),
        pytest.param(PAPER, [*SHORT, *WIND], "ctbr", 0.5, None, "truncated", marks=SLOW),  # wind, gusts, drag
        pytest.param(PAPER, [*SHORT, *WIND], "thrusts", 0.3, None, "any", marks=SLOW),
        pytest.param(CITY, SHORT, "ctbr", 0.5, None, "truncated", marks=SLOW),  # a random drive, the car's limits
        # it sinks onto the car's roof and rides it: contacts, the car's body eased
        pytest.param(PAPER, LAND, "thrusts", 0.01, -0.45, "contact", marks=SLOW),
        (PAPER, ["duration_s=1.5"], "thrusts", 1.0, 0.0, "terminated"),  # random thrusts: it tumbles
    ],
)
def test_each_world_is_the_single_envs_episode_of_its_seed_bit_for_bit(
    scenario, overrides, action, spread, base, ending
) -> None:
    n, steps = 3, 110
    actions = _actions(action, steps, n, 11, spread, base)
    vec = gym.make_vec(
        ENV_ID,
        num_envs=n,
        vectorization_mode="vector_entry_point",
        scenario=scenario,
        overrides=overrides,
        action=action,
    )
    obs, _ = vec.reset(seed=5)
    got = [[(obs[i], 0.0, False, False)] for i in range(n)]
    ended = np.zeros(n, dtype=bool)
    for k in range(steps):
        obs, reward, terminated, truncated, _ = vec.step(actions[k])
        for i in range(n):
            if not ended[i]:
                got[i].append((obs[i], reward[i], terminated[i], truncated[i]))
        ended |= terminated | truncated
        if ended.all():
            break
    for i in range(n):
        want = _single(scenario, overrides, action, 5 + i, actions[:, i])
        assert len(got[i]) == len(want)
        for k, ((o1, r1, te1, tr1), (o2, r2, te2, tr2)) in enumerate(zip(got[i], want, strict=True)):
            np.testing.assert_array_equal(o1, o2, err_msg=f"world {i} step {k}")
            assert (r1, te1, tr1) == (r2, te2, tr2), f"world {i} step {k}"
        rows = np.array([o for o, *_ in want])
        assert rows[:, 13].sum() >= 3  # frames arrived
        last = want[-1]
        if ending == "contact":
            assert rows[:, 20].sum() > 10  # the gear's switches closed on the roof, to the end
        elif ending == "terminated":
            assert last[2]
        else:
            assert last[2] or last[3]  # ended within the steps (thrusts this far off hover may tumble it)


def _vec(n: int, **kwargs):
    return gym.make_vec(ENV_ID, num_envs=n, vectorization_mode="vector_entry_point", **kwargs)


def test_autoreset_next_step_goes_on_with_each_worlds_next_seed() -> None:
    """NEXT_STEP: the step after a world's episode ends returns its next episode's first observation (reward 0,
    neither terminated nor truncated), of seed s + i + N; that episode is the single env's of that seed."""
    n, overrides = 2, ["duration_s=0.2"]  # 10 steps an episode
    vec = _vec(n, scenario=PAPER, overrides=overrides, action="ctbr")
    assert vec.metadata["autoreset_mode"] == gym.vector.AutoresetMode.NEXT_STEP
    actions = _actions("ctbr", 30, n, 3, 0.3)
    obs, info = vec.reset(seed=10)
    assert list(info["seed"]) == [10, 11]
    episodes: list[list[list]] = [[[obs[i]]] for i in range(n)]
    for k in range(25):
        obs, reward, terminated, truncated, info = vec.step(actions[k])
        for i in range(n):
            if len(episodes[i][-1]) == 11:  # the last episode ended at the previous step: this is the next one's start
                assert reward[i] == 0.0 and not terminated[i] and not truncated[i]
                episodes[i].append([obs[i]])
            else:
                episodes[i][-1].append(obs[i])
        if k == 9:
            assert truncated.all()
    assert list(info["seed"]) == [14, 15]  # the third episodes: 10 + i + 2 N
    for i in range(n):
        second = episodes[i][1]
        want = _single(PAPER, overrides, "ctbr", 10 + i + n, actions[11 : 11 + len(second) - 1, i])
        for k, o in enumerate(second):
            np.testing.assert_array_equal(o, want[k][0], err_msg=f"world {i} step {k}")


def test_same_step_autoreset_gives_the_final_observation_in_the_info() -> None:
    vec = _vec(2, scenario=PAPER, overrides=["duration_s=0.1"], autoreset_mode="SameStep")
    obs, _ = vec.reset(seed=0)
    first = obs.copy()
    hover = _actions("thrusts", 5, 2, 0, 0.0)
    for k in range(5):
        obs, _, _, truncated, info = vec.step(hover[k])
    assert truncated.all() and info["_final_obs"].all()
    assert info["final_obs"][0].shape == (21,) and not np.array_equal(info["final_obs"][0], obs[0])
    assert list(info["seed"]) == [2, 3] and list(info["final_info"]["seed"]) == [0, 1]
    assert not np.array_equal(obs, first)  # the next seeds: other camera noise


@pytest.mark.slow
def test_randomized_worlds_are_the_single_env_with_the_overrides_drawn_for_them() -> None:
    randomize = {
        "car.start.speed_mps": [0.25, 1.25],
        "camera.noise": {"choice": [1.0e-4, 1.0e-2]},
        "world.wind.mean_mps.0": [-2.0, 2.0],
        "quad.start.x_m": [-1.5, -0.5],
        "camera.latency_s": {"choice": [0.0, 0.1]},
    }
    n = 3
    vec = _vec(n, scenario=PAPER, overrides=["duration_s=0.5"], action="ctbr", randomize=randomize)
    actions = _actions("ctbr", 26, n, 5, 0.3)
    obs, _ = vec.reset(seed=20)
    worlds = vec.unwrapped.worlds
    drawn = [worlds.drawn[i] for i in range(n)]
    assert all(len(d) == 5 for d in drawn) and len(set(drawn)) == n  # each world its own draw
    speeds = [float(d[0].split("=")[1]) for d in drawn]
    assert all(0.25 <= s <= 1.25 for s in speeds)
    rows = [[obs[i]] for i in range(n)]
    for k in range(25):
        obs, *_ = vec.step(actions[k])
        for i in range(n):
            rows[i].append(obs[i])
    for i in range(n):
        want = _single(PAPER, ["duration_s=0.5", *drawn[i]], "ctbr", 20 + i, actions[:, i])
        for k in range(25):
            np.testing.assert_array_equal(rows[i][k], want[k][0], err_msg=f"world {i} step {k}")
    vec.reset(seed=20)
    assert [worlds.drawn[i] for i in range(n)] == drawn  # the same seeds, the same draws


@pytest.mark.parametrize(
    ("randomize", "message"),
    [
        ({"car.start.sped_mps": [0.0, 1.0]}, "randomize: car.start.sped_mps"),
        ({"camera.noise": [1.0, 0.5]}, "randomize: camera.noise: expected a range"),
        ({"camera.noise": [0.0, 1.0e-4]}, "randomize: camera.noise: 0.0"),
        ({"quad.rotor_time_constant_s": [0.0, 0.03]}, "randomize: quad.rotor_time_constant_s: 0.03: every world"),
        ({"camera.kind": {"choice": ["shim", "rendered"]}}, "randomize: camera.kind"),
    ],
)
def test_a_bad_randomize_entry_is_one_error_naming_its_key(randomize, message) -> None:
    with pytest.raises(ConfigError) as caught:
        TrackVecEnv(2, PAPER, randomize=randomize)
    assert str(caught.value).startswith(message) and "\n" not in str(caught.value)


def test_what_the_vector_env_cannot_step_is_refused_when_it_is_made() -> None:
    with pytest.raises(ConfigError, match=r"quad\.sensing"):
        TrackVecEnv(2, SCENARIOS / "real" / "straight_1.25.yaml")
    with pytest.raises(ValueError, match="observation"):
        TrackVecEnv(2, PAPER, observation="estimate")
    with pytest.raises(ValueError, match="action"):
        TrackVecEnv(2, PAPER, action="command")


def test_spaces_are_the_single_envs_batched_and_a_bad_action_ends_its_world_in_error() -> None:
    for action in ("thrusts", "ctbr"):
        single = TrackEnv(PAPER, ["duration_s=0.2"], action=action)
        vec = _vec(4, scenario=PAPER, overrides=["duration_s=0.2"], action=action)
        assert vec.single_observation_space == single.observation_space
        assert vec.single_action_space == single.action_space
        assert vec.observation_space.shape == (4, 21) and vec.action_space.shape == (4, 4)
        obs, _ = vec.reset(seed=0)
        assert obs in vec.observation_space
        vec.action_space.seed(0)
        obs, reward, *_ = vec.step(vec.action_space.sample())
        assert obs in vec.observation_space and reward.shape == (4,) and reward.dtype == np.float64
    actions = _actions("thrusts", 1, 4, 0, 0.0)[0]
    actions[2, 0] = np.nan
    vec = _vec(4, scenario=PAPER, overrides=["duration_s=0.2"])
    before, _ = vec.reset(seed=0)
    obs, reward, terminated, _, info = vec.step(actions)
    assert list(terminated) == [False, False, True, False] and reward[2] < -100.0
    assert info["status"][2] == "error" and info["t"][2] == 0.0
    np.testing.assert_array_equal(obs[2], before[2])  # nothing was sent


@pytest.mark.slow
def test_check_env_still_passes_on_the_single_env() -> None:
    from gymnasium.utils.env_checker import check_env

    env = gym.make(ENV_ID, scenario=PAPER, overrides=["duration_s=0.5"], action="ctbr")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the unbounded observations' warnings (tests/test_gym.py checks them)
        check_env(env.unwrapped)


def test_the_camera_queue_keeps_each_worlds_frames_in_order_when_a_longer_latency_needs_more_room() -> None:
    from quadtrack.components.shim import CameraConfig
    from quadtrack.envs.vector import Cameras
    from quadtrack.world.timing import Rates

    cameras = Cameras(2, Rates(500, 50, 10), 0.3)
    for i in range(2):
        cameras.reset(i, CameraConfig(latency_s=0.0), np.random.default_rng(i))
    cameras.head[0], cameras.count[0] = 1, 2  # world 0: two frames waiting, the older one in the last slot
    cameras.queue_z[0, 1], cameras.queue_z[0, 0] = 1.0, 2.0
    cameras.queue_due[0] = [0.2, 0.1]
    cameras.queue_capture[0] = [0.2, 0.1]
    cameras.reset(1, CameraConfig(latency_s=0.5), np.random.default_rng(1))  # world 1 needs room for 7
    assert cameras.size == 7
    got = []
    for t in (0.1, 0.2, 0.3):
        ready, z, capture = cameras.read(np.array([0, 1]), np.array([t, t]))
        got.append((bool(ready[0]), float(z[0, 0]), float(capture[0])) if ready[0] else (False,))
    assert got == [(True, 1.0, 0.1), (True, 2.0, 0.2), (False,)]
