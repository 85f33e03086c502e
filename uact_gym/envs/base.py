"""Engine-independent plumbing shared by every uact_gym environment.

A system module subclasses an engine base (:class:`~uact_gym.envs.pymunk_base.PymunkEnv`
or :class:`~uact_gym.envs.mujoco_base.MujocoSimEnv`), declares no constructor, and
implements only what is specific to it. Its contract is declared as data in its model
module (``models/<system>.py``): ``Params`` (physics), ``Task`` (the task's settings) and
``observation_layout(task)`` (the observation's named blocks). The base builds the env from
the keyword arguments: base options (:data:`BASE_OPTIONS`), engine options
(``engine_options``), Task fields and Params fields, each checked.

=============================  ===========================================================
``params_cls``, ``task_cls``   the model's frozen ``Params`` and ``Task`` dataclasses
``layout_of``                  the model's ``observation_layout(task)`` (sizes the space)
``option_defaults``            the system's ``control_period``, ``episode_time``, engine options
``state_names``                names of the generalized state vector (``info["state"]``)
``action_names``               names (and so the count) of the action components
``_configure()``               optional: derive what depends on ``self.task`` and
                               ``self.params`` (orbits, schedules, sizes), before any build
``_default_episode_time()``    optional: ``episode_time`` when the task decides it
``_action_bound()``            symmetric bound of the action, float64 ``(n_act,)``
``_initial_state()``           draw the start state from ``self.np_random``
``get_state()``                simulator -> exact generalized state (float64)
``set_state(state)``           generalized state -> simulator
``_observation(state)``        float32 observation, ordered as the layout
``_reward(state, action)``     ``(reward, {term: value})``
``_metrics(state)``            task metrics for ``info`` (floats; a costly one may be a
                               :class:`~uact_gym.envs.deferred.Deferred`, computed when read;
                               returned in a ``Metrics``, the dict is taken as it is)
``_failure(state)``            ``None`` or a short reason (leaving the documented envelope)
``_is_success(state)``         the task's criterion at the current step (``success="step"``)
``_task_held(state)``          optional: the task's tolerance at this step (``success="held"``,
                               the ``-v1`` ids: success = held for the last ``success_window``)
``fixed_params()``             optional: Params fields that define a space (not per episode)
``_check_params(params)``      optional: the simulator's constraints beyond the model's
``disturbance_bodies``         optional: the bodies :meth:`UActEnv.apply_wrench` may push
=============================  ===========================================================

The hooks of one step all receive the same state: a method deriving what several of them
need (a direction, a distance) is decorated with :func:`per_state` and computed once.

Conventions (see docs/design.md and docs/architecture.md): physical parameters and task
settings are constructor kwargs and may be replaced for one episode with
``reset(options={"params": {...}, "task": {...}})`` (a task setting that changes a space
cannot); actions are clipped to
their bounds, while NaN/inf, a shape other than ``(n,)`` or a non-real dtype raise
``ValueError``; a diverging simulation (or a float32-overflowing observation) terminates
with ``info["failure"]`` and never hands out a non-finite observation or reward; ``info``
has the same keys at reset and every step (``failure`` added on a failing step); a reset
that raises changes nothing; ``copy.deepcopy`` and pickle continue the episode; episodes
are truncated after ``episode_time`` seconds of simulated time (``max_episode_steps`` steps;
``gymnasium.make``'s ``max_episode_steps`` replaces it, see :mod:`uact_gym.envs.limits`).
Every constructor kwarg and physical parameter is checked for type and range
(``ValueError`` naming it); an unknown name lists every accepted one. External pushes
go through one method, :meth:`UActEnv.apply_wrench` (a force and torque held for a
duration, or an impulse), on a body the system declares in ``disturbance_bodies``, with
the force/torque sizes the engine base declares in ``wrench_shape``; the engine base
delivers the sum of the active ones on every physics step.
"""

from __future__ import annotations

import functools
import math
import numbers
from typing import Any, Callable, ClassVar, Mapping

import gymnasium as gym
import numpy as np
from gymnasium.utils import EzPickle

try:  # the ufunc np.clip ends in, without np.clip's Python layers
    from numpy._core.umath import clip as _clip
except ImportError:  # NumPy < 2
    from numpy.core.umath import clip as _clip

from uact_gym.envs.deferred import Deferred, Metrics
from uact_gym.models._params import (ModelParams, ModelTask, check_choice, check_value, check_int, check_vector,
                                     NONNEGATIVE, POSITIVE, Bound, UnknownArgumentError, unknown_names_message)
from uact_gym.models.interface import ObservationLayout

#: NumPy's float64 dtype (an array's ``dtype is _FLOAT64`` is cheaper than ``== np.float64``)
_FLOAT64 = np.dtype(np.float64)
#: the observations' dtype, float32, as a dtype instance (a cheaper ``dtype`` argument than np.float32)
OBSERVATION_DTYPE = np.dtype(np.float32)

#: largest rendered frame side, pixels (the usual GL renderbuffer limit)
MAX_RENDER_SIDE = 16384

#: the options of every env and their defaults (a system's ``option_defaults`` replace
#: them; ``control_period`` it must give): seconds between two actions; simulated seconds
#: after which the episode is truncated (``None``: the system's default, ``math.inf``:
#: never by the env itself); ``None``, ``"rgb_array"`` or ``"human"``; frame size in pixels
BASE_OPTIONS: Mapping[str, Any] = {"control_period": None, "episode_time": None, "render_mode": None,
                                   "render_size": (480, 360)}

