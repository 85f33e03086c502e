"""Engine-independent plumbing shared by every uact_gym environment.

A system module subclasses an engine base (:class:`~uact_gym.envs.pymunk_base.PymunkEnv`
or :class:`~uact_gym.envs.mujoco_base.MujocoSimEnv`) and implements only what is
specific to it:

=========================  ==============================================================
``params_cls``             the model's frozen ``Params`` dataclass
``state_names``            names of the generalized state vector (``info["state"]``)
``action_names``           names (and so the count) of the action components
``_action_bound()``        symmetric bound of the action, float64 ``(n_act,)``
``_initial_state()``       draw the start state from ``self.np_random``
``get_state()``            simulator -> exact generalized state (float64)
``set_state(state)``       generalized state -> simulator
``_observation(state)``    float32 observation
``_reward(state, action)`` ``(reward, {term: value})``
``_metrics(state)``        task metrics for ``info`` (floats)
``_failure(state)``        ``None`` or a short reason (leaving the documented envelope)
``_is_success(state)``     the task's success criterion at the current step
=========================  ==============================================================

The hooks of one step all receive the same state: a method deriving what several of them
need (a direction, a distance) is decorated with :func:`per_state` and computed once.

Conventions (see DESIGN.md): physical parameters are constructor kwargs and may be
replaced for one episode with ``reset(options={"params": {...}})``; actions are clipped to
their bounds, while NaN/inf or a wrong shape raise ``ValueError``; a diverging simulation
terminates with ``info["failure"]`` and never hands out a non-finite observation; episodes
are truncated after ``episode_time`` seconds of simulated time.
"""

from __future__ import annotations

import functools
from typing import Any, Callable, ClassVar, Mapping

import gymnasium as gym
import numpy as np
from gymnasium.utils import EzPickle

from uact_gym.models._params import ModelParams, check_value, POSITIVE, Bound


