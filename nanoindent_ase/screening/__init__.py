"""Screen many crystals for the tangential-displacement (TD) effect, resumably, into ase.db.

``screen(items, settings=make_settings(bluntness_nm=..., depth_nm=...))`` (or the same
names as keywords: ``screen(items, bluntness_nm=..., depth_nm=...)``) computes for every
item the VRH ``E`` and ``nu``, the indentation and reduced moduli, ``P0`` and the load with
and without TD at the requested depths, the relative deviation of eq. 8, the modulus bias
of eqs. 11-12 and the same bias from the stiffness of the converged curves, validity
flags, the method and its error estimate, and writes one row per item into an ``ase.db``
SQLite database.

The package, one job per module:

* :mod:`.settings` -- the validated settings (checked before any work starts);
* :mod:`.inputs` -- items from names, tensors, structures, documents, files, ase.db rows,
  and their stable keys;
* :mod:`.compute` -- the numbers of one row (vectorised over items for the table path);
* :mod:`.store` -- the ase.db file with its uniqueness guard (no key written twice, also
  with two writers at once);
* :mod:`.runner` -- the run: chunks, worker processes or any executor, resume;
* :mod:`.pool` -- local worker processes that die with their parent;
* :mod:`.export` -- records, CSV, pandas.

Units: depth and bluntness in nm, load in mN, moduli in GPa, stiffness in mN/nm.
"""

from .compute import compute_one, compute_table_batch
from .export import iter_records, to_csv, to_dataframe
from .inputs import ScreenItem, item_key, iter_items, read_items, resolve_item
from .runner import ScreenSummary, WorkerDiedError, screen
from .settings import SCHEMA_VERSION, ScreenSettings, make_settings, resolve_settings
from .store import GUARD_TABLE, DatabaseLockedError, ScreenStore

__all__ = [
    "screen", "ScreenSummary", "ScreenSettings", "ScreenItem", "ScreenStore",
    "DatabaseLockedError", "WorkerDiedError", "iter_items", "read_items", "resolve_item",
    "make_settings", "resolve_settings", "item_key", "compute_one", "compute_table_batch",
    "iter_records", "to_dataframe", "to_csv", "SCHEMA_VERSION", "GUARD_TABLE",
]
