"""Jump-Start RL (Uchendu et al. 2023): a guide policy acts for the first ``h`` steps of each
episode, the learner after; the hand-over ``h`` moves back (a curriculum over stages) as the
learner's success over recent episodes passes a threshold. The final policy acts alone.
"""

from __future__ import annotations

import json
from collections import deque
from pathlib import Path
from typing import Any, Sequence

import gymnasium as gym
import numpy as np

from uact_gym import baselines


class JumpStart(gym.Wrapper):
    """The guide (default ``baselines.make(env)``, acting in the env's physical units) runs
    the first ``guide_steps`` steps of each episode inside ``reset``; the learner sees the
    episode from the hand-over on (its first observation is the state at step ``h``).

    Wrap the env *inside* any action rescaling, so the guide's actions reach it in physical
    units; a ``TimeLimit`` below this wrapper counts the guide's steps, so episodes keep
    their horizon. The guide's rewards are not the learner's and are not returned.
    ``info["guide_steps"]`` is the hand-over of the episode; ``info["guide_return"]`` the
    reward the guide collected. A guide's episode that ends before ``h`` is restarted with
    the next seed drawn from the env's generator (never silently handed over ended).

    Args:
        env: a uact_gym env (or one wrapped by ``TimeLimit``/``Monitor``).
        guide_steps: the hand-over step ``h`` ≥ 0 (0: the learner acts from the start).
        guide: a policy with ``reset()`` and SB3's ``predict(obs)``.
    """

    def __init__(self, env: gym.Env, guide_steps: int = 0, guide: Any = None):
        super().__init__(env)
        self.guide = guide if guide is not None else baselines.make(env)
        self.set_guide_steps(guide_steps)

    def set_guide_steps(self, steps: int) -> None:
        """Set the hand-over step for the next episodes (``ValueError`` if not an int ≥ 0)."""
        if isinstance(steps, bool) or not isinstance(steps, (int, np.integer)) or steps < 0:
            raise ValueError(f"guide_steps must be an integer >= 0, got {steps!r}")
        self.guide_steps = int(steps)

    def reset(self, *, seed=None, options=None):
        for attempt in range(10):
            obs, info = self.env.reset(seed=seed if attempt == 0 else None, options=options)
            self.guide.reset()
            guide_return, ended = 0.0, False
            for _ in range(self.guide_steps):
                action, _ = self.guide.predict(obs)
                obs, reward, terminated, truncated, info = self.env.step(action)
                guide_return += float(reward)
                if terminated or truncated:
                    ended = True
                    break
            if not ended:
                info = dict(info, guide_steps=self.guide_steps, guide_return=guide_return)
                return obs, info
        raise RuntimeError(f"the guide's episode ended before step {self.guide_steps} in 10 tries: "
                           "the hand-over is past the horizon or the guide fails")


def stages(horizon: int, n_stages: int = 5, first: float = 0.9) -> list[int]:
    """Hand-over steps from ``first`` × ``horizon`` down to 0 in ``n_stages`` equal stages
    (e.g. ``stages(1000, 5)`` → [900, 675, 450, 225, 0])."""
    if n_stages < 1 or not 0.0 <= first < 1.0 or horizon < 1:
        raise ValueError(f"need horizon >= 1, n_stages >= 1, 0 <= first < 1; got {horizon}, {n_stages}, {first}")
    if n_stages == 1:
        return [0]
    return [int(round(x)) for x in np.linspace(first * horizon, 0.0, n_stages)]


def _callback_base():
    from stable_baselines3.common.callbacks import BaseCallback

    return BaseCallback


class JumpStartCurriculum(_callback_base()):
    """Moves every training env's hand-over to the next stage when the learner's success
    (``info["is_success"]`` at episode ends) over the last ``window`` episodes of the current
    stage is at least ``threshold``. ``history`` records ``(timestep, hand-over)`` at each move; with ``state_path`` the stage and
    history are written there (JSON) at each move and read back by a resumed run.

    Args:
        schedule: hand-over steps, decreasing (e.g. :func:`stages`); the envs start at the first.
        threshold: success fraction in [0, 1] that moves the stage.
        window: episodes of the current stage the fraction is taken over.
    """

    def __init__(self, schedule: Sequence[int], threshold: float = 0.8, window: int = 20, state_path=None,
                 verbose: int = 0):
        super().__init__(verbose)
        schedule = [int(h) for h in schedule]
        if not schedule or any(b > a for a, b in zip(schedule, schedule[1:])) or min(schedule) < 0:
            raise ValueError(f"schedule must be non-empty, decreasing and >= 0, got {schedule}")
        if not 0.0 <= threshold <= 1.0 or window < 1:
            raise ValueError(f"need 0 <= threshold <= 1 and window >= 1, got {threshold}, {window}")
        self.schedule, self.threshold, self.window = schedule, float(threshold), int(window)
        self.stage = 0
        self.successes: deque = deque(maxlen=self.window)
        self.history: list[tuple[int, int]] = []
        self.state_path = Path(state_path) if state_path is not None else None
        if self.state_path is not None and self.state_path.exists():  # a resumed run goes on at its stage
            saved = json.loads(self.state_path.read_text())
            self.stage = min(int(saved["stage"]), len(self.schedule) - 1)
            self.history = [tuple(x) for x in saved["history"]]

    def _save(self) -> None:
        if self.state_path is not None:
            from uact_gym.agents import files

            files.write_json(self.state_path, {"stage": self.stage, "schedule": self.schedule, "history": self.history})

    @property
    def guide_steps(self) -> int:
        return self.schedule[self.stage]

    def set_stage(self, stage: int) -> None:
        """Go to ``stage`` (a resumed run restores its stage this way)."""
        self.stage = min(max(int(stage), 0), len(self.schedule) - 1)
        self.successes.clear()
        if getattr(self, "training_env", None) is not None:
            self.training_env.env_method("set_guide_steps", self.guide_steps)

    def _on_training_start(self) -> None:
        self.training_env.env_method("set_guide_steps", self.guide_steps)
        if not self.history:
            self.history.append((int(self.num_timesteps), self.guide_steps))
        self._save()

    def _on_step(self) -> bool:
        for done, info in zip(self.locals["dones"], self.locals["infos"]):
            if done:
                self.successes.append(bool(info.get("is_success", False)))
        if (self.stage < len(self.schedule) - 1 and len(self.successes) == self.window
                and np.mean(self.successes) >= self.threshold):
            self.set_stage(self.stage + 1)
            self.history.append((int(self.num_timesteps), self.guide_steps))
            self.logger.record("jsrl/guide_steps", self.guide_steps)
            self._save()
            if self.verbose:
                print(f"jsrl: step {self.num_timesteps}: hand-over moved back to {self.guide_steps}")
        return True
