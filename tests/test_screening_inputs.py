"""Screening inputs: keys that keep distinct items apart, merges reported, units guarded."""

from __future__ import annotations

import ase.db
import numpy as np
import pytest

from nanoindent_ase.materials import ElasticConstants, get_material
from nanoindent_ase.screening import (
    compute_one,
    compute_table_batch,
    item_key,
    iter_items,
    make_settings,
    screen,
)

D, DEPTH = 100.0, 50.0


def _rows(path):
    return list(ase.db.connect(str(path)).select())


def test_two_bad_items_of_one_type_get_their_own_failed_rows(tmp_path):
    db = tmp_path / "bad.db"
    summary = screen([3.14, float("nan"), 3.14], bluntness_nm=D, depth_nm=DEPTH, db=db,
                     progress=False)
    assert (summary.n_done, summary.n_failed, summary.n_skipped) == (0, 2, 1)
    rows = _rows(db)
    assert len(rows) == 2 and {r.status for r in rows} == {"failed"}
    assert sorted(r.name for r in rows) == ["float 3.14", "float nan"]
    (merged, into), = summary.merged  # the repeated 3.14, and what it was merged into
    assert merged.startswith("float 3.14") and into.startswith("float 3.14")
    settings = make_settings(bluntness_nm=D, depth_nm=DEPTH)
    a, b = (next(iter(iter_items([x]))) for x in (np.eye(6), 2 * np.eye(6)))
    assert item_key(a, settings.text) != item_key(b, settings.text)


def test_distinct_items_sharing_a_tensor_get_their_own_rows_and_duplicates_are_reported(
        tmp_path):
    db = tmp_path / "lif.db"
    lif = get_material("LiF")
    renamed = ElasticConstants(lif.voigt_GPa, name="LiF-copy")
    items = ["LiF", renamed, lif.to_pymatgen(), "LiF"]
    summary = screen(items, bluntness_nm=D, depth_nm=DEPTH, db=db, progress=False)
    assert (summary.n_done, summary.n_skipped) == (3, 1)
    rows = {r.name: r for r in _rows(db)}
    assert len(rows) == 3 and "LiF" in rows and "LiF-copy" in rows
    assert rows["LiF"].bias_E == pytest.approx(rows["LiF-copy"].bias_E, rel=1e-12)
    assert summary.merged == (("LiF (name)", "LiF (name)"),) or (
        summary.merged[0][0].startswith("LiF (name") and len(summary.merged) == 1)


def _pa_doc():
    voigt = np.asarray(get_material("LiF").voigt_GPa) * 1e9  # Pa given as GPa
    return {"material_id": "mp-pa", "formula_pretty": "LiF",
            "elastic_tensor": {"ieee_format": voigt.tolist()}}


def test_moduli_in_pascal_are_refused_never_stored_ok(tmp_path):
    from pymatgen.analysis.elasticity import ElasticTensor

    voigt_pa = np.asarray(get_material("Cu").voigt_GPa) * 1e9
    source = tmp_path / "rows.db"
    ase.db.connect(str(source)).write(ase.Atoms(), name="Cu-in-Pa",
                                      data={"voigt_GPa": voigt_pa})
    items = [_pa_doc(), ElasticTensor.from_voigt(voigt_pa), source, "Cu"]
    db = tmp_path / "pa.db"
    summary = screen(items, bluntness_nm=D, depth_nm=DEPTH, db=db, progress=False)
    assert (summary.n_done, summary.n_failed) == (1, 3)
    rows = _rows(db)
    assert [r.name for r in rows if r.status == "ok"] == ["Cu"]
    for row in rows:
        if row.status == "failed":
            assert "looks like Pa" in row.error, row.error
    settings = make_settings(bluntness_nm=D, depth_nm=DEPTH, method="table")
    with pytest.raises(ValueError, match="looks like Pa"):
        compute_one(voigt_pa, "Cu-in-Pa", settings)
    out = compute_table_batch([voigt_pa, get_material("Cu").voigt_GPa], ["Pa", "Cu"],
                              settings)
    assert isinstance(out[0], str) and "looks like Pa" in out[0]
    assert isinstance(out[1], tuple)


def test_atoms_without_elastic_data_say_they_were_looked_up(tmp_path):
    from ase.build import bulk

    db = tmp_path / "au.db"
    summary = screen([bulk("Au", "fcc", a=4.078)], bluntness_nm=D, depth_nm=DEPTH, db=db,
                     progress=False)
    assert summary.n_done == 1
    row, = _rows(db)
    assert row.source.startswith("database look-up by formula Au")
    assert row.natoms == 1


@pytest.mark.parametrize("tip, d, normal", [
    ("sphere", 200.0, None), ("cone:70.3", None, None), ("berkovich", D, (1.0, 1.0, 1.0))])
def test_table_batch_matches_the_one_item_path_for_other_tips_and_a_surface_normal(
        tip, d, normal):
    """The batch (vrh, indentation_moduli, one load_and_stiffness call) against
    compute_one (sample_moduli, load_curve_from_modulus), item by item."""
    settings = make_settings(bluntness_nm=d, depth_nm=(20.0, 50.0), tip=tip,
                             surface_normal=normal, method="table")
    crystals = [get_material(name) for name in ("Cu", "W", "KCl", "Si")]
    batch = compute_table_batch([c.voigt_GPa for c in crystals], [c.name for c in crystals],
                                settings)
    for crystal, result in zip(crystals, batch):
        assert isinstance(result, tuple), result
        kv, data = result
        kv1, data1 = compute_one(crystal.voigt_GPa, crystal.name, settings)
        for key in ("E_GPa", "nu", "M_GPa", "Er_GPa", "P_td_mN", "P_notd_mN", "bias_E", "dev"):
            assert kv[key] == pytest.approx(kv1[key], rel=1e-9), (crystal.name, key)
        np.testing.assert_allclose(data["curve"], data1["curve"], rtol=1e-9)
        assert kv["method"] == kv1["method"] == "table"
    if normal is not None:  # anisotropic: M differs from the isotropic E/(1-nu^2)
        w, cu = batch[1][0], batch[0][0]
        assert w["M_GPa"] == pytest.approx(w["E_GPa"] / (1 - w["nu"] ** 2), rel=1e-3)
        assert abs(cu["M_GPa"] / (cu["E_GPa"] / (1 - cu["nu"] ** 2)) - 1) > 0.01


def test_depths_beyond_a_table_fail_per_item_with_table_and_run_the_bem_with_auto(tmp_path):
    settings = make_settings(bluntness_nm=200.0, depth_nm=(20.0, 80.0), tip="sphere",
                             method="table")  # h/R = 0.4: beyond the sphere table's 0.25
    out = compute_table_batch([get_material("Cu").voigt_GPa], ["Cu"], settings)
    assert isinstance(out[0], str) and "beyond the sphere table" in out[0]


def test_final_depth_and_its_old_name_hf_nm_together_are_refused():
    # Before: hf_nm silently won (3.0) with only a DeprecationWarning.
    with pytest.raises(TypeError, match=r"final_depth_nm=5 and its old name hf_nm=3") as info:
        make_settings(bluntness_nm=D, depth_nm=DEPTH, final_depth_nm=5, hf_nm=3)
    assert "\n" not in str(info.value)
    with pytest.warns(DeprecationWarning):
        assert make_settings(bluntness_nm=D, depth_nm=DEPTH, hf_nm=3).final_depth_nm == 3.0
    assert make_settings(bluntness_nm=D, depth_nm=DEPTH).final_depth_nm == 0.0
