"""The benchmark protocol end to end on a reduced protocol (2 levels × 2 episodes): each
axis perturbs what it says, the scorecard repeats exactly for fixed seeds on any backend,
every system's spec agrees with its env, and ``uact-eval --benchmark`` and the leaderboard
write their files."""

import json
import math
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import uact_gym  # noqa: F401  (registers the ids)
from uact_gym import systems
from uact_gym.benchmark import axes, leaderboard, scorecard
from uact_gym.benchmark.axes import AXIS
from uact_gym.benchmark.protocol import BenchmarkUnit, probe, run_benchmark, run_benchmark_unit
from uact_gym.benchmark.specs import ENCODER_RESOLUTION, BenchmarkSpec, Normalizers, spec_for
from uact_gym.evaluation.cli import main
from uact_gym.execution import EpisodeUnit, build_wrapper

pytestmark = pytest.mark.filterwarnings("ignore:.*out of date")  # the -v0 ids: the machinery, not the task

ROOT = Path(__file__).resolve().parents[1]
ENV = "UAct/Unicycle-v0"
SHORT = {"episode_time": 1.0}  # 100 steps: the protocol's machinery, not the task


def unicycle_context():
    env = gym.make(ENV)
    ctx = axes.context(env, spec_for(ENV))
    return env, ctx


# ------------------------------------------------------------------ each axis perturbs what it says
def test_model_cells_scale_one_parameter_each_and_the_controller_keeps_its_model():
    env, ctx = unicycle_context()
    cells = AXIS["model"].cells(1.2, ctx)
    assert [c.variant for c in cells] == list(ctx.model_params) and "M" in ctx.model_params
    cell = next(c for c in cells if c.variant == "M")
    env.reset(seed=0, options=cell.reset_options)
    nominal = env.unwrapped.nominal_params
    assert env.unwrapped.params.M == pytest.approx(1.2 * nominal.M)
    assert all(getattr(env.unwrapped.params, n) == getattr(nominal, n) for n in ctx.model_params if n != "M")


def test_model_joint_draws_every_parameter_within_the_spread():
    env, ctx = unicycle_context()
    (cell,) = AXIS["model_joint"].cells(0.1, ctx)
    wrapped = build_wrapper(cell.wrapper)(env)
    nominal = env.unwrapped.nominal_params
    ratios = []
    for seed in range(3):
        wrapped.reset(seed=seed)
        ratios += [getattr(env.unwrapped.params, n) / getattr(nominal, n) for n in ctx.model_params]
    assert all(0.9 - 1e-12 <= r <= 1.1 + 1e-12 for r in ratios) and len(set(ratios)) == len(ratios)


def test_observation_noise_std_is_the_level_times_each_blocks_range():
    env, ctx = unicycle_context()
    # the speed command moves, but no sensor reads it (the spec's unmeasured block): no noise
    assert ctx.spec.unmeasured == ("speed_command",)
    low, high = np.array([-0.1, -1.0, 0.0, 2.0]), np.array([0.1, 3.0, 5.0, 3.0])
    ctx.obs_scale = axes.observation_scale(ctx, low, high)
    assert ctx.obs_scale == pytest.approx((0.2, 4.0, 5.0, 0.0))
    (cell,) = AXIS["obs_noise"].cells(0.05, ctx)
    noisy = build_wrapper(cell.wrapper)(env)
    np.testing.assert_allclose(noisy.std, [0.01, 0.2, 0.25, 0.0])


def test_a_vector_block_gets_one_scale_its_largest_entry_range():
    env = gym.make("UAct/HeavyTop-v1")
    ctx = axes.context(env, spec_for("UAct/HeavyTop-v1"))
    span = np.array([1.0, 2.0, 3.0, 0.1, 0.2, 0.05, 10.0, 20.0])
    assert axes.observation_scale(ctx, np.zeros(8), span) == pytest.approx((3, 3, 3, 0.2, 0.2, 0.2, 20, 20))


