"""The paper's figures as PNG and PDF: curves are mean ± standard error over seeds against
frames, one panel per task, with one colour per agent throughout (the random control: purple,
dashed); beside them the interval estimates (an interval plot per env, performance profiles)."""

from __future__ import annotations

import shutil
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from focus.analysis.published import AGENT_LABELS, CONTROL, ROWS

# No creation date: the same data give byte-identical PDFs.
PDF_METADATA = {"CreationDate": None}
# Curves with more points than this are drawn without markers.
MARKED_POINTS = 40
AGENT_COLOURS = dict(
    zip(ROWS, ("#d62728", "#1f77b4", "#2ca02c", "#ff7f0e", "#9467bd"), strict=True)
)


def _save(fig: plt.Figure, stem: Path) -> list[Path]:
    stem.parent.mkdir(parents=True, exist_ok=True)
    paths = [stem.with_suffix(".png"), stem.with_suffix(".pdf")]
    fig.savefig(paths[0], dpi=150, bbox_inches="tight")
    fig.savefig(paths[1], bbox_inches="tight", metadata=PDF_METADATA)
    plt.close(fig)
    return paths


def curve_panels(
    curves: pd.DataFrame,
    panel_keys: list[str],
    panels: list[tuple],
    titles: list[str],
    ylabel: str,
    suptitle: str,
    stem: Path,
    fit_after: float = 0.0,
) -> list[Path]:
    """One panel per entry of `panels` (values of `panel_keys`), one line per agent or control
    with runs. With `fit_after`, each panel's y axis fits the curves after that fraction of its
    frames (running means swing widely over their first episodes)."""
    count = max(len(panels), 1)
    cols = min(count, 4)
    rows = (count + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(3.4 * cols, 2.7 * rows), squeeze=False)
    for ax in axes.flat[count:]:
        ax.set_visible(False)
    for ax, panel, title in zip(axes.flat, panels, titles, strict=False):
        mask = pd.Series(True, index=curves.index)
        for key, value in zip(panel_keys, panel, strict=True):
            mask &= curves[key] == value
        data = curves[mask]
        for agent in ROWS:
            line = data[data.agent == agent].sort_values("frame")
            if line.empty:
                continue
            colour = AGENT_COLOURS[agent]
            style = ("o" if len(line) <= MARKED_POINTS else "") + (
                "--" if agent == CONTROL else "-"
            )
            ax.plot(line.frame, line["mean"], style, ms=3, color=colour, label=AGENT_LABELS[agent])
            ax.fill_between(
                line.frame, line["mean"] - line.se, line["mean"] + line.se, color=colour, alpha=0.2
            )
        if fit_after and not data.empty:
            _fit_y(ax, data[data.frame >= fit_after * data.frame.max()])
        if data.empty:
            ax.text(0.5, 0.5, "no runs", ha="center", va="center", transform=ax.transAxes)
        ax.set_title(title, fontsize=9)
        ax.set_xlabel("frames")
        ax.set_ylabel(ylabel)
        ax.grid(alpha=0.3)
    _legend(fig, axes)
    fig.suptitle(suptitle, fontsize=10)
    fig.tight_layout(rect=(0, 0.06, 1, 1))
    return _save(fig, stem)


def _legend(fig: plt.Figure, axes: np.ndarray) -> None:
    """One legend below the panels, an entry per label any panel draws."""
    handles = {}
    for ax in axes.flat:
        for handle, label in zip(*ax.get_legend_handles_labels(), strict=True):
            handles.setdefault(label, handle)
    if handles:
        fig.legend(handles.values(), handles.keys(), loc="lower center", ncol=len(handles))


def _fit_y(ax: plt.Axes, data: pd.DataFrame) -> None:
    """The y axis from the lowest to the highest mean ± standard error in `data`, plus 10%;
    left to matplotlib where no mean is finite (a metric the env does not define)."""
    data = data[np.isfinite(data["mean"])]
    if data.empty:
        return
    se = data.se.fillna(0.0)
    low, high = float((data["mean"] - se).min()), float((data["mean"] + se).max())
    margin = 0.1 * (high - low) or 0.1 * abs(high) or 1.0
    ax.set_ylim(low - margin, high + margin)


