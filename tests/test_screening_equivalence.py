"""screen(): rows and keys recorded from the keyword-list implementation.

Recorded from ``screen`` as it was at commit 5605235 (17 keywords, ``hf_nm``), on four
shipped crystals: the item keys (``screen_key``, what resume looks up: they must not
change, or a database written before would be screened again), the settings id, and the
headline numbers. ``tests/fixtures/screen_v2_hf.db`` is the database that run wrote for
``V1`` (old ``hf`` name in its metadata). Tolerances: 1e-9 relative; 1e-3 on the loads of
the exact blunted Berkovich (``V2``), whose table is being refined in this session.
"""

# Recorded rows are kept one a line, at full precision.
# ruff: noqa: E501

from __future__ import annotations

import math
import shutil
from pathlib import Path

import ase.db
import pytest

from nanoindent_ase.screening import ScreenSettings, make_settings, screen

ITEMS = ["LiF", "KCl", "Cu", "W"]
FIXTURE = Path(__file__).parent / "fixtures" / "screen_v2_hf.db"
#: Columns after name, screen_key, settings id and method.
KEYS = ("E_GPa", "M_GPa", "Er_GPa", "P_td_mN", "P_notd_mN", "dev", "bias_E", "bias_eq11")
#: bluntness 30 nm, depths 10 and 20 nm, final depth 5 nm (the paper's cap, auto).
V1 = [
    ('LiF', 'k69be917912fa5bc1414d', 's3024367c63', 'table', 118.3456519572981, 123.11693365325677, 111.17918679482018, 0.32086260247328696, 0.3116461383927768, 0.028724020840906413, 0.9668827515458672, 0.9668075772341531),
    ('KCl', 'kfdcb8f42b777a0a542f2', 's3024367c63', 'table', 24.093062107968752, 26.113365546445593, 25.531895970390345, 0.07328072370616803, 0.07156840245380316, 0.02336659855094678, 0.97305278816133, 0.9732372758026346),
    ('Cu', 'k3619408a4fa112976d92', 's3024367c63', 'table', 127.3503833140841, 144.57293148376004, 128.3852980033166, 0.3664578324294207, 0.3598765515615696, 0.017959176432990016, 0.9792764123686789, 0.9795452460785474),
    ('W', 'k9fa283f03c669558a7b2', 's3024367c63', 'table', 409.52717132019944, 444.39454424563337, 320.26827116440563, 0.9190869115687827, 0.8977432992230509, 0.02322262680174668, 0.9732183662447185, 0.973405661919631),
]
#: exact blunted Berkovich, d = 100 nm, depths 20, 50, 80 nm, method 'table'.
V2 = [
    ('LiF', 'k1e703a94480a2fc05a72', 's2ee369ef7c', 'table', 118.3456519572981, 123.11693365325677, 111.17918679482018, 4.716811471192857, 4.535011615884925, 0.03854295564243849, 0.9486100182248922, math.nan),
    ('KCl', 'kf2120f9f95af062e73e0', 's2ee369ef7c', 'table', 24.093062107968752, 26.113365546445593, 25.531895970390345, 1.0752309550174808, 1.0414489270817389, 0.03141839227944517, 0.9580582906699565, math.nan),
    ('Cu', 'k82e60da54b207b89c8fa', 's2ee369ef7c', 'table', 127.3503833140841, 144.57293148376004, 128.3852980033166, 5.366651134153531, 5.236850839972274, 0.024186460221944307, 0.9676034681842637, math.nan),
    ('W', 'k80afb8237feb62230f24', 's2ee369ef7c', 'table', 409.52717132019944, 444.39454424563337, 320.26827116440563, 13.484862289246545, 13.06377903816104, 0.03122636642876928, 0.9583121232632684, math.nan),
]
#: the paper's cap, d = 100 nm, depth 50 nm, surface normal (1, 1, 1).
V3 = [
    ('LiF', 'k473ac79f2c62e13bcf77', 's80e6c18653', 'table', 118.3456519572981, 127.1348725347561, 114.44538566288767, 2.3742080799064507, 2.3151862230602167, 0.024859597330895898, 0.966882751545867, 0.9668075772341531),
    ('KCl', 'k2f3da84f9770c832a579', 's80e6c18653', 'table', 24.093062107968752, 24.508151550766215, 23.995269765193783, 0.4954348648288858, 0.4854150969671196, 0.02022418802767718, 0.9730527881613302, 0.9732372758026346),
    ('Cu', 'k468ebbe8672d9f496a6e', 's80e6c18653', 'table', 127.3503833140841, 151.58449491726182, 133.8847511770255, 2.7511978617860806, 2.708437125774054, 0.01554258841429386, 0.9792764123686788, 0.9795452460785474),
    ('W', 'k4620066e440a52703fde', 's80e6c18653', 'table', 409.52717132019944, 444.6147646161355, 320.3826347528424, 6.614159834755975, 6.481217724866712, 0.02009962160132292, 0.9732183662447185, 0.973405661919631),
]
V1_METADATA = {'v': 2, 'd': 30.0, 'h': [10.0, 20.0], 'curve': [1.666666666667, 3.333333333333, 5.0, 6.666666666667, 8.333333333333, 10.0, 11.666666666667, 13.333333333333, 15.0, 16.666666666667, 18.333333333333, 20.0], 'hf': 5.0, 'tip': 'berkovich', 'indenter': ['diamond', 1141.0, 0.07], 'method': 'auto', 'tol': 0.0001, 'normal': None}