#: what every env class docstring says about training with stock tools (appended to it)
TRAINING_NOTE = """
    ## Training with stock Stable-Baselines3 / rl-zoo3

    Actions are in physical units (the bounds above), observations unnormalized. A stock
    script should rescale the actions (SB3 and Gymnasium's checker expect a symmetric,
    normalized action space):
    ``env = gymnasium.wrappers.RescaleAction(gymnasium.make(env_id), -1.0, 1.0)``
    (rl-zoo3: ``env_wrapper: [{gymnasium.wrappers.RescaleAction: {min_action: -1.0,
    max_action: 1.0}}]``); ``VecNormalize`` helps with the observation scales.

    ## Episode limits

    ``gymnasium.make`` wraps every id in ``TimeLimit`` with ``max_episode_steps`` =
    ``episode_time / control_period`` (the registered default gives the same truncation
    step as the env's own default ``episode_time``). Pass ``max_episode_steps`` to
    lengthen or shorten episodes: the env's own limit then gives way to it (also on
    ``env.unwrapped``). Passing ``episode_time`` (or ``control_period``) instead sets the
    matching ``max_episode_steps``. ``episode_time=math.inf`` on the class: no limit of the
    env's own. ``env.unwrapped.dt`` is the control period, s.
"""


class UActEnv(gym.Env, EzPickle):
    """Base class of all uact_gym environments (see the module docstring).

    Args:
        control_period: seconds between two actions.
        episode_time: simulated seconds after which the episode is truncated (``math.inf``:
            never by the env itself; ``gymnasium.make``'s ``TimeLimit`` still applies).
        render_mode: ``None``, ``"rgb_array"`` or ``"human"``.
        render_size: ``(width, height)`` of rendered frames in pixels.
        params: physical parameters overriding the model defaults (field -> value).
    """

    metadata: ClassVar[dict[str, Any]] = {"render_modes": ["human", "rgb_array"], "render_fps": 50}

    params_cls: ClassVar[type[ModelParams]]
    #: the system's ``Task`` (``models/<system>.py``); its fields are constructor kwargs
    task_cls: ClassVar[type[ModelTask]]
    #: ``observation_layout(task) -> ObservationLayout`` of the system's model module
    layout_of: ClassVar[Callable[[Any], ObservationLayout]]
    #: the system's defaults of the base's and the engine's options (``control_period``,
    #: ``episode_time``, ``substeps``...), over :data:`BASE_OPTIONS` and ``engine_options``
    option_defaults: ClassVar[Mapping[str, Any]] = {}
    #: the engine base's options and their defaults (checked by ``_configure_engine``)
    engine_options: ClassVar[Mapping[str, Any]] = {}
    state_names: ClassVar[tuple[str, ...]]
    action_names: ClassVar[tuple[str, ...]]
    #: name of this env's published controller, for records (``uact_gym.systems`` finds its factory)
    reference_controller: ClassVar[str]
    #: how the evaluator summarizes each metric over an episode: one of (or a tuple of)
    #: "final", "max", "min", "mean", "final_abs", "max_abs", "mean_abs"
    metric_reductions: ClassVar[Mapping[str, str | tuple[str, ...]]] = {}
    #: metrics the evaluator plots on a log scale
    log_scale_metrics: ClassVar[tuple[str, ...]] = ()
    #: the bodies :meth:`apply_wrench` may push, by the engine's names (pymunk: the env
    #: attribute holding the ``pymunk.Body``; MuJoCo: the body's name); the first is the
    #: default. Empty: the env cannot be pushed.
    disturbance_bodies: ClassVar[tuple[str, ...]] = ()
    #: the default pushed body (``disturbance_bodies[0]``, ``None`` when there is none),
    #: set from ``disturbance_bodies`` (a class naming only ``push_body`` gets it as its one body)
    push_body: ClassVar[str | None] = None
    #: ``(force components, torque components)`` of a wrench, world axes, declared by the
    #: engine base: ``(2, 1)`` planar (x, y; counter-clockwise), ``(3, 3)`` spatial
    wrench_shape: ClassVar[tuple[int, int]]

    def __init_subclass__(cls, **kwargs: Any) -> None:
        """Normalize ``disturbance_bodies``, check every system's ``set_state`` input, and add
        the training note to the class docstring. (The constructor is the base's: it
        records its keyword arguments and refuses unknown ones.)"""
        super().__init_subclass__(**kwargs)
        if "push_body" in cls.__dict__ and "disturbance_bodies" not in cls.__dict__:
            cls.disturbance_bodies = () if cls.push_body is None else (cls.push_body,)
        cls.disturbance_bodies = tuple(cls.disturbance_bodies)
        cls.push_body = cls.disturbance_bodies[0] if cls.disturbance_bodies else None
        set_state = cls.__dict__.get("set_state")
        if set_state is not None:  # every system's set_state gets its state checked first

            @functools.wraps(set_state)
            def checked_set_state(self, state) -> None:
                set_state(self, self._checked_state(state))

            cls.set_state = checked_set_state
        if cls.__doc__ and "## Version History" in cls.__doc__ and "## Training with" not in cls.__doc__:
            cls.__doc__ = cls.__doc__.replace("    ## Version History", TRAINING_NOTE.lstrip("\n") + "\n    ## Version History")

    def __init__(self, **kwargs: Any):
        """Build the env from keyword arguments: the base's options (:data:`BASE_OPTIONS`),
        the engine's (``engine_options``), the fields of ``task_cls`` (``task``: the task's
        ``name`` where it has one) and of ``params_cls`` (physical parameters), with the
        system's ``option_defaults``. Every value is checked; an unknown name lists the
        accepted ones."""
        cls = type(self)
        unknown = set(kwargs) - set(cls.accepted_kwargs())
        if unknown:
            raise UnknownArgumentError(unknown_names_message(f"keyword argument(s) of {cls.__name__}", unknown, cls.accepted_kwargs()))
        if not hasattr(self, "_ezpickle_kwargs"):
            EzPickle.__init__(self, **kwargs)
        options = {**BASE_OPTIONS, **cls.engine_options, **cls.option_defaults}
        options.update((k, v) for k, v in kwargs.items() if k in options)
        task_fields = cls.task_cls.field_names()
        task_kwargs = {k: v for k, v in kwargs.items() if k in task_fields}
        if "task" in kwargs and "task" not in task_fields:
            task_kwargs["name"] = kwargs["task"]
        params_kwargs = {k: v for k, v in kwargs.items() if k in cls.params_cls.field_names()}
        self.control_period = check_value("control_period", options.pop("control_period"), POSITIVE)
        render_mode = options.pop("render_mode")
        self.render_mode = None if render_mode is None else check_choice(
            "render_mode", render_mode, tuple(self.metadata["render_modes"]))
        self.render_size = check_render_size(options.pop("render_size"))
        episode_time = options.pop("episode_time")
        self._configure_engine(**options)
        self.metadata = dict(self.metadata, render_fps=max(1, int(round(1.0 / self.control_period))))
        self.time = 0.0
        self._steps = 0
        self.nominal_task = self.task = cls.task_cls(**task_kwargs)
        self.nominal_params = self.params = cls.params_cls(**params_kwargs)
        self._check_params(self.nominal_params)
        self._configure()
        self._configure_success()
        if episode_time is None:
            episode_time = self._default_episode_time()
        self.episode_time = self._checked_episode_time(episode_time)
        #: the env's own truncation, in steps (``None``: none); see :meth:`set_max_episode_steps`
        self.max_episode_steps = self.steps_for(self.episode_time)
        self.action_space = self._action_space()
        #: the observation's named blocks (``models/<system>.py``'s ``observation_layout``)
        self.observation_layout = self._layout(self.task)
        #: ``{block: size}``, as Gymnasium v5's MuJoCo envs name theirs
        self.observation_structure = self.observation_layout.structure()
        low, high = (b.astype(np.float32) for b in self.observation_layout.bounds())
        constant = low == high  # left unbounded: Gymnasium's checker warns on equal bounds
        low[constant], high[constant] = -np.inf, np.inf
        self.observation_space = gym.spaces.Box(low, high, dtype=np.float32)
        self._last_obs = np.zeros(self.observation_layout.size, dtype=np.float32)

    def _configure_engine(self, **options: Any) -> None:
        """Check and keep the engine's options (``engine_options``); the engine base's."""
        if options:
            raise UnknownArgumentError(unknown_names_message("engine option(s)", options, ()))

    def _configure(self) -> None:
        """Derive what depends on ``self.task`` and ``self.params`` (orbits, schedules,
        names sized by the task): called at construction and whenever a reset changes
        either, before the simulator is built. Raise ``ValueError`` naming the setting."""

    def _layout(self, task: ModelTask) -> ObservationLayout:
        """The observation layout under ``task``: ``layout_of(task)``. A system whose layout
        also depends on a base option overrides it (the diver: its clock's bound is ``t_f``
        on the control grid)."""
        return type(self).layout_of(task)

    def _default_episode_time(self) -> float:
        """``episode_time`` when none is given (``None``): the system's own default."""
        raise ValueError(f"{type(self).__name__} needs an episode_time (s)")

    def _checked_episode_time(self, episode_time: Any) -> float:
        """``episode_time`` checked (positive, ``math.inf`` allowed); a system with a bound
        (the diver's flight) narrows it."""
        return check_value("episode_time", episode_time, POSITIVE, allow_inf=True)

    def _action_space(self) -> gym.spaces.Box:
        bound = np.asarray(self._action_bound(), dtype=np.float64)
        if bound.shape != (len(self.action_names),):
            raise TypeError(f"{type(self).__name__}._action_bound() must have shape ({len(self.action_names)},)")
        return gym.spaces.Box(-bound.astype(np.float32), bound.astype(np.float32), dtype=np.float32)

    def __getattr__(self, name: str) -> Any:
        """Task settings read as env attributes (``env.amplitude`` is ``env.task.amplitude``),
        as before the settings moved into ``Task``; read-only."""
        if not name.startswith("_"):
            task = self.__dict__.get("task")
            if isinstance(task, ModelTask) and name in task.__dataclass_fields__:
                return getattr(task, name)
        raise AttributeError(f"{type(self).__name__!r} object has no attribute {name!r}")

    @classmethod
    def accepted_kwargs(cls) -> tuple[str, ...]:
        """Every keyword argument the constructor accepts: the base's and the engine's
        options, the Task's settings (its ``name`` as ``task``), the physical parameters."""
        cached = cls.__dict__.get("_accepted_kwargs")
        if cached is None:
            task_fields = cls.task_cls.field_names()
            names = [*BASE_OPTIONS, *cls.engine_options, *cls.option_defaults, *task_fields]
            if "name" in task_fields:
                names.insert(names.index("name"), "task")
                names.remove("name")
            names += cls.params_cls.field_names()
            cached = tuple(dict.fromkeys(names))
            cls._accepted_kwargs = cached
        return cached

    @classmethod
    def kwarg_default(cls, name: str) -> Any:
        """The value keyword argument ``name`` takes when not given (a task setting's,
        an option's or a physical parameter's default); ``ValueError`` for an unknown name."""
        if name not in cls.accepted_kwargs():
            raise ValueError(unknown_names_message(f"keyword argument of {cls.__name__}", [name], cls.accepted_kwargs()))
        task_fields = cls.task_cls.field_names()
        if name in task_fields or (name == "task" and "name" in task_fields):
            return getattr(cls.task_cls(), "name" if name == "task" else name)
        if name in cls.params_cls.field_names():
            return getattr(cls.params_cls(), name)
        return {**BASE_OPTIONS, **cls.engine_options, **cls.option_defaults}[name]

    @property
    def dt(self) -> float:
        """Seconds of simulated time per :meth:`step` (the control period), as in Gymnasium's
        MuJoCo envs."""
        return self.control_period

    def steps_for(self, seconds: float) -> int | None:
        """The step at which ``seconds`` of simulated time are reached (``None`` for inf):
        the first k with ``k * control_period >= seconds - 1e-9``."""
        if math.isinf(seconds):
            return None
        dt = self.control_period
        k = max(1, math.ceil((seconds - 1e-9) / dt))
        while k > 1 and (k - 1) * dt >= seconds - 1e-9:
            k -= 1
        while k * dt < seconds - 1e-9:
            k += 1
        return k

    def set_max_episode_steps(self, steps: int | None) -> None:
        """Replace the env's own truncation: after ``steps`` steps (``None``: never). What
        ``gymnasium.make(..., max_episode_steps=n)`` does, so that Gymnasium's ``TimeLimit`` is
        the limit (see :func:`uact_gym.envs.limits`). Raises ``ValueError`` beyond
        :meth:`longest_episode_time`."""
        if steps is not None:
            steps = check_int("max_episode_steps", steps, Bound(low=1, low_open=False))
            longest = self.longest_episode_time()
            if longest is not None and steps > self.steps_for(longest):
                raise ValueError(
                    f"max_episode_steps={steps} ({steps * self.control_period:g} s) is longer than a "
                    f"{type(self).__name__} episode can be ({longest:g} s = {self.steps_for(longest)} steps)")
        self.max_episode_steps = steps

    def longest_episode_time(self) -> float | None:
        """The longest episode the task admits, s (``None``: no bound)."""
        return None

    def _check_params(self, params: ModelParams) -> None:
        """Constraints the simulator adds to the model's own (raise ``ValueError`` naming the
        parameter); checked for the nominal and every episode's params."""

    def fixed_params(self) -> tuple[str, ...]:
        """Params fields that define the action or observation space: a reset cannot change
        them for one episode (pass them to the constructor instead)."""
        return ()

    def episode_params(self, overrides: Mapping[str, Any]) -> ModelParams:
        """The params of an episode with ``overrides`` (field -> value), checked: unknown
        names, types, ranges, the simulator's constraints and :meth:`fixed_params`."""
        params = self.nominal_params.replace(**dict(overrides))
        for name in self.fixed_params():
            if getattr(params, name) != getattr(self.nominal_params, name):
                raise ValueError(
                    f"parameter {name!r} defines the action or observation space "
                    f"({getattr(self.nominal_params, name)!r} here) and cannot change for one episode; "
                    f"pass it to the constructor: gymnasium.make(..., {name}={overrides[name]!r})")
        self._check_params(params)
        return params

    # ------------------------------------------------------------------ Gymnasium API
    def reset(self, *, seed: int | None = None, options: Mapping[str, Any] | None = None):
        """Start an episode. Every option is checked before anything changes, and a reset that
        raises all the same (a bad task option, a model that does not compile, a start state
        whose observation is not finite) leaves the env as it was: params, simulator, time,
        episode and random generator; ``step`` continues the old episode."""
        options, task, params, state = self._checked_reset_options(options)
        backup = self._backup(in_place=self._sim_built() and params == self.params and task == self.task)
        try:
            obs, info = self._start_episode(seed, options, task, params, state)
        except BaseException:
            self._restore(backup)
            raise
        if self.render_mode == "human":
            self.render()
        return obs, info

    def _checked_reset_options(self, options: Mapping[str, Any] | None
                               ) -> tuple[dict[str, Any], Any, ModelParams, np.ndarray | None]:
        """``(options, task, params, state)``: the options as a dict, the episode's task and
        params and the requested start state (float64, or ``None``), all validated; nothing
        is changed."""
        if options is not None and not isinstance(options, Mapping):
            raise ValueError(f"reset options must be a mapping (option name -> value), got {type(options).__name__}")
        options = dict(options or {})
        unknown = sorted(set(options) - set(self._reset_option_names()))
        if unknown:
            raise ValueError(unknown_names_message("reset option(s)", unknown, self._reset_option_names()))
        overrides = options.get("params")
        if overrides is not None and not isinstance(overrides, Mapping):
            raise ValueError(f"reset option 'params' must be a mapping (field -> value), got {type(overrides).__name__}")
        params = self.episode_params(overrides or {})
        task = self.episode_task(options.get("task"), params)
        state = options.get("state")
        if state is not None:
            state = self._checked_state(state, "reset option 'state'", finite=True)
        return options, task, params, state

    def episode_task(self, overrides: Any, params: ModelParams | None = None) -> ModelTask:
        """The task of an episode with ``overrides`` (setting -> value; a str: the task's
        name), checked: unknown names, types and ranges, and that the observation and
        action spaces stay those of the constructor's task (settings that change them, such
        as a number of carts, cannot change for one episode)."""
        if overrides is None:
            return self.nominal_task
        if isinstance(overrides, str) and "name" in self.task_cls.field_names():
            overrides = {"name": overrides}
        if not isinstance(overrides, Mapping):
            raise ValueError(f"reset option 'task' must be a mapping (setting -> value), got {type(overrides).__name__}")
        task = self.nominal_task.replace(**dict(overrides))
        if task == self.nominal_task:
            return self.nominal_task
        changed = [name for name in overrides if getattr(task, name) != getattr(self.nominal_task, name)]
        saved = self.__dict__.copy()
        try:  # what the spaces would be under the episode's task
            self.task, self.params = task, self.params if params is None else params
            layout = self._layout(task)
            self._configure()
            bound = self._action_space()
        finally:
            self.__dict__.clear()
            self.__dict__.update(saved)
        if layout != self.observation_layout or bound != self.action_space:
            what = "observation" if layout != self.observation_layout else "action"
            kwargs = {"task" if k == "name" else k: overrides[k] for k in changed}  # a Task's name is the kwarg task
            raise ValueError(
                f"task setting(s) {list(kwargs)} change the {what} space and cannot change for one episode; "
                f"pass them to the constructor: gymnasium.make(..., {', '.join(f'{k}={v!r}' for k, v in kwargs.items())})")
        return task

    def _checked_state(self, state: Any, what: str = "state", finite: bool = False) -> np.ndarray:
        """``state`` as a new float64 array, or ``ValueError``: exactly ``len(state_names)``
        real numbers (float or int dtype), finite where asked (``set_state`` itself takes
        NaN, to test divergence handling)."""
        n = len(self.state_names)
        try:
            array = np.asarray(state)
        except (TypeError, ValueError):
            array = np.asarray(None)
        if array.shape != (n,) or array.dtype.kind not in "fiu" or (finite and not np.isfinite(array).all()):
            raise ValueError(f"{what} must be {n}{' finite' if finite else ''} real numbers ordered {self.state_names}, "
                             f"got {state!r}")
        return array.astype(np.float64)

    def _start_episode(self, seed: int | None, options: dict[str, Any], task: Any, params: ModelParams,
                       state: np.ndarray | None) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        if task != self.task or params != self.params:
            self.task, self.params = task, params
            self._configure()
            self._configure_success()
            self._build_sim()
        elif not self._sim_built():
            self._build_sim()
        else:
            self._reset_sim()
        self.time = 0.0
        self._steps = 0
        if state is None:
            state = self._initial_state()
        self._on_reset(options)
        self.set_state(state)
        state = self.get_state()
        obs = self._observation(state)
        if not (np.isfinite(state).all() and np.isfinite(obs).all()):
            raise ValueError(f"the start state {state!r} gives a non-finite observation {obs!r} (float32 overflow?)")
        zero_action = np.zeros(self.action_space.shape, dtype=np.float64)
        self._reward_names = tuple(self._reward(state, zero_action)[1])
        if self._held_success:
            self._track_hold(state, start=True)
        self._last_obs = obs
        info = self._last_info = self._info(state, dict.fromkeys(self._reward_names, 0.0))
        return obs, info

    def step(self, action):
        """One control period. ``info`` has the same keys at every step and at reset
        (``state``, ``time``, ``reward_terms``, ``metrics``, ``is_success``), plus ``failure``
        on the step that ends the episode on one. A simulator state, observation or reward
        that is not finite ends the episode with that failure; the step then returns the last
        finite observation, reward 0, and the state and metrics of the last step (or reset)
        whose state, observation and reward were finite."""
        action = self._check_action(action)
        self._advance(action)
        steps = self._steps = self._steps + 1
        self.time = steps * self.control_period
        state = self.get_state()
        if self._sim_diverged():
            state = np.full_like(state, np.nan)
        self._step_state = state  # per_state trusts it until the step returns (see there)
        failure = non_finite = None
        # all_finite's sum test inline (its exact test only where the sum is not finite)
        if math.isfinite(sum(state.tolist())) or all_finite(state):
            failure = self._failure(state)
            obs = self._observation(state)
            if math.isfinite(sum(obs.tolist())) or all_finite(obs):
                reward, terms = self._reward(state, action)
                if math.isfinite(reward):
                    if self._held_success:
                        self._track_hold(state, start=False)
                    info = self._info(state, terms)
                    self._last_obs, self._last_info = obs, info
                    if failure is not None:
                        info["failure"] = failure
                        info["is_success"] = False
                else:
                    non_finite = "reward"
            else:
                non_finite = "observation"
        else:
            non_finite = "simulator state"
        if non_finite is not None:
            # no hook sees a state it cannot represent: the last finite step's info stands
            failure = f"non-finite {non_finite}"
            obs, reward = self._last_obs.copy(), 0.0
            last = self._last_info or {"state": np.zeros(len(self.state_names)), "metrics": {}}  # stepped before reset
            info = {"state": last["state"].copy(), "time": self.time, "reward_terms": dict.fromkeys(self._reward_names, 0.0),
                    "metrics": dict(last["metrics"]), "is_success": False, "failure": failure}
        terminated = failure is not None
        truncated = not terminated and self.max_episode_steps is not None and steps >= self.max_episode_steps
        self._step_state = None
        if self.render_mode == "human":
            self.render()
        return obs, float(reward), terminated, truncated, info

    # ------------------------------------------------------------------ disturbances
    #: the active wrenches, ``(body, force, torque, physics steps left, share of the last
    #: step)`` each; replaced (never changed in place) and emptied when the scene is reset
    _wrenches: tuple[tuple[str, np.ndarray, np.ndarray, int, float], ...] = ()

    def apply_wrench(self, force, torque=None, duration: float | None = None, body: str | None = None) -> None:
        """Push ``body`` (one of ``disturbance_bodies``; default the first) at its centre of
        mass, in world axes; sizes as ``wrench_shape`` declares (planar: force ``(2,)``,
        torque a number, counter-clockwise; spatial: ``(3,)`` and ``(3,)``).

        ``duration > 0`` (s): a force (N) and torque (N·m, default 0) held from the next
        physics step for ``duration`` seconds of simulated time, across steps and copies; it
        covers the physics steps it spans, the last one by its share, so that exactly
        force × duration is delivered (a duration within 1e-6, relative, of a whole number
        of physics steps is that many). ``duration`` ``None`` or 0: an impulse, ``force`` in
        N·s and ``torque`` in N·m·s, delivered as the engine base does (pymunk: now; MuJoCo:
        as a constant wrench over the first physics step of the next ``step``).

        Everything active on a body adds up on each physics step (the engine base writes
        the sum; see :meth:`_wrench_step`); a reset ends every push. Raises ``ValueError``
        (naming the problem: an env without disturbance bodies, an unknown body, a force or
        torque that is not that many finite real numbers, a negative or non-finite
        duration) before anything changes."""
        body = self._checked_disturbance_body(body)
        if duration is not None:
            duration = check_value("duration", duration, NONNEGATIVE)
        names = ("force", "torque") if duration else ("linear impulse", "angular impulse")
        force, torque = self._checked_wrench(force, torque, *names)
        if duration:
            steps, share = wrench_steps(duration, self._physics_dt())
            self._wrenches = self._wrenches + ((body, force, torque, steps, share),)
        else:
            self._apply_impulse(body, force, torque)
        self._record_disturbance(force, torque, duration, body)

    def apply_impulse(self, linear, angular=None) -> None:
        """Push ``push_body`` now: a linear impulse (N·s, world ``(2,)`` planar or ``(3,)``)
        at its centre of mass and an angular impulse (N·m·s: planar a number,
        counter-clockwise; spatial ``(3,)``; default 0). The same as
        ``apply_wrench(linear, angular)`` (an impulse, delivered as the engine base does)."""
        self.apply_wrench(linear, angular)

    def _checked_disturbance_body(self, body: str | None) -> str:
        bodies = self.disturbance_bodies
        if not bodies:
            raise ValueError(f"{type(self).__name__} cannot be pushed: it declares no disturbance_bodies")
        if body is None:
            return bodies[0]
        if not isinstance(body, str) or body not in bodies:
            raise ValueError(f"unknown disturbance body {body!r}: {type(self).__name__} can push {list(bodies)}")
        return body

    def _checked_wrench(self, force, torque, force_name: str, torque_name: str) -> tuple[np.ndarray, np.ndarray]:
        """``(force, torque)`` as new float64 arrays of ``wrench_shape``'s sizes (torque
        ``None``: zeros; planar torque: a number or one-element sequence), or ``ValueError``."""
        n_force, n_torque = self.wrench_shape
        force = np.array(check_vector(force_name, force, n_force))
        if torque is None:
            torque = np.zeros(n_torque)
        elif n_torque == 1 and np.ndim(torque) == 0:
            torque = np.array([check_value(torque_name, torque)])
        else:
            torque = np.array(check_vector(torque_name, torque, n_torque))
        return force, torque

    def _wrench_step(self) -> dict[str, tuple[np.ndarray, np.ndarray]]:
        """The one place that sums the pushes: ``body -> (force N, torque N·m)`` of the
        active wrenches for the coming physics step; each then has one step less (the
        finished ones are dropped). The engine base calls it on every physics step while
        ``_wrenches`` is not empty and applies the result."""
        sums: dict[str, tuple[np.ndarray, np.ndarray]] = {}
        remaining = []
        for wrench in self._wrenches:
            body, force, torque, steps, share = wrench
            if steps > 1:
                remaining.append((body, force, torque, steps - 1, share))
            elif share != 1.0:
                force, torque = force * share, torque * share
            if body in sums:
                total = sums[body]
                sums[body] = (total[0] + force, total[1] + torque)
            else:
                sums[body] = (force, torque)
        self._wrenches = tuple(remaining)
        return sums

    def _physics_dt(self) -> float:
        """The engine's physics step, s (a push's duration is counted in them)."""
        raise NotImplementedError

    def _apply_impulse(self, body: str, linear: np.ndarray, angular: np.ndarray) -> None:
        """Deliver a checked impulse (N·s, N·m·s, ``wrench_shape``'s sizes) to ``body``."""
        raise NotImplementedError

    def _record_disturbance(self, force: np.ndarray, torque: np.ndarray, duration: float | None, body: str) -> None:
        """Called after every accepted :meth:`apply_wrench` with its checked arguments (a
        copy that replays the episode records them)."""

    # ------------------------------------------------------------------ helpers
    def _check_action(self, action) -> np.ndarray:
        """``action`` as a new float64 array clipped to the bounds. Accepted: exactly the
        action space's shape ``(n,)`` (an array, list or tuple of n numbers, as
        ``Box.contains``), a real dtype (float or int; not bool, complex, str or object),
        finite values; anything else raises ``ValueError``."""
        if type(action) is not np.ndarray:
            try:
                action = np.asarray(action)
            except (TypeError, ValueError):
                action = np.asarray(None)
        space = self.action_space
        bounds = self.__dict__.get("_action_clip")
        if bounds is None or bounds[0] is not space:  # once per space: see _action_clip_bounds
            bounds = self._action_clip = _action_clip_bounds(space)
        if action.shape != bounds[1] or action.dtype.kind not in "fiu":
            raise ValueError(
                f"action must be a real-valued array of shape {self.action_space.shape} ({', '.join(self.action_names)}), "
                f"float or int dtype, got {type(action).__name__} of shape {action.shape} and dtype {action.dtype}"
            )
        values = action.tolist()
        # the sum of the entries as Python floats is finite when they all are (an
        # overflowing sum of huge finite ones is told apart by the exact test)
        if not math.isfinite(sum(values)) and not np.isfinite(action).all():
            raise ValueError(f"action must be finite, got {action}")
        # within the band every bound contains (the common case) the clip changes nothing:
        # the action's float64 copy, the same floats (tests/test_fast_paths.py)
        if bounds[4] <= min(values) and max(values) <= bounds[5]:
            return action.astype(_FLOAT64)
        # np.minimum(np.maximum(action, low, dtype=float64), high) as NumPy's clip ufunc: the
        # same values for finite actions and nonzero bounds, a new float64 array, in one call
        # (tests/test_fast_paths.py); float64 bounds spare the ufunc a cast of each, and a
        # float64 action needs no dtype argument
        if action.dtype is _FLOAT64:
            return _clip(action, bounds[2], bounds[3])
        return _clip(action, bounds[2], bounds[3], dtype=_FLOAT64)

    def _info(self, state: np.ndarray, reward_terms: Mapping[str, float]) -> dict[str, Any]:
        metrics = self._metrics(state)
        if type(metrics) is not Metrics:  # an env's Metrics is taken as it is
            if Deferred in map(type, metrics.values()):
                metrics = Metrics(metrics)  # every value a float when first read (Metrics._fill)
            else:
                metrics = {k: float(v) for k, v in metrics.items()}
        if self._held_success:
            held_time = self._held_steps * self.control_period
            dict.__setitem__(metrics, "held_time", held_time)  # a Metrics stays unfilled
            success = self._held_now and held_time >= self._success_window - 1e-9
        else:
            success = bool(self._is_success(state))
        return {
            # a float64 state's copy is np.array(state, dtype=np.float64) at half its cost (an
            # equal dtype that is not NumPy's float64 singleton takes the other, equal, path)
            "state": state.copy() if state.dtype is _FLOAT64 else np.array(state, dtype=np.float64),
            "time": self.time,
            "reward_terms": dict(reward_terms),
            "metrics": metrics,
            "is_success": success,
        }

    # ------------------------------------------------------------------ success held over a window
    #: whether ``info["is_success"]`` is the task held over a window (``task.success == "held"``)
    _held_success: bool = False
    #: under ``"held"``: whether the tolerance holds at this step, and for how many steps it
    #: has held without a break (0 on the step it starts holding)
    _held_now: bool = False
    _held_steps: int = 0
    #: seconds the tolerance must hold (``task.success_window`` or the system's default)
    _success_window: float = 0.0

    def _configure_success(self) -> None:
        """Read ``task.success`` and ``task.success_window`` (at construction and whenever
        the task changes); ``ValueError`` for ``"held"`` on a system that defines no held
        tolerance."""
        task = self.__dict__.get("task")
        self._held_success = isinstance(task, ModelTask) and task.success == "held"
        if not self._held_success:
            return
        if type(self)._task_held is UActEnv._task_held:
            raise ValueError(f"parameter 'success' = 'held' is not defined for {type(self).__name__} "
                             f"(it has no held tolerance); use 'step'")
        window = task.success_window
        self._success_window = self._default_success_window() if window is None else window

    def _track_hold(self, state: np.ndarray, start: bool) -> None:
        """Advance the held-tolerance clock to this step (``start``: the episode's first)."""
        held = bool(self._task_held(state))
        self._held_steps = self._held_steps + 1 if held and self._held_now and not start else 0
        self._held_now = held

    def _task_held(self, state: np.ndarray) -> bool:
        """Under ``success="held"``: whether the task's tolerance holds at this step (called
        once per step, in order, so it may keep running measurements); systems define it."""
        raise NotImplementedError

    def _default_success_window(self) -> float:
        """Seconds the tolerance must hold when ``task.success_window`` is ``None``."""
        return 1.0

    # ------------------------------------------------------------------ copies and rollback
    #: the info of the last step (or reset) whose state, observation and reward were finite
    _last_info: dict[str, Any] | None = None
    #: the state array of the step in progress, while its hooks run (``None`` otherwise; see :func:`per_state`)
    _step_state: np.ndarray | None = None
    #: the keys of ``info["reward_terms"]`` (the reward's terms), found at reset
    _reward_names: tuple[str, ...] = ()
    #: attributes of rendering, never copied (a copy renders anew, lazily)
    _transient_attributes: ClassVar[tuple[str, ...]] = ()

    def __getstate__(self) -> dict[str, Any]:
        """What ``pickle`` and ``copy.deepcopy`` keep of the env: everything that the rest of
        the episode depends on (simulator state with the engine's internal memory, time, step
        count, params, task attributes, random generator, last observation), so that a copy
        continues the episode bit-identically; not the renderer. (Replaces EzPickle's
        "call the constructor again", which gave a fresh, un-reset env.)"""
        state = self.__dict__.copy()
        for name in self._transient_attributes:
            state.pop(name, None)
        self._capture_sim(state)
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        if set(state) == {"_ezpickle_args", "_ezpickle_kwargs"}:  # pickled by an earlier version: a fresh env
            EzPickle.__setstate__(self, state)
            return
        self.__dict__.update(state)
        for name in self._transient_attributes:
            self.__dict__[name] = None
        self._restore_sim_copy()

    def _backup(self, in_place: bool) -> tuple[dict[str, Any], Any, Any]:
        """What :meth:`_restore` needs to undo a failed reset (attributes are replaced, not
        changed in place, by a reset, except the random generator and the engine's data)."""
        rng = self.__dict__.get("_np_random")
        sim = self._backup_sim() if in_place else None  # a rebuilt scene leaves the old one as it was
        return self.__dict__.copy(), None if rng is None else rng.bit_generator.state, sim

    def _restore(self, backup: tuple[dict[str, Any], Any, Any]) -> None:
        saved, rng_state, sim = backup
        abandoned = self.__dict__.copy()
        self.__dict__.clear()
        self.__dict__.update(saved)
        if rng_state is not None:
            saved["_np_random"].bit_generator.state = rng_state
        self._restore_sim(sim, abandoned)

    def _reset_option_names(self) -> tuple[str, ...]:
        return ("params", "task", "state")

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

    def _capture_sim(self, state: dict[str, Any]) -> None:
        """Make ``state`` (a copy of ``__dict__``) picklable: replace the simulator objects by
        what :meth:`_restore_sim_copy` rebuilds them from, with everything the engine keeps
        between steps (solver warm starts, contact caches)."""

    def _restore_sim_copy(self) -> None:
        """Rebuild the simulator of a copy from what :meth:`_capture_sim` kept."""

    def _backup_sim(self) -> Any:
        """What :meth:`_restore_sim` needs to undo a failed reset's changes made in place."""
        return None

    def _restore_sim(self, backup: Any, abandoned: Mapping[str, Any]) -> None:
        """Undo a failed reset's in-place changes to the simulator; ``abandoned`` is the
        ``__dict__`` the failed reset left (its new objects are dropped)."""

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


