"""The knobs of the mechanics' solvers, as one frozen options object.

Physics (materials, geometry, the contact model, the force tolerance of an
equilibrium) lives in :class:`condperc.Params`; how the equilibria are found
lives here.  Lengths are in wall gaps ``g0`` and forces in ``k_ref g0``, the
dimensionless units of :mod:`condperc.mechanics._model`.
"""

from __future__ import annotations

import dataclasses
import json
import math
import numbers
from dataclasses import dataclass

import numpy as np

from .._errors import ParameterError

__all__ = ["DEFAULT_OPTIONS", "MechanicsOptions", "resolve_options"]

#: Fields that are a positive, finite float.
_POSITIVE = ("contact_eps", "kick", "noise_step", "skin", "welded_trust", "cg_rtol_newton",
             "cg_rtol_flow", "sliding_trust", "contact_stiffness", "curvature_cap",
             "project_tol", "rounding_step", "contact_tol", "tension_limit")
#: Fields that are a float in (0, 1].
_FRACTION = ("local_fraction", "local_max", "welded_sigma_decrease", "sliding_sigma_decrease")
#: Fields that are a float in [0, 1].
_CLOSED_FRACTION = ("sliding_bound_start",)
#: Fields that are a non-negative, finite float.
_NON_NEGATIVE = ("hessian_margin", "settle_step")
#: How a string (a command line) spells a boolean field's value.
_FLAGS = {"true": True, "1": True, "yes": True, "false": False, "0": False, "no": False}
#: Fields added after runs and checkpoints began to record their options,
#: with the value that reproduces the solver that wrote a record without
#: them (read by :meth:`MechanicsOptions.from_json`).
_ADDED = {"sliding_bound_start": 0.0, "hessian_margin": 1e9, "pivot_regions": False,
          "settle_step": 0.0}


