"""Rheology of the layer on the rail from measured traction curves (thesis chapter 6).

The friction model of ``trispec.model`` is inverted for the layer that a measured
traction curve implies:

* **BL** (section 6.2.1, Table 6.2): ``f = f_C (2/pi) arctan(pi S / (2 S_ep))``, the
  boundary-layer friction of Eq. 3.29 with all the load on the asperities
  (``F_C = F_N``), fitted for ``f_C`` and ``S_ep``.
* **Eyring** (sections 4.3.1.2 and 6.2.2, Table 6.3): full-film EHL friction
  (Eq. 3.22-3.25) with frictional heating (Eq. 3.34-3.41, App. C/D), fitted for the
  Eyring stress ``tau_0``, the Roelands indices ``z`` and ``S_0``; the tangent method
  (Eq. 4.1-4.4) gives the starting values.
* **Maxwell-Eyring** (section 6.2.3, Table 6.4): the same with a viscoelastic layer
  (Eq. 6.2, 6.14, 6.17; App. H analytic stress field) for the shear modulus ``G'``,
  started from App. J.

Identifiability
---------------
One traction curve at one load and speed sees the layer through three combinations:
the plateau stress (``tau_0``), the viscosity-to-film ratio that sets where the curve
bends (``ln(eta(p_m) / h_c)``), and how fast friction falls as the contact heats
(``d ln eta / dT`` at ``p_m``, which ``S_0`` sets).  The inlet viscosity ``eta_0`` and
``z`` enter only through these, so ``eta_0`` is *fixed* (default 0.6 Pa s, Table 6.3
L1 / Table 6.4 Ref) and reported as such; ``z`` is fitted conditional on it.  Every
fitted parameter carries a standard error from the Jacobian (the covariance
``s^2 (J^T J)^-1`` inflated by :func:`ar1_inflation` for residuals correlated along
slip), and a status:

``fitted``
    identified: relative standard error at most :data:`IDENTIFIED_REL_SE` (for ``z``
    and ``S_0`` relative to ``max(|value|, 0.05)``);
``fixed``
    not fitted (given);
``at_bound``
    the fit ran into a bound (the value is a limit, not an estimate);
``not_identified``
    fitted, but the curve does not constrain it: its marginal standard error (which
    includes its correlation with the other fitted parameters) is large.

Model choice
------------
Per curve, by the Bayesian information criterion ``n ln(RSS/n) + k ln(n)`` of the
fits.  BL and Eyring are always fitted; Maxwell-Eyring only where Eyring cannot
describe the curve (section 6.2.3; :func:`eyring_misfit`: residual runs test, RMS
against the curve's own noise, parameters at bounds), and it is chosen only where its
``G'`` is identified and it beats Eyring by more than :data:`MAXWELL_MIN_BIC_GAIN`.
The reason is recorded with the numbers.  A Maxwell layer whose curve an Eyring layer
reproduces within the noise (Table 6.4 "Ex" at 80 km/h) is reported as Eyring, with
the Eyring-equivalent ``tau_0``.

Field curves
------------
Slips below :data:`MIN_SLIP_PCT` are left out by default (the force filter shapes the
start of a measured curve, see :func:`prepare_curve`).  A single field curve pins
``tau_0`` to some 15-30 %; :func:`fit_class` fits one rheology to all curves of a class
(the ``class/low`` row of ``rheology.csv``).

Speed
-----
Low-friction layers on the measuring wheel run in full film (``h_c / sigma`` of
order 100), where the load-sharing solve of ``model.mixed`` returns ``F_H = F_N``; the
inversion then evaluates the full-film model directly (:func:`ehl_cof`, checked
against ``model.mixed.mixed_friction`` with the thermal hooks in the tests), on a
curve binned to at most ``max_points`` slips.  ``method="mixed"`` runs the whole
mixed-lubrication model instead.  :func:`invert_many` fits the BL and Eyring models
of all curves in one batched Levenberg-Marquardt (:func:`batched_least_squares`),
one vectorised forward evaluation per trial for all curves; only Maxwell-Eyring fits
run per curve.

Units: SI inside; ``slip_pct`` (field creepage, per cent) and ``speed_kmh`` at the
edges; ``S_ep`` is reported in per cent of the slide-to-roll ratio (``s_ep_pct``,
as Table 6.2).
"""

from __future__ import annotations

import dataclasses
import math
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.optimize import least_squares

from trispec.model.contact import combined_radii, hertz_contact, reduced_modulus
from trispec.model.film import (
    ROELANDS_REFERENCE_PRESSURE,
    ROELANDS_VISCOSITY_INFINITY,
    central_film_thickness,
    roelands_pressure_viscosity_coefficient,
    roelands_viscosity,
    roelands_viscosity_thermal,
)
from trispec.model.mixed import (
    boundary_friction_force,
    mixed_friction,
    slide_to_roll_ratio,
    sum_velocity_from_train,
)
from trispec.model.thermal import (
    temperature_viscosity_coefficient,
    thermal_eyring_friction,
    thermal_film_reduction,
    thermal_load_parameter,
    thermal_reduction_factor,
)
from trispec.model.viscoelastic import shear_modulus_from_slope_pct

MODELS = ("bl", "eyring", "maxwell")
"""Rheological models of a layer."""

CHOICES = ("auto", *MODELS)
"""Values of the ``model`` argument of :func:`invert_curve`."""

DEFAULT_VISCOSITY = 0.6
"""Inlet viscosity ``eta_0`` fixed in the Eyring fits [Pa s] (Table 6.3 L1, 6.4 Ref)."""

DEFAULT_INLET_TEMPERATURE = 10.0
"""Ambient / inlet temperature of the layer [degC] (section 7.2.2: 'at 10 degC')."""

IDENTIFIED_REL_SE = 0.25
"""Largest relative standard error of a parameter still called identified [-]."""

MAXWELL_MIN_BIC_GAIN = 10.0
"""BIC improvement Maxwell-Eyring must make over Eyring to be chosen [-]."""

MAXWELL_MAX_SHEAR_MODULUS = 1e10
"""Above this ``G'`` [Pa] the layer behaves as Eyring on the measuring wheel."""

#: Bounds of the fitted parameters (in the fitted, possibly logarithmic, form).
BOUNDS = {
    "boundary_friction": (1e-3, 1.5),
    "log_elastic_plastic_slip": (math.log(1e-5), math.log(0.5)),
    "log_eyring_stress": (math.log(1e5), math.log(3e8)),
    "pressure_viscosity_index": (0.05, 1.5),
    "temperature_viscosity_index": (0.05, 6.0),
    "log_shear_modulus": (math.log(1e5), math.log(1e11)),
}


class RheologyError(ValueError):
    """A curve or an argument cannot be inverted (the message says what and why)."""


# --------------------------------------------------------------------------- contact


@dataclass(frozen=True)
class MeasuringContact:
    """Hertz contact of the measuring wheel on the rail (SI units).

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


def contact_from_radii(radius_x, radius_y, normal_load, modulus) -> MeasuringContact:
    """Measuring contact from combined radii [m], load [N] and ``E'`` [Pa] (App. E)."""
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
    normal_load=1200.0,
    *,
    wheel_diameter_m=0.100,
    wheel_profile_radius_m=0.050,
    rail_profile_radius_m=0.300,
    youngs_modulus_pa=2.1e11,
    poisson_ratio=0.3,
) -> MeasuringContact:
    """Contact of the measuring wheel on the rail from the calibration and ``F_z``.

    Parameters
    ----------
    calibration : trispec.ingest.calibration.Calibration, optional
        Supplies ``wheel_diameter_m``, ``wheel_profile_radius_m``,
        ``rail_profile_radius_m``, ``youngs_modulus_pa``, ``poisson_ratio``
        (then the keyword values are ignored).
    normal_load : float
        Measured ``F_z`` [N].
    wheel_diameter_m, wheel_profile_radius_m, rail_profile_radius_m : float
        Measuring wheel diameter, its crown radius across the rail and the rail head
        crown radius [m] (defaults: the thesis wheel, section 6.1.2 / Table 5.1 row 6).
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
    normal_load=77500.0,
    *,
    wheel_radius_m=0.475,
    wheel_profile_radius_m=np.inf,
    rail_profile_radius_m=0.300,
    youngs_modulus_pa=2.1e11,
    poisson_ratio=0.3,
):
    """Contact of a full-size train wheel on the rail (Table 5.1 row 1).

    Parameters
    ----------
    normal_load : float
        Wheel load [N] (Table 5.1 row 1: 77.5 kN for ``p_m`` ~ 750 MPa).
    wheel_radius_m, wheel_profile_radius_m : float
        Rolling radius ``R_wx`` and profile radius ``R_wy`` [m] (475 mm, flat).
    rail_profile_radius_m, youngs_modulus_pa, poisson_ratio : float
        As in :func:`measuring_contact`.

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

    def __post_init__(self):
        if self.model not in MODELS:
            raise RheologyError(
                f"Invalid value for the 'model' parameter. Allowed values are {MODELS}, "
                f"but got {self.model!r} instead."
            )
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

    def replace(self, **changes) -> "LayerRheology":
        """Return a copy with some fields changed."""
        return dataclasses.replace(self, **changes)

    @classmethod
    def from_parameter_set(cls, name_or_mapping, model=None, **overrides) -> "LayerRheology":
        """From a ``model.parameters.LAYERS`` set (e.g. ``"table_6_4_ref"``) or a mapping.

        ``model`` defaults to ``"bl"`` for sets with ``boundary_friction``, ``"maxwell"``
        for sets with ``shear_modulus`` and ``"eyring"`` otherwise.
        """
        from trispec.model.parameters import parameter_set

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


