"""The saturating fit of a learning curve (issue 37), on curves with known answers."""

import numpy as np
import pytest

from focus.analysis.saturation import crossing_of, fit_curve, saturating


def test_saturating_fit_recovers_a_known_curve_and_its_crossing():
    """On y = 0.8 - 0.75 exp(-u / 4000) sampled every 500 updates to 20,000 (no noise) the
    fit gives back the plateau 0.8 and crosses 0.6 at 4000 ln(0.75 / 0.2) = 5287 updates; a
    curve levelling at 0.4 never crosses."""
    u = np.arange(500, 20001, 500)
    fit = fit_curve(u, saturating(u, 0.8, 0.05, 4000.0), threshold=0.6)
    assert fit.plateau == pytest.approx(0.8, abs=1e-6)
    assert fit.scale == pytest.approx(4000.0, rel=1e-5)
    assert fit.crossing == pytest.approx(4000 * np.log(0.75 / 0.2), rel=1e-5)
    assert "above 0.6" in fit.note
    low = fit_curve(u, saturating(u, 0.4, 0.05, 3000.0), threshold=0.6)
    assert low.crossing == np.inf and "below 0.6" in low.note
    assert crossing_of(0.5, 0.1, 100.0, 0.6) == np.inf
    assert crossing_of(0.9, 0.7, 100.0, 0.6) == 0.0
