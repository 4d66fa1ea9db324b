"""screen(): numbers against the public API, inputs, failures, resume, executors, kills."""

from __future__ import annotations

import os
import signal
import sqlite3
import subprocess
import sys
import textwrap
import time
import warnings
from pathlib import Path

import ase.db
import numpy as np
import pytest

from nanoindent_ase import load_curve, modulus_bias, relative_deviation
from nanoindent_ase.materials import ElasticConstants, get_material, list_materials
from nanoindent_ase.screening import (
    ScreenSummary,
    compute_one,
    compute_table_batch,
    iter_items,
    make_settings,
    screen,
    to_csv,
    to_dataframe,
)

FIXTURES = Path(__file__).parent / "fixtures" / "mp_elasticity"
ROOT = Path(__file__).resolve().parents[1]
D, DEPTHS = 100.0, (20.0, 50.0, 80.0)


def _rows(path):
    return list(ase.db.connect(str(path)).select())


def _count_read_only(path):
    with sqlite3.connect(Path(path).resolve().as_uri() + "?mode=ro", uri=True) as con:
        return con.execute("SELECT COUNT(*) FROM systems").fetchone()[0]


def _random_cubic(n, seed=0):
    rng = np.random.default_rng(seed)
    c11 = rng.uniform(50, 500, n)
    return [ElasticConstants.cubic(a, a * r, c, name=f"r{i}") for i, (a, r, c) in
            enumerate(zip(c11, rng.uniform(0.2, 0.7, n), rng.uniform(20, 200, n)))]


def test_table_batch_matches_scalar_path_and_public_api():
    settings = make_settings(bluntness_nm=D, depth_nm=DEPTHS, method="table")
    materials = [get_material(n) for n in list_materials()]
    batch = compute_table_batch([m.voigt_GPa for m in materials], [m.name for m in materials],
                                settings, [m.zener_ratio for m in materials])
    for m, (kv, data) in zip(materials, batch):
        kv1, data1 = compute_one(m.voigt_GPa, m.name, settings)
        for key, value in kv1.items():
            if isinstance(value, float):
                assert kv[key] == pytest.approx(value, rel=1e-9, abs=1e-12), (m.name, key)
            else:
                assert kv[key] == value
        np.testing.assert_allclose(data["curve"], data1["curve"], rtol=1e-9)
        # ... and against the public API directly.
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            td = load_curve(m, bluntness_nm=D, depth_nm=np.array(DEPTHS), method="table")
            no = load_curve(m, bluntness_nm=D, depth_nm=np.array(DEPTHS), method="table",
                            tangential=False)
        np.testing.assert_allclose(data["at_depths"][1], td.load_mN, rtol=1e-12)
        np.testing.assert_allclose(data["at_depths"][2], no.load_mN, rtol=1e-12)
        bias = modulus_bias(td.poisson, DEPTHS[-1] / D, method="table")
        assert kv["bias_E"] == pytest.approx(bias.ratio_bem, rel=1e-6)
        assert kv["bias_eq11"] == pytest.approx(bias.ratio_eq11, rel=1e-12)
        assert kv["bias_eq12"] == pytest.approx(bias.ratio_eq12, rel=1e-12)
        dev = relative_deviation(td.poisson, np.array(DEPTHS) / D, method="table")
        np.testing.assert_allclose(data["at_depths"][3], dev.dev_model, rtol=1e-9)
        np.testing.assert_allclose(data["at_depths"][4], dev.dev_formula, rtol=1e-9)
        assert data["valid_rigid_tip"] == (kv["E_GPa"] / 1141.0 <= 0.25)


