"""Episode batches as units of work: a plan of data, and the function that runs one.

    from uact_gym.execution import episodes_of, plan_episode_units, run_episode_unit, run_units
    units = plan_episode_units("UAct/CartPendulumSync-v0", ["analytic", "runs/ppo/model.zip"],
                               seeds=range(100), workers=2)
    report = run_units(units, run_episode_unit, workers=2)        # or backend="ray"
    episodes = episodes_of(report.raise_for_failures())          # plan order: policy, then seed

A unit is plain data — env id and kwargs, policy name or path (and SB3 algorithm), its
seeds, and optionally a perturbation: a wrapper spec in rl-zoo3's ``env_wrapper`` format
(``"uact_gym.wrappers.ObservationNoise"``, ``{"uact_gym.wrappers.ActionNoise": {"std":
0.05}}`` or a list of them), a module-level function ``env -> env``, a robustness-sweep
axis with its value (``uact_gym.evaluation.sweep.Sweep``), and reset options — so it
pickles to a process or a Ray node and re-runs anywhere. Each episode's seed is in the
unit, so the episodes do not depend on how the plan was split or which worker ran it:
they are bit-identical to ``uact_gym.evaluation.cli.evaluate`` with the same seeds (only
the wall-clock ``seconds_per_action`` differs).
"""

from __future__ import annotations

import dataclasses
import importlib
import math
from typing import Any, Callable, Iterable, Sequence

WrapperSpec = Any  # None | str | {str: kwargs} | list of those | module-level callable env -> env


@dataclasses.dataclass(frozen=True)
class EpisodeUnit:
    """Episodes of one policy on one env configuration, one per seed.

    Attributes:
        env_id: a registered Gymnasium id.
        policy: ``"analytic"``, a shipped agent's algorithm (``"ppo"``) or a path to an
            SB3 ``.zip`` (see ``uact_gym.evaluation.policies.load_policy``).
        seeds: the episodes' reset seeds, in order.
        env_kwargs: ``gymnasium.make`` keyword arguments.
        algo: SB3 algorithm of a ``.zip`` policy (``None``: read from the file).
        label: the policy's name in the episodes (``Episode.policy_name``).
        wrapper: perturbation wrappers (see the module docstring), applied after the policy
            is built on the nominal env, so a reference controller keeps its nominal model.
        sweep: ``(Sweep, value)``: a robustness-sweep axis and the level of this unit.
        reset_options: options for every ``reset`` (merged over a parameter sweep's).
        tag: free data carried along for the caller (e.g. which table cell this is).
    """

    env_id: str
    policy: str
    seeds: tuple[int, ...]
    env_kwargs: dict = dataclasses.field(default_factory=dict)
    algo: str | None = None
    label: str | None = None
    wrapper: WrapperSpec = None
    sweep: tuple[Any, float] | None = None
    reset_options: dict | None = None
    tag: Any = None

    def describe(self) -> str:
        seeds = _seed_text(self.seeds)
        extra = f", sweep {self.sweep[0].kind}{':' + self.sweep[0].name if self.sweep[0].name else ''}={self.sweep[1]}" if self.sweep else ""
        wrap = f", wrapper {_wrapper_text(self.wrapper)}" if self.wrapper is not None else ""
        kwargs = f", env_kwargs {self.env_kwargs}" if self.env_kwargs else ""
        return f"env {self.env_id}, policy {self.policy}, seeds {seeds}{kwargs}{extra}{wrap}"


def _seed_text(seeds: Sequence[int]) -> str:
    seeds = list(seeds)
    if len(seeds) > 2 and seeds == list(range(seeds[0], seeds[0] + len(seeds))):
        return f"{seeds[0]}..{seeds[-1]}"
    return ", ".join(str(s) for s in seeds)


def _wrapper_text(spec: WrapperSpec) -> str:
    return getattr(spec, "__qualname__", None) or str(spec)


def _check_wrapper(spec: WrapperSpec) -> None:
    """A wrapper must be data or a function importable by name (no lambdas, no closures)."""
    if spec is None or isinstance(spec, (str, dict)):
        return
    if isinstance(spec, list):
        for item in spec:
            if not isinstance(item, (str, dict)):
                raise ValueError(f"wrapper list items must be 'module.Class' or {{'module.Class': kwargs}}, got {item!r}")
        return
    if callable(spec):
        name = getattr(spec, "__qualname__", "")
        if not name or "<lambda>" in name or "<locals>" in name:
            raise ValueError(f"wrapper {spec!r} is a lambda or closure; give a module-level function, a wrapper "
                             "class path ('uact_gym.wrappers.ActionNoise') or {'module.Class': kwargs}")
        return
    raise ValueError(f"wrapper must be None, 'module.Class', {{'module.Class': kwargs}}, a list of them or a "
                     f"module-level function; got {spec!r}")


