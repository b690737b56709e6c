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
        """A copy with some values changed (validated like a loaded file)."""
        new = dataclasses.replace(self, **changes)
        _check_values(dataclasses.asdict(new), "replace()")
        return new

    def without_dissipation(self) -> "Params":
        """The same vehicle with mu_rr = mu_visc = CD = 0 (a conservative system)."""
        return self.replace(mu_rr=0.0, mu_visc=0.0, CD=0.0)


KEYS: tuple[str, ...] = tuple(f.name for f in dataclasses.fields(Params))

# Strictly positive: masses, inertias, lengths, gravity, smoothing speed.
_POSITIVE = ("R", "L", "mB", "mW", "Ix", "Iy", "Iz", "Ixw", "Iyw", "g", "rr_eps")
# Dissipation coefficients: zero switches the effect off, negative would pump energy in.
_NON_NEGATIVE = ("mu_rr", "mu_visc", "CD")


def _check_values(values: dict, source: str) -> None:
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
    # Eq. 9: the inertia about G, I_b - mB h^2 on the x and y axes, must stay positive.
    for key in ("Ix", "Iy"):
        if values[key] - values["mB"] * values["h"] ** 2 <= 0:
            raise RfvError(
                f"{source}: parameter {key} must exceed mB*h^2 = {values['mB'] * values['h'] ** 2:.6g}"
                " (it is about b, Eq. 9)"
            )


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
