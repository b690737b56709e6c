"""The controller design in one object: the parameter set the firmware's model uses, the
airframe, the coefficient bounds, the controller values (controller.toml) and the sliding-mode
gains derived from them. rfv.control.constants writes it into the firmware; tests and the
simulated board read the same object, so both sides use one set of numbers."""

from __future__ import annotations

import functools
import tomllib
from dataclasses import dataclass
from pathlib import Path

from rfv.control.airframe import DEFAULT_AIRFRAME, Airframe, load_airframe
from rfv.control.bounds import DEFAULT_BOUNDS, Bound, check_nominal, load_bounds
from rfv.control.gains import SlidingGains, sliding_gains
from rfv.errors import RfvError
from rfv.model.params import Params, load_params

DEFAULT_CONTROLLER = Path(__file__).with_name("controller.toml")
DEFAULT_PARAMS = "set1"


@dataclass(frozen=True)
class ControllerValues:
    lam: tuple[float, float, float]
    phi: tuple[float, float, float]
    eta: tuple[float, float, float]
    integral_max: float
    pitch_eps: float
    unload_share: float
    ref_limits: tuple[float, ...]  # yF_dot, yF_ddot, sigma_dot, sigma_ddot, alpha, alpha_dot, alpha_ddot
    envelope: tuple[float, float, float, float]
    link_timeout: float
    ramp_time: float
    ins_timeout: float


def load_controller(path: str | Path = DEFAULT_CONTROLLER) -> ControllerValues:
    path = Path(path)
    try:
        d = tomllib.loads(path.read_text(encoding="utf-8"))
        s = d["safety"]
        v = ControllerValues(tuple(map(float, d["lambda"])), tuple(map(float, d["phi"])), tuple(map(float, d["eta"])),
                             float(d["integral_max"]), float(d["pitch_eps"]), float(d["unload_share"]),
                             tuple(map(float, d["ref_limits"])), tuple(map(float, d["envelope"])),
                             float(s["link_timeout"]), float(s["ramp_time"]), float(s["ins_timeout"]))
    except FileNotFoundError:
        raise RfvError(f"{path}: no such controller file") from None
    except (tomllib.TOMLDecodeError, KeyError, TypeError, ValueError) as exc:
        raise RfvError(f"{path}: bad controller file ({exc})") from None
    if len(v.lam) != 3 or len(v.phi) != 3 or len(v.eta) != 3 or len(v.ref_limits) != 7 or len(v.envelope) != 4:
        raise RfvError(f"{path}: lambda, phi, eta need 3 values, ref_limits 7, envelope 4")
    if min(v.lam + v.phi + v.eta) <= 0 or not 0 < v.unload_share < 1:
        raise RfvError(f"{path}: lambda, phi, eta must be > 0 and unload_share in (0, 1)")
    return v


@dataclass(frozen=True)
class Design:
    params: Params
    airframe: Airframe
    bounds: dict[str, Bound]
    ctl: ControllerValues
    gains: SlidingGains

    @property
    def weight(self) -> float:
        """(mB + 2 mW) g [N], the normal load the thrust may unload (Eq. 37)."""
        p = self.params
        return (p.mB + 2.0 * p.mW) * p.g

    @property
    def thrust_max(self) -> float:
        """Largest FzB the controller commands [N]: the wheels keep (1 - unload_share) of their load."""
        return min(self.ctl.unload_share * self.weight, 4.0 * self.airframe.thrust_max)


def make_design(params: str | Path = DEFAULT_PARAMS, airframe: str | Path = DEFAULT_AIRFRAME,
                bounds: str | Path = DEFAULT_BOUNDS, controller: str | Path = DEFAULT_CONTROLLER) -> Design:
    p = load_params(params)
    b = load_bounds(bounds, p)
    check_nominal(b, p, str(bounds))
    af = load_airframe(airframe)
    ctl = load_controller(controller)
    d0 = Design(p, af, b, ctl, SlidingGains((0.0,) * 3, ((0.0,) * 3,) * 3))
    return Design(p, af, b, ctl, sliding_gains(p, b, ctl.envelope, d0.thrust_max, points=3))


@functools.lru_cache(maxsize=1)
def default_design() -> Design:
    return make_design()
