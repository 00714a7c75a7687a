"""Compiled kernels of the mechanics: tip-tip van der Waals terms and Hessian assembly.

Everything here works in the dimensionless units of :mod:`._model` (lengths
over the wall gap, forces over ``k_ref * wall_gap``) and trusts its input:
the callers in :mod:`._model` and :mod:`._relax` validate.
"""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = ["assemble_hessian", "neighbour_pairs", "pair_terms", "pair_terms_rows"]


@njit(cache=True, fastmath=False)
def _switch(g, g_on, width):
    """C2 switch S(g) = 1 for g <= g_on, 0 for g >= g_on + width, and S', S''."""
    if g <= g_on:
        return 1.0, 0.0, 0.0
    x = (g - g_on) / width
    if x >= 1.0:
        return 0.0, 0.0, 0.0
    s = 1.0 - x * x * x * (10.0 - 15.0 * x + 6.0 * x * x)
    ds = -30.0 * x * x * (1.0 - x) * (1.0 - x) / width
    d2s = -60.0 * x * (1.0 - x) * (1.0 - 2.0 * x) / (width * width)
    return s, ds, d2s


@njit(cache=True, inline="always")
def _separation(sites, u, i, j, box_x, box_y):
    """Vector from tip j to tip i, minimum image when periodic (box_x > 0)."""
    dx = sites[i, 0] + u[i, 0] - sites[j, 0] - u[j, 0]
    dy = sites[i, 1] + u[i, 1] - sites[j, 1] - u[j, 1]
    if box_x > 0.0:
        dx -= box_x * np.rint(dx / box_x)
        dy -= box_y * np.rint(dy / box_y)
    return dx, dy


@njit(cache=True)
def pair_terms(pi, pj, sites, u, box_x, box_y, bundle, coef, two_r, g_on, width,
               want_hessian):
    """Energy, wire gradients and 2x2 Hessian blocks of the listed tip pairs.

    Parameters
    ----------
    pi, pj : int64 arrays (P,)
        Listed pairs.
    sites, u : float64 arrays (N, 2)
        Rest sites and displacements: tip k is at ``sites[k] + u[k]``.
    box_x, box_y : float
        Periodic box lengths, or 0 for an open array.
    bundle : int64 array (N,)
        Bundle label of every wire.  Pairs inside one bundle are skipped:
        the rigid bundle feels neither their net force nor their stiffness.
    coef : float64 array (P,)
        ``a_ij = C L_ov / (k_ref g0^3.5)`` of each pair.
    two_r : float
        Twice the radius (centre distance at zero gap).
    g_on, width : float
        The attraction is switched off smoothly between ``g_on`` and
        ``g_on + width`` (the interaction cut-off).
    want_hessian : bool

    Returns
    -------
    energy : float
    grad : (N, 2) gradient of the energy with respect to each tip
    hess : (P, 3) blocks (xx, xy, yy) of d2E/dx_i^2 for each pair (zeros when
        the pair is inactive)
    gap : (P,) gap of every pair, inactive ones included
    dvec : (P, 2) unit vectors from tip j to tip i
    """
    n = u.shape[0]
    # every tip in its own row: the same terms in the same order as the rows variant
    return pair_terms_rows(pi, pj, sites, u, box_x, box_y, bundle, coef, two_r, g_on, width,
                           want_hessian, np.arange(n), n)


@njit(cache=True)
def pair_terms_rows(pi, pj, sites, u, box_x, box_y, bundle, coef, two_r, g_on, width,
                    want_hessian, row, nrow):
    """:func:`pair_terms` with the gradient of tip k in row ``row[k]`` of an
    ``(nrow, 2)`` array (``row[k] < 0``: not returned).  The same terms are
    added in the same order, so the rows are bit-identical to those of
    :func:`pair_terms`.
    """
    p = pi.shape[0]
    grad = np.zeros((nrow, 2))
    hess = np.zeros((p, 3))
    gap = np.empty(p)
    dvec = np.empty((p, 2))
    energy = 0.0
    for k in range(p):
        i = pi[k]
        j = pj[k]
        dx, dy = _separation(sites, u, i, j, box_x, box_y)
        r = np.sqrt(dx * dx + dy * dy)
        g = r - two_r
        gap[k] = g
        nx = dx / r
        ny = dy / r
        dvec[k, 0] = nx
        dvec[k, 1] = ny
        if bundle[i] == bundle[j] or g >= g_on + width:
            continue
        a = coef[k]
        if g <= 0.0:
            g = 1e-12  # never reached: contact events stop every gap at D0 > 0
        gm15 = g ** -1.5
        e = -2.0 / 3.0 * a * gm15
        du = a * gm15 / g
        s, ds, d2s = _switch(g, g_on, width)
        energy += e * s
        dphi = du * s + e * ds
        ri = row[i]
        rj = row[j]
        if ri >= 0:
            grad[ri, 0] += dphi * nx
            grad[ri, 1] += dphi * ny
        if rj >= 0:
            grad[rj, 0] -= dphi * nx
            grad[rj, 1] -= dphi * ny
        if want_hessian:
            d2u = -2.5 * du / g
            d2phi = d2u * s + 2.0 * du * ds + e * d2s
            t = dphi / r
            hess[k, 0] = d2phi * nx * nx + t * (1.0 - nx * nx)
            hess[k, 1] = (d2phi - t) * nx * ny
            hess[k, 2] = d2phi * ny * ny + t * (1.0 - ny * ny)
    return energy, grad, hess, gap, dvec


@njit(cache=True, inline="always")
def _pair_block(bi, bj, e):
    """Block ``e`` (0-3) of a pair's four 2x2 Hessian blocks, in the order they are assembled.

    ``(ba, bc, sign)``: the block rows ``ba`` by columns ``bc`` gets ``sign``
    times the pair's block (+ on the diagonal blocks ``(bi, bi)``,
    ``(bj, bj)``, - off it); skipped if either is -1 (a fixed bundle).
    """
    ba = bi if e < 2 else bj
    bc = bi if e % 2 == 0 else bj
    return ba, bc, 1.0 if e == 0 or e == 3 else -1.0


@njit(cache=True)
def assemble_hessian(dspring, qi, qj, qh):
    """COO triplets of the Hessian with respect to the bundle translations.

    ``dspring`` (nb, 3) holds each bundle's own 2x2 block (xx, xy, yy) from
    the springs of its wires; a pair between bundle degrees of freedom
    ``qi``, ``qj`` (-1: a fixed bundle) with block ``qh`` adds ``+h`` to both
    diagonal blocks and ``-h`` to the off-diagonal ones.
    """
    nb = dspring.shape[0]
    p = qi.shape[0]
    cap = 4 * nb + 16 * p
    rows = np.empty(cap, np.int64)
    cols = np.empty(cap, np.int64)
    vals = np.empty(cap)
    m = 0
    for b in range(nb):
        r0 = 2 * b
        rows[m] = r0
        cols[m] = r0
        vals[m] = dspring[b, 0]
        rows[m + 1] = r0
        cols[m + 1] = r0 + 1
        vals[m + 1] = dspring[b, 1]
        rows[m + 2] = r0 + 1
        cols[m + 2] = r0
        vals[m + 2] = dspring[b, 1]
        rows[m + 3] = r0 + 1
        cols[m + 3] = r0 + 1
        vals[m + 3] = dspring[b, 2]
        m += 4
    for k in range(p):
        bi = qi[k]
        bj = qj[k]
        h0 = qh[k, 0]
        h1 = qh[k, 1]
        h2 = qh[k, 2]
        for e in range(4):
            ba, bc, sign = _pair_block(bi, bj, e)
            if ba < 0 or bc < 0:
                continue
            ra = 2 * ba
            rc = 2 * bc
            rows[m] = ra
            cols[m] = rc
            vals[m] = sign * h0
            rows[m + 1] = ra
            cols[m + 1] = rc + 1
            vals[m + 1] = sign * h1
            rows[m + 2] = ra + 1
            cols[m + 2] = rc
            vals[m + 2] = sign * h1
            rows[m + 3] = ra + 1
            cols[m + 3] = rc + 1
            vals[m + 3] = sign * h2
            m += 4
    return rows[:m], cols[:m], vals[:m]


