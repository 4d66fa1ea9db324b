"""The package version: the one source, read by pyproject.toml and ``nanoindent_ase``."""

__version__ = "0.2.0.dev0"
