"""Running a policy on an env and recording what happened, step by step.

A *policy* is anything with SB3's ``predict(obs, state=None, episode_start=None,
deterministic=True) -> (action, state)``: a reference controller from
``uact_gym.baselines.make`` or a loaded SB3 model alike.
"""

from __future__ import annotations

import dataclasses
import time as _time
from typing import Any, Callable

import numpy as np


@dataclasses.dataclass
class Episode:
    """One recorded episode. Arrays are float64; ``T`` is the number of steps taken.

    Attributes:
        times: ``(T+1,)`` simulated time of each recorded state, s.
        states: ``(T+1, n_state)`` exact generalized states (``info["state"]``), named by
            ``state_names``.
        observations: ``(T+1, n_obs)`` what the policy saw.
        actions: ``(T, n_act)`` actions after the env's clipping, physical units.
        rewards: ``(T,)``.
        metrics: metric name -> ``(T+1,)`` series (``info["metrics"]``).
        reward_terms: term name -> ``(T,)`` series (``info["reward_terms"]``).
        success: ``info["is_success"]`` at the last step.
        failure: ``info["failure"]`` if the episode terminated on a failure, else ``None``.
        seconds_per_action: mean wall-clock time of one ``predict`` call, s.
        frames: rendered RGB frames (only when rendering was requested).
        env_kwargs: the kwargs the env was made with (as given to ``gymnasium.make``: task
            settings, engine options, nominal physical parameters).
        params: the episode's physical parameters, field -> value (``Params.as_dict()``
            after any per-episode override, e.g. ``reset(options={"params": ...})``).

    What produced the episode is ``env_id``, ``env_kwargs`` and ``params``: figures rebuild
    their model from them (:meth:`model_params`, :meth:`setting`), never from defaults. A
    later record of the task (and of the observation layout) joins them the same way:
    :meth:`setting` is where a figure reads a task setting.
    """

    env_id: str
    policy_name: str
    seed: int
    state_names: tuple[str, ...]
    action_names: tuple[str, ...]
    times: np.ndarray
    states: np.ndarray
    observations: np.ndarray
    actions: np.ndarray
    rewards: np.ndarray
    metrics: dict[str, np.ndarray]
    reward_terms: dict[str, np.ndarray]
    success: bool
    failure: str | None
    terminated: bool
    seconds_per_action: float
    frames: list[np.ndarray] = dataclasses.field(default_factory=list)
    env_kwargs: dict[str, Any] = dataclasses.field(default_factory=dict)
    params: dict[str, Any] = dataclasses.field(default_factory=dict)

    @property
    def episode_return(self) -> float:
        return float(np.sum(self.rewards))

    @property
    def peak_effort(self) -> np.ndarray:
        """Largest |action| per action component over the episode, ``(n_act,)``."""
        return np.max(np.abs(self.actions), axis=0) if len(self.actions) else np.zeros(len(self.action_names))

    def state(self, name: str) -> np.ndarray:
        """The ``(T+1,)`` series of one named state component."""
        return self.states[:, self.state_names.index(name)]

    def model_params(self, params_cls: type) -> Any:
        """The episode's physical parameters as a ``params_cls`` (a model's ``Params``).

        ``ValueError`` if the episode records none (an episode built by hand without them):
        a figure drawn with default parameters would silently misdraw another plant."""
        if not self.params:
            raise ValueError(f"the episode of {self.env_id} records no params: cannot rebuild its {params_cls.__name__}")
        return params_cls().replace(**self.params)

    def setting(self, name: str) -> Any:
        """The task setting (constructor kwarg) ``name`` the episode ran with: its env
        kwarg, else the default of the env class's constructor (found by ``env_id`` in the
        system table); ``ValueError`` if the constructor has no such argument."""
        if name in self.env_kwargs:
            return self.env_kwargs[name]
        from uact_gym import systems

        try:
            return systems.get(self.env_id).env_class().kwarg_default(name)
        except ValueError:
            raise ValueError(f"{self.env_id} has no task setting {name!r} with a default") from None


def _series(records: list[dict[str, float]], length: int) -> dict[str, np.ndarray]:
    names: list[str] = []
    for record in records:
        names.extend(n for n in record if n not in names)
    return {n: np.array([r.get(n, np.nan) for r in records], dtype=np.float64) for n in names}


def run_episode(
    env: Any,
    policy: Any,
    *,
    seed: int,
    policy_name: str = "policy",
    env_id: str | None = None,
    reset_options: dict | None = None,
    render: bool = False,
    render_every: int = 1,
    on_step: Callable[[int], None] | None = None,
) -> Episode:
    """Run ``policy`` on ``env`` from ``env.reset(seed=seed)`` until the episode ends."""
    obs, info = env.reset(seed=seed, options=reset_options)
    if hasattr(policy, "reset"):
        policy.reset()
    base = env.unwrapped
    params = base.params.as_dict() if hasattr(getattr(base, "params", None), "as_dict") else {}
    times, states, observations = [info["time"]], [info["state"]], [obs]
    metrics, actions, rewards, terms = [info.get("metrics", {})], [], [], []
    frames = [env.render()] if render else []
    predict_seconds = 0.0
    episode_start = np.ones((1,), dtype=bool)
    terminated = truncated = False
    step = 0
    while not (terminated or truncated):
        tic = _time.perf_counter()
        action, _ = policy.predict(obs, episode_start=episode_start, deterministic=True)
        predict_seconds += _time.perf_counter() - tic
        episode_start = np.zeros((1,), dtype=bool)
        obs, reward, terminated, truncated, info = env.step(action)
        step += 1
        clipped = np.clip(np.asarray(action, dtype=np.float64).reshape(env.action_space.shape),
                          env.action_space.low, env.action_space.high)
        actions.append(clipped)
        rewards.append(reward)
        terms.append(info.get("reward_terms", {}))
        if "state" in info:
            times.append(info["time"])
            states.append(info["state"])
            observations.append(obs)
            metrics.append(info.get("metrics", {}))
        if render and step % render_every == 0:
            frames.append(env.render())
        if on_step is not None:
            on_step(step)
    return Episode(
        env_id=env_id or (env.spec.id if env.spec is not None else type(base).__name__),
        policy_name=policy_name,
        seed=seed,
        state_names=tuple(base.state_names),
        action_names=tuple(base.action_names),
        times=np.asarray(times, dtype=np.float64),
        states=np.asarray(states, dtype=np.float64),
        observations=np.asarray(observations, dtype=np.float64),
        actions=np.asarray(actions, dtype=np.float64).reshape(-1, len(base.action_names)),
        rewards=np.asarray(rewards, dtype=np.float64),
        metrics=_series(metrics, len(times)),
        reward_terms=_series(terms, len(rewards)),
        success=bool(info.get("is_success", False)),
        failure=info.get("failure"),
        terminated=bool(terminated),
        seconds_per_action=predict_seconds / max(step, 1),
        frames=frames,
        env_kwargs=_env_kwargs(base),
        params=params,
    )


def _env_kwargs(base: Any) -> dict[str, Any]:
    """The kwargs ``base`` was made with: ``gymnasium.make``'s (its spec), else its
    constructor's (recorded for pickling by ``UActEnv``)."""
    if base.spec is not None:
        return dict(base.spec.kwargs)
    return dict(getattr(base, "_ezpickle_kwargs", {}))
