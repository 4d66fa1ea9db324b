"""Subcommands of the ``nanoindent`` CLI, one module each.

Each module defines ``register(subparsers)``, which adds one subcommand and sets
``func`` to a function of the parsed arguments. The modules are listed explicitly in
:data:`nanoindent_ase.cli.app.COMMANDS` (a new command goes there). Rules for a command
module:

- import only the standard library at module level; the API (numpy, scipy, ase,
  pymatgen, matplotlib) is imported inside ``func``, so ``nanoindent --help`` stays fast;
- convert number-like options with :mod:`nanoindent_ase.cli.options` and check output
  paths with :func:`nanoindent_ase.cli.output.check_output_path` before the work;
- print through :func:`nanoindent_ase.cli.output.emit`; raise ``ValueError``/``OSError``
  naming the value or path, and let the CLI's error boundary print it.
"""
