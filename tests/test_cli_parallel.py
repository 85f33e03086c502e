"""``uact-eval`` and ``train/compare.py`` through the execution layer: the same rows in one
process, on 2 local workers and on a local Ray; failures reported and the rest written;
bad Ray addresses and Ctrl-C end cleanly."""

from __future__ import annotations

import csv
import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from processes import alive, children

from uact_gym.evaluation import cli
from uact_gym.execution import run_episode_unit

ROOT = Path(__file__).resolve().parents[1]
#: two different policies (the shipped PPO agent and the paper's controller), a sweep, short episodes
ARGS = ["UAct/Unicycle-v0", "--episodes", "2", "--seed", "3", "--policy", "analytic", "--policy", "ppo",
        "--sweep", "param:M=0.8,1.3", "--env-kwarg", "episode_time=0.5", "--no-plots"]
#: the wall-clock column, the one thing that may differ between runs
WALL_CLOCK = "us_per_action"


def _rows(path: Path) -> list[dict[str, str]]:
    rows = list(csv.DictReader(open(path)))
    for row in rows:
        assert float(row.pop(WALL_CLOCK)) > 0
    return rows


def _run(tmp_path: Path, name: str, *extra: str) -> tuple[list, list, dict]:
    out = tmp_path / name
    assert cli.main(ARGS + ["--out", str(out), *extra]) == 0
    return (_rows(out / "episodes.csv"), _rows(out / "sweep_param_M.csv"),
            json.loads((out / "summary.json").read_text()))


def test_eval_rows_are_the_same_in_process_on_two_workers_and_on_ray(tmp_path, monkeypatch):
    episodes, sweep, summary = _run(tmp_path, "serial", "--workers", "1")
    assert [(r["policy"], r["seed"]) for r in episodes] == [("analytic", "3"), ("analytic", "4"), ("ppo", "3"), ("ppo", "4")]
    assert episodes[0]["return"] != episodes[2]["return"]  # two different policies
    assert [(r["value"], r["policy"]) for r in sweep] == [("0.8", "analytic"), ("0.8", "ppo"), ("1.3", "analytic"),
                                                          ("1.3", "ppo")]
    assert sweep[0]["return"] != sweep[2]["return"]  # the swept mass matters
    assert (summary["backend"], summary["workers"]) == ("loky", 1)

    parallel = _run(tmp_path, "loky", "--workers", "2")
    assert parallel[:2] == (episodes, sweep)
    assert (parallel[2]["backend"], parallel[2]["workers"]) == ("loky", 2)

    ray = pytest.importorskip("ray", reason="Ray is not installed (pip install 'uact_gym[ray]')")
    monkeypatch.delenv("RAY_ADDRESS", raising=False)
    monkeypatch.setenv("RAY_OVERRIDE_RESOURCES", '{"CPU": 2}')  # the local Ray the command starts: 2 CPUs
    on_ray = _run(tmp_path, "ray", "--backend", "ray")
    assert on_ray[:2] == (episodes, sweep)
    assert (on_ray[2]["backend"], on_ray[2]["workers"], on_ray[2]["address"]) == ("ray", None, None)
    assert not ray.is_initialized()  # the Ray the command started is shut down


def unit_failing_for_ppo_seed_4(unit):
    """``run_episode_unit``, except that PPO's units holding seed 4 without a sweep or at
    the mass ×1.3 raise (module level, so a loky worker can import it)."""
    if unit.label == "ppo" and 4 in unit.seeds and (unit.sweep is None or unit.sweep[1] == 1.3):
        raise RuntimeError("simulated divergence")
    return run_episode_unit(unit)


