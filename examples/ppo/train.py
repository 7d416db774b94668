"""Train the ``ppo`` controller's policy with stable-baselines3's PPO on quadtrack's native vector env, and save its
weights (``quadtrack_ppo/weights.npz``, numpy) and its learning curve (``learning_curve.csv``).

    pip install -e "examples/ppo[train]"          # stable-baselines3 (and torch); not needed to fly the weights
    python examples/ppo/train.py                  # the committed weights: seed 0, the defaults below
    python examples/ppo/train.py --steps 2e6 --out /tmp/ppo   # a shorter run elsewhere

The worlds are the paper's straight scenario with its car's speed and heading, a gentle turn and the quad's start
drawn per world at each reset (``RANDOMIZE``), 10 s episodes. The policy sees ``quadtrack_ppo.policy.features``:
the target comes from the camera's frames through a small alpha-beta filter per world (``FrameTracker``: what the
vector env's ``sensors`` observation gives, no truth), where the ``ppo`` controller is given the autopilot's
reference (the EKF's estimate and the predictor's path plus the offset). The reward is the training's own, from the
true tracking error of the env's ``info``: 1 less the error over 2 m (down to 0), plus a bonus ``exp(-error /
5 cm)`` for precision, less a little for body rates; a crash costs 20 and ends the episode.
"""

from __future__ import annotations

import argparse
import csv
import time
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import yaml
from quadtrack_ppo.policy import FEATURES, MAX_RATES_RPS, WEIGHTS, Policy, features

HERE = Path(__file__).resolve().parent
SCENARIO = HERE.parents[1] / "scenarios" / "paper" / "straight_1.25.yaml"
RANDOMIZE: dict[str, Any] = {
    "car.start.speed_mps": [0.0, 1.6],
    "car.start.yaw_deg": [-180.0, 180.0],
    "car.program.0.yaw_rate_dps": {"choice": [0.0, 0.0, 0.0, -10.0, 10.0]},
    "quad.start.x_m": [-2.0, 2.0],
    "quad.start.y_m": [-2.0, 2.0],
    "quad.start.z_m": [1.0, 2.5],
    "quad.start.yaw_deg": [-180.0, 180.0],
}
OVERRIDES = ("duration_s=10", "limits.max_distance_m=4", "limits.max_tilt_deg=60")
OFFSET = np.array([0.0, 0.0, 1.0])  # the scenario's quad.offset_m
ENV_ID = "quadtrack.envs.track:quadtrack/Track-v0"  # Gymnasium imports the module that registers the id


class FrameTracker:
    """The car's position and velocity in N worlds from their ``sensors`` observations' frames: an alpha-beta filter
    per world on the frame's position carried from its capture to now, the heading the latest frame's."""

    def __init__(self, n: int, dt: float, camera_period: float, alpha: float = 0.5, beta: float = 0.2) -> None:
        self.dt, self.period, self.alpha, self.beta = dt, camera_period, alpha, beta
        self.position = np.zeros((n, 3))
        self.velocity = np.zeros((n, 3))
        self.yaw = np.zeros(n)
        self.frames = np.zeros(n, dtype=np.int64)

    def reset(self, ids: np.ndarray) -> None:
        self.position[ids] = self.velocity[ids] = 0.0
        self.yaw[ids] = 0.0
        self.frames[ids] = 0

    def update(self, obs: np.ndarray, ids: np.ndarray) -> None:
        """One control step of the worlds ``ids``, whose observations are ``obs`` (rows of ``ids``)."""
        self.position[ids] += self.velocity[ids] * self.dt
        new = obs[:, 13] > 0.5
        if not new.any():
            return
        got = ids[new]
        z = obs[new, 15:18] + self.velocity[got] * obs[new, 19:20]  # the frame carried to now
        first = self.frames[got] == 0
        innovation = z - self.position[got]
        gain = np.where(first, 1.0, self.alpha)[:, None]
        self.position[got] += gain * innovation
        self.velocity[got] += np.where(first[:, None], 0.0, self.beta / self.period * innovation)
        self.yaw[got] = obs[new, 18]
        self.frames[got] += 1

    def observe(self, obs: np.ndarray, ids: np.ndarray) -> np.ndarray:
        """The policy's observations of the worlds ``ids`` (before a frame: hold where the quad is)."""
        seen = (self.frames[ids] > 0)[:, None]
        target = np.where(seen, self.position[ids] + OFFSET, obs[:, 0:3])
        target_v = np.where(seen, self.velocity[ids], 0.0)
        target_yaw = np.where(seen[:, 0], self.yaw[ids], obs[:, 8])
        return features(obs[:, 0:3], obs[:, 3:6], obs[:, 6:9], obs[:, 9:12], target, target_v, target_yaw)


