"""Speed of every registered env, measured in one run so the ratios are comparable.

    python benchmarks/bench_envs.py [--steps 2000] [--profile] [--scaling] [--trainer] [--json out.json]

For each env: env steps/s (``env.step`` under the reference controller's actions), the raw
engine time of the same simulated work (``substeps`` × ``space.step`` for pymunk,
``frame_skip`` × ``mj_step`` for MuJoCo), their ratio (the env's overhead), and the reference
controller's µs per ``predict`` call. Gymnasium's InvertedDoublePendulum-v5 and
InvertedPendulum-v5 are measured the same way in the same run (their own env/raw ratio, with
zero actions), so "at Gymnasium's overhead" is a comparison on the page, not a memory.

``--profile`` adds where each env's microseconds per step go: the raw engine, the actuation
and per-substep Python work (``_advance`` minus the raw engine), the action check, reading
the state, observation, reward, failure check, ``info`` (metrics and success), and the rest
of ``step`` (Gymnasium's wrappers included). Each hook is timed by wrapping it on the
instance, so the profile follows ``step`` as it is written; the ≈ 0.1 µs of each timer is
counted in its hook.

``--scaling`` adds how CartPendulumSync grows with the number of systems N = 1..12: µs per
step and the reference controller's build time (each N built in a fresh process, so no
design is cached from a previous N).

``--trainer`` adds what a trainer sees: steps/s of ``gymnasium.make_vec`` (sync) and SB3's
``SubprocVecEnv`` with 2 workers under random actions, and PPO's training steps/s (one torch
thread, 2048 steps) on one pymunk and one MuJoCo env, with the share of PPO's time that
stepping the env takes (PPO's steps/s over the env's own, both from this run): under 50 %
the learner is the bottleneck.

Speed is reported, never asserted: the machine is shared, only ratios within one run mean
something.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
import warnings
from typing import Any, Callable

import gymnasium as gym
import mujoco
import numpy as np

import uact_gym
from uact_gym import baselines

# RescaleAction(-1.0, 1.0) builds float64 bounds that gymnasium casts to float32, noisily
warnings.filterwarnings("ignore", message=".*precision lowered by casting to float32.*")

GYMNASIUM_REFERENCES = ("InvertedDoublePendulum-v5", "InvertedPendulum-v5")
#: hooks of ``UActEnv.step`` timed by ``--profile``, in the order ``step`` calls them
PROFILED_HOOKS = ("_check_action", "_advance", "get_state", "_observation", "_reward", "_failure", "_info")
TRAINER_ENVS = ("UAct/Unicycle-v0", "UAct/HeavyTop-v0")


def controller_actions(env_id: str, steps: int) -> tuple[list[np.ndarray], float]:
    """The reference controller's actions over ``steps`` steps (resetting at episode ends)
    and its µs per ``predict`` call."""
    env = gym.make(env_id)
    controller = baselines.make(env)
    obs, _ = env.reset(seed=0)
    actions, seconds = [], 0.0
    start = True
    for _ in range(steps):
        tic = time.perf_counter()
        action, _ = controller.predict(obs, episode_start=start)
        seconds += time.perf_counter() - tic
        actions.append(action)
        obs, _, terminated, truncated, _ = env.step(action)
        start = terminated or truncated
        if start:
            obs, _ = env.reset()
    env.close()
    return actions, 1e6 * seconds / steps


def time_steps(env: gym.Env, actions: list[np.ndarray]) -> float:
    """Seconds of ``env.step`` over ``actions`` from ``reset(seed=0)`` (resets not counted)."""
    env.reset(seed=0)
    seconds = 0.0
    for action in actions:
        tic = time.perf_counter()
        _, _, terminated, truncated, _ = env.step(action)
        seconds += time.perf_counter() - tic
        if terminated or truncated:
            env.reset()
    return seconds


def time_raw_engine(base: Any, steps: int) -> float:
    """Seconds for ``steps`` control periods of bare engine stepping, from a fresh reset."""
    base.reset(seed=0)
    if hasattr(base, "space"):
        space, dt, substeps = base.space, base.physics_dt, base.substeps
        tic = time.perf_counter()
        for _ in range(steps * substeps):
            space.step(dt)
        return time.perf_counter() - tic
    model, data, frame_skip = base.model, base.data, base.frame_skip
    tic = time.perf_counter()
    for _ in range(steps):
        mujoco.mj_step(model, data, nstep=frame_skip)
    return time.perf_counter() - tic


def time_env(env_id: str, steps: int, profile: bool) -> dict[str, Any]:
    actions, controller_us = controller_actions(env_id, steps)
    env = gym.make(env_id)
    env_seconds = time_steps(env, actions)
    raw_seconds = time_raw_engine(env.unwrapped, steps)
    result = {
        "env_steps_per_s": steps / env_seconds,
        "raw_steps_per_s": steps / raw_seconds,
        "overhead_ratio": env_seconds / raw_seconds,
        "controller_us_per_call": controller_us,
    }
    if profile:
        result["profile_us_per_step"] = profile_step(env, actions, raw_seconds)
    env.close()
    return result


def profile_step(env: gym.Env, actions: list[np.ndarray], raw_seconds: float) -> dict[str, float]:
    """µs per step in each hook of ``step`` (see the module docstring)."""
    base = env.unwrapped
    spent = dict.fromkeys(PROFILED_HOOKS, 0.0)

    def timed(name: str, method: Callable) -> Callable:
        def wrapper(*args, **kwargs):
            tic = time.perf_counter()
            out = method(*args, **kwargs)
            spent[name] += time.perf_counter() - tic
            return out
        return wrapper

    for name in PROFILED_HOOKS:
        setattr(base, name, timed(name, getattr(base, name)))
    try:
        total = time_steps(env, actions)
    finally:
        for name in PROFILED_HOOKS:
            delattr(base, name)
    n = len(actions)
    us = {name: 1e6 * seconds / n for name, seconds in spent.items()}
    # _info is called at reset too, but resets are outside the timed steps; so is _observation
    profile = {
        "engine": 1e6 * raw_seconds / n,
        "actuation + per-substep work": us["_advance"] - 1e6 * raw_seconds / n,
        "action check": us["_check_action"],
        "state read": us["get_state"],
        "observation": us["_observation"],
        "reward": us["_reward"],
        "failure check": us["_failure"],
        "info (metrics, success)": us["_info"],
    }
    profile["rest of step (incl. wrappers)"] = 1e6 * total / n - sum(us.values())
    return profile


def time_gymnasium_reference(env_id: str, steps: int) -> dict[str, float]:
    """A Gymnasium MuJoCo env's steps/s and env/raw ratio, with zero actions (they stay up for
    a while; resets are not counted)."""
    env = gym.make(env_id)
    actions = [np.zeros(env.action_space.shape, dtype=np.float32)] * steps
    env_seconds = time_steps(env, actions)
    base = env.unwrapped
    base.reset(seed=0)
    tic = time.perf_counter()
    for _ in range(steps):
        mujoco.mj_step(base.model, base.data, nstep=base.frame_skip)
    raw_seconds = time.perf_counter() - tic
    env.close()
    return {"env_steps_per_s": steps / env_seconds, "raw_steps_per_s": steps / raw_seconds,
            "overhead_ratio": env_seconds / raw_seconds}


def time_trainer_view(env_id: str, steps: int) -> dict[str, float]:
    """Steps/s of a 2-env sync vector env, a 2-worker SubprocVecEnv and PPO training."""
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import SubprocVecEnv

    torch.set_num_threads(1)
    out: dict[str, float] = {}
    vec = gym.make_vec(env_id, num_envs=2, vectorization_mode="sync")
    vec.reset(seed=0)
    vec.action_space.seed(0)
    batch = [vec.action_space.sample() for _ in range(steps // 2)]
    tic = time.perf_counter()
    for action in batch:
        vec.step(action)
    out["make_vec sync x2 steps/s"] = 2 * len(batch) / (time.perf_counter() - tic)
    vec.close()
    # "module:id" makes each worker import uact_gym (registering the ids) whatever its start method
    sub = make_vec_env(f"uact_gym:{env_id}", n_envs=2, seed=0, vec_env_cls=SubprocVecEnv)
    sub.reset()
    tic = time.perf_counter()
    for action in batch:
        sub.step(action)
    out["SubprocVecEnv x2 steps/s"] = 2 * len(batch) / (time.perf_counter() - tic)
    sub.close()
    train_env = make_vec_env(env_id, n_envs=1, seed=0,
                             wrapper_class=lambda e: gym.wrappers.RescaleAction(e, -1.0, 1.0))
    model = PPO("MlpPolicy", train_env, n_steps=1024, batch_size=64, n_epochs=10, seed=0, device="cpu", verbose=0)
    tic = time.perf_counter()
    model.learn(2048)
    out["PPO training steps/s"] = 2048 / (time.perf_counter() - tic)
    train_env.close()
    return out


_BUILD_TIMER = """
import time, gymnasium as gym, uact_gym
from uact_gym import baselines
env = gym.make("UAct/CartPendulumSync-v0", n_carts={n})
env.reset(seed=0)
tic = time.perf_counter()
baselines.make(env)
print(time.perf_counter() - tic)
"""


def time_cart_pendulum_scaling(n_values: range, steps: int) -> dict[int, dict[str, float]]:
    """Per N: µs per env step (zero forces from the orbit's start) and cold controller build, s."""
    out = {}
    for n in n_values:
        build = float(subprocess.run([sys.executable, "-c", _BUILD_TIMER.format(n=n)], check=True,
                                     capture_output=True, text=True).stdout.split()[-1])
        env = gym.make("UAct/CartPendulumSync-v0", n_carts=n)
        zero = np.zeros(env.action_space.shape, dtype=np.float32)
        seconds = time_steps(env, [zero] * steps)
        out[n] = {"env_us_per_step": 1e6 * seconds / steps, "controller_build_s": build}
        env.close()
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--steps", type=int, default=2000)
    parser.add_argument("--profile", action="store_true", help="µs per step in each part of step")
    parser.add_argument("--scaling", action="store_true", help="CartPendulumSync step and controller build, N = 1..12")
    parser.add_argument("--trainer", action="store_true", help="vector-env and PPO throughput")
    parser.add_argument("--json", default=None, help="also write the figures to this file")
    args = parser.parse_args()
    from rich.console import Console
    from rich.table import Table

    console = Console(width=160)  # full env ids even in a narrow terminal
    results = {env_id: time_env(env_id, args.steps, args.profile) for env_id in sorted(uact_gym.ENV_IDS)}
    references = {env_id: time_gymnasium_reference(env_id, args.steps) for env_id in GYMNASIUM_REFERENCES}
    table = Table(title=f"uact_gym speed ({args.steps} steps each, one run)")
    for column in ("env", "env steps/s", "raw engine steps/s", "env/raw time", "controller µs/call"):
        table.add_column(column, justify="right" if column != "env" else "left")
    for env_id, r in results.items():
        table.add_row(env_id, f"{r['env_steps_per_s']:.0f}", f"{r['raw_steps_per_s']:.0f}",
                      f"{r['overhead_ratio']:.2f}", f"{r['controller_us_per_call']:.1f}")
    for env_id, r in references.items():
        table.add_row(f"{env_id} (gymnasium, zero actions)", f"{r['env_steps_per_s']:.0f}",
                      f"{r['raw_steps_per_s']:.0f}", f"{r['overhead_ratio']:.2f}", "")
    console.print(table)
    if args.profile:
        parts = list(next(iter(results.values()))["profile_us_per_step"])
        profile = Table(title="µs per step, by part of step")
        profile.add_column("env")
        for part in parts:
            profile.add_column(part, justify="right")
        for env_id, r in results.items():
            profile.add_row(env_id, *(f"{r['profile_us_per_step'][p]:.1f}" for p in parts))
        console.print(profile)
    scaling = {}
    if args.scaling:
        scaling = time_cart_pendulum_scaling(range(1, 13), min(args.steps, 500))
        view = Table(title="UAct/CartPendulumSync-v0 against the number of systems N")
        for column in ("N", "env µs/step (zero forces)", "controller build, s (fresh process)"):
            view.add_column(column, justify="right")
        for n, r in scaling.items():
            view.add_row(str(n), f"{r['env_us_per_step']:.0f}", f"{r['controller_build_s']:.2f}")
        console.print(view)
    trainer = {}
    if args.trainer:
        trainer = {env_id: time_trainer_view(env_id, args.steps) for env_id in TRAINER_ENVS}
        for env_id, r in trainer.items():  # seconds stepping the env per second of PPO training
            r["env share of PPO time %"] = 100.0 * r["PPO training steps/s"] / results[env_id]["env_steps_per_s"]
        view = Table(title="what a trainer sees (steps/s)")
        view.add_column("env")
        columns = list(next(iter(trainer.values())))
        for column in columns:
            view.add_column(column, justify="right")
        for env_id, r in trainer.items():
            view.add_row(env_id, *(f"{r[c]:.0f}" for c in columns))
        console.print(view)
    if args.json:
        with open(args.json, "w") as handle:
            json.dump({"envs": results, "gymnasium": references, "cart_pendulum_scaling": scaling, "trainer": trainer}, handle, indent=1)


if __name__ == "__main__":
    main()
