"""Resistor networks, and how a contact history becomes one.

A :class:`ResistorNetwork` is plain data: node pairs, their conductances in
siemens and the two electrode nodes.  :func:`build_network` turns the
contacts of a :class:`~condperc.ContactHistory` present at etch time ``t``
into such a network, following the electrical model of the design notes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree
from scipy.special import ndtri

from .._deprecation import TupleCompat
from .._errors import CondpercError, ParameterError
from .._history import ContactHistory
from .._params import preset
from ..conduction import (
    adhesive_contact,
    mayadas_shatzkes_resistivity,
    simmons_pair_conductance,
)

__all__ = ["ResistorNetwork", "build_network", "contact_resistance_quantiles",
           "contact_resistances", "wire_resistivity"]


def _readonly(a: np.ndarray) -> np.ndarray:
    a = np.ascontiguousarray(a)
    a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False)
class ResistorNetwork:
    """A network of resistors between two electrode nodes.

    Build one with :meth:`from_edges` or :func:`build_network`.

    Attributes
    ----------
    n_nodes : int
        Number of nodes; nodes are ``0 .. n_nodes - 1``.
    edges : ndarray of int64, shape (M, 2)
        The two nodes of each resistor (parallel resistors and any node
        order are allowed; self-loops are not).
    conductance : ndarray of float64, shape (M,)
        Conductance of each resistor in siemens, finite and positive.
    source, sink : int
        The electrode nodes.  A bias ``V`` puts ``source`` at potential
        ``V`` and ``sink`` at 0.
    wire : ndarray of int64, shape (n_nodes, 2), or None
        ``(row, col)`` of the wire each node stands for, ``(-1, -1)`` for
        electrode and other non-wire nodes.  Used for netlist comments and,
        as coordinates, for the nested-dissection ordering of the solver.
    node_of_wire : ndarray of int64, shape (rows * cols,), or None
        The node that carries each wire's potential.  It is the wire's own
        node except for wires merged into an electrode (zero electrode
        resistance), whose node is that electrode.

    See Also
    --------
    build_network : the network of a contact history at one etch time.
    solve : its conductance, potentials and currents.

    Examples
    --------
    Two unit resistors in series between nodes 0 and 2:

    >>> from condperc.circuit import ResistorNetwork
    >>> net = ResistorNetwork.from_edges([(0, 1), (1, 2)], 1.0, source=0, sink=2)
    >>> net.n_nodes, net.n_resistors
    (3, 2)
    """

    n_nodes: int
    edges: np.ndarray
    conductance: np.ndarray
    source: int
    sink: int
    wire: np.ndarray | None = None
    node_of_wire: np.ndarray | None = None

    def __post_init__(self):
        n = self.n_nodes
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 2:
            raise CondpercError(f"n_nodes: must be an integer >= 2, got {n!r}")
        object.__setattr__(self, "n_nodes", int(n))
        edges = np.asarray(self.edges)
        if edges.size == 0:
            edges = np.empty((0, 2), np.int64)
        if edges.ndim != 2 or edges.shape[1] != 2:
            raise CondpercError(f"edges: expected shape (M, 2), got {edges.shape}")
        if not np.issubdtype(edges.dtype, np.integer):
            raise CondpercError("edges: node indices must be integers")
        edges = edges.astype(np.int64)
        g = np.asarray(self.conductance, dtype=np.float64).ravel()
        if g.size != edges.shape[0]:
            raise CondpercError(
                f"conductance: expected {edges.shape[0]} values (one per edge), got {g.size}"
            )
        if edges.size and (edges.min() < 0 or edges.max() >= n):
            raise CondpercError(f"edges: node indices must lie in [0, {n - 1}]")
        if np.any(edges[:, 0] == edges[:, 1]):
            k = int(np.flatnonzero(edges[:, 0] == edges[:, 1])[0])
            raise CondpercError(f"edges: resistor {k} connects node {edges[k, 0]} to itself")
        bad = ~(np.isfinite(g) & (g > 0))
        if np.any(bad):
            k = int(np.flatnonzero(bad)[0])
            raise CondpercError(
                f"conductance: resistor {k} has conductance {g[k]!r}; "
                "must be finite and positive"
            )
        for name in ("source", "sink"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or not 0 <= v < n:
                raise CondpercError(f"{name}: must be a node in [0, {n - 1}], got {v!r}")
            object.__setattr__(self, name, int(v))
        if self.source == self.sink:
            raise CondpercError("source and sink: must be different nodes")
        object.__setattr__(self, "edges", _readonly(edges))
        object.__setattr__(self, "conductance", _readonly(g))
        if self.wire is not None:
            w = np.asarray(self.wire, dtype=np.int64)
            if w.shape != (n, 2):
                raise CondpercError(f"wire: expected shape ({n}, 2), got {w.shape}")
            object.__setattr__(self, "wire", _readonly(w))
        if self.node_of_wire is not None:
            object.__setattr__(
                self, "node_of_wire", _readonly(np.asarray(self.node_of_wire, np.int64).ravel())
            )

    @classmethod
    def from_edges(cls, edges, conductance, source: int, sink: int,
                   n_nodes: int | None = None) -> ResistorNetwork:
        """A network from node pairs and their conductances.

        Parameters
        ----------
        edges : array_like of int, shape (M, 2)
            Node pairs.
        conductance : float or array_like of float, shape (M,)
            Conductances in siemens; a scalar applies to every resistor.
        source, sink : int
            Electrode nodes.
        n_nodes : int, optional
            Number of nodes; default one more than the largest index used.

        Raises
        ------
        CondpercError
            For malformed arrays, self-loops, or non-positive or non-finite
            conductances.

        Examples
        --------
        >>> from condperc.circuit import ResistorNetwork, solve
        >>> net = ResistorNetwork.from_edges([(0, 1), (1, 2)], [1.0, 1.0], 0, 2)
        >>> solve(net).conductance
        0.5
        """
        e = np.asarray(edges)
        if e.size == 0:
            e = np.empty((0, 2), np.int64)
        g = np.asarray(conductance, dtype=np.float64)
        if g.ndim == 0:
            g = np.full(e.shape[0] if e.ndim == 2 else 0, float(g))
        if n_nodes is None:
            n_nodes = int(max(int(e.max()) if e.size else -1, int(source), int(sink))) + 1
        return cls(n_nodes, e, g, source, sink)

    @property
    def n_resistors(self) -> int:
        return int(self.edges.shape[0])

    def wire_potentials(self, potentials: np.ndarray) -> np.ndarray:
        """The potential of every wire, ``potentials[node_of_wire]``."""
        if self.node_of_wire is None:
            raise CondpercError("this network has no wire mapping")
        return np.asarray(potentials)[self.node_of_wire]


# -- from a contact history ----------------------------------------------

def _default_params(history, params):
    if params is not None:
        return params
    p = getattr(history, "params", None)
    if p is not None:
        return p
    return preset("paper")


def contact_resistances(history: ContactHistory, params=None, *, rng=None) -> np.ndarray:
    """The resistance (ohm) of every contact of ``history``, in contact order.

    Parameters
    ----------
    history : ContactHistory
        Its contacts, sorted by formation time.
    params : Params, optional
        ``contact_resistance_model`` picks the model:

        ``"fixed"``
            every contact is ``contact_resistance``;
        ``"lognormal"``
            ``R = contact_resistance * exp(sigma Z)``, ``Z`` standard
            normal, ``sigma = contact_resistance_sigma`` (so
            ``contact_resistance`` is the median);
        ``"two_population"``
            a fraction ``poor_contact_fraction`` of the contacts are poor
            junctions of ``poor_contact_resistance``, the others
            ``contact_resistance``.

        With ``junction="physical"`` every contact has the resistance of
        :func:`condperc.conduction.adhesive_contact` (the same for all:
        every junction has the same radius, metal and adhesion) and nothing
        is drawn.
    rng : int or numpy.random.Generator, optional
        Seed of the draws.  One value is drawn per contact of the whole
        history, in contact order, so a contact keeps its resistance at
        every etch time and G(t) stays monotone.

    Returns
    -------
    ndarray of float64, shape (len(history.contacts),)

    Raises
    ------
    ParameterError
        For an unknown ``contact_resistance_model``.

    See Also
    --------
    contact_resistance_quantiles : the distribution these are drawn from.
    build_network : takes them as ``resistances=`` for many times.

    Examples
    --------
    >>> import condperc
    >>> from condperc.circuit import contact_resistances
    >>> hist = condperc.ContactHistory(1, 3, condperc.Contacts([0, 1], [1, 2], [1.0, 2.0]))
    >>> contact_resistances(hist, condperc.preset("paper", rows=1, cols=3))  # "fixed": 100 ohm
    array([100., 100.])
    """
    params = _default_params(history, params)
    m = len(history.contacts)
    if getattr(params, "junction", "specified") == "physical":
        return np.full(m, adhesive_contact(params).resistance)
    model = params.contact_resistance_model
    r0 = float(params.contact_resistance)
    if model == "fixed":
        return np.full(m, r0)
    gen = np.random.default_rng(rng)
    if model == "lognormal":
        return r0 * np.exp(params.contact_resistance_sigma * gen.standard_normal(m))
    if model == "two_population":
        poor = gen.random(m) < params.poor_contact_fraction
        return np.where(poor, float(params.poor_contact_resistance), r0)
    raise ParameterError(f"contact_resistance_model: unknown model {model!r}")  # pragma: no cover


def contact_resistance_quantiles(params, q=(0.05, 0.5, 0.95)) -> np.ndarray:
    """Quantiles (ohm) of the per-contact resistance that ``params`` draws from.

    The distribution itself, not a sample: ``"physical"`` and ``"fixed"``
    give one value for every contact; ``"lognormal"`` ``R exp(sigma
    Phi^-1(q))``; ``"two_population"`` the lower of the two resistances for
    ``q`` below its population's fraction, else the higher.

    Parameters
    ----------
    params : Params
        The contact-resistance model (``contact_resistance_model`` and its
        parameters, or ``junction="physical"``).
    q : sequence of float
        Quantiles in (0, 1).

    Returns
    -------
    ndarray of float64, shape (len(q),)
        Resistance (ohm) at each quantile.

    Raises
    ------
    ParameterError
        For an unknown ``contact_resistance_model``.

    See Also
    --------
    contact_resistances : one draw per contact of a history.

    Examples
    --------
    The median of the log-normal model is ``contact_resistance``:

    >>> import condperc
    >>> from condperc.circuit import contact_resistance_quantiles
    >>> p = condperc.preset("paper", contact_resistance_model="lognormal")
    >>> contact_resistance_quantiles(p, q=(0.5,))
    array([100.])
    """
    q = np.asarray(q, dtype=np.float64)
    if np.any((q < 0) | (q > 1)):
        raise CondpercError("q: quantiles must lie in [0, 1]")
    if params.junction == "physical":
        return np.full(q.shape, adhesive_contact(params).resistance)
    r0 = float(params.contact_resistance)
    model = params.contact_resistance_model
    if model == "fixed":
        return np.full(q.shape, r0)
    if model == "lognormal":
        with np.errstate(over="ignore"):
            return r0 * np.exp(params.contact_resistance_sigma * ndtri(q))
    f, r_poor = float(params.poor_contact_fraction), float(params.poor_contact_resistance)
    (r_lo, f_lo), r_hi = ((r0, 1.0 - f), r_poor) if r0 <= r_poor else ((r_poor, f), r0)
    return np.where(q < f_lo, r_lo, r_hi)


def wire_resistivity(params) -> float:
    """Resistivity (ohm m) of the wires: bulk, or with the Mayadas-Shatzkes size effect.

    With ``size_effect="mayadas_shatzkes"`` the grains are ``grain_size``
    large (0: the wire diameter ``2 R``, as in wires electrodeposited in a
    template), see :func:`condperc.conduction.mayadas_shatzkes_resistivity`.

    Parameters
    ----------
    params : Params
        The metal (``resistivity``), ``radius``, ``size_effect`` and
        ``grain_size``.

    Returns
    -------
    float
        Resistivity in ohm m.

    Raises
    ------
    ParameterError
        From :func:`condperc.conduction.mayadas_shatzkes_resistivity`, for
        a grain size or specularity it cannot use (``Params`` validates
        them first).

    See Also
    --------
    condperc.conduction.mayadas_shatzkes_resistivity : the size effect.
    build_network : uses it for the edge wires' resistance.

    Examples
    --------
    >>> import condperc
    >>> from condperc.circuit import wire_resistivity
    >>> f"{wire_resistivity(condperc.preset('paper')):.4g} ohm m"
    '4.126e-08 ohm m'
    """
    rho = float(params.wire_resistivity)
    if getattr(params, "size_effect", "none") != "mayadas_shatzkes":
        return rho
    grain = params.grain_size or 2.0 * params.radius
    return float(mayadas_shatzkes_resistivity(rho, params.electron_mean_free_path, grain,
                                              params.grain_boundary_reflection))


def _wire_resistance(history, params, t) -> np.ndarray:
    """Resistance of each wire's exposed length, rho L_k(t) / (pi R^2)."""
    lengths = None
    if hasattr(history, "exposed_lengths"):
        lengths = np.asarray(history.exposed_lengths(t), dtype=np.float64).ravel()
    if lengths is None or lengths.size != history.n_wires:
        lengths = np.full(history.n_wires, params.v0 * float(t))
    # before the etch starts (t < 0) nothing is exposed
    lengths = np.maximum(lengths, 0.0)
    return wire_resistivity(params) * lengths / (math.pi * params.radius**2)


