"""Screening inputs: from names, tensors, structures, documents, files and ase.db rows to
:class:`ScreenItem` objects with a stable key.

Resolving never raises for bad data: an item that cannot be read becomes a ScreenItem
with its ``error``, recorded as a failed row. The constants come from the one resolver,
:func:`nanoindent_ase.materials.resolve_material`, whose units guard refuses a tensor in
Pa ("looks like Pa"), so no such item reaches the computation.
"""

from __future__ import annotations

import hashlib
import json
import os
import reprlib
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterable, Iterator

import numpy as np

from ..materials import LOOKUP_NOTE, ElasticConstants, list_materials, resolve_material

__all__ = ["ScreenItem", "item_key", "read_items", "iter_items", "resolve_item"]

_JSON_SUFFIXES = (".json", ".jsonl", ".ndjson")
_REPR = reprlib.Repr()
_REPR.maxstring = 60
_REPR.maxother = 60


@dataclass(frozen=True)
class ScreenItem:
    """One resolved input.

    Attributes
    ----------
    label : str
        Name of the item (the ``name`` of its row).
    kind : str
        What it was given as: ``name``, ``elastic_constants``, ``elastic_tensor``,
        ``structure``, ``atoms``, ``mp_doc``, ``ase_db_row``, or a type name.
    constants : ElasticConstants or None
        None when the item could not be resolved; then ``error`` says why.
    error : str or None
    atoms : ase.Atoms or None
        Stored with the row where the input has a structure.
    source : str or None
        Where it came from (MP id, ``path#row``), stored as ``source``.
    content : str
        For a bad item, a digest of what was given, so that two different bad items of
        one type and label (``3.14`` and ``nan``) get different keys.
    """

    label: str
    kind: str
    constants: ElasticConstants | None = None
    error: str | None = None
    atoms: Any = None
    source: str | None = None
    content: str = ""

    def describe(self) -> str:
        """``label (kind, source)``: how merges and failures name the item."""
        where = f", {self.source}" if self.source else ""
        return f"{self.label} ({self.kind}{where})"


def _voigt_bytes(voigt) -> bytes:
    # Rounded to 1e-9 GPa (and -0.0 made 0.0): stable across JSON round trips and float
    # noise; hashing the bytes is ~30x faster than formatting 36 numbers.
    return (np.round(np.asarray(voigt, dtype=float), 9) + 0.0).tobytes()


def item_key(item: ScreenItem, settings_text: str) -> str:
    """Stable key of an item under some settings (the ``screen_key`` of its row).

    A hash of the label and the Voigt matrix (or, for a bad item, of its kind, label and
    content) and the settings: the same crystal under the same name is one row, a renamed
    copy of its tensor is another.
    """
    if item.constants is not None:
        what = b"C:" + item.label.encode() + b"\0" + _voigt_bytes(item.constants.voigt_GPa)
    else:
        what = f"bad:{item.kind}:{item.label}:{item.content}".encode()
    # The "k" prefix keeps ase.db from reading an all-digit hash as a number.
    return "k" + hashlib.sha1(what + b"#" + settings_text.encode()).hexdigest()[:20]


def _digest(value: Any) -> str:
    if isinstance(value, np.ndarray):
        data = f"{value.dtype}{value.shape}".encode() + np.ascontiguousarray(value).tobytes()
    elif isinstance(value, (dict, list)):
        data = json.dumps(value, sort_keys=True, default=repr).encode()
    else:
        data = repr(value).encode()
    return hashlib.sha1(data).hexdigest()[:16]


def _message(error: BaseException) -> str:
    if isinstance(error, KeyError) and error.args:
        return str(error.args[0])
    return str(error) or type(error).__name__


