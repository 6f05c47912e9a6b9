"""One caption per figure and table, the same in REPORT.md and in Snakemake's HTML report
(`workflow/report/<name>.rst` holds each text; tests/test_analysis.py checks they agree)."""

from __future__ import annotations

CAPTIONS = {
    "exploration_over_time": (
        "Exploration metrics against frames: the mean per episode of each run up to that "
        "frame (the last point is the Table 2 cell), mean ± standard error over seeds, the y "
        "axis fitted to the last nine tenths of the frames; look for FOCUS (red) above the "
        "others and above our random control (dashed purple)."
    ),
    "intervals": (
        "Interval estimates per metric: each agent's and the random control's mean (dot) and "
        "interquartile mean (square) over runs, with their stratified bootstrap confidence "
        "intervals (bars; none with one seed); look for FOCUS (red) right of the others."
    ),
    "performance_profiles": (
        "Performance profiles: the fraction of runs, every env that defines the metric pooled, "
        "whose score exceeds each threshold, with its stratified bootstrap confidence band; a "
        "curve above another scores higher across the runs."
    ),
    "adaptation": (
        "Adaptation to the sparse tasks: evaluation return against frames, mean ± standard "
        "error over seeds; the paper's FOCUS rises first and highest."
    ),
    "dense_tasks": (
        "Dense tasks, FOCUS vs Dreamer: evaluation return against frames, mean ± standard "
        "error over seeds; the paper's FOCUS learns as fast as Dreamer or faster."
    ),
    "reconstructions": (
        "Reconstructions of a held-out scripted interaction (the episode whose objects move "
        "most) by the exploration runs: truth, FOCUS with its masks, Dreamer; look at the cubes."
    ),
    "probe_curves": (
        "World-model probe: mask IoU, RGB and depth error on moved frames of held-out "
        "episodes against updates; FOCUS's masks follow the objects where its IoU rises above "
        "the static prior."
    ),
    "probe_grid": (
        "World-model probe, one held-out episode: truth, segmentation, FOCUS and its masks, "
        "Dreamer, object crops; look for masks that move with the objects."
    ),
    "offline_curves": (
        "World models trained offline on the recorded robot episodes with their prompted "
        "masks: scores on the held-out episodes against updates."
    ),
    "offline_recon": (
        "Offline world models on a held-out recorded window: truth, the prompted masks, "
        "FOCUS and its masks, Dreamer; look at the objects."
    ),
    "table1": (
        "Table 1: episodes of the exploration stage in which each sparse task reward was "
        "found, ours (mean ± std over seeds) with the paper's number in parentheses; the last "
        "row is our random control, which the paper does not have."
    ),
    "table2": (
        "Table 2: exploration metrics per episode, averaged over the exploration stage, ours "
        "(mean ± std over seeds) with the paper's number in parentheses; each env's last row "
        "is our random control, which the paper does not have."
    ),
    "table2_intervals": (
        "Table 2 as interval estimates: each agent's and the random control's mean and "
        "interquartile mean over runs, each with its stratified bootstrap confidence interval "
        "in brackets (runs resampled, not episodes)."
    ),
    "report": (
        "The reproduction report: Tables 1 and 2 beside the paper's numbers, each agent "
        "against the random control, the figures, the world-model probe and the offline path."
    ),
}
