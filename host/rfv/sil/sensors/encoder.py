"""Simulated US Digital E3 quadrature encoders on 32-bit timers (TIM2/TIM5), with edge capture.

Counting (docs/conventions.md, Sensors): the firmware computes theta_p = dir_p * count_p * 2 pi /
(4 CPR). The simulated counter therefore holds ``count_p = floor(dir_p * theta_p * 4 CPR / 2 pi)
+ offset_p`` (x4 decoding: one count per quadrature edge, floor = the counter changes exactly when
the shaft crosses an edge position), reduced modulo 2^32 as the hardware register is. ``theta_p``
is the truth angle of wheel p relative to B about +x_B [rad]; ``offset_p`` (default 0, i.e. the
counter reads 0 at theta = 0) lets a test start the counter anywhere, e.g. just below the 2^32
wrap.

Edge capture (rfv_edge_capture of firmware/core/include/rfv/core_c_api.h): the pair (count,
time_ns) of the most recent count change before the tick. "A simulator may report any edge":
this one reports every count change, at the instant the truth angle crossed the edge position,
found on the cubic Hermite interpolant of the truth between the physics nodes (angle and rate
at each node; error O(dt^4), i.e. < 1e-9 rad for dt = 2 ms and the model's accelerations) by
Newton iterations from the linear estimate (linear interpolation alone when no rates are
given). While no edge occurs the previous pair is reported again. time_ns is modulo 2^32 (the
same clock as now_us * 1000).

``capture="a_rising"`` models a cheaper capture of channel A's rising edge only (one edge per
encoder cycle; used by the estimator comparison of tests/support/rate_compare.py). Phase
model (phi = the counts before the floor): A is high for phi mod 4 in [0, 2), B for [1, 3); A
rises when phi crosses 4k upwards (the counter is then 4k) or 4k + 2 downwards (the counter is
then 4k + 1). The simulated board uses the default ``capture="all"``.

Comparator hysteresis: each channel's comparator switches at a slightly different shaft angle
moving up than moving down. The switch points of a transition at count boundary c lie at
``c + h/2`` (moving up) and ``c - h/2`` (moving down) [counts], h = ``hysteresis_deg_e`` / 90
(one count is 90 electrical degrees, °e, in x4 decoding). For the counter this is a play
(backlash) operator on the shaft position x [counts]: ``y = min(max(y_prev, x - h/2), x + h/2)``,
count = floor(y): rolling, every edge comes h/2 late in the direction of motion; after a
reversal the first edge needs h more travel; a shaft vibrating by less than h/2 about an edge
position gives no edges at all (no chatter). The edge time is where the truth angle reaches the
switch point. ``ENCODER_HYSTERESIS_DEG_E`` = 12 °e (0.13 count between the two switch points) is
an estimate: the E3 datasheet gives no figure; optical encoder modules of its kind specify
state-width and phase errors of 5-50 °e, and a comparator hysteresis of that order keeps
their outputs from chattering at standstill. 0 is the ideal comparator (count = floor(x)).

Glitches: :meth:`QuadratureEncoder.inject_glitch` adds ``counts`` to the counter at a given
time (a burst of spurious edges from noise on the A/B lines, which a real x4 decoder would
count); with ``spike=True`` the same number is removed one period later (a transient).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

U32 = 1 << 32
ENCODER_HYSTERESIS_DEG_E = 12.0  # [electrical degrees] between the up and down switch points


@dataclass
class Glitch:
    t: float  # board time [s] at which the glitch appears
    counts: int  # spurious counts added
    spike: bool = False  # remove them again one period later
    period_s: float = 0.002


class QuadratureEncoder:
    """One wheel's encoder and capture channel."""

    def __init__(self, cpr: int = 1024, direction: int = 1, offset: int = 0, capture: str = "all",
                 hysteresis_deg_e: float = 0.0):
        if cpr <= 0:
            raise ValueError("encoder CPR must be positive")
        if direction not in (1, -1):
            raise ValueError("encoder direction must be +1 or -1")
        if capture not in ("all", "a_rising"):
            raise ValueError("encoder capture must be 'all' or 'a_rising'")
        if not 0.0 <= hysteresis_deg_e < 90.0:
            raise ValueError("encoder hysteresis must be in [0, 90) electrical degrees (less than a count)")
        self.capture = capture
        self.hysteresis_deg_e = float(hysteresis_deg_e)
        self.half_band = hysteresis_deg_e / 180.0  # h/2 [counts]
        self._y = None  # play-operator state: the hysteretic position [counts] at the last tick
        self.cpr = cpr
        self.direction = direction
        self.offset = offset
        self.k = direction * 4 * cpr / (2 * math.pi)  # counts per radian (signed)
        self.glitches: list[Glitch] = []
        self._edge = None  # (counter value incl. offset and glitches, not wrapped; time [s])
        self._last_glitch = 0
        self._last_c = None
        self._last_out = None

    def inject_glitch(self, t: float, counts: int, spike: bool = False, period_s: float = 0.002) -> None:
        self.glitches.append(Glitch(t, counts, spike, period_s))

    def _glitch_offset(self, t: float) -> int:
        total = 0
        for g in self.glitches:
            if t >= g.t and not (g.spike and t >= g.t + g.period_s):
                total += g.counts
        return total

    def counts_unwrapped(self, theta) -> np.ndarray:
        """Counter values (not wrapped, without glitches) for truth angles theta [rad] reached
        without hysteresis (floor of the position)."""
        return np.floor(np.asarray(theta, dtype=float) * self.k).astype(np.int64) + self.offset

    def cell(self) -> int:
        """The counter value without offset and glitches at the last sampled tick (with
        hysteresis: floor of the hysteretic position)."""
        return self._last_c if self._last_c is not None else 0

    def _play(self, x: list) -> list:
        """Hysteretic positions [counts] at the nodes x (x[0] = the last tick's node)."""
        d = self.half_band
        y = x[0] if self._y is None else self._y
        out = []
        for v in x:
            lo, hi = v - d, v + d
            if y < lo:
                y = lo
            elif y > hi:
                y = hi
            out.append(y)
        return out

    def theta_of_count(self, count: int) -> float:
        """The angle [rad] the firmware computes from an (unwrapped, offset-free) count."""
        return count * 2 * math.pi / (4 * self.cpr) * self.direction

    def sample(self, times: np.ndarray, theta: np.ndarray, theta_dot=None) -> tuple[int, tuple[int, int]]:
        """Counter and capture at the tick, the last element of ``times``.

        ``times`` [s], ``theta`` [rad]: the truth at the physics sub-steps of the period just
        ended, first element = the previous tick (the same sample as the previous call's last).
        Returns (counter register value modulo 2^32, (captured count mod 2^32, time_ns mod 2^32)).
        """
        k, d = self.k, self.half_band
        t_now = times[-1]
        g_now = self._glitch_offset(t_now) if self.glitches else 0
        if d == 0.0:
            c_now = math.floor(theta[-1] * k)
            if c_now == self._last_c and g_now == self._last_glitch and self._edge is not None \
                    and all(c_now <= v * k < c_now + 1 for v in theta):
                # no edge in this period: the same counter value and capture as last time
                return self._last_out
            x = y = [v * k for v in theta]
        else:
            x = [v * k for v in theta]
            y = self._play(x)
            self._y = y[-1]
            c_now = math.floor(y[-1])
            if c_now == self._last_c and g_now == self._last_glitch and self._edge is not None \
                    and all(c_now <= v < c_now + 1 for v in y):
                return self._last_out
        value = c_now + self.offset + g_now  # counter register, not yet wrapped
        if self._edge is None or g_now != self._last_glitch:
            self._edge = (value, t_now)  # boot, or spurious edges: latched at the tick
        elif self.capture == "a_rising":
            edge = _last_a_rising(times, x, None if theta_dot is None else [v * k for v in theta_dot], y, d)
            if edge is not None:
                self._edge = (edge[0] + self.offset + g_now, edge[1])
        else:
            # most recent crossing into the current cell [c_now, c_now + 1): walk back
            j = len(y) - 2
            while j >= 0 and c_now <= y[j] < c_now + 1:
                j -= 1
            if j >= 0:
                # the switch point in x: boundary c_now moving up, c_now + 1 moving down
                target = c_now + d if y[j] < c_now else c_now + 1 - d
                dx = x[j + 1] - x[j]
                frac = (target - x[j]) / dx if dx != 0.0 else 1.0
                frac = min(max(frac, 0.0), 1.0)
                h = float(times[j + 1] - times[j])
                if theta_dot is not None:
                    frac = _hermite_crossing(x[j], x[j + 1], theta_dot[j] * k * h, theta_dot[j + 1] * k * h,
                                             target, frac)
                self._edge = (value, float(times[j]) + frac * h)
        self._last_glitch = g_now
        self._last_c = c_now
        edge_count, edge_t = self._edge
        self._last_out = (value % U32, (edge_count % U32, int(round(edge_t * 1e9)) % U32))
        return self._last_out


