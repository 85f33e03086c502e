"""What ``train.py --guide <method>`` changes in a run: the training and evaluation envs'
wrappers, extra callbacks, and a supervised pass before RL. Settings come from
``settings.yml`` (``default`` merged with the env's entry, then the command line's overrides).
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

import gymnasium as gym
import yaml

SETTINGS = Path(__file__).resolve().parent / "settings.yml"


def settings(method: str, env_id: str, overrides: dict[str, Any] | None = None,
             path: Path = SETTINGS) -> dict[str, Any]:
    """The method's settings for ``env_id``; ``ValueError`` for an unknown method or key."""
    table = yaml.safe_load(Path(path).read_text())
    if method not in table["default"]:
        raise ValueError(f"unknown guide {method!r}; guides: {sorted(table['default'])}")
    merged = {**table["default"][method], **(table.get(env_id, {}) or {}).get(method, {})}
    unknown = set(overrides or {}) - set(merged)
    if unknown:
        raise ValueError(f"--guide-kwarg {sorted(unknown)} is not a setting of {method}; settings: {sorted(merged)}")
    for key, value in (overrides or {}).items():
        if isinstance(merged[key], bool) and not isinstance(value, bool):  # "true" would be truthy, "false" too
            raise ValueError(f"--guide-kwarg {key}={value!r}: {method}'s {key} is True or False")
    return {**merged, **(overrides or {})}


@dataclass
class Plan:
    """A run's guide: ``method`` (``None``: plain RL) and its ``kwargs``."""

    method: str | None
    env_id: str
    kwargs: dict[str, Any] = field(default_factory=dict)
    seed: int = 0

    def _inner(self) -> Callable[[gym.Env], gym.Env] | None:
        if self.method == "residual":
            from uact_gym.evaluation.policies import residual_control_kwargs
            from uact_gym.wrappers.analytic import ResidualControl

            residual = residual_control_kwargs(self.kwargs)  # start_at_zero is for before_rl
            return lambda env: ResidualControl(env, **residual)
        return None

    def train_wrap(self, wrap: Callable[[gym.Env], gym.Env]) -> Callable[[gym.Env], gym.Env]:
        """The training env's wrapper: the guide's (innermost, in physical units), then ``wrap``."""
        if self.method == "jsrl":
            from guided.jsrl import JumpStart

            first = self.schedule()[0]
            return lambda env: wrap(JumpStart(env, guide_steps=first))
        inner = self._inner()
        return wrap if inner is None else (lambda env: wrap(inner(env)))

    def eval_wrap(self, wrap: Callable[[gym.Env], gym.Env]) -> Callable[[gym.Env], gym.Env]:
        """The evaluation env's wrapper: the learner alone, except inside ``ResidualControl``."""
        inner = self._inner()
        return wrap if inner is None else (lambda env: wrap(inner(env)))

    def schedule(self) -> list[int]:
        from guided.jsrl import stages

        horizon = gym.spec(self.env_id).max_episode_steps
        return stages(horizon, int(self.kwargs["n_stages"]), float(self.kwargs["first"]))

    def callbacks(self, env: Any, out: Path) -> list[Any]:
        if self.method in ("bc", "dagger"):
            from guided import finetune

            callbacks = []
            if int(self.kwargs.get("critic_warmup", 0)) > 0:
                callbacks.append(finetune.hold_actor_callback(int(self.kwargs["critic_warmup"])))
            if float(self.kwargs.get("bc_weight", 0)) > 0:
                callbacks.append(finetune.regularize_actor_callback(out / "imitation" / "data.npz",
                                                                    float(self.kwargs["bc_weight"]), seed=self.seed))
            return callbacks
        if self.method != "jsrl":
            return []
        from guided.jsrl import JumpStartCurriculum

        return [JumpStartCurriculum(self.schedule(), float(self.kwargs["threshold"]), int(self.kwargs["window"]),
                                    state_path=out / "jsrl.json")]

    def before_rl(self, model: Any, out: Path, resumed: bool, make_env: Callable[[], gym.Env]) -> dict | None:
        """BC/DAgger on ``model.policy`` (resumable, in ``out/imitation``), or the residual's
        mean action zeroed (``start_at_zero``), unless the RL phase already started
        (``resumed``: the checkpoint holds the weights trained since)."""
        if resumed:
            return None
        if self.method == "residual" and self.kwargs.get("start_at_zero"):
            from guided.residual import start_at_zero

            start_at_zero(model)
            return None
        if self.method not in ("bc", "dagger"):
            return None
        from guided.imitation import ImitationConfig, imitate

        config = ImitationConfig(**self.kwargs)
        return imitate(model, make_env, config, out / "imitation", self.seed)

    def record(self, out: Path) -> dict | None:
        """What the guide left in the run folder (JSRL's stages, the imitation rounds)."""
        for path in (out / "jsrl.json", out / "imitation" / "imitation.json"):
            if path.exists():
                return json.loads(path.read_text())
        return None


def plan(method: str | None, env_id: str, overrides: dict[str, Any] | None = None, seed: int = 0) -> Plan:
    if method is None:
        return Plan(None, env_id, {}, seed)
    return Plan(method, env_id, settings(method, env_id, overrides), seed)
