"""RL fine-tuning from an imitated actor (``--guide bc|dagger`` with ``--timesteps`` > 0):
two callbacks that keep the first RL updates from undoing the imitation.

* :func:`hold_actor_callback` (setting ``critic_warmup``): the actor is held fixed while the
  critics fit the imitated policy's own episodes, so its first updates follow a critic of
  that policy rather than a random one.
* :func:`regularize_actor_callback` (setting ``bc_weight``): every actor update also pulls
  the actor toward the teacher on the imitation data, as TD3+BC does toward a dataset's
  actions (Fujimoto & Gu 2021): the actor's gradient is that of
  ``−Q(s, π(s)) + (mean|Q| / α) · ‖π(s_D) − a_D‖²``, the second term on a batch of the
  imitation pass's (state, teacher action) pairs, ``α = bc_weight`` (the paper's 2.5; a
  smaller α holds the actor closer to the teacher).

Both need an algorithm with a separate actor (TD3, SAC, TQC, CrossQ).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from guided.imitation import Dataset, _actor_parameters, deterministic_action


def _require_actor(model: Any, setting: str) -> None:
    if getattr(model.policy, "actor", None) is None:
        raise ValueError(f"{setting} needs an algorithm with a separate actor (TD3, SAC, TQC, CrossQ), "
                         f"not {type(model).__name__}")


def hold_actor_callback(steps: int) -> Any:
    """A :class:`HoldActor` callback (SB3 imported only when a run needs it)."""
    from stable_baselines3.common.callbacks import BaseCallback

    class HoldActor(BaseCallback):
        """Hold the actor's weights fixed through the updates of the first ``steps`` env
        steps (released once ``num_timesteps`` passes ``steps``; ``requires_grad`` off: the actor loss still backpropagates into the
        critics' graph, but the actor's optimizer has nothing to move). Needs a separate
        actor (TD3, SAC, TQC, CrossQ); a resumed run past ``steps`` is not held."""

        def __init__(self):
            super().__init__()
            self.held = False

        def _on_training_start(self) -> None:
            _require_actor(self.model, "critic_warmup")
            self._hold(self.model.num_timesteps <= steps)

        def _on_step(self) -> bool:
            if self.held and self.model.num_timesteps > steps:
                self._hold(False)
            return True

        def _hold(self, held: bool) -> None:
            for parameter in _actor_parameters(self.model.policy):
                parameter.requires_grad_(not held)
            self.held = held

    return HoldActor()


def regularize_actor_callback(data_path: str | Path, alpha: float, batch_size: int = 256, seed: int = 0) -> Any:
    """A callback that adds the teacher term (module docstring) to every actor update, the
    imitation data read from ``data_path`` (``imitation/data.npz``)."""
    from stable_baselines3.common.callbacks import BaseCallback

    if not (isinstance(alpha, (int, float)) and 0.0 < alpha < float("inf")):
        raise ValueError(f"bc_weight (TD3+BC's alpha) must be a positive finite number, got {alpha!r}")

    class RegularizeActor(BaseCallback):
        """Wraps the actor optimizer's ``step``: before each, the teacher term's gradient is
        added to the actor's (a held actor, see :func:`hold_actor_callback`, is left alone)."""

        def _on_training_start(self) -> None:
            import torch as th

            _require_actor(self.model, "bc_weight")
            data = Dataset.load(data_path)
            if len(data) == 0:
                raise ValueError(f"bc_weight: no imitation data in {data_path}")
            obs, target = th.as_tensor(data.obs), th.as_tensor(data.actions)
            rng = np.random.default_rng(seed)
            model = self.model
            optimizer = model.actor.optimizer
            step = getattr(optimizer, "unregularized_step", optimizer.step)  # once, also after a resume

            def regularized_step(*args, **kwargs):
                if all(p.requires_grad for p in _actor_parameters(model.policy)):
                    index = th.as_tensor(rng.integers(0, len(data), size=min(batch_size, len(data))))
                    with th.no_grad():
                        q_scale = model.critic.q1_forward(obs[index], target[index]).abs().mean()
                    teacher = th.mean((deterministic_action(model.policy, obs[index]) - target[index]) ** 2)
                    (q_scale / alpha * teacher).backward()
                return step(*args, **kwargs)

            optimizer.unregularized_step = step
            optimizer.step = regularized_step

        def _on_step(self) -> bool:
            return True

    return RegularizeActor()
