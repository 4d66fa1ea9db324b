"""``nanoindent reproduce``: every file written, every number near the paper's and ours.

The reference values and tolerances live here, not in ``nanoindent_ase.reproduce``: the
paper's numbers with the largest tolerance accepted for each (the code's own tolerance
may not be looser, so loosening it there fails here), and our converged numbers (the
README's table) with the spread accepted between a run and the next.
"""

import json
import math

import pytest

from nanoindent_ase.cli import main

HERTZ = 2 * math.sqrt(2) / (3 * math.pi)  # 0.300105...

#: quantity -> (the paper's value, the largest |ours - paper| accepted). From the paper:
#: Table 1 (b, chi), Table 2 (d without TD; deviation = (d_noTD - d_TD)/d_noTD), P0 = 1.277
#: at nu = 0.5, "almost 5 %" load deviation at h = d (4.6 % by eq. 8 with b = 0.0617),
#: about 21 % tangential displacement; tungsten: 178 nm (micromechanics/indentationGUI).
PAPER = {
    "Hertz check P0 (paraboloid, nu = 0.5)": (HERTZ, 6e-4 * HERTZ),
    "P0 at nu = 0.5 (converged grid)": (1.277, 0.015 * 1.277),
    "P0 at nu = 0.5 (paper's 32 x 32 grid)": (1.277, 0.015 * 1.277),
    **{f"Table 1 b, nu = {nu:.1f}": (b, 0.08 * b) for nu, b in
       ((0.0, 0.0617), (0.1, 0.0556), (0.2, 0.0463), (0.3, 0.0338), (0.4, 0.0203))},
    **{f"Table 1 chi, nu = {nu:.1f}": (chi, 0.05) for nu, chi in
       ((0.0, 0.541), (0.1, 0.537), (0.2, 0.532), (0.3, 0.534), (0.4, 0.500))},
    "dev at h = d, nu = 0 (eq. 8), per cent": (4.6, 0.5),
    "max tangential displacement / h at h = d, nu = 0": (0.21, 0.015),
    "modulus bias E_TD/E_noTD (eq. 12), LiF": (1 - 0.0463, 0.005),  # b(0.2)
    "modulus bias E_TD/E_noTD (eq. 12), KCl": (1 - (0.0463 + 0.9 * (0.0338 - 0.0463)), 0.005),
    "Table 2 d without TD, LiF (nm)": (33.4, 0.015 * 33.4),
    "Table 2 d without TD, KCl (nm)": (32.9, 0.015 * 32.9),
    "Table 2 deviation, LiF (%)": (100 * (33.4 - 31.7) / 33.4, 1.0),
    "Table 2 deviation, KCl (%)": (100 * (32.9 - 31.5) / 32.9, 1.0),
    "Fig. 5 growth of pointwise d with TD over 7.5-25 nm, LiF": (0.0, 0.005),
    "Fig. 5 growth of pointwise d with TD over 7.5-25 nm, KCl": (0.0, 0.005),
    "tungsten Hertz-equivalent radius at E* = 309.1 GPa (nm)": (178.0, 0.05 * 178.0),
}

