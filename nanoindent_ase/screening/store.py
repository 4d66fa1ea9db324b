"""Screening results in an ase.db SQLite file, written so that no key is ever stored twice.

The rows are ordinary ase.db rows, read through ase.db's public API (``connect``,
``select``, ``count``, ``metadata``) and written inside its ``with db:`` transaction: rows
with atoms, and rows that overwrite a failed one, by ``db.write``; new rows without atoms
(most of a screen) by :class:`~.ase_rows.EmptyAtomsRows`, which inserts what ``db.write``
would in ase.db's own layout at a fraction of its per-row cost.

The uniqueness guard is a small table of our own in the same SQLite file::

    nanoindent_screen_keys(key TEXT PRIMARY KEY, row_id INTEGER NOT NULL, status TEXT NOT NULL)

mapping each ``screen_key`` to its row. Every write of up to :data:`WRITE_BATCH` rows is
one transaction that starts with ``BEGIN IMMEDIATE`` (so two writers, in two processes
or on two machines sharing the file, are serialised), looks its keys up in the guard
*inside* that transaction,
writes only keys that are new (or whose row failed, or every key when results are to be
replaced: upsert semantics, in place by row id), and records them in the guard before the
commit. Rows and guard entries are committed together or not at all, so a killed process
leaves neither half a transaction nor a row without its guard entry.

ase.db ignores tables it does not know, so the file stays a normal ase.db (``ase db
screen.db`` works). A database written before the guard existed gets its guard built from
its rows (through ``select``) on first use; so does a database whose rows were deleted
outside screening (the guard then lists more rows than the database holds).

Waiting for another writer is bounded by ``lock_timeout_s``; beyond it a
:class:`DatabaseLockedError` names the file.
"""

from __future__ import annotations

import sqlite3
import warnings
from contextlib import contextmanager
from pathlib import Path
from typing import Any, Iterable, Sequence

from ..validation import as_float
from .ase_rows import EmptyAtomsRows

__all__ = ["ScreenStore", "DatabaseLockedError", "GUARD_TABLE", "WRITE_BATCH"]

#: Name of the uniqueness-guard table in the database file.
GUARD_TABLE = "nanoindent_screen_keys"
_SCHEMA = (f"CREATE TABLE IF NOT EXISTS {GUARD_TABLE} (key TEXT PRIMARY KEY, "
           "row_id INTEGER NOT NULL, status TEXT NOT NULL)")
_UPSERT = (f"INSERT INTO {GUARD_TABLE} (key, row_id, status) VALUES (?, ?, ?) "
           "ON CONFLICT(key) DO UPDATE SET row_id = excluded.row_id, status = excluded.status")
_WRITE_PROBE = "nanoindent_write_probe"  # created and rolled back by ScreenStore.open
_MAX_VARIABLES = 500  # keys per IN (...) query, well below SQLite's variable limit
#: Rows per write transaction: about 0.1 s on a quiet core, so that a second writer's
#: wait for the lock stays far below the timeout even on a loaded machine.
WRITE_BATCH = 256


class DatabaseLockedError(OSError):
    """Another process held the database's write lock for longer than the timeout."""


def _is_lock_error(error: sqlite3.Error) -> bool:
    name = getattr(error, "sqlite_errorname", "")
    return name in ("SQLITE_BUSY", "SQLITE_LOCKED") or "locked" in str(error) or (
        "busy" in str(error))


