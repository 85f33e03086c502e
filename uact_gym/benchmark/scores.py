"""The benchmark's numbers: what an episode costs, its performance score, success rates with
confidence intervals, the robustness score and an axis's breaking point.

Per episode (:func:`episode_outcome`, from a recorded ``Episode``):

=====================  ==================================================================
``success``            ``info["is_success"]`` at the last step: for a ``-v1`` id the
                       task's tolerance held over its final window
``time_to_success``    s: the episode's end time minus ``info["metrics"]["held_time"]`` at
                       the end (from when the tolerance held for good); NaN when the
                       episode failed or the env records no ``held_time`` (``-v0`` ids)
``task_error``         |the spec's task-error metric| at the last step, or its largest |value|
                       over the episode when the spec says ``"max"`` (a tracking task)
``effort``             s: Σₖ meanⱼ |aₖⱼ| / boundⱼ · control period, the action integrated
                       over the episode relative to its bound
``peak``               maxₖⱼ |aₖⱼ| / boundⱼ ∈ [0, 1]
``smoothness``         meanₖ meanⱼ |aₖⱼ − aₖ₋₁ⱼ| / boundⱼ, per control period
=====================  ==================================================================

``a`` is the commanded action (the policy's, clipped to the bounds), the same under every
perturbation. Performance (RealAIGym's form): ``success · (1 − mean_i tanh(cᵢ / nᵢ))`` over
the finite costs cᵢ with the spec's normalizers nᵢ (a cost at its normalizer contributes
tanh(1) ≈ 0.76); a cost that is NaN (time to success on a ``-v0`` id) is left out of the
mean, and the scorecard says which costs entered.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any, Mapping, Sequence

import numpy as np

#: the costs of the performance score, in the order the scorecard lists them
COSTS = ("task_error", "time_to_success", "effort", "peak", "smoothness")

#: how the task-error metric is read from its series
TASK_ERROR_REDUCTIONS = ("final", "max")

#: below this success rate a level has broken the policy
BREAKING_SUCCESS = 0.5

#: resamples of a bootstrap interval, and its generator's fixed seed (intervals repeat)
BOOTSTRAP_RESAMPLES = 2000
BOOTSTRAP_SEED = 0


@dataclasses.dataclass(frozen=True)
class Outcome:
    """What one episode scored (see the module docstring for each cost).

    ``obs_low``/``obs_high``: per-entry extremes of its observations, ``(n_obs,)``, kept
    for the observation-noise calibration; ``seconds_per_action``: wall-clock of one
    ``predict``, s."""

    seed: int
    success: bool
    time_to_success: float
    task_error: float
    effort: float
    peak: float
    smoothness: float
    duration: float
    seconds_per_action: float
    obs_low: tuple[float, ...] = ()
    obs_high: tuple[float, ...] = ()

    def costs(self) -> dict[str, float]:
        return {name: getattr(self, name) for name in COSTS}


def episode_outcome(episode: Any, bound: Sequence[float], task_error: str, keep_obs_range: bool = False,
                    reduction: str = "final") -> Outcome:
    """The :class:`Outcome` of a recorded episode.

    Args:
        episode: a ``uact_gym.evaluation.rollout.Episode``.
        bound: the symmetric action bound, ``(n_act,)``, physical units.
        task_error: the metric (``info["metrics"]`` name) whose final |value| is the task error.
        keep_obs_range: also record the observations' per-entry extremes.
        reduction: ``"final"`` (|value| at the last step) or ``"max"`` (largest |value|).
    """
    bound = np.asarray(bound, dtype=np.float64)
    if bound.shape != (episode.actions.shape[1],) or not np.all(bound > 0):
        raise ValueError(f"action bound must be {episode.actions.shape[1]} positive numbers, got {bound}")
    if reduction not in TASK_ERROR_REDUCTIONS:
        raise ValueError(f"task-error reduction must be one of {TASK_ERROR_REDUCTIONS}, got {reduction!r}")
    if task_error not in episode.metrics:
        raise ValueError(f"task-error metric {task_error!r} is not among the episode's metrics {sorted(episode.metrics)}")
    relative = np.abs(episode.actions) / bound
    period = float(episode.times[1] - episode.times[0]) if len(episode.times) > 1 else 0.0
    steps = len(episode.actions)
    held = episode.metrics.get("held_time")
    time_to_success = math.nan
    if episode.success and held is not None and math.isfinite(held[-1]):
        time_to_success = float(episode.times[-1] - held[-1])
    low = high = ()
    if keep_obs_range:
        low, high = tuple(np.min(episode.observations, axis=0)), tuple(np.max(episode.observations, axis=0))
    return Outcome(
        seed=int(episode.seed),
        success=bool(episode.success),
        time_to_success=time_to_success,
        task_error=_reduced(episode.metrics[task_error], reduction),
        effort=float(np.sum(np.mean(relative, axis=1)) * period) if steps else 0.0,
        peak=float(np.max(relative)) if steps else 0.0,
        smoothness=float(np.mean(np.abs(np.diff(episode.actions, axis=0)) / bound)) if steps > 1 else 0.0,
        duration=float(episode.times[-1]),
        seconds_per_action=float(episode.seconds_per_action),
        obs_low=tuple(float(v) for v in low),
        obs_high=tuple(float(v) for v in high),
    )


def _reduced(series: np.ndarray, reduction: str) -> float:
    """|last finite value| or max |finite value| of a metric series (NaN if none is finite)."""
    finite = np.asarray(series, dtype=np.float64)
    finite = np.abs(finite[np.isfinite(finite)])
    if not len(finite):
        return math.nan
    return float(finite[-1] if reduction == "final" else np.max(finite))


def performance(success: bool, costs: Mapping[str, float], normalizers: Mapping[str, float]) -> float:
    """``success · (1 − mean tanh(cᵢ / nᵢ))`` over the finite costs (module docstring).

    ``ValueError`` for a cost without a positive, finite normalizer or a negative cost."""
    if not success:
        return 0.0
    terms = []
    for name, cost in costs.items():
        norm = normalizers.get(name)
        if norm is None or not (norm > 0 and math.isfinite(norm)):
            raise ValueError(f"cost {name!r} needs a positive, finite normalizer, got {norm!r}")
        if math.isnan(cost):
            continue
        if cost < 0:
            raise ValueError(f"cost {name!r} must be >= 0, got {cost}")
        terms.append(math.tanh(cost / norm))
    return 1.0 - (sum(terms) / len(terms) if terms else 0.0)


def costs_used(outcomes: Sequence[Outcome]) -> list[str]:
    """The costs that entered the score of at least one successful episode (finite there)."""
    return [name for name in COSTS if any(o.success and math.isfinite(getattr(o, name)) for o in outcomes)]


# ------------------------------------------------------------------ aggregates
def wilson_interval(successes: int, n: int, z: float = 1.959963984540054) -> tuple[float, float]:
    """The Wilson score interval (95 % by default) of a success rate ``successes / n``."""
    if n <= 0:
        raise ValueError(f"a success interval needs at least one episode, got n = {n}")
    if not 0 <= successes <= n:
        raise ValueError(f"successes must be in [0, {n}], got {successes}")
    p = successes / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return max(0.0, centre - half), min(1.0, centre + half)


def iqm(values: Sequence[float] | np.ndarray, axis: int | None = None) -> float | np.ndarray:
    """Interquartile mean: the mean after cutting the lowest and highest 25 % of the values
    (``scipy.stats.trim_mean(x, 0.25)``, rliable's IQM); ``axis``: of each row/column."""
    from scipy.stats import trim_mean

    x = np.asarray(values, dtype=np.float64)
    if x.size == 0:
        raise ValueError("the IQM of no values is undefined")
    if axis is None:
        return float(trim_mean(x.ravel(), 0.25))
    return trim_mean(x, 0.25, axis=axis)


def bootstrap_interval(values: Sequence[float], statistic=iqm, confidence: float = 0.95) -> tuple[float, float]:
    """Percentile bootstrap interval of ``statistic`` over ``values`` (a fixed generator:
    the same values give the same interval). ``statistic(samples, axis=1)`` reduces each
    resample (a row)."""
    x = np.asarray(values, dtype=np.float64)
    if len(x) == 0:
        raise ValueError("a bootstrap interval needs at least one value")
    rng = np.random.default_rng(BOOTSTRAP_SEED)
    stats = statistic(x[rng.integers(0, len(x), (BOOTSTRAP_RESAMPLES, len(x)))], axis=1)
    tail = (1 - confidence) / 2 * 100
    return float(np.percentile(stats, tail)), float(np.percentile(stats, 100 - tail))


def success_summary(successes: Sequence[bool]) -> dict[str, Any]:
    """``{"mean", "ci": [low, high] (Wilson 95 %), "n"}`` of a list of episode successes."""
    n, k = len(successes), int(sum(bool(s) for s in successes))
    low, high = wilson_interval(k, n)
    return {"mean": k / n, "ci": [low, high], "n": n}


def performance_summary(scores: Sequence[float]) -> dict[str, Any]:
    """``{"iqm", "ci": [low, high] (bootstrap 95 %), "mean", "n"}`` of episode scores."""
    low, high = bootstrap_interval(scores)
    return {"iqm": iqm(scores), "ci": [low, high], "mean": float(np.mean(scores)), "n": len(scores)}


# ------------------------------------------------------------------ robustness
def breaking_point(levels: Sequence[float], success: Sequence[float], nominal: float, two_sided: bool
                   ) -> float | None | dict[str, float | None]:
    """The first level, moving away from ``nominal``, whose success is below
    :data:`BREAKING_SUCCESS` (``None`` if none is).

    ``levels`` and ``success`` pair up (any order; ``nominal`` among the levels).
    A one-sided axis (noise, delay, push: the nominal is its smallest level) gives one
    level; a two-sided one (a factor around 1) gives ``{"below": ..., "above": ...}``, each
    direction searched on its own."""
    if len(levels) != len(success):
        raise ValueError(f"{len(levels)} levels but {len(success)} success rates")
    pairs = sorted(zip(levels, success))
    if nominal not in [lv for lv, _ in pairs]:
        raise ValueError(f"the nominal level {nominal} is not among the levels {sorted(levels)}")

    def first(ordered):
        for level, rate in ordered:
            if rate < BREAKING_SUCCESS:
                return level
        return None

    above = first([(lv, s) for lv, s in pairs if lv >= nominal])
    if not two_sided:
        if any(lv < nominal for lv, _ in pairs):
            raise ValueError(f"a one-sided axis has no level below its nominal {nominal}: {sorted(levels)}")
        return above
    below = first([(lv, s) for lv, s in reversed(pairs) if lv <= nominal])
    return {"below": below, "above": above}


def robustness(axis_success: Mapping[str, Sequence[float]]) -> float:
    """Mean over the axes of each axis's mean success over its levels (every applicable
    axis weighs the same, whatever its number of levels)."""
    if not axis_success:
        raise ValueError("a robustness score needs at least one applicable axis")
    return float(np.mean([np.mean(rates) for rates in axis_success.values()]))


__all__ = ["BREAKING_SUCCESS", "COSTS", "Outcome", "bootstrap_interval", "breaking_point", "costs_used",
           "episode_outcome", "iqm", "performance", "performance_summary", "robustness", "success_summary",
           "wilson_interval"]
