"""Numerical simulation of the rolling RFV (paper Sec. 5.1).

Methods: ``rk45`` (scipy's Dormand-Prince 5(4) with variable step, the method of MATLAB's ode45
that the paper used; the default), ``dop853`` (8th order, for tight-tolerance checks) and ``rk4``
(classic fixed-step Runge-Kutta with step ``dt``; :func:`rk4_step` and its block form
:func:`rk4_steps` are what the simulated board uses).
The right-hand side is :func:`rfv.model.dynamics.rhs` (Eqs. 27, 54-56, 63). Output every ``dt``.

Inputs are None (zero), a constant :class:`~rfv.model.dynamics.Inputs`, a callable ``t -> Inputs``,
or an :class:`InputSeries` read from a CSV time-series file (:func:`load_inputs`).
"""

from __future__ import annotations

import bisect
import csv
import math
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np

from rfv.errors import RfvError
from rfv.model.dynamics import STATE_NAMES, STATE_UNITS, Inputs, normal_force, rhs, rolling_terms
from rfv.model.params import Params

METHODS = ("rk45", "dop853", "rk4")
DEFAULT_RTOL = 1e-8
INPUT_COLUMNS = Inputs._fields  # FyF MxF MyF MzF FzB

#: Most output samples of one simulation (9 states + t as float64: 80 bytes each, 400 MB).
MAX_SAMPLES = 5_000_000
#: Bounds of the state (SI, radians): initial conditions beyond them are refused, and an
#: integration whose state leaves them (or stops being finite) has diverged and is stopped.
#: A rolling vehicle of this kind does not roll at 100 m/s nor spin at 1000 rad/s; the angles
#: are bounded so that their float resolution stays below 1e-9 rad.
STATE_LIMITS = {"x": 1e7, "y": 1e7, "sigma": 1e6, "alpha": 1e6, "theta1": 1e7, "theta2": 1e7,
                "yF_dot": 100.0, "sigma_dot": 1000.0, "alpha_dot": 1000.0}
#: Initial conditions are held to a tenth of STATE_LIMITS.
INITIAL_FRACTION = 0.1
#: rhs evaluations allowed per output sample of rk45/dop853 before the run is called stiff
#: (a smooth run at rtol 1e-8 needs about 3-12 per 2 ms sample).
MAX_NFEV_PER_SAMPLE = 2000


class Diverged(RfvError):
    """The integration left STATE_LIMITS or stopped being finite."""


def check_initial_state(s0) -> list[float]:
    """s0 (9 values, STATE_NAMES) as floats if finite and within INITIAL_FRACTION of
    STATE_LIMITS; else RfvError naming the value and the bound."""
    s0 = [float(v) for v in s0]
    if len(s0) != len(STATE_NAMES):
        raise RfvError(f"initial state must be {len(STATE_NAMES)} numbers ({', '.join(STATE_NAMES)})")
    for name, unit, v in zip(STATE_NAMES, STATE_UNITS, s0):
        bound = STATE_LIMITS[name] * INITIAL_FRACTION
        if not math.isfinite(v):
            raise RfvError(f"initial state: {name} must be a finite number, got {v!r}")
        if abs(v) > bound:
            raise RfvError(f"initial state: {name} = {v:g} {unit} is beyond the model's range "
                           f"(|{name}| <= {bound:g} {unit})")
    return s0


def check_samples(duration: float, dt: float) -> int:
    """Output samples of a run of ``duration`` s every ``dt`` s; RfvError above MAX_SAMPLES."""
    n = math.floor(duration / dt + 1e-9) + 1
    if n > MAX_SAMPLES:
        raise RfvError(f"duration {duration:g} s every dt {dt:g} s is {n:.3g} samples, more than "
                       f"{MAX_SAMPLES:.3g} (about {MAX_SAMPLES * 80 / 1e6:.0f} MB): raise dt or "
                       "shorten the duration")
    return int(n)


def _check_state(t: float, s) -> None:
    for name, v in zip(STATE_NAMES, s):
        if not (abs(v) <= STATE_LIMITS[name]):  # also catches NaN
            raise Diverged(f"the integration diverged at t = {t:.6g} s: {name} = {v:.6g} "
                           f"(beyond {STATE_LIMITS[name]:g}); stopped")


