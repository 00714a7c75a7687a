"""Quasi-static relaxation of the array: rigid bundles, damped Newton, contact events.

The method, and why (measured on the paper preset; see BENCHMARKS.md and
docs/mechanics.md).  Its knobs are fields of
:class:`~condperc.mechanics.MechanicsOptions`, read from ``model.options``:

* **Rigid bundles.**  Each connected component of the contact graph moves as
  one rigid body (translation only), frozen in the geometry at which its
  contacts formed.  Contacts therefore sit exactly at the contact distance
  forever, no stiff contact springs exist, and no stress can be frozen into
  over-constrained clusters (contacts as springs in a first-order minimiser
  let such clusters push tips into each other by tenths of a nanometre and
  cost of order a thousand iterations per step; here a quiet etch step
  costs one Newton iteration).  A bundle that
  contains a rigid boundary wire is fixed.  Rotation is not a degree of
  freedom: adhesive, cold-welded tips do not roll on each other, and the
  wires of a bundle resist its rotation (which moves their tips in
  opposite directions) more stiffly than its translation.
* **Zipping** (``Params.zipping``, on by default).  A rigid bundle would
  freeze the fourth side of a 2 x 2 bundle open, because the two pairs meet
  at one contact first.  When bundles merge, pairs inside the new bundle
  whose van der Waals stiffness exceeds that of their cantilevers are closed
  by the smallest adjustment of the nearby tips (:func:`_zip`).  With it the
  contact fraction of the 2 x 2 plateau is 0.40-0.45 (20 x 20, paper
  preset), without it about 0.31; the clusters are the same.
* **Damped Newton = implicit overdamped flow.**  The equilibrium of the
  bundle translations is found by solving ``(H + sigma M) d = -grad`` with
  the bundle Hessian ``H`` and the drag matrix ``M`` (the number of wires of
  each bundle: every tip feels the same drag).  ``sigma = 0`` is Newton's
  method, quadratically convergent and warm-started (secant predictor) from
  the previous etch steps.  When ``H`` is not positive definite (a snap) or
  a step does not lower the energy, ``sigma`` grows: a backward-Euler step
  of the overdamped motion ``M du/dtau = -grad``, stepped to the trust
  radius ``welded_trust`` so that a snap takes a few steps and a cascade
  follows the overdamped path from pair to pair instead of jumping over a
  neighbour.  Small systems (a few bundles) are solved by a compiled
  dense Cholesky, whose pivots decide positive definiteness exactly;
  above ``welded_direct_max`` unknowns by matrix-free block-Jacobi
  preconditioned CG, which stops on negative curvature (SuperLU costs
  105 ms per factorisation at 100 x 100 and 1.3 s at 300 x 300).
* **Localisation.**  When a Newton step fails somewhere in a large array,
  only the wires that the damped step moves appreciably, and their
  neighbours, are iterated until they settle; then the whole array is
  checked again.  In arrays of ``extract_min`` wires or more each such
  region is cut out with its neighbours (frozen) as a model of its own
  (:func:`_relax_part`), so that relaxing a snap costs what its region
  costs, not ``O(N)``: bundles keep member lists, the pairs of a set of
  wires come from a per-wire adjacency, and the contacts a part forms go
  straight into the array's log.  Below it, and for parts that wrap around
  most of a periodic box, the region is iterated as a view of the whole
  model.  Both give the same statistics (tests/test_mechanics_invariance.py).
  Two guards keep localisation from stalling: a batch of regions that were
  all at equilibrium already sends the next damped step to the whole view,
  and a part that exhausts its budget keeps the (valid) state it reached
  and hands its region back to the whole array.
* **Contact events.**  Tips move on straight lines during a step, so the
  fraction of the step at which each pair would touch is exact (a
  quadratic); each bundle stops at its first contact and the two bundles
  merge.  Bundles whose contacts are far apart stop independently, so
  simultaneous snaps in different places cost one iteration (if the separate
  stops would make any other pair cross, all stop at the first contact).  A
  gap within ``contact_eps`` of contact is closed exactly (the lighter
  bundle moves by the remainder), so every contact sits at the contact
  distance and no gap ever falls below it.
* A stationary point that is not a minimum (a perfectly symmetric array at
  a pitchfork) is left by a random kick of ``kick`` wall gaps from the
  run's own generator, so runs stay reproducible.

Invariance (tests/test_mechanics_invariance.py): halving ``dt`` or
``welded_trust`` and tightening the force tolerance 100-fold leave p(t) and the
mean bundle size unchanged within statistical error.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components
from scipy.sparse.linalg import splu

from .._errors import ConvergenceError
from ._kernels import (
    assemble_hessian,
    bundle_system,
    dense_solve,
    pair_energy,
    pair_terms,
    pair_terms_rows,
    pcg,
    select_pairs,
    spring_terms,
    trial_step,
)
from ._model import ArrayModel
from ._options import DEFAULT_OPTIONS, MechanicsOptions

__all__ = ["Bundles", "ContactLog", "RelaxInfo", "relax"]


class Bundles:
    """Bundles (connected components of the contacts), as a label per wire.

    ``label[k]`` is the bundle of wire k (a wire index, the root, which is
    itself a member); ``size`` and ``fixed`` are indexed by label.  A union
    relabels the smaller bundle.  In arrays of ``options.member_lists_min``
    wires or more each bundle keeps a member list, so that a union costs the
    size of the smaller bundle (``O(N log N)`` over a whole etch); smaller
    arrays scan the labels (``O(N)`` vectorised, cheaper at their size).
    """

    def __init__(self, fixed: np.ndarray, options: MechanicsOptions = DEFAULT_OPTIONS):
        n = fixed.size
        self.label = np.arange(n, dtype=np.int64)
        self.size = np.ones(n, np.int64)
        self.fixed = fixed.copy()
        # roots of bundles of two or more -> members; None: scan the labels
        self._members: dict[int, list[int]] | None = (
            {} if n >= options.member_lists_min else None)
        self._dof = None

    def members(self, root: int) -> np.ndarray:
        """The wires of the bundle ``root``."""
        if self._members is None:
            return np.flatnonzero(self.label == root)
        m = self._members.get(int(root))
        return np.array([root] if m is None else m, dtype=np.int64)

    def union(self, a: int, b: int) -> int:
        ra, rb = int(self.label[a]), int(self.label[b])
        if ra == rb:
            return ra
        if self.size[ra] < self.size[rb]:
            ra, rb = rb, ra
        if self._members is None:
            self.label[self.label == rb] = ra
        else:
            moved = self._members.pop(rb, [rb])
            self.label[moved] = ra
            self._members.setdefault(ra, [ra]).extend(moved)
        self._dof = None
        self.size[ra] += self.size[rb]
        self.fixed[ra] = self.fixed[ra] or self.fixed[rb]
        return ra

    def state(self):
        """A copy of the bundles, for :meth:`restore`."""
        members = (None if self._members is None
                   else {root: list(m) for root, m in self._members.items()})
        return self.label.copy(), self.size.copy(), self.fixed.copy(), members

    def restore(self, state) -> None:
        """Return to a :meth:`state` (which stays valid for another restore)."""
        label, size, fixed, members = state
        self.label[:], self.size[:], self.fixed[:] = label, size, fixed
        if members is not None:
            self._members = {root: list(m) for root, m in members.items()}
        self._dof = None

    def dof(self):
        """(dof of every wire, -1 if fixed; number of free bundles; wires per dof).

        Cached until the next union.
        """
        if self._dof is None:
            n = self.label.size
            is_root = self.label == np.arange(n)
            free = np.flatnonzero(is_root & ~self.fixed)
            index = np.full(n, -1, np.int64)
            index[free] = np.arange(free.size)
            self._dof = (index[self.label], free.size, self.size[free])
        return self._dof


class ContactLog:
    """Contacts in the order they formed, with a set for membership tests."""

    def __init__(self):
        self.items: list[tuple[int, int, float]] = []
        self.pairs: set[tuple[int, int]] = set()
        # (i, j) -> unit tangent of the contact when it formed (sliding model
        # with contact friction only): the direction its friction spring holds
        self.tangents: dict[tuple[int, int], tuple[float, float]] = {}
        self.neighbours: dict[int, list[int]] = {}
        self._keys = np.zeros(0, np.int64)  # i * n + j of the first contacts
        self._keys_n = 0

    def keys(self, n: int) -> np.ndarray:
        """``i * n + j`` of every contact (i < j), grown as contacts are added."""
        if self._keys_n != n:
            self._keys, self._keys_n = np.zeros(0, np.int64), n
        have = self._keys.size
        if have < len(self.items):
            new = np.array([(i * n + j) for i, j, _ in self.items[have:]], np.int64)
            self._keys = np.concatenate([self._keys, new])
        return self._keys

    def add(self, i: int, j: int, t: float, tangent=None) -> bool:
        key = (min(i, j), max(i, j))
        if key in self.pairs:
            return False
        self.pairs.add(key)
        self.items.append((key[0], key[1], t))
        if tangent is not None:
            self.tangents[key] = (float(tangent[0]), float(tangent[1]))
        self.neighbours.setdefault(key[0], []).append(key[1])
        self.neighbours.setdefault(key[1], []).append(key[0])
        return True

    def truncate(self, n: int) -> None:
        """Forget every contact after the first ``n``."""
        self._keys = self._keys[:n]
        while len(self.items) > n:
            i, j, _ = self.items.pop()
            self.pairs.discard((i, j))
            self.tangents.pop((i, j), None)
            for a, b in ((i, j), (j, i)):
                partners = self.neighbours[a]
                partners.remove(b)
                if not partners:
                    del self.neighbours[a]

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


class _Linear:
    """The bundle Hessian at one point, and solves with ``H + sigma M``.

    Small systems use a dense Cholesky (up to ``options.welded_dense_max``
    unknowns) or SuperLU in symmetric mode (up to
    ``options.welded_direct_max``), whose pivots decide positive
    definiteness exactly; large ones use matrix-free block-Jacobi
    preconditioned CG, which meets negative curvature when ``H + sigma M``
    is not positive definite.  SuperLU costs 2 ms per factorisation at
    20 x 20, 105 ms at 100 x 100 and 1.3 s at 300 x 300, and scipy's sparse
    overhead makes it slower than CG even for the small regions of a
    cascade, so by default the direct and dense limits are equal and
    SuperLU is not used (``benchmarks/mechanics.py`` times it).
    """

    def __init__(self, view, gw, h_s, h_p, lab, options: MechanicsOptions):
        self.options = options
        nb = self.nb = view.nb
        self.mdiag = view.mdiag
        (self.grad, self.dspring, self.ddiag, self.qi, self.qj,
         self.qh) = bundle_system(view.wire_dof, gw, h_s, view.pi, view.pj, view.dof, lab,
                                  h_p, nb)
        ddiag = self.ddiag
        self.scale = float(np.mean(np.abs(ddiag[:, 0] + ddiag[:, 2]) / (2 * self.mdiag)))
        self.direct = 2 * nb <= options.welded_direct_max
        self.dense = 2 * nb <= options.welded_dense_max
        self.cg_iterations = 0
        if self.direct and not self.dense:
            rows, cols, vals = assemble_hessian(self.dspring, self.qi, self.qj, self.qh)
            self.hess = sp.csc_matrix((vals, (rows, cols)), shape=(2 * nb, 2 * nb))

    def solve(self, rhs: np.ndarray, sigma: float):
        """``(H + sigma M)^-1 rhs`` (nb, 2), or None if that matrix is not positive definite."""
        if self.dense:
            x, ok = dense_solve(self.dspring, self.qi, self.qj, self.qh, sigma * self.mdiag,
                                np.ascontiguousarray(rhs))
            return x if ok else None
        if self.direct:
            a = self.hess
            if sigma:
                a = a + sp.diags(np.repeat(sigma * self.mdiag, 2), format="csc")
            lu = _factor(a)
            return None if lu is None else lu.solve(rhs.ravel()).reshape(self.nb, 2)
        opts = self.options
        rtol = opts.cg_rtol_newton if sigma == 0.0 else opts.cg_rtol_flow
        x, status, self.cg_iterations = pcg(rhs, self.dspring, self.ddiag, self.qi, self.qj,
                                            self.qh, sigma * self.mdiag, rtol, opts.cg_maxit)
        return x if status == 0 else None

    def positive_definite(self, rng: np.random.Generator) -> bool:
        if self.dense:
            return dense_solve(self.dspring, self.qi, self.qj, self.qh, 0.0 * self.mdiag,
                               np.zeros((self.nb, 2)))[1]
        if self.direct:
            return _factor(self.hess) is not None
        probe = rng.standard_normal((self.nb, 2))
        return self.solve(probe, 0.0) is not None


def _project(model: ArrayModel, u: np.ndarray, movable: np.ndarray, cons: np.ndarray):
    """Smallest displacement of the ``movable`` tips that puts every pair in ``cons``
    at the contact distance (Gauss-Newton on the constraints); None if infeasible."""
    target = model.two_r + model.d0
    ca, cb = _position(movable, cons[:, 0]), _position(movable, cons[:, 1])
    ra, rb = np.flatnonzero(ca >= 0), np.flatnonzero(cb >= 0)
    ca, cb = 2 * ca[ra], 2 * cb[rb]
    sa, sb = model.sites[cons[:, 0]], model.sites[cons[:, 1]]
    uu = u.copy()
    box = np.array(model.box)
    for _ in range(30):
        d = (sa + uu[cons[:, 0]]) - (sb + uu[cons[:, 1]])
        if box[0] > 0:
            d -= box * np.rint(d / box)
        r = np.sqrt((d * d).sum(1))
        c = r - target
        if np.abs(c).max() < 1e-13:
            return uu
        n = d / r[:, None]
        jac = np.zeros((cons.shape[0], 2 * movable.size))
        jac[ra, ca] = n[ra, 0]  # a pair's two tips are different unknowns
        jac[ra, ca + 1] = n[ra, 1]
        jac[rb, cb] = -n[rb, 0]
        jac[rb, cb + 1] = -n[rb, 1]
        y, *_ = np.linalg.lstsq(jac @ jac.T, c, rcond=1e-12)
        step = -(jac.T @ y).reshape(-1, 2)
        if np.abs(step).max() > 0.5:  # not a small adjustment: refuse
            return None
        uu[movable] += step
    return None


def _position(sorted_wires: np.ndarray, wires: np.ndarray) -> np.ndarray:
    """Index of each of ``wires`` in ``sorted_wires``, -1 where absent."""
    pos = np.searchsorted(sorted_wires, wires)
    hit = pos < sorted_wires.size
    hit[hit] = sorted_wires[pos[hit]] == wires[hit]
    return np.where(hit, pos, -1)


def _compliance(model: ArrayModel, wires: np.ndarray) -> np.ndarray:
    """Tip compliance ``l^3`` of ``wires`` (dimensionless), 0 for fixed wires."""
    return np.where(model.fixed[wires], 0.0, model.ell[wires] ** 3)


def _zip(model: ArrayModel, u: np.ndarray, bundles: Bundles, root: int, t: float,
         contacts: ContactLog) -> int:
    """Close the pairs of a freshly merged bundle that cannot stay open.

    A rigid bundle would freeze the fourth side of a 2 x 2 bundle open (the
    two pairs meet at one contact first).  In the etchant the tips of such a
    pair pull together as soon as the van der Waals stiffness
    ``2.5 a / g^3.5`` exceeds the series stiffness of their two
    cantilevers (the same tangency that sets the pair snap-in; fixed
    boundary wires count as infinitely stiff), so such a pair is closed:
    the tips within ``options.zip_hops`` contacts of it take the smallest
    displacement that puts it, and every contact among them, at the contact
    distance.  A closure that would need more than half a wall gap, or
    bring any other pair below contact, is not made.
    """
    formed = 0
    rejected: set[tuple[int, int]] = set()
    opts = model.options
    for _ in range(opts.zip_rounds):
        both = model.pairs_touching(bundles.members(root), True)
        gap = model.gaps(u, both)[0]
        idx = both[gap < model.g_on]
        gap = gap[gap < model.g_on]
        if idx.size == 0:
            return formed
        cinv = _compliance(model, model.pi[idx]) + _compliance(model, model.pj[idx])
        g = gap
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
        movable = np.array(sorted(k for k in contacts.near((a, b), opts.zip_hops)
                                  if not model.fixed[k]), dtype=np.int64)
        ms = set(movable.tolist())
        cons = [(x, y) for x in ms for y in contacts.neighbours.get(x, ()) if x < y or y not in ms]
        cons = np.array([*sorted(set(cons)), pick], dtype=np.int64).reshape(-1, 2)
        trial = _project(model, u, movable, cons) if movable.size else None
        if trial is not None:
            g_t = model.gaps(trial, model.pairs_touching(movable))[0]
            if g_t.size and g_t.min() < model.d0 * (1.0 - 1e-9):
                trial = None
        if trial is None:
            rejected.add(pick)
            continue
        u[:] = trial
        formed += contacts.add(a, b, t)
    return formed


class _View:
    """The degrees of freedom being relaxed: every free bundle, or a region.

    ``wires`` are the wires whose springs count, ``pi``/``pj`` (``sel`` into
    the neighbour list) the pairs that touch them, ``dof`` maps every wire to
    its bundle unknown (-1: fixed or outside the region).
    """

    def __init__(self, model: ArrayModel, bundles: Bundles, region=None):
        dof, nb, mass = bundles.dof()
        if region is not None:
            mark = np.zeros(model.n, bool)
            mark[bundles.label[region]] = True
            inside = mark[bundles.label]
            used = np.zeros(nb, bool)
            used[dof[inside & (dof >= 0)]] = True
            keep = np.flatnonzero(used)
            remap = np.full(max(nb, 1), -1, np.int64)  # nb = 0: every bundle fixed
            remap[keep] = np.arange(keep.size)
            dof = np.where(inside & (dof >= 0), remap[np.maximum(dof, 0)], -1)
            nb, mass = keep.size, mass[keep]
            self.wires = np.flatnonzero(inside)
            self.sel = select_pairs(model.pi, model.pj, inside, False)
        else:
            self.wires = None
            self.sel = None
        self.local = region is not None
        self.dof, self.nb, self.mass = dof, nb, mass
        self.mdiag = mass.astype(float)  # drag of each bundle
        self.list_id = model.list_id
        self._kappa = self._h_s = self._row = None
        self._set_pairs(model)

    def _set_pairs(self, model):
        if self.sel is None:
            self.pi, self.pj, self.coef = model.pi, model.pj, model.coef()
        else:
            self.pi, self.pj = model.pi[self.sel], model.pj[self.sel]
            self.coef = model.coef()[self.sel]
        self.wire_dof = self.dof if self.wires is None else self.dof[self.wires]
        if self.wires is None:
            self.free_wires = np.flatnonzero(self.dof >= 0)
        else:
            self.free_wires = self.wires[self.wire_dof >= 0]

    def refresh(self, model: ArrayModel, bundles: Bundles):
        """Follow a rebuilt neighbour list."""
        if self.list_id != model.list_id:
            if self.local:
                inside = np.zeros(model.n, bool)
                inside[self.wires] = True
                self.sel = select_pairs(model.pi, model.pj, inside, False)
            self.list_id = model.list_id
            self._set_pairs(model)

    def _rows_of(self, model: ArrayModel) -> np.ndarray:
        return model.all_wires if self.wires is None else self.wires

    def _springs(self, model: ArrayModel, u, want_hessian: bool):
        """:meth:`ArrayModel.springs` of the view's wires (linear law: cached stiffness)."""
        if model.elastica is not None:
            return model.springs(u, want_hessian, wires=self.wires)
        if self._kappa is None:  # the lengths are fixed during one relaxation
            ell = model.ell if self.wires is None else model.ell[self.wires]
            self._kappa = ell**-3
            self._h_s = np.zeros((ell.size, 3))
            self._h_s[:, 0] = self._kappa
            self._h_s[:, 2] = self._kappa
        energy, grad = spring_terms(u, self._rows_of(model), self._kappa, True)
        return energy, grad, self._h_s

    def evaluate(self, model: ArrayModel, u, lab, want_hessian=True):
        """Energy (of the view's springs and pairs), wire-gradient rows, blocks."""
        e_s, g_s, h_s = self._springs(model, u, want_hessian)
        if self.wires is None:
            e_p, g_p, h_p, gap, _ = pair_terms(self.pi, self.pj, model.sites, u, model.box[0],
                                               model.box[1], lab, self.coef, model.two_r,
                                               model.g_on, model.width, want_hessian)
        else:  # gradient rows of the view's wires only
            if self._row is None:
                self._row = np.full(model.n, -1, np.int64)
                self._row[self.wires] = np.arange(self.wires.size)
            e_p, g_p, h_p, gap, _ = pair_terms_rows(
                self.pi, self.pj, model.sites, u, model.box[0], model.box[1], lab, self.coef,
                model.two_r, model.g_on, model.width, want_hessian, self._row, self.wires.size)
        return e_s + e_p, g_s + g_p, h_s, h_p, gap

    def energy(self, model: ArrayModel, u, lab) -> float:
        if model.elastica is not None or self._kappa is None:
            e_s = self._springs(model, u, False)[0]
        else:
            e_s = spring_terms(u, self._rows_of(model), self._kappa, False)[0]
        return e_s + pair_energy(self.pi, self.pj, model.sites, u, model.box[0],
                                 model.box[1], lab, self.coef, model.two_r, model.g_on,
                                 model.width)