def _operating_points(slip_pct, speed_kmh):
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
    """
    sp = np.asarray(slip_pct, dtype=float)
    s = slide_to_roll_ratio(sp)
    return np.sign(sp) * boundary_friction_force(boundary_friction, 1.0, s, elastic_plastic_slip)


def _film(contact, vp, s, eta_i, z, ti, s0, heating):
    alpha = roelands_pressure_viscosity_coefficient(eta_i, z)
    h = central_film_thickness(
        contact.normal_load,
        vp,
        eta_i,
        alpha,
        contact.radius_x,
        contact.radius_y,
        contact.reduced_modulus,
    )
    if heating:
        q = thermal_load_parameter(temperature_viscosity_coefficient(eta_i, ti, s0), eta_i, vp)
        h = h * thermal_reduction_factor(q, s)
    return h


def ehl_friction_force(
    slip,
    sum_velocity,
    film_thickness,
    hydrodynamic_pressure,
    hydrodynamic_area,
    semi_axis_x,
    semi_axis_y,
    eyring_stress,
    viscosity_inlet,
    inlet_temperature,
    pressure_viscosity_index,
    temperature_viscosity_index,
    shear_modulus=np.inf,
    heating=True,
):
    """EHL friction force of an Eyring or Maxwell-Eyring layer, with heating [N].

    Parameters
    ----------
    slip, sum_velocity, film_thickness, hydrodynamic_pressure, hydrodynamic_area : array_like
        ``S`` [-], ``v+`` [m/s], ``h_c`` [m], ``P_H`` [Pa], ``A_H`` [m^2].
    semi_axis_x, semi_axis_y : array_like
        Hertz ``a``, ``b`` [m].
    eyring_stress, viscosity_inlet, inlet_temperature : array_like
        ``tau_0`` [Pa], ``eta_i`` [Pa s], ``T_i`` [degC].
    pressure_viscosity_index, temperature_viscosity_index : array_like
        Roelands ``z``, ``S_0`` [-].
    shear_modulus : array_like, default inf
        ``G'`` [Pa]; ``inf`` gives the Eyring layer of Eq. 3.25.
    heating : bool
        Solve the App. D temperature-friction coupling (else ``T_f = T_i``).

    Returns
    -------
    numpy.ndarray
        ``F_f,EHL`` [N].

    Notes
    -----
    :func:`trispec.model.thermal.thermal_eyring_friction` with its ``shear_modulus``
    (Eq. 3.22-3.25, 3.34-3.37; a finite ``G'``: Eq. 6.2, 6.14, 6.17 with the same
    App. D coupling).
    """
    return thermal_eyring_friction(
        slip,
        sum_velocity,
        film_thickness,
        hydrodynamic_pressure,
        hydrodynamic_area,
        semi_axis_x,
        semi_axis_y,
        eyring_stress,
        viscosity_inlet,
        inlet_temperature,
        pressure_viscosity_index,
        temperature_viscosity_index,
        isothermal=not heating,
        shear_modulus=shear_modulus,
    ).friction_force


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
    eyring_stress, viscosity, pressure_viscosity_index, temperature_viscosity_index,
    inlet_temperature, shear_modulus : array_like
        See :class:`LayerRheology`.
    heating : bool

    Returns
    -------
    numpy.ndarray
        ``f = F_f,EHL / F_N``.

    Notes
    -----
    Full film (``F_H = F_N``, ``P_H = p_m``, ``A_H = pi a b``; Eq. 3.15-3.19 with
    ``gamma_1 = 1``): Nijenbanning film (Eq. 3.4-3.10) at the inlet viscosity with the
    Roelands ``alpha`` (Eq. 3.3), the Pandey thermal reduction (Eq. 3.38-3.41), and
    :func:`ehl_friction_force`.  Equals ``model.mixed.mixed_friction`` with
    ``thermal_film_reduction`` and ``thermal_ehl_friction`` wherever the asperities
    carry nothing.
    """
    sp, s, vp = _operating_points(slip_pct, speed_kmh)
    h = _film(
        contact,
        vp,
        s,
        viscosity,
        pressure_viscosity_index,
        inlet_temperature,
        temperature_viscosity_index,
        heating,
    )
    f = ehl_friction_force(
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
        shear_modulus,
        heating,
    )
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
        A further ``film_reduction`` hook (e.g. starvation); the thermal reduction is
        applied first when ``rheology.heating``.

    Returns
    -------
    numpy.ndarray
        Signed COF.

    Notes
    -----
    BL layers (``f_C``, ``S_ep``) use the model with the low-viscosity defaults of the
    system; Eyring and Maxwell layers use Eq. 3.25 / 6.17 with the thermal hooks.
    """
    from trispec.model.parameters import tribo_system

    sp, s, vp = _operating_points(slip_pct, speed_kmh)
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
    if film_reduction is not None:
        hooks_red = (
            film_reduction if red is None else (lambda st, a=red, b=film_reduction: a(st) * b(st))
        )
    else:
        hooks_red = red

    def ehl(st):
        return ehl_friction_force(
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
            r.shear_modulus if r.model == "maxwell" else np.inf,
            r.heating,
        )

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
        Direct full-film / BL formulas (fast) or the whole mixed model
        (:func:`mixed_cof`).
    **kw
        Passed to :func:`mixed_cof`.

    Returns
    -------
    numpy.ndarray
        Signed COF.
    """
    if method == "mixed":
        return mixed_cof(rheology, slip_pct, speed_kmh, contact, **kw)
    if method != "full_film":
        raise RheologyError(
            "Invalid value for the 'method' parameter. Allowed values are 'full_film', "
            f"'mixed', but got {method!r} instead."
        )
    r = rheology
    if r.model == "bl":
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
    )


# --------------------------------------------------------------------------- data


@dataclass(frozen=True)
class PreparedCurve:
    """Traction-side points of a curve for fitting: binned medians.

    Attributes
    ----------
    slip_pct, cof : numpy.ndarray
        Bin medians (positive slip, COF with the traction sign) [%], [-].
    weight : numpy.ndarray
        ``sqrt(points in the bin)`` [-].
    n_raw : int
        Points of the side before binning.
    noise : float
        Robust standard deviation of the raw points about the curve [-]:
        ``1.4826 median|y_(i+1) - y_i| / sqrt(2)`` over the points sorted by slip
        (vibration noise and up/down hysteresis; insensitive to the curve's slope).
    """

    slip_pct: np.ndarray
    cof: np.ndarray
    weight: np.ndarray
    n_raw: int
    noise: float = float("nan")

    @property
    def expected_rms(self) -> float:
        """Weighted RMS residual of the bin medians that noise alone gives [-].

        ``noise sqrt((pi/2) n_bins / n_raw)`` (variance of a median, weights
        ``sqrt(count)``).
        """
        return float(self.noise * math.sqrt(0.5 * math.pi * self.slip_pct.size / self.n_raw))


MIN_SLIP_PCT = 0.3
"""Points below this slip are left out of the fits [%] (see :func:`prepare_curve`)."""


def prepare_curve(slip_pct, cof, side="traction", min_slip_pct=MIN_SLIP_PCT, max_points=60):
    """Select one side of a measured curve and bin it on slip.

    Parameters
    ----------
    slip_pct, cof : array_like
        The curve of the output contract (traction half then braking half) [%], [-].
    side : {"traction", "braking", "both"}
        Positive slips, negative slips (mirrored), or both mirrored onto positive.
    min_slip_pct : float
        Points closer to zero slip are left out [%].  Default 0.3 %: on field curves the
        first few tenths of a per cent are shaped by the force filter (101-sample
        Savitzky-Golay across the zero-slip start) and the zero offset of Fx; fitting
        them biased tau_0 by 20-60 % on simulated field cycles with standard errors of
        8-16 %, leaving them out gives estimates within 2 standard errors.
    max_points : int
        Bins (equal width in slip); a bin's value is the median of its points, which
        ignores single spikes.

    Returns
    -------
    PreparedCurve

    Raises
    ------
    RheologyError
        With fewer than 8 usable points.
    """
    sp = np.asarray(slip_pct, dtype=float)
    f = np.asarray(cof, dtype=float)
    if sp.shape != f.shape or sp.ndim != 1:
        raise RheologyError(
            f"slip_pct and cof must be 1-D of one length, got {sp.shape} and {f.shape}."
        )
    ok = np.isfinite(sp) & np.isfinite(f)
    if side == "traction":
        ok &= sp >= min_slip_pct
    elif side == "braking":
        ok &= sp <= -min_slip_pct
    elif side == "both":
        ok &= np.abs(sp) >= min_slip_pct
    else:
        raise RheologyError(
            "Invalid value for the 'side' parameter. Allowed values are "
            f"'traction', 'braking', 'both', but got {side!r} instead."
        )
    x = np.abs(sp[ok])
    y = np.sign(sp[ok]) * f[ok]
    if x.size < 8:
        raise RheologyError(f"Only {x.size} usable points on the {side} side (need 8).")
    edges = np.linspace(x.min(), x.max() * (1 + 1e-12), max_points + 1)
    idx = np.clip(np.searchsorted(edges, x, side="right") - 1, 0, max_points - 1)
    order = np.lexsort((y, idx))
    idx_s, y_s = idx[order], y[order]
    bins, start, counts = np.unique(idx_s, return_index=True, return_counts=True)
    # medians per bin without a Python loop: average of the two middle elements
    lo = start + (counts - 1) // 2
    hi = start + counts // 2
    ym = 0.5 * (y_s[lo] + y_s[hi])
    xs_sorted = np.lexsort((x, idx))
    x_by = x[xs_sorted]
    xm = 0.5 * (x_by[lo] + x_by[hi])
    ys = y[np.argsort(x, kind="stable")]
    noise = 1.4826 * float(np.median(np.abs(np.diff(ys)))) / math.sqrt(2.0)
    return PreparedCurve(
        slip_pct=xm, cof=ym, weight=np.sqrt(counts.astype(float)), n_raw=int(x.size), noise=noise
    )


# --------------------------------------------------------------------------- tangent


@dataclass(frozen=True)
class TangentResult:
    """Eyring stress and apparent viscosity by the tangent method (Eq. 4.1-4.4).

    Attributes
    ----------
    eyring_stress : float
        ``tau_0`` = slope of ``tau_H`` against ``ln(gammadot)`` at the inflection [Pa].
    apparent_viscosity : float
        ``eta = tau_0 / (2 gammadot_0)`` at the zero crossing ``gammadot_0`` [Pa s].
    log_rate_inflection : float
        ``ln(gammadot)`` of the point where the tangent is taken [ln(1/s)].
    inflection_inside : bool
        The slope maximum lies inside the data (an inflection), not at an end.
    """

    eyring_stress: float
    apparent_viscosity: float
    log_rate_inflection: float
    inflection_inside: bool


