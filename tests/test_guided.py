"""Guided learning (train/guided/): Jump-Start RL hands over at h and its curriculum moves h
back on success; behaviour cloning fits the teacher's actions on its states; DAgger labels
the learner's states with the teacher's actions there."""

import sys
from pathlib import Path
from types import SimpleNamespace

import gymnasium as gym
import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "train"))

import uact_gym  # noqa: E402,F401
from uact_gym import baselines  # noqa: E402
from guided import finetune, imitation, jsrl, plan  # noqa: E402

ENV = "UAct/Unicycle-v1"


def test_jump_start_hands_over_at_h_with_the_guides_state():
    env = jsrl.JumpStart(gym.make(ENV), guide_steps=7)
    obs, info = env.reset(seed=3)
    assert info["guide_steps"] == 7 and info["time"] == pytest.approx(7 * 0.01)  # the episode's clock ran on
    # the same seed driven by the controller by hand reaches the same state at step 7
    plain, controller = gym.make(ENV), baselines.make(gym.make(ENV))
    expected, _ = plain.reset(seed=3)
    controller.reset()
    for _ in range(7):
        expected, *_ = plain.step(controller.predict(expected)[0])
    np.testing.assert_array_equal(obs, expected)
    calls = []
    env.guide = SimpleNamespace(reset=lambda: None, predict=lambda o: calls.append(1) or (np.zeros(1), None))
    env.step(env.action_space.sample())
    assert not calls  # after the hand-over only the learner acts
    env.set_guide_steps(0)
    env.reset(seed=3)
    assert not calls
    with pytest.raises(ValueError, match="guide_steps"):
        env.set_guide_steps(-1)


class _Envs:
    """A stand-in VecEnv recording the hand-overs it is told."""

    def __init__(self):
        self.told = []

    def env_method(self, name, value):
        assert name == "set_guide_steps"
        self.told.append(value)


def _curriculum(tmp_path, **kwargs):
    from stable_baselines3.common.logger import Logger

    cb = jsrl.JumpStartCurriculum([60, 30, 0], threshold=0.5, window=4, state_path=tmp_path / "jsrl.json", **kwargs)
    envs = _Envs()
    cb.model = SimpleNamespace(logger=Logger(folder=None, output_formats=[]), get_env=lambda: envs)
    cb.num_timesteps = 0
    cb._on_training_start()
    return cb


def _episodes(cb, outcomes):
    for success in outcomes:
        cb.num_timesteps += 100
        cb.locals = {"dones": [True], "infos": [{"is_success": success}]}
        cb._on_step()


def test_the_curriculum_moves_the_hand_over_back_only_on_success(tmp_path):
    cb = _curriculum(tmp_path)
    assert cb.training_env.told == [60]
    _episodes(cb, [True, False, False, False, True, False])  # never 2 of the last 4
    assert cb.guide_steps == 60
    _episodes(cb, [True])  # last 4: F, T, F, T -> 50 %
    assert cb.guide_steps == 30 and cb.training_env.told[-1] == 30
    _episodes(cb, [True, True, True])  # a new stage needs a full window of its own
    assert cb.guide_steps == 30
    _episodes(cb, [True, True, True, True, True])
    assert cb.guide_steps == 0 and cb.history == [(0, 60), (700, 30), (1100, 0)]
    resumed = _curriculum(tmp_path)  # a resumed run goes on at its stage
    assert resumed.guide_steps == 0 and resumed.training_env.told == [0]


def test_curriculum_and_stages_refuse_bad_input():
    with pytest.raises(ValueError, match="decreasing"):
        jsrl.JumpStartCurriculum([0, 10])
    with pytest.raises(ValueError, match="threshold"):
        jsrl.JumpStartCurriculum([10, 0], threshold=1.5)
    assert jsrl.stages(1000, 5) == [900, 675, 450, 225, 0]


