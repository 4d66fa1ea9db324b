"""CPU time of ``nanoindent reproduce`` (full and ``--quick``), with and without figures.

``--quick`` draws no figures unless ``--figures`` is given; a full run draws all five.

    python -m benchmarks.reproduce_speed [--repeats 3] [--variants full,quick] [--no-bytecode]

Each variant runs the console command in a fresh interpreter (what a user waits for:
start-up, imports, the steps, the figures and the report), interleaved with the others,
best of ``--repeats``; its time is the child's CPU time (user + system, from
``resource.getrusage``), since the machine is shared. Beside it the run's own CPU time
(``cpu_seconds`` of the report, from the first step to ``report.md``) and the steps'
times of the best run. Targets (issue 15 item 5): full <= 5 s, ``--quick`` <= 2 s.

The children run as an installed package does: with the package's compiled bytecode
(``pip install`` writes the ``.pyc`` files; numpy, scipy and matplotlib have theirs in
site-packages). An editable checkout run with ``PYTHONDONTWRITEBYTECODE=1`` (as in this
machine's environment) would instead compile every module of ``nanoindent_ase`` on every
run, about 0.1-0.2 s CPU; so the children get a private ``PYTHONPYCACHEPREFIX`` in the
run's temporary folder, warmed by one untimed run of each variant. ``--no-bytecode``
measures without it (every module compiled from source, as before).

Two baselines are measured in the same run, interleaved with the variants, and every
time is also printed as a ratio to them:

- one 128 x 128 TD operator application, timed in this process (the unit of the BEM
  benchmarks, ``benchmarks/core_speed.py``);
- the import floor: a fresh interpreter importing numpy, scipy.optimize and
  matplotlib.figure, the third-party code any run with figures loads before it starts.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
import warnings

import numpy as np

VARIANTS = {
    "full": (),
    "quick": ("--quick",),  # draws no figures (the report lists them)
    "full --no-figures": ("--no-figures",),
    "quick --figures": ("--quick", "--figures"),
}
TARGETS = {"full": 5.0, "quick": 2.0}
IMPORT_FLOOR = "import numpy, scipy.optimize, matplotlib.figure"


def child_environment(pycache: str | None) -> dict[str, str]:
    """The children's environment: warnings off; bytecode cached in ``pycache`` if given."""
    env = {**os.environ, "PYTHONWARNINGS": "ignore"}
    if pycache is not None:
        env.pop("PYTHONDONTWRITEBYTECODE", None)
        env["PYTHONPYCACHEPREFIX"] = pycache
    return env


def _child_cpu(argv: list[str], env: dict[str, str]) -> tuple[float, float, str]:
    """CPU seconds (user + system) and wall seconds of a child process, and its stdout."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    done = subprocess.run(argv, capture_output=True, text=True, env=env)
    if done.returncode != 0:  # name the command and show why, not a bare traceback
        raise SystemExit(f"{' '.join(argv[3:]) or argv[-1]} failed "
                         f"(exit {done.returncode}):\n{done.stderr[-2000:]}")
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return cpu, wall, done.stdout


def _reproduce_argv(out: str, flags: tuple[str, ...]) -> list[str]:
    code = ("import sys\nfrom nanoindent_ase.cli import main\n"
            "sys.exit(main(sys.argv[1:]))")
    return [sys.executable, "-c", code, "reproduce", "--out", out, "--json", *flags]


def operator_application_seconds(applications: int = 20) -> float:
    """CPU seconds of one 128 x 128 TD operator application (h/d = 1, nu = 0)."""
    from nanoindent_ase import BluntedBerkovich
    from nanoindent_ase.bem import FFTOperator, Grid
    from nanoindent_ase.model import ContactProblem

    warnings.simplefilter("ignore")
    problem = ContactProblem.create(BluntedBerkovich(), 1.0, 0.0)
    grid = Grid(128, 3.0)
    operator = FFTOperator(grid, problem.coupling(grid))
    field = np.maximum(problem.rhs(grid), 0.0)
    operator.apply(field)  # plans and caches outside the timing
    start = time.process_time()
    for _ in range(applications):
        operator.apply(field)
    return (time.process_time() - start) / applications


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--variants", default=",".join(VARIANTS),
                        help=f"comma-separated subset of: {', '.join(VARIANTS)}")
    parser.add_argument("--no-bytecode", action="store_true",
                        help="no bytecode cache for the children (compile every module)")
    args = parser.parse_args(argv)
    names = [n.strip() for n in args.variants.split(",") if n.strip()]
    unknown = [n for n in names if n not in VARIANTS]
    if unknown:
        parser.error(f"unknown variants {unknown}; choose from {list(VARIANTS)}")
    best = {name: (np.inf, np.inf, None) for name in names}
    floor = np.inf
    application = np.inf
    with tempfile.TemporaryDirectory() as tmp:
        env = child_environment(None if args.no_bytecode else os.path.join(tmp, "pycache"))
        if not args.no_bytecode:  # writes the bytecode, untimed
            for name in names:
                _child_cpu(_reproduce_argv(os.path.join(tmp, "warm"), VARIANTS[name]), env)
        for _ in range(args.repeats):  # interleaved, so that machine load hits all alike
            application = min(application, operator_application_seconds())
            floor = min(floor, _child_cpu([sys.executable, "-c", IMPORT_FLOOR], env)[0])
            for name in names:
                out = os.path.join(tmp, name.replace(" ", "_"))
                cpu, wall, stdout = _child_cpu(_reproduce_argv(out, VARIANTS[name]), env)
                if cpu < best[name][0]:
                    best[name] = (cpu, wall, json.loads(stdout))
    print(f"baselines: one 128^2 TD operator application {1e3 * application:.2f} ms CPU; "
          f"import floor ({IMPORT_FLOOR}) {floor:.2f} s CPU; "
          + ("every module compiled from source" if args.no_bytecode
             else "package bytecode cached, as installed"))
    print(f"{'variant':20s} {'process CPU':>11s} {'target':>6s} {'in-run CPU':>10s} "
          f"{'wall':>6s} {'/ import floor':>14s} {'/ applications':>14s}")
    for name in names:
        cpu, wall, report = best[name]
        target = TARGETS.get(name)
        print(f"{name:20s} {cpu:10.2f}s {'' if target is None else f'{target:.0f} s':>6s} "
              f"{report['cpu_seconds']:9.2f}s {wall:5.1f}s {cpu / floor:14.2f} "
              f"{cpu / application:14.0f}")
    for name in names:
        report = best[name][2]
        steps = ", ".join(f"{step} {seconds:.2f}" for step, seconds in report["step_seconds"])
        print(f"  {name}: steps (s CPU): {steps}")


if __name__ == "__main__":
    main()