def test_a_raising_unit_is_reported_with_its_seeds_and_the_other_results_written(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(cli, "run_episode_unit", unit_failing_for_ppo_seed_4)
    out = tmp_path / "run"
    assert cli.main(ARGS + ["--out", str(out), "--workers", "2"]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    failure = [line for line in err if "simulated divergence" in line]
    assert len(failure) == 2 and "Traceback" not in "\n".join(err)
    for words in ("UAct/Unicycle-v0", "policy ppo", "seeds 4", "RuntimeError"):
        assert all(words in line for line in failure), failure
    assert "param:M=1.3" in failure[1]
    assert "2 of 12 units failed" in err[-1]
    rows = _rows(out / "episodes.csv")
    assert [(r["policy"], r["seed"]) for r in rows] == [("analytic", "3"), ("analytic", "4"), ("ppo", "3")]
    # the cell with a failed unit gets no row (not a mean over fewer seeds); the others are kept
    sweep = _rows(out / "sweep_param_M.csv")
    assert [(r["value"], r["policy"]) for r in sweep] == [("0.8", "analytic"), ("0.8", "ppo"), ("1.3", "analytic")]
    summary = json.loads((out / "summary.json").read_text())
    assert [(f["policy"], f["seeds"], f["sweep"], f["value"]) for f in summary["failures"]] == [
        ("ppo", [4], None, None), ("ppo", [4], "param:M=0.8,1.3", 1.3)]
    assert summary["results"]["ppo"]["return"]["mean"] == pytest.approx(float(rows[2]["return"]))


def _one_line_status_2(capsys, argv, *words):
    try:
        code = cli.main(argv)
    except SystemExit as exit_:
        code = exit_.code
    lines = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(lines) == 1, lines
    for word in words:
        assert word in lines[0], lines[0]


def test_a_bad_address_ends_in_one_line_and_status_2(tmp_path, capsys, monkeypatch):
    out = tmp_path / "run"
    quick = ["UAct/Unicycle-v0", "--episodes", "1", "--no-plots", "--out", str(out)]
    _one_line_status_2(capsys, quick + ["--backend", "loky", "--address", "auto"], "needs --backend ray")
    pytest.importorskip("ray", reason="Ray is not installed (pip install 'uact_gym[ray]')")
    _one_line_status_2(capsys, quick + ["--address", "not an address"], "bad Ray address")
    tic = time.perf_counter()
    _one_line_status_2(capsys, quick + ["--address", "ray://127.0.0.1:1"], "no Ray cluster answers")
    assert time.perf_counter() - tic < 10
    monkeypatch.setenv("RAY_ADDRESS", "127.0.0.1:1")
    _one_line_status_2(capsys, quick + ["--backend", "ray"], "RAY_ADDRESS")
    assert not out.exists()
    sys.path.insert(0, str(ROOT / "train"))
    try:
        import compare
    finally:
        sys.path.remove(str(ROOT / "train"))
    with pytest.raises(SystemExit) as exit_:
        compare.main(["--env", "UAct/Unicycle-v0", "--episodes", "1", "--out", str(out), "--address", "nonsense"])
    lines = capsys.readouterr().err.strip().splitlines()
    assert exit_.value.code == 2 and len(lines) == 1 and "bad Ray address" in lines[0], lines


def test_compare_rows_are_the_same_in_process_and_on_two_workers():
    sys.path.insert(0, str(ROOT / "train"))
    try:
        import compare
    finally:
        sys.path.remove(str(ROOT / "train"))
    table = {"UAct/Unicycle-v0": ["analytic", "ppo"]}
    rows = [compare.measure_all(table, [1000, 1001], workers=w, progress=False) for w in (1, 2)]
    for results, failures in rows:
        assert not failures
        for row in results.values():
            assert row.pop("us_per_action") > 0
    assert rows[0][0] == rows[1][0]
    analytic, ppo = rows[0][0][("UAct/Unicycle-v0", "analytic")], rows[0][0][("UAct/Unicycle-v0", "ppo")]
    assert analytic["return"] != ppo["return"] and set(analytic["robust"]) == set(compare.CONDITIONS)


@pytest.mark.skipif(not Path("/proc").is_dir(), reason="reads child processes from /proc")
def test_ctrl_c_ends_with_status_130_one_line_and_no_worker_left(tmp_path):
    out = tmp_path / "run"
    child = subprocess.Popen([sys.executable, "-m", "uact_gym.evaluate", "UAct/HeavyTop-v0", "--episodes", "4",
                              "--workers", "2", "--env-kwarg", "episode_time=1000", "--out", str(out)],
                             cwd=ROOT, stderr=subprocess.PIPE, stdout=subprocess.DEVNULL, text=True)
    try:
        deadline = time.time() + 60
        while len(children(child.pid)) < 2 and time.time() < deadline and child.poll() is None:
            time.sleep(0.2)
        workers = children(child.pid)
        assert len(workers) >= 2, "the loky workers should be children of the command"
        time.sleep(1.0)
        child.send_signal(signal.SIGINT)
        code = child.wait(timeout=120)  # seconds quiet; the episodes it interrupts would take hours
        err = child.stderr.read()
    finally:
        if child.poll() is None:
            child.kill()
    assert code == 130 and "Traceback" not in err and err.strip().splitlines()[-1] == "uact-eval: interrupted", err
    deadline = time.time() + 10
    while any(alive(pid) for pid in workers) and time.time() < deadline:
        time.sleep(0.2)
    assert not [pid for pid in workers if alive(pid)], "worker processes outlived Ctrl-C"
    assert not out.exists()  # nothing was written
