"""Screening rows out of the database: plain records, CSV (standard library only) and,
where pandas is installed, a DataFrame."""

from __future__ import annotations

import csv
import math
from pathlib import Path
from typing import Any, Iterator

import numpy as np

from .store import ScreenStore

__all__ = ["iter_records", "to_csv", "to_dataframe"]

_SCALARS = (int, float, str, bool, np.number, np.bool_)


def iter_records(db: Any = "screen.db", *, status: str | None = None,
                 data: bool = True) -> Iterator[dict]:
    """Every row as a flat dict: ``id``, ``formula``, the key-value pairs and (``data=True``)
    the scalar entries of ``data`` (P0, stiffness, per-flag validity, ...).

    Parameters
    ----------
    db : str, Path, ase.db SQLite database or ScreenStore
    status : {"ok", "failed"}, optional
        Only rows of this status.
    data : bool
        Include the scalar entries of each row's ``data``.
    """
    store = db if isinstance(db, ScreenStore) else ScreenStore(db)
    if not store.path.is_file():
        raise FileNotFoundError(f"no such database: {store.path}")
    if status is not None and status not in ("ok", "failed"):
        raise ValueError(f"status must be 'ok', 'failed' or None, got {status!r}")
    query = f"status={status}" if status else None
    for row in store.db.select(query, include_data=data):
        record = {"id": row.id, "formula": row.formula}
        record.update(row.key_value_pairs)
        for key in ("name", "source", "error"):
            value = record.get(key)
            if isinstance(value, str) and value.startswith("'"):
                record[key] = value[1:]  # stored quoted: it reads as a number
        if data:
            for key, value in (row.data or {}).items():
                if isinstance(value, _SCALARS) and not key.endswith("_rows"):
                    record.setdefault(key, value.item() if isinstance(
                        value, (np.number, np.bool_)) else value)
        yield record


def _sorted(records: list, sort_by: str | None) -> list:
    if not sort_by:
        return records

    def key(record):
        value = record.get(sort_by)
        missing = value is None or (isinstance(value, float) and math.isnan(value))
        return (missing, 0.0 if missing else value)

    if not any(sort_by in r for r in records):
        return records
    return sorted(records, key=key)  # stable; rows without the value last


def to_csv(db: Any = "screen.db", path: Any = "screen.csv", *, status: str | None = None,
           sort_by: str | None = None, data: bool = True) -> Path:
    """Write every row (see :func:`iter_records`) to a CSV file; returns the path.

    Columns are the union of the rows' keys in order of first appearance; a row without
    a column has an empty cell. The folder of ``path`` must exist.
    """
    path = Path(path)
    if path.is_dir():
        raise ValueError(f"the CSV path {path} is a folder; give a file name")
    if not path.parent.is_dir():
        raise FileNotFoundError(f"the folder of the CSV file {path} does not exist")
    records = _sorted(list(iter_records(db, status=status, data=data)), sort_by)
    columns: dict = {}
    for record in records:
        columns.update(dict.fromkeys(record))
    with open(path, "w", newline="", encoding="utf-8") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(columns), restval="")
        writer.writeheader()
        writer.writerows(records)
    return path


def to_dataframe(db: Any = "screen.db", *, status: str | None = None,
                 sort_by: str | None = None, data: bool = True):
    """Every row (see :func:`iter_records`) as a pandas DataFrame (needs pandas)."""
    try:
        import pandas as pd
    except ImportError:
        raise ImportError("to_dataframe needs pandas (pip install pandas); to_csv and "
                          "iter_records do not") from None
    records = _sorted(list(iter_records(db, status=status, data=data)), sort_by)
    return pd.DataFrame.from_records(records)
