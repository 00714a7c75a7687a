"""The ngspice backend.  The only module of condperc that imports PySpice, lazily.

Two ways to run ngspice:

``mode="shared"``
    ngspice as a shared library through PySpice (``NgSpiceShared``).  The
    library holds one simulator per process, so PySpice hands out a single
    cached instance; condperc takes it through :func:`_shared_ngspice`,
    serialises every use with a lock (the library is not re-entrant), and
    after each run removes the circuit (``remcirc``) and destroys all plots
    (``destroy all``).  Without that, every run leaves its circuit and
    vectors in the library and the process grows without bound (measured:
    +317 MiB over 100 runs of a 40 x 40 array); with it, the resident size
    stays flat (+0 MiB over the same 100 runs; checked by
    ``tests/test_circuit_spice.py::test_shared_mode_memory_is_flat``).
    PySpice 1.5 knows ngspice up to version 34 and logs "Unsupported
    Ngspice version 39" when the instance is created; that record (and only
    that one) is filtered on PySpice's logger for the duration of the
    call that creates the instance.
``mode="batch"``
    ``ngspice -b -r out.raw deck.cir`` in a temporary directory; the raw
    file is binary, so every value comes back as the full double.

Either way the deck is regenerated from a parsed network
(:func:`condperc.circuit.deck_text`), never a user's file as is.

Accuracy: a resistor network is linear, so ngspice's Newton iteration
converges in its first step and the answer is its sparse LU solution;
``reltol`` and ``vntol`` only decide when ngspice stops iterating, and
``gmin`` is added only across nonlinear junctions (there are none).
Measured on a 30 x 30 percolating array with log-normal junctions
(sigma of ln R = 2): the two backends differ by 3.7e-13 relative, the
same to the last digit with ``gmin`` = 1e-9 or 1e-15, ``reltol`` = 0.1 or
1e-12 and ``gshunt`` = 1e-12; only ``rshunt`` (a resistor from every node
to ground; 1e9 ohm gives 2.7e-4) changes the answer.  condperc's decks set
no options.  Values come back as full doubles (binary raw file, or the
shared library's vectors), not the 6 digits ngspice prints.
"""

from __future__ import annotations

import logging
import shutil
import subprocess
import tempfile
import threading
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from .._deprecation import TupleCompat, warn_deprecated
from .._errors import BackendUnavailableError, CondpercError, ConvergenceError
from ..units import format_si
from ._netlist import _live_nodes, _node_names, deck_text, transient_deck_text
from ._network import ResistorNetwork, _default_params
from ._options import DEFAULT_OPTIONS, NGSPICE_MODES, SolverOptions, bias_voltage_of
from ._solution import CircuitSolution, kcl_check

__all__ = ["MODES", "TransientCurrent", "ngspice_available", "ngspice_solve",
           "ngspice_transient", "run_deck"]

MODES = NGSPICE_MODES

_INSTALL = ("install ngspice (Debian: apt-get install ngspice libngspice0-dev) "
            "and PySpice (pip install 'condperc[spice]')")
_LOCK = threading.Lock()


_UNSET = object()


def ngspice_available(ngspice_mode: str = "shared", *, mode=_UNSET) -> bool:
    """Whether ngspice can be run in ``ngspice_mode`` here.

    Parameters
    ----------
    ngspice_mode : {"shared", "batch"}
        The PySpice shared library, or the ``ngspice -b`` program.
    mode : str
        Deprecated name of ``ngspice_mode``.

    Returns
    -------
    bool

    Raises
    ------
    CondpercError
        Never: a missing program or library is ``False``.

    See Also
    --------
    solve : ``backend="ngspice"`` runs ngspice.

    Examples
    --------
    >>> from condperc.circuit import ngspice_available
    >>> isinstance(ngspice_available("batch"), bool)
    True
    """
    if mode is not _UNSET:
        warn_deprecated("ngspice_available(mode=...)", "ngspice_mode=...")
        ngspice_mode = mode
    if ngspice_mode == "batch":
        return shutil.which("ngspice") is not None
    try:
        _shared_ngspice()
    except BackendUnavailableError:
        return False
    return True


class _DropVersionWarning(logging.Filter):
    """Drop PySpice's "Unsupported Ngspice version N" record, and nothing else."""

    def filter(self, record: logging.LogRecord) -> bool:
        return not record.getMessage().startswith("Unsupported Ngspice version")