def all_finite(array: np.ndarray) -> bool:
    """Whether every entry of ``array`` is finite. It sums the values as Python floats: a
    NaN or infinite entry makes the sum non-finite, so a finite sum means every entry is
    (at a fifth of ``np.isfinite(array).all()``'s time); float32 values cannot overflow
    it (|x| < 3.5e38), and a non-finite float64 sum is told apart by the exact test."""
    if math.isfinite(sum(array.tolist())):
        return True
    return array.dtype.itemsize > 4 and bool(np.isfinite(array).all())


def _action_clip_bounds(space: gym.spaces.Box) -> tuple:
    """What :meth:`UActEnv._check_action` keeps of an action space: ``(space, shape, low,
    high, band_low, band_high)``, the float32 bounds as float64 (exact) and the band every
    component's bounds contain, as Python floats (the largest low, the smallest high). A
    value in the band is inside every bound, so the clip leaves it as it is. The band is
    empty (inf, -inf) unless zero lies strictly inside it (so no bound is a signed zero,
    whose clip is not taken for granted)."""
    low, high = space.low.astype(np.float64), space.high.astype(np.float64)
    band_low, band_high = float(low.max()), float(high.min())
    if not band_low < 0.0 < band_high:
        band_low, band_high = math.inf, -math.inf
    return space, space.shape, low, high, band_low, band_high


