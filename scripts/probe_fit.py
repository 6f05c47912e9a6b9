"""Issue 37: a saturating fit of each held-out moved-IoU curve of FOCUS (posterior) in a
probe run's metrics.csv (`focus.analysis.saturation`): the plateau, the update count at
which it would cross the criterion (0.6) and both intervals, as a markdown table.

    .venv/bin/python scripts/probe_fit.py results/long/code/probe/*/metrics.csv > fit.md
"""

from __future__ import annotations

import sys
from pathlib import Path

import pandas as pd

from focus.analysis.saturation import fit_curve

CRITERION = 0.6


def main(paths: list[str]) -> None:
    print("| env | object | evaluations | plateau (95%) | updates to 0.6 (95%) | the fit says |")
    print("|---|---|---|---|---|---|")
    for path in paths:
        data = pd.read_csv(Path(path))
        part = data[
            (data["model"] == "focus")
            & (data["mode"] == "posterior")
            & (data["split"] == "moved")
            & (data["metric"] == "iou")
        ]
        for (env, name), curve in part.groupby(["env", "object"], sort=False):
            fit = fit_curve(curve["updates"].to_numpy(), curve["value"].to_numpy(), CRITERION)
            crossing = (
                "-"
                if fit.crossing is None
                else f"{fit.crossing:.0f} ({fit.crossing_low:.0f}-{fit.crossing_high:.0f})"
            )
            print(
                f"| {env} | {name} | {len(curve)} | {fit.plateau:.3f} "
                f"({fit.plateau_low:.3f}-{fit.plateau_high:.3f}) | {crossing} | {fit.note} |"
            )


if __name__ == "__main__":
    main(sys.argv[1:])
