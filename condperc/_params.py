"""Model parameters: the frozen :class:`Params`, presets, materials and TOML files."""

from __future__ import annotations

import dataclasses
import math
import numbers
import os
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import tomli_w

from . import physics
from ._errors import InputFileError, ParameterError
from ._io import atomic_write_text
from .units import to_si

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

__all__ = [
    "MATERIALS",
    "PRESETS",
    "Material",
    "Params",
    "load_params",
    "params_from_dict",
    "preset",
    "save_params",
]


def _p(default, unit="", *, lo=None, hi=None, lo_open=True, hi_open=False, doc="",
       choices=None, kind=float):
    """A dataclass field with its SI unit, accepted range and description."""
    return field(default=default, metadata=dict(unit=unit, lo=lo, hi=hi, lo_open=lo_open,
                                                hi_open=hi_open, doc=doc, choices=choices,
                                                kind=kind))


@dataclass(frozen=True)
class Params:
    """Every parameter of the model, in SI (etch time in the paper's units).

    Build one with :func:`preset` (``preset("paper", rows=30, radius="25 nm")``)
    and vary it with :func:`dataclasses.replace` or :meth:`replace`, which
    both validate.  The fields, each with its SI unit, accepted range and
    meaning, are listed under Attributes (and by ``Params.describe()``).

    Raises
    ------
    ParameterError
        For a value of the wrong type or unit, or out of its range.

    See Also
    --------
    preset : The named parameter sets.
    load_params, save_params : The TOML file format.

    Examples
    --------
    >>> import condperc as cp
    >>> p = cp.preset("paper")
    >>> p.radius, p.boundary, p.bias_voltage
    (2e-08, 'rigid', 0.1)
    >>> p.replace(rows=8, radius="25 nm").radius
    2.5e-08
    """

    # array
    rows: int = _p(20, lo=1, hi=100_000, lo_open=False, kind=int,
                   doc="rows of the square array (the paper does not give its size)")
    cols: int = _p(20, lo=1, hi=100_000, lo_open=False, kind=int,
                   doc="columns; the electrodes touch the first and the last column")
    radius: float = _p(20e-9, "m", lo=1e-10, hi=1e-5, lo_open=False, doc="wire radius R")
    wall_gap: float = _p(10e-9, "m", lo=1e-10, hi=1e-5, lo_open=False,
                         doc="gap between neighbouring wires (paper's interpore separation d)")
    # materials and forces
    youngs_modulus: float = _p(7.8e7, "Pa", lo=1e3, hi=1e13, lo_open=False, doc="Young's modulus E")
    hamaker: float = _p(1e-20, "J", lo=1e-25, hi=1e-17, lo_open=False, doc="Hamaker constant A")
    contact_distance: float = _p(0.165e-9, "m", lo=1e-12, hi=1e-6, lo_open=False,
                                 doc="gap at which two tips adhere (Hamaker cut-off D0)")
    interaction_cutoff: float = _p(25e-9, "m", lo=1e-12, hi=1e-5, lo_open=False,
                                   doc="tips further apart than this gap do not attract")
    bending: str = _p("linear", choices=("linear", "elastica"), kind=str,
                      doc="cantilever compliance: small deflection or the elastica")
    contact_model: str = _p(
        "sliding", choices=("sliding", "welded"), kind=str,
        doc="sliding: every wire its own cantilever, touching tips keep their distance but "
            "slide around each other (the paper's model); welded: each bundle one rigid body")
    neighbours: str = _p(
        "geometric", choices=("geometric", "lattice"), kind=str,
        doc="which tips attract: every pair within the cut-off (geometric) or only the four "
            "lattice neighbours (the paper's 'nearest neighbour interactions'); the hard "
            "core applies to every pair")
    contact_friction: float = _p(
        0.0, "N/m", lo=0, hi=1e3, lo_open=False,
        doc="sliding model: tangential stiffness of a contact, resisting the slide of two "
            "touching tips around each other; 0: frictionless sliding (the default), large: "
            "the contact's direction is frozen when it forms, as in welded bundles")
    zipping: bool = _p(True, kind=bool,
                       doc="close pairs inside a new bundle that cannot stay open "
                           "(e.g. the fourth side of a 2x2 bundle); false: rigid bundles")
    # etch
    v0: float = _p(50e-9, "m", lo=1e-12, hi=1e-3, lo_open=False,
                   doc="exposed length per unit of etch time (not in the paper; see preset)")
    length_spread: float = _p(0.15, lo=0, hi=1, lo_open=False, hi_open=True,
                              doc="wire k is exposed by v0 t s_k, s_k ~ U[1 - spread, 1]")
    boundary: str = _p("rigid", choices=("rigid", "free", "periodic"), kind=str,
                       doc="outer ring infinitely stiff, free, or a periodic array")
    t_max: float = _p(13.0, lo=0, hi=1e6, doc="last etch time (paper: 13)")
    dt: float = _p(0.05, lo=0, hi=1e6, doc="etch step between mechanical relaxations")
    contact_time_resolution: float = _p(
        0.0, lo=0, hi=1e6, lo_open=False,
        doc="0: a contact's t_on is the first etch step at which it exists; > 0 (below dt): "
            "a step in which contacts form is bisected until each snap is timed to this")
    relax_tolerance: float = _p(1e-9, lo=0, hi=1e-2,
                                doc="largest net force on a free bundle at equilibrium, over "
                                    "the force 3EI g0/L^3 that bends the longest wire by g0")
    etch_rate: float = _p(0.0, "m/s", lo=0, hi=1.0, lo_open=False,
                          doc="template etch rate, e.g. '2 nm/s'; 0: unknown.  One etch-time "
                              "unit lasts v0 / etch_rate seconds")
    # electrical
    contact_resistance: float = _p(100.0, "ohm", lo=0, hi=1e15,
                                   doc="resistance of one wire-wire contact (not in the paper)")
    contact_resistance_model: str = _p(
        "fixed", choices=("fixed", "lognormal", "two_population"), kind=str,
        doc="fixed value, log-normal spread, or good and poor junctions")
    contact_resistance_sigma: float = _p(0.5, lo=0, hi=10, lo_open=False,
                                         doc="standard deviation of ln R for 'lognormal'")
    poor_contact_fraction: float = _p(0.1, lo=0, hi=1, lo_open=False,
                                      doc="fraction of poor junctions for 'two_population'")
    poor_contact_resistance: float = _p(1e5, "ohm", lo=0, hi=1e15,
                                        doc="resistance of a poor junction")
    electrode_resistance: float = _p(10.0, "ohm", lo=0, hi=1e15, lo_open=False,
                                     doc="resistance from an electrode to each wire it touches")
    wire_resistance: bool = _p(True, kind=bool,
                               doc="add the resistance of the exposed length of the edge wires "
                                   "the current runs along (resistivity x length / area)")
    wire_resistivity: float = _p(2.2e-8, "ohm*m", lo=0, hi=1.0,
                                 doc="bulk resistivity of the wire metal (Au: 2.2e-8)")
    junction: str = _p(
        "specified", choices=("specified", "physical"), kind=str,
        doc="specified: contact resistances from contact_resistance_model; physical: from the "
            "adhesive contact radius (Maugis-Dugdale) and Wexler's resistance")
    poisson_ratio: float = _p(0.44, lo=0, hi=0.5, lo_open=False, hi_open=True,
                              doc="Poisson's ratio of the wire metal (Au: 0.44)")
    electron_mean_free_path: float = _p(37.7e-9, "m", lo=1e-11, hi=1e-5,
                                        doc="bulk electron mean free path (Au: 37.7 nm)")
    size_effect: str = _p(
        "mayadas_shatzkes", choices=("mayadas_shatzkes", "none"), kind=str,
        doc="wire resistivity raised by grain-boundary scattering (Mayadas-Shatzkes), or bulk")
    grain_size: float = _p(0.0, "m", lo=0, hi=1e-3, lo_open=False,
                           doc="grain size for the size effect; 0: the wire diameter")
    grain_boundary_reflection: float = _p(0.4, lo=0, hi=1, lo_open=False, hi_open=True,
                                          doc="reflection coefficient of a grain boundary")
    background_conductance: float = _p(
        0.0, "S", lo=0, hi=1e6, lo_open=False,
        doc="conductance in parallel with the array between the electrodes (etchant and "
            "template leakage); G(t) = G_array(t) + this")
    tunnelling: bool = _p(False, kind=bool,
                          doc="add Simmons tunnelling across open gaps below tunnelling_cutoff "
                              "(from the tip positions of the latest snapshot)")
    barrier_height: float = _p(1.602176634e-19, "J", lo=1e-22, hi=1e-17,
                               doc="tunnelling barrier height, e.g. '1 eV' (water: ~1 eV)")
    tunnelling_cutoff: float = _p(1e-9, "m", lo=1e-12, hi=1e-7,
                                  doc="open gaps below this tunnel (Simmons)")
    electrodes: str = _p(
        "edges", choices=("edges", "four_point", "van_der_pauw"), kind=str,
        doc="bus bars on the first and last column (two-terminal G); four_point: current "
            "through them, voltage sensed on two inner columns; van_der_pauw: four corner "
            "contacts, G = 1 / sheet resistance")
    corner_contact_size: int = _p(
        1, lo=1, hi=1000, lo_open=False, kind=int,
        doc="van_der_pauw: each corner contact touches this many wires per side (1: the "
            "corner wire; a rigid boundary needs 2, its corner wire never touches anything)")
    bias_voltage: float = _p(0.1, "V", lo=-1e6, hi=1e6, lo_open=False,
                             doc="bias between the electrodes; I(t) = V G(t)")
    material: str = _p("Au (paper, as printed)", kind=str, doc="label of the material")

    def __post_init__(self):
        for f in dataclasses.fields(self):
            object.__setattr__(self, f.name, _check(f, getattr(self, f.name)))
        if self.contact_distance >= self.wall_gap:
            raise ParameterError(
                f"contact_distance: must be smaller than wall_gap ({self.wall_gap:g} m), "
                f"got {self.contact_distance:g} m"
            )
        if self.dt > self.t_max:
            raise ParameterError(f"dt: must not exceed t_max ({self.t_max:g}), got {self.dt:g}")
        if self.contact_time_resolution >= self.dt:
            raise ParameterError(
                f"contact_time_resolution: must be 0 (contacts timed to the etch step) or "
                f"smaller than dt ({self.dt:g}), got {self.contact_time_resolution:g}")
        if self.bias_voltage == 0:
            raise ParameterError("bias_voltage: must be non-zero")
        if self.electrodes == "four_point" and self.cols < 4:
            raise ParameterError(f"electrodes: four_point needs cols >= 4 (two inner sense "
                                 f"columns), got cols = {self.cols}")
        if self.electrodes == "van_der_pauw":
            k = self.corner_contact_size
            if min(self.rows, self.cols) < 2 * k:
                raise ParameterError(f"electrodes: van_der_pauw with {k} x {k} corner contacts "
                                     f"needs at least {2 * k} rows and columns, got "
                                     f"{self.rows} x {self.cols}")
            if self.boundary == "rigid" and k < 2:
                raise ParameterError("corner_contact_size: van_der_pauw with a rigid boundary "
                                     "needs >= 2 (the rigid corner wire touches nothing)")
        if self.electrodes != "edges" and self.background_conductance > 0:
            raise ParameterError("background_conductance: a leakage between two bus bars "
                                 "needs electrodes = 'edges'")

    # -- derived quantities ---------------------------------------------
    @property
    def pitch(self) -> float:
        """Distance between neighbouring wire axes, ``2 R + wall_gap`` (m)."""
        return 2.0 * self.radius + self.wall_gap

    @property
    def n_wires(self) -> int:
        return self.rows * self.cols

    @property
    def pair_snap_in_length(self) -> float:
        """Analytic pair snap-in length L* (m), :func:`condperc.physics.pair_snap_in_length`."""
        return float(physics.pair_snap_in_length(self.radius, self.wall_gap,
                                                 self.youngs_modulus, self.hamaker))

    @property
    def lattice_instability_length(self) -> float:
        """Analytic instability length of the infinite uniform lattice (m)."""
        return float(physics.lattice_instability_length(self.radius, self.wall_gap,
                                                        self.youngs_modulus, self.hamaker))

    def replace(self, **changes) -> Params:
        """A copy with some fields changed; values may be strings with units."""
        return params_from_dict({**self.to_dict(), **changes})

    def to_dict(self) -> dict[str, Any]:
        """The fields as a plain dict of SI values."""
        return dataclasses.asdict(self)

    @classmethod
    def describe(cls) -> str:
        """A table of every field: name, SI unit, accepted range and meaning."""
        lines = []
        for f in dataclasses.fields(cls):
            m = f.metadata
            lines.append(f"{f.name:26s} {m['unit'] or '-':7s} {_range_text(m):28s} {m['doc']}")
        return "\n".join(lines)


