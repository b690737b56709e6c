"""Sliding-mode gains from the coefficient bounds (paper Sec. 6.1: the model provides the bounds a
robust controller needs).

The firmware commands, for desired accelerations a_des of the flat outputs z = [yF_dot, sigma,
alpha] (second derivative for sigma and alpha, first for yF_dot), the Eq. 57 inputs of its nominal
model: u = M_nom(alpha) (a_des - a0_nom), where M is the reduced mass matrix of Eq. 53 (order yF,
sigma, alpha: [[m_y, 0, -k], [0, J_sigma, 0], [-k, 0, Ix]]) and a0 the accelerations of Eqs. 54-56
with zero F-frame inputs. The true vehicle then has

    a - a_des = (a0_true - a0_nom) + E (a_des - a0_nom),   E = M_true^-1 M_nom - I,

so with F_i = max |a0_true - a0_nom|_i and E_max,ij = max |E_ij| over every corner of the bounds
and the operating envelope, the switching gain

    K_i = (F_i + sum_j E_max,ij |a_des,j - a0_nom,j| + eta_i) / (1 - sum_j E_max,ij)

makes s_i s_i' <= -eta_i |s_i| outside the boundary layer (Slotine and Li, Applied Nonlinear
Control, Sec. 7.2, with the gain margin of the cross terms taken on the row sum). The firmware
evaluates K_i every tick from F and E_max (firmware/core/src/controller.cpp).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

from rfv.control.bounds import Bound, corners, perturbed
from rfv.model.dynamics import reduced_mass, rolling_terms
from rfv.model.params import Params


@dataclass(frozen=True)
class SlidingGains:
    F: tuple[float, float, float]                    # [m/s^2, rad/s^2, rad/s^2]
    E: tuple[tuple[float, float, float], ...]        # 3x3, dimensionless


def mass_matrix(p: Params, alpha: float) -> np.ndarray:
    """Eq. 53 reduced mass matrix in the order (yF, sigma, alpha)."""
    m_y, J_s, k = reduced_mass(alpha, p)
    return np.array([[m_y, 0.0, -k], [0.0, J_s, 0.0], [-k, 0.0, p.Ix]])


def free_accelerations(p: Params, alpha: float, v: float, ds: float, da: float, FzB: float) -> tuple:
    """a0 of Eqs. 54-56 with zero F-frame inputs (thrust FzB only unloads the wheels, Eq. 37)."""
    r = rolling_terms(p)(0.0, alpha, v, ds, da, 0.0, 0.0, 0.0, FzB)
    return r[4], r[5], r[6]


def sliding_gains(p: Params, bounds: dict[str, Bound], envelope, FzB_max: float, points: int = 5) -> SlidingGains:
    """F and E_max over every corner of the bounds and a grid of the envelope
    (|yF_dot| <= v, |sigma_dot| <= r, |alpha| <= a, |alpha_dot| <= w; FzB in [0, FzB_max])."""
    vmax, rmax, amax, wmax = envelope
    grid = [np.linspace(-vmax, vmax, points), np.linspace(-rmax, rmax, points),
            np.linspace(-amax, amax, points), np.linspace(-wmax, wmax, points), (0.0, FzB_max)]
    pts = list(itertools.product(*grid))
    nominal = np.array([free_accelerations(p, a, v, ds, da, fz) for v, ds, a, da, fz in pts])
    F = np.zeros(3)
    E = np.zeros((3, 3))
    alphas = grid[2]
    m_nom = [mass_matrix(p, a) for a in alphas]
    for c in corners(bounds):
        q = perturbed(p, c)
        true = np.array([free_accelerations(q, a, v, ds, da, fz) for v, ds, a, da, fz in pts])
        F = np.maximum(F, np.abs(true - nominal).max(axis=0))
        for a, mn in zip(alphas, m_nom):
            E = np.maximum(E, np.abs(np.linalg.solve(mass_matrix(q, a), mn) - np.eye(3)))
    return SlidingGains(tuple(float(v) for v in F), tuple(tuple(float(v) for v in row) for row in E))
