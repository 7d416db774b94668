"""The Gymnasium environment ``quadtrack/Track-v0`` (``quadtrack.envs.track``) and the body-rate controller it flies."""

import json
import re
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")

from gymnasium.utils.env_checker import check_env  # noqa: E402

from quadtrack.control.body_rates import RateGains, rate_torque  # noqa: E402
from quadtrack.envs.track import ENV_ID, TrackEnv  # noqa: E402
from quadtrack.loop import build as factory  # noqa: E402
from quadtrack.paths import SCENARIOS  # noqa: E402
from quadtrack.scenario import load_scenario  # noqa: E402
from quadtrack.tools.cli import main  # noqa: E402

PAPER = SCENARIOS / "paper" / "straight_1.25.yaml"
SHORT = ["duration_s=3"]
ROOT = Path(__file__).resolve().parents[1]
TIMING = {
    "wall_time_s",
    "realtime_factor",
    "stages_s",
    "compute",
    "solve_ms_median",
    "solve_ms_p99",
}  # wall and CPU clocks


def _untimed(m: dict) -> dict:
    return {k: _untimed(v) if isinstance(v, dict) else v for k, v in m.items() if k not in TIMING}


def _hover(env: TrackEnv) -> np.ndarray:
    """The ``thrusts`` action that holds the quad's weight."""
    af = env.airframe
    return (2 * (af.weight_n / 4 - af.thrust_min_n) / (af.thrust_max_n - af.thrust_min_n) - 1).astype(np.float32)


@pytest.mark.slow
def test_flown_by_quadtracks_autopilot_it_gives_exactly_quadtrack_runs_metrics(tmp_path) -> None:
    """quadtrack's own autopilot as the policy (``command`` mode: it passes its (Command, StepLog)), seed 3: the
    metrics are ``quadtrack run``'s to the last bit but the clocks; the ``estimate`` observation is the
    autopilot's own estimate and prediction (the same estimator and predictor, the same frames)."""
    out = tmp_path / "run.json"
    code = main(["run", str(PAPER), "--no-rrd", "--metrics", str(out), "--seed", "3", "--quiet", "--set", *SHORT])
    assert code == 0
    expected = json.loads(out.read_text())

    env = gym.make(ENV_ID, scenario=PAPER, overrides=SHORT, observation="estimate", action="command")
    pilot = factory.build(load_scenario(PAPER, SHORT, seed=3)).autopilot
    fields = env.unwrapped.fields
    obs, info = env.reset(seed=3)
    steps, estimated = 0, 0
    while True:
        command, log = pilot.step(info["observation"])
        if log.estimate is not None:
            estimated += 1
            assert obs[fields["estimate_valid"]] == 1.0
            np.testing.assert_array_equal(obs[fields["car_position_m"]], log.estimate.position)
            np.testing.assert_array_equal(obs[fields["path"]], log.predicted_car.ravel())
        obs, _, terminated, truncated, info = env.step((command, log))
        steps += 1
        if terminated or truncated:
            break
    assert truncated and not terminated and steps == 150 and estimated > 140
    got = env.unwrapped.metrics()
    assert info["metrics"] == got and got["seed"] == 3 and got["status"] == "ok"
    assert _untimed(got) == _untimed(expected)
    assert got["solver"]["solves"] == 150 and got["tracking"]["pos_rmse_steady_m"] is not None
    with pytest.raises(RuntimeError, match="reset"):
        env.step((command, log))


@pytest.mark.slow
@pytest.mark.parametrize(("observation", "action"), [("sensors", "thrusts"), ("estimate", "ctbr")])
def test_check_env_passes(observation: str, action: str) -> None:
    """Gymnasium's checker, with no warning but the unbounded observations' (and the ctbr rates in rad/s)."""
    env = gym.make(ENV_ID, scenario=PAPER, overrides=SHORT, observation=observation, action=action)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env.unwrapped)
    allowed = ("infinity", "normalized space") if action == "ctbr" else ("infinity",)
    assert [str(w.message) for w in caught if not any(a in str(w.message) for a in allowed)] == []
    env.close()


