"""Shared test configuration: the ``slow`` marker and session-wide fixtures.

Slow tests (marked ``@pytest.mark.slow``) run in CI (``CI`` set in the environment, as
``.ci/run`` does) or with ``--run-slow``; locally the default loop skips them.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
#: The embedded tungsten workbook (MIT, see data/tungsten/README.md).
TUNGSTEN_WORKBOOK = ROOT / "data" / "tungsten" / "Tungsten_TipRadius.xlsx"
#: Real instrument files shipped beside the repository in development trees and CI.
SHARED_DATA = ROOT.parent / "shared" / "data"


def pytest_addoption(parser: pytest.Parser) -> None:
    parser.addoption("--run-slow", action="store_true", default=False,
                     help="also run tests marked slow (always on when CI is set)")


def _run_slow(config: pytest.Config) -> bool:
    return bool(config.getoption("--run-slow")) or bool(os.environ.get("CI"))


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    if _run_slow(config):
        return
    skip = pytest.mark.skip(reason="slow: run with --run-slow (CI runs it)")
    for item in items:
        if "slow" in item.keywords:
            item.add_marker(skip)


@pytest.fixture(scope="session")
def tungsten_curves():
    """The 14 tests of the tungsten workbook, read once per session (read-only curves)."""
    from nanoindent_ase.io import read_curves

    return tuple(read_curves(TUNGSTEN_WORKBOOK))


@pytest.fixture(scope="session")
def shared_data() -> Path:
    """The real instrument files of ``../shared/data``; skips when the tree is not there."""
    if not SHARED_DATA.is_dir():
        pytest.skip(f"shared data not found at {SHARED_DATA}")
    return SHARED_DATA
