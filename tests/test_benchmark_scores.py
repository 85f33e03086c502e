"""The benchmark's numbers on hand-made episodes: costs, the performance score, intervals,
breaking points and the robustness score (uact_gym.benchmark.scores)."""

import math

import numpy as np
import pytest

from uact_gym.benchmark import scores
from uact_gym.benchmark.scores import (Outcome, breaking_point, episode_outcome, iqm, performance, robustness,
                                       success_summary, wilson_interval)
from uact_gym.evaluation.rollout import Episode

NORMALIZERS = {"task_error": 0.1, "time_to_success": 5.0, "effort": 2.0, "peak": 1.0, "smoothness": 0.01}


def episode(actions, *, success=True, period=0.1, error=0.02, held_time=None, seed=0):
    """An episode of ``len(actions)`` steps with the given actions and a final error."""
    actions = np.asarray(actions, dtype=np.float64).reshape(len(actions), -1)
    steps = len(actions)
    times = period * np.arange(steps + 1)
    metrics = {"error": np.linspace(1.0, error, steps + 1)}
    if held_time is not None:
        metrics["held_time"] = np.minimum(times, held_time)
    return Episode(env_id="Fake-v0", policy_name="p", seed=seed, state_names=("x",),
                   action_names=tuple(f"a{i}" for i in range(actions.shape[1])), times=times,
                   states=np.zeros((steps + 1, 1)), observations=np.tile([[0.0, 1.0]], (steps + 1, 1)) * times[:, None],
                   actions=actions, rewards=np.zeros(steps), metrics=metrics, reward_terms={}, success=success,
                   failure=None, terminated=False, seconds_per_action=1e-5)


def test_costs_of_a_hand_made_episode():
    # bound 2: |a| / bound = 0.5, 0.25, 1.0, 0.5 over four 0.1 s steps
    outcome = episode_outcome(episode([1.0, -0.5, 2.0, 1.0], held_time=0.25), bound=[2.0], task_error="error",
                              keep_obs_range=True)
    assert outcome.effort == pytest.approx((0.5 + 0.25 + 1.0 + 0.5) * 0.1)
    assert outcome.peak == pytest.approx(1.0)
    assert outcome.smoothness == pytest.approx(np.mean([0.75, 1.25, 0.5]))  # |Δa| / bound
    assert outcome.task_error == pytest.approx(0.02)
    assert outcome.time_to_success == pytest.approx(0.4 - 0.25)  # end minus the time held
    assert outcome.obs_low == (0.0, 0.0) and outcome.obs_high == pytest.approx((0.0, 0.4))


def test_a_tracking_task_error_is_the_largest_over_the_episode():
    outcome = episode_outcome(episode([0.0, 0.0, 0.0], error=-0.02), [1.0], "error", reduction="max")
    assert outcome.task_error == pytest.approx(1.0)  # the series runs from 1.0 down to -0.02
    assert episode_outcome(episode([0.0, 0.0, 0.0], error=-0.02), [1.0], "error").task_error == pytest.approx(0.02)
    with pytest.raises(ValueError, match="reduction"):
        episode_outcome(episode([0.0]), [1.0], "error", reduction="mean")
    with pytest.raises(ValueError, match="missing_metric"):
        episode_outcome(episode([0.0]), [1.0], "missing_metric")


def test_time_to_success_is_nan_without_held_time_or_success():
    assert math.isnan(episode_outcome(episode([0.0, 0.0]), [1.0], "error").time_to_success)  # a -v0 env
    failed = episode_outcome(episode([0.0, 0.0], success=False, held_time=0.1), [1.0], "error")
    assert math.isnan(failed.time_to_success)


def test_an_unsuccessful_episode_scores_zero_whatever_its_costs():
    costs = {"task_error": 0.0, "time_to_success": 0.0, "effort": 0.0, "peak": 0.0, "smoothness": 0.0}
    assert performance(False, costs, NORMALIZERS) == 0.0
    assert performance(True, costs, NORMALIZERS) == 1.0


def test_costs_at_their_normalizers_score_one_minus_tanh_one():
    assert performance(True, dict(NORMALIZERS), NORMALIZERS) == pytest.approx(1 - math.tanh(1.0))


