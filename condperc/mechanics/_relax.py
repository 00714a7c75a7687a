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
from ._kernels import assemble_hessian, contact_fractions, pcg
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
        self.neighbours: dict[int, list[int]] = {}

    def add(self, i: int, j: int, t: float) -> bool:
        key = (min(i, j), max(i, j))
        if key in self.pairs:
            return False
        self.pairs.add(key)
        self.items.append((key[0], key[1], t))
        self.neighbours.setdefault(key[0], []).append(key[1])
        self.neighbours.setdefault(key[1], []).append(key[0])
        return True

    def near(self, seeds, hops: int) -> set[int]:
        """Wires within ``hops`` contacts of ``seeds``."""
        seen = set(seeds)
        front = list(seeds)
        for _ in range(hops):
            front = [b for a in front for b in self.neighbours.get(a, ()) if b not in seen]
            seen.update(front)
        return seen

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


#: Largest number of bundle unknowns solved by sparse LU; above it, CG.
#: SuperLU costs 2 ms at 20 x 20 but 105 ms at 100 x 100 and 1.3 s at
#: 300 x 300 per factorisation (measured), preconditioned CG a few ms.
DIRECT_MAX = 200
#: Relative residual of the CG solves: Newton steps, and damped (flow) steps.
CG_RTOL_NEWTON = 1e-6
CG_RTOL_FLOW = 1e-3
CG_MAXIT = 2000


def _bundle_sum(index: np.ndarray, values: np.ndarray, nb: int) -> np.ndarray:
    """Sum the rows of ``values`` (n, k) into ``nb`` bundles by ``index``."""
    return np.column_stack([np.bincount(index, values[:, c], minlength=nb)
                            for c in range(values.shape[1])]).reshape(nb, values.shape[1])


class _Linear:
    """The bundle Hessian at one point, and solves with ``H + sigma M``.

    Small systems use SuperLU in symmetric mode, whose pivots give the
    inertia exactly; large ones use matrix-free block-Jacobi preconditioned
    CG, which meets negative curvature when ``H + sigma M`` is not positive
    definite.
    """

    def __init__(self, dof, nb, mass, h_s, h_p, lab, model):
        self.nb = nb
        self.mdiag = mass.astype(float)
        free = dof >= 0
        dspring = _bundle_sum(dof[free], h_s[free], nb)
        bi, bj = dof[model.pi], dof[model.pj]
        keep = (lab[model.pi] != lab[model.pj]) & ((bi >= 0) | (bj >= 0)) & np.any(h_p != 0, 1)
        self.qi = np.ascontiguousarray(bi[keep])
        self.qj = np.ascontiguousarray(bj[keep])
        self.qh = np.ascontiguousarray(h_p[keep])
        ddiag = dspring.copy()
        for side in (self.qi, self.qj):
            ok = side >= 0
            ddiag += _bundle_sum(side[ok], self.qh[ok], nb)
        self.dspring, self.ddiag = dspring, ddiag
        self.scale = float(np.mean(np.abs(ddiag[:, 0] + ddiag[:, 2]) / (2 * self.mdiag)))
        self.direct = 2 * nb <= DIRECT_MAX
        if self.direct:
            rows, cols, vals = assemble_hessian(dof, h_s, model.pi, model.pj, h_p, lab)
            self.hess = sp.csc_matrix((vals, (rows, cols)), shape=(2 * nb, 2 * nb))

    def solve(self, rhs: np.ndarray, sigma: float):
        """``(H + sigma M)^-1 rhs`` (nb, 2), or None if that matrix is not positive definite."""
        if self.direct:
            a = self.hess
            if sigma:
                a = a + sp.diags(np.repeat(sigma * self.mdiag, 2), format="csc")
            lu = _factor(a)
            return None if lu is None else lu.solve(rhs.ravel()).reshape(self.nb, 2)
        rtol = CG_RTOL_NEWTON if sigma == 0.0 else CG_RTOL_FLOW
        x, status, _ = pcg(rhs, self.dspring, self.ddiag, self.qi, self.qj, self.qh,
                           sigma * self.mdiag, rtol, CG_MAXIT)
        return x if status == 0 else None

    def positive_definite(self, rng: np.random.Generator) -> bool:
        if self.direct:
            return _factor(self.hess) is not None
        probe = rng.standard_normal((self.nb, 2))
        return self.solve(probe, 0.0) is not None


#: Zipping: after a merge, the wires of this many contacts around a pair
#: that closes inside the new bundle may adjust to close it.
ZIP_HOPS = 2
ZIP_ROUNDS = 64


