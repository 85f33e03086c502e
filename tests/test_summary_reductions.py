"""The evaluator's per-episode row and per-policy aggregate compute what their names say,
on an episode whose numbers are known (``uact_gym.evaluation.summary``)."""

import numpy as np
import pytest

from uact_gym.evaluation.rollout import Episode
from uact_gym.evaluation.summary import aggregate, episode_row, representative

SERIES = np.array([0.5, -3.0, 2.0, np.nan, -1.0])  # a NaN (a step without state) is skipped


def episode(seed=0, rewards=(1.0, 2.0, 0.5, -0.5), success=True, failure=None):
    n = len(rewards)
    return Episode(env_id="X-v0", policy_name="p", seed=seed, state_names=("a",), action_names=("f", "g"),
                   times=np.arange(n + 1) * 0.1, states=np.zeros((n + 1, 1)), observations=np.zeros((n + 1, 1)),
                   actions=np.array([[1.0, -4.0], [-2.5, 3.0], [0.5, 0.0], [2.0, -1.0]])[:n],
                   rewards=np.asarray(rewards, dtype=np.float64), metrics={"m": SERIES[: n + 1]}, reward_terms={},
                   success=success, failure=failure, terminated=failure is not None, seconds_per_action=2e-6)


@pytest.mark.parametrize("how, expected", [
    ("final", -1.0), ("max", 2.0), ("min", -3.0), ("mean", -1.5 / 4),
    ("final_abs", 1.0), ("max_abs", 3.0), ("mean_abs", 6.5 / 4),
])
def test_each_metric_reduction(how, expected):
    row = episode_row(episode(), {"m": how})
    assert row[f"m ({how})"] == pytest.approx(expected, rel=1e-15)


def test_row_has_return_steps_duration_peak_effort_and_timing():
    row = episode_row(episode(), {"m": ("max", "final")})
    assert row["return"] == 3.0 and row["steps"] == 4 and row["duration_s"] == pytest.approx(0.4)
    assert row["success"] is True and row["failure"] == ""
    assert (row["peak |f|"], row["peak |g|"]) == (2.5, 4.0)
    assert row["us_per_action"] == pytest.approx(2.0)
    assert (row["m (max)"], row["m (final)"]) == (2.0, -1.0)


def test_aggregate_is_mean_and_population_std_with_success_as_a_rate():
    rows = [episode_row(episode(seed=s, rewards=r, success=ok), {}) for s, r, ok in
            [(0, (1.0, 1.0, 1.0, 1.0), True), (1, (2.0, 2.0, 2.0, 2.0), False), (2, (0.0, 0.0, 0.0, 3.0), True)]]
    summary = aggregate(rows)
    returns = np.array([4.0, 8.0, 3.0])
    assert summary["return"] == pytest.approx((returns.mean(), returns.std()), rel=1e-15)
    assert summary["success"][0] == pytest.approx(2 / 3, rel=1e-15)
    assert "seed" not in summary and "policy" not in summary


def test_representative_episode_has_the_median_return():
    episodes = [episode(seed=s, rewards=(r,)) for s, r in enumerate((5.0, -1.0, 2.0, 9.0, 0.0))]
    assert representative(episodes).seed == 2
