"""The square grid of cells the boundary integral equation is collocated on, and the
transfer of cell fields between grids (initial guesses on a finer grid)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Grid", "transfer"]


@dataclass(frozen=True)
class Grid:
    """A square grid of ``cells x cells`` equal cells on ``[-half_width, half_width]^2``.

    Coordinates are dimensionless (the tip's length scale, e.g. ``sqrt(2 h d)`` for the
    blunted Berkovich of Appendix B).
    """

    cells: int
    half_width: float

    def __post_init__(self):
        if int(self.cells) != self.cells or self.cells < 2:
            raise ValueError(f"grid needs an integer number of cells >= 2, got {self.cells!r}")
        if not np.isfinite(self.half_width) or self.half_width <= 0:
            raise ValueError(
                f"grid half-width must be positive and finite, got {self.half_width!r}")

    @property
    def spacing(self) -> float:
        """Cell width."""
        return 2.0 * self.half_width / self.cells

    @property
    def cell_area(self) -> float:
        return self.spacing**2

    @property
    def centres(self) -> np.ndarray:
        """Cell-centre coordinates along one axis."""
        return -self.half_width + (np.arange(self.cells) + 0.5) * self.spacing

    def mesh(self) -> tuple[np.ndarray, np.ndarray]:
        """``(x, y)`` arrays of shape ``(cells, cells)``, indexed ``[ix, iy]``."""
        c = self.centres
        return np.meshgrid(c, c, indexing="ij")


def _linear_weights(source: Grid, target: Grid) -> tuple[np.ndarray, np.ndarray]:
    """For each target centre along an axis: the source index below it and the weight of
    the one above, clamped to the source's edge cells beyond them."""
    position = (target.centres - source.centres[0]) / source.spacing
    below = np.clip(np.floor(position), 0, source.cells - 2).astype(int)
    return below, np.clip(position - below, 0.0, 1.0)


def transfer(values: np.ndarray, source: Grid, target: Grid) -> np.ndarray:
    """Bilinear transfer of a cell field between grids (initial guesses).

    Both grids are centred squares, possibly of different sizes; points beyond the
    source take the value at its nearest edge. The target centres form a tensor grid,
    so the bilinear interpolation is one linear interpolation along each axis (the same
    values as ``scipy.ndimage.map_coordinates(order=1, mode="nearest")`` to round-off,
    5-8x faster: 1.2 ms at 128^2 was 4 % of a solve).
    """
    values = np.asarray(values, dtype=float)
    below, weight = _linear_weights(source, target)
    rows = values[below] * (1.0 - weight)[:, None]
    rows += values[below + 1] * weight[:, None]
    out = rows[:, below] * (1.0 - weight)
    out += rows[:, below + 1] * weight
    return out
