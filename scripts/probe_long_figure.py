"""Issue 37: the long probe's curves, held-out moved frames beside the training split's
(`train_moved`): per env and object, FOCUS's mask IoU, and FOCUS's and Dreamer's RGB error,
posterior, against updates; the criterion (0.6) and the static prior's IoU dashed.

    .venv/bin/python scripts/probe_long_figure.py OUT.png results/long/code/probe/*/metrics.csv
"""

from __future__ import annotations

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import pandas as pd

CRITERION = 0.6
SPLITS = (("moved", "held-out", "-"), ("train_moved", "training", ":"))
RGB = (("focus", "FOCUS", "tab:red"), ("dreamer", "Dreamer", "tab:blue"))


def main(out: Path, paths: list[str]) -> None:
    data = pd.concat([pd.read_csv(p) for p in paths])
    data = data[data["mode"].isin(["posterior", "none"])]
    objects = list(dict.fromkeys(zip(data["env"], data["object"], strict=True)))
    fig, axes = plt.subplots(len(objects), 2, figsize=(10, 2.9 * len(objects)), squeeze=False)
    for row, (env, name) in enumerate(objects):
        part = data[(data["env"] == env) & (data["object"] == name)]
        iou, rgb = axes[row]
        for split, label, style in SPLITS:
            here = part[part["split"] == split]
            line = here[(here["model"] == "focus") & (here["metric"] == "iou")]
            iou.plot(
                line["updates"], line["value"], style, color="tab:red", label=f"FOCUS, {label}"
            )
            for model, model_label, colour in RGB:
                line = here[(here["model"] == model) & (here["metric"] == "rgb_mse")]
                rgb.plot(
                    line["updates"],
                    line["value"],
                    style,
                    color=colour,
                    label=f"{model_label}, {label}",
                )
        prior = part[
            (part["model"] == "static_prior")
            & (part["split"] == "moved")
            & (part["metric"] == "iou")
        ]["value"]
        if not prior.empty:
            iou.axhline(float(prior.iloc[0]), color="grey", ls="--", lw=1, label="static prior")
        iou.axhline(CRITERION, color="black", ls="--", lw=1, label="criterion")
        iou.set_title(f"{env} {name}: FOCUS mask IoU, moved frames", fontsize=9)
        rgb.set_title(f"{env} {name}: moved-object RGB error", fontsize=9)
        for ax in (iou, rgb):
            ax.set_xlabel("updates", fontsize=8)
            ax.tick_params(labelsize=7)
    axes[0, 0].legend(fontsize=6)
    axes[0, 1].legend(fontsize=6)
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    plt.close(fig)


if __name__ == "__main__":
    main(Path(sys.argv[1]), sys.argv[2:])
