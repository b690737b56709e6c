"""Cutting captures into the segments identification uses: runs of telemetry in which the wheels
are on the ground (the firmware's ``wheel_contact`` flag: Eq. 62 odometric yaw rate agrees with
the gyro's, Eq. 58) and the INS is fresh (``ins_fresh``: the sample is at most one telemetry
period old), within one boot of the board.

A segment ends where contact is lost, the board rebooted, telemetry is missing for more than
MAX_GAP_S, or the INS has been stale for more than MAX_STALE_S; isolated stale INS samples inside
a segment stay in it (their INS signals are left out of the fit, the wheel angles are used).
Stretches at rest (for REST_S or longer: gyro rates below REST_RATE and each wheel turning less
than REST_ANGLE) carry no information on the dynamics; a segment ends REST_KEEP_S into such a
stretch. Segments shorter than MIN_SEGMENT_S are dropped.

Measured signals (raw, unfiltered: the fit weights each by its noise level):
alpha, sigma [rad] from the INS as the board sends them; alpha_dot = wx and
sigma_dot = wy sin(alpha) + wz cos(alpha) [rad/s] (Eq. 6 / Sec. 5.2); theta1, theta2 [rad] from
the encoders.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from rfv.errors import RfvError

MIN_SEGMENT_S = 2.0  # [s]
MAX_GAP_S = 0.02  # [s] of missing telemetry that still joins two samples
MAX_STALE_S = 0.02  # [s] of stale INS inside a segment
IC_FIT_S = 0.04  # [s] the initial rates are fitted over (as rfv validate)
REST_S = 2.0  # [s]
REST_KEEP_S = 1.0  # [s] of a rest stretch kept at the end of a segment
REST_RATE = 0.02  # [rad/s]: |wx|, |sigma_dot| below this (gyro noise ~1e-3 rad/s per sample)
REST_ANGLE = 0.01  # [rad]: wheel-angle range within REST_S (about 7 counts of a 1024-CPR encoder)
SIGNALS = ("alpha", "sigma", "alpha_dot", "sigma_dot", "theta1", "theta2")
UNITS = {"alpha": "rad", "sigma": "rad", "alpha_dot": "rad/s", "sigma_dot": "rad/s",
         "theta1": "rad", "theta2": "rad"}
INS_SIGNALS = ("alpha", "sigma", "alpha_dot", "sigma_dot")


@dataclass
class Segment:
    source: str  # capture path
    number: int  # 1-based within the capture
    t0: float  # board time of the first sample [s]
    dt: float  # telemetry period [s]
    k: np.ndarray  # sample index on the dt grid from t0 (int)
    fresh: np.ndarray  # bool: INS fresh at the sample
    meas: dict  # signal -> array (SIGNALS)
    ic: np.ndarray  # initial (alpha, yF_dot, sigma_dot, alpha_dot) from the data [rad, m/s, rad/s, rad/s]

    @property
    def duration(self) -> float:
        return float(self.k[-1] * self.dt)

    @property
    def label(self) -> str:
        return f"{Path(self.source).name}#{self.number}"


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """(start, end) index pairs (end exclusive) of the True runs of mask."""
    m = np.concatenate([[False], mask, [False]]).astype(np.int8)
    d = np.diff(m)
    return list(zip(np.flatnonzero(d == 1), np.flatnonzero(d == -1)))


def _long_rest(t: np.ndarray, tel: np.ndarray, dt: float) -> np.ndarray:
    """Samples inside a stretch at rest of REST_S or longer, after its first REST_KEEP_S."""
    n = int(round(REST_S / dt))
    if len(t) < n:
        return np.zeros(len(t), bool)
    alpha = np.asarray(tel["alpha"], float)
    wx, wy, wz = (np.asarray(tel[c], float) for c in ("wx", "wy", "wz"))
    moving = (np.abs(wx) > REST_RATE) | (np.abs(wy * np.sin(alpha) + wz * np.cos(alpha)) > REST_RATE)
    from numpy.lib.stride_tricks import sliding_window_view as win
    quiet = ~win(moving, n).any(axis=1)  # window starting at i is at rest
    for c in ("theta1", "theta2"):
        th = win(np.asarray(tel[c], float), n)
        quiet &= (th.max(axis=1) - th.min(axis=1)) < REST_ANGLE
    rest = np.zeros(len(t), bool)
    keep = int(round(REST_KEEP_S / dt))
    for a, b in _runs(quiet):
        # windows a..b-1 at rest cover samples a .. b - 1 + n - 1
        rest[min(a + keep, len(t)):b + n - 1] = True
    return rest


def _initial_rates(t, alpha, wx, sd, yfd, fresh) -> np.ndarray:
    m = (t <= t[0] + IC_FIT_S) & fresh
    if m.sum() < 5:
        m = fresh & (np.cumsum(fresh) <= 5)
    tt = t[m] - t[0]
    fit = lambda y: float(np.polyval(np.polyfit(tt, y[m], 2), 0.0))  # noqa: E731
    return np.array([fit(alpha), fit(yfd), fit(sd), fit(wx)])


def segments_of(tel: np.ndarray, source: str, min_segment_s: float = MIN_SEGMENT_S) -> list[Segment]:
    """The segments of one capture's telemetry table (rfv.protocol.table columns). Raises RfvError
    with one line saying what is missing when there is none."""
    t = np.asarray(tel["t_board"], float)
    contact = np.asarray(tel["wheel_contact"], bool)
    fresh = np.asarray(tel["ins_fresh"], bool)
    boot = np.asarray(tel["boot"], np.int64)
    if not fresh.any():
        raise RfvError(f"{source}: no fresh INS sample (ins_fresh never set): nothing to identify")
    if not contact.any():
        raise RfvError(f"{source}: the wheels are never on the ground (wheel_contact never set): nothing to identify")
    dt = float(np.median(np.diff(t)))
    # a break: contact lost, reboot, or a telemetry gap
    ok = contact.copy()
    brk = np.zeros(len(t), bool)
    brk[1:] = (np.diff(t) > MAX_GAP_S) | (np.diff(boot) != 0)
    # stale INS for longer than MAX_STALE_S: drop those samples (a run of stale samples)
    for a, b in _runs(~fresh):
        if t[min(b, len(t) - 1)] - t[max(a - 1, 0)] > MAX_STALE_S + dt:
            ok[a:b] = False
    ok &= ~_long_rest(t, tel, dt)
    segs = []
    usable = 0.0
    for a, b in _runs(ok):
        cuts = [a] + [int(i) for i in np.flatnonzero(brk[a + 1:b]) + a + 1] + [b]
        for s, e in zip(cuts[:-1], cuts[1:]):
            # start and end on a fresh INS sample
            fr = np.flatnonzero(fresh[s:e])
            if len(fr) == 0:
                continue
            s, e = s + int(fr[0]), s + int(fr[-1]) + 1
            if e - s < 2:
                continue
            span = t[e - 1] - t[s]
            usable += span
            if span < min_segment_s:
                continue
            tt = t[s:e] - t[s]
            k = np.rint(tt / dt).astype(np.int64)
            if np.abs(tt - k * dt).max() > 0.25 * dt:
                raise RfvError(f"{source}: board times are not on a {dt * 1e3:g} ms grid; cannot identify from it")
            seg_tel = tel[s:e]
            alpha = np.asarray(seg_tel["alpha"], float)
            wx, wy, wz = (np.asarray(seg_tel[c], float) for c in ("wx", "wy", "wz"))
            sd = wy * np.sin(alpha) + wz * np.cos(alpha)
            meas = {"alpha": alpha, "sigma": np.asarray(seg_tel["sigma"], float), "alpha_dot": wx,
                    "sigma_dot": sd, "theta1": np.asarray(seg_tel["theta1"], float),
                    "theta2": np.asarray(seg_tel["theta2"], float)}
            fr_mask = fresh[s:e].copy()
            ic = _initial_rates(tt, alpha, wx, sd, np.asarray(seg_tel["yF_dot"], float), fr_mask)
            segs.append(Segment(source, len(segs) + 1, float(t[s]), dt, k, fr_mask, meas, ic))
    if not segs:
        raise RfvError(f"{source}: too short: {usable:.2f} s with the wheels on the ground and a fresh INS, "
                       f"no stretch of at least {min_segment_s:g} s")
    return segs


def load_segments(path: str | Path, min_segment_s: float = MIN_SEGMENT_S) -> list[Segment]:
    """Segments of a capture file (MCAP or raw bytes, as rfv validate reads)."""
    from rfv.capture.telemetry import load_telemetry

    tel, _ = load_telemetry(path)
    return segments_of(tel, str(path), min_segment_s)