class UActEnv(gym.Env, EzPickle):
    """Base class of all uact_gym environments (see the module docstring).

    Args:
        control_period: seconds between two actions.
        episode_time: simulated seconds after which the episode is truncated.
        render_mode: ``None``, ``"rgb_array"`` or ``"human"``.
        render_size: ``(width, height)`` of rendered frames in pixels.
        params: physical parameters overriding the model defaults (field -> value).
    """

    metadata: ClassVar[dict[str, Any]] = {"render_modes": ["human", "rgb_array"], "render_fps": 50}

    params_cls: ClassVar[type[ModelParams]]
    state_names: ClassVar[tuple[str, ...]]
    action_names: ClassVar[tuple[str, ...]]
    #: name under which ``uact_gym.baselines`` registers this env's published controller
    reference_controller: ClassVar[str]
    #: how the evaluator summarises each metric over an episode: one of (or a tuple of)
    #: "final", "max", "min", "mean", "final_abs", "max_abs", "mean_abs"
    metric_reductions: ClassVar[Mapping[str, str | tuple[str, ...]]] = {}
    #: metrics the evaluator plots on a log scale
    log_scale_metrics: ClassVar[tuple[str, ...]] = ()

    def __init_subclass__(cls, **kwargs: Any) -> None:
        """Record the arguments of the outermost constructor call for pickling (EzPickle:
        an env is pickled as the call that made it), so no system module repeats them."""
        super().__init_subclass__(**kwargs)
        init = cls.__dict__.get("__init__")
        if init is None:
            return

        @functools.wraps(init)
        def recording_init(self, *args: Any, **init_kwargs: Any) -> None:
            if not hasattr(self, "_ezpickle_kwargs"):
                EzPickle.__init__(self, *args, **init_kwargs)
            init(self, *args, **init_kwargs)

        cls.__init__ = recording_init

    def __init__(
        self,
        *,
        control_period: float,
        episode_time: float,
        render_mode: str | None = None,
        render_size: tuple[int, int] = (480, 360),
        params: Mapping[str, Any] | None = None,
    ):
        self.control_period = check_value("control_period", control_period, POSITIVE)
        self.episode_time = check_value("episode_time", episode_time, POSITIVE)
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be one of {self.metadata['render_modes']} or None, got {render_mode!r}")
        self.render_mode = render_mode
        self.render_size = (int(render_size[0]), int(render_size[1]))
        self.metadata = dict(self.metadata, render_fps=max(1, int(round(1.0 / self.control_period))))
        self.time = 0.0
        self._steps = 0
        self.nominal_params = self.params_cls().replace(**dict(params or {}))
        self.params = self.nominal_params
        bound = np.asarray(self._action_bound(), dtype=np.float64)
        if bound.shape != (len(self.action_names),):
            raise TypeError(f"{type(self).__name__}._action_bound() must have shape ({len(self.action_names)},)")
        self.action_space = gym.spaces.Box(-bound.astype(np.float32), bound.astype(np.float32), dtype=np.float32)
        obs_dim = self._observation(np.zeros(len(self.state_names))).shape[0]
        self.observation_space = gym.spaces.Box(-np.inf, np.inf, shape=(obs_dim,), dtype=np.float32)
        self._last_obs = np.zeros(obs_dim, dtype=np.float32)

    # ------------------------------------------------------------------ Gymnasium API
    def reset(self, *, seed: int | None = None, options: Mapping[str, Any] | None = None):
        super().reset(seed=seed)
        options = dict(options or {})
        unknown = sorted(set(options) - set(self._reset_option_names()))
        if unknown:
            raise ValueError(f"unknown reset option(s) {unknown}; known: {sorted(self._reset_option_names())}")
        params = self.nominal_params.replace(**dict(options.get("params") or {}))
        if params != self.params or not self._sim_built():
            self.params = params
            self._build_sim()
        else:
            self._reset_sim()
        self.time = 0.0
        self._steps = 0
        state = options.get("state")
        if state is None:
            state = self._initial_state()
        else:
            state = np.asarray(state, dtype=np.float64)
            if state.shape != (len(self.state_names),) or not np.all(np.isfinite(state)):
                raise ValueError(
                    f"reset option 'state' must be finite with shape ({len(self.state_names)},) "
                    f"ordered {self.state_names}, got {state!r}"
                )
        self._on_reset(options)
        self.set_state(state)
        state = self.get_state()
        obs = self._observation(state)
        self._last_obs = obs
        info = self._info(state, reward_terms={})
        if self.render_mode == "human":
            self.render()
        return obs, info

    def step(self, action):
        action = self._check_action(action)
        self._advance(action)
        self._steps += 1
        self.time = self._steps * self.control_period
        state = self.get_state()
        if self._sim_diverged():
            state = np.full_like(state, np.nan)
        finite = bool(np.isfinite(state).all())
        failure = None if finite else "non-finite simulator state"
        if failure is None:
            failure = self._failure(state)
        if failure is not None and not finite:
            obs = self._last_obs
            reward, terms = 0.0, {}
            info = {"time": self.time, "failure": failure, "reward_terms": terms, "is_success": False}
        else:
            obs = self._observation(state)
            reward, terms = self._reward(state, action)
            info = self._info(state, terms)
            if failure is not None:
                info["failure"] = failure
                info["is_success"] = False
        self._last_obs = obs
        terminated = failure is not None
        truncated = not terminated and self.time >= self.episode_time - 1e-9
        if self.render_mode == "human":
            self.render()
        return obs, float(reward), terminated, truncated, info

    # ------------------------------------------------------------------ helpers
    def _check_action(self, action) -> np.ndarray:
        try:
            a = np.asarray(action, dtype=np.float64)
        except (TypeError, ValueError):
            raise ValueError(f"action must be numeric, got {action!r}") from None
        expected = self.action_space.shape
        if a.shape != expected:
            if a.size == expected[0] and a.ndim <= 2:
                a = a.reshape(expected)
            else:
                raise ValueError(f"action must have shape {expected} ({', '.join(self.action_names)}), got {a.shape}")
        if not np.isfinite(a).all():
            raise ValueError(f"action must be finite, got {a}")
        # np.clip's equivalent, a new float64 array, at half its Python overhead
        return np.minimum(np.maximum(a, self.action_space.low), self.action_space.high)

    def _info(self, state: np.ndarray, reward_terms: Mapping[str, float]) -> dict[str, Any]:
        metrics = {k: float(v) for k, v in self._metrics(state).items()}
        return {
            "state": np.array(state, dtype=np.float64),
            "time": self.time,
            "reward_terms": dict(reward_terms),
            "metrics": metrics,
            "is_success": bool(self._is_success(state)),
        }

    def _reset_option_names(self) -> tuple[str, ...]:
        return ("params", "state")

    def _on_reset(self, options: Mapping[str, Any]) -> None:
        """Hook for task-specific reset options (after params, before the state is set)."""

    # ------------------------------------------------------------------ engine hooks
    def _sim_built(self) -> bool:
        raise NotImplementedError

    def _build_sim(self) -> None:
        """(Re)build the simulator scene from ``self.params``."""
        raise NotImplementedError

    def _sim_diverged(self) -> bool:
        """True when the engine reports that the last step went numerically wrong."""
        return False

    def _reset_sim(self) -> None:
        """Clear every simulator-internal memory (solver warm starts, caches) so that the
        same seed gives a bit-identical episode whatever ran before."""
        raise NotImplementedError

    def _advance(self, action: np.ndarray) -> None:
        """Advance the simulator by one control period under ``action``."""
        raise NotImplementedError

    # ------------------------------------------------------------------ system hooks
    def _action_bound(self) -> np.ndarray:
        raise NotImplementedError

    def _initial_state(self) -> np.ndarray:
        raise NotImplementedError

    def get_state(self) -> np.ndarray:
        """Exact generalized state of the simulator, float64, ordered as ``state_names``."""
        raise NotImplementedError

    def set_state(self, state: np.ndarray) -> None:
        raise NotImplementedError

    def _observation(self, state: np.ndarray) -> np.ndarray:
        raise NotImplementedError

    def _reward(self, state: np.ndarray, action: np.ndarray) -> tuple[float, dict[str, float]]:
        raise NotImplementedError

    def _metrics(self, state: np.ndarray) -> dict[str, float]:
        return {}

    def _failure(self, state: np.ndarray) -> str | None:
        return None

    def _is_success(self, state: np.ndarray) -> bool:
        return False


