"""Scenarios of the simulated board: initial conditions, inputs, parameters, duration.

* ``yaw-kick`` (paper Sec. 5.2): the state right after a manual moment about z_F -- non-zero
  alpha, alpha_dot and sigma_dot -- then free decay with zero inputs (as the paper's simulations
  start from the measured initial conditions). set1.
* ``gyroscopic`` (Sec. 5.4): set2 (h = -0.002 m), upside down (alpha = pi - 0.3 rad) and
  spinning (sigma_dot = 12 rad/s): alpha oscillates about pi (3 to 4 cycles) for ~4.7 s (gyroscopic term
  1/2 (Iz - Iy) sigma_dot^2 sin 2 alpha of Eq. 56) and falls to 0 (2 pi) once sigma_dot has
  decayed below the critical rate sqrt(mB g |h| / (Iz - Iy)) ~ 1.6 rad/s.
* ``straight-roll``: rolling straight ahead at 1 m/s with a small pitch oscillation, no yaw.
* ``lift-off``: at rest, a thrust ramp from 0 to 1.25 x weight between 0.2 s and 0.4 s, held
  until 0.5 s, then down to 0.6 x weight by 0.55 s (the vehicle drops back); a yaw moment
  proportional to thrust (0.03 m x FzB, a rotor drag-torque imbalance) spins it up. The wheels
  leave the ground when Eq. 37's normal force reaches zero; in the air the yaw moment spins the
  body while the free wheels keep their rates, so Eq. 62's odometric yaw rate departs from the
  gyro's -- the firmware's contact test sees the lift-off -- and touch-down restores it.
* ``closed-loop``: at rest, the inputs come from simulated ESCs and rotors driven by the
  firmware's ESC pulses (rfv.sil.esc); the board stays disarmed until a host arms it
  (`rfv drive`, docs/control.md).

Each scenario's initial conditions may be overridden with the ``rfv sim`` options.

:meth:`Scenario.board_config` is the one place where a scenario becomes the simulated board's
:class:`rfv.sil.board.BoardConfig`: its parameters, initial state, body inputs (computed for the
parameters actually used), firmware overrides and name always go together.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field
from typing import Callable

from rfv.errors import RfvError
from rfv.model.params import Params, load_params
from rfv.sil.board import BoardConfig

INITIAL_KEYS = ("sigma0", "sigma_dot0", "alpha0", "alpha_dot0", "v0")  # what Scenario.s0 overrides


@dataclass(frozen=True)
class Scenario:
    name: str
    doc: str
    params: str  # built-in parameter set
    sigma0: float = 0.0
    sigma_dot0: float = 0.0
    alpha0: float = 0.0
    alpha_dot0: float = 0.0
    v0: float = 0.0
    duration: float = 10.0
    body_inputs: Callable | None = None  # (t, weight [N]) -> (FzB, MxB, MyB, MzB)
    firmware: dict = field(default_factory=dict)
    rotors: bool = False  # closed loop: the firmware's ESC pulses drive simulated rotors

    def s0(self, **override) -> list[float]:
        """The initial state (in rfv.model.dynamics.STATE_NAMES order) with ``override`` of the initial
        conditions sigma0, sigma_dot0, alpha0, alpha_dot0 [rad, rad/s] and v0 [m/s]; None values
        keep the scenario's."""
        v = {k: getattr(self, k) for k in INITIAL_KEYS}
        unknown = sorted(set(override) - set(INITIAL_KEYS))
        if unknown:
            raise RfvError(f"unknown initial condition {', '.join(unknown)} (one of {', '.join(INITIAL_KEYS)})")
        v.update({k: x for k, x in override.items() if x is not None})
        return [0.0, 0.0, v["sigma0"], v["alpha0"], 0.0, 0.0, v["v0"], v["sigma_dot0"], v["alpha_dot0"]]

    def inputs_for(self, params):
        """t -> (FzB, MxB, MyB, MzB) for these parameters, or None (zero inputs). The scenarios'
        input functions are module-level, so the result pickles (the physics child process of
        ``parallel_physics`` receives it)."""
        if self.body_inputs is None:
            return None
        weight = (params.mB + 2 * params.mW) * params.g
        return functools.partial(self.body_inputs, weight=weight)

    def board_config(self, params: str | Params | None = None, *, initial: dict | None = None,
                     firmware: dict | None = None, meta: dict | None = None, **board) -> BoardConfig:
        """The simulated board's configuration for a run of this scenario.

        ``params``: a built-in set name or file path (``load_params``), a ``Params``, or None for the
        scenario's own set. ``initial``: overrides of the initial conditions (``s0``'s keywords,
        None values ignored). ``firmware``: rfv_config overrides on top of the scenario's.
        ``meta``: tick-file metadata on top of the scenario and parameter names. Every other
        keyword is a :class:`BoardConfig` field (seed, xbee, faults, tickfile, ...).
        """
        for key in ("s0", "body_inputs", "scenario"):
            if key in board:
                raise TypeError(f"board_config() sets {key} from the scenario; do not pass it")
        p = params if isinstance(params, Params) else load_params(params or self.params)
        label = params if isinstance(params, str) else (self.params if params is None else "custom")
        if self.rotors and "rotors" not in board:
            from rfv.sil.esc import Rotors
            board["rotors"] = Rotors()
        return BoardConfig(params=p, s0=self.s0(**(initial or {})), body_inputs=self.inputs_for(p),
                           firmware={**self.firmware, **(firmware or {})}, scenario=self.name,
                           meta={"scenario": self.name, "params": label, **(meta or {})}, **board)


def _ramp(t: float, t0: float, t1: float, v0: float, v1: float) -> float:
    if t <= t0:
        return v0
    if t >= t1:
        return v1
    return v0 + (v1 - v0) * (t - t0) / (t1 - t0)


LIFTOFF_YAW_ARM = 0.03  # [m]: yaw moment per newton of thrust


def liftoff_inputs(t: float, weight: float):
    if t < 0.5:
        f = _ramp(t, 0.2, 0.4, 0.0, 1.25 * weight)
    else:
        f = _ramp(t, 0.5, 0.55, 1.25 * weight, 0.6 * weight)
    return (f, 0.0, 0.0, LIFTOFF_YAW_ARM * f)


SCENARIOS = {s.name: s for s in (
    Scenario("yaw-kick", "Sec. 5.2 open-loop excitation: a yaw kick, then free decay", "set1",
             sigma_dot0=5.0, alpha0=0.5, alpha_dot0=2.0, duration=10.0),
    Scenario("gyroscopic", "Sec. 5.4 upside down and spinning, set2: gyroscopic stabilisation, then the fall",
             "set2", sigma_dot0=12.0, alpha0=math.pi - 0.3, duration=8.0),
    Scenario("straight-roll", "rolling straight at 1 m/s with a small pitch oscillation", "set1",
             alpha0=0.1, v0=1.0, duration=5.0),
    Scenario("lift-off", "thrust ramp above the weight: the wheels leave the ground and touch down", "set1",
             duration=1.5, body_inputs=liftoff_inputs),
    Scenario("closed-loop", "at rest, simulated rotors on the firmware's ESC pulses: arm and drive it with rfv drive",
             "set1", duration=60.0, rotors=True),
)}


def get(name: str) -> Scenario:
    try:
        return SCENARIOS[name]
    except KeyError:
        raise RfvError(f"unknown scenario {name!r} (choose from {', '.join(SCENARIOS)})") from None


def params_for(scenario: Scenario, params: str | None):
    return load_params(params if params else scenario.params)
