"""Quasi-static relaxation of the sliding model: every wire its own cantilever.

The paper simulates "each grid site as an individual nanowire": every free
tip has its own in-plane displacement (two unknowns per wire), held by its
cantilever and pulled by the van der Waals attraction of the open pairs
around it.  Two tips that touch stay touching (the adhesion at D0 exceeds
anything the cantilevers can pull with) but may slide around each other
without friction, so a bundle can shear from square into close packing,
rotate, deform, and one of its wires can bridge to the next bundle.

The method, and why (docs/mechanics.md).  Its knobs are fields of
:class:`~condperc.mechanics.MechanicsOptions`, read from ``model.options``:

* **Contacts as stiff central springs.**  A contact is a spring
  ``k_c (r - 2R - D0)^2 / 2`` plus a multiplier term (augmented
  Lagrangian) on the centre distance of its two tips
  (:func:`condperc.mechanics._kernels.sliding_terms`).  A central spring
  at its rest length has no tangential stiffness, so the tips slide freely;
  its radial stiffness ``k_c`` (``contact_stiffness`` times the
  stiffest van der Waals scale of the step) holds the distance to
  ``F / k_c`` of the contact distance under a load ``F``, far below the
  1e-3 nm that the model promises (measured in the tests).  The pair's own
  van der Waals term is dropped: at a fixed distance it is a constant.
  The energy is one function of the displacements (springs, open pairs,
  contacts), so a change to the force law is one edit in the kernel.
* **Damped Newton = implicit overdamped flow**, as in the welded model
  (:mod:`._relax`): ``(H + sigma I) d = -grad`` with a sparse Cholesky-like
  factorisation (CHOLMOD's supernodal Cholesky when scikit-sparse is
  installed, else SuperLU in symmetric mode; a dense Cholesky for small
  systems), whose pivots decide positive definiteness.  ``sigma = 0`` is
  Newton's method; a snap (not positive definite, or no decrease) raises
  ``sigma`` and steps the flow to the trust radius ``sliding_trust``.  Newton
  copes with the stiff contacts that throttle first-order methods: the
  contact directions are solved exactly in every step.
* **Contact events.**  Tips move on straight lines during a step, so the
  fraction of the step at which each open pair would touch is a quadratic
  root; each cluster of touching tips stops at its first one and the pair
  becomes a contact at D0 (all stop together if the separate stops would
  close another pair).  No open gap ever falls below D0.
* **Localisation.**  In an array of ``local_min`` wires or more, a
  Newton factorisation of the whole array that finds it unstable hands
  over to the region of its non-positive pivots (every unstable mode at
  once, with their bundles and neighbours), or a damped step relaxes only
  the wires it moves appreciably, and their neighbours, until they
  settle; then the whole array is checked again.
* A stationary point that is not a minimum (an exactly symmetric array) is
  left by a random kick of ``kick`` wall gaps from the run's generator.
"""

from __future__ import annotations

import functools
import math
from itertools import repeat

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg  # noqa: F401  (sp.linalg)
from scipy.linalg.lapack import dpotrf, dpotrs

from .._errors import ConvergenceError
from ._kernels import (
    assemble_hessian,
    balance_forces,
    blocks_zero,
    cluster_stops,
    contact_gram,
    contact_least_squares,
    contact_mismatch,
    contact_normal_equations,
    contacts_among,
    csc_pattern,
    hessian_lower_bound,
    hessian_values,
    max_abs,
    mean_stiffness,
    move_along_contacts,
    open_gap_min,
    project_contacts,
    same_bits,
    select_pairs,
    sliding_evaluate,
    sliding_terms,
    spring_terms,
    step_setup,
    trial_point,
    updated_tensions,
)
from ._model import ArrayModel
from ._options import MechanicsOptions
from ._relax import Bundles, ContactLog, RelaxInfo, _factor

__all__ = ["relax_sliding"]

#: The CSC data and slots of a dense projector's matrix (it has none).
_NO_DATA, _NO_SLOT = np.zeros(0), np.zeros(0, np.int64)

#: Newton steps below ``noise_step`` in a row that end a relaxation at the
#: rounding floor even if the force left exceeds the tolerance.
_STALLS = 4

#: An open pair found this fraction of the contact distance inside it has
#: passed through the hard core (the steps stop at d0 (1 - 1e-9)).
_OVERLAP_TOL = 1e-3


def _cholesky_solve(a: np.ndarray, rhs: np.ndarray, overwrite: bool = False):
    """``a^-1 rhs`` by a dense Cholesky factorisation, or None unless ``a`` is positive definite.

    LAPACK's ``potrf`` and ``potrs``, called as ``scipy.linalg.cho_factor``
    and ``cho_solve`` call them (the same bits), without the checks of their
    wrappers, which cost more than factorising the small systems of a
    relaxation.  ``overwrite``: ``a`` may be overwritten.
    """
    c, info = dpotrf(a, lower=1, overwrite_a=int(overwrite), clean=0)
    if info != 0:
        return None
    return dpotrs(c, rhs, lower=1)[0]


def is_member(keys: np.ndarray, table: np.ndarray) -> np.ndarray:
    """``np.isin(keys, table)`` for integer keys, by binary search in the sorted table.

    (``np.isin`` sorts both arrays together, which costs several times more
    for the few hundred pairs of a relaxation, called at every new contact.)
    """
    table = np.sort(table)
    if table.size == 0:
        return np.zeros(keys.shape, bool)
    at = np.minimum(np.searchsorted(table, keys), table.size - 1)
    return table[at] == keys


def contact_stiffness(model: ArrayModel) -> float:
    """The radial stiffness of a contact at the model's current time (k_ref units).

    ``options.contact_stiffness`` times the larger of 1 (the stiffest
    cantilever) and the van der Waals coefficient ``lambda_ref / 3``.
    """
    return model.options.contact_stiffness * max(1.0, model.lam_ref / 3.0)


