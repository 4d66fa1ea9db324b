"""Vlassak-Nix indentation moduli of many crystals or surfaces in one call.

The quadrature of :mod:`.anisotropic` (see its theory notes) for a stack of crystals:
with A = (mm), B = (mn), D = (nn) per in-plane direction m, the omega integrand of the
Barnett-Lothe tensor is a quadratic trigonometric form, Q = c^2 A + cs (B + B^T) + s^2 D,
R = cs (D - A) + c^2 B - s^2 B^T, T = s^2 A - cs (B + B^T) + c^2 D (c = cos w,
s = sin w), and R T^-1 R^T is taken by an LDL^T factorisation of T: elementwise
arithmetic over (omega, crystal x phi) arrays, no per-matrix LAPACK call. The numba backend
(:mod:`.anisotropic_numba`) runs the same quadrature as compiled scalar loops.
"""

from __future__ import annotations

import sys
from typing import Any, Sequence

import numpy as np

from ..validation import MAX_MODULUS_GPA, as_int, check_modulus_GPa, check_vector3
from .elastic import ElasticConstants, voigt_to_tensor
from .moduli import plane_strain_modulus, vrh, youngs_and_poisson

__all__ = ["indentation_moduli", "backend_for_run", "BACKENDS", "NUMBA_MIN_BATCH",
           "NUMBA_MIN_BATCH_LOADED"]

DEFAULT_N_PHI = 48
DEFAULT_N_OMEGA = 48

# Exactly isotropic input takes the closed form E/(1-nu^2).
_ISOTROPY_RTOL = 1e-12

# Elements of the (omega, crystal x phi) work arrays per chunk: 64 kB per array, so the
# ~100 temporaries of one chunk stay in the L2 cache (2000 crystals: 0.47 s CPU, 0.92 s
# with 0.5 MB arrays; the same numbers, element by element).
_CHUNK_ELEMENTS = 1 << 13

#: ``backend="auto"`` takes numba from this many anisotropic crystals on: its first use in
#: a process costs about 0.4 s CPU (importing numba, 0.18 s, and numba's set-up of its
#: compiler registries when it loads the cached kernel), which the 0.18 ms per crystal it
#: saves (numpy 0.23, numba 0.053 ms per crystal) repay from about 2300 crystals
#: (measured in new processes on the 2-core machine: 2000 crystals numpy 0.45 s, numba
#: 0.51 s; 4000 numpy 1.00 s, numba 0.65 s; the LDL^T sandwich since took numpy ~12 %
#: lower, moving the crossover nearer 2700).
NUMBA_MIN_BATCH = 2500
#: Once the kernel is loaded in this process, from this many crystals on.
NUMBA_MIN_BATCH_LOADED = 16
BACKENDS = ("auto", "numpy", "numba")


def _as_elastic_constants(elastic: Any) -> ElasticConstants:
    if isinstance(elastic, ElasticConstants):
        return elastic
    return ElasticConstants.from_voigt(elastic)


def _unit_normal(normal: Any, name: str = "surface normal") -> np.ndarray:
    vector = check_vector3(normal, name)
    return vector / float(np.linalg.norm(vector))


