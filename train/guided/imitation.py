"""Behaviour cloning and DAgger from a reference controller, as a supervised pass on an SB3
policy's actor (the ``imitation`` library does not install with the pinned stack).

Actions are normalized to [-1, 1] (the agent's side of ``RescaleAction``): the target for an
observation is the teacher's action mapped affinely from the env's bounds, clipped. The
actor's deterministic action is fitted by mean squared error. DAgger (Ross et al. 2011)
runs the mixture "teacher with probability β, learner otherwise" step by step, labels every
visited state with the teacher's action there (``TeacherAction``: the teacher runs alongside
on the visited trajectory, so a dynamic controller's own states follow it) and refits on
the aggregate of all rounds.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

import gymnasium as gym
import numpy as np

from uact_gym.wrappers.analytic import TeacherAction


def to_unit(action: np.ndarray, space: gym.spaces.Box) -> np.ndarray:
    """Physical action(s) (..., n) → [-1, 1] by the bounds of ``space``, clipped."""
    low, high = space.low.astype(np.float64), space.high.astype(np.float64)
    return np.clip(2.0 * (np.asarray(action, dtype=np.float64) - low) / (high - low) - 1.0, -1.0, 1.0)


def from_unit(action: np.ndarray, space: gym.spaces.Box) -> np.ndarray:
    """[-1, 1] action(s) → physical units of ``space`` (float32)."""
    low, high = space.low.astype(np.float64), space.high.astype(np.float64)
    return (low + 0.5 * (np.clip(action, -1.0, 1.0) + 1.0) * (high - low)).astype(np.float32)


def deterministic_action(policy: Any, obs):
    """The policy's deterministic action in [-1, 1] for a batch of observations, as a
    differentiable tensor (SAC/TQC/CrossQ: the squashed mean; TD3: the actor; PPO/A2C: the
    Gaussian's mean, unsquashed: the env wrapper clips it)."""
    actor = getattr(policy, "actor", None)
    if actor is not None:
        try:
            return actor(obs, deterministic=True)
        except TypeError:  # TD3's actor takes no `deterministic`
            return actor(obs)
    return policy.get_distribution(obs).distribution.mean


def _actor_parameters(policy: Any):
    actor = getattr(policy, "actor", None)
    return list((actor if actor is not None else policy).parameters())


@dataclass
class Dataset:
    """Observations (N, obs_dim) and the teacher's actions in [-1, 1] (N, act_dim)."""

    obs: np.ndarray = field(default_factory=lambda: np.zeros((0, 0), np.float32))
    actions: np.ndarray = field(default_factory=lambda: np.zeros((0, 0), np.float32))

    def __len__(self) -> int:
        return len(self.obs)

    def extend(self, obs: np.ndarray, actions: np.ndarray) -> "Dataset":
        if len(self) == 0:
            return Dataset(np.asarray(obs, np.float32), np.asarray(actions, np.float32))
        return Dataset(np.concatenate([self.obs, obs]).astype(np.float32),
                       np.concatenate([self.actions, actions]).astype(np.float32))

    def save(self, path: str | Path) -> None:
        from uact_gym.agents import files

        files.write_atomically(Path(path), lambda f: np.savez(f, obs=self.obs, actions=self.actions))

    @classmethod
    def load(cls, path: str | Path) -> "Dataset":
        with np.load(path) as data:
            return cls(data["obs"], data["actions"])


def collect(env: gym.Env, episodes: int, seeds: list[int], beta: float = 1.0,
            learner: Callable[[np.ndarray], np.ndarray] | None = None,
            rng: np.random.Generator | None = None) -> tuple[Dataset, list[dict[str, Any]]]:
    """Roll ``episodes`` episodes in ``env`` (wrapped in ``TeacherAction`` here if it is not),
    each step acting as the teacher with probability ``beta`` and as ``learner`` (obs →
    action in [-1, 1]) otherwise; every visited observation is labelled with the teacher's
    action. Returns the dataset and per-episode ``{"seed", "steps", "success", "return"}``.
    """
    if not 0.0 <= beta <= 1.0:
        raise ValueError(f"beta must be in [0, 1], got {beta}")
    if beta < 1.0 and learner is None:
        raise ValueError("beta < 1 needs a learner")
    if len(seeds) < episodes:
        raise ValueError(f"need {episodes} seeds, got {len(seeds)}")
    if not _has_teacher(env):
        env = TeacherAction(env)
    rng = rng if rng is not None else np.random.default_rng(0)
    space = env.action_space
    all_obs, all_act, record = [], [], []
    for episode in range(episodes):
        obs, info = env.reset(seed=int(seeds[episode]))
        total, steps = 0.0, 0
        while True:
            label = to_unit(info["teacher_action"], space)
            all_obs.append(np.asarray(obs, np.float32))
            all_act.append(label)
            unit = label if rng.random() < beta else np.asarray(learner(obs), np.float64)
            obs, reward, terminated, truncated, info = env.step(from_unit(unit, space))
            total, steps = total + float(reward), steps + 1
            if terminated or truncated:
                break
        record.append({"seed": int(seeds[episode]), "steps": steps, "success": bool(info.get("is_success", False)),
                       "return": total})
    return Dataset(np.array(all_obs, np.float32), np.array(all_act, np.float32)), record


def _has_teacher(env: gym.Env) -> bool:
    while isinstance(env, gym.Wrapper):
        if isinstance(env, TeacherAction):
            return True
        env = env.env
    return False


def fit(policy: Any, data: Dataset, gradient_steps: int, batch_size: int = 256, learning_rate: float = 1e-3,
        seed: int = 0) -> list[float]:
    """Fit the policy's deterministic action to ``data`` by MSE with Adam over the actor's
    parameters; returns the loss of every 100th step (the mean over those 100)."""
    import torch as th

    if len(data) == 0:
        raise ValueError("fit needs a non-empty dataset")
    generator = np.random.default_rng(seed)
    params = _actor_parameters(policy)
    optimizer = th.optim.Adam(params, lr=learning_rate)
    obs = th.as_tensor(data.obs)
    target = th.as_tensor(data.actions)
    policy.set_training_mode(True)
    losses, running = [], []
    for step in range(gradient_steps):
        index = th.as_tensor(generator.integers(0, len(data), size=min(batch_size, len(data))))
        loss = th.mean((deterministic_action(policy, obs[index]) - target[index]) ** 2)
        optimizer.zero_grad()
        loss.backward()
        optimizer.step()
        running.append(loss.item())
        if len(running) == 100 or step == gradient_steps - 1:
            losses.append(float(np.mean(running)))
            running = []
    policy.set_training_mode(False)
    return losses


def policy_actor(policy: Any) -> Callable[[np.ndarray], np.ndarray]:
    """obs → the policy's deterministic action in [-1, 1] (numpy)."""
    import torch as th

    def act(obs: np.ndarray) -> np.ndarray:
        with th.no_grad():
            return deterministic_action(policy, th.as_tensor(np.asarray(obs, np.float32)[None]))[0].numpy()

    return act


@dataclass
class ImitationConfig:
    """Settings of the supervised pass (``guide_kwargs`` of a hyperparameter entry).

    demos: demonstration episodes (teacher alone, β = 1) before round 1.
    rounds: DAgger rounds after the demonstrations (0: plain BC).
    episodes_per_round: learner-visited episodes a round adds.
    beta0, beta_decay: round k (1-based) mixes with β = max(0, beta0 − (k − 1)·beta_decay).
    gradient_steps: Adam steps after the demonstrations and after each round.
    select_episodes: 0 keeps the last round's fit; n > 0 plays every round's fit alone on n
        validation episodes (seeds of their own, neither a round's nor the score's) and keeps
        the one that succeeds most often (ties: the later round) — model selection, since
        DAgger's fits need not improve from round to round.
    critic_warmup, bc_weight: settings of the RL fine-tuning after the pass (``--timesteps``
        > 0), not of the pass: the actor held fixed for the first ``critic_warmup`` env steps,
        and TD3+BC's α for a pull toward the teacher on this pass's data (0: none); see
        ``guided/finetune.py``.
    """

    demos: int = 40
    rounds: int = 0
    episodes_per_round: int = 30
    beta0: float = 0.5
    beta_decay: float = 0.1
    gradient_steps: int = 20_000
    batch_size: int = 256
    learning_rate: float = 1e-3
    select_episodes: int = 0
    critic_warmup: int = 0
    bc_weight: float = 0.0

    def beta(self, round_number: int) -> float:
        return max(0.0, self.beta0 - (round_number - 1) * self.beta_decay)


def imitate(model: Any, make_env: Callable[[], gym.Env], config: ImitationConfig, folder: Path, seed: int,
            log: Callable[[str], None] = print) -> dict[str, Any]:
    """BC (``config.rounds == 0``) or DAgger on ``model.policy``, resumable: after the
    demonstrations and after each round the dataset (``data.npz``), the policy
    (``policy.pt``, and ``policy_round<k>.pt`` to evaluate any round later) and the record (``imitation.json``) are written atomically in ``folder``;
    a call that finds them continues after the last round done. Returns the record
    (per round: samples, β, the visited episodes' success, last loss, CPU seconds)."""
    import json
    import time

    import torch as th

    from uact_gym.agents import files

    folder.mkdir(parents=True, exist_ok=True)
    record_path = folder / "imitation.json"
    record = json.loads(record_path.read_text()) if record_path.exists() else {"rounds": []}
    if record["rounds"]:
        model.policy.load_state_dict(th.load(folder / "policy.pt"))
        data = Dataset.load(folder / "data.npz")
    else:
        data = Dataset()
    env = make_env()
    rng = np.random.default_rng(seed)
    seed_base = 1_000_000 * (seed + 1)
    for k in range(len(record["rounds"]), config.rounds + 1):
        tic = time.process_time()
        beta = 1.0 if k == 0 else config.beta(k)
        episodes = config.demos if k == 0 else config.episodes_per_round
        seeds = list(range(seed_base + 1000 * k, seed_base + 1000 * k + episodes))
        new, episodes_record = collect(env, episodes, seeds, beta=beta,
                                       learner=None if beta == 1.0 else policy_actor(model.policy), rng=rng)
        data = data.extend(new.obs, new.actions)
        losses = fit(model.policy, data, config.gradient_steps, config.batch_size, config.learning_rate, seed + k)
        row = {"round": k, "beta": beta, "samples": len(data), "visited_success": float(np.mean([e["success"] for e in episodes_record])),
               "visited_steps": [e["steps"] for e in episodes_record], "loss_first": losses[0], "loss_last": losses[-1],
               "cpu_s": round(time.process_time() - tic, 1)}
        data.save(folder / "data.npz")
        files.write_atomically(folder / "policy.pt", lambda f: th.save(model.policy.state_dict(), f))
        files.write_atomically(folder / f"policy_round{k}.pt", lambda f: th.save(model.policy.state_dict(), f))
        record["rounds"].append(row)
        files.write_json(record_path, record)
        log(f"imitation round {k}: beta {beta:.2f}, {len(data)} samples, visited success {row['visited_success']:.0%}, "
            f"loss {losses[0]:.2e} -> {losses[-1]:.2e}, {row['cpu_s']} CPU s")
    if config.select_episodes > 0 and "selection" not in record:
        record["selection"] = select_round(model, env, folder, len(record["rounds"]), config.select_episodes,
                                           seed_base + VALIDATION_OFFSET, rng)
        files.write_json(record_path, record)
        log(f"imitation: kept round {record['selection']['round']} "
            f"(validation success {record['selection']['success'][record['selection']['round']]:.0%})")
    if "selection" in record:
        model.policy.load_state_dict(th.load(folder / f"policy_round{record['selection']['round']}.pt"))
    return record


#: validation seeds start here above a run's seed base (its rounds use base + 1000·k, k ≤ 899)
VALIDATION_OFFSET = 900_000


def select_round(model: Any, env: gym.Env, folder: Path, rounds: int, episodes: int, first_seed: int,
                 rng: np.random.Generator) -> dict[str, Any]:
    """Play each round's saved fit (``policy_round<k>.pt``, k < ``rounds``) alone on the same
    ``episodes`` validation seeds from ``first_seed``; returns ``{"round", "success",
    "seeds"}`` with the success rate per round and the round kept (most successes, the later
    round on a tie)."""
    import torch as th

    seeds = list(range(first_seed, first_seed + episodes))
    success = []
    for k in range(rounds):
        model.policy.load_state_dict(th.load(folder / f"policy_round{k}.pt"))
        _, played = collect(env, episodes, seeds, beta=0.0, learner=policy_actor(model.policy), rng=rng)
        success.append(float(np.mean([e["success"] for e in played])))
    best = max(range(rounds), key=lambda k: (success[k], k))
    return {"round": best, "success": success, "seeds": seeds}

