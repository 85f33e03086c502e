"""One episode limit under ``gymnasium.make``: Gymnasium's ``TimeLimit`` and the env's own.

Every uact_gym id is registered with ``max_episode_steps`` equal to its default
``episode_time / control_period`` and with :class:`EpisodeLimit` as an additional wrapper,
which ``gymnasium.make`` applies outside ``TimeLimit``. It makes the two limits one:

* ``max_episode_steps`` passed to ``make`` (any value other than the registered one): the env's
  own limit gives way to it (:meth:`~uact_gym.envs.base.UActEnv.set_max_episode_steps`, so
  ``env.unwrapped`` stops there too), and ``env.spec.max_episode_steps`` is what happens;
* not passed, but ``episode_time`` or ``control_period`` changed: ``TimeLimit`` is set to the
  env's own step count, so both end the episode at ``episode_time``;
* ``max_episode_steps=-1`` (no ``TimeLimit``): the env's own ``episode_time`` limit alone.

A ``max_episode_steps`` passed together with ``episode_time`` wins over it, except one equal
to the registered default, which cannot be told from the default: then ``episode_time`` wins.
"""

from __future__ import annotations

import gymnasium as gym
from gymnasium.wrappers import TimeLimit


def _time_limit(env: gym.Env) -> TimeLimit | None:
    while isinstance(env, gym.Wrapper):
        if isinstance(env, TimeLimit):
            return env
        env = env.env
    return None


class EpisodeLimit(gym.Wrapper, gym.utils.RecordConstructorArgs):
    """Reconcile ``TimeLimit`` and the env's ``episode_time`` (see the module docstring);
    otherwise a pass-through. Its ``step`` is the wrapped env's own bound method (an
    instance attribute: no call of its own per step; a copy's is its copied env's)."""

    def __init__(self, env: gym.Env):
        gym.utils.RecordConstructorArgs.__init__(self)
        super().__init__(env)
        self.step = env.step
        base = env.unwrapped
        limit = _time_limit(env)
        if limit is None:
            return
        spec_id = base.spec.id if base.spec is not None else None
        registered = gym.spec(spec_id).max_episode_steps if spec_id in gym.registry else None
        steps = limit._max_episode_steps
        if steps == registered and base.max_episode_steps is not None and base.max_episode_steps != registered:
            limit._max_episode_steps = base.max_episode_steps  # episode_time or control_period changed
            limit._cached_spec = None
        else:
            base.set_max_episode_steps(steps)


__all__ = ["EpisodeLimit"]
