"""Speed of every registered env, measured in one run so the ratios are comparable.

    python benchmarks/bench_envs.py [--steps 2000] [--json out.json]

For each env: env steps/s (``env.step`` under the reference controller's actions), the raw
engine time of the same simulated work (``substeps`` × ``space.step`` for pymunk,
``frame_skip`` × ``mj_step`` for MuJoCo), their ratio (the env's overhead; target ≤ 1.3),
and the reference controller's µs per ``predict`` call (target ≤ 50 µs). Gymnasium's
InvertedDoublePendulum-v5 is timed alongside as a reference point.
"""

from __future__ import annotations

import argparse
import json
import time

import gymnasium as gym
import mujoco
import numpy as np

import uact_gym
from uact_gym import baselines


def time_env_and_controller(env_id: str, steps: int) -> dict[str, float]:
    env = gym.make(env_id)
    base = env.unwrapped
    controller = baselines.make(env)
    obs, _ = env.reset(seed=0)
    controller.reset()
    env_seconds = controller_seconds = 0.0
    for _ in range(steps):
        tic = time.perf_counter()
        action, _ = controller.predict(obs)
        toc = time.perf_counter()
        obs, _, terminated, truncated, _ = env.step(action)
        env_seconds += time.perf_counter() - toc
        controller_seconds += toc - tic
        if terminated or truncated:
            obs, _ = env.reset()
            controller.reset()
    raw_seconds = time_raw_engine(base, steps)
    return {
        "env_steps_per_s": steps / env_seconds,
        "raw_steps_per_s": steps / raw_seconds,
        "overhead_ratio": env_seconds / raw_seconds,
        "controller_us_per_call": 1e6 * controller_seconds / steps,
    }


def time_raw_engine(base, steps: int) -> float:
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


def time_gymnasium_reference(steps: int) -> float:
    env = gym.make("InvertedDoublePendulum-v5")
    env.reset(seed=0)
    action = np.zeros(env.action_space.shape)
    tic = time.perf_counter()
    for _ in range(steps):
        _, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            env.reset()
    return steps / (time.perf_counter() - tic)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--steps", type=int, default=2000)
    parser.add_argument("--json", default=None, help="also write the figures to this file")
    args = parser.parse_args()
    from rich.console import Console
    from rich.table import Table

    results = {env_id: time_env_and_controller(env_id, args.steps) for env_id in sorted(uact_gym.ENV_IDS)}
    reference = time_gymnasium_reference(args.steps)
    table = Table(title=f"uact_gym speed ({args.steps} steps each, one run)")
    for column in ("env", "env steps/s", "raw engine steps/s", "env/raw time", "controller µs/call"):
        table.add_column(column, justify="right" if column != "env" else "left")
    for env_id, r in results.items():
        table.add_row(env_id, f"{r['env_steps_per_s']:.0f}", f"{r['raw_steps_per_s']:.0f}",
                      f"{r['overhead_ratio']:.2f}", f"{r['controller_us_per_call']:.1f}")
    table.add_row("InvertedDoublePendulum-v5 (gymnasium)", f"{reference:.0f}", "", "", "")
    Console(width=120).print(table)  # full env ids even in a narrow terminal
    if args.json:
        with open(args.json, "w") as handle:
            json.dump({"envs": results, "InvertedDoublePendulum-v5_steps_per_s": reference}, handle, indent=1)


if __name__ == "__main__":
    main()