def test_actuator_and_action_noise_cells_are_their_wrappers_at_the_level():
    env, ctx = unicycle_context()
    (actuator,) = AXIS["actuator"].cells(0.7, ctx)
    wrapped = build_wrapper(actuator.wrapper)(env)
    wrapped.reset(seed=0)
    assert wrapped.step(np.array([10.0]))[4]["applied_action"] == pytest.approx([7.0])
    (noise,) = AXIS["act_noise"].cells(0.2, ctx)
    assert build_wrapper(noise.wrapper)(gym.make(ENV)).std == pytest.approx(0.2 * env.action_space.high)


def test_delay_levels_are_whole_control_periods_up_to_40_ms():
    _, ctx = unicycle_context()  # 10 ms period
    assert AXIS["delay"].levels(ctx) == (0.0, 10.0, 20.0, 30.0, 40.0)
    ctx.control_period = 0.004  # the 2kπ robot's 4 ms: 0..10 periods, at most 9 levels
    levels = AXIS["delay"].levels(ctx)
    assert len(levels) == 9 and levels[0] == 0.0 and levels[-1] == 40.0
    assert all(abs(v / 4.0 - round(v / 4.0)) < 1e-9 for v in levels)
    (cell,) = AXIS["delay"].cells(levels[-1], ctx)
    assert cell.wrapper == {"uact_gym.wrappers.ActionDelay": {"steps": 10}}


def test_push_levels_reach_the_spec_maximum_and_push_that_hard():
    env, ctx = unicycle_context()
    levels = AXIS["push"].levels(ctx)
    assert levels[0] == 0.0 and levels[-1] == ctx.spec.push_max and len(levels) == axes.PUSH_LEVELS
    (cell,) = AXIS["push"].cells(levels[-1], ctx)
    wrapped = build_wrapper(cell.wrapper)(env)
    wrapped.reset(seed=0)
    pushes = [info["push"] for info in (wrapped.step(np.zeros(1))[4] for _ in range(400)) if info["push"] is not None]
    assert pushes and all(np.linalg.norm(p) == pytest.approx(levels[-1]) for p in pushes)


def test_encoder_cells_quantize_the_specs_blocks_and_heavy_top_has_none():
    env, ctx = unicycle_context()
    (cell,) = AXIS["encoder"].cells(10 * ENCODER_RESOLUTION, ctx)
    wrapped = build_wrapper(cell.wrapper)(env)
    obs, _ = wrapped.reset(seed=0)
    lean = env.unwrapped.observation_layout.index("lean")
    counts = obs[lean] / (10 * ENCODER_RESOLUTION)
    assert abs(counts - round(counts)) < 1e-3
    top = axes.context(gym.make("UAct/HeavyTop-v1"), spec_for("UAct/HeavyTop-v1"))
    assert "angle" in AXIS["encoder"].not_applicable(top)


def test_reduced_levels_are_the_nominal_and_the_last():
    _, ctx = unicycle_context()
    for name, axis in AXIS.items():
        full, reduced = axis.levels(ctx), axis.levels(ctx, "reduced")
        assert reduced == (axis.nominal, full[-1]) and axis.nominal in full, name


def test_model_axis_lists_what_it_leaves_out():
    env = gym.make("UAct/HeavyTop-v1")
    ctx = axes.context(env, BenchmarkSpec("tilt", Normalizers(0.1, 5.0, 0.1, 0.002), None, "test",
                                          model_exclude=(("g", "gravity is not in doubt"),)))
    assert "g" not in ctx.model_params and ctx.model_excluded["g"] == "gravity is not in doubt"
    assert set(ctx.model_params) | set(ctx.model_excluded) == set(env.unwrapped.nominal_params.field_names()) - {
        n for n in env.unwrapped.nominal_params.field_names()
        if not isinstance(getattr(env.unwrapped.nominal_params, n), float)}


# ------------------------------------------------------------------ every system's spec
@pytest.mark.parametrize("env_id", systems.latest_ids())
def test_every_systems_spec_agrees_with_its_env(env_id):
    spec, ctx, bound = probe(env_id)
    assert spec is systems.resolve(systems.get(env_id).benchmark)
    assert ctx.model_params and all(b > 0 for b in bound)
    applicable = [name for name, axis in AXIS.items() if axis.not_applicable(ctx) is None]
    assert {"model", "obs_noise", "act_noise", "actuator", "delay"} <= set(applicable)
    for name in applicable:
        assert 2 <= len(AXIS[name].levels(ctx)) <= 11, name


