"""Building tables: small builds agree with the shipped ones, the measured errors are
filled in, and ``nanoindent build-table`` parses its options before any work."""

import argparse
import json
import warnings

import numpy as np
import pytest

from nanoindent_ase.commands.build_table import _nodes
from nanoindent_ase.model.tables_build import DEPTH_SPECS, build_coupling_table
from nanoindent_ase.model.universal import build_table, load_table, table_for
from nanoindent_ase.tips import Pyramid


@pytest.fixture(autouse=True)
def _quiet():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        yield


def test_nodes_option():
    assert _nodes("31") == 31
    assert _nodes("22x7") == (22, 7)
    assert _nodes(" 10,5 ") == (10, 5)
    for bad in ("3", "x7", "22x", "1e3", "500"):
        with pytest.raises(argparse.ArgumentTypeError, match="--nodes"):
            _nodes(bad)


def test_build_table_refuses_wrong_node_shapes():
    with pytest.raises(ValueError, match="n_h, n_eps"):
        build_table("sphere", nodes=10)
    with pytest.raises(ValueError, match="one node count"):
        build_table("cone", nodes=(10, 4))
    with pytest.raises(ValueError, match="no shipped table"):
        build_table("wedge")
    with pytest.raises(ValueError, match=">= 4 nodes"):
        build_table("pyramid4", nodes=3)


def test_small_family_build_agrees_with_the_shipped_table():
    """A 4-node Vickers-family build at tol 1e-3: nodes within their own tolerance of the
    shipped table, errors measured (not NaN) at the 3 midpoints."""
    small = build_coupling_table("pyramid4", nodes=4, tol=1e-3, k_max=0.3)
    shipped = load_table("pyramid4").bind(2.0, "solve tip")
    nu = (1 - small.k) / (2 - small.k)  # eps = k/2 at cot = 2: nu = (1 - k)/(2 - k)
    np.testing.assert_allclose(small.P0, shipped(1.0, nu), rtol=3e-3)
    assert small.errors.checks == 3
    assert 0 < small.errors.interpolation <= small.errors.P0
    assert small.errors.tol == 1e-3 and small.seconds > 0


@pytest.mark.slow
def test_cli_builds_into_a_folder(tmp_path):
    from nanoindent_ase.cli import main

    code = main(["build-table", "vickers", "--nodes", "4", "--tol", "1e-3",
                 "--out-dir", str(tmp_path), "--json"])
    assert code in (0, None)
    data = json.loads((tmp_path / "p0_table_pyramid4.json").read_text())
    assert data["kind"] == "coupling" and len(data["k"]) == 4
    assert data["command"] == "nanoindent build-table pyramid4 --nodes 4 --tol 0.001"


def test_shipped_depth_tables_have_their_specs_ranges():
    for name, spec in DEPTH_SPECS.items():
        table = load_table(name)
        assert table.h_over_d_range == pytest.approx(spec.h_range)
        assert table.poisson_range[0] == pytest.approx(-0.5)
        assert table.P0.shape == spec.nodes


def test_bound_tables_keep_the_family_nodes():
    cube = table_for(Pyramid.cube_corner())
    family = load_table("pyramid3")
    np.testing.assert_array_equal(cube.k, family.k)
    assert cube.errors == family.errors


class _FakeSolution:
    """What converged_solve reads of a ContactSolution."""

    def __init__(self, estimate, cells):
        self.P0, self.contact_area, self.error_estimate = 1.0, 2.0, estimate
        self.cells, self.half_width = cells, 1.5
        self.contact = np.ones((4, 4), dtype=bool)


def _fake_bem(floor_estimate):
    """A BEM whose refinement cannot meet tol below 2e-5 and whose largest grid reaches
    ``floor_estimate``; records the calls."""
    from nanoindent_ase.bem import ConvergenceError

    calls = []

    def solve(tip, h_over_d, poisson, *, tangential, tol, grid):
        calls.append((grid, tol))
        if grid == "auto":
            if tol < 2e-5:
                raise ConvergenceError(f"tol={tol:g} not met")
            return _FakeSolution(0.9 * tol, 256)
        return _FakeSolution(floor_estimate, grid)

    return solve, calls


def test_converged_solve_takes_the_largest_grid_where_tol_is_out_of_reach(monkeypatch):
    import nanoindent_ase.model as model
    from nanoindent_ase.model.refinement import AUTO_GRID_SEQUENCE
    from nanoindent_ase.model.tables_build import converged_solve

    fake, calls = _fake_bem(floor_estimate=1.3e-5)
    monkeypatch.setattr(model, "solve", fake)
    P0, area, estimate, grid, _ = converged_solve(Pyramid(3), 1.0, 0.2, 1e-5)
    assert calls == [("auto", 1e-5), (AUTO_GRID_SEQUENCE[-1], 1e-5)]
    assert estimate == 1.3e-5 and grid.cells == AUTO_GRID_SEQUENCE[-1]
    # beyond 2x tol on the largest grid: the refinement to 2x tol (the old retry)
    fake, calls = _fake_bem(floor_estimate=3e-5)
    monkeypatch.setattr(model, "solve", fake)
    estimate = converged_solve(Pyramid(3), 1.0, 0.2, 1e-5)[2]
    assert calls[-1] == ("auto", 2e-5) and estimate == pytest.approx(1.8e-5)
    # a fixed grid is never loosened
    fake, calls = _fake_bem(floor_estimate=3e-5)
    monkeypatch.setattr(model, "solve", fake)
    assert converged_solve(Pyramid(3), 1.0, 0.2, 1e-5, grid=128)[2] == 3e-5
    assert calls == [(128, 1e-5)]
