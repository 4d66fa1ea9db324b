"""One command reproduces the paper: its tables, figures and a side-by-side report.

``nanoindent reproduce --out DIR [--quick] [--from-scratch]`` writes Table 1, Figs. 2-6,
Table 2, the modulus bias, the tungsten fits and ``report.md`` with every number beside
the paper's, each with its source: a shipped converged table where its stored error is
below the comparison's tolerance, else the BEM (``--from-scratch``: always the BEM).

- :mod:`.report`: :class:`Comparison`, :class:`ReproductionReport`, the markdown;
- :mod:`.model_steps`, :mod:`.curve_steps`: the steps; :mod:`.run`: :func:`reproduce`.
"""

from __future__ import annotations

from .context import RunContext
from .report import Comparison, ReproductionReport
from .run import STEPS, reproduce

__all__ = ["reproduce", "Comparison", "ReproductionReport", "RunContext", "STEPS"]
