"""Named parameter sets of the thesis, as data (SI units throughout).

Keys are the field names of :class:`trispec.model.mixed.TriboSystem` (see
``model/nomenclature.md``), so a set, or a set with some entries replaced, builds a
system directly::

    tribo_system("table_3_1")                                  # the reference system
    tribo_system("table_3_1", **LUBRICANTS["hvi160"], **CONTACTS["two_disk_350n"])

The measuring wheel of the TriSpec tribometer on the rail, with its nominal load, is
one named set, :data:`TRISPEC_WHEEL` (a :class:`MeasuringWheel`); the wheel
geometries of Table 5.1 are :data:`TABLE_5_1`.

Only :data:`SYSTEMS` are complete.  :data:`LUBRICANTS`, :data:`CONTACTS`,
:data:`LAYERS` and :data:`THERMAL` hold what the thesis tables give and nothing
invented; what a table leaves open has to come from another set (the roughness, for
instance, is only given in Table 3.1).

Every value is quoted from the table named in its set's ``source``; conversions to
SI are written out (``0.34 % -> 0.0034``, ``GPa -> Pa``).  Sets that give a viscosity
and a Roelands index but no ``alpha`` carry ``pressure_viscosity = None``, so that the
film thickness uses the ``alpha`` that follows from Roelands (and not a stale one
from the set they are combined with).
"""

from __future__ import annotations

import copy
import math
from dataclasses import asdict, dataclass
from types import MappingProxyType

from trispec.model.errors import ModelInputError
from trispec.model.mixed import TriboSystem


@dataclass(frozen=True)
class MeasuringWheel:
    """A measuring wheel on the rail, with the steel of both and the nominal load (SI).

    The field names are those of ``trispec.ingest.calibration.Calibration``, so a
    wheel stands in for a calibration wherever only the contact geometry is read
    (``trispec.model.layer.measuring_contact(TRISPEC_WHEEL)``).

    Attributes
    ----------
    wheel_diameter_m : float
        Measuring wheel diameter ``D = 2 R_wx`` [m].
    wheel_profile_radius_m : float
        Crown radius of the wheel across the rail ``R_wy`` [m].
    rail_profile_radius_m : float
        Crown radius of the rail head ``R_ry`` [m] (the rail is flat along x).
    youngs_modulus_pa : float
        Young's modulus ``E`` of wheel and rail steel [Pa].
    poisson_ratio : float
        Poisson's ratio ``nu`` of the steel [-].
    normal_load : float
        Nominal normal load ``F_N`` [N] (the air-cylinder set point).
    source : str
        Where the values are quoted from.
    """

    wheel_diameter_m: float
    wheel_profile_radius_m: float
    rail_profile_radius_m: float
    youngs_modulus_pa: float
    poisson_ratio: float
    normal_load: float
    source: str = ""

    def geometry(self) -> dict:
        """The five calibration keys of the contact (no load, no source) as a ``dict``."""
        g = asdict(self)
        del g["normal_load"], g["source"]
        return g


TRISPEC_WHEEL = MeasuringWheel(
    wheel_diameter_m=0.100,  # D = 100 mm (R_wx = 50 mm)
    wheel_profile_radius_m=0.050,  # R_wy = 50 mm
    rail_profile_radius_m=0.300,  # rail head crown 300 mm (UIC60 centre)
    youngs_modulus_pa=2.1e11,  # E = 210 GPa, wheel and rail steel
    poisson_ratio=0.3,  # nu
    normal_load=1200.0,  # F_N = 1.2 kN
    source="Table 5.1 row 6 and section 6.1.2: measuring wheel R_wx = R_wy = 50 mm on a "
    "rail crown of 300 mm, steel E = 210 GPa, nu = 0.3, F_N = 1.2 kN (p_m about "
    "750 MPa; the loads of Fig. 6.3-6.7)",
)
"""The TriSpec measuring wheel on the rail at its nominal 1.2 kN (Table 5.1, section 6).

The contact it gives (``trispec.model.layer.measuring_contact()``) has ``p_m`` =
754 MPa (Table 5.1: 750 MPa).  Every default "thesis wheel" geometry and the nominal
load of the rheology inversion, the simulator's rheology layers and the CLI come from
here.
"""

#: Table 5.1: wheel geometries ``(R_wx [m], R_wy [m], F_N [N])`` with the load that
#: keeps ``p_m`` at 750 MPa on the rail crown of 300 mm; row 1 is the full-size wheel,
#: row 6 the measuring wheel (at the 1183 N of the table, :data:`TRISPEC_WHEEL` runs at
#: its nominal 1.2 kN).
TABLE_5_1 = (
    (0.475, math.inf, 77500.0),
    (0.200, 0.300, 16500.0),
    (0.200, 0.100, 7630.0),
    (0.050, 0.300, 3736.0),
    (0.050, 0.100, 2047.0),
    (0.050, 0.050, 1183.0),
)