class _System:
    """The wires being relaxed (all free wires, or a region) and their pairs.

    ``active`` are the moving wires (sorted), ``row[k]`` the row of wire k
    in the unknowns (-1: held), ``sel`` the listed pairs touching them and
    ``contact`` which of those are contacts.
    """

    def __init__(self, model: ArrayModel, contacts: ContactLog, active: np.ndarray,
                 local: bool, tension: dict):
        self.options = model.options
        self.active = active
        self.local = local
        self.row = np.full(model.n, -1, np.int64)
        self.row[active] = np.arange(active.size)
        self.list_id = -1
        self.n_contacts = -1
        self.k_c = contact_stiffness(model)
        self.curvature_cap = model.options.curvature_cap
        self.rest = model.two_r + model.d0
        # the pairs in the Hessian's pattern: within the cut-off plus a margin
        self.reach = model.g_on + model.width + model.options.hessian_margin
        self.tensions = tension  # contact key -> its multiplier
        self._kappa = None
        self._h_s = self._scale = None
        self.pattern = None
        self._projector = None
        self._last = None  # the last evaluation with the Hessian, and its state
        self.model = model
        self.update(model, contacts)

    def at_time(self, model: ArrayModel, contacts: ContactLog, tension: dict) -> None:
        """The same wires at the model's current etch time, with these multipliers.

        The lengths (springs, attraction coefficients, contact stiffness)
        follow the time; the pairs, the Hessian's pattern with its symbolic
        factorisation and the projector are kept while the neighbour list and
        the contacts last.
        """
        self.k_c = contact_stiffness(model)
        self.tensions = tension
        self._kappa = self._h_s = self._scale = None
        if self.list_id == model.list_id:
            self.coef = model.coef()[self.sel]
        self.n_contacts = -1  # the contacts and their multipliers again
        self.update(model, contacts)

    def projector(self) -> _Projector:
        """The projection onto this system's contacts, kept until they change."""
        if self._projector is None:
            self._projector = _Projector(self.model, self.row, self.active.size,
                                         self.ci, self.cj)
        return self._projector

    def update(self, model: ArrayModel, contacts: ContactLog) -> None:
        """Follow a rebuilt neighbour list or new contacts."""
        if self.list_id == model.list_id and self.n_contacts == len(contacts):
            return
        if self.list_id != model.list_id:
            mark = np.zeros(model.n, bool)
            mark[self.active] = True
            self.sel = select_pairs(model.pi, model.pj, mark, False)
            self.pi = model.pi[self.sel]
            self.pj = model.pj[self.sel]
            self.coef = model.coef()[self.sel]
            self.list_id = model.list_id
            self.pattern = None
        # the contacts among the pairs (is_member of their keys), kept for the
        # iterations until they change
        key, self.contact, self.contact_idx, self.ci, self.cj = contacts_among(
            self.pi, self.pj, model.n, contacts.keys(model.n))
        p = self._projector  # a rebuilt list can list the same contacts
        if p is not None and not (np.array_equal(p.ci, self.ci)
                                  and np.array_equal(p.cj, self.cj)):
            self._projector = None
        self.key = key
        self.contact_keys = key[self.contact_idx].tolist()
        self.n_contacts = len(contacts)
        self.set_tensions()
        # the tangent each contact had when it formed, for its friction spring
        self.tangent = np.zeros((key.size, 2))
        if model.k_f > 0.0:
            for k in np.flatnonzero(self.contact).tolist():
                i, j = int(self.pi[k]), int(self.pj[k])
                self.tangent[k] = contacts.tangents[(min(i, j), max(i, j))]

    def bounded(self, tension: np.ndarray) -> np.ndarray:
        """Multipliers clipped to ``options.tension_limit`` times the contact stiffness."""
        limit = self.options.tension_limit * self.k_c
        return np.clip(tension, -limit, limit)

    def set_tensions(self) -> None:
        self.tension = np.zeros(self.key.size)
        t = self.tensions
        if t:
            idx = self.contact_idx
            self.tension[idx] = list(map(t.get, self.contact_keys, repeat(0.0)))

    def trial_terms(self, model: ArrayModel, u: np.ndarray):
        """:meth:`terms` at a point the next iteration may start from.

        With the Hessian where evaluations are kept (linear cantilevers), so
        that the iteration finds it; without it for the elastica.
        """
        return self.terms(model, u, want_hessian=model.elastica is None)

    def springs(self, model: ArrayModel, u: np.ndarray, want_hessian: bool):
        if model.elastica is not None:
            return model.springs(u, want_hessian, wires=self.active)
        self._linear(model)
        energy, grad = spring_terms(u, self.active, self._kappa, True)
        return energy, grad, self._h_s

    def _linear(self, model: ArrayModel) -> None:
        """The stiffness and blocks of linear cantilevers (lengths are fixed during one relaxation)."""
        if self._kappa is None:
            self._kappa = model.ell[self.active] ** -3
            self._h_s = np.zeros((self.active.size, 3))
            self._h_s[:, 0] = self._kappa
            self._h_s[:, 2] = self._kappa

    def damping_scale(self, h_s: np.ndarray) -> float:
        """The mean cantilever stiffness of the blocks ``h_s``, the unit of the damping.

        Worked out once per relaxation for linear cantilevers, whose blocks
        stay the same.
        """
        if h_s.shape[0] == 0:
            return 1.0
        if h_s is self._h_s and self._scale is not None:
            return self._scale
        scale = mean_stiffness(h_s)
        if h_s is self._h_s:
            self._scale = scale
        return scale

    def evaluate(self, model: ArrayModel, u: np.ndarray, want_hessian: bool = True):
        """Energy, gradient (rows of ``active``), spring and pair blocks, gaps."""
        return self.terms(model, u, want_hessian)[:5]

    def terms(self, model: ArrayModel, u: np.ndarray, want_hessian: bool = True):
        """:meth:`evaluate` and the largest component of the gradient.

        Linear cantilevers and the pairs are one compiled call
        (:func:`sliding_evaluate`).  An evaluation with the Hessian is kept
        with the state it was made at: ``u`` bit for bit, the stiffness
        scalars and the arrays of the pairs, which are replaced (never changed
        in place) when the pairs, contacts or multipliers change.  Asked again
        at that state (the iteration after a line search starts at the point
        of its last trial), it is returned as it is, which is what evaluating
        again would give.
        """
        if model.elastica is None:
            self._linear(model)
            last = self._last
            if (last is not None and last[1] is self.tension and last[2] is self.contact
                    and last[3] is self.pi and last[4] is self.coef and last[5] is self._kappa
                    and last[6] is self.tangent and last[7] == self.k_c
                    and last[8] == model.k_f and same_bits(u, last[0])):
                return last[9]
            energy, grad, h_p, gap, gmax = sliding_evaluate(
                u, self.active, self._kappa, self.pi, self.pj, self.contact, model.sites,
                model.box[0], model.box[1], self.coef, model.two_r, self.rest, self.k_c,
                self.tension, self.curvature_cap * self.k_c, model.g_on, model.width,
                want_hessian, self.row, model.k_f, self.tangent)
            out = energy, grad, self._h_s, h_p, gap, gmax
            if want_hessian:
                self._last = (u.copy(), self.tension, self.contact, self.pi, self.coef,
                              self._kappa, self.tangent, self.k_c, model.k_f, out)
            return out
        e_s, g_s, h_s = self.springs(model, u, want_hessian)  # the elastica: never kept
        e_p, g_p, h_p, gap = sliding_terms(
            self.pi, self.pj, self.contact, model.sites, u, model.box[0], model.box[1],
            self.coef, model.two_r, self.rest, self.k_c, self.tension,
            self.curvature_cap * self.k_c, model.g_on, model.width,
            want_hessian, self.row, self.active.size, model.k_f, self.tangent)
        grad = g_s + g_p
        return e_s + e_p, grad, h_s, h_p, gap, max_abs(grad)


