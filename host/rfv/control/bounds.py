"""Coefficient bounds: a TOML table per coefficient, ``[coefficients.NAME]`` with ``value``,
``lower``, ``upper`` (SI) and ``unit``, as ``rfv identify`` writes them. NAME is a key of
rfv.model.params.Params; coefficients not listed are exact."""

from __future__ import annotations

import itertools
import random
import tomllib
from dataclasses import dataclass
from pathlib import Path

from rfv.errors import RfvError
from rfv.model.params import KEYS, Params

DEFAULT_BOUNDS = Path(__file__).with_name("bounds.toml")


@dataclass(frozen=True)
class Bound:
    name: str
    value: float
    lower: float
    upper: float
    unit: str


def load_bounds(path: str | Path = DEFAULT_BOUNDS) -> dict[str, Bound]:
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise RfvError(f"{path}: no such bounds file") from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise RfvError(f"{path}: not a TOML file ({str(exc).splitlines()[0]})") from None
    table = data.get("coefficients")
    if not isinstance(table, dict) or not table:
        raise RfvError(f"{path}: no [coefficients.NAME] tables")
    out = {}
    for name, t in table.items():
        if name not in KEYS:
            raise RfvError(f"{path}: coefficients.{name}: not a model parameter")
        try:
            b = Bound(name, float(t["value"]), float(t["lower"]), float(t["upper"]), str(t.get("unit", "")))
        except (KeyError, TypeError, ValueError):
            raise RfvError(f"{path}: coefficients.{name}: needs numbers value, lower, upper") from None
        if not b.lower <= b.value <= b.upper:
            raise RfvError(f"{path}: coefficients.{name}: needs lower <= value <= upper")
        out[name] = b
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
