"""The vectorised histogram kernels against straightforward per-cell loops (the oracle).

The loops restate eq. 4.4, 4.5 and 4.9–4.11 from first principles, cell by cell and
sector by sector, with no precomputed tables.
"""

import math

import numpy as np
import pytest

from sonarnav.geometry import angle_diff
from sonarnav.planning.histogram import (
    ActiveWindow,
    cell_magnitudes,
    polar_density,
    primary_histogram,
)

SIZE, K, RES, R_OBS, THRESHOLD = 33, 72, 0.15, 0.42, 10


def reference_histograms(window):
    """(h_k of 4.5, H^p_k of 4.10) by explicit loops over cells and sectors."""
    half = SIZE // 2
    d_max = (SIZE - 1) / 2
    a, b = 1.0 + d_max**2, 1.0                       # a − b·d_max² = 1, b = 1 per cell²
    alpha = 2 * math.pi / K
    density, primary = np.zeros(K), np.zeros(K)
    for j in range(SIZE):
        for i in range(SIZE):
            c = int(window[j, i])
            d_cells = math.hypot(i - half, j - half)
            if c < THRESHOLD or d_cells == 0 or d_cells > d_max:
                continue
            m = c * c * (a - b * d_cells**2)                                  # eq. 4.4
            beta = math.atan2(j - half, i - half)                             # eq. 4.12
            own = round((beta % (2 * math.pi)) / alpha) % K
            density[own] += m                                                 # eq. 4.5
            d_m = d_cells * RES
            gamma = math.pi / 2 if d_m <= R_OBS else math.asin(R_OBS / d_m)  # eq. 4.9
            for k in range(K):
                if k == own or abs(angle_diff(k * alpha, beta)) <= gamma + 1e-12:
                    primary[k] += m                                  # eq. 4.10–4.11
    return density, primary


@pytest.mark.parametrize("seed", range(5))
def test_vectorised_histograms_equal_the_loops(seed):
    rng = np.random.default_rng(seed)
    window = rng.integers(0, 21, size=(SIZE, SIZE)).astype(np.int16)
    window[rng.random((SIZE, SIZE)) < 0.85] = 9       # mostly unknown, some obstacles
    table = ActiveWindow.build(SIZE, K, RES, R_OBS)
    m = cell_magnitudes(window, THRESHOLD, table)
    density, primary = reference_histograms(window)
    assert np.count_nonzero(primary) > 0
    np.testing.assert_allclose(polar_density(m, table), density, rtol=1e-12)
    np.testing.assert_allclose(primary_histogram(m, table), primary, rtol=1e-12)


def test_thresholds_are_derived_from_the_stopping_distance():
    from sonarnav.config import Config, ConfigError
    from sonarnav.planning.histogram import thresholds

    # d_b = 1.524²/(2·2.5) + 1.524·0.2 + 0.42 = 1.18931 m = 7.9288 cells of 0.15 m
    d_b = 1.524**2 / 5 + 1.524 * 0.2 + 0.42
    high = 10**2 * (257 - (d_b / 0.15) ** 2)
    tau = thresholds(Config(), 0.2)
    assert tau.high == pytest.approx(high) and tau.high == pytest.approx(19413.46, abs=0.01)
    assert tau.low == pytest.approx(high / 2)
    assert tau.vfh == pytest.approx(high * 5 / 11)
    # a smaller window lowers a (a = 1 + d_max²), and the thresholds follow
    small = thresholds(Config().with_overrides(["planner.window_cells=21"]), 0.2)
    assert small.high == pytest.approx(100 * (101 - (d_b / 0.15) ** 2))
    # explicit values win; an explicit τ_low above the derived τ_high is refused
    assert thresholds(Config().with_overrides(["planner.tau_high=5000"]), 0.2).low == 2500
    with pytest.raises(ConfigError, match="tau_low"):
        thresholds(Config().with_overrides(["planner.tau_low=30000"]), 0.2)
