"""Running a policy on an env and recording what happened, step by step.

A *policy* is anything with SB3's ``predict(obs, state=None, episode_start=None,
deterministic=True) -> (action, state)``: a reference controller from
``uact_gym.baselines.make`` or a loaded SB3 model alike.
"""

from __future__ import annotations

import dataclasses
import json
import time as _time
from pathlib import Path
from typing import Any, Callable, Mapping

import numpy as np

from uact_gym.models.interface import ObservationLayout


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
        task: the episode's task settings, field -> value (``Task.as_dict()`` after any
            per-episode override, ``reset(options={"task": ...})``); empty for an env
            without a ``Task``.
        layout_data: the observation's layout (``ObservationLayout.as_dict()``), ``None``
            for an env that declares none; read it as :attr:`layout`.

    What produced the episode is ``env_id``, ``env_kwargs``, ``params`` and ``task``:
    figures rebuild their model from them (:meth:`model_params`, :meth:`task_settings`,
    :meth:`setting`) and read observations by block name through :attr:`layout`, never
    from defaults or fixed indices. :meth:`as_dict` / :meth:`from_dict` (and
    :func:`save_episode` / :func:`load_episode`) carry an episode through JSON.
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
    task: dict[str, Any] = dataclasses.field(default_factory=dict)
    layout_data: dict[str, Any] | None = None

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

    @property
    def layout(self) -> ObservationLayout:
        """The layout of :attr:`observations` (block name -> columns); ``ValueError`` if
        the episode records none (an env without a declared layout, or one built by hand)."""
        if self.layout_data is None:
            raise ValueError(f"the episode of {self.env_id} records no observation layout: "
                             "cannot read its observations by block name")
        return ObservationLayout.from_dict(self.layout_data)

    def observed(self, name: str) -> np.ndarray:
        """The ``(T+1, size)`` observations of block ``name`` (through :attr:`layout`)."""
        return self.layout.get(self.observations, name)

    def task_settings(self, task_cls: type) -> Any:
        """The episode's task settings as a ``task_cls`` (a system's ``Task``); ``ValueError``
        if the episode records none, as :meth:`model_params`."""
        if not self.task:
            raise ValueError(f"the episode of {self.env_id} records no task: cannot rebuild its {task_cls.__name__}")
        return task_cls().replace(**self.task)

    def setting(self, name: str) -> Any:
        """The task setting (constructor kwarg) ``name`` the episode ran with: the recorded
        task's field (``"task"`` is its ``name``), else its env kwarg, else the default of
        the env class's constructor (found by ``env_id`` in the system table); ``ValueError``
        if the constructor has no such argument."""
        field = "name" if name == "task" else name
        if field in self.task:
            return self.task[field]
        if name in self.env_kwargs:
            return self.env_kwargs[name]
        from uact_gym import systems

        try:
            return systems.get(self.env_id).env_class().kwarg_default(name)
        except ValueError:
            raise ValueError(f"{self.env_id} has no task setting {name!r} with a default") from None

    def record(self) -> dict[str, Any]:
        """What produced the episode, JSON-ready: ``env_id``, ``env_kwargs`` (as given to
        ``gymnasium.make``), ``params``, ``task`` and ``layout`` (see the attributes)."""
        return {"env_id": self.env_id, "env_kwargs": _plain(self.env_kwargs), "params": _plain(self.params),
                "task": _plain(self.task), "layout": _plain(self.layout_data)}

    def as_dict(self) -> dict[str, Any]:
        """The whole episode, JSON-ready (arrays as nested lists, NaN kept as ``NaN``;
        frames left out): :meth:`record` plus the recorded series. :meth:`from_dict`
        inverts it."""
        series = {name: _plain(getattr(self, name)) for name in _ARRAYS}
        return {**self.record(), "policy_name": self.policy_name, "seed": self.seed,
                "state_names": list(self.state_names), "action_names": list(self.action_names), **series,
                "metrics": _plain(self.metrics), "reward_terms": _plain(self.reward_terms),
                "success": self.success, "failure": self.failure, "terminated": self.terminated,
                "seconds_per_action": self.seconds_per_action}

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> "Episode":
        """The episode :meth:`as_dict` wrote (``ValueError`` naming a missing key)."""
        missing = [k for k in ("env_id", "policy_name", "seed", "state_names", "action_names", *_ARRAYS,
                               "metrics", "reward_terms", "success", "failure", "terminated",
                               "seconds_per_action") if k not in data]
        if missing:
            raise ValueError(f"not an episode record: missing {missing}")
        n_act = len(data["action_names"])
        arrays = {name: np.asarray(data[name], dtype=np.float64) for name in _ARRAYS}
        arrays["states"] = arrays["states"].reshape(len(arrays["times"]), -1)
        arrays["observations"] = arrays["observations"].reshape(len(arrays["times"]), -1)
        arrays["actions"] = arrays["actions"].reshape(-1, n_act)
        return cls(
            env_id=data["env_id"], policy_name=data["policy_name"], seed=int(data["seed"]),
            state_names=tuple(data["state_names"]), action_names=tuple(data["action_names"]), **arrays,
            metrics={k: np.asarray(v, dtype=np.float64) for k, v in data["metrics"].items()},
            reward_terms={k: np.asarray(v, dtype=np.float64) for k, v in data["reward_terms"].items()},
            success=bool(data["success"]), failure=data["failure"], terminated=bool(data["terminated"]),
            seconds_per_action=float(data["seconds_per_action"]),
            env_kwargs=dict(data.get("env_kwargs") or {}), params=_settings(data.get("params")),
            task=_settings(data.get("task")), layout_data=data.get("layout"),
        )


