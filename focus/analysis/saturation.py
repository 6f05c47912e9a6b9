"""A saturating fit of a learning curve (issue 37): y(u) = plateau - (plateau - start) *
exp(-u / scale), by least squares over the evaluations, with the plateau's and a
threshold's crossing point's uncertainty from the fit's covariance (parametric draws).

A fit that cannot say is reported as such: no convergence, a covariance that is not finite,
or a plateau whose interval reaches the threshold both ways. No torch, no simulator."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import curve_fit


def saturating(u: np.ndarray, plateau: float, start: float, scale: float) -> np.ndarray:
    return plateau - (plateau - start) * np.exp(-u / scale)


@dataclass(frozen=True)
class Fit:
    plateau: float
    plateau_low: float  # 95% interval of the plateau (parametric draws)
    plateau_high: float
    scale: float  # updates for 1 - 1/e of the rise
    crossing: float | None  # updates at which the fitted curve reaches the threshold
    crossing_low: float | None  # 2.5% / 97.5% of the draws' crossings (inf: never)
    crossing_high: float | None
    note: str  # what the fit can and cannot say


def crossing_of(plateau: float, start: float, scale: float, threshold: float) -> float:
    """Updates at which the curve reaches `threshold` (inf where it never does)."""
    if not plateau > threshold or start >= threshold:
        return 0.0 if start >= threshold else math.inf
    return -scale * math.log((plateau - threshold) / (plateau - start))


def fit_curve(
    updates: np.ndarray, values: np.ndarray, threshold: float, draws: int = 4000, seed: int = 0
) -> Fit:
    """The saturating fit of `values` at `updates`, its plateau and where it crosses
    `threshold`, each with a 95% interval from `draws` parametric draws of the fit."""
    u, y = np.asarray(updates, float), np.asarray(values, float)
    keep = np.isfinite(y)
    u, y = u[keep], y[keep]
    if len(u) < 4:
        return Fit(math.nan, math.nan, math.nan, math.nan, None, None, None, "too few points")
    guess = (float(y.max()), float(y[0]), float(u.max()) / 2)
    bounds = ([-np.inf, -np.inf, 1.0], [np.inf, np.inf, 100 * float(u.max())])
    try:
        params, cov = curve_fit(saturating, u, y, p0=guess, bounds=bounds, maxfev=20000)
    except RuntimeError:
        return Fit(math.nan, math.nan, math.nan, math.nan, None, None, None, "no convergence")
    plateau, start, scale = (float(p) for p in params)
    if not np.all(np.isfinite(cov)):
        return Fit(plateau, math.nan, math.nan, scale, None, None, None, "covariance not finite")
    rng = np.random.default_rng(seed)
    sample = rng.multivariate_normal(params, cov, size=draws)
    plateaus = sample[:, 0]
    low, high = (float(q) for q in np.quantile(plateaus, [0.025, 0.975]))
    crossing = crossing_of(plateau, start, scale, threshold)
    crossings = np.array([crossing_of(p, s, max(c, 1.0), threshold) for p, s, c in sample])
    quantiles = np.quantile(crossings, [0.025, 0.975], method="inverted_cdf")  # inf kept
    c_low, c_high = (float(q) for q in quantiles)
    if high < threshold:
        note = f"plateau below {threshold} (95% interval)"
    elif low > threshold:
        note = f"plateau above {threshold} (95% interval)"
    else:
        note = f"the plateau's interval includes {threshold}: the fit cannot say"
    return Fit(plateau, low, high, scale, crossing, c_low, c_high, note)
