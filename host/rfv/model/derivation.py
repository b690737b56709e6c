"""Symbolic derivation of the RFV rolling equations of motion with sympy, step by step as the paper
does it (Secs. 2.2-2.6, 5.1), under the conventions of docs/conventions.md.

Run ``python -m rfv.model.derivation`` to print the results. :func:`derive` returns a
:class:`Derivation` with every intermediate object; it is computed once per process (~10 s).

Steps (paper equation numbers):
  Eqs. 1-2, 6   rotations C_IF = Cz(sigma), C_FB = Cx(alpha) (passive) and omega_IB^B from
                [omega]x = -dC/dt C^T.
  Eqs. 8-19     Jacobians J_ib,D^B, J_IB,R^B (Eq. 12), G by the transport theorem (Eqs. 10, 13),
                I_G by the parallel-axis theorem (Eq. 9), mass matrices M_B (Eq. 15) and M_Wp
                (Eqs. 16-17), M = M_B + M_W1 + M_W2 and T = 1/2 qdot^T M qdot (Eqs. 18-19, r_bG = [0,0,h]).
  Eq. 20        Euler-Lagrange left-hand side: M qdd + sum_jk (dM_nj/dq_k - 1/2 dM_jk/dq_n) qd_j qd_k.
  Eqs. 21-28    velocity of the wheel material point at the contact, resolved in F (Eq. 24-25);
                rows: lateral (identical for both wheels, Eq. 26), rolling, normal; A = df/dq (Eq. 28).
  Eqs. 29-31    multipliers: A^T lambda; auxiliary equations A qdd + dA/dt qd = 0.
  Eqs. 32-42    generalised forces of gravity, control, rolling resistance, viscous damping, drag.
  Eqs. 43-56    the six Lagrange equations and the three auxiliary ones are reduced to the
                three-dimensional constrained subspace qd = G(q) u, u = [yF_dot, sigma_dot, alpha_dot]
                (G from Eq. 27 and Eq. 63): G^T(M qdd + c - Q) = 0 eliminates lambda exactly
                (G^T A^T = 0), giving the 3x3 system for [yF_dd, sigma_dd, alpha_dd] (Eqs. 49-56).
  Eq. 63        wheel rates from rows 2-3 of Eq. 28.
  multipliers   lambda = (A A^T)^-1 A (M qdd + c - Q) on the solution. With the z coordinate
                (Sec. 2.4: "inclusion of the z-position ... permits calculation of the total normal
                force") and the roll gamma about y_F (held at 0 by the second wheel's normal
                constraint) the multipliers include each wheel's normal force.

The derivation keeps z and gamma throughout (q8 = [x, y, z, sigma, gamma, alpha, theta1, theta2],
constraints z_dot -/+ L gamma_dot = 0, evaluated at gamma = 0 after differentiation); the paper's
6-coordinate objects (M of Eq. 18, df/dq of Eq. 28) are the submatrices ``M6``, ``A6``. The reduced
equations (Eqs. 54-56) do not depend on the augmentation (the paper notes this for z).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import sympy as sp

# ---------------------------------------------------------------------------------------------
# Symbols
t = sp.Symbol("t", real=True)
x, y, z, sigma, gamma, alpha, th1, th2 = sp.symbols("x y z sigma gamma alpha theta1 theta2", real=True)
xd, yd, zd, sd, gd, ad, th1d, th2d = sp.symbols("xd yd zd sigma_d gamma_d alpha_d theta1_d theta2_d", real=True)
xdd, ydd, zdd, sdd, gdd, add, th1dd, th2dd = sp.symbols(
    "xdd ydd zdd sigma_dd gamma_dd alpha_dd theta1_dd theta2_dd", real=True)
vF, vFd = sp.symbols("yF_d yF_dd", real=True)  # yF_dot, yF_ddot
R, L, mB, mW, Ix, Iy, Iz, Ixw, Iyw, mu_rr, mu_visc, CD, h, g, rr_eps = sp.symbols(
    "R L mB mW Ix Iy Iz Ixw Iyw mu_rr mu_visc CD h g rr_eps", real=True)
FyF, MxF, MyF, MzF, FzB = sp.symbols("FyF MxF MyF MzF FzB", real=True)
PARAM_SYMBOLS = (R, L, mB, mW, Ix, Iy, Iz, Ixw, Iyw, mu_rr, mu_visc, CD, h, g, rr_eps)
INPUT_SYMBOLS = (FyF, MxF, MyF, MzF, FzB)

q = sp.Matrix([x, y, z, sigma, gamma, alpha, th1, th2])
qd = sp.Matrix([xd, yd, zd, sd, gd, ad, th1d, th2d])
qdd = sp.Matrix([xdd, ydd, zdd, sdd, gdd, add, th1dd, th2dd])
IDX6 = [0, 1, 3, 5, 6, 7]  # the paper's q = [x, y, sigma, alpha, theta1, theta2] (Eq. 3)


def ddt(expr):
    """Total time derivative (observer in I) by the chain rule through q and qd."""
    if isinstance(expr, sp.MatrixBase):
        return expr.applyfunc(ddt)
    return sum((sp.diff(expr, a) * b for a, b in zip(list(q) + list(qd), list(qd) + list(qdd))), sp.Integer(0))


def skew(a):
    """[a]x, the skew-symmetric matrix with [a]x b = a x b (Sec. 2.1)."""
    return sp.Matrix([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])


def Cz(a):
    return sp.Matrix([[sp.cos(a), sp.sin(a), 0], [-sp.sin(a), sp.cos(a), 0], [0, 0, 1]])


def Cy(a):
    return sp.Matrix([[sp.cos(a), 0, -sp.sin(a)], [0, 1, 0], [sp.sin(a), 0, sp.cos(a)]])


def Cx(a):
    return sp.Matrix([[1, 0, 0], [0, sp.cos(a), sp.sin(a)], [0, -sp.sin(a), sp.cos(a)]])


def _ts(m):
    return m.applyfunc(lambda e: sp.trigsimp(sp.expand(e)))


def _tsm(m):
    """Cheap exact simplification of a mass matrix (expand, cos^2 = 1 - sin^2)."""
    return m.applyfunc(_pythagoras)


def _pythagoras(e):
    """Cheap exact simplification: expand and use cos^2 = 1 - sin^2 for sigma and alpha."""
    e = sp.expand(e)
    for a in (sigma, gamma, alpha):
        e = sp.expand(e.subs(sp.cos(a) ** 2, 1 - sp.sin(a) ** 2))
    return e


@dataclass
class Derivation:
    C_IB: sp.Matrix          # Eq. 1 (passive, r^B = C_IB r^I)
    C_IF: sp.Matrix          # Eq. 2
    omega_B: sp.Matrix       # Eq. 6
    J_ibD: sp.Matrix         # Eq. 12 (3 x 8)
    J_IBR: sp.Matrix         # Eq. 12
    J_iGD: sp.Matrix         # Eq. 13
    I_G: sp.Matrix           # Eq. 9
    M_B: sp.Matrix           # Eq. 15
    M_W: tuple               # Eq. 17 (M_W1, M_W2)
    M: sp.Matrix             # Eqs. 18-19 (8 x 8 with z and gamma)
    T: sp.Expr               # Eq. 18
    lhs: sp.Matrix           # Eq. 20
    J_icF: tuple             # Eq. 25, contact point Jacobians in F, one per wheel (3 x 8, gamma = 0)
    A: sp.Matrix             # Eq. 28 plus the two normal rows (5 x 8), at gamma = 0
    aux: sp.Matrix           # Eq. 31: A qdd + dA/dt qd
    Q_parts: dict            # Eqs. 33-41
    Q: sp.Matrix             # Eq. 42
    G: sp.Matrix             # qd = G u (Eqs. 27, 63), u = [yF_dot, sigma_dot, alpha_dot]
    wheel_rates: tuple       # Eq. 63
    M_red: sp.Matrix         # 3x3 reduced mass matrix (left side of Eqs. 54-56)
    f_red: sp.Matrix         # right side of Eqs. 54-56 (control + coupling + dissipation)
    accel: sp.Matrix         # [yF_dd, sigma_dd, alpha_dd] (Eqs. 54-56 solved)
    multipliers: sp.Matrix   # [lateral, rolling 1, rolling 2, normal 1, normal 2] forces (Eq. 29)
    energy: sp.Expr          # T + V on the constrained subspace

    @property
    def M6(self) -> sp.Matrix:
        """The paper's 6 x 6 mass matrix (Eq. 18) for q = [x, y, sigma, alpha, theta1, theta2]."""
        return self.M.extract(IDX6, IDX6).subs(gamma, 0)

    @property
    def A6(self) -> sp.Matrix:
        """The paper's 3 x 6 constraint matrix df/dq of Eq. 28."""
        return self.A.extract([0, 1, 2], IDX6)