_FIELDS = {f.name: f for f in dataclasses.fields(Params)}


def _attributes_section() -> str:
    """The numpydoc Attributes section of :class:`Params`, from the fields' metadata."""
    lines = ["", "    Attributes", "    ----------"]
    for f in dataclasses.fields(Params):
        m = f.metadata
        kind = m["kind"].__name__
        unit = f" ({m['unit']})" if m["unit"] else ""
        lines.append(f"    {f.name} : {kind}")
        lines.append(f"        {m['doc'][:1].upper()}{m['doc'][1:]}{unit}; {_range_text(m)}, "
                     f"default ``{f.default!r}``.")
    return "\n".join(lines) + "\n"



def _range_text(m) -> str:
    if m["choices"]:
        return "one of " + ", ".join(m["choices"])
    if m["kind"] is bool:
        return "true or false"
    if m["kind"] is str:
        return "text"
    lo = "(" if m["lo_open"] else "["
    hi = ")" if m["hi_open"] else "]"
    unit = f" {m['unit']}" if m["unit"] else ""
    return f"{lo}{m['lo']:g}, {m['hi']:g}{hi}{unit}"


# the fields' documentation lives in their metadata; the docstring shows it
Params.__doc__ = Params.__doc__.replace("\n    Raises\n", _attributes_section() + "\n    Raises\n", 1)