def rk4_steps(s, dt: float, p: Params, n: int, u: Inputs | None = None, with_rates: bool = False):
    """``n`` classic 4th-order Runge-Kutta steps of length dt [s] on :func:`dynamics.rhs` with the
    inputs u (None: zero) held; returns the list of the n states after each step (lists of 9
    floats, STATE_NAMES, SI). ``rk4_step`` is ``rk4_steps(..., 1)[0]``, so n steps here are n
    calls of it, float for float (tested).

    The equations are evaluated by ``dynamics.rolling_terms(p)`` (what ``rhs`` does); the states
    rhs does not read (x, y, theta1, theta2) are not formed at the intermediate stages. The first
    stage of a step is the derivative at the previous step's result, so ``with_rates=True`` also
    returns, for one extra evaluation per call, ``rates``: rates[i] = rhs(t, states[i], p, u) (the
    same floats), e.g. the Eq. 63 wheel rates at every node; it returns (states, rates).
    """
    f = rolling_terms(p)
    if u is None:
        FyF = MxF = MzF = FzB = 0.0
    else:
        FyF, MxF, MzF, FzB = u.FyF, u.MxF, u.MzF, u.FzB
    x, y, sg, al, q1, q2, v, ds, da = s
    h2 = 0.5 * dt
    d6 = dt / 6.0
    out = []
    rates = [] if with_rates else None
    a_x, a_y, a_t1, a_t2, a_v, a_s, a_a, _, _, _, _, _ = f(sg, al, v, ds, da, FyF, MxF, MzF, FzB)
    for i in range(n):
        sg2, al2, v2, ds2, da2 = sg + h2 * ds, al + h2 * da, v + h2 * a_v, ds + h2 * a_s, da + h2 * a_a
        b_x, b_y, b_t1, b_t2, b_v, b_s, b_a, _, _, _, _, _ = f(sg2, al2, v2, ds2, da2, FyF, MxF, MzF, FzB)
        sg3, al3, v3, ds3, da3 = sg + h2 * ds2, al + h2 * da2, v + h2 * b_v, ds + h2 * b_s, da + h2 * b_a
        c_x, c_y, c_t1, c_t2, c_v, c_s, c_a, _, _, _, _, _ = f(sg3, al3, v3, ds3, da3, FyF, MxF, MzF, FzB)
        sg4, al4, v4, ds4, da4 = sg + dt * ds3, al + dt * da3, v + dt * c_v, ds + dt * c_s, da + dt * c_a
        d_x, d_y, d_t1, d_t2, d_v, d_s, d_a, _, _, _, _, _ = f(sg4, al4, v4, ds4, da4, FyF, MxF, MzF, FzB)
        x = x + d6 * (a_x + 2.0 * (b_x + c_x) + d_x)
        y = y + d6 * (a_y + 2.0 * (b_y + c_y) + d_y)
        sg, al = sg + d6 * (ds + 2.0 * (ds2 + ds3) + ds4), al + d6 * (da + 2.0 * (da2 + da3) + da4)
        q1 = q1 + d6 * (a_t1 + 2.0 * (b_t1 + c_t1) + d_t1)
        q2 = q2 + d6 * (a_t2 + 2.0 * (b_t2 + c_t2) + d_t2)
        v, ds, da = (v + d6 * (a_v + 2.0 * (b_v + c_v) + d_v), ds + d6 * (a_s + 2.0 * (b_s + c_s) + d_s),
                     da + d6 * (a_a + 2.0 * (b_a + c_a) + d_a))
        out.append([x, y, sg, al, q1, q2, v, ds, da])
        if with_rates or i < n - 1:  # the next step's first stage (skipped after the last step)
            a_x, a_y, a_t1, a_t2, a_v, a_s, a_a, _, _, _, _, _ = f(sg, al, v, ds, da, FyF, MxF, MzF, FzB)
            if with_rates:
                rates.append([a_x, a_y, ds, da, a_t1, a_t2, a_v, a_s, a_a])
    return (out, rates) if with_rates else out


def rk4_step(s, dt: float, p: Params, u: Inputs | None = None) -> list[float]:
    """One classic 4th-order Runge-Kutta step of length dt [s] with inputs u held over the step.
    Plain floats: s is any sequence of 9 numbers, the result a new list."""
    return rk4_steps(s, dt, p, 1, u)[0]


@dataclass
class InputSeries:
    """Piecewise-linear input time series; held at the end values outside [t[0], t[-1]].
    Columns absent from the file are zero."""

    t: list[float]
    columns: dict[str, list[float]]
    source: str = "inputs"

    def __call__(self, t: float) -> Inputs:
        ts = self.t
        if t <= ts[0]:
            i, w = 0, 0.0
        elif t >= ts[-1]:
            i, w = len(ts) - 1, 0.0
        else:
            i = bisect.bisect_right(ts, t) - 1
            w = (t - ts[i]) / (ts[i + 1] - ts[i])
        vals = {}
        for name, col in self.columns.items():
            vals[name] = col[i] if w == 0.0 else col[i] + w * (col[i + 1] - col[i])
        return Inputs(**vals)


