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


def _run(folder, seed, cpu_s, timesteps, samples=None, success=(True, True)):
    folder.mkdir(parents=True)
    meta = {"env_id": "UAct/Diver-v1", "algo": "td3", "seed": seed, "timesteps": timesteps, "cpu_s": cpu_s,
            "machine": "x86_64", "score": {"per_seed_success": list(success)}}
    if samples is not None:
        meta["guide"] = "dagger"
        meta["guide_record"] = {"rounds": [{"samples": samples // 2}, {"samples": samples}]}
    (folder / "meta.json").write_text(json.dumps(meta))
    return folder


def test_cost_reads_steps_samples_and_cpu_hours_of_every_run(tmp_path):
    runs = [_run(tmp_path / "a", 2, 3600.0, 0, samples=1000), _run(tmp_path / "b", 0, 7200.0, 0, samples=3000)]
    c = aggregate.cost(runs)
    assert c["seeds"] == [0, 2] and c["steps"] == [0, 0]
    assert c["samples"] == [1000, 3000]  # the last round's total, not the first's
    assert c["cpu_h"] == pytest.approx([1.0, 2.0])


def test_markdown_table_pools_roots_and_writes_the_readme_block(tmp_path, monkeypatch):
    _run(tmp_path / "c1" / "x" / "td3_dagger_seed0", 0, 1800.0, 0, samples=500, success=(True, False))
    _run(tmp_path / "c2" / "x" / "td3_dagger_seed1", 1, 1800.0, 0, samples=500, success=(True, True))
    _run(tmp_path / "c2" / "x" / "td3_seed0", 0, 5400.0, 500_000, success=(False, False))
    readme = tmp_path / "README.md"
    readme.write_text("top\n<!-- learned:start -->\nold\n<!-- learned:end -->\nbottom\n")
    monkeypatch.setattr(aggregate, "ROOT", tmp_path)
    out = tmp_path / "learned.md"
    assert aggregate.main([str(tmp_path / "c1"), str(tmp_path / "c2"), "--markdown", str(out), "--readme",
                           "--reps", "200"]) == 0
    table = out.read_text()
    dagger = next(line for line in table.splitlines() if "td3+dagger" in line)
    assert "| 0, 1 |" in dagger and "| 500 |" in dagger and "| 0.50 |" in dagger
    plain = next(line for line in table.splitlines() if "| td3 |" in line)
    assert "500,000" in plain and "1.50" in plain and "0.00 [0.00, 0.00]" in plain
    text = readme.read_text()
    assert text.startswith("top\n<!-- learned:start -->\n| env |") and "old" not in text and text.endswith("bottom\n")


def test_runs_on_differently_set_envs_are_separate_methods_and_curves_can_show_success(tmp_path):
    for name, kwargs in (("a", {"reward": "v0"}), ("b", {})):
        run = tmp_path / name
        (run / "eval").mkdir(parents=True)
        (run / "meta.json").write_text(json.dumps({"env_id": "E", "algo": "ppo", "env_kwargs": kwargs,
                                                   "score": {"per_seed_success": [False]}}))
        np.savez(run / "eval" / "evaluations.npz", timesteps=np.array([10, 20]),
                 results=np.array([[5.0, 7.0], [9.0, 9.0]]), successes=np.array([[0.0, 0.0], [1.0, 0.0]]),
                 ep_lengths=np.array([[100, 300], [1000, 1000]]))
    assert aggregate.collect(tmp_path) == {"E": {"ppo (reward=v0)": [tmp_path / "a"], "ppo": [tmp_path / "b"]}}
    np.testing.assert_array_equal(aggregate.curve(tmp_path / "a")["score"], [6.0, 9.0])
    np.testing.assert_array_equal(aggregate.curve(tmp_path / "a", "success")["score"], [0.0, 0.5])
    np.testing.assert_array_equal(aggregate.curve(tmp_path / "a", "length")["score"], [200.0, 1000.0])
    with pytest.raises(ValueError, match="metric"):
        aggregate.curve(tmp_path / "a", "reward")


def test_an_imitation_run_that_selected_its_round_is_its_own_method(tmp_path):
    _run(tmp_path / "a", 0, 60.0, 0, samples=100)
    selected = _run(tmp_path / "b", 0, 60.0, 0, samples=100)
    meta = json.loads((selected / "meta.json").read_text())
    meta["guide_record"]["selection"] = {"round": 1, "success": [0.0, 1.0], "seeds": [1, 2]}
    (selected / "meta.json").write_text(json.dumps(meta))
    pulled = _run(tmp_path / "c", 0, 60.0, 0, samples=100)
    meta = json.loads((pulled / "meta.json").read_text())
    (pulled / "meta.json").write_text(json.dumps({**meta, "guide_kwargs": {"bc_weight": 0.1, "rounds": 8}}))
    assert aggregate.collect(tmp_path) == {"UAct/Diver-v1": {"td3+dagger": [tmp_path / "a"],
                                                            "td3+dagger (round selected)": [selected],
                                                            "td3+dagger (bc_weight=0.1)": [pulled]}}


def test_runs_of_another_entry_or_budget_are_separate_methods(tmp_path, monkeypatch):
    import yaml

    hyper = tmp_path / "hyperparams"
    (hyper / "tuned").mkdir(parents=True)
    default = {"n_timesteps": 1000, "policy": "MlpPolicy", "learning_rate": 3e-4}
    tuned = {**default, "learning_rate": 7e-4}
    (hyper / "td3.yml").write_text(yaml.safe_dump({"UAct/Diver-v1": default}))
    (hyper / "tuned" / "td3.yml").write_text(yaml.safe_dump({"UAct/Diver-v1": tuned}))
    monkeypatch.setattr(aggregate, "HYPERPARAMS_DIR", hyper)

    def run(name, entry, steps):
        folder = _run(tmp_path / "runs" / name, 0, 1.0, steps)
        meta = json.loads((folder / "meta.json").read_text())
        (folder / "meta.json").write_text(json.dumps({**meta, "hyperparams": {**entry, "n_timesteps": steps}}))
        return folder

    a, b = run("a", default, 2_000_416), run("x/b", default, 501_760)  # one entry, two budgets, two roots
    c, d = run("c", tuned, 2_000_000), run("d", {**default, "learning_rate": 1e-2}, 2_000_000)
    old = _run(tmp_path / "runs" / "e", 0, 1.0, 501_760)  # a record older than the entries in meta.json
    assert aggregate.collect(tmp_path / "runs" / "x", *(tmp_path / "runs" / n for n in "acde")) == {"UAct/Diver-v1": {
        "td3 (0.5M steps)": [b, old], "td3 (2M steps)": [a], "td3 (tuned)": [c], "td3 (own entry)": [d]}}
