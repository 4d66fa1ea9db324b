"""``nanoindent curve`` and ``nanoindent modulus``."""

import json

import numpy as np
import pytest

from nanoindent_ase.cli import main

LIF = ["--material", "LiF-paper", "--bluntness-nm", "31.7", "--max-depth-nm", "30"]


def _json(capsys, argv):
    assert main(argv) == 0
    captured = capsys.readouterr()
    return json.loads(captured.out)


def test_curve_json_keys_and_values(capsys):
    out = _json(capsys, ["curve", *LIF, "--indenter", "paper", "--n-points", "6", "--json"])
    for key in ("depth_nm", "load_mN", "stiffness_mN_per_nm", "reduced_modulus_GPa", "method",
                "error_estimate", "P0", "poisson", "tangential", "warnings"):
        assert key in out
    assert all(isinstance(out[k], list) and len(out[k]) == 6
               for k in ("depth_nm", "load_mN", "stiffness_mN_per_nm"))
    assert out["depth_nm"][-1] == pytest.approx(30.0)
    assert out["method"] == "table" and out["tangential"] is True
    assert out["reduced_modulus_GPa"] == pytest.approx(107.63, abs=0.01)
    assert out["load_mN"][4] == pytest.approx(0.4473, abs=2e-4)  # 25 nm


def test_no_tangential_lowers_the_load(capsys):
    td = _json(capsys, ["curve", *LIF, "--n-points", "3", "--json"])
    no = _json(capsys, ["curve", *LIF, "--n-points", "3", "--json", "--no-tangential"])
    assert no["tangential"] is False
    assert all(b < a for a, b in zip(td["load_mN"], no["load_mN"]))


def test_curve_text_csv_and_plot(capsys, tmp_path):
    csv, png = tmp_path / "c.csv", tmp_path / "c.png"
    assert main(["curve", *LIF, "--n-points", "8", "--csv", str(csv), "--plot", str(png)]) == 0
    text = capsys.readouterr().out
    assert "csv written" in text and "E* =" in text
    data = np.loadtxt(csv, delimiter=",", skiprows=1)
    assert data.shape == (8, 4)
    assert png.stat().st_size > 5000


def test_curve_method_paper_and_normal(capsys):
    out = _json(capsys, ["curve", "--material", "LiF", "--bluntness-nm", "31.7",
                         "--max-depth-nm", "20", "--n-points", "2", "--method", "paper",
                         "--normal", "0", "0", "1", "--json"])
    assert out["method"] == "paper"
    modulus = _json(capsys, ["modulus", "--material", "LiF", "--normal", "0", "0", "1",
                             "--json"])
    assert out["reduced_modulus_GPa"] == pytest.approx(modulus["reduced_modulus_GPa"])


def test_validity_warning_inside_json(capsys):
    out = _json(capsys, ["curve", "--material", "LiF", "--bluntness-nm", "20",
                         "--max-depth-nm", "30", "--n-points", "2", "--json"])
    assert any("h/d" in w for w in out["warnings"])


def test_modulus_json_keys(capsys):
    out = _json(capsys, ["modulus", "--material", "LiF", "--json"])
    for key in ("E_GPa", "poisson", "reduced_modulus_GPa", "indentation_modulus_GPa",
                "zener_ratio", "indenter"):
        assert key in out
    assert out["E_GPa"] == pytest.approx(118.35, abs=0.01)
    assert out["indentation_modulus_GPa"] == pytest.approx(
        out["E_GPa"] / (1 - out["poisson"] ** 2))
    w = _json(capsys, ["modulus", "--material", "W", "--normal", "1", "1", "1",
                       "--indenter", "rigid", "--json"])
    assert w["reduced_modulus_GPa"] == pytest.approx(w["indentation_modulus_GPa"])
    assert w["indentation_modulus_GPa"] == pytest.approx(w["E_GPa"] / (1 - w["poisson"] ** 2),
                                                         rel=2e-3)


def test_modulus_text(capsys):
    assert main(["modulus", "--material", "KCl-paper", "--indenter", "paper"]) == 0
    text = capsys.readouterr().out
    assert "reduced modulus E* = 25.72 GPa" in text


@pytest.mark.parametrize("argv, message", [
    (["curve", "--material", "LiFF", "--bluntness-nm", "31.7", "--max-depth-nm", "30"],
     "did you mean: LiF"),
    (["curve", "--material", "LiF", "--max-depth-nm", "30"], "--bluntness-nm is required"),
    (["curve", "--material", "LiF", "--bluntness-nm", "31.7e-9", "--max-depth-nm", "30"],
     "looks like metres"),
    (["curve", *LIF, "--tip", "spoon"], "unknown tip"),
    (["curve", *LIF, "--indenter", "steel"], "unknown indenter"),
    (["curve", *LIF, "--normal", "0", "0", "0"], "non-zero"),
    (["modulus", "--material", "Unobtainium"], "unknown material"),
    (["modulus", "--material", "missing.json"], "not found"),
])
def test_errors_are_one_line(capsys, argv, message):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err
    assert len(err.strip().splitlines()) == 1


def test_argparse_errors(capsys):
    assert main(["curve", *LIF, "--n-points", "1"]) == 2
    err = capsys.readouterr().err
    assert "--n-points must be at least 2, got 1" in err and len(err.splitlines()) == 1
    assert main(["curve", *LIF, "--method", "fast"]) == 2
    assert "invalid choice: 'fast'" in capsys.readouterr().err