@dataclass(frozen=True, repr=False)
class TunnelPairs(TupleCompat):
    """Open pairs of tips close enough to tunnel, as :func:`tunnel_pairs` gives them.

    Attributes
    ----------
    pairs : ndarray of int64, shape (K, 2)
        The two wires of each open pair.
    conductance : ndarray of float64, shape (K,)
        Its tunnelling conductance (S).

    See Also
    --------
    tunnel_pairs : Finds them.

    Examples
    --------
    >>> import numpy as np
    >>> TunnelPairs(np.array([[0, 1]]), np.array([2e-9]))
    TunnelPairs(1 pair, 2e-09 S in all)
    """

    pairs: np.ndarray
    conductance: np.ndarray

    _tuple_fields = ("pairs", "conductance")
    _tuple_origin = "tunnel_pairs()"

    def __repr__(self) -> str:
        k = len(self.pairs)
        return (f"TunnelPairs({k} pair{'s' if k != 1 else ''}, "
                f"{float(np.sum(self.conductance)):.3g} S in all)")



def tunnel_pairs(history, t, params) -> TunnelPairs:
    """Open pairs of tips closer than ``tunnelling_cutoff`` at ``t``, and their conductance.

    Gaps come from the tip positions of the latest snapshot at or before
    ``t`` (a history without tip positions has none); pairs in contact at
    ``t`` are left out; a gap is floored at ``contact_distance``.  The
    conductance is :func:`condperc.conduction.simmons_pair_conductance`.

    Parameters
    ----------
    history : ContactHistory
        With ``tip_positions`` and snapshot ``times`` (an etch run).
    t : float
        Etch time.
    params : Params
        ``radius``, ``contact_distance``, ``tunnelling_cutoff`` and
        ``barrier_height``.

    Returns
    -------
    TunnelPairs
        ``.pairs`` (K, 2) and their ``.conductance`` (K,) in S (unpacking
        it as ``pairs, conductance`` works for one release, with a warning).

    Raises
    ------
    CondpercError
        Never for the inputs :func:`build_network` accepts (it checks the
        history and calls this); a history without tip positions has no
        pairs.

    See Also
    --------
    build_network : adds these pairs with ``tunnelling=True``.

    Examples
    --------
    A history without tip positions has no tunnelling pairs:

    >>> import condperc
    >>> from condperc.circuit import tunnel_pairs
    >>> hist = condperc.ContactHistory(1, 3, condperc.Contacts([0], [1], [1.0]))
    >>> found = tunnel_pairs(hist, 1.0, condperc.preset("paper", rows=1, cols=3))
    >>> found.pairs.shape, found.conductance.size
    ((0, 2), 0)
    """
    none = TunnelPairs(np.empty((0, 2), np.int64), np.empty(0))
    times = np.asarray(getattr(history, "times", ()), dtype=np.float64)
    if not hasattr(history, "tip_positions") or times.size == 0:
        return none
    k = int(np.searchsorted(times, float(t), side="right")) - 1
    if k < 0:
        return none
    tips = np.asarray(history.tip_positions(times[k]), dtype=np.float64)
    diameter = 2.0 * params.radius
    pairs = cKDTree(tips).query_pairs(diameter + params.tunnelling_cutoff, output_type="ndarray")
    if pairs.size == 0:
        return none
    gap = np.linalg.norm(tips[pairs[:, 0]] - tips[pairs[:, 1]], axis=1) - diameter
    m = history.contacts.count_at(t)
    n = history.n_wires
    touching = set((np.minimum(history.contacts.i[:m], history.contacts.j[:m]) * n
                    + np.maximum(history.contacts.i[:m], history.contacts.j[:m])).tolist())
    key = np.minimum(pairs[:, 0], pairs[:, 1]) * n + np.maximum(pairs[:, 0], pairs[:, 1])
    keep = (gap < params.tunnelling_cutoff) & ~np.isin(key, list(touching))
    pairs, gap = pairs[keep].astype(np.int64), np.maximum(gap[keep], params.contact_distance)
    return TunnelPairs(pairs, simmons_pair_conductance(gap, params.radius, params.barrier_height))


