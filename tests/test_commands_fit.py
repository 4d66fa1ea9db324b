"""`nanoindent fit`: JSON rows and summary, text, plot, batch over a folder, errors."""

import json
from pathlib import Path

import numpy as np
import pytest

from nanoindent_ase.cli import main

DATA = str(Path(__file__).resolve().parents[1] / "data" / "tungsten" / "Tungsten_TipRadius.xlsx")
TRIBOSCAN = Path(__file__).resolve().parents[2] / "shared" / "data" / "instruments" / "triboscan"


def test_fit_json_both_models(capsys):
    assert main(["fit", DATA, "--material", "W", "--test", "Test 3", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    (row,) = out["rows"]
    assert row["test"] == "Test 3" and row["status"] == "ok"
    assert row["d_td_nm"] < row["d_no_td_nm"]
    assert row["surface_nm"] is not None and row["pop_in_load_mN"] == pytest.approx(1.1, abs=0.05)
    assert row["drift_applied"] is False and row["drift_rate_nm_per_s"] > 0
    assert out["summary"]["d_td_nm"]["n"] == 1 and out["drift"] == "auto"


def test_fit_drift_flags_reach_the_fit(capsys):
    base = ["fit", DATA, "--material", "W", "--test", "Test 3", "--model", "td", "--json"]
    assert main(base + ["--no-drift"]) == 0
    off = json.loads(capsys.readouterr().out)
    assert off["options"]["drift"] is False and off["drift"] == "off"
    assert main(base + ["--drift", "on"]) == 0
    on = json.loads(capsys.readouterr().out)
    assert on["options"]["drift"] is True
    (row_off,), (row_on,) = off["rows"], on["rows"]
    assert row_off["drift_applied"] is False and row_on["drift_applied"] is True
    assert row_on["drift_shift_nm"] < 0.0 and row_on["d_td_nm"] != row_off["d_td_nm"]
    assert row_off["d_no_td_nm"] is None  # --model td: one model


def test_fit_window_options_reach_the_fit(capsys):
    assert main(["fit", DATA, "--material", "W", "--test", "Test 3", "--model", "td",
                 "--max-load-mN", "0.5", "--surface-depth-nm", "12", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["options"]["max_load_mN"] == 0.5 and out["options"]["surface_depth_nm"] == 12.0
    (row,) = out["rows"]
    assert row["surface_method"] == "user" and row["surface_nm"] == pytest.approx(12.0, abs=0.5)
    assert main(["fit", DATA, "--material", "W", "--max-load-mN", "-1"]) == 2
    assert "max_load_mN must be positive, got -1.0" in capsys.readouterr().err


def _csv(tmp_path, name="curve.csv", exponent=1.5):
    csv = tmp_path / name
    h = np.linspace(0, 20, 200)
    P = 2e-3 * h ** exponent
    np.savetxt(csv, np.column_stack([h, P]), delimiter=",", header="Depth (nm),Load (mN)",
               comments="")
    return csv


def test_fit_text_and_plot(capsys, tmp_path):
    csv = _csv(tmp_path)
    fig = tmp_path / "fig.png"
    assert main(["fit", str(csv), "--reduced-modulus", "100", "--poisson", "0.3",
                 "--model", "td", "--plot", str(fig)]) == 0
    text = capsys.readouterr().out
    assert "d_td" in text and fig.stat().st_size > 1000


def test_fit_folder_batch_writes_tables_and_figures(capsys, tmp_path):
    data = tmp_path / "data"
    data.mkdir()
    _csv(data, "a.csv")
    _csv(data, "line.csv", exponent=1.0)  # a straight line: a row with its error
    (data / "broken.csv").write_text("not,a\ncurve,at all\n")
    out = tmp_path / "results"
    assert main(["fit", str(data), "--reduced-modulus", "100", "--poisson", "0.3",
                 "--out", str(out), "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    by_file = {Path(r["file"]).name: r for r in result["rows"]}
    assert by_file["a.csv"]["status"] == "ok" and by_file["a.csv"]["figure"]
    assert by_file["line.csv"]["status"] == "failed" and "linearly" in by_file["line.csv"]["error"]
    assert by_file["broken.csv"]["status"] == "failed" and by_file["broken.csv"]["error"]
    assert (out / "fits.csv").read_text().count("\n") == 4
    assert json.loads((out / "fits.json").read_text())["summary"]["tests"] == 3
    assert (out / by_file["a.csv"]["figure"]).stat().st_size > 1000


@pytest.mark.skipif(not TRIBOSCAN.is_dir(), reason="shared data not present")
def test_fit_sphere_modulus_cli(capsys):
    path = str(next(TRIBOSCAN.glob("grain1*.txt")))
    assert main(["fit", path, "--tip", "sphere:5323", "--fit-modulus", "--poisson", "0.25",
                 "--max-load-mN", "20", "--json"]) == 0
    (row,) = json.loads(capsys.readouterr().out)["rows"]
    assert row["reduced_modulus_GPa"] == pytest.approx(row["hertz_modulus_GPa"], rel=0.05)
    assert row["reduced_modulus_no_td_GPa"] == pytest.approx(row["hertz_modulus_GPa"], rel=0.02)


@pytest.mark.skipif(not TRIBOSCAN.is_dir(), reason="shared data not present")
def test_fit_sphere_without_limits_ends_at_the_hertz_limit(capsys):
    """Grain 1 yields without a pop-in: a sphere's window ends where the load falls below
    Hertz (measured 35 mN; the sphere's old default window up to 200 mN was refused)."""
    path = str(next(TRIBOSCAN.glob("grain1*.txt")))
    base = ["fit", path, "--tip", "sphere:5323", "--fit-modulus", "--poisson", "0.25",
            "--model", "no-td", "--json"]
    assert main(base) == 0
    out = json.loads(capsys.readouterr().out)
    (row,) = out["rows"]
    assert out["options"]["elastic_limit"] is None and row["status"] == "ok"
    assert row["reduced_modulus_no_td_GPa"] == pytest.approx(row["hertz_modulus_GPa"], rel=0.02)
    # Ended only by a pop-in, the window runs into the plastic range and is refused.
    assert main(base + ["--elastic-limit", "pop-in"]) == 2
    assert "not an elastic indentation curve" in capsys.readouterr().err


def test_fit_errors(capsys, tmp_path):
    assert main(["fit", DATA, "--test", "Test 3"]) == 2
    assert "material" in capsys.readouterr().err
    assert main(["fit", str(tmp_path / "missing.xlsx"), "--material", "W"]) == 2
    assert main(["fit", DATA, "--material", "W", "--test", "Test 99"]) == 2
    assert "Test 99" in capsys.readouterr().err
    blocker = tmp_path / "file"
    blocker.write_text("")
    assert main(["fit", DATA, "--material", "W", "--out", str(blocker)]) == 2
    assert "folder" in capsys.readouterr().err


def test_fit_batch_takes_the_options_object_and_tangential(tmp_path):
    from nanoindent_ase.fitting import CurveOptions
    from nanoindent_ase.fitting.batch import BatchResult, fit_batch

    csv = _csv(tmp_path)
    options = CurveOptions(max_depth_nm=15.0)
    result = fit_batch(csv, reduced_modulus_GPa=100.0, poisson=0.3, tangential=True,
                       options=options, progress=False, keep_fits=True)
    (row,), (fits,) = result.rows, result.fits
    assert list(fits) == [True] and fits[True].tangential is True
    assert row.d_no_td_nm is None and row.d_td_nm == fits[True].d_nm
    assert float(np.max(fits[True].depth_nm)) <= 15.0 + 0.2
    # The same through keyword overrides, and through the deprecated models=.
    again = fit_batch(csv, reduced_modulus_GPa=100.0, poisson=0.3, tangential=(True,),
                      max_depth_nm=15.0, progress=False)
    assert again.rows[0].d_td_nm == row.d_td_nm
    with pytest.warns(DeprecationWarning, match="tangential"):
        old = fit_batch(csv, reduced_modulus_GPa=100.0, poisson=0.3, models=("td",),
                        options=options, progress=False)
    assert old.rows[0].d_td_nm == row.d_td_nm
    assert BatchResult.from_dict(json.loads(json.dumps(result.to_dict()))).rows == result.rows


def test_fit_batch_refuses_an_unknown_keyword_before_any_work(tmp_path):
    from nanoindent_ase.fitting.batch import fit_batch

    with pytest.raises(TypeError, match="max_lod_mN.*valid names.*max_load_mN"):
        fit_batch(tmp_path / "nothing here", reduced_modulus_GPa=100.0, poisson=0.3,
                  max_lod_mN=1.0)
    with pytest.raises(ValueError, match="tangential must be True or False"):
        fit_batch(tmp_path / "nothing here", reduced_modulus_GPa=100.0, poisson=0.3,
                  tangential=("td",))
    with pytest.raises(ValueError, match="unknown method 'globle'") as info:
        fit_batch(tmp_path / "nothing here", reduced_modulus_GPa=100.0, poisson=0.3,
                  method="globle")
    assert "\n" not in str(info.value)


def test_fit_batch_refuses_a_bad_method_not_one_failed_row_per_test(tmp_path):
    # Before, each test's fit_bluntness raised and the batch returned a failed row.
    from nanoindent_ase.fitting.batch import fit_batch

    with pytest.raises(ValueError, match="unknown method 'best'; choose pointwise or global"):
        fit_batch(_csv(tmp_path), reduced_modulus_GPa=100.0, poisson=0.3, method="best",
                  progress=False)
