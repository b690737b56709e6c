"""`rfv sim`: simulate the RFV rolling model (paper Secs. 2, 5) from initial conditions.

Writes the state every --dt as CSV (t,x,y,sigma,alpha,theta1,theta2,yF_dot,sigma_dot,alpha_dot,
SI units and radians) to --out or standard output, and optionally a PNG with the paper's
Figs. 4-6 for the run. Inputs are zero unless --inputs gives a CSV time series (columns t and any
of FyF MxF MyF MzF FzB, linearly interpolated).
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

from rfv.cli._paths import add_overwrite, atomic_output, output_file
from rfv.errors import RfvError


def register(subparsers) -> None:
    p = subparsers.add_parser("sim", help="simulate the rolling dynamics model (CSV, optional plot)",
                              description=__doc__.splitlines()[0])
    p.add_argument("--params", default="set1", metavar="set1|set2|FILE.toml",
                   help="parameter set: built-in set1 (default), set2 (h = -0.002 m) or a TOML file")
    p.add_argument("--duration", type=float, default=20.0, metavar="S", help="simulated time [s] (default 20)")
    p.add_argument("--dt", type=float, default=0.002, metavar="S", help="output interval and RK4 step [s] (default 0.002)")
    for opt, what in (("--sigma0", "yaw sigma [rad]"), ("--sigma-dot0", "yaw rate [rad/s]"),
                      ("--alpha0", "pitch alpha [rad]"), ("--alpha-dot0", "pitch rate [rad/s]"),
                      ("--v0", "forward speed yF_dot [m/s]")):
        p.add_argument(opt, type=float, default=0.0, metavar="VALUE", help=f"initial {what} (default 0)")
    p.add_argument("--method", choices=("rk45", "dop853", "rk4"), default="rk45",
                   help="rk45: variable step like MATLAB's ode45 (default); dop853; rk4: fixed step --dt")
    p.add_argument("--rtol", type=float, default=None, metavar="R",
                   help="relative tolerance of rk45/dop853 (default 1e-8; atol = rtol/100)")
    p.add_argument("--inputs", metavar="FILE.csv", help="input time series (t and any of FyF MxF MyF MzF FzB)")
    p.add_argument("--out", metavar="FILE.csv", help="CSV output (default: standard output)")
    p.add_argument("--plot", metavar="FILE.png", help="also plot Figs. 4-6 of the paper for this run")
    add_overwrite(p)
    p.set_defaults(func=run)


def run(args) -> int:
    from rfv.model.params import load_params
    from rfv.model.simulate import DEFAULT_RTOL, initial_state, load_inputs, simulate

    p = load_params(args.params)
    for name in ("duration", "dt", "sigma0", "sigma_dot0", "alpha0", "alpha_dot0", "v0"):
        v = getattr(args, name)
        if not math.isfinite(v):
            raise RfvError(f"--{name.replace('_', '-')} must be a finite number, got {v}")
    if args.duration <= 0:
        raise RfvError(f"--duration must be > 0 s, got {args.duration:g}")
    if args.dt <= 0 or args.dt > args.duration:
        raise RfvError(f"--dt must be > 0 s and <= --duration, got {args.dt:g}")
    rtol = DEFAULT_RTOL if args.rtol is None else args.rtol
    if args.rtol is not None and args.method == "rk4":
        raise RfvError("--rtol applies to rk45 and dop853; rk4 is fixed-step (--dt)")
    if not (0 < rtol < 1):
        raise RfvError(f"--rtol must be in (0, 1), got {rtol:g}")
    inputs = [args.params, args.inputs]
    out = output_file(args.out, ".csv", overwrite=args.overwrite, inputs=inputs) if args.out else None
    png = output_file(args.plot, ".png", overwrite=args.overwrite, inputs=inputs) if args.plot else None
    if out is not None and png is not None and out == png:
        raise RfvError(f"{out}: --out and --plot name the same file")
    inputs = load_inputs(args.inputs) if args.inputs else None
    s0 = initial_state(sigma0=args.sigma0, sigma_dot0=args.sigma_dot0, alpha0=args.alpha0,
                       alpha_dot0=args.alpha_dot0, v0=args.v0)
    progress = sys.stderr.isatty() and args.duration >= 20.0
    res = simulate(p, s0, args.duration, args.dt, method=args.method, rtol=rtol, inputs=inputs, progress=progress)
    if out is None:
        res.write_csv(sys.stdout)
    else:
        with atomic_output(out) as tmp:
            res.write_csv(tmp)
    if png is not None:
        from rfv.model.plot import plot_run

        title = (f"rfv sim --params {args.params}: sigma0={args.sigma0:g} rad, sigma_dot0={args.sigma_dot0:g} rad/s, "
                 f"alpha0={args.alpha0:g} rad, alpha_dot0={args.alpha_dot0:g} rad/s, v0={args.v0:g} m/s ({args.method})")
        with atomic_output(png) as tmp:
            plot_run(res, tmp, title)
    for note in res.warnings:
        print(f"rfv sim: warning: {note}", file=sys.stderr)
    if out is not None:
        print(f"rfv sim: {len(res.t)} samples of {args.duration:g} s ({args.method}, {res.nfev} rhs calls, "
              f"{res.wall_s:.2f} s) -> {out}" + (f", {png}" if png else ""))
    return 0
