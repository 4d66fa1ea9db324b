"""Fit every test of every file of a folder or glob: one row per test, failures included.

``fit_batch(["data/", "runs/*.hld"], reduced_modulus_GPa=309.1, poisson=0.28,
out="results", options=CurveOptions(drift=False))`` writes ``fits.csv`` and ``fits.json``
(rows and the batch summary) and, with figures, one PNG per test (data, fits, residuals,
surface, h0, window and pop-ins). A file that cannot be read or a test that cannot be
fitted is a row with its error; the rest goes on.
"""

from __future__ import annotations

import csv
import glob
import json
import re
import warnings
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from .options import CurveOptions, check_tangential, resolve_curve_options
from .results import model_label

if TYPE_CHECKING:
    from .results import BluntnessFit, ModulusFit

__all__ = ["BatchResult", "BatchRow", "expand_inputs", "fit_batch", "summarise",
           "check_output_dir"]

_SKIP = re.compile(r"(^readme|\.md$|\.rst$|\.json$|\.png$|\.pdf$|^\.|^fits\.csv$)",
                   re.IGNORECASE)


@dataclass(frozen=True)
class BatchRow:
    """One test of one file (NaN/None where not computed; ``error`` set on failure)."""

    file: str
    test: str
    status: str
    error: str = ""
    points: int | None = None
    surface_nm: float | None = None
    surface_method: str = ""
    h0_nm: float | None = None
    drift_applied: bool | None = None
    drift_rate_nm_per_s: float | None = None
    drift_source: str = ""
    drift_shift_nm: float | None = None
    pop_ins: int | None = None
    pop_in_load_mN: float | None = None
    pop_in_depth_nm: float | None = None
    pop_in_burst_nm: float | None = None
    window_start_nm: float | None = None
    window_end_nm: float | None = None
    d_td_nm: float | None = None
    d_td_err_nm: float | None = None
    d_td_ci95_nm: str = ""
    d_no_td_nm: float | None = None
    d_no_td_err_nm: float | None = None
    hertz_radius_nm: float | None = None
    hertz_exponent: float | None = None
    reduced_modulus_GPa: float | None = None
    reduced_modulus_err_GPa: float | None = None
    reduced_modulus_no_td_GPa: float | None = None
    hertz_modulus_GPa: float | None = None
    flags: str = ""
    reliable: bool = False
    figure: str = ""

    def to_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict) -> BatchRow:
        return cls(**data)


@dataclass(frozen=True)
class BatchResult:
    """Rows, the summary over reliable rows, and the files written."""

    rows: tuple
    summary: dict
    files: tuple = field(default=())
    #: With ``keep_fits``: per test, a dict tangential (True/False) -> fit result (None
    #: where it failed). Not serialised.
    fits: tuple = field(default=(), repr=False)

    def to_dict(self) -> dict:
        return {"rows": [r.to_dict() for r in self.rows], "summary": self.summary,
                "files": list(self.files)}

    @classmethod
    def from_dict(cls, data: dict) -> BatchResult:
        """Inverse of :meth:`to_dict` (without the fits)."""
        return cls(tuple(BatchRow.from_dict(r) for r in data["rows"]), dict(data["summary"]),
                   tuple(data.get("files", ())))


def expand_inputs(inputs) -> list[Path]:
    """Files from paths, folders (recursively, data files only) and glob patterns."""
    if isinstance(inputs, (str, Path)):
        inputs = [inputs]
    files: list[Path] = []
    for item in inputs:
        text = str(item)
        path = Path(text)
        if path.is_dir():
            found = sorted(p for p in path.rglob("*") if p.is_file()
                           and not _SKIP.search(p.name))
        elif path.exists():
            found = [path]
        else:
            found = sorted(Path(p) for p in glob.glob(text, recursive=True) if Path(p).is_file())
            if not found:
                raise FileNotFoundError(f"{text}: no such file, folder or matching files")
        files += [p for p in found if p not in files]
    return files


def check_output_dir(out) -> Path:
    """The output folder, created and probed for writing before any work."""
    if isinstance(out, (str, Path)) and not str(out).strip():
        # Path("") is the current folder: an empty string is a mistake, not a choice.
        raise ValueError("out must be a folder path, got an empty string")
    path = Path(out)
    if path.exists() and not path.is_dir():
        raise OSError(f"{path}: exists and is not a folder")
    try:
        (path / "figures").mkdir(parents=True, exist_ok=True)
        probe = path / ".write_probe"
        probe.write_text("")
        probe.unlink()
    except OSError as error:
        raise OSError(f"{path}: cannot write results there ({error.strerror or error})") \
            from None
    return path


