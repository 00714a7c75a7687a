"""``solve``: one entry point over the two circuit backends."""

from __future__ import annotations

from .._deprecation import warn_deprecated
from .._errors import CondpercError
from ._kirchhoff import kirchhoff_solve
from ._network import ResistorNetwork
from ._options import SolverOptions, bias_voltage_of, resolve_options
from ._solution import CircuitSolution
from ._spice import ngspice_solve

__all__ = ["BACKENDS", "solve"]

BACKENDS = ("kirchhoff", "ngspice")

_UNSET = object()


def solve(net: ResistorNetwork, *args, backend: str = "kirchhoff", bias_voltage=None,
          options: SolverOptions | None = None, method: str | None = None,
          ngspice_mode: str | None = None, bias=_UNSET) -> CircuitSolution:
    """Solve a resistor network under a DC bias between its electrodes.

    Parameters
    ----------
    net : ResistorNetwork
    backend : {"kirchhoff", "ngspice"}
        condperc's sparse solver, or ngspice (PySpice shared library or the
        ``ngspice -b`` batch program) on a deck regenerated from ``net``.
    bias_voltage : float, optional
        Source potential in volts (default ``Params.bias_voltage``, 0.1 V,
        the bias of the etch experiment); the conductance does not depend
        on it.
    options : SolverOptions, optional
        Solver method, tolerances and thresholds (default
        ``SolverOptions()``).
    method : str, optional
        Shorthand for ``options.replace(method=...)``.
    ngspice_mode : {"shared", "batch"}, optional
        Shorthand for ``options.replace(ngspice_mode=...)``.

    Returns
    -------
    CircuitSolution

    Raises
    ------
    CondpercError
        For an unknown backend or a zero or non-finite bias.
    BackendUnavailableError
        When ngspice (or PySpice, in shared mode) is not installed, or the
        method asked for is not.
    ConvergenceError
        When the solution fails its Kirchhoff-current-law check.

    See Also
    --------
    conductance_history : G(t) over a whole etch, reusing work between times.
    kirchhoff_solve : the Kirchhoff backend alone.

    Notes
    -----
    ``solve(net, backend, bias)`` with positional options and the keyword
    ``bias=`` are the deprecated forms of condperc 0.1; they still work and
    warn.

    Examples
    --------
    A Wheatstone bridge of unit resistors (the bridge carries no current):

    >>> from condperc.circuit import ResistorNetwork, solve
    >>> net = ResistorNetwork.from_edges(
    ...     [(0, 1), (0, 2), (1, 3), (2, 3), (1, 2)], 1.0, source=0, sink=3)
    >>> sol = solve(net)
    >>> sol.conductance, sol.voltage
    (1.0, 0.1)
    """
    if args:
        if len(args) > 2:
            raise TypeError(f"solve() takes at most 3 positional arguments ({1 + len(args)} "
                            "given)")
        warn_deprecated("solve(net, backend, bias) with positional options",
                        "solve(net, backend=..., bias_voltage=...)")
        backend = args[0]
        if len(args) == 2:
            bias = args[1]
        elif bias is _UNSET and bias_voltage is None:
            bias_voltage = 1.0  # condperc 0.1 applied 1 V when no bias was given
    if bias is not _UNSET:
        if bias is not None or len(args) < 2:
            warn_deprecated("solve(bias=...)", "bias_voltage=...")
        # condperc 0.1 applied 1 V when no bias was given
        bias_voltage = 1.0 if bias is None else bias
    if not isinstance(net, ResistorNetwork):
        raise CondpercError("net: expected a condperc ResistorNetwork")
    voltage = bias_voltage_of(bias_voltage)
    opts = resolve_options(options, method=method, ngspice_mode=ngspice_mode)
    if backend == "kirchhoff":
        return kirchhoff_solve(net, bias_voltage=voltage, options=opts)
    if backend == "ngspice":
        return ngspice_solve(net, bias_voltage=voltage, ngspice_mode=opts.ngspice_mode,
                             options=opts)
    raise CondpercError(f"backend: must be one of {', '.join(BACKENDS)}, got {backend!r}")