def test_mixed_inputs_failures_and_atoms(tmp_path):
    from ase.build import bulk
    from pymatgen.core import Lattice, Structure

    db = tmp_path / "s.db"
    nacl = Structure(Lattice.cubic(5.64), ["Na", "Cl"], [[0, 0, 0], [0.5, 0.5, 0.5]])
    items = ["Cu", get_material("Al"), get_material("Ni").to_pymatgen(), nacl,
             bulk("Au", "fcc", a=4.078), FIXTURES, FIXTURES / "bad", "Unobtainium",
             np.eye(3)]
    summary = screen(items, bluntness_nm=D, depth_nm=DEPTHS, db=db, progress=False)
    assert isinstance(summary, ScreenSummary)
    # 5 direct + 4 jsonl + 1 hexagonal; bad: 3 docs, the unknown name, the array
    assert (summary.n_done, summary.n_failed, summary.n_skipped) == (10, 5, 0)
    flat = summary.summary()
    assert not any(isinstance(v, (list, tuple, dict)) for v in flat.values())
    assert (flat["n_done"], flat["n_failed"], flat["db"]) == (10, 5, str(db))
    text = summary.report(max_lines=2)
    assert text.startswith(f"screened into {db}: 10 done, 0 skipped, 5 failed")
    assert text.count("  failed: ") == 2 and "... and 3 more failures" in text
    rows = _rows(db)
    assert len(rows) == 15
    failed = {r.name: r.error for r in rows if r.status == "failed"}
    assert "C44 = -5" in failed["W (fixture-unstable)"]
    assert "no 6x6 elastic tensor" in failed["Ge (fixture-missing)"]
    assert "unknown material" in failed["Unobtainium"]
    by_name = {r.name: r for r in rows}
    assert by_name["Au"].natoms == 1 and by_name["NaCl"].natoms == 2  # atoms where given
    assert by_name["Cu"].natoms == 0
    hexa = by_name["Mg (fixture-Mg-hex)"]
    assert hexa.status == "ok" and "zener" not in hexa  # not cubic
    row = by_name["Cu"]
    assert row.P_td_mN > row.P_notd_mN and 0.9 < row.bias_E < 1 and row.method == "table"
    assert row.data["curve"].shape[0] == 7
    np.testing.assert_allclose(row.data["voigt_GPa"], get_material("Cu").voigt_GPa)
    # rows of an ase.db are items too: re-screen with another bluntness
    summary2 = screen(str(db), bluntness_nm=50.0, depth_nm=DEPTHS, db=tmp_path / "t.db",
                      progress=False)
    assert summary2.n_done == 10 and summary2.n_failed == 5  # failed rows have no tensor


def test_resume_skips_done_retries_failed_and_writes_no_duplicates(tmp_path):
    db = tmp_path / "s.db"
    items = list_materials() + ["Unobtainium", "Cu"]  # Cu twice: one row
    first = screen(items, bluntness_nm=D, depth_nm=DEPTHS, db=db, progress=False)
    assert (first.n_done, first.n_failed, first.n_skipped) == (19, 1, 1)
    again = screen(items, bluntness_nm=D, depth_nm=DEPTHS, db=db, progress=False)
    assert (again.n_done, again.n_failed, again.n_skipped) == (0, 1, 20)
    rows = _rows(db)
    assert len(rows) == 20 and len({r.screen_key for r in rows}) == 20
    other = screen(items, bluntness_nm=D, depth_nm=(30.0,), db=db, progress=False)
    assert other.n_done == 19  # new settings, new keys
    assert len(_rows(db)) == 40
    meta = ase.db.connect(str(db)).metadata["screen_settings"]
    assert len(meta) == 2
    fresh = screen(items, bluntness_nm=D, depth_nm=DEPTHS, db=db, progress=False,
                   resume=False)
    assert fresh.n_done == 19 and len(_rows(db)) == 40  # overwritten in place