def _check(f, value):
    """Validate and normalise one field value; raise ParameterError naming it."""
    m, name = f.metadata, f.name
    kind = m["kind"]
    if kind is str:
        if not isinstance(value, str):
            raise ParameterError(f"{name}: expected text, got {value!r}")
        if m["choices"] and value not in m["choices"]:
            raise ParameterError(f"{name}: must be {_range_text(m)}, got {value!r}")
        return value
    if kind is bool:
        if isinstance(value, str) and value.strip().lower() in ("true", "false", "1", "0",
                                                                "yes", "no", "on", "off"):
            return value.strip().lower() in ("true", "1", "yes", "on")
        if not isinstance(value, bool):
            raise ParameterError(f"{name}: expected true or false, got {value!r}")
        return value
    if kind is int:
        if isinstance(value, str):
            try:
                value = int(value.strip())
            except ValueError:
                raise ParameterError(f"{name}: expected an integer, got {value!r}") from None
        elif isinstance(value, numbers.Real) and not isinstance(value, bool):
            if isinstance(value, numbers.Integral):
                value = int(value)
            elif math.isfinite(value) and float(value).is_integer():
                value = int(value)
            else:
                raise ParameterError(f"{name}: expected an integer, got {value!r}")
        else:
            raise ParameterError(f"{name}: expected an integer, got {value!r}")
    else:
        value = to_si(value, m["unit"], name=name)
        if not math.isfinite(value):
            raise ParameterError(f"{name}: must be finite, got {value!r}")
    lo, hi = m["lo"], m["hi"]
    bad_lo = value <= lo if m["lo_open"] else value < lo
    bad_hi = value >= hi if m["hi_open"] else value > hi
    if bad_lo or bad_hi:
        raise ParameterError(f"{name}: must lie in {_range_text(m)}, got {value!r}")
    return value