# ---------------------------------------------------------------------- files
def _read_json_docs(path: Path):
    """MP documents of a JSON file (one doc, a list, or an API ``{"data": [...]}``) or a
    JSON-lines file; yields (label, doc-or-error)."""
    try:
        text = path.read_text()
    except UnicodeDecodeError as error:  # one failed item, not the whole screen
        yield path.name, ValueError(f"{path} is not a text JSON file ({error.reason} at "
                                    f"byte {error.start})")
        return
    if path.suffix.lower() in (".jsonl", ".ndjson"):
        for number, line in enumerate(text.splitlines(), 1):
            if not line.strip():
                continue
            try:
                yield f"{path.name}:{number}", json.loads(line)
            except json.JSONDecodeError as error:
                yield f"{path.name}:{number}", ValueError(
                    f"{path}: line {number} is not JSON: {error}")
        return
    try:
        doc = json.loads(text)
    except json.JSONDecodeError as error:
        yield path.name, ValueError(f"{path} is not valid JSON: {error}")
        return
    if isinstance(doc, dict) and isinstance(doc.get("data"), list):
        doc = doc["data"]
    if isinstance(doc, list):
        for number, entry in enumerate(doc):
            yield f"{path.name}[{number}]", entry
    else:
        yield path.name, doc


def _mp_item(label: str, doc) -> ScreenItem:
    if isinstance(doc, Exception):
        return ScreenItem(label, "mp_doc", error=str(doc), content=label)
    if not isinstance(doc, dict):
        return ScreenItem(label, "mp_doc", error=f"not a JSON object: {type(doc).__name__}",
                          content=_digest(doc))
    name = str(doc.get("material_id") or label)
    if doc.get("formula_pretty"):
        name = f"{doc['formula_pretty']} ({name})"
    source = doc.get("material_id")
    try:
        constants = resolve_material(doc)
    except (ValueError, KeyError, TypeError, ArithmeticError) as error:
        message = _message(error)
        state = doc.get("state")
        if state not in (None, "successful"):
            message += f" (document state {state!r})"
        return ScreenItem(name, "mp_doc", error=message, source=source, content=_digest(doc))
    return ScreenItem(name, "mp_doc", constants, source=source)


def _row_item(row, where: str | None = None) -> ScreenItem:
    """An ase.db row, resolved like any other item (``data['voigt_GPa']``, ...)."""
    label = str(row.get("name") or row.formula or f"row {row.id}")
    source = f"{where}#{row.id}" if where else None
    atoms = row.toatoms() if row.natoms else None
    try:
        constants = resolve_material(row)
    except (ValueError, KeyError, TypeError, ArithmeticError) as error:
        return ScreenItem(label, "ase_db_row", error=_message(error), atoms=atoms,
                          source=source, content=str(row.get("unique_id") or row.id))
    if source and (constants.source or "").startswith(LOOKUP_NOTE):
        source = f"{source}: {constants.source}"  # the look-up says so
    constants = ElasticConstants(constants.voigt_GPa, name=label,
                                 source=source or constants.source)
    return ScreenItem(label, "ase_db_row", constants, atoms=atoms, source=constants.source)


def _db_items(path: Path) -> Iterator[ScreenItem]:
    import ase.db

    db = ase.db.connect(str(path))
    for row in db.select():
        yield _row_item(row, str(path))


def _is_ase_db(path: Path) -> bool:
    if path.suffix.lower() != ".db" or not path.is_file():
        return False
    with open(path, "rb") as handle:
        return handle.read(16).startswith(b"SQLite format 3")


def read_items(source) -> Iterator[Any]:
    """Items from a path: an ase.db, an MP JSON/JSONL file, a folder of them, or a text file
    of material names (one a line, ``#`` comments); ``"all"`` is every shipped material.

    Yields material names (str) or :class:`ScreenItem` objects.
    """
    if isinstance(source, str) and source.strip().lower() == "all":
        yield from list_materials()
        return
    path = Path(source)
    if not path.exists():
        raise FileNotFoundError(f"no such input: {path}")
    if path.is_dir():
        files = sorted(p for p in path.iterdir() if p.suffix.lower() in _JSON_SUFFIXES)
        if not files:
            raise ValueError(f"folder {path} holds no .json or .jsonl files")
        for file in files:
            for label, doc in _read_json_docs(file):
                yield _mp_item(label, doc)
    elif _is_ase_db(path):
        yield from _db_items(path)
    elif path.suffix.lower() in _JSON_SUFFIXES:
        for label, doc in _read_json_docs(path):
            yield _mp_item(label, doc)
    else:
        try:
            text = path.read_text()
        except UnicodeDecodeError:
            raise ValueError(f"{path} is not a text file of material names (one a line); "
                             f"give such a file, an MP JSON/JSONL file, a folder of them or an "
                             f"ase.db") from None
        names = [line.split("#", 1)[0].strip() for line in text.splitlines()]
        if not any(names):
            # An empty list is a mistake (a wrong file), not a screen of nothing.
            raise ValueError(f"{path} holds no material names (one a line; '#' starts a "
                             f"comment)")
        yield from (name for name in names if name)