#: Complete tribo-systems.
SYSTEMS = MappingProxyType(
    {
        "table_3_1": MappingProxyType(
            {
                "source": "Table 3.1 (reference input parameters)",
                "summit_density": 1.1e11,  # n [1/m^2]
                "summit_radius": 8.3e-6,  # beta [m]
                "summit_std": 7.6e-8,  # sigma_s [m]
                "reduced_modulus": 231e9,  # E' [Pa]
                "viscosity": 0.02,  # eta_0 [Pa s]
                "eyring_stress": 2.5e6,  # tau_0 [Pa]
                "pressure_viscosity": 2e-8,  # alpha [1/Pa]
                "pressure_viscosity_index": 0.679,  # z [-]
                "radius_x": 10e-3,  # R_x [m]
                "radius_y": 40e-3,  # R_y [m]
                "normal_load": 100.0,  # F_N [N]
                "boundary_friction": 0.13,  # f_C [-]
                "elastic_plastic_slip": 0.015,  # S_ep [-] (a ratio here)
            }
        ),
        "table_3_1_deterministic": MappingProxyType(
            {
                "source": "Table 3.1 with the deterministic model on a generated Gaussian surface "
                "(section 3.1.6.1: 'surfaces with a Gaussian height distribution were "
                "randomly generated'); the generator settings are ours, chosen so the "
                "surface's summits come close to Table 3.1 (about 7e10 1/m^2, 8 um, 61 nm)",
                "roughness": MappingProxyType(
                    {
                        "model": "gaussian_surface",
                        "std": 7.6e-8,  # [m]
                        "correlation_length": 1.5e-6,  # [m]
                        "spacing": 0.5e-6,  # [m]
                        "n_x": 200,
                        "n_y": 200,
                        "seed": 1,
                        "film_method": "volume",  # Eq. 3.14
                    }
                ),
                "reduced_modulus": 231e9,
                "viscosity": 0.02,
                "eyring_stress": 2.5e6,
                "pressure_viscosity": 2e-8,
                "pressure_viscosity_index": 0.679,
                "radius_x": 10e-3,
                "radius_y": 40e-3,
                "normal_load": 100.0,
                "boundary_friction": 0.13,
                "elastic_plastic_slip": 0.015,
            }
        ),
    }
)

#: Thermal properties (for the frictional-heating model, section 3.2).
THERMAL = MappingProxyType(
    {
        "table_3_2": MappingProxyType(
            {
                "source": "Table 3.2 (thermal input parameters)",
                "lubricant_conductivity": 0.12,  # K_lub [W/m/K]
                "body_conductivity": 45.0,  # K_1 = K_2 [W/m/K] (steel)
                "body_density": 7.85e3,  # rho_1 = rho_2 [kg/m^3]
                "body_specific_heat": 477.0,  # c_1 = c_2 [J/kg/K]
            }
        ),
    }
)

#: Lubricants.
LUBRICANTS = MappingProxyType(
    {
        "hvi160": MappingProxyType(
            {
                "source": "Table 4.3 (HVI160 viscosity) and Table 4.4 (Eyring stress, Eq. 4.5)",
                "viscosity": 0.293,  # eta_0 [Pa s] at T_0 = 20 degC
                "inlet_temperature": 20.0,  # T_0 [degC]
                "pressure_viscosity_index": 0.63,  # z [-]
                "temperature_viscosity_index": 1.24,  # S_0 [-]
                "pressure_viscosity": None,  # not in the table: from Roelands (z, eta_0)
                "eyring_stress": 13e6,  # tau_0* [Pa]
                "eyring_reference_pressure": 0.67e9,  # p_0* [Pa]
                "eyring_reference_velocity": 4.0,  # v_0* [m/s]
                "eyring_pressure_slope": 3.22e-2,  # tg(alpha_p) [-]
                "eyring_velocity_slope": -7.5e5,  # tg(alpha_v) [Pa s/m]
            }
        ),
        "kajobio": MappingProxyType(
            {
                "source": "Table 6.1 (KajoBio grease)",
                "viscosity": 0.255,  # eta_0 [Pa s] at T_0 = 20 degC
                "inlet_temperature": 20.0,  # T_0 [degC]
                "pressure_viscosity_index": 0.4,  # z [-]
                "temperature_viscosity_index": None,  # S_0: '-' in the table
                "pressure_viscosity": 11.3e-9,  # alpha (Barus) 11.3 1/GPa -> [1/Pa]
                "eyring_stress": 1e6,  # tau_0* [Pa]
                "eyring_reference_pressure": 0.1e9,  # p_0* [Pa]
                "eyring_reference_velocity": 0.0,  # v_0* ~ 0 [m/s]
                "eyring_pressure_slope": 8.8e-3,  # tg(alpha_p) [-]
                "eyring_velocity_slope": -2.05e5,  # tg(alpha_v) [Pa s/m]
            }
        ),
    }
)