def _policy(seed=0):
    from stable_baselines3 import TD3

    env = gym.wrappers.RescaleAction(gym.make(ENV), -1.0, 1.0)
    return TD3("MlpPolicy", env, policy_kwargs={"net_arch": [64, 64]}, seed=seed, device="cpu").policy


def test_behaviour_cloning_fits_the_teachers_actions_on_its_states():
    env = gym.make(ENV, episode_time=2.0)
    data, record = imitation.collect(env, 2, seeds=[0, 1])
    assert len(data) == sum(r["steps"] for r in record) and all(r["success"] is not None for r in record)
    policy = _policy()
    import torch as th

    before = imitation.deterministic_action(policy, th.as_tensor(data.obs)).detach().numpy()
    losses = imitation.fit(policy, data, gradient_steps=1500, batch_size=128, learning_rate=2e-3)
    after = imitation.deterministic_action(policy, th.as_tensor(data.obs)).detach().numpy()
    assert losses[-1] < losses[0] / 10
    error_before, error_after = np.abs(before - data.actions).mean(), np.abs(after - data.actions).mean()
    assert error_after < 0.05 < error_before


def test_dagger_labels_the_learners_states_with_the_teachers_actions():
    env = gym.make(ENV, episode_time=1.0)
    zero = lambda obs: np.zeros(1)  # noqa: E731 - a learner that does nothing
    data, _ = imitation.collect(env, 1, seeds=[5], beta=0.0, learner=zero)
    # the states visited are the learner's: the env driven by zero actions
    replay = gym.make(ENV, episode_time=1.0)
    obs, _ = replay.reset(seed=5)
    visited = [obs]
    middle = imitation.from_unit(np.zeros(1), replay.action_space)
    while True:
        obs, _, terminated, truncated, _ = replay.step(middle)
        if terminated or truncated:
            break
        visited.append(obs)
    np.testing.assert_array_equal(data.obs, np.array(visited, np.float32))
    # each label is the teacher's action at that state (a fresh teacher run along the same states)
    teacher = baselines.make(replay)
    teacher.reset()
    labels = [imitation.to_unit(teacher.predict(o)[0], replay.action_space) for o in visited]
    np.testing.assert_allclose(data.actions, np.array(labels, np.float32), atol=1e-6)
    assert np.abs(data.actions).max() > 0.01  # the teacher asks for something the learner did not do


def test_round_selection_keeps_the_round_that_succeeds_most_alone(tmp_path, monkeypatch):
    """Each round's saved fit is played alone on the same validation seeds; the most
    successful is kept, the later one on a tie. Here round k's fit is marked by its own
    constant action, and a stand-in rollout succeeds in as many of its episodes as the
    pattern says for that round."""
    import torch as th
    from types import SimpleNamespace as NS

    policy = _policy()
    model = NS(policy=policy)
    for k in range(4):
        with th.no_grad():
            for p in policy.actor.parameters():
                p.zero_()
            policy.actor.mu[-2].bias.fill_(0.1 * k)  # tanh(0.1 k): round k acts a constant of its own
        th.save(policy.state_dict(), tmp_path / f"policy_round{k}.pt")
    pattern = {0: 0, 1: 3, 2: 1, 3: 3}  # rounds 1 and 3 tie on 3 of 4 episodes
    seen_seeds = []

    def rollout(env, episodes, seeds, beta, learner, rng):
        assert beta == 0.0  # the learner alone
        k = int(round(np.arctanh(float(learner(np.zeros(env.observation_space.shape))[0])) / 0.1))
        seen_seeds.append(list(seeds))
        return None, [{"success": i < pattern[k]} for i in range(episodes)]

    monkeypatch.setattr(imitation, "collect", rollout)
    chosen = imitation.select_round(model, gym.make(ENV), tmp_path, 4, 4, 900_000, np.random.default_rng(0))
    assert chosen["success"] == [0.0, 0.75, 0.25, 0.75] and chosen["round"] == 3
    assert all(s == [900_000, 900_001, 900_002, 900_003] for s in seen_seeds)  # the same seeds for every round


