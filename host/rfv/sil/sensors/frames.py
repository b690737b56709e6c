"""Frame changes for the simulated sensors (simulator side of the attitude contract in docs/conventions.md).

This is the simulator's own, independent implementation of the attitude contract; the HIL
tests prove that it and the firmware (which does the forward direction) agree.

All matrices are passive (they change the frame of resolution), as in the conventions:
``r^B = C_IB r^I`` with ``C_IB = Cx(alpha) Cy(gamma) Cz(sigma)``.

* ``T_ENU_FROM_NED``: ``r^I = T r^N`` -- the ONE place of the simulator where the z-down (NED)
  to z-up (ENU, frame I) change is made (:func:`c_ns_from_c_ib`).
* Mounting ``M``: ``r^B = M r^S`` (S the VN-100's own axes, x forward, y right, z down).
* Inverse used by the simulator: ``C_NS = M^T C_IB T`` and ``omega^S = M^T omega_IB^B``.

Angles in radians; arrays may be batched on the leading axis (shape (..., 3, 3)).
"""

from __future__ import annotations

import numpy as np

#: r^I = T r^N (ENU from NED); symmetric and its own inverse.
T_ENU_FROM_NED = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])

#: Default mounting r^B = M r^S: sensor x forward = y_B, sensor y right = x_B, z down = -z_B.
DEFAULT_MOUNTING = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])


def _rot(a, i, j, sign_ij):
    """Batched passive elementary rotation by ``a`` [rad] in the (i, j) plane: 1 on the
    remaining axis, cos on (i, i) and (j, j), ``sign_ij * sin`` on (i, j), the opposite on (j, i).
    (Filled in place: the same numbers as stacking the rows, without the stacking's cost.)"""
    a = np.asarray(a, dtype=float)
    c, s = np.cos(a), np.sin(a)
    out = np.zeros(a.shape + (3, 3))
    k = 3 - i - j
    out[..., k, k] = 1.0
    out[..., i, i] = c
    out[..., j, j] = c
    out[..., i, j] = s if sign_ij > 0 else -s
    out[..., j, i] = -s if sign_ij > 0 else s
    return out


def cx(a):
    """Passive rotation about x by ``a`` [rad] (conventions' Cx: [[1,0,0],[0,c,s],[0,-s,c]]), batched."""
    return _rot(a, 1, 2, +1)


def cy(a):
    """Passive rotation about y by ``a`` [rad] (conventions' Cy: [[c,0,-s],[0,1,0],[s,0,c]]), batched."""
    return _rot(a, 0, 2, -1)


def cz(a):
    """Passive rotation about z by ``a`` [rad] (conventions' Cz: [[c,s,0],[-s,c,0],[0,0,1]]), batched."""
    return _rot(a, 0, 1, +1)


def c_ib(sigma, gamma, alpha):
    """C_IB = Cx(alpha) Cy(gamma) Cz(sigma) (conventions, z-y-x), angles in rad."""
    return cx(alpha) @ cy(gamma) @ cz(sigma)


def euler321_from_matrix(C):
    """Angles (a3, a2, a1) [rad] of a passive C = Cx(a1) Cy(a2) Cz(a3).

    Used both for (yaw, pitch, roll) of C_NS (VN-100, 3-2-1) and for (sigma, gamma, alpha) of
    C_IB. From the product: C[0,1]/C[0,0] = tan a3, C[0,2] = -sin a2, C[1,2]/C[2,2] = tan a1.
    """
    C = np.asarray(C, dtype=float)
    a3 = np.arctan2(C[..., 0, 1], C[..., 0, 0])
    a2 = -np.arcsin(np.clip(C[..., 0, 2], -1.0, 1.0))
    a1 = np.arctan2(C[..., 1, 2], C[..., 2, 2])
    return a3, a2, a1


def c_ns_from_c_ib(C_IB, M):
    """C_NS = M^T C_IB T (sensor axes from NED), the inverse of the firmware's C_IB = M C_NS T."""
    M = np.asarray(M, dtype=float)
    return np.swapaxes(M, -1, -2) @ np.asarray(C_IB, dtype=float) @ T_ENU_FROM_NED


def omega_b_from_euler_rates(gamma, alpha, sigma_dot, gamma_dot, alpha_dot):
    """omega_IB^B [rad/s] of the z(sigma)-y(gamma)-x(alpha) sequence.

    omega^B = [alpha_dot, 0, 0] + Cx(alpha) [0, gamma_dot, 0] + Cx(alpha) Cy(gamma) [0, 0, sigma_dot];
    with gamma = 0 this is the conventions' [alpha_dot, sigma_dot sin(alpha), sigma_dot cos(alpha)]
    (paper Eq. 6).
    """
    ca, sa = np.cos(alpha), np.sin(alpha)
    cg, sg = np.cos(gamma), np.sin(gamma)
    wx = alpha_dot - sg * sigma_dot
    wy = ca * gamma_dot + sa * cg * sigma_dot
    wz = -sa * gamma_dot + ca * cg * sigma_dot
    return np.stack(np.broadcast_arrays(wx, wy, wz), -1)


def sensor_omega_from_body(omega_b, M):
    """omega^S = M^T omega_IB^B [rad/s] (batched on the leading axis)."""
    return np.asarray(omega_b, dtype=float) @ np.asarray(M, dtype=float)


def check_rotation(M, name="mounting"):
    """Return M as a 3x3 float array, or raise ValueError if it is not a proper rotation."""
    M = np.asarray(M, dtype=float).reshape(3, 3)
    if not np.allclose(M @ M.T, np.eye(3), atol=1e-6) or abs(np.linalg.det(M) - 1.0) > 1e-6:
        raise ValueError(f"{name} matrix is not a proper rotation: {M.tolist()}")
    return M