def test_a_nan_cost_is_left_out_of_the_mean():
    costs = {**NORMALIZERS, "time_to_success": math.nan, "effort": 0.0}
    # four finite costs: three at their normalizer (tanh 1), effort 0
    assert performance(True, costs, NORMALIZERS) == pytest.approx(1 - 3 * math.tanh(1.0) / 4)


@pytest.mark.parametrize("bad", [{"effort": -1.0}, {"unknown": 1.0}])
def test_a_negative_cost_or_one_without_normalizer_is_refused(bad):
    with pytest.raises(ValueError, match="effort|unknown"):
        performance(True, {**NORMALIZERS, **bad}, NORMALIZERS)


def test_wilson_interval_known_values():
    # 0 of 10 and 10 of 10: the textbook bounds 0.2775 / 0.7225; 5 of 10 is symmetric about 0.5
    assert wilson_interval(0, 10) == pytest.approx((0.0, 0.27753), abs=1e-5)
    assert wilson_interval(10, 10) == pytest.approx((0.72247, 1.0), abs=1e-5)
    low, high = wilson_interval(5, 10)
    assert low == pytest.approx(1 - high) and low == pytest.approx(0.23659, abs=1e-5)
    with pytest.raises(ValueError):
        wilson_interval(3, 0)
    assert success_summary([True, False, True, True])["mean"] == 0.75


def test_iqm_drops_the_outer_quarters_and_the_bootstrap_repeats():
    assert iqm([0.0, 1.0, 2.0, 100.0]) == pytest.approx(1.5)
    assert iqm([5.0, 1.0, 3.0, 2.0, 4.0, -50.0, 60.0, 3.0]) == pytest.approx(np.mean([2.0, 3.0, 3.0, 4.0]))
    values = np.linspace(0, 1, 13)
    first, second = scores.bootstrap_interval(values), scores.bootstrap_interval(values)
    assert first == second and first[0] < iqm(values) < first[1]


def test_breaking_point_is_the_first_level_below_half_moving_away_from_nominal():
    levels = [0.0, 0.1, 0.2, 0.3, 0.4]
    assert breaking_point(levels, [1.0, 0.9, 0.4, 0.9, 0.0], 0.0, two_sided=False) == 0.2  # not the last, the first
    assert breaking_point(levels, [1.0, 0.9, 0.5, 0.6, 0.5], 0.0, two_sided=False) is None  # 50 % is not broken
    assert breaking_point(levels, [0.2, 1.0, 1.0, 1.0, 1.0], 0.0, two_sided=False) == 0.0  # broken at nominal
    assert breaking_point(list(reversed(levels)), [0.0, 0.9, 0.4, 0.9, 1.0], 0.0, two_sided=False) == 0.2  # any order


def test_breaking_point_of_a_two_sided_axis_searches_each_direction():
    levels = [0.5, 0.75, 1.0, 1.25, 1.5]
    point = breaking_point(levels, [0.0, 0.4, 1.0, 0.8, 0.3], 1.0, two_sided=True)
    assert point == {"below": 0.75, "above": 1.5}
    assert breaking_point(levels, [1.0] * 5, 1.0, two_sided=True) == {"below": None, "above": None}
    with pytest.raises(ValueError, match="nominal"):
        breaking_point([0.5, 1.5], [1.0, 1.0], 1.0, two_sided=True)
    with pytest.raises(ValueError, match="one-sided"):
        breaking_point(levels, [1.0] * 5, 1.0, two_sided=False)


def test_robustness_weighs_every_axis_the_same():
    assert robustness({"a": [1.0, 1.0, 1.0, 0.0], "b": [0.0, 1.0]}) == pytest.approx((0.75 + 0.5) / 2)
    with pytest.raises(ValueError):
        robustness({})


def test_costs_used_lists_only_finite_costs_of_successful_episodes():
    nan = math.nan
    ok = Outcome(0, True, nan, 0.1, 1.0, 0.5, 0.01, 1.0, 1e-5)
    failed = Outcome(1, False, 3.0, 0.1, 1.0, 0.5, 0.01, 1.0, 1e-5)
    assert scores.costs_used([ok, failed]) == ["task_error", "effort", "peak", "smoothness"]