def shear_stress_and_rate(
    slip_pct,
    cof,
    speed_kmh,
    contact: MeasuringContact,
    viscosity=DEFAULT_VISCOSITY,
    pressure_viscosity_index=0.45,
):
    """``tau_H`` (Eq. 4.1) and the shear rate (Eq. 4.2) of a full-film curve.

    Parameters
    ----------
    slip_pct, cof : array_like
        Field creepage [%] (> 0) and COF [-].
    speed_kmh : float
        Train speed [km/h].
    contact : MeasuringContact
    viscosity, pressure_viscosity_index : float
        Inlet ``eta_0`` [Pa s] and Roelands ``z`` of the Nijenbanning film [-].

    Returns
    -------
    shear_stress, shear_rate : numpy.ndarray
        ``tau_H = f F_N / A`` [Pa] and ``S v+ / (2 h_c)`` [1/s].
    """
    sp, s, vp = _operating_points(slip_pct, speed_kmh)
    h = _film(contact, vp, s, viscosity, pressure_viscosity_index, 0.0, 1.0, False)
    return np.asarray(cof, dtype=float) * contact.normal_load / contact.area, s * vp / (2.0 * h)


def eyring_tangent(shear_stress, shear_rate, degree=4):
    """Tangent method of section 4.3.1.2 on ``tau_H`` against ``ln(gammadot)``.

    Parameters
    ----------
    shear_stress, shear_rate : array_like
        ``tau_H`` [Pa] and ``gammadot`` [1/s] (> 0), see :func:`shear_stress_and_rate`.
    degree : int
        Degree of the polynomial fitted in ``ln(gammadot)`` (the thesis: 4).

    Returns
    -------
    TangentResult

    Notes
    -----
    Eq. 4.3: the slope at the inflection (the maximum of the first derivative, from
    the polynomial's second derivative) is ``tau_0``.  Eq. 4.4 as printed lost its
    logarithm (thesis-notes): for large arguments ``tau = tau_0 asinh(eta gd/tau_0)
    ~ tau_0 ln(2 eta gd / tau_0)``, so the tangent of slope ``tau_0`` crosses
    ``tau = 0`` at ``ln(gd_0) = ln(tau_0 / (2 eta))``, i.e. ``eta = tau_0 / (2 gd_0)``.
    Where the data hold no inflection (an isothermal Eyring curve keeps rising in
    slope), the maximum slope is at the largest shear rate.
    """
    tau = np.asarray(shear_stress, dtype=float)
    gd = np.asarray(shear_rate, dtype=float)
    ok = np.isfinite(tau) & np.isfinite(gd) & (gd > 0)
    if ok.sum() < degree + 2:
        raise RheologyError(
            f"The tangent method needs at least {degree + 2} points with a "
            f"positive shear rate, got {int(ok.sum())}."
        )
    x = np.log(gd[ok])
    x0, xs = x.mean(), x.std() or 1.0
    p = np.polynomial.Polynomial.fit((x - x0) / xs, tau[ok], degree, domain=[-1, 1], window=[-1, 1])
    grid = np.linspace(((x.min() - x0) / xs), ((x.max() - x0) / xs), 2001)
    d1 = p.deriv(1)(grid) / xs
    k = int(np.argmax(d1))
    tau0 = float(d1[k])
    if not tau0 > 0:
        raise RheologyError(
            "The fitted shear stress does not rise with the shear rate: "
            "no Eyring behaviour to read (Eq. 4.3)."
        )
    xk = grid[k] * xs + x0
    ln_gd0 = xk - float(p(grid[k])) / tau0
    return TangentResult(
        eyring_stress=tau0,
        apparent_viscosity=tau0 / (2.0 * math.exp(ln_gd0)),
        log_rate_inflection=float(xk),
        inflection_inside=bool(0 < k < grid.size - 1),
    )


def z_from_apparent_viscosity(apparent_viscosity, mean_pressure, viscosity=DEFAULT_VISCOSITY):
    """Roelands ``z`` that makes ``eta(p_m)`` equal an apparent viscosity [-].

    Notes
    -----
    Eq. 3.3 solved for ``z``:
    ``z = ln(1 + ln(eta/eta_0) / ln(eta_0/eta_inf)) / ln(1 + p_m / p_r)``.
    """
    ratio = np.log(np.maximum(apparent_viscosity, viscosity * 1.0001) / viscosity)
    return np.log1p(ratio / np.log(viscosity / ROELANDS_VISCOSITY_INFINITY)) / np.log1p(
        mean_pressure / ROELANDS_REFERENCE_PRESSURE
    )


# --------------------------------------------------------------------------- fits


@dataclass
class InversionResult:
    """The rheology fitted to one curve with one model.

    Attributes
    ----------
    model : str
    rheology : LayerRheology or None
        ``None`` when the fit failed.
    values, errors : dict
        Reported parameters and their standard errors, in the output units
        (``f_c`` [-], ``s_ep_pct`` [%], ``eyring_stress_pa``, ``viscosity_pa_s``,
        ``pressure_viscosity_index``, ``temperature_viscosity_index``,
        ``shear_modulus_pa``, ``apparent_viscosity_pa_s``, ...).
    status : dict
        Per parameter: ``fitted``, ``fixed``, ``at_bound``, ``not_identified``.
    rms : float
        Weighted root-mean-square residual of COF [-].
    bic : float
        Bayesian information criterion of the fit.
    n_points : int
    converged : bool
    message : str
    reason : str
        Why this model was chosen (set by :func:`invert_curve`).
    """

    model: str
    rheology: LayerRheology | None
    values: dict = field(default_factory=dict)
    errors: dict = field(default_factory=dict)
    status: dict = field(default_factory=dict)
    rms: float = float("nan")
    bic: float = float("nan")
    n_points: int = 0
    converged: bool = False
    message: str = ""
    reason: str = ""
    alternatives: dict = field(default_factory=dict)
    residual: np.ndarray | None = field(default=None, repr=False)

    def to_dict(self) -> dict:
        """Flat, JSON-friendly record (``model``, the values, ``<name>_se``, statuses)."""
        d = {"model": self.model}
        for k, v in self.values.items():
            d[k] = _num(v)
            if k in self.errors:
                d[f"{k}_se"] = _num(self.errors[k])
        d["status"] = dict(self.status)
        d.update(
            rms=_num(self.rms),
            bic=_num(self.bic),
            n_points=int(self.n_points),
            converged=bool(self.converged),
            reason=self.reason,
            message=self.message,
        )
        if self.alternatives:
            d["alternatives"] = {
                k: {"rms": _num(v[0]), "bic": _num(v[1])} for k, v in self.alternatives.items()
            }
        return d


def _num(v):
    v = float(v)
    return v if math.isfinite(v) else None


def _lsq(fun, x0, lower, upper, names):
    """Least squares with bounds; returns x, covariance, result."""
    x0 = np.clip(
        np.asarray(x0, float), lower + 1e-9 * (upper - lower), upper - 1e-9 * (upper - lower)
    )
    res = least_squares(
        fun,
        x0,
        bounds=(lower, upper),
        method="trf",
        x_scale="jac",
        xtol=1e-10,
        ftol=1e-10,
        gtol=1e-10,
        max_nfev=200,
    )
    n, k = res.fun.size, x0.size
    dof = max(n - k, 1)
    s2 = float(res.fun @ res.fun) / dof
    j = res.jac
    cov = np.linalg.pinv(j.T @ j) * s2
    return res.x, cov, res


def ar1_inflation(residual) -> float:
    """Variance factor ``(1 + rho) / (1 - rho)`` for residuals correlated along slip [-].

    ``rho`` is the lag-1 autocorrelation of the residuals (clipped to [0, 0.9]): the
    force filter and the vibration noise make neighbouring bins of a field curve
    share their errors, which the least-squares covariance ignores.
    """
    r = np.asarray(residual, dtype=float)
    r = r - r.mean()
    den = float(r @ r)
    if r.size < 4 or den <= 0:
        return 1.0
    rho = float(np.clip((r[1:] @ r[:-1]) / den, 0.0, 0.9))
    return (1.0 + rho) / (1.0 - rho)


def _statuses(x, cov, lower, upper, names, rel_scale):
    """Return the identifiability status and SE of each fitted parameter."""
    se = np.sqrt(np.maximum(np.diag(cov), 0.0))
    out = {}
    span = upper - lower
    for i, nm in enumerate(names):
        if min(x[i] - lower[i], upper[i] - x[i]) < 1e-4 * span[i]:
            out[nm] = "at_bound"
            continue
        if not se[i] / rel_scale[i] <= IDENTIFIED_REL_SE:
            out[nm] = "not_identified"
        else:
            out[nm] = "fitted"
    return out, se


def _bic(rss, n, k):
    return float(n * math.log(max(rss, 1e-300) / n) + k * math.log(n))


def fit_bl(curve: PreparedCurve) -> InversionResult:
    """Fit ``f_C`` and ``S_ep`` of Eq. 3.29 (BL) to a prepared curve.

    Parameters
    ----------
    curve : PreparedCurve

    Returns
    -------
    InversionResult
        ``values``: ``f_c`` [-], ``s_ep_pct`` [%] (of the slide-to-roll ratio).

    Notes
    -----
    Section 6.2.1 / Table 6.2; standard errors from the Jacobian (``ln S_ep`` is
    fitted, its error propagated).
    """
    x, y, w = curve.slip_pct, curve.cof, curve.weight
    names = ["boundary_friction", "log_elastic_plastic_slip"]
    lower = np.array([BOUNDS[n][0] for n in names])
    upper = np.array([BOUNDS[n][1] for n in names])
    # start: plateau from the top points, S_ep from the point at half of it
    x0 = _bl_start(curve)

    def fun(p):
        return w * (bl_cof(x, p[0], math.exp(p[1])) - y)

    xb, cov, res = _lsq(fun, x0, lower, upper, names)
    return _bl_result(xb, cov, res.fun, w, bool(res.success), str(res.message))


BL_NAMES = ("boundary_friction", "log_elastic_plastic_slip")
EYRING_NAMES = ("log_eyring_stress", "pressure_viscosity_index", "temperature_viscosity_index")


def _bl_start(curve):
    s = slide_to_roll_ratio(curve.slip_pct)
    fc0 = max(float(np.quantile(curve.cof, 0.9)), 2e-3)
    half = s[np.argmin(np.abs(curve.cof - 0.5 * fc0))]
    return [fc0, math.log(max(half, 1e-4))]