# -- materials and presets -----------------------------------------------

@dataclass(frozen=True)
class Material:
    """Bulk properties of a wire metal, with where each number comes from.

    Attributes
    ----------
    name : str
        Chemical symbol.
    youngs_modulus : float
        Bulk Young's modulus (Pa).
    hamaker : float
        Hamaker constant of the metal across water (J).
    resistivity : float
        Bulk resistivity (ohm m).
    source : str
        Where each number comes from.
    mean_free_path : float
        Electron mean free path (m).
    poisson_ratio : float
        Poisson's ratio.

    See Also
    --------
    MATERIALS : The metals condperc knows.
    preset : ``preset("gold", material="Ag")`` takes a metal's constants.

    Examples
    --------
    >>> import condperc as cp
    >>> cp.MATERIALS["Au"].youngs_modulus
    78000000000.0
    """

    name: str
    youngs_modulus: float
    hamaker: float
    resistivity: float
    source: str
    mean_free_path: float = 37.7e-9
    poisson_ratio: float = 0.44


#: Metals for ``preset("gold", material=...)``.  Hamaker constants are for the
#: metal across water (the etchant).  Sources: see ``Material.source`` and
#: docs/references.md.
MATERIALS: dict[str, Material] = {
    "Au": Material("Au", 78e9, 2.5e-19, 2.2e-8,
                   "E: bulk textbook 78-79 GPa; A (Au-water-Au): AFM, Biggs & Mulvaney 1994; "
                   "rho: bulk 2.2 uOhm cm; l: 37.7 nm, Gall 2016; nu: textbook 0.44",
                   37.7e-9, 0.44),
    "Ag": Material("Ag", 83e9, 2.5e-19, 1.6e-8,
                   "E: bulk textbook 83 GPa; A: mid-range of 1-4e-19 J (Tolias 2020 gives the "
                   "Lifshitz table); rho: bulk 1.6 uOhm cm; l: 53.3 nm, Gall 2016; "
                   "nu: textbook 0.37", 53.3e-9, 0.37),
    "Ni": Material("Ni", 200e9, 1.5e-19, 6.9e-8,
                   "E: bulk textbook 200 GPa; A: mid-range of 1-2e-19 J (Tolias 2020); "
                   "rho: bulk 6.9 uOhm cm; l: 5.87 nm, Gall 2016; nu: textbook 0.31",
                   5.87e-9, 0.31),
    "Co": Material("Co", 209e9, 1.5e-19, 6.2e-8,
                   "E: bulk textbook 209 GPa; A: mid-range of 1-2e-19 J (Tolias 2020); "
                   "rho: bulk 6.2 uOhm cm; l: 7.77 nm, Gall 2016; nu: textbook 0.31",
                   7.77e-9, 0.31),
}
_MATERIAL_ALIASES = {"gold": "Au", "silver": "Ag", "nickel": "Ni", "cobalt": "Co"}