def copy_png(source_png: Path, stem: Path) -> list[Path]:
    """A picture written by a stage (`focus recon`, `focus probe`), as PNG and PDF."""
    stem.parent.mkdir(parents=True, exist_ok=True)
    png = stem.with_suffix(".png")
    shutil.copyfile(source_png, png)
    image = plt.imread(png)
    fig = plt.figure(figsize=(image.shape[1] / 150, image.shape[0] / 150))
    fig.figimage(image)
    pdf = stem.with_suffix(".pdf")
    fig.savefig(pdf, dpi=150, metadata=PDF_METADATA)
    plt.close(fig)
    return [png, pdf]


def interval_panels(estimates: pd.DataFrame, suptitle: str, stem: Path) -> list[Path]:
    """One env's interval plot: a panel per metric, a row per agent and the control, its mean
    (dot) and IQM (square) over runs with their intervals (bars; none with one seed)."""
    metrics = list(dict.fromkeys(estimates["metric"]))
    agents = [a for a in ROWS if a in set(estimates["agent"])]
    cols = min(len(metrics), 4)
    rows = (len(metrics) + cols - 1) // cols
    fig, axes = plt.subplots(
        rows, cols, figsize=(3.4 * cols, 0.45 * len(agents) * rows + 1.2), squeeze=False
    )
    for ax in axes.flat[len(metrics) :]:
        ax.set_visible(False)
    for ax, metric in zip(axes.flat, metrics, strict=False):
        for y, agent in enumerate(agents):
            row = estimates[(estimates["metric"] == metric) & (estimates["agent"] == agent)]
            if row.empty:
                continue
            row = row.iloc[0]
            colour = AGENT_COLOURS[agent]
            for name, marker, offset in (("mean", "o", -0.15), ("iqm", "s", 0.15)):
                low, high = row[f"{name}_low"], row[f"{name}_high"]
                if np.isfinite(low):
                    ax.plot([low, high], [y + offset] * 2, "-", color=colour, lw=2)
                face = colour if name == "mean" else "white"
                ax.plot(row[name], y + offset, marker, color=colour, mfc=face, ms=5)
        ax.set_yticks(range(len(agents)), [AGENT_LABELS[a] for a in agents], fontsize=7)
        ax.set_ylim(len(agents) - 0.5, -0.5)
        ax.set_title(metric, fontsize=9)
        ax.grid(alpha=0.3, axis="x")
    fig.suptitle(suptitle, fontsize=10)
    fig.tight_layout()
    return _save(fig, stem)


def profile_panels(profiles: pd.DataFrame, suptitle: str, stem: Path) -> list[Path]:
    """Performance profiles: a panel per metric, the fraction of runs above each threshold,
    a line per agent and the control with its interval as a band (none with one seed)."""
    metrics = list(dict.fromkeys(profiles["metric"]))
    cols = min(len(metrics), 4)
    rows = (len(metrics) + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(3.4 * cols, 2.7 * rows), squeeze=False)
    for ax in axes.flat[len(metrics) :]:
        ax.set_visible(False)
    for ax, metric in zip(axes.flat, metrics, strict=False):
        data = profiles[profiles["metric"] == metric]
        for agent in ROWS:
            line = data[data["agent"] == agent]
            if line.empty:
                continue
            colour = AGENT_COLOURS[agent]
            style = "--" if agent == CONTROL else "-"
            label = AGENT_LABELS[agent]
            ax.plot(
                line.tau, line.fraction, style, color=colour, label=label, drawstyle="steps-post"
            )
            if np.isfinite(line["low"]).all():
                band = {"color": colour, "alpha": 0.15, "step": "post"}
                ax.fill_between(line.tau, line["low"], line["high"], **band)
        ax.set_title(metric, fontsize=9)
        ax.set_xlabel("threshold")
        ax.set_ylabel("fraction of runs above")
        ax.set_ylim(-0.03, 1.03)
        ax.grid(alpha=0.3)
    _legend(fig, axes)
    fig.suptitle(suptitle, fontsize=10)
    fig.tight_layout(rect=(0, 0.06, 1, 1))
    return _save(fig, stem)