#: quantity -> (our converged value, accepted spread): the README's numbers.
GOLDEN = {
    "Hertz check P0 (paraboloid, nu = 0.5)": (0.30011, 5e-5),
    "P0 at nu = 0.5 (converged grid)": (1.2879, 2e-4),
    "P0 at nu = 0.5 (paper's 32 x 32 grid)": (1.2868, 2e-4),
    **{f"Table 1 b, nu = {nu:.1f}": (b, 2.5e-4) for nu, b in
       ((0.0, 0.0631), (0.1, 0.0557), (0.2, 0.0466), (0.3, 0.0352), (0.4, 0.0203))},
    **{f"Table 1 chi, nu = {nu:.1f}": (chi, 3e-3) for nu, chi in
       ((0.0, 0.519), (0.1, 0.517), (0.2, 0.514), (0.3, 0.510), (0.4, 0.507))},
    "dev at h = d, nu = 0 (eq. 8), per cent": (4.67, 0.05),
    "max tangential displacement / h at h = d, nu = 0": (0.213, 2e-3),
    "max interpenetration / h, without TD": (0.056, 2e-3),
    "max interpenetration / h, with TD": (0.014, 1e-3),
    "modulus bias E_TD/E_noTD (eq. 12), LiF": (0.9534, 5e-4),
    "modulus bias E_TD/E_noTD (eq. 12), KCl": (0.9636, 5e-4),
    "modulus bias from BEM stiffness, LiF (h_max = d)": (0.9534, 1e-3),
    "modulus bias from BEM stiffness, KCl (h_max = d)": (0.9633, 1e-3),
    "Table 2 d without TD, LiF (nm)": (33.33, 0.1),
    "Table 2 d without TD, KCl (nm)": (32.77, 0.1),
    "Table 2 deviation, LiF (%)": (4.88, 0.25),
    "Table 2 deviation, KCl (%)": (3.86, 0.25),
    "Fig. 5 growth of pointwise d without TD over 7.5-25 nm, LiF": (0.028, 6e-3),
    "Fig. 5 growth of pointwise d without TD over 7.5-25 nm, KCl": (0.022, 6e-3),
    "Fig. 5 growth of pointwise d with TD over 7.5-25 nm, LiF": (0.0, 1e-4),
    "Fig. 5 growth of pointwise d with TD over 7.5-25 nm, KCl": (0.0, 1e-4),
}

#: The README's tungsten numbers: means over the 13 tests with a pop-in (the full run;
#: --quick fits 3 of the 14 tests, so only the paper's tolerance applies to it).
GOLDEN_TUNGSTEN = {
    # 12 reliable tests, drift off as the file says (examples/fit_tungsten.py, README)
    "tungsten Hertz-equivalent radius at E* = 309.1 GPa (nm)": (178.9, 1.0),
    "tungsten bluntness d with TD (nm)": (8.48, 0.1),
    "tungsten bluntness d without TD (nm)": (9.71, 0.1),
}

FILES = ("table1.json", "fig2.png", "fig3.png", "fig4_6.png", "modulus_bias.json",
         "table2.json", "fig5.png", "tungsten.json", "fig5_tungsten.png", "report.md")


def _run(tmp_path, capsys, *flags, files=FILES):
    out = tmp_path / "results"
    assert main(["reproduce", "--out", str(out), "--json", *flags]) == 0
    report = json.loads(capsys.readouterr().out)
    for name in files:
        assert (out / name).is_file(), name
        assert (out / name).stat().st_size > 100, name
    return out, report, {c["quantity"]: c for c in report["comparisons"]}


def _check_against_references(by_name, golden=GOLDEN):
    for quantity, (paper, tolerance) in PAPER.items():
        c = by_name[quantity]
        assert c["paper"] == pytest.approx(paper, rel=1e-3), quantity
        # the code may not accept more than this test does
        assert c["tolerance"] <= tolerance * (1 + 1e-9), quantity
        assert abs(c["ours"] - paper) <= tolerance, (quantity, c["ours"])
        assert c["within_tolerance"] is True, quantity
    for quantity, (ours, spread) in golden.items():
        assert by_name[quantity]["ours"] == pytest.approx(ours, abs=spread), quantity
    for c in by_name.values():
        assert c["ours"] is not None and math.isfinite(c["ours"]), c
        assert c["source"], c["quantity"]
        if c["tolerance"] is not None:
            assert c["within_tolerance"], c


def test_reproduce_quick_with_figures(tmp_path, capsys):
    out, report, by_name = _run(tmp_path, capsys, "--quick", "--figures")
    _check_against_references(by_name)
    # converged tables serve where their stored error is below the tolerance, and say so
    for quantity in ("Hertz check P0 (paraboloid, nu = 0.5)", "Table 1 b, nu = 0.4",
                     "P0 at nu = 0.5 (converged grid)"):
        assert "shipped converged table" in by_name[quantity]["source"], quantity
    assert "BEM" in by_name["max tangential displacement / h at h = d, nu = 0"]["source"]
    text = (out / "report.md").read_text()
    assert "Table 1 b, nu = 0.0" in text and "![fig3.png](fig3.png)" in text
    assert "--from-scratch" in text and "shipped converged table" in text
    assert [name for name, _ in report["step_seconds"]][:3] == [
        "Hertz check", "P0 at nu = 0.5", "Table 1"]
    assert json.loads((out / "table1.json").read_text())[0]["poisson"] == 0.0
    assert report["figures"] is True
    # the JSON report reads back into the same object
    from nanoindent_ase.reproduce import ReproductionReport

    again = ReproductionReport.from_dict(report)
    assert again.to_dict() == report
    assert again.comparison("Table 1 b, nu = 0.0").paper == 0.0617


