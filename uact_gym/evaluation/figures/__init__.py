"""Per-env figures for ``uact-eval``, beside the generic time-series plot.

The system table (:data:`uact_gym.systems.SYSTEMS`) lists each env's figures: functions
``fn(episode: Episode) -> matplotlib Figure`` (or ``fn(episodes: list[Episode])`` with
``many=True``) that rebuild what they draw from the episode's record
(``episode.model_params(Params)``, ``episode.task_settings(Task)``) and read its
observations by block name (``episode.observed(name)``, through ``episode.layout``), never
by position; the evaluator saves each as ``<name>.png``. Their modules are imported on first use.
"""

from __future__ import annotations

from typing import Callable

from uact_gym import systems


def figures_for(env_id: str) -> list[tuple[str, Callable, bool]]:
    """``[(name, fn, many)]`` of ``env_id``'s figures (none for an id outside the table)."""
    try:
        system = systems.get(env_id)
    except ValueError:
        return []
    return [(figure.name, systems.resolve(figure.function), figure.many) for figure in system.figures]
