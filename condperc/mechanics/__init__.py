"""Etch-driven clumping of a nanowire array: the mechanics of condperc.

As the template is etched, the exposed length of wire k grows as
``L_k(t) = v0 t s_k``.  Each tip is held by its cantilever
(``k_k = 3 E I / L_k^3``, or the elastica) and pulled by the van der Waals
attraction of every tip within the interaction cut-off
(``C min(L_i, L_j) / g^2.5``, ``C = A sqrt(R) / 16``).  A gap that closes to
the contact distance becomes a permanent contact.  With sliding contacts
(``Params.contact_model = "sliding"``, the default and the paper's model)
every wire keeps its own two tip unknowns and touching tips stay at the
contact distance but slide around each other, so bundles shear into close
packing and bridge to their neighbours; with welded contacts the wires in
contact move together as one rigid bundle (the comparison model).
The documentation's pages "The physics model" (docs/model.md) and "How the
mechanics finds its equilibria" (docs/mechanics.md) give the model, the
method and what it guarantees.

Public functions and classes
    :func:`simulate_etch`
        One etch, quasi-static: relax to equilibrium at every etch step.
    :class:`EtchRun`
        Its result: a :class:`condperc.ContactHistory` plus tip snapshots,
        length factors and per-snapshot diagnostics.
    :func:`load_run`
        Read a run written by :meth:`EtchRun.save` (npz, no pickle).
    :class:`MechanicsOptions`
        The solver's knobs (trust radii, tolerances, iteration budgets,
        size thresholds), passed as ``simulate_etch(..., options=...)``.

Private modules
    ``_model``
        The physics in dimensionless form and the neighbour list.
    ``_kernels``
        Numba kernels of the pair forces and the Hessian assembly.
    ``_relax``
        The welded relaxation: rigid bundles, damped Newton, contact events.
    ``_sliding``
        The sliding relaxation: one unknown per tip, contacts as
        augmented-Lagrangian constraints, damped Newton, contact events.
    ``_options``
        :class:`MechanicsOptions`.
    ``_run``
        The etch loop, :class:`EtchRun` and its file format.
"""

from ._options import MechanicsOptions
from ._run import EtchRun, load_run, simulate_etch

__all__ = ["EtchRun", "MechanicsOptions", "load_run", "simulate_etch"]