def _shared_ngspice():
    """PySpice's one ngspice instance of this process."""
    try:
        from PySpice.Spice.NgSpice.Shared import NgSpiceShared  # optional: the spice extra
    except ImportError:
        raise BackendUnavailableError(f"the ngspice backend needs PySpice: {_INSTALL}") from None
    logger = logging.getLogger("PySpice.Spice.NgSpice.Shared.NgSpiceShared")
    drop = _DropVersionWarning()
    logger.addFilter(drop)
    try:
        return NgSpiceShared.new_instance()
    except (OSError, NameError) as exc:
        raise BackendUnavailableError(
            f"cannot load the ngspice shared library ({exc}): {_INSTALL}") from None
    finally:
        logger.removeFilter(drop)


def _run_shared(text: str) -> dict[str, np.ndarray]:
    """Run ``text`` in the shared library, in a helper thread, waited for here.

    The library's ``run`` blocks in C, where Python cannot act on Ctrl-C
    until ngspice returns (10 minutes on a large transient deck).  Waiting
    for the helper thread is a Python loop, so KeyboardInterrupt comes at
    once; the helper finishes ngspice's run on its own, cleans the library
    and releases the lock, and its result is dropped.
    """
    ng = _shared_ngspice()
    box: dict = {}

    def work():
        try:
            box["vectors"] = _run_shared_locked(ng, text)
        except BaseException as exc:  # handed to the waiting thread
            box["error"] = exc

    helper = threading.Thread(target=work, name="condperc-ngspice", daemon=True)
    helper.start()
    while helper.is_alive():
        helper.join(0.1)
    if "error" in box:
        raise box["error"]
    return box["vectors"]


def _run_shared_locked(ng, text: str) -> dict[str, np.ndarray]:
    from PySpice.Spice.NgSpice.Shared import NgSpiceCircuitError  # optional, as above

    with _LOCK:
        try:
            try:
                ng.load_circuit(text)
            except NgSpiceCircuitError:
                raise ConvergenceError("ngspice refused the deck: "
                                       + " ".join(ng.stdout.split()[-12:])) from None
            ng.run()
            plot = ng.last_plot
            if plot == "const":
                raise ConvergenceError("ngspice produced no results: "
                                       + " ".join(ng.stderr.split()[-12:]))
            vectors = ng.plot(None, plot)
            out = {}
            for name, vec in vectors.items():
                key = name.lower()
                if key.endswith("#branch"):
                    key = f"i({key[:-7]})"
                out[key] = np.array(vec.to_waveform(), dtype=np.float64).ravel()
            return out
        finally:
            ng.remove_circuit()
            ng.destroy()


def _read_raw(path: Path) -> dict[str, np.ndarray]:
    """Vectors of a binary ngspice raw file (one real plot)."""
    data = path.read_bytes()
    mark = data.find(b"Binary:\n")
    if mark < 0:
        raise ConvergenceError(f"ngspice raw file {path.name} has no binary data")
    header = data[:mark].decode("latin-1").splitlines()
    n_vars = n_points = None
    names: list[str] = []
    in_vars = False
    for line in header:
        if line.startswith("No. Variables:"):
            n_vars = int(line.split(":")[1])
        elif line.startswith("No. Points:"):
            n_points = int(line.split(":")[1])
        elif line.startswith("Flags:") and "complex" in line:
            raise ConvergenceError("complex raw data is not expected here")
        elif line.startswith("Variables:"):
            in_vars = True
        elif in_vars and line.strip():
            names.append(line.split()[1].lower())
    if n_vars is None or n_points is None or len(names) != n_vars:
        raise ConvergenceError(f"ngspice raw file {path.name} has a malformed header")
    values = np.frombuffer(data, dtype="<f8", count=n_vars * n_points, offset=mark + 8)
    values = values.reshape(n_points, n_vars)
    return {name: values[:, k].copy() for k, name in enumerate(names)}


def _run_batch(text: str, timeout: float | None) -> dict[str, np.ndarray]:
    exe = shutil.which("ngspice")
    if exe is None:
        raise BackendUnavailableError(f"the ngspice batch mode needs the ngspice program: "
                                      f"{_INSTALL}")
    with tempfile.TemporaryDirectory(prefix="condperc-ngspice-") as tmp:
        deck, raw = Path(tmp, "deck.cir"), Path(tmp, "out.raw")
        deck.write_text(text, encoding="utf-8")
        try:
            proc = subprocess.run([exe, "-b", "-r", str(raw), str(deck)], cwd=tmp,
                                  capture_output=True, text=True, timeout=timeout,
                                  stdin=subprocess.DEVNULL, check=False)
        except subprocess.TimeoutExpired:
            raise ConvergenceError(f"ngspice did not finish within {timeout} s") from None
        if proc.returncode != 0 or not raw.exists():
            tail = " ".join((proc.stderr or proc.stdout).split()[-12:])
            raise ConvergenceError(f"ngspice failed (exit {proc.returncode}): {tail}")
        return _read_raw(raw)


