"""``condperc validate``: the pipeline on problems whose answers are known exactly.

``condperc validate percolation`` runs uncorrelated random bond percolation
on L x (L+1) arrays through the same analysis as the etch simulations
(contact history -> history_stats -> finite-size scaling fits) and prints
p_c, ν, the crossing probability at p = 1/2, β/ν and γ/ν beside the exact
2D values, and the conductance exponent t/ν at p_c
(:func:`condperc.circuit.conductance_exponent`) beside Grassberger's value.
"""

from __future__ import annotations

import json
import math

from .._errors import CondpercError
from ..circuit import conductance_exponent as measure
from ..percolation import validate_bond_percolation
from ..validation import validate_circuits, validate_mechanics

HELP = "run the analysis on problems with exact answers (percolation: p_c, ν, β/ν, γ/ν)"

#: Sizes and samples of the full and the quick (test) run.
FULL = {"sizes": (16, 32, 64, 128, 256), "samples": 1000, "bootstrap": 200}
QUICK = {"sizes": (16, 32, 64, 128), "samples": 300, "bootstrap": 50}
#: The circuits are slower: their defaults (sizes capped, fewer samples).
CIRCUIT_FULL = {"max_size": 128, "samples": 200}
CIRCUIT_QUICK = {"max_size": 32, "samples": 20}
#: t/ν of the 2D random resistor network, Grassberger, Physica A 262, 251 (1999).
T_OVER_NU_EXACT = 0.9826


def add_arguments(parser) -> None:
    parser.add_argument(
        "target",
        choices=sorted(TARGETS),
        help="what to validate: percolation (random bond percolation, exact 2D values), "
        "mechanics (analytic snap-in and lattice instability, lambda invariance, shear of "
        "a sliding bundle), circuits "
        "(hand-solvable networks, the full lattice, Kirchhoff against ngspice)",
    )
    parser.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    parser.add_argument(
        "--contact-model",
        choices=("sliding", "welded", "both"),
        default="both",
        help="mechanics: the contact model(s) to validate (default both; sliding adds the "
        "shear of a 2 x 2 bundle into two equilateral triangles)",
    )
    parser.add_argument(
        "--sizes",
        type=int,
        nargs="+",
        metavar="L",
        help=f"the L of the L x (L+1) arrays (default {' '.join(map(str, FULL['sizes']))})",
    )
    parser.add_argument(
        "--samples",
        type=int,
        metavar="N",
        help=f"random histories per size (default {FULL['samples']})",
    )
    parser.add_argument("--rng", type=int, default=2026, metavar="SEED", help="random seed")
    parser.add_argument(
        "--bootstrap",
        type=int,
        metavar="B",
        help=f"bootstrap resamples for the collapse errors (default {FULL['bootstrap']})",
    )
    parser.add_argument(
        "--correction",
        metavar="OMEGA",
        help="exponent of the correction to scaling b/L^OMEGA in the fit of the mean size "
        "against L, or 'none' (default 1; 'none' with fewer than 4 sizes)",
    )
    parser.add_argument(
        "--quick",
        action="store_true",
        help=f"small run for tests: sizes {' '.join(map(str, QUICK['sizes']))}, "
        f"{QUICK['samples']} samples (seconds)",
    )
    parser.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")


def _omega(text: str) -> float | None:

    if text.strip().lower() == "none":
        return None
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and value > 0):
        raise CondpercError(f"--correction: must be a positive number or 'none', got {text!r}")
    return value


def run(args) -> int:
    return TARGETS[args.target](args)


def conductance_exponent(sizes, samples: int, *, rng) -> dict:
    """t/ν at p_c from :func:`condperc.circuit.conductance_exponent`."""

    res = measure(list(sizes), int(samples), rng=rng)
    return {"t_over_nu": float(res.t_over_nu), "t_over_nu_err": float(res.t_over_nu_err)}


def _percolation(args) -> int:

    mode = QUICK if args.quick else FULL
    sizes = tuple(args.sizes) if args.sizes else mode["sizes"]
    samples = args.samples if args.samples is not None else mode["samples"]
    n_boot = args.bootstrap if args.bootstrap is not None else mode["bootstrap"]
    if n_boot < 2:
        raise CondpercError(f"--bootstrap: must be at least 2, got {n_boot}")
    if args.correction is not None:
        correction = _omega(args.correction)
    else:  # a fitted correction needs sizes to spare
        correction = 1.0 if len(set(sizes)) >= 4 else None
    res = validate_bond_percolation(
        sizes,
        samples,
        rng=args.rng,
        n_bootstrap=n_boot,
        correction=correction,
        progress=not args.no_progress,
    )
    circuit_mode = CIRCUIT_QUICK if args.quick else CIRCUIT_FULL
    circuit_sizes = [L for L in res.sizes if L <= circuit_mode["max_size"]]
    conductance = None
    if len(circuit_sizes) >= 2:  # a size dependence needs two sizes
        conductance = conductance_exponent(
            circuit_sizes, circuit_mode["samples"], rng=[args.rng, 1]
        )
    out = res.to_dict()
    out["seed"] = args.rng
    out["mode"] = "quick" if args.quick else "full"
    if conductance is not None:
        out.update(conductance)
        out["exact"]["t_over_nu"] = T_OVER_NU_EXACT
        out["deviation_sigma"]["t_over_nu"] = _dev(
            conductance["t_over_nu"], conductance["t_over_nu_err"], T_OVER_NU_EXACT
        )
    if args.json:
        print(json.dumps(_finite(out), indent=2, allow_nan=False))
    else:
        print(_report(out))
    return 0


