"""The package as installed: every subpackage listed for setuptools, the version in one place."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    tomllib = pytest.importorskip("tomli")


def _pyproject() -> dict:
    return tomllib.loads((ROOT / "pyproject.toml").read_text())


def test_every_subpackage_is_listed_for_installation():
    # pyproject lists packages explicitly (the data folder is mapped into the package), so a
    # new subpackage missing from the list would be absent from a non-editable install.
    listed = set(_pyproject()["tool"]["setuptools"]["packages"])
    on_disk = {
        ".".join(init.parent.relative_to(ROOT).parts)
        for init in (ROOT / "nanoindent_ase").rglob("__init__.py")
    }
    assert on_disk - listed == set()


def test_version_has_one_source():
    project = _pyproject()["project"]
    assert "version" not in project and "version" in project["dynamic"]
    import nanoindent_ase
    from nanoindent_ase._version import __version__

    assert nanoindent_ase.__version__ == __version__


def test_import_is_light():
    # import nanoindent_ase must load neither ase, pymatgen, matplotlib nor scipy: every
    # public name is imported on first use.
    import subprocess

    code = ("import sys, nanoindent_ase; "
            "print(','.join(m for m in ('ase', 'pymatgen', 'matplotlib', 'scipy') "
            "if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, cwd=ROOT)
    assert out.stdout.strip() == ""


def test_public_names_resolve():
    import nanoindent_ase

    for name in nanoindent_ase.__all__:
        assert getattr(nanoindent_ase, name) is not None, name