def shaped_reward(error: np.ndarray, obs: np.ndarray, crashed: np.ndarray) -> np.ndarray:
    rates = obs[:, 9:12]
    reward = 1.0 - error / 4.0 + np.exp(-error / 0.05) - 0.02 * np.sum(rates * rates, axis=1)
    return np.where(crashed, -20.0, reward)


def make_vec_env(n: int, seed: int) -> Any:
    """The SB3 view of ``n`` worlds (built here, so that nothing of stable-baselines3 is imported to fly)."""
    from stable_baselines3.common.vec_env import VecEnv  # type: ignore[import-not-found,unused-ignore]  # the [train] extra

    class TrackSB3(VecEnv):
        """quadtrack's vector env (``SAME_STEP`` autoreset) as stable-baselines3's ``VecEnv``: the policy's
        observation and the shaped reward; ``terminal_observation`` and ``TimeLimit.truncated`` per world."""

        def __init__(self) -> None:
            self.env = gym.make_vec(
                ENV_ID,
                num_envs=n,
                vectorization_mode="vector_entry_point",
                scenario=str(SCENARIO),
                overrides=OVERRIDES,
                action="ctbr",
                max_rates_rps=MAX_RATES_RPS,
                randomize=RANDOMIZE,
                autoreset_mode=gym.vector.AutoresetMode.SAME_STEP,
            )
            rates = yaml.safe_load(SCENARIO.read_text())["rates_hz"]
            self.tracker = FrameTracker(n, 1.0 / rates["control"], 1.0 / rates["camera"])
            space = gym.spaces.Box(-np.inf, np.inf, (FEATURES,), np.float32)
            super().__init__(n, space, self.env.single_action_space)
            self._all = np.arange(n)
            self._seed = seed
            self._actions = np.zeros((n, 4))
            self.episodes: list[tuple[float, float, int, str]] = []  # return, mean error, steps, status
            self._return = np.zeros(n)
            self._error = np.zeros(n)
            self._steps = np.zeros(n, dtype=np.int64)

        def reset(self) -> np.ndarray:
            obs, _ = self.env.reset(seed=self._seed)
            self._seed += 1_000_003
            self.tracker.reset(self._all)
            self.tracker.update(obs, self._all)
            self._return[:] = self._error[:] = 0.0
            self._steps[:] = 0
            return self.tracker.observe(obs, self._all).astype(np.float32)

        def step_async(self, actions: np.ndarray) -> None:
            self._actions = np.clip(np.asarray(actions, dtype=float), -1.0, 1.0)

        def step_wait(self) -> Any:
            obs, _, terminated, truncated, info = self.env.step(self._actions)
            done = terminated | truncated
            last = obs.copy()
            error = np.asarray(info["tracking_error_m"], dtype=float).copy()
            if done.any():
                final = info["final_obs"]
                for i in np.flatnonzero(done):
                    last[i] = final[i]
                error[done] = np.asarray(info["final_info"]["tracking_error_m"], dtype=float)[done]
            self.tracker.update(last, self._all)
            features_last = self.tracker.observe(last, self._all)
            reward = shaped_reward(error, last, terminated)
            self._return += reward
            self._error += error
            self._steps += 1
            infos: list[dict[str, Any]] = [{} for _ in range(n)]
            if done.any():
                status = info["final_info"]["status"]
                ids = np.flatnonzero(done)
                for i in ids:
                    infos[i]["terminal_observation"] = features_last[i].astype(np.float32)
                    infos[i]["TimeLimit.truncated"] = bool(truncated[i] and not terminated[i])
                    self.episodes.append(
                        (
                            float(self._return[i]),
                            float(self._error[i] / self._steps[i]),
                            int(self._steps[i]),
                            str(status[i]),
                        )
                    )
                self._return[ids] = self._error[ids] = 0.0
                self._steps[ids] = 0
                self.tracker.reset(ids)
                self.tracker.update(obs[ids], ids)
            out = features_last
            if done.any():
                out[done] = self.tracker.observe(obs[done], np.flatnonzero(done))
            return out.astype(np.float32), reward.astype(np.float32), done, infos

        def close(self) -> None:
            self.env.close()

        def get_attr(self, attr_name: str, indices: Any = None) -> list[Any]:
            return [getattr(self, attr_name)] * len(self._indices(indices))

        def set_attr(self, attr_name: str, value: Any, indices: Any = None) -> None:
            setattr(self, attr_name, value)

        def env_method(self, method_name: str, *args: Any, indices: Any = None, **kwargs: Any) -> list[Any]:
            return [None] * len(self._indices(indices))

        def env_is_wrapped(self, wrapper_class: Any, indices: Any = None) -> list[bool]:
            return [False] * len(self._indices(indices))

        def _indices(self, indices: Any) -> list[int]:
            if indices is None:
                return list(range(n))
            return [indices] if isinstance(indices, int) else list(indices)

    return TrackSB3()