V1_SETTINGS = dict(bluntness_nm=30.0, depth_nm=[10.0, 20.0], final_depth_nm=5.0)
V2_SETTINGS = dict(bluntness_nm=100.0, depth_nm=[20.0, 50.0, 80.0], tip="berkovich-exact",
                   method="table")
V3_SETTINGS = dict(bluntness_nm=100.0, depth_nm=50.0, surface_normal=(1, 1, 1))


def _screened(db):
    return sorted(ase.db.connect(str(db)).select(), key=lambda row: row.id)


def _check(db, reference, rel_load=1e-9):
    rows = _screened(db)
    assert len(rows) == len(reference)
    for row, expected in zip(rows, reference):
        assert (row.name, row.screen_key, row.settings, row.method) == expected[:4]
        values = dict(zip(KEYS, expected[4:]))
        for key, value in values.items():
            rel = rel_load if key not in ("E_GPa", "M_GPa", "Er_GPa") else 1e-9
            if math.isnan(value):
                assert math.isnan(row[key]), (row.name, key)
            else:
                assert row[key] == pytest.approx(value, rel=rel), (row.name, key)


@pytest.mark.parametrize("settings, reference, rel_load", [
    (V1_SETTINGS, V1, 1e-9), (V2_SETTINGS, V2, 1e-3), (V3_SETTINGS, V3, 1e-9)])
def test_rows_and_keys_as_recorded(tmp_path, settings, reference, rel_load):
    db = tmp_path / "s.db"
    summary = screen(ITEMS, db=db, progress=False, workers=0, **settings)
    assert summary.n_done == len(ITEMS)
    _check(db, reference, rel_load)


def test_a_database_written_before_resumes_without_duplicates(tmp_path):
    db = tmp_path / "old.db"
    shutil.copy(FIXTURE, db)
    assert ase.db.connect(str(db)).metadata["screen_settings"] == {V1[0][2]: V1_METADATA}
    summary = screen(ITEMS, db=db, progress=False, workers=0, **V1_SETTINGS)
    assert (summary.n_done, summary.n_skipped, summary.n_failed) == (0, len(ITEMS), 0)
    _check(db, V1)
    # Its metadata (the old short names, "hf") reads back as the settings of this run.
    old = ase.db.connect(str(db)).metadata["screen_settings"][V1[0][2]]
    assert ScreenSettings.from_dict(old) == make_settings(**V1_SETTINGS)


def test_the_settings_object_and_overrides_give_the_keyword_paths_rows(tmp_path):
    settings = make_settings(**{**V1_SETTINGS, "final_depth_nm": 0.0})
    assert ScreenSettings.from_dict(settings.to_dict()) == settings
    screen(ITEMS, settings.replace(final_depth_nm=5.0), db=tmp_path / "a.db", progress=False)
    _check(tmp_path / "a.db", V1)
    screen(ITEMS, settings, final_depth_nm=5.0, db=tmp_path / "b.db", progress=False)
    _check(tmp_path / "b.db", V1)
    with pytest.warns(DeprecationWarning, match="hf_nm is now final_depth_nm"):
        screen(ITEMS, bluntness_nm=30.0, depth_nm=[10.0, 20.0], hf_nm=5.0,
               db=tmp_path / "c.db", progress=False)
    _check(tmp_path / "c.db", V1)
    normal = make_settings(**V3_SETTINGS)
    screen(ITEMS, settings=normal, db=tmp_path / "d.db", progress=False)
    _check(tmp_path / "d.db", V3)
    # New runs record the settings under their public names.
    meta = ase.db.connect(str(tmp_path / "d.db")).metadata["screen_settings"]
    assert meta == {V3[0][2]: normal.to_dict()} and meta[V3[0][2]]["final_depth_nm"] == 0.0


def test_unknown_or_missing_keywords_are_one_line_type_errors(tmp_path):
    with pytest.raises(TypeError) as raised:
        screen(ITEMS, bluntness_nm=30.0, depth_nm=20.0, final_depth=5.0, db=tmp_path / "x.db")
    message = str(raised.value)
    assert message.startswith("screen() got unexpected keyword argument(s) final_depth; "
                              "valid names: ")
    assert "final_depth_nm" in message and "chunk_size" in message and "\n" not in message
    with pytest.raises(TypeError, match=r"screen\(\) needs settings= or the keyword\(s\) "
                                        "depth_nm"):
        screen(ITEMS, bluntness_nm=30.0, db=tmp_path / "x.db")
    with pytest.raises(TypeError, match="settings must be a ScreenSettings"):
        screen(ITEMS, {"bluntness_nm": 30.0}, db=tmp_path / "x.db")
    assert not (tmp_path / "x.db").exists()
