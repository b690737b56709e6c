"""Sliding mode against the PD baseline on the simulated board: the acceptance trajectory
(rfv.control.reference.demo_trajectory) with the plant's fitted coefficients at corners of their
bounds (host/rfv/control/bounds.toml; 8 corners drawn with a fixed seed, plus the nominal plant),
RMS error per output for both laws on the same perturbed runs and their ratio (PD / sliding
mode, per output and for the sum of RMS normalised by the test limits of
tests/control/test_tracking.py). Not timed: the numbers are deterministic for the seed; the load
average is printed for the wall time only.

    python3 -m pytest benchmarks/bench_control.py -m slow -s
"""

import os
import time

import numpy as np
import pytest

from rfv.control.bounds import load_bounds, perturbed, sample_corners
from rfv.control.reference import demo_trajectory
from rfv.model.params import load_params

from closedloop import track

LIMITS = (0.015, 0.006, 0.025)  # tests/control/test_tracking.py PERTURBED_LIMITS
SEED = 16
N = 8


def _score(rms):
    return sum(v / lim for v, lim in zip(rms, LIMITS))


@pytest.mark.slow
def test_sliding_mode_vs_pd_on_perturbed_plants():
    p = load_params("set1")
    tr = demo_trajectory(p)
    t0 = time.perf_counter()
    rows = []
    cases = [("nominal", {})] + [(f"corner {k}", c) for k, c in enumerate(sample_corners(load_bounds(), N, SEED))]
    for name, corner in cases:
        q = perturbed(p, corner) if corner else p
        a, b = track(q, tr, mode=0).rms(), track(q, tr, mode=1).rms()
        rows.append((name, corner, a, b))
    print(f"\nload average {os.getloadavg()[0]:.1f}, {time.perf_counter() - t0:.0f} s for {2 * len(cases)} runs")
    print(f"{'plant':10} {'SMC yF_dot':>10} {'sigma':>8} {'alpha':>8} | {'PD yF_dot':>10} {'sigma':>8} {'alpha':>8} | ratio")
    ratios = []
    for name, corner, a, b in rows:
        r = _score(b) / _score(a)
        ratios.append(r)
        print(f"{name:10} {a[0]:10.4f} {a[1]:8.4f} {a[2]:8.4f} | {b[0]:10.4f} {b[1]:8.4f} {b[2]:8.4f} | {r:5.1f}")
    for name, corner, _, _ in rows[1:]:
        print(f"  {name}: " + ", ".join(f"{k}={v:g}" for k, v in sorted(corner.items())))
    smc = np.array([a for _, _, a, _ in rows[1:]])
    pd = np.array([b for _, _, _, b in rows[1:]])
    print("worst over the corners: SMC " + ", ".join(f"{v:.4f}" for v in smc.max(axis=0))
          + "; PD " + ", ".join(f"{v:.4f}" for v in pd.max(axis=0))
          + f"; ratio min {min(ratios[1:]):.1f}, median {float(np.median(ratios[1:])):.1f}")
    assert np.all(smc <= np.array(LIMITS))
    assert min(ratios[1:]) >= 3.0
