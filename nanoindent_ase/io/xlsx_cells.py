"""Cell references and string items of spreadsheet XML (shared by the xlsx readers)."""

from __future__ import annotations

import re
import xml.etree.ElementTree as ElementTree

__all__ = [
    "cell_reference_to_indices",
    "column_index_to_letters",
    "column_letters_to_index",
    "local_name",
    "string_item_text",
]

_CELL_REFERENCE = re.compile(r"^([A-Za-z]{1,3})([0-9]+)$")


def column_letters_to_index(letters: str) -> int:
    """Zero-based column index of spreadsheet column letters (``"A"`` -> 0, ``"AB"`` -> 27)."""
    if not letters or not letters.isalpha():
        raise ValueError(f"not a column name: {letters!r}")
    index = 0
    for letter in letters.upper():
        index = index * 26 + (ord(letter) - ord("A") + 1)
    return index - 1


def column_index_to_letters(index: int) -> str:
    """Inverse of :func:`column_letters_to_index` (0 -> ``"A"``, 27 -> ``"AB"``)."""
    if index < 0:
        raise ValueError(f"column index must be >= 0, got {index}")
    letters = ""
    index += 1
    while index:
        index, remainder = divmod(index - 1, 26)
        letters = chr(ord("A") + remainder) + letters
    return letters


def cell_reference_to_indices(reference: str) -> tuple[int, int]:
    """``"AB12"`` -> ``(11, 27)``: zero-based (row, column)."""
    match = _CELL_REFERENCE.match(reference.strip())
    if match is None:
        raise ValueError(f"not a cell reference: {reference!r}")
    return int(match.group(2)) - 1, column_letters_to_index(match.group(1))


def local_name(tag: str) -> str:
    """Tag name without its ``{namespace}``; exports differ in namespace prefixes."""
    return tag.rsplit("}", 1)[-1]


def string_item_text(element: ElementTree.Element) -> str:
    """Concatenated ``<t>`` texts of a string item, skipping phonetic runs (``rPh``)."""
    parts: list[str] = []

    def visit(node: ElementTree.Element) -> None:
        for child in node:
            name = local_name(child.tag)
            if name == "rPh":
                continue
            if name == "t":
                parts.append(child.text or "")
            else:
                visit(child)

    visit(element)
    return "".join(parts)