def _state_subs(G):
    """Substitutions from (q, qd) to the reduced state on the constraint subspace."""
    u = sp.Matrix([vF, sd, ad])
    qd_u = G * u
    return {qd[i]: qd_u[i] for i in range(7) if qd[i] not in (sd, ad)}


@functools.lru_cache(maxsize=1)
def derive() -> Derivation:
    """Run the whole derivation (cached for the process)."""
    ex, ey, ez = sp.eye(3).col(0), sp.eye(3).col(1), sp.eye(3).col(2)
    # Eqs. 1-2: I -> F (yaw sigma about z_I), F -> B (pitch alpha about x_F); passive matrices.
    # The roll gamma about y_F (conventions: z(sigma), y(gamma), x(alpha)) is kept as a coordinate
    # only to obtain the per-wheel normal forces as multipliers; it is 0 on the flat ground.
    C_IF = Cz(sigma)
    C_FB = Cx(alpha) * Cy(gamma)
    C_IB = C_FB * C_IF
    # Eq. 6: [omega_IB^B]x = -dC_IB/dt C_IB^T
    W = _ts(-ddt(C_IB) * C_IB.T)
    omega_B = sp.Matrix([W[2, 1], W[0, 2], W[1, 0]])
    # Eq. 12: Jacobians of v_b^B and omega_IB^B with respect to qd
    r_ib_I = sp.Matrix([x, y, z])              # z = R on the ground (Eq. 3 text: r_ib^I = [x y R])
    v_b_B = C_IB * ddt(r_ib_I)
    J_ibD = v_b_B.jacobian(qd)
    J_IBR = omega_B.jacobian(qd)
    # Eq. 13: transport theorem, G at r_bG^B = [0, 0, h] (Eq. 19)
    r_bG = sp.Matrix([0, 0, h])
    J_iGD = J_ibD - skew(r_bG) * J_IBR
    # Eq. 9: parallel axis theorem, I_G = I_b + mB [r]x [r]x
    I_b = sp.diag(Ix, Iy, Iz)
    I_G = I_b + mB * skew(r_bG) * skew(r_bG)
    # Eq. 15: body mass matrix
    M_B = _tsm(mB * J_iGD.T * J_iGD + J_IBR.T * I_G * J_IBR)
    # Eqs. 16-17: wheels, centres at +-L x_B, turning by theta_p about x_B relative to B
    I_w = sp.diag(Ixw, Iyw, Iyw)
    M_W, J_iwD, J_IWR = [], [], []
    for sign, th_d in ((1, th1d), (-1, th2d)):
        Jw_D = J_ibD - skew(sign * L * ex) * J_IBR
        Jw_R = J_IBR + ex * sp.Matrix([th_d]).jacobian(qd)   # omega_IWp = omega_IB + theta_p_dot x_B
        J_iwD.append(Jw_D)
        J_IWR.append(Jw_R)
        M_W.append(_tsm(mW * Jw_D.T * Jw_D + Jw_R.T * I_w * Jw_R))
    # Eq. 18
    M = _tsm(M_B + M_W[0] + M_W[1])
    T = sp.expand((qd.T * M * qd)[0, 0] / 2)
    # Eq. 20: d/dt dT/dqd_n - dT/dq_n for a quadratic form in qd
    n = len(q)
    lhs = M * qdd
    cor = sp.zeros(n, 1)
    for i in range(n):
        acc = 0
        for j in range(n):
            for k in range(n):
                c = sp.diff(M[i, j], q[k]) - sp.diff(M[j, k], q[i]) / 2
                if c != 0:
                    acc += c * qd[j] * qd[k]
        cor[i] = acc
    g0 = {gamma: 0, gd: 0, gdd: 0}                       # flat ground from here on
    lhs = (lhs + cor).subs(g0)
    # Eqs. 21-25: contact point velocity of the wheel material point (transport theorem), in F
    J_icF = []
    for p_ in range(2):
        r_wc_B = C_IB * sp.Matrix([0, 0, -R])  # cp is R straight below the wheel centre
        J_icB = J_iwD[p_] - skew(r_wc_B) * J_IWR[p_]
        J_icF.append(_ts((C_FB.T * J_icB).subs(gamma, 0)))
    # Eq. 26: the lateral rows are identical; Eq. 28: lateral, rolling 1, rolling 2, and the two
    # normal rows (z_dot -/+ L gamma_dot) that the z and gamma coordinates make nontrivial (Sec. 2.4)
    assert sp.simplify(J_icF[0][0, :] - J_icF[1][0, :]) == sp.zeros(1, n)
    A = sp.Matrix.vstack(J_icF[0][0, :], J_icF[0][1, :], J_icF[1][1, :], J_icF[0][2, :], J_icF[1][2, :])
    # Eq. 31: auxiliary equations
    aux = A * qdd + ddt(A) * qd
    # Eqs. 32-42: generalised forces
    v_b_F = C_IF * ddt(r_ib_I)
    yF_dot_expr = v_b_F[1]
    Q_grav = (J_iGD.T * (C_IB * sp.Matrix([0, 0, -mB * g]))
              + sum((J_iwD[p_].T * (C_IB * sp.Matrix([0, 0, -mW * g])) for p_ in range(2)), sp.zeros(n, 1)))
    # Eq. 34 with the F-frame inputs of Eq. 48: thrust at b with F components [0, FyF, FzB cos alpha],
    # moments M^B = C_FB M^F
    J_ibD_F = C_FB.T * J_ibD
    J_IBR_F = C_FB.T * J_IBR
    Q_control = J_ibD_F.T * sp.Matrix([0, FyF, FzB * sp.cos(alpha)]) + J_IBR_F.T * sp.Matrix([MxF, MyF, MzF])
    # Eq. 37: normal force per wheel (equal split)
    FN = sp.Max(0, ((mB + 2 * mW) * g - FzB * sp.cos(alpha)) / 2)
    Q_rr = sp.zeros(n, 1)
    Q_visc = sp.zeros(n, 1)
    for p_, th_d in ((0, th1d), (1, th2d)):
        v_p = _ts(C_FB.T * J_iwD[p_] * qd)[1]          # forward speed of wheel p's centre
        M_rr = mu_rr * R * FN * sp.tanh(v_p / rr_eps)   # Eq. 36 (opposes the rolling -v_p / R)
        Q_rr += J_IWR[p_].T * sp.Matrix([M_rr, 0, 0])   # Eq. 35
        M_visc = -mu_visc * th_d                        # Eq. 39
        Q_visc += (J_IWR[p_] - J_IBR).T * sp.Matrix([M_visc, 0, 0])  # Eq. 38: on W_p, reaction on B
    F_drag_F = sp.Matrix([0, -CD * sp.Abs(yF_dot_expr) * yF_dot_expr, 0])  # Eq. 41
    Q_drag = J_ibD_F.T * F_drag_F                        # Eq. 40
    Q_parts = {"grav": _ts(Q_grav.subs(g0)), "control": _ts(Q_control.subs(g0)), "rr": Q_rr.subs(g0),
               "visc": Q_visc.subs(g0), "drag": Q_drag.subs(g0)}
    Q = (Q_grav + Q_control + Q_rr + Q_visc + Q_drag).subs(g0)   # Eq. 42
    # Constrained subspace: solve A qd = 0 with yF_dot = -sin(s) xd + cos(s) yd for the dependent rates
    sol = sp.solve(list(A * qd) + [yF_dot_expr - vF], [xd, yd, zd, gd, th1d, th2d], dict=True)[0]
    sol = {k: sp.trigsimp(v) for k, v in sol.items()}
    u = sp.Matrix([vF, sd, ad])
    qd_u = sp.Matrix([sol.get(s_, s_) for s_ in qd])
    G = qd_u.jacobian(u)
    wheel_rates = (sol[th1d], sol[th2d])                 # Eq. 63
    # qdd on the subspace: G ud + dG/dt u
    ud = sp.Matrix([vFd, sdd, add])
    Gdot = sp.zeros(n, 3)
    for k in range(n):
        Gdot += sp.diff(G, q[k]) * qd_u[k]
    Gdot_u = Gdot * u
    qdd_u = G * ud + Gdot_u
    sub = {**{qd[i]: qd_u[i] for i in range(n)}, **{qdd[i]: qdd_u[i] for i in range(n)}}
    resid = (lhs - Q).subs(sub)                          # = A^T lambda (Eq. 29)
    proj = G.T * resid                                   # G^T A^T = 0 eliminates lambda
    M_red = _ts(proj.jacobian(ud))
    f_red = -proj.subs({vFd: 0, sdd: 0, add: 0})
    f_red = f_red.applyfunc(_pythagoras)
    accel = M_red.LUsolve(f_red)
    # Multipliers: the residual equals A^T lambda exactly on the solution
    resid_sol = resid.subs({vFd: accel[0], sdd: accel[1], add: accel[2]})
    A_u = A.subs(sub)
    multipliers = (A_u * A_u.T).inv() * (A_u * resid_sol)
    energy = (T + mB * g * h * sp.cos(alpha)).subs(g0).subs(sub)
    return Derivation(C_IB=C_IB, C_IF=C_IF, omega_B=omega_B, J_ibD=J_ibD, J_IBR=J_IBR, J_iGD=J_iGD,
                      I_G=I_G, M_B=M_B, M_W=tuple(M_W), M=M, T=T, lhs=lhs, J_icF=tuple(J_icF), A=A,
                      aux=aux, Q_parts=Q_parts, Q=Q, G=G, wheel_rates=wheel_rates, M_red=M_red,
                      f_red=f_red, accel=accel, multipliers=multipliers, energy=sp.expand(energy))


