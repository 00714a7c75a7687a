"""The knobs of the circuit solvers, as one frozen options object."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

from .._errors import CondpercError, ParameterError
from .._params import Params
from ._exact import SPREAD_LIMIT

__all__ = ["DEFAULT_BIAS_VOLTAGE", "DEFAULT_OPTIONS", "METHODS", "NGSPICE_MODES", "SolverOptions",
           "bias_voltage_of", "resolve_options"]

#: Linear solvers of the Kirchhoff backend (see :class:`SolverOptions`).
METHODS = ("auto", "cholmod", "qdldl", "splu", "amg", "spectral")
#: How the ngspice backend runs ngspice.
NGSPICE_MODES = ("shared", "batch")


@dataclass(frozen=True)
class SolverOptions:
    """How the circuit solvers solve: method, tolerances and size thresholds.

    Pass one as ``options=`` to :func:`condperc.circuit.solve`,
    :func:`condperc.circuit.conductance_history` or
    :func:`condperc.circuit.kirchhoff_solve`; ``SolverOptions()`` holds the
    defaults.  Change a field with :meth:`replace`.

    Attributes
    ----------
    method : {"auto", "cholmod", "qdldl", "splu", "amg", "spectral"}
        Linear solver of the Kirchhoff backend for the reduced Laplacian.
        ``"cholmod"``: supernodal Cholesky of SuiteSparse (scikit-sparse,
        optional, needs a source build against libsuitesparse-dev);
        ``"qdldl"``: the LDL^T factorisation of the ``qdldl`` wheel (a
        default dependency) with an AMD ordering; ``"splu"``: SciPy's
        SuperLU in symmetric mode; ``"amg"``: smoothed-aggregation AMG-CG
        (pyamg); ``"spectral"``: CG preconditioned by the fast-transform
        inverse of the uniform lattice, for nearly complete lattices.
        ``"auto"`` takes spectral PCG for nearly complete lattices of at
        least ``spectral_min`` unknowns, AMG-CG above ``amg_threshold``
        unknowns, else the first of cholmod, qdldl, splu that is installed.
    ngspice_mode : {"shared", "batch"}
        How the ngspice backend runs ngspice: the PySpice shared library, or
        the ``ngspice -b`` program.
    kcl_tolerance : float
        Largest Kirchhoff-current-law residual a solution may have, relative
        to the largest branch current.
    spread_limit : float
        When the conductances of the current-carrying block span more than
        this ratio, the Kirchhoff backend solves by positive elimination
        (exact at any ratio) instead of a factorisation.
    amg_threshold : int
        Unknowns above which ``"auto"`` uses AMG-CG instead of a
        factorisation (when pyamg is installed).
    nested_dissection_min : int
        Unknowns from which CHOLMOD is given the geometric nested-dissection
        ordering of a lattice instead of AMD.
    spectral_min : int
        Unknowns from which ``"auto"`` tries spectral PCG on a nearly
        complete lattice.
    spectral_fill : float
        Spectral PCG is tried only when the unknowns hold at least this
        fraction of the sites and of the bonds of their bounding box.  Each
        missing bond adds an outlying eigenvalue for CG to resolve: a
        complete lattice converges in one or two iterations, but with 0.08 %
        of the bonds of a 300 x 301 lattice missing spectral PCG took 1.8 s
        against 0.5 s for CHOLMOD (measured on the same networks).
    spectral_maxiter : int
        Iterations of spectral PCG before it gives up and factorises.
    iterative_tol : float
        Relative residual at which AMG-CG and spectral PCG stop.

    See Also
    --------
    solve : takes ``options=``.
    conductance_history : takes ``options=``.

    Examples
    --------
    >>> from condperc.circuit import SolverOptions
    >>> SolverOptions(method="splu").replace(kcl_tolerance=1e-10).kcl_tolerance
    1e-10
    """

    method: str = "auto"
    ngspice_mode: str = "shared"
    kcl_tolerance: float = 1e-8
    spread_limit: float = SPREAD_LIMIT
    amg_threshold: int = 3_000_000
    nested_dissection_min: int = 200_000
    spectral_min: int = 1_000
    spectral_fill: float = 0.9999
    spectral_maxiter: int = 60
    iterative_tol: float = 1e-13

    def __post_init__(self):
        if self.method not in METHODS:
            raise ParameterError(f"method: must be one of {', '.join(METHODS)}, "
                                 f"got {self.method!r}")
        if self.ngspice_mode not in NGSPICE_MODES:
            raise ParameterError(f"ngspice_mode: must be one of {', '.join(NGSPICE_MODES)}, "
                                 f"got {self.ngspice_mode!r}")
        for name in ("kcl_tolerance", "iterative_tol"):
            x = getattr(self, name)
            if not (isinstance(x, (int, float)) and math.isfinite(x) and 0 < x < 1):
                raise ParameterError(f"{name}: must be a number in (0, 1), got {x!r}")
        if not (isinstance(self.spectral_fill, (int, float)) and 0 < self.spectral_fill <= 1):
            raise ParameterError(f"spectral_fill: must be a number in (0, 1], got "
                                 f"{self.spectral_fill!r}")
        if not (isinstance(self.spread_limit, (int, float)) and self.spread_limit > 1):
            raise ParameterError(f"spread_limit: must be a number > 1, got "
                                 f"{self.spread_limit!r}")
        for name in ("amg_threshold", "nested_dissection_min", "spectral_min",
                     "spectral_maxiter"):
            x = getattr(self, name)
            if isinstance(x, bool) or not isinstance(x, int) or x < 0:
                raise ParameterError(f"{name}: must be a non-negative integer, got {x!r}")

    def replace(self, **changes) -> SolverOptions:
        """A copy with some fields changed."""
        return dataclasses.replace(self, **changes)

    def __repr__(self) -> str:
        """Only the fields that differ from the defaults."""
        changed = [f"{f.name}={getattr(self, f.name)!r}" for f in dataclasses.fields(self)
                   if getattr(self, f.name) != f.default]
        return f"SolverOptions({', '.join(changed)})"


DEFAULT_OPTIONS = SolverOptions()


def resolve_options(options: SolverOptions | None, **overrides) -> SolverOptions:
    """``options`` (default :data:`DEFAULT_OPTIONS`) with the non-None ``overrides`` applied."""
    if options is None:
        options = DEFAULT_OPTIONS
    elif not isinstance(options, SolverOptions):
        raise ParameterError(f"options: expected a SolverOptions, got {type(options).__name__}")
    changes = {k: v for k, v in overrides.items() if v is not None}
    return options.replace(**changes) if changes else options


#: The bias of a solve without ``bias_voltage`` or ``Params``: the default of
#: ``Params.bias_voltage``, the bias of the etch experiment.
DEFAULT_BIAS_VOLTAGE = float(Params.__dataclass_fields__["bias_voltage"].default)

def bias_voltage_of(bias_voltage, params=None) -> float:
    """``bias_voltage`` checked, defaulting to ``params.bias_voltage``, else 0.1 V."""
    if bias_voltage is None:
        bias_voltage = getattr(params, "bias_voltage", DEFAULT_BIAS_VOLTAGE)
    try:
        v = float(bias_voltage)
    except (TypeError, ValueError):
        raise CondpercError(f"bias_voltage: expected a number of volts, got "
                            f"{bias_voltage!r}") from None
    if not math.isfinite(v) or v == 0:
        raise CondpercError(f"bias_voltage: must be finite and non-zero, got {bias_voltage!r}")
    return v
