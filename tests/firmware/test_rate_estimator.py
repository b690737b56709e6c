"""The wheel-rate estimator beats the plain 2 ms count difference on yF_dot (target:
RMS error <= 1/4 of the plain difference, added lag <= 6 ms), at the same encoder resolution,
with the NUCLEO's capture of every count change."""

import math

import pytest

from rate_compare import compare, rocking_terms

H = math.pi / 2


@pytest.mark.parametrize("yF, sigma", [
    (((0.6, 0.0, H), (0.4, 0.7, 0.0), (0.2, 2.3, 1.0)), ((1.5, 0.4, 0.0),)),  # cruise, turning
    (((0.05, 0.0, H), (0.1, 0.5, 0.0)), ((0.3, 0.2, 0.0),)),                  # slow, reversing
    (((0.2, 0.0, H), (0.3, 4.0, 0.0)), ((0.5, 1.0, 0.0),)),                   # 4 Hz, reversing
], ids=["cruise", "slow-reversing", "4Hz-reversing"])
def test_estimator_quarter_of_plain_difference(yF, sigma):
    c = compare(duration=2.0, yF_terms=yF, sigma_terms=sigma)
    assert c.rms_plain > 0.01  # the baseline really is noisy at 4096 counts/rev
    assert c.ratio <= 0.25, c
    assert c.added_lag <= 0.006, c


def test_capturing_only_a_rising_edges_is_worse_at_low_speed():
    """Why the board captures every count change: with one edge per cycle the same slow,
    reversing signal is estimated clearly worse (documented in docs/firmware.md)."""
    y, s = ((0.2, 0.0, H), (0.3, 4.0, 0.0)), ((0.5, 1.0, 0.0),)
    every = compare(duration=2.0, yF_terms=y, sigma_terms=s, edges="all")
    a_only = compare(duration=2.0, yF_terms=y, sigma_terms=s, edges="a_rising")
    assert a_only.rms_estimator > 2 * every.rms_estimator


@pytest.mark.parametrize("amplitude, freq, reversals", [(300, 0.6, 4), (60, 0.8, 6), (20, 1.0, 6)],
                         ids=["rock-300-counts-0.6Hz", "rock-60-counts-0.8Hz", "rock-20-counts-1Hz"])
def test_slow_reversals_give_no_spike(amplitude, freq, reversals):
    """Wheels rocking back and forth as in the yaw-kick scenario (its pitch oscillation: 450-900
    counts peak to peak at ~0.6 Hz on the simulated board; smaller rocking turns within one count,
    up to ~100 ms without an edge). The peak errors within 50 ms of a reversal are bounded on
    yF_dot and sigma_dot_odom (measured figures: docs/firmware.md, Wheel-rate estimator)."""
    c = compare(duration=2.0, yF_terms=rocking_terms(amplitude, freq), sigma_terms=((0.05, 0.7, 0.3),))
    assert c.reversals >= reversals, c
    assert c.peak_reversal <= 0.003, c           # [m/s] yF_dot (Eq. 61)
    assert c.peak_sigma_odom_reversal <= 0.02, c  # [rad/s] sigma_dot_odom (Eq. 62)
    assert c.ratio <= 0.25, c
    assert c.added_lag <= 0.006, c
