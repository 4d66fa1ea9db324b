"""The reproduction run: every step in order, then ``report.md``."""

from __future__ import annotations

import importlib.util
import os
import time
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np

from .context import RunContext
from .curve_steps import (
    QUICK_TUNGSTEN_TESTS,
    step_bias,
    step_fig4_6,
    step_table2_fig5,
    step_tungsten,
    table2_depths_nm,
)
from .model_steps import step_fig2, step_fig3, step_hertz, step_p0_half, step_table1
from .report import ReproductionReport, report_markdown

__all__ = ["STEPS", "QUICK_FIGURES_NOTE", "reproduce"]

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


#: BEM tolerance of the solves that need fields, by ``quick``.
BEM_TOLERANCE = {False: 1e-4, True: 3e-4}
#: Why ``quick`` draws no figures unless asked (the report's note).
QUICK_FIGURES_NOTE = (
    "--quick draws no figures unless --figures is given: importing matplotlib and drawing "
    "the first figure alone take about a third of its 2 s budget on a 2-core machine "
    "(benchmarks/reproduce_speed.py); a full run draws them all")


def _output_folder(out_dir) -> Path:
    """``out_dir`` as a folder that exists, refused in one line when it cannot be one (an
    empty string is not the current folder: an unset variable in a script)."""
    if not isinstance(out_dir, (str, os.PathLike)) or not os.fspath(out_dir).strip():
        raise ValueError(f"out_dir must be a folder path, got {out_dir!r}")
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise ValueError(f"out_dir {out} is a file, not a folder")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise OSError(f"{out}: cannot create the output folder ({error.strerror or error})") \
            from None
    return out


def reproduce(out_dir="results", *, quick: bool = False, from_scratch: bool = False,
              figures: bool | None = None, progress: bool = True,
              extra_steps: Sequence[tuple[str, Callable[[RunContext], None]]] = ()
              ) -> ReproductionReport:
    """Reproduce the paper's tables and figures into ``out_dir``, with ``report.md``.

    Parameters
    ----------
    out_dir : str or Path
        Output folder (created if missing).
    quick : bool
        Every number of the report at less cost: the same shipped converged tables as a
        full run where their stored error is below the comparison's tolerance (Hertz
        check, P0 at nu = 0.5, Table 1, eq. 8's deviation, the load curves of Table 2,
        Figs. 4/6 and the modulus bias); the BEM fields of Fig. 3 to a tolerance of 3e-4
        (1e-4); Table 2's pointwise fits at 8 depths (36); 3 of the 14 tungsten tests
        (only their sheets are read); and no figures unless ``figures=True``. With
        ``from_scratch``, Table 1 is 4 depths on 48 x 48 cells (10 on 128 x 128).
    from_scratch : bool
        Recompute every BEM number (Table 1 on the same 128-cell grid, the Hertz check,
        P0 at nu = 0.5, the load curves) instead of taking it from the shipped converged
        tables where their stored error is below the comparison's tolerance.
    figures : bool, optional
        Draw and save the figures (matplotlib, the ``plot`` extra). Default: a full run
        draws them, ``quick`` does not (importing matplotlib and the first figure alone
        cost about a third of its budget). Skipped figures are listed in the report:
        every number and table is the same either way.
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
    ValueError
        ``out_dir`` is empty, not a path, or a file.
    OSError
        ``out_dir`` cannot be created (its path in the message).
    """
    out = _output_folder(out_dir)
    figures = (not quick) if figures is None else bool(figures)
    if figures and importlib.util.find_spec("matplotlib") is None:
        # refused before any work (the figures are drawn late in the run)
        raise ModuleNotFoundError(
            "No module named 'matplotlib': the figures need it (pip install "
            "'nanoindent_ase[plot]'), or pass figures=False (--no-figures)",
            name="matplotlib")
    start, cpu_start = time.perf_counter(), time.process_time()
    ctx = RunContext(
        out=out, quick=quick, from_scratch=from_scratch, tol=BEM_TOLERANCE[bool(quick)],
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
    if quick:
        ctx.notes.append(
            "--quick: the same numbers from shipped tables as a full run; the BEM to "
            f"{ctx.tol:.0e} (a full run: {BEM_TOLERANCE[False]:.0e})"
            + (f", Table 1 at {len(ctx.table1_h)} depths on {ctx.table1_grid} x "
               f"{ctx.table1_grid} cells" if from_scratch else "")
            + f"; Table 2 fitted at {table2_depths_nm(True).size} depths "
            f"({table2_depths_nm(False).size}); the tungsten averages over the first "
            f"{QUICK_TUNGSTEN_TESTS} tests (every test).")
    if ctx.skipped_figures:
        why = QUICK_FIGURES_NOTE if quick else "--no-figures"
        ctx.notes.append(f"Figures not drawn ({why}): " + ", ".join(ctx.skipped_figures) + ".")
    flags = [(quick, "--quick"), (from_scratch, "--from-scratch"),
             (quick and figures, "--figures"), (not quick and not figures, "--no-figures")]
    command = " ".join(["nanoindent reproduce"] + [flag for on, flag in flags if on])
    ctx.write_text("report.md", report_markdown(
        ctx.comparisons, ctx.files, ctx.notes, command=command,
        seconds=time.process_time() - cpu_start))
    return ReproductionReport(out, tuple(ctx.comparisons), tuple(ctx.files),
                              time.perf_counter() - start, quick, tuple(ctx.notes),
                              from_scratch, time.process_time() - cpu_start,
                              tuple(step_seconds), figures)