def export(model: Any) -> Policy:
    """The deterministic actor of an SB3 ``MlpPolicy`` or of sbx's (its mean action) as numpy layers."""
    if hasattr(model.policy, "actor_state"):  # sbx: flax Dense layers, kernels (in, out)
        params = model.policy.actor_state.params["params"]
        dense = sorted((k for k in params if k.startswith("Dense_")), key=lambda k: int(k.split("_")[1]))
        return Policy(
            tuple(np.asarray(params[k]["kernel"], dtype=float).T for k in dense),
            tuple(np.asarray(params[k]["bias"], dtype=float) for k in dense),
        )
    import torch  # type: ignore[import-not-found,unused-ignore]  # the [train] extra

    layers = [m for m in model.policy.mlp_extractor.policy_net if isinstance(m, torch.nn.Linear)]
    layers.append(model.policy.action_net)
    return Policy(
        tuple(layer.weight.detach().cpu().numpy().astype(float) for layer in layers),
        tuple(layer.bias.detach().cpu().numpy().astype(float) for layer in layers),
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--steps", type=float, default=6e6, help="environment steps to train for")
    parser.add_argument("--envs", type=int, default=64, help="worlds stepped together")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument(
        "--out", type=Path, default=None, help="a folder for the weights and the curve (default: the package's)"
    )
    parser.add_argument(
        "--library", choices=("sb3", "sbx"), default="sb3", help="stable-baselines3 (torch) or sbx (its JAX version)"
    )
    args = parser.parse_args()
    import torch  # type: ignore[import-not-found,unused-ignore]  # the [train] extra
    from stable_baselines3.common.callbacks import BaseCallback  # type: ignore[import-not-found,unused-ignore]  # the [train] extra
    from stable_baselines3.common.vec_env import VecNormalize  # type: ignore[import-not-found,unused-ignore]  # the [train] extra

    if args.library == "sbx":
        from sbx import PPO  # type: ignore[import-not-found,unused-ignore]  # the [train] extra
    else:
        from stable_baselines3 import PPO  # type: ignore[import-not-found,unused-ignore]  # the [train] extra
    torch.set_num_threads(1)  # MuJoCo's pool takes the other core
    venv = make_vec_env(args.envs, args.seed)
    env = VecNormalize(venv, norm_obs=False, norm_reward=True, gamma=0.99)
    out_weights = WEIGHTS if args.out is None else args.out / "weights.npz"
    out_curve = (HERE if args.out is None else args.out) / "learning_curve.csv"
    out_weights.parent.mkdir(parents=True, exist_ok=True)
    model = PPO(
        "MlpPolicy",
        env,
        n_steps=128,
        batch_size=2048,
        n_epochs=5,
        learning_rate=3e-4,
        gamma=0.99,
        gae_lambda=0.95,
        clip_range=0.2,
        ent_coef=0.0,
        max_grad_norm=0.5,
        policy_kwargs={"net_arch": {"pi": [64, 64], "vf": [64, 64]}, "log_std_init": -1.0},
        seed=args.seed,
        verbose=0,
        **({"device": "cpu"} if args.library == "sb3" else {}),
    )
    start = time.perf_counter()
    rows: list[list[Any]] = []

    class Log(BaseCallback):
        def _on_rollout_end(self) -> None:
            eps = venv.episodes[-200:]
            if not eps:
                return
            steps = self.num_timesteps
            full = [e for e in eps if e[3] == "ok"]
            row = [
                steps,
                round(time.perf_counter() - start, 1),
                float(np.mean([e[0] for e in eps])),
                float(np.mean([e[1] for e in eps])),
                len(full) / len(eps),
            ]
            rows.append(row)
            if len(rows) % 10 == 1:
                print(
                    f"{steps:>10} steps  {row[1]:>7.0f} s  return {row[2]:8.1f}  mean error {row[3]:.3f} m  "
                    f"episodes ended ok {row[4]:.0%}",
                    flush=True,
                )
                export(self.model).save(out_weights)

        def _on_step(self) -> bool:
            return True

    model.learn(total_timesteps=int(args.steps), callback=Log())
    export(model).save(out_weights)
    with out_curve.open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["env_steps", "wall_s", "mean_return", "mean_error_m", "ok_fraction"])
        w.writerows(rows)
    took = time.perf_counter() - start
    rate = int(args.steps) / took
    print(f"trained {int(args.steps)} steps in {took:.0f} s ({rate:.0f} steps/s): {out_weights}, {out_curve}")


if __name__ == "__main__":
    main()
