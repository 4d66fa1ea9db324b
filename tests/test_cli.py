import json

import pytest

from nanoindent_ase.cli import main


def _json(capsys, argv):
    assert main(argv) == 0
    return json.loads(capsys.readouterr().out)


def test_solve_json_keys(capsys):
    out = _json(capsys, ["solve", "--tip", "berkovich", "--h-over-d", "0.5", "--poisson", "0.3",
                         "--grid", "paper", "--json"])
    for key in ("P0", "error_estimate", "max_tangential_over_h", "iterations", "converged",
                "cells", "half_width", "seconds"):
        assert key in out
    assert out["cells"] == 32 and out["half_width"] == 6.0 and out["converged"] is True


def test_solve_no_tangential_and_paraboloid(capsys):
    out = _json(capsys, ["solve", "--tip", "paraboloid", "--h-over-d", "0.1", "--poisson", "0.2",
                         "--no-tangential", "--json"])
    assert out["P0"] == pytest.approx(0.30011, rel=2e-3)


@pytest.mark.parametrize("argv, message", [
    (["solve", "--poisson", "0.6"], "poisson"),
    (["solve", "--poisson", "0.3", "--h-over-d", "-1"], "--h-over-d must be positive"),
    (["solve", "--poisson", "0.3", "--tip", "spoon"], "unknown tip"),
])
def test_bad_input_is_one_line_error(capsys, argv, message):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err
    assert len(err.strip().splitlines()) == 1


def test_table1_json(capsys):
    out = _json(capsys, ["table1", "--grid", "32", "--h-over-d", "0.25", "0.5", "1.0", "--json"])
    assert [row["poisson"] for row in out] == [0.0, 0.1, 0.2, 0.3, 0.4]
    assert all(row["b"] > 0 and 0.3 < row["chi"] < 0.7 for row in out)
