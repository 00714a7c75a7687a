"""Electrical physics of one junction and one wire, as closed formulas.

What a contact between two tips and the exposed length of a wire conduct,
from the metal's constants rather than from an invented resistance:

Adhesive contact
    Two tips held together by van der Waals adhesion at the cut-off
    distance ``D0`` touch over a circle of radius ``a``.  The work of
    adhesion is ``W = A / (12 pi D0^2)`` (Israelachvili, *Intermolecular and
    Surface Forces*, 3rd ed., Eq. 13.11).  The contact radius at zero
    external load follows from the Maugis-Dugdale model (Maugis, J. Colloid
    Interface Sci. 150, 243, 1992), whose limits are the DMT model (stiff,
    weakly adhesive contacts: Tabor parameter ``mu < 0.1``) and the JKR
    model (soft, strongly adhesive contacts: ``mu > 5``); see
    :func:`adhesive_contact`.
Constriction resistance
    Wexler's interpolation (Proc. Phys. Soc. 89, 927, 1966) between the
    Sharvin (ballistic, ``a << l``) and Maxwell (diffusive, ``a >> l``)
    resistances of a circular contact of radius ``a`` in a metal of
    resistivity ``rho`` and electron mean free path ``l``, with the
    Nikolic-Allen fit of Wexler's function Gamma(K) (PRB 60, 3963, 1999);
    see :func:`wexler_resistance`.
Size-effect resistivity
    Grain-boundary scattering in a polycrystalline wire whose grains are
    as large as its diameter (Mayadas & Shatzkes, PRB 1, 1382, 1970); see
    :func:`mayadas_shatzkes_resistivity`.
Tunnelling
    Simmons' low-bias conductance of a thin insulating gap (J. Appl. Phys.
    34, 1793, 1963); see :func:`simmons_conductance`.

Every number and its source is also in ``docs/conduction.md``.  All
arguments and results are SI; the formulas broadcast over numpy arrays.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.constants import e, h, m_e

__all__ = [
    "AdhesiveContact",
    "adhesive_contact",
    "effective_modulus",
    "maugis_zero_load_radius",
    "maxwell_resistance",
    "mayadas_shatzkes_resistivity",
    "sharvin_resistance",
    "simmons_conductance",
    "simmons_pair_conductance",
    "tabor_parameter",
    "wexler_gamma",
    "wexler_resistance",
    "work_of_adhesion",
]

#: Maugis' Dugdale range ``h0 = 0.97 D0`` matches the largest stress of a
#: Lennard-Jones law, ``sigma0 h0 = W`` (Maugis 1992).
DUGDALE_RANGE = 0.97


def work_of_adhesion(hamaker, contact_distance):
    """``W = A / (12 pi D0^2)`` (J/m^2): the van der Waals energy per area at contact.

    Parameters
    ----------
    hamaker : float
        Hamaker constant A (J).
    contact_distance : array_like
        Cut-off distance D0 (m).

    Returns
    -------
    ndarray
        W (J/m^2).

    Raises
    ------
    TypeError
        If an argument is not a number or an array of numbers.

    See Also
    --------
    tabor_parameter, adhesive_contact

    Examples
    --------
    >>> from condperc import conduction
    >>> round(float(conduction.work_of_adhesion(2.5e-19, 0.165e-9)), 3)  # Au across water
    0.244
    """
    return hamaker / (12.0 * math.pi * np.asarray(contact_distance, dtype=float) ** 2)


def effective_modulus(youngs_modulus, poisson_ratio):
    """Contact modulus of two bodies of the same metal, ``E* = E / (2 (1 - nu^2))`` (Pa).

    Parameters
    ----------
    youngs_modulus : float or array_like
        Young's modulus E (Pa).
    poisson_ratio : float or array_like
        Poisson's ratio nu.

    Returns
    -------
    float or ndarray
        E* (Pa).

    Raises
    ------
    TypeError
        If an argument is not a number or an array of numbers.

    See Also
    --------
    tabor_parameter

    Examples
    --------
    >>> from condperc import conduction
    >>> f"{conduction.effective_modulus(78e9, 0.44) / 1e9:.1f} GPa"
    '48.4 GPa'
    """
    return youngs_modulus / (2.0 * (1.0 - poisson_ratio**2))


def tabor_parameter(radius, youngs_modulus, poisson_ratio, work, contact_distance):
    """Tabor's ``mu = (R W^2 / (E*^2 D0^3))^(1/3)`` (Tabor, J. Colloid Interface Sci. 58, 2, 1977).

    ``radius`` is the contact's equivalent radius.  ``mu < 0.1``: DMT
    (the surfaces deform little next to the range of the forces);
    ``mu > 5``: JKR.

    Parameters
    ----------
    radius : float
        Equivalent radius of the contact (m).
    youngs_modulus : float
        Young's modulus E (Pa).
    poisson_ratio : float
        Poisson's ratio.
    work : float
        Work of adhesion W (J/m^2).
    contact_distance : float
        Cut-off distance D0 (m).

    Returns
    -------
    float
        mu (dimensionless).

    Raises
    ------
    TypeError
        If an argument is not a number or an array of numbers.

    See Also
    --------
    maugis_zero_load_radius : The contact radius for any mu.

    Examples
    --------
    >>> from condperc import conduction
    >>> w = conduction.work_of_adhesion(2.5e-19, 0.165e-9)
    >>> round(float(conduction.tabor_parameter(20e-9, 78e9, 0.44, w, 0.165e-9)), 2)  # gold
    0.48
    """
    e_star = effective_modulus(youngs_modulus, poisson_ratio)
    return (radius * work**2 / (e_star**2 * contact_distance**3)) ** (1.0 / 3.0)


def _md_zero_load(lam: float) -> float:
    """Maugis-Dugdale contact radius at zero load, in units of ``(pi W R^2 / K)^(1/3)``.

    Maugis 1992 (also Johnson & Greenwood, J. Colloid Interface Sci. 192,
    326, 1997, Eqs. 5-6), with ``m = c / a`` the ratio of the radii of the
    cohesive zone and the contact:

    * ``P = A^3 - lam A^2 (sqrt(m^2-1) + m^2 arccos(1/m)) = 0``
    * ``lam A^2 / 2 (sqrt(m^2-1) + (m^2-2) arccos(1/m))
      + 4 lam^2 A / 3 (sqrt(m^2-1) arccos(1/m) - m + 1) = 1``

    The first gives ``A(m)``; the second is solved for ``m`` with brentq.
    """
    from scipy.optimize import brentq  # lazy: keeps `import condperc` fast

    def radius_of(m):
        s = math.sqrt(m * m - 1.0)
        return lam * (s + m * m * math.acos(1.0 / m))

    def residual(m):
        s = math.sqrt(m * m - 1.0)
        acos = math.acos(1.0 / m)
        a = radius_of(m)
        return (lam * a * a / 2.0 * (s + (m * m - 2.0) * acos)
                + 4.0 * lam * lam * a / 3.0 * (s * acos - m + 1.0) - 1.0)

    lo, hi = 1.0 + 1e-15, 2.0
    while residual(hi) < 0.0:
        hi = 1.0 + 2.0 * (hi - 1.0)
    m = brentq(residual, lo, hi, xtol=1e-15, rtol=1e-14, maxiter=500)
    return radius_of(m)


def maugis_zero_load_radius(radius, youngs_modulus, poisson_ratio, work, contact_distance):
    """Contact radius (m) of an adhesive sphere-on-flat contact at zero external load.

    Maugis-Dugdale with ``lambda = 2 sigma0 (R / (pi W K^2))^(1/3)``,
    ``K = 4 E* / 3``, ``sigma0 = W / (0.97 D0)``.  Tends to the DMT radius
    ``(2 pi W R^2 / K)^(1/3)`` for ``lambda -> 0`` and to the JKR radius
    ``(6 pi W R^2 / K)^(1/3)`` for ``lambda -> inf``.  Scalars only.

    Parameters
    ----------
    radius : float
        Equivalent radius R of the contact (m).
    youngs_modulus : float
        Young's modulus E (Pa).
    poisson_ratio : float
        Poisson's ratio.
    work : float
        Work of adhesion W (J/m^2).
    contact_distance : float
        Cut-off distance D0 (m).

    Returns
    -------
    float
        Contact radius a (m).

    Raises
    ------
    TypeError
        If an argument is an array (scalars only).

    See Also
    --------
    tabor_parameter, adhesive_contact

    Examples
    --------
    >>> from condperc import conduction
    >>> w = float(conduction.work_of_adhesion(2.5e-19, 0.165e-9))
    >>> f"{conduction.maugis_zero_load_radius(20e-9, 78e9, 0.44, w, 0.165e-9) * 1e9:.2f} nm"
    '2.58 nm'
    """
    k = 4.0 / 3.0 * effective_modulus(youngs_modulus, poisson_ratio)
    sigma0 = work / (DUGDALE_RANGE * contact_distance)
    scale = (math.pi * work * radius**2 / k) ** (1.0 / 3.0)
    lam = 2.0 * sigma0 * (radius / (math.pi * work * k**2)) ** (1.0 / 3.0)
    return float(scale * _md_zero_load(float(lam)))


def sharvin_resistance(contact_radius, resistivity, mean_free_path):
    """Ballistic (Sharvin) resistance ``4 rho l / (3 pi a^2)`` of a circular contact (ohm).

    Parameters
    ----------
    contact_radius : array_like
        Radius a of the contact (m).
    resistivity : float
        Bulk resistivity rho (ohm m).
    mean_free_path : float
        Electron mean free path l (m).

    Returns
    -------
    ndarray
        Resistance (ohm).

    Raises
    ------
    TypeError
        If an argument is not a number or an array of numbers.

    See Also
    --------
    wexler_resistance : Between this limit and the Maxwell one.

    Examples
    --------
    >>> from condperc import conduction
    >>> round(float(conduction.sharvin_resistance(2e-9, 2.2e-8, 38e-9)), 1)
    88.7
    """
    a = np.asarray(contact_radius, dtype=float)
    return 4.0 * resistivity * mean_free_path / (3.0 * math.pi * a**2)


def maxwell_resistance(contact_radius, resistivity):
    """Diffusive (Maxwell/Holm) spreading resistance ``rho / (2 a)`` of a circular contact (ohm).

    Both half-spaces together: ``rho / (4 a)`` on each side (Holm,
    *Electric Contacts*, 4th ed., 1967, section 4).

    Parameters
    ----------
    contact_radius : array_like
        Radius a of the contact (m).
    resistivity : float
        Bulk resistivity rho (ohm m).

    Returns
    -------
    ndarray
        Resistance (ohm).

    Raises
    ------
    TypeError
        If an argument is not a number or an array of numbers.

    See Also
    --------
    wexler_resistance : Between this limit and the Sharvin one.

    Examples
    --------
    >>> from condperc import conduction
    >>> round(float(conduction.maxwell_resistance(2e-9, 2.2e-8)), 3)
    5.5
    """
    return resistivity / (2.0 * np.asarray(contact_radius, dtype=float))


def wexler_gamma(knudsen):
    """Wexler's ``Gamma(K)``, Nikolic & Allen's fit ``(1 + 0.83 K) / (1 + 1.33 K)``.

    ``Gamma(0) = 1`` (Maxwell); it falls slowly to 0.62 for ``K -> inf``.

    Parameters
    ----------
    knudsen : array_like
        Knudsen number K = l / a.

    Returns
    -------
    ndarray
        Gamma(K), from 1 down to 0.62.

    Raises
    ------
    TypeError
        If an argument is not a number or an array of numbers.

    See Also
    --------
    wexler_resistance

    Examples
    --------
    >>> from condperc import conduction
    >>> float(conduction.wexler_gamma(0.0))
    1.0
    """
    k = np.asarray(knudsen, dtype=float)
    return (1.0 + 0.83 * k) / (1.0 + 1.33 * k)


def wexler_resistance(contact_radius, resistivity, mean_free_path):
    """Resistance of a circular contact of radius ``a`` (ohm), Wexler's interpolation.

    ``R = 4 rho l / (3 pi a^2) + Gamma(l / a) rho / (2 a)``: the Sharvin
    resistance for ``a << l``, the Maxwell resistance for ``a >> l``.

    Parameters
    ----------
    contact_radius : array_like
        Radius a of the contact (m).
    resistivity : float
        Bulk resistivity rho (ohm m).
    mean_free_path : float
        Electron mean free path l (m).

    Returns
    -------
    ndarray
        Resistance (ohm).

    Raises
    ------
    TypeError
        If an argument is not a number or an array of numbers.

    See Also
    --------
    sharvin_resistance, maxwell_resistance, wexler_gamma

    Examples
    --------
    >>> from condperc import conduction
    >>> round(float(conduction.wexler_resistance(2e-9, 2.2e-8, 38e-9)), 1)  # mostly Sharvin
    92.2
    """
    a = np.asarray(contact_radius, dtype=float)
    return (sharvin_resistance(a, resistivity, mean_free_path)
            + wexler_gamma(mean_free_path / a) * maxwell_resistance(a, resistivity))


def mayadas_shatzkes_resistivity(resistivity, mean_free_path, grain_size, reflection):
    """Resistivity (ohm m) with grain-boundary scattering (Mayadas & Shatzkes 1970, Eq. 9).

    ``rho0 / rho = 3 (1/3 - alpha/2 + alpha^2 - alpha^3 ln(1 + 1/alpha))``
    with ``alpha = (l / D) R / (1 - R)``, ``D`` the grain size and ``R``
    the grain boundaries' reflection coefficient.  For small ``alpha``,
    ``rho / rho0 = 1 + 3 alpha / 2``; for large, ``4 alpha / 3``.

    Parameters
    ----------
    resistivity : float
        Bulk resistivity rho0 (ohm m).
    mean_free_path : float
        Electron mean free path l (m).
    grain_size : float or array_like
        Grain size D (m).
    reflection : float
        Reflection coefficient R of a grain boundary, in [0, 1).

    Returns
    -------
    float or ndarray
        Resistivity rho (ohm m), at least rho0.

    Raises
    ------
    TypeError
        If an argument is not a number or an array of numbers.

    See Also
    --------
    condperc.circuit.wire_resistivity : The wires' resistivity under a Params.

    Examples
    --------
    >>> from condperc import conduction
    >>> f"{conduction.mayadas_shatzkes_resistivity(2.2e-8, 38e-9, 40e-9, 0.4):.3e}"
    '4.141e-08'
    """
    alpha = np.asarray(mean_free_path / grain_size * reflection / (1.0 - reflection), float)
    with np.errstate(divide="ignore", invalid="ignore"):
        big = alpha > 1e3
        a = np.where(alpha > 0, alpha, 1.0)
        inv = 3.0 * (1.0 / 3.0 - a / 2.0 + a**2 - a**3 * np.log1p(1.0 / a))
        # the series at large alpha avoids the cancellation in the bracket
        inv_big = 3.0 / (4.0 * a) - 3.0 / (5.0 * a**2)
        ratio = np.where(alpha == 0, 1.0, 1.0 / np.where(big, inv_big, inv))
    out = resistivity * ratio
    return float(out) if out.ndim == 0 else out


def simmons_conductance(gap, area, barrier_height):
    """Low-bias tunnelling conductance (S) of a rectangular barrier, Simmons 1963.

    ``G = (e^2 sqrt(2 m phi) / (h^2 s)) A exp(-(4 pi s / h) sqrt(2 m phi))``
    (Simmons, J. Appl. Phys. 34, 1793, 1963, Eq. 25 at low voltage), with
    ``s`` the gap, ``A`` the area and ``phi`` the barrier height (J).

    Parameters
    ----------
    gap : array_like
        Barrier thickness s (m).
    area : float or array_like
        Barrier area A (m^2).
    barrier_height : float
        Barrier height phi (J).

    Returns
    -------
    ndarray
        Conductance (S).

    Raises
    ------
    TypeError
        If an argument is not a number or an array of numbers.

    See Also
    --------
    simmons_pair_conductance : Integrated over two facing tips.

    Examples
    --------
    >>> from condperc import conduction
    >>> f"{float(conduction.simmons_conductance(0.5e-9, 1e-18, 5 * 1.602e-19)):.3e}"
    '1.497e-09'
    """

    s = np.asarray(gap, dtype=float)
    root = math.sqrt(2.0 * m_e * barrier_height)
    return (e**2 * root / (h**2 * s)) * area * np.exp(-4.0 * math.pi * s * root / h)


def simmons_pair_conductance(gap, radius, barrier_height):
    """Low-bias tunnelling conductance (S) across the gap between two touching-near tips.

    The tips face each other as a sphere of radius ``R`` and a flat (two
    crossed equal cylinders, as in :func:`adhesive_contact`), gap
    ``h(r) = s + r^2 / (2 R)``; integrating :func:`simmons_conductance` per
    area over the faces gives ``G = 2 pi R C E1(2 kappa s)`` with
    ``C = e^2 sqrt(2 m phi) / h^2``, ``2 kappa = 4 pi sqrt(2 m phi) / h``
    and ``E1`` the exponential integral.

    Parameters
    ----------
    gap : array_like
        Closest distance s between the tips (m).
    radius : float
        Tip radius R (m).
    barrier_height : float
        Barrier height phi (J).

    Returns
    -------
    ndarray
        Conductance (S).

    Raises
    ------
    TypeError
        If an argument is not a number or an array of numbers.

    See Also
    --------
    simmons_conductance

    Examples
    --------
    >>> from condperc import conduction
    >>> f"{float(conduction.simmons_pair_conductance(0.5e-9, 20e-9, 5 * 1.602e-19)):.3e}"
    '7.593e-09'
    """
    from scipy.special import exp1  # lazy: keeps `import condperc` fast

    root = math.sqrt(2.0 * m_e * barrier_height)
    s = np.asarray(gap, dtype=float)
    return 2.0 * math.pi * radius * (e**2 * root / h**2) * exp1(4.0 * math.pi * root * s / h)


@dataclass(frozen=True)
class AdhesiveContact:
    """One junction between two touching tips, from the metal's constants.

    Attributes
    ----------
    work_of_adhesion : float
        ``W = A / (12 pi D0^2)`` (J/m^2).
    tabor : float
        Tabor's parameter ``mu``.
    regime : str
        ``"DMT"`` (``mu < 0.1``), ``"JKR"`` (``mu > 5``) or
        ``"Maugis-Dugdale"`` between; the radius is Maugis-Dugdale's in
        every case (it contains both limits).
    contact_radius : float
        Radius ``a`` of the contact circle (m).
    knudsen : float
        ``l / a``.
    sharvin, maxwell, resistance : float
        The two limits and Wexler's resistance of the contact (ohm).

    See Also
    --------
    adhesive_contact : Makes one from a Params.

    Examples
    --------
    >>> import condperc as cp
    >>> c = cp.conduction.adhesive_contact(cp.preset("gold"))
    >>> c.regime, round(c.resistance, 1)
    ('Maugis-Dugdale', 55.5)
    """

    work_of_adhesion: float
    tabor: float
    regime: str
    contact_radius: float
    knudsen: float
    sharvin: float
    maxwell: float
    resistance: float

    def __str__(self) -> str:
        return (f"junction: {self.regime} contact (Tabor mu = {self.tabor:.3g}), "
                f"W = {self.work_of_adhesion:.3g} J/m^2, a = {self.contact_radius * 1e9:.3g} nm, "
                f"l/a = {self.knudsen:.3g}; R = {self.resistance:.4g} ohm "
                f"(Sharvin {self.sharvin:.4g}, Maxwell {self.maxwell:.4g})")


def adhesive_contact(params) -> AdhesiveContact:
    """The junction of two touching tips under ``params`` (see the module notes).

    The two tips touch as two equal cylinders of radius ``R`` crossed at
    right angles, whose contact is that of a sphere of radius ``R`` on a
    flat (Johnson, *Contact Mechanics*, 1985, section 4.2).  No external
    load: the cantilevers pull with piconewtons against a pull-off force
    ``~ 2 pi W R`` of tens of nanonewtons.  The resistance is Wexler's with
    the bulk resistivity ``wire_resistivity`` and ``electron_mean_free_path``.

    Parameters
    ----------
    params : Params
        Uses ``hamaker``, ``contact_distance``, ``radius``,
        ``youngs_modulus``, ``poisson_ratio``, ``wire_resistivity`` and
        ``electron_mean_free_path``.

    Returns
    -------
    AdhesiveContact
        The contact's regime, radius and resistance.

    Raises
    ------
    AttributeError
        If ``params`` is not a :class:`~condperc.Params`.

    See Also
    --------
    wexler_resistance, maugis_zero_load_radius

    Examples
    --------
    >>> import condperc as cp
    >>> print(cp.conduction.adhesive_contact(cp.preset("gold")))  # doctest: +ELLIPSIS
    junction: Maugis-Dugdale contact (Tabor mu = 0.483), W = 0.244 J/m^2, a = 2.58 nm, ...
    """
    work = float(work_of_adhesion(params.hamaker, params.contact_distance))
    mu = float(tabor_parameter(params.radius, params.youngs_modulus, params.poisson_ratio,
                               work, params.contact_distance))
    regime = "DMT" if mu < 0.1 else "JKR" if mu > 5.0 else "Maugis-Dugdale"
    a = maugis_zero_load_radius(params.radius, params.youngs_modulus, params.poisson_ratio,
                                work, params.contact_distance)
    rho, mfp = params.wire_resistivity, params.electron_mean_free_path
    return AdhesiveContact(
        work_of_adhesion=work, tabor=mu, regime=regime, contact_radius=a, knudsen=mfp / a,
        sharvin=float(sharvin_resistance(a, rho, mfp)),
        maxwell=float(maxwell_resistance(a, rho)),
        resistance=float(wexler_resistance(a, rho, mfp)))
