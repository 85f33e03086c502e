"""Planning and running the benchmark through the parallel layer (``uact_gym.execution``).

    result = run_benchmark("UAct/HeavyTop-v1", ["analytic", "ppo"], workers=2)

Two rounds of ``run_units``:

1. the nominal episodes of every policy (and of the reference controller, which sets the
   observation-noise scale, when it is not among the policies);
2. every other (axis, level, parameter) cell of every policy, one unit per cell.

Every cell uses the same seeds ``seed … seed + episodes − 1`` (paired across policies,
levels and axes). Units are :class:`BenchmarkUnit` s: an ``EpisodeUnit`` (data) plus what
the worker needs to reduce each episode to an ``Outcome``, so only a few numbers per
episode travel back. Seeds are part of the plan, so the outcomes are identical on every
backend and worker count (only the timings differ).
"""

from __future__ import annotations

import dataclasses
import time
from typing import Any, Callable, Sequence

import numpy as np

from uact_gym.benchmark import axes as axes_module
from uact_gym.benchmark.axes import AXES, AXIS, Cell, Context
from uact_gym.benchmark.scores import Outcome, episode_outcome
from uact_gym.benchmark.specs import BenchmarkSpec, spec_for

#: the label of reference-controller episodes run only to calibrate the observation noise
CALIBRATION_LABEL = "analytic (calibration)"

#: most episodes in one unit (as ``plan_episode_units``)
MAX_EPISODES_PER_UNIT = 25


@dataclasses.dataclass(frozen=True)
class BenchmarkUnit:
    """One unit of the benchmark: ``episodes`` (an ``EpisodeUnit``) and its ``cell``
    (``None``: nominal), reduced by the worker with ``bound`` (the action bound) and the
    spec's ``task_error`` metric; ``keep_obs_range`` records the observations' extremes."""

    episodes: Any
    cell: Cell | None
    bound: tuple[float, ...]
    task_error: str
    keep_obs_range: bool = False
    reduction: str = "final"

    def describe(self) -> str:
        where = "nominal" if self.cell is None else f"{self.cell.axis}={self.cell.level:g}" + (
            f" ({self.cell.variant})" if self.cell.variant else "")
        return f"{self.episodes.describe()}, benchmark cell {where}"


def run_benchmark_unit(unit: BenchmarkUnit) -> list[Outcome]:
    """The unit's episodes (``run_episode_unit``), each reduced to an :class:`Outcome`."""
    from uact_gym.execution import run_episode_unit

    return [episode_outcome(e, unit.bound, unit.task_error, unit.keep_obs_range, unit.reduction)
            for e in run_episode_unit(unit.episodes)]


@dataclasses.dataclass
class BenchmarkResult:
    """Everything a scorecard is made of.

    Attributes:
        env_id, env_kwargs, labels (policy label -> policy argument), seeds, level_set.
        spec: the system's :class:`BenchmarkSpec`; ctx: the axes' :class:`Context`.
        nominal: label -> the nominal outcomes (seed order).
        cells: (label, axis, level, variant) -> outcomes; ``None`` where a unit failed.
        levels: axis -> its levels (applicable axes); not_applicable: axis -> why.
        failures: the ``UnitFailure`` s of both rounds.
        seconds: wall-clock of both rounds, s.
    """

    env_id: str
    env_kwargs: dict
    labels: dict[str, str]
    seeds: list[int]
    level_set: str
    spec: BenchmarkSpec
    ctx: Context
    nominal: dict[str, list[Outcome] | None]
    cells: dict[tuple[str, str, float, str | None], list[Outcome] | None]
    levels: dict[str, tuple[float, ...]]
    not_applicable: dict[str, str]
    failures: list[Any]
    seconds: float
    backend: str
    workers: int | None


def probe(env_id: str, env_kwargs: dict | None = None, spec: BenchmarkSpec | None = None
          ) -> tuple[BenchmarkSpec, Context, tuple[float, ...]]:
    """``(spec, context, action bound)`` of the env, made once; ``ValueError`` if the
    spec and the env disagree (a task-error metric the env does not report, encoder
    blocks not in its layout)."""
    import gymnasium as gym

    import uact_gym  # noqa: F401

    spec = spec or spec_for(env_id)
    env = gym.make(env_id, **(env_kwargs or {}))
    try:
        ctx = axes_module.context(env, spec)
        _, info = env.reset(seed=0)
        if spec.task_error not in info["metrics"]:
            raise ValueError(f"{env_id} reports no metric {spec.task_error!r} (the spec's task error); its metrics: "
                             f"{sorted(info['metrics'])}")
        for name in AXES:
            AXIS[name].not_applicable(ctx)  # raises where the spec names what the env lacks
        bound = tuple(float(b) for b in env.unwrapped.action_space.high)
    finally:
        env.close()
    return spec, ctx, bound


def plan_nominal(env_id: str, labels: dict[str, str], seeds: Sequence[int], bound, spec: BenchmarkSpec, *,
                 env_kwargs: dict | None = None, algo: str | None = None, workers: int | None = None
                 ) -> list[BenchmarkUnit]:
    """Round 1: every policy's nominal episodes, split across the workers (≤ 25 a unit),
    plus the reference controller's for calibration when it is not among them."""
    from uact_gym.execution import plan_episode_units

    policies = dict(labels)
    if "analytic" not in policies.values():
        policies[CALIBRATION_LABEL] = "analytic"
    units = []
    for label, policy in policies.items():
        for episodes in plan_episode_units(env_id, [policy], seeds, workers=workers, env_kwargs=env_kwargs,
                                           algo=algo, labels=[label]):
            units.append(BenchmarkUnit(episodes, None, tuple(bound), spec.task_error, policy == "analytic",
                                       spec.task_error_reduction))
    return units