def test_a_spec_naming_a_block_the_layout_lacks_is_refused():
    spec = BenchmarkSpec("lean", Normalizers(0.1, 5.0, 0.1, 0.002), None, "test", unmeasured=("clock",))
    with pytest.raises(ValueError, match="clock"):
        probe(ENV, spec=spec)


def test_a_spec_naming_a_metric_the_env_lacks_is_refused():
    spec = BenchmarkSpec("no_such_metric", Normalizers(0.1, 5.0, 0.1, 0.002), None, "test")
    with pytest.raises(ValueError, match="no_such_metric"):
        probe(ENV, spec=spec)


# ------------------------------------------------------------------ the scorecard repeats
@pytest.fixture(scope="module")
def two_runs():
    common = dict(episodes=2, seed=5, level_set="reduced", env_kwargs=SHORT, progress=False)
    serial = run_benchmark(ENV, ["analytic"], workers=1, **common)
    parallel = run_benchmark(ENV, ["analytic"], workers=2, **common)
    return serial, parallel


def test_the_scorecard_is_the_same_for_fixed_seeds_on_one_or_two_workers(two_runs):
    serial, parallel = (scorecard.build(r) for r in two_runs)
    assert (serial["timing"]["workers"], parallel["timing"]["workers"]) == (1, 2)
    assert json.dumps(scorecard.without_timing(serial)) == json.dumps(scorecard.without_timing(parallel))


def test_the_scorecard_holds_every_axis_its_levels_and_the_scores(two_runs):
    result = two_runs[0]
    card = scorecard.build(result)
    entry = card["policies"]["analytic"]
    assert set(entry["axes"]) == set(card["protocol"]["axes"]) == set(AXIS)  # the unicycle has every axis
    model = entry["axes"]["model"]
    assert model["levels"] == [1.0, 1.25] and set(model["per_parameter"]) == set(card["protocol"]["model_parameters"])
    for parameter, rates in model["per_parameter"].items():  # each parameter's own breaking point
        broken = [level for level, rate in zip(model["levels"], rates) if rate < 0.5]
        assert model["per_parameter_breaking_point"][parameter] == {
            "below": 1.0 if rates[0] < 0.5 else None, "above": broken[0] if broken else None}
    for name, curve in entry["axes"].items():
        assert len(curve["success"]) == 2 and all(0 <= s <= 1 for s in curve["success"])
        assert curve["mean_success"] == pytest.approx(np.mean(curve["success"]))
    assert entry["robustness"] == pytest.approx(np.mean([c["mean_success"] for c in entry["axes"].values()]))
    assert 0 <= entry["nominal"]["performance"]["iqm"] <= 1
    # the model level's success is the mean over the parameters
    assert model["success"][1] == pytest.approx(np.mean([v[1] for v in model["per_parameter"].values()]))
    # every cell ran the same seeds
    assert all(len(outcomes) == 2 and [o.seed for o in outcomes] == [5, 6] for outcomes in result.cells.values())


# ------------------------------------------------------------------ the command and the leaderboard
@pytest.fixture(scope="module")
def cli_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("bench") / "run"
    status = main([ENV, "--benchmark", "--levels", "reduced", "--episodes", "2", "--workers", "1", "--out", str(out),
                   "--env-kwarg", "episode_time=1.0"])
    return status, out


def test_uact_eval_benchmark_writes_the_scorecard_files(cli_run):
    status, out = cli_run
    assert status == 0
    assert {p.name for p in out.iterdir()} == {"scorecard.json", "scorecard.md", "scorecard.png", "summary.json"}
    card = scorecard.read(out / "scorecard.json")
    assert card["env_id"] == ENV and card["level_set"] == "reduced" and card["episodes"] == 2
    text = (out / "scorecard.md").read_text()
    assert all(f"`{name}`" in text for name in AXIS) and "scorecard.png" in text
    assert json.loads((out / "summary.json").read_text())["files"] == ["scorecard.json", "scorecard.md", "scorecard.png",
                                                                       "summary.json"]


