"""The reproduction run: every step in order, then ``report.md``."""

from __future__ import annotations

import importlib.util
import time
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np

from .context import RunContext
from .curve_steps import step_bias, step_fig4_6, step_table2_fig5, step_tungsten
from .model_steps import step_fig2, step_fig3, step_hertz, step_p0_half, step_table1
from .report import ReproductionReport, report_markdown

__all__ = ["STEPS", "reproduce"]

#: (name, step) in the order they run; Fig. 2 uses Table 1's points.
STEPS: tuple[tuple[str, Callable[[RunContext], None]], ...] = (
    ("Hertz check", step_hertz),
    ("P0 at nu = 0.5", step_p0_half),
    ("Table 1", step_table1),
    ("Fig. 2", step_fig2),
    ("Fig. 3", step_fig3),
    ("Figs. 4 and 6", step_fig4_6),
    ("modulus bias", step_bias),
    ("Table 2 and Fig. 5", step_table2_fig5),
    ("tungsten", step_tungsten),
)


def reproduce(out_dir="results", *, quick: bool = False, from_scratch: bool = False,
              figures: bool = True, progress: bool = True,
              extra_steps: Sequence[tuple[str, Callable[[RunContext], None]]] = ()
              ) -> ReproductionReport:
    """Reproduce the paper's tables and figures into ``out_dir``, with ``report.md``.

    Parameters
    ----------
    out_dir : str or Path
        Output folder (created if missing).
    quick : bool
        Coarser BEM tolerance, fewer fit depths and 3 of the 14 tungsten tests: a check
        that everything runs, not the paper's numbers.
    from_scratch : bool
        Recompute every BEM number (Table 1 on the same 128-cell grid, the Hertz check,
        P0 at nu = 0.5, the load curves) instead of taking it from the shipped converged
        tables where their stored error is below the comparison's tolerance.
    figures : bool
        Draw and save the figures (matplotlib, the ``plot`` extra). False skips them, and
        the report says which: every number and table is the same either way, and the
        drawing is about a third of a default run's CPU time.
    progress : bool
        Show a progress bar (tqdm) over the steps.
    extra_steps : sequence of (name, callable of the run context)
        Run after the built-in steps.

    Returns
    -------
    ReproductionReport
        Every comparison with its source (table or BEM), the files written and the time.

    Raises
    ------
    ModuleNotFoundError
        ``figures`` and matplotlib is not installed (before any work).
    """
    if figures and importlib.util.find_spec("matplotlib") is None:
        # refused before any work (the figures are drawn late in the run)
        raise ModuleNotFoundError(
            "No module named 'matplotlib': the figures need it (pip install "
            "'nanoindent_ase[plot]'), or pass figures=False (--no-figures)",
            name="matplotlib")
    start, cpu_start = time.perf_counter(), time.process_time()
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    ctx = RunContext(
        out=out, quick=quick, from_scratch=from_scratch, tol=3e-4 if quick else 1e-4,
        table1_grid=48 if quick else 128,
        table1_h=(0.1, 0.3, 0.6, 1.0) if quick and from_scratch
        else tuple(float(h) for h in np.round(np.linspace(0.1, 1, 10), 3)),
        figures=figures,
    )
    steps = list(STEPS) + list(extra_steps)
    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(total=len(steps), desc="reproduce", unit="step")
    step_seconds = []
    for name, step in steps:
        if bar is not None:
            bar.set_postfix_str(name)
        step_start = time.process_time()
        step(ctx)
        step_seconds.append((name, time.process_time() - step_start))
        if bar is not None:
            bar.update()
    if bar is not None:
        bar.close()
    if from_scratch:
        ctx.notes.append("--from-scratch: every BEM number above was recomputed by BEM; the "
                         "bluntness fits (Table 2, tungsten) evaluate P0 with the fitting's "
                         "own P0 model, as fits always do.")
    else:
        ctx.notes.append("Numbers whose source is a shipped converged table were taken from "
                         "it because its stored error is below the comparison's tolerance; "
                         "`nanoindent reproduce --from-scratch` recomputes them by BEM.")
    if ctx.skipped_figures:
        ctx.notes.append("Figures not drawn (--no-figures): "
                         + ", ".join(ctx.skipped_figures) + ".")
    command = "nanoindent reproduce" + (" --quick" if quick else "") + \
        (" --from-scratch" if from_scratch else "") + ("" if figures else " --no-figures")
    ctx.write_text("report.md", report_markdown(
        ctx.comparisons, ctx.files, ctx.notes, command=command,
        seconds=time.process_time() - cpu_start))
    return ReproductionReport(out, tuple(ctx.comparisons), tuple(ctx.files),
                              time.perf_counter() - start, quick, tuple(ctx.notes),
                              from_scratch, time.process_time() - cpu_start,
                              tuple(step_seconds), figures)