def _merge_contacts(model: ArrayModel, u, bundles: Bundles, t: float,
                    contacts: ContactLog, subset=None) -> int:
    """Turn gaps within ``contact_eps`` of contact into contacts; returns how many formed.

    Only the pairs in ``subset`` (indices into the neighbour list; default
    all) can be new contacts: those touching the wires that moved.
    """
    formed = 0
    eps = model.options.contact_eps
    pool = np.arange(model.pi.size) if subset is None else np.asarray(subset)
    while True:
        lab = bundles.label
        pool = pool[lab[model.pi[pool]] != lab[model.pj[pool]]]
        gap, dvec = model.gaps(u, pool)
        near = gap < model.d0 + eps
        pool, gap, dvec = pool[near], gap[near], dvec[near]
        if pool.size == 0:
            return formed
        best = int(np.argmin(gap))
        k = int(pool[best])
        gap_k, dvec_k = gap[best], dvec[best]
        i, j = int(model.pi[k]), int(model.pj[k])
        ri, rj = lab[i], lab[j]
        excess = gap_k - model.d0
        # move the free, lighter bundle by the remaining gap, along the line of centres
        move_j = bundles.fixed[ri] or (not bundles.fixed[rj]
                                       and bundles.size[rj] <= bundles.size[ri])
        members_i, members_j = bundles.members(ri), bundles.members(rj)
        if move_j:
            u[members_j] += excess * dvec_k
        else:
            u[members_i] -= excess * dvec_k
        bundles.union(i, j)
        formed += contacts.add(i, j, t)
        # other pairs of the two bundles that touch too (within contact_eps)
        members = np.concatenate((members_i, members_j))
        touching = model.pairs_touching(members)
        both = touching[np.isin(model.pi[touching], members)
                        & np.isin(model.pj[touching], members)]
        g_b = model.gaps(u, both)[0]
        for q in both[g_b < model.d0 + eps]:
            formed += contacts.add(int(model.pi[q]), int(model.pj[q]), t)
        if model.params.zipping:
            formed += _zip(model, u, bundles, int(bundles.label[i]), t, contacts)
        # the moved wires may now touch others
        pool = np.concatenate((pool, touching))


