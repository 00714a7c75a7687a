"""The mechanics and the circuits on problems with known answers.

Each function runs condperc's own code on a problem whose answer is exact
or analytic, and returns :class:`Check` rows (measured value, reference
value, where the reference comes from, and whether the two agree within the
stated tolerance).  ``condperc validate mechanics`` and ``condperc validate
circuits`` print them; the percolation counterpart is
:func:`condperc.percolation.validate_bond_percolation`.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from ._params import preset
from .circuit import ResistorNetwork, ngspice_available, solve
from .circuit._bonds import uniform_bond_history
from .circuit._network import build_network
from .mechanics import simulate_etch

__all__ = ["Check", "validate_circuits", "validate_mechanics"]


@dataclass(frozen=True)
class Check:
    """One validation: ``measured`` against ``reference`` within ``tolerance`` (relative).

    Attributes
    ----------
    quantity : str
        What is checked.
    measured : float
        What condperc computed.
    reference : float
        The exact or independent value.
    tolerance : float
        Accepted relative deviation.
    source : str
        Where the reference comes from.

    See Also
    --------
    validate_mechanics, validate_circuits : Make them.

    Examples
    --------
    >>> from condperc.validation import Check
    >>> c = Check("p_c", 0.501, 0.5, 0.01, "Sykes & Essam 1964")
    >>> round(c.deviation, 6), c.ok
    (0.002, True)
    """

    quantity: str
    measured: float
    reference: float
    tolerance: float
    source: str

    @property
    def deviation(self) -> float:
        """Relative deviation ``measured / reference - 1`` (absolute if reference is 0)."""
        if self.reference == 0:
            return abs(self.measured)
        return self.measured / self.reference - 1.0

    @property
    def ok(self) -> bool:
        return bool(abs(self.deviation) <= self.tolerance)

    def to_dict(self) -> dict:
        return {**asdict(self), "deviation": self.deviation, "ok": self.ok}


def _pair_snap(params, dt: float = 0.001, resolution: float = 0.0) -> float:
    """L at which two free, equal wires of ``params`` first touch, over L*."""

    pair = params.replace(rows=1, cols=2, boundary="free", length_spread=0.0,
                          v0=params.pair_snap_in_length, t_max=1.05, dt=dt,
                          contact_time_resolution=resolution)
    run = simulate_etch(pair, rng=0, times=[1.05])
    return float(run.contacts.t_on[0]) if len(run.contacts) else float("nan")


def _rhombus(params) -> tuple[float, float, float]:
    """A 2 x 2 bundle of equal free wires that shears: contacts, worst angle, rigidity.

    Returns the number of contacts at t = 14, the largest deviation from
    60 degrees of an angle of the two triangles of touching tips at t = 10,
    12 and 14, and the largest relative change of the open diagonal (the
    distance of the two tips that do not touch) from t = 10 to 14.
    """

    square = params.replace(rows=2, cols=2, boundary="free", length_spread=0.0, t_max=14.0)
    run = simulate_etch(square, rng=0, times=[10.0, 12.0, 14.0])
    edges = {tuple(sorted(e)) for e in run.edges(14.0).tolist()}
    triangles = [(a, b, c) for a in range(4) for b in range(a + 1, 4) for c in range(b + 1, 4)
                 if {(a, b), (a, c), (b, c)} <= edges]
    open_pair = [(a, b) for a in range(4) for b in range(a + 1, 4) if (a, b) not in edges]
    if len(edges) != 5 or len(triangles) != 2 or len(open_pair) != 1:
        return float(len(edges)), float("nan"), float("nan")
    worst = 0.0
    diagonal = []
    for t in run.times:
        x = run.tip_positions(t)
        for tri in triangles:
            for p, q, r in (tri, tri[1:] + tri[:1], tri[2:] + tri[:2]):
                v1, v2 = x[q] - x[p], x[r] - x[p]
                cos = v1 @ v2 / np.linalg.norm(v1) / np.linalg.norm(v2)
                worst = max(worst, abs(float(np.degrees(np.arccos(np.clip(cos, -1, 1)))) - 60))
        a, b = open_pair[0]
        diagonal.append(float(np.linalg.norm(x[a] - x[b])))
    return float(len(edges)), worst, abs(diagonal[-1] / diagonal[0] - 1.0)


def validate_mechanics(contact_model: str = "sliding") -> list[Check]:
    """Pair snap-in, uniform-lattice instability, the lambda invariance, and shear.

    Every simulation starts from straight wires and grows the length step by
    step (dt = 0.001 for the pair, 0.005 for the lattice), so the measured
    lengths are resolved to that step; one pair check takes dt = 0.05 and
    times the snap within the step by bisection to 1e-6.  The sliding model
    adds a 2 x 2 bundle of equal wires that shears from a square into two
    equilateral triangles of touching tips, which then hold their shape.

    Parameters
    ----------
    contact_model : {"sliding", "welded"}
        The contact model under test (:attr:`condperc.Params.contact_model`).

    Returns
    -------
    list of Check
        The analytic lengths and invariances, measured.

    Raises
    ------
    ParameterError
        For an unknown ``contact_model``.

    See Also
    --------
    validate_circuits : The same for the circuits.
    condperc.physics.pair_snap_in_length : The analytic length checked first.

    Examples
    --------
    Eight simulations, about ten seconds:

    >>> from condperc.validation import validate_mechanics
    >>> all(c.ok for c in validate_mechanics())  # doctest: +SKIP
    True
    """

    checks = []
    label = f"[{contact_model}] "
    for name in ("paper", "gold"):
        p = preset(name, contact_model=contact_model)
        checks.append(Check(f"{label}pair snap-in length / L*, {name} preset "
                            f"(L* = {p.pair_snap_in_length * 1e9:.0f} nm)", _pair_snap(p), 1.0,
                            0.01, "L*^4 = 3 E I g_s^3.5 / (5 C), g_s = 5 g0 / 7"))
    p = preset("paper", contact_model=contact_model)
    checks.append(Check(f"{label}pair snap-in length / L*, paper preset, dt = 0.05 "
                        "bisected to 1e-6",
                        _pair_snap(p, dt=0.05, resolution=1e-6), 1.0, 2e-6,
                        "the same L*; the snap timed within the etch step "
                        "(contact_time_resolution)"))
    lattice = p.replace(rows=6, cols=6, boundary="periodic", length_spread=0.0,
                        v0=p.lattice_instability_length, t_max=1.1, dt=0.005)
    run = simulate_etch(lattice, rng=5, times=[1.1])
    first = float(run.contacts.t_on[0]) if len(run.contacts) else float("nan")
    checks.append(Check(f"{label}first contact of a uniform periodic 6x6 lattice / L_lat",
                        first, 1.0, 0.02, "L_lat^4 = 3 E I g0^3.5 / (10 C) = (1.13 L*)^4"))
    base = p.replace(rows=6, cols=6, t_max=13.0)
    slow = simulate_etch(base, rng=3)
    # same lambda at twice the etch time: the etch step doubles with it
    stiff = simulate_etch(base.replace(youngs_modulus=16 * base.youngs_modulus, t_max=26.0,
                                       dt=2 * base.dt), rng=3, times=2 * slow.times)
    same = (len(slow.contacts) > 0 and np.array_equal(slow.contacts.i, stiff.contacts.i)
            and np.array_equal(slow.contacts.j, stiff.contacts.j))
    r = stiff.contacts.t_on / slow.contacts.t_on if same else np.array([np.nan])
    ratio = float(r[np.argmax(np.abs(r - 2.0))])  # the worst contact
    checks.append(Check(f"{label}contact times with E x 16 / without (6x6, seed 3, "
                        "worst contact)", ratio, 2.0,
                        1e-9, "lambda = C L^4 / (E I g0^3.5): L and so t scale as E^(1/4)"))
    if contact_model == "sliding":
        n, angle, change = _rhombus(p)
        checks.append(Check(f"{label}contacts of a sheared 2x2 bundle of equal wires, t = 14",
                            n, 5.0, 0.0, "a rhombus of touching equal cylinders: 4 sides "
                            "and one diagonal (two equilateral triangles)"))
        checks.append(Check(f"{label}worst angle of its two triangles, t = 10, 12, 14 (deg)",
                            60.0 + angle, 60.0, 0.1 / 60.0,
                            "three touching equal cylinders: an equilateral triangle"))
        checks.append(Check(f"{label}its open diagonal at t = 14 / at t = 10", 1.0 + change,
                            1.0, 1e-9, "triangles of touching tips are rigid: "
                            "sqrt(3) (2R + D0) while the load grows"))
    return checks


def validate_circuits(*, ngspice: bool = True) -> list[Check]:
    """Hand-solvable networks, the full lattice, and Kirchhoff against ngspice.

    Parameters
    ----------
    ngspice : bool, optional
        Also solve the networks with ngspice (skipped, with no check, when
        ngspice is not installed).

    Returns
    -------
    list of Check
        One per network.

    Raises
    ------
    ConvergenceError
        If a solver fails on a network it must solve.

    See Also
    --------
    validate_mechanics : The same for the mechanics.
    condperc.circuit.solve : What is checked.

    Examples
    --------
    >>> from condperc.validation import validate_circuits
    >>> checks = validate_circuits(ngspice=False)
    >>> all(c.ok for c in checks), checks[0].quantity
    (True, 'Wheatstone bridge conductance (S)')
    """

    checks = []
    # Wheatstone bridge g01 = 1, g02 = 2, g13 = 3, g23 = 4 and bridge g12 = 5 S: by hand,
    # 9 V1 - 5 V2 = 1, -5 V1 + 11 V2 = 2 -> V1 = 21/74, V2 = 23/74, G = 155/74 S
    bridge = ResistorNetwork.from_edges(np.array([[0, 1], [0, 2], [1, 3], [2, 3], [1, 2]]),
                                        np.array([1.0, 2.0, 3.0, 4.0, 5.0]), 0, 3, n_nodes=4)
    checks.append(Check("Wheatstone bridge conductance (S)", solve(bridge).conductance,
                        155 / 74, 1e-12, "Kirchhoff's laws by hand: 155/74 S"))
    rows, cols = 30, 31
    params = preset("paper", rows=rows, cols=cols, electrode_resistance=0.0,
                    wire_resistance=False)
    full = uniform_bond_history(rows, cols, rng=1, t_scale=1.0)
    net = build_network(full, 1.0, params)
    g = 1.0 / params.contact_resistance
    checks.append(Check(f"full {rows}x{cols} lattice with bus bars (S)", solve(net).conductance,
                        g * rows / (cols - 1), 1e-10, "G = g rows / (cols - 1), Kirchhoff"))
    if ngspice and ngspice_available():
        random = uniform_bond_history(20, 21, rng=2, t_scale=1.0)
        net = build_network(random, 0.6, preset("paper", rows=20, cols=21))
        checks.append(Check("random 20x21 network at p = 0.6: ngspice / Kirchhoff",
                            solve(net, backend="ngspice").conductance / solve(net).conductance,
                            1.0, 1e-9, "the two backends on the same network"))
    return checks
