"""Compiled simulation of the rolling RFV for batches of parameter sets (identification, the
simulated board): the closed form :func:`rfv.model.dynamics.rolling_equations` compiled as it
stands with numba (no second copy of the equations), and two integrators compiled around it:

* :func:`rk4` -- classic fixed-step RK4, the method of ``simulate.rk4_step``/``rk4_steps`` and of
  the simulated board's plant (the same stages in the same order; tests hold it to them);
* :func:`rk45` -- Dormand-Prince 5(4) with the step control, initial step and 4th-order dense
  output of scipy's ``RK45`` (what ``rfv sim`` and ``rfv validate`` use through
  ``simulate.simulate``), so that it takes the same steps and gives the same samples (tests hold
  it to ``simulate`` to 1e-9).

Both take a batch: constants ``C`` of shape (P, 15) (:func:`constants_array`, the fields of
:class:`rfv.model.dynamics.RollingConstants` per parameter set), initial states ``S0`` (P, 9)
(dynamics.STATE_NAMES, SI) and constant F-frame inputs ``U`` (P, 4) = FyF, MxF, MzF, FzB
(None: zero). They return states (P, n_out, 9) at t = k dt_out, k = 0 .. n_out - 1. The batch
is spread over the machine's cores (numba ``prange``) when ``parallel=True``.

Compiled code is cached next to this module (numba ``cache=True``): the first run in a fresh
tree compiles for a few seconds, later processes load it.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from rfv.model import dynamics
from rfv.model.params import Params

NC = len(dynamics.RollingConstants._fields)
NS = len(dynamics.STATE_NAMES)

_eqs = njit(cache=True, fastmath=False)(dynamics.rolling_equations)


def constants_array(params) -> np.ndarray:
    """(P, 15) float64: dynamics.rolling_constants of each Params (a single Params gives (1, 15))."""
    if isinstance(params, Params):
        params = [params]
    return np.array([tuple(dynamics.rolling_constants(p)) for p in params], dtype=np.float64)


@njit(cache=True)
def _consts(row):
    return (row[0], row[1], row[2], row[3], row[4], row[5], row[6], row[7], row[8], row[9],
            row[10], row[11], row[12], row[13], row[14])


@njit(cache=True)
def _rhs(c, y, u, out):
    """dynamics.rhs: ds/dt into out (the 9 state rates)."""
    r = _eqs(c, y[2], y[3], y[6], y[7], y[8], u[0], u[1], u[2], u[3])
    out[0] = r[0]
    out[1] = r[1]
    out[2] = y[7]
    out[3] = y[8]
    out[4] = r[2]
    out[5] = r[3]
    out[6] = r[4]
    out[7] = r[5]
    out[8] = r[6]


@njit(cache=True)
def _rk4_update(c, y, u, dt, k1, k2, k3, k4, tmp):
    """One classical RK4 step of dt [s] on y in place; k1 must already hold rhs(y) (the caller
    computes it, so a caller that needs the rate at each node gets it for free)."""
    h2 = 0.5 * dt
    for i in range(NS):
        tmp[i] = y[i] + h2 * k1[i]
    _rhs(c, tmp, u, k2)
    for i in range(NS):
        tmp[i] = y[i] + h2 * k2[i]
    _rhs(c, tmp, u, k3)
    for i in range(NS):
        tmp[i] = y[i] + dt * k3[i]
    _rhs(c, tmp, u, k4)
    d6 = dt / 6.0
    for i in range(NS):
        y[i] = y[i] + d6 * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i])


@njit(cache=True)
def _rk4_one(c, s0, u, dt, n_out, sub, out):
    """n_out - 1 output intervals of ``sub`` RK4 steps of dt each; out[k] = state at k sub dt."""
    y = s0.copy()
    k1 = np.empty(NS)
    k2 = np.empty(NS)
    k3 = np.empty(NS)
    k4 = np.empty(NS)
    tmp = np.empty(NS)
    out[0, :] = y
    for k in range(1, n_out):
        for _ in range(sub):
            _rhs(c, y, u, k1)
            _rk4_update(c, y, u, dt, k1, k2, k3, k4, tmp)
        out[k, :] = y


@njit(cache=True, parallel=True)
def _rk4_batch_par(C, S0, U, dt, n_out, sub, out):
    for j in prange(C.shape[0]):
        _rk4_one(_consts(C[j]), S0[j], U[j], dt, n_out, sub, out[j])


@njit(cache=True)
def _rk4_batch(C, S0, U, dt, n_out, sub, out):
    for j in range(C.shape[0]):
        _rk4_one(_consts(C[j]), S0[j], U[j], dt, n_out, sub, out[j])


@njit(cache=True)
def _rk4_nodes(c, s0, dt, n, states, rates, trig):
    """n RK4 steps of dt with zero inputs: states[i] after step i + 1, rates[i] = rhs there
    (the next step's first stage), as simulate.rk4_steps(..., with_rates=True), and trig[i] =
    (sin, cos) of alpha there."""
    u = np.zeros(4)
    y = s0.copy()
    k1 = np.empty(NS)
    k2 = np.empty(NS)
    k3 = np.empty(NS)
    k4 = np.empty(NS)
    tmp = np.empty(NS)
    _rhs(c, y, u, k1)
    for j in range(n):
        _rk4_update(c, y, u, dt, k1, k2, k3, k4, tmp)
        states[j, :] = y
        _rhs(c, y, u, k1)
        rates[j, :] = k1
        trig[j, 0] = math.sin(y[3])
        trig[j, 1] = math.cos(y[3])


def rk4_nodes(p: Params, s0, dt: float, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """n RK4 steps of dt [s] with zero inputs from s0: (states (n, 9), rates (n, 9), trig (n, 2)),
    rates[i] = dynamics.rhs at states[i] -- what simulate.rk4_steps(s0, dt, p, n,
    with_rates=True) returns, as arrays -- and trig[i] = (sin, cos) of alpha at states[i] (the
    simulated board's rolling blocks)."""
    states = np.empty((int(n), NS))
    rates = np.empty((int(n), NS))
    trig = np.empty((int(n), 2))
    _rk4_nodes(_consts(constants_array(p)[0]), np.asarray(s0, dtype=np.float64), float(dt), int(n),
               states, rates, trig)
    return states, rates, trig


# Dormand-Prince 5(4) tableau, error weights and dense-output matrix as in scipy.integrate.RK45
_C = np.array([0.0, 1 / 5, 3 / 10, 4 / 5, 8 / 9, 1.0])
_A = np.array([
    [0.0, 0.0, 0.0, 0.0, 0.0],
    [1 / 5, 0.0, 0.0, 0.0, 0.0],
    [3 / 40, 9 / 40, 0.0, 0.0, 0.0],
    [44 / 45, -56 / 15, 32 / 9, 0.0, 0.0],
    [19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729, 0.0],
    [9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656]])
_B = np.array([35 / 384, 0.0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84])
_E = np.array([-71 / 57600, 0.0, 71 / 16695, -71 / 1920, 17253 / 339200, -22 / 525, 1 / 40])
_P = np.array([
    [1.0, -8048581381 / 2820520608, 8663915743 / 2820520608, -12715105075 / 11282082432],
    [0.0, 0.0, 0.0, 0.0],
    [0.0, 131558114200 / 32700410799, -68118460800 / 10900136933, 87487479700 / 32700410799],
    [0.0, -1754552775 / 470086768, 14199869525 / 1410260304, -10690763975 / 1880347072],
    [0.0, 127303824393 / 49829197408, -318862633887 / 49829197408, 701980252875 / 199316789632],
    [0.0, -282668133 / 205662961, 2019193451 / 616988883, -1453857185 / 822651844],
    [0.0, 40617522 / 29380423, -110615467 / 29380423, 69997945 / 29380423]])
SAFETY, MIN_FACTOR, MAX_FACTOR = 0.9, 0.2, 10.0


@njit(cache=True)
def _norm(x):
    s = 0.0
    for v in x:
        s += v * v
    return math.sqrt(s / x.size)


@njit(cache=True)
def _rk45_one(c, s0, u, dt_out, n_out, rtol, atol, out):
    """scipy's RK45 step control (rk.RungeKutta._step_impl, common.select_initial_step) with
    max_step = inf, t_eval = k dt_out sampled by the dense output of each step. Returns the number
    of rhs evaluations, or -1 if the step became too small (integration failed)."""
    t_end = (n_out - 1) * dt_out
    y = s0.copy()
    f = np.empty(NS)
    _rhs(c, y, u, f)
    nfev = 1
    K = np.empty((7, NS))
    tmp = np.empty(NS)
    y_new = np.empty(NS)
    f_new = np.empty(NS)
    scale = np.empty(NS)
    err = np.empty(NS)
    Q = np.empty((NS, 4))
    # initial step (select_initial_step, order 4)
    for i in range(NS):
        scale[i] = atol + abs(y[i]) * rtol
    for i in range(NS):
        tmp[i] = y[i] / scale[i]
    d0 = _norm(tmp)
    for i in range(NS):
        tmp[i] = f[i] / scale[i]
    d1 = _norm(tmp)
    if d0 < 1e-5 or d1 < 1e-5:
        h0 = 1e-6
    else:
        h0 = 0.01 * d0 / d1
    h0 = min(h0, t_end)
    for i in range(NS):
        tmp[i] = y[i] + h0 * f[i]
    _rhs(c, tmp, u, f_new)
    nfev += 1
    for i in range(NS):
        err[i] = (f_new[i] - f[i]) / scale[i]
    d2 = _norm(err) / h0
    if d1 <= 1e-15 and d2 <= 1e-15:
        h1 = max(1e-6, h0 * 1e-3)
    else:
        h1 = (0.01 / max(d1, d2)) ** (1.0 / 5.0)
    h_abs = min(100 * h0, h1, t_end)
    out[0, :] = y
    k_out = 1
    t = 0.0
    expo = -1.0 / 5.0
    while t < t_end:
        min_step = 10 * abs(np.nextafter(t, np.inf) - t)
        if h_abs < min_step:
            h_abs = min_step
        accepted = False
        rejected = False
        h = 0.0
        t_new = t
        while not accepted:
            if h_abs < min_step:
                return -1
            t_new = t + h_abs
            if t_new - t_end > 0:
                t_new = t_end
            h = t_new - t
            h_abs = abs(h)
            # rk_step
            for i in range(NS):
                K[0, i] = f[i]
            for s in range(1, 6):
                for i in range(NS):
                    acc = 0.0
                    for m in range(s):
                        acc += K[m, i] * _A[s, m]
                    tmp[i] = y[i] + acc * h
                _rhs(c, tmp, u, K[s])
            for i in range(NS):
                acc = 0.0
                for m in range(6):
                    acc += K[m, i] * _B[m]
                y_new[i] = y[i] + h * acc
            _rhs(c, y_new, u, f_new)
            nfev += 6
            for i in range(NS):
                K[6, i] = f_new[i]
            for i in range(NS):
                scale[i] = atol + max(abs(y[i]), abs(y_new[i])) * rtol
                acc = 0.0
                for m in range(7):
                    acc += K[m, i] * _E[m]
                err[i] = acc * h / scale[i]
            error_norm = _norm(err)
            if error_norm < 1:
                if error_norm == 0:
                    factor = MAX_FACTOR
                else:
                    factor = min(MAX_FACTOR, SAFETY * error_norm ** expo)
                if rejected:
                    factor = min(1.0, factor)
                h_abs *= factor
                accepted = True
            else:
                h_abs *= max(MIN_FACTOR, SAFETY * error_norm ** expo)
                rejected = True
        # dense output at the sample times in (t, t_new]: y_old + h Q [x, x^2, x^3, x^4], Q = K^T P
        if k_out < n_out and k_out * dt_out <= t_new:
            for i in range(NS):
                for j in range(4):
                    acc = 0.0
                    for m in range(7):
                        acc += K[m, i] * _P[m, j]
                    Q[i, j] = acc
        while k_out < n_out and k_out * dt_out <= t_new:
            x = (k_out * dt_out - t) / h
            x2 = x * x
            x3 = x2 * x
            x4 = x3 * x
            for i in range(NS):
                out[k_out, i] = h * (Q[i, 0] * x + Q[i, 1] * x2 + Q[i, 2] * x3 + Q[i, 3] * x4) + y[i]
            k_out += 1
        t = t_new
        for i in range(NS):
            y[i] = y_new[i]
            f[i] = f_new[i]
    while k_out < n_out:  # rounding of k dt_out against t_end
        out[k_out, :] = y
        k_out += 1
    return nfev


@njit(cache=True, parallel=True)
def _rk45_batch_par(C, S0, U, dt_out, n_out, rtol, atol, out, nfev):
    for j in prange(C.shape[0]):
        nfev[j] = _rk45_one(_consts(C[j]), S0[j], U[j], dt_out, n_out, rtol, atol, out[j])


@njit(cache=True)
def _rk45_batch(C, S0, U, dt_out, n_out, rtol, atol, out, nfev):
    for j in range(C.shape[0]):
        nfev[j] = _rk45_one(_consts(C[j]), S0[j], U[j], dt_out, n_out, rtol, atol, out[j])


def _prepare(C, S0, U):
    C = np.ascontiguousarray(C, dtype=np.float64).reshape(-1, NC)
    S0 = np.ascontiguousarray(S0, dtype=np.float64).reshape(-1, NS)
    if S0.shape[0] == 1 and C.shape[0] > 1:
        S0 = np.repeat(S0, C.shape[0], axis=0)
    if C.shape[0] == 1 and S0.shape[0] > 1:
        C = np.repeat(C, S0.shape[0], axis=0)
    if C.shape[0] != S0.shape[0]:
        raise ValueError(f"{C.shape[0]} constant rows for {S0.shape[0]} initial states")
    U = np.zeros((C.shape[0], 4)) if U is None else np.ascontiguousarray(U, dtype=np.float64).reshape(-1, 4)
    if U.shape[0] == 1 and C.shape[0] > 1:
        U = np.repeat(U, C.shape[0], axis=0)
    return C, S0, U


def rk4(C, S0, dt: float, n_out: int, U=None, substeps: int = 1, parallel: bool = False) -> np.ndarray:
    """Fixed-step RK4 (step dt / substeps [s]) of the batch; states (P, n_out, 9) every dt."""
    C, S0, U = _prepare(C, S0, U)
    out = np.empty((C.shape[0], int(n_out), NS))
    (_rk4_batch_par if parallel else _rk4_batch)(C, S0, U, dt / substeps, int(n_out), int(substeps), out)
    return out


def rk45(C, S0, dt_out: float, n_out: int, U=None, rtol: float = 1e-8, atol: float | None = None,
         parallel: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """Adaptive Dormand-Prince 5(4) as scipy's RK45 (atol default rtol * 1e-2, as
    simulate.simulate); returns (states (P, n_out, 9) every dt_out, rhs evaluations (P,), -1
    where the step size underflowed)."""
    C, S0, U = _prepare(C, S0, U)
    out = np.empty((C.shape[0], int(n_out), NS))
    nfev = np.zeros(C.shape[0], dtype=np.int64)
    atol = rtol * 1e-2 if atol is None else atol
    (_rk45_batch_par if parallel else _rk45_batch)(C, S0, U, float(dt_out), int(n_out), float(rtol), float(atol),
                                                    out, nfev)
    return out, nfev


def equations(c, sigma, alpha, v, ds, da, FyF=0.0, MxF=0.0, MzF=0.0, FzB=0.0) -> tuple:
    """The compiled dynamics.rolling_equations (for tests: the same closed form, compiled)."""
    return _eqs(tuple(float(x) for x in c), sigma, alpha, v, ds, da, FyF, MxF, MzF, FzB)