# ---------------------------------------------------------------------------------------------
# Numerical functions straight from the symbolic results (for cross-checks and the benchmark)
STATE_SYMBOLS = (x, y, sigma, alpha, th1, th2, vF, sd, ad)


@functools.lru_cache(maxsize=1)
def _lambdified():
    d = derive()
    args = (STATE_SYMBOLS, PARAM_SYMBOLS, INPUT_SYMBOLS)
    acc = sp.lambdify(args, list(d.accel), modules="math", cse=True)
    lam = sp.lambdify(args, list(d.multipliers), modules="math", cse=True)
    en = sp.lambdify(args[:2], d.energy, modules="math")
    wr = sp.lambdify(args[:2], list(d.wheel_rates), modules="math")
    kin = sp.lambdify(args[:2], list(d.G * sp.Matrix([vF, sd, ad])), modules="math")
    return acc, lam, en, wr, kin


def _pv(p):
    return tuple(getattr(p, s_.name) for s_ in PARAM_SYMBOLS)


def _uv(u):
    return (0.0,) * 5 if u is None else (u.FyF, u.MxF, u.MyF, u.MzF, u.FzB)


def sympy_rhs(p):
    """rhs(t, s, u) built from lambdify of the derived Eqs. 54-56 and 63 (no hand-written terms)."""
    acc, _, _, _, kin = _lambdified()
    pv = _pv(p)

    def f(t, s, u=None):
        s = tuple(s)
        k = kin(s, pv)                      # [xd, yd, zd, sigma_d, gamma_d, alpha_d, theta1_d, theta2_d]
        a = acc(s, pv, _uv(u))
        return [k[0], k[1], k[3], k[5], k[6], k[7], a[0], a[1], a[2]]
    return f


