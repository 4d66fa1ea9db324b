"""``nanoindent op`` and ``nanoindent calibrate``: outputs, --json, paths checked first."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from nanoindent_ase.cli import main
from nanoindent_ase.oliverpharr import GammaModel
from nanoindent_ase.oliverpharr.plots import gamma_chart
from nanoindent_ase.tips import Cone, Paraboloid, hay_gamma

FS = (Path(__file__).resolve().parents[2] / "shared" / "data" / "instruments" / "agilent"
      / "FS_Calibration.xls")
needs_data = pytest.mark.skipif(not FS.exists(), reason="shared instrument data not present")


def test_missing_file_and_bad_output_fail_before_the_work(tmp_path, capsys):
    assert main(["op", str(tmp_path / "nope.xls"), "--poisson", "0.18", "--out",
                 str(tmp_path / "out")]) == 2
    assert "no such file" in capsys.readouterr().err
    blocker = tmp_path / "a_file"
    blocker.write_text("x")
    some = tmp_path / "data.csv"
    some.write_text("1,2\n")
    assert main(["op", str(some), "--poisson", "0.18", "--out", str(blocker)]) == 2
    assert "not a folder" in capsys.readouterr().err
    assert main(["calibrate", str(some), "--modulus-GPa", "72", "--poisson", "0.18",
                 "--out", str(tmp_path / "calib.txt")]) == 2
    assert ".json" in capsys.readouterr().err
    assert main(["op", str(some), "--poisson", "0.18", "--gamma", "sharp", "--out",
                 str(tmp_path / "o")]) == 2
    assert "gamma" in capsys.readouterr().err


@pytest.mark.slow
@needs_data
def test_calibrate_then_op_writes_tables_figures_and_json(tmp_path, capsys):
    calib = tmp_path / "calib.json"
    assert main(["calibrate", str(FS), "--modulus-GPa", "72", "--poisson", "0.18",
                 "--out", str(calib), "--plots", "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["frame_compliance_nm_per_mN"] > 0
    assert (tmp_path / "calib_compliance.png").exists() and (tmp_path / "calib_area.png").exists()
    out = tmp_path / "op"
    assert main(["op", str(FS), "--calibration", str(calib), "--poisson", "0.18",
                 "--out", str(out), "--json"]) == 0
    payload = json.loads(capsys.readouterr().out)
    assert payload["summary"]["analysed"] == 16
    assert payload["summary"]["E_GPa_mean"] == pytest.approx(72.0, rel=0.02)
    for name in ("op.csv", "op.json", "op_profiles.csv", "E_H.png"):
        assert (out / name).exists(), name
    rows = json.loads((out / "op.json").read_text())["cycles"]
    assert {"E_gamma1_GPa", "E_hbp_GPa", "E_refined_GPa", "flags", "fit_low"} <= set(rows[0])


def test_refined_gamma_of_a_cone_matches_hay_bolshakov_pharr():
    # The README's check: cone gamma within 0.07 % of HBP (here at the model's tol 1e-3).
    for nu in (0.2, 0.3):
        model = GammaModel.create(nu, tip=Cone(70.3))
        assert model.constant == pytest.approx(hay_gamma(70.3, nu), rel=3e-3)


def test_gamma_chart_is_a_figure_and_rises_to_the_sharp_value():
    # The paraboloid has a shipped table: cheap. gamma grows with hc/R (TD grows with slope).
    models = [GammaModel.create(nu, tip=Paraboloid(), bluntness_nm=1.0, hc_max_nm=0.45)
              for nu in (0.1, 0.4)]
    values = models[0].gamma(np.array([0.05, 0.4]))
    assert 1.0 < values[0] < values[1]
    assert models[1].gamma(np.array([0.4]))[0] < values[1]  # less TD at higher nu
    fig = gamma_chart(models)
    assert type(fig).__name__ == "Figure" and fig.axes


def test_op_exits_non_zero_when_every_cycle_failed(tmp_path, capsys):
    from nanoindent_ase.cli import main

    bad = tmp_path / "garbage.txt"
    bad.write_text("garbage\n")
    out = tmp_path / "op"
    assert main(["op", str(bad), "--poisson", "0.3", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "no cycle of 1 file(s) could be analysed" in err and "op.csv" in err
    assert (out / "op.csv").is_file()  # the failure rows are kept