def _finite(obj):
    """The object with NaN and infinities as None, so that the JSON is strict."""
    if isinstance(obj, dict):
        return {k: _finite(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_finite(v) for v in obj]
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


def _dev(est, err, exact):
    return (est - exact) / err if err > 0 else math.inf


def _report(d: dict) -> str:
    ex = d["exact"]
    rows = [
        ("p_c (data collapse)", "p_c", "1/2"),
        ("nu (data collapse)", "nu", "4/3 = 1.3333"),
        ("crossing probability at p = 1/2", "crossing_at_pc", "1/2 for every L"),
        ("beta/nu (strength at p_c vs L)", "beta_over_nu", "5/48 = 0.1042"),
        ("gamma/nu (mean size at p_c vs L)", "gamma_over_nu", "43/24 = 1.7917"),
        ("  gamma/nu, pure power law", "gamma_over_nu_uncorrected", "43/24 = 1.7917"),
        ("beta = (beta/nu) nu", "beta", "5/36 = 0.1389"),
        ("gamma = (gamma/nu) nu", "gamma", "43/18 = 2.3889"),
    ]
    if "t_over_nu" in d:
        rows.append(("t/nu (conductance at p_c vs L)", "t_over_nu", "0.9826(8) Grassberger"))
    lines = [
        "condperc validate percolation: random bond percolation on L x (L+1) arrays,",
        "crossed left to right along the long side",
        f"sizes {' '.join(map(str, d['sizes']))}; {d['samples']} samples each; "
        f"seed {d['seed']}; {d['seconds']:.1f} s",
        "",
        f"{'quantity':<34} {'estimate':>22}   {'exact':<22} {'deviation':>9}",
    ]
    worst = []
    for label, key, exact_text in rows:
        est, err = d[key], d[f"{key}_err"]
        exact_key = key.removesuffix("_uncorrected")
        dev = _dev(est, err, ex[exact_key])
        if abs(dev) > 3 and exact_key == key:
            worst.append(label)
        lines.append(f"{label:<34} {_pm(est, err):>22}   {exact_text:<22} {dev:>+8.1f}σ")
    lines += [
        "",
        f"collapse chi2/dof = {d['collapse_chi2_per_dof']:.2f}; strength fitted by a L^k, "
        + "mean size by "
        + (f"a L^k (1 + b/L^{d['correction']:g})" if d["correction"] is not None else "a L^k")
        + "; beta, gamma use the measured nu",
        "",
        f"{'L':>5} {'crossing at 1/2':>18} {'strength at 1/2':>18} {'mean size at 1/2':>18}",
    ]
    n = d["samples"]
    for k, L in enumerate(d["sizes"]):
        c = d["crossing_at_pc_by_size"][k]
        lines.append(
            f"{L:>5} {_pm(c, math.sqrt(c * (1 - c) / n)):>18} "
            f"{_pm(d['strength_at_pc'][k], d['strength_at_pc_err'][k]):>18} "
            f"{_pm(d['mean_size_at_pc'][k], d['mean_size_at_pc_err'][k]):>18}"
        )
    lines.append("")
    if worst:
        lines.append("more than 3σ from the exact value: " + "; ".join(worst))
    else:
        lines.append("every estimate is within 3σ of its exact value")
    return "\n".join(lines)


def _pm(value: float, err: float) -> str:
    """``value ± err`` with err to 2 significant digits."""
    if not (math.isfinite(err) and err > 0):
        return f"{value:.6g}"
    digits = max(0, 1 - math.floor(math.log10(err)))
    return f"{value:.{digits}f} ± {err:.{digits}f}"


def _checks(name: str, checks, args) -> int:
    rows = [c.to_dict() for c in checks]
    if args.json:
        print(json.dumps({"target": name, "checks": _finite(rows),
                          "all_ok": all(r["ok"] for r in rows)}, indent=2, allow_nan=False))
    else:
        print(f"condperc validate {name}: condperc's code on problems with known answers\n")
        print(f"{'quantity':80s} {'measured':>14s} {'reference':>12s} {'deviation':>10s}  ok")
        for r in rows:
            print(f"{r['quantity']:80s} {r['measured']:14.10g} {r['reference']:12.6g} "
                  f"{r['deviation']:10.2e}  {'yes' if r['ok'] else 'NO'}")
            print(f"    reference: {r['source']}; tolerance {r['tolerance']:g}")
    return 0 if all(r["ok"] for r in rows) else 1


def _mechanics(args) -> int:

    models = ("sliding", "welded") if args.contact_model == "both" else (args.contact_model,)
    return _checks("mechanics", [c for m in models for c in validate_mechanics(m)], args)


def _circuits(args) -> int:
    return _checks("circuits", validate_circuits(), args)


TARGETS = {"percolation": _percolation, "mechanics": _mechanics, "circuits": _circuits}
