"""Wheel-rate estimator vs the plain 2 ms count difference: yF_dot error on simulated encoder
signals through the firmware core's shared library (same encoder resolution for both).

    python3 -m pytest benchmarks/bench_estimator.py -m slow -s

Prints, per signal, CPR and capture scheme (every count change, as the NUCLEO board captures, or
channel A rising only): RMS yF_dot error of the estimator and of the plain difference, their
ratio (target <= 0.25) and the lag each has against the true yF_dot (the added lag is the
estimator's minus the plain difference's; target <= 6 ms), and the estimator's peak yF_dot and
sigma_dot_odom errors within 50 ms of a wheel reversal (the spikes once seen in `rfv demo`).
"""

import math

import pytest

from rate_compare import compare, rocking_terms

HALF_PI = math.pi / 2
SIGNALS = {
    # name: (yF_dot terms, sigma_dot terms) as (amplitude, Hz, phase)
    "cruise 0.6 m/s + 0.7/2.3 Hz": (((0.6, 0.0, HALF_PI), (0.4, 0.7, 0.0), (0.2, 2.3, 1.0)), ((1.5, 0.4, 0.0),)),
    "fast 1.5 m/s, spinning": (((1.5, 0.0, HALF_PI), (0.3, 1.1, 0.0)), ((3.0, 0.3, 0.0),)),
    "slow, reversing": (((0.05, 0.0, HALF_PI), (0.1, 0.5, 0.0)), ((0.3, 0.2, 0.0),)),
    "oscillation 4 Hz": (((0.2, 0.0, HALF_PI), (0.3, 4.0, 0.0)), ((0.5, 1.0, 0.0),)),
    # yaw-kick-like rocking (pitch oscillation): wheel angle amplitude in x4 counts at CPR 1024
    "rocking 300 counts, 0.6 Hz (as in yaw-kick)": (rocking_terms(300, 0.6), ((0.05, 0.7, 0.3),)),
    "rocking 60 counts, 0.8 Hz": (rocking_terms(60, 0.8), ((0.05, 0.7, 0.3),)),
    "rocking 20 counts, 1 Hz": (rocking_terms(20, 1.0), ((0.05, 0.7, 0.3),)),
}


@pytest.mark.slow
@pytest.mark.parametrize("edges", ["all", "a_rising"])
@pytest.mark.parametrize("cpr", [256, 1024])
@pytest.mark.parametrize("name", list(SIGNALS))
def test_bench_estimator(name, cpr, edges):
    yF, sigma = SIGNALS[name]
    c = compare(duration=10.0, cpr=cpr, yF_terms=yF, sigma_terms=sigma, edges=edges)
    scheme = "every edge (NUCLEO)" if edges == "all" else "A rising only"
    print(f"\n[{name}, CPR {cpr}, capture {scheme}, {c.ticks} ticks] RMS yF_dot error: estimator {c.rms_estimator * 1e3:.2f} mm/s, "
          f"plain difference {c.rms_plain * 1e3:.2f} mm/s, ratio {c.ratio:.3f} (target <= 0.25); "
          f"lag estimator {c.lag_estimator * 1e3:+.1f} ms, plain {c.lag_plain * 1e3:+.1f} ms, "
          f"added {c.added_lag * 1e3:+.1f} ms (target <= 6 ms); at {c.reversals} reversals: peak yF_dot error "
          f"{c.peak_reversal * 1e3:.2f} mm/s, sigma_dot_odom {c.peak_sigma_odom_reversal:.4f} rad/s")