@dataclass(frozen=True)
class MechanicsOptions:
    """How the mechanics finds its equilibria: trust radii, tolerances, budgets, thresholds.

    Pass one as ``options=`` to :func:`condperc.simulate_etch`;
    ``MechanicsOptions()`` holds the defaults, the method the tests and the
    benchmarks check.  Change a field with :meth:`replace`.
    None of these is physics: the model (and the force tolerance of an
    equilibrium, ``Params.relax_tolerance``) is in :class:`condperc.Params`,
    and a change here changes the path of the relaxation, not the model
    (tests/test_mechanics_invariance.py checks that halving a trust radius
    leaves the statistics alone).  Lengths are in units of the wall gap
    ``g0``; "welded" and "sliding" fields apply to that contact model only
    (``Params.contact_model``).

    Attributes
    ----------
    contact_eps : float
        A gap within this distance of the contact distance becomes a contact
        (g0; 1e-4 g0 is 0.001 nm at the paper's wall gap).  Every contact is
        then placed at the contact distance, and no gap falls below it.
    kick : float
        Size of the random kick off a stationary point that is not a minimum
        (g0), drawn from the run's own generator.
    noise_step : float
        A Newton step (positive-definite Hessian) that moves no tip further
        than this (g0) is taken without the energy test: the energy it gains
        is below the rounding noise of the energy sum, which would refuse
        every trial (tests/test_mechanics_regressions.py).  Sliding: four
        such steps in a row end a relaxation, as at the rounding floor (the
        rounding of a large cluster's contact forces can leave more force
        than the tolerance; the residual recorded says how much).
    max_iterations : int
        Iteration budget of one relaxation: at least this many...
    iterations_per_wire : int
        ...or this many per wire of the array, whichever is larger (a
        cascade may form O(N) contacts at once).
    midpoint_iterations : int
        Budget of a relaxation at a midpoint of the bisection of an etch
        step (``Params.contact_time_resolution``): at least this, or a fifth
        of ``iterations_per_wire`` per wire.  A midpoint that does not
        converge counts as snapped.
    skin : float
        Verlet skin of the neighbour list (g0): the list holds the pairs
        within the interaction cut-off plus the skin and is rebuilt once a
        tip has moved half of it; no step moves a tip by more than a
        quarter of it.
    local_fraction : float
        A damped step (a snap) localises to the wires that it moves by more
        than this fraction of its largest move...
    local_hops : int
        ...plus this many rings of listed neighbours...
    local_max : float
        ...if that region holds at most this fraction of the (free) wires;
        else the whole array takes the step.
    member_lists_min : int
        Arrays of at least this many wires keep a member list per bundle
        (a union costs the smaller bundle's size); smaller ones scan labels.
    adjacency_min : int
        Arrays of at least this many wires find the pairs of a set of wires
        through a per-wire adjacency of the neighbour list instead of one
        pass over every pair.
    extract_min : int
        Welded: arrays of at least this many wires relax each snap region on
        a model of that region and its frozen neighbours alone, so that its
        cost does not grow with the array; smaller ones iterate a view of
        the whole model.  Both give the same statistics.
    grow_rounds : int
        Welded: a cut-out region grows (to the bundles its snap reaches) at
        most this many times.
    part_iterations : int
        Welded: iteration budget of a cut-out region (at least
        ``iterations_per_wire`` per wire of it); a region that exhausts it
        keeps the valid state it reached and is handed back to the array.
    part_failures : int
        Welded: a region whose part failed is relaxed as a view of the
        whole array from then on (in that relaxation), the others still by
        parts; after this many failed parts, every region is.  Views of a
        10^6-wire array copy every displacement at each line-search trial,
        so they are kept to the regions that need them.
    welded_trust : float
        Welded: largest translation of a bundle in one step (g0).
    welded_sigma_decrease : float
        Welded: after a damped step the damping is multiplied by this.
    welded_direct_max : int
        Welded: bundle unknowns up to which the linear solves are direct
        (dense Cholesky or SuperLU, whose pivots decide positive
        definiteness exactly); above it, block-Jacobi preconditioned CG.
    welded_dense_max : int
        Welded: up to this many unknowns the direct solve is a compiled
        dense Cholesky, between it and ``welded_direct_max`` SuperLU in
        symmetric mode (by default the two are equal: SuperLU is slower
        than both at every size measured, see BENCHMARKS.md).
    cg_rtol_newton, cg_rtol_flow : float
        Welded: relative residual of the CG solves of Newton steps and of
        damped (flow) steps.
    cg_maxit : int
        Welded: CG iterations of one solve at most.
    zip_hops : int
        Welded, with ``Params.zipping``: the tips within this many contacts
        of a pair that closes inside a freshly merged bundle may adjust to
        close it...
    zip_rounds : int
        ...and at most this many pairs are closed per merge.
    sliding_trust : float
        Sliding: largest move of a tip in one damped step (g0).
    sliding_sigma_decrease : float
        Sliding: after a damped step the damping is multiplied by this, so
        that Newton is tried again soon and a snap still under way costs
        one failed factorisation.  With ``sliding_trust`` it sets the cost
        of a snap: (0.5, 0.05) takes two thirds of the iterations of
        (0.2, 0.25) on 20 x 20 paper-preset etches, with the same
        statistics.
    sliding_bound_start : float
        Sliding: a factorisation that fails raises the damping 4x, but
        never beyond ``sigma_safe``, minus a lower bound on the Hessian's
        lowest eigenvalue from its 2 x 2 blocks, at which the damped matrix
        is positive definite; and the first damping tried after a failed
        one is at least this fraction of ``sigma_safe``.  0: no bound
        (each snap's damping found by raising it 4x from its last value).
        Paper preset to t = 13, seed 1 (0.25 against 0): 20 x 20, 5 % less
        CPU and 30 % fewer factorisations; 40 x 40, 11 % less CPU.
    contact_stiffness : float
        Sliding: radial stiffness of a contact over the larger of 1 (the
        stiffest cantilever) and the van der Waals scale ``lambda_ref / 3``.
        The multipliers carry the contact forces; the stiffness bounds how
        far a contact strays from the contact distance within one
        relaxation, and so how far off it the others are when a new one
        closes: a cluster could close a set of contacts that cannot all
        sit at the contact distance (with 1e6, 0.028 nm off in 6 of 20
        paper-preset runs by t = 20; with 1e8 and trial points projected
        by Gauss-Seidel sweeps, 0.004-0.005 nm off in 2 of 9 free 32 x 32
        runs to t = 24).  With 1e10 every contact of 20 paper-preset runs
        to t = 20 sits there within 2e-8 nm, for the same iterations as 1e8.
    curvature_cap : float
        Sliding: the curvature of an open pair's attraction is capped at
        this fraction of the contact stiffness, so that the contacts stay
        much stiffer than any open pair.
    project_tol : float
        Sliding: the projection of a trial point back onto the contacts
        stops at this mismatch (g0)...
    project_newton : int
        ...or after this many Gauss-Newton iterations on the contact
        distances (quadratic convergence; 0: sweeps alone)...
    project_sweeps : int
        ...followed by at most this many Gauss-Seidel sweeps over the
        contacts, for what the iterations leave.
    rounding_step : float
        Sliding: a Newton step that moves no tip further than this (g0) is
        an equilibrium to the precision of the arithmetic.
    settle_step : float
        Sliding: a Newton step that moves no tip further than this (g0) is
        taken without a line search, and is the last one if the force it
        leaves, with the least-squares contact forces, is below the
        tolerance (Newton's error after it is of order its square).
    contact_tol : float
        Sliding: at equilibrium every contact sits at the contact distance
        within this (g0); the augmented-Lagrangian updates stop there...
    al_rounds : int
        ...or after this many updates in one relaxation.
    tension_limit : float
        Sliding: no contact's multiplier exceeds the force that compresses
        its spring by this (g0).  In normal runs the largest is about 2e-4
        g0 (paper preset, 20 x 20 to t = 13); a multiplier far beyond the
        contact distance would pull the tips through each other's hard core.
    sliding_dense_max : int
        Sliding: systems of at most this many unknowns are factorised
        densely (LAPACK), larger ones sparsely (CHOLMOD if scikit-sparse is
        installed, else SuperLU).  Above about 100 unknowns OpenBLAS goes
        multi-threaded, which is much slower on a busy machine.
    hessian_margin : float
        Sliding: the Hessian's sparsity pattern holds the pairs within the
        interaction cut-off plus this margin (g0), and is made again (with
        its symbolic factorisation) when a pair outside it comes within the
        cut-off.  The pairs further out, which the neighbour list holds for
        its skin, only add fill to the factor.
    simplicial_max : int
        Sliding, with CHOLMOD: up to this many unknowns the factorisation is
        simplicial (LDL^T, whose pivots choose the regions of
        ``pivot_regions``), above it supernodal.  Per factorisation of a
        whole paper-preset array's Hessian, simplicial against supernodal:
        0.07 against 0.44 ms for 648 unknowns (20 x 20), 8.7 against 14.1
        ms for 4,608 (50 x 50), 91 against 71 ms for 19,208 (100 x 100),
        670 against 281 ms for 78,408 (200 x 200).  A 100 x 100 etch to
        t = 13 (seed 1) took 463 s of CPU simplicial, 625 s supernodal.
    local_min : int
        Sliding: arrays of at least this many wires relax a snap locally
        first (``local_fraction``, ``local_hops``, ``local_max``).
    pivot_regions : bool
        Sliding, with CHOLMOD's simplicial factorisation: when the whole
        array's Hessian is not positive definite, the region relaxed first
        is every wire whose unknowns took a non-positive pivot, with its
        bundle and ``local_hops`` rings: every unstable mode at once, found
        by the failed Newton factorisation itself.  If such a region is
        stable on its own, or with False, the region is chosen from a
        damped step of the whole array (``local_fraction``).

    Raises
    ------
    ParameterError
        For a field of the wrong type or out of its range.

    See Also
    --------
    condperc.simulate_etch : Takes ``options=``.
    condperc.Params : The physics, including the force tolerance ``relax_tolerance``.
    condperc.circuit.SolverOptions : The same for the circuit solvers.

    Examples
    --------
    >>> from condperc.mechanics import MechanicsOptions
    >>> MechanicsOptions().sliding_trust
    0.5
    >>> MechanicsOptions().replace(sliding_trust=0.25)
    MechanicsOptions(sliding_trust=0.25)
    """

    # both contact models
    contact_eps: float = 1e-4
    kick: float = 1e-6
    noise_step: float = 1e-6
    max_iterations: int = 5000
    iterations_per_wire: int = 20
    midpoint_iterations: int = 1000
    skin: float = 2.0
    local_fraction: float = 1e-2
    local_hops: int = 2
    local_max: float = 0.5
    # the bookkeeping of large arrays
    member_lists_min: int = 4096
    adjacency_min: int = 4096
    extract_min: int = 4096
    grow_rounds: int = 32
    part_iterations: int = 5000
    part_failures: int = 16
    # welded contacts: rigid bundles
    welded_trust: float = 0.2
    welded_sigma_decrease: float = 0.25
    welded_direct_max: int = 16
    welded_dense_max: int = 16
    cg_rtol_newton: float = 1e-6
    cg_rtol_flow: float = 1e-3
    cg_maxit: int = 2000
    zip_hops: int = 2
    zip_rounds: int = 64
    # sliding contacts: every wire its own unknown
    sliding_trust: float = 0.5
    sliding_sigma_decrease: float = 0.05
    sliding_bound_start: float = 0.25
    contact_stiffness: float = 1e10
    curvature_cap: float = 0.1
    project_tol: float = 1e-11
    project_sweeps: int = 30
    project_newton: int = 6
    rounding_step: float = 1e-9
    settle_step: float = 1e-5
    contact_tol: float = 1e-7
    al_rounds: int = 8
    tension_limit: float = 0.1
    sliding_dense_max: int = 96
    hessian_margin: float = 0.5
    simplicial_max: int = 20000
    local_min: int = 256
    pivot_regions: bool = True

    def __post_init__(self):
        for f in dataclasses.fields(self):
            x = getattr(self, f.name)
            if f.type == "bool":
                if not isinstance(x, (bool, np.bool_)):
                    raise ParameterError(f"{f.name}: must be True or False, got {x!r}")
                object.__setattr__(self, f.name, bool(x))
                continue
            if f.type == "int":
                if isinstance(x, bool) or not isinstance(x, numbers.Integral) or x < 0:
                    raise ParameterError(f"{f.name}: must be a non-negative integer, got {x!r}")
                object.__setattr__(self, f.name, int(x))
                continue
            if (isinstance(x, bool) or not isinstance(x, numbers.Real)
                    or not math.isfinite(x)):
                raise ParameterError(f"{f.name}: must be a finite number, got {x!r}")
            if f.name in _FRACTION and not 0 < x <= 1:
                raise ParameterError(f"{f.name}: must be a number in (0, 1], got {x!r}")
            if f.name in _CLOSED_FRACTION and not 0 <= x <= 1:
                raise ParameterError(f"{f.name}: must be a number in [0, 1], got {x!r}")
            if f.name in _NON_NEGATIVE and not x >= 0:
                raise ParameterError(f"{f.name}: must be a non-negative number, got {x!r}")
            if f.name in _POSITIVE and not x > 0:
                raise ParameterError(f"{f.name}: must be a positive number, got {x!r}")
            object.__setattr__(self, f.name, float(x))

    def replace(self, **changes) -> MechanicsOptions:
        """A copy with some fields changed."""
        return dataclasses.replace(self, **changes)

    def to_json(self) -> str:
        """The fields as a JSON object (sorted keys), to store with a run or checkpoint."""
        return json.dumps(dataclasses.asdict(self), sort_keys=True)

    @classmethod
    def from_dict(cls, fields: dict) -> MechanicsOptions:
        """Options from a mapping of field names to values (missing: the default).

        Values may be strings, as on a command line (``"0.25"``, ``"4000"``).

        Raises
        ------
        ParameterError
            For a name that is not a field, or a value that is not valid for it.

        Examples
        --------
        >>> from condperc.mechanics import MechanicsOptions
        >>> MechanicsOptions.from_dict({"sliding_trust": "0.25"})
        MechanicsOptions(sliding_trust=0.25)
        """
        names = {f.name: f for f in dataclasses.fields(cls)}
        values = {}
        for name, value in dict(fields).items():
            if name not in names:
                raise ParameterError(f"{name}: not a mechanics option; the options are "
                                     f"{', '.join(sorted(names))}")
            if isinstance(value, str) and names[name].type == "bool":
                flag = _FLAGS.get(value.strip().lower())
                if flag is None:
                    raise ParameterError(f"{name}: must be true or false, got {value!r}")
                value = flag
            elif isinstance(value, str):
                try:
                    value = int(value) if names[name].type == "int" else float(value)
                except ValueError:
                    kind = "an integer" if names[name].type == "int" else "a number"
                    raise ParameterError(f"{name}: must be {kind}, got {value!r}") from None
            values[name] = value
        return cls(**values)

    @classmethod
    def from_json(cls, text: str) -> MechanicsOptions:
        """The inverse of :meth:`to_json`.

        A field the text does not hold takes its default, except a field
        added to the solver since (``sliding_bound_start``): it takes the
        value that reproduces the solver that wrote the text (0, no bound).
        """
        try:
            fields = json.loads(text)
        except json.JSONDecodeError as exc:
            raise ParameterError(f"mechanics options: not a JSON object ({exc})") from None
        if not isinstance(fields, dict):
            raise ParameterError("mechanics options: not a JSON object")
        return cls.from_dict({**_ADDED, **fields})

    def __repr__(self) -> str:
        """Only the fields that differ from the defaults."""
        changed = [f"{f.name}={getattr(self, f.name)!r}" for f in dataclasses.fields(self)
                   if getattr(self, f.name) != f.default]
        return f"MechanicsOptions({', '.join(changed)})"


#: The options of an etch without ``options=``.
DEFAULT_OPTIONS = MechanicsOptions()


def resolve_options(options: MechanicsOptions | None,
                    name: str = "options") -> MechanicsOptions:
    """``options``, or :data:`DEFAULT_OPTIONS` for None; anything else is refused.

    ``name`` is the argument's name in the error.
    """
    if options is None:
        return DEFAULT_OPTIONS
    if not isinstance(options, MechanicsOptions):
        raise ParameterError(f"{name}: expected a condperc.mechanics.MechanicsOptions, got "
                             f"{type(options).__name__}")
    return options
