"""ase.db rows without a structure, inserted by SQL in the layout ase.db itself writes.

A screening row of an item without atoms (elastic constants, a material name, an MP
document) is an empty ``Atoms`` with key-value pairs and data. ``ase.db``'s ``write``
spends about 0.5 ms on such a row in Python (a chemical-formula parse of every key, an
``AtomsRow``, one ``INSERT`` per table), more than the whole screening computation.
:class:`EmptyAtomsRows` writes the same rows at a fraction of that:

* the columns that do not depend on the row (the empty structure's blobs, user name,
  masses, volume, ...) are copied from a *template*: the first such row of the store,
  written by ``ase.db``'s own ``write`` and read back;
* ``unique_id`` (``uuid4().hex``), ``ctime = mtime`` (``ase.db.core.now()``), the key-value
  pairs (``db.encode``) and the data (``db.encode(..., binary=True)``) are made per row by
  ase.db's own functions;
* the ``keys``, ``text_key_values`` and ``number_key_values`` entries are those ase.db
  writes (numbers and booleans as REAL, strings as TEXT), one ``executemany`` per table and
  transaction;
* ase.db's key check (``ase.db.core.check``) runs once per distinct set of keys, its value
  check on every row.

It is used only for ase.db's SQLite schema version 9 (the one this code was checked
against, row by row, in ``tests/test_screening_store.py``); other versions, rows with
atoms and rows that overwrite an existing id go through ``ase.db``'s ``write``.
"""

from __future__ import annotations

import json
import numbers
import sqlite3
import uuid
from typing import Any

import numpy as np

__all__ = ["EmptyAtomsRows", "KNOWN_SCHEMA_VERSION"]

#: The ase.db SQLite schema version whose layout :class:`EmptyAtomsRows` writes.
KNOWN_SCHEMA_VERSION = 9
_MAX_CHECKED_TEXT = 4096  # texts remembered as checked (bounded: names are unique)
_PLAIN = (float, int, bool, str, type(None), np.float64)
_FLOAT64 = np.dtype(np.float64)


class EmptyAtomsRows:
    """Inserts rows with an empty structure into one ase.db SQLite database.

    Parameters
    ----------
    db : ase.db SQLite database
        The database (``ase.db.connect(path, type="db")``) whose layout is copied.

    Use :meth:`usable` first; then, inside one write transaction on ``con``,
    :meth:`insert` per row (the template row is written by ``db.write``) and
    :meth:`finish` before the commit.
    """

    def __init__(self, db: Any):
        self.db = db
        self._template: dict | None = None
        self._columns: list[str] = []
        self._insert = ""
        self._checked_keys: set[tuple] = set()
        self._checked_text: set[str] = set()
        self._text: list[tuple] = []
        self._numbers: list[tuple] = []
        self._keys: list[tuple] = []

    def usable(self) -> bool:
        """Whether the database has the schema version whose layout this writes."""
        try:
            from ase.db.core import check, convert_str_to_int_float_bool_or_str, now  # noqa: F401
        except ImportError:
            return False
        with self.db.managed_connection():
            version = getattr(self.db, "version", None)
        return version == KNOWN_SCHEMA_VERSION

    def _check(self, kv: dict) -> None:
        """ase.db's ``check``: its key part once per set of keys, its value part always."""
        from ase.db.core import check, convert_str_to_int_float_bool_or_str

        keys = tuple(kv)
        if keys not in self._checked_keys:
            check(kv)
            self._checked_keys.add(keys)
            return
        for key, value in kv.items():
            kind = type(value)
            if kind is float or kind is bool or kind is int:
                continue  # numbers.Real, without the ABC check
            if kind is str and value in self._checked_text:
                continue  # a text that passed below (a status, a method, settings)
            if not isinstance(value, (numbers.Real, str, np.bool_)):
                raise ValueError(f"Bad value for {key!r}: {value}")
            if isinstance(value, str):
                if not isinstance(convert_str_to_int_float_bool_or_str(value), str):
                    raise ValueError(f"Value {value} is put in as string but can be "
                                     "interpreted as a number or boolean")
                if len(self._checked_text) < _MAX_CHECKED_TEXT:
                    self._checked_text.add(value)

    def insert(self, con: sqlite3.Connection, kv: dict, data: dict) -> int:
        """Write one row (empty structure, ``kv``, ``data``; None for none, as ``db.write``
        takes them); returns its id."""
        kv = {} if kv is None else kv
        data = {} if data is None else data
        if self._template is None:
            from ase import Atoms

            row_id = self.db.write(Atoms(), key_value_pairs=kv, data=data)
            cursor = con.execute("SELECT * FROM systems WHERE id=?", (row_id,))
            names = [c[0] for c in cursor.description][1:]  # all but the id
            self._template = dict(zip(names, cursor.fetchone()[1:]))
            self._columns = names
            self._insert = (f"INSERT INTO systems ({', '.join(names)}) VALUES "
                            f"({', '.join('?' * len(names))})")
            self._checked_keys.add(tuple(kv))
            return int(row_id)
        from ase.db.core import now

        self._check(kv)
        kv = dict(kv)
        stamp = now()
        blob = _flat_data_bytes(data)
        values = dict(self._template, unique_id=uuid.uuid4().hex, ctime=stamp, mtime=stamp,
                      key_value_pairs=self.db.encode(kv),
                      data=self.db.encode(data, binary=True) if blob is None else blob)
        cursor = con.execute(self._insert, [values[name] for name in self._columns])
        row_id = int(cursor.lastrowid)  # type: ignore[arg-type]
        items = kv.items()
        # checked above: a value is a text or else a number or a boolean (stored as REAL)
        self._numbers += [(key, float(value), row_id) for key, value in items
                          if not isinstance(value, str)]
        self._text += [(key, value, row_id) for key, value in items if isinstance(value, str)]
        self._keys += [(key, row_id) for key in kv]
        return row_id

    def finish(self, con: sqlite3.Connection) -> None:
        """Insert the key tables' entries of the rows written since the last call."""
        con.executemany("INSERT INTO text_key_values VALUES (?, ?, ?)", self._text)
        con.executemany("INSERT INTO number_key_values VALUES (?, ?, ?)", self._numbers)
        con.executemany("INSERT INTO keys VALUES (?, ?)", self._keys)
        self._text, self._numbers, self._keys = [], [], []

    def discard(self) -> None:
        """Forget pending key-table entries (their transaction was rolled back)."""
        self._text, self._numbers, self._keys = [], [], []



def _flat_data_bytes(data: dict) -> bytes | None:
    """``ase.db.core.object_to_bytes(data)`` for a flat dict of numbers, texts and float64
    arrays (a screening row's data), the same bytes without its recursion; None for any
    other content (then ase.db's encoder runs)."""
    if not np.little_endian:
        return None
    parts = [b"12345678"]
    offset = 8
    encoded: dict = {}
    for key, value in data.items():
        kind = type(value)
        if type(key) is not str:
            return None
        if kind in _PLAIN:
            encoded[key] = value
        elif kind is np.ndarray and value.dtype == _FLOAT64:
            raw = value.tobytes()
            encoded[key] = {"__ndarray__": [value.shape, "float64", offset]}
            parts.append(raw)
            offset += len(raw)
        else:
            return None
    parts[0] = np.array(offset, np.int64).tobytes()
    parts.append(json.dumps(encoded, separators=(",", ":")).encode())
    return b"".join(parts)
