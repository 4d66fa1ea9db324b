"""Depth points per second of ``load_curve(method="table")``, against the previous
implementation's per-call sequence measured in the same run.

Run: ``python -m benchmarks.table_throughput [--points 200000] [--repeats 7]``.

- ``load_curve("LiF-paper", ..., method="table")`` on ``--points`` depths: the public entry
  point (material look-up, validation, P0 model, eq. 17 and its derivative).
  Target: >= 1e7 points/s.
- the baseline: :func:`baseline_load_curve`, a faithful copy of the sequence
  ``load_curve`` ran before the table path was fused (commit e3aa36e): the depths
  validated twice, ``P0Model._depths`` copying them, the table's ``__call__`` and
  ``derivative`` each running their own checks and their own ``q`` (about four passes of
  the spline search per point), and eq. 17 on whole arrays. Its numbers are checked
  against the new path (same loads and stiffness to round-off).
- the bare table lookup (``table(h, nu)`` on the same depths) in the same run: the ratio
  ``load_curve / lookup`` is the figure machine load cancels from.

CPU time (``time.process_time``), the variants interleaved, best of ``--repeats``, in two
patterns of use: each result kept until the next call returns (``curve = load_curve(...)``
in a loop: the allocator reuses the previous call's memory) and each result dropped
before the next call (the memory of a call is fresh, page-faulted pages: the new path
allocates half the baseline's); the minor page faults per call are printed for both.
"""

from __future__ import annotations

import argparse
import resource
import time
import warnings

import numpy as np

from nanoindent_ase import BluntedBerkovich, load_curve
from nanoindent_ase.indentation import sample_moduli
from nanoindent_ase.model.curves import LoadCurve
from nanoindent_ase.model.p0 import P0Model
from nanoindent_ase.model.universal import load_table
from nanoindent_ase.validation import check_length_nm, check_lengths_nm, check_poisson

D_NM = 31.7  # LiF, the paper's bluntness
NM2_GPA_TO_MN = 1e-6


def _baseline_h_over_d_checked(tip, h_over_d):
    """``P0Model._depths`` as it was: a copy, then min/max and the tip's depth limit."""
    values = np.asarray(h_over_d)
    h = np.atleast_1d(values.astype(float))
    low, high = float(h.min()), float(h.max())
    if not (low > 0 and np.isfinite(high)):
        raise ValueError("h_over_d must be positive and finite")
    message = tip.depth_limit_error(high)
    if message:
        raise ValueError(message)
    return h


def baseline_load_curve(material, *, bluntness_nm, depth_nm, indenter, tol=1e-4):
    """``load_curve(material, method="table")`` as the previous implementation ran it,
    step by step (validation, curve depths, P0 model, table value and derivative by two
    checked calls, eq. 17 on whole arrays)."""
    tip = BluntedBerkovich()
    # indentation.load_curve: the unit-confusion checks, then the sample's moduli
    check_length_nm(bluntness_nm, "bluntness_nm", allow_none=True)
    check_lengths_nm(depth_nm, "depth_nm", allow_zero=True)
    moduli = sample_moduli(material, indenter=indenter)
    modulus, nu = moduli.reduced_modulus_GPa, check_poisson(moduli.poisson)
    # curves.curve_depths
    depth = check_lengths_nm(depth_nm, "depth_nm")
    h_over_d = tip.h_over_d(depth, bluntness_nm)
    tip.validity_warning(float(h_over_d.max()))
    model = P0Model.create(tip, nu, method="table", tol=tol,
                           h_over_d_max=float(h_over_d.max()),
                           h_over_d_min=float(h_over_d.min()))
    # P0Model.evaluate for a table: its own checks, then __call__ and derivative
    h = _baseline_h_over_d_checked(tip, h_over_d)
    table = model._source
    P0 = np.asarray(table(h, nu, tangential=True), dtype=float)
    dP0 = np.asarray(table.derivative(h, nu, tangential=True), dtype=float)
    # load.load_and_stiffness: its checks, h/d again, eq. 17 and its derivative
    depth_checked = np.asarray(depth).astype(float, copy=False)
    if not np.all(np.isfinite(depth_checked)) or not np.all(depth_checked > 0):
        raise ValueError("depth_nm must be positive")
    E = np.asarray(modulus).astype(float, copy=False)
    if not np.all(np.isfinite(E)):
        raise ValueError("modulus")
    h_over_d = tip.h_over_d(depth_checked, bluntness_nm)
    length = depth_checked / tip.depth_over_length(h_over_d)
    load = np.pi * E * depth_checked
    load *= length
    load *= P0
    load *= NM2_GPA_TO_MN
    d_hl = (1.0 + tip.length_exponent) * length
    dP0_dh = h_over_d / depth_checked
    dP0_dh *= dP0
    slope = d_hl * P0
    slope += (depth_checked * length) * dP0_dh
    slope *= np.pi * E * NM2_GPA_TO_MN
    return LoadCurve(depth_nm=depth, load_mN=load, stiffness_mN_per_nm=slope, P0=P0,
                     reduced_modulus_GPa=float(modulus), poisson=nu,
                     bluntness_nm=float(bluntness_nm), tip=tip.label(), tangential=True,
                     method="table", error_estimate=model.error_estimate,
                     material=moduli.name, indenter=moduli.indenter)


