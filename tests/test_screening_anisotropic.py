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
