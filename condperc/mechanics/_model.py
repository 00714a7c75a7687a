"""The physical model of the etched array in dimensionless form.

Units inside the mechanics: lengths over the wall gap ``g0``; forces over
``k_ref * g0`` with ``k_ref = 3 E I / L_ref^3`` the tip stiffness of the
longest wire at the current etch time (``L_ref = max_k L_k``); energies over
``k_ref * g0^2``.  In these units

* the restoring energy of wire k is ``|u_k|^2 / (2 l_k^3)`` with
  ``l_k = L_k / L_ref`` (linear cantilever), or the elastica energy
  (:func:`condperc.physics.elastica_load` integrated);
* a pair of tips a gap ``g`` apart has ``U = -(2/3) a_ij / g^1.5`` with
  ``a_ij = (lambda_ref / 3) min(l_i, l_j)`` and
  ``lambda_ref = C L_ref^4 / (E I g0^3.5)`` (:func:`condperc.physics.dimensionless_group`),
  switched off smoothly (C2) over the last fifth of the interaction cut-off.

So the mechanics depends on ``lambda(t)``, ``R/g0``, ``D0/g0``, the cut-off
over ``g0`` and the length factors only, as the design requires.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from .. import physics
from .._errors import ParameterError
from .._params import Params
from ._kernels import (
    max_moved,
    neighbour_pairs,
    pair_adjacency,
    pair_gaps,
    pair_terms,
    select_pairs,
    touching_pairs,
)
from ._options import MechanicsOptions, resolve_options

__all__ = ["ArrayModel"]

#: Fraction of the interaction cut-off over which the attraction is switched
#: off (C2 quintic).  Part of the force law, not a solver knob, so it is not
#: a field of MechanicsOptions.  Nearest neighbours (gap <= g0) are never inside the
#: switching window for the default cut-off (25 nm = 2.5 g0).
SWITCH_FRACTION = 0.2



class _Elastica:
    """Tip force-deflection law of the elastica, tabulated once.

    ``alpha(delta)`` is the load ``F L^2 / (E I)`` that bends the tip by
    ``delta = |u| / L`` (:func:`condperc.physics.elastica_load`), ``A`` its
    integral (the bending energy over ``E I / L``).
    """

    def __init__(self):
        # scipy.interpolate is slow to import and only the elastica needs it
        from scipy.interpolate import PchipInterpolator

        _, dmax = 0.0, float(physics.elastica_deflection(physics._ALPHA_MAX))
        self.delta_max = 0.999 * dmax
        delta = np.linspace(0.0, self.delta_max, 2001)
        alpha = physics.elastica_load(delta)
        self.alpha = PchipInterpolator(delta, alpha)
        self.dalpha = self.alpha.derivative()
        self.energy = self.alpha.antiderivative()


class ArrayModel:
    """Geometry, lengths and forces of one array (dimensionless units).

    Parameters
    ----------
    params : Params
    length_factors : ndarray (N,)
        ``s_k``; wire k is exposed by ``v0 t s_k``.
    options : MechanicsOptions, optional
        The solver's knobs (default :data:`._options.DEFAULT_OPTIONS`); the
        relaxations read them from the model (``model.options``), and a
        :meth:`subset` inherits them.

    Notes
    -----
    The Verlet skin (``options.skin``, 2 g0 by default) is wide: the list
    then also holds the diagonal neighbours, so rebuilds are rare during
    cascades, when the relaxation is local and an O(N) rebuild would
    dominate its cost.
    """

    def __init__(self, params: Params, length_factors: np.ndarray,
                 options: MechanicsOptions | None = None):
        p = params
        self.options = options = resolve_options(options)
        self.skin = skin = options.skin
        g0 = p.wall_gap
        self.params = p
        self.g0 = g0
        self.rows, self.cols = p.rows, p.cols
        self.n = p.rows * p.cols
        self.all_wires = np.arange(self.n)
        self.two_r = 2.0 * p.radius / g0
        self.pitch = p.pitch / g0
        self.d0 = p.contact_distance / g0
        cut = p.interaction_cutoff / g0
        self.width = SWITCH_FRACTION * cut
        self.g_on = cut - self.width
        self.s = np.asarray(length_factors, dtype=float)
        r, c = np.divmod(np.arange(self.n), p.cols)
        self.sites = np.column_stack((c * self.pitch, r * self.pitch)).astype(float)
        if p.boundary == "rigid":
            self.fixed = (r == 0) | (r == p.rows - 1) | (c == 0) | (c == p.cols - 1)
        else:
            self.fixed = np.zeros(self.n, bool)
        self.list_radius = self.two_r + cut + skin
        if p.boundary == "periodic":
            self.box = (p.cols * self.pitch, p.rows * self.pitch)
            if min(self.box) <= 2.0 * (self.list_radius + skin):
                raise ParameterError(
                    f"rows, cols: a periodic array of {p.rows} x {p.cols} wires is smaller "
                    f"than twice the interaction range; use at least "
                    f"{int(np.ceil(2 * (self.list_radius + skin) / self.pitch)) + 1} per side"
                )
        else:
            self.box = (0.0, 0.0)
        self.elastica = _Elastica() if p.bending == "elastica" else None
        self._list_u = None
        self.list_id = 0
        self.pi = np.empty(0, np.int64)
        self.pj = np.empty(0, np.int64)
        self._adjacency = None
        self.parent = None  # an ArrayModel.subset: the model it was cut from
        # solver state kept between relaxations (the sliding solver's system of
        # all free wires: its Hessian's pattern and symbolic factorisation
        # last as long as the neighbour list)
        self.solver_cache: dict = {}
        self.set_time(1.0)

    # -- time dependence --------------------------------------------------
    def set_time(self, t: float) -> None:
        """Set the exposed lengths to those at etch time ``t``."""
        p = self.params
        self.t = float(t)
        self.lengths = p.v0 * self.t * self.s  # metres
        self.l_ref = float(self.lengths.max())
        self.ell = self.lengths / self.l_ref
        self.lam_ref = float(physics.dimensionless_group(self.l_ref, p.radius, p.wall_gap,
                                                         p.youngs_modulus, p.hamaker))
        self.k_ref = float(physics.cantilever_stiffness(self.l_ref, p.radius,
                                                        p.youngs_modulus))
        self.q = self.l_ref / self.g0
        # a contact's tangential stiffness in units of k_ref (sliding model)
        self.k_f = float(p.contact_friction) / self.k_ref
        self._coef = None

    def force_unit(self) -> float:
        """Newtons per dimensionless force unit at the current time."""
        return self.k_ref * self.g0

    # -- neighbour list ---------------------------------------------------
    def positions(self, u: np.ndarray) -> np.ndarray:
        return self.sites + u

    def update_list(self, u: np.ndarray, force: bool = False, wires=None) -> bool:
        """Rebuild the neighbour list if a tip moved more than half the skin; True if rebuilt.

        ``wires``: only these can have moved since the last check.
        """
        if not force and self._list_u is not None:
            moved = max_moved(u, self._list_u, self.all_wires if wires is None else wires)
            if moved < 0.5 * self.skin / np.sqrt(2.0):
                return False
        x = self.positions(u)
        box = np.array(self.box)
        if box[0] == 0 or min(box) >= 3.0 * self.list_radius:
            # cell list (numba): the same pairs as the k-d tree, 3x faster
            self.pi, self.pj = neighbour_pairs(x, self.list_radius, box[0], box[1])
        else:  # a periodic box less than three cells wide
            tree = cKDTree(np.mod(x, box), boxsize=box)
            pairs = tree.query_pairs(self.list_radius, output_type="ndarray")
            if pairs.size:
                pairs = pairs[np.lexsort((pairs[:, 1], pairs[:, 0]))]
            else:
                pairs = np.empty((0, 2), np.int64)
            self.pi = np.ascontiguousarray(pairs[:, 0], dtype=np.int64)
            self.pj = np.ascontiguousarray(pairs[:, 1], dtype=np.int64)
        self._list_u = u.copy()
        self._coef = None
        self._adjacency = None
        self.list_id += 1
        return True

    def pairs_touching(self, wires: np.ndarray, both: bool = False) -> np.ndarray:
        """Sorted indices of the listed pairs with either (or ``both``) ends in ``wires``.

        ``wires`` must not repeat.  Arrays of ``options.adjacency_min`` wires
        or more use the per-wire adjacency of the list (cost proportional to
        the set), smaller ones one pass over the pairs; the result is the same.
        """
        wires = np.asarray(wires, dtype=np.int64)
        if self.n < self.options.adjacency_min:
            mask = np.zeros(self.n, bool)
            mask[wires] = True
            return select_pairs(self.pi, self.pj, mask, both)
        if self._adjacency is None:
            indptr, pair_of = pair_adjacency(self.pi, self.pj, self.n)
            self._adjacency = (indptr, pair_of, np.zeros(self.n, bool))
        indptr, pair_of, mark = self._adjacency
        return touching_pairs(indptr, pair_of, self.pi, self.pj, wires, mark, both)

    def neighbours_of(self, wires: np.ndarray) -> np.ndarray:
        """The wires listed as neighbours of ``wires`` (sorted, ``wires`` included)."""
        k = self.pairs_touching(wires)
        return np.union1d(wires, np.concatenate((self.pi[k], self.pj[k])))

    def subset(self, wires: np.ndarray, frozen: np.ndarray,
               u: np.ndarray) -> ArrayModel | None:
        """The model of ``wires`` alone (sorted global indices), at the current time.

        Wire ``q`` of the subset is wire ``wires[q]`` of this model, with the
        same length, stiffness and units (``l_ref``, ``lam_ref`` stay those
        of the whole array); the wires flagged ``frozen`` are fixed.  A
        periodic array is unwrapped around the first wire; None if the
        unwrapped wires would reach around the box (their extent exceeds
        the box minus twice the list radius and skin).  ``u`` (the subset's
        displacements) builds its neighbour list.
        """
        sites = self.sites[wires]
        if self.box[0] > 0:
            box = np.array(self.box)
            d = sites - sites[0]
            d -= box * np.rint(d / box)
            if np.any(np.ptp(d, axis=0) > box - 2.0 * (self.list_radius + self.skin)):
                return None
            sites = sites[0] + d
        sub = object.__new__(ArrayModel)
        sub.__dict__.update({k: v for k, v in self.__dict__.items()
                             if k in ("params", "options", "skin", "g0", "two_r", "pitch", "d0", "width", "g_on",
                                      "list_radius", "elastica", "t", "l_ref", "lam_ref",
                                      "k_ref", "q")})
        sub.rows, sub.cols = 1, wires.size
        sub.n = wires.size
        sub.all_wires = np.arange(sub.n)
        sub.s = self.s[wires]
        sub.lengths = self.lengths[wires]
        sub.ell = self.ell[wires]
        sub.sites = sites
        sub.fixed = self.fixed[wires] | frozen
        sub.box = (0.0, 0.0)
        sub._list_u = None
        sub.list_id = 0
        sub.pi = np.empty(0, np.int64)
        sub.pj = np.empty(0, np.int64)
        sub._coef = None
        sub._adjacency = None
        sub.solver_cache = {}
        sub.parent = self
        sub.update_list(u, force=True)
        return sub

    def coef(self) -> np.ndarray:
        """``a_ij`` of every listed pair; 0 for pairs that do not attract.

        With ``neighbours = "lattice"`` only the four lattice neighbours of
        a wire (rest sites one pitch apart) attract it; every pair keeps its
        hard core (contact events see all listed pairs).
        """
        if self._coef is None:
            coef = (self.lam_ref / 3.0) * np.minimum(self.ell[self.pi], self.ell[self.pj])
            if self.params.neighbours == "lattice":
                d = self.sites[self.pi] - self.sites[self.pj]
                if self.box[0] > 0:
                    box = np.array(self.box)
                    d -= box * np.rint(d / box)
                coef = np.where(np.abs(np.hypot(d[:, 0], d[:, 1]) - self.pitch)
                                < 1e-6 * self.pitch, coef, 0.0)
            self._coef = coef
        return self._coef

    # -- energy -----------------------------------------------------------
    def springs(self, u: np.ndarray, want_hessian: bool = True, wires=None):
        """Bending energy, its gradient (N, 2) and 2x2 blocks (N, 3).

        With ``wires`` (indices), only those wires: energy of their springs,
        and arrays of their length.
        """
        if wires is not None:
            full = self.ell
            try:
                self.ell = full[wires]
                return self.springs(u[wires], want_hessian)
            finally:
                self.ell = full
        if self.elastica is None:
            kappa = self.ell**-3
            energy = 0.5 * float(np.sum(kappa * np.einsum("ij,ij->i", u, u)))
            grad = kappa[:, None] * u
            blocks = None
            if want_hessian:
                blocks = np.zeros((u.shape[0], 3))
                blocks[:, 0] = kappa
                blocks[:, 2] = kappa
            return energy, grad, blocks
        el = self.elastica
        q, ell = self.q, self.ell
        r = np.sqrt(np.einsum("ij,ij->i", u, u))
        delta = r / (ell * q)
        if np.any(delta > el.delta_max):
            k = int(np.argmax(delta))
            raise ParameterError(
                f"bending: wire {k} is bent by {delta[k]:.2f} of its length, beyond the "
                f"tabulated elastica ({el.delta_max:.2f}); use bending='linear'"
            )
        energy = float(np.sum(q * q / (3.0 * ell) * el.energy(delta)))
        f = q / (3.0 * ell**2) * el.alpha(delta)
        df = el.dalpha(delta) / (3.0 * ell**3)
        safe = np.where(r > 0, r, 1.0)
        nvec = np.where(r[:, None] > 0, u / safe[:, None], 0.0)
        grad = f[:, None] * nvec
        blocks = None
        if want_hessian:
            f_over_r = np.where(r > 1e-12 * ell * q, f / safe, df)
            nx, ny = nvec[:, 0], nvec[:, 1]
            blocks = np.column_stack((
                df * nx * nx + f_over_r * (1 - nx * nx),
                (df - f_over_r) * nx * ny,
                df * ny * ny + f_over_r * (1 - ny * ny),
            ))
        return energy, grad, blocks

    def gaps(self, u: np.ndarray, subset=None):
        """Gaps and unit vectors (j to i) of the listed pairs, or of ``subset``."""
        pi, pj = (self.pi, self.pj) if subset is None else (self.pi[subset], self.pj[subset])
        return pair_gaps(pi, pj, self.sites, u, self.box[0], self.box[1], self.two_r)

    def pairs(self, u: np.ndarray, bundle: np.ndarray, want_hessian: bool = True,
              subset=None):
        """Van der Waals energy, gradient, pair blocks, gaps and directions.

        With ``subset`` (indices into the pair list), only those pairs.
        """
        pi, pj, coef = self.pi, self.pj, self.coef()
        if subset is not None:
            pi, pj, coef = pi[subset], pj[subset], coef[subset]
        return pair_terms(pi, pj, self.sites, u, self.box[0], self.box[1], bundle,
                          coef, self.two_r, self.g_on, self.width, want_hessian)
