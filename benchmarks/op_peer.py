"""Oliver-Pharr and calibration against the peer package ``micromechanics`` (PyPI, MIT).

Run: ``python -m benchmarks.op_peer`` (needs the optional ``bench`` extra,
``pip install micromechanics``; skipped with a message when it is missing). On the
shared Agilent files, each code: calibrates frame compliance and area function on
``FS_Calibration.xls`` (E = 72 GPa, nu = 0.18), applies the calibration back to it and
to the CSM file ``NiAl_GM3.xls`` (nu = 0.3), and prints E and H (medians per contact-depth
band, from the CSM stiffness), the calibration and its CPU time. Ours runs twice: in the
peer's convention (gamma = 1, beta = 1: same area function meaning) and with our defaults
(refined TD gamma, beta = 1.034). Areas are compared as areas (both in nm^2 at hc in nm),
not as coefficient lists.
"""

from __future__ import annotations

import contextlib
import io
import time
import warnings
from pathlib import Path

import numpy as np

DATA = Path(__file__).resolve().parents[2] / "shared" / "data" / "instruments" / "agilent"
FS, NIAL = DATA / "FS_Calibration.xls", DATA / "NiAl_GM3.xls"
BANDS_NM = ((25, 50), (50, 100), (100, 200), (200, 400), (400, 800), (800, 1500))
AREA_AT_NM = (50, 100, 200, 500, 1000, 1500)


def _bands(hc, E, H) -> str:
    cells = []
    for low, high in BANDS_NM:
        m = (hc >= low) & (hc < high) & np.isfinite(E)
        cells.append(f"{np.median(E[m]):6.1f}/{np.median(H[m]):5.2f}" if np.any(m) else "   -  ")
    return "  ".join(cells)


def _peer(path, nu, tip=None):
    from micromechanics.indentation import Indentation

    with contextlib.redirect_stdout(io.StringIO()):
        i = Indentation(str(path), nuMat=nu, tip=tip, model={"cropSlopeToLoading": False})
    return i


def peer_run():
    from micromechanics.indentation import Tip

    start = time.process_time()
    i = _peer(FS, 0.18)
    read = time.process_time() - start
    start = time.process_time()
    with contextlib.redirect_stdout(io.StringIO()):
        i.calibration(eTarget=72.0)
    calib = time.process_time() - start
    prefactors, compliance_um = list(i.tip.areaPrefactors), float(i.tip.compliance)
    out = {"read": read, "calibrate": calib, "prefactors": prefactors,
           "compliance_nm_per_mN": compliance_um * 1e3}
    for name, path, nu in (("FS", FS, 0.18), ("NiAl", NIAL, 0.3)):
        tip = Tip(shape=list(prefactors), compliance=compliance_um)
        i = _peer(path, nu, tip)
        start = time.process_time()
        hc, E, H = [], [], []
        with contextlib.redirect_stdout(io.StringIO()):
            for _ in i:
                i.analyse()
                hc.append(np.asarray(i.hc) * 1e3)
                E.append(np.asarray(i.modulus))
                H.append(np.asarray(i.hardness))
        out[name] = (time.process_time() - start, np.concatenate(hc), np.concatenate(E),
                     np.concatenate(H))
    return out


def ours_run(gamma, beta):
    from nanoindent_ase.io import read_curves
    from nanoindent_ase.oliverpharr import calibrate, oliver_pharr

    start = time.process_time()
    fs, nial = read_curves(FS), read_curves(NIAL)
    read = time.process_time() - start
    start = time.process_time()
    calibration = calibrate(fs, modulus_GPa=72.0, poisson=0.18, gamma=gamma, beta=beta)
    out = {"read": read, "calibrate": time.process_time() - start, "calibration": calibration}
    for name, curves, nu in (("FS", fs, 0.18), ("NiAl", nial, 0.3)):
        start = time.process_time()
        result = oliver_pharr(curves, poisson=nu, calibration=calibration, gamma=gamma, beta=beta)
        seconds = time.process_time() - start
        cat = np.concatenate
        profiles = result.profiles
        out[name] = (seconds, cat([p.hc_nm for p in profiles]), cat([p.E_GPa for p in profiles]),
                     cat([p.H_GPa for p in profiles]))
        out[name + " unloadings"] = result.summary()
    return out


def main() -> None:
    warnings.simplefilter("ignore")
    try:
        import micromechanics  # noqa: F401
    except ImportError:
        print("micromechanics is not installed (pip install micromechanics, the 'bench' extra): "
              "peer comparison skipped")
        peer = None
    else:
        peer = peer_run()
    runs = {"ours gamma=1 beta=1": ours_run(1.0, 1.0), "ours refined": ours_run("refined", None)}
    if peer is not None:
        runs = {"micromechanics": peer, **runs}
    print("E/H (GPa) medians from CSM per hc band (nm): "
          + "  ".join(f"{lo}-{hi}" for lo, hi in BANDS_NM))
    for name, run in runs.items():
        print(f"\n== {name}: read {run['read']:.2f} s, calibration {run['calibrate']:.2f} s CPU")
        if "prefactors" in run:
            coefficients, compliance = run["prefactors"], run["compliance_nm_per_mN"]
        else:
            cal = run["calibration"]
            coefficients, compliance = list(cal.area_coefficients), cal.frame_compliance_nm_per_mN
            print(f"   compliance error +-{cal.frame_compliance_err_nm_per_mN:.3g} nm/mN, "
                  f"calibrated hc {cal.depth_range_nm[0]:.0f}-{cal.depth_range_nm[1]:.0f} nm")
        print(f"   frame compliance {compliance:.4g} nm/mN; area coefficients (nm) "
              + ", ".join(f"{c:.4g}" for c in coefficients))
        area = [sum(c * x ** (2.0 ** (1 - k)) for k, c in enumerate(coefficients))
                for x in AREA_AT_NM]
        run["area"] = area
        print("   A(hc) nm^2 at " + ", ".join(f"{x}: {a:.4g}" for x, a in zip(AREA_AT_NM, area)))
        for key in ("FS", "NiAl"):
            seconds, hc, E, H = run[key]
            print(f"   {key:5s} ({seconds:.2f} s CPU) {_bands(hc, E, H)}")
        for key in ("FS unloadings", "NiAl unloadings"):
            if key in run:
                s = run[key]
                print(f"   {key}: E {s['E_GPa_mean']:.1f} +- {s['E_GPa_std']:.1f}, "
                      f"H {s['H_GPa_mean']:.2f} +- {s['H_GPa_std']:.2f} GPa "
                      f"(n = {s['E_GPa_n']})")
    if peer is not None:
        ratio = np.array(runs["ours gamma=1 beta=1"]["area"]) / np.array(peer["area"])
        print("\narea ours (gamma=1, beta=1) / micromechanics at "
              + ", ".join(f"{x} nm: {r:.3f}" for x, r in zip(AREA_AT_NM, ratio)))


if __name__ == "__main__":
    main()
