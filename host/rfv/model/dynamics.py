"""Closed-form equations of motion of the rolling RFV (paper Secs. 2.2-2.6, 5.1): the ONE numerical
module of the model. ``derivation.py`` re-derives every expression here symbolically and the tests
hold the two against each other.

Conventions (docs/conventions.md): I is z-up; F is yawed by sigma about z_I; B is F
pitched by alpha about x_F (x_B = x_F = wheel axle, y_F forward, z_B thrust axis). Wheel p
(p = 1 at +L x_B, p = 2 at -L x_B) turns by theta_p about +x_B relative to B. G is at h z_B.

State (SI, radians)::

    s = [x, y, sigma, alpha, theta1, theta2, yF_dot, sigma_dot, alpha_dot]

x, y: position of the axle midpoint b in I [m]; yF_dot: forward speed of b along y_F [m/s].
Everything is plain ``math`` on floats: the simulated board evaluates the equations ~1e5 times per
second. They are written out once, in :func:`rolling_equations`, on the parameter-only
sub-expressions (:class:`RollingConstants`), built once per Params value and memoised
(:func:`rolling_terms` binds them, :func:`rolling_constants`); :func:`rhs`, :func:`wheel_rates`,
:func:`normal_force`, :func:`reduced_mass`, :func:`energy`, :func:`constraint_forces` and
``simulate.rk4_step``/``rk4_steps`` all evaluate it.

Derived quantities used below (Eq. 18-19 with r_bG^B = [0, 0, h], reduced by Eq. 27 and 63):

    T = 1/2 m_y yF_dot^2 - mB h cos(alpha) yF_dot alpha_dot + 1/2 Ix alpha_dot^2 + 1/2 J_sigma(alpha) sigma_dot^2
    m_y       = mB + 2 mW + 2 Ixw / R^2                                     (translational + wheel spin)
    J_sigma   = Iy sin^2 alpha + Iz cos^2 alpha + 2 mW L^2 + 2 Iyw + 2 Ixw L^2 / R^2
"""

from __future__ import annotations

import math
from math import cos, sin, tanh
from typing import NamedTuple

from rfv.model.params import Params

STATE_NAMES = ("x", "y", "sigma", "alpha", "theta1", "theta2", "yF_dot", "sigma_dot", "alpha_dot")
STATE_UNITS = ("m", "m", "rad", "rad", "rad", "rad", "m/s", "rad/s", "rad/s")


class Inputs(NamedTuple):
    """Control inputs resolved in F (paper Eq. 48) plus the body thrust.

    FyF [N]: force on b along y_F. MxF, MyF, MzF [N m]: moments on the body resolved in F.
    FzB [N]: thrust along z_B; in the terrestrial model it only unloads the wheels (Eq. 37).
    FyF and FzB are independent inputs here (the paper's Eq. 48 treats FyF as a free input, Sec. 3);
    :func:`inputs_from_body` gives the consistent set for a body-frame input F^B (Eq. 5).
    MyF is taken by the ground (it tries to roll the vehicle sideways) and does not enter Eqs. 54-56.
    """

    FyF: float = 0.0
    MxF: float = 0.0
    MyF: float = 0.0
    MzF: float = 0.0
    FzB: float = 0.0


ZERO_INPUTS = Inputs()


def inputs_from_body(FzB: float, MxB: float, MyB: float, MzB: float, alpha: float) -> Inputs:
    """F-frame inputs (Eq. 48) from the body inputs F^B = [FzB, MxB, MyB, MzB] (Eq. 5) at pitch alpha.

    Thrust along z_B = [0, -sin a, cos a] in F gives FyF = -FzB sin a (and FzF = FzB cos a, which
    enters the normal force, Eq. 37); moments rotate with C_FB = Cx(alpha)^T.
    """
    sa, ca = math.sin(alpha), math.cos(alpha)
    return Inputs(FyF=-FzB * sa, MxF=MxB, MyF=ca * MyB - sa * MzB, MzF=sa * MyB + ca * MzB, FzB=FzB)