@njit(cache=True)
def hessian_lower_bound(dspring, qi, qj, qh):
    """A lower bound on the lowest eigenvalue of the Hessian that :func:`assemble_hessian` builds.

    With ``x`` the moves of the unknowns, ``x^T H x = sum_b x_b^T S_b x_b +
    sum_k (x_i - x_j)^T B_k (x_i - x_j)`` (``x_j = 0`` for a held partner).
    Each pair block is at least its lowest eigenvalue ``beta_k`` times the
    identity, and ``|x_i - x_j|^2 <= 2 |x_i|^2 + 2 |x_j|^2``, so
    ``x^T H x >= sum_b (s_b + 2 sum_{k at b} min(beta_k, 0)) |x_b|^2`` with
    ``s_b`` the lowest eigenvalue of ``S_b``: the smallest of these
    coefficients bounds the spectrum from below (a Gershgorin-type bound
    over the 2 x 2 blocks).  Minus it, where negative, is a damping that
    makes ``H + sigma I`` positive definite.
    """
    nb = dspring.shape[0]
    coef = np.empty(nb)
    for b in range(nb):
        a = dspring[b, 0]
        c = dspring[b, 2]
        h = 0.5 * (a - c)
        coef[b] = 0.5 * (a + c) - np.sqrt(h * h + dspring[b, 1] * dspring[b, 1])
    for k in range(qi.shape[0]):
        a = qh[k, 0]
        c = qh[k, 2]
        h = 0.5 * (a - c)
        beta = 0.5 * (a + c) - np.sqrt(h * h + qh[k, 1] * qh[k, 1])
        if beta < 0.0:
            if qi[k] >= 0:
                coef[qi[k]] += 2.0 * beta
            if qj[k] >= 0:
                coef[qj[k]] += 2.0 * beta
    low = np.inf
    for b in range(nb):
        if coef[b] < low:
            low = coef[b]
    return low


@njit(cache=True)
def csc_pattern(rows, cols, m):
    """The CSC pattern of ``m x m`` COO triplets, and where each triplet lands.

    Returns ``indptr``, ``indices`` (int32; rows sorted within each column,
    duplicates merged) and ``slot`` (int64): triplet ``k`` adds to
    ``data[slot[k]]``.  The same as ``np.unique(cols * m + rows,
    return_inverse=True)`` on the column-major keys, in O(triplets) time:
    a counting sort by column, then an insertion sort of the few rows of
    each column.
    """
    t = rows.shape[0]
    count = np.zeros(m + 1, np.int64)
    for k in range(t):
        count[cols[k] + 1] += 1
    for c in range(m):
        count[c + 1] += count[c]
    order = np.empty(t, np.int64)
    fill = count[:m].copy()
    for k in range(t):
        c = cols[k]
        order[fill[c]] = k
        fill[c] += 1
    slot = np.empty(t, np.int64)
    indices = np.empty(t, np.int32)
    indptr = np.zeros(m + 1, np.int32)
    nnz = 0
    for c in range(m):
        lo, hi = count[c], count[c + 1]
        for a in range(lo + 1, hi):  # insertion sort of the column's triplets by row
            k = order[a]
            b = a - 1
            while b >= lo and rows[order[b]] > rows[k]:
                order[b + 1] = order[b]
                b -= 1
            order[b + 1] = k
        last = -1
        for a in range(lo, hi):
            k = order[a]
            if rows[k] != last:
                last = rows[k]
                indices[nnz] = last
                nnz += 1
            slot[k] = nnz - 1
        indptr[c + 1] = nnz
    return indptr, indices[:nnz].copy(), slot


@njit(cache=True, inline="always")
def _touch_fraction(rx, ry, dx, dy, c2, amax):
    """First ``a`` in ``[0, amax]`` at which ``|r + a d|^2 = c2`` (approaching), else inf."""
    a2 = dx * dx + dy * dy
    b = rx * dx + ry * dy
    if a2 == 0.0 or b >= 0.0:
        return np.inf
    c = rx * rx + ry * ry - c2
    disc = b * b - a2 * c
    if disc < 0.0:
        return np.inf
    a = c / (-b + np.sqrt(disc))  # the smaller root, computed stably
    if a < 0.0:
        a = 0.0
    return a if a <= amax else np.inf


@njit(cache=True)
def contact_fractions(pi, pj, sites, u, step, dof, box_x, box_y, bundle, contact_r, amax):
    """Fraction ``a`` of the step ``dw`` at which each pair first touches.

    Tip k moves on the straight line ``sites[k] + u[k] + a step[dof[k]]``
    (no motion when ``dof[k] < 0``); the pair (i, j) touches when
    its centre distance reaches ``contact_r`` (2 R + D0).  Returns ``inf``
    for pairs inside one bundle, moving apart, or not touching before
    ``amax``.
    """
    p = pi.shape[0]
    out = np.full(p, np.inf)
    c2 = contact_r * contact_r
    for k in range(p):
        i = pi[k]
        j = pj[k]
        if bundle[i] == bundle[j]:
            continue
        rx, ry = _separation(sites, u, i, j, box_x, box_y)
        dx = 0.0
        dy = 0.0
        if dof[i] >= 0:
            dx += step[dof[i], 0]
            dy += step[dof[i], 1]
        if dof[j] >= 0:
            dx -= step[dof[j], 0]
            dy -= step[dof[j], 1]
        out[k] = _touch_fraction(rx, ry, dx, dy, c2, amax)
    return out


@njit(cache=True)
def _matvec(v, dspring, qi, qj, qh, shift, out):
    """out = (H + diag(shift)) v for bundle vectors v (nb, 2), H matrix-free."""
    nb = v.shape[0]
    for b in range(nb):
        out[b, 0] = (dspring[b, 0] + shift[b]) * v[b, 0] + dspring[b, 1] * v[b, 1]
        out[b, 1] = dspring[b, 1] * v[b, 0] + (dspring[b, 2] + shift[b]) * v[b, 1]
    for k in range(qi.shape[0]):
        bi = qi[k]
        bj = qj[k]
        wx = 0.0
        wy = 0.0
        if bi >= 0:
            wx += v[bi, 0]
            wy += v[bi, 1]
        if bj >= 0:
            wx -= v[bj, 0]
            wy -= v[bj, 1]
        hx = qh[k, 0] * wx + qh[k, 1] * wy
        hy = qh[k, 1] * wx + qh[k, 2] * wy
        if bi >= 0:
            out[bi, 0] += hx
            out[bi, 1] += hy
        if bj >= 0:
            out[bj, 0] -= hx
            out[bj, 1] -= hy