def test_export_csv_without_pandas_and_dataframe_with_it(tmp_path, monkeypatch):
    import csv
    import sys

    db = tmp_path / "s.db"
    screen(["Cu", "W", "KCl", "Unobtainium"], bluntness_nm=D, depth_nm=DEPTHS, db=db,
           progress=False)
    monkeypatch.setitem(sys.modules, "pandas", None)  # as if pandas were not installed
    path = to_csv(db, tmp_path / "s.csv", sort_by="bias_E")
    with open(path, newline="") as handle:
        rows = list(csv.DictReader(handle))
    assert len(rows) == 4 and rows[-1]["name"] == "Unobtainium"  # no bias: last
    biases = [float(r["bias_E"]) for r in rows[:3]]
    assert biases == sorted(biases)
    for column in ("Er_GPa", "bias_E", "P_td_mN", "dev_eq8", "P0_td", "valid_depth", "error"):
        assert column in rows[0]
    ok = {r["name"]: r for r in rows if r["status"] == "ok"}
    assert float(ok["Cu"]["bias_E"]) == pytest.approx(
        next(ase.db.connect(str(db)).select(name="Cu")).bias_E, rel=1e-15)
    with pytest.raises(ImportError, match="needs pandas"):
        to_dataframe(db)
    monkeypatch.undo()
    pytest.importorskip("pandas")
    frame = to_dataframe(db, status="ok", sort_by="bias_E")
    assert list(frame["bias_E"]) == sorted(frame["bias_E"]) and len(frame) == 3


def test_bad_settings_raise():
    with pytest.raises(ValueError, match="metres"):
        screen(["Cu"], bluntness_nm=1e-7, depth_nm=5e-8, db=None, progress=False)
    with pytest.raises(ValueError, match="depth"):
        screen(["Cu"], bluntness_nm=D, depth_nm=-1, db=None, progress=False)


def test_dask_localcluster_executor_matches_main_process(tmp_path):
    distributed = pytest.importorskip("dask.distributed")
    items = _random_cubic(300) + ["Cu", "Unobtainium"]
    local = screen(items, bluntness_nm=D, depth_nm=DEPTHS, db=tmp_path / "a.db",
                   progress=False)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as cluster:
        with distributed.Client(cluster) as client:
            remote = screen(items, bluntness_nm=D, depth_nm=DEPTHS, db=tmp_path / "b.db",
                            executor=client.get_executor(), chunk_size=50, progress=False)
            # the BEM through Dask too (two items, coarse tolerance)
            bem = screen(["Cu", "KCl"], bluntness_nm=D, depth_nm=50.0, method="bem",
                         tol=1e-2, n_points=3, db=tmp_path / "c.db",
                         executor=client.get_executor(), progress=False)
    assert (remote.n_done, remote.n_failed) == (local.n_done, local.n_failed) == (301, 1)
    a = {r.screen_key: r.bias_E for r in _rows(tmp_path / "a.db") if r.status == "ok"}
    b = {r.screen_key: r.bias_E for r in _rows(tmp_path / "b.db") if r.status == "ok"}
    assert a == b
    assert bem.n_done == 2
    rows = {r.name: r for r in _rows(tmp_path / "c.db")}
    assert rows["Cu"].method == "bem"
    same = make_settings(bluntness_nm=D, depth_nm=50.0, method="table", n_points=3)
    table_kv, _ = compute_one(get_material("Cu").voigt_GPa, "Cu", same)
    assert rows["Cu"].bias_E == pytest.approx(table_kv["bias_E"], abs=2e-3)
    assert rows["Cu"].P_td_mN == pytest.approx(table_kv["P_td_mN"], rel=1e-2)