def _last_a_rising(times, x, xdot, y=None, d: float = 0.0) -> tuple[int, float] | None:
    """The most recent channel-A rising edge among the nodes (x: counts before the floor, xdot
    their rates [counts/s] or None; y: the hysteretic positions, d: half the hysteresis band
    [counts]): (counter value right after it, time [s]), or None."""
    if y is None:
        y = x
    for j in range(len(x) - 2, -1, -1):
        x0, x1 = y[j], y[j + 1]
        if x1 > x0:  # upwards: the last multiple of 4 in (x0, x1]
            level = 4 * math.floor(x1 / 4)
            if level <= x0:
                continue
            count = level
        elif x1 < x0:  # downwards: the last 4k + 2 in [x1, x0)
            level = 4 * math.ceil((x1 - 2) / 4) + 2
            if level >= x0:
                continue
            count = level - 1
        else:
            continue
        target = level + d if x1 > x0 else level - d  # the switch point in x
        x0, x1 = x[j], x[j + 1]
        h = float(times[j + 1] - times[j])
        frac = min(max((target - x0) / (x1 - x0), 0.0), 1.0) if x1 != x0 else 1.0
        if xdot is not None:
            frac = _hermite_crossing(x0, x1, xdot[j] * h, xdot[j + 1] * h, target, frac)
        return count, float(times[j]) + frac * h
    return None


