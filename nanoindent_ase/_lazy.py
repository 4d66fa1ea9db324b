"""Lazy public names of a package (PEP 562), so importing it loads only what is used."""

from __future__ import annotations

import importlib
from collections.abc import Callable, Mapping
from typing import Any


def lazy_attributes(package: str, lazy: Mapping[str, str],
                    namespace: dict[str, Any]) -> tuple[Callable[[str], Any],
                                                        Callable[[], list[str]]]:
    """``(__getattr__, __dir__)`` for ``package`` whose names ``lazy`` maps to the modules
    (relative to ``package``) that define them; a name is imported on first use and then
    kept in the package's ``namespace`` so later look-ups skip ``__getattr__``."""

    def __getattr__(name: str) -> Any:
        module_name = lazy.get(name)
        if module_name is None:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        value = getattr(importlib.import_module(module_name, package), name)
        namespace[name] = value
        return value

    def __dir__() -> list[str]:
        return sorted({*namespace, *lazy})

    return __getattr__, __dir__
