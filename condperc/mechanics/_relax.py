"""Quasi-static relaxation of the array: rigid bundles, damped Newton, contact events.

The method, and why (measured on the paper preset, 20 x 20, see BENCHMARKS.md):

* **Rigid bundles.**  Each connected component of the contact graph moves as
  one rigid body (translation only), frozen in the geometry at which its
  contacts formed.  Contacts therefore sit exactly at the contact distance
  forever, no stiff contact springs exist, and no stress can be frozen into
  over-constrained clusters (the throwaway FIRE prototype, with contacts as
  springs, let tips overlap by 0.34 nm and needed ~1,700 iterations per step).
  A bundle that contains a rigid boundary wire is fixed.  Rotation is not a
  degree of freedom: adhesive, cold-welded tips do not roll on each other,
  and the restoring forces of the wires of a bundle resist its rotation
  about its centre much more stiffly than its translation (rotation moves
  tips in opposite directions, against their individual springs).
* **Damped Newton = implicit overdamped flow.**  The equilibrium of the
  bundle translations is found by solving ``(H + sigma M) d = -grad`` with
  the sparse Hessian ``H`` (SuperLU in symmetric mode, whose pivots give
  the inertia, so a lost minimum is detected exactly) and the drag matrix
  ``M`` (the number of wires of each bundle: every tip feels the same
  drag).  ``sigma = 0`` is Newton's method, quadratically convergent and
  warm-started from the previous etch step; when ``H`` is not positive
  definite (a snap) or a step does not lower the energy, ``sigma`` grows,
  which is a backward-Euler step of the overdamped motion
  ``M du/dtau = -grad`` with time step ``1/sigma``.  Steps are limited so that
  no pair of tips closes by more than half its distance to contact and no
  bundle moves more than ``TRUST`` wall gaps, so a cascade follows the
  overdamped path from pair to pair instead of jumping over a neighbour.
* **Contact events.**  When a gap comes within ``CONTACT_EPS`` of the
  contact distance, the lighter bundle is moved by that remainder so the
  gap equals the contact distance exactly, and the two bundles merge.
  Because every step closes a gap by at most half its remaining distance,
  no gap ever falls below the contact distance.
* A stationary point that is not a minimum (a perfectly symmetric array at
  a pitchfork) is left by a random kick of ``KICK`` wall gaps from the
  run's own generator, so runs stay reproducible.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.sparse.linalg import splu

from .._errors import ConvergenceError
from ._kernels import assemble_hessian, contact_fractions
from ._model import SKIN, ArrayModel

__all__ = ["Bundles", "ContactLog", "RelaxInfo", "relax"]

#: Largest translation of a bundle in one step (wall gaps).  Halving it
#: leaves the contact statistics unchanged (tests/test_mechanics_invariance.py).
TRUST = 0.1
#: A gap within this distance of contact (wall gaps) becomes a contact
#: (1e-4 g0 = 0.001 nm for the paper's 10 nm wall gap).
CONTACT_EPS = 1e-4
#: Random kick (wall gaps) off a stationary point that is not a minimum.
KICK = 1e-6
MAX_ITERATIONS = 5000


class Bundles:
    """Bundles (connected components of the contacts), as a label per wire.

    ``label[k]`` is the bundle of wire k (a wire index); ``size`` and
    ``fixed`` are indexed by label.  A union relabels the smaller bundle,
    ``O(N)`` vectorised work per contact event.
    """

    def __init__(self, fixed: np.ndarray):
        n = fixed.size
        self.label = np.arange(n, dtype=np.int64)
        self.size = np.ones(n, np.int64)
        self.fixed = fixed.copy()

    def union(self, a: int, b: int) -> int:
        ra, rb = int(self.label[a]), int(self.label[b])
        if ra == rb:
            return ra
        if self.size[ra] < self.size[rb]:
            ra, rb = rb, ra
        self.label[self.label == rb] = ra
        self.size[ra] += self.size[rb]
        self.fixed[ra] = self.fixed[ra] or self.fixed[rb]
        return ra

    def dof(self):
        """(dof of every wire, -1 if fixed; number of free bundles; wires per dof)."""
        roots = np.unique(self.label)
        free = roots[~self.fixed[roots]]
        index = np.full(self.label.size, -1, np.int64)
        index[free] = np.arange(free.size)
        return index[self.label], free.size, self.size[free]


class ContactLog:
    """Contacts in the order they formed, with a set for membership tests."""

    def __init__(self):
        self.items: list[tuple[int, int, float]] = []
        self.pairs: set[tuple[int, int]] = set()

    def add(self, i: int, j: int, t: float) -> bool:
        key = (min(i, j), max(i, j))
        if key in self.pairs:
            return False
        self.pairs.add(key)
        self.items.append((key[0], key[1], t))
        return True

    def __len__(self) -> int:
        return len(self.items)


@dataclass
class RelaxInfo:
    """Outcome of one relaxation (dimensionless units)."""

    iterations: int = 0
    residual: float = 0.0
    converged: bool = False
    kicks: int = 0
    contacts: int = 0


def _factor(a):
    """LU of a symmetric matrix with symmetric pivoting, or None unless positive definite."""
    try:
        lu = splu(a, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                  options=dict(SymmetricMode=True))
    except RuntimeError:  # exactly singular
        return None
    if not np.array_equal(lu.perm_r, lu.perm_c):  # pragma: no cover - SuperLU pivoted
        return None
    if not np.all(lu.U.diagonal() > 0):
        return None
    return lu


def _merge_contacts(model: ArrayModel, u, bundles: Bundles, t: float,
                    contacts: ContactLog) -> int:
    """Turn gaps within CONTACT_EPS of contact into contacts; returns how many formed."""
    formed = 0
    while True:
        lab = bundles.label
        _, _, _, gap, dvec = model.pairs(u, lab, want_hessian=False)
        inter = lab[model.pi] != lab[model.pj]
        cand = np.flatnonzero(inter & (gap < model.d0 + CONTACT_EPS))
        if cand.size == 0:
            return formed
        k = cand[np.argmin(gap[cand])]
        i, j = int(model.pi[k]), int(model.pj[k])
        ri, rj = lab[i], lab[j]
        excess = gap[k] - model.d0
        # move the free, lighter bundle by the remaining gap, along the line of centres
        move_j = bundles.fixed[ri] or (not bundles.fixed[rj]
                                       and bundles.size[rj] <= bundles.size[ri])
        if move_j:
            u[lab == rj] += excess * dvec[k]
        else:
            u[lab == ri] -= excess * dvec[k]
        members = (lab == ri) | (lab == rj)
        bundles.union(i, j)
        formed += contacts.add(i, j, t)
        # other pairs of the two bundles that touch too (within CONTACT_EPS)
        _, _, _, gap, _ = model.pairs(u, bundles.label, want_hessian=False)
        near = np.flatnonzero(members[model.pi] & members[model.pj]
                              & (gap < model.d0 + CONTACT_EPS))
        for q in near:
            formed += contacts.add(int(model.pi[q]), int(model.pj[q]), t)


def relax(model: ArrayModel, u: np.ndarray, bundles: Bundles, t: float, contacts: list,
          rng: np.random.Generator, tol: float) -> RelaxInfo:
    """Relax ``u`` (in place) to mechanical equilibrium at the model's current time.

    Parameters
    ----------
    model : ArrayModel
        With ``set_time(t)`` already called.
    u : ndarray (N, 2)
        Tip displacements (wall gaps), updated in place.
    bundles : Bundles
        Updated in place when contacts form.
    t : float
        Etch time, recorded as the formation time of new contacts.
    contacts : list
        ``(i, j, t_on)`` tuples; new contacts are appended.
    rng : Generator
        For the kicks off symmetric saddles.
    tol : float
        Largest net force on a free bundle at equilibrium (force units).

    Returns
    -------
    RelaxInfo

    Raises
    ------
    ConvergenceError
        If no equilibrium is reached in ``MAX_ITERATIONS`` steps.

    Notes
    -----
    One iteration costs one sparse LU of the ``2 n_b x 2 n_b`` bundle
    Hessian (``n_b`` free bundles), about ``O(n_b^1.5)`` for the planar
    neighbour graph, plus ``O(N)`` kernel work.
    """
    info = RelaxInfo()
    sigma = 0.0
    pd_here = False  # a positive-definite Hessian was factorised at (almost) this point
    info.contacts += _merge_contacts(model, u, bundles, t, contacts)
    dof, nb, mass = bundles.dof()
    while info.iterations < MAX_ITERATIONS:
        if nb == 0:
            info.converged = True
            return info
        model.update_list(u)
        lab = bundles.label
        free = dof >= 0
        e_s, g_s, h_s = model.springs(u)
        e_p, g_p, h_p, _, _ = model.pairs(u, lab)
        energy = e_s + e_p
        gw = g_s + g_p
        grad = np.zeros((nb, 2))
        np.add.at(grad, dof[free], gw[free])
        grad = grad.ravel()
        res = float(np.max(np.abs(grad)))
        info.residual = res
        rows, cols, vals = assemble_hessian(dof, h_s, model.pi, model.pj, h_p, lab)
        hess = sp.csc_matrix((vals, (rows, cols)), shape=(2 * nb, 2 * nb))
        if res < tol:
            if pd_here or _factor(hess) is not None:
                info.converged = True
                return info
            # a stationary point that is not a minimum: kick off it
            u[free] += KICK * rng.standard_normal((int(free.sum()), 2))
            info.kicks += 1
            continue
        info.iterations += 1
        mdiag = np.repeat(mass.astype(float), 2)
        scale = float(np.mean(np.abs(hess.diagonal()) / mdiag))
        if 0.0 < sigma < 4e-3 * scale:
            sigma = 0.0
        while True:
            lu = _factor(hess + sp.diags(sigma * mdiag, format="csc") if sigma else hess)
            if lu is not None:
                break
            sigma = max(4.0 * sigma, 1e-3 * scale)
        newton = sigma == 0.0
        d = -lu.solve(grad).reshape(nb, 2)
        dmax = float(np.max(np.abs(d)))
        if dmax == 0.0:
            sigma = max(4.0 * sigma, 1e-3 * scale)
            continue
        # Newton: the full step, or less within the trust radius.  Damped (a
        # snap): the direction of the implicit overdamped flow, stepped to
        # the trust radius, so a snap takes a few steps whatever sigma is.
        alpha = min(1.0, TRUST / dmax) if newton else TRUST / dmax
        alpha = min(alpha, 0.25 * SKIN / dmax)
        dw = np.zeros_like(u)
        dw[free] = d[dof[free]]
        x = model.positions(u)
        slope0 = float(grad @ d.ravel())
        for _ in range(40):  # backtracking line search
            frac = contact_fractions(model.pi, model.pj, x, dw, model.box[0], model.box[1],
                                     lab, model.two_r + model.d0, alpha)
            hit = np.flatnonzero(np.isfinite(frac))
            step = np.full(nb, alpha)
            if hit.size:
                # contact events: each bundle stops where its first contact forms
                for side in (model.pi[hit], model.pj[hit]):
                    b = dof[side]
                    ok = b >= 0
                    np.minimum.at(step, b[ok], frac[hit][ok])
            sw = np.zeros_like(u)
            sw[free] = step[dof[free], None] * dw[free]
            trial = u + sw
            if hit.size:
                g_t = model.pairs(trial, lab, want_hessian=False)[3]
                inter = lab[model.pi] != lab[model.pj]
                if np.any(inter & (g_t < model.d0 * (1.0 - 1e-9))):
                    # separate stops made another pair cross: all stop at the first contact
                    step[:] = float(frac[hit].min())
                    sw[free] = step[dof[free], None] * dw[free]
                    trial = u + sw
            e_t = model.springs(trial, want_hessian=False)[0]
            e_t += model.pairs(trial, lab, want_hessian=False)[0]
            slope = float(grad @ (step[:, None] * d).ravel())
            tiny = abs(e_t - energy) <= 1e-12 * max(1.0, abs(energy))
            if e_t <= energy + 1e-4 * slope or tiny or (hit.size and e_t <= energy):
                break
            alpha *= 0.5
        else:
            sigma = max(4.0 * sigma, 1e-3 * scale)
            pd_here = False
            continue
        del slope0
        u[:] = trial
        pd_here = newton and float(np.max(np.abs(sw))) < 1e-6
        if not newton:
            sigma *= 0.25
        if hit.size:
            n_new = _merge_contacts(model, u, bundles, t, contacts)
            if n_new:
                info.contacts += n_new
                dof, nb, mass = bundles.dof()
                pd_here = False
    raise ConvergenceError(
        f"relaxation: no equilibrium at etch time {t:g} after {MAX_ITERATIONS} iterations "
        f"(force residual {info.residual:.3g} in units of k_ref g0, tolerance {tol:g})"
    )
