"""Measured vs simulated motion (paper Sec. 5.2-5.4).

Measured signals, computed from the captured telemetry as the paper does (Sec. 5.2):
sigma, alpha, theta1, theta2 as sent (the host decoder unwraps them);
sigma_dot = wy sin(alpha) + wz cos(alpha) and alpha_dot = wx (Eq. 6 / Sec. 5.2);
theta_p_dot by numerical differentiation of theta_p (numpy.gradient over the board time);
yF_dot = -R (wx + (theta1_dot + theta2_dot) / 2) (Eq. 61). The rates are zero-phase low-pass
filtered (scipy.signal.filtfilt of a 4th-order Butterworth, ``cutoff_hz``, default 15 Hz) to
remove noise (Sec. 5.3: "the empirical sigma_dot data are zero-phase low-pass filtered"), with
Gustafsson's choice of the filter's initial conditions so that the ends, where the initial
conditions are read, carry no transient.

Initial conditions come from the capture at its first sample with a fresh INS reading (or the
first at or after ``start_s``): the angles as measured, the rates from a local quadratic fit
(:func:`initial_rates`), x = y = 0. The model
(``rfv.model.simulate.simulate``, rk45 like MATLAB's ode45, zero inputs: open loop, Sec. 5) is
integrated over the capture's span and sampled at the measured board times. The error of each
signal is the RMS of (simulated - measured) over the span.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.signal import butter, filtfilt

from rfv.capture.telemetry import MCAP_MAGIC, load_telemetry  # noqa: F401 (part of this module's API)
from rfv.errors import RfvError

SIGNALS = (("sigma", "rad"), ("alpha", "rad"), ("theta1", "rad"), ("theta2", "rad"),
           ("sigma_dot", "rad/s"), ("alpha_dot", "rad/s"), ("yF_dot", "m/s"))


@dataclass
class Comparison:
    t: np.ndarray  # [s] from the initial-condition sample
    measured: dict  # signal -> array (filtered rates)
    simulated: dict
    rms: dict  # signal -> RMS error
    s0: list  # initial state (rfv.model.dynamics.STATE_NAMES)
    params_name: str
    source: str
    cutoff_hz: float
    samples: int
    seq_gaps: int
    extra: dict = field(default_factory=dict)


def lowpass(x: np.ndarray, fs: float, cutoff_hz: float) -> np.ndarray:
    """Zero-phase 4th-order Butterworth low-pass (filtfilt)."""
    b, a = butter(4, cutoff_hz / (fs / 2.0))
    return filtfilt(b, a, x, method="gust")  # Gustafsson's initial conditions: no edge transients


def measured_signals(tel: np.ndarray, R: float, cutoff_hz: float) -> tuple[np.ndarray, dict]:
    t = np.asarray(tel["t_board"], dtype=float)
    fs = 1.0 / float(np.median(np.diff(t)))
    if cutoff_hz >= fs / 2:
        raise RfvError(f"--cutoff {cutoff_hz:g} Hz must be below half the sample rate ({fs / 2:g} Hz)")
    alpha = np.asarray(tel["alpha"], float)
    wx, wy, wz = (np.asarray(tel[c], float) for c in ("wx", "wy", "wz"))
    th1, th2 = np.asarray(tel["theta1"], float), np.asarray(tel["theta2"], float)
    th1d, th2d = np.gradient(th1, t), np.gradient(th2, t)
    m = {
        "sigma": np.asarray(tel["sigma"], float),
        "alpha": alpha,
        "theta1": th1,
        "theta2": th2,
        "sigma_dot": lowpass(wy * np.sin(alpha) + wz * np.cos(alpha), fs, cutoff_hz),  # Sec. 5.2
        "alpha_dot": lowpass(wx, fs, cutoff_hz),
        "yF_dot": lowpass(-R * (wx + 0.5 * (th1d + th2d)), fs, cutoff_hz),  # Eq. 61
    }
    return t, m


IC_FIT_S = 0.04  # [s] of data the initial rates are fitted over


def initial_rates(t: np.ndarray, seg: np.ndarray, R: float) -> dict:
    """Initial sigma_dot, alpha_dot, yF_dot: value at t[0] of a least-squares quadratic over the
    first IC_FIT_S of the unfiltered measured rates (for yF_dot: of the board's Eq. 61 values).
    A filter's output is least reliable at the very sample the
    initial condition is read at; a local quadratic is unbiased for a smooth signal (its error
    is the third-derivative term, ~1e-3 of the rate for these dynamics) and averages the noise."""
    m = t <= t[0] + IC_FIT_S
    if m.sum() < 5:
        m = np.arange(len(t)) < 5
    tt = t[m] - t[0]
    alpha = np.asarray(seg["alpha"], float)[m]
    wx, wy, wz = (np.asarray(seg[c], float)[m] for c in ("wx", "wy", "wz"))
    fit = lambda y: float(np.polyval(np.polyfit(tt, y, 2), 0.0))  # noqa: E731
    return {"sigma_dot": fit(wy * np.sin(alpha) + wz * np.cos(alpha)),
            "alpha_dot": fit(wx),
            # the board's own Eq. 61 value (edge-timed wheel rates) rather than differentiated
            # angles, whose one-count steps would dominate a 40 ms fit
            "yF_dot": fit(np.asarray(seg["yF_dot"], float)[m])}


def compare(path: str | Path, params: str = "set1", start_s: float | None = None,
            duration_s: float | None = None, cutoff_hz: float = 15.0) -> Comparison:
    from rfv.model.params import load_params
    from rfv.model.simulate import simulate

    p = load_params(params)
    tel, res = load_telemetry(path)
    if not (math.isfinite(cutoff_hz) and cutoff_hz > 0):
        raise RfvError(f"--cutoff must be a positive frequency, got {cutoff_hz}")
    t_all = np.asarray(tel["t_board"], dtype=float)
    fresh = np.asarray(tel["ins_fresh"], bool)
    ok = fresh & (t_all >= (t_all[0] if start_s is None else t_all[0] + start_s))
    if not ok.any():
        raise RfvError(f"{path}: no sample with a fresh INS reading" + ("" if start_s is None else f" after {start_s:g} s"))
    k0 = int(np.flatnonzero(ok)[0])
    t = t_all[k0:] - t_all[k0]
    if duration_s is not None:
        if not (duration_s > 0):
            raise RfvError(f"--duration must be > 0 s, got {duration_s:g}")
        t = t[t <= duration_s]
    n = len(t)
    if n < 50 or t[-1] <= 0:
        raise RfvError(f"{path}: fewer than 50 samples after the initial condition")
    seg = tel[k0:k0 + n]
    _, meas = measured_signals(seg, p.R, cutoff_hz)  # filtered from the IC on only
    ic = initial_rates(t, seg, p.R)
    s0 = [0.0, 0.0, meas["sigma"][0], meas["alpha"][0], meas["theta1"][0], meas["theta2"][0],
          ic["yF_dot"], ic["sigma_dot"], ic["alpha_dot"]]
    sim = simulate(p, s0, float(t[-1]), 0.002 if t[-1] >= 0.002 else float(t[-1]))
    simd = {k: np.interp(t, sim.t, sim[k]) for k, _ in SIGNALS}
    rms = {k: float(np.sqrt(np.mean((simd[k] - meas[k]) ** 2))) for k, _ in SIGNALS}
    return Comparison(t, meas, simd, rms, s0, str(params), str(path), cutoff_hz, n, int(res.seq_gaps))
