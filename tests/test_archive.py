"""train/archive.py: a campaign's records survive without its weights, and aggregate reads them the same."""

import json
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "train"))
import aggregate  # noqa: E402
import archive  # noqa: E402


def _campaign(runs: Path) -> Path:
    """A campaign folder as training leaves it: two runs with records, weights and logs."""
    campaign = runs / "campaign" / "c1"
    for seed, success in ((0, [True, False]), (1, [True, True])):
        run = campaign / "UAct_Diver-v1" / f"ppo_seed{seed}"
        (run / "eval").mkdir(parents=True)
        (run / "checkpoints").mkdir()
        (run / "meta.json").write_text(json.dumps({
            "env_id": "UAct/Diver-v1", "algo": "ppo", "seed": seed, "timesteps": 1000, "cpu_s": 36.0,
            "machine": "x86_64", "score": {"per_seed_success": success}}))
        np.savez(run / "eval" / "evaluations.npz", timesteps=np.array([500, 1000]),
                 results=np.array([[1.0, 2.0], [3.0, 5.0 + seed]]), ep_lengths=np.array([[10, 10], [10, 10]]))
        (run / "eval" / "clock.json").write_text(json.dumps([[500, 4.0], [1000, 9.0]]))
        (run / "model.zip").write_bytes(b"weights")
        (run / "checkpoints" / "model_500_steps.zip").write_bytes(b"weights")
    (campaign / "summary.json").write_text("[]")
    return campaign


def test_records_are_copied_without_weights_to_the_same_place_under_results(tmp_path):
    campaign = _campaign(tmp_path / "runs")
    copies = archive.archive(campaign, tmp_path / "results")
    target = tmp_path / "results" / "campaign" / "c1"
    assert sorted(p.relative_to(target).as_posix() for p in copies) == [
        "UAct_Diver-v1/ppo_seed0/eval/clock.json", "UAct_Diver-v1/ppo_seed0/eval/evaluations.npz",
        "UAct_Diver-v1/ppo_seed0/meta.json", "UAct_Diver-v1/ppo_seed1/eval/clock.json",
        "UAct_Diver-v1/ppo_seed1/eval/evaluations.npz", "UAct_Diver-v1/ppo_seed1/meta.json", "summary.json"]
    assert not list(target.rglob("*.zip"))
    for copy in copies:
        assert copy.read_bytes() == (campaign / copy.relative_to(target)).read_bytes()


def test_aggregate_reads_the_archive_as_it_read_the_runs(tmp_path):
    campaign = _campaign(tmp_path / "runs")
    archive.archive(campaign, tmp_path / "results")
    kept = tmp_path / "results" / "campaign" / "c1"
    from_runs, from_archive = aggregate.collect(campaign), aggregate.collect(kept)
    assert from_runs.keys() == from_archive.keys() == {"UAct/Diver-v1"}
    for method, folders in from_runs["UAct/Diver-v1"].items():
        kept_folders = from_archive["UAct/Diver-v1"][method]
        np.testing.assert_array_equal(aggregate.successes(folders), aggregate.successes(kept_folders))
        assert aggregate.cost(folders) == aggregate.cost(kept_folders)
        for run, copy in zip(folders, kept_folders):
            a, b = aggregate.curve(run), aggregate.curve(copy)
            for key in ("steps", "wall_s", "score"):
                np.testing.assert_array_equal(a[key], b[key])


def test_a_folder_without_runs_or_a_whole_runs_folder_is_refused(tmp_path):
    (tmp_path / "empty").mkdir()
    with pytest.raises(ValueError, match="no meta.json"):
        archive.records(tmp_path / "empty")
    with pytest.raises(ValueError, match="not a folder"):
        archive.records(tmp_path / "missing")
    _campaign(tmp_path / "runs")
    with pytest.raises(ValueError, match="one by one"):
        archive.archive(tmp_path / "runs", tmp_path / "results")