# ---------------------------------------------------------------------- objects
def _kind(item: Any) -> str:
    cls = type(item).__name__
    return {"str": "name", "ElasticConstants": "elastic_constants", "dict": "mp_doc",
            "ElasticTensor": "elastic_tensor", "Structure": "structure", "Atoms": "atoms",
            "AtomsRow": "ase_db_row"}.get(cls, cls)


def _label(item: Any) -> str:
    cls = type(item).__name__
    if isinstance(item, str):
        return item
    if isinstance(item, ElasticConstants):
        return item.name or "unnamed"
    if cls == "Atoms":
        return item.get_chemical_formula()
    if cls == "Structure":
        return item.composition.reduced_formula
    if cls == "ElasticTensor":
        return "C11={:.4g},C12={:.4g},C44={:.4g}".format(
            item.voigt[0, 0], item.voigt[0, 1], item.voigt[3, 3])
    return f"{cls} {_REPR.repr(item)}"


def resolve_item(item: Any) -> ScreenItem:
    """Any accepted input to a :class:`ScreenItem` (never raises for bad data).

    The elastic constants come from :func:`nanoindent_ase.materials.resolve_material`
    (the one resolver: a formula look-up is recorded in ``source``; moduli that look like
    Pa are refused there).
    """
    if isinstance(item, ScreenItem):
        return item
    if type(item).__name__ == "AtomsRow":
        return _row_item(item)
    if isinstance(item, dict):
        return _mp_item(str(item.get("material_id", "document")), item)
    kind, label, atoms = _kind(item), _label(item), None
    try:
        if kind == "structure":
            from pymatgen.io.ase import AseAtomsAdaptor

            atoms = AseAtomsAdaptor.get_atoms(item)
        elif kind == "atoms":
            atoms = item
        constants = resolve_material(item)
    except (ValueError, KeyError, FileNotFoundError, TypeError, ArithmeticError) as error:
        return ScreenItem(label, kind, error=_message(error), atoms=atoms,
                          content=_digest(item))
    if kind == "elastic_tensor" or not constants.name:
        constants = ElasticConstants(constants.voigt_GPa, name=label, source=constants.source)
    return ScreenItem(constants.name or label, kind, constants, atoms=atoms,
                      source=constants.source)


def _is_source(entry: Any) -> bool:
    if isinstance(entry, Path):
        return True
    return isinstance(entry, str) and (
        entry.strip().lower() == "all" or entry.lower().endswith((*_JSON_SUFFIXES, ".db"))
        or os.path.isdir(entry))


def iter_items(items: Any) -> Iterable[ScreenItem]:
    """Flatten the ``items`` argument of ``screen`` into ScreenItems (lazily)."""
    if isinstance(items, (str, Path)) and (
            Path(items).exists() or str(items).strip().lower() == "all"):
        for entry in read_items(items):
            yield resolve_item(entry)
        return
    if isinstance(items, (str, dict)) or not hasattr(items, "__iter__"):
        items = [items]
    elif isinstance(items, np.ndarray) and items.ndim <= 2:
        items = [items]  # one matrix, not its rows
    for entry in items:
        if _is_source(entry):
            for inner in read_items(entry):
                yield resolve_item(inner)
        else:
            yield resolve_item(entry)