class RollingConstants(NamedTuple):
    """The parameter-only sub-expressions of the rolling equations (SI), computed once per Params by
    :func:`rolling_constants`; the function of :func:`rolling_terms` evaluates the equations from them."""

    R: float        # wheel radius [m]
    L: float        # half track [m]
    W: float        # (mB + 2 mW) g [N], Eq. 37
    muR: float      # mu_rr R [m], Eq. 36 (times F_N)
    mu_visc: float  # bearing damping [N m s], Eq. 39
    rr_eps: float   # tanh smoothing speed [m/s], Eq. 36
    CD: float       # drag coefficient [kg/m], Eq. 41
    mBh: float      # mB h [kg m], Eq. 53 (k = mB h cos alpha)
    m_y: float      # mB + 2 mW + 2 Ixw / R^2 [kg], Eq. 53
    J0: float       # 2 mW L^2 + 2 Iyw + 2 Ixw L^2 / R^2 [kg m^2], Eq. 53 (J_sigma's constant part)
    Iy: float
    Iz: float
    Ix: float       # [kg m^2]
    dI: float       # Iz - Iy [kg m^2], Eqs. 55-56
    mBgh: float     # mB g h [N m], Eq. 56


def _rolling_constants(p: Params) -> RollingConstants:
    R, L = p.R, p.L
    return RollingConstants(
        R=R, L=L, W=(p.mB + 2.0 * p.mW) * p.g, muR=p.mu_rr * R, mu_visc=p.mu_visc, rr_eps=p.rr_eps,
        CD=p.CD, mBh=p.mB * p.h, m_y=p.mB + 2.0 * p.mW + 2.0 * p.Ixw / (R * R),
        J0=2.0 * p.mW * L * L + 2.0 * p.Iyw + 2.0 * p.Ixw * L * L / (R * R),
        Iy=p.Iy, Iz=p.Iz, Ix=p.Ix, dI=p.Iz - p.Iy, mBgh=p.mB * p.g * p.h)


class _Rolling(NamedTuple):
    constants: RollingConstants
    terms: object  # the function returned by rolling_terms(p)


_MEMO: dict = {}
_LAST: tuple = (None, None)


def _rolling(p: Params) -> _Rolling:
    """Memo per Params value (the last one by identity, a pointer comparison: rhs looks it up on
    every call)."""
    global _LAST
    last = _LAST
    if last[0] is p:
        return last[1]
    r = _MEMO.get(p)
    if r is None:
        if len(_MEMO) > 64:  # parameter sweeps: keep the memo small
            _MEMO.clear()
        c = _rolling_constants(p)
        r = _MEMO[p] = _Rolling(c, _make_terms(c))
    _LAST = (p, r)
    return r


def rolling_constants(p: Params) -> RollingConstants:
    """:class:`RollingConstants` of p, computed once per Params value."""
    return _rolling(p).constants


def rolling_terms(p: Params):
    """``terms(sigma, alpha, v, ds, da, FyF=0, MxF=0, MzF=0, FzB=0) -> tuple``: the rolling
    equations with the constants of p bound (built once per Params value, see _make_terms)."""
    return _rolling(p).terms


def _make_terms(c: RollingConstants):
    """``terms(sigma, alpha, v, ds, da, FyF=0, MxF=0, MzF=0, FzB=0)``: :func:`rolling_equations`
    with the constants c bound (everything else in this module and ``simulate.rk4_step``/
    ``rk4_steps`` evaluate the equations through it)."""
    eqs = rolling_equations

    def terms(sigma: float, alpha: float, v: float, ds: float, da: float,
              FyF: float = 0.0, MxF: float = 0.0, MzF: float = 0.0, FzB: float = 0.0) -> tuple:
        return eqs(c, sigma, alpha, v, ds, da, FyF, MxF, MzF, FzB)

    return terms