def _region(model: ArrayModel, dw: np.ndarray, dmax: float) -> np.ndarray:
    """Wires moving by more than ``local_fraction`` of the largest move, plus neighbours."""
    opts = model.options
    inside = np.sqrt((dw * dw).sum(1)) > opts.local_fraction * dmax
    for _ in range(opts.local_hops):
        grow = select_pairs(model.pi, model.pj, inside, False)
        inside[model.pi[grow]] = True
        inside[model.pj[grow]] = True
    return np.flatnonzero(inside)


def _components(model: ArrayModel, region: np.ndarray) -> list[np.ndarray]:
    """The region split into groups of wires linked by listed pairs."""
    inside = np.zeros(model.n, bool)
    inside[region] = True
    both = select_pairs(model.pi, model.pj, inside, True)
    graph = sp.coo_matrix((np.ones(both.size), (model.pi[both], model.pj[both])),
                          shape=(model.n, model.n))
    _, label = connected_components(graph, directed=False)
    label = label[region]
    order = np.argsort(label, kind="stable")
    cuts = np.flatnonzero(np.diff(label[order])) + 1
    return [np.sort(g) for g in np.split(region[order], cuts)]


class _PartFailed(Exception):
    """A part did not reach equilibrium within its budget (``options.part_iterations``)."""