def _bl_result(xb, cov, wres, w, converged, message):
    names = list(BL_NAMES)
    lower = np.array([BOUNDS[n][0] for n in names])
    upper = np.array([BOUNDS[n][1] for n in names])
    cov = cov * ar1_inflation(wres / w)
    st, se = _statuses(xb, cov, lower, upper, names, np.array([xb[0], 1.0]))
    sep = math.exp(xb[1])
    rss = float(np.sum(wres**2) / np.mean(w**2))
    rr = LayerRheology("bl", boundary_friction=float(xb[0]), elastic_plastic_slip=sep)
    return InversionResult(
        model="bl",
        rheology=rr,
        values={"f_c": float(xb[0]), "s_ep_pct": 100.0 * sep},
        errors={"f_c": float(se[0]), "s_ep_pct": 100.0 * sep * float(se[1])},
        status={"f_c": st["boundary_friction"], "s_ep_pct": st["log_elastic_plastic_slip"]},
        rms=_rms(wres, w),
        bic=_bic(rss, w.size, 2),
        n_points=int(w.size),
        converged=converged,
        message=message,
        residual=wres / w,
    )


def _rms(wres, w):
    return float(np.sqrt(np.sum(wres**2) / np.sum(w**2)))


def _ehl_start(curve, speed_kmh, contact, viscosity):
    tau, gd = shear_stress_and_rate(curve.slip_pct, curve.cof, speed_kmh, contact, viscosity)
    try:
        t = eyring_tangent(tau, gd)
        tau0 = t.eyring_stress
        z0 = float(
            z_from_apparent_viscosity(t.apparent_viscosity, contact.mean_pressure, viscosity)
        )
    except RheologyError:
        tau0, z0, t = float(np.max(tau)) / 3.0, 0.45, None
    return t, tau0, z0


def fit_eyring(
    curve: PreparedCurve,
    speed_kmh,
    contact: MeasuringContact,
    *,
    viscosity=DEFAULT_VISCOSITY,
    inlet_temperature=DEFAULT_INLET_TEMPERATURE,
    heating=True,
    shear_modulus=False,
    start=None,
) -> InversionResult:
    """Least-squares inversion of the full-film Eyring (or Maxwell-Eyring) model.

    Parameters
    ----------
    curve : PreparedCurve
    speed_kmh : float
        Train speed [km/h].
    contact : MeasuringContact
    viscosity : float
        Inlet ``eta_0`` [Pa s], *fixed* (see the module docstring).
    inlet_temperature : float
        ``T_i`` [degC].
    heating : bool
        With frictional heating (fits ``S_0``) or isothermal.
    shear_modulus : bool
        Also fit ``G'`` (Maxwell-Eyring, section 6.2.3), started from App. J.
    start : LayerRheology, optional
        Starting values (else the tangent method, Eq. 4.3-4.4).

    Returns
    -------
    InversionResult
        ``values``: ``eyring_stress_pa``, ``viscosity_pa_s`` (fixed),
        ``pressure_viscosity_index``, ``temperature_viscosity_index`` (with heating),
        ``shear_modulus_pa`` and ``shear_modulus_app_j_pa`` (Maxwell),
        ``apparent_viscosity_pa_s`` (``eta(p_m)`` at ``T_i``, Eq. 3.3),
        ``tangent_eyring_stress_pa``, ``tangent_viscosity_pa_s`` (Eq. 4.3-4.4),
        ``inlet_temperature_c`` (fixed).
    """
    x, y, w = curve.slip_pct, curve.cof, curve.weight
    tangent, tau0, z0 = _ehl_start(curve, speed_kmh, contact, viscosity)
    tau0_t, z0_t = tau0, z0
    if start is not None and start.model != "bl":
        tau0, z0 = start.eyring_stress, start.pressure_viscosity_index
        s00 = start.temperature_viscosity_index
    else:
        s00 = 1.5
    names = ["log_eyring_stress", "pressure_viscosity_index"]
    x0 = [math.log(max(tau0, 1.1e5)), float(np.clip(z0, 0.1, 1.4))]
    if heating:
        names.append("temperature_viscosity_index")
        x0.append(float(np.clip(s00 if np.isfinite(s00) else 1.5, 0.1, 5.0)))
    g_app_j = float("nan")
    if shear_modulus:
        names.append("log_shear_modulus")
        g_app_j = _app_j_shear_modulus(curve, speed_kmh, contact, viscosity, x0[1])
        g0 = g_app_j * 3.0 * math.pi / 4.0 if np.isfinite(g_app_j) and g_app_j > 0 else 1e8
        if start is not None and start.model == "maxwell" and np.isfinite(start.shear_modulus):
            g0 = start.shear_modulus
        x0.append(math.log(float(np.clip(g0, 2e5, 5e10))))
    lower = np.array([BOUNDS[n][0] for n in names])
    upper = np.array([BOUNDS[n][1] for n in names])

    def unpack(p):
        tau_ = math.exp(p[0])
        z_ = p[1]
        s0_ = p[2] if heating else 1.0
        g_ = math.exp(p[-1]) if shear_modulus else np.inf
        return tau_, z_, s0_, g_

    def fun(p):
        tau_, z_, s0_, g_ = unpack(p)
        f = ehl_cof(x, speed_kmh, contact, tau_, viscosity, z_, s0_, inlet_temperature, g_, heating)
        return w * (f - y)

    model = "maxwell" if shear_modulus else "eyring"
    starts = [x0]
    if shear_modulus:
        # Maxwell fits have local minima towards G' -> inf (the Eyring curve with a larger
        # tau_0): start also from the tangent values and a softer layer, keep the best.
        xt = [math.log(max(tau0_t, 1.1e5)), float(np.clip(z0_t, 0.1, 1.4))]
        if heating:
            xt.append(1.5)
        starts += [[*xt, x0[-1]], [*xt, x0[-1] - math.log(4.0)]]
    best = None
    for xs in starts:
        try:
            out = _lsq(fun, xs, lower, upper, names)
        except (ValueError, ArithmeticError) as exc:  # model refused the trial point
            err = exc
            continue
        if best is None or out[2].cost < best[2].cost:
            best = out
    if best is None:
        return InversionResult(
            model=model, rheology=None, message=f"fit failed: {err}", n_points=int(x.size)
        )
    xb, cov, res = best
    return _ehl_result(
        model,
        names,
        xb,
        cov,
        lower,
        upper,
        res.fun,
        w,
        contact,
        viscosity,
        inlet_temperature,
        heating,
        shear_modulus,
        tangent,
        g_app_j,
        bool(res.success),
        str(res.message),
    )


def _ehl_result(
    model,
    names,
    xb,
    cov,
    lower,
    upper,
    wres,
    w,
    contact,
    viscosity,
    inlet_temperature,
    heating,
    shear_modulus,
    tangent,
    g_app_j,
    converged,
    message,
):
    """InversionResult of an Eyring / Maxwell-Eyring fit (shared by single and batch)."""
    rel = np.array(
        [1.0 if n.startswith("log_") else max(abs(v), 0.05) for n, v in zip(names, xb, strict=True)]
    )
    cov = cov * ar1_inflation(wres / w)
    st, se = _statuses(xb, cov, lower, upper, names, rel)
    tau_ = math.exp(xb[0])
    z_ = float(xb[1])
    s0_ = float(xb[2]) if heating else 1.0
    g_ = math.exp(xb[-1]) if shear_modulus else np.inf
    p_m = float(contact.mean_pressure)
    rr = LayerRheology(
        model,
        eyring_stress=tau_,
        viscosity=viscosity,
        pressure_viscosity_index=z_,
        temperature_viscosity_index=s0_ if heating else float("nan"),
        shear_modulus=float(g_),
        inlet_temperature=inlet_temperature,
        heating=heating,
    )
    eta_app = float(roelands_viscosity(p_m, viscosity, z_))
    # d ln(eta_app)/dz for the propagated error
    dlneta_dz = (
        math.log(viscosity / ROELANDS_VISCOSITY_INFINITY)
        * (1 + p_m / ROELANDS_REFERENCE_PRESSURE) ** z_
        * math.log1p(p_m / ROELANDS_REFERENCE_PRESSURE)
    )
    values = {"eyring_stress_pa": tau_, "viscosity_pa_s": viscosity, "pressure_viscosity_index": z_}
    errors = {"eyring_stress_pa": tau_ * float(se[0]), "pressure_viscosity_index": float(se[1])}
    status = {
        "eyring_stress_pa": st["log_eyring_stress"],
        "viscosity_pa_s": "fixed",
        "pressure_viscosity_index": st["pressure_viscosity_index"],
    }
    if heating:
        values["temperature_viscosity_index"] = s0_
        errors["temperature_viscosity_index"] = float(se[2])
        status["temperature_viscosity_index"] = st["temperature_viscosity_index"]
    if shear_modulus:
        values["shear_modulus_pa"] = float(g_)
        errors["shear_modulus_pa"] = float(g_) * float(se[-1])
        status["shear_modulus_pa"] = st["log_shear_modulus"]
        if g_ > MAXWELL_MAX_SHEAR_MODULUS and status["shear_modulus_pa"] == "fitted":
            status["shear_modulus_pa"] = "not_identified"
        values["shear_modulus_app_j_pa"] = g_app_j
        status["shear_modulus_app_j_pa"] = "estimate"
    values["apparent_viscosity_pa_s"] = eta_app
    errors["apparent_viscosity_pa_s"] = eta_app * dlneta_dz * float(se[1])
    # derived from z: at a bound with it, else judged by its own relative error
    if st["pressure_viscosity_index"] == "at_bound":
        status["apparent_viscosity_pa_s"] = "at_bound"
    elif errors["apparent_viscosity_pa_s"] <= IDENTIFIED_REL_SE * eta_app:
        status["apparent_viscosity_pa_s"] = "fitted"
    else:
        status["apparent_viscosity_pa_s"] = "not_identified"
    values["inlet_temperature_c"] = float(inlet_temperature)
    status["inlet_temperature_c"] = "fixed"
    if tangent is not None:
        values["tangent_eyring_stress_pa"] = tangent.eyring_stress
        values["tangent_viscosity_pa_s"] = tangent.apparent_viscosity
        status["tangent_eyring_stress_pa"] = status["tangent_viscosity_pa_s"] = "estimate"
    rss = float(np.sum(wres**2) / np.mean(w**2))
    return InversionResult(
        model=model,
        rheology=rr,
        values=values,
        errors=errors,
        status=status,
        rms=_rms(wres, w),
        bic=_bic(rss, w.size, len(names)),
        n_points=int(w.size),
        converged=converged,
        message=message,
        residual=wres / w,
    )


