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
from ._kernels import assemble_hessian
from ._model import SKIN, ArrayModel

__all__ = ["Bundles", "RelaxInfo", "relax"]

#: Largest translation of a bundle in one step (wall gaps).  Halving it
#: leaves the contact statistics unchanged (tests/test_mechanics_invariance.py).
TRUST = 0.1
#: Largest fraction of a gap's distance to contact that one step may close.
GAP_FRACTION = 0.5
#: A gap within this distance of contact (wall gaps) becomes a contact
#: (1e-4 g0 = 0.001 nm for the paper's 10 nm wall gap).
CONTACT_EPS = 1e-4
#: Random kick (wall gaps) off a stationary point that is not a minimum.
KICK = 1e-6
MAX_ITERATIONS = 5000


class Bundles:
    """Union-find over wires: bundles (connected components of the contacts)."""

    def __init__(self, fixed: np.ndarray):
        n = fixed.size
        self.parent = np.arange(n)
        self.size = np.ones(n, np.int64)
        self.fixed = fixed.copy()  # indexed by root
        self._labels = None

    def find(self, k: int) -> int:
        parent = self.parent
        root = k
        while parent[root] != root:
            root = parent[root]
        while parent[k] != root:
            parent[k], k = root, parent[k]
        return int(root)

    def union(self, a: int, b: int) -> int:
        ra, rb = self.find(a), self.find(b)
        if ra == rb:
            return ra
        if self.size[ra] < self.size[rb]:
            ra, rb = rb, ra
        self.parent[rb] = ra
        self.size[ra] += self.size[rb]
        self.fixed[ra] = self.fixed[ra] or self.fixed[rb]
        self._labels = None
        return ra

    def labels(self) -> np.ndarray:
        """Root of every wire (cached until the next union)."""
        if self._labels is None:
            self._labels = np.array([self.find(k) for k in range(self.parent.size)],
                                    dtype=np.int64)
        return self._labels

    def dof(self):
        """(dof of every wire, -1 if fixed; number of free bundles; wires per dof)."""
        lab = self.labels()
        roots = np.unique(lab)
        free = roots[~self.fixed[roots]]
        index = np.full(self.parent.size, -1, np.int64)
        index[free] = np.arange(free.size)
        return index[lab], free.size, self.size[free]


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


def _merge_contacts(model: ArrayModel, u, bundles: Bundles, t: float, contacts: list) -> int:
    """Turn gaps within CONTACT_EPS of contact into contacts; returns how many formed."""
    formed = 0
    while True:
        lab = bundles.labels()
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
        bundles.union(i, j)
        contacts.append((i, j, t))
        formed += 1
        # other pairs of the two bundles that touch too (within CONTACT_EPS)
        lab = bundles.labels()
        _, _, _, gap, _ = model.pairs(u, lab, want_hessian=False)
        root = lab[i]
        both = (lab[model.pi] == root) & (lab[model.pj] == root)
        near = np.flatnonzero(both & (gap < model.d0 + CONTACT_EPS))
        known = {(a, b) for a, b, _ in contacts}
        for q in near:
            a, b = int(model.pi[q]), int(model.pj[q])
            if (a, b) not in known:
                contacts.append((a, b, t))
                formed += 1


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
    dof, nb, mass = bundles.dof()
    info.contacts += _merge_contacts(model, u, bundles, t, contacts)
    if info.contacts:
        dof, nb, mass = bundles.dof()
    while info.iterations < MAX_ITERATIONS:
        if nb == 0:
            info.converged = True
            return info
        model.update_list(u)
        lab = bundles.labels()
        e_s, g_s, h_s = model.springs(u)
        e_p, g_p, h_p, gap, _ = model.pairs(u, lab)
        energy = e_s + e_p
        gw = g_s + g_p
        free = dof >= 0
        grad = np.zeros((nb, 2))
        np.add.at(grad, dof[free], gw[free])
        grad = grad.ravel()
        res = float(np.max(np.abs(grad)))
        rows, cols, vals = assemble_hessian(dof, h_s, model.pi, model.pj, h_p, lab)
        hess = sp.csc_matrix((vals, (rows, cols)), shape=(2 * nb, 2 * nb))
        mdiag = np.repeat(mass.astype(float), 2)
        scale = float(np.mean(np.abs(hess.diagonal()) / mdiag))
        while True:
            lu = _factor(hess + sp.diags(sigma * mdiag, format="csc") if sigma else hess)
            if lu is not None:
                break
            sigma = max(10.0 * sigma, 1e-3 * scale)
        info.iterations += 1
        info.residual = res
        if res < tol:
            if sigma == 0.0 or _factor(hess) is not None:
                info.converged = True
                return info
            # a stationary point that is not a minimum: kick off it
            u[free] += KICK * rng.standard_normal((int(free.sum()), 2))
            info.kicks += 1
            continue
        d = -lu.solve(grad).reshape(nb, 2)
        # step limits: trust radius and no gap closing by more than GAP_FRACTION
        dmax = float(np.max(np.abs(d)))
        alpha = min(1.0, TRUST / dmax, 0.25 * SKIN / dmax) if dmax > 0 else 1.0
        dw = np.zeros_like(u)
        dw[free] = d[dof[free]]
        inter = (lab[model.pi] != lab[model.pj]) & (gap < model.g_on + model.width + SKIN)
        if np.any(inter):
            rel = np.linalg.norm(dw[model.pi[inter]] - dw[model.pj[inter]], axis=1)
            room = GAP_FRACTION * (gap[inter] - model.d0)
            with np.errstate(divide="ignore"):
                lim = np.where(rel > 0, room / np.where(rel > 0, rel, 1.0), np.inf)
            alpha = min(alpha, float(lim.min()))
        trial = u + alpha * dw
        e_t = model.springs(trial, want_hessian=False)[0]
        e_t += model.pairs(trial, lab, want_hessian=False)[0]
        slope = float(grad @ d.ravel())
        decrease = e_t <= energy + 1e-4 * alpha * slope
        tiny = abs(e_t - energy) <= 1e-12 * max(1.0, abs(energy))
        if decrease or tiny:
            u[:] = trial
            if alpha == 1.0 and sigma > 0:
                sigma = 0.0 if sigma < 1e-2 * scale else 0.25 * sigma
            n_new = _merge_contacts(model, u, bundles, t, contacts)
            if n_new:
                info.contacts += n_new
                dof, nb, mass = bundles.dof()
                sigma = 0.0
        else:
            sigma = max(10.0 * sigma, 1e-3 * scale)
    raise ConvergenceError(
        f"relaxation: no equilibrium at etch time {t:g} after {MAX_ITERATIONS} iterations "
        f"(force residual {info.residual:.3g} in units of k_ref g0, tolerance {tol:g})"
    )
