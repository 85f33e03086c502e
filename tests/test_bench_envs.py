"""The speed benchmark runs end to end and reports every figure it promises (its values are
timings of a shared machine: reported, never asserted beyond being measured)."""

import importlib.util
import json
import math
import sys
from pathlib import Path

import uact_gym

ROOT = Path(__file__).resolve().parents[1]


def _bench():
    spec = importlib.util.spec_from_file_location("bench_envs", ROOT / "benchmarks" / "bench_envs.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_benchmark_reports_every_env_the_references_and_the_trainer_view(tmp_path, monkeypatch):
    out = tmp_path / "speed.json"
    monkeypatch.setattr(sys, "argv", ["bench_envs.py", "--steps", "40", "--profile", "--trainer", "--json", str(out)])
    _bench().main()
    figures = json.loads(out.read_text())
    assert set(figures["envs"]) == set(uact_gym.ENV_IDS)
    assert set(figures["gymnasium"]) == {"InvertedDoublePendulum-v5", "InvertedPendulum-v5"}
    for r in [*figures["envs"].values(), *figures["gymnasium"].values()]:
        assert math.isfinite(r["overhead_ratio"]) and r["overhead_ratio"] > 0
    for r in figures["envs"].values():
        profile = r["profile_us_per_step"]
        assert all(math.isfinite(v) for v in profile.values()) and sum(profile.values()) > 0
    assert set(figures["trainer"]) == {"UAct/Unicycle-v0", "UAct/HeavyTop-v0"}
    for r in figures["trainer"].values():
        assert all(math.isfinite(v) and v > 0 for v in r.values())
        assert "env share of PPO time %" in r


def test_the_scaling_view_builds_each_n_in_its_own_process():
    scaling = _bench().time_cart_pendulum_scaling(range(1, 3), 20)
    assert sorted(scaling) == [1, 2]
    for r in scaling.values():
        assert r["controller_build_s"] > 0 and math.isfinite(r["env_us_per_step"])
