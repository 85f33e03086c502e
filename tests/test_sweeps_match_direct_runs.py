"""Every ``uact-eval --sweep`` row is the run it claims to be: the same policy, seeds and
episodes evaluated directly at the swept value — the parameter set through
``reset(options={"params": {NAME: value × nominal}})``, the perturbations through their
wrapper at that strength. The unicycle has parameters whose names differ only by case
(``M`` body mass, ``m`` wheel mass): both are swept, so a case-folded or otherwise wrong
name cannot pass."""

import csv

import gymnasium as gym
import numpy as np
import pytest

import uact_gym  # noqa: F401  (registers the ids)
from uact_gym.evaluation.cli import evaluate, main
from uact_gym.evaluation.summary import aggregate, episode_row
from uact_gym.wrappers import ActionDelay, ActionNoise, ObservationNoise, RandomPushes

ENV_ID = "UAct/Unicycle-v0"
ENV_KWARGS = {"episode_time": 1.5}
EPISODES, SEED = 2, 3
#: columns that are not a function of the simulated episodes
UNCOMPARED = {"sweep", "value", "policy", "us_per_action"}


def sweep_rows(tmp_path, spec):
    code = main([ENV_ID, "--episodes", str(EPISODES), "--seed", str(SEED), "--out", str(tmp_path), "--no-plots",
                 "--env-kwarg", f"episode_time={ENV_KWARGS['episode_time']}", "--sweep", spec])
    assert code == 0
    stem = "sweep_" + spec.split("=")[0].replace(":", "_")
    return list(csv.DictReader(open(tmp_path / f"{stem}.csv")))


def direct_summary(wrapper=None, reset_options=None):
    reductions = gym.make(ENV_ID).unwrapped.metric_reductions
    episodes = evaluate(ENV_ID, "analytic", EPISODES, SEED, dict(ENV_KWARGS), wrapper=wrapper, reset_options=reset_options)
    return aggregate([episode_row(e, reductions) for e in episodes])


def assert_row_is(row, summary):
    compared = [k for k in row if k not in UNCOMPARED]
    assert "return" in compared and "success" in compared and len(compared) > 4
    for key in compared:
        expected = summary[key][0]
        value = float(row[key])
        assert value == pytest.approx(expected, rel=1e-12, abs=1e-12, nan_ok=True), key


@pytest.mark.parametrize("name", ["M", "m", "l"])
def test_parameter_sweep_rows_are_runs_at_the_scaled_parameter(tmp_path, name):
    nominal = getattr(gym.make(ENV_ID).unwrapped.nominal_params, name)
    values = (0.6, 1.7)
    rows = sweep_rows(tmp_path, f"param:{name}=" + ",".join(map(str, values)))
    assert [float(r["value"]) for r in rows] == list(values)
    summaries = [direct_summary(reset_options={"params": {name: v * nominal}}) for v in values]
    assert summaries[0]["return"] != summaries[1]["return"]  # the parameter matters at these values
    for row, summary in zip(rows, summaries):
        assert_row_is(row, summary)


def test_case_differing_parameters_give_different_sweeps(tmp_path):
    """Scaling M and scaling m are different experiments (the rows above pin each one)."""
    body = sweep_rows(tmp_path / "M", "param:M=1.5")[0]
    wheel = sweep_rows(tmp_path / "m", "param:m=1.5")[0]
    assert float(body["return"]) != float(wheel["return"])


@pytest.mark.parametrize("kind, values, wrap", [
    ("act_noise", (0.02, 0.2), lambda v: (lambda env: ActionNoise(env, std=v))),
    ("obs_noise", (0.005, 0.05), lambda v: (lambda env: ObservationNoise(env, std=v))),
    ("delay", (1, 4), lambda v: (lambda env: ActionDelay(env, steps=int(v)))),
    ("push", (5.0, 40.0), lambda v: (lambda env: RandomPushes(env, magnitude=v, rate=0.5))),
])
def test_perturbation_sweep_rows_are_runs_with_the_wrapper_at_that_strength(tmp_path, kind, values, wrap):
    rows = sweep_rows(tmp_path, f"{kind}=" + ",".join(map(str, values)))
    assert [float(r["value"]) for r in rows] == [float(v) for v in values]
    summaries = [direct_summary(wrapper=wrap(v)) for v in values]
    assert summaries[0]["return"] != summaries[1]["return"]
    for row, summary in zip(rows, summaries):
        assert_row_is(row, summary)
