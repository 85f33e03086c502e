"""The execution layer: the same episodes on every backend, failures kept apart, clean stops."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest
from processes import alive, children

from uact_gym.evaluation.cli import evaluate
from uact_gym.evaluation.summary import episode_row
from uact_gym.execution import (
    AddressError,
    UnitsFailed,
    episodes_of,
    plan_episode_units,
    resolve_address,
    run_episode_unit,
    run_units,
)

ROOT = Path(__file__).resolve().parents[1]
#: two engines, short episodes: pymunk and MuJoCo
CASES = {"UAct/CartPendulumSync-v0": {"episode_time": 1.0}, "UAct/HeavyTop-v0": {"episode_time": 1.0}}
SEEDS = [3, 4, 5, 6]


def _row(episode):
    row = episode_row(episode, {})
    row.pop("us_per_action")  # wall-clock, the one thing that may differ
    return row


def _assert_same(reference, episodes):
    assert [(e.env_id, e.policy_name, e.seed) for e in episodes] == [(e.env_id, e.policy_name, e.seed) for e in reference]
    for a, b in zip(reference, episodes):
        assert _row(a) == _row(b)
        for field in ("times", "states", "observations", "actions", "rewards"):
            assert np.array_equal(getattr(a, field), getattr(b, field)), (a.env_id, a.seed, field)


def _units():
    """Each env's 4 episodes as 2 units of 2, all in one plan."""
    return [u for env_id, kwargs in CASES.items()
            for u in plan_episode_units(env_id, ["analytic"], SEEDS, episodes_per_unit=2, env_kwargs=kwargs)]


@pytest.fixture(scope="module")
def reference():
    """Today's serial path: ``cli.evaluate``, one env, seeds in a row."""
    return [e for env_id, kwargs in CASES.items() for e in evaluate(env_id, "analytic", len(SEEDS), SEEDS[0], kwargs)]


@pytest.fixture(scope="module")
def local_ray():
    ray = pytest.importorskip("ray", reason="Ray is not installed (pip install 'uact_gym[ray]')")
    ray.init(num_cpus=2, include_dashboard=False, logging_level="WARNING")
    yield ray
    ray.shutdown()


def test_plan_fixes_every_seed_and_splits_coarsely():
    units = plan_episode_units("UAct/HeavyTop-v0", ["analytic", "runs/x/model.zip"], range(100), workers=2)
    assert [u.policy for u in units] == ["analytic"] * 4 + ["runs/x/model.zip"] * 4
    assert [u.seeds for u in units[:4]] == [tuple(range(k, k + 25)) for k in (0, 25, 50, 75)]
    assert units[4].label == "model"
    assert len(plan_episode_units("UAct/HeavyTop-v0", "analytic", range(10), workers=2)) == 2
    with pytest.raises(ValueError, match="lambda or closure"):
        plan_episode_units("UAct/HeavyTop-v0", "analytic", range(2), wrapper=lambda env: env)
    with pytest.raises(ValueError, match="episodes_per_unit"):
        plan_episode_units("UAct/HeavyTop-v0", "analytic", range(2), episodes_per_unit=0)


@pytest.mark.parametrize("backend, workers", [("serial", 1), ("loky", 1), ("loky", 2)])
def test_local_backends_match_the_serial_evaluation(reference, backend, workers):
    report = run_units(_units(), run_episode_unit, backend=backend, workers=workers, progress=False)
    assert report.ok, report.failures
    _assert_same(reference, episodes_of(report))


def test_ray_matches_the_serial_evaluation(reference, local_ray):
    report = run_units(_units(), run_episode_unit, backend="ray", progress=False)
    assert report.ok, report.failures
    assert report.backend == "ray"
    assert local_ray.is_initialized()  # a Ray it did not start is left running
    _assert_same(reference, episodes_of(report))


def _failing_plan():
    good = plan_episode_units("UAct/HeavyTop-v0", "analytic", [0, 1], episodes_per_unit=2, env_kwargs={"episode_time": 0.5})
    bad = plan_episode_units("UAct/HeavyTop-v0", "analytic", [7, 8], episodes_per_unit=2, env_kwargs={"episode_time": 0.5},
                             reset_options={"params": {"no_such_parameter": 1.0}})
    return good + bad + good


@pytest.mark.parametrize("backend", ["loky", "ray"])
def test_a_raising_unit_is_reported_with_env_policy_and_seeds_and_the_rest_kept(backend, request):
    if backend == "ray":
        request.getfixturevalue("local_ray")
    seen = []
    report = run_units(_failing_plan(), run_episode_unit, backend=backend, workers=2,
                       progress=lambda done, total: seen.append((done, total)))
    assert seen[-1] == (3, 3)
    assert [f.index for f in report.failures] == [1]
    text = str(report.failures[0])
    assert "UAct/HeavyTop-v0" in text and "analytic" in text and "seeds 7, 8" in text
    assert "no_such_parameter" in text and "ValueError" in text
    assert "Traceback" in report.failures[0].traceback
    assert report.results[1] is None
    assert [e.seed for e in episodes_of(report)] == [0, 1, 0, 1]
    with pytest.raises(UnitsFailed, match="1 of 3 units failed") as caught:
        report.raise_for_failures()
    assert caught.value.report is report