#: Exposed length per etch-time unit of the paper preset.  The paper gives no
#: etch rate.  50 nm per unit puts the paper's example length L = 500 nm at
#: t = 10, and the analytic pair snap-in length (213 nm with the printed
#: constants) at t = 4.3 for the longest wires and t = 5.0 for the shortest,
#: where the paper's fit puts its onset (t_c = 4).
PAPER_V0 = 50e-9

_PAPER = dict(
    rows=20, cols=20, radius=20e-9, wall_gap=10e-9, youngs_modulus=7.8e7, hamaker=1e-20,
    contact_distance=0.165e-9, v0=PAPER_V0, length_spread=0.15, boundary="rigid",
    t_max=13.0, material="Au (paper, as printed)",
)


def _onset_matched_v0(radius, wall_gap, youngs_modulus, hamaker) -> float:
    """v0 that puts the pair snap-in at the same etch time as in the paper preset.

    The clumping depends on lambda = C L^4 / (E I g0^3.5) only (plus R/g0,
    D0/g0 and the spread), so scaling v0 by L*/L*_paper gives the same
    lambda(t): the same clumping on the same etch-time axis.
    """
    ref = physics.pair_snap_in_length(_PAPER["radius"], _PAPER["wall_gap"],
                                      _PAPER["youngs_modulus"], _PAPER["hamaker"])
    new = physics.pair_snap_in_length(radius, wall_gap, youngs_modulus, hamaker)
    return float(PAPER_V0 * new / ref)