def _bundle_closure(bundles: Bundles, wires: np.ndarray) -> np.ndarray:
    """Every wire of every bundle that has a wire in ``wires`` (sorted)."""
    roots = np.unique(bundles.label[wires])
    return np.unique(np.concatenate([bundles.members(r) for r in roots]))


class _PartContacts:
    """The contacts among the wires of a part, in the part's numbering.

    A view of the array's :class:`ContactLog` (nothing is copied): a
    contact formed in the part is added to the array's log and its two
    bundles are merged in the array's :class:`Bundles` at once.  ``grow``
    collects the halo wires that new contacts reached.
    """

    def __init__(self, log: ContactLog, bundles: Bundles, wires: np.ndarray,
                 frozen: np.ndarray):
        self.log, self.bundles = log, bundles
        self.wires = wires.tolist()
        self.local = {w: q for q, w in enumerate(self.wires)}
        self.frozen = frozen
        self.grow: list[int] = []
        self.pairs = self  # ``key in part.pairs``
        self.neighbours = self  # ``part.neighbours.get(q, ())``

    def __contains__(self, key) -> bool:
        i, j = self.wires[key[0]], self.wires[key[1]]
        return (min(i, j), max(i, j)) in self.log.pairs

    def get(self, q: int, default=()):
        partners = self.log.neighbours.get(self.wires[q])
        if not partners:
            return default
        local = self.local
        return [local[w] for w in partners if w in local]

    near = ContactLog.near

    def add(self, a: int, b: int, t: float) -> bool:
        i, j = self.wires[a], self.wires[b]
        if not self.log.add(i, j, t):
            return False
        self.bundles.union(i, j)
        self.grow += [w for w, q in ((i, a), (j, b)) if self.frozen[q]]
        return True