def rolling_equations(c, sigma: float, alpha: float, v: float, ds: float, da: float,
                      FyF: float, MxF: float, MzF: float, FzB: float) -> tuple:
    """THE rolling equations, written out once, on the constants c (a :class:`RollingConstants`
    or any 15-tuple in its order). Plain arithmetic and ``math`` on floats, so that the same
    function is also compiled as it stands for the batch simulator (``rfv.model.fast``, numba).

    sigma, alpha [rad]; v = yF_dot [m/s]; ds = sigma_dot, da = alpha_dot [rad/s]; the F-frame
    inputs [N, N m] (MyF does not enter, see Inputs). Returns (x_dot, y_dot [m/s], theta1_dot,
    theta2_dot [rad/s], yF_ddot [m/s^2], sigma_ddot, alpha_ddot [rad/s^2], F_N [N] per wheel
    (Eq. 37), M1, M2 [N m] wheel moments about x_B (Eqs. 35-39), J_sigma [kg m^2], k [kg m] (Eq. 53)).
    """
    R, L, W, muR, mu_visc, rr_eps, CD, mBh, m_y, J0, Iy, Iz, Ix, dI, mBgh = c
    sa, ca = sin(alpha), cos(alpha)
    s2a = 2.0 * sa * ca

    FN = (W - FzB * ca) * 0.5                         # Eq. 37: ((mB + 2 mW) g - FzB cos alpha) / 2, >= 0
    if FN < 0.0:
        FN = 0.0
    v1 = v + L * ds                                   # forward speed of wheel 1's centre [m/s]
    v2 = v - L * ds                                   # forward speed of wheel 2's centre [m/s]
    th1 = -v1 / R - da                                # Eq. 63 (rows 2-3 of Eq. 28):
    th2 = -v2 / R - da                                #   yF_dot = -R (alpha_dot + theta_p_dot) -/+ L sigma_dot
    k_rr = muR * FN                                   # Eq. 36: |M_rr,p| = mu_rr R F_Np
    # Eqs. 35-39: rolling resistance opposes the wheel's rolling (spin rate -v_p/R), sign smoothed
    # by tanh (Eq. 36), plus bearing damping -mu_visc theta_p_dot (Eq. 39): moments about x_B [N m]
    M1 = k_rr * tanh(v1 / rr_eps) - mu_visc * th1
    M2 = k_rr * tanh(v2 / rr_eps) - mu_visc * th2

    # Eq. 52: dissipation terms (generalised nonconservative forces on yF, sigma, alpha)
    D_y = -CD * abs(v) * v - (M1 + M2) / R            # Eq. 41 drag + wheel moments through Eq. 28
    D_sigma = -L * (M1 - M2) / R                      # differential wheel moments yaw the vehicle
    D_alpha = mu_visc * (th1 + th2)                   # bearing reaction on B (Eq. 38)

    mhs = mBh * sa
    J_s = Iy * sa * sa + Iz * ca * ca + J0            # Eq. 53: yaw inertia J_sigma(alpha)
    k = mBh * ca                                      # Eq. 53: yF <-> alpha coupling mB h cos(alpha)

    f_y = FyF - mhs * (da * da + ds * ds) + D_y                       # Eq. 54 numerator terms
    f_s = MzF + dI * s2a * da * ds + mhs * ds * v + D_sigma          # Eq. 55
    f_a = MxF + mBgh * sa - 0.5 * dI * s2a * ds * ds + D_alpha       # Eq. 56

    det = m_y * Ix - k * k                            # Eq. 53: determinant of the yF/alpha block
    return (-sin(sigma) * v, cos(sigma) * v,          # Eq. 27: d(r_ib)/dt = C_FI^T [0, yF_dot, 0]
            th1, th2,
            (Ix * f_y + k * f_a) / det,               # Eq. 54
            f_s / J_s,                                # Eq. 55
            (m_y * f_a + k * f_y) / det,              # Eq. 56
            FN, M1, M2, J_s, k)


def _terms(s, p: Params, u: Inputs | None) -> tuple:
    f = _rolling(p).terms
    if u is None:
        return f(s[2], s[3], s[6], s[7], s[8])
    return f(s[2], s[3], s[6], s[7], s[8], u.FyF, u.MxF, u.MzF, u.FzB)


def normal_force(s, p: Params, u: Inputs | None = None) -> float:
    """Normal force on each wheel [N], Eq. 37 (equal split): max(0, ((mB + 2 mW) g - FzB cos alpha) / 2)."""
    return _terms(s, p, u)[7]


def wheel_rates(s, p: Params) -> tuple[float, float]:
    """(theta1_dot, theta2_dot) [rad/s] from the rolling constraints, Eq. 63 (rows 2-3 of Eq. 28):
    yF_dot = -R (alpha_dot + theta_p_dot) -/+ L sigma_dot  (upper sign wheel 1)."""
    r = _terms(s, p, None)
    return r[2], r[3]