def _value(x):
    return None if x is None or (isinstance(x, float) and not np.isfinite(x)) else x


def _row(path, curve, fits: dict, error: str, figure: str) -> BatchRow:
    main = next((f for f in fits.values() if f is not None), None)
    file, test = str(path), curve.name if curve is not None else ""
    if main is None:
        return BatchRow(file, test, "failed", error=error, figure=figure)
    prep = main.preparation
    first = prep.pop_ins[0] if prep.pop_ins else None
    td, no_td = fits.get(True), fits.get(False)
    flags = sorted({f for fit in fits.values() if fit is not None for f in fit.flags})
    reliable = all(fit.reliable for fit in fits.values() if fit is not None)
    is_modulus = not hasattr(main, "global_d_nm")
    drift = prep.drift
    return BatchRow(
        file, test, "ok" if reliable else "flagged", error=error, points=int(main.depth_nm.size),
        surface_nm=prep.surface.depth_nm, surface_method=prep.surface.method,
        h0_nm=main.contact_nm, drift_applied=None if drift is None else drift.applied,
        drift_rate_nm_per_s=None if drift is None else drift.rate_nm_per_s,
        drift_source="" if drift is None else drift.source,
        drift_shift_nm=None if drift is None else drift.shift_nm, pop_ins=len(prep.pop_ins),
        pop_in_load_mN=None if first is None else first.load_mN,
        pop_in_depth_nm=None if first is None else first.depth_nm,
        pop_in_burst_nm=None if first is None else first.jump_nm,
        window_start_nm=prep.window.get("start_depth_nm"),
        window_end_nm=prep.window.get("end_depth_nm"),
        d_td_nm=None if td is None or is_modulus else td.d_nm,
        d_td_err_nm=None if td is None or is_modulus else _value(td.d_err_nm),
        d_td_ci95_nm="" if td is None or is_modulus or td.d_ci95_nm is None
        else f"{td.d_ci95_nm[0]:.4g}..{td.d_ci95_nm[1]:.4g}",
        d_no_td_nm=None if no_td is None or is_modulus else no_td.d_nm,
        d_no_td_err_nm=None if no_td is None or is_modulus else _value(no_td.d_err_nm),
        hertz_radius_nm=main.hertz.radius_nm, hertz_exponent=main.hertz_exponent,
        reduced_modulus_GPa=main.reduced_modulus_GPa,
        reduced_modulus_err_GPa=_value(main.reduced_modulus_err_GPa),
        reduced_modulus_no_td_GPa=None if no_td is None else no_td.reduced_modulus_GPa,
        hertz_modulus_GPa=main.hertz.reduced_modulus_GPa, flags=";".join(flags),
        reliable=reliable, figure=figure)


def _stats(values, errors=None) -> dict | None:
    v = np.asarray([x for x in values if x is not None], dtype=float)
    if v.size == 0:
        return None
    std = float(v.std(ddof=1)) if v.size > 1 else 0.0
    out = {"n": int(v.size), "mean": float(v.mean()), "std": std,
           "sem": std / np.sqrt(v.size) if v.size > 1 else None, "median": float(np.median(v))}
    if errors is not None:
        e = np.asarray([x for x in errors if x is not None], dtype=float)
        if e.size == v.size and v.size > 1:
            within = float(np.mean(e ** 2))
            # Random-effects view: the spread beyond the per-test errors is real test-to-
            # test variation; each test's total error adds it in quadrature.
            out["mean_error"] = float(np.sqrt(within))
            out["between_test_std"] = float(np.sqrt(max(std ** 2 - within, 0.0)))
            out["errors_cover_spread"] = bool(within >= 0.5 * std ** 2)
    return out


def summarise(rows) -> dict:
    """Mean, test-to-test std and standard error of the mean over the reliable rows."""
    good = [r for r in rows if r.reliable]
    return {
        "tests": len(rows), "reliable": len(good),
        "failed": sum(r.status == "failed" for r in rows),
        "flagged": sum(r.status == "flagged" for r in rows),
        "d_td_nm": _stats([r.d_td_nm for r in good], [r.d_td_err_nm for r in good]),
        "d_no_td_nm": _stats([r.d_no_td_nm for r in good], [r.d_no_td_err_nm for r in good]),
        "hertz_radius_nm": _stats([r.hertz_radius_nm for r in good]),
        "reduced_modulus_GPa": _stats([r.reduced_modulus_GPa for r in good],
                                      [r.reduced_modulus_err_GPa for r in good]),
    }