def load_inputs(path: str | Path) -> InputSeries:
    """Read a CSV with a header ``t`` plus any of FyF MxF MyF MzF FzB (SI units, t in s, strictly
    increasing). Raises RfvError with the file name and what is wrong."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise RfvError(f"{path}: no such input file") from None
    except UnicodeDecodeError:
        raise RfvError(f"{path}: not a CSV text file") from None
    except OSError as exc:
        raise RfvError(f"{path}: cannot read input file: {exc.strerror}") from None
    rows = [r for r in csv.reader(text.splitlines()) if r and any(c.strip() for c in r)]
    if not rows:
        raise RfvError(f"{path}: empty input file (need a header with t and any of {' '.join(INPUT_COLUMNS)})")
    header = [c.strip() for c in rows[0]]
    if "t" not in header:
        raise RfvError(f"{path}: input file has no column t (header: {','.join(header)})")
    for c in header:
        if c != "t" and c not in INPUT_COLUMNS:
            raise RfvError(f"{path}: unknown input column {c!r} (allowed: t {' '.join(INPUT_COLUMNS)})")
    if len(set(header)) != len(header):
        raise RfvError(f"{path}: duplicate column in header")
    if len(rows) < 2:
        raise RfvError(f"{path}: input file has a header but no rows")
    data = {c: [] for c in header}
    for n, r in enumerate(rows[1:], start=2):
        if len(r) != len(header):
            raise RfvError(f"{path}: line {n}: {len(r)} fields, header has {len(header)}")
        for c, cell in zip(header, r):
            try:
                v = float(cell)
            except ValueError:
                raise RfvError(f"{path}: line {n}: column {c}: not a number: {cell.strip()!r}") from None
            if not math.isfinite(v):
                raise RfvError(f"{path}: line {n}: column {c}: not finite: {cell.strip()!r}")
            data[c].append(v)
    t = data.pop("t")
    for n in range(1, len(t)):
        if t[n] <= t[n - 1]:
            raise RfvError(f"{path}: line {n + 2}: t must be strictly increasing ({t[n]!r} after {t[n - 1]!r})")
    return InputSeries(t=t, columns=data, source=str(path))


@dataclass
class SimResult:
    """Simulation output: ``t`` [s] (every dt) and ``states`` (N x 9, columns STATE_NAMES, SI).
    Columns are also available by name: ``res["alpha"]`` or ``res.alpha``."""

    t: np.ndarray
    states: np.ndarray
    params: Params
    method: str
    nfev: int = 0
    wall_s: float = 0.0
    names: tuple[str, ...] = field(default=STATE_NAMES)
    warnings: list = field(default_factory=list)  # one line each (e.g. ground_contact_note)

    def __getitem__(self, name: str) -> np.ndarray:
        return self.states[:, self.names.index(name)]

    def __getattr__(self, name: str) -> np.ndarray:
        if name in STATE_NAMES:
            return self.states[:, STATE_NAMES.index(name)]
        raise AttributeError(name)

    def write_csv(self, path: str | Path) -> None:
        """CSV with header t,x,y,sigma,alpha,theta1,theta2,yF_dot,sigma_dot,alpha_dot (SI, radians)."""
        table = np.column_stack([self.t, self.states])
        np.savetxt(path, table, delimiter=",", header=",".join(("t",) + self.names), comments="", fmt="%.10g")


def _input_function(inputs) -> Callable[[float], Inputs | None]:
    if inputs is None or isinstance(inputs, Inputs):
        return lambda t, _u=inputs: _u
    if callable(inputs):
        return inputs
    raise TypeError("inputs must be None, Inputs, InputSeries or a callable t -> Inputs")


def simulate(p: Params, s0, duration: float, dt: float = 0.002, method: str = "rk45",
             rtol: float = DEFAULT_RTOL, atol: float | None = None, inputs=None,
             progress: bool = False) -> SimResult:
    """Integrate the state s0 (9 values, STATE_NAMES) for ``duration`` s, output every ``dt`` s.

    rtol/atol apply to rk45/dop853 (atol defaults to rtol * 1e-2, in the state's SI units);
    rk4 uses the fixed step dt. ``progress`` shows a tqdm bar on stderr.
    """
    if method not in METHODS:
        raise RfvError(f"unknown method {method!r} (choose from {', '.join(METHODS)})")
    if not (duration > 0 and math.isfinite(duration)):
        raise RfvError(f"duration must be > 0 s, got {duration!r}")
    if not (dt > 0 and math.isfinite(dt)) or dt > duration:
        raise RfvError(f"dt must be > 0 s and <= duration, got {dt!r}")
    if not (0 < rtol < 1):
        raise RfvError(f"rtol must be in (0, 1), got {rtol!r}")
    s0 = check_initial_state(s0)
    u_of_t = _input_function(inputs)
    n_out = check_samples(duration, dt)
    t_out = np.arange(n_out) * dt
    bar = None
    if progress:
        from tqdm import tqdm
        bar = tqdm(total=round(duration, 6), unit="sim s", file=sys.stderr, leave=False,
                   bar_format="{l_bar}{bar}| {n:.1f}/{total:.1f} sim s [{elapsed}<{remaining}]")
    start = time.perf_counter()
    nfev = 0
    try:
        if method == "rk4":
            out = np.empty((n_out, len(s0)))
            s = s0
            out[0] = s
            for i in range(1, n_out):
                s = rk4_step(s, dt, p, u_of_t((i - 1) * dt))
                out[i] = s
                if i % 500 == 0:
                    _check_state(i * dt, s)
                    if bar is not None:
                        bar.update(500 * dt)
            _check_state((n_out - 1) * dt, s)
            nfev = 4 * (n_out - 1)
            states = out
        else:
            last = [0.0]
            calls = [0]
            max_calls = MAX_NFEV_PER_SAMPLE * n_out + 100_000

            def fun(t, y):
                if bar is not None and t - last[0] > 0.01 * duration:
                    bar.update(t - last[0])
                    last[0] = t
                s = y.tolist()
                calls[0] += 1
                if calls[0] & 255 == 0:
                    _check_state(t, s)
                    if calls[0] > max_calls:
                        raise Diverged(f"the integration is too stiff at t = {t:.6g} s (more than "
                                       f"{MAX_NFEV_PER_SAMPLE} model evaluations per output "
                                       "sample); stopped")
                return rhs(t, s, p, u_of_t(t))

            from scipy.integrate import solve_ivp  # imported here: 1-2 s, and the RK4 paths need none of it
            sol = solve_ivp(fun, (0.0, t_out[-1]), s0, method="RK45" if method == "rk45" else "DOP853",
                            t_eval=t_out, rtol=rtol, atol=rtol * 1e-2 if atol is None else atol)
            if sol.status != 0:
                raise RfvError(f"integration failed at t = {sol.t[-1]:.6g} s: {sol.message}")
            states = sol.y.T.copy()
            nfev = sol.nfev
            for i in range(0, len(states), 500):
                _check_state(t_out[i], states[i])
            _check_state(t_out[-1], states[-1])
    finally:
        if bar is not None:
            bar.close()
    res = SimResult(t=t_out, states=states, params=p, method=method, nfev=nfev,
                    wall_s=time.perf_counter() - start)
    if inputs is not None:
        note = ground_contact_note(res, u_of_t)
        if note:
            res.warnings.append(note)
    return res


#: Samples at which ground_contact_note evaluates the normal force, at most.
CONTACT_CHECKS = 20_000


def ground_contact_note(res: "SimResult", u_of_t) -> str | None:
    """The rolling model (wheels on the ground, Eqs. 21-28) holds while the normal force of
    Eq. 37 (rfv.model.dynamics.normal_force) is positive. Returns one line saying where it is
    not (thrust FzB cos alpha at or above the weight), or None. Evaluated at every output
    sample up to CONTACT_CHECKS samples, evenly spaced beyond that."""
    n = len(res.t)
    stride = max(1, -(-n // CONTACT_CHECKS))
    idx = list(range(0, n, stride))
    off = [i for i in idx if normal_force(res.states[i].tolist(), res.params, u_of_t(float(res.t[i]))) <= 0.0]
    if not off:
        return None
    t0 = float(res.t[off[0]])
    u = u_of_t(t0)
    weight = (res.params.mB + 2 * res.params.mW) * res.params.g
    span = min(len(off) * stride, n - 1) * (float(res.t[1] - res.t[0]) if n > 1 else 0.0)
    return (f"the wheels leave the ground at t = {t0:.4g} s (normal force Eq. 37 is 0: FzB = "
            f"{u.FzB:.4g} N against a weight of {weight:.4g} N) for {span:.4g} s of the run: the "
            "rolling model does not hold there (its results are not the vehicle's)")


def initial_state(sigma0: float = 0.0, sigma_dot0: float = 0.0, alpha0: float = 0.0,
                  alpha_dot0: float = 0.0, v0: float = 0.0) -> list[float]:
    """A state vector at the origin with wheel angles zero (the `rfv sim` initial conditions)."""
    return [0.0, 0.0, sigma0, alpha0, 0.0, 0.0, v0, sigma_dot0, alpha_dot0]
