"""The state of one reproduction run and the way its files are written (whole)."""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..plotting.save import atomic_output
from .report import Comparison

__all__ = ["RunContext", "table_source"]


@dataclass
class RunContext:
    """Settings and accumulated results of one run (internal to :func:`reproduce`).

    ``tol`` is the BEM tolerance of the solves that need fields; ``table1_grid`` and
    ``table1_h`` the same-grid BEM fit of Table 1 with ``from_scratch``; ``figures``
    False skips drawing (the numbers are the same; :attr:`skipped_figures` names them).
    """

    out: Path
    quick: bool
    from_scratch: bool
    tol: float
    table1_grid: int
    table1_h: tuple[float, ...]
    figures: bool = True
    files: list[str] = field(default_factory=list)
    skipped_figures: list[str] = field(default_factory=list)
    comparisons: list[Comparison] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    results: dict[str, Any] = field(default_factory=dict)

    def compare(self, *args, **kwargs) -> Comparison:
        """Record a :class:`Comparison` (same arguments)."""
        comparison = Comparison(*args, **kwargs)
        self.comparisons.append(comparison)
        return comparison

    def write_json(self, name: str, data: Any) -> None:
        """Write ``data`` as JSON to ``out/name``, whole or not at all."""
        with atomic_output(self.out / name) as tmp:
            tmp.write_text(json.dumps(data, indent=1))
        self.files.append(name)

    def write_text(self, name: str, text: str) -> None:
        with atomic_output(self.out / name) as tmp:
            tmp.write_text(text)
        self.files.append(name)

    def skip_figure(self, name: str) -> None:
        """Record that the figure ``name`` is not drawn (the report lists it)."""
        self.skipped_figures.append(name)

    def figure(self, name: str, draw: Callable[[], Any], *, dpi: float = 110) -> None:
        """Draw the Figure ``draw()`` returns and save it to ``out/name``, or skip it.

        ``draw`` runs inside ``matplotlib.rc_context(PAPER_STYLE)`` (matplotlib is
        imported only here), and the figure is saved as drawn: its plotting function
        fixes its margins, so no layout pass or tight bounding box draws it twice; PNGs
        are written at zlib level 1 (a third of the encoding time, ~7 % larger). With
        ``figures`` off, nothing is drawn and ``name`` goes to :attr:`skipped_figures`.
        """
        if not self.figures:
            self.skip_figure(name)
            return
        import matplotlib

        from ..plotting import PAPER_STYLE, save_figure

        with matplotlib.rc_context(PAPER_STYLE):
            save_figure(draw(), self.out / name, dpi=dpi, bbox_inches=None,
                        png_compress_level=1)
        self.files.append(name)


def table_source(table, relative_tolerance: float) -> str | None:
    """The source note if ``table``'s stored error is below ``relative_tolerance``.

    Returns None when the table is missing or not accurate enough (the caller then runs
    the BEM).
    """
    if table is None or not table.error_estimate < relative_tolerance:
        return None
    name = getattr(table, "tip_name", None) or type(table).__name__
    return (f"shipped converged table '{name}' (stored error {table.error_estimate:.1e}, "
            f"below the tolerance {relative_tolerance:.1e})")