def test_worker_killed_then_resume(tmp_path):
    """A worker process dies mid-run: what was written stays, the rerun completes."""
    import concurrent.futures as cf
    import multiprocessing
    import threading

    db = tmp_path / "s.db"
    # Enough BEM work that the killer (which waits for the first row) strikes mid-run.
    items = _random_cubic(16, seed=3)
    kwargs = dict(bluntness_nm=D, depth_nm=50.0, method="bem", tol=3e-3, n_points=3,
                  db=db, progress=False)
    pool = cf.ProcessPoolExecutor(2, mp_context=multiprocessing.get_context("fork"))
    pids = list(pool.submit(os.getpid).result() for _ in range(1))

    def killer():
        deadline = time.time() + 30
        while time.time() < deadline:
            try:  # read-only: an ase.db connect here could race the run creating its tables
                if db.exists() and _count_read_only(db) >= 1:
                    break
            except sqlite3.Error:  # the tables may not exist yet
                pass
            time.sleep(0.05)
        for pid in list(pool._processes):  # noqa: SLF001 - the test needs a worker pid
            os.kill(pid, signal.SIGKILL)
            break

    thread = threading.Thread(target=killer)
    thread.start()
    with pytest.raises(cf.process.BrokenProcessPool, match="rerun to resume") as info:
        screen(items, executor=pool, **kwargs)
    assert str(db) in str(info.value)
    thread.join()
    pool.shutdown(wait=False, cancel_futures=True)
    written = len(_rows(db))
    assert 1 <= written < len(items), pids
    summary = screen(items, workers=0, **kwargs)
    assert summary.n_skipped == written and summary.n_done == len(items) - written
    rows = _rows(db)
    assert len(rows) == len(items) and len({r.screen_key for r in rows}) == len(items)


def test_main_process_killed_then_resume(tmp_path):
    """SIGKILL the screening process mid-run; the rerun finishes with every item once."""
    db = tmp_path / "s.db"
    n, chunk = 3000, 100
    script = textwrap.dedent(f"""
        import time, numpy as np
        from nanoindent_ase.materials import ElasticConstants
        from nanoindent_ase.screening import screen
        rng = np.random.default_rng(1)
        c11 = rng.uniform(50, 500, {n})
        items = [ElasticConstants.cubic(a, a * r, c, name=f"r{{i}}") for i, (a, r, c) in
                 enumerate(zip(c11, rng.uniform(0.2, 0.7, {n}), rng.uniform(20, 200, {n})))]
        screen(items, bluntness_nm=100, depth_nm=50, db={str(db)!r}, chunk_size={chunk},
               progress=False, on_chunk=lambda k: time.sleep(0.1))
    """)
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    proc = subprocess.Popen([sys.executable, "-c", script], env=env)
    deadline = time.time() + 40
    while time.time() < deadline:
        time.sleep(0.1)
        try:
            if db.exists() and len(_rows(db)) >= 5 * chunk:
                break
        except Exception:  # noqa: BLE001 - the database may be mid-creation
            continue
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    written = len(_rows(db))
    assert 0 < written < n and written % chunk == 0  # whole transactions only
    rng = np.random.default_rng(1)
    c11 = rng.uniform(50, 500, n)
    items = [ElasticConstants.cubic(a, a * r, c, name=f"r{i}") for i, (a, r, c) in
             enumerate(zip(c11, rng.uniform(0.2, 0.7, n), rng.uniform(20, 200, n)))]
    summary = screen(items, bluntness_nm=100, depth_nm=50, db=db, progress=False)
    assert summary.n_skipped == written and summary.n_done == n - written
    rows = _rows(db)
    assert len(rows) == n and len({r.screen_key for r in rows}) == n


def test_iter_items_reads_every_input_format():
    labels = [i.label for i in iter_items(FIXTURES)]
    assert labels == ["Mg (fixture-Mg-hex)", "Cu (fixture-Cu)", "Al (fixture-Al)",
                      "NaCl (fixture-NaCl)", "Si (fixture-Si)"]
    assert [i.label for i in iter_items("all")] == list_materials()


def test_auto_uses_the_table_and_falls_back_to_bem_beyond_it(tmp_path):
    db = tmp_path / "auto.db"
    auxetic = ElasticConstants.isotropic(10.0, -0.8, name="auxetic")  # eps(nu) = 0.72
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        summary = screen(["Cu", auxetic], bluntness_nm=10.0, depth_nm=[5.0, 15.0], db=db,
                         progress=False, n_points=4, tol=1e-3)
    assert summary.n_done == 2 and summary.n_failed == 0
    methods = {row.name: row.method for row in _rows(db)}
    # q = 0.72 sqrt(1.5) = 0.88 is beyond the table's 0.75: that item ran the BEM.
    assert methods["auxetic"] == "bem" and methods["Cu"] == "table"
