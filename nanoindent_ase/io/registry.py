"""The reader registry: which function reads which file format.

A reader is a name, a ``sniff(path, head) -> bool`` that recognises the format from
the file's first bytes (and may open the file, e.g. to list a zip archive), and a
``read(path, options) -> list of MeasuredCurve`` (or a :class:`ReadResult` when some
tests of a multi-test file were skipped). Readers registered by the user are tried
before the built-in ones, so a user can also take over a built-in format.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

from .curves import CurveReadError, MeasuredCurve

__all__ = [
    "ReadFailure",
    "ReadResult",
    "Reader",
    "ReaderOptions",
    "register_reader",
    "registered_readers",
    "sniff_format",
    "unregister_reader",
]

#: How many leading bytes a sniffer gets.
HEAD_BYTES = 65536


@dataclass(frozen=True)
class ReadFailure:
    """One test that could not be read from a multi-test file.

    Attributes
    ----------
    source : str
        ``"file#sheet"`` of the skipped test.
    message : str
        What was wrong, including the place in the file.
    """

    source: str
    message: str

    def to_dict(self) -> dict[str, str]:
        """Plain-type dictionary."""
        return {"source": self.source, "message": self.message}

    @classmethod
    def from_dict(cls, data: Mapping[str, str]) -> ReadFailure:
        """Inverse of :meth:`to_dict`."""
        return cls(source=str(data["source"]), message=str(data["message"]))


@dataclass(frozen=True)
class ReadResult:
    """Curves read from one file, the tests that were skipped, and the names of all its tests.

    ``offered`` lists every test the file holds, also those a ``tests=`` selection left
    unread (empty: the names of ``curves`` are all there is).
    """

    curves: tuple[MeasuredCurve, ...]
    failures: tuple[ReadFailure, ...] = ()
    offered: tuple[str, ...] = ()


@dataclass(frozen=True)
class ReaderOptions:
    """Options every reader receives (readers ignore what does not apply to them).

    Attributes
    ----------
    units : dict, optional
        Units for columns whose header has none, e.g. ``{"depth": "nm"}``.
    errors : {"warn", "raise", "collect"}
        What to do with a bad test inside a multi-test file.
    add_preload : bool
        Add a TriboScan preload back onto the load.
    tests : frozenset of str, optional
        Lower-case names of the tests to read (None: all). A multi-test reader skips the
        others before parsing them; :func:`read_curves` filters what any reader returns.
    """

    units: Mapping[str, str] | None = None
    errors: str = "warn"
    add_preload: bool = True
    tests: frozenset[str] | None = None

    def wants(self, name: str) -> bool:
        """Whether the test called ``name`` is to be read."""
        return self.tests is None or name.strip().lower() in self.tests


Sniffer = Callable[[Path, bytes], bool]
ReadFunction = Callable[[Path, ReaderOptions], "Sequence[MeasuredCurve] | ReadResult"]


@dataclass(frozen=True)
class Reader:
    """A registered format: its name, its sniffer and its read function."""

    name: str
    sniff: Sniffer
    read: ReadFunction
    builtin: bool = field(default=False, compare=False)


class _Registry:
    """Ordered readers: user-registered first (newest first), then the built-in ones."""

    def __init__(self) -> None:
        self._user: list[Reader] = []
        self._builtin: list[Reader] | None = None

    def builtin(self) -> list[Reader]:
        if self._builtin is None:
            from .formats import BUILTIN_READERS

            self._builtin = [
                Reader(name, sniff, read, builtin=True) for name, sniff, read in BUILTIN_READERS
            ]
        return self._builtin

    def all(self) -> list[Reader]:
        user_names = {reader.name for reader in self._user}
        return [*self._user, *(r for r in self.builtin() if r.name not in user_names)]

    def add(self, reader: Reader) -> None:
        self._user = [r for r in self._user if r.name != reader.name]
        self._user.insert(0, reader)

    def remove(self, name: str) -> None:
        before = len(self._user)
        self._user = [r for r in self._user if r.name != name]
        if len(self._user) == before:
            raise KeyError(f"no user-registered reader {name!r}; registered: "
                           f"{[r.name for r in self._user]}")


_REGISTRY = _Registry()


def register_reader(name: str, sniff: Sniffer, read: ReadFunction) -> None:
    """Add a file format to :func:`~nanoindent_ase.io.read_curves`.

    Parameters
    ----------
    name : str
        Format name, also accepted as ``read_curves(path, format=name)``. A name that is
        already registered (also a built-in one) is replaced.
    sniff : callable
        ``sniff(path: Path, head: bytes) -> bool``: whether `path` (of which `head`
        holds the first 64 KiB) is in this format. It must not raise for other files.
    read : callable
        ``read(path: Path, options: ReaderOptions)`` returning the curves (a list of
        :class:`MeasuredCurve`) or a :class:`ReadResult`. Raise
        :class:`CurveReadError` naming the path for a bad file.

    Examples
    --------
    >>> def sniff(path, head):
    ...     return head.startswith(b"MYFORMAT")
    >>> def read(path, options):
    ...     ...  # build MeasuredCurve objects
    >>> register_reader("myformat", sniff, read)  # doctest: +SKIP
    """
    if not isinstance(name, str) or not name.strip() or name == "auto":
        raise ValueError(f"reader name must be a non-empty string other than 'auto', got {name!r}")
    if not callable(sniff) or not callable(read):
        raise ValueError(f"sniff and read of reader {name!r} must be callables")
    _REGISTRY.add(Reader(name.strip(), sniff, read))


def unregister_reader(name: str) -> None:
    """Remove a user-registered reader (built-in ones it replaced come back)."""
    _REGISTRY.remove(name)


def registered_readers() -> tuple[str, ...]:
    """Format names in the order they are tried."""
    return tuple(reader.name for reader in _REGISTRY.all())


def reader_for(name: str) -> Reader:
    """The reader registered as `name`."""
    for reader in _REGISTRY.all():
        if reader.name == name:
            return reader
    raise ValueError(f"format must be 'auto' or one of {registered_readers()}, got {name!r}")


def sniff_format(path: Path, head: bytes) -> str | None:
    """Name of the first reader whose sniffer accepts `path`, or None."""
    for reader in _REGISTRY.all():
        try:
            accepted = reader.sniff(path, head)
        except CurveReadError:
            raise
        except Exception:  # a user's sniffer failing on a foreign file means "not mine"
            accepted = False
        if accepted:
            return reader.name
    return None