#: the array attributes of an :class:`Episode`, in the order of its fields
_ARRAYS = ("times", "states", "observations", "actions", "rewards")


def _plain(value: Any) -> Any:
    """``value`` with numpy scalars and arrays, tuples and mappings made JSON types."""
    if isinstance(value, Mapping):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple, np.ndarray)):
        return [_plain(v) for v in value]
    return value.item() if isinstance(value, np.generic) else value


def _settings(values: Mapping[str, Any] | None) -> dict[str, Any]:
    """Settings read back from JSON: vectors (lists, nested too) as the tuples ``as_dict`` gave."""
    def tuples(value: Any) -> Any:
        return tuple(tuples(v) for v in value) if isinstance(value, list) else value

    return {k: tuples(v) for k, v in (values or {}).items()}


def save_episode(episode: Episode, path: str | Path) -> Path:
    """Write ``episode`` to ``path`` as JSON (:meth:`Episode.as_dict`); returns the path."""
    path = Path(path)
    path.write_text(json.dumps(episode.as_dict()))
    return path


def load_episode(path: str | Path) -> Episode:
    """The episode :func:`save_episode` wrote to ``path``."""
    return Episode.from_dict(json.loads(Path(path).read_text()))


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
    task, layout = _task_and_layout(base)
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
        task=task,
        layout_data=layout,
    )


def _task_and_layout(base: Any) -> tuple[dict[str, Any], dict[str, Any] | None]:
    """The env's task settings (``{}`` for an env without a ``Task``) and its observation
    layout's ``as_dict()`` (``None`` for an env without one), after its reset."""
    if getattr(base, "task_cls", None) is None:
        return {}, None
    return base.task.as_dict(), base.observation_layout.as_dict()


def _env_kwargs(base: Any) -> dict[str, Any]:
    """The kwargs ``base`` was made with: ``gymnasium.make``'s (its spec), else its
    constructor's (recorded for pickling by ``UActEnv``)."""
    if base.spec is not None:
        return dict(base.spec.kwargs)
    return dict(getattr(base, "_ezpickle_kwargs", {}))
