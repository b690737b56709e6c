"""Reference trajectories of the flat outputs (paper Sec. 3): yF_dot(t), sigma(t), alpha(t) and
their derivatives, sampled at the board's period, and the Reference frames that carry them.

The pitch reference is what makes the thrust drive the vehicle: the rotors push along z_B, so
the forward force is FyF = -FzB sin(alpha) (Eq. 48). For a speed and yaw profile,
:func:`plan_pitch` chooses alpha(t) so that a planned thrust ``FzB_plan`` gives the FyF that
Eq. 57 (rfv.model.flatness) asks for: alpha = -asin(FyF / FzB_plan), iterated because FyF
depends on alpha's own derivatives, and smoothed so its derivatives stay bounded.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from rfv.errors import RfvError
from rfv.model.flatness import flat_inputs
from rfv.model.params import Params
from rfv.protocol.codec import encode_frame

COLUMNS = ("t", "yF_dot", "yF_ddot", "sigma", "sigma_dot", "sigma_ddot", "alpha", "alpha_dot", "alpha_ddot")


@dataclass
class Trajectory:
    """Samples of the reference (SI, radians), columns of COLUMNS, every ``dt`` seconds."""

    t: np.ndarray
    yF_dot: np.ndarray
    yF_ddot: np.ndarray
    sigma: np.ndarray
    sigma_dot: np.ndarray
    sigma_ddot: np.ndarray
    alpha: np.ndarray
    alpha_dot: np.ndarray
    alpha_ddot: np.ndarray

    @property
    def duration(self) -> float:
        return float(self.t[-1])

    def at(self, t: float) -> dict[str, float]:
        """The sample at or before time t (clamped to the ends)."""
        k = int(np.clip(np.searchsorted(self.t, t, side="right") - 1, 0, len(self.t) - 1))
        return {c: float(getattr(self, c)[k]) for c in COLUMNS}

    def write_csv(self, path: str | Path) -> None:
        with open(path, "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(COLUMNS)
            for row in zip(*[getattr(self, c) for c in COLUMNS]):
                w.writerow([f"{v:.9g}" for v in row])


def smoothstep(x: np.ndarray) -> np.ndarray:
    """Quintic 0 -> 1 on [0, 1] with zero first and second derivatives at both ends."""
    x = np.clip(x, 0.0, 1.0)
    return x * x * x * (10.0 - 15.0 * x + 6.0 * x * x)


def _derivative(y: np.ndarray, dt: float) -> np.ndarray:
    return np.gradient(y, dt)


def _smooth(y: np.ndarray, n: int) -> np.ndarray:
    """Moving average over n samples (odd), ends held."""
    if n <= 1:
        return y
    pad = n // 2
    yp = np.concatenate([np.full(pad, y[0]), y, np.full(pad, y[-1])])
    return np.convolve(yp, np.ones(n) / n, mode="valid")


def plan_pitch(t, v, sigma, p: Params, FzB_plan: float, alpha_max: float = 0.35, iterations: int = 3,
               smooth_s: float = 0.1) -> Trajectory:
    """The full reference for a speed v(t) [m/s] and yaw sigma(t) [rad] sampled at times t [s]
    (uniform step): derivatives by central differences, alpha(t) from the planned thrust
    FzB_plan [N] (see the module docstring), |alpha| <= alpha_max."""
    t = np.asarray(t, float)
    dt = float(t[1] - t[0])
    v, sigma = np.asarray(v, float), np.asarray(sigma, float)
    vd = _derivative(v, dt)
    sd = _derivative(sigma, dt)
    sdd = _derivative(sd, dt)
    alpha = np.zeros_like(t)
    n = max(1, int(round(smooth_s / dt)) | 1)
    ad = add = np.zeros_like(t)
    for _ in range(iterations):
        fy = np.array([flat_inputs(sigma[k], sd[k], sdd[k], alpha[k], ad[k], add[k], v[k], vd[k], p, FzB_plan)[2]
                       for k in range(len(t))])
        alpha = _smooth(-np.arcsin(np.clip(fy / FzB_plan, -math.sin(alpha_max), math.sin(alpha_max))), n)
        ad = _derivative(alpha, dt)
        add = _derivative(ad, dt)
    return Trajectory(t, v, vd, sigma, sd, sdd, alpha, ad, add)


def demo_trajectory(p: Params, dt: float = 0.002, speed: float = 1.0, turn: float = math.pi / 2,
                    FzB_plan: float = 5.0) -> Trajectory:
    """The acceptance trajectory: stand 0.5 s, accelerate to ``speed`` in 2.5 s, hold 0.5 s, turn
    by ``turn`` in 2 s while rolling, hold 0.5 s, stop in 2.5 s, stand 0.5 s (9 s)."""
    t = np.arange(0.0, 9.0 + dt / 2, dt)
    v = speed * (smoothstep((t - 0.5) / 2.5) - smoothstep((t - 6.0) / 2.5))
    sigma = turn * smoothstep((t - 3.5) / 2.0)
    return plan_pitch(t, v, sigma, p, FzB_plan)


def constant_trajectory(p: Params, speed: float, yaw_rate: float, duration: float, dt: float = 0.002,
                        ramp: float = 1.5, FzB_plan: float = 4.5) -> Trajectory:
    """Speed [m/s] and yaw rate [rad/s] reached in ``ramp`` s, held, and brought back to rest in
    ``ramp`` s at the end of ``duration`` s."""
    if duration < 2 * ramp + dt:
        raise RfvError(f"duration must be at least {2 * ramp:g} s (ramp up and down)")
    t = np.arange(0.0, duration + dt / 2, dt)
    shape = smoothstep(t / ramp) - smoothstep((t - (duration - ramp)) / ramp)
    v = speed * shape
    sigma = np.cumsum(yaw_rate * shape) * dt
    return plan_pitch(t, v, sigma, p, FzB_plan)


def load_trajectory_csv(path: str | Path, p: Params, dt: float = 0.002, FzB_plan: float = 4.5) -> Trajectory:
    """A CSV with columns t [s], yF_dot [m/s] and optionally sigma [rad] (and alpha [rad]: then
    it is taken as given instead of planned). Resampled at dt; one line per error."""
    path = Path(path)
    try:
        with open(path, newline="") as f:
            rows = list(csv.DictReader(f))
    except UnicodeDecodeError:
        raise RfvError(f"{path}: not a text CSV file") from None
    if not rows or "t" not in rows[0] or "yF_dot" not in rows[0]:
        raise RfvError(f"{path}: needs a header with columns t and yF_dot (optional: sigma, alpha)")
    try:
        cols = {k: np.array([float(r[k]) for r in rows]) for k in rows[0] if k in ("t", "yF_dot", "sigma", "alpha")}
    except (TypeError, ValueError):
        raise RfvError(f"{path}: every value of t, yF_dot, sigma, alpha must be a number") from None
    tt = cols["t"]
    if len(tt) < 2 or np.any(np.diff(tt) <= 0) or not np.all(np.isfinite(np.concatenate(list(cols.values())))):
        raise RfvError(f"{path}: t must increase strictly and every value be finite (at least 2 rows)")
    t = np.arange(tt[0], tt[-1] + dt / 2, dt)
    v = np.interp(t, tt, cols["yF_dot"])
    sigma = np.interp(t, tt, cols["sigma"]) if "sigma" in cols else np.zeros_like(t)
    if "alpha" in cols:
        a = np.interp(t, tt, cols["alpha"])
        ad = _derivative(a, dt)
        vd, sd = _derivative(v, dt), _derivative(sigma, dt)
        return Trajectory(t - t[0], v, vd, sigma, sd, _derivative(sd, dt), a, ad, _derivative(ad, dt))
    tr = plan_pitch(t - t[0], v, sigma, p, FzB_plan)
    return tr


def reference_frame(seq: int, sample: dict[str, float], thrust_limit: float, sigma_absolute: bool = True) -> bytes:
    """One Reference frame (protocol/messages.toml) for a sample of :meth:`Trajectory.at`."""
    return encode_frame("Reference", seq & 0xFF, flags=1 if sigma_absolute else 0, thrust_limit=thrust_limit,
                        yF_dot=sample["yF_dot"], yF_ddot=sample["yF_ddot"], sigma=sample["sigma"],
                        sigma_dot=sample["sigma_dot"], sigma_ddot=sample["sigma_ddot"], alpha=sample["alpha"],
                        alpha_dot=sample["alpha_dot"], alpha_ddot=sample["alpha_ddot"])
