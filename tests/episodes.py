"""Running one episode to its end under a controller, for tests that judge only how it
ended (success, termination)."""


def run_to_end(env, controller, seed, options=None):
    """``(last info, terminated)`` of the episode of ``env`` from ``reset(seed, options)``
    under ``controller`` (SB3's ``predict``, restarted at the first step)."""
    obs, info = env.reset(seed=seed, options=options)
    terminated = truncated = False
    first = True
    while not (terminated or truncated):
        obs, _, terminated, truncated, info = env.step(controller.predict(obs, episode_start=first)[0])
        first = False
    return info, terminated