class _Pattern:
    """Sparsity of one system's Hessian, with its symbolic factorisation.

    The pattern holds the pairs touching a moving wire whose gap was within
    the interaction cut-off plus ``options.hessian_margin`` when it was
    made (a pair that drifts beyond the cut-off contributes explicit
    zeros).  It is kept, with CHOLMOD's analysis (fill-reducing ordering,
    elimination tree), for every Newton iteration until the neighbour list
    changes or a pair left out of it (``out``) comes within the cut-off
    (:meth:`covers`); a new contact only changes values.  Leaving out the
    listed pairs beyond the cut-off (the neighbour list's skin is there for
    the pairs, not the Hessian) cuts the factor's fill: a 20 x 20 array at
    t = 12 has 10,896 listed entries, 6,096 of them nonzero, and its factor
    13,124 entries with every listed pair against 3,948 without the zeros
    (0.32 ms against 0.07 ms per factorisation).  ``slot[k]`` is where
    triplet ``k`` lands in the CSC data array.
    """

    def __init__(self, system: _System, qi: np.ndarray, qj: np.ndarray, gap: np.ndarray):
        m = 2 * system.active.size
        self.m = m
        moving = (qi >= 0) | (qj >= 0)
        near = gap < system.reach
        self.keep = np.flatnonzero(moving & near)
        self.out = np.flatnonzero(moving & ~near)
        h_s = np.zeros((system.active.size, 3))
        h_p = np.zeros((self.keep.size, 3))
        rows, cols, _ = assemble_hessian(h_s, qi[self.keep], qj[self.keep], h_p)
        indptr, indices, self.slot = csc_pattern(rows, cols, m)
        self.nnz = indices.size
        self.dense = m <= system.options.sliding_dense_max
        # where each triplet adds: the flat dense matrix, or the CSC data
        if self.dense:
            self.index, self.size = rows * m + cols, m * m
        else:
            self.index, self.size = self.slot, self.nnz
        self.qi = np.ascontiguousarray(qi[self.keep])
        self.qj = np.ascontiguousarray(qj[self.keep])
        if not self.dense:
            self.matrix = sp.csc_matrix((np.zeros(self.nnz), indices, indptr), shape=(m, m))
        self.analysis = None
        self.factor = None
        self.perm = None  # the factor's fill-reducing order, once asked for

    def covers(self, h_p: np.ndarray) -> bool:
        """Whether every pair block ``h_p`` left out of the pattern is zero."""
        return blocks_zero(h_p, self.out)


