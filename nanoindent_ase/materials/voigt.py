"""Voigt notation: the 6x6 <-> 3x3x3x3 maps and the checks every stiffness matrix passes.

Voigt order 11, 22, 33, 23, 13, 12; engineering shear strains. A matrix is accepted when
it is 6x6, numeric (strings refused), finite, symmetric, below the units guard
(:data:`nanoindent_ase.validation.MAX_MODULUS_GPA`, "looks like Pa"), with a positive
diagonal and positive definite (Born stability).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..validation import MAX_MODULUS_GPA, check_modulus_GPa

__all__ = ["voigt_to_tensor", "tensor_to_voigt"]

# Voigt index of each (i, j) pair of the full tensor.
_VOIGT_INDEX = np.array([[0, 5, 4], [5, 1, 3], [4, 3, 2]])
_VOIGT_PAIRS = ((0, 0), (1, 1), (2, 2), (1, 2), (0, 2), (0, 1))

# Relative tolerances (with respect to the largest stiffness entry).
_SYMMETRY_RTOL = 1e-6
_STRUCTURE_RTOL = 1e-6


def voigt_to_tensor(voigt: np.ndarray) -> np.ndarray:
    """Expand a 6x6 Voigt stiffness matrix (or a stack ``(..., 6, 6)``) into C_ijkl."""
    voigt = np.asarray(voigt, dtype=float)
    return voigt[..., _VOIGT_INDEX[:, :, None, None], _VOIGT_INDEX[None, None, :, :]]


def tensor_to_voigt(tensor: np.ndarray) -> np.ndarray:
    """Contract a 3x3x3x3 stiffness tensor C_ijkl into its 6x6 Voigt matrix."""
    tensor = np.asarray(tensor, dtype=float)
    rows = [[tensor[i, j, k, l] for (k, l) in _VOIGT_PAIRS] for (i, j) in _VOIGT_PAIRS]
    return np.array(rows)


def _validated_voigt(voigt: Any) -> np.ndarray:
    """Return a read-only, exactly symmetric copy of a valid stiffness matrix.

    Raises ``ValueError`` naming the first violated requirement: shape 6x6,
    finite entries, symmetry, positive diagonal (no negative moduli) and
    positive definiteness (Born mechanical stability).
    """
    try:
        # A nested list of ints with a True among them would be an int array: lists are
        # looked at as objects, so that text and booleans are seen before numpy converts.
        raw = np.asarray(voigt) if isinstance(voigt, np.ndarray) else np.asarray(
            voigt, dtype=object)
        if raw.dtype.kind in "USbO":
            bad = [x for x in raw.ravel() if isinstance(x, (str, bytes, bool, np.bool_))]
            if bad:
                raise ValueError(f"entries must be numbers, not {str(bad[0])!r}")
        matrix = np.array(raw, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"elastic tensor must be a 6x6 array of numbers: {exc}") from None
    if matrix.shape != (6, 6):
        raise ValueError(f"elastic tensor must have Voigt shape (6, 6), got {matrix.shape}")
    # ndarray methods rather than np.all/np.max: the same reductions without the Python
    # dispatch layer (this runs once per crystal of a screen)
    if not np.isfinite(matrix).all():
        raise ValueError("elastic tensor has non-finite entries (nan or inf)")
    scale = float(np.abs(matrix).max())
    if scale == 0.0:
        raise ValueError("elastic tensor is all zeros")
    if scale > MAX_MODULUS_GPA:
        row, col = np.unravel_index(int(np.argmax(np.abs(matrix))), matrix.shape)
        check_modulus_GPa(scale, f"elastic constant C{row + 1}{col + 1}")
    asymmetry = float(np.abs(matrix - matrix.T).max())
    if asymmetry > _SYMMETRY_RTOL * scale:
        raise ValueError(
            f"elastic tensor is not symmetric: max |C_IJ - C_JI| = {asymmetry:.3g} GPa "
            f"(tolerance {_SYMMETRY_RTOL * scale:.3g} GPa)"
        )
    matrix = 0.5 * (matrix + matrix.T)
    diagonal = matrix.diagonal()
    if (diagonal <= 0.0).any():
        index = int(np.argmin(diagonal))
        raise ValueError(
            f"elastic tensor has a non-positive diagonal modulus "
            f"C{index + 1}{index + 1} = {diagonal[index]:.6g} GPa; moduli must be positive"
        )
    eigenvalues = np.linalg.eigvalsh(matrix)
    if eigenvalues[0] <= 1e-12 * eigenvalues[-1]:
        shown = ", ".join(f"{value:.4g}" for value in eigenvalues)
        raise ValueError(
            f"elastic tensor is not positive definite (eigenvalues {shown} GPa): "
            "mechanically unstable"
        )
    matrix.setflags(write=False)
    return matrix