@njit(cache=True)
def pcg(rhs, dspring, ddiag, qi, qj, qh, shift, rtol, maxit):
    """Solve ``(H + diag(shift)) x = rhs`` by block-Jacobi preconditioned CG.

    ``H`` is the bundle Hessian given matrix-free: per-bundle spring blocks
    ``dspring`` (nb, 3) plus pair blocks ``qh`` (Q, 3) between bundle
    degrees of freedom ``qi``, ``qj`` (-1: fixed bundle).  ``ddiag`` holds
    the full diagonal blocks, used as the preconditioner where they are
    positive definite (else the spring block).

    Returns ``(x, status, iterations)``; status 0: converged to ``rtol``,
    1: negative curvature met (the shifted matrix is not positive
    definite), 2: not converged in ``maxit`` iterations.
    """
    nb = rhs.shape[0]
    pinv = np.empty((nb, 3))
    for b in range(nb):
        a = ddiag[b, 0] + shift[b]
        c = ddiag[b, 1]
        d = ddiag[b, 2] + shift[b]
        det = a * d - c * c
        if a <= 0.0 or det <= 0.0:
            a = dspring[b, 0] + shift[b]
            c = dspring[b, 1]
            d = dspring[b, 2] + shift[b]
            det = a * d - c * c
        pinv[b, 0] = d / det
        pinv[b, 1] = -c / det
        pinv[b, 2] = a / det
    x = np.zeros((nb, 2))
    r = rhs.copy()
    z = np.empty((nb, 2))
    ap = np.empty((nb, 2))
    bnorm = 0.0
    for b in range(nb):
        bnorm += r[b, 0] * r[b, 0] + r[b, 1] * r[b, 1]
    bnorm = np.sqrt(bnorm)
    if bnorm == 0.0:
        return x, 0, 0
    rz = 0.0
    for b in range(nb):
        z[b, 0] = pinv[b, 0] * r[b, 0] + pinv[b, 1] * r[b, 1]
        z[b, 1] = pinv[b, 1] * r[b, 0] + pinv[b, 2] * r[b, 1]
        rz += r[b, 0] * z[b, 0] + r[b, 1] * z[b, 1]
    p = z.copy()
    for it in range(maxit):
        _matvec(p, dspring, qi, qj, qh, shift, ap)
        pap = 0.0
        for b in range(nb):
            pap += p[b, 0] * ap[b, 0] + p[b, 1] * ap[b, 1]
        if pap <= 0.0:
            return x, 1, it + 1
        alpha = rz / pap
        rr = 0.0
        for b in range(nb):
            x[b, 0] += alpha * p[b, 0]
            x[b, 1] += alpha * p[b, 1]
            r[b, 0] -= alpha * ap[b, 0]
            r[b, 1] -= alpha * ap[b, 1]
            rr += r[b, 0] * r[b, 0] + r[b, 1] * r[b, 1]
        if np.sqrt(rr) <= rtol * bnorm:
            return x, 0, it + 1
        rz_new = 0.0
        for b in range(nb):
            z[b, 0] = pinv[b, 0] * r[b, 0] + pinv[b, 1] * r[b, 1]
            z[b, 1] = pinv[b, 1] * r[b, 0] + pinv[b, 2] * r[b, 1]
            rz_new += r[b, 0] * z[b, 0] + r[b, 1] * z[b, 1]
        beta = rz_new / rz
        rz = rz_new
        for b in range(nb):
            p[b, 0] = z[b, 0] + beta * p[b, 0]
            p[b, 1] = z[b, 1] + beta * p[b, 1]
    return x, 2, maxit


@njit(cache=True)
def pair_gaps(pi, pj, sites, u, box_x, box_y, two_r):
    """Gaps and unit vectors (from tip j to tip i) of the listed pairs."""
    p = pi.shape[0]
    gap = np.empty(p)
    dvec = np.empty((p, 2))
    for k in range(p):
        i = pi[k]
        j = pj[k]
        dx, dy = _separation(sites, u, i, j, box_x, box_y)
        r = np.sqrt(dx * dx + dy * dy)
        gap[k] = r - two_r
        dvec[k, 0] = dx / r
        dvec[k, 1] = dy / r
    return gap, dvec


@njit(cache=True)
def bundle_system(wire_dof, gw, h_s, pi, pj, dof, bundle, h_p, nb):
    """Gradient and Hessian pieces with respect to the bundle translations.

    ``wire_dof``, ``gw``, ``h_s``: the bundle unknown (-1: none), energy
    gradient and spring block of each wire in view; ``pi``, ``pj``, ``h_p``:
    the pairs in view with their blocks; ``dof`` and ``bundle`` indexed by
    wire.  Returns ``grad`` (nb, 2), the per-bundle spring blocks
    ``dspring`` and full diagonal blocks ``ddiag`` (nb, 3), and the coupling
    pairs ``qi``, ``qj``, ``qh`` between bundles (at least one free).
    """
    grad = np.zeros((nb, 2))
    dspring = np.zeros((nb, 3))
    for k in range(wire_dof.shape[0]):
        b = wire_dof[k]
        if b < 0:
            continue
        grad[b, 0] += gw[k, 0]
        grad[b, 1] += gw[k, 1]
        for c in range(3):
            dspring[b, c] += h_s[k, c]
    ddiag = dspring.copy()
    p = pi.shape[0]
    qi = np.empty(p, np.int64)
    qj = np.empty(p, np.int64)
    qh = np.empty((p, 3))
    m = 0
    for k in range(p):
        i = pi[k]
        j = pj[k]
        if bundle[i] == bundle[j]:
            continue
        if h_p[k, 0] == 0.0 and h_p[k, 1] == 0.0 and h_p[k, 2] == 0.0:
            continue
        bi = dof[i]
        bj = dof[j]
        if bi < 0 and bj < 0:
            continue
        qi[m] = bi
        qj[m] = bj
        for c in range(3):
            qh[m, c] = h_p[k, c]
            if bi >= 0:
                ddiag[bi, c] += h_p[k, c]
            if bj >= 0:
                ddiag[bj, c] += h_p[k, c]
        m += 1
    return grad, dspring, ddiag, qi[:m], qj[:m], qh[:m]


@njit(cache=True, inline="always")
def _neighbour_cell(c, nc, periodic):
    """Cell ``c`` of a row of ``nc`` cells, wrapped if ``periodic``; -1 if outside."""
    if periodic:
        return c % nc
    return c if 0 <= c < nc else -1