def _shared_lookup(lookups: dict, tip, material, poisson, indenter, tangential: bool,
                   options: CurveOptions):
    """The batch's P0 lookup of ``tip`` for ``(tangential, nu)``, built at the first curve
    that needs it (``nu`` the explicit or file's Poisson ratio, else the material's, as
    :func:`fit_bluntness` resolves it); None where ``nu`` cannot be resolved here (the fit
    then builds its own and reports the problem)."""
    from ..validation import check_poisson
    from .core import resolve_moduli
    from .p0 import fit_p0_model, p0_lookup

    try:
        if poisson is not None:
            nu = check_poisson(poisson, "poisson")
        else:  # the batch's one material, resolved once
            if "material nu" not in lookups:
                lookups["material nu"] = None
                lookups["material nu"] = resolve_moduli(material, indenter=indenter,
                                                        need_modulus=False).poisson
            nu = lookups["material nu"]
    except (ValueError, TypeError):
        return None
    if nu is None:
        return None
    key = (tangential, nu)
    if key not in lookups:
        lookups[key] = p0_lookup(fit_p0_model(tip, nu, tangential=tangential,
                                              h_over_d_max=options.max_h_over_d))
    return lookups[key]


def _safe(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9._-]+", "_", name).strip("_") or "test"


def _check_sample(material, reduced_modulus_GPa, poisson, indenter) -> None:
    """The batch's sample and indenter, checked once before any file is read (not one
    failed row per test for a misspelt material or a modulus in Pa)."""
    from ..indentation import resolve_indenter, sample_moduli
    from ..validation import check_modulus_GPa, check_poisson

    if poisson is not None:
        check_poisson(poisson, "poisson")
    if reduced_modulus_GPa is not None:
        check_modulus_GPa(reduced_modulus_GPa, "reduced_modulus_GPa")
    tip = resolve_indenter(indenter)
    if material is not None:
        sample_moduli(material, indenter=tip)


def _wanted_tests(tests) -> set[str] | None:
    """The lower-cased test names of ``tests`` (None: every test), as read_curves takes
    them: one name is a name, not its letters."""
    from ..io.readers import _requested_tests

    names = _requested_tests(tests)
    return None if names is None else {name.lower() for name in names}


#: fit_batch's own keywords (beyond the CurveOptions fields), for its TypeError.
_OWN = ("material", "reduced_modulus_GPa", "poisson", "indenter", "tip", "tangential",
        "method", "fit_modulus", "out", "figures", "progress", "tests", "keep_fits", "options")


def _tangential_values(tangential, models) -> tuple[bool, ...]:
    """The models to fit, as a tuple of ``tangential`` values (``models=`` deprecated)."""
    if models is not None:
        warnings.warn("fit_batch(models=...) is deprecated: give tangential=(True, False)",
                      DeprecationWarning, stacklevel=3)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", DeprecationWarning)
            return tuple(check_tangential(True, m) for m in models)
    values = (tangential,) if isinstance(tangential, (bool, np.bool_)) else tuple(tangential)
    if not values:
        raise ValueError("tangential must be True, False or a non-empty tuple of them")
    return tuple(dict.fromkeys(check_tangential(t) for t in values))


