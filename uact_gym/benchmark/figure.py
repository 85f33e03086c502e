"""The scorecard's figure: success against level, one panel per applicable axis, one line
per policy, the breaking threshold dashed (levels spread over decades on a symlog axis)."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any


def success_curves(card: dict[str, Any]):
    """A matplotlib figure of a scorecard (see the module docstring)."""
    from uact_gym.evaluation import plots  # noqa: F401  (selects the non-interactive backend)
    import matplotlib.pyplot as plt

    axes = card["protocol"]["axes"]
    columns = min(4, max(1, len(axes)))
    rows = max(1, math.ceil(len(axes) / columns))
    fig, grid = plt.subplots(rows, columns, figsize=(3.6 * columns, 2.9 * rows), squeeze=False)
    for panel, (name, axis) in zip(grid.flat, axes.items()):
        for label, entry in card["policies"].items():
            success = entry["axes"][name]["success"]
            points = [(lv, s) for lv, s in zip(axis["levels"], success) if s is not None]
            if points:
                panel.plot(*zip(*points), marker="o", markersize=3, label=label)
        panel.axhline(card["protocol"]["breaking_success"], color="grey", linestyle="--", linewidth=0.8)
        panel.axvline(axis["nominal"], color="grey", linestyle=":", linewidth=0.8)
        positive = [lv for lv in axis["levels"] if lv > 0]
        if axis["nominal"] == 0 and positive and max(positive) >= 20 * min(positive):
            panel.set_xscale("symlog", linthresh=min(positive))  # levels spread over decades
            panel.set_xlim(-0.1 * min(positive), 1.3 * max(positive))
        panel.set_ylim(-0.03, 1.03)
        panel.set_title(name, fontsize=10)
        panel.set_xlabel(axis["label"], fontsize=8)
        panel.tick_params(labelsize=7)
    for panel in list(grid.flat)[len(axes):]:
        panel.set_visible(False)
    grid.flat[0].set_ylabel("success")
    if card["policies"]:
        grid.flat[0].legend(fontsize=7)
    fig.suptitle(f"{card['env_id']}: success vs level ({card['episodes']} episodes per level)", fontsize=11)
    fig.tight_layout()
    return fig


def save(card: dict[str, Any], path: Path) -> Path:
    """Draw and write the figure (PNG) to ``path``."""
    from uact_gym.evaluation import plots

    plots.save(success_curves(card), path)
    return path


__all__ = ["save", "success_curves"]
