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
