"""The physics of the simulated board: the model's rolling equations and the free-body lift-off
case, integrated with fixed-step RK4 sub-steps inside each 2 ms period.

* Rolling: ``rfv.model.simulate.rk4_step`` on ``rfv.model.dynamics.rhs`` (Eqs. 27, 54-56, 63);
  for blocks of rolling with zero inputs the compiled ``rfv.model.fast.rk4_nodes`` (the same
  closed form compiled; the same floats as repeated ``rk4_step``, tested), which also gives the
  Eq. 63 wheel rates at every node.
* Lift-off: when ``dynamics.normal_force`` (Eq. 37) is zero at the start of a sub-step the state
  is handed to ``rfv.model.airborne`` (free rigid body) until the lowest wheel point reaches the
  ground while descending; ``airborne.touchdown`` (plastic impact) gives the rolling state back.
  Mode switches happen at sub-step boundaries (resolution = the sub-step, 1 ms by default).

Sub-steps: ``substeps`` RK4 steps per period (default 2, i.e. 1 ms). The dynamics' fastest
time constants (rolling-resistance smoothing and bearing damping, ~27 1/s for set1) give
lambda*dt ~ 0.03, far inside RK4's stability region; a test holds the result against the
model's adaptive rk45 solution (``rfv sim``). Between sub-step nodes the sensors interpolate the
truth linearly; the error is below dt^2/8 * max|second derivative| (1.25e-7 s^2 x ~100 rad/s^2
~ 1e-5 rad for the wheel angles, ~1e-6 rad for the attitude), far under the VN-100 noise and
one encoder count (1.5e-3 rad).

Inputs: a scenario gives body inputs ``(FzB, MxB, MyB, MzB) = body_inputs(t)`` (Eq. 5: thrust
along z_B at b, moments in B); they are turned into the model's F-frame inputs with
``dynamics.inputs_from_body`` at the current pitch and held over each sub-step.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np

from rfv.model import airborne
from rfv.model.dynamics import Inputs, inputs_from_body, wheel_rates
from rfv.model.params import Params
from rfv.model import fast
from rfv.model.simulate import rk4_step, rk4_steps

#: Truth columns: those of ``rfv sim`` (SimResult.write_csv) first, then the extra ones.
SIM_COLUMNS = ("t", "x", "y", "sigma", "alpha", "theta1", "theta2", "yF_dot", "sigma_dot", "alpha_dot")
EXTRA_COLUMNS = ("z", "gamma", "gamma_dot", "theta1_dot", "theta2_dot", "wx", "wy", "wz", "contact")
TRUTH_COLUMNS = SIM_COLUMNS + EXTRA_COLUMNS

#: Blocks of fewer RK4 steps take the Python rk4_steps (the same floats, tested) instead of the
#: compiled one, whose per-call setup costs more than a few steps.
FAST_MIN_STEPS = 16

BodyInputs = Callable[[float], tuple[float, float, float, float]]


def no_inputs(t: float) -> tuple[float, float, float, float]:
    return (0.0, 0.0, 0.0, 0.0)


@dataclass
class ModeEvent:
    t: float  # board time [s] of the sub-step boundary at which the mode changed
    kind: str  # "lift-off" or "touch-down"
    gamma: float = 0.0  # lateral angle at touch-down [rad]


class Plant:
    """Rolling/airborne RFV integrated in fixed RK4 sub-steps; :meth:`advance` does one period."""

    def __init__(self, p: Params, s0, body_inputs: BodyInputs | None = None, period_s: float = 0.002,
                 substeps: int = 2, t0: float = 0.0):
        if substeps < 1:
            raise ValueError("substeps must be >= 1")
        self.p = p
        self.body_inputs = body_inputs  # None: zero inputs (and then the wheels never unload)
        self.period = period_s
        self.substeps = substeps
        self.dt = period_s / substeps
        self.t = t0
        self.s = [float(v) for v in s0]  # rolling state (dynamics.STATE_NAMES)
        self.a = None  # air state (airborne.AIR_STATE_NAMES) while airborne
        self.events: list[ModeEvent] = []
        self.n = 0  # sub-steps done

    @property
    def airborne(self) -> bool:
        return self.a is not None

    def _inputs(self, t: float, alpha: float) -> Inputs | None:
        if self.body_inputs is None:
            return None
        FzB, MxB, MyB, MzB = self.body_inputs(t)
        return inputs_from_body(FzB, MxB, MyB, MzB, alpha)

    def row(self) -> list[float]:
        """The truth now, in TRUTH_COLUMNS order (SI, radians)."""
        if self.a is None:
            x, y, sigma, alpha, th1, th2, v, ds, da = self.s
            t1d, t2d = wheel_rates(self.s, self.p)
            sa, ca = math.sin(alpha), math.cos(alpha)
            return [self.t, x, y, sigma, alpha, th1, th2, v, ds, da,
                    self.p.R, 0.0, 0.0, t1d, t2d, da, ds * sa, ds * ca, 1.0]
        a = self.a
        rb, vb = airborne.axle_point(a, self.p)
        ds, dg, da = airborne.euler_rates(a)
        v = -math.sin(a[6]) * vb[0] + math.cos(a[6]) * vb[1]  # forward speed along y_F
        return [self.t, rb[0], rb[1], a[6], a[8], a[12], a[13], v, ds, da,
                rb[2], a[7], dg, a[14], a[15], a[9], a[10], a[11], 0.0]

    def substep(self) -> None:
        t = self.t
        if self.a is None:
            u = self._inputs(t, self.s[3])
            if u is not None and airborne.lifts_off(self.s, self.p, u):
                self.a = airborne.from_rolling(self.s, self.p)
                self.events.append(ModeEvent(t, "lift-off"))
            else:
                self.s = rk4_step(self.s, self.dt, self.p, u)
        if self.a is not None:
            u = self._inputs(t, self.a[8])
            self.a = airborne.air_rk4_step(self.a, self.dt, self.p, u)
            if self.a[5] < 0.0 and airborne.clearance(self.a, self.p) <= 0.0:
                td = airborne.touchdown(self.a, self.p)
                self.s, self.a = td.state, None
                self.events.append(ModeEvent(t + self.dt, "touch-down", td.gamma))
        self.n += 1
        self.t = t + self.dt

    def advance_many(self, n: int, first_row: list | None = None) -> list[list[list[float]]]:
        """``n`` periods: ``[advance(first_row), advance(its last row), ...]``. Rolling with zero
        inputs (which never lifts off: Eq. 37 gives F_N = (mB + 2 mW) g / 2 > 0) takes a loop
        without the per-sub-step mode checks; the floats are the same as :meth:`advance`'s, and
        its rows after the first are also left in ``self.nodes`` as one array (else None)."""
        out = []
        self.nodes = None
        if self.body_inputs is not None or self.a is not None:
            last = first_row
            for _ in range(n):
                rows = self.advance(last)
                last = rows[-1]
                out.append(rows)
            return out
        dt, S, R = self.dt, self.substeps, self.p.R
        m = n * S
        last = first_row if first_row is not None else self.row()
        if m < FAST_MIN_STEPS:  # a short block (real time): the Python steps cost less than the call
            st, ra = rk4_steps(self.s, dt, self.p, m, None, with_rates=True)
            states, rates = np.array(st), np.array(ra)
            trig = np.array([(math.sin(x[3]), math.cos(x[3])) for x in st])
        else:
            states, rates, trig = fast.rk4_nodes(self.p, self.s, dt, m)
        # node times by repeated addition, as advance() steps them (cumsum adds in order)
        t_nodes = np.cumsum(np.concatenate([[self.t], np.full(m, dt)]))[1:]
        rows = np.empty((m, len(TRUTH_COLUMNS)))
        rows[:, 0] = t_nodes
        rows[:, 1:10] = states
        rows[:, 10] = R
        rows[:, 11:13] = 0.0
        rows[:, 13:15] = rates[:, 4:6]  # Eq. 63 wheel rates at the node (rhs = wheel_rates)
        rows[:, 15] = states[:, 8]
        rows[:, 16] = states[:, 7] * trig[:, 0]
        rows[:, 17] = states[:, 7] * trig[:, 1]
        rows[:, 18] = 1.0
        flat = rows.tolist()
        out = []
        for i in range(n):
            block = [last] + flat[i * S:(i + 1) * S]
            out.append(block)
            last = block[-1]
        self.s, self.t = flat[-1][1:10], flat[-1][0]
        self.n += m
        self.nodes = rows  # the same rows as an array (n * substeps, TRUTH_COLUMNS), first row not included
        return out

    def advance(self, first_row: list | None = None) -> list[list[float]]:
        """Integrate one period; return the truth rows (lists, TRUTH_COLUMNS) at the
        substeps + 1 nodes, the first being the state now (``first_row`` if already known)."""
        rows = [first_row if first_row is not None else self.row()]
        for _ in range(self.substeps):
            self.substep()
            rows.append(self.row())
        return rows


def c_ib_rows(rows: np.ndarray) -> np.ndarray:
    """C_IB (n,3,3) of truth rows (sigma, gamma, alpha columns)."""
    from rfv.sil.sensors.frames import c_ib
    i = TRUTH_COLUMNS.index
    return c_ib(rows[:, i("sigma")], rows[:, i("gamma")], rows[:, i("alpha")])


def interpolator(rows: np.ndarray):
    """truth(times) -> (C_IB (n,3,3), omega_IB^B (n,3)) by linear interpolation between nodes."""
    from rfv.sil.sensors.frames import c_ib
    i = TRUTH_COLUMNS.index
    tn = rows[:, 0]
    cols = [i("sigma"), i("gamma"), i("alpha"), i("wx"), i("wy"), i("wz")]

    def truth(times):
        v = [np.interp(times, tn, rows[:, c]) for c in cols]
        return c_ib(v[0], v[1], v[2]), np.stack(v[3:], -1)

    return truth