def build_network(history: ContactHistory, t: float, params=None, *, rng=None,
                  resistances: np.ndarray | None = None) -> ResistorNetwork:
    """The resistor network of the contacts present at etch time ``t``.

    Parameters
    ----------
    history : ContactHistory
        Any contact history (an ``EtchRun`` from the mechanics, a random
        bond history, ...).  It must not be periodic: the electrodes sit on
        the first and the last column.
    t : float
        Etch time; contacts with ``t_on <= t`` are present.
    params : Params, optional
        Electrical parameters; default ``history.params`` when the history
        has them, else ``condperc.preset("paper")``.
    rng : int or numpy.random.Generator, optional
        Seed of the contact-resistance draws (see
        :func:`contact_resistances`); ignored for the ``"fixed"`` model.
    resistances : ndarray, optional
        Resistance of every contact of the history, as returned by
        :func:`contact_resistances`; lets callers draw them once for many
        times.

    Returns
    -------
    ResistorNetwork
        Node ``r * cols + c`` is wire ``(r, c)``; node ``rows * cols`` is
        the source electrode (touching column 0) and ``rows * cols + 1`` the
        sink electrode (touching column ``cols - 1``).

    Raises
    ------
    CondpercError
        For a periodic history, or a one-column array.

    Notes
    -----
    The electrical model:

    * Each contact is one resistor of its contact resistance.
    * Each wire of column 0 is joined to the source, and each wire of
      column ``cols - 1`` to the sink, through ``electrode_resistance``.
      When that is 0 (and there is no wire resistance) those wires are
      merged into their electrode node: their nodes stay in the network
      without resistors, and ``node_of_wire`` points them at the electrode.
    * With ``wire_resistance=True`` (the default), the electrodes touch the edge wires
      where they leave the template and the contacts are at the tips, so a
      current between an electrode and a contact runs along the exposed
      length ``L_k(t)`` of an edge wire: ``rho L_k(t) / (pi R^2)`` is added
      in series with the electrode resistance.  Current between two
      contacts of one tip does not run along the wire, so inner wires add
      nothing.  ``L_k(t)`` is ``history.exposed_lengths(t)`` when the
      history has it, else ``v0 t`` for every wire; ``rho`` is
      :func:`wire_resistivity` (bulk, or with the size effect).

    * With ``tunnelling=True``, each open pair of tips closer than
      ``tunnelling_cutoff`` adds its Simmons conductance
      (:func:`tunnel_pairs`), after the electrode links.
    * ``background_conductance`` > 0 adds one resistor between the two
      electrodes, after the electrode links.

    Every element is a positive conductance and contacts are only ever
    added, so without wire resistance G(t) never decreases (Rayleigh
    monotonicity).  With it the edge wires' resistance grows with their
    exposed length, so G(t) may fall slowly between new contacts.

    Complexity: O(M) for M contacts.

    See Also
    --------
    solve : the network's conductance.
    conductance_history : G at many times, reusing work between them.
    write_netlist : the network as a SPICE deck.

    Examples
    --------
    A row of three wires, touching 0-1 from t = 1 and 1-2 from t = 2, the edge
    columns merged into the electrodes (zero electrode resistance):

    >>> import condperc
    >>> from condperc.circuit import build_network
    >>> hist = condperc.ContactHistory(1, 3, condperc.Contacts([0, 1], [1, 2], [1.0, 2.0]))
    >>> p = condperc.preset("paper", rows=1, cols=3, electrode_resistance=0.0,
    ...                     wire_resistance=False)
    >>> build_network(hist, 2.0, p).edges.tolist()  # source 3 - wire 1 - sink 4
    [[3, 1], [1, 4]]
    """
    if not isinstance(history, ContactHistory):
        raise CondpercError("history: expected a condperc ContactHistory")
    if history.boundary == "periodic":
        raise CondpercError(
            "history: a periodic array has no edges for the electrodes; "
            "build networks from a rigid or free boundary"
        )
    if history.cols < 2:
        raise CondpercError("history: the electrodes need at least two columns")
    t = float(t)
    if not math.isfinite(t):
        raise CondpercError(f"t: must be finite, got {t!r}")
    params = _default_params(history, params)
    rows, cols = history.rows, history.cols
    n_wires = rows * cols
    source, sink = n_wires, n_wires + 1
    m = history.contacts.count_at(t)
    if resistances is None:
        resistances = contact_resistances(history, params, rng=rng)
    resistances = np.asarray(resistances, dtype=np.float64)
    if resistances.size != len(history.contacts):
        raise CondpercError(
            f"resistances: expected one per contact ({len(history.contacts)}), "
            f"got {resistances.size}"
        )
    ci = np.asarray(history.contacts.i[:m])
    cj = np.asarray(history.contacts.j[:m])
    g_contact = 1.0 / resistances[:m]

    left = np.arange(rows, dtype=np.int64) * cols
    right = left + cols - 1
    r_el = np.full(rows, float(params.electrode_resistance))
    r_left, r_right = r_el, r_el.copy()
    if params.wire_resistance:
        rw = _wire_resistance(history, params, t)
        r_left = r_left + rw[left]
        r_right = r_right + rw[right]
    node_of_wire = np.arange(n_wires, dtype=np.int64)
    merged = np.zeros(n_wires + 2, dtype=bool)
    el_edges, el_g = [], []
    for wires, r, elec in ((left, r_left, source), (right, r_right, sink)):
        zero = r == 0
        node_of_wire[wires[zero]] = elec
        merged[wires[zero]] = True
        keep = ~zero
        el_edges.append(np.column_stack((wires[keep], np.full(keep.sum(), elec))))
        el_g.append(1.0 / r[keep])
    node_map = np.concatenate((node_of_wire, [source, sink]))
    e = node_map[np.column_stack((ci, cj))] if m else np.empty((0, 2), np.int64)
    g = g_contact
    if merged.any() and m:
        # a contact inside one electrode's merged column is a short across nothing
        live = e[:, 0] != e[:, 1]
        e, g = e[live], g[live]
    if params.tunnelling:
        # open sub-nanometre gaps conduct by tunnelling (Simmons)
        found = tunnel_pairs(history, t, params)
        pairs, g_tunnel = found.pairs, found.conductance
        te = node_map[pairs] if pairs.size else np.empty((0, 2), np.int64)
        live = te[:, 0] != te[:, 1]
        el_edges.append(te[live])
        el_g.append(g_tunnel[live])
    if params.background_conductance > 0:
        # leakage through the etchant and the template, in parallel with the array
        el_edges.append(np.array([[source, sink]], dtype=np.int64))
        el_g.append(np.array([float(params.background_conductance)]))
    edges = np.concatenate([e, *el_edges]).astype(np.int64)
    conductance = np.concatenate([g, *el_g])
    wire = np.full((n_wires + 2, 2), -1, dtype=np.int64)
    wire[:n_wires, 0], wire[:n_wires, 1] = np.divmod(np.arange(n_wires), cols)
    return ResistorNetwork(n_wires + 2, edges, conductance, source, sink,
                           wire=wire, node_of_wire=node_of_wire)