def initial_slope_per_pct(curve: PreparedCurve, max_slip_pct=None):
    """Slope of the COF at zero slip [1/%]: least-squares line through the origin.

    Uses the points below ``max_slip_pct`` (default: the first quarter of the rise to
    the maximum, at least 3 points).
    """
    x, y = curve.slip_pct, curve.cof
    if max_slip_pct is None:
        k = int(np.argmax(y))
        cut = 0.25 * y[k]
        sel = np.nonzero(y <= cut)[0]
        sel = sel[sel < max(k, 1)]
        if sel.size < 3:
            sel = np.arange(min(3, x.size))
    else:
        sel = np.nonzero(x <= max_slip_pct)[0]
    return float(np.sum(x[sel] * y[sel]) / np.sum(x[sel] ** 2))


def _app_j_shear_modulus(curve, speed_kmh, contact, viscosity, z):
    """App. J ``G'`` (Eq. J.4) from the initial slope and the Nijenbanning film."""
    slope = initial_slope_per_pct(curve)
    alpha = roelands_pressure_viscosity_coefficient(viscosity, z)
    h = central_film_thickness(
        contact.normal_load,
        2.0 * speed_kmh / 3.6,
        viscosity,
        alpha,
        contact.radius_x,
        contact.radius_y,
        contact.reduced_modulus,
    )
    return float(shear_modulus_from_slope_pct(slope, contact.mean_pressure, h, contact.semi_axis_x))


def invert_curve(
    slip_pct,
    cof,
    *,
    model="auto",
    speed_kmh=80.0,
    normal_load=1200.0,
    calibration=None,
    contact=None,
    viscosity=DEFAULT_VISCOSITY,
    inlet_temperature=DEFAULT_INLET_TEMPERATURE,
    heating=True,
    side="traction",
    min_slip_pct=MIN_SLIP_PCT,
    max_points=60,
) -> InversionResult:
    """Rheology of the layer from one measured traction curve.

    Parameters
    ----------
    slip_pct, cof : array_like
        The curve (output-contract TSV columns) [%], [-].
    model : {"auto", "bl", "eyring", "maxwell"}
        Model to fit; ``auto`` fits all three and chooses (module docstring).
    speed_kmh : float
        Train speed [km/h].
    normal_load : float
        ``F_z`` [N] (ignored when ``contact`` is given).
    calibration : Calibration, optional
        Measuring wheel and rail geometry (default: the thesis wheel).
    contact : MeasuringContact, optional
    viscosity, inlet_temperature, heating
        See :func:`fit_eyring`.
    side, min_slip_pct, max_points
        See :func:`prepare_curve`.

    Returns
    -------
    InversionResult
        With ``reason`` saying why the model was chosen and ``alternatives`` the
        ``(rms, bic)`` of the other fits.
    """
    if model not in CHOICES:
        raise RheologyError(
            f"Invalid value for the 'model' parameter. Allowed values are "
            f"{', '.join(CHOICES)}, but got {model!r} instead."
        )
    if contact is None:
        contact = measuring_contact(calibration, normal_load)
    curve = prepare_curve(
        slip_pct, cof, side=side, min_slip_pct=min_slip_pct, max_points=max_points
    )
    kw = dict(viscosity=viscosity, inlet_temperature=inlet_temperature, heating=heating)
    if model == "bl":
        r = fit_bl(curve)
        r.reason = "requested"
        return r
    if model == "eyring":
        r = fit_eyring(curve, speed_kmh, contact, **kw)
        r.reason = "requested"
        return r
    if model == "maxwell":
        e = fit_eyring(curve, speed_kmh, contact, **kw)
        r = fit_eyring(curve, speed_kmh, contact, shear_modulus=True, start=e.rheology, **kw)
        r.reason = "requested"
        return r
    fits = {"bl": fit_bl(curve)}
    fits["eyring"] = fit_eyring(curve, speed_kmh, contact, **kw)
    return _auto(
        curve,
        fits,
        lambda: fit_eyring(
            curve, speed_kmh, contact, shear_modulus=True, start=fits["eyring"].rheology, **kw
        ),
    )


def runs_z(residual) -> float:
    """Wald-Wolfowitz runs statistic of the residual signs along slip [-].

    ``z = (R - E[R]) / sd(R)``; a systematic misfit leaves long runs of one sign
    (``z`` well below 0), noise gives ``z ~ N(0, 1)``.
    """
    r = np.asarray(residual, dtype=float)
    sg = np.sign(r[r != 0])
    n1, n2 = int(np.sum(sg > 0)), int(np.sum(sg < 0))
    n = n1 + n2
    if n1 == 0 or n2 == 0 or n < 3:
        return -np.inf if n >= 3 else 0.0
    runs = 1 + int(np.sum(sg[1:] != sg[:-1]))
    mean = 2.0 * n1 * n2 / n + 1.0
    var = 2.0 * n1 * n2 * (2.0 * n1 * n2 - n) / (n * n * (n - 1.0))
    return float((runs - mean) / math.sqrt(var)) if var > 0 else 0.0


#: An Eyring fit "cannot describe" a curve when its residual runs z is below this ...
MISFIT_RUNS_Z = -2.0
#: ... or its RMS exceeds this many times what the curve's noise gives.
MISFIT_RMS_RATIO = 1.3


def eyring_misfit(curve: PreparedCurve, eyring: InversionResult) -> tuple[bool, str]:
    """Tell whether the Eyring fit fails to describe the curve (section 6.2.3), and why.

    Maxwell-Eyring is tried only for such curves: systematic residuals (runs test,
    :data:`MISFIT_RUNS_Z`), an RMS above :data:`MISFIT_RMS_RATIO` times the one the
    curve's own noise explains, or an Eyring parameter at its bound.
    """
    if eyring.rheology is None or eyring.residual is None:
        return True, "eyring fit failed"
    z = runs_z(eyring.residual)
    exp = curve.expected_rms
    ratio = eyring.rms / exp if exp > 0 else np.inf
    bound = sorted(k for k, v in eyring.status.items() if v == "at_bound")
    bad = (z < MISFIT_RUNS_Z) or (ratio > MISFIT_RMS_RATIO) or bool(bound)
    extra = f", at bound: {', '.join(bound)}" if bound else ""
    return bad, f"eyring residual runs z {z:.1f}, rms/noise {ratio:.2f}{extra}"


def _auto(curve, fits, try_maxwell):
    """Finish an automatic choice given BL and Eyring fits and a Maxwell fitter."""
    bad, why = eyring_misfit(curve, fits["eyring"])
    if bad:
        fits["maxwell"] = try_maxwell()
        note = f"; {why}: maxwell tried"
    else:
        note = f"; {why}: eyring describes the curve, maxwell not tried"
    r = choose_model(fits)
    r.reason += note
    return r


def choose_model(fits: dict) -> InversionResult:
    """Pick the model of a curve from its fits by BIC (module docstring), with the reason."""
    ok = {k: v for k, v in fits.items() if v.rheology is not None and np.isfinite(v.bic)}
    if not ok:
        r = fits.get("bl") or next(iter(fits.values()))
        r.reason = "no model could be fitted"
        return r
    bics = ", ".join(f"{k} {v.bic:.1f}" for k, v in ok.items())
    cand = dict(ok)
    note = ""
    mx = cand.get("maxwell")
    if mx is not None:
        g_ok = mx.status.get("shear_modulus_pa") == "fitted"
        ey = cand.get("eyring")
        gain = (ey.bic - mx.bic) if ey is not None else np.inf
        if not g_ok:
            note = f"; maxwell dropped: G' {mx.status.get('shear_modulus_pa')}"
            cand.pop("maxwell")
        elif gain < MAXWELL_MIN_BIC_GAIN:
            note = f"; maxwell dropped: BIC gain over eyring {gain:.1f} < {MAXWELL_MIN_BIC_GAIN:g}"
            cand.pop("maxwell")
    best = min(cand, key=lambda k: cand[k].bic)
    r = cand[best]
    r.reason = f"lowest BIC ({bics}){note}"
    r.alternatives = {k: (v.rms, v.bic) for k, v in fits.items() if k != best}
    return r