def test_mixing_needs_a_learner_and_beta_in_range():
    env = gym.make(ENV)
    with pytest.raises(ValueError, match="learner"):
        imitation.collect(env, 1, seeds=[0], beta=0.5)
    with pytest.raises(ValueError, match="beta"):
        imitation.collect(env, 1, seeds=[0], beta=1.5, learner=lambda o: o)


def test_guide_settings_merge_and_refuse_unknown_keys():
    assert plan.settings("jsrl", "UAct/2kPi-v1")["first"] == 0.75  # the env's entry over the default
    assert plan.settings("dagger", ENV, {"rounds": 2})["rounds"] == 2
    with pytest.raises(ValueError, match="not a setting"):
        plan.settings("bc", ENV, {"roundz": 2})
    with pytest.raises(ValueError, match="unknown guide"):
        plan.settings("magic", ENV)
    with pytest.raises(ValueError, match="start_at_zero='false'.*True or False"):
        plan.settings("residual", ENV, {"start_at_zero": "false"})  # a string would be truthy
    assert plan.settings("residual", ENV, {"start_at_zero": True})["start_at_zero"] is True


def test_jsrl_guides_only_training_and_residual_wraps_training_evaluation_and_score():
    from uact_gym.wrappers.analytic import ResidualControl

    identity = lambda env: env  # noqa: E731
    jump = plan.plan("jsrl", ENV)
    assert isinstance(jump.train_wrap(identity)(gym.make(ENV)), jsrl.JumpStart)
    assert not isinstance(jump.eval_wrap(identity)(gym.make(ENV)), jsrl.JumpStart)  # the learner is evaluated alone
    residual = plan.plan("residual", ENV, {"scale": 0.1})
    for wrap in (residual.train_wrap(identity), residual.eval_wrap(identity)):
        env = wrap(gym.make(ENV))
        assert isinstance(env, ResidualControl)
        np.testing.assert_allclose(env.action_space.high, 0.1 * gym.make(ENV).action_space.high, rtol=1e-6)


def test_critic_warmup_holds_the_actor_while_the_critics_learn_then_lets_it_move():
    import torch as th
    from stable_baselines3 import PPO, TD3

    env = gym.wrappers.RescaleAction(gym.make(ENV), -1.0, 1.0)
    model = TD3("MlpPolicy", env, learning_starts=0, batch_size=16, train_freq=1, gradient_steps=1, policy_delay=1,
                policy_kwargs={"net_arch": [16]}, seed=0, device="cpu")
    snapshot = lambda module: [p.detach().clone() for p in module.parameters()]  # noqa: E731
    changed = lambda before, module: any(not th.equal(a, b) for a, b in zip(before, module.parameters()))  # noqa: E731
    actor, critic = snapshot(model.actor), snapshot(model.critic)
    model.learn(total_timesteps=30, callback=finetune.hold_actor_callback(30))
    assert not changed(actor, model.actor) and changed(critic, model.critic)  # 30 updates, the actor held
    model.learn(total_timesteps=20, callback=finetune.hold_actor_callback(30), reset_num_timesteps=False)
    assert changed(actor, model.actor)  # past the warm-up (a resumed run too) the actor follows the critics
    assert plan.plan("dagger", ENV, {"critic_warmup": 30}).callbacks(None, Path("unused"))  # settings reach the run
    with pytest.raises(ValueError, match="separate actor"):
        PPO("MlpPolicy", env, n_steps=16, batch_size=16, device="cpu").learn(16, callback=finetune.hold_actor_callback(8))


