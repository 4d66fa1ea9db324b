"""Start-up cost of ``import nanoindent_ase`` and ``nanoindent --help``, and what they load.

    python -m benchmarks.cli_startup [--repeats 7]

Each variant runs in a fresh interpreter (``python -c ...``), interleaved with the
others, best of ``--repeats``. Times are the child's CPU time (user + system, from
``resource.getrusage``), since the machine is shared; wall time is printed beside it.
The baseline is a bare ``python -c pass`` measured in the same run: the ratios say how
much the package adds to the interpreter's own start-up. Targets (issue 14):
``import nanoindent_ase`` <= 0.5 s, ``nanoindent --help`` <= 0.7 s, neither loading ase,
pymatgen nor matplotlib.

It then lists the heavy third-party packages each variant imports, and the chain of
package modules through which each one is first imported.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import time

HEAVY = ("numpy", "scipy", "ase", "pymatgen", "matplotlib", "pandas", "tqdm", "openpyxl",
         "dask", "sqlite3")

VARIANTS = {
    "python -c pass (baseline)": "pass",
    "import nanoindent_ase": "import nanoindent_ase",
    "nanoindent --help": (
        "import sys\n"
        "from nanoindent_ase.cli import main\n"
        "sys.argv = ['nanoindent', '--help']\n"
        "try:\n    main()\nexcept SystemExit:\n    pass\n"),
}

_REPORT = ("\nimport sys, json\n"
           "print('@@' + json.dumps(sorted({m.split('.')[0] for m in sys.modules})))")


def _run(code: str) -> tuple[float, float, list[str]]:
    """CPU seconds, wall seconds and the top-level modules loaded by ``code``."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    done = subprocess.run([sys.executable, "-c", code + _REPORT], capture_output=True,
                          text=True, check=True, env={**os.environ, "PYTHONWARNINGS": "ignore"})
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    line = next(x for x in done.stdout.splitlines() if x.startswith("@@"))
    return cpu, wall, json.loads(line[2:])


_TRACER = """
import sys
HEAVY = {heavy!r}
chains = {{}}

class Tracer:
    def find_spec(self, name, path=None, target=None):
        top = name.split(".")[0]
        if top in HEAVY and top not in chains and top not in sys.modules:
            frame, chain = sys._getframe(1), []
            while frame is not None:
                module = frame.f_globals.get("__name__", "")
                if frame.f_code.co_name == "<module>" and module.startswith("nanoindent_ase"):
                    chain.append(module)
                frame = frame.f_back
            chains[top] = list(reversed(chain))
        return None

sys.meta_path.insert(0, Tracer())
"""


def _import_chains(code: str) -> dict[str, list[str]]:
    """For each heavy package, the chain of nanoindent_ase modules importing it first."""
    tracer = _TRACER.format(heavy=HEAVY)
    report = "\nimport json\nprint('@@' + json.dumps(chains))"
    done = subprocess.run([sys.executable, "-c", tracer + code + report], capture_output=True,
                          text=True, check=True)
    line = next(x for x in done.stdout.splitlines() if x.startswith("@@"))
    return json.loads(line[2:])


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=7)
    args = parser.parse_args(argv)
    best = {name: (float("inf"), float("inf"), []) for name in VARIANTS}
    for _ in range(args.repeats):
        for name, code in VARIANTS.items():  # interleaved
            cpu, wall, modules = _run(code)
            if cpu < best[name][0]:
                best[name] = (cpu, min(wall, best[name][1]), modules)
            else:
                best[name] = (best[name][0], min(wall, best[name][1]), best[name][2])
    base = best["python -c pass (baseline)"][0]
    print(f"{'variant':32s} {'CPU s':>7s} {'wall s':>7s} {'x baseline':>10s}  heavy modules")
    for name, (cpu, wall, modules) in best.items():
        heavy = [m for m in HEAVY if m in modules]
        print(f"{name:32s} {cpu:7.3f} {wall:7.3f} {cpu / base:10.1f}  {', '.join(heavy) or '-'}")
    print("\nwho pulls in the heavy packages (the chain of package modules importing each):")
    for name in ("import nanoindent_ase", "nanoindent --help"):
        chains = _import_chains(VARIANTS[name])
        print(f"  {name}:" + ("" if chains else " -"))
        for package, chain in sorted(chains.items()):
            print(f"    {package:10s} <- {' <- '.join(reversed(chain)) or '(the script)'}")


if __name__ == "__main__":
    main()
