"""train/aggregate.py: IQM over runs with rliable's stratified bootstrap interval, on known numbers."""

import json
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "train"))
import aggregate  # noqa: E402


def test_iqm_is_the_mean_of_the_middle_half_of_the_runs():
    eight = np.arange(1.0, 9.0)[:, None]  # 8 seeds, 1 episode each
    row = aggregate.iqm_ci({"a": eight}, reps=2000)["a"]
    assert row["iqm"] == pytest.approx(4.5)  # mean of 3, 4, 5, 6
    assert row["runs"] == 8 and 1.0 <= row["low"] < 4.5 < row["high"] <= 8.0


def test_a_run_is_scored_by_its_mean_over_episodes_not_pooled():
    # 4 seeds × 4 episodes of 0/1 success: per-run success 0, 0.5, 0.75, 1
    scores = np.array([[0, 0, 0, 0], [1, 1, 0, 0], [1, 1, 1, 0], [1, 1, 1, 1]], float)
    row = aggregate.iqm_ci({"dagger": scores}, reps=2000)["dagger"]
    assert row["iqm"] == pytest.approx((0.5 + 0.75) / 2)


def test_identical_runs_give_a_point_interval_and_methods_are_apart():
    result = aggregate.iqm_ci({"same": np.full((5, 3), 0.7), "low": np.full((5, 3), 0.1)}, reps=500)
    assert result["same"]["low"] == pytest.approx(0.7) and result["same"]["high"] == pytest.approx(0.7)
    assert result["low"]["iqm"] == pytest.approx(0.1)


def test_intervals_narrow_with_more_runs_and_are_reproducible():
    rng = np.random.default_rng(1)
    few, many = rng.normal(size=(5, 1)), rng.normal(size=(80, 1))
    a = aggregate.iqm_ci({"few": few, "many": many}, reps=2000, seed=3)
    assert a["many"]["high"] - a["many"]["low"] < a["few"]["high"] - a["few"]["low"]
    assert aggregate.iqm_ci({"few": few}, reps=2000, seed=3)["few"] == a["few"]


def test_bad_scores_are_refused():
    with pytest.raises(ValueError, match="finite"):
        aggregate.iqm_ci({"a": np.array([[1.0], [np.nan]])})
    with pytest.raises(ValueError, match="shape"):
        aggregate.iqm_ci({"a": np.ones(3)})


def test_successes_and_curves_read_a_run_folder(tmp_path):
    run = tmp_path / "r"
    (run / "imitation").mkdir(parents=True)
    (run / "meta.json").write_text(json.dumps({"env_id": "E", "algo": "td3", "guide": "dagger",
                                               "score": {"per_seed_success": [True, False]}}))
    (run / "imitation" / "imitation.json").write_text(json.dumps({"rounds": [
        {"samples": 10, "cpu_s": 1.0, "visited_success": 1.0}, {"samples": 30, "cpu_s": 2.0, "visited_success": 0.5}]}))
    assert aggregate.collect(tmp_path) == {"E": {"td3+dagger": [run]}}
    np.testing.assert_array_equal(aggregate.successes([run]), [[1.0, 0.0]])
    found = aggregate.curve(run)
    np.testing.assert_array_equal(found["wall_s"], [1.0, 3.0])
    assert aggregate.plot_curves({"td3+dagger": [run]}, tmp_path / "c.png", "E").stat().st_size > 1000
