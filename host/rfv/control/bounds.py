"""Coefficient bounds: a TOML table per coefficient, ``[coefficients.NAME]`` with ``value``,
``lower``, ``upper`` (SI) and ``unit``. Two kinds of NAME are read:

* a key of rfv.model.params.Params (host/rfv/control/bounds.toml); keys not listed are exact;
* the coefficients of the equations of motion that ``rfv identify`` writes to coefficients.toml
  (docs/identify.md: m_y, Ix, mBh, J_y, J_z, dI, mBgh, M_rr, mu_visc, CD). They are turned into
  parameter bounds with the parameter set the file was identified for: Ix, mu_visc, CD directly;
  h = mBh / mB; Iy = J_y - J0, Iz = J_z - J0 (J0 = 2 mW L^2 + 2 Iyw + 2 Ixw L^2 / R^2, the exact
  part); mu_rr = M_rr / (R (mB + 2 mW) g / 2). m_y is exact (masses and geometry are measured),
  and dI and mBgh follow from Iy, Iz and h (every corner of those lies within the file's dI and
  mBgh bounds or widens them, so the gains stay conservative).
"""

from __future__ import annotations

import itertools
import random
from dataclasses import dataclass
from pathlib import Path

from rfv.errors import RfvError
from rfv.tomlfile import read_toml
from rfv.model.params import KEYS, Params

DEFAULT_BOUNDS = Path(__file__).with_name("bounds.toml")


@dataclass(frozen=True)
class Bound:
    name: str
    value: float
    lower: float
    upper: float
    unit: str


IDENTIFY_NAMES = ("m_y", "Ix", "mBh", "J_y", "J_z", "dI", "mBgh", "M_rr", "mu_visc", "CD")


def parameter_bounds(coefficients: dict, p: Params, source: str = "coefficients") -> dict[str, Bound]:
    """Parameter bounds from ``rfv identify``'s coefficient tables (see the module docstring)."""
    missing = [n for n in ("Ix", "mBh", "J_y", "J_z", "M_rr", "mu_visc", "CD") if n not in coefficients]
    if missing:
        raise RfvError(f"{source}: coefficients.{missing[0]} missing")
    J0 = 2.0 * p.mW * p.L ** 2 + 2.0 * p.Iyw + 2.0 * p.Ixw * p.L ** 2 / p.R ** 2
    rr = p.R * (p.mB + 2.0 * p.mW) * p.g / 2.0
    conv = {"Ix": ("Ix", lambda v: v), "h": ("mBh", lambda v: v / p.mB), "Iy": ("J_y", lambda v: v - J0),
            "Iz": ("J_z", lambda v: v - J0), "mu_rr": ("M_rr", lambda v: v / rr),
            "mu_visc": ("mu_visc", lambda v: v), "CD": ("CD", lambda v: v)}
    units = {"Ix": "kg m^2", "h": "m", "Iy": "kg m^2", "Iz": "kg m^2", "mu_rr": "", "mu_visc": "N m s", "CD": "kg/m"}
    out = {}
    for key, (name, f) in conv.items():
        c = coefficients[name]
        lo, val, hi = f(c.lower), f(c.value), f(c.upper)
        if key in ("mu_rr", "mu_visc", "CD"):
            lo = max(lo, 0.0)
        out[key] = Bound(key, val, lo, hi, units[key])
    return out


def load_bounds(path: str | Path = DEFAULT_BOUNDS, params: Params | None = None) -> dict[str, Bound]:
    """The parameter bounds of a file (either kind; ``rfv identify``'s needs ``params``, the set it
    was identified for)."""
    path = Path(path)
    data = read_toml(path, "bounds file")
    table = data.get("coefficients")
    if not isinstance(table, dict) or not table:
        raise RfvError(f"{path}: no [coefficients.NAME] tables")
    out = {}
    ident = any(n in table for n in ("mBh", "J_y", "J_z", "M_rr", "m_y"))
    for name, t in table.items():
        if name not in (IDENTIFY_NAMES if ident else KEYS):
            raise RfvError(f"{path}: coefficients.{name}: not a model parameter")
        try:
            b = Bound(name, float(t["value"]), float(t["lower"]), float(t["upper"]), str(t.get("unit", "")))
        except (KeyError, TypeError, ValueError):
            raise RfvError(f"{path}: coefficients.{name}: needs numbers value, lower, upper") from None
        if not b.lower <= b.value <= b.upper:
            raise RfvError(f"{path}: coefficients.{name}: needs lower <= value <= upper")
        out[name] = b
    if ident:
        if params is None:
            raise RfvError(f"{path}: coefficient bounds of rfv identify need the parameter set they were identified for")
        return parameter_bounds(out, params, str(path))
    return out


def check_nominal(bounds: dict[str, Bound], p: Params, source: str = "bounds") -> None:
    """The bounds' values must be the parameter set's (the controller is designed for both)."""
    for b in bounds.values():
        if abs(getattr(p, b.name) - b.value) > 1e-12 * max(1.0, abs(b.value)):
            raise RfvError(f"{source}: coefficients.{b.name}.value {b.value} differs from the parameter set's {getattr(p, b.name)}")


def corners(bounds: dict[str, Bound]) -> list[dict[str, float]]:
    """Every combination of the coefficients at their lower or upper bound (2^n)."""
    names = sorted(bounds)
    return [dict(zip(names, c)) for c in itertools.product(*[(bounds[n].lower, bounds[n].upper) for n in names])]


def sample_corners(bounds: dict[str, Bound], n: int, seed: int) -> list[dict[str, float]]:
    """n distinct corners drawn with a seeded generator (for runs that cannot afford all)."""
    all_c = corners(bounds)
    return random.Random(seed).sample(all_c, min(n, len(all_c)))


def perturbed(p: Params, corner: dict[str, float]) -> Params:
    return p.replace(**corner)
