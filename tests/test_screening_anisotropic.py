"""screen(..., anisotropic=True): rows from the crystal's refined model carry model_error."""

import ase.db
import numpy as np
import pytest

from nanoindent_ase.indentation import load_curve
from nanoindent_ase.screening import make_settings, screen


@pytest.mark.filterwarnings("ignore::nanoindent_ase.model.ModelValidityWarning")
def test_rows_carry_the_model_error_of_the_public_api(tmp_path):
    db = tmp_path / "a.db"
    summary = screen(["W", "LiF-paper"], bluntness_nm=100.0, depth_nm=(50.0,), n_points=3,
                     tol=1e-2, db=db, progress=False, workers=0, anisotropic=True,
                     method="bem")
    assert (summary.n_done, summary.n_failed) == (1, 1)
    rows = {row.name: row for row in ase.db.connect(str(db)).select()}
    assert "isotropic" in rows["LiF-paper"].error  # no crystal tensor: refused per item
    row = rows["W"]
    assert row.method == "bem-anisotropic"
    direct = load_curve("W", bluntness_nm=100.0, depth_nm=np.asarray(
        make_settings(bluntness_nm=100.0, depth_nm=(50.0,), n_points=3).curve_depths_nm),
        tol=1e-2, anisotropic=True, method="bem")
    assert row.model_error == pytest.approx(direct.model_error, rel=1e-9)
    assert row.P_td_mN == pytest.approx(direct.load_mN[-1], rel=1e-9)
    assert abs(row.model_error) < 1e-3  # W is nearly isotropic (Zener 1.01)
    assert "model_error_notd" in row.data


def test_settings():
    plain = make_settings(bluntness_nm=100.0, depth_nm=50.0)
    crystal = make_settings(bluntness_nm=100.0, depth_nm=50.0, anisotropic=True)
    assert "anisotropic" not in plain.fingerprint()  # keys of isotropic runs unchanged
    assert crystal.identifier != plain.identifier
    assert crystal.surface_normal == (0.0, 0.0, 1.0)
    turned = make_settings(bluntness_nm=100.0, depth_nm=50.0, anisotropic=True,
                           tip_azimuth_deg=30.0)
    assert turned.identifier != crystal.identifier
    with pytest.raises(ValueError, match="method='table'"):
        make_settings(bluntness_nm=100.0, depth_nm=50.0, anisotropic=True, method="table")
    with pytest.raises(ValueError, match="tip_azimuth_deg"):
        make_settings(bluntness_nm=100.0, depth_nm=50.0, tip_azimuth_deg=30.0)


@pytest.mark.parametrize("as_list", [True, False])
def test_moduli_backend_is_chosen_for_the_whole_run(tmp_path, monkeypatch, as_list):
    """numba's one-off load pays over a run: a known run size (a list) chooses it for
    every chunk, an unknown one (a generator) from the chunk where the run reaches it;
    the moduli are those of the numpy backend."""
    pytest.importorskip("numba")
    import nanoindent_ase.materials.anisotropic_batch as batch
    import nanoindent_ase.screening.runner as runner
    from nanoindent_ase.materials import ElasticConstants

    crystals = [ElasticConstants.cubic(100.0 + 20 * i, 60.0, 40.0 + 5 * i, name=f"c{i}")
                for i in range(6)]
    kwargs = dict(bluntness_nm=100.0, depth_nm=50.0, surface_normal=(1, 1, 1),
                  progress=False, workers=0, chunk_size=2)
    reference = screen(crystals, db=tmp_path / "numpy.db", **kwargs)
    assert reference.n_done == 6
    seen = []
    original = runner.run_chunk

    def recording(chunk, settings, batch_path, moduli_backend="auto"):
        seen.append(moduli_backend)
        return original(chunk, settings, batch_path, moduli_backend)

    monkeypatch.setattr(batch, "NUMBA_MIN_BATCH", 4)
    monkeypatch.setattr(runner, "run_chunk", recording)
    items = crystals if as_list else (c for c in crystals)
    assert screen(items, db=tmp_path / "numba.db", **kwargs).n_done == 6
    assert seen == (["numba"] * 3 if as_list else ["auto", "numba", "numba"])
    M = {r.name: r.M_GPa for r in ase.db.connect(str(tmp_path / "numpy.db")).select()}
    for row in ase.db.connect(str(tmp_path / "numba.db")).select():
        assert row.M_GPa == pytest.approx(M[row.name], rel=1e-10)