def _material_values(material: str) -> dict[str, Any]:
    key = _MATERIAL_ALIASES.get(str(material).lower(), material)
    if key not in MATERIALS:
        raise ParameterError(
            f"material: must be one of {', '.join(MATERIALS)}, got {material!r}"
        )
    m = MATERIALS[key]
    return dict(youngs_modulus=m.youngs_modulus, hamaker=m.hamaker,
                wire_resistivity=m.resistivity, electron_mean_free_path=m.mean_free_path,
                poisson_ratio=m.poisson_ratio, material=m.name)


def _paper_preset() -> dict[str, Any]:
    return dict(_PAPER)


def _material_preset(material: str) -> dict[str, Any]:
    values = {**_PAPER, **_material_values(material), "contact_resistance": 10.0}
    return values


PRESETS = {
    "paper": "the paper's values as printed (E = 7.8e7 Pa, A = 1e-20 J), 20x20, v0 = 50 nm",
    "gold": "corrected Au: E = 78 GPa, A = 2.5e-19 J (Au-water-Au), v0 matched to the onset",
}


def preset(name: str = "paper", **overrides) -> Params:
    """Parameters of a named preset, with overrides.

    Parameters
    ----------
    name : {"paper", "gold"}
        ``"paper"``: the source paper's values as printed (R = 20 nm,
        wall gap 10 nm, A = 1e-20 J, E = 7.8e7 Pa, 15 % length spread,
        t = 1..13, rigid boundary, D0 = 0.165 nm).  The paper gives neither
        the array size nor the etch rate: condperc uses 20 x 20 and
        ``v0 = 50 nm`` per unit (see :data:`PAPER_V0`).
        ``"gold"``: physically corrected gold, E = 78 GPa and A = 2.5e-19 J,
        with clean cold-welded junctions (10 ohm).  Its ``v0`` is scaled by
        the ratio of pair snap-in lengths so that the onset falls at the
        same etch time as in the paper preset (same dimensionless group
        lambda(t)).  ``material="Ag" | "Ni" | "Co"`` (or the English name)
        takes that metal's constants from :data:`MATERIALS`, with ``v0``
        matched the same way.
    **overrides
        Any :class:`Params` field, as an SI number or a string with units
        (``radius="25 nm"``).  Unless ``v0`` is given, the material presets
        re-match ``v0`` to the overridden geometry and constants.

    Returns
    -------
    Params
        The preset's parameters with the overrides, validated.

    Raises
    ------
    ParameterError
        For an unknown preset, an unknown key or a bad value.

    See Also
    --------
    Params : Every field, its unit and range.
    load_params : The same from a TOML file.

    Examples
    --------
    >>> import condperc as cp
    >>> p = cp.preset("paper", rows=10, radius="25 nm")
    >>> p.radius, p.rows
    (2.5e-08, 10)
    >>> round(cp.preset("gold").v0 * 1e9, 1)
    125.7
    """
    if name == "paper":
        base = _paper_preset()
        if "material" in overrides:
            raise ParameterError("material: the paper preset has its own constants; "
                                 "use preset('gold', material=...)")
    elif name == "gold":
        base = _material_preset(overrides.pop("material", "Au"))
    else:
        raise ParameterError(f"preset: unknown preset {name!r}; choose one of "
                             f"{', '.join(PRESETS)}")
    params = params_from_dict({**base, **overrides})
    if name != "paper" and "v0" not in overrides:
        params = dataclasses.replace(params, v0=_onset_matched_v0(
            params.radius, params.wall_gap, params.youngs_modulus, params.hamaker))
    return params


