"""Keep a campaign's records, without its weights, where git keeps them.

    python train/archive.py runs/campaign/rl_tuned_sph            # -> results/campaign/rl_tuned_sph
    python train/aggregate.py results/campaign/rl_tuned_sph ...   # the same table and curves as from runs/

``runs/`` holds what training writes (checkpoints, weights, TensorBoard logs) and is not
versioned: it lives only on the machine that trained. What ``train/aggregate.py`` reads is
small, so this copies exactly that, per run folder (one with a ``meta.json``) under each
given root, to the same relative place under ``--to`` (default ``results/``, tracked): the
record ``meta.json``, the periodic evaluations ``eval/evaluations.npz`` with their
wall-clock ``eval/clock.json``, an imitation pass's ``imitation/imitation.json``, and the
campaign's own ``summary.json`` and ``tuning.json``. A run's weights are shipped with
``train.py --ship`` instead (``uact_gym/agents/zoo``). Re-running replaces the copies.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from uact_gym.agents import files

ROOT = Path(__file__).resolve().parents[1]
#: what train/aggregate.py reads of a run folder (relative paths)
RUN_RECORDS = ("meta.json", "eval/evaluations.npz", "eval/clock.json", "imitation/imitation.json")
#: what it reads of a campaign folder
CAMPAIGN_RECORDS = ("summary.json", "tuning.json")


def records(root: Path) -> list[Path]:
    """The record files under ``root`` (a campaign, run or train folder), relative to it:
    every run folder's :data:`RUN_RECORDS` that exist, and ``root``'s own
    :data:`CAMPAIGN_RECORDS`. Raises ``ValueError`` if ``root`` holds no run's ``meta.json``."""
    root = Path(root)
    if not root.is_dir():
        raise ValueError(f"{root} is not a folder")
    runs = sorted(meta.parent for meta in root.rglob("meta.json"))
    if not runs:
        raise ValueError(f"{root} holds no run (no meta.json under it): nothing to archive")
    found = [path for path in CAMPAIGN_RECORDS if (root / path).is_file()]
    found += [run.relative_to(root) / path for run in runs for path in RUN_RECORDS if (run / path).is_file()]
    return [Path(path) for path in found]


def target_for(root: Path, to: Path) -> Path:
    """Where ``root``'s records go: ``to`` / its path below the last ``runs`` folder
    (``runs/campaign/x`` -> ``to/campaign/x``); a root outside any ``runs`` keeps its name."""
    parts = Path(root).resolve().parts
    if "runs" not in parts:
        return Path(to) / parts[-1]
    below = parts[len(parts) - parts[::-1].index("runs"):]
    if not below:
        raise ValueError(f"{root} is a whole runs folder: archive its campaigns one by one")
    return Path(to).joinpath(*below)


def archive(root: Path, to: Path) -> list[Path]:
    """Copy :func:`records` of ``root`` to :func:`target_for` ``(root, to)``; returns the copies."""
    target = target_for(root, to)
    return [files.copy_file(Path(root) / path, target / path) for path in records(root)]


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("roots", nargs="+", help="campaign or train folders under runs/")
    parser.add_argument("--to", default=str(ROOT / "results"), help="where the records go (default: results/)")
    args = parser.parse_args(argv)
    for root in args.roots:
        copies = archive(Path(root), Path(args.to))
        print(f"{root}: {len(copies)} record files -> {target_for(Path(root), Path(args.to))}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
