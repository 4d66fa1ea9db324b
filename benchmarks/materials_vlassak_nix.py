"""Vlassak-Nix indentation moduli in batches against the old per-call path (issue 15 item 4).

Times, in one process and interleaved, best of ``--repeats`` (CPU time,
``time.process_time``):

- ``old``: the per-call path as it was, ``2 / mean(surface_green_g33(...))`` (einsum
  contractions and one LAPACK solve per omega node), one call per crystal;
- ``single``: today's :func:`indentation_modulus`, one call per crystal;
- ``batch-numpy``: :func:`indentation_moduli` on all crystals at once, array arithmetic;
- ``batch-numba``: the same quadrature compiled with numba (compilation excluded: it is
  timed separately, once, and cached on disk by numba).

Crystals: the shipped cubic crystals and random cubic/orthotropic tensors (Zener 0.3-4),
each on a random surface normal. Prints ms per crystal, crystals per second, the speed-up
against ``old`` and the largest relative difference from ``old`` (same nodes, so ~1e-15).

    python -m benchmarks.materials_vlassak_nix [--crystals 400] [--repeats 3]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from nanoindent_ase.materials import (
    ElasticConstants,
    get_material,
    indentation_moduli,
    indentation_modulus,
    list_materials,
    surface_green_g33,
)


def _crystals(count: int, seed: int = 7) -> tuple[list[ElasticConstants], np.ndarray]:
    rng = np.random.default_rng(seed)
    shipped = [get_material(name) for name in list_materials()]
    shipped = [c for c in shipped if not c.is_isotropic(1e-12)]
    crystals = list(shipped)
    while len(crystals) < count:
        C11 = rng.uniform(80.0, 400.0)
        C12 = rng.uniform(0.2, 0.7) * C11
        zener = rng.uniform(0.3, 4.0)
        C44 = 0.5 * zener * (C11 - C12)
        cubic = ElasticConstants.cubic(C11, C12, C44)
        if rng.random() < 0.3:  # an orthotropic perturbation: no cubic symmetry left
            voigt = np.array(cubic.voigt_GPa)
            voigt[2, 2] *= rng.uniform(0.8, 1.2)
            voigt[4, 4] *= rng.uniform(0.8, 1.2)
            cubic = ElasticConstants(voigt)
        crystals.append(cubic)
    normals = rng.normal(size=(count, 3))
    return crystals[:count], normals


def _old(crystals, normals) -> np.ndarray:
    phi = np.pi * np.arange(48) / 48
    return np.array([2.0 / np.mean(surface_green_g33(c, n, phi)) for c, n in
                     zip(crystals, normals)])


def _single(crystals, normals) -> np.ndarray:
    return np.array([indentation_modulus(c, n) for c, n in zip(crystals, normals)])


def _cpu(fn):
    start = time.process_time()
    out = fn()
    return time.process_time() - start, out


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--crystals", type=int, default=400)
    parser.add_argument("--old-crystals", type=int, default=40,
                        help="crystals for the slow per-call paths (old, single)")
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args(argv)
    crystals, normals = _crystals(args.crystals)
    few = slice(0, args.old_crystals)

    compile_s, _ = _cpu(lambda: indentation_moduli(crystals[:2], normals[:2], backend="numba"))
    variants = {
        "old": (lambda: _old(crystals[few], normals[few]), args.old_crystals),
        "single": (lambda: _single(crystals[few], normals[few]), args.old_crystals),
        "batch-numpy": (lambda: indentation_moduli(crystals, normals, backend="numpy"),
                        args.crystals),
        "batch-numba": (lambda: indentation_moduli(crystals, normals, backend="numba"),
                        args.crystals),
    }
    best = {name: float("inf") for name in variants}
    results = {}
    for _ in range(args.repeats):  # interleaved: every variant once per round
        for name, (fn, count) in variants.items():
            seconds, out = _cpu(fn)
            best[name] = min(best[name], seconds / count)
            results[name] = out
    reference = results["old"]
    print(f"Vlassak-Nix M, 48 x 48 nodes; {args.crystals} crystals in the batches, "
          f"{args.old_crystals} in the per-call paths; CPU time, best of {args.repeats}")
    print(f"numba first call (compile or load from numba's cache): {compile_s:.2f} s")
    print(f"{'variant':<13} {'ms/crystal':>10} {'crystals/s':>11} {'vs old':>8} "
          f"{'max rel diff vs old':>20}")
    for name in variants:
        diff = float(np.max(np.abs(results[name][few] / reference - 1.0)))
        print(f"{name:<13} {best[name] * 1e3:10.4f} {1.0 / best[name]:11.0f} "
              f"{best['old'] / best[name]:7.1f}x {diff:20.1e}")


if __name__ == "__main__":
    main()