def cpu(fn, *args):
    """``(CPU seconds, minor page faults, result)`` of one call."""
    faults = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
    start = time.process_time()
    out = fn(*args)
    seconds = time.process_time() - start
    return seconds, resource.getrusage(resource.RUSAGE_SELF).ru_minflt - faults, out


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--points", type=int, default=200_000)
    parser.add_argument("--repeats", type=int, default=7)
    args = parser.parse_args(argv)
    warnings.simplefilter("ignore")
    n = args.points
    depth = np.linspace(25.0 / n, 25.0, n)
    table = load_table("berkovich")

    def new():
        return load_curve("LiF-paper", bluntness_nm=D_NM, depth_nm=depth, indenter="paper",
                          method="table")

    def old():
        return baseline_load_curve("LiF-paper", bluntness_nm=D_NM, depth_nm=depth,
                                   indenter="paper")

    nu = new().poisson
    h = depth / D_NM

    def lookup():
        return table(h, nu)

    variants = (("new", new), ("old", old), ("lookup", lookup))
    best = {(name, kept): np.inf for name, _ in variants for kept in (True, False)}
    faults = {}
    curves = {}
    for _ in range(args.repeats):  # interleaved: the machine's load hits all alike
        for kept in (True, False):
            for name, fn in variants:
                if not kept:
                    curves.clear()  # nothing held: this call's memory is fresh
                t, count, out = cpu(fn)
                best[name, kept] = min(best[name, kept], t)
                faults[name, kept] = faults.get((name, kept), 0) + count / args.repeats
                curves[name] = out
    curves = {"new": new(), "old": old()}
    ratio = {key: float(np.max(np.abs(getattr(curves["new"], key) / getattr(curves["old"], key)
                                      - 1.0)))
             for key in ("load_mN", "stiffness_mN_per_nm", "P0")}

    for kept, pattern in ((True, "results kept"), (False, "results dropped")):
        rate_new, rate_old = n / best["new", kept], n / best["old", kept]
        print(f"{pattern}: load_curve(method='table'), {n} depths: {rate_new:10.3e} points/s "
              f"(target >= 1e7), {faults['new', kept]:.0f} page faults a call (mean)")
        print(f"{pattern}: baseline (previous per-call sequence): {rate_old:10.3e} points/s, "
              f"{faults['old', kept]:.0f} page faults a call")
        print(f"{pattern}: ratio new / baseline {rate_new / rate_old:.2f}; load_curve costs "
              f"{best['new', kept] / best['lookup', kept]:.2f} bare table lookups of the "
              f"same depths (baseline {best['old', kept] / best['lookup', kept]:.2f}; "
              f"lookup {n / best['lookup', kept]:.3e}/s)")
    print("same numbers: max relative difference new/baseline "
          + ", ".join(f"{key} {value:.1e}" for key, value in ratio.items()))


if __name__ == "__main__":
    main()
