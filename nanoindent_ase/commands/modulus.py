"""``nanoindent modulus``: E, nu, the indentation and the reduced modulus of a sample (GPa).

A thin layer over :func:`nanoindent_ase.indentation.sample_moduli`.
"""

from __future__ import annotations

from ..cli import options

__all__ = ["register", "run", "add_sample_options", "surface_normal"]


def add_sample_options(p) -> None:
    """The options naming a sample, shared with ``nanoindent curve``."""
    p.add_argument("--material", required=True,
                   help="database name or formula (LiF, LiF-paper, KCl-paper, ...), or a "
                        "Materials Project JSON file")
    p.add_argument("--indenter", default="diamond",
                   help="indenter preset: diamond (1141 GPa, 0.07), paper (1143 GPa, 0.072), "
                        "rigid, sapphire")
    p.add_argument("--normal", type=options.number("--normal"), nargs=3,
                   metavar=("H", "K", "L"),
                   help="surface normal for the anisotropic indentation modulus "
                        "(default: isotropic VRH E/(1-nu^2))")
    p.add_argument("--json", action="store_true", help="print one JSON object")


def surface_normal(values):
    """The ``--normal`` values as a checked 3-vector tuple, or None."""
    if values is None:
        return None
    from ..validation import check_vector3

    return tuple(float(c) for c in check_vector3(values, "--normal"))


def run(args) -> None:
    from ..cli.output import emit
    from ..indentation import sample_moduli

    moduli = sample_moduli(args.material, indenter=args.indenter,
                           surface_normal=surface_normal(args.normal))
    out = moduli.to_dict()
    normal = "isotropic VRH" if moduli.surface_normal is None else \
        "normal " + " ".join(f"{c:g}" for c in moduli.surface_normal)
    text = (
        f"{moduli.name}: E = {moduli.E_GPa:.4g} GPa, nu = {moduli.poisson:.4g}"
        + ("" if moduli.zener_ratio is None else f", Zener ratio {moduli.zener_ratio:.3g}")
        + f"\n  indentation modulus M = {moduli.indentation_modulus_GPa:.4g} GPa ({normal})"
        + f"\n  reduced modulus E* = {moduli.reduced_modulus_GPa:.4g} GPa with the "
        f"{moduli.indenter} indenter"
    )
    emit(out, args.json, text)


def register(subparsers) -> None:
    p = subparsers.add_parser("modulus", help="E, nu, indentation and reduced modulus (GPa)")
    add_sample_options(p)
    p.set_defaults(func=run)
