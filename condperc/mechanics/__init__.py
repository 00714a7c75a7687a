"""Etch-driven clumping of a nanowire array: the mechanics of condperc.

As the template is etched, the exposed length of wire k grows as
``L_k(t) = v0 t s_k``.  Each tip is held by its cantilever
(``k_k = 3 E I / L_k^3``, or the elastica) and pulled by the van der Waals
attraction of every tip within the interaction cut-off
(``C min(L_i, L_j) / g^2.5``, ``C = A sqrt(R) / 16``).  A gap that closes to
the contact distance becomes a permanent contact, and wires in contact move
together as rigid bundles, which keep attracting each other and merge.

Public functions and classes
    :func:`simulate_etch`
        One etch, quasi-static: relax to equilibrium at every etch step.
    :class:`EtchRun`
        Its result: a :class:`condperc.ContactHistory` plus tip snapshots,
        length factors and per-snapshot diagnostics.
    :func:`load_run`
        Read a run written by :meth:`EtchRun.save` (npz, no pickle).

Private modules
    ``_model``
        The physics in dimensionless form and the neighbour list.
    ``_kernels``
        Numba kernels of the pair forces and the Hessian assembly.
    ``_relax``
        The relaxation: rigid bundles, damped Newton, contact events.
    ``_run``
        The etch loop, :class:`EtchRun` and its file format.
"""

from ._run import EtchRun, load_run, simulate_etch

__all__ = ["EtchRun", "load_run", "simulate_etch"]