@njit(cache=True)
def neighbour_pairs(x, radius, box_x, box_y):
    """All pairs ``i < j`` with centre distance at most ``radius``, sorted by (i, j).

    A cell list with cells at least ``radius`` wide: ``O(N)`` for a lattice
    of bounded density.  ``box_x, box_y > 0``: periodic box (positions are
    wrapped, distances are minimum-image); the box must be at least three
    cells wide (the caller falls back to a k-d tree otherwise).  Same pairs
    as :meth:`scipy.spatial.cKDTree.query_pairs`, in lexicographic order.
    """
    n = x.shape[0]
    periodic = box_x > 0.0
    xs = np.empty((n, 2))
    if periodic:
        for k in range(n):
            xs[k, 0] = x[k, 0] % box_x
            xs[k, 1] = x[k, 1] % box_y
        lo_x = 0.0
        lo_y = 0.0
        ncx = int(box_x // radius)
        ncy = int(box_y // radius)
        wx = box_x / ncx
        wy = box_y / ncy
    else:
        xs[:] = x
        lo_x = xs[:, 0].min()
        lo_y = xs[:, 1].min()
        ncx = int((xs[:, 0].max() - lo_x) // radius) + 1
        ncy = int((xs[:, 1].max() - lo_y) // radius) + 1
        wx = radius
        wy = radius
    cx = np.empty(n, np.int64)
    cy = np.empty(n, np.int64)
    count = np.zeros(ncx * ncy + 1, np.int64)
    for k in range(n):
        a = min(int((xs[k, 0] - lo_x) / wx), ncx - 1)
        b = min(int((xs[k, 1] - lo_y) / wy), ncy - 1)
        cx[k] = a
        cy[k] = b
        count[b * ncx + a + 1] += 1
    start = np.cumsum(count)
    fill = start[:-1].copy()
    members = np.empty(n, np.int64)
    for k in range(n):  # members of each cell in increasing wire order
        c = cy[k] * ncx + cx[k]
        members[fill[c]] = k
        fill[c] += 1
    r2 = radius * radius
    cap = 16 * n + 16
    pi = np.empty(cap, np.int64)
    pj = np.empty(cap, np.int64)
    m = 0
    row = np.empty(n, np.int64)
    for i in range(n):
        nrow = 0
        for oy in range(-1, 2):
            b = _neighbour_cell(cy[i] + oy, ncy, periodic)
            if b < 0:
                continue
            for ox in range(-1, 2):
                a = _neighbour_cell(cx[i] + ox, ncx, periodic)
                if a < 0:
                    continue
                c = b * ncx + a
                for q in range(start[c], start[c + 1]):
                    j = members[q]
                    if j <= i:
                        continue
                    dx = xs[i, 0] - xs[j, 0]
                    dy = xs[i, 1] - xs[j, 1]
                    if periodic:
                        dx -= box_x * np.rint(dx / box_x)
                        dy -= box_y * np.rint(dy / box_y)
                    if dx * dx + dy * dy <= r2:
                        q2 = nrow  # insertion sort: rows are short
                        while q2 > 0 and row[q2 - 1] > j:
                            row[q2] = row[q2 - 1]
                            q2 -= 1
                        row[q2] = j
                        nrow += 1
        if m + nrow > cap:
            cap = 2 * (m + nrow)
            pi2 = np.empty(cap, np.int64)
            pj2 = np.empty(cap, np.int64)
            pi2[:m] = pi[:m]
            pj2[:m] = pj[:m]
            pi = pi2
            pj = pj2
        for q in range(nrow):
            pi[m] = i
            pj[m] = row[q]
            m += 1
    return pi[:m].copy(), pj[:m].copy()


@njit(cache=True)
def pair_energy(pi, pj, sites, u, box_x, box_y, bundle, coef, two_r, g_on, width):
    """The energy of :func:`pair_terms` alone (same terms, same order: same bits)."""
    energy = 0.0
    for k in range(pi.shape[0]):
        i = pi[k]
        j = pj[k]
        if bundle[i] == bundle[j]:
            continue
        dx, dy = _separation(sites, u, i, j, box_x, box_y)
        r = np.sqrt(dx * dx + dy * dy)
        g = r - two_r
        if g >= g_on + width:
            continue
        a = coef[k]
        if g <= 0.0:
            g = 1e-12
        e = -2.0 / 3.0 * a * g ** -1.5
        s, _, _ = _switch(g, g_on, width)
        energy += e * s
    return energy


@njit(cache=True)
def trial_step(pi, pj, sites, u, u0, d, dof, box_x, box_y, bundle, two_r, contact_r, alpha,
               free_wires, cross_gap):
    """One trial of the line search, in place: contact events, per-bundle stops, trial point.

    ``u0`` holds the displacements of ``free_wires`` at the start of the
    line search; they are put back first, so every trial starts from the
    same point, and then moved: every free bundle ``b`` by
    ``step[b] * d[b]``, ``alpha`` or less where one of its pairs first
    touches (:func:`contact_fractions`).  If those separate stops bring any
    pair of different bundles below ``cross_gap``, all stop at the first
    contact instead.  Only the free wires are written, so a trial costs the
    view's size, not the array's.

    Returns ``(step, n_hit, max_move)``: the step of every bundle, the
    number of pairs that touch, and the largest component of the move.
    """
    for q in range(free_wires.shape[0]):
        w = free_wires[q]
        u[w, 0] = u0[q, 0]
        u[w, 1] = u0[q, 1]
    frac = contact_fractions(pi, pj, sites, u, d, dof, box_x, box_y, bundle, contact_r,
                             alpha)
    nb = d.shape[0]
    step = np.full(nb, alpha)
    n_hit = 0
    fmin = np.inf
    for k in range(pi.shape[0]):
        f = frac[k]
        if not np.isfinite(f):
            continue
        n_hit += 1
        if f < fmin:
            fmin = f
        b = dof[pi[k]]
        if b >= 0 and f < step[b]:
            step[b] = f
        b = dof[pj[k]]
        if b >= 0 and f < step[b]:
            step[b] = f
    for q in range(free_wires.shape[0]):
        w = free_wires[q]
        b = dof[w]
        u[w, 0] = u0[q, 0] + step[b] * d[b, 0]
        u[w, 1] = u0[q, 1] + step[b] * d[b, 1]
    if n_hit:
        cross = False
        for k in range(pi.shape[0]):
            i = pi[k]
            j = pj[k]
            if bundle[i] == bundle[j]:
                continue
            dx, dy = _separation(sites, u, i, j, box_x, box_y)
            if np.sqrt(dx * dx + dy * dy) - two_r < cross_gap:
                cross = True
                break
        if cross:  # separate stops made another pair cross: all stop at the first contact
            step[:] = fmin
            for q in range(free_wires.shape[0]):
                w = free_wires[q]
                u[w, 0] = u0[q, 0] + step[dof[w]] * d[dof[w], 0]
                u[w, 1] = u0[q, 1] + step[dof[w]] * d[dof[w], 1]
    max_move = 0.0
    for q in range(free_wires.shape[0]):
        b = dof[free_wires[q]]
        for c in range(2):
            m = abs(step[b] * d[b, c])
            if m > max_move:
                max_move = m
    return step, n_hit, max_move


@njit(cache=True)
def select_pairs(pi, pj, mask, both):
    """Indices of the pairs with both ends in ``mask`` (``both``), or either end.

    ``np.flatnonzero(mask[pi] & mask[pj])`` (or ``|``) in one pass.
    """
    out = np.empty(pi.shape[0], np.int64)
    m = 0
    for k in range(pi.shape[0]):
        a = mask[pi[k]]
        b = mask[pj[k]]
        if (a and b) if both else (a or b):
            out[m] = k
            m += 1
    return out[:m].copy()


@njit(cache=True)
def max_moved(u, ref, wires):
    """Largest ``|u - ref|`` component over the rows ``wires``; 0 if none."""
    out = 0.0
    for q in range(wires.shape[0]):
        k = wires[q]
        for c in range(2):
            m = abs(u[k, c] - ref[k, c])
            if m > out:
                out = m
    return out


@njit(cache=True)
def _pairwise_block(a, lo, n):
    """NumPy's pairwise-summation leaf: a block of at most 128 values."""
    if n < 8:
        res = 0.0
        for i in range(lo, lo + n):
            res += a[i]
        return res
    r0, r1, r2, r3 = a[lo], a[lo + 1], a[lo + 2], a[lo + 3]
    r4, r5, r6, r7 = a[lo + 4], a[lo + 5], a[lo + 6], a[lo + 7]
    i = 8
    while i < n - (n % 8):
        r0 += a[lo + i]
        r1 += a[lo + i + 1]
        r2 += a[lo + i + 2]
        r3 += a[lo + i + 3]
        r4 += a[lo + i + 4]
        r5 += a[lo + i + 5]
        r6 += a[lo + i + 6]
        r7 += a[lo + i + 7]
        i += 8
    res = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
    while i < n:
        res += a[lo + i]
        i += 1
    return res


@njit(cache=True)
def _pairwise_sum(a):
    """``np.sum(a)`` of a 1-d float array with NumPy's pairwise summation (same bits).

    NumPy splits ``n > 128`` values into halves (the first rounded down to a
    multiple of 8) and adds the two sums; done here with an explicit stack.
    """
    stack_lo = np.empty(128, np.int64)
    stack_n = np.empty(128, np.int64)
    partial = np.empty(128)
    state = np.zeros(128, np.int64)  # 0: split pending, 1: first half done
    top = 0
    stack_lo[0] = 0
    stack_n[0] = a.shape[0]
    result = 0.0
    have = False
    while top >= 0:
        lo = stack_lo[top]
        n = stack_n[top]
        if n <= 128 or state[top] == 2:
            if state[top] != 2:
                value = _pairwise_block(a, lo, n)
            else:
                value = partial[top]
            top -= 1
            if top < 0:
                result = value
                have = True
                break
            if state[top] == 0:  # first half finished: do the second
                partial[top] = value
                state[top] = 1
                n2 = stack_n[top] // 2
                n2 -= n2 % 8
                top += 1
                stack_lo[top] = stack_lo[top - 1] + n2
                stack_n[top] = stack_n[top - 1] - n2
                state[top] = 0
            else:  # second half finished
                partial[top] = partial[top] + value
                state[top] = 2
            continue
        n2 = n // 2
        n2 -= n2 % 8
        top += 1
        stack_lo[top] = lo
        stack_n[top] = n2
        state[top] = 0
    return result if have else 0.0


@njit(cache=True)
def spring_terms(u, wires, kappa, want_grad):
    """Energy ``sum kappa |u|^2 / 2`` and gradient rows of linear cantilevers.

    ``wires`` selects the rows of ``u``; ``kappa`` is their stiffness.
    Bit-identical to ``0.5 * np.sum(kappa * np.einsum("ij,ij->i", uu, uu))``
    and ``kappa[:, None] * uu`` (same products, NumPy's pairwise sum).
    """
    n = kappa.shape[0]
    q = np.empty(n)
    grad = np.empty((n if want_grad else 0, 2))
    for k in range(n):
        w = wires[k]
        x = u[w, 0]
        y = u[w, 1]
        q[k] = kappa[k] * (x * x + y * y)
        if want_grad:
            grad[k, 0] = kappa[k] * x
            grad[k, 1] = kappa[k] * y
    return 0.5 * _pairwise_sum(q), grad


@njit(cache=True)
def dense_solve(dspring, qi, qj, qh, shift, rhs):
    """Solve ``(H + diag(shift)) x = rhs`` by dense Cholesky, for a few bundles.

    ``H`` as in :func:`pcg`.  Returns ``(x, ok)``; ``ok`` is False (and ``x``
    meaningless) when the matrix is not positive definite, which the
    Cholesky pivots decide exactly.  ``O(nb^3)``: for ``2 nb <= 16`` unknowns.
    """
    nb = dspring.shape[0]
    m = 2 * nb
    a = np.zeros((m, m))
    for b in range(nb):
        a[2 * b, 2 * b] = dspring[b, 0] + shift[b]
        a[2 * b, 2 * b + 1] = dspring[b, 1]
        a[2 * b + 1, 2 * b] = dspring[b, 1]
        a[2 * b + 1, 2 * b + 1] = dspring[b, 2] + shift[b]
    for k in range(qi.shape[0]):
        for s in range(2):
            bs = qi[k] if s == 0 else qj[k]
            if bs < 0:
                continue
            for t in range(2):
                bt = qi[k] if t == 0 else qj[k]
                if bt < 0:
                    continue
                sign = 1.0 if s == t else -1.0
                a[2 * bs, 2 * bt] += sign * qh[k, 0]
                a[2 * bs, 2 * bt + 1] += sign * qh[k, 1]
                a[2 * bs + 1, 2 * bt] += sign * qh[k, 1]
                a[2 * bs + 1, 2 * bt + 1] += sign * qh[k, 2]
    x = rhs.copy().reshape(m)
    for j in range(m):  # Cholesky, lower triangle in place
        d = a[j, j]
        for k in range(j):
            d -= a[j, k] * a[j, k]
        if not d > 0.0:
            return x.reshape(nb, 2), False
        d = np.sqrt(d)
        a[j, j] = d
        for i in range(j + 1, m):
            s = a[i, j]
            for k in range(j):
                s -= a[i, k] * a[j, k]
            a[i, j] = s / d
    for i in range(m):  # L y = b
        s = x[i]
        for k in range(i):
            s -= a[i, k] * x[k]
        x[i] = s / a[i, i]
    for i in range(m - 1, -1, -1):  # L^T x = y
        s = x[i]
        for k in range(i + 1, m):
            s -= a[k, i] * x[k]
        x[i] = s / a[i, i]
    return x.reshape(nb, 2), True


@njit(cache=True)
def pair_adjacency(pi, pj, n):
    """The listed pairs of every wire: ``pair_of[indptr[w]:indptr[w + 1]]`` (counting sort).

    Each pair appears under both of its wires, in increasing pair order.
    """
    indptr = np.zeros(n + 1, np.int64)
    for k in range(pi.shape[0]):
        indptr[pi[k] + 1] += 1
        indptr[pj[k] + 1] += 1
    for w in range(n):
        indptr[w + 1] += indptr[w]
    fill = indptr[:-1].copy()
    pair_of = np.empty(2 * pi.shape[0], np.int64)
    for k in range(pi.shape[0]):
        pair_of[fill[pi[k]]] = k
        fill[pi[k]] += 1
        pair_of[fill[pj[k]]] = k
        fill[pj[k]] += 1
    return indptr, pair_of


@njit(cache=True)
def touching_pairs(indptr, pair_of, pi, pj, wires, mark, both):
    """:func:`select_pairs` for the mask of ``wires``, in ``O(sum of their degrees)``.

    ``mark`` is an all-False scratch array of one flag per wire, returned
    all-False.  The result is sorted, as :func:`select_pairs`'s is.
    """
    for q in range(wires.shape[0]):
        mark[wires[q]] = True
    total = 0
    for q in range(wires.shape[0]):
        total += indptr[wires[q] + 1] - indptr[wires[q]]
    out = np.empty(total, np.int64)
    m = 0
    for q in range(wires.shape[0]):
        w = wires[q]
        for a in range(indptr[w], indptr[w + 1]):
            k = pair_of[a]
            if w == pi[k]:  # each pair once: from its first end if that is marked
                if both and not mark[pj[k]]:
                    continue
            elif both or mark[pi[k]]:
                continue
            out[m] = k
            m += 1
    for q in range(wires.shape[0]):
        mark[wires[q]] = False
    return np.sort(out[:m])


# -- the sliding model: every wire its own unknown, contacts as stiff central springs --


@njit(cache=True, inline="always")
def _separation_sliding(sites, u, i, j, box_x, box_y):
    """:func:`_separation` with the rest sites subtracted first.

    Neighbouring rest sites differ by an exact multiple of the pitch, so the
    vector is known to the rounding of the displacements, not of the
    positions (which are up to an array width from the origin): the contact
    springs multiply it by their large stiffness.
    """
    dx = (sites[i, 0] - sites[j, 0]) + (u[i, 0] - u[j, 0])
    dy = (sites[i, 1] - sites[j, 1]) + (u[i, 1] - u[j, 1])
    if box_x > 0.0:
        dx -= box_x * np.rint(dx / box_x)
        dy -= box_y * np.rint(dy / box_y)
    return dx, dy


@njit(cache=True)
def sliding_terms(pi, pj, contact, sites, u, box_x, box_y, coef, two_r, rest, k_c, tension,
                  curv_cap, g_on, width, want_hessian, row, nrow, k_f, tangent):
    """Energy, gradient rows and 2x2 pair blocks of the pairs of the sliding model.

    A pair with ``contact[k]`` is a contact: an augmented-Lagrangian term
    ``tension[k] (r - rest) + k_c (r - rest)^2 / 2`` on the centre distance
    ``r``, which holds the two tips at the contact distance ``rest`` (exactly
    once ``tension`` is the contact's force) but lets them slide around
    each other freely, and no van der Waals term (its adhesion is the
    constraint).  With ``k_f > 0`` a contact also has contact friction: a
    spring ``k_f (s . t)^2 / 2`` on the component of the centre vector ``s``
    along ``tangent[k]``, its tangent when it formed, which resists the
    slide of one tip around the other (``k_f`` large: the contact keeps its
    direction, as in a welded bundle).  Any
    other pair attracts as in :func:`pair_terms` (``coef`` 0: not at all),
    down to the gap at which the curvature of the attraction reaches
    ``curv_cap``; below it the energy is continued by its second-order
    Taylor polynomial there, so that the force of a near contact (a gap
    held open at a fraction of a nanometre) stays bounded and the contacts'
    springs stay much stiffer than any open pair.
    The gradient of tip k goes to row ``row[k]`` of an ``(nrow, 2)`` array
    (``row[k] < 0``: not returned).

    Returns ``energy, grad, hess (P, 3), gap (P,)``.
    """
    p = pi.shape[0]
    grad = np.zeros((nrow, 2))
    hess = np.zeros((p, 3))
    gap = np.empty(p)
    energy = 0.0
    for k in range(p):
        i = pi[k]
        j = pj[k]
        dx, dy = _separation_sliding(sites, u, i, j, box_x, box_y)
        r = np.sqrt(dx * dx + dy * dy)
        g = r - two_r
        gap[k] = g
        nx = dx / r
        ny = dy / r
        fx = 0.0  # the friction force along the contact's tangent
        fy = 0.0
        if contact[k]:
            ext = r - rest
            energy += (tension[k] + 0.5 * k_c * ext) * ext
            dphi = tension[k] + k_c * ext
            d2phi = k_c
            if k_f > 0.0:
                tx = tangent[k, 0]
                ty = tangent[k, 1]
                st = dx * tx + dy * ty
                energy += 0.5 * k_f * st * st
                fx = k_f * st * tx
                fy = k_f * st * ty
                if want_hessian:
                    hess[k, 0] = k_f * tx * tx
                    hess[k, 1] = k_f * tx * ty
                    hess[k, 2] = k_f * ty * ty
        else:
            a = coef[k]
            if a == 0.0 or g >= g_on + width:
                continue
            # below g_b, where the attraction's curvature reaches curv_cap,
            # its energy goes on as the quadratic that matches it to second order
            g_b = (2.5 * a / curv_cap) ** (1.0 / 3.5)
            if g < g_b:
                e_b = -2.0 / 3.0 * a * g_b ** -1.5
                du_b = a * g_b ** -2.5
                d2_b = -2.5 * du_b / g_b
                x = g - g_b
                energy += e_b + du_b * x + 0.5 * d2_b * x * x
                dphi = du_b + d2_b * x
                d2phi = d2_b
            else:
                gm15 = g ** -1.5
                e = -2.0 / 3.0 * a * gm15
                du = a * gm15 / g
                s, ds, d2s = _switch(g, g_on, width)
                energy += e * s
                dphi = du * s + e * ds
                d2phi = -2.5 * du / g * s + 2.0 * du * ds + e * d2s
        ri = row[i]
        rj = row[j]
        if ri >= 0:
            grad[ri, 0] += dphi * nx + fx
            grad[ri, 1] += dphi * ny + fy
        if rj >= 0:
            grad[rj, 0] -= dphi * nx + fx
            grad[rj, 1] -= dphi * ny + fy
        if want_hessian:
            t = dphi / r
            hess[k, 0] += d2phi * nx * nx + t * (1.0 - nx * nx)
            hess[k, 1] += (d2phi - t) * nx * ny
            hess[k, 2] += d2phi * ny * ny + t * (1.0 - ny * ny)
    return energy, grad, hess, gap


@njit(cache=True)
def sliding_fractions(pi, pj, contact, sites, u, d, row, box_x, box_y, contact_r, amax):
    """Fraction ``a <= amax`` of the step at which each open pair first touches.

    Tip k moves on the straight line ``sites[k] + u[k] + a d[row[k]]`` (no
    motion when ``row[k] < 0``); ``inf`` for contacts, pairs moving apart and
    pairs that do not touch before ``amax``.
    """
    p = pi.shape[0]
    out = np.full(p, np.inf)
    c2 = contact_r * contact_r
    for k in range(p):
        if contact[k]:
            continue
        i = pi[k]
        j = pj[k]
        ri = row[i]
        rj = row[j]
        if ri < 0 and rj < 0:
            continue
        rx, ry = _separation_sliding(sites, u, i, j, box_x, box_y)
        dx = 0.0
        dy = 0.0
        if ri >= 0:
            dx += d[ri, 0]
            dy += d[ri, 1]
        if rj >= 0:
            dx -= d[rj, 0]
            dy -= d[rj, 1]
        out[k] = _touch_fraction(rx, ry, dx, dy, c2, amax)
    return out


@njit(cache=True)
def contact_mismatch(ci, cj, sites, u, box_x, box_y, length):
    """Unit vectors from tip ``cj[k]`` to tip ``ci[k]`` and the mismatch ``r - length[k]``.

    Returns ``n (m, 2)``, ``c (m,)`` and the largest ``|c|``.
    """
    m = ci.shape[0]
    n = np.empty((m, 2))
    c = np.empty(m)
    worst = 0.0
    for k in range(m):
        dx, dy = _separation_sliding(sites, u, ci[k], cj[k], box_x, box_y)
        r = np.sqrt(dx * dx + dy * dy)
        n[k, 0] = dx / r
        n[k, 1] = dy / r
        c[k] = r - length[k]
        if abs(c[k]) > worst:
            worst = abs(c[k])
    return n, c, worst


@njit(cache=True)
def contact_rates(ci, cj, row, sites, u, d, box_x, box_y):
    """Centre distance ``r`` of each contact and its rate ``dr`` along the step ``d``.

    ``d`` holds one row per moving wire (``row[i]``; a tip with ``row < 0``
    is held).  ``r = hypot`` of the minimum-image separation, ``dr`` its
    projection on the tips' relative step over ``r``.
    """
    m = ci.shape[0]
    r = np.empty(m)
    dr = np.empty(m)
    for k in range(m):
        i = ci[k]
        j = cj[k]
        dx, dy = _separation_sliding(sites, u, i, j, box_x, box_y)
        ri = row[i]
        rj = row[j]
        ex = d[ri, 0] if ri >= 0 else 0.0
        ey = d[ri, 1] if ri >= 0 else 0.0
        fx = d[rj, 0] if rj >= 0 else 0.0
        fy = d[rj, 1] if rj >= 0 else 0.0
        r[k] = np.hypot(dx, dy)
        dr[k] = (dx * (ex - fx) + dy * (ey - fy)) / r[k]
    return r, dr


@njit(cache=True)
def move_along_contacts(ci, cj, row, n, mu, u):
    """``u -= J^T mu`` in place: tip ``ci[k]`` by ``-mu[k] n[k]``, ``cj[k]`` by ``+mu[k] n[k]``.

    ``J`` holds the gradients of the contacts' centre distances; a tip with
    ``row < 0`` is held.
    """
    for k in range(ci.shape[0]):
        i = ci[k]
        j = cj[k]
        if row[i] >= 0:
            u[i, 0] -= mu[k] * n[k, 0]
            u[i, 1] -= mu[k] * n[k, 1]
        if row[j] >= 0:
            u[j, 0] += mu[k] * n[k, 0]
            u[j, 1] += mu[k] * n[k, 1]


@njit(cache=True)
def project_contacts(ci, cj, row, sites, u, box_x, box_y, rest, tol, maxit):
    """Put every contact (``ci[k]``, ``cj[k]``) at the centre distance ``rest[k]``, in place.

    Gauss-Seidel sweeps over the contacts (SHAKE): each moves its tips along
    the line of centres by its mismatch, shared equally between the tips
    that may move (``row >= 0``), until every mismatch is below ``tol``.
    Returns the largest mismatch left and the largest move of a tip.
    """
    worst = 0.0
    moved = 0.0
    for _ in range(maxit):
        worst = 0.0
        for k in range(ci.shape[0]):
            i = ci[k]
            j = cj[k]
            wi = 1.0 if row[i] >= 0 else 0.0
            wj = 1.0 if row[j] >= 0 else 0.0
            if wi + wj == 0.0:
                continue
            dx, dy = _separation_sliding(sites, u, i, j, box_x, box_y)
            r = np.sqrt(dx * dx + dy * dy)
            c = r - rest[k]
            if abs(c) > worst:
                worst = abs(c)
            if abs(c) <= tol:
                continue
            f = c / (r * (wi + wj))
            u[i, 0] -= wi * f * dx
            u[i, 1] -= wi * f * dy
            u[j, 0] += wj * f * dx
            u[j, 1] += wj * f * dy
            m = abs(f) * r
            if m > moved:
                moved = m
        if worst <= tol:
            break
    return worst, moved


@njit(cache=True)
def contact_normal_equations(ri, rj, n, grad, nrow):
    """The normal equations ``J J^T x = J g`` of the contacts' centre distances.

    Row ``a`` of ``J`` is the gradient of contact ``a``'s centre distance:
    ``+n[a]`` on the row ``ri[a]`` of its first tip, ``-n[a]`` on the row
    ``rj[a]`` of its second (``< 0``: a held tip, no entry).  Two contacts
    share at most one tip, so every off-diagonal entry of ``J J^T`` is one
    product ``s_a s_b n_a . n_b``; the diagonal counts the moving tips.

    Returns ``rows, cols, vals`` of ``J J^T`` (no duplicates) and ``J g``.
    """
    m = ri.shape[0]
    # the contacts touching each row, with the sign of their gradient there
    count = np.zeros(nrow + 1, np.int64)
    for a in range(m):
        if ri[a] >= 0:
            count[ri[a] + 1] += 1
        if rj[a] >= 0:
            count[rj[a] + 1] += 1
    start = np.cumsum(count)
    fill = start[:-1].copy()
    who = np.empty(start[-1], np.int64)
    sign = np.empty(start[-1])
    for a in range(m):
        if ri[a] >= 0:
            who[fill[ri[a]]] = a
            sign[fill[ri[a]]] = 1.0
            fill[ri[a]] += 1
        if rj[a] >= 0:
            who[fill[rj[a]]] = a
            sign[fill[rj[a]]] = -1.0
            fill[rj[a]] += 1
    size = m
    for w in range(nrow):
        k = start[w + 1] - start[w]
        size += k * (k - 1)
    rows = np.empty(size, np.int64)
    cols = np.empty(size, np.int64)
    vals = np.empty(size)
    rhs = np.zeros(m)
    for a in range(m):
        rows[a] = a
        cols[a] = a
        vals[a] = 0.0
    e = m
    for w in range(nrow):
        for p in range(start[w], start[w + 1]):
            a = who[p]
            vals[a] += 1.0
            rhs[a] += sign[p] * (n[a, 0] * grad[w, 0] + n[a, 1] * grad[w, 1])
            for q in range(start[w], start[w + 1]):
                b = who[q]
                if b != a:
                    rows[e] = a
                    cols[e] = b
                    vals[e] = sign[p] * sign[q] * (n[a, 0] * n[b, 0] + n[a, 1] * n[b, 1])
                    e += 1
    return rows, cols, vals, rhs


@njit(cache=True)
def add_contact_forces(ri, rj, n, force, grad):
    """``grad + J^T force`` (rows, 2) for contacts as in :func:`contact_normal_equations`."""
    out = grad.copy()
    for a in range(ri.shape[0]):
        if ri[a] >= 0:
            out[ri[a], 0] += force[a] * n[a, 0]
            out[ri[a], 1] += force[a] * n[a, 1]
        if rj[a] >= 0:
            out[rj[a], 0] -= force[a] * n[a, 0]
            out[rj[a], 1] -= force[a] * n[a, 1]
    return out


# -- the sliding model's iteration: fused steps, each the same arithmetic as the
# NumPy expressions it stands for (the etch histories stay bit for bit the same)


@njit(cache=True)
def blocks_zero(h_p, rows):
    """Whether the 2 x 2 pair blocks ``h_p[rows]`` (xx, xy, yy) are all exactly zero."""
    for k in rows:
        if h_p[k, 0] != 0.0 or h_p[k, 1] != 0.0 or h_p[k, 2] != 0.0:
            return False
    return True


@njit(cache=True)
def max_abs(a):
    """``np.max(np.abs(a))`` of a non-empty array: NaN if ``a`` holds one (0 if empty)."""
    worst = 0.0
    nan = False
    for x in a.flat:
        y = abs(x)
        if y > worst:
            worst = y
        elif y != y:
            nan = True
    return np.nan if nan else worst


@njit(cache=True)
def sliding_evaluate(u, wires, kappa, pi, pj, contact, sites, box_x, box_y, coef, two_r, rest,
                     k_c, tension, curv_cap, g_on, width, want_hessian, row, k_f, tangent):
    """Linear cantilevers of ``wires`` (stiffness ``kappa``) plus :func:`sliding_terms`.

    The moving wires are ``wires`` in the order of their rows.  Returns
    ``energy, grad, hess, gap`` as ``e_s + e_p``, ``g_s + g_p`` of
    :func:`spring_terms` and :func:`sliding_terms` (the same sums), and
    ``max |grad|``.
    """
    e_s, g_s = spring_terms(u, wires, kappa, True)
    e_p, grad, hess, gap = sliding_terms(pi, pj, contact, sites, u, box_x, box_y, coef, two_r,
                                         rest, k_c, tension, curv_cap, g_on, width,
                                         want_hessian, row, kappa.shape[0], k_f, tangent)
    for r in range(grad.shape[0]):
        grad[r, 0] = g_s[r, 0] + grad[r, 0]
        grad[r, 1] = g_s[r, 1] + grad[r, 1]
    return e_s + e_p, grad, hess, gap, max_abs(grad)


@njit(cache=True)
def open_gap_min(gap, contact):
    """The smallest gap of the pairs that are not contacts (NaN skipped; inf if none).

    ``np.any(~contact & (gap < x))`` is ``open_gap_min(gap, contact) < x``.
    """
    low = np.inf
    for k in range(gap.shape[0]):
        if not contact[k] and gap[k] < low:
            low = gap[k]
    return low


@njit(cache=True)
def cluster_stops(frac, alpha, pi, pj, label, active_label, n):
    """Step of each active wire: ``alpha``, or the least ``frac <= alpha`` of its cluster's pairs.

    ``label`` is the cluster of every wire (``n`` of them), ``active_label``
    that of each active wire; a pair's fraction stops both of its clusters.
    Returns the steps and their smallest and largest values.
    """
    stop = np.full(n, alpha)
    for k in range(frac.shape[0]):
        f = frac[k]
        if f <= alpha:
            a = label[pi[k]]
            b = label[pj[k]]
            if f < stop[a]:
                stop[a] = f
            if f < stop[b]:
                stop[b] = f
    q = active_label.shape[0]
    steps = np.empty(q)
    low = np.inf
    high = -np.inf
    for k in range(q):
        s = stop[active_label[k]]
        steps[k] = s
        if s < low:
            low = s
        if s > high:
            high = s
    return steps, low, high


@njit(cache=True)
def trial_point(u, active, u0, steps, d, end, r0, dr, ci, cj, sites, box_x, box_y):
    """Move the active wires to ``u0 + steps d`` (in place) and measure their contacts.

    ``u[active[q]] = u0[q] + steps[q] d[q]``; contact ``k`` is to have the
    length ``r0[k] + min(steps[end[k]], 1) dr[k]``.  Returns that
    ``length`` and :func:`contact_mismatch` of the contacts ``ci``, ``cj``
    there.
    """
    for q in range(active.shape[0]):
        w = active[q]
        u[w, 0] = u0[q, 0] + steps[q] * d[q, 0]
        u[w, 1] = u0[q, 1] + steps[q] * d[q, 1]
    m = ci.shape[0]
    length = np.empty(m)
    for k in range(m):
        s = steps[end[k]]
        if s > 1.0:
            s = 1.0
        length[k] = r0[k] + s * dr[k]
    n, c, worst = contact_mismatch(ci, cj, sites, u, box_x, box_y, length)
    return length, n, c, worst


@njit(cache=True)
def hessian_values(dspring, qi, qj, qh, keep, index, size):
    """``np.bincount(index, vals, minlength=size)`` of the triplets of :func:`assemble_hessian`.

    The pair blocks are ``qh[keep]``.  The values are added in the order of
    the triplets, as ``bincount`` adds them, so the sums are the same: with
    ``index = rows * m + cols`` the dense ``m x m`` Hessian, with the
    ``slot`` of :func:`csc_pattern` its CSC data.
    """
    out = np.zeros(size)
    t = 0
    for b in range(dspring.shape[0]):
        out[index[t]] += dspring[b, 0]
        out[index[t + 1]] += dspring[b, 1]
        out[index[t + 2]] += dspring[b, 1]
        out[index[t + 3]] += dspring[b, 2]
        t += 4
    for k in range(qi.shape[0]):
        bi = qi[k]
        bj = qj[k]
        h0 = qh[keep[k], 0]
        h1 = qh[keep[k], 1]
        h2 = qh[keep[k], 2]
        for e in range(4):
            ba, bc, sign = _pair_block(bi, bj, e)
            if ba < 0 or bc < 0:
                continue
            out[index[t]] += sign * h0
            out[index[t + 1]] += sign * h1
            out[index[t + 2]] += sign * h1
            out[index[t + 3]] += sign * h2
            t += 4
    return out


@njit(cache=True)
def contact_gram(ri, rj, n, nrow, dense, slot, data):
    """``J J^T`` of :func:`contact_normal_equations` and ``1e-12`` of its largest diagonal entry.

    Returns that shift and, with ``dense``, the matrix plus the shift on its
    diagonal; else an empty array, and triplet ``e`` of ``J J^T`` is
    written to ``data[slot[e]]`` (the CSC data of :func:`csc_pattern`).
    """
    m = ri.shape[0]
    rows, cols, vals, _ = contact_normal_equations(ri, rj, n, np.zeros((nrow, 2)), nrow)
    top = vals[0] if m else 0.0
    for a in range(1, m):
        if vals[a] > top:
            top = vals[a]
    shift = 1e-12 * top
    normal = np.zeros((m, m) if dense else (0, 0))
    if dense:
        for e in range(rows.shape[0]):
            normal[rows[e], cols[e]] = vals[e]
        for a in range(m):
            normal[a, a] += shift
    else:
        for e in range(rows.shape[0]):
            data[slot[e]] = vals[e]
    return shift, normal


@njit(cache=True)
def contact_least_squares(ci, cj, row, sites, u, box_x, box_y, rest, grad, nrow, dense):
    """The normal equations of the contact forces that best balance ``grad``.

    With ``n`` the unit vectors from tip ``cj`` to tip ``ci`` (minimum
    image, the rest sites subtracted first) and ``ri = row[ci]``,
    ``rj = row[cj]``: :func:`contact_normal_equations` of them with the
    diagonal of ``J J^T`` shifted by ``1e-12`` of its largest entry.
    Returns ``n``, ``ri``, ``rj``, the extensions ``r - rest``, the
    triplets (shifted), ``J grad`` and, with ``dense``, the shifted ``m x m``
    matrix (else an empty array).
    """
    m = ci.shape[0]
    n = np.empty((m, 2))
    ext = np.empty(m)
    ri = np.empty(m, np.int64)
    rj = np.empty(m, np.int64)
    for k in range(m):
        dx, dy = _separation_sliding(sites, u, ci[k], cj[k], box_x, box_y)
        r = np.hypot(dx, dy)
        n[k, 0] = dx / r
        n[k, 1] = dy / r
        ext[k] = r - rest
        ri[k] = row[ci[k]]
        rj[k] = row[cj[k]]
    rows, cols, vals, rhs = contact_normal_equations(ri, rj, n, grad, nrow)
    top = vals[0] if m else 0.0
    for a in range(1, m):
        if vals[a] > top:
            top = vals[a]
    shift = 1e-12 * top
    for a in range(m):
        vals[a] += shift
    normal = np.zeros((m, m) if dense else (0, 0))
    if dense:
        for e in range(rows.shape[0]):
            normal[rows[e], cols[e]] = vals[e]
    return n, ri, rj, ext, rows, cols, vals, rhs, normal


@njit(cache=True)
def step_setup(u, active, grad, d, pi, pj, contact, sites, row, box_x, box_y, contact_r, alpha,
               ci, cj):
    """What the line search along the step ``d`` starts from, in one call.

    Returns ``u[active]``, :func:`sliding_fractions` (up to ``alpha``),
    :func:`contact_rates` of the contacts ``ci``, ``cj`` and the slope of
    each wire's share of the energy, ``np.einsum("ij,ij->i", grad, d)``
    (summed as einsum sums, from +0: the same bits, signed zeros included).
    """
    q = active.shape[0]
    u0 = np.empty((q, 2))
    gd = np.empty(q)
    for k in range(q):
        w = active[k]
        u0[k, 0] = u[w, 0]
        u0[k, 1] = u[w, 1]
        s = 0.0
        s += grad[k, 0] * d[k, 0]
        s += grad[k, 1] * d[k, 1]
        gd[k] = s
    frac = sliding_fractions(pi, pj, contact, sites, u, d, row, box_x, box_y, contact_r, alpha)
    r0, dr = contact_rates(ci, cj, row, sites, u, d, box_x, box_y)
    return u0, frac, r0, dr, gd


@njit(cache=True)
def mean_stiffness(h_s):
    """``float(np.mean(h_s[:, 0] + h_s[:, 2])) / 2.0`` (NumPy's pairwise sum)."""
    n = h_s.shape[0]
    q = np.empty(n)
    for k in range(n):
        q[k] = h_s[k, 0] + h_s[k, 2]
    return _pairwise_sum(q) / n / 2.0


@njit(cache=True)
def contacts_among(pi, pj, n, table):
    """Which listed pairs are contacts: ``is_member(pi * n + pj, table)`` and its indices.

    Returns the keys ``pi * n + pj``, the mask, the indices of the contacts
    among the pairs and their ends ``pi``, ``pj``.
    """
    p = pi.shape[0]
    key = np.empty(p, np.int64)
    for k in range(p):
        key[k] = pi[k] * n + pj[k]
    table = np.sort(table)
    size = table.shape[0]
    contact = np.zeros(p, np.bool_)
    count = 0
    if size:
        at = np.searchsorted(table, key)
        for k in range(p):
            if at[k] < size and table[at[k]] == key[k]:
                contact[k] = True
                count += 1
    idx = np.empty(count, np.int64)
    count = 0
    for k in range(p):
        if contact[k]:
            idx[count] = k
            count += 1
    return key, contact, idx, pi[idx], pj[idx]


@njit(cache=True)
def same_bits(a, b):
    """True if the 2-column arrays ``a`` and ``b`` hold the same numbers, signs of zeros included.

    (False for any NaN: a conservative test of "nothing has moved".)
    """
    if a.shape[0] != b.shape[0] or a.shape[1] != b.shape[1]:
        return False
    for i in range(a.shape[0]):
        for j in range(a.shape[1]):
            x = a[i, j]
            y = b[i, j]
            if not (x == y and np.signbit(x) == np.signbit(y)):
                return False
    return True


@njit(cache=True)
def balance_forces(ri, rj, n, x, grad):
    """:func:`add_contact_forces` of the forces ``-x``, and the largest component left.

    Returns ``grad + J^T (-x)`` and its :func:`max_abs`.
    """
    out = add_contact_forces(ri, rj, n, -x, grad)
    return out, max_abs(out)


@njit(cache=True)
def updated_tensions(tension, idx, k_c, ext, x, limit):
    """The contacts' new multipliers ``clip(tension[idx] + k_c ext - x, -limit, limit)``.

    Summed in that order (``(tension + k_c ext) + (-x)``) and clipped to
    ``[-limit, limit]`` for a positive ``limit`` (``np.clip``, whose ties
    at the bounds can only differ in the sign of a zero bound).  Returns
    them and the array of every pair's multiplier: 0, and those at ``idx``.
    """
    m = idx.shape[0]
    new = np.empty(m)
    full = np.zeros(tension.shape[0])
    for a in range(m):
        v = tension[idx[a]] + k_c * ext[a] + (-x[a])
        if v < -limit:
            v = -limit
        elif v > limit:
            v = limit
        new[a] = v
        full[idx[a]] = v
    return new, full