def run_deck(text: str, *, mode: str = "shared",
             timeout: float | None = None) -> dict[str, np.ndarray]:
    """Run deck text (generated by condperc) in ngspice; its vectors by lower-case name.

    Node voltages are ``"v(name)"`` and source currents ``"i(name)"``.
    """
    if mode == "shared":
        return _run_shared(text)
    if mode == "batch":
        return _run_batch(text, timeout)
    raise CondpercError(f"ngspice mode: must be one of {', '.join(MODES)}, got {mode!r}")


def _voltage(vectors: dict[str, np.ndarray], name: str) -> float:
    key = f"v({name})"
    if key not in vectors:
        key = name  # PySpice's shared plots name node vectors by the bare node
    return float(vectors[key][-1])


def _joined(net: ResistorNetwork) -> bool:
    """Whether some path of resistors joins the electrodes."""
    n = net.n_nodes
    adj = coo_matrix((np.ones(net.n_resistors), (net.edges[:, 0], net.edges[:, 1])),
                     shape=(n, n))
    _, lab = connected_components(adj, directed=False)
    return bool(lab[net.source] == lab[net.sink])


def ngspice_solve(net: ResistorNetwork, *, bias_voltage: float | None = None,
                  ngspice_mode: str = "shared",
                  options: SolverOptions = DEFAULT_OPTIONS) -> CircuitSolution:
    """Solve ``net`` with ngspice on a deck regenerated from it.

    Returns a :class:`CircuitSolution` with ``backend="ngspice"``; nodes
    joined to neither electrode (left out of the deck) get NaN potentials,
    and the conductance is exactly 0 when no path joins the electrodes.
    """
    voltage = bias_voltage_of(bias_voltage)
    mode = ngspice_mode
    text = deck_text(net, bias=voltage, comments=False)
    vectors = run_deck(text, mode=mode)
    names = _node_names(net)
    live = _live_nodes(net)
    phi = np.full(net.n_nodes, np.nan)
    for k in np.flatnonzero(live):
        phi[k] = 0.0 if names[k] == "0" else _voltage(vectors, names[k])
    if "i(vbias)" not in vectors:
        raise ConvergenceError("ngspice returned no current for vbias")
    delivered = 0.0 - float(vectors["i(vbias)"][-1])  # 0.0 - x: no -0.0
    if not _joined(net):
        delivered = 0.0  # ngspice reports round-off (e.g. -7.3e-16 A) for an open circuit
    currents, _, residual, _ = kcl_check(net, phi, voltage, tolerance=options.kcl_tolerance)
    n_unknowns = int(np.count_nonzero(live)) - 1
    return CircuitSolution(delivered / voltage, delivered, voltage, phi, currents, residual,
                           "ngspice", f"ngspice-{mode}", n_unknowns)


@dataclass(frozen=True, eq=False)
class TransientCurrent(TupleCompat):
    """I(t) of a whole etch from one ngspice transient run.

    Attributes
    ----------
    times : ndarray of float64
        Snapshot etch times (etch-time units).
    current : ndarray of float64
        Current (A) the bias source delivers at each time.
    bias_voltage : float
        The bias (V).
    ngspice_mode : str
        ``"shared"`` or ``"batch"``.

    See Also
    --------
    ngspice_transient : makes one.
    ConductanceCurve : the same curve from the Kirchhoff solver.

    Examples
    --------
    >>> import numpy as np
    >>> from condperc.circuit import TransientCurrent
    >>> tr = TransientCurrent(np.array([1.0, 2.0]), np.array([0.0, 5e-4]), 0.1, "batch")
    >>> tr.conductance.tolist()
    [0.0, 0.005]
    """

    times: np.ndarray
    current: np.ndarray
    bias_voltage: float
    ngspice_mode: str

    _tuple_fields = ("times", "current")
    _tuple_origin = "ngspice_transient()"

    @property
    def conductance(self) -> np.ndarray:
        """G(t) = I(t) / V (S)."""
        return self.current / self.bias_voltage

    def __repr__(self) -> str:
        last = format_si(float(self.current[-1]), "A") if self.current.size else "-"
        return (f"TransientCurrent({self.times.size} times, I(t_last) = {last} at "
                f"{format_si(self.bias_voltage, 'V')}, ngspice-{self.ngspice_mode})")


    def to_dataframe(self):
        """A :class:`pandas.DataFrame` indexed by ``time``: current (A), conductance (S)."""
        import pandas as pd  # heavy (0.4 s): loaded by the first table, not with condperc

        return pd.DataFrame({"current_A": self.current, "conductance_S": self.conductance},
                            index=pd.Index(self.times, name="time"))


