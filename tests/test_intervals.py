"""Interval estimates (focus.analysis.intervals) on small tables whose intervals can be worked
out by hand: with two runs a resampled mean is one of three values, the two extremes each 1/4
likely, and with three runs each extreme is 1/27 likely; both are above 2.5%, so a 95%
percentile interval runs from the lowest to the highest value a resample can give."""

import numpy as np
import pandas as pd
import pytest
from rliable import library, metrics

from focus.analysis import intervals
from focus.analysis.published import CONTROL, TABLE2_METRICS
from focus.config import build
from focus.errors import ConfigError

STATS = intervals.Statistics(resamples=2000, seed=0, confidence=0.95)
CONTACT = {
    "focus": (0.3, 0.5),
    "apt": (0.4, 0.4),
    "p2e": (0.6, 0.7, 0.9),
    CONTROL: (0.0, 0.2),
}


def _runs(contact: dict[str, tuple[float, ...]]) -> pd.DataFrame:
    """One rs_lift row per run: its contact, pos_disp twice it, every other metric 0."""
    rows = []
    for agent, values in contact.items():
        for seed, value in enumerate(values):
            row = {"env": "rs_lift", "agent": agent, "seed": seed}
            rows.append(row | dict.fromkeys(TABLE2_METRICS, 0.0) | {"contact": value})
            rows[-1]["pos_disp"] = 2 * value
    return pd.DataFrame(rows)


def _row(frame: pd.DataFrame, **keys) -> pd.Series:
    mask = np.logical_and.reduce([frame[k] == v for k, v in keys.items()])
    (index,) = np.flatnonzero(mask)
    return frame.iloc[index]


def test_mean_and_iqm_intervals_by_hand():
    estimates = intervals.estimates(_runs(CONTACT), ["rs_lift"], list(CONTACT), STATS)
    focus = _row(estimates, agent="focus", metric="contact")
    assert focus["seeds"] == 2
    assert [focus["mean"], focus["mean_low"], focus["mean_high"]] == pytest.approx([0.4, 0.3, 0.5])
    # Two or three runs: int(n / 4) = 0 cut at each end, so the IQM is the mean.
    assert [focus["iqm"], focus["iqm_low"], focus["iqm_high"]] == pytest.approx([0.4, 0.3, 0.5])
    p2e = _row(estimates, agent="p2e", metric="pos_disp")
    assert [p2e["mean"], p2e["mean_low"], p2e["mean_high"]] == pytest.approx([44 / 30, 1.2, 1.8])
    zero = _row(estimates, agent="apt", metric="ang_disp")
    assert [zero["mean"], zero["mean_low"], zero["mean_high"]] == [0.0, 0.0, 0.0]
    assert len(estimates) == len(CONTACT) * len(TABLE2_METRICS)


def test_iqm_improvement_and_profile_are_rlibles():
    """Our one-call-for-every-metric forms give rliable's own metric on every column."""
    rng = np.random.default_rng(3)
    x = rng.integers(0, 4, size=(5, 3)).astype(float)  # ties within and across the two
    y = rng.integers(0, 4, size=(4, 3)).astype(float)
    taus = np.linspace(0, 3, 7)
    for j in range(3):
        column, other = x[:, [j]], y[:, [j]]
        assert intervals.iqm(x)[j] == pytest.approx(metrics.aggregate_iqm(column))
        assert intervals.improvement(x, y)[j] == pytest.approx(
            metrics.probability_of_improvement(column, other)
        )
    assert intervals.improvement(x, x) == pytest.approx([0.5, 0.5, 0.5])
    assert intervals.iqm(np.array([[1.0], [2.0], [3.0], [10.0]])) == pytest.approx([2.5])
    assert intervals.score_distribution(x, taus) == pytest.approx(
        library.score_distributions(x, taus)
    )


def test_differences_and_probability_of_improvement_by_hand():
    comparisons = intervals.comparisons(_runs(CONTACT), ["rs_lift"], list(CONTACT), STATS)
    # FOCUS 0.3, 0.5 against APT 0.4, 0.4: resampled differences -0.1, 0, 0.1; P of one FOCUS
    # run above one APT run: 0.5 (0 when both resampled runs are 0.3, 1 when both are 0.5).
    apt = _row(comparisons, agent="focus", other="apt", metric="contact")
    assert [apt["difference"], apt["difference_low"], apt["difference_high"]] == pytest.approx(
        [0.0, -0.1, 0.1]
    )
    assert [apt["improvement"], apt["improvement_low"], apt["improvement_high"]] == pytest.approx(
        [0.5, 0.0, 1.0]
    )
    # Against the control 0.0, 0.2: from 0.3 - 0.2 to 0.5 - 0.0, every FOCUS run above.
    control = _row(comparisons, agent="focus", other=CONTROL, metric="contact")
    assert [control["difference_low"], control["difference_high"]] == pytest.approx([0.1, 0.5])
    assert control["improvement_low"] == control["improvement_high"] == 1.0
    # Only FOCUS's pairs carry a probability of improvement.
    p2e = _row(comparisons, agent="p2e", other=CONTROL, metric="pos_disp")
    assert p2e["difference"] == pytest.approx(2 * (22 / 30 - 0.1))
    assert np.isnan(p2e["improvement"])
    pairs = {tuple(p) for p in comparisons[["agent", "other"]].to_numpy()}
    assert len(pairs) == 6 and ("focus", "apt") in pairs and ("apt", "focus") not in pairs