def fit_batch(inputs, *, material=None, reduced_modulus_GPa=None, poisson=None, indenter=None,
              tip=None, tangential=(True, False), method: str = "global",
              fit_modulus: bool = False, out=None, figures: bool = True, progress: bool = True,
              tests=None, keep_fits: bool = False, options: CurveOptions | None = None,
              **curve_options) -> BatchResult:
    """Fit every test of every file in `inputs` (paths, folders, globs).

    With a tip that carries its radius (``"sphere:5323"``) and ``fit_modulus`` the modulus
    is fitted at that radius (:func:`fit_modulus`, which has no ``method``: there
    ``method`` is checked but not used); otherwise the bluntness (:func:`fit_bluntness`
    by ``method``, ``"global"`` or ``"pointwise"``, ``fit_modulus`` joint). ``poisson`` defaults to
    the file's sample Poisson ratio. ``tangential`` is True, False or both ``(True,
    False)`` (the default: the rows' ``d_td_nm`` and ``d_no_td_nm``). ``options`` (a
    :class:`CurveOptions`) and keyword overrides of its fields prepare every test the same
    way (window, drift, surface, pop-in).
    """
    from ..io import read_curves
    from ..model import ModelValidityWarning
    from .bluntness import check_fit_method, fit_bluntness
    from .modulus import fit_modulus as fit_modulus_at
    from .p0 import resolve_tip

    models = _tangential_values(tangential, curve_options.pop("models", None))
    opts = resolve_curve_options(options, curve_options, "fit_batch", _OWN)
    method = check_fit_method(method)  # before any file is read: not one failed row per test
    tip_obj = resolve_tip(tip)
    radius_nm = getattr(tip_obj, "radius_nm", None)
    sphere = radius_nm is not None
    if material is None and reduced_modulus_GPa is None and not fit_modulus:
        raise ValueError("give a material, a reduced modulus or fit the modulus")
    if sphere and not fit_modulus:
        raise ValueError(f"tip {tip_obj.label()} has its radius: use fit_modulus=True")
    _check_sample(material, reduced_modulus_GPa, poisson, indenter)
    wanted = _wanted_tests(tests)
    files = expand_inputs(inputs)
    out_dir = None if out is None else check_output_dir(out)
    jobs = []
    rows = []
    kept = []
    for path in files:
        try:
            curves = read_curves(path)
        except (ValueError, OSError) as error:
            rows.append(BatchRow(file=str(path), test="", status="failed",
                                 error=f"{type(error).__name__}: {error}"))
            continue
        jobs += [(path, c) for c in curves if wanted is None or c.name.lower() in wanted]
    # One P0 model per (tangential, nu) for a tip without a table (a BEM spline takes
    # seconds), and one P0 lookup per (tangential, nu) for the bluntness fits (the fits'
    # Hermite table of the model, 0.4 ms to build): held here for this batch only.
    p0_cache: dict = {}
    lookups: dict = {}
    limit = None
    if radius_nm is not None and opts.max_h_over_d is not None:
        limit = opts.max_h_over_d
    elif radius_nm is not None and jobs:  # the sphere case
        deepest = max(float(np.ptp(c.depth_nm)) for _, c in jobs) / radius_nm
        limit = float(min(0.95, 1.5 * deepest + 0.01))
    figure_names: set[str] = set()
    iterator = jobs
    if progress and len(jobs) > 5:
        from tqdm.auto import tqdm

        iterator = tqdm(jobs, desc="fitting", unit="test")
    for path, curve in iterator:
        nu = poisson
        if nu is None and material is None:
            info = getattr(curve, "info", None)
            nu = getattr(info, "sample_poisson", None) or curve.metadata.get("poissons_ratio")
        fits: dict[bool, BluntnessFit | ModulusFit] = {}
        errors = []
        for with_td in models:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", ModelValidityWarning)
                warnings.simplefilter("ignore", UserWarning)
                try:
                    if sphere:
                        key = (with_td, nu)
                        if key not in p0_cache:
                            from ..validation import check_poisson
                            from .p0 import fit_p0_model

                            p0_cache[key] = fit_p0_model(
                                tip_obj, check_poisson(nu), tangential=with_td,
                                h_over_d_max=limit)
                        fits[with_td] = fit_modulus_at(
                            curve, None, material, tangential=with_td, poisson=nu,
                            indenter=indenter, tip=tip_obj, p0_model=p0_cache[key],
                            options=opts)
                    else:
                        fits[with_td] = fit_bluntness(
                            curve, material, tangential=with_td, method=method,
                            reduced_modulus_GPa=reduced_modulus_GPa, poisson=nu,
                            indenter=indenter, tip=tip_obj, fit_modulus=fit_modulus,
                            options=opts,
                            p0_model=_shared_lookup(lookups, tip_obj, material, nu,
                                                    indenter, with_td, opts))
                except (ValueError, ArithmeticError) as error:
                    errors.append(f"{model_label(with_td)}: {error}")
        figure = ""
        if out_dir is not None and figures and any(f is not None for f in fits.values()):
            from ..plotting.save import unique_name
            from .plots import plot_test

            name = unique_name(_safe(f"{path.stem}_{curve.name}"), figure_names)
            labelled = {model_label(k): v for k, v in fits.items() if v is not None}
            fig = plot_test(curve, labelled,
                            title=f"{path.name} {curve.name}")
            fig.savefig(out_dir / "figures" / name, dpi=90)
            figure = str(Path("figures") / name)
        rows.append(_row(path, curve, fits, "; ".join(errors), figure))
        if keep_fits:
            kept.append({m: fits.get(m) for m in models})
    summary = summarise(rows)
    written = []
    if out_dir is not None:
        table = [r.to_dict() for r in rows]
        with open(out_dir / "fits.csv", "w", newline="") as handle:
            writer = csv.DictWriter(handle, fieldnames=list(table[0]) if table else ["file"])
            writer.writeheader()
            writer.writerows(table)
        (out_dir / "fits.json").write_text(json.dumps({"rows": table, "summary": summary},
                                                      indent=1, default=float))
        written = [str(out_dir / "fits.csv"), str(out_dir / "fits.json")]
    return BatchResult(tuple(rows), summary, tuple(written), tuple(kept))