def _surface_bases(normals: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two orthonormal vectors spanning each surface perpendicular to ``normals`` (N, 3)."""
    helper = np.eye(3)[np.argmin(np.abs(normals), axis=-1)]
    first = np.cross(normals, helper)
    first /= np.linalg.norm(first, axis=-1, keepdims=True)
    return first, np.cross(normals, first)


def _surface_basis(normal: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two orthonormal vectors spanning the surface perpendicular to ``normal``."""
    first, second = _surface_bases(normal[None, :])
    return first[0], second[0]


def _voigt_stack(elastic: Any) -> np.ndarray:
    """(N, 6, 6) validated stiffness stack from one or many crystals."""
    if isinstance(elastic, ElasticConstants):
        return elastic.voigt_GPa[None]
    if isinstance(elastic, (list, tuple)) and elastic and all(
            isinstance(item, ElasticConstants) for item in elastic):
        return np.stack([item.voigt_GPa for item in elastic])
    try:
        stack = np.array(elastic, dtype=float)
    except (TypeError, ValueError):
        stack = np.stack([_as_elastic_constants(item).voigt_GPa for item in elastic])
    if stack.shape == (6, 6):
        stack = stack[None]
    if stack.ndim != 3 or stack.shape[1:] != (6, 6) or stack.shape[0] == 0:
        raise ValueError(f"elastic must be ElasticConstants or Voigt matrices of shape "
                         f"(N, 6, 6), got shape {stack.shape}")
    return _validate_stack(stack)


def _validate_stack(stack: np.ndarray) -> np.ndarray:
    """The checks of ElasticConstants, vectorised; the first bad crystal is named."""
    finite = np.all(np.isfinite(stack), axis=(1, 2))
    scale = np.max(np.abs(np.where(np.isfinite(stack), stack, 0.0)), axis=(1, 2))
    symmetric = np.max(np.abs(stack - np.swapaxes(stack, 1, 2)), axis=(1, 2)) <= 1e-6 * scale
    sane = finite & symmetric & (scale > 0) & (scale <= MAX_MODULUS_GPA)
    stack = 0.5 * (stack + np.swapaxes(stack, 1, 2))
    if np.all(sane):
        eigenvalues = np.linalg.eigvalsh(stack)
        sane = eigenvalues[:, 0] > 1e-12 * eigenvalues[:, -1]
    if not np.all(sane):
        index = int(np.argmin(sane))
        if scale[index] > MAX_MODULUS_GPA:
            check_modulus_GPa(float(scale[index]), f"elastic[{index}] largest constant")
        try:
            ElasticConstants(stack[index])  # raises with the specific message
        except ValueError as error:
            raise ValueError(f"elastic[{index}]: {error}") from None
    return stack


def _isotropic_rows(stack: np.ndarray, tensors: np.ndarray) -> np.ndarray:
    """Mask of exactly isotropic tensors (as ``ElasticConstants.is_isotropic``)."""
    bounds = vrh(stack)
    K = np.atleast_1d(bounds.bulk_voigt)[:, None, None, None, None]
    G = np.atleast_1d(bounds.shear_voigt)[:, None, None, None, None]
    delta = np.eye(3)
    dd = np.einsum("ij,kl->ijkl", delta, delta)
    sym = np.einsum("ik,jl->ijkl", delta, delta) + np.einsum("il,jk->ijkl", delta, delta)
    isotropic = (K - 2.0 * G / 3.0) * dd + G * sym
    difference = np.linalg.norm((tensors - isotropic).reshape(len(stack), -1), axis=1)
    return difference <= _ISOTROPY_RTOL * np.linalg.norm(tensors.reshape(len(stack), -1), axis=1)


def _integrated_L(A: np.ndarray, B: np.ndarray, D: np.ndarray, n_omega: int) -> np.ndarray:
    """Mean over omega of Q - R T^-1 R^T for (3, 3, K) blocks A, B, D: (3, 3, K).

    For even ``n_omega`` the nodes are taken in pairs w, w + pi/2, where Q and T swap and
    R becomes -R^T: since Q + T = A + D, each pair contributes A + D - R T^-1 R^T
    - R^T Q^-1 R, and only half the forms are built.
    """
    paired = n_omega % 2 == 0
    nodes = n_omega // 2 if paired else n_omega
    omega = np.pi * np.arange(nodes) / n_omega
    c, s = np.cos(omega)[:, None], np.sin(omega)[:, None]
    c2, s2, cs = c * c, s * s, c * s
    S = B + B.transpose(1, 0, 2)
    AD = A + D
    T = [[None] * 3 for _ in range(3)]
    Q = [[None] * 3 for _ in range(3)]
    for j in range(3):
        for k in range(j, 3):
            T[j][k] = T[k][j] = s2 * A[j, k] - cs * S[j, k] + c2 * D[j, k]
            Q[j][k] = Q[k][j] = AD[j, k] - T[j][k]
    R = [[cs * (D[j, k] - A[j, k]) + c2 * B[j, k] - s2 * B[k, j] for k in range(3)]
         for j in range(3)]
    X = _sandwich(R, T)
    if paired:
        Rt = [[R[k][j] for k in range(3)] for j in range(3)]
        XQ = _sandwich(Rt, Q)
    L = np.empty(A.shape)
    for j in range(3):
        for k in range(j, 3):
            if paired:
                value = 0.5 * AD[j, k] - (X[j][k] + XQ[j][k]).sum(axis=0) / n_omega
            else:
                value = np.mean(Q[j][k] - X[j][k], axis=0)
            L[j, k] = L[k, j] = value
    return L


def _sandwich(R: list, T: list) -> list:
    """R T^-1 R^T for symmetric positive definite T, elementwise over arrays (upper
    triangle filled).

    By T = L diag(d) L^T (unpivoted LDL^T, stable for a positive definite T: the acoustic
    tensors of a stable crystal): with w_j = L^-1 r_j (r_j the rows of R), the entry
    (j, k) is sum_i w_ji w_ki / d_i. About 70 array operations where the adjugate form
    takes 105 (2000 crystals' moduli 12 % faster; the same to a few 1e-16).
    """
    i0 = 1.0 / T[0][0]
    l10 = T[0][1] * i0
    l20 = T[0][2] * i0
    i1 = 1.0 / (T[1][1] - l10 * T[0][1])
    u = T[1][2] - l20 * T[0][1]
    l21 = u * i1
    i2 = 1.0 / (T[2][2] - l20 * T[0][2] - l21 * u)
    W = []
    for j in range(3):
        r0, r1, r2 = R[j]
        w1 = r1 - l10 * r0
        W.append((r0, w1, r2 - l20 * r0 - l21 * w1))
    V = [(w0 * i0, w1 * i1, w2 * i2) for w0, w1, w2 in W]
    out = [[None] * 3 for _ in range(3)]
    for j in range(3):
        for k in range(j, 3):
            out[j][k] = V[j][0] * W[k][0] + V[j][1] * W[k][1] + V[j][2] * W[k][2]
    return out


def _adjugate_symmetric(M: list) -> list:
    """Adjugate of a symmetric 3x3 matrix given as nested lists of arrays."""
    a, b, c, d, e, f = M[0][0], M[0][1], M[0][2], M[1][1], M[1][2], M[2][2]
    a00, a01, a02 = d * f - e * e, c * e - b * f, b * e - c * d
    a11, a12, a22 = a * f - c * c, b * c - a * e, a * d - b * b
    return [[a00, a01, a02], [a01, a11, a12], [a02, a12, a22]]


def _mean_g33(tensors: np.ndarray, normals: np.ndarray, n_phi: int, n_omega: int) -> np.ndarray:
    """<g_33>_phi (1/GPa) of each crystal (N, 3, 3, 3, 3) on its normal (N, 3)."""
    first, second = _surface_bases(normals)
    phi = np.pi * np.arange(n_phi) / n_phi  # g_33 is pi-periodic in phi
    m = (np.cos(phi)[None, :, None] * first[:, None, :]
         + np.sin(phi)[None, :, None] * second[:, None, :])
    Cn = np.einsum("nijkl,nl->nijk", tensors, normals)
    A = np.einsum("npi,nijkl,npl->jknp", m, tensors, m, optimize=True)
    B = np.einsum("npi,nijk,np->jknp", m, Cn, np.ones(m.shape[:2]), optimize=True)
    D = np.broadcast_to(np.einsum("ni,nijk->jkn", normals, Cn)[..., None], A.shape)
    count = len(normals) * n_phi
    A, B, D = (x.reshape(3, 3, count) for x in (A, B, D))
    step = max(1, _CHUNK_ELEMENTS // max(1, n_omega // 2))
    L = np.empty((3, 3, count))
    for start in range(0, count, step):
        part = slice(start, start + step)
        L[:, :, part] = _integrated_L(A[:, :, part], B[:, :, part], D[:, :, part], n_omega)
    adj = _adjugate_symmetric([[L[j, k] for k in range(3)] for j in range(3)])
    det = L[0, 0] * adj[0][0] + L[0, 1] * adj[0][1] + L[0, 2] * adj[0][2]
    nn = np.repeat(normals, n_phi, axis=0).T  # (3, count)
    quad = sum(nn[j] * adj[j][k] * nn[k] for j in range(3) for k in range(3))
    return (quad / det).reshape(len(normals), n_phi).mean(axis=1)


def indentation_moduli(
    elastic: ElasticConstants | Sequence[ElasticConstants] | Any,
    normals: Any = (0.0, 0.0, 1.0),
    *,
    n_phi: int = DEFAULT_N_PHI,
    n_omega: int = DEFAULT_N_OMEGA,
    backend: str = "auto",
) -> np.ndarray:
    """Vlassak-Nix indentation moduli of many crystals and/or surfaces in one call, GPa.

    Parameters
    ----------
    elastic : ElasticConstants, sequence of them, or array_like (N, 6, 6) or (6, 6)
        Stiffnesses in GPa (arrays are checked like ElasticConstants, vectorised).
    normals : array_like, shape (3,) or (N, 3)
        One normal for every crystal, or one per crystal; with one crystal and (K, 3)
        normals, the moduli of K surfaces of that crystal.
    n_phi, n_omega : int
        Trapezoid nodes, as :func:`indentation_modulus` (same nodes, same numbers).
    backend : {"auto", "numpy", "numba"}
        ``numpy``: vectorised array arithmetic (no compilation). ``numba``: the same
        quadrature compiled (:mod:`.anisotropic_numba`; about 4x faster per crystal,
        compiled once per machine and cached by numba, several seconds the first time,
        about 0.4 s to load in a new process; needs an even ``n_omega``). ``auto``: numba
        for batches of at least :data:`NUMBA_MIN_BATCH` anisotropic crystals (or
        :data:`NUMBA_MIN_BATCH_LOADED` once loaded) when numba is installed, else numpy.

    Returns
    -------
    numpy.ndarray, shape (N,) or (K,)
        M in GPa; exactly isotropic tensors take the closed form E/(1-nu^2).
    """
    stack = _voigt_stack(elastic)
    if isinstance(normals, (str, bytes)):
        raise ValueError(f"normals must be 3-vectors, got {normals!r}")
    raw = np.asarray(normals, dtype=float) if np.ndim(normals) == 2 else None
    if raw is None:
        vectors = _unit_normal(normals, "surface normal")[None, :]
    else:
        if raw.shape[1] != 3 or raw.shape[0] == 0:
            raise ValueError(f"normals must have shape (3,) or (N, 3), got {raw.shape}")
        vectors = np.stack([_unit_normal(row, f"normals[{i}]") for i, row in enumerate(raw)])
    n_phi = as_int(n_phi, "n_phi", minimum=4)
    n_omega = as_int(n_omega, "n_omega", minimum=4)
    count = max(len(stack), len(vectors))
    if len(stack) not in (1, count) or len(vectors) not in (1, count):
        raise ValueError(f"{len(stack)} crystals and {len(vectors)} normals do not broadcast")
    tensors = voigt_to_tensor(stack)
    isotropic = _isotropic_rows(stack, tensors)
    bounds = vrh(stack)
    E, nu = youngs_and_poisson(np.atleast_1d(bounds.bulk_voigt),
                               np.atleast_1d(bounds.shear_voigt))
    closed = np.broadcast_to(plane_strain_modulus(E, nu), (count,)).copy()
    isotropic = np.broadcast_to(isotropic, (count,))
    tensors = np.broadcast_to(tensors, (count, 3, 3, 3, 3))
    vectors = np.broadcast_to(vectors, (count, 3))
    todo = np.flatnonzero(~isotropic)
    if todo.size:
        kernel = _kernel(backend, todo.size, n_omega)
        closed[todo] = 2.0 / kernel(tensors[todo], vectors[todo], n_phi, n_omega)
    return closed


def backend_for_run(total_crystals: int) -> str:
    """The ``backend`` for one of many calls that together take ``total_crystals``.

    A caller that splits a run into batches (screening: chunks of 1024) passes this to
    each call: ``"numba"`` when the whole run reaches :data:`NUMBA_MIN_BATCH` and numba is
    installed (the one-off load pays over the run, not over one batch), else ``"auto"``.
    """
    total_crystals = as_int(total_crystals, "total_crystals", minimum=0)
    if total_crystals < NUMBA_MIN_BATCH:
        return "auto"
    from importlib.util import find_spec

    return "numba" if find_spec("numba") is not None else "auto"


def _kernel(backend: str, count: int, n_omega: int) -> Any:
    if backend not in BACKENDS:
        raise ValueError(f"unknown backend {backend!r}; choose one of {', '.join(BACKENDS)}")
    loaded = "nanoindent_ase.materials.anisotropic_numba" in sys.modules
    minimum = NUMBA_MIN_BATCH_LOADED if loaded else NUMBA_MIN_BATCH
    if backend == "numpy" or (backend == "auto" and (count < minimum or n_omega % 2)):
        return _mean_g33
    try:
        from .anisotropic_numba import mean_g33
    except ImportError:
        if backend == "numba":
            raise ValueError("backend='numba' needs numba installed (pip install numba)") \
                from None
        return _mean_g33

    def compiled(tensors: np.ndarray, normals: np.ndarray, n_phi: int,
                 n_omega: int) -> np.ndarray:
        first, second = _surface_bases(normals)
        return mean_g33(tensors, normals, first, second, n_phi, n_omega)
    return compiled


