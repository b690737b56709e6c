"""Airframe of the RFV (rotor positions, spin directions, thrust and torque coefficients, ESC map)
and its control-allocation matrix, as PX4 does it: the body wrench [FzB, MxB, MyB, MzB] (Eq. 5)
is B @ T for the rotor thrusts T, and the allocation takes T = pinv(B) @ wrench.

Rotor k at r_k = [x_k, y_k, 0] in B with thrust T_k along z_B: moment r_k x T_k z_B =
[y_k T_k, -x_k T_k, 0]; its reaction torque -spin_k (kQ / kT) T_k about z_B (a counter-clockwise
rotor, spin = +1, turns the body clockwise). ESC map: rotor speed w = w_max u for the command
u = (pulse - 1000 us) / 1000 us in [0, 1]; T = kT w^2.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from rfv.errors import RfvError
from rfv.tomlfile import read_toml

DEFAULT_AIRFRAME = Path(__file__).with_name("airframe.toml")
PULSE_MIN_US = 1000
PULSE_MAX_US = 2000


@dataclass(frozen=True)
class Airframe:
    x: tuple[float, float, float, float]  # rotor positions along x_B [m]
    y: tuple[float, float, float, float]  # along y_B [m]
    spin: tuple[int, int, int, int]       # +1 counter-clockwise about +z_B, -1 clockwise
    kT: float                             # thrust coefficient [N/(rad/s)^2]
    kQ: float                             # torque coefficient [N m/(rad/s)^2]
    w_max: float                          # rotor speed at full command [rad/s]
    tau: float                            # motor time constant [s]
    thrust_rate_max: float                # rotor thrust slew limit [N/s]

    @property
    def thrust_max(self) -> float:
        """Thrust of one rotor at full command [N]."""
        return self.kT * self.w_max ** 2

    def effectiveness(self) -> np.ndarray:
        """B (4x4): [FzB, MxB, MyB, MzB] = B @ T."""
        cq = self.kQ / self.kT
        return np.array([[1.0] * 4, list(self.y), [-v for v in self.x], [-s * cq for s in self.spin]])

    def allocation(self) -> np.ndarray:
        """pinv(B) (4x4): T = pinv(B) @ [FzB, MxB, MyB, MzB]."""
        return np.linalg.pinv(self.effectiveness())

    def pulse_us(self, thrust: float) -> int:
        """ESC pulse [us] for a rotor thrust [N] (the firmware's map, rounded to 1 us)."""
        t = min(max(thrust, 0.0), self.thrust_max)
        return PULSE_MIN_US + int(math.floor(1000.0 * math.sqrt(t / self.kT) / self.w_max + 0.5))

    def speed_command(self, pulse_us: float) -> float:
        """Rotor speed [rad/s] an ESC settles at for a pulse [us] (1000 us and below: stopped)."""
        u = (min(max(pulse_us, PULSE_MIN_US), PULSE_MAX_US) - PULSE_MIN_US) / 1000.0
        return u * self.w_max


def load_airframe(path: str | Path = DEFAULT_AIRFRAME) -> Airframe:
    path = Path(path)
    data = read_toml(path, "airframe file")
    rotors = data.get("rotor", [])
    if len(rotors) != 4:
        raise RfvError(f"{path}: needs exactly 4 [[rotor]] tables, found {len(rotors)}")
    for k in ("kT", "kQ", "w_max", "tau", "thrust_rate_max"):
        v = data.get(k)
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not v > 0:
            raise RfvError(f"{path}: {k} must be a number > 0, got {v!r}")
    for i, r in enumerate(rotors, 1):
        if r.get("spin") not in (1, -1):
            raise RfvError(f"{path}: rotor {i}: spin must be 1 or -1")
        for k in ("x", "y"):
            if isinstance(r.get(k), bool) or not isinstance(r.get(k), (int, float)):
                raise RfvError(f"{path}: rotor {i}: {k} must be a number")
    af = Airframe(tuple(float(r["x"]) for r in rotors), tuple(float(r["y"]) for r in rotors),
                  tuple(int(r["spin"]) for r in rotors), float(data["kT"]), float(data["kQ"]),
                  float(data["w_max"]), float(data["tau"]), float(data["thrust_rate_max"]))
    if np.linalg.matrix_rank(af.effectiveness()) < 4:
        raise RfvError(f"{path}: the rotors cannot produce every wrench (allocation matrix rank < 4)")
    return af