@pytest.mark.parametrize("flags", [("--quick",), ("--quick", "--no-figures")])
def test_quick_draws_no_figures_and_says_so(tmp_path, capsys, monkeypatch, flags):
    import importlib.util
    import sys

    # runs without matplotlib: any import of it fails, and it is reported missing
    monkeypatch.setitem(sys.modules, "matplotlib", None)
    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec",
                        lambda name, *a: None if name == "matplotlib" else real(name, *a))
    tables = tuple(name for name in FILES if not name.endswith(".png"))
    out, report, by_name = _run(tmp_path, capsys, *flags, files=tables)
    _check_against_references(by_name)  # the same numbers as with the figures
    assert report["figures"] is False and sorted(report["files"]) == sorted(tables)
    assert not list(out.glob("*.png"))
    text = (out / "report.md").read_text()
    assert "![" not in text and "--figures" not in text.splitlines()[2]
    skipped = next(n for n in report["notes"] if n.startswith("Figures not drawn"))
    assert "--figures" in skipped  # how to get them
    for name in FILES:
        if name.endswith(".png"):
            assert name in skipped, name
    # what --quick computes differently, in the report
    quick = next(n for n in report["notes"] if n.startswith("--quick:"))
    assert "3e-04" in quick and "8 depths (36)" in quick and "first 3 tests" in quick


def test_quick_is_explained_in_the_help(capsys):
    assert main(["reproduce", "--help"]) == 0
    text = " ".join(capsys.readouterr().out.split())
    for words in ("shipped converged tables", "3 of the 14 tungsten tests", "no figures",
                  "add --figures to draw them", "--no-figures"):
        assert words in text, words


def test_figures_and_no_figures_exclude_each_other(tmp_path, capsys):
    assert main(["reproduce", "--out", str(tmp_path), "--figures", "--no-figures"]) == 2
    assert "not allowed with" in capsys.readouterr().err


@pytest.mark.slow
def test_reproduce_full(tmp_path, capsys):
    _, report, by_name = _run(tmp_path, capsys)
    assert report["quick"] is False and report["from_scratch"] is False
    _check_against_references(by_name, {**GOLDEN, **GOLDEN_TUNGSTEN})


@pytest.mark.slow
def test_reproduce_from_scratch_recomputes_by_bem(tmp_path, capsys):
    _, report, by_name = _run(tmp_path, capsys, "--from-scratch")
    assert report["from_scratch"] is True
    _check_against_references(by_name)
    for c in by_name.values():
        assert "table" not in c["source"].replace("Table", ""), c
    # Table 1 on one 128-cell grid (the README's from-scratch numbers)
    assert by_name["Table 1 b, nu = 0.1"]["ours"] == pytest.approx(0.0558, abs=1e-4)
    assert "128 x 128" in by_name["Table 1 b, nu = 0.1"]["source"]


def test_bad_output_folder_is_refused_before_the_work(tmp_path, capsys):
    target = tmp_path / "a_file"
    target.write_text("keep")
    assert main(["reproduce", "--out", str(target), "--quick"]) == 2
    err = capsys.readouterr().err
    assert "--out" in err and str(target) in err and len(err.strip().splitlines()) == 1
    assert target.read_text() == "keep"


def test_figures_without_matplotlib_are_refused_before_the_work(tmp_path, capsys,
                                                                 monkeypatch):
    import importlib.util

    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec",
                        lambda name, *a: None if name == "matplotlib" else real(name, *a))
    out = tmp_path / "results"
    assert main(["reproduce", "--out", str(out), "--quick", "--figures"]) == 2
    err = capsys.readouterr().err
    assert "matplotlib" in err and "pip install" in err and len(err.strip().splitlines()) == 1
    assert not out.exists() or not any(out.iterdir())
