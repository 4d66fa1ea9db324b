"""The Barnett-Lothe batch of :mod:`.anisotropic` compiled with numba (optional).

The same quadrature as ``anisotropic._integrated_L`` (A, B, D blocks, the trigonometric
forms of Q, R, T, adjugates instead of solves), written as scalar loops so that each
node's flops stay in registers instead of passing through ~40 array temporaries, and with
the omega nodes taken in pairs w, w + pi/2, where Q and T swap (half the forms). numba is
imported only when this module is, and the kernel is compiled on first use (cached on
disk by numba, ``cache=True``).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = ["mean_g33"]


@njit(cache=True, fastmath=False, nogil=True)
def _mean_g33_kernel(tensors, normals, first, second, n_phi, n_omega):  # pragma: no cover
    count = tensors.shape[0]
    out = np.empty(count)
    A = np.empty((3, 3))
    B = np.empty((3, 3))
    D = np.empty((3, 3))
    m = np.empty(3)
    cw = np.empty(n_omega)
    sw = np.empty(n_omega)
    for w in range(n_omega):
        omega = math.pi * w / n_omega
        cw[w] = math.cos(omega)
        sw[w] = math.sin(omega)
    for c in range(count):
        n = normals[c]
        C = tensors[c]
        for j in range(3):
            for k in range(3):
                total = 0.0
                for i in range(3):
                    for l in range(3):
                        total += n[i] * C[i, j, k, l] * n[l]
                D[j, k] = total
        g_sum = 0.0
        for p in range(n_phi):
            phi = math.pi * p / n_phi
            cp, sp = math.cos(phi), math.sin(phi)
            for i in range(3):
                m[i] = cp * first[c, i] + sp * second[c, i]
            for j in range(3):
                for k in range(3):
                    ta = 0.0
                    tb = 0.0
                    for i in range(3):
                        for l in range(3):
                            cijkl = C[i, j, k, l]
                            ta += m[i] * cijkl * m[l]
                            tb += m[i] * cijkl * n[l]
                    A[j, k] = ta
                    B[j, k] = tb
            # Nodes w and w + pi/2 in pairs: there d1 -> d2 and d2 -> -d1, so Q <-> T and
            # R -> -R^T; Q + T = A + D at every node, and the pair's integrand is
            # A + D - R T^-1 R^T - R^T Q^-1 R.
            X00 = X01 = X02 = X11 = X12 = X22 = 0.0
            half = n_omega // 2
            for w in range(half):
                co, so = cw[w], sw[w]
                c2, s2, cs = co * co, so * so, co * so
                t00 = s2 * A[0, 0] - cs * 2.0 * B[0, 0] + c2 * D[0, 0]
                t01 = s2 * A[0, 1] - cs * (B[0, 1] + B[1, 0]) + c2 * D[0, 1]
                t02 = s2 * A[0, 2] - cs * (B[0, 2] + B[2, 0]) + c2 * D[0, 2]
                t11 = s2 * A[1, 1] - cs * 2.0 * B[1, 1] + c2 * D[1, 1]
                t12 = s2 * A[1, 2] - cs * (B[1, 2] + B[2, 1]) + c2 * D[1, 2]
                t22 = s2 * A[2, 2] - cs * 2.0 * B[2, 2] + c2 * D[2, 2]
                q00 = A[0, 0] + D[0, 0] - t00
                q01 = A[0, 1] + D[0, 1] - t01
                q02 = A[0, 2] + D[0, 2] - t02
                q11 = A[1, 1] + D[1, 1] - t11
                q12 = A[1, 2] + D[1, 2] - t12
                q22 = A[2, 2] + D[2, 2] - t22
                r00 = cs * (D[0, 0] - A[0, 0]) + c2 * B[0, 0] - s2 * B[0, 0]
                r01 = cs * (D[0, 1] - A[0, 1]) + c2 * B[0, 1] - s2 * B[1, 0]
                r02 = cs * (D[0, 2] - A[0, 2]) + c2 * B[0, 2] - s2 * B[2, 0]
                r10 = cs * (D[1, 0] - A[1, 0]) + c2 * B[1, 0] - s2 * B[0, 1]
                r11 = cs * (D[1, 1] - A[1, 1]) + c2 * B[1, 1] - s2 * B[1, 1]
                r12 = cs * (D[1, 2] - A[1, 2]) + c2 * B[1, 2] - s2 * B[2, 1]
                r20 = cs * (D[2, 0] - A[2, 0]) + c2 * B[2, 0] - s2 * B[0, 2]
                r21 = cs * (D[2, 1] - A[2, 1]) + c2 * B[2, 1] - s2 * B[1, 2]
                r22 = cs * (D[2, 2] - A[2, 2]) + c2 * B[2, 2] - s2 * B[2, 2]
                # R adj(T) R^T / det T
                a00 = t11 * t22 - t12 * t12
                a01 = t02 * t12 - t01 * t22
                a02 = t01 * t12 - t02 * t11
                a11 = t00 * t22 - t02 * t02
                a12 = t01 * t02 - t00 * t12
                a22 = t00 * t11 - t01 * t01
                inv_det = 1.0 / (t00 * a00 + t01 * a01 + t02 * a02)
                y00 = r00 * a00 + r01 * a01 + r02 * a02
                y01 = r00 * a01 + r01 * a11 + r02 * a12
                y02 = r00 * a02 + r01 * a12 + r02 * a22
                y10 = r10 * a00 + r11 * a01 + r12 * a02
                y11 = r10 * a01 + r11 * a11 + r12 * a12
                y12 = r10 * a02 + r11 * a12 + r12 * a22
                y20 = r20 * a00 + r21 * a01 + r22 * a02
                y21 = r20 * a01 + r21 * a11 + r22 * a12
                y22 = r20 * a02 + r21 * a12 + r22 * a22
                X00 += (y00 * r00 + y01 * r01 + y02 * r02) * inv_det
                X01 += (y00 * r10 + y01 * r11 + y02 * r12) * inv_det
                X02 += (y00 * r20 + y01 * r21 + y02 * r22) * inv_det
                X11 += (y10 * r10 + y11 * r11 + y12 * r12) * inv_det
                X12 += (y10 * r20 + y11 * r21 + y12 * r22) * inv_det
                X22 += (y20 * r20 + y21 * r21 + y22 * r22) * inv_det
                # R^T adj(Q) R / det Q
                a00 = q11 * q22 - q12 * q12
                a01 = q02 * q12 - q01 * q22
                a02 = q01 * q12 - q02 * q11
                a11 = q00 * q22 - q02 * q02
                a12 = q01 * q02 - q00 * q12
                a22 = q00 * q11 - q01 * q01
                inv_det = 1.0 / (q00 * a00 + q01 * a01 + q02 * a02)
                y00 = r00 * a00 + r10 * a01 + r20 * a02
                y01 = r00 * a01 + r10 * a11 + r20 * a12
                y02 = r00 * a02 + r10 * a12 + r20 * a22
                y10 = r01 * a00 + r11 * a01 + r21 * a02
                y11 = r01 * a01 + r11 * a11 + r21 * a12
                y12 = r01 * a02 + r11 * a12 + r21 * a22
                y20 = r02 * a00 + r12 * a01 + r22 * a02
                y21 = r02 * a01 + r12 * a11 + r22 * a12
                y22 = r02 * a02 + r12 * a12 + r22 * a22
                X00 += (y00 * r00 + y01 * r10 + y02 * r20) * inv_det
                X01 += (y00 * r01 + y01 * r11 + y02 * r21) * inv_det
                X02 += (y00 * r02 + y01 * r12 + y02 * r22) * inv_det
                X11 += (y10 * r01 + y11 * r11 + y12 * r21) * inv_det
                X12 += (y10 * r02 + y11 * r12 + y12 * r22) * inv_det
                X22 += (y20 * r02 + y21 * r12 + y22 * r22) * inv_det
            L00 = 0.5 * (A[0, 0] + D[0, 0]) - X00 / n_omega
            L01 = 0.5 * (A[0, 1] + D[0, 1]) - X01 / n_omega
            L02 = 0.5 * (A[0, 2] + D[0, 2]) - X02 / n_omega
            L11 = 0.5 * (A[1, 1] + D[1, 1]) - X11 / n_omega
            L12 = 0.5 * (A[1, 2] + D[1, 2]) - X12 / n_omega
            L22 = 0.5 * (A[2, 2] + D[2, 2]) - X22 / n_omega
            b00 = L11 * L22 - L12 * L12
            b01 = L02 * L12 - L01 * L22
            b02 = L01 * L12 - L02 * L11
            b11 = L00 * L22 - L02 * L02
            b12 = L01 * L02 - L00 * L12
            b22 = L00 * L11 - L01 * L01
            det = L00 * b00 + L01 * b01 + L02 * b02
            quad = (n[0] * (b00 * n[0] + b01 * n[1] + b02 * n[2])
                    + n[1] * (b01 * n[0] + b11 * n[1] + b12 * n[2])
                    + n[2] * (b02 * n[0] + b12 * n[1] + b22 * n[2]))
            g_sum += quad / det
        out[c] = g_sum / n_phi
    return out


def mean_g33(tensors: np.ndarray, normals: np.ndarray, first: np.ndarray,
             second: np.ndarray, n_phi: int, n_omega: int) -> np.ndarray:
    """<g_33>_phi (1/GPa) of each crystal (N, 3, 3, 3, 3) on its unit normal (N, 3).

    ``first``, ``second``: the in-plane bases of ``anisotropic._surface_bases``;
    ``n_omega`` must be even (nodes are taken in pairs w, w + pi/2).
    """
    if n_omega % 2:
        raise ValueError(f"the numba kernel needs an even n_omega, got {n_omega}")
    return _mean_g33_kernel(np.ascontiguousarray(tensors, dtype=np.float64),
                            np.ascontiguousarray(normals, dtype=np.float64),
                            np.ascontiguousarray(first, dtype=np.float64),
                            np.ascontiguousarray(second, dtype=np.float64),
                            int(n_phi), int(n_omega))