def ngspice_transient(history, *args, params=None, times=None, ngspice_mode: str = "shared",
                      bias_voltage: float | None = None, rng=None, mode=_UNSET,
                      bias=_UNSET) -> TransientCurrent:
    """I(t) of a whole etch from one ngspice transient run.

    Parameters
    ----------
    history : ContactHistory
    params : Params, optional
        Electrical parameters (default ``history.params``, else the paper
        preset).
    times : array_like, optional
        Snapshot times (default the history's snapshots, else every contact
        formation time).
    ngspice_mode : {"shared", "batch"}
    bias_voltage : float, optional
        Default ``params.bias_voltage``.
    rng : int or numpy.random.Generator, optional
        Seed of the contact-resistance draws.

    Returns
    -------
    TransientCurrent
        The current at each snapshot time, read at the time points ngspice
        computes exactly there (the clock's PWL corners).

    Raises
    ------
    BackendUnavailableError
        When ngspice (or PySpice in shared mode) is not installed.
    ConvergenceError
        When ngspice fails or skips a snapshot time.

    See Also
    --------
    conductance_history : the same curve from the Kirchhoff solver.

    Notes
    -----
    ``ngspice_transient(history, params, times)`` with positional options,
    ``mode=``, ``bias=`` and unpacking the result as a tuple are the
    deprecated forms of condperc 0.1.

    Examples
    --------
    >>> import condperc
    >>> from condperc.circuit import ngspice_available, ngspice_transient
    >>> hist = condperc.ContactHistory(1, 3, condperc.Contacts([0, 1], [1, 2], [1.0, 2.0]))
    >>> p = condperc.preset("paper", rows=1, cols=3, electrode_resistance=0.0,
    ...                     wire_resistance=False)
    >>> if ngspice_available("batch"):  # two 100-ohm contacts in series at 0.1 V from t = 2
    ...     tr = ngspice_transient(hist, params=p, times=[1.0, 2.0], ngspice_mode="batch")
    ...     print(abs(tr.current[0]) < 1e-9, abs(tr.current[1] / 5e-4 - 1) < 1e-6)
    ... else:
    ...     print(True, True)
    True True
    """
    if args:
        if len(args) > 2:
            raise TypeError("ngspice_transient() takes at most 3 positional arguments")
        warn_deprecated("ngspice_transient(history, params, times) with positional options",
                        "ngspice_transient(history, params=..., times=...)")
        params = args[0]
        if len(args) == 2:
            times = args[1]
    if mode is not _UNSET:
        warn_deprecated("ngspice_transient(mode=...)", "ngspice_mode=...")
        ngspice_mode = mode
    if bias is not _UNSET:
        warn_deprecated("ngspice_transient(bias=...)", "bias_voltage=...")
        bias_voltage = bias
    text, snap, offset = transient_deck_text(history, params, times=times, bias=bias_voltage,
                                             rng=rng)
    v = bias_voltage_of(bias_voltage, _default_params(history, params))
    vectors = run_deck(text, mode=ngspice_mode)
    time = vectors.get("time")
    if time is None:
        raise ConvergenceError("ngspice returned no time vector")
    current = 0.0 - vectors["i(vbias)"]
    target = snap + offset
    idx = np.searchsorted(time, target)
    idx = np.clip(idx, 0, time.size - 1)
    prev = np.clip(idx - 1, 0, time.size - 1)
    idx = np.where(np.abs(time[prev] - target) < np.abs(time[idx] - target), prev, idx)
    if np.any(np.abs(time[idx] - target) > 1e-9 * max(1.0, float(np.abs(target).max()))):
        raise ConvergenceError("ngspice did not compute a time point at every snapshot time")
    # the last point computed at a snapshot time holds the state at that time
    out = np.empty(target.size)
    for q, (i, t) in enumerate(zip(idx, time[idx], strict=True)):
        j = i
        while j + 1 < time.size and time[j + 1] == t:
            j += 1
        out[q] = current[j]
    return TransientCurrent(snap, out, v, ngspice_mode)