def _exit_on_negative(x):
    if x < 0:
        os._exit(3)  # a worker process that dies, as on a segfault
    return 2 * x


def test_a_dead_worker_fails_its_units_and_keeps_finished_ones():
    report = run_units([1, 2, -1], _exit_on_negative, workers=2, progress=False)
    assert 2 in [f.index for f in report.failures]
    assert "worker process died" in str(next(f for f in report.failures if f.index == 2))
    finished = [i for i in (0, 1) if report.results[i] is not None]
    assert all(report.results[i] == 2 * (i + 1) for i in finished)
    assert {f.index for f in report.failures} | set(finished) == {0, 1, 2}


def test_bad_addresses_fail_at_once_with_one_line(monkeypatch):
    pytest.importorskip("ray", reason="Ray is not installed (pip install 'uact_gym[ray]')")
    with pytest.raises(AddressError, match="bad Ray address 'not an address'") as caught:
        run_units([1], abs, backend="ray", address="not an address")
    assert "\n" not in str(caught.value)
    tic = time.perf_counter()
    with pytest.raises(AddressError, match=r"no Ray cluster answers at ray://127\.0\.0\.1:1 \(--address\)"):
        run_units([1], abs, backend="ray", address="ray://127.0.0.1:1")
    assert time.perf_counter() - tic < 10  # not Ray's 30 s client timeout
    monkeypatch.setenv("RAY_ADDRESS", "127.0.0.1:1")
    with pytest.raises(AddressError, match=r"\(RAY_ADDRESS\)"):
        resolve_address(None)
    with pytest.raises(ValueError, match="needs backend='ray'"):
        run_units([1], abs, address="auto")
    with pytest.raises(ValueError, match="workers must be a positive integer"):
        run_units([1], abs, workers=0)


@pytest.mark.skipif(not Path("/proc").is_dir(), reason="reads child processes from /proc")
def test_ctrl_c_stops_the_local_workers():
    script = textwrap.dedent("""
        import sys, time
        from uact_gym.execution import run_units
        def tell(done, total):
            print("started", flush=True)
        run_units([0.01, 60.0, 60.0, 60.0], time.sleep, workers=2, progress=tell)
    """)
    child = subprocess.Popen([sys.executable, "-c", script], cwd=ROOT, stdout=subprocess.PIPE, text=True)
    try:
        assert child.stdout.readline().strip() == "started"
        time.sleep(0.5)
        workers = children(child.pid)
        assert workers, "the loky workers should be children of the script"
        child.send_signal(signal.SIGINT)
        assert child.wait(timeout=120) != 0  # seconds on a quiet machine; the bound is for a loaded one
    finally:
        if child.poll() is None:
            child.kill()
    deadline = time.time() + 10
    while any(alive(pid) for pid in workers) and time.time() < deadline:
        time.sleep(0.2)
    assert not [pid for pid in workers if alive(pid)], "worker processes outlived Ctrl-C"


def test_perturbations_as_data_match_the_serial_evaluation():
    from uact_gym.evaluation.sweep import parse_sweep
    from uact_gym.wrappers import ActionNoise

    env_id, kwargs, seeds = "UAct/HeavyTop-v0", {"episode_time": 0.5}, [0, 1]
    mass = parse_sweep("param:M=1.2")
    reference = (evaluate(env_id, "analytic", 2, 0, kwargs, wrapper=lambda env: ActionNoise(env, std=0.05))
                 + evaluate(env_id, "analytic", 2, 0, kwargs, reset_options={"params": {"M": 1.2}}))
    units = (plan_episode_units(env_id, "analytic", seeds, episodes_per_unit=1, env_kwargs=kwargs,
                                wrapper={"uact_gym.wrappers.ActionNoise": {"std": 0.05}})
             + plan_episode_units(env_id, "analytic", seeds, episodes_per_unit=1, env_kwargs=kwargs, sweep=(mass, 1.2)))
    report = run_units(units, run_episode_unit, workers=2, progress=False)
    assert report.ok, report.failures
    _assert_same(reference, episodes_of(report))
    nominal = evaluate(env_id, "analytic", 2, 0, kwargs)
    assert not np.array_equal(nominal[0].actions, reference[0].actions)  # the perturbations act
    assert not np.array_equal(nominal[0].states, reference[2].states)
