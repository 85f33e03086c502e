"""Measure what a system's benchmark spec is set from: the reference controller's nominal
costs (the effort and smoothness normalizers are twice them) and, with ``--push``, the
impulse where its success falls below 50 % (the push axis's ``push_max``).

    python -m uact_gym.benchmark.calibrate UAct/HeavyTop-v1 --episodes 10 --push 0.1,0.2,0.4,0.8

Prints the nominal means (success, task error, time to success, effort, peak, smoothness),
the normalizers the spec's rule gives, and the success at each push magnitude tried. The
episodes run through ``uact_gym.execution`` (``--workers``) on the benchmark's seeds.
"""

from __future__ import annotations

import argparse
import math
import sys

import numpy as np

from uact_gym.benchmark.protocol import BenchmarkUnit, probe, run_benchmark_unit
from uact_gym.benchmark.scores import COSTS
from uact_gym.benchmark.specs import PUSH_RATE


def one_figure(value: float) -> float:
    """``value`` rounded to one significant figure (0 stays 0)."""
    if value == 0 or not math.isfinite(value):
        return value
    return float(f"{value:.0e}")


def measure(env_id: str, episodes: int, seed: int, pushes: list[float], workers: int | None, push_rate: float
            ) -> tuple[dict[str, float], dict[float, float]]:
    """``(nominal cost means with "success", {push magnitude: success})`` of the reference."""
    from uact_gym.execution import plan_episode_units, run_units

    spec, _, bound = probe(env_id)
    seeds = range(seed, seed + episodes)
    reduction = spec.task_error_reduction
    units = [BenchmarkUnit(u, None, bound, spec.task_error, reduction=reduction)
             for u in plan_episode_units(env_id, ["analytic"], seeds, workers=workers)]
    for magnitude in pushes:
        wrapper = {"uact_gym.wrappers.RandomPushes": {"magnitude": magnitude, "rate": push_rate}}
        units += [BenchmarkUnit(u, None, bound, spec.task_error, reduction=reduction)
                  for u in plan_episode_units(env_id, ["analytic"], seeds, workers=workers, wrapper=wrapper,
                                              tag=magnitude)]
    report = run_units(units, run_benchmark_unit, workers=workers, label=f"{env_id}: calibration").raise_for_failures()
    nominal, pushed = [], {}
    for unit, outcomes in zip(units, report.results):
        if unit.episodes.tag is None:
            nominal += outcomes
        else:
            pushed.setdefault(unit.episodes.tag, []).extend(outcomes)
    means = {"success": float(np.mean([o.success for o in nominal]))}
    for name in COSTS:
        values = np.array([getattr(o, name) for o in nominal], dtype=np.float64)
        means[name] = float(np.mean(values[np.isfinite(values)])) if np.isfinite(values).any() else math.nan
    return means, {m: float(np.mean([o.success for o in eps])) for m, eps in pushed.items()}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("env_id")
    parser.add_argument("--episodes", type=int, default=10)
    parser.add_argument("--seed", type=int, default=1000)
    parser.add_argument("--push", default="", help="push magnitudes to try, N·s, comma-separated")
    parser.add_argument("--push-rate", type=float, default=None, help=f"pushes per second (default: the spec's, "
                                                                      f"else {PUSH_RATE})")
    parser.add_argument("--workers", type=int, default=None)
    args = parser.parse_args(argv)
    try:
        pushes = [float(v) for v in args.push.split(",") if v.strip()]
        spec = probe(args.env_id)[0]
        rate = args.push_rate or spec.push_rate
        means, pushed = measure(args.env_id, args.episodes, args.seed, pushes, args.workers, rate)
    except ValueError as error:
        parser.exit(2, f"{parser.prog}: {' '.join(str(error).split())}\n")
    print(f"{args.env_id}: reference controller, {args.episodes} nominal episodes")
    for name, value in means.items():
        print(f"  {name:16s} {value:.4g}")
    print(f"  suggested normalizers: effort {one_figure(2 * means['effort']):g} s, "
          f"smoothness {one_figure(2 * means['smoothness']):g} (twice the reference's)")
    for magnitude, success in pushed.items():
        print(f"  push {magnitude:g} N·s at {rate:g}/s: success {100 * success:.0f} %")
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
