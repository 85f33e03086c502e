"""Parallel and distributed execution of independent units of work (episode batches,
training runs) on one process, local processes (joblib/loky) or a Ray cluster.

See ``runner`` for the backends, failures and Ctrl-C, ``episodes`` for episode units.
"""

from uact_gym.execution.episodes import EpisodeUnit, build_wrapper, episodes_of, plan_episode_units, run_episode_unit
from uact_gym.execution.runner import (
    BACKENDS,
    AddressError,
    RunReport,
    UnitFailure,
    UnitsFailed,
    default_workers,
    describe,
    resolve_address,
    run_units,
)

__all__ = [
    "BACKENDS", "AddressError", "EpisodeUnit", "RunReport", "UnitFailure", "UnitsFailed", "build_wrapper",
    "default_workers", "describe", "episodes_of", "plan_episode_units", "resolve_address", "run_episode_unit",
    "run_units",
]