def _hermite_crossing(x0: float, x1: float, m0: float, m1: float, target: float, guess: float) -> float:
    """Fraction u in [0, 1] where the cubic Hermite curve (values x0, x1, slopes m0, m1 per unit
    u) equals target; Newton from the linear guess, kept if it leaves [0, 1]."""
    u = guess
    for _ in range(2):  # Newton converges quadratically from the linear guess
        u2 = u * u
        u3 = u2 * u
        f = (2 * u3 - 3 * u2 + 1) * x0 + (u3 - 2 * u2 + u) * m0 + (3 * u2 - 2 * u3) * x1 + (u3 - u2) * m1 - target
        df = (6 * u2 - 6 * u) * (x0 - x1) + (3 * u2 - 4 * u + 1) * m0 + (3 * u2 - 2 * u) * m1
        if df == 0.0:
            return u
        u -= f / df
        if not 0.0 <= u <= 1.0:
            return guess
    return u


@njit(cache=True)
def _play_nodes(x, y, d):
    """QuadratureEncoder._play over the nodes ``x`` [counts] from the position ``y``, compiled:
    the same float comparisons and clamps, node by node (half band ``d`` [counts])."""
    out = np.empty_like(x)
    for i in range(x.shape[0]):
        v = x[i]
        lo, hi = v - d, v + d
        if y < lo:
            y = lo
        elif y > hi:
            y = hi
        out[i] = y
    return out


