"""G(t): the conductance of a contact history over the etch."""

from __future__ import annotations

import dataclasses

import numba
import numpy as np

from .._errors import CondpercError
from ._network import _default_params, build_network, contact_resistances
from ._solution import solve

__all__ = ["conductance_history"]


@numba.njit(cache=True)
def _first_joining_contact(n, eu, ev, cu, cv, source, sink):  # pragma: no cover (jit)
    """Smallest m such that the electrode links plus contacts [:m] join source and sink.

    Union-find with path halving; returns -1 if even all contacts do not.
    """
    parent = np.arange(n)

    def find(x):
        while parent[x] != x:
            parent[x] = parent[parent[x]]
            x = parent[x]
        return x

    for e in range(eu.size):
        a, b = find(eu[e]), find(ev[e])
        if a != b:
            parent[a] = b
    if find(source) == find(sink):
        return 0
    for e in range(cu.size):
        a, b = find(cu[e]), find(cv[e])
        if a != b:
            parent[a] = b
            if find(source) == find(sink):
                return e + 1
    return -1


def _layout_history(history, t, params, backend, rng, method) -> np.ndarray:
    """G(t) of a four-point or van der Pauw layout: one measurement per time.

    Times with the same contacts share one measurement unless wire
    resistance (which depends on t) is on.
    """
    from ._layouts import measure

    resist = contact_resistances(history, params, rng=rng)
    flat = t.ravel()
    counts = np.searchsorted(history.contacts.t_on, flat, side="right")
    out = np.zeros(flat.size)
    cache: dict[int, float] = {}
    reuse = not (params.wire_resistance or params.tunnelling)
    for idx, (time, m) in enumerate(zip(flat, counts, strict=True)):
        if reuse and m in cache:
            out[idx] = cache[m]
            continue
        out[idx] = measure(history, time, params, resistances=resist, backend=backend,
                           method=method).conductance
        if reuse:
            cache[m] = out[idx]
    return out.reshape(t.shape)


def conductance_history(history, times, params=None, backend: str = "kirchhoff", *,
                        rng=None, method: str = "auto") -> np.ndarray:
    """The conductance G(t) between the electrodes at each of ``times``.

    Parameters
    ----------
    history : ContactHistory
        A contact history (not periodic).
    times : array_like of float
        Etch times.
    params : Params, optional
        Electrical parameters (default: ``history.params`` if present, else
        the paper preset).
    backend : {"kirchhoff", "ngspice"}
    rng : int or numpy.random.Generator, optional
        Seed of the contact-resistance draws; drawn once for the whole
        history, so each contact keeps its resistance at every time.
    method : str
        Linear solver of the Kirchhoff backend.

    Returns
    -------
    ndarray of float64, same shape as ``times``
        G(t) in siemens, ``background_conductance`` included (it is the
        whole of G before the array conducts).  For ``electrodes =
        "four_point"`` or ``"van_der_pauw"`` the layout's conductance
        (:func:`condperc.circuit.measure`): I / V_sense, or 1 / R_s.

    Notes
    -----
    Work is shared between times: the contact resistances are drawn once;
    one union-find pass over the sorted contacts finds the first contact
    that joins the electrodes, and every earlier time gets exactly 0
    without building a network; times
    with the same set of contacts (and no wire resistance, which depends
    on t) are solved once.
    """
    t = np.asarray(times, dtype=np.float64)
    if not np.all(np.isfinite(t)):
        raise CondpercError("times: must be finite")
    params = _default_params(history, params)
    background = float(params.background_conductance)
    if background > 0:
        # the leakage is in parallel with the array: solve the array alone and add it
        array = dataclasses.replace(params, background_conductance=0.0)
        return background + conductance_history(history, times, array, backend, rng=rng,
                                                method=method)
    if params.electrodes != "edges":
        return _layout_history(history, t, params, backend, rng, method)
    resist = contact_resistances(history, params, rng=rng)
    flat = t.ravel()
    counts = np.searchsorted(history.contacts.t_on, flat, side="right")
    out = np.zeros(flat.size)
    if flat.size == 0:
        return out.reshape(t.shape)
    # electrode links, and every contact mapped onto the network's nodes
    c = history.contacts
    t_before = float(c.t_on[0]) - 1.0 if len(c) else 0.0
    net0 = build_network(history, t_before, params, resistances=resist)  # no contacts
    node_of = np.concatenate((net0.node_of_wire, [net0.source, net0.sink]))
    m_join = _first_joining_contact(
        net0.n_nodes, net0.edges[:, 0], net0.edges[:, 1],
        node_of[history.contacts.i], node_of[history.contacts.j], net0.source, net0.sink)
    if params.tunnelling:
        # tunnel conductances join the electrodes before any contact does and
        # change with every snapshot: solve every time
        m_join, reuse = 0, False
    elif m_join < 0:
        return out.reshape(t.shape)
    else:
        reuse = not params.wire_resistance
    cache: dict[int, float] = {}
    for idx, (time, m) in enumerate(zip(flat, counts, strict=True)):
        if m < m_join:
            continue
        if reuse and m in cache:
            out[idx] = cache[m]
            continue
        net = build_network(history, time, params, resistances=resist)
        g = solve(net, backend=backend, method=method).conductance
        out[idx] = g
        if reuse:
            cache[m] = g
    return out.reshape(t.shape)