#: Contact geometries and loads (combined radii, rail flat in x where a rail is meant).
CONTACTS = MappingProxyType(
    {
        "two_disk_150n": MappingProxyType(
            {
                "source": "Table 4.1 (two-disk machine), 150 N, p_m 0.5 GPa",
                "radius_x": 19.125e-3,
                "radius_y": 50e-3,
                "normal_load": 150.0,
            }
        ),
        "two_disk_250n": MappingProxyType(
            {
                "source": "Table 4.1 (two-disk machine), 250 N, p_m 0.6 GPa",
                "radius_x": 19.125e-3,
                "radius_y": 50e-3,
                "normal_load": 250.0,
            }
        ),
        "two_disk_350n": MappingProxyType(
            {
                "source": "Table 4.1 (two-disk machine), 350 N, p_m 0.67 GPa",
                "radius_x": 19.125e-3,
                "radius_y": 50e-3,
                "normal_load": 350.0,
            }
        ),
        "pin_on_disk": MappingProxyType(
            {
                "source": "Table 4.2 (pin-on-disk), p_m 0.455 GPa, v 0.001-1 m/s",
                "radius_x": 4e-3,
                "radius_y": 26.67e-3,
                "normal_load": 10.0,
            }
        ),
        "tribometer_wheel": MappingProxyType(
            {
                "source": "Section 6.1.2 / Table 5.1 row 6: measuring wheel R_wx = R_wy = 50 mm "
                "on a "
                "rail crown of 300 mm (flat in x), F_N = 1.2 kN (Fig. 6.3-6.7); "
                "R_y = 1/(1/50 + 1/300) mm",
                # the combined radii of TRISPEC_WHEEL (Eq. E.15, rail flat in x)
                "radius_x": TRISPEC_WHEEL.wheel_diameter_m / 2.0,
                "radius_y": 1.0
                / (
                    1.0 / TRISPEC_WHEEL.wheel_profile_radius_m
                    + 1.0 / TRISPEC_WHEEL.rail_profile_radius_m
                ),
                "normal_load": TRISPEC_WHEEL.normal_load,
            }
        ),
    }
)

#: Interfacial and boundary layers identified on track (chapter 6) and of chapter 7.
LAYERS = MappingProxyType(
    {
        "table_6_2_h1": MappingProxyType(
            {
                "source": "Table 6.2, H1 (high friction, BL)",
                "boundary_friction": 0.42,
                "elastic_plastic_slip": 0.0034,
            }
        ),
        "table_6_2_h2": MappingProxyType(
            {
                "source": "Table 6.2, H2 (high friction, BL)",
                "boundary_friction": 0.22,
                "elastic_plastic_slip": 0.0055,
            }
        ),
        "table_6_3_l1": MappingProxyType(
            {
                "source": "Table 6.3, L1 (low friction, EHL)",
                "eyring_stress": 15.7e6,
                "viscosity": 0.6,
                "pressure_viscosity_index": 0.470,
                "temperature_viscosity_index": 1.5,
                "pressure_viscosity": None,
            }
        ),
        "table_6_3_l2": MappingProxyType(
            {
                "source": "Table 6.3, L2",
                "eyring_stress": 12.0e6,
                "viscosity": 0.4,
                "pressure_viscosity_index": 0.455,
                "temperature_viscosity_index": 1.0,
                "pressure_viscosity": None,
            }
        ),
        "table_6_3_l3": MappingProxyType(
            {
                "source": "Table 6.3, L3",
                "eyring_stress": 10.0e6,
                "viscosity": 0.55,
                "pressure_viscosity_index": 0.440,
                "temperature_viscosity_index": 2.5,
                "pressure_viscosity": None,
            }
        ),
        "table_6_4_ref": MappingProxyType(
            {
                "source": "Table 6.4, Ref (not Eyring at low slip; G' = 45 MPa, section 6.2.3.1)",
                "eyring_stress": 18.5e6,
                "viscosity": 0.6,
                "pressure_viscosity_index": 0.465,
                "temperature_viscosity_index": 2.0,
                "shear_modulus": 45e6,
                "pressure_viscosity": None,
            }
        ),
        "table_6_4_ex": MappingProxyType(
            {
                "source": "Table 6.4, Ex (G' = 45 MPa)",
                "eyring_stress": 10.0e6,
                "viscosity": 0.55,
                "pressure_viscosity_index": 0.440,
                "temperature_viscosity_index": 2.5,
                "shear_modulus": 45e6,
                "pressure_viscosity": None,
            }
        ),
        "table_7_1": MappingProxyType(
            {
                "source": "Table 7.1 (boundary layer, Eyring-Maxwell)",
                "boundary_shear_stress": 9e7,  # tau_0C [Pa]
                "boundary_shear_modulus": 1e7,  # G_C [Pa]
                "boundary_thickness": 5e-8,
            }
        ),  # h_C [m]
    }
)