def wrench_steps(duration: float, dt: float) -> tuple[int, float]:
    """``(steps, share)``: the physics steps of ``dt`` s that a push of ``duration`` s
    (> 0) spans, and the share of the last one in (0, 1] (force × duration is delivered
    exactly); a duration within 1e-6 (relative) of a whole number of steps is that many."""
    ratio = duration / dt
    whole = round(ratio)
    if whole >= 1 and abs(ratio - whole) <= 1e-6 * whole:
        return whole, 1.0
    steps = max(1, math.ceil(ratio))
    return steps, ratio - (steps - 1)


def per_state(method: Callable[[Any, np.ndarray], Any]) -> Callable[[Any, np.ndarray], Any]:
    """Decorator for an env method ``f(self, state)`` that derives quantities from one state:
    within a step, the observation, reward, metrics, failure and success hooks all receive the
    same state array, so the result is kept for that array (the last one only) and reused
    while its values and ``self.params`` are unchanged. A new array — the next step's, or a
    copy — is always recomputed, so the method may also read the simulator the state was
    just read from. Its result must not be modified by callers (return floats or tuples).

    Within :meth:`UActEnv.step`, the step's own state array (``_step_state``: made by the
    step, handed to no one but the hooks, which never change it) is trusted as it is: its
    result is kept without its bytes and reused without comparing them, for that step only."""
    attr = f"_per_state_{method.__name__}"

    @functools.wraps(method)
    def cached(self, state: np.ndarray) -> Any:
        attributes = self.__dict__
        hit = attributes.get(attr)
        stepping = attributes.get("_step_state") is state
        if hit is not None and hit[0] is state and (stepping or (hit[1] is not None and hit[2] is self.params
                                                                 and hit[1] == state.tobytes())):
            return hit[3]
        value = method(self, state)
        # holding the array keeps its id unique; no bytes: valid within its step only
        attributes[attr] = (state, None if stepping else state.tobytes(), self.params, value)
        return value

    return cached


def check_render_size(value: Any) -> tuple[int, int]:
    """``(width, height)`` in pixels: two integers in [1, MAX_RENDER_SIDE], else ``ValueError``."""
    if isinstance(value, (str, bytes, Mapping)) or np.ndim(value) != 1 or len(value) != 2:
        raise ValueError(f"parameter 'render_size' must be (width, height) in pixels, got {value!r}")
    side = Bound(1, MAX_RENDER_SIDE, low_open=False, high_open=False)
    return check_int("render_size", value[0], side), check_int("render_size", value[1], side)


__all__ = ["UActEnv", "per_state", "check_choice", "check_value", "Bound", "POSITIVE", "OBSERVATION_DTYPE"]
