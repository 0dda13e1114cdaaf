"""The benchmarks' intervals against published values and their definitions."""

from __future__ import annotations

import math

import numpy as np
import pytest

from benchmarks.intervals import intervals_separate, mean_interval, proportion_interval


@pytest.mark.parametrize(
    ("count", "n", "low", "high"),
    # Wilson 95 % intervals as tabulated by Brown, Cai and DasGupta (2001) and by
    # Newcombe (Stat. Med. 17, 1998, table I: 0/10 -> 0-0.2775, 1/29 -> 0.0061-0.1718)
    [(0, 10, 0.0, 0.2775), (1, 29, 0.0061, 0.1718), (20, 20, 0.8389, 1.0), (10, 20, 0.2993, 0.7007)],
)
def test_wilson_interval(count: int, n: int, low: float, high: float) -> None:
    interval = proportion_interval(count, n)
    assert interval["rate"] == pytest.approx(count / n)
    assert interval["low"] == pytest.approx(low, abs=1e-4)
    assert interval["high"] == pytest.approx(high, abs=1e-4)


def test_the_mean_interval_is_students_t() -> None:
    values = [1.0, 2.0, 3.0, 4.0, 5.0]
    interval = mean_interval(values)
    half = 2.776445 * np.std(values, ddof=1) / math.sqrt(5)  # t(0.975, 4)
    assert interval["mean"] == 3.0 and interval["n"] == 5
    assert interval["low"] == pytest.approx(3.0 - half, rel=1e-6) and interval["high"] == pytest.approx(3.0 + half, rel=1e-6)
    assert math.isnan(mean_interval([2.0])["low"]) and mean_interval([2.0, float("nan")])["mean"] == 2.0


def test_separation_and_bad_counts() -> None:
    assert intervals_separate(proportion_interval(20, 20), proportion_interval(5, 20))
    assert not intervals_separate(proportion_interval(3, 3), proportion_interval(0, 3))  # 3 seeds decide nothing
    assert not intervals_separate(mean_interval([1.0]), mean_interval([5.0, 6.0]))
    with pytest.raises(ValueError, match="count"):
        proportion_interval(4, 3)