_ALL = {
    "SYSTEMS": SYSTEMS,
    "LUBRICANTS": LUBRICANTS,
    "CONTACTS": CONTACTS,
    "LAYERS": LAYERS,
    "THERMAL": THERMAL,
}


def _thaw(value):
    if isinstance(value, MappingProxyType):
        return {k: _thaw(v) for k, v in value.items()}
    return copy.deepcopy(value)


def parameter_set(name: str) -> dict:
    """Return a named parameter set as a plain, mutable ``dict`` (a copy).

    Parameters
    ----------
    name : str
        A key of :data:`SYSTEMS`, :data:`LUBRICANTS`, :data:`CONTACTS`, :data:`LAYERS`
        or :data:`THERMAL`.

    Returns
    -------
    dict

    Raises
    ------
    ModelInputError
        For an unknown name (the message lists the known ones).
    """
    for group in _ALL.values():
        if name in group:
            return _thaw(group[name])
    known = sorted(k for g in _ALL.values() for k in g)
    raise ModelInputError(f"Invalid parameter set {name!r}. Allowed values are {', '.join(known)}.")


#: Keys of :data:`LAYERS` that are not TriboSystem fields (inputs to the shear hooks).
LAYER_ONLY_KEYS = (
    "shear_modulus",
    "boundary_shear_stress",
    "boundary_shear_modulus",
    "boundary_thickness",
)


def merge_parameter_sets(*sets) -> dict:
    """Merge named sets and mappings, later ones winning, into one plain ``dict``.

    Parameters
    ----------
    *sets : str or mapping
        Names of :data:`SYSTEMS`, :data:`LUBRICANTS`, :data:`CONTACTS`, :data:`LAYERS`,
        :data:`THERMAL`, or mappings of the same keys, applied in order.

    Returns
    -------
    dict
        A copy, without the :data:`LAYER_ONLY_KEYS` (``source`` is that of the last
        set giving one).  It builds a system with
        ``TriboSystem.from_mapping`` once it is complete.

    Raises
    ------
    ModelInputError
        For an unknown name.

    Examples
    --------
    >>> p = merge_parameter_sets("table_3_1", "table_6_4_ref", {"normal_load": 1200.0})
    >>> p["eyring_stress"], p["normal_load"], "shear_modulus" in p
    (18500000.0, 1200.0, False)
    """
    p: dict = {}
    for s in sets:
        p.update(parameter_set(s) if isinstance(s, str) else _thaw(MappingProxyType(dict(s))))
    for k in LAYER_ONLY_KEYS:
        p.pop(k, None)
    return p


def tribo_system(name: str = "table_3_1", *sets, **overrides):
    """Build a :class:`~trispec.model.mixed.TriboSystem` from a complete named set.

    Parameters
    ----------
    name : str, optional
        A key of :data:`SYSTEMS`.
    *sets : str or mapping
        Further sets (names of :data:`LUBRICANTS`, :data:`CONTACTS`, :data:`LAYERS`,
        or mappings) applied over it in order.
    **overrides
        Replacement values (TriboSystem field names, or the GW roughness keys),
        applied last.

    Returns
    -------
    TriboSystem

    Notes
    -----
    Keys of :data:`LAYER_ONLY_KEYS` (inputs of the shear / viscoelastic hooks) and
    ``source`` are dropped before the system is built.

    Examples
    --------
    >>> sy = tribo_system("table_3_1", "hvi160", "two_disk_350n")
    >>> sy.viscosity, sy.normal_load
    (0.293, 350.0)
    """
    if name not in SYSTEMS:
        raise ModelInputError(
            f"Invalid system {name!r}. Allowed values are {', '.join(sorted(SYSTEMS))}; "
            "combine them with LUBRICANTS, CONTACTS and LAYERS as further sets."
        )
    p = merge_parameter_sets(name, *sets, overrides)
    p.pop("source", None)
    return TriboSystem.from_mapping(p)
