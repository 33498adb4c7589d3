"""COF of a rheological layer on a wheel-rail contact (thesis chapter 6, section 3.1).

The forward model of the layers that ``trispec.pipeline.rheology`` inverts: the Hertz
contact of a measuring (or full-size) wheel on the rail, the rheological parameters
of a layer and its coefficient of friction against the field slip.

* **BL** (section 6.2.1, Table 6.2): ``f = f_C (2/pi) arctan(pi S / (2 S_ep))``, the
  boundary-layer friction of Eq. 3.29 with all the load on the asperities
  (``F_C = F_N``): :func:`bl_cof`.
* **Eyring** (sections 4.3.1.2 and 6.2.2, Table 6.3): full-film EHL friction
  (Eq. 3.22-3.25) with frictional heating (Eq. 3.34-3.41, App. C/D): :func:`ehl_cof`.
* **Maxwell-Eyring** (section 6.2.3, Table 6.4): the same with a viscoelastic layer
  (Eq. 6.2, 6.14, 6.17; App. H analytic stress field) of shear modulus ``G'``.
* **Mixed**: the whole mixed-lubrication model of ``model.mixed`` with the thermal
  hooks (:func:`mixed_cof`).

Every EHL layer may be **starved** (section 3.3, Eq. 3.42-3.44):
``LayerRheology.oil_inlet_thickness`` is the oil layer supplied to the inlet, and
the central film is reduced by the factor of Chevalier et al. (:func:`starvation_factor`);
``None`` (the default) is the fully flooded contact of chapter 6.

Low-friction layers on the measuring wheel run in full film (``h_c / sigma`` of order
100), where the load-sharing solve of ``model.mixed`` returns ``F_H = F_N``; the
full-film formulas (:func:`ehl_cof`) are then the mixed model, evaluated directly.

Units: SI inside; ``slip_pct`` (field creepage, per cent) and ``speed_kmh`` at the
edges.  Every function broadcasts its array arguments.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from trispec.model.contact import (
    combined_radii,
    hertz_coefficients,
    hertz_contact,
    reduced_modulus,
)
from trispec.model.errors import ModelInputError, check_option
from trispec.model.film import (
    central_film_thickness,
    moes_numbers,
    roelands_pressure_viscosity_coefficient,
    roelands_viscosity_thermal,
)
from trispec.model.mixed import (
    boundary_friction_force,
    mixed_friction,
    slide_to_roll_ratio,
    sum_velocity_from_train,
)
from trispec.model.parameters import TABLE_5_1, TRISPEC_WHEEL, parameter_set, tribo_system
from trispec.model.starvation import (
    relative_oil_thickness,
    starvation_film_reduction,
    starvation_gamma,
    starvation_reduction_factor,
)
from trispec.model.thermal import (
    temperature_viscosity_coefficient,
    thermal_eyring_friction,
    thermal_film_reduction,
    thermal_load_parameter,
    thermal_reduction_factor,
)

__all__ = [
    "DEFAULT_INLET_TEMPERATURE",
    "DEFAULT_VISCOSITY",
    "MODELS",
    "LayerRheology",
    "MeasuringContact",
    "RheologyError",
    "bl_cof",
    "contact_from_radii",
    "ehl_cof",
    "full_size_contact",
    "inlet_viscosity_at",
    "layer_cof",
    "layer_film_thickness",
    "measuring_contact",
    "mixed_cof",
    "operating_points",
    "starvation_factor",
]

MODELS = ("bl", "eyring", "maxwell")
"""Rheological models of a layer."""

DEFAULT_VISCOSITY = 0.6
"""Inlet viscosity ``eta_0`` of a layer, fixed in the Eyring fits [Pa s] (Table 6.3 L1,
6.4 Ref)."""

DEFAULT_INLET_TEMPERATURE = 10.0
"""Ambient / inlet temperature of the layer [degC] (section 7.2.2: 'at 10 degC')."""


class RheologyError(ModelInputError):
    """A curve or an argument cannot be inverted (the message says what and why)."""


# --------------------------------------------------------------------------- contact


@dataclass(frozen=True)
class MeasuringContact:
    """Hertz contact of the measuring wheel on the rail (SI units).

    The fields may also be arrays of one shape (a batch of contacts, e.g. ``(K, 1)``
    broadcasting against ``(K, n)`` slips in :func:`ehl_cof`).

    Attributes
    ----------
    radius_x, radius_y : float
        Combined principal radii ``R_x`` (rolling) and ``R_y`` [m] (Eq. E.15).
    normal_load : float
        ``F_N`` [N].
    reduced_modulus : float
        ``E'`` [Pa].
    semi_axis_x, semi_axis_y : float
        ``a``, ``b`` [m].
    mean_pressure : float
        ``p_m`` [Pa].
    area : float
        ``pi a b`` [m^2].
    """

    radius_x: float
    radius_y: float
    normal_load: float
    reduced_modulus: float
    semi_axis_x: float
    semi_axis_y: float
    mean_pressure: float
    area: float

    def with_load(self, normal_load: float) -> "MeasuringContact":
        """Return the same geometry under another normal load [N]."""
        return contact_from_radii(self.radius_x, self.radius_y, normal_load, self.reduced_modulus)

    def with_loads(self, normal_loads) -> list:
        """:meth:`with_load` for many loads [N] at once: a list of contacts.

        Notes
        -----
        The Hertz ellipse of Eq. E.1-E.14 as ``model.contact.hertz_contact`` computes
        it, with its costly part, the ellipticity ``kappa`` (the root of Eq. E.24) and
        the elliptic integrals, which depend on the radii only, solved once
        (``model.contact.hertz_coefficients``); the semi-axes, area and mean pressure
        of each load then follow from the same scalar operations as in
        ``hertz_contact``, so every contact equals ``with_load``'s bit for bit (a
        test holds them equal).
        """
        f = np.asarray(normal_loads, dtype=float).reshape(-1)
        if f.size == 0:
            return []
        bad = ~(np.isfinite(f) & (f > 0))
        if bad.any():
            raise RheologyError(
                f"normal_load must be a positive number of newtons, got {f[bad][0]!r}."
            )
        rx = np.asarray(float(self.radius_x), dtype=float)
        ry = np.asarray(float(self.radius_y), dtype=float)
        e = np.asarray(float(self.reduced_modulus), dtype=float)
        a_star, b_star, _, _ = hertz_coefficients(rx / ry)
        r = 1.0 / (1.0 / rx + 1.0 / ry)
        out = []
        for fi in f:  # Eq. E.1, E.2, E.4 per load, as hertz_contact
            load = np.asarray(float(fi), dtype=float)
            scale = (3.0 * load * r / e) ** (1.0 / 3.0)
            a = a_star * scale
            b = b_star * scale
            area = np.pi * a * b
            out.append(MeasuringContact(
                radius_x=float(self.radius_x),
                radius_y=float(self.radius_y),
                normal_load=float(fi),
                reduced_modulus=float(self.reduced_modulus),
                semi_axis_x=float(a),
                semi_axis_y=float(b),
                mean_pressure=float(load / area),
                area=float(area),
            ))
        return out


def contact_from_radii(radius_x, radius_y, normal_load, modulus) -> MeasuringContact:
    """Measuring contact from the combined radii, the load and the reduced modulus.

    Parameters
    ----------
    radius_x, radius_y : float
        Combined principal radii ``R_x``, ``R_y`` [m].
    normal_load : float
        ``F_N`` [N], > 0.
    modulus : float
        Reduced modulus ``E'`` [Pa].

    Returns
    -------
    MeasuringContact

    Raises
    ------
    RheologyError
        If ``normal_load`` is not a positive number.

    Notes
    -----
    The Hertz ellipse of Eq. E.1-E.14 (``model.contact.hertz_contact``).
    """
    if not (np.isfinite(normal_load) and normal_load > 0):
        raise RheologyError(
            f"normal_load must be a positive number of newtons, got {normal_load!r}."
        )
    c = hertz_contact(float(radius_x), float(radius_y), float(normal_load), float(modulus))
    return MeasuringContact(
        radius_x=float(radius_x),
        radius_y=float(radius_y),
        normal_load=float(normal_load),
        reduced_modulus=float(modulus),
        semi_axis_x=float(c.semi_axis_x),
        semi_axis_y=float(c.semi_axis_y),
        mean_pressure=float(c.mean_pressure),
        area=float(c.area),
    )


def measuring_contact(
    calibration=None,
    normal_load=TRISPEC_WHEEL.normal_load,
    *,
    wheel_diameter_m=TRISPEC_WHEEL.wheel_diameter_m,
    wheel_profile_radius_m=TRISPEC_WHEEL.wheel_profile_radius_m,
    rail_profile_radius_m=TRISPEC_WHEEL.rail_profile_radius_m,
    youngs_modulus_pa=TRISPEC_WHEEL.youngs_modulus_pa,
    poisson_ratio=TRISPEC_WHEEL.poisson_ratio,
) -> MeasuringContact:
    """Contact of the measuring wheel on the rail from the calibration and ``F_z``.

    Parameters
    ----------
    calibration : object, optional
        Anything with ``wheel_diameter_m``, ``wheel_profile_radius_m``,
        ``rail_profile_radius_m``, ``youngs_modulus_pa``, ``poisson_ratio``
        (``trispec.ingest.calibration.Calibration``, a
        :class:`~trispec.model.parameters.MeasuringWheel`); then the keyword values
        are ignored.
    normal_load : float
        Measured ``F_z`` [N] (default: the nominal 1.2 kN of
        :data:`~trispec.model.parameters.TRISPEC_WHEEL`).
    wheel_diameter_m, wheel_profile_radius_m, rail_profile_radius_m : float
        Measuring wheel diameter, its crown radius across the rail and the rail head
        crown radius [m] (defaults: the thesis wheel
        :data:`~trispec.model.parameters.TRISPEC_WHEEL`, section 6.1.2 / Table 5.1
        row 6).
    youngs_modulus_pa, poisson_ratio : float
        Steel of wheel and rail [Pa], [-].

    Returns
    -------
    MeasuringContact

    Notes
    -----
    Wheel radii ``R_1x = D/2``, ``R_1y`` = crown radius; rail ``R_2x = inf``,
    ``R_2y`` = rail crown; Eq. E.15 for the combined radii, Eq. E.1-E.14 for the
    ellipse, ``E' = E / (1 - nu^2)`` for two equal steels.  The thesis wheel at 1.2 kN
    gives ``p_m`` = 754 MPa (Table 5.1: 750 MPa).

    Examples
    --------
    >>> round(measuring_contact().mean_pressure / 1e6)
    754
    """
    if calibration is not None:
        wheel_diameter_m = calibration.wheel_diameter_m
        wheel_profile_radius_m = calibration.wheel_profile_radius_m
        rail_profile_radius_m = calibration.rail_profile_radius_m
        youngs_modulus_pa = calibration.youngs_modulus_pa
        poisson_ratio = calibration.poisson_ratio
    rx, ry = combined_radii(
        wheel_diameter_m / 2.0, wheel_profile_radius_m, np.inf, rail_profile_radius_m
    )
    e = reduced_modulus(youngs_modulus_pa, poisson_ratio, youngs_modulus_pa, poisson_ratio)
    return contact_from_radii(float(rx), float(ry), normal_load, float(e))


def full_size_contact(
    normal_load=TABLE_5_1[0][2],
    *,
    wheel_radius_m=TABLE_5_1[0][0],
    wheel_profile_radius_m=TABLE_5_1[0][1],
    rail_profile_radius_m=TRISPEC_WHEEL.rail_profile_radius_m,
    youngs_modulus_pa=TRISPEC_WHEEL.youngs_modulus_pa,
    poisson_ratio=TRISPEC_WHEEL.poisson_ratio,
) -> MeasuringContact:
    """Contact of a full-size train wheel on the rail (Table 5.1 row 1).

    Parameters
    ----------
    normal_load : float
        Wheel load [N] (Table 5.1 row 1: 77.5 kN for ``p_m`` ~ 750 MPa).
    wheel_radius_m, wheel_profile_radius_m : float
        Rolling radius ``R_wx`` and profile radius ``R_wy`` [m] (475 mm, flat).
    rail_profile_radius_m, youngs_modulus_pa, poisson_ratio : float
        The rail and steel of :data:`~trispec.model.parameters.TRISPEC_WHEEL`
        (300 mm crown, 210 GPa, 0.3), as in :func:`measuring_contact`.

    Returns
    -------
    MeasuringContact
    """
    return measuring_contact(
        None,
        normal_load,
        wheel_diameter_m=2.0 * wheel_radius_m,
        wheel_profile_radius_m=wheel_profile_radius_m,
        rail_profile_radius_m=rail_profile_radius_m,
        youngs_modulus_pa=youngs_modulus_pa,
        poisson_ratio=poisson_ratio,
    )


# --------------------------------------------------------------------------- rheology


@dataclass(frozen=True)
class LayerRheology:
    """Rheological parameters of a layer (SI; NaN where the model does not use one).

    Attributes
    ----------
    model : {"bl", "eyring", "maxwell"}
    boundary_friction : float
        ``f_C`` [-] (BL).
    elastic_plastic_slip : float
        ``S_ep`` [-], a slide-to-roll ratio (BL; Table 6.2's 0.34 % is 0.0034).
    eyring_stress : float
        ``tau_0`` [Pa].
    viscosity : float
        ``eta_0`` at ambient pressure and ``inlet_temperature`` [Pa s].
    pressure_viscosity_index, temperature_viscosity_index : float
        Roelands ``z`` and ``S_0`` [-].
    shear_modulus : float
        ``G'`` [Pa] (Maxwell-Eyring; ``inf`` is Eyring).
    inlet_temperature : float
        ``T_i`` [degC] at which ``viscosity`` holds.
    heating : bool
        Frictional heating on (Eq. 3.34-3.41) or off.
    oil_inlet_thickness : float or None
        ``h_oil`` [m], the oil layer supplied to the inlet of a starved contact (section
        3.3, Eq. 3.42-3.44; Fig. 3.28 gives it as ``h_oil / sigma``).  ``None`` (default)
        is fully flooded, as in chapter 6 (and ``inf`` gives the same film).  It
        reduces the EHL film (Eyring, Maxwell-Eyring, and the film of the mixed model,
        ``layer_cof(..., method="mixed")``); the full-film BL formula has no film, so
        :func:`layer_cof` refuses a BL layer with a finite value.

    Raises
    ------
    RheologyError
        For an unknown ``model``, a parameter the model needs that is not > 0, or an
        ``oil_inlet_thickness`` that is neither ``None`` nor > 0.
    """

    model: str
    boundary_friction: float = float("nan")
    elastic_plastic_slip: float = float("nan")
    eyring_stress: float = float("nan")
    viscosity: float = DEFAULT_VISCOSITY
    pressure_viscosity_index: float = float("nan")
    temperature_viscosity_index: float = float("nan")
    shear_modulus: float = float("inf")
    inlet_temperature: float = DEFAULT_INLET_TEMPERATURE
    heating: bool = True
    oil_inlet_thickness: float | None = None

    def __post_init__(self):
        check_option("model", self.model, MODELS, RheologyError)
        need = {
            "bl": ("boundary_friction", "elastic_plastic_slip"),
            "eyring": ("eyring_stress", "viscosity", "pressure_viscosity_index"),
            "maxwell": ("eyring_stress", "viscosity", "pressure_viscosity_index", "shear_modulus"),
        }[self.model]
        if self.heating and self.model != "bl":
            need = (*need, "temperature_viscosity_index")
        for name in need:
            v = getattr(self, name)
            if not (v > 0):
                raise RheologyError(
                    f"LayerRheology.{name} must be > 0 for model {self.model!r}, got {v!r}."
                )
        h_oil = self.oil_inlet_thickness
        if h_oil is not None and not (
            isinstance(h_oil, (int, float, np.floating, np.integer))
            and not isinstance(h_oil, bool)
            and h_oil > 0
        ):
            raise RheologyError(
                "LayerRheology.oil_inlet_thickness must be None (fully flooded) or an oil "
                f"layer > 0 [m] (inf: flooded), got {h_oil!r}."
            )

    def replace(self, **changes) -> "LayerRheology":
        """Return a copy with some fields changed."""
        return dataclasses.replace(self, **changes)

    @classmethod
    def from_parameter_set(cls, name_or_mapping, model=None, **overrides) -> "LayerRheology":
        """From a ``model.parameters.LAYERS`` set (e.g. ``"table_6_4_ref"``) or a mapping.

        ``model`` defaults to ``"bl"`` for sets with ``boundary_friction``, ``"maxwell"``
        for sets with ``shear_modulus`` and ``"eyring"`` otherwise.

        Examples
        --------
        >>> LayerRheology.from_parameter_set("table_6_2_h1").boundary_friction
        0.42
        """
        p = (
            parameter_set(name_or_mapping)
            if isinstance(name_or_mapping, str)
            else dict(name_or_mapping)
        )
        p.update(overrides)
        if model is None:
            model = (
                "bl"
                if "boundary_friction" in p
                else "maxwell"
                if "shear_modulus" in p
                else "eyring"
            )
        keys = {f.name for f in dataclasses.fields(cls)} - {"model"}
        return cls(model=model, **{k: v for k, v in p.items() if k in keys and v is not None})


def inlet_viscosity_at(rheology: LayerRheology, temperature):
    """Inlet viscosity of the layer at another ambient temperature [Pa s].

    Parameters
    ----------
    rheology : LayerRheology
    temperature : array_like
        Ambient temperature [degC].

    Returns
    -------
    numpy.ndarray
        ``eta_i(T) = eta_0 exp{ln(eta_0/eta_inf) [((135 + T_0)/(135 + T))^S_0 - 1]}``.

    Notes
    -----
    Eq. 3.37 at ambient pressure with ``T_0`` = ``rheology.inlet_temperature``.
    """
    return roelands_viscosity_thermal(
        0.0,
        temperature,
        rheology.viscosity,
        rheology.inlet_temperature,
        rheology.pressure_viscosity_index,
        rheology.temperature_viscosity_index,
    )


# --------------------------------------------------------------------------- forward


def operating_points(slip_pct, speed_kmh):
    """Slide-to-roll ratio and sum velocity of the measuring wheel from field values.

    Parameters
    ----------
    slip_pct : array_like
        Field creepage [%] (signed).
    speed_kmh : array_like
        Train speed [km/h], > 0.

    Returns
    -------
    slip_pct : numpy.ndarray
        The creepage as floats [%].
    slip : numpy.ndarray
        Slide-to-roll ratio ``S`` [-] (Eq. 3.21, >= 0).
    sum_velocity : numpy.ndarray
        ``v+`` [m/s].

    Raises
    ------
    RheologyError
        If a speed is not > 0.
    """
    sp = np.asarray(slip_pct, dtype=float)
    v_train = np.asarray(speed_kmh, dtype=float) / 3.6
    if np.any(~(v_train > 0)):
        raise RheologyError(f"speed_kmh must be > 0, got {speed_kmh!r}.")
    s = slide_to_roll_ratio(sp)
    vp = sum_velocity_from_train(v_train, sp)
    return sp, s, vp


def bl_cof(slip_pct, boundary_friction, elastic_plastic_slip):
    """Boundary-layer COF against field slip [-] (signed like ``slip_pct``).

    Parameters
    ----------
    slip_pct : array_like
        Field creepage [%].
    boundary_friction : array_like
        ``f_C`` [-].
    elastic_plastic_slip : array_like
        ``S_ep`` [-] (slide-to-roll ratio).

    Returns
    -------
    numpy.ndarray
        ``f = f_C (2/pi) arctan(pi S / (2 S_ep))`` with ``S`` from ``slip_pct``.

    Notes
    -----
    Eq. 3.29 / 3.31 with ``F_C = F_N`` (BL regime, section 6.2.1), Eq. 3.21 for ``S``.

    Examples
    --------
    >>> round(float(bl_cof(50.0, 0.3, 1e-6)), 4)  # far past S_ep: the plateau f_C
    0.3
    """
    sp = np.asarray(slip_pct, dtype=float)
    s = slide_to_roll_ratio(sp)
    return np.sign(sp) * boundary_friction_force(boundary_friction, 1.0, s, elastic_plastic_slip)


def starvation_factor(
    contact: MeasuringContact,
    sum_velocity,
    viscosity,
    pressure_viscosity_index,
    oil_inlet_thickness,
    fully_flooded_thickness,
):
    """Film reduction factor of a starved inlet on the contact, ``h_c / h_cff`` [-].

    Parameters
    ----------
    contact : MeasuringContact
    sum_velocity : array_like
        ``v+`` [m/s].
    viscosity : array_like
        Inlet viscosity ``eta_i`` [Pa s] (at the inlet temperature, ambient pressure).
    pressure_viscosity_index : array_like
        Roelands ``z`` [-] (gives ``alpha``, Eq. 3.3).
    oil_inlet_thickness : array_like
        ``h_oil`` [m], > 0; ``inf`` gives exactly 1.
    fully_flooded_thickness : array_like
        The fully flooded central film ``h_cff`` (Eq. 3.4, times the thermal factor
        ``C`` of Eq. 3.38 with heating, see :func:`layer_film_thickness`) [m].

    Returns
    -------
    numpy.ndarray
        ``R = r' / (1 + r'^gamma)^(1/gamma)``, ``r' = h_oil / h_cff``,
        ``gamma = (2.4 + 0.13 sqrt(M/L)) kappa^(-0.6)``, in ``(0, 1]``.

    Notes
    -----
    Eq. 3.42 and 3.44 (section 3.3.1), through
    :func:`trispec.model.starvation.starvation_reduction_factor` and
    :func:`~trispec.model.starvation.starvation_gamma`:

    * the root of Eq. 3.42 is the ``gamma``-th root of Chevalier et al. [55]; the
      thesis prints a square root, which for the ``gamma >= 2.4`` of Eq. 3.44 would
      send a flooded contact's film to zero (see ``model.starvation``);
    * ``M = W U^(-3/4)``, ``L = G U^(1/4)`` (Eq. 3.2) of the whole load ``F_N`` (full
      film) at the inlet viscosity ``eta_i`` and its Roelands ``alpha``, as the film
      of Eq. 3.4 uses them; ``kappa = a / b`` with ``a`` along the rolling direction
      (App. E), as ``model.mixed`` passes it to its starvation hook;
    * Eq. 3.44 was fitted for ``sqrt(M/L)`` from 1 to 16; the viscous chapter-6 layers
      on the measuring wheel have ``sqrt(M/L)`` ~ 0.4 (Table 6.3 L1 at 22 m/s, 1.2 kN),
      so ``gamma`` (~2.3 there) is a mild extrapolation, still inside the 2-5 that
      Chevalier et al. observed; it is used as it stands, not clipped;
    * the relative oil thickness is ``r'`` (incompressible); the compressed ``r`` of
      Eq. 3.43 is an option of ``model.starvation`` that the thesis does not use in
      its results (Fig. 3.28-3.30), and it is not used here.
    """
    alpha = roelands_pressure_viscosity_coefficient(viscosity, pressure_viscosity_index)
    n = moes_numbers(
        contact.normal_load,
        sum_velocity,
        viscosity,
        alpha,
        contact.radius_x,
        contact.reduced_modulus,
    )
    kappa = np.asarray(contact.semi_axis_x, dtype=float) / np.asarray(
        contact.semi_axis_y, dtype=float
    )
    gamma = starvation_gamma(n.m, n.l, kappa)
    r = relative_oil_thickness(oil_inlet_thickness, fully_flooded_thickness)
    return starvation_reduction_factor(r, gamma)


def layer_film_thickness(
    contact: MeasuringContact,
    sum_velocity,
    slip,
    viscosity,
    pressure_viscosity_index,
    inlet_temperature,
    temperature_viscosity_index,
    heating,
    oil_inlet_thickness=None,
):
    """Central film thickness of a layer on the contact, thermal and starved [m].

    Parameters
    ----------
    contact : MeasuringContact
    sum_velocity, slip : array_like
        ``v+`` [m/s] and ``S`` [-].
    viscosity : array_like
        Inlet viscosity ``eta_i`` [Pa s].
    pressure_viscosity_index : array_like
        Roelands ``z`` [-] (gives ``alpha``, Eq. 3.3).
    inlet_temperature, temperature_viscosity_index : array_like
        ``T_i`` [degC] and Roelands ``S_0`` [-] (used only with ``heating``).
    heating : bool
        Apply the Pandey thermal reduction.
    oil_inlet_thickness : array_like or None, default None
        ``h_oil`` [m] of a starved inlet (Eq. 3.42-3.44); ``None``: fully flooded (the
        film is then the one of the flooded formula, bit for bit).

    Returns
    -------
    numpy.ndarray
        ``h_c`` [m].

    Notes
    -----
    Nijenbanning film (Eq. 3.4-3.10) at the inlet viscosity with the Roelands
    ``alpha`` (Eq. 3.3); with ``heating`` times the thermal reduction factor ``C`` of
    Eq. 3.38-3.41, which gives the fully flooded film ``h_cff``; with
    ``oil_inlet_thickness`` times the starvation factor ``R`` of Eq. 3.42-3.44
    (:func:`starvation_factor`) of ``r' = h_oil / h_cff``:
    ``h_c = R(h_oil / (C h_iso)) C h_iso``.

    Order of the two factors (a decision; the thesis does not state it): ``R`` is
    taken on the thermally reduced flooded film, because

    * Eq. 3.42 defines ``r'`` against the *fully flooded* film, and the fully flooded
      film of a heated inlet is ``C h_iso``;
    * a severely starved film then equals the supplied layer, ``h_c -> h_oil``, with or
      without heating: the plateau of Fig. 3.28 ("the separation remains constant by
      being constrained due to the quantity of available oil").  The other order,
      ``C R(h_oil / h_iso) h_iso``, would pass ``C h_oil`` and for the viscous
      chapter-6 layers on the measuring wheel ``C`` is 0.05-0.15 (Table 6.4 Ref at
      22 m/s): a 2 µm supply would give a 0.14-0.26 µm film, although a starved inlet
      has lost the back-flow region whose shear heating ``C`` describes;
    * for the Table 3.1 system of section 3.3.2 (``C`` = 0.90-0.96 at 10 m/s) the
      two orders differ by under 10 % in film, so Fig. 3.29-3.30 cannot tell them
      apart; there too the heated film lies below the supply ("the film thickness
      reduces to a lower value than the thickness of the available oil").

    ``mixed_cof`` composes its hooks in the same order
    (``starvation_film_reduction(h_oil, upstream=thermal_film_reduction())``).
    """
    alpha = roelands_pressure_viscosity_coefficient(viscosity, pressure_viscosity_index)
    h = central_film_thickness(
        contact.normal_load,
        sum_velocity,
        viscosity,
        alpha,
        contact.radius_x,
        contact.radius_y,
        contact.reduced_modulus,
    )
    if heating:
        q = thermal_load_parameter(
            temperature_viscosity_coefficient(
                viscosity, inlet_temperature, temperature_viscosity_index
            ),
            viscosity,
            sum_velocity,
        )
        h = h * thermal_reduction_factor(q, slip)
    if oil_inlet_thickness is not None:
        h = h * starvation_factor(
            contact, sum_velocity, viscosity, pressure_viscosity_index, oil_inlet_thickness, h
        )
    return h


def ehl_cof(
    slip_pct,
    speed_kmh,
    contact: MeasuringContact,
    eyring_stress,
    viscosity,
    pressure_viscosity_index,
    temperature_viscosity_index,
    inlet_temperature,
    shear_modulus=np.inf,
    heating=True,
    maxwell_method="analytic",
    oil_inlet_thickness=None,
):
    """Full-film COF of an Eyring / Maxwell-Eyring layer against field slip [-].

    Parameters broadcast (e.g. parameters of shape ``(n_curves, 1)`` against slips of
    shape ``(n_curves, n_points)``).

    Parameters
    ----------
    slip_pct : array_like
        Field creepage [%] (sign carried to the COF).
    speed_kmh : array_like
        Train speed [km/h].
    contact : MeasuringContact
    eyring_stress : array_like
        ``tau_0`` [Pa].
    viscosity : array_like
        Inlet ``eta_i`` [Pa s] at ``inlet_temperature``.
    pressure_viscosity_index, temperature_viscosity_index : array_like
        Roelands ``z``, ``S_0`` [-].
    inlet_temperature : array_like
        ``T_i`` [degC].
    shear_modulus : array_like, default inf
        ``G'`` [Pa]; ``inf`` gives the Eyring layer of Eq. 3.25.
    heating : bool
        Frictional heating (the App. D temperature-friction coupling) or ``T_f = T_i``.
    maxwell_method : {"analytic", "table"}
        How the App. H Maxwell-Eyring field is integrated (see
        :func:`trispec.model.thermal.thermal_eyring_friction`); the inversion uses
        ``"table"``.
    oil_inlet_thickness : array_like or None, default None
        ``h_oil`` [m] of a starved inlet (Eq. 3.42-3.44, see
        :func:`layer_film_thickness`); ``None`` is fully flooded.

    Returns
    -------
    numpy.ndarray
        ``f = F_f,EHL / F_N``.

    Notes
    -----
    Full film (``F_H = F_N``, ``P_H = p_m``, ``A_H = pi a b``; Eq. 3.15-3.19 with
    ``gamma_1 = 1``): :func:`layer_film_thickness` (Nijenbanning film, Eq. 3.4-3.10,
    with the Pandey thermal reduction, Eq. 3.38-3.41) and
    :func:`trispec.model.thermal.thermal_eyring_friction` (Eq. 3.22-3.25, 3.34-3.37;
    a finite ``G'``: Eq. 6.2, 6.14, 6.17 with the same App. D coupling).  Equals
    ``model.mixed.mixed_friction`` with ``thermal_film_reduction`` and
    ``thermal_ehl_friction`` wherever the asperities carry nothing (and, starved,
    with ``starvation_film_reduction`` as a further hook).  A starved film is thinner,
    so the shear rate ``S v+ / (2 h_c)`` and with it the Eyring stress at a given slip
    are higher (Fig. 3.28, 3.30).
    """
    sp, s, vp = operating_points(slip_pct, speed_kmh)
    h = layer_film_thickness(
        contact,
        vp,
        s,
        viscosity,
        pressure_viscosity_index,
        inlet_temperature,
        temperature_viscosity_index,
        heating,
        oil_inlet_thickness,
    )
    f = thermal_eyring_friction(
        s,
        vp,
        h,
        contact.mean_pressure,
        contact.area,
        contact.semi_axis_x,
        contact.semi_axis_y,
        eyring_stress,
        viscosity,
        inlet_temperature,
        pressure_viscosity_index,
        temperature_viscosity_index,
        isothermal=not heating,
        shear_modulus=shear_modulus,
        maxwell_method=maxwell_method,
    ).friction_force
    return np.sign(sp) * f / contact.normal_load


def mixed_cof(
    rheology: LayerRheology,
    slip_pct,
    speed_kmh,
    contact: MeasuringContact,
    system="table_3_1",
    film_reduction=None,
):
    """COF of a layer through the whole mixed-lubrication model of ``model.mixed`` [-].

    Parameters
    ----------
    rheology : LayerRheology
    slip_pct, speed_kmh : array_like
        Field creepage [%], train speed [km/h].
    contact : MeasuringContact
    system : str
        Named system of ``model.parameters`` giving the roughness (Table 3.1).
    film_reduction : callable, optional
        A further ``film_reduction`` hook, multiplying the others: the thermal
        reduction when ``rheology.heating`` and the starvation of
        ``rheology.oil_inlet_thickness``
        (:func:`trispec.model.starvation.starvation_film_reduction` on the thermally
        reduced flooded film, the order of :func:`layer_film_thickness`) when set.

    Returns
    -------
    numpy.ndarray
        Signed COF.

    Notes
    -----
    BL layers (``f_C``, ``S_ep``) use the model with the low-viscosity defaults of the
    system; Eyring and Maxwell layers use Eq. 3.25 / 6.17 with the thermal hooks
    (:func:`trispec.model.thermal.thermal_eyring_friction` on the hydrodynamic part).
    """
    sp, s, vp = operating_points(slip_pct, speed_kmh)
    h_oil = rheology.oil_inlet_thickness
    if h_oil is not None and rheology.model == "bl":
        starve = starvation_film_reduction(h_oil)
        film_reduction = (
            starve
            if film_reduction is None
            else (lambda st, a=starve, b=film_reduction: a(st) * b(st))
        )
    over = dict(
        radius_x=contact.radius_x,
        radius_y=contact.radius_y,
        normal_load=contact.normal_load,
        reduced_modulus=contact.reduced_modulus,
    )
    r = rheology
    if r.model == "bl":
        st = mixed_friction(
            tribo_system(
                system,
                **over,
                boundary_friction=r.boundary_friction,
                elastic_plastic_slip=r.elastic_plastic_slip,
            ),
            vp,
            s,
            film_reduction=film_reduction,
        )
        return np.sign(sp) * st.coefficient_of_friction
    sy = tribo_system(
        system,
        **over,
        eyring_stress=r.eyring_stress,
        viscosity=r.viscosity,
        pressure_viscosity_index=r.pressure_viscosity_index,
        pressure_viscosity=None,
        inlet_temperature=r.inlet_temperature,
        temperature_viscosity_index=(r.temperature_viscosity_index if r.heating else None),
    )
    red = thermal_film_reduction() if r.heating else None
    if h_oil is not None:  # starvation on the (thermally reduced) flooded film
        red = starvation_film_reduction(h_oil, upstream=red)
    if film_reduction is not None:
        hooks_red = (
            film_reduction if red is None else (lambda st, a=red, b=film_reduction: a(st) * b(st))
        )
    else:
        hooks_red = red

    def ehl(st):
        return thermal_eyring_friction(
            st.slip,
            st.sum_velocity,
            st.film_thickness,
            st.hydrodynamic_pressure,
            st.hydrodynamic_area,
            st.contact.semi_axis_x,
            st.contact.semi_axis_y,
            st.eyring_stress,
            r.viscosity,
            r.inlet_temperature,
            r.pressure_viscosity_index,
            r.temperature_viscosity_index if r.heating else 1.0,
            isothermal=not r.heating,
            shear_modulus=r.shear_modulus if r.model == "maxwell" else np.inf,
        ).friction_force

    st = mixed_friction(sy, vp, s, film_reduction=hooks_red, ehl_friction=ehl)
    return np.sign(sp) * st.coefficient_of_friction


def layer_cof(
    rheology: LayerRheology,
    slip_pct,
    speed_kmh,
    contact: MeasuringContact,
    method="full_film",
    **kw,
):
    """COF of a layer against field slip on a contact [-] (the forward model).

    Parameters
    ----------
    rheology : LayerRheology
    slip_pct : array_like
        Field creepage [%].
    speed_kmh : float
        Train speed [km/h].
    contact : MeasuringContact
    method : {"full_film", "mixed"}
        Direct full-film / BL formulas (fast: :func:`bl_cof`, :func:`ehl_cof`) or the
        whole mixed model (:func:`mixed_cof`).
    **kw
        Passed to :func:`mixed_cof`.

    Returns
    -------
    numpy.ndarray
        Signed COF.

    Raises
    ------
    RheologyError
        For an unknown ``method``, or a BL layer with an ``oil_inlet_thickness`` on the
        full-film path (the BL formula carries all the load on the asperities, so a
        starved inlet would change nothing there: use ``method="mixed"``).

    Notes
    -----
    ``rheology.oil_inlet_thickness`` (starvation, Eq. 3.42-3.44) reaches the film of
    both methods; ``None`` leaves today's fully flooded model unchanged.

    Examples
    --------
    >>> r = LayerRheology.from_parameter_set("table_6_3_l1")
    >>> f = layer_cof(r, [1.0, 5.0], 80.0, measuring_contact())
    >>> bool(0 < f[0] < 0.1)
    True
    """
    if method == "mixed":
        return mixed_cof(rheology, slip_pct, speed_kmh, contact, **kw)
    check_option("method", method, ("full_film", "mixed"), RheologyError)
    r = rheology
    if r.model == "bl":
        if r.oil_inlet_thickness is not None:
            raise RheologyError(
                "A BL layer (Eq. 3.29 with F_C = F_N) has no EHL film for "
                f"oil_inlet_thickness = {r.oil_inlet_thickness!r} m to starve; leave it unset "
                "or use the mixed model (method='mixed')."
            )
        return bl_cof(slip_pct, r.boundary_friction, r.elastic_plastic_slip)
    return ehl_cof(
        slip_pct,
        speed_kmh,
        contact,
        r.eyring_stress,
        r.viscosity,
        r.pressure_viscosity_index,
        r.temperature_viscosity_index if r.heating else 1.0,
        r.inlet_temperature,
        r.shear_modulus if r.model == "maxwell" else np.inf,
        r.heating,
        oil_inlet_thickness=r.oil_inlet_thickness,
    )
