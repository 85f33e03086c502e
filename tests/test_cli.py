"""``uact-eval`` end to end: table, per-episode files, plots, video, and clear errors."""

import csv
import json
import subprocess
import sys

import gymnasium as gym
import pytest

from uact_gym.evaluation.cli import main


def test_eval_writes_results_plots_and_video(tmp_path, capsys):
    # seeds 2 and 3 start outside the success band (|θ| < 0.05 rad) and end inside it, so a
    # success read at the first step instead of the last one fails the check below
    for seed in (2, 3):
        _, info = gym.make("UAct/Unicycle-v0").reset(seed=seed)
        assert abs(info["state"][0]) > 0.05 and not info["is_success"]
    code = main(["UAct/Unicycle-v0", "--episodes", "2", "--seed", "2", "--out", str(tmp_path), "--video",
                 "--env-kwarg", "episode_time=4.0"])
    assert code == 0
    table = capsys.readouterr().out
    assert "success" in table and "µs per action" in table
    rows = list(csv.DictReader(open(tmp_path / "episodes.csv")))
    assert [int(r["seed"]) for r in rows] == [2, 3]
    assert all(float(r["duration_s"]) == pytest.approx(4.0) for r in rows)
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["policies"]["analytic"]["success"]["mean"] == 1.0
    assert (tmp_path / "timeseries.png").stat().st_size > 10_000
    videos = list(tmp_path.glob("episode_analytic.*"))
    assert videos and videos[0].stat().st_size > 1_000


def test_eval_runs_as_module_and_console_script(tmp_path):
    result = subprocess.run(
        [sys.executable, "-m", "uact_gym.evaluate", "UAct/Unicycle-v0", "--episodes", "1", "--no-plots",
         "--out", str(tmp_path), "--env-kwarg", "episode_time=0.5"],
        capture_output=True, text=True, timeout=300,
    )
    assert result.returncode == 0, result.stderr
    assert (tmp_path / "episodes.json").exists()


def test_unknown_env_is_a_clear_error(capsys):
    assert main(["UAct/NoSuchEnv-v0"]) == 2
    assert "unknown env id" in capsys.readouterr().err


def test_missing_agent_file_is_a_clear_error(tmp_path, capsys):
    assert main(["UAct/Unicycle-v0", "--policy", str(tmp_path / "absent.zip"), "--out", str(tmp_path)]) == 2
    assert "no agent file" in capsys.readouterr().err


def test_corrupt_agent_file_is_a_clear_error(tmp_path, capsys):
    bad = tmp_path / "bad.zip"
    bad.write_bytes(b"not a zip")
    assert main(["UAct/Unicycle-v0", "--policy", str(bad), "--out", str(tmp_path)]) == 2
    assert "not a Stable-Baselines3 model" in capsys.readouterr().err


def test_bad_env_kwarg_is_a_clear_error(tmp_path, capsys):
    assert main(["UAct/Unicycle-v0", "--env-kwarg", "max_torque=-1", "--out", str(tmp_path)]) == 2
    assert "max_torque" in capsys.readouterr().err


def test_sweep_writes_one_row_per_value_and_policy(tmp_path):
    code = main(["UAct/Unicycle-v0", "--episodes", "2", "--out", str(tmp_path), "--env-kwarg", "episode_time=3.0",
                 "--sweep", "param:M=0.7,1.0,1.5", "--sweep", "delay=0,3"])
    assert code == 0
    rows = list(csv.DictReader(open(tmp_path / "sweep_param_M.csv")))
    assert [float(r["value"]) for r in rows] == [0.7, 1.0, 1.5]
    # the controller keeps its nominal model: a different plant mass changes the outcome
    peaks = [float(r["lean (max_abs)"]) for r in rows]
    assert len(set(peaks)) == 3
    assert len(list(csv.DictReader(open(tmp_path / "sweep_delay.csv")))) == 2
    assert (tmp_path / "sweep_param_M.png").exists()


def test_several_policies_share_seeds_and_get_a_comparison_plot(tmp_path):
    code = main(["UAct/Unicycle-v0", "--episodes", "2", "--out", str(tmp_path), "--env-kwarg", "episode_time=1.0",
                 "--policy", "analytic", "--policy", "analytic"])
    assert code == 0
    rows = list(csv.DictReader(open(tmp_path / "episodes.csv")))
    assert [r["seed"] for r in rows] == ["0", "1", "0", "1"]
    assert (tmp_path / "comparison.png").exists()


@pytest.mark.parametrize("spec", ["noise=1", "param=1,2", "param:nope=1", "delay=1.5", "obs_noise=a"])
def test_bad_sweep_is_a_clear_error(tmp_path, capsys, spec):
    assert main(["UAct/Unicycle-v0", "--episodes", "1", "--out", str(tmp_path), "--sweep", spec]) == 2
    err = capsys.readouterr().err
    assert err.startswith("uact-eval:") and "sweep" in err