def batched_least_squares(residual, x0, lower, upper, max_iter=100, ftol=1e-10, xtol=1e-10):
    """Levenberg-Marquardt for many independent small problems at once, within bounds.

    Parameters
    ----------
    residual : callable
        ``residual(X, idx) -> R``: weighted residuals ``(len(idx), n)`` of the problems
        ``idx`` at parameters ``X`` ``(len(idx), p)``; one vectorised call per trial.
    x0 : numpy.ndarray
        ``(K, p)`` starting values.
    lower, upper : numpy.ndarray
        ``(p,)`` bounds (steps are projected onto them).
    max_iter : int
        Iterations (each: ``p`` Jacobian evaluations and one trial, on the problems
        still active).
    ftol, xtol : float
        Relative cost decrease and relative step below which a problem stops.

    Returns
    -------
    x : numpy.ndarray
        ``(K, p)`` solutions.
    jac : numpy.ndarray
        ``(K, n, p)`` forward-difference Jacobian at the solutions.
    res : numpy.ndarray
        ``(K, n)`` residuals at the solutions.
    converged : numpy.ndarray
        ``(K,)`` bool.

    Notes
    -----
    Marquardt's scaling (``A + lambda diag(A)``), ``lambda`` divided by 3 on success
    and multiplied by 4 on failure; a problem stops when its accepted step changes the
    cost or the parameters by less than the tolerances, or ``lambda > 1e10``.
    """
    lower = np.asarray(lower, float)
    upper = np.asarray(upper, float)
    span = upper - lower
    x = np.clip(np.asarray(x0, float), lower + 1e-9 * span, upper - 1e-9 * span)
    k_all, p = x.shape
    every = np.arange(k_all)
    r = residual(x, every)
    cost = np.sum(r**2, axis=1)
    lam = np.full(k_all, 1e-3)
    active = np.isfinite(cost)
    conv = np.zeros(k_all, bool)

    def jac(xa, idx, ra):
        j = np.empty(ra.shape + (p,))
        for c in range(p):  # p <= 4 parameter columns, each one vectorised call
            h = 1e-7 * np.maximum(np.abs(xa[:, c]), 1.0)
            up = xa[:, c] + h > upper[c]
            h = np.where(up, -h, h)
            xh = xa.copy()
            xh[:, c] += h
            j[..., c] = (residual(xh, idx) - ra) / h[:, None]
        return j

    for _ in range(max_iter):
        idx = np.nonzero(active)[0]
        if idx.size == 0:
            break
        xa, ra = x[idx], r[idx]
        j = jac(xa, idx, ra)
        a = np.einsum("knp,knq->kpq", j, j)
        g = np.einsum("knp,kn->kp", j, ra)
        d = np.einsum("kpp->kp", a)
        d = np.maximum(d, 1e-12 * np.max(d, axis=1, keepdims=True) + 1e-300)
        m = a + lam[idx, None, None] * (d[:, :, None] * np.eye(p))
        step = np.linalg.solve(m, -g[..., None])[..., 0]
        xn = np.clip(xa + step, lower, upper)
        rn = residual(xn, idx)
        cn = np.sum(rn**2, axis=1)
        ok = np.isfinite(cn) & (cn < cost[idx])
        small = (np.abs(cost[idx] - cn) <= ftol * cost[idx]) | np.all(
            np.abs(xn - xa) <= xtol * (1.0 + np.abs(xa)), axis=1
        )
        acc = idx[ok]
        x[acc], r[acc], cost[acc] = xn[ok], rn[ok], cn[ok]
        lam[acc] /= 3.0
        lam[idx[~ok]] *= 4.0
        stop = (ok & small) | (lam[idx] > 1e10) | (~ok & small)
        conv[idx[stop & (lam[idx] <= 1e10)]] = True
        active[idx[stop]] = False
    return x, jac(x, every, r), r, conv


def _covariances(jac, res, w_mask):
    """Per-problem ``s^2 pinv(J^T J)`` with ``s^2 = RSS / (n - p)``."""
    n = np.sum(w_mask, axis=1)
    p = jac.shape[-1]
    s2 = np.sum(res**2, axis=1) / np.maximum(n - p, 1)
    return np.linalg.pinv(np.einsum("knp,knq->kpq", jac, jac)) * s2[:, None, None]


def _pad(curves):
    """Stack prepared curves (padding repeats the last bin with weight 0)."""
    n = max(c.slip_pct.size for c in curves)
    k = len(curves)
    x, y, w = np.empty((k, n)), np.empty((k, n)), np.zeros((k, n))
    for i, c in enumerate(curves):  # one copy per curve, no per-point work
        m = c.slip_pct.size
        x[i, :m], y[i, :m], w[i, :m] = c.slip_pct, c.cof, c.weight
        x[i, m:], y[i, m:] = c.slip_pct[-1], c.cof[-1]
    return x, y, w


def _contact_batch(contacts):
    """Stack contacts into one MeasuringContact of ``(K, 1)`` arrays (for ehl_cof)."""
    f = {
        fld.name: np.array([[getattr(c, fld.name)] for c in contacts], dtype=float)
        for fld in dataclasses.fields(MeasuringContact)
    }
    return MeasuringContact(**f)


def _contact_rows(cb, idx):
    return MeasuringContact(**{k: v[idx] for k, v in dataclasses.asdict(cb).items()})


def fit_bl_batch(curves) -> list:
    """:func:`fit_bl` for many prepared curves in one batched Levenberg-Marquardt."""
    x, y, w = _pad(curves)
    lower = np.array([BOUNDS[n][0] for n in BL_NAMES])
    upper = np.array([BOUNDS[n][1] for n in BL_NAMES])
    x0 = np.array([_bl_start(c) for c in curves])

    def resid(p, idx):
        return w[idx] * (bl_cof(x[idx], p[:, :1], np.exp(p[:, 1:2])) - y[idx])

    xb, j, r, conv = batched_least_squares(resid, x0, lower, upper)
    cov = _covariances(j, r, w > 0)
    out = []
    for i, c in enumerate(curves):
        m = c.slip_pct.size
        out.append(
            _bl_result(
                xb[i], cov[i], r[i, :m], w[i, :m], bool(conv[i]), "batched Levenberg-Marquardt"
            )
        )
    return out


def fit_eyring_batch(
    curves,
    speed_kmh,
    contacts,
    *,
    viscosity=DEFAULT_VISCOSITY,
    inlet_temperature=DEFAULT_INLET_TEMPERATURE,
) -> list:
    """:func:`fit_eyring` (with heating) for many prepared curves at once.

    Parameters
    ----------
    curves : list of PreparedCurve
    speed_kmh : array_like
        Train speed per curve [km/h].
    contacts : list of MeasuringContact
        Per curve (its load).
    viscosity, inlet_temperature : float
        As :func:`fit_eyring` (the same for all curves).

    Returns
    -------
    list of InversionResult

    Notes
    -----
    One forward evaluation covers all curves (parameters ``(K, 1)`` against the bins
    ``(K, n)``), so the cost per iteration is that of one long vectorised curve.
    """
    k = len(curves)
    x, y, w = _pad(curves)
    v = np.asarray(speed_kmh, float).reshape(k, 1)
    cb = _contact_batch(contacts)
    lower = np.array([BOUNDS[n][0] for n in EYRING_NAMES])
    upper = np.array([BOUNDS[n][1] for n in EYRING_NAMES])
    starts, tangents = [], []
    for c, vi, ci in zip(curves, v[:, 0], contacts, strict=True):
        t, tau0, z0 = _ehl_start(c, vi, ci, viscosity)
        tangents.append(t)
        starts.append([math.log(max(tau0, 1.1e5)), float(np.clip(z0, 0.1, 1.4)), 1.5])

    def resid(p, idx):
        f = ehl_cof(
            x[idx],
            v[idx],
            _contact_rows(cb, idx),
            np.exp(p[:, :1]),
            viscosity,
            p[:, 1:2],
            p[:, 2:3],
            inlet_temperature,
        )
        return w[idx] * (f - y[idx])

    xb, j, r, conv = batched_least_squares(resid, np.array(starts), lower, upper)
    cov = _covariances(j, r, w > 0)
    out = []
    for i, c in enumerate(curves):
        m = c.slip_pct.size
        out.append(
            _ehl_result(
                "eyring",
                list(EYRING_NAMES),
                xb[i],
                cov[i],
                lower,
                upper,
                r[i, :m],
                w[i, :m],
                contacts[i],
                viscosity,
                inlet_temperature,
                True,
                False,
                tangents[i],
                float("nan"),
                bool(conv[i]),
                "batched Levenberg-Marquardt",
            )
        )
    return out


def invert_many(
    curves,
    *,
    speed_kmh,
    normal_load,
    model="auto",
    calibration=None,
    viscosity=DEFAULT_VISCOSITY,
    inlet_temperature=DEFAULT_INLET_TEMPERATURE,
    side="traction",
    min_slip_pct=MIN_SLIP_PCT,
    max_points=60,
    mapper=None,
) -> list:
    """Invert many curves; one :class:`InversionResult` per curve, in order.

    Parameters
    ----------
    curves : iterable of (slip_pct, cof)
    speed_kmh, normal_load : float or array_like
        Per curve (broadcast) [km/h], [N].
    model : {"auto", "bl", "eyring", "maxwell"}
        As :func:`invert_curve` (with heating).
    calibration : Calibration, optional
    viscosity, inlet_temperature, side, min_slip_pct, max_points
        As :func:`invert_curve`.
    mapper : callable, optional
        ``mapper(func, tasks) -> results in order``, like the builtin ``map``
        (default) or ``concurrent.futures.Executor.map``: runs the per-curve step
        (the model choice and the Maxwell-Eyring fits, about a second a curve) on
        other processes or machines.  ``func`` is a module-level function and the
        tasks pickle.

    Returns
    -------
    list of InversionResult
        Curves that cannot be prepared get ``model = "none"`` and the reason.

    Notes
    -----
    BL and Eyring fits run batched over all curves (:func:`fit_bl_batch`,
    :func:`fit_eyring_batch`); Maxwell-Eyring fits (costlier, App. H field inside the
    heating fixed point) run per curve and, under ``auto``, only for the curves
    Eyring cannot describe (:func:`eyring_misfit`).
    """
    if model not in CHOICES:
        raise RheologyError(
            f"Invalid value for the 'model' parameter. Allowed values are "
            f"{', '.join(CHOICES)}, but got {model!r} instead."
        )
    curves = list(curves)
    n = len(curves)
    v = np.broadcast_to(np.asarray(speed_kmh, float), (n,))
    fn = np.broadcast_to(np.asarray(normal_load, float), (n,))
    base = measuring_contact(calibration, 1200.0)
    cache = {}
    out: list = [None] * n
    prepared, keep, contacts = [], [], []
    for i, ((sp, f), vi, fi) in enumerate(zip(curves, v, fn, strict=True)):
        if not (np.isfinite(vi) and vi > 0 and np.isfinite(fi) and fi > 0):
            out[i] = InversionResult(
                model="none",
                rheology=None,
                reason="not invertible",
                message=f"speed {vi} km/h / load {fi} N not positive",
            )
            continue
        try:
            prepared.append(
                prepare_curve(sp, f, side=side, min_slip_pct=min_slip_pct, max_points=max_points)
            )
        except RheologyError as exc:
            out[i] = InversionResult(
                model="none", rheology=None, message=str(exc), reason="not invertible"
            )
            continue
        key = round(float(fi), 1)
        if key not in cache:
            cache[key] = base.with_load(key)
        keep.append(i)
        contacts.append(cache[key])
    if not keep:
        return out
    vk = v[keep]
    kw = dict(viscosity=viscosity, inlet_temperature=inlet_temperature)
    bl = fit_bl_batch(prepared) if model in ("auto", "bl") else None
    ey = (
        fit_eyring_batch(prepared, vk, contacts, **kw)
        if model in ("auto", "eyring", "maxwell")
        else None
    )
    tasks = [(model, prepared[j], float(vk[j]), contacts[j],
              bl[j] if bl is not None else None, ey[j] if ey is not None else None, kw)
             for j in range(len(keep))]
    results = list(map(_finish_one, tasks) if mapper is None else mapper(_finish_one, tasks))
    for i, r in zip(keep, results, strict=True):
        out[i] = r
    return out


