"""``uact-eval`` end to end: table, per-episode files, plots, video, and clear errors."""

import csv
from pathlib import Path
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
    assert summary["results"]["analytic"]["success"]["mean"] == 1.0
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


# ------------------------------------------------ clear errors (issue 9, item 20)
QUICK = ["UAct/Unicycle-v0", "--episodes", "1", "--no-plots", "--env-kwarg", "episode_time=0.2"]


def _fails_in_one_line(capsys, argv, *words):
    try:
        code = main(argv)
    except SystemExit as exit_:  # argparse's own errors
        code = exit_.code
    lines = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(lines) == 1, lines
    assert lines[0].startswith("uact-eval:") and "Traceback" not in lines[0]
    for word in words:
        assert word in lines[0], lines[0]


@pytest.mark.parametrize("extra, words", [
    (["--seed", "-1"], ["--seed", "at least 0"]),
    (["--seed", "x"], ["--seed", "integer"]),
    (["--episodes", "0"], ["--episodes"]),
    (["--sweep", "delay=inf"], ["delay", "finite"]),
    (["--sweep", "delay=nan"], ["delay", "finite"]),
    (["--sweep", "delay=-1"], ["delay", "non-negative"]),
    (["--sweep", "delay=100000"], ["delay", "episode"]),
    (["--sweep", "param:bearing_reaction=2"], ["bearing_reaction", "not a number"]),
    (["--sweep", "param:Mm=1.1"], ["unknown parameter 'Mm'"]),
    (["--sweep", "param:M=0,1"], ["> 0"]),
    (["--sweep", "param:M=1e308"], ["'M'"]),              # the model rejects the scaled value
    (["--sweep", "param:M=1,,2"], ["empty value"]),
    (["--sweep", "obs_noise=-0.1"], [">= 0"]),
    (["--sweep", "act_noise=inf"], ["finite"]),
    (["--sweep", "push=nan"], ["finite"]),
    (["--sweep", "delay:x=1"], ["only a parameter sweep"]),
    (["--sweep", "delay=1", "--sweep", "delay=2"], ["twice"]),
    (["--env-kwarg", "=3"], ["KEY=VALUE"]),
    (["--env-kwarg", "episode_time=1"], ["twice"]),
    (["--env-kwarg", "render_mode=rgb_array"], ["render_mode"]),
    (["--policy", ""], ["--policy"]),
    (["--algo", "SAC"], ["--algo"]),
    (["--bogus"], ["unrecognized"]),
])
def test_bad_arguments_end_in_one_line_and_status_2(tmp_path, capsys, extra, words):
    _fails_in_one_line(capsys, QUICK + ["--out", str(tmp_path / "run")] + extra, *words)
    assert not (tmp_path / "run").exists()  # nothing written for a run that never started


def test_out_on_a_file_or_an_unwritable_place_is_a_clear_error(tmp_path, capsys):
    a_file = tmp_path / "results.txt"
    a_file.write_text("mine")
    _fails_in_one_line(capsys, QUICK + ["--out", str(a_file)], "is a file")
    _fails_in_one_line(capsys, QUICK + ["--out", str(a_file / "sub")], "cannot create")
    _fails_in_one_line(capsys, QUICK + ["--out", "/proc/uact-eval-test"], "cannot create")
    assert a_file.read_text() == "mine"


@pytest.mark.skipif(not hasattr(__import__("os"), "geteuid") or __import__("os").geteuid() == 0,
                    reason="root may write anywhere")
def test_out_in_a_read_only_folder_is_a_clear_error(tmp_path, capsys):
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0o500)
    try:
        _fails_in_one_line(capsys, QUICK + ["--out", str(locked / "run")], "cannot create")
    finally:
        locked.chmod(0o700)