@pytest.mark.slow
def test_the_module_prefixed_id_makes_it_without_importing_quadtrack_first() -> None:
    code = (
        "import sys, gymnasium as gym\n"
        f"env = gym.make('quadtrack.envs.track:{ENV_ID}', scenario={str(PAPER)!r}, overrides=['duration_s=0.1'])\n"
        "obs, info = env.reset()\n"
        "print(env.observation_space.shape, env.action_space.shape, type(env.unwrapped).__name__)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=True)
    assert out.stdout.split("\n")[0] == "(21,) (4,) TrackEnv"


@pytest.mark.slow
def test_quadtrack_imports_without_gymnasium_and_only_gym_env_imports_it() -> None:
    code = (
        "import sys\n"
        "sys.modules['gymnasium'] = None\n"  # as if not installed
        "import quadtrack, quadtrack.loop.build, quadtrack.loop.closed_loop, quadtrack.tools.cli\n"
        "import quadtrack.control.body_rates\n"
        "try:\n    import quadtrack.envs.track\nexcept ImportError:\n    print('no gym')\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=True)
    assert out.stdout.strip() == "no gym"
    importers = sorted(
        str(p.relative_to(ROOT))
        for folder in ("sim", "control", "estimation")
        for p in (ROOT / folder).rglob("*.py")
        if re.search(r"^\s*(import gymnasium|from gymnasium)", p.read_text(), re.MULTILINE)
    )
    assert importers == ["sim/envs/track.py"]


def test_spaces_and_the_thrusts_action_span_each_rotors_range() -> None:
    env = TrackEnv(PAPER, ["duration_s=0.2"])
    assert env.observation_space.shape == (21,) and env.action_space.shape == (4,)
    assert env.fields["frame"] == slice(15, 19)
    estimate = TrackEnv(PAPER, ["duration_s=0.2"], observation="estimate")
    assert estimate.observation_space.shape == (22 + 3 * 30,) and estimate.fields["path"] == slice(22, 112)
    af = env.airframe
    env.reset()
    for action, thrusts in (([-1, -1, -1, -1], af.thrust_min_n), ([1, 1, 1, 1], af.thrust_max_n)):
        env.step(np.array(action, dtype=np.float32))
        np.testing.assert_allclose(env.trace.view("thrusts")[-1], thrusts)
    env.step(np.array([0.0, 0.5, -0.5, 1.0], dtype=np.float32))
    lo, hi = af.thrust_min_n, af.thrust_max_n
    np.testing.assert_allclose(env.trace.view("thrusts")[-1], lo + np.array([0.5, 0.75, 0.25, 1.0]) * (hi - lo))
    env.step(np.array([1.5, 0.0, 0.0, 0.0], dtype=np.float32))  # out of range: clipped and counted
    np.testing.assert_allclose(env.trace.view("thrusts")[-1][0], hi[0])
    env.close()
    assert env.metrics()["actuation"]["clipped_steps"] == 1


def test_sensors_observation_and_the_reward() -> None:
    """The sensors vector is the state measurement and the latest frame; the reward of a step is minus the
    tracking error after it (the next trace row's truth) and the weighted effort of its thrusts."""
    env = TrackEnv(PAPER, ["duration_s=1"], effort_weight=2.0)
    f = env.fields
    obs, info = env.reset()
    rewards, frames = [], 0
    for _ in range(20):
        o = info["observation"]
        np.testing.assert_array_equal(obs[f["position_m"]], o.state.position_m)
        assert obs[f["frame_new"]] == (o.frame is not None)
        if o.frame is not None:
            frames += 1
            np.testing.assert_array_equal(obs[f["frame"]], o.frame.z)
            assert obs[f["frame_age_s"]] == pytest.approx(o.t - o.frame.t_capture)
        obs, reward, terminated, truncated, info = env.step(_hover(env) + np.float32(0.05))
        assert not terminated and not truncated
        rewards.append(reward)
    assert frames == 4 and obs[f["frame_seen"]] == 1.0
    trace, af = env.trace, env.airframe
    error = np.linalg.norm(trace.view("quad_pos") - trace.view("target"), axis=1)
    effort = np.mean(((trace.view("thrusts") - af.weight_n / 4) / (af.thrust_max_n - af.thrust_min_n)) ** 2, axis=1)
    np.testing.assert_allclose(rewards[:-1], -(error[1:] + 2.0 * effort[:-1]), rtol=1e-12)
    assert info["tracking_error_m"] == pytest.approx(-rewards[-1] - 2.0 * effort[-1])


@pytest.mark.slow
def test_seeded_resets_reproduce_and_unseeded_resets_go_on_from_the_scenarios_seed() -> None:
    env = TrackEnv(PAPER, ["duration_s=1"])
    action = _hover(env)

    def episode(seed: int | None) -> tuple[int, np.ndarray]:
        obs, info = env.reset(seed=seed)
        rows = [obs]
        for _ in range(30):
            rows.append(env.step(action)[0])
        return info["seed"], np.array(rows)

    (s0, a), (s1, b), (s5, c), (s6, _), (s5b, d) = (episode(s) for s in (None, None, 5, None, 5))
    assert (s0, s1, s5, s6, s5b) == (0, 1, 5, 6, 5)
    np.testing.assert_array_equal(c, d)  # the same seed, the same episode
    frame = env.fields["frame"]
    assert not np.array_equal(a[:, frame], b[:, frame])  # the camera's noise is the seed's
    assert env.metrics()["status"] == "interrupted" and env.metrics()["seed"] == 6  # reset before its end


@pytest.mark.slow
def test_a_crash_terminates_with_the_penalty_and_a_bad_action_ends_in_error(tmp_path) -> None:
    env = TrackEnv(PAPER, SHORT, crash_penalty=1000.0, rrd=tmp_path / "ep{episode}-seed{seed}.rrd")
    env.reset()
    steps = 0
    while True:  # the front rotors at full thrust, the rear ones off: it flips
        _, reward, terminated, truncated, info = env.step(np.array([1, 1, -1, -1], dtype=np.float32))
        steps += 1
        if terminated or truncated:
            break
    assert terminated and not truncated and reward < -1000.0 and steps < 10
    m = info["metrics"]
    assert m["status"] == "diverged" and "flipped" in m["reason"] and m == env.metrics()
    assert (tmp_path / "ep0-seed0.rrd").read_bytes()[:4] in (b"RRF0", b"RRF1", b"RRF2")

    env.reset(seed=7)
    _, reward, terminated, truncated, info = env.step(np.array([np.nan, 0, 0, 0], dtype=np.float32))
    assert terminated and reward <= -1000.0
    assert env.metrics()["status"] == "error" and "not finite" in env.metrics()["reason"]
    assert env.trace.steps == 0  # nothing was sent
    env.close()
    assert (tmp_path / "ep1-seed7.rrd").is_file()


def test_ctbr_holds_hover_and_follows_a_body_rate_step() -> None:
    env = TrackEnv(PAPER, ["duration_s=2"], action="ctbr")
    af = env.airframe
    lo, hi = float(af.thrust_min_n.sum()), float(af.thrust_max_n.sum())
    hover = 2 * (af.weight_n - lo) / (hi - lo) - 1
    obs, _ = env.reset()
    f = env.fields
    rates = []
    for k in range(25):
        roll = 1.0 if k >= 10 else 0.0
        obs, _, terminated, _, _ = env.step(np.array([hover, roll, 0.0, 0.0], dtype=np.float32))
        assert not terminated
        rates.append(obs[f["body_rates_rps"]])
        if k == 9:  # level hover: no rates commanded, none flown
            assert np.abs(obs[f["rpy_rad"]][0:2]).max() < 1e-3 and abs(obs[f["velocity_mps"]][2]) < 0.05
    roll_rate = np.array(rates)[10:, 0]
    assert roll_rate.max() < 1.01 and abs(roll_rate[-1] - 1.0) < 0.02  # settled, no overshoot
    assert roll_rate[0] == pytest.approx(0.4, abs=0.05)  # 20/s over one 20 ms period: 40 % of the way


def test_rate_torque_is_the_inertia_times_the_gained_error_plus_the_gyroscopic_term() -> None:
    inertia = np.array([0.01, 0.02, 0.03])
    gains = RateGains(10.0, 20.0, 5.0)
    np.testing.assert_allclose(rate_torque(np.array([1.0, 0.0, 0.0]), np.zeros(3), inertia, gains), [0.1, 0, 0])
    omega = np.array([0.5, -1.0, 2.0])
    gyro = np.cross(omega, inertia * omega)
    np.testing.assert_allclose(rate_torque(omega, omega, inertia, gains), gyro)
    cmd = np.array([0.0, 1.0, -1.0])
    np.testing.assert_allclose(
        rate_torque(cmd, omega, inertia, gains), inertia * np.array([10.0, 20.0, 5.0]) * (cmd - omega) + gyro
    )


@pytest.mark.slow
def test_the_readmes_example_runs(capsys) -> None:
    readme = (ROOT / "README.md").read_text()
    section = readme[readme.index("## Gymnasium environment") :]
    code = re.search(r"```python\n(.*?)```", section, re.DOTALL).group(1)
    exec(compile(code, "README.md", "exec"), {"__name__": "readme"})
    status, final = capsys.readouterr().out.split()
    assert status == "not_tracking" and float(final) > 1.0  # it held still while the car drove away
