"""Tip bluntness from the tungsten calibration curves (14 tests), with and without TD,
with the thermal drift off (the published analysis) and on.

Run: python examples/fit_tungsten.py [--exact] [--plot fig.png]

Prints, per test, the surface, the first pop-in, the Hertz-equivalent radius at the
publisher's E* = 309.1 GPa (published 178 nm) and the bluntness d of the paper's tip with
and without tangential displacements, each with its error (profile likelihood, correlated
residuals, window systematic) and quality flags; then the batch summary (mean, test-to-test
std, standard error of the mean) over the reliable tests, for drift off and on.
"""

import argparse
import warnings
from pathlib import Path

import numpy as np

from nanoindent_ase.fitting import CurveOptions, fit_bluntness
from nanoindent_ase.io import read_curves

DATA = Path(__file__).resolve().parents[1] / "data" / "tungsten" / "Tungsten_TipRadius.xlsx"


def _summary(values):
    v = np.asarray(values, dtype=float)
    std = v.std(ddof=1)
    return f"{v.mean():.3f} +- {std:.3f} (sem {std / np.sqrt(v.size):.3f}, n = {v.size})"


def main():
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--exact", action="store_true", help="also fit the exact tip")
    parser.add_argument("--plot", help="figure of the fits and pointwise d (Fig. 5 style)")
    args = parser.parse_args()
    tips = ["berkovich"] + (["berkovich-exact"] if args.exact else [])
    curves = read_curves(DATA)
    models = {"td": True, "no-td": False}
    results = {}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # h/d > 1 for the paraboloid cap: reported below
        for drift in (False, True):
            options = CurveOptions(drift=drift)  # one preparation for every test
            for tip in tips:
                for model, tangential in models.items():
                    results[drift, tip, model] = [
                        fit_bluntness(c, reduced_modulus_GPa=309.1, poisson=0.28,
                                      tangential=tangential, tip=tip, options=options)
                        for c in curves]
    first = results[False, "berkovich", "td"]
    print(f"{'test':<8}{'surface':>8}{'pop-in':>8}{'R (nm)':>8}{'d TD':>14}{'d no-TD':>14}"
          "  flags")
    for i, c in enumerate(curves):
        f, g = first[i], results[False, "berkovich", "no-td"][i]
        pop = "-" if f.pop_in_load_mN is None else f"{f.pop_in_load_mN:.2f}"
        print(f"{c.name:<8}{f.preparation.surface.depth_nm:>8.2f}{pop:>8}"
              f"{f.hertz.radius_nm:>8.1f}{f.d_nm:>8.2f} +-{f.d_err_nm:>4.2f}"
              f"{g.d_nm:>8.2f} +-{g.d_err_nm:>4.2f}  {', '.join(f.flags)}")
    for drift in (False, True):
        keep = [i for i, f in enumerate(results[drift, "berkovich", "td"]) if f.reliable]
        fits = results[drift, "berkovich", "td"]
        shift = np.mean([fits[i].preparation.drift.shift_nm for i in keep])
        print(f"\ndrift {'on' if drift else 'off'} (mean depth shift at the peak "
              f"{shift:+.2f} nm): Hertz R = "
              f"{_summary([fits[i].hertz.radius_nm for i in keep])} nm (published 178 nm)")
        for tip in tips:
            for model in models:
                fits = results[drift, tip, model]
                ok = [fits[i] for i in keep]
                err = np.sqrt(np.mean([f.d_err_nm ** 2 for f in ok]))
                print(f"  {tip:>16} {model:<6}: d = {_summary([f.d_nm for f in ok])} nm, "
                      f"rms per-test error {err:.2f} nm, h/d up to "
                      f"{max(f.max_h_over_d for f in ok):.2f}")
    if args.plot:
        from nanoindent_ase.fitting.plots import plot_fits

        keep = [f.reliable for f in first]
        plot_fits({tangential: [f for f, k in zip(results[False, "berkovich", m], keep) if k]
                   for m, tangential in models.items()}, args.plot)
        print(f"figure: {args.plot}")


if __name__ == "__main__":
    main()
