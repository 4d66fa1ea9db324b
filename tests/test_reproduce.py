"""`nanoindent reproduce --quick` writes every file and every number is near the paper's."""

import json
import math

from nanoindent_ase.cli import main


def test_reproduce_quick(tmp_path, capsys):
    out = tmp_path / "results"
    assert main(["reproduce", "--out", str(out), "--quick", "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    for name in ("table1.json", "fig2.png", "fig3.png", "fig4_6.png", "modulus_bias.json",
                 "table2.json", "fig5.png", "tungsten.json", "fig5_tungsten.png", "report.md"):
        assert (out / name).is_file(), name
        assert (out / name).stat().st_size > 100, name
    compared = [c for c in report["comparisons"] if c["paper"] is not None]
    assert len(compared) >= 20
    names = " ".join(c["quantity"] for c in report["comparisons"])
    for expected in ("Table 1 b", "Table 2 d without TD, LiF", "Table 2 d without TD, KCl",
                     "tungsten Hertz-equivalent radius", "max tangential displacement"):
        assert expected in names, expected
    for c in report["comparisons"]:
        assert c["ours"] is not None and math.isfinite(c["ours"]), c
        if c["tolerance"] is not None:
            assert c["within_tolerance"], c
    text = (out / "report.md").read_text()
    assert "Table 1 b, nu = 0.0" in text and "![fig3.png](fig3.png)" in text