class EncoderPlan:
    """:meth:`QuadratureEncoder.sample` for a block of ticks at once: the part that depends only
    on the truth (the cell of each tick and the instant of the period's last edge crossing) is
    computed with numpy over the whole block, with the same floating-point operations as
    ``sample`` (so the results are the same floats); :meth:`sample` then does, per tick, the
    stateful part (offset, glitches, the capture register) exactly as ``QuadratureEncoder.sample``.

    ``times`` [s], ``theta`` [rad], ``theta_dot`` [rad/s]: the truth at the block's nodes, node 0
    being the tick before the block; tick i ends at node (i + 1) * ``nodes_per_tick``.
    """

    def __init__(self, enc: QuadratureEncoder, times, theta, theta_dot, nodes_per_tick: int):
        if enc.capture != "all":
            raise ValueError("EncoderPlan models capture='all' only")
        k, S, d = enc.k, nodes_per_tick, enc.half_band
        times = np.asarray(times, dtype=float)
        x = np.asarray(theta, dtype=float) * k  # = v * k of sample()
        n = (len(x) - 1) // S
        self.enc = enc
        self.t_now = times[S::S].tolist()
        if d == 0.0:
            y = x
            self.y_tick = None
        else:
            # the play operator is sequential: one float comparison per node (sample()'s _play,
            # compiled)
            y = _play_nodes(x, x[0] if enc._y is None else float(enc._y), d)
            self.y_tick = y[S::S].tolist()
        c = np.floor(y[S::S])
        self.c_now = c.astype(np.int64).tolist()  # math.floor(theta * k), exact
        # the walk back of sample(): the last node j < the tick's node outside the tick's cell
        ys = y[:n * S].reshape(n, S)  # nodes 0 .. S-1 of each tick
        out = np.floor(ys) != c[:, None]
        crossed = out.any(axis=1)
        self.crossed = crossed.tolist()
        self._c = c.astype(np.int64)
        self._crossed = crossed
        self._t_edge = np.zeros(n)
        self.t_edge = [0.0] * n
        idx = np.flatnonzero(crossed)
        if idx.size:
            jrel = S - 1 - np.argmax(out[idx, ::-1], axis=1)
            j = idx * S + jrel
            x0, x1, cc = x[j], x[j + 1], c[idx]
            boundary = np.where(y[j] < cc, cc + d, cc + 1 - d)  # the switch point in x
            dx = x1 - x0
            with np.errstate(divide="ignore", invalid="ignore"):
                frac = np.where(dx != 0.0, (boundary - x0) / dx, 1.0)
            frac = np.minimum(np.maximum(frac, 0.0), 1.0)
            h = times[j + 1] - times[j]
            if theta_dot is not None:
                td = np.asarray(theta_dot, dtype=float)
                frac = _hermite_crossing_array(x0, x1, td[j] * k * h, td[j + 1] * k * h, boundary, frac)
            te = times[j] + frac * h
            self._t_edge[idx] = te
            for i, v in zip(idx.tolist(), te.tolist()):
                self.t_edge[i] = v
        self.i = 0

    def sample_many(self, m: int):
        """The next ``m`` ticks of :meth:`sample` at once, as arrays (counter, captured count,
        captured time_ns; int64, mod 2^32), with the same encoder state after; None (nothing
        taken) where the per-tick code must run: glitches injected, or no capture latched yet.
        Without glitches a tick's capture is the last crossing up to it (the tick's count
        and the instant of its last edge), or the capture before the block."""
        e, i0 = self.enc, self.i
        if e.glitches or e._edge is None:
            return None
        c = self._c[i0:i0 + m]
        crossed = self._crossed[i0:i0 + m]
        value = c + e.offset
        k = np.arange(len(c))
        last = np.maximum.accumulate(np.where(crossed, k, -1))
        has = last >= 0
        li = np.maximum(last, 0)
        ev = np.where(has, value[li], e._edge[0])
        et = np.where(has, self._t_edge[i0:i0 + m][li], e._edge[1])
        ens = np.rint(et * 1e9).astype(np.int64) % U32
        self.i = i0 + len(c)
        if self.y_tick is not None:
            e._y = self.y_tick[self.i - 1]  # the play operator's state at the last tick, as sample()
        if has[-1]:
            e._edge = (int(ev[-1]), float(et[-1]))
        e._last_glitch = 0
        e._last_c = int(c[-1])
        e._last_out = (int(value[-1]) % U32, (int(ev[-1]) % U32, int(ens[-1])))
        return value % U32, ev % U32, ens

    def __len__(self) -> int:
        return len(self.t_now)

    def sample(self) -> tuple[int, tuple[int, int]]:
        """The next tick's (counter mod 2^32, (captured count mod 2^32, time_ns mod 2^32))."""
        e, i = self.enc, self.i
        self.i = i + 1
        if self.y_tick is not None:
            e._y = self.y_tick[i]
        c_now = self.c_now[i]
        t_now = self.t_now[i]
        g_now = e._glitch_offset(t_now) if e.glitches else 0
        crossed = self.crossed[i]
        if c_now == e._last_c and g_now == e._last_glitch and e._edge is not None and not crossed:
            return e._last_out
        value = c_now + e.offset + g_now
        if e._edge is None or g_now != e._last_glitch:
            e._edge = (value, t_now)
        elif crossed:
            e._edge = (value, self.t_edge[i])
        e._last_glitch = g_now
        e._last_c = c_now
        edge_count, edge_t = e._edge
        e._last_out = (value % U32, (edge_count % U32, int(round(edge_t * 1e9)) % U32))
        return e._last_out


def _hermite_crossing_array(x0, x1, m0, m1, target, guess):
    """:func:`_hermite_crossing` elementwise on arrays (the same operations, so the same floats)."""
    u = guess.copy()
    res = guess.copy()
    done = np.zeros(u.shape, dtype=bool)
    with np.errstate(divide="ignore", invalid="ignore"):
        for _ in range(2):
            u2 = u * u
            u3 = u2 * u
            f = (2 * u3 - 3 * u2 + 1) * x0 + (u3 - 2 * u2 + u) * m0 + (3 * u2 - 2 * u3) * x1 + (u3 - u2) * m1 - target
            df = (6 * u2 - 6 * u) * (x0 - x1) + (3 * u2 - 4 * u + 1) * m0 + (3 * u2 - 2 * u) * m1
            zero = (df == 0.0) & ~done
            res[zero] = u[zero]
            done |= zero
            u = u - f / df
            bad = ~((0.0 <= u) & (u <= 1.0)) & ~done
            res[bad] = guess[bad]
            done |= bad
    res[~done] = u[~done]
    return res
