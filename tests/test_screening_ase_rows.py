"""The SQL row writer of screening (screening.ase_rows) against ase.db's own ``write``.

The same rows go into two fresh files, once through ``ScreenStore`` (whose new rows without
atoms take the SQL writer) and once through ``ase.db.connect(...).write``; every table of
ase.db must hold the same entries, except a row's own unique_id and time stamps.
"""

from __future__ import annotations

import sqlite3

import ase.db
import numpy as np
import pytest
from ase import Atoms

from nanoindent_ase.screening import ScreenStore, screen
from nanoindent_ase.screening.ase_rows import KNOWN_SCHEMA_VERSION, EmptyAtomsRows

_TABLES = ("keys", "text_key_values", "number_key_values", "species")


def _rows(n):
    rng = np.random.default_rng(3)
    rows = []
    for i in range(n):
        kv = {"screen_key": f"k{i:04d}x", "name": f"item {i}", "E_GPa": float(rng.uniform(1, 9)),
              "valid": bool(i % 2), "count": i, "flag": np.bool_(i % 3 == 0),
              "dev": np.float64(rng.normal()), "status": "ok" if i % 5 else "failed",
              "label": np.str_(f"L{i}")}
        data = {"curve": rng.normal(size=(7, 4)), "at_depths": rng.normal(size=(5, 2)),
                "note": "x" * i, "P0": float(rng.normal()), "ok": True,
                "voigt_GPa": np.eye(6) * i}
        rows.append((kv["screen_key"], None, kv, data, kv["status"]))
    return rows


def _table(path, table):
    con = sqlite3.connect(str(path))
    try:
        # an SQL table is a set: the order of its entries carries nothing
        return sorted(con.execute(f"SELECT * FROM {table}").fetchall(), key=repr)
    finally:
        con.close()


def _systems(path):
    con = sqlite3.connect(str(path))
    try:
        cursor = con.execute("SELECT * FROM systems ORDER BY id")
        names = [c[0] for c in cursor.description]
        return [dict(zip(names, row)) for row in cursor.fetchall()]
    finally:
        con.close()


def test_rows_match_ase_db_write_table_by_table(tmp_path):
    rows = _rows(300)
    store = ScreenStore(tmp_path / "sql.db").open()
    assert store.write(rows) == [True] * len(rows)
    store.close()
    reference = ase.db.connect(str(tmp_path / "ase.db"), use_lock_file=False)
    with reference:
        for _, _, kv, data, _ in rows:
            reference.write(Atoms(), key_value_pairs=kv, data=data)
    assert reference.version == KNOWN_SCHEMA_VERSION
    ours, theirs = _systems(tmp_path / "sql.db"), _systems(tmp_path / "ase.db")
    assert len(ours) == len(theirs) == 300
    for mine, ref in zip(ours, theirs):
        assert len(mine["unique_id"]) == 32 and mine["unique_id"] != ref["unique_id"]
        assert mine["ctime"] == mine["mtime"] and abs(mine["ctime"] - ref["ctime"]) < 1e-4
        for name in ("unique_id", "ctime", "mtime"):
            del mine[name], ref[name]
        assert mine == ref
    assert len({row["unique_id"] for row in _systems(tmp_path / "sql.db")}) == 300
    for table in _TABLES:
        assert _table(tmp_path / "sql.db", table) == _table(tmp_path / "ase.db", table), table
    # and ase.db reads them back as it wrote them
    for mine, ref in zip(ase.db.connect(str(tmp_path / "sql.db")).select(),
                         ase.db.connect(str(tmp_path / "ase.db")).select()):
        assert mine.key_value_pairs == ref.key_value_pairs
        assert mine.data.keys() == ref.data.keys()
        for key in ref.data:
            assert np.array_equal(mine.data[key], ref.data[key])
        assert mine.toatoms() == ref.toatoms() == Atoms()
    assert ase.db.connect(str(tmp_path / "sql.db")).count("E_GPa>5") == \
        ase.db.connect(str(tmp_path / "ase.db")).count("E_GPa>5") > 0