@pytest.mark.parametrize("extra, words", [(["--sweep", "delay=0,1"], "sweep"), (["--video"], "video"),
                                          (["--levels", "reduced"], None)])
def test_benchmark_arguments_it_does_not_take_are_refused(extra, words, capsys, tmp_path):
    argv = [ENV, *extra, "--out", str(tmp_path / "x")]
    if words is not None:
        argv.append("--benchmark")
    assert main(argv) == 2
    assert (words or "--levels") in capsys.readouterr().err and not (tmp_path / "x").exists()


def test_the_leaderboard_reads_full_scorecards_and_copies_the_figures(cli_run, tmp_path):
    _, out = cli_run
    full = tmp_path / "cards" / "a"
    full.mkdir(parents=True)
    card = json.loads((out / "scorecard.json").read_text())
    card["level_set"] = "full"
    (full / "scorecard.json").write_text(json.dumps(card))
    (full / "scorecard.png").write_bytes((out / "scorecard.png").read_bytes())
    reduced = tmp_path / "cards" / "b"
    reduced.mkdir()
    (reduced / "scorecard.json").write_text((out / "scorecard.json").read_text())
    chosen, notes = leaderboard.collect(tmp_path / "cards", tmp_path / "docs")
    assert list(chosen) == [ENV] and any("reduced" in note for note in notes)
    text = leaderboard.table(chosen, "docs/benchmark/")
    row = next(line for line in text.splitlines() if line.startswith(f"| `{ENV}` | analytic"))
    entry = card["policies"]["analytic"]
    assert f"{entry['robustness']:.2f}" in row and f"(docs/benchmark/{leaderboard.figure_name(ENV)})" in row
    assert (tmp_path / "docs" / leaderboard.figure_name(ENV)).is_file()
    with pytest.raises(ValueError, match="no full-protocol"):
        leaderboard.collect(reduced, tmp_path / "docs2")


def test_the_leaderboard_merges_an_envs_policies_from_separate_runs(cli_run, tmp_path):
    """The analytic controller and an agent benchmarked in two runs (the agent with fewer
    episodes per level): both rows, each with its own episodes, the newest run of each
    policy counting, one figure for the env."""
    _, out = cli_run
    card = json.loads((out / "scorecard.json").read_text())
    card["level_set"] = "full"
    analytic = card["policies"]["analytic"]
    agent_card = dict(card, episodes=1, policies={"ppo": dict(analytic, robustness=0.125)},
                      timing=dict(card["timing"], created_utc="2999-01-01T00:00:00Z"))
    older = dict(card, policies={"ppo": dict(analytic, robustness=0.5)}, timing=dict(card["timing"], created_utc="1999-01-01T00:00:00Z"))
    for name, content in (("analytic", card), ("ppo", agent_card), ("ppo_old", older)):
        (tmp_path / "cards" / name).mkdir(parents=True)
        (tmp_path / "cards" / name / "scorecard.json").write_text(json.dumps(content))
    chosen, _ = leaderboard.collect(tmp_path / "cards", tmp_path / "docs")
    merged = chosen[ENV][1]
    assert set(merged["policies"]) == {"analytic", "ppo"} and merged["policies"]["ppo"]["robustness"] == 0.125
    rows = [line for line in leaderboard.table(chosen).splitlines() if line.startswith(f"| `{ENV}`")]
    assert len(rows) == 2 and "| 0.12 |" in rows[1] and f"| {card['episodes']} |" in rows[0] and "| 1 |" in rows[1]
    assert (tmp_path / "docs" / leaderboard.figure_name(ENV)).is_file()


