"""G(t): the conductance of a contact history over the etch."""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components

from .._errors import CondpercError
from ._network import _default_params, build_network, contact_resistances
from ._solution import solve

__all__ = ["conductance_history"]


def _electrodes_joined(net_all, m_contacts: int, n_el: int) -> bool:
    """Whether the first ``m_contacts`` contacts (plus electrode links) join the electrodes."""
    e = net_all.edges
    m_total = e.shape[0]
    # contacts come first, then n_el electrode resistors (see build_network)
    keep = np.r_[np.arange(min(m_contacts, m_total - n_el)), np.arange(m_total - n_el, m_total)]
    n = net_all.n_nodes
    adj = sp.coo_matrix((np.ones(keep.size), (e[keep, 0], e[keep, 1])), shape=(n, n))
    _, lab = connected_components(adj, directed=False)
    return bool(lab[net_all.source] == lab[net_all.sink])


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
        G(t) in siemens.

    Notes
    -----
    Work is shared between times: the contact resistances are drawn once;
    a binary search over the sorted contacts finds, with O(log M)
    connectivity checks, the first contact that joins the electrodes, and
    every earlier time gets exactly 0 without building a network; times
    with the same set of contacts (and no wire resistance, which depends
    on t) are solved once.
    """
    t = np.asarray(times, dtype=np.float64)
    if not np.all(np.isfinite(t)):
        raise CondpercError("times: must be finite")
    params = _default_params(history, params)
    resist = contact_resistances(history, params, rng=rng)
    flat = t.ravel()
    counts = np.array([history.contacts.count_at(x) for x in flat], dtype=np.int64)
    out = np.zeros(flat.size)
    if flat.size == 0:
        return out.reshape(t.shape)
    t_all = max(float(flat.max()), float(history.contacts.t_on[-1]) if len(history.contacts)
                else float(flat.max()))
    net_all = build_network(history, t_all, params, resistances=resist)
    # number of electrode resistors = resistors of net_all not coming from contacts
    n_contacts_kept = net_all.n_resistors - int(
        np.count_nonzero((net_all.edges >= history.n_wires).any(axis=1)))
    n_el = net_all.n_resistors - n_contacts_kept
    # smallest contact count that joins the electrodes
    m_total = len(history.contacts)
    if not _electrodes_joined(net_all, n_contacts_kept, n_el):
        return out.reshape(t.shape)
    lo, hi = 0, m_total
    while lo < hi:
        mid = (lo + hi) // 2
        net_mid = build_network(history, history.contacts.t_on[mid - 1], params,
                                resistances=resist) if mid else None
        joined = net_mid is not None and _electrodes_joined(
            net_mid, net_mid.n_resistors - n_el, n_el)
        if joined:
            hi = mid
        else:
            lo = mid + 1
    m_join = lo
    cache: dict[int, float] = {}
    reuse = not params.wire_resistance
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