def test_screen_queries_are_the_same_as_through_ase_db(tmp_path):
    """A screen's rows answer ase.db queries (numbers, strings, booleans) as before."""
    summary = screen(["Cu", "W", "Al"], bluntness_nm=100.0, depth_nm=50.0,
                     db=tmp_path / "s.db", progress=False)
    assert summary.n_done == 3
    db = ase.db.connect(str(tmp_path / "s.db"))
    rows = list(db.select())
    assert {row.valid for row in rows} == {True, False}  # W is beyond the rigid-tip ratio
    assert sorted(row.name for row in db.select("valid=True,status=ok")) == sorted(
        row.name for row in rows if row.valid and row.status == "ok")
    assert [row.name for row in db.select("E_GPa>300")] == ["W"]
    assert db.count(name="W") == 1 and db.count("valid=False") == 1


def test_bad_values_are_refused_like_ase_db(tmp_path):
    store = ScreenStore(tmp_path / "bad.db").open()
    rows = _rows(3)
    rows[2][2]["name"] = "12.5"  # a string ase.db would read as a number
    with pytest.raises(ValueError, match="12.5"):
        store.write(rows)
    rows = _rows(3)
    rows[2][2]["name"] = [1, 2]
    with pytest.raises(ValueError, match="Bad value"):
        store.write(rows)
    bad_key = _rows(3)
    bad_key[2][2]["id"] = 3.0  # a reserved key: a new set of keys gets ase.db's full check
    with pytest.raises(ValueError, match="Bad key"):
        store.write(bad_key)
    store.close()
    assert ase.db.connect(str(tmp_path / "bad.db")).count() == 0  # each rolled back


def test_other_schema_versions_use_ase_db_write(tmp_path):
    db = ase.db.connect(str(tmp_path / "v.db"), use_lock_file=False)
    db.count()
    writer = EmptyAtomsRows(db)
    assert writer.usable()
    db.version = KNOWN_SCHEMA_VERSION + 1
    assert not writer.usable()


def test_flat_data_bytes_are_ase_db_object_to_bytes():
    from ase.db.core import object_to_bytes

    from nanoindent_ase.screening.ase_rows import _flat_data_bytes

    rng = np.random.default_rng(5)
    data = {"a": rng.normal(size=(3, 4)), "b": 1.5, "c": "text \u00e9", "d": True, "e": None,
            "f": 3, "g": np.float64(2.25), "h": rng.normal(size=7)[::2], "i": np.zeros(0)}
    assert _flat_data_bytes(data) == object_to_bytes(data)
    for other in ({"x": [1, 2]}, {"x": {"y": 1}}, {"x": np.arange(3)}, {1: 2.0}):
        assert _flat_data_bytes(other) is None  # left to ase.db's encoder


def test_a_key_rewritten_in_the_same_batch_keeps_only_its_new_entries(tmp_path):
    # A failed row replaced within one batch goes through db.write(id=...), which deletes
    # the row's key-table entries: those of the SQL insert must be in the tables by then.
    path = tmp_path / "again.db"
    rows = [("t0", None, {"screen_key": "t0", "status": "ok", "E": 0.5}, {}, "ok"),
            ("k", None, {"screen_key": "k", "status": "failed", "E": 1.0}, {}, "failed"),
            ("k", None, {"screen_key": "k", "status": "ok", "E": 2.0}, {}, "ok")]
    with ScreenStore(path).open() as store:
        assert store.write(rows) == [True, True, True]
    db = ase.db.connect(str(path))
    assert [r.id for r in db.select(E=1.0)] == []
    assert [r.id for r in db.select(status="failed")] == []
    assert [r.E for r in db.select(screen_key="k")] == [2.0]
    numbers = [entry for entry in _table(path, "number_key_values") if entry[-1] == 2]
    assert numbers == [("E", 2.0, 2)]
    assert sorted(_table(path, "keys")) == sorted(set(_table(path, "keys")))


def test_none_for_key_value_pairs_or_data_as_ase_db_takes_them(tmp_path):
    path = tmp_path / "none.db"
    rows = [("a", None, {"screen_key": "a"}, None, "ok"),
            ("b", None, {"screen_key": "b"}, None, "ok"), ("c", None, None, {"x": 1.0}, "ok")]
    with ScreenStore(path).open() as store:
        assert store.write(rows) == [True, True, True]
    db = ase.db.connect(str(path))
    assert db.count() == 3 and db.get(id=3).data == {"x": 1.0}
