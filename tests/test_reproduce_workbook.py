"""``reproduce --quick`` reads only the tungsten tests it fits: the same curves as a full read."""

import dataclasses

import numpy as np
import pytest

from nanoindent_ase.io import read_curves
from nanoindent_ase.reproduce.workbook import read_first_tests
from nanoindent_ase.resources import TUNGSTEN_XLSX, data_path


def _same(a, b) -> bool:
    if isinstance(a, np.ndarray):
        return np.array_equal(a, b, equal_nan=True)
    if isinstance(a, (tuple, list)) and a and dataclasses.is_dataclass(a[0]):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b))
    if dataclasses.is_dataclass(a) and not isinstance(a, type):
        return all(_same(getattr(a, f.name), getattr(b, f.name))
                   for f in dataclasses.fields(a))
    return bool(a == b)


@pytest.mark.parametrize("count", [1, 3])
def test_first_tests_are_the_full_reads_first_curves(count):
    path = data_path(*TUNGSTEN_XLSX)
    full = read_curves(path)
    first = read_first_tests(path, count)
    assert [c.name for c in first] == [f"Test {k}" for k in range(1, count + 1)]
    for ours, reference in zip(first, full[:count]):
        for field in dataclasses.fields(reference):
            assert _same(getattr(ours, field.name), getattr(reference, field.name)), \
                (reference.name, field.name)
        # the summary sheets were read: the test's metadata is there
        assert ours.metadata


def test_more_tests_than_the_workbook_holds_gives_them_all():
    path = data_path(*TUNGSTEN_XLSX)
    assert [c.name for c in read_first_tests(path, 99)] == [c.name for c in read_curves(path)]