def test_a_guided_agent_is_named_by_its_training_method_in_the_leaderboard(cli_run, tmp_path):
    """The shipped CartPendulumSync-v1 td3 was imitated (DAgger): its row says td3+dagger; a
    plain-RL agent keeps its algorithm's name, the controller ``analytic``."""
    from uact_gym.benchmark import scorecard

    assert scorecard.policy_method("UAct/CartPendulumSync-v1", "td3") == "td3+dagger"
    assert scorecard.policy_method("UAct/Unicycle-v1", "ppo") == "ppo"  # served by its -v0 agent
    assert scorecard.policy_method(ENV, "analytic") == "analytic"
    _, out = cli_run
    card = json.loads((out / "scorecard.json").read_text())
    card["level_set"] = "full"
    card["policies"]["td3"] = dict(card["policies"]["analytic"], policy="td3", method="td3+dagger")
    (tmp_path / "cards").mkdir()
    (tmp_path / "cards" / "scorecard.json").write_text(json.dumps(card))
    chosen, _ = leaderboard.collect(tmp_path / "cards", tmp_path / "docs")
    rows = [line for line in leaderboard.table(chosen).splitlines() if line.startswith(f"| `{ENV}`")]
    assert [row.split(" | ")[1] for row in rows] == ["analytic", "td3+dagger"]


def test_compare_scorecards_writes_the_leaderboard_and_refuses_a_readme_without_markers(cli_run, tmp_path, monkeypatch):
    sys.path.insert(0, str(ROOT / "train"))
    try:
        import compare
    finally:
        sys.path.remove(str(ROOT / "train"))
    _, out = cli_run
    cards = tmp_path / "cards"
    cards.mkdir()
    card = json.loads((out / "scorecard.json").read_text())
    card["level_set"] = "full"
    (cards / "scorecard.json").write_text(json.dumps(card))
    (cards / "scorecard.png").write_bytes((out / "scorecard.png").read_bytes())
    table = compare.main(["--scorecards", str(cards), "--out", str(tmp_path / "docs")])
    assert (tmp_path / "docs" / "benchmark" / "leaderboard.md").read_text().endswith(table)
    readme = tmp_path / "README.md"
    readme.write_text("intro\n")
    monkeypatch.setattr(compare, "ROOT", tmp_path)
    with pytest.raises(SystemExit) as exit_:
        compare.main(["--scorecards", str(cards), "--out", str(tmp_path / "docs"), "--readme"])
    assert exit_.value.code == 2 and readme.read_text() == "intro\n"
    readme.write_text("intro\n<!-- leaderboard:start -->\nold\n<!-- leaderboard:end -->\nend\n")
    compare.main(["--scorecards", str(cards), "--out", str(tmp_path / "docs"), "--readme"])
    text = readme.read_text()
    assert "\nold\n" not in text and f"(docs/benchmark/{leaderboard.figure_name(ENV)})" in text and text.endswith("<!-- leaderboard:end -->\nend\n")


def test_time_to_success_comes_from_held_time_on_a_v1_id():
    """A -v1 id records held_time: a successful episode's time to success is finite and
    below the episode's length."""
    held = [row for row in systems.SYSTEMS if row.versions]
    if not held:
        pytest.skip("no -v1 id yet")
    env_id = held[0].latest_id
    _, _, bound = probe(env_id)
    unit = BenchmarkUnit(EpisodeUnit(env_id, "analytic", (0,)), None, bound, spec_for(env_id).task_error)
    (outcome,) = run_benchmark_unit(unit)
    assert outcome.success and 0 <= outcome.time_to_success < outcome.duration and math.isfinite(outcome.effort)


def test_a_failed_cell_leaves_its_level_empty_and_the_policy_without_robustness(two_runs):
    import copy

    result = copy.copy(two_runs[0])
    result.cells = dict(result.cells)
    key = next(k for k in result.cells if k[1] == "delay")
    result.cells[key] = None  # as run_benchmark records a unit that raised
    card = scorecard.build(result)
    entry = card["policies"]["analytic"]
    assert entry["axes"]["delay"]["success"][1] is None and entry["axes"]["delay"]["breaking_point"] is None
    assert entry["complete"] is False and entry["robustness"] is None and entry["weakest_axis"] is None
    assert entry["axes"]["act_noise"]["mean_success"] is not None  # the other axes stand
    assert "| analytic | " in scorecard.markdown(card)