def _finish_one(task) -> InversionResult:
    """The per-curve end of :func:`invert_many` (a module-level function, to be mapped
    over processes or a dask cluster): the model choice, with the Maxwell-Eyring fit
    where asked for or where ``auto`` finds Eyring wanting.
    """
    model, c, vi, ci, bl, ey, kw = task

    def mx():
        return fit_eyring(c, vi, ci, shear_modulus=True, start=ey.rheology, **kw)

    if model == "bl":
        r = bl
    elif model == "eyring":
        r = ey
    elif model == "maxwell":
        r = mx()
    else:
        r = _auto(c, {"bl": bl, "eyring": ey}, mx)
    if model != "auto":
        r.reason = "requested"
    return r


def fit_class(
    curves,
    speed_kmh,
    contacts,
    *,
    viscosity=DEFAULT_VISCOSITY,
    inlet_temperature=DEFAULT_INLET_TEMPERATURE,
) -> InversionResult:
    """One rheology for a set of curves of the same layer (a friction class) jointly.

    Parameters
    ----------
    curves : list of PreparedCurve
    speed_kmh : array_like
        Train speed per curve [km/h].
    contacts : list of MeasuringContact
        Per curve.
    viscosity, inlet_temperature : float
        As :func:`fit_eyring`.

    Returns
    -------
    InversionResult
        BL or Eyring (with heating), chosen by BIC; ``n_points`` counts the bins of all
        curves; the apparent viscosity refers to the first curve's contact.

    Notes
    -----
    The per-curve fits (:func:`fit_bl_batch`, :func:`fit_eyring_batch`) give the
    starting values (their medians); the joint fit then shares ``f_C, S_ep`` or
    ``tau_0, z, S_0`` over all curves, each at its own speed and load.  On field
    curves a single curve pins ``tau_0`` to some 15-30 %; the joint fit of a class
    averages that down.
    """
    k = len(curves)
    if k == 0:
        raise RheologyError("fit_class needs at least one curve.")
    x, y, w = _pad(curves)
    keep = w.ravel() > 0
    v = np.asarray(speed_kmh, float).reshape(k, 1)
    cb = _contact_batch(contacts)
    mask = np.ones((1, int(w.size)), bool)

    def finish(names, resid, x0):
        lower = np.array([BOUNDS[n][0] for n in names])
        upper = np.array([BOUNDS[n][1] for n in names])
        xb, j, r, conv = batched_least_squares(resid, x0[None, :], lower, upper)
        cov = _covariances(j[:, keep], r[:, keep], mask[:, keep])
        return xb[0], cov[0], r[0, keep], bool(conv[0])

    bl0 = np.median(
        [[r.values["f_c"], math.log(r.values["s_ep_pct"] / 100.0)] for r in fit_bl_batch(curves)],
        axis=0,
    )

    def resid_bl(p, idx):
        return (w * (bl_cof(x, p[0, 0], math.exp(p[0, 1])) - y)).reshape(1, -1)

    xb, cov, wr, ok = finish(list(BL_NAMES), resid_bl, bl0)
    bl = _bl_result(xb, cov, wr, w.ravel()[keep], ok, f"joint fit of {k} curves")
    ey_each = fit_eyring_batch(
        curves, v[:, 0], contacts, viscosity=viscosity, inlet_temperature=inlet_temperature
    )
    ey0 = np.median(
        [
            [
                math.log(r.values["eyring_stress_pa"]),
                r.values["pressure_viscosity_index"],
                r.values["temperature_viscosity_index"],
            ]
            for r in ey_each
        ],
        axis=0,
    )

    def resid_ey(p, idx):
        f = ehl_cof(x, v, cb, math.exp(p[0, 0]), viscosity, p[0, 1], p[0, 2], inlet_temperature)
        return (w * (f - y)).reshape(1, -1)

    names = list(EYRING_NAMES)
    xb, cov, wr, ok = finish(names, resid_ey, ey0)
    lower = np.array([BOUNDS[n][0] for n in names])
    upper = np.array([BOUNDS[n][1] for n in names])
    ey = _ehl_result(
        "eyring",
        names,
        xb,
        cov,
        lower,
        upper,
        wr,
        w.ravel()[keep],
        contacts[0],
        viscosity,
        inlet_temperature,
        True,
        False,
        None,
        float("nan"),
        ok,
        f"joint fit of {k} curves",
    )
    r = choose_model({"bl": bl, "eyring": ey})
    r.reason += f"; joint fit of {k} curves (Maxwell-Eyring not fitted jointly)"
    return r


# --------------------------------------------------------------------------- predictions


def predict_traction_curve(
    rheology: LayerRheology,
    slip_pct,
    speed_kmh,
    contact: MeasuringContact | None = None,
    *,
    inlet_temperature=None,
):
    """Traction curve predicted by a rheology on another contact (e.g. a full-size wheel).

    Parameters
    ----------
    rheology : LayerRheology
        Extracted on the measuring wheel.
    slip_pct : array_like
        Field creepage [%].
    speed_kmh : float
        Train speed [km/h].
    contact : MeasuringContact, optional
        Default :func:`full_size_contact` (Table 5.1 row 1: R_wx = 475 mm flat
        profile, 77.5 kN, p_m ~ 750 MPa).
    inlet_temperature : float, optional
        Ambient temperature [degC]; the inlet viscosity follows Eq. 3.37.

    Returns
    -------
    numpy.ndarray
        COF [-].

    Notes
    -----
    Section 5.4.2.1 (Table 5.1, Fig. 5.12): the same layer under the same mean
    pressure on the larger contact; the film grows with ``R_x`` and the heating with
    the contact size, so the EHL curve differs from the measuring wheel's.
    """
    c = full_size_contact() if contact is None else contact
    r = rheology
    if inlet_temperature is not None and r.model != "bl":
        r = r.replace(
            viscosity=float(inlet_viscosity_at(r, inlet_temperature)),
            inlet_temperature=float(inlet_temperature),
        )
    return layer_cof(r, slip_pct, speed_kmh, c)


#: Table 5.1: wheel geometries (R_wx, R_wy [m]) and the loads [N] that keep p_m at
#: 750 MPa on the rail crown of 300 mm; row 1 is the full-size wheel, row 6 the
#: measuring wheel.
TABLE_5_1 = (
    (0.475, np.inf, 77500.0),
    (0.200, 0.300, 16500.0),
    (0.200, 0.100, 7630.0),
    (0.050, 0.300, 3736.0),
    (0.050, 0.100, 2047.0),
    (0.050, 0.050, 1183.0),
)


def wheel_scale_curves(
    rheology: LayerRheology, slip_pct, speed_kmh, geometries=TABLE_5_1, rail_profile_radius_m=0.300
):
    """Traction curves of one layer on the wheel geometries of Table 5.1 (Fig. 5.12).

    Parameters
    ----------
    rheology : LayerRheology
    slip_pct : array_like
        Field creepage [%].
    speed_kmh : float
        Train speed [km/h].
    geometries : sequence of (R_wx [m], R_wy [m], F_N [N])
        Default :data:`TABLE_5_1`.
    rail_profile_radius_m : float
        Rail crown [m].

    Returns
    -------
    numpy.ndarray
        COF, shape ``(len(geometries), len(slip_pct))``; row 0 of the default is the
        full-size wheel, the last row the measuring wheel.

    Notes
    -----
    Section 5.4.2.1: the thesis compares the geometries on the Stribeck curve of the
    Table 3.1 system (Fig. 5.12); here the layer's own forward model is used.
    """
    out = []
    for rwx, rwy, fn in geometries:
        c = measuring_contact(
            None,
            fn,
            wheel_diameter_m=2.0 * rwx,
            wheel_profile_radius_m=rwy,
            rail_profile_radius_m=rail_profile_radius_m,
        )
        out.append(layer_cof(rheology, slip_pct, speed_kmh, c))
    return np.array(out)


@dataclass(frozen=True)
class TemperatureSensitivity:
    """Traction curves of a layer at several ambient temperatures (section 7.2.2).

    Attributes
    ----------
    temperature : numpy.ndarray
        Ambient temperatures [degC].
    slip_pct : numpy.ndarray
        Field creepage [%].
    cof : numpy.ndarray
        Shape ``(n_temperatures, n_slips)`` [-].
    relative_change : numpy.ndarray
        ``max(cof(T)) / max(cof(T_ref)) - 1`` per temperature [-].
    """

    temperature: np.ndarray
    slip_pct: np.ndarray
    cof: np.ndarray
    relative_change: np.ndarray


def temperature_sensitivity(
    rheology: LayerRheology,
    temperatures=(5.0, 10.0, 15.0),
    reference_temperature=10.0,
    slip_pct=None,
    speed_kmh=80.0,
    contact: MeasuringContact | None = None,
) -> TemperatureSensitivity:
    """Effect of the ambient temperature on the traction curve of a layer (section 7.2.2).

    Parameters
    ----------
    rheology : LayerRheology
        Its ``viscosity`` holds at ``rheology.inlet_temperature``.
    temperatures : sequence of float
        Ambient temperatures [degC].
    reference_temperature : float
        The relative change is against this temperature [degC] (Fig. 7.6: 10 degC).
    slip_pct : array_like, optional
        Default 0.05 .. 15 %.
    speed_kmh : float
        Train speed [km/h] (Fig. 7.6: 22 m/s ~ 80 km/h).
    contact : MeasuringContact, optional
        Default: the measuring wheel at 1.2 kN.

    Returns
    -------
    TemperatureSensitivity

    Notes
    -----
    The inlet viscosity at each temperature follows Eq. 3.37 at ambient pressure with
    the layer's ``S_0``; film, viscosity in the contact and heating then follow the
    forward model.  The thesis reports +25 % at 5 degC and -21 % at 15 degC against 10
    degC for the Table 6.4 layer with ``S_0 = 1`` and ``G' = 45 MPa``.
    """
    if rheology.model == "bl":
        raise RheologyError(
            "A BL layer (f_C, S_ep) has no temperature dependence in the "
            "model; use an 'eyring' or 'maxwell' rheology."
        )
    c = measuring_contact(None, 1200.0) if contact is None else contact
    sp = np.linspace(0.05, 15.0, 120) if slip_pct is None else np.asarray(slip_pct, float)
    temps = np.asarray(list(temperatures) + [reference_temperature], dtype=float)
    eta = inlet_viscosity_at(rheology, temps)[:, None]
    r = rheology
    f = ehl_cof(
        sp[None, :],
        speed_kmh,
        c,
        r.eyring_stress,
        eta,
        r.pressure_viscosity_index,
        r.temperature_viscosity_index if r.heating else 1.0,
        temps[:, None],
        r.shear_modulus if r.model == "maxwell" else np.inf,
        r.heating,
    )
    peak = np.max(f, axis=1)
    return TemperatureSensitivity(
        temperature=temps[:-1], slip_pct=sp, cof=f[:-1], relative_change=peak[:-1] / peak[-1] - 1.0
    )


