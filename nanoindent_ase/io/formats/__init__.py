"""Built-in instrument formats, one module each; the registry tries them in this order.

To add a format without editing the package use
:func:`nanoindent_ase.io.register_reader`.
"""

from __future__ import annotations

from .fischerscope import read_fischerscope, sniff_fischerscope
from .hysitron import read_hld, sniff_hld
from .micromaterials import read_micromaterials, sniff_micromaterials
from .text import read_delimited, read_triboscan, sniff_text, sniff_triboscan
from .xls import read_xls, sniff_xls
from .xlsx import read_xlsx, sniff_xlsx

__all__ = ["BUILTIN_READERS"]

#: ``(name, sniff, read)`` of the built-in formats, most specific first.
BUILTIN_READERS = (
    ("micromaterials", sniff_micromaterials, read_micromaterials),
    ("xlsx", sniff_xlsx, read_xlsx),
    ("xls", sniff_xls, read_xls),
    ("hld", sniff_hld, read_hld),
    ("triboscan", sniff_triboscan, read_triboscan),
    ("fischerscope", sniff_fischerscope, read_fischerscope),
    ("text", sniff_text, read_delimited),
)