def _project(model: ArrayModel, u: np.ndarray, movable: np.ndarray, cons: np.ndarray):
    """Smallest displacement of the ``movable`` tips that puts every pair in ``cons``
    at the contact distance (Gauss-Newton on the constraints); None if infeasible."""
    target = model.two_r + model.d0
    col = {int(k): c for c, k in enumerate(movable)}
    uu = u.copy()
    box = np.array(model.box)
    for _ in range(30):
        x = model.positions(uu)
        d = x[cons[:, 0]] - x[cons[:, 1]]
        if box[0] > 0:
            d -= box * np.rint(d / box)
        r = np.sqrt((d * d).sum(1))
        c = r - target
        if np.abs(c).max() < 1e-13:
            return uu
        n = d / r[:, None]
        jac = np.zeros((cons.shape[0], 2 * movable.size))
        for m, (a, b) in enumerate(cons):
            if a in col:
                jac[m, 2 * col[a]:2 * col[a] + 2] += n[m]
            if b in col:
                jac[m, 2 * col[b]:2 * col[b] + 2] -= n[m]
        y, *_ = np.linalg.lstsq(jac @ jac.T, c, rcond=1e-12)
        step = -(jac.T @ y).reshape(-1, 2)
        if np.abs(step).max() > 0.5:  # not a small adjustment: refuse
            return None
        uu[movable] += step
    return None


def _zip(model: ArrayModel, u: np.ndarray, bundles: Bundles, root: int, t: float,
         contacts: ContactLog) -> int:
    """Close the pairs of a freshly merged bundle that cannot stay open.

    A rigid bundle would freeze the fourth side of a 2 x 2 bundle open (the
    two pairs meet at one contact first).  In the etchant the tips of such a
    pair pull together as soon as the van der Waals stiffness
    ``2.5 a / g^3.5`` exceeds the series stiffness of their two
    cantilevers (the same tangency that sets the pair snap-in; fixed
    boundary wires count as infinitely stiff), so such a pair is closed:
    the tips within ``ZIP_HOPS`` contacts of it take the smallest
    displacement that puts it, and every contact among them, at the contact
    distance.  A closure that would need more than half a wall gap, or
    bring any other pair below contact, is not made.
    """
    formed = 0
    rejected: set[tuple[int, int]] = set()
    compliance = np.where(model.fixed, 0.0, model.ell**3)
    for _ in range(ZIP_ROUNDS):
        lab = bundles.label
        mem = lab == root
        _, _, _, gap, _ = model.pairs(u, lab, want_hessian=False)
        inside = mem[model.pi] & mem[model.pj] & (gap < model.g_on)
        idx = np.flatnonzero(inside)
        if idx.size == 0:
            return formed
        cinv = compliance[model.pi[idx]] + compliance[model.pj[idx]]
        g = gap[idx]
        closing = (cinv > 0) & (2.5 * model.coef()[idx] / g**3.5 * cinv >= 1.0)
        order = idx[closing][np.argsort(g[closing])]
        pick = None
        for q in order:
            key = (int(model.pi[q]), int(model.pj[q]))
            if key not in contacts.pairs and key not in rejected:
                pick = key
                break
        if pick is None:
            return formed
        a, b = pick
        movable = np.array(sorted(k for k in contacts.near((a, b), ZIP_HOPS)
                                  if not model.fixed[k]), dtype=np.int64)
        ms = set(movable.tolist())
        cons = [(x, y) for x in ms for y in contacts.neighbours.get(x, ()) if x < y or y not in ms]
        cons = np.array([*sorted(set(cons)), pick], dtype=np.int64).reshape(-1, 2)
        trial = _project(model, u, movable, cons) if movable.size else None
        if trial is not None:
            g_t = model.pairs(trial, lab, want_hessian=False)[3]
            if g_t.min() < model.d0 * (1.0 - 1e-9):
                trial = None
        if trial is None:
            rejected.add(pick)
            continue
        u[:] = trial
        formed += contacts.add(a, b, t)
    return formed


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
        if model.params.zipping:
            formed += _zip(model, u, bundles, int(bundles.label[i]), t, contacts)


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
    sigma = sigma_mem = 0.0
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
        grad = _bundle_sum(dof[free], gw[free], nb).ravel()
        res = float(np.max(np.abs(grad)))
        info.residual = res
        lin = _Linear(dof, nb, mass, h_s, h_p, lab, model)
        if res < tol:
            if pd_here or lin.positive_definite(rng):
                info.converged = True
                return info
            # a stationary point that is not a minimum: kick off it
            u[free] += KICK * rng.standard_normal((int(free.sum()), 2))
            info.kicks += 1
            continue
        info.iterations += 1
        scale = lin.scale
        if 0.0 < sigma < 4e-3 * scale:
            sigma = 0.0
        while True:
            d = lin.solve(-grad.reshape(nb, 2), sigma)
            if d is not None:
                break
            # not positive definite: restart the damping from the last one that worked
            sigma = max(4.0 * sigma, 1e-3 * scale) if sigma else max(0.25 * sigma_mem,
                                                                     1e-3 * scale)
        if sigma:
            sigma_mem = sigma
        newton = sigma == 0.0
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
        pd_here = newton and lin.direct and float(np.max(np.abs(sw))) < 1e-6
        if not newton:
            sigma *= 0.25
        if hit.size:
            n_new = _merge_contacts(model, u, bundles, t, contacts)
            if n_new:
                info.contacts += n_new
                dof, nb, mass = bundles.dof()
                pd_here = False
                sigma = 0.0  # try Newton on the new bundles first
    raise ConvergenceError(
        f"relaxation: no equilibrium at etch time {t:g} after {MAX_ITERATIONS} iterations "
        f"(force residual {info.residual:.3g} in units of k_ref g0, tolerance {tol:g})"
    )
