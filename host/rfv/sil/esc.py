"""Simulated ESCs and rotors of the closed loop: the board's four ESC pulse widths (what TIM1
CH1-CH4 put out, rfv_core_get_control) turn into the body inputs of the model (Eq. 5) that
rfv.sil.plant integrates.

Per rotor k: the ESC commands the speed w_cmd = w_max (pulse - 1000 us) / 1000 us (the airframe's
ESC map, rfv.control.airframe); the motor follows with a first-order lag,
w(t) = w_cmd + (w(t0) - w_cmd) exp(-(t - t0) / tau) after a new pulse at t0 (exact for a pulse held
constant, which it is between ticks); thrust T = kT w^2 along z_B at r_k, reaction torque
-spin_k kQ w^2 about z_B. The body wrench is then the airframe's effectiveness matrix times T.
The plant samples :meth:`Rotors.body_inputs` at every RK4 sub-step.
"""

from __future__ import annotations

import math

from rfv.control.airframe import Airframe, load_airframe


class Rotors:
    def __init__(self, airframe: Airframe | None = None, kT_scale: float = 1.0):
        af = airframe if airframe is not None else load_airframe()
        self.af = af
        self.kT = af.kT * kT_scale  # the real propellers may differ from the airframe file's
        self.kQ = af.kQ * kT_scale
        self.t0 = 0.0
        self.w0 = [0.0] * 4
        self.w_cmd = [0.0] * 4
        self.pulses = [1000] * 4

    def speeds(self, t: float) -> list[float]:
        """Rotor speeds [rad/s] at board time t [s] (t >= the last command's time)."""
        f = math.exp(-(t - self.t0) / self.af.tau)
        return [c + (w - c) * f for w, c in zip(self.w0, self.w_cmd)]

    def command(self, pulses, t: float) -> None:
        """New pulse widths [us] from the board at time t [s]."""
        self.w0 = self.speeds(t)
        self.t0 = t
        self.pulses = [int(p) for p in pulses]
        self.w_cmd = [self.af.speed_command(p) for p in self.pulses]

    def thrusts(self, t: float) -> list[float]:
        return [self.kT * w * w for w in self.speeds(t)]

    def body_inputs(self, t: float) -> tuple[float, float, float, float]:
        """(FzB [N], MxB, MyB, MzB [N m]) at time t: Eq. 5 inputs of the four rotors."""
        af = self.af
        w2 = [w * w for w in self.speeds(t)]
        T = [self.kT * v for v in w2]
        FzB = T[0] + T[1] + T[2] + T[3]
        MxB = sum(y * f for y, f in zip(af.y, T))
        MyB = -sum(x * f for x, f in zip(af.x, T))
        MzB = -sum(s * self.kQ * v for s, v in zip(af.spin, w2))
        return FzB, MxB, MyB, MzB