def test_performance_profile_by_hand():
    profiles = intervals.profiles(_runs(CONTACT), ["rs_lift"], list(CONTACT), STATS)
    contact = profiles[profiles["metric"] == "contact"]
    control = contact[contact["agent"] == CONTROL]
    assert control["tau"].iloc[0] == 0.0 and control["tau"].iloc[-1] == pytest.approx(0.9)
    assert len(control) == intervals.PROFILE_POINTS
    # 0.0 and 0.2: one of the two runs above 0; the interval from both resamples at 0 to both
    # at 0.2.
    first = control.iloc[0]
    assert [first["fraction"], first["low"], first["high"]] == pytest.approx([0.5, 0.0, 1.0])
    p2e = contact[contact["agent"] == "p2e"]
    at = p2e[np.isclose(p2e["tau"], 0.648)].iloc[0]  # above 0.6 only: 0.7 and 0.9
    assert at["fraction"] == pytest.approx(2 / 3) and at["seeds"] == 3 and at["envs"] == 1
    # Every score 0 (ang_disp): thresholds 0 to 1 and no run above any of them.
    flat = profiles[profiles["metric"] == "ang_disp"]
    assert flat["tau"].max() == 1.0 and (flat["fraction"] == 0).all()


def test_the_seed_fixes_every_interval_and_leaves_numpys_generator_alone():
    spread = {"focus": (0.1, 0.4, 0.45, 0.5, 0.9, 1.3), "dreamer": (0.0, 0.2, 0.3, 0.6, 0.7, 1.1)}
    runs = _runs(spread)
    np.random.seed(123)
    before = np.random.get_state()[1].copy()
    first = intervals.comparisons(runs, ["rs_lift"], list(spread), STATS)
    assert (np.random.get_state()[1] == before).all()
    again = intervals.comparisons(runs, ["rs_lift"], list(spread), STATS)
    pd.testing.assert_frame_equal(first, again)
    other = intervals.Statistics(resamples=2000, seed=1, confidence=0.95)
    moved = intervals.comparisons(runs, ["rs_lift"], list(spread), other)
    ends = ["difference_low", "difference_high", "improvement_low", "improvement_high"]
    assert not np.allclose(first[ends].to_numpy(), moved[ends].to_numpy())
    pd.testing.assert_series_equal(first["difference"], moved["difference"])


def test_one_run_has_no_interval():
    runs = _runs({"focus": (0.3,), CONTROL: (0.0, 0.2)})
    estimates = intervals.estimates(runs, ["rs_lift"], ["focus", CONTROL], STATS)
    focus = _row(estimates, agent="focus", metric="contact")
    assert focus["mean"] == pytest.approx(0.3) and np.isnan(focus["mean_low"])
    comparison = intervals.comparisons(runs, ["rs_lift"], ["focus", CONTROL], STATS)
    row = _row(comparison, agent="focus", metric="contact")
    assert row["difference"] == pytest.approx(0.2) and np.isnan(row["difference_high"])
    assert row["improvement"] == 1.0 and np.isnan(row["improvement_low"])


@pytest.mark.parametrize(
    ("values", "message"),
    [
        ({"resamples": 10, "seed": 0, "confidence": 0.95}, "'statistics.resamples' must be >= 100"),
        ({"resamples": 2000, "seed": -1, "confidence": 0.95}, "'statistics.seed' must be >= 0"),
        ({"resamples": 2000, "seed": 0, "confidence": 1.0}, "'statistics.confidence' must be"),
        ({"resamples": 2000.5, "seed": 0, "confidence": 0.95}, "must be int"),
        ({"resamples": 2000, "seed": 0}, "missing config key(s) ['statistics.confidence']"),
    ],
)
def test_statistics_config_is_checked(values, message):
    with pytest.raises(ConfigError) as error:
        build(intervals.Statistics, values, "statistics")
    assert message in str(error.value)


def test_a_difference_left_by_floating_point_sums_is_none():
    """0.1 + 0.2 is not 0.3 in floating point; runs that equal are equal, not 'below'."""
    runs = _runs({"focus": (0.3, 0.3), "p2e": (0.1 + 0.2, 0.1 + 0.2)})
    row = _row(intervals.comparisons(runs, ["rs_lift"], ["focus", "p2e"], STATS), metric="contact")
    assert row["difference"] == row["difference_low"] == row["difference_high"] == 0.0
    assert row["improvement"] == row["improvement_low"] == row["improvement_high"] == 0.5
