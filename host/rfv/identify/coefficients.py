"""Coefficients of the rolling equations of motion (Eqs. 53-56) and their bounds, as a controller
reads them (paper Sec. 6.1: the structure of each nonlinearity is known, its coefficient is not;
a sliding-mode controller needs a bound on each).

Each coefficient is a function of the parameters (rfv.model.params.KEYS). Its value and bounds
follow from the identified parameters and their covariance by the delta method (first-order
propagation through the coefficient's gradient, computed by central differences):
``lower, upper = value -/+ k * sigma`` with ``k`` the file's ``coverage_sigma``. Coefficients
that depend on a parameter the data could not determine take that parameter's prior range
instead (``identifiable = false``). The file format is documented in docs/identify.md.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import numpy as np

from rfv.errors import RfvError
from rfv.tomlfile import read_toml
from rfv.model.params import KEYS, Params

FORMAT_VERSION = 1


@dataclass(frozen=True)
class Coefficient:
    name: str
    unit: str
    expr: str  # in the parameter names of rfv.model.params (TOML keys), '^' for powers
    term: str  # where it enters the equations of motion
    of: Callable[[Params], float]


def _J0(p: Params) -> float:
    return 2.0 * p.mW * p.L ** 2 + 2.0 * p.Iyw + 2.0 * p.Ixw * p.L ** 2 / p.R ** 2


COEFFICIENTS: tuple[Coefficient, ...] = (
    Coefficient("m_y", "kg", "mB + 2*mW + 2*Ixw/R^2",
                "yF_ddot entry of the reduced mass matrix (Eq. 53)",
                lambda p: p.mB + 2.0 * p.mW + 2.0 * p.Ixw / p.R ** 2),
    Coefficient("Ix", "kg m^2", "Ix", "alpha_ddot entry of the reduced mass matrix (Eq. 53)",
                lambda p: p.Ix),
    Coefficient("mBh", "kg m", "mB*h",
                "coupling k = mB h cos(alpha) of the mass matrix (Eq. 53); -mB h sin(alpha) (alpha_dot^2 + "
                "sigma_dot^2) in Eq. 54; mB h sin(alpha) sigma_dot yF_dot in Eq. 55",
                lambda p: p.mB * p.h),
    Coefficient("J_y", "kg m^2", "Iy + 2*mW*L^2 + 2*Iyw + 2*Ixw*L^2/R^2",
                "J_sigma(alpha) = J_y sin^2(alpha) + J_z cos^2(alpha) (Eq. 53, Eq. 55)",
                lambda p: p.Iy + _J0(p)),
    Coefficient("J_z", "kg m^2", "Iz + 2*mW*L^2 + 2*Iyw + 2*Ixw*L^2/R^2",
                "J_sigma(alpha) = J_y sin^2(alpha) + J_z cos^2(alpha) (Eq. 53, Eq. 55)",
                lambda p: p.Iz + _J0(p)),
    Coefficient("dI", "kg m^2", "Iz - Iy",
                "gyroscopic terms (Iz - Iy) sin(2 alpha) alpha_dot sigma_dot (Eq. 55) and "
                "-1/2 (Iz - Iy) sin(2 alpha) sigma_dot^2 (Eq. 56)",
                lambda p: p.Iz - p.Iy),
    Coefficient("mBgh", "N m", "mB*g*h", "gravity moment mB g h sin(alpha) (Eq. 56)",
                lambda p: p.mB * p.g * p.h),
    Coefficient("M_rr", "N m", "mu_rr*R*(mB + 2*mW)*g/2",
                "rolling-resistance moment per wheel at zero thrust, mu_rr R F_N (Eqs. 36-37)",
                lambda p: p.mu_rr * p.R * (p.mB + 2.0 * p.mW) * p.g / 2.0),
    Coefficient("mu_visc", "N m s", "mu_visc", "bearing damping -mu_visc theta_p_dot (Eq. 39)",
                lambda p: p.mu_visc),
    Coefficient("CD", "kg/m", "CD", "aerodynamic drag -CD |yF_dot| yF_dot (Eq. 41)",
                lambda p: p.CD),
)
NAMES = tuple(c.name for c in COEFFICIENTS)


@dataclass
class Bound:
    name: str
    value: float
    lower: float
    upper: float
    unit: str
    expr: str
    term: str
    sigma: float  # one standard error [unit]; nan where not identifiable
    identifiable: bool
    depends_on: tuple[str, ...]  # parameters it depends on (by its gradient)


def _grad(coef: Coefficient, p: Params, keys) -> np.ndarray:
    g = np.zeros(len(keys))
    for i, k in enumerate(keys):
        v = getattr(p, k)
        d = 1e-6 * max(abs(v), 1e-9)
        up = coef.of(_with(p, k, v + d))
        dn = coef.of(_with(p, k, v - d))
        g[i] = (up - dn) / (2.0 * d)
    return g


def _with(p: Params, key: str, value: float) -> Params:
    # no validation here: a central difference may step just outside the valid range
    import dataclasses
    return dataclasses.replace(p, **{key: value})


def coefficient_bounds(p: Params, fitted: list[str], cov: np.ndarray | None, not_identifiable: list[str],
                       prior: dict[str, tuple[float, float]], coverage_sigma: float = 3.0) -> list[Bound]:
    """Bounds of every coefficient at the parameters p.

    fitted: the estimated parameters (order of cov's rows); cov: their covariance (SI^2), None if
    none was estimated; not_identifiable: fitted parameters the data could not determine (their
    rows in cov are ignored); prior: key -> (lower, upper) taken for those. Parameters neither
    fitted nor not identifiable are held at their values (measured)."""
    out = []
    ident = [k for k in fitted if k not in not_identifiable]
    idx = [fitted.index(k) for k in ident]
    C = cov[np.ix_(idx, idx)] if (cov is not None and idx) else np.zeros((0, 0))
    for coef in COEFFICIENTS:
        value = float(coef.of(p))
        all_keys = [k for k in KEYS if abs(_grad(coef, p, [k])[0]) > 0.0]
        bad = [k for k in all_keys if k in not_identifiable]
        g = _grad(coef, p, ident) if ident else np.zeros(0)
        var = float(g @ C @ g) if ident else 0.0
        sigma = math.sqrt(max(var, 0.0))
        lower, upper = value - coverage_sigma * sigma, value + coverage_sigma * sigma
        if bad:
            # the prior range of each undetermined parameter, combined by interval arithmetic on
            # the corners (every coefficient above is monotonic in each parameter)
            corners = [value]
            for k in bad:
                lo, hi = prior[k]
                corners += [coef.of(_with(p, k, lo)), coef.of(_with(p, k, hi))]
            lower = min(lower, min(corners) - coverage_sigma * sigma)
            upper = max(upper, max(corners) + coverage_sigma * sigma)
            sigma = float("nan")
        out.append(Bound(coef.name, value, float(lower), float(upper), coef.unit, coef.expr, coef.term,
                         sigma, not bad, tuple(all_keys)))
    return out


def _toml_float(v: float) -> str:
    if math.isnan(v):
        return "nan"
    if math.isinf(v):
        return "inf" if v > 0 else "-inf"
    return repr(float(v))


def _toml_str(s: str) -> str:
    return '"' + s.replace("\\", "\\\\").replace('"', '\\"') + '"'


def format_coefficients(bounds: list[Bound], coverage_sigma: float, source: str) -> str:
    """The coefficients TOML (docs/identify.md)."""
    lines = ["# Coefficients of the rolling equations of motion (Eqs. 53-56) with bounds, written by",
             "# rfv identify; format: docs/identify.md. SI units.",
             f"format = {FORMAT_VERSION}",
             f"coverage_sigma = {_toml_float(coverage_sigma)}",
             f"source = {_toml_str(source)}", ""]
    for b in bounds:
        lines += [f"[coefficients.{b.name}]",
                  f"value = {_toml_float(b.value)}",
                  f"lower = {_toml_float(b.lower)}",
                  f"upper = {_toml_float(b.upper)}",
                  f"sigma = {_toml_float(b.sigma)}",
                  f"unit = {_toml_str(b.unit)}",
                  f"expr = {_toml_str(b.expr)}",
                  f"identifiable = {'true' if b.identifiable else 'false'}",
                  f"term = {_toml_str(b.term)}", ""]
    return "\n".join(lines)


def write_coefficients(path: str | Path, bounds: list[Bound], coverage_sigma: float, source: str) -> None:
    Path(path).write_text(format_coefficients(bounds, coverage_sigma, source), encoding="utf-8")


def load_coefficients(path: str | Path) -> dict[str, dict]:
    """Read a coefficients TOML: name -> {"value", "lower", "upper", "sigma", "unit", "expr",
    "identifiable", "term"}. Raises RfvError naming the file and what is wrong (missing table or
    key, lower > value or value > upper, unknown format version)."""
    path = Path(path)
    data = read_toml(path, "coefficients file")
    if data.get("format") != FORMAT_VERSION:
        raise RfvError(f"{path}: coefficients format {data.get('format')!r}, this version reads {FORMAT_VERSION}")
    table = data.get("coefficients")
    if not isinstance(table, dict):
        raise RfvError(f"{path}: no [coefficients.NAME] tables")
    out = {}
    for name in NAMES:
        c = table.get(name)
        if not isinstance(c, dict):
            raise RfvError(f"{path}: missing [coefficients.{name}]")
        for key in ("value", "lower", "upper"):
            v = c.get(key)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or math.isnan(v):
                raise RfvError(f"{path}: coefficients.{name}.{key} must be a number, got {v!r}")
        if not (c["lower"] <= c["value"] <= c["upper"]):
            raise RfvError(f"{path}: coefficients.{name}: need lower <= value <= upper, got "
                           f"{c['lower']!r} {c['value']!r} {c['upper']!r}")
        out[name] = {"value": float(c["value"]), "lower": float(c["lower"]), "upper": float(c["upper"]),
                     "sigma": float(c.get("sigma", float("nan"))), "unit": str(c.get("unit", "")),
                     "expr": str(c.get("expr", "")), "identifiable": bool(c.get("identifiable", True)),
                     "term": str(c.get("term", ""))}
    return out