def _part_bundles(fixed: np.ndarray, label: np.ndarray,
                  options: MechanicsOptions = DEFAULT_OPTIONS) -> Bundles:
    """:class:`Bundles` of a part: wires with equal ``label`` (the array's) form one.

    Each bundle's root is its first wire in the part's numbering.
    """
    out = Bundles(fixed, options)
    order = np.argsort(label, kind="stable")
    ordered = label[order]
    first = np.r_[True, ordered[1:] != ordered[:-1]]
    starts = np.flatnonzero(first)
    roots = order[starts]
    out.label[order] = roots[np.cumsum(first) - 1]
    out.size[roots] = np.diff(np.r_[starts, label.size])
    out.fixed[roots] = np.logical_or.reduceat(fixed[order], starts)
    if out._members is not None:
        for root, lo, hi in zip(roots.tolist(), starts.tolist(),
                                np.r_[starts[1:], label.size].tolist(), strict=True):
            if hi - lo > 1:
                out._members[root] = order[lo:hi].tolist()
    return out


def _relax_part(model: ArrayModel, u: np.ndarray, bundles: Bundles, t: float,
                contacts: ContactLog, rng: np.random.Generator, tol: float,
                region: np.ndarray, info: RelaxInfo) -> bool:
    """Relax the bundles of ``region`` on a model of those wires and their neighbours.

    The region's bundles (``core``) are free; the wires listed as their
    neighbours (the halo) are fixed where they are, as in a local view.
    The relaxation runs on :meth:`ArrayModel.subset`, so it costs what the
    region costs whatever the size of the array.  Its displacements are
    copied back and its contacts go straight into the array's log and
    bundles; when a contact reaches a halo wire, that wire's bundle joins
    the core and the part is relaxed again.  False (and nothing done) if
    the part cannot be cut out of a periodic array (:meth:`ArrayModel.subset`
    returns None).  Raises :class:`_PartFailed` if the part does not reach
    equilibrium within ``options.part_iterations`` (at least
    ``options.iterations_per_wire`` per wire of the part), after copying
    back the valid state it reached.
    """
    opts = model.options
    core = _bundle_closure(bundles, region)
    for _ in range(opts.grow_rounds):
        wires = model.neighbours_of(core)
        frozen = _position(core, wires) < 0
        u_sub = u[wires]
        sub = model.subset(wires, frozen, u_sub)
        if sub is None:  # wraps around too much of a periodic box
            return False
        part_log = _PartContacts(contacts, bundles, wires, frozen)
        budget = max(opts.part_iterations, opts.iterations_per_wire * sub.n)
        try:
            part = relax(sub, u_sub, _part_bundles(sub.fixed, bundles.label[wires], opts), t,
                         part_log, rng, tol, budget=budget)
        except ConvergenceError as exc:
            part, failure = None, exc
        # a part that failed keeps what it did too (a valid state: contacts at
        # D0, no overlap); its frozen halo may have held it off equilibrium
        u[wires[~frozen]] = u_sub[~frozen]
        if part is None:
            info.iterations += budget
            raise _PartFailed(str(failure))
        info.iterations += part.iterations
        info.kicks += part.kicks
        info.contacts += part.contacts
        if not part_log.grow:
            return True
        core = _bundle_closure(bundles, np.concatenate((core, part_log.grow)))
    return True


