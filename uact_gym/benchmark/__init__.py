"""The benchmark protocol: success, a performance score and a robustness score on standard
axes, for any policy on any uact_gym env (``docs/benchmark.md``).

    uact-eval UAct/HeavyTop-v1 --benchmark --policy analytic --policy ppo --workers 2

Modules, one job each: :mod:`~uact_gym.benchmark.specs` (per-system data, named by the
system table), :mod:`~uact_gym.benchmark.axes` (the axes and their levels),
:mod:`~uact_gym.benchmark.scores` (costs, performance, intervals, breaking points),
:mod:`~uact_gym.benchmark.protocol` (planning and running through ``uact_gym.execution``),
:mod:`~uact_gym.benchmark.scorecard` (``scorecard.json`` / ``.md``),
:mod:`~uact_gym.benchmark.figure` (success vs level), :mod:`~uact_gym.benchmark.leaderboard`
(the README's table from scorecards), :mod:`~uact_gym.benchmark.calibrate` (measuring a
spec's normalizers and push range).
"""

from uact_gym.benchmark.axes import AXES
from uact_gym.benchmark.protocol import BenchmarkResult, run_benchmark
from uact_gym.benchmark.specs import BenchmarkSpec, Normalizers, spec_for

__all__ = ["AXES", "BenchmarkResult", "BenchmarkSpec", "Normalizers", "run_benchmark", "spec_for"]