# ------------------------------------------------ a folder per run (issue 9, item 21)
def test_default_output_is_a_new_folder_per_run_with_a_latest_pointer(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(QUICK) == 0
    assert main(QUICK + ["--env-kwarg", "scenario=3"]) == 0
    root = tmp_path / "runs" / "eval" / "UAct_Unicycle-v0"
    runs = sorted(p for p in root.iterdir() if p.name != "latest")
    assert len(runs) == 2 and all((p / "summary.json").is_file() for p in runs)
    kwargs = [json.loads((p / "summary.json").read_text())["env_kwargs"] for p in runs]
    assert kwargs == [{"episode_time": 0.2}, {"episode_time": 0.2, "scenario": 3}]
    assert (root / "latest").resolve() == runs[1].resolve()


def test_out_refuses_a_non_empty_folder_unless_overwrite_replaces_an_earlier_run(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(QUICK + ["--out", str(out), "--sweep", "delay=0,1"]) == 0
    capsys.readouterr()
    _fails_in_one_line(capsys, QUICK + ["--out", str(out)], "not empty", "--overwrite")
    (out / "notes.txt").write_text("mine")
    assert main(QUICK + ["--out", str(out), "--overwrite"]) == 0
    # the earlier run's files are gone (no stale sweep beside the new results); the user's stay
    assert not (out / "sweep_delay.csv").exists()
    assert (out / "notes.txt").read_text() == "mine" and (out / "episodes.csv").exists()
    other = tmp_path / "other"
    other.mkdir()
    (other / "data.csv").write_text("x")
    capsys.readouterr()
    _fails_in_one_line(capsys, QUICK + ["--out", str(other), "--overwrite"], "no uact-eval run")
    assert (other / "data.csv").read_text() == "x"


def test_summary_records_what_was_run(tmp_path):
    import subprocess as sp

    import uact_gym
    from uact_gym.execution import default_workers

    out = tmp_path / "run"
    assert main(QUICK + ["--out", str(out), "--seed", "4", "--env-kwarg", "scenario=2", "--policy", "analytic",
                         "--sweep", "delay=0,1"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["env_id"] == "UAct/Unicycle-v0"
    assert summary["env_kwargs"] == {"episode_time": 0.2, "scenario": 2}
    assert summary["seeds"] == [4] and summary["episodes"] == 1
    assert summary["policies"] == [{"label": "analytic", "name": "analytic", "kind": "analytic", "algo": None,
                                    "path": None, "controller": "unicycle_sliding_mode"}]
    assert summary["sweeps"] == ["delay=0,1"]
    assert (summary["backend"], summary["workers"], summary["address"]) == ("loky", default_workers(), None)
    assert summary["failures"] == []
    assert summary["uact_gym_version"] == uact_gym.__version__
    head = sp.run(["git", "-C", str(Path(uact_gym.__file__).parent), "rev-parse", "HEAD"], capture_output=True, text=True)
    assert summary["git_commit"] == (head.stdout.strip() if head.returncode == 0 else None)
    assert set(summary["files"]) == {p.name for p in out.iterdir()}


def test_git_commit_is_none_outside_a_checkout(tmp_path):
    from uact_gym.evaluation.cli import git_commit

    assert git_commit(tmp_path) == (None, None)


def test_summary_names_an_sb3_policys_algorithm_and_file(tmp_path):
    stable_baselines3 = pytest.importorskip("stable_baselines3")
    env = gym.make("UAct/Unicycle-v0")
    path = tmp_path / "tiny.zip"
    stable_baselines3.PPO("MlpPolicy", env, n_steps=8, batch_size=8, seed=0).save(path)
    out = tmp_path / "run"
    assert main(QUICK + ["--out", str(out), "--policy", str(path)]) == 0
    (policy,) = json.loads((out / "summary.json").read_text())["policies"]
    assert policy["label"] == "tiny" and policy["algo"] == "PPO" and policy["path"] == str(path.resolve())


# ------------------------------------------------ progress, sweep table, help (issue 9, item 22)
def test_sweep_reports_progress_per_unit_and_prints_its_table(tmp_path, capsys):
    from uact_gym.evaluation.cli import run_sweep
    from uact_gym.evaluation.sweep import parse_sweep

    ticks = []
    rows = run_sweep("UAct/Unicycle-v0", parse_sweep("delay=0,1,2"), ["analytic", "analytic"], 2, 0,
                     {"episode_time": 0.2}, progress=lambda done, total: ticks.append((done, total)))
    # in this process, 2 episodes per unit: one unit per (value, policy)
    assert ticks == [(k, 3 * 2) for k in range(1, 3 * 2 + 1)] and len(rows) == 3 * 2
    assert [r["policy"] for r in rows[:2]] == ["analytic", "analytic#2"]
    assert main(QUICK + ["--out", str(tmp_path / "run"), "--sweep", "delay=0,3"]) == 0
    printed = " ".join(capsys.readouterr().out.split())  # rich wraps to the terminal's width
    assert "sweep delay" in printed and "action delay [steps]" in printed
    assert printed.count("analytic") >= 3  # the main table's column and one row per sweep value


def test_help_shows_defaults_and_the_policy_shorthand(capsys):
    with pytest.raises(SystemExit) as exit_:
        main(["--help"])
    assert exit_.value.code == 0
    text = capsys.readouterr().out
    assert "    uact-eval UAct/Unicycle-v0 --episodes 20 --seed 0" in text  # the description as written
    text = " ".join(text.split())  # argparse wraps to the terminal's width
    assert "(default: 10)" in text and "(default: 0)" in text  # --episodes, --seed
    assert "'ppo'" in text and "'sac'" in text and "'analytic'" in text