def build_wrapper(spec: WrapperSpec) -> Callable[[Any], Any]:
    """The function ``env -> wrapped env`` that ``spec`` describes (see the module docstring)."""
    _check_wrapper(spec)
    if callable(spec) and not isinstance(spec, (str, dict, list)):
        return spec
    items = [] if spec is None else (spec if isinstance(spec, list) else [spec])
    layers = []
    for item in items:
        name, kwargs = (item, {}) if isinstance(item, str) else next(iter(item.items()))
        module, _, attr = name.rpartition(".")
        if not module:
            raise ValueError(f"wrapper {name!r} must be a dotted path such as 'uact_gym.wrappers.ActionNoise'")
        try:
            layers.append((getattr(importlib.import_module(module), attr), dict(kwargs or {})))
        except (ImportError, AttributeError) as error:
            raise ValueError(f"cannot import wrapper {name!r}: {error}") from None

    def wrap(env):
        for cls, kwargs in layers:
            env = cls(env, **kwargs)
        return env

    return wrap


def plan_episode_units(
    env_id: str,
    policies: Sequence[str] | str,
    seeds: Iterable[int],
    *,
    episodes_per_unit: int | None = None,
    workers: int | None = None,
    env_kwargs: dict | None = None,
    algo: str | None = None,
    labels: Sequence[str] | None = None,
    wrapper: WrapperSpec = None,
    sweep: tuple[Any, float] | None = None,
    reset_options: dict | None = None,
    tag: Any = None,
) -> list[EpisodeUnit]:
    """Split every policy's ``seeds`` into consecutive units, policy by policy.

    ``episodes_per_unit`` (default: chosen from ``workers``, the cores by default, so the
    units of one policy are a multiple of the workers and hold at most 25 episodes each).
    ``labels``: one name per policy (default: ``cli.policy_label`` of each).
    """
    from uact_gym.evaluation.cli import policy_label
    from uact_gym.execution.runner import default_workers

    policies = [policies] if isinstance(policies, str) else list(policies)
    seeds = [int(s) for s in seeds]
    if not policies:
        raise ValueError("no policies to evaluate")
    if not seeds:
        raise ValueError("no seeds: an evaluation needs at least one episode")
    if labels is not None and len(labels) != len(policies):
        raise ValueError(f"{len(labels)} labels for {len(policies)} policies")
    _check_wrapper(wrapper)
    if episodes_per_unit is None:
        n_workers = workers or default_workers()
        n_units = n_workers * math.ceil(len(seeds) / (25 * n_workers))
        episodes_per_unit = math.ceil(len(seeds) / n_units)
    if isinstance(episodes_per_unit, bool) or not isinstance(episodes_per_unit, int) or episodes_per_unit < 1:
        raise ValueError(f"episodes_per_unit must be a positive integer, got {episodes_per_unit!r}")
    units = []
    for i, policy in enumerate(policies):
        label = labels[i] if labels is not None else policy_label(policy)
        for start in range(0, len(seeds), episodes_per_unit):
            units.append(EpisodeUnit(env_id, policy, tuple(seeds[start:start + episodes_per_unit]),
                                     dict(env_kwargs or {}), algo, label, wrapper, sweep, reset_options, tag))
    return units


def run_episode_unit(unit: EpisodeUnit) -> list:
    """Run the unit's episodes with ``run_episode``; returns ``list[Episode]`` in seed order.

    One env and one policy serve all the unit's seeds, as in ``cli.evaluate``: the policy
    is built on the nominal env, then the perturbation wrappers go on.
    """
    import gymnasium as gym

    import uact_gym  # noqa: F401  (registers the ids in a fresh worker)
    from uact_gym.evaluation.policies import load_policy
    from uact_gym.evaluation.rollout import run_episode

    env = gym.make(unit.env_id, **unit.env_kwargs)
    try:
        policy = load_policy(unit.policy, env, algo=unit.algo)
        reset_options = unit.reset_options
        if unit.sweep is not None:
            axis, value = unit.sweep
            swept = axis.reset_options(value, env.unwrapped.nominal_params)
            reset_options = {**(swept or {}), **(reset_options or {})} or None
            env = axis.wrapper(value)(env)
        env = build_wrapper(unit.wrapper)(env)
        label = unit.label or unit.policy
        return [run_episode(env, policy, seed=seed, policy_name=label, env_id=unit.env_id, reset_options=reset_options)
                for seed in unit.seeds]
    finally:
        env.close()


def episodes_of(report) -> list:
    """All episodes of a :class:`RunReport` of episode units, flattened in plan order
    (failed units contribute none)."""
    return [episode for result in report.results if result is not None for episode in result]