@functools.lru_cache(maxsize=1)
def _lambdified_full():
    d = derive()
    args = (tuple(q), tuple(qd), PARAM_SYMBOLS, INPUT_SYMBOLS)
    zero_qdd = {a: 0 for a in qdd}
    return (sp.lambdify(args, d.M.tolist(), modules="math"),
            sp.lambdify(args, list(d.lhs.subs(zero_qdd) - d.Q), modules="math", cse=True),
            sp.lambdify(args, d.A.tolist(), modules="math"),
            sp.lambdify(args, list(d.aux.subs(zero_qdd)), modules="math"))


def solve_lagrange(s, p, u=None):
    """The paper's route (Sec. 2.6): solve the Lagrange equations (Eqs. 20, 29, 42) together with the
    auxiliary equations (Eq. 31) for qdd (8, with z and gamma) and lambda (5) at the reduced state s,
    numerically. Returns (qdd, lam) as numpy arrays;
    qdd = [xdd, ydd, zdd, sigma_dd, gamma_dd, alpha_dd, theta1_dd, theta2_dd],
    lam = [lateral, rolling 1, rolling 2, normal 1, normal 2] forces [N].
    """
    import numpy as np

    kin = _lambdified()[4]
    s = tuple(s)
    pv = _pv(p)
    qv = (s[0], s[1], 0.0, s[2], 0.0, s[3], s[4], s[5])   # z (unused by T) and gamma = 0
    qdv = tuple(kin(s, pv))
    Mf, cf, Af, af = _lambdified_full()
    args = (qv, qdv, pv, _uv(u))
    M = np.array(Mf(*args), dtype=float)
    c = np.array(cf(*args), dtype=float).ravel()     # Coriolis/centripetal terms minus Q
    A = np.array(Af(*args), dtype=float)
    a = np.array(af(*args), dtype=float).ravel()     # dA/dt qd
    n, m = M.shape[0], A.shape[0]
    K = np.zeros((n + m, n + m))
    K[:n, :n], K[:n, n:], K[n:, :n] = M, -A.T, A
    sol = np.linalg.solve(K, np.concatenate([-c, -a]))
    return sol[:n], sol[n:]


