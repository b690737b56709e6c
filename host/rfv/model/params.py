"""Model parameter sets: loading and validation (docs/conventions.md, "Parameters").

A parameter set is a TOML table with exactly the keys of :data:`KEYS`, SI units. The built-in
sets ``set1`` and ``set2`` live next to this module in ``params/`` and carry a one-line source
comment per value (the paper's Table 1 is lost, so they are documented estimates).
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from dataclasses import dataclass
from pathlib import Path

from rfv.errors import RfvError

PARAMS_DIR = Path(__file__).with_name("params")
BUILTIN = ("set1", "set2")


@dataclass(frozen=True, slots=True)
class Params:
    """Physical parameters of the RFV (paper Sec. 2.2), SI units.

    R wheel radius [m]; L axle midpoint to wheel centre [m]; mB body mass [kg]; mW one wheel's
    mass [kg]; Ix Iy Iz principal moments of the body about point b in B [kg m^2]; Ixw Iyw wheel
    axial and diametral moments about its centre [kg m^2]; mu_rr rolling resistance coefficient
    [-]; mu_visc bearing viscous coefficient [N m s]; CD lumped quadratic drag [kg/m]; h centre of
    mass offset along z_B [m] (h < 0: below the axle); g gravity [m/s^2]; rr_eps rolling
    resistance tanh smoothing speed [m/s].
    """

    R: float
    L: float
    mB: float
    mW: float
    Ix: float
    Iy: float
    Iz: float
    Ixw: float
    Iyw: float
    mu_rr: float
    mu_visc: float
    CD: float
    h: float
    g: float
    rr_eps: float

    def replace(self, **changes: float) -> "Params":
        """A copy with some values changed: numbers, signs and Eq. 9 checked as in a loaded
        file, not the physical ranges and inequalities (`check_physical`), so that a test or a
        fit may explore sets no vehicle has."""
        new = dataclasses.replace(self, **changes)
        _check_values(dataclasses.asdict(new), "replace()", physical=False)
        return new

    def check_physical(self, source: str = "parameters") -> "Params":
        """This set if it passes every check of a loaded file (ranges, |h| < R, inertia
        triangle inequalities, wheel moments); else RfvError."""
        _check_values(dataclasses.asdict(self), source)
        return self

    def without_dissipation(self) -> "Params":
        """The same vehicle with mu_rr = mu_visc = CD = 0 (a conservative system)."""
        return self.replace(mu_rr=0.0, mu_visc=0.0, CD=0.0)


KEYS: tuple[str, ...] = tuple(f.name for f in dataclasses.fields(Params))

# Strictly positive: masses, inertias, lengths, gravity, smoothing speed.
_POSITIVE = ("R", "L", "mB", "mW", "Ix", "Iy", "Iz", "Ixw", "Iyw", "g", "rr_eps")
# Dissipation coefficients: zero switches the effect off, negative would pump energy in.
_NON_NEGATIVE = ("mu_rr", "mu_visc", "CD")
#: The range of each parameter this model is meant for (SI): a ground vehicle of the paper's
#: kind, from a palm-sized robot to a car, on any planet with a solid surface. Values outside
#: are refused: they are typos or unit mistakes (mm for m, g for kg), and at the extremes
#: (R = 1e-300 m, g = 1e300 m/s^2) the equations divide by zero or the integration never ends.
RANGES: dict[str, tuple[float, float, str]] = {
    "R": (1e-3, 10.0, "m"), "L": (1e-3, 10.0, "m"), "mB": (1e-3, 1e4, "kg"),
    "mW": (1e-4, 1e3, "kg"), "Ix": (1e-9, 1e5, "kg m^2"), "Iy": (1e-9, 1e5, "kg m^2"),
    "Iz": (1e-9, 1e5, "kg m^2"), "Ixw": (1e-10, 1e4, "kg m^2"), "Iyw": (1e-10, 1e4, "kg m^2"),
    "mu_rr": (0.0, 1.0, "-"), "mu_visc": (0.0, 1e3, "N m s"), "CD": (0.0, 1e3, "kg/m"),
    "h": (-10.0, 10.0, "m"), "g": (0.1, 100.0, "m/s^2"), "rr_eps": (1e-6, 10.0, "m/s"),
}
_REL = 1e-9  # relative slack of the inequalities below (a thin disc meets Ixw = 2 Iyw exactly)


def _check_values(values: dict, source: str, physical: bool = True) -> None:
    for key in KEYS:
        v = values[key]
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise RfvError(f"{source}: parameter {key} must be a number, got {v!r}")
        if not math.isfinite(v):
            raise RfvError(f"{source}: parameter {key} must be finite, got {v!r}")
    for key in _POSITIVE:
        if values[key] <= 0:
            raise RfvError(f"{source}: parameter {key} must be > 0, got {values[key]!r}")
    for key in _NON_NEGATIVE:
        if values[key] < 0:
            raise RfvError(f"{source}: parameter {key} must be >= 0, got {values[key]!r}")
    if not physical:
        for key in ("Ix", "Iy"):
            _check_eq9(values, key, source)
        return
    for key, (lo, hi, unit) in RANGES.items():
        if not lo <= values[key] <= hi:
            raise RfvError(f"{source}: parameter {key} = {values[key]!r} {unit} is outside the "
                           f"range of this model ({lo:g} to {hi:g} {unit})")
    for key in ("Ix", "Iy"):
        _check_eq9(values, key, source)
    _check_physical(values, source)


def _check_eq9(values: dict, key: str, source: str) -> None:
    # Eq. 9: the inertia about G, I_b - mB h^2 on the x and y axes, must stay positive.
    if values[key] - values["mB"] * values["h"] ** 2 <= 0:
        raise RfvError(
            f"{source}: parameter {key} must exceed mB*h^2 = {values['mB'] * values['h'] ** 2:.6g}"
            " (it is about b, Eq. 9)"
        )


def _check_physical(v: dict, source: str) -> None:
    """Inequalities every rigid body and wheel meets (conventions "Parameters")."""
    R, h, mB = v["R"], v["h"], v["mB"]
    # G must lie within the wheels' reach: |h| >= R puts it on or below the ground at alpha = 0
    # (h < 0) or lets the body touch the ground before it tips (h > 0).
    if abs(h) >= R:
        raise RfvError(f"{source}: |h| = {abs(h):g} m must be less than the wheel radius R = {R:g} m "
                       "(the centre of mass would be at or below the ground)")
    # Principal moments about G (Eq. 9: Ix, Iy are about b, Iz is unchanged by the shift along
    # z_B) satisfy the triangle inequalities I1 + I2 >= I3.
    ig = {"Ix": v["Ix"] - mB * h * h, "Iy": v["Iy"] - mB * h * h, "Iz": v["Iz"]}
    for a, b, c in (("Ix", "Iy", "Iz"), ("Iy", "Iz", "Ix"), ("Ix", "Iz", "Iy")):
        if ig[a] + ig[b] < ig[c] * (1 - _REL):
            raise RfvError(f"{source}: the body's moments of inertia about its centre of mass "
                           f"break the triangle inequality {a} + {b} >= {c} ({ig[a]:.6g} + "
                           f"{ig[b]:.6g} < {ig[c]:.6g} kg m^2; Ix, Iy about G = about b - mB h^2)")
    # A wheel is a body of revolution: axial <= 2 x diametral (equal for a flat disc), and its
    # mass lies within radius R, so axial <= mW R^2 (equal for a thin rim).
    if v["Ixw"] > 2 * v["Iyw"] * (1 + _REL):
        raise RfvError(f"{source}: wheel moments break Ixw <= 2 Iyw ({v['Ixw']:.6g} > "
                       f"2 x {v['Iyw']:.6g} kg m^2: axial at most twice diametral)")
    if v["Ixw"] > v["mW"] * R * R * (1 + _REL):
        raise RfvError(f"{source}: wheel axial moment Ixw = {v['Ixw']:.6g} kg m^2 exceeds mW R^2 = "
                       f"{v['mW'] * R * R:.6g} kg m^2 (a wheel's mass lies within its radius)")


def params_from_dict(values: dict, source: str = "parameters") -> Params:
    """Validate a mapping with exactly the keys of KEYS and build Params."""
    missing = [k for k in KEYS if k not in values]
    if missing:
        raise RfvError(f"{source}: missing parameter {missing[0]}" + (f" (and {len(missing) - 1} more)" if len(missing) > 1 else ""))
    unknown = [k for k in values if k not in KEYS]
    if unknown:
        raise RfvError(f"{source}: unknown parameter {unknown[0]}")
    _check_values(values, source)
    return Params(**{k: float(values[k]) for k in KEYS})


def load_params(name: str | Path) -> Params:
    """Load ``"set1"``, ``"set2"`` or a TOML file path; raise RfvError naming the bad key or file."""
    if isinstance(name, str) and name in BUILTIN:
        path = PARAMS_DIR / f"{name}.toml"
    else:
        path = Path(name)
    try:
        text = path.read_bytes()
    except FileNotFoundError:
        raise RfvError(f"{path}: no such parameter file (built-ins: {', '.join(BUILTIN)})") from None
    except IsADirectoryError:
        raise RfvError(f"{path}: is a directory, not a parameter file") from None
    except OSError as exc:
        raise RfvError(f"{path}: cannot read parameter file: {exc.strerror}") from None
    try:
        data = tomllib.loads(text.decode("utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise RfvError(f"{path}: not a TOML file ({str(exc).splitlines()[0]})") from None
    return params_from_dict(data, str(path))