def plan_cells(env_id: str, labels: dict[str, str], seeds: Sequence[int], bound, spec: BenchmarkSpec, ctx: Context,
               levels: dict[str, tuple[float, ...]], *, env_kwargs: dict | None = None, algo: str | None = None
               ) -> list[BenchmarkUnit]:
    """Round 2: one unit per (policy, cell) of every applicable axis's non-nominal levels
    (a cell of more than 25 episodes is split)."""
    from uact_gym.execution import plan_episode_units

    units = []
    for name, axis_levels in levels.items():
        axis = AXIS[name]
        for level in axis_levels:
            if level == axis.nominal:
                continue
            for cell in axis.cells(level, ctx):
                for label, policy in labels.items():
                    for episodes in plan_episode_units(env_id, [policy], seeds, episodes_per_unit=min(
                            len(seeds), MAX_EPISODES_PER_UNIT), env_kwargs=env_kwargs, algo=algo, labels=[label],
                            wrapper=cell.wrapper, reset_options=cell.reset_options):
                        units.append(BenchmarkUnit(episodes, cell, tuple(bound), spec.task_error,
                                                   reduction=spec.task_error_reduction))
    return units


def run_benchmark(env_id: str, policies: Sequence[str], *, labels: Sequence[str] | None = None, episodes: int | None = None,
                  seed: int = 0, level_set: str = "full", env_kwargs: dict | None = None, algo: str | None = None,
                  workers: int | None = None, backend: str = "loky", address: str | None = None,
                  progress: bool | Callable[[int, int], None] = True, spec: BenchmarkSpec | None = None
                  ) -> BenchmarkResult:
    """Run the whole protocol (module docstring) for ``policies`` on ``env_id``.

    ``episodes``: per level (default: the spec's); ``labels``: the policies' names
    (default ``cli.unique_labels``); ``spec``: another spec than the system table's (tests).
    A failed unit does not stop the run: its cell is ``None`` and the failure is listed."""
    from uact_gym.evaluation.cli import unique_labels
    from uact_gym.execution import run_units

    if level_set not in axes_module.LEVEL_SETS:
        raise ValueError(f"unknown level set {level_set!r}; use one of {axes_module.LEVEL_SETS}")
    policies = list(policies)
    names = list(labels) if labels is not None else unique_labels(policies)
    if len(names) != len(policies) or len(set(names)) != len(names) or CALIBRATION_LABEL in names:
        raise ValueError(f"policy labels must be unique, one per policy, and not {CALIBRATION_LABEL!r}; got {names}")
    label_of = dict(zip(names, policies))
    spec, ctx, bound = probe(env_id, env_kwargs, spec)
    n = spec.episodes if episodes is None else episodes
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise ValueError(f"episodes must be a positive integer, got {n!r}")
    seeds = list(range(seed, seed + n))
    levels, not_applicable = {}, {}
    for name in AXES:
        why = AXIS[name].not_applicable(ctx)
        if why is None:
            levels[name] = AXIS[name].levels(ctx, level_set)
        else:
            not_applicable[name] = why

    def run(units, label):
        return run_units(units, run_benchmark_unit, backend=backend, workers=workers, address=address,
                         progress=progress, label=label)

    tic = time.perf_counter()
    first = plan_nominal(env_id, label_of, seeds, bound, spec, env_kwargs=env_kwargs, algo=algo, workers=workers)
    report1 = run(first, f"{env_id}: nominal episodes")
    nominal: dict[str, list[Outcome] | None] = {}
    for unit, outcomes in zip(first, report1.results):
        label = unit.episodes.label
        if outcomes is None or nominal.get(label, []) is None:
            nominal[label] = None
        else:
            nominal[label] = nominal.get(label, []) + outcomes
    reference_label = names[policies.index("analytic")] if "analytic" in policies else CALIBRATION_LABEL
    reference = nominal.get(reference_label)
    failures = list(report1.failures)
    if "obs_noise" in levels:
        if reference is None:
            not_applicable["obs_noise"] = "the reference controller's nominal episodes failed (no noise scale)"
            levels.pop("obs_noise")
        else:
            low = np.min([o.obs_low for o in reference], axis=0)
            high = np.max([o.obs_high for o in reference], axis=0)
            ctx.obs_scale = axes_module.observation_scale(ctx, low, high)
    nominal.pop(CALIBRATION_LABEL, None)
    second = plan_cells(env_id, label_of, seeds, bound, spec, ctx, levels, env_kwargs=env_kwargs, algo=algo)
    report2 = run(second, f"{env_id}: benchmark cells")
    failures += report2.failures
    cells: dict[tuple[str, str, float, str | None], list[Outcome] | None] = {}
    for unit, outcomes in zip(second, report2.results):
        key = (unit.episodes.label, unit.cell.axis, unit.cell.level, unit.cell.variant)
        if outcomes is None or cells.get(key, []) is None:
            cells[key] = None
        else:
            cells[key] = cells.get(key, []) + outcomes
    return BenchmarkResult(env_id=env_id, env_kwargs=dict(env_kwargs or {}), labels=label_of, seeds=seeds,
                           level_set=level_set, spec=spec, ctx=ctx, nominal=nominal, cells=cells, levels=levels,
                           not_applicable=not_applicable, failures=failures, seconds=time.perf_counter() - tic,
                           backend=report2.backend, workers=report2.workers)


__all__ = ["BenchmarkResult", "BenchmarkUnit", "CALIBRATION_LABEL", "plan_cells", "plan_nominal", "probe",
           "run_benchmark", "run_benchmark_unit"]