# --------------------------------------------------------------------------- campaign stage

#: Leading columns of ``rheology.csv`` (then values, ``_se`` and ``_status`` per parameter).
STAGE_COLUMNS = (
    "kind",
    "curve_id",
    "friction_class",
    "representative",
    "speed_kmh",
    "normal_load_n",
    "model",
    "reason",
    "rms",
    "bic",
    "n_points",
    "converged",
    "message",
)

#: Parameters written to ``rheology.csv`` (value, ``_se``, ``_status``), in this order.
STAGE_PARAMETERS = (
    "f_c",
    "s_ep_pct",
    "eyring_stress_pa",
    "viscosity_pa_s",
    "pressure_viscosity_index",
    "temperature_viscosity_index",
    "shear_modulus_pa",
    "shear_modulus_app_j_pa",
    "apparent_viscosity_pa_s",
    "tangent_eyring_stress_pa",
    "tangent_viscosity_pa_s",
    "inlet_temperature_c",
)


def tsv_curve_loader(out_dir):
    """Loader ``curve_id -> (slip_pct, cof)`` reading ``OUT/<night>/<run>/curves/<seq>.tsv``."""
    from .cli_invert import read_curve_tsv

    out = Path(out_dir)

    def load(curve_id):
        night, run, seq = str(curve_id).split("/")
        return read_curve_tsv(out / night / run / "curves" / f"{int(seq):04d}.tsv")

    return load


def result_row(res: InversionResult, **ident) -> dict:
    """One ``rheology.csv`` row from an inversion result."""
    row = {k: ident.get(k) for k in STAGE_COLUMNS[:6]}
    row.update(
        model=res.model,
        reason=res.reason,
        rms=res.rms,
        bic=res.bic,
        n_points=res.n_points,
        converged=res.converged,
        message=res.message,
    )
    for p in STAGE_PARAMETERS:
        row[p] = res.values.get(p, np.nan)
        row[f"{p}_se"] = res.errors.get(p, np.nan)
        row[f"{p}_status"] = res.status.get(p, "")
    return row


def _is_true(col):
    if col.dtype == bool:
        return col.to_numpy()
    return col.astype(str).str.lower().isin(("true", "1", "yes")).to_numpy()


def rheology_stage(
    out_dir,
    classifier_df,
    curves_loader=None,
    calibration=None,
    *,
    model="auto",
    representative_fits=None,
    write=True,
    min_slip_pct=MIN_SLIP_PCT,
    mapper=None,
):
    """Invert the representative curves of every class and every valid low curve.

    Parameters
    ----------
    out_dir : path
        The campaign output directory; ``rheology.csv`` is written there (atomically).
    classifier_df : pandas.DataFrame
        The classifier table (contract B.1) with ``curve_id``, ``valid``,
        ``friction_class``, ``train_speed_kmh`` and ``normal_force_n`` (without that
        column the thesis' nominal 1.2 kN is used); a curve without a positive speed or
        load gets a ``model = none`` row.
    curves_loader : callable, optional
        ``curve_id -> (slip_pct, cof)``; default :func:`tsv_curve_loader` on ``out_dir``.
    calibration : Calibration, optional
        Measuring wheel and rail (default: the thesis wheel).
    model : str
        As :func:`invert_curve`.
    representative_fits : pandas.DataFrame, optional
        Table 5.5 rows (``representative``, ``friction_class``, ``a``, ``b``, ``c``);
        default ``OUT/representative_fits.csv`` if present, else computed with
        :func:`trispec.pipeline.representative.representative_curves`.
    write : bool
        Write ``OUT/rheology.csv``.
    min_slip_pct : float
        See :func:`prepare_curve`.
    mapper : callable, optional
        As :func:`invert_many` (the per-curve fits on a process pool or cluster).

    Returns
    -------
    pandas.DataFrame
        One row per inverted curve (:data:`STAGE_COLUMNS`, then value, ``_se`` and
        ``_status`` of each of :data:`STAGE_PARAMETERS`).  ``kind``: ``class`` (one
        row, ``curve_id = class/low``: the low class as one layer, a joint fit of its
        curves, :func:`fit_class`), ``representative`` (Eq. 5.2 through the Table 5.5
        parameters on 0.05-15 % slip, at the median speed and load of the class's
        valid curves) and ``curve`` (each valid low curve).
    """
    import pandas as pd

    from trispec.model.empirical import lognormal_traction

    out = Path(out_dir)
    df = classifier_df
    loader = tsv_curve_loader(out) if curves_loader is None else curves_loader
    valid = _is_true(df["valid"]) if "valid" in df else np.ones(len(df), bool)
    cls = df["friction_class"].astype(str).to_numpy()
    speed = pd.to_numeric(df.get("train_speed_kmh"), errors="coerce").to_numpy(float)
    if "normal_force_n" in df:
        load = pd.to_numeric(df["normal_force_n"], errors="coerce").to_numpy(float)
    else:
        load = np.full(len(df), 1200.0)
    jobs = []  # (ident, slip_pct, cof)
    rows = []

    def job(sp, f, v, fn, **ident):
        if not (np.isfinite(v) and v > 0 and np.isfinite(fn) and fn > 0):
            res = InversionResult(
                model="none",
                rheology=None,
                message=f"no positive train speed ({v} km/h) or normal load ({fn} N)",
                reason="not invertible",
            )
            rows.append(result_row(res, speed_kmh=v, normal_load_n=fn, **ident))
            return
        jobs.append((dict(ident, speed_kmh=float(v), normal_load_n=float(fn)), sp, f))

    fits = representative_fits
    if fits is None:
        path = out / "representative_fits.csv"
        if path.exists():
            fits = pd.read_csv(path)
        else:
            from .representative import representative_curves

            try:
                fits = representative_curves(df)[1] if len(df) else pd.DataFrame()
            except (KeyError, ValueError) as exc:  # too few or incomplete rows
                warnings.warn(f"rheology: no representative curves ({exc})", stacklevel=2)
                fits = pd.DataFrame()
    grid = np.linspace(0.05, 15.0, 300)
    for _, rep in fits.iterrows():
        k = valid & (cls == str(rep["friction_class"]))
        # the class's median speed and load; the thesis' nominal 80 km/h, 1.2 kN if none
        v = float(np.nanmedian(speed[k])) if k.any() else 80.0
        fn = float(np.nanmedian(load[k])) if k.any() else 1200.0
        f = lognormal_traction(grid, float(rep["a"]), float(rep["b"]), float(rep["c"]))
        job(
            grid,
            f,
            v,
            fn,
            kind="representative",
            curve_id=f"representative/{rep['representative']}",
            friction_class=rep["friction_class"],
            representative=rep["representative"],
        )
    for i in np.nonzero(valid & (cls == "low"))[0]:
        cid = str(df["curve_id"].iloc[i])
        ident = dict(kind="curve", curve_id=cid, friction_class="low", representative="")
        try:
            sp, f = loader(cid)
        except (OSError, LookupError, RheologyError, ValueError) as exc:
            res = InversionResult(
                model="none",
                rheology=None,
                message=f"curve not readable: {exc}",
                reason="not invertible",
            )
            rows.append(result_row(res, speed_kmh=speed[i], normal_load_n=load[i], **ident))
            continue
        job(sp, f, speed[i], load[i], **ident)
    results = (
        invert_many(
            [(sp, f) for _, sp, f in jobs],
            speed_kmh=[j[0]["speed_kmh"] for j in jobs],
            normal_load=[j[0]["normal_load_n"] for j in jobs],
            model=model,
            calibration=calibration,
            min_slip_pct=min_slip_pct,
            mapper=mapper,
        )
        if jobs
        else []
    )
    base = measuring_contact(calibration, 1200.0)
    rows = [result_row(r, **j[0]) for j, r in zip(jobs, results, strict=True)] + rows
    # the low class as one layer: a joint fit of its invertible curves
    members = [
        (j, r)
        for j, r in zip(jobs, results, strict=True)
        if j[0]["kind"] == "curve" and r.model != "none"
    ]
    if members:
        prepared = [prepare_curve(sp, f, min_slip_pct=min_slip_pct) for (_, sp, f), _ in members]
        sp_ = [j[0]["speed_kmh"] for j, _ in members]
        fn_ = [j[0]["normal_load_n"] for j, _ in members]
        try:
            res = fit_class(prepared, sp_, [base.with_load(round(f, 1)) for f in fn_])
        except (RheologyError, ValueError, ArithmeticError) as exc:
            res = InversionResult(
                model="none", rheology=None, message=str(exc), reason="not invertible"
            )
        rows.insert(
            0,
            result_row(
                res,
                kind="class",
                curve_id="class/low",
                friction_class="low",
                representative="",
                speed_kmh=float(np.median(sp_)),
                normal_load_n=float(np.median(fn_)),
            ),
        )
    cols = list(STAGE_COLUMNS) + [
        f"{p}{s}" for p in STAGE_PARAMETERS for s in ("", "_se", "_status")
    ]
    table = pd.DataFrame(rows, columns=cols)
    if write:
        from trispec.reports.rheology_table import write_rheology_table

        write_rheology_table(out / "rheology.csv", table)
    return table