def reduced_mass(alpha: float, p: Params) -> tuple[float, float, float]:
    """(m_y [kg], J_sigma [kg m^2], k [kg m]) of Eq. 53: the reduced mass matrix of Eqs. 54-56 is
    [[m_y, 0, -k], [0, J_sigma, 0], [-k, 0, Ix]] acting on [yF_dd, sigma_dd, alpha_dd], k = mB h cos(alpha)."""
    r = _rolling(p)
    t = r.terms(0.0, alpha, 0.0, 0.0, 0.0)
    return r.constants.m_y, t[10], t[11]


def rhs(t, s, p: Params, u: Inputs | None = None) -> list[float]:
    """ds/dt [SI] for the state s at time t (t unused: inputs are passed in u).

    Eq. 27 (lateral no slip) and Eq. 63 give the kinematics; Eqs. 53-56 the accelerations
    (:func:`rolling_terms`). Returns a new list of 9 floats.
    """
    xd, yd, th1, th2, ydd, sdd, add, _, _, _, _, _ = _terms(s, p, u)
    return [xd, yd, s[7], s[8], th1, th2, ydd, sdd, add]


def energy(s, p: Params) -> float:
    """Total mechanical energy T + V [J] (Eq. 18 kinetic, gravity potential of Eq. 33 with zero at
    the axle height): V = mB g h cos(alpha)."""
    alpha, v, ds, da = s[3], s[6], s[7], s[8]
    m_y, J_s, k = reduced_mass(alpha, p)
    T = 0.5 * m_y * v * v - k * v * da + 0.5 * p.Ix * da * da + 0.5 * J_s * ds * ds   # Eq. 18 reduced
    return T + p.mB * p.g * p.h * math.cos(alpha)


class ConstraintForces(NamedTuple):
    """Ground reaction forces on the wheels [N] resolved in F (the Lagrange multipliers, Eq. 29).

    lateral: total force along x_F on both wheels (Eq. 26 no lateral slip; one multiplier for
    both wheels, so only the sum is determined). long1, long2: friction force along y_F at wheel
    1, 2 (rolling without slip, Eq. 28 rows 2-3). normal1, normal2: normal force on wheel 1, 2
    (multipliers of the z and roll-gamma normal constraints, Sec. 2.4; negative means the model's
    contact assumption is violated: the wheel would lift). normal: their sum. normal_eq37: the
    per-wheel equal-split estimate of Eq. 37 that the rolling resistance uses.
    """

    lateral: float
    long1: float
    long2: float
    normal1: float
    normal2: float
    normal: float
    normal_eq37: float


def constraint_forces(s, p: Params, u: Inputs | None = None) -> ConstraintForces:
    """The multipliers of Eq. 29 (solved with Eqs. 20, 31 and 42) as wheel forces, see ConstraintForces."""
    if u is None:
        u = ZERO_INPUTS
    alpha, v, ds, da = s[3], s[6], s[7], s[8]
    _, _, _, _, ydd, sdd, add, FN, M1, M2, _, _ = _terms(s, p, u)
    sa, ca = math.sin(alpha), math.cos(alpha)
    mB, h, R, L = p.mB, p.h, p.R, p.L
    mt = mB + 2.0 * p.mW
    # x_F equation: d/dt(dT/dw) - sigma_dot dT/dv = lambda_1 (w = lateral speed of b, held at 0)
    lateral = mB * h * (2.0 * ca * da * ds + sa * sdd) - mt * v * ds
    # theta_p equations: Ixw (alpha_dd + theta_p_dd) = Q_theta_p + R lambda_p, Eq. 63 differentiated
    long1 = (-p.Ixw * (ydd + L * sdd) / R - M1) / R
    long2 = (-p.Ixw * (ydd - L * sdd) / R - M2) / R
    # z equation: vertical balance with the acceleration of G, z_G = R + h cos(alpha)
    normal = mt * p.g - u.FzB * ca - mB * h * (sa * add + ca * da * da)
    # gamma (roll about y_F through b) equation: body and wheel gyroscopic moments, the roll
    # input MyF and the lateral force acting R below b are balanced by L (N1 - N2)
    dI = p.Iy - p.Iz
    roll = (da * ds * (p.Ix + dI * (ca * ca - sa * sa)) + dI * sa * ca * sdd
            - 2.0 * p.Ixw * ds * v / R - mB * h * ca * ds * v - u.MyF)
    diff = -(roll + R * lateral) / L
    return ConstraintForces(lateral, long1, long2, 0.5 * (normal + diff), 0.5 * (normal - diff), normal, FN)