def params_from_dict(values: dict[str, Any]) -> Params:
    """A :class:`Params` from a mapping of field names to values (strings with units allowed)."""
    unknown = sorted(set(values) - set(_FIELDS))
    if unknown:
        raise ParameterError(
            f"{unknown[0]!r}: unknown parameter; known parameters are {', '.join(_FIELDS)}"
        )
    return Params(**values)


# -- TOML ----------------------------------------------------------------

#: Fields added after save_params files were first written, with the value
#: that reproduces what a file without them meant (runs before the sliding
#: model existed were welded).
_ADDED_FIELDS = {"contact_model": "welded", "neighbours": "geometric", "etch_rate": 0.0,
                 "junction": "specified", "poisson_ratio": 0.44,
                 "electron_mean_free_path": 37.7e-9, "size_effect": "none", "grain_size": 0.0,
                 "grain_boundary_reflection": 0.4, "background_conductance": 0.0,
                 "electrodes": "edges", "corner_contact_size": 1,
                 "tunnelling": False, "barrier_height": 1.602176634e-19,
                 "tunnelling_cutoff": 1e-9, "contact_friction": 0.0}


def load_params(path: str | os.PathLike) -> Params:
    """Read parameters from a TOML file.

    The file holds :class:`Params` keys at top level, as SI numbers or
    strings with units.  A file that sets every field (as
    :func:`save_params` writes it) is read as it stands.  Otherwise an
    optional ``preset = "gold"`` (and ``material``) picks the base that the
    keys override (default: ``"paper"``).

    Parameters
    ----------
    path : str or os.PathLike
        The TOML file.

    Returns
    -------
    Params
        The parameters, validated.

    Raises
    ------
    InputFileError
        If the file is missing, unreadable or not TOML.
    ParameterError
        For an unknown key or a bad value in it.

    See Also
    --------
    save_params : Writes such a file.
    preset : The bases a partial file overrides.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> import condperc as cp
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "p.toml"
    >>> _ = path.write_text('preset = "paper"\\nrows = 8\\nradius = "25 nm"\\n')
    >>> p = cp.load_params(path)
    >>> p.rows, p.radius
    (8, 2.5e-08)
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise InputFileError(f"{path}: no such parameter file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputFileError(f"{path}: cannot read ({_one_line(exc)})") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InputFileError(f"{path}: malformed TOML: {_one_line(exc)}") from None
    for key, value in data.items():
        if isinstance(value, (dict, list)):
            raise ParameterError(f"{key}: expected a single value in {path}, got a table or array")
    name = data.pop("preset", None)
    if name is None and set(data) | set(_ADDED_FIELDS) >= set(_FIELDS):
        # a complete set, as save_params writes it; a file written before a
        # field existed means what that field's old behaviour was
        return params_from_dict({**_ADDED_FIELDS, **data})
    if name is None:
        name = "paper"
    if not isinstance(name, str):
        raise ParameterError(f"preset: expected text in {path}, got {name!r}")
    return preset(name, **data)


def _one_line(exc) -> str:
    return " ".join(str(exc).split())


def save_params(params: Params, path: str | os.PathLike) -> None:
    """Write ``params`` to a TOML file, every field in SI; exact round trip.

    The file is written atomically (temporary file, then rename).

    Parameters
    ----------
    params : Params
        What to write.
    path : str or os.PathLike
        The TOML file (replaced if it exists).

    Returns
    -------
    None

    Raises
    ------
    OutputFileError
        If the file cannot be written.

    See Also
    --------
    load_params : Reads it back.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> import condperc as cp
    >>> path = pathlib.Path(tempfile.mkdtemp()) / "p.toml"
    >>> cp.save_params(cp.preset("gold", rows=6), path)
    >>> cp.load_params(path) == cp.preset("gold", rows=6)
    True
    """

    text = (
        "# condperc parameters: the complete set, every value in SI (etch time in\n"
        "# the model's units).  Read back with condperc.load_params or --config.\n"
        + tomli_w.dumps(params.to_dict())
    )
    atomic_write_text(Path(path), text)
