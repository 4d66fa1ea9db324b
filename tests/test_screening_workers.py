"""Screening runs and their processes: settings checked first, workers that die with
their parent, a dead worker reported as resumable."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from nanoindent_ase.screening import pool, screen

ROOT = Path(__file__).resolve().parents[1]
D, DEPTH = 100.0, 50.0


@pytest.mark.parametrize("bad, match", [
    (dict(tol=0), "tol"),
    (dict(tol="1e-3"), "tol"),
    (dict(surface_normal=(0, 0, 0)), "surface_normal"),
    (dict(n_points=2.5), "n_points"),
    (dict(method="magic"), "method"),
    (dict(final_depth_nm=DEPTH), "final_depth_nm"),
    (dict(depth_nm=5e-8), "metres"),
    (dict(bluntness_nm=None), "bluntness_nm"),
    (dict(chunk_size=0), "chunk_size"),
    (dict(workers=-1), "workers"),
    (dict(resume="yes"), "resume"),
])
def test_bad_settings_are_refused_before_any_pool_or_database(tmp_path, monkeypatch, bad,
                                                             match):
    def no_pool(workers):
        raise AssertionError("a pool was started before the settings were checked")

    monkeypatch.setattr(pool, "make_pool", no_pool)
    kwargs = dict(bluntness_nm=D, depth_nm=DEPTH, db=tmp_path / "s.db", progress=False,
                  method="bem", workers=2)
    kwargs.update(bad)
    with pytest.raises(ValueError, match=match):
        screen(["Cu", "KCl"], **kwargs)
    assert not (tmp_path / "s.db").exists()


def _children(pid: int) -> list[int]:
    found = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                fields = (entry / "stat").read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[1]) == pid:
                found.append(int(entry.name))
    return found


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"  # a zombie has exited; only its exit status is left


@pytest.mark.slow
@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs /proc (Linux)")
def test_sigkill_of_the_main_process_takes_its_workers_with_it(tmp_path):
    pids_file = tmp_path / "children.json"
    script = textwrap.dedent(f"""
        import json, os, time
        from pathlib import Path
        from nanoindent_ase.materials import ElasticConstants
        from nanoindent_ase.screening import screen

        def children():
            found = []
            for entry in Path("/proc").iterdir():
                if entry.name.isdigit():
                    try:
                        fields = (entry / "stat").read_text().rsplit(")", 1)[1].split()
                    except OSError:
                        continue
                    if int(fields[1]) == os.getpid():
                        found.append(int(entry.name))
            return found

        def hold(n):  # after the first chunk: report the children, then wait to be killed
            Path({str(pids_file)!r}).write_text(json.dumps(children()))
            time.sleep(120)

        items = [ElasticConstants.cubic(100 + 10 * i, 50, 40, name=f"c{{i}}")
                 for i in range(8)]
        screen(items, bluntness_nm=100, depth_nm=50, method="bem", tol=1e-2, n_points=3,
               workers=2, db={str(tmp_path / "s.db")!r}, progress=False, on_chunk=hold)
    """)
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    proc = subprocess.Popen([sys.executable, "-c", script], env=env)
    try:
        deadline = time.time() + 120
        while not pids_file.exists() and time.time() < deadline and proc.poll() is None:
            time.sleep(0.1)
        assert pids_file.exists(), "the run never committed a chunk"
        time.sleep(0.2)
        children = json.loads(pids_file.read_text())
        assert len(children) >= 2  # the two workers (and the resource tracker)
        proc.send_signal(signal.SIGKILL)
        proc.wait()
        deadline = time.time() + 15
        while any(_alive(pid) for pid in children) and time.time() < deadline:
            time.sleep(0.1)
        assert not [pid for pid in children if _alive(pid)]
    finally:
        if proc.poll() is None:
            proc.kill()


def test_worker_pool_initializer_exits_when_the_parent_is_already_gone(monkeypatch):
    calls, exits = [], []

    class Libc:  # stands in for the C library: no prctl on the test process itself
        def prctl(self, *args):
            calls.append(args)
            return 0

    monkeypatch.setattr(pool.ctypes, "CDLL", lambda *a, **k: Libc())
    monkeypatch.setattr(pool.os, "_exit", lambda code: exits.append(code))
    monkeypatch.setattr(pool.threading, "Thread", lambda **kw: type(
        "T", (), {"start": lambda self: None})())
    pool._die_with_parent(os.getppid() + 10 ** 7)  # a pid that is not our parent
    assert exits == [1]
    if sys.platform.startswith("linux"):
        assert calls[0][:2] == (1, int(signal.SIGKILL))  # PR_SET_PDEATHSIG
    exits.clear()
    pool._die_with_parent(os.getppid())
    assert exits == []