def per_state(method: Callable[[Any, np.ndarray], Any]) -> Callable[[Any, np.ndarray], Any]:
    """Decorator for an env method ``f(self, state)`` that derives quantities from one state:
    within a step, the observation, reward, metrics, failure and success hooks all receive the
    same state array, so the result is kept for that array (the last one only) and reused
    while its values and ``self.params`` are unchanged. A new array — the next step's, or a
    copy — is always recomputed, so the method may also read the simulator the state was
    just read from. Its result must not be modified by callers (return floats or tuples)."""
    attr = f"_per_state_{method.__name__}"

    @functools.wraps(method)
    def cached(self, state: np.ndarray) -> Any:
        hit = self.__dict__.get(attr)
        if hit is not None and hit[0] is state and hit[2] is self.params and hit[1] == state.tobytes():
            return hit[3]
        value = method(self, state)
        self.__dict__[attr] = (state, state.tobytes(), self.params, value)  # holding the array keeps its id unique
        return value

    return cached


def split_params(params_cls: type[ModelParams], kwargs: Mapping[str, Any]) -> dict[str, Any]:
    """Validate that every kwarg names a field of ``params_cls``; return them as a dict."""
    unknown = sorted(set(kwargs) - set(params_cls.field_names()))
    if unknown:
        raise TypeError(
            f"unknown keyword argument(s) {unknown}; physical parameters are {list(params_cls.field_names())}"
        )
    return dict(kwargs)


def check_choice(name: str, value: Any, choices: tuple) -> Any:
    """Return ``value`` if it is one of ``choices``, else raise ``ValueError`` naming it."""
    if value not in choices:
        raise ValueError(f"{name} must be one of {choices}, got {value!r}")
    return value


__all__ = ["UActEnv", "per_state", "split_params", "check_choice", "check_value", "Bound", "POSITIVE"]