def sympy_multipliers(s, p, u=None):
    """[lateral, rolling 1, rolling 2, normal 1, normal 2] multipliers [N] at the state s (Eq. 29)."""
    return _lambdified()[1](tuple(s), _pv(p), _uv(u))


def sympy_energy(s, p):
    return _lambdified()[2](tuple(s), _pv(p))


def sympy_wheel_rates(s, p):
    return _lambdified()[3](tuple(s), _pv(p))


def main() -> None:  # pragma: no cover - printing only
    d = derive()
    flat = {gamma: 0, gd: 0}
    print("Eq. 6   omega_IB^B =", list(d.omega_B.subs(flat)))
    print("Eq. 19  M (6 x 6, q = [x, y, sigma, alpha, theta1, theta2]), nonzero upper entries:")
    M6 = d.M6
    for i in range(6):
        for j in range(i, 6):
            if M6[i, j] != 0:
                print(f"        M[{i + 1},{j + 1}] =", sp.factor(sp.trigsimp(M6[i, j])))
    print("Eq. 28  df/dq =", d.A6.tolist())
    print("Eq. 42  Q =", [sp.trigsimp(e) for e in d.Q.subs(flat)])
    print("Eq. 63  theta_dot =", list(d.wheel_rates))
    print("Eq. 53  reduced mass matrix on [yF_dd, sigma_dd, alpha_dd] =", [[sp.trigsimp(e) for e in row] for row in d.M_red.tolist()])
    for name, e in zip(("54 (yF)", "55 (sigma)", "56 (alpha)"), d.f_red):
        print(f"Eq. {name} right-hand side =", e)


if __name__ == "__main__":  # pragma: no cover
    main()