class ScreenStore:
    """The screening database: an SQLite ase.db plus its uniqueness guard.

    Parameters
    ----------
    db : str, Path or ase.db SQLite database
        The file (created with its folder's existence checked) or an open
        ``ase.db.connect(...)`` object of the SQLite backend.
    lock_timeout_s : float
        How long a write waits for another writer's transaction before
        :class:`DatabaseLockedError`.
    """

    def __init__(self, db: Any = "screen.db", *, lock_timeout_s: float = 15.0):
        self.lock_timeout_s = as_float(lock_timeout_s, "lock_timeout_s")
        if self.lock_timeout_s < 0:
            raise ValueError(f"lock_timeout_s must be >= 0, got {lock_timeout_s!r}")
        self.path: Path
        if isinstance(db, ScreenStore):
            db = db.path
        if isinstance(db, (str, Path)):
            self.path = self._check_path(Path(db))
            self._db = None
        else:
            filename = getattr(db, "filename", None)
            if not (filename and hasattr(db, "managed_connection")
                    and getattr(db, "type", "db") == "db"):
                raise ValueError(f"db must be a path or an SQLite ase.db, got {db!r}")
            self.path = Path(filename)
            self._db = db
        self._reader: sqlite3.Connection | None = None
        self._opened = False
        self._guard_checked = False
        self._sql: EmptyAtomsRows | bool | None = None

    def __repr__(self) -> str:
        return f"ScreenStore({str(self.path)!r}, lock_timeout_s={self.lock_timeout_s:g})"

    @staticmethod
    def _check_path(path: Path) -> Path:
        if path.is_dir():
            raise ValueError(f"the database {path} is a folder; give a file such as "
                             f"{path / 'screen.db'}")
        if not path.parent.is_dir():
            raise FileNotFoundError(f"the folder of the database {path} does not exist")
        if path.is_file() and path.stat().st_size:
            with open(path, "rb") as handle:
                if not handle.read(16).startswith(b"SQLite format 3"):
                    raise ValueError(f"{path} is not an SQLite ase.db")
        return path

    # ------------------------------------------------------------------ opening
    @property
    def db(self):
        """The ase.db database object (opened on first use)."""
        if self._db is None:
            import ase.db

            # SQLite locks the file itself; the ase lock file would cost an open and a
            # remove per row.
            self._db = ase.db.connect(str(self.path), type="db", use_lock_file=False)
        return self._db

    def _locked(self) -> DatabaseLockedError:
        return DatabaseLockedError(
            f"the database {self.path} is locked: another process has been writing to it "
            f"for more than {self.lock_timeout_s:g} s; retry when it is done (a second "
            "screen on the same file waits its turn, chunk by chunk)")

    def _unwritable(self, error: sqlite3.Error) -> OSError:
        return OSError(f"cannot write the database {self.path}: {error} (a read-only file or "
                       "folder, or a full disk?); what was committed before stays")

    def open(self) -> "ScreenStore":
        """Check that the file can be written, create the ase.db tables and the guard.

        Fails within ``lock_timeout_s`` with :class:`DatabaseLockedError` if another
        process holds the write lock.
        """
        if self._opened:
            return self
        try:
            probe = sqlite3.connect(str(self.path), timeout=self.lock_timeout_s)
            try:
                probe.execute("BEGIN IMMEDIATE")
                # A write, rolled back: SQLite opens a file it may not write (read-only file,
                # folder without room for the journal) read-only without a word, and BEGIN
                # IMMEDIATE alone passes there.
                probe.execute(f"CREATE TABLE IF NOT EXISTS {_WRITE_PROBE} (x)")
                probe.rollback()
            finally:
                probe.close()
            for attempt in range(5):
                try:
                    self.db.count()  # creates ase.db's tables in a new file
                    break
                except sqlite3.OperationalError as error:
                    # Two processes creating one new file: the second finds the tables.
                    if "already exists" not in str(error) or attempt == 4:
                        raise
        except sqlite3.OperationalError as error:
            if _is_lock_error(error):
                raise self._locked() from None
            raise self._unwritable(error) from None
        except sqlite3.DatabaseError as error:
            raise ValueError(f"{self.path} is not an SQLite ase.db ({error})") from None
        with self.transaction():
            pass  # builds the guard where it is missing or stale
        self._opened = True
        return self

    def close(self) -> None:
        """Close the read connection (the ase.db object opens its own per use)."""
        if self._reader is not None:
            self._reader.close()
            self._reader = None

    def __enter__(self) -> "ScreenStore":
        return self.open()

    def __exit__(self, *exc) -> None:
        self.close()

    # ------------------------------------------------------------------ transactions
    @contextmanager
    def transaction(self):
        """One write transaction holding the database's write lock; yields the sqlite3
        connection that ase.db's ``write`` uses inside it. Commits on success."""
        db = self.db
        checking = not self._guard_checked
        try:
            with db:
                with db.managed_connection() as con:
                    con.execute(f"PRAGMA busy_timeout = {int(1000 * self.lock_timeout_s)}")
                    con.execute("BEGIN IMMEDIATE")
                    if checking:
                        self._build_guard(con)
                yield con
        except sqlite3.OperationalError as error:
            if _is_lock_error(error):
                raise self._locked() from None
            raise self._unwritable(error) from None
        if checking:
            self._guard_checked = True  # committed

    def _build_guard(self, con: sqlite3.Connection) -> None:
        exists = con.execute("SELECT COUNT(*) FROM sqlite_master WHERE type='table' AND "
                             "name=?", (GUARD_TABLE,)).fetchone()[0]
        if exists:
            n_guard = con.execute(f"SELECT COUNT(*) FROM {GUARD_TABLE}").fetchone()[0]
            if n_guard <= self.db.count():
                return
            con.execute(f"DELETE FROM {GUARD_TABLE}")  # rows were deleted: rebuild
        con.execute(_SCHEMA)
        entries: dict[str, tuple[int, str]] = {}
        duplicates = 0
        for row in self.db.select("screen_key", include_data=False,
                                  columns=["id", "key_value_pairs"]):
            key, status = row.get("screen_key"), str(row.get("status", "failed"))
            if key in entries:
                duplicates += 1
                if entries[key][1] == "ok":
                    continue
            entries[str(key)] = (row.id, status)
        con.executemany(_UPSERT, [(k, rid, st) for k, (rid, st) in entries.items()])
        if duplicates:
            warnings.warn(f"{self.path}: {duplicates} rows repeat a screen_key (written by an "
                          "older version without the uniqueness guard); the guard keeps one "
                          "row per key, the others stay in the file", RuntimeWarning,
                          stacklevel=4)

    # ------------------------------------------------------------------ reads
    def lookup(self, keys: Iterable[str]) -> dict[str, tuple[int, str]]:
        """``{key: (row id, status)}`` of the keys that have a row (a snapshot: a write
        re-checks inside its transaction)."""
        if self._reader is None:
            uri = self.path.resolve().as_uri() + "?mode=ro"
            self._reader = sqlite3.connect(uri, uri=True, timeout=self.lock_timeout_s)
        try:
            return _select(self._reader, list(keys))
        except sqlite3.OperationalError as error:
            if _is_lock_error(error):
                raise self._locked() from None
            raise

    # ------------------------------------------------------------------ writes
    def write(self, rows: Sequence[tuple], *, replace_ok: bool = False) -> list[bool]:
        """Write ``(key, atoms, kv, data, status)`` rows, :data:`WRITE_BATCH` a transaction.

        A key that has an ``ok`` row is left alone (unless ``replace_ok``); a key with a
        ``failed`` row is overwritten in place; a new key gets a new row. Returns, per
        row, whether it was written. Short transactions keep another writer's wait for
        the lock short (well inside ``lock_timeout_s``).
        """
        written: list[bool] = []
        for start in range(0, len(rows), WRITE_BATCH):
            written += self._write(rows[start:start + WRITE_BATCH], replace_ok)
        return written

    def _write(self, rows: Sequence[tuple], replace_ok: bool) -> list[bool]:
        from ase import Atoms

        empty = Atoms()
        written = []
        sql = self._sql_rows()
        try:
            with self.transaction() as con:
                current = _select(con, [row[0] for row in rows])
                guard = []
                for key, atoms, kv, data, status in rows:
                    row_id, old = current.get(key, (None, None))
                    if old == "ok" and not replace_ok:
                        written.append(False)
                        continue
                    try:
                        if sql is not None and atoms is None and row_id is None:
                            row_id = sql.insert(con, kv, data)
                        else:
                            if sql is not None:
                                # The key tables of the rows inserted so far first: db.write
                                # of an id inserted in this batch deletes that row's entries.
                                sql.finish(con)
                            row_id = self.db.write(atoms if atoms is not None else empty,
                                                   key_value_pairs=kv, data=data, id=row_id)
                    except (ValueError, TypeError, AttributeError) as error:
                        # ase.db's key/value check, or its encoder meeting an object it
                        # cannot store (AttributeError 'ase_objtype'): name the row.
                        raise ValueError(f"{self.path}: the row of {key!r} cannot be stored "
                                         f"in an ase.db ({error}); none of its batch of "
                                         f"{len(rows)} rows was written") from None
                    current[key] = (row_id, status)
                    guard.append((key, row_id, status))
                    written.append(True)
                if sql is not None:
                    sql.finish(con)
                con.executemany(_UPSERT, guard)
        except BaseException:
            if sql is not None:
                sql.discard()
            raise
        return written

    def _sql_rows(self) -> EmptyAtomsRows | None:
        """The SQL writer of rows without atoms when ase.db's schema is the known one
        (:mod:`.ase_rows`), else None (every row through ``db.write``)."""
        if self._sql is None:
            writer = EmptyAtomsRows(self.db)
            self._sql = writer if writer.usable() else False
        return self._sql if isinstance(self._sql, EmptyAtomsRows) else None

    def record_settings(self, identifier: str, settings: dict) -> None:
        """Add ``settings`` (a plain dict, ``ScreenSettings.to_dict()``) under
        ``identifier`` to the metadata entry ``screen_settings`` (read fresh inside the
        transaction, so that two writers do not drop each other's entries); an identifier
        already there keeps its entry."""
        import ase.db

        with self.transaction():
            current = ase.db.connect(str(self.path), type="db", use_lock_file=False).metadata
            known = dict(current.get("screen_settings", {}))
            if identifier in known:
                return
            known[identifier] = settings
            current["screen_settings"] = known
            self.db.metadata = current


def _select(con: sqlite3.Connection, keys: list) -> dict[str, tuple[int, str]]:
    found: dict[str, tuple[int, str]] = {}
    for start in range(0, len(keys), _MAX_VARIABLES):
        part = keys[start:start + _MAX_VARIABLES]
        marks = ", ".join("?" * len(part))
        try:
            cursor = con.execute(f"SELECT key, row_id, status FROM {GUARD_TABLE} "
                                 f"WHERE key IN ({marks})", part)
        except sqlite3.OperationalError as error:
            if "no such table" in str(error):
                return found
            raise
        found.update((key, (rid, status)) for key, rid, status in cursor.fetchall())
    return found