def test_the_teacher_term_holds_fine_tuning_near_the_teacher_and_leaves_a_held_actor_alone(tmp_path):
    import torch as th
    from stable_baselines3 import TD3

    env = gym.wrappers.RescaleAction(gym.make(ENV), -1.0, 1.0)
    states = np.random.default_rng(0).normal(size=(64, *env.observation_space.shape)).astype(np.float32)
    teacher = np.full((64, 1), 0.5, np.float32)
    imitation.Dataset(states, teacher).save(tmp_path / "data.npz")

    def fine_tune(callbacks):
        model = TD3("MlpPolicy", env, learning_starts=0, batch_size=16, train_freq=1, gradient_steps=1, policy_delay=1,
                    learning_rate=1e-3, policy_kwargs={"net_arch": [16]}, seed=0, device="cpu")
        model.learn(total_timesteps=300, callback=callbacks)
        with th.no_grad():
            return float(th.mean((model.actor(th.as_tensor(states)) - th.as_tensor(teacher)) ** 2))

    alone = fine_tune([])
    pulled = fine_tune([finetune.regularize_actor_callback(tmp_path / "data.npz", alpha=0.01)])
    assert pulled < 0.1 * alone  # the teacher term dominates at a small alpha: the actor sits near 0.5 on the data
    held = fine_tune([finetune.hold_actor_callback(300), finetune.regularize_actor_callback(tmp_path / "data.npz", 0.01)])
    untrained = TD3("MlpPolicy", env, policy_kwargs={"net_arch": [16]}, seed=0, device="cpu")
    with th.no_grad():
        start = float(th.mean((untrained.actor(th.as_tensor(states)) - th.as_tensor(teacher)) ** 2))
    assert held == pytest.approx(start)  # held: neither the critic's pull nor the teacher's moves it
    with pytest.raises(ValueError, match="alpha"):
        finetune.regularize_actor_callback(tmp_path / "data.npz", alpha=0.0)
    assert len(plan.plan("dagger", ENV, {"critic_warmup": 5, "bc_weight": 2.5}).callbacks(None, tmp_path)) == 2


@pytest.mark.parametrize("algo", ["ppo", "sac", "td3"])
def test_a_residual_started_at_zero_acts_as_the_controller_alone(algo):
    """``start_at_zero``: the actor's mean-action layer zeroed before RL, so the deterministic
    residual is exactly 0 on any observation and the residual policy's first episode is the
    controller's own, action for action."""
    from stable_baselines3 import PPO, SAC, TD3

    from uact_gym.wrappers.analytic import ResidualControl, ResidualPolicy

    Algo = {"ppo": PPO, "sac": SAC, "td3": TD3}[algo]
    residual_plan = plan.plan("residual", ENV, {"scale": 0.05, "start_at_zero": True})
    env = residual_plan.train_wrap(lambda e: gym.wrappers.RescaleAction(e, -1.0, 1.0))(gym.make(ENV))
    model = Algo("MlpPolicy", env, seed=0, device="cpu", policy_kwargs={"net_arch": [16]})
    obs = np.random.default_rng(0).normal(size=(20, *env.observation_space.shape)).astype(np.float32)
    assert np.abs(model.predict(obs, deterministic=True)[0]).max() > 1e-4  # a fresh actor's mean is not 0
    assert residual_plan.before_rl(model, Path("unused"), resumed=False, make_env=None) is None
    np.testing.assert_array_equal(model.predict(obs, deterministic=True)[0], 0.0)
    # its zero is zero in [-1, 1] and in the symmetric residual bounds alike
    controller, alone = baselines.make(gym.make(ENV)), gym.make(ENV)
    combined = ResidualPolicy(model, baselines.make(gym.make(ENV)), ResidualControl(gym.make(ENV), 0.05).action_space)
    observation, _ = alone.reset(seed=4)
    controller.reset(), combined.reset()
    for _ in range(50):
        expected = controller.predict(observation)[0]
        np.testing.assert_array_equal(combined.predict(observation)[0], np.asarray(expected, np.float32))
        observation, *_ = alone.step(expected)


def test_a_residual_run_records_its_training_settings_but_acts_with_its_scale_only(tmp_path):
    from uact_gym.evaluation.policies import residual_run_kwargs

    (tmp_path / "meta.json").write_text('{"guide": "residual", "guide_kwargs": {"scale": 0.05, "start_at_zero": true}}')
    assert residual_run_kwargs(tmp_path / "model.zip") == {"scale": 0.05}
