"""The physics of one wire and one pair of wires, as closed formulas.

Van der Waals attraction between parallel cylinders (Israelachvili,
*Intermolecular and Surface Forces*; the source paper's Eqs. 4-6), the
Euler-Bernoulli cantilever, its large-deflection (elastica) compliance
(Bisshopp & Drucker, Q. Appl. Math. 3, 272, 1945), and the two analytic
instability lengths that the mechanics must reproduce.

All arguments and results are SI.  Every function accepts numpy arrays
and broadcasts.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from ._errors import ParameterError

__all__ = [
    "cantilever_deflection",
    "cantilever_stiffness",
    "cylinder_energy",
    "cylinder_force",
    "dimensionless_group",
    "elastica_deflection",
    "elastica_load",
    "force_constant",
    "lattice_instability_length",
    "pair_snap_in_length",
    "second_moment",
    "tip_energy",
    "tip_force",
]


def cylinder_energy(gap, length, radius1, radius2, hamaker):
    """Van der Waals energy of two parallel cylinders a ``gap`` apart (``gap << R``).

    ``W = -A L / (12 sqrt(2) D^(3/2)) * sqrt(R1 R2 / (R1 + R2))``
    (Israelachvili; the paper's Eq. 4).

    Parameters
    ----------
    gap : array_like
        Surface-to-surface distance D (m).
    length : float or array_like
        Length over which the cylinders face each other (m).
    radius1, radius2 : float
        Radii of the two cylinders (m).
    hamaker : float
        Hamaker constant A (J).

    Returns
    -------
    ndarray
        Energy (J), negative: the cylinders attract.

    Raises
    ------
    TypeError
        If an argument is not a number or an array of numbers.

    See Also
    --------
    cylinder_force : Its derivative with respect to the gap.
    tip_energy : The same for two equal wires.

    Examples
    --------
    >>> from condperc import physics
    >>> float(physics.cylinder_energy(10e-9, 500e-9, 20e-9, 20e-9, 1e-20))
    -2.946278254943947e-20
    """
    gap = np.asarray(gap, dtype=float)
    reduced = np.sqrt(radius1 * radius2 / (radius1 + radius2))
    return -hamaker * length * reduced / (12.0 * math.sqrt(2.0) * gap**1.5)


def cylinder_force(gap, length, radius1, radius2, hamaker):
    """Magnitude of the attractive force between two parallel cylinders.

    ``F = -dW/dD = A L / (8 sqrt(2) D^(5/2)) * sqrt(R1 R2 / (R1 + R2))``
    (the paper's Eq. 5).

    Parameters
    ----------
    gap : array_like
        Surface-to-surface distance D (m).
    length : float or array_like
        Length over which the cylinders face each other (m).
    radius1, radius2 : float
        Radii of the two cylinders (m).
    hamaker : float
        Hamaker constant A (J).

    Returns
    -------
    ndarray
        Attractive force (N).

    Raises
    ------
    TypeError
        If an argument is not a number or an array of numbers.

    See Also
    --------
    cylinder_energy : The energy it derives from.
    tip_force : The same for two equal wires.

    Examples
    --------
    >>> from condperc import physics
    >>> f"{float(physics.cylinder_force(10e-9, 500e-9, 20e-9, 20e-9, 1e-20)):.3e}"
    '4.419e-12'
    """
    gap = np.asarray(gap, dtype=float)
    reduced = np.sqrt(radius1 * radius2 / (radius1 + radius2))
    return hamaker * length * reduced / (8.0 * math.sqrt(2.0) * gap**2.5)


def force_constant(radius, hamaker):
    """``C = A sqrt(R) / 16``, so that the equal-radii force is ``C L / D^(5/2)``.

    Parameters
    ----------
    radius : float or array_like
        Wire radius R (m).
    hamaker : float
        Hamaker constant A (J).

    Returns
    -------
    float or ndarray
        C (J m^(1/2)).

    Raises
    ------
    TypeError
        If an argument is not a number or an array of numbers.

    See Also
    --------
    tip_force : The force it scales.

    Examples
    --------
    >>> from condperc import physics
    >>> f"{float(physics.force_constant(20e-9, 1e-20)):.4e}"
    '8.8388e-26'
    """
    return hamaker * np.sqrt(radius) / 16.0


def tip_force(gap, overlap_length, radius, hamaker):
    """Attractive force between two equal wires: ``A L sqrt(R) / (16 D^(5/2))`` (paper Eq. 6).

    Parameters
    ----------
    gap : array_like
        Distance D between the tips' surfaces (m).
    overlap_length : float or array_like
        Length over which the wires face each other, ``min(L_i, L_j)`` in
        the model (m).
    radius : float
        Wire radius R (m).
    hamaker : float
        Hamaker constant A (J).

    Returns
    -------
    ndarray
        Attractive force (N).

    Raises
    ------
    TypeError
        If an argument is not a number or an array of numbers.

    See Also
    --------
    force_constant : Its prefactor C.
    cylinder_force : The same for unequal radii.

    Examples
    --------
    The paper's constants (A = 1e-20 J, L = 500 nm, R = 20 nm, D = 10 nm)
    give 4.42 pN, not the 44 pN it prints (:mod:`condperc.audit`):

    >>> from condperc import physics
    >>> f"{float(physics.tip_force(10e-9, 500e-9, 20e-9, 1e-20)) * 1e12:.2f} pN"
    '4.42 pN'
    """
    gap = np.asarray(gap, dtype=float)
    return force_constant(radius, hamaker) * overlap_length / gap**2.5


def tip_energy(gap, overlap_length, radius, hamaker):
    """Energy of two equal wires: ``-A L sqrt(R/2) / (12 sqrt(2) D^(3/2))``.

    Parameters
    ----------
    gap : array_like
        Distance D between the tips' surfaces (m).
    overlap_length : float or array_like
        Length over which the wires face each other (m).
    radius : float
        Wire radius R (m).
    hamaker : float
        Hamaker constant A (J).

    Returns
    -------
    ndarray
        Energy (J), negative.

    Raises
    ------
    TypeError
        If an argument is not a number or an array of numbers.

    See Also
    --------
    tip_force : Minus its derivative with respect to the gap.

    Examples
    --------
    >>> from condperc import physics
    >>> float(physics.tip_energy(10e-9, 500e-9, 20e-9, 1e-20)) < 0
    True
    """
    return cylinder_energy(gap, overlap_length, radius, radius, hamaker)


def second_moment(radius):
    """Second moment of area of a solid circular section, ``I = pi R^4 / 4``.

    Parameters
    ----------
    radius : float or array_like
        Wire radius R (m).

    Returns
    -------
    ndarray
        I (m^4).

    Raises
    ------
    TypeError
        If an argument is not a number or an array of numbers.

    See Also
    --------
    cantilever_stiffness : Where it enters.

    Examples
    --------
    >>> from condperc import physics
    >>> f"{float(physics.second_moment(20e-9)):.4e}"
    '1.2566e-31'
    """
    return np.pi * np.asarray(radius, dtype=float) ** 4 / 4.0


def cantilever_stiffness(length, radius, youngs_modulus):
    """Tip stiffness of a clamped-free cantilever, ``k = 3 E I / L^3``.

    Parameters
    ----------
    length : array_like
        Free length L (m).
    radius : float
        Wire radius R (m).
    youngs_modulus : float
        Young's modulus E (Pa).

    Returns
    -------
    ndarray
        k (N/m).

    Raises
    ------
    TypeError
        If an argument is not a number or an array of numbers.

    See Also
    --------
    cantilever_deflection : F / k.
    elastica_deflection : Beyond small deflections.

    Examples
    --------
    >>> from condperc import physics
    >>> f"{float(physics.cantilever_stiffness(500e-9, 20e-9, 7.8e7)):.3e} N/m"
    '2.352e-04 N/m'
    """
    length = np.asarray(length, dtype=float)
    return 3.0 * youngs_modulus * second_moment(radius) / length**3


def cantilever_deflection(force, length, radius, youngs_modulus):
    """Small-deflection tip displacement ``F L^3 / (3 E I)``.

    Parameters
    ----------
    force : array_like
        Tip load F (N).
    length : array_like
        Free length L (m).
    radius : float
        Wire radius R (m).
    youngs_modulus : float
        Young's modulus E (Pa).

    Returns
    -------
    ndarray
        Tip displacement (m).

    Raises
    ------
    TypeError
        If an argument is not a number or an array of numbers.

    See Also
    --------
    cantilever_stiffness : The stiffness it divides by.

    Examples
    --------
    The paper's 19 nm, from the force its constants give (4.42 pN):

    >>> from condperc import physics
    >>> f"{float(physics.cantilever_deflection(4.42e-12, 500e-9, 20e-9, 7.8e7)) * 1e9:.1f} nm"
    '18.8 nm'
    """
    return np.asarray(force, dtype=float) / cantilever_stiffness(length, radius, youngs_modulus)


# --- the elastica ---------------------------------------------------------

_ALPHA_MAX = 12.0  # largest tabulated load F L^2 / (E I); tip then bent ~ 80 degrees


def _shoot(alpha: float):
    """Solve theta'' = -alpha cos(theta), theta(0) = 0, theta'(1) = 0 by shooting.

    ``theta(s)`` is the slope angle along the normalised arc length of a
    cantilever clamped at s = 0 and loaded at s = 1 by a force of fixed
    direction perpendicular to the clamp.  Returns ``(delta, x)``: the tip
    deflection along the load and the tip's position along the clamp axis,
    both over L.
    """
    from scipy.integrate import solve_ivp  # lazy: keeps `import condperc` fast
    from scipy.optimize import brentq  # lazy: keeps `import condperc` fast

    def rhs(s, y):
        theta, kappa, _, _ = y
        return [kappa, -alpha * math.cos(theta), math.sin(theta), math.cos(theta)]

    def end(kappa0):
        sol = solve_ivp(rhs, (0.0, 1.0), [0.0, kappa0, 0.0, 0.0], method="DOP853",
                        rtol=1e-12, atol=1e-14)
        return sol.y[:, -1]

    if alpha == 0.0:
        return 0.0, 1.0
    # theta'(0) equals alpha * x_tip, which lies in (0, alpha].
    kappa0 = brentq(lambda k: end(k)[1], 1e-12 * alpha, alpha * (1 + 1e-9), xtol=1e-15,
                    rtol=1e-14)
    _, _, delta, x = end(kappa0)
    return delta, x


@functools.lru_cache(maxsize=1)
def _elastica_table():
    alpha = np.concatenate(([0.0], np.geomspace(1e-3, _ALPHA_MAX, 160)))
    delta = np.array([_shoot(a)[0] for a in alpha])
    return alpha, delta


def elastica_deflection(load):
    """Large-deflection tip deflection of a cantilever with a tip load.

    Parameters
    ----------
    load : array_like
        Dimensionless load ``alpha = F L^2 / (E I)``, in ``[0, 12]``.

    Returns
    -------
    ndarray
        Tip deflection along the load over the length, ``delta / L``.  For
        small loads it tends to ``alpha / 3`` (Euler-Bernoulli).

    Raises
    ------
    ParameterError
        If a load lies outside ``[0, 12]``.

    See Also
    --------
    elastica_load : The inverse.
    cantilever_deflection : The small-deflection limit.

    Notes
    -----
    The elastica ``theta'' = -alpha cos(theta)`` is solved once by shooting
    (DOP853, rtol 1e-12) on 161 loads and interpolated with a monotone cubic,
    accurate to about 1e-7 relative.  Values follow Bisshopp & Drucker (1945).

    Examples
    --------
    >>> from condperc import physics
    >>> round(float(physics.elastica_deflection(0.3)), 4)  # alpha / 3 = 0.1, less a little
    0.099
    """
    from scipy.interpolate import PchipInterpolator  # lazy: keeps `import condperc` fast

    alpha, delta = _elastica_table()
    load = np.asarray(load, dtype=float)
    if np.any(load < 0) or np.any(load > _ALPHA_MAX):
        raise ParameterError(f"load: the elastica load must lie in [0, {_ALPHA_MAX}]")
    # interpolate delta/alpha, smooth and -> 1/3 at alpha = 0
    ratio = np.where(alpha > 0, delta / np.where(alpha > 0, alpha, 1.0), 1.0 / 3.0)
    return load * PchipInterpolator(alpha, ratio)(load)


def elastica_load(deflection):
    """Inverse of :func:`elastica_deflection`: the load for a tip deflection.

    Parameters
    ----------
    deflection : array_like
        Tip deflection along the load over the length, ``delta / L``.

    Returns
    -------
    ndarray
        Dimensionless load ``alpha = F L^2 / (E I)``.

    Raises
    ------
    ParameterError
        If a deflection lies outside the tabulated range (about 0.8 L).

    See Also
    --------
    elastica_deflection : The forward map.

    Examples
    --------
    >>> from condperc import physics
    >>> round(float(physics.elastica_load(physics.elastica_deflection(0.3))), 6)
    0.3
    """
    from scipy.interpolate import PchipInterpolator  # lazy: keeps `import condperc` fast

    alpha, delta = _elastica_table()
    deflection = np.asarray(deflection, dtype=float)
    if np.any(deflection < 0) or np.any(deflection > delta[-1]):
        raise ParameterError(f"deflection: the elastica deflection must lie in "
                             f"[0, {delta[-1]:.4f}] L")
    ratio = np.where(delta > 0, alpha / np.where(delta > 0, delta, 1.0), 3.0)
    return deflection * PchipInterpolator(delta, ratio)(deflection)


# --- analytic instabilities ------------------------------------------------

def pair_snap_in_length(radius, wall_gap, youngs_modulus, hamaker):
    """Length at which two free, equal wires facing each other snap together.

    Tangency of the elastic force ``k x`` of each wire and the van der Waals
    force ``C L / g^(5/2)``, with ``g = g0 - 2x``, gives ``x = g/5``, so the
    gap at snap-in is ``g_s = 5 g0 / 7`` and ``L*^4 = 3 E I g_s^(7/2) / (5 C)``,
    ``C = A sqrt(R) / 16``.

    Parameters
    ----------
    radius : float
        Wire radius R (m).
    wall_gap : float
        Gap g0 between neighbouring wires at rest (m).
    youngs_modulus : float
        Young's modulus E (Pa).
    hamaker : float
        Hamaker constant A (J).

    Returns
    -------
    float
        L* (m).

    Raises
    ------
    TypeError
        If an argument is not a number or an array of numbers.

    See Also
    --------
    lattice_instability_length : 1.13 times longer.

    Examples
    --------
    The paper's constants (R = 20 nm, g0 = 10 nm, E = 7.8e7 Pa, A = 1e-20 J):
    >>> from condperc import physics
    >>> f"{physics.pair_snap_in_length(20e-9, 10e-9, 7.8e7, 1e-20) * 1e9:.0f} nm"
    '213 nm'
    """
    g_s = 5.0 * wall_gap / 7.0
    c = force_constant(radius, hamaker)
    return (3.0 * youngs_modulus * second_moment(radius) * g_s**3.5 / (5.0 * c)) ** 0.25


def lattice_instability_length(radius, wall_gap, youngs_modulus, hamaker):
    """Length at which an infinite uniform lattice first loses stability.

    Linear stability of the uniform square lattice with nearest-neighbour
    tip forces; the first unstable mode has neighbouring columns pairing up,
    wavevector ``q = (pi, 0)``: ``L_lat^4 = 3 E I g0^(7/2) / (10 C)``, which is
    ``(7/5)^(7/8) / 2^(1/4) = 1.13`` times :func:`pair_snap_in_length`.

    Parameters
    ----------
    radius : float
        Wire radius R (m).
    wall_gap : float
        Gap g0 between neighbouring wires at rest (m).
    youngs_modulus : float
        Young's modulus E (Pa).
    hamaker : float
        Hamaker constant A (J).

    Returns
    -------
    float
        L_lat (m).

    Raises
    ------
    TypeError
        If an argument is not a number or an array of numbers.

    See Also
    --------
    pair_snap_in_length : The pair's instability.

    Examples
    --------
    >>> from condperc import physics
    >>> args = (20e-9, 10e-9, 7.8e7, 1e-20)
    >>> round(float(physics.lattice_instability_length(*args) / physics.pair_snap_in_length(*args)), 3)
    1.129
    """
    c = force_constant(radius, hamaker)
    return (3.0 * youngs_modulus * second_moment(radius) * wall_gap**3.5 / (10.0 * c)) ** 0.25


def dimensionless_group(length, radius, wall_gap, youngs_modulus, hamaker):
    """``lambda = C L^4 / (E I g0^(7/2))``: the one group the mechanics depends on.

    Together with ``D0/g0``, ``R/g0`` and the length spread it fixes the
    clumping; two materials with the same ``lambda(t)`` clump identically.

    Parameters
    ----------
    length : array_like
        Exposed wire length L (m).
    radius : float
        Wire radius R (m).
    wall_gap : float
        Gap g0 between neighbouring wires at rest (m).
    youngs_modulus : float
        Young's modulus E (Pa).
    hamaker : float
        Hamaker constant A (J).

    Returns
    -------
    ndarray
        lambda (dimensionless).

    Raises
    ------
    TypeError
        If an argument is not a number or an array of numbers.

    See Also
    --------
    pair_snap_in_length : Reached at lambda = (3/5) (5/7)^(7/2) = 0.185.

    Examples
    --------
    >>> from condperc import physics
    >>> args = (20e-9, 10e-9, 7.8e7, 1e-20)
    >>> round(float(physics.dimensionless_group(physics.pair_snap_in_length(*args), *args)), 4)
    0.1848
    """
    c = force_constant(radius, hamaker)
    length = np.asarray(length, dtype=float)
    return c * length**4 / (youngs_modulus * second_moment(radius) * wall_gap**3.5)