def relax(model: ArrayModel, u: np.ndarray, bundles: Bundles, t: float, contacts: list,
          rng: np.random.Generator, tol: float, budget: int | None = None,
          stop_at_contact: bool = False) -> RelaxInfo:
    """Relax ``u`` (in place) to mechanical equilibrium at the model's current time.

    Parameters
    ----------
    model : ArrayModel
        With ``set_time(t)`` already called; ``model.options`` (a
        :class:`~condperc.mechanics.MechanicsOptions`) holds the solver's knobs.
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
    budget : int, optional
        Iterations allowed (default ``max(max_iterations, iterations_per_wire * N)``
        of ``model.options``).
    stop_at_contact : bool
        Return (not converged) as soon as a contact has formed.

    Returns
    -------
    RelaxInfo

    Raises
    ------
    ConvergenceError
        If no equilibrium is reached within ``budget`` iterations.

    Notes
    -----
    One iteration costs one or two linear solves with the ``2 n_b x 2 n_b``
    bundle Hessian (``n_b`` free bundles in the array or the local region):
    direct up to ``options.welded_direct_max`` unknowns, else preconditioned CG, ``O(n_b)``
    per CG iteration; plus ``O(N)`` vectorised bookkeeping.
    """
    opts = model.options
    info = RelaxInfo()
    sigma = sigma_mem = 0.0
    pd_here = False  # a positive-definite Hessian was factorised at (almost) this point
    info.contacts += _merge_contacts(model, u, bundles, t, contacts)
    view = _View(model, bundles)
    pending: list[np.ndarray] = []  # further regions to relax before the global check
    stalled = False  # the last extracted regions did not move: take a global step
    if budget is None:
        budget = max(opts.max_iterations, opts.iterations_per_wire * model.n)
    failures = 0  # parts that did not reach equilibrium
    failed = None  # wires of the parts that failed (relaxed as views from then on)
    batch = -1  # iteration count when the current batch of local views began
    while info.iterations < budget:
        if stop_at_contact and info.contacts:
            return info  # not converged: the caller only asked whether a contact forms
        if view.nb == 0:
            if not view.local:
                info.converged = True
                return info
            stalled = stalled or (not pending and info.iterations == batch)
            view = _View(model, bundles, pending.pop(0) if pending else None)
            continue
        model.update_list(u, wires=view.wires)
        view.refresh(model, bundles)
        lab = bundles.label
        nb, dof = view.nb, view.dof
        energy, gw, h_s, h_p, _ = view.evaluate(model, u, lab)
        lin = _Linear(view, gw, h_s, h_p, lab, opts)
        grad = lin.grad.ravel()
        res = float(np.max(np.abs(grad)))
        info.residual = res
        if res < tol:
            if view.local:
                # the region is at equilibrium: on to the next, then the whole
                # array.  If no region of the batch needed an iteration, the
                # soft mode lies elsewhere: the next damped step is taken on
                # the whole view (else the same regions would be chosen again)
                stalled = stalled or (not pending and info.iterations == batch)
                view = _View(model, bundles, pending.pop(0) if pending else None)
                sigma, pd_here = 0.0, False
                continue
            if pd_here or lin.positive_definite(rng):
                info.converged = True
                return info
            # a stationary point that is not a minimum: kick off it
            free = dof >= 0
            u[free] += opts.kick * rng.standard_normal((int(free.sum()), 2))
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
        fw = view.free_wires
        if not newton and not view.local:
            # a snap somewhere: relax only around it (the rest is at equilibrium
            # up to the small adjustment of the etch step, done afterwards)
            dw = np.zeros_like(u)
            dw[fw] = d[dof[fw]]
            region = _region(model, dw, dmax)
            if region.size <= opts.local_max * model.n and not stalled:
                # separate snaps are relaxed one at a time, each at its own pace
                pending = _components(model, region)
                # arrays of extract_min wires or more relax each region on a
                # model of that region alone (_relax_part), so that its cost does
                # not grow with the array.  A region whose part failed is relaxed
                # as a view from then on (in this relaxation), the others still
                # by parts; after part_failures failed parts, every region is
                if (model.n >= opts.extract_min and model.parent is None
                        and failures < opts.part_failures):
                    before = info.iterations
                    rest = []
                    for c in pending:
                        if failed is not None and failed[c].any():
                            rest.append(c)
                            continue
                        try:
                            if not _relax_part(model, u, bundles, t, contacts, rng, tol, c,
                                               info):
                                rest.append(c)
                        except _PartFailed:
                            failures += 1
                            stalled = True
                            if failed is None:
                                failed = np.zeros(model.n, bool)
                            failed[c] = True
                    pending = rest
                    # nothing moved (the soft mode reaches beyond the regions),
                    # or a part failed: the next step is taken on the whole array
                    stalled = stalled or (not pending and info.iterations == before)
                    if not pending:
                        view = _View(model, bundles)
                        sigma, pd_here = 0.0, False
                        continue
                view = _View(model, bundles, pending.pop(0))
                batch = info.iterations
                continue
        # Newton: the full step, or less within the trust radius.  Damped (a
        # snap): the direction of the implicit overdamped flow, stepped to
        # the trust radius, so a snap takes a few steps whatever sigma is.
        trust = opts.welded_trust
        alpha = min(1.0, trust / dmax) if newton else trust / dmax
        alpha = min(alpha, 0.25 * model.skin / dmax)
        cross_gap = model.d0 * (1.0 - 1e-9)
        u0 = u[fw]  # the free wires at the start of the line search (a copy)
        for _ in range(40):  # backtracking line search, trial points written into u
            # contact events: each bundle stops where its first contact forms
            step, n_hit, max_move = trial_step(
                view.pi, view.pj, model.sites, u, u0, d, dof, model.box[0], model.box[1],
                lab, model.two_r, model.two_r + model.d0, alpha, fw, cross_gap)
            e_t = view.energy(model, u, lab)
            slope = float(grad @ (step[:, None] * d).ravel())
            tiny = abs(e_t - energy) <= 1e-12 * max(1.0, abs(energy))
            if (e_t <= energy + 1e-4 * slope or tiny or (n_hit and e_t <= energy)
                    or (newton and max_move < opts.noise_step)):
                break
            alpha *= 0.5
        else:
            u[fw] = u0  # no acceptable trial: back to the start
            sigma = max(4.0 * sigma, 1e-3 * scale)
            pd_here = False
            continue
        stalled = False
        # a converged Newton solve met no negative curvature: the minimum is
        # confirmed (LU: exactly; CG: unless the gradient had no component
        # along the soft mode, e.g. an exactly symmetric array, which the
        # random probe of positive_definite then checks)
        pd_here = (newton and not view.local
                   and (lin.direct or lin.cg_iterations > 0)
                   and max_move < 1e-6)
        if not newton:
            sigma *= opts.welded_sigma_decrease
        if n_hit:
            n_new = _merge_contacts(model, u, bundles, t, contacts, view.sel)
            if n_new:
                info.contacts += n_new
                pd_here = False
                sigma = 0.0  # try Newton on the new bundles first
                view = _View(model, bundles, view.wires if view.local else None)
    raise ConvergenceError(
        f"relaxation: no equilibrium at etch time {t:g} after {budget} iterations "
        f"(force residual {info.residual:.3g} in units of k_ref g0, tolerance {tol:g})"
    )