class _Hessian:
    """``H + sigma I`` of one evaluation, factorised on demand."""

    def __init__(self, system: _System, h_s: np.ndarray, h_p: np.ndarray, gap: np.ndarray):
        pattern = system.pattern
        if pattern is None or not pattern.covers(h_p):
            pattern = system.pattern = _Pattern(system, system.row[system.pi],
                                                system.row[system.pj], gap)
        # the blocks of the wires and of all pairs (the pattern's are h_p[keep])
        self._h_s, self._h_p = np.ascontiguousarray(h_s), h_p
        vals = hessian_values(self._h_s, pattern.qi, pattern.qj, h_p, pattern.keep,
                              pattern.index, pattern.size)
        m = pattern.m
        self.m = m
        self.pattern = pattern
        self.simplicial_max = system.options.simplicial_max
        self.dense = pattern.dense
        if self.dense:
            self.a = vals.reshape(m, m)
        else:
            # one matrix per pattern, its values replaced: building a checked
            # csc_matrix per iteration cost as much as factorising it
            self.a = pattern.matrix
            self.a.data = vals
        # the damping is measured against the cantilevers, not the contacts
        self.scale = system.damping_scale(h_s)
        self._safe = None
        self.pivots = None  # the last simplicial LDL^T's D, in the factor's order

    def unstable_wires(self) -> np.ndarray | None:
        """The rows whose unknowns took a non-positive pivot in the last factorisation.

        The inertia of ``H`` is that of the ``D`` of its ``LDL^T``
        (Sylvester's law), and a fill-reducing order eliminates each
        neighbourhood's unknowns together, so the non-positive pivots sit
        where the unstable modes live, one row of each (docs/mechanics.md).
        None unless the last factorisation was CHOLMOD's simplicial one.
        """
        if self.pivots is None:
            return None
        pattern = self.pattern
        if pattern.perm is None:
            pattern.perm = pattern.factor.P()
        return np.unique(pattern.perm[self.pivots <= 0.0] // 2)

    def safe_damping(self) -> float:
        """A damping at which ``H + sigma I`` is positive definite (:func:`hessian_lower_bound`)."""
        if self._safe is None:
            low = hessian_lower_bound(self._h_s, self.pattern.qi, self.pattern.qj,
                                      np.ascontiguousarray(self._h_p[self.pattern.keep]))
            # a margin for the rounding of the factorisation
            self._safe = max(0.0, -low) * (1.0 + 1e-6) + 1e-9 * self.scale
        return self._safe

    def solve(self, rhs: np.ndarray, sigma: float):
        """``(H + sigma I)^-1 rhs`` (rows, 2), or None unless that matrix is positive definite."""
        m = self.m
        if self.dense:
            if sigma:
                x = _cholesky_solve(self.a + sigma * np.eye(m), rhs.ravel(), overwrite=True)
            else:
                x = _cholesky_solve(self.a, rhs.ravel())
            return None if x is None else x.reshape(-1, 2)
        cholmod = _cholmod()
        if cholmod is not None:
            pattern = self.pattern
            simplicial = m <= self.simplicial_max
            if pattern.analysis is None:
                pattern.analysis = cholmod.analyze(
                    self.a, mode="simplicial" if simplicial else "supernodal")
            try:  # supernodal LL^T fails exactly when not positive definite
                factor = pattern.factor
                if factor is None:
                    factor = pattern.analysis.cholesky(self.a, beta=sigma)
                    pattern.factor = factor
                else:  # the numeric factorisation again, in the same storage
                    factor.cholesky_inplace(self.a, beta=sigma)
            except cholmod.CholmodNotPositiveDefiniteError:
                return None
            if simplicial:  # LDL^T does not fail: its pivots tell
                self.pivots = factor.D()
                if not np.all(self.pivots > 0.0):
                    return None
            return factor.solve_A(rhs.ravel()).reshape(-1, 2)
        a = self.a
        if sigma:
            a = a + sp.identity(m, format="csc") * sigma
        lu = _factor(a)
        return None if lu is None else lu.solve(rhs.ravel()).reshape(-1, 2)


@functools.cache
def _cholmod():
    """scikit-sparse's CHOLMOD module if it is installed (optional), else None."""
    try:  # scikit-sparse is optional (condperc[cholmod]); SuperLU stands in for it
        from sksparse import cholmod
    except ImportError:
        return None
    return cholmod


def _register(model: ArrayModel, u: np.ndarray, system: _System, bundles: Bundles,
              contacts: ContactLog, t: float, gap: np.ndarray | None = None) -> int:
    """Make the open pairs of ``system`` within ``contact_eps`` of contact contacts.

    ``gap``: the gaps of the system's pairs at ``u``, if already evaluated.
    """
    if gap is None:
        gap = system.evaluate(model, u, want_hessian=False)[4]
    if not open_gap_min(gap, system.contact) < model.d0 + model.options.contact_eps:
        return 0  # no open pair near contact
    near = (~system.contact) & (gap < model.d0 + model.options.contact_eps)
    # an open pair is never let through the contact distance (the steps stop
    # at contact events), so a deep overlap means the state is broken: say so
    # now rather than relax a heap of overlapping tips for the whole budget
    deep = near & (gap < model.d0 - _OVERLAP_TOL * model.d0)
    if deep.any():
        k = int(np.flatnonzero(deep)[np.argmin(gap[deep])])
        raise ConvergenceError(
            f"relaxation: the tips of wires {int(system.pi[k])} and {int(system.pj[k])} "
            f"overlap at etch time {t:g} (gap {gap[k] * model.g0 * 1e9:.3g} nm, contact "
            f"distance {model.d0 * model.g0 * 1e9:.3g} nm)")
    formed = 0
    for k in np.flatnonzero(near):
        i, j = int(system.pi[k]), int(system.pj[k])
        tangent = None
        if model.k_f > 0.0:  # contact friction holds the direction it forms in
            sep, r = _contact_vectors(model, u, np.array([i]), np.array([j]))
            tangent = (-sep[0, 1] / r[0], sep[0, 0] / r[0])
        if contacts.add(i, j, t, tangent):
            bundles.union(i, j)
            formed += 1
    if formed:
        system.update(model, contacts)
    return formed


def _estimate_tensions(model: ArrayModel, u: np.ndarray, system: _System,
                       update: bool = True, grad: np.ndarray | None = None) -> float:
    """First-order multiplier estimate: the contact forces that best balance the rest.

    The contacts' tensions become the least-squares solution of
    ``grad E_open + J^T tension = min`` at ``u`` (``J``: the gradients of the
    contacts' centre distances), so the contacts carry their load from the
    start of a relaxation instead of first being compressed by it to
    ``load / k_c``.  A contact that closes in a close-packed cluster then meets
    the others at D0, so the set of contacts stays consistent.  Redundant
    contacts (more than the cluster's degrees of freedom) share their load by
    the minimum-norm rule.  Deterministic in ``(u, contacts)``: nothing to
    carry between relaxations.

    Returns the largest force left on a tip with those contact forces: the
    residual of the constrained equilibrium (``update=False``: only that).
    ``grad``: the gradient at ``u`` with the current multipliers, if already
    evaluated.
    """
    if grad is None:
        grad = system.evaluate(model, u, want_hessian=False)[1]
    idx = system.contact_idx
    if idx.size == 0:
        return max_abs(grad)
    m = idx.size
    # the normal equations, with a small shift of the diagonal that makes
    # redundant contacts share their load by minimum norm
    dense = m <= model.options.sliding_dense_max
    n, ri, rj, ext, rows, cols, vals, rhs, normal = contact_least_squares(
        system.ci, system.cj, system.row, model.sites, u, model.box[0], model.box[1],
        system.rest, grad, system.active.size, dense)
    # x: minus the change of the multipliers, delta = -x
    x = None
    if dense:
        x = _cholesky_solve(normal, rhs, overwrite=True)
        if x is None:  # round-off below the shift: LU copes
            normal = sp.csc_matrix((vals, (rows, cols)), shape=(m, m))
    else:  # the projector's CSC pattern of these contacts: the same matrix
        projector = system.projector()
        normal = projector.csc(vals)
        x = projector.solve_matrix(normal, rhs)
    if x is None:
        x = sp.linalg.spsolve(normal, rhs)
    balanced, left = balance_forces(ri, rj, n, x, grad)
    if not update:
        return left
    # the least-squares estimate cannot leave more force than no change
    # (delta = 0); if rounding in a near-singular set of contacts says
    # otherwise, the estimate is garbage: keep the multipliers as they are
    if not math.isfinite(left) or np.linalg.norm(balanced) > 2.0 * np.linalg.norm(grad) + 1e-300:
        return max_abs(grad)
    # the other pairs' multipliers are 0 (what set_tensions makes of the new values)
    new, system.tension = updated_tensions(system.tension, idx, system.k_c, ext, x,
                                           system.options.tension_limit * system.k_c)
    system.tensions.update(zip(system.contact_keys, new.tolist(), strict=True))
    return left


class _Multipliers:
    """Augmented-Lagrangian updates of the contacts' multipliers at equilibria.

    If a contact is off the contact distance by more than ``options.contact_tol``,
    its multiplier takes up the force its spring carries (``tension +=
    k_c (r - rest)``), so that relaxing again puts it at the distance.  For a
    consistent set of contacts the mismatch shrinks by the ratio of the soft
    to the contact stiffness per update; an over-constrained cluster whose
    contacts cannot all sit at D0 at once (closed at D0 + contact_eps) stops
    improving, and then the updates stop (the mismatch stays below
    ``options.contact_eps``), so the multipliers never run away.  At most
    ``options.al_rounds`` updates are made.
    """

    def __init__(self, options: MechanicsOptions):
        self.tol, self.max_rounds = options.contact_tol, options.al_rounds
        self.rounds = 0
        self.last = np.inf

    def update(self, model: ArrayModel, u: np.ndarray, system: _System,
               gap: np.ndarray | None = None) -> bool:
        """True if the multipliers were updated (relax again), False if done.

        ``gap``: the gaps of the system's pairs at ``u``, if already evaluated.
        """
        if gap is None:
            gap = system.evaluate(model, u, want_hessian=False)[4]
        ext = gap[system.contact_idx] - model.d0
        worst = max_abs(ext)
        if worst <= self.tol or self.rounds >= self.max_rounds or worst > 0.5 * self.last:
            return False
        self.rounds += 1
        self.last = worst
        keys = system.contact_keys
        new = system.bounded(np.array([system.tensions.get(k, 0.0) for k in keys])
                             + system.k_c * ext)
        for k, value in zip(keys, new.tolist(), strict=True):
            system.tensions[k] = value
        system.set_tensions()
        return True


class _Path:
    """Trial points of one line search: ``a`` along the step, back on the contacts."""

    def __init__(self, model, u, system, active, u0, d, ci, cj, r0, dr):
        self.model, self.u, self.system, self.active = model, u, system, active
        self.u0, self.d, self.ci, self.cj, self.r0, self.dr = u0, d, ci, cj, r0, dr
        self.projector = system.projector()  # onto ci, cj
        # the row whose step each contact takes (both its tips share one)
        self.end = self.projector.end

    def at(self, steps) -> np.ndarray:
        """Move each active wire by its step (a number or one per wire), in place;
        the gaps of the system's pairs there."""
        model, u = self.model, self.u
        steps = np.asarray(steps, dtype=float)
        if steps.ndim == 0:
            steps = np.full(self.active.size, float(steps))
        # a straight step along a contact's tangent stretches it at second
        # order: slide the tips back to the lengths the step predicts (both
        # tips of a contact are in one cluster, so they share their step).
        # A damped step is stretched to the trust radius, but its change of
        # the contact lengths is the contacts' response to the load at the
        # step's own length (fraction 1): scaled up with the step, it would
        # load the stiff contacts with energies that make the line search
        # halve the step ten times.
        length, n, c, worst = trial_point(u, self.active, self.u0, steps, self.d, self.end,
                                          self.r0, self.dr, self.ci, self.cj, model.sites,
                                          model.box[0], model.box[1])
        self.projector(u, length, (n, c, worst))
        out = self.system.trial_terms(model, u)
        self.energy = out[0]  # the energy at this trial point, from the same evaluation
        return out[4]


class _Projector:
    """Puts a set of contacts at given centre distances: Gauss-Newton on the distances.

    Each iteration moves the tips by the smallest displacement (``row >= 0``:
    the tip may move) that corrects every mismatch ``c`` to first order,
    ``du = -J^T (J J^T)^-1 c``, with ``J`` the gradients of the distances.
    It converges quadratically, where Gauss-Seidel sweeps over the contacts
    (SHAKE) take hundreds of sweeps in a cluster of many contacts; redundant
    contacts share the correction by the minimum-norm rule (a shift of
    1e-12 of the diagonal).  The sparsity of ``J J^T`` depends only on
    which tips the contacts share, so it and CHOLMOD's symbolic analysis
    are made once for every projection onto the same contacts.
    ``options.project_sweeps`` sweeps polish what ``options.project_newton``
    iterations leave above ``options.project_tol`` (contacts that cannot
    all be at their lengths at once).
    """

    def __init__(self, model: ArrayModel, row: np.ndarray, nrow: int, ci: np.ndarray,
                 cj: np.ndarray):
        self.model, self.row, self.ci, self.cj = model, row, ci, cj
        self.ri, self.rj = row[ci], row[cj]
        self.end = np.where(self.ri >= 0, self.ri, self.rj)  # a moving tip's row of each
        self.touched = np.unique(np.concatenate((ci, cj)))
        self.nrow = nrow
        m = self.m = ci.size
        self.zero = np.zeros((nrow, 2))
        self.dense = m <= model.options.sliding_dense_max
        self.analysis = None
        self.factor = None
        self.slot = _NO_SLOT
        if m == 0 or self.dense:
            return
        rows, cols, _, _ = contact_normal_equations(self.ri, self.rj, np.zeros((m, 2)),
                                                    self.zero, nrow)
        # the kernel writes no duplicates, so each triplet has a slot of its own
        indptr, indices, self.slot = csc_pattern(rows, cols, m)
        self.matrix = sp.csc_matrix((np.zeros(indices.size), indices, indptr), shape=(m, m))

    def csc(self, vals: np.ndarray) -> sp.csc_matrix:
        """A new CSC matrix of the triplet values ``vals`` of :func:`contact_normal_equations`.

        The pattern is the one ``sp.csc_matrix((vals, (rows, cols)))`` makes
        of those triplets (rows sorted in each column), so it is that matrix,
        without the conversion from triplets.
        """
        data = np.empty(self.matrix.data.size)
        data[self.slot] = vals
        return sp.csc_matrix((data, self.matrix.indices, self.matrix.indptr),
                             shape=(self.m, self.m))

    def solve_matrix(self, matrix: sp.csc_matrix, rhs: np.ndarray):
        """``matrix^-1 rhs`` for a positive-definite matrix of this pattern (:meth:`csc`).

        CHOLMOD with this pattern's analysis; None without scikit-sparse or
        if the matrix is not numerically positive definite.
        """
        cholmod = _cholmod()
        if cholmod is None:
            return None
        if self.analysis is None:
            self.analysis = cholmod.analyze(matrix, mode="simplicial")
        try:
            if self.factor is None:
                self.factor = self.analysis.cholesky(matrix)
            else:
                self.factor.cholesky_inplace(matrix)
        except cholmod.CholmodNotPositiveDefiniteError:
            self.factor = None
            return None
        if not np.all(self.factor.D() > 0.0):  # simplicial LDL^T does not fail
            return None
        return self.factor.solve_A(rhs)

    def _solve(self, n, c):
        """``(J J^T + shift I)^-1 c`` for the contacts' unit vectors ``n``."""
        m = self.m
        # the dense matrix, or the values written into the CSC matrix's data
        data = _NO_DATA if self.dense else self.matrix.data
        shift, normal = contact_gram(self.ri, self.rj, n, self.nrow, self.dense, self.slot,
                                     data)
        if self.dense:
            x = _cholesky_solve(normal, c)
            return np.linalg.lstsq(normal, c, rcond=None)[0] if x is None else x
        cholmod = _cholmod()
        if cholmod is not None:
            if self.analysis is None:
                self.analysis = cholmod.analyze(self.matrix, mode="simplicial")
            try:
                if self.factor is None:
                    self.factor = self.analysis.cholesky(self.matrix, beta=shift)
                else:
                    self.factor.cholesky_inplace(self.matrix, beta=shift)
                return self.factor.solve_A(c)
            except cholmod.CholmodNotPositiveDefiniteError:
                self.factor = None
        a = self.matrix + sp.identity(m, format="csc") * shift
        return sp.linalg.spsolve(a, c)

    def __call__(self, u: np.ndarray, length: np.ndarray, mismatch=None) -> None:
        """Move the tips of ``u`` (in place) until every contact has its ``length``.

        ``mismatch``: :func:`contact_mismatch` at ``u``, if already computed.
        """
        if self.m == 0:
            return
        model = self.model
        opts = model.options
        box_x, box_y = model.box
        prev, saved = np.inf, None
        for k in range(opts.project_newton + 1):
            if k or mismatch is None:
                mismatch = contact_mismatch(self.ci, self.cj, model.sites, u, box_x, box_y,
                                            length)
            n, c, worst = mismatch
            if worst <= opts.project_tol:
                return
            if worst >= prev:
                # no better than before this iteration: contacts that cannot
                # all be at their lengths (Gauss-Newton on an inconsistent set
                # can run away); undo it and leave the rest to the sweeps
                u[self.touched] = saved
                break
            if k == opts.project_newton:
                break
            prev, saved = worst, u[self.touched]
            mu = self._solve(n, c)
            if not math.isfinite(max_abs(mu)):
                break
            move_along_contacts(self.ci, self.cj, self.row, n, mu, u)
        project_contacts(self.ci, self.cj, self.row, model.sites, u, box_x, box_y,
                         length, opts.project_tol, opts.project_sweeps)


def _contact_vectors(model: ArrayModel, u: np.ndarray, ci: np.ndarray, cj: np.ndarray):
    """Vectors from tip ``cj`` to tip ``ci`` (minimum image) and their lengths."""
    sep = (model.sites[ci] - model.sites[cj]) + (u[ci] - u[cj])
    if model.box[0] > 0:
        box = np.array(model.box)
        sep -= box * np.rint(sep / box)
    return sep, np.hypot(sep[:, 0], sep[:, 1])


def _unstable_region(model: ArrayModel, system: _System, rows: np.ndarray,
                     bundles: Bundles, free: np.ndarray) -> np.ndarray:
    """The free wires of the unstable modes at the rows ``rows`` of ``system``.

    Each row's whole bundle (its tips touch: they snap together), and
    ``local_hops`` rings of listed neighbours around them, so that the
    region holds the modes and the pairs that pull them.
    """
    wires = system.active[rows]
    inside = np.isin(bundles.label, bundles.label[wires])  # the wires' own bundles too
    return _with_rings(model, inside, free)


def _with_rings(model: ArrayModel, inside: np.ndarray, free: np.ndarray) -> np.ndarray:
    """The free wires of the mask ``inside`` grown by ``local_hops`` rings of listed pairs.

    ``inside`` is grown in place.
    """
    for _ in range(model.options.local_hops):
        grow = select_pairs(model.pi, model.pj, inside, False)
        inside[model.pi[grow]] = True
        inside[model.pj[grow]] = True
    return np.flatnonzero(inside & free)


def _region(model: ArrayModel, system: _System, d: np.ndarray, free: np.ndarray,
            force: np.ndarray | None = None):
    """The free wires moving by more than ``local_fraction`` of the largest move, plus rings.

    With ``force`` (rows of ``system.active``), also the wires whose force
    exceeds ``local_fraction`` of the largest.
    """
    opts = model.options
    move = np.zeros(model.n)
    move[system.active] = np.sqrt((d * d).sum(1))
    inside = move > opts.local_fraction * move.max()
    if force is not None:
        size = np.zeros(model.n)
        size[system.active] = np.abs(force).max(1)
        inside |= size > opts.local_fraction * size.max()
    return _with_rings(model, inside, free)


def _first_touch(path: _Path, steps: np.ndarray, contact: np.ndarray, g_start: float,
                 g_end: float, crossing: float, close: float) -> float:
    """The fraction of ``steps`` at which the first open pair touches, none overlapping.

    The smallest open gap along the path is ``g_start`` at 0 and ``g_end``
    (below ``crossing``) at 1.  Regula falsi with the Illinois rule on the
    gap minus a target between ``crossing`` and ``close`` (the gap is smooth
    along the path, so it converges superlinearly, where bisection needs a
    halving per bit) keeps a bracket whose lower end never overlaps, and
    returns it as soon as a gap there is below ``close``.
    """
    target = 0.5 * (crossing + close)
    lo, hi = 0.0, 1.0
    f_lo, f_hi = g_start - target, g_end - target
    side = 0
    while hi - lo > 1e-13:
        mid = (lo * f_hi - hi * f_lo) / (f_hi - f_lo)
        if not lo < mid < hi:  # rounding at the ends of the bracket
            mid = 0.5 * (lo + hi)
        g_mid = open_gap_min(path.at(mid * steps), contact)
        if g_mid < crossing:
            hi, f_hi = mid, g_mid - target
            if side == -1:
                f_lo *= 0.5  # Illinois: the end kept twice counts half
            side = -1
        else:
            lo, f_lo = mid, g_mid - target
            if g_mid < close:
                break  # a pair touches here and none overlaps
            if side == 1:
                f_hi *= 0.5
            side = 1
    return lo


def relax_sliding(model: ArrayModel, u: np.ndarray, bundles: Bundles, t: float,
                  contacts: ContactLog, rng: np.random.Generator, tol: float,
                  budget: int | None = None, stop_at_contact: bool = False) -> RelaxInfo:
    """Relax ``u`` (in place) to mechanical equilibrium, every wire its own unknown.

    The same contract as :func:`condperc.mechanics._relax.relax`: ``bundles``
    (connected components of the contacts) and ``contacts`` are updated as
    contacts form, ``tol`` is the largest net force on a free tip at
    equilibrium (``k_ref g0`` units), ``stop_at_contact`` returns as soon as
    a contact has formed, and the solver's knobs are ``model.options``.

    Raises
    ------
    ConvergenceError
        If no equilibrium is reached within the iteration budget.

    Notes
    -----
    One iteration costs one sparse factorisation of the ``2 n x 2 n``
    Hessian of the ``n`` moving wires (more while a snap raises the
    damping), an evaluation of the pairs touching them and the contact
    events of the step.
    """
    opts = model.options
    info = RelaxInfo()
    free_mask = ~model.fixed
    free = np.flatnonzero(free_mask)
    if budget is None:
        budget = max(opts.max_iterations, opts.iterations_per_wire * model.n)
    if free.size == 0:
        info.converged = True
        return info
    model.update_list(u)
    tension: dict[int, float] = {}  # augmented-Lagrangian multiplier of each contact
    multipliers = _Multipliers(opts)
    # the system of all free wires, kept on the model from one relaxation to the next
    whole = model.solver_cache.get("sliding")
    if whole is None:
        whole = model.solver_cache["sliding"] = _System(model, contacts, free, False, tension)
    else:
        whole.at_time(model, contacts, tension)
    system = whole
    first = system.trial_terms(model, u)[:5]  # kept for the first iteration
    formed = _register(model, u, system, bundles, contacts, t, first[4])
    info.contacts += formed
    # new contacts change the terms: the multipliers' estimate evaluates again
    _estimate_tensions(model, u, system, grad=None if formed else first[1])
    sigma = sigma_mem = 0.0
    bound = opts.sliding_bound_start  # damping climbs start from this share of the safe one
    handed = np.inf  # the whole array's residual when it last handed over to a region
    missed = False
    pivot_regions = opts.pivot_regions  # regions from the factorisation's pivots
    stalls, stalled_system = 0, None  # Newton steps at the noise level in a row
    probe = False  # the first iteration of a region from them
    while info.iterations < budget:
        if stop_at_contact and info.contacts:
            return info
        model.update_list(u, wires=system.active)
        system.update(model, contacts)
        energy, grad, h_s, h_p, gap, res = system.terms(model, u)
        info.residual = res
        if system is whole and handed < np.inf:
            # back from the regions: if the largest force is exactly what it was,
            # they never reached it (a stiff contact's force moves its tips too
            # little for a damped step to include them), so the next region does
            missed, handed = res == handed, np.inf
        hess = _Hessian(system, h_s, h_p, gap)
        if res < tol:
            if system.local:  # the region is settled: check the whole array
                if probe:  # a region of the pivots already at rest
                    pivot_regions = probe = False
                system = whole
                sigma = 0.0
                continue
            if hess.solve(np.zeros_like(grad), 0.0) is not None:
                if multipliers.update(model, u, system, gap):
                    continue
                info.residual = _estimate_tensions(model, u, system, update=False, grad=grad)
                info.converged = True
                return info
            u[free] += opts.kick * rng.standard_normal((free.size, 2))  # off a saddle
            info.kicks += 1
            continue
        info.iterations += 1
        scale = hess.scale
        if 0.0 < sigma < 4e-3 * scale:
            sigma = 0.0
        region = None
        while True:
            d = hess.solve(-grad, sigma)
            if d is not None:
                break
            if (sigma == 0.0 and pivot_regions and not system.local
                    and free.size >= opts.local_min):
                # not a minimum: relax where the unstable modes are, all at once
                rows = hess.unstable_wires()
                if rows is not None and rows.size:
                    region = _unstable_region(model, system, rows, bundles, free_mask)
                    if 0 < region.size <= opts.local_max * free.size:
                        break
                    region = None
            last = sigma
            sigma = (max(4.0 * sigma, 1e-3 * scale) if sigma
                     else max(0.25 * sigma_mem, 1e-3 * scale))
            if bound:
                # never past a damping known to work, and from a fraction of it
                safe = hess.safe_damping()
                if last < safe:
                    sigma = min(max(sigma, bound * safe), safe)
        if region is not None:
            handed, missed, probe = res, False, True
            system = _System(model, contacts, region, True, tension)
            continue
        if probe and sigma == 0.0:
            # the region of the pivots is stable on its own (the modes reach
            # beyond it): back to the whole array, whose damped steps choose
            pivot_regions = probe = False
            system = whole
            continue
        probe = False
        if sigma:
            sigma_mem = sigma
        newton = sigma == 0.0
        dmax = max_abs(d)
        if dmax == 0.0:
            sigma = max(4.0 * sigma, 1e-3 * scale)
            continue
        # Newton steps below noise_step in a row on this system: the rounding
        # noise of the stiff contacts' forces, not a residual Newton can remove
        stalls = stalls + 1 if (newton and dmax < opts.noise_step
                                and system is stalled_system) else 0
        stalled_system = system
        # at the rounding floor of the gradient (the contacts' stiffness times
        # the rounding of their lengths) with a positive-definite Hessian: an
        # equilibrium to the precision of the arithmetic, once this last step
        # (whose stretch of the contacts is of order dmax^2) has removed the
        # soft part of the residual.  Newton steps that stay below noise_step
        # say the same: the rounding of a large cluster's least-squares
        # contact forces can leave more force than the tolerance.
        floor = newton and (dmax < opts.rounding_step or stalls >= _STALLS)
        if floor or (newton and dmax < opts.settle_step):
            # a small step of a Newton iteration that converges quadratically
            # leaves an error of order dmax^2: take it; above the floor, stop
            # only if the force it leaves with the least-squares contact
            # forces (the residual recorded) is within the tolerance
            u[system.active] += d
            left = None
            if not floor:
                last = system.evaluate(model, u, want_hessian=False)
                left = _estimate_tensions(model, u, system, update=False, grad=last[1])
                if left >= tol:
                    continue
            if system.local:
                system = whole
                continue
            if left is None:
                last = system.evaluate(model, u, want_hessian=False)
            if multipliers.update(model, u, system, last[4]):
                continue
            if left is None:
                left = _estimate_tensions(model, u, system, update=False, grad=last[1])
            info.residual = left
            info.converged = True
            return info
        if not newton and not system.local and free.size >= opts.local_min:
            region = _region(model, system, d, free_mask, grad if missed else None)
            if 0 < region.size <= opts.local_max * free.size:
                handed, missed = res, False
                system = _System(model, contacts, region, True, tension)
                continue
        trust = opts.sliding_trust
        alpha = min(1.0, trust / dmax) if newton else trust / dmax
        alpha = min(alpha, 0.25 * model.skin / dmax)
        active = system.active
        # where the open pairs touch, the contact lengths the linearised step
        # predicts (the projection removes only the second-order stretch of a
        # straight step) and the slope of each wire's share of the energy
        ci, cj = system.ci, system.cj
        u0, frac, r0, dr, gd = step_setup(u, active, grad, d, system.pi, system.pj,
                                          system.contact, model.sites, system.row, model.box[0],
                                          model.box[1], model.two_r + model.d0, alpha, ci, cj)
        contact = system.contact
        crossing = model.d0 * (1.0 - 1e-9)
        close = model.d0 + 0.5 * opts.contact_eps

        path = _Path(model, u, system, active, u0, d, ci, cj, r0, dr)
        label = bundles.label[active]

        for _ in range(40):  # backtracking line search with contact events
            # each cluster of touching tips stops where its first new contact forms,
            # so separate snaps in different places go on at their own pace
            steps, low, largest = cluster_stops(frac, alpha, system.pi, system.pj,
                                                bundles.label, label, model.n)
            hit = low < alpha
            gap_t = path.at(steps)
            if open_gap_min(gap_t, contact) < crossing:
                # the separate stops (or the projection) closed another pair:
                # everything stops together, bisected to where it first touches
                first = float(min(alpha, frac.min()))
                steps = np.full(active.size, first)
                g_end = open_gap_min(path.at(steps), contact)
                if g_end < crossing:
                    steps = _first_touch(path, steps, contact, open_gap_min(gap, contact),
                                         g_end, crossing, close) * steps
                hit = True
                gap_t = path.at(steps)
                largest = float(steps.max())
            e_t = path.energy
            # a pair closed at this point (``_register`` makes it a contact)
            hit = hit or open_gap_min(gap_t, contact) < model.d0 + opts.contact_eps
            tiny = abs(e_t - energy) <= 1e-12 * max(1.0, abs(energy))
            if (e_t <= energy + 1e-4 * float(gd @ steps) or tiny or (hit and e_t <= energy)
                    or (newton and largest * dmax < opts.noise_step)):
                break
            # backtrack to the minimum of the quadratic through the energies at
            # 0 and here with the slope at 0 (the energy along a step is close
            # to quadratic), within [0.1, 0.5] of this step
            lin = float(gd @ steps)
            curv = (e_t - energy) - lin
            x = -lin / (2.0 * curv) if curv > 0.0 else 0.5
            alpha = min(0.5, max(0.1, x)) * largest
        else:
            u[active] = u0
            sigma = max(4.0 * sigma, 1e-3 * scale)
            continue
        if not newton:
            sigma *= opts.sliding_sigma_decrease
        if hit:
            # the pairs found closed touch at this very point
            n_new = _register(model, u, system, bundles, contacts, t)
            if n_new:
                info.contacts += n_new
                _estimate_tensions(model, u, system)
                sigma = 0.0
    raise ConvergenceError(
        f"relaxation: no equilibrium at etch time {t:g} after {budget} iterations "
        f"(force residual {info.residual:.3g} in units of k_ref g0, tolerance {tol:g})"
    )
