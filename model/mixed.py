"""Mixed-lubrication friction model of the thesis (Eq. 3.15-3.31, App. B).

The normal load is shared between the asperities and the fluid,
``F_N = F_C + F_H`` (Eq. 3.15), with ``gamma_1 = F_N/F_H`` and ``gamma_2 = F_N/F_C``
(Eq. 3.17-3.18).  For each operating point the three equations of section 3.1.4
are solved together:

1. load balance (Eq. 3.15),
2. the film thickness of the fluid carrying ``F_N/gamma_1`` (Eq. 3.19-3.20),
3. the asperity load at the separation that this film implies (Eq. 3.11 with Eq.
   3.13, 3.14 or A.1).

Eliminating the film and the separation leaves one monotone equation in
``x = F_H/F_N = 1/gamma_1``,

``r(x) = P_C(h_s(h_c(x))) / P_N - (1 - x) = 0``,  ``0 < x <= 1``,

with ``r(1) >= 0`` and ``r(0+) = -1``.  It is solved for *all* operating points at once
by a vectorised bracketed root search (Chandrupatla's method,
``scipy.optimize.elementwise.find_root``) on ``ln x`` (App. B solves it point by
point).  The friction then follows from Eq. 3.25 (Eyring, EHL), Eq. 3.29 (boundary
layer) and Eq. 3.31 (coefficient of friction).

Hooks for the extensions of sections 3.2-3.4 and chapters 6-7 (see
:func:`mixed_friction`):

``film_reduction(state: FilmState) -> factor``
    multiplies the central film inside the load-sharing solve (thermal reduction
    Eq. 3.38/3.39, starvation Eq. 3.42-3.44, attack angle ...);
``ehl_friction(state: MixedLubricationState) -> F_f,EHL [N]``
    replaces Eq. 3.25 (e.g. the thermal fixed point of App. D, Maxwell layers);
``bl_friction(state: MixedLubricationState) -> F_f,BL [N]``
    replaces Eq. 3.29 (e.g. the viscoelastic boundary layer of section 7.2.1).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Callable, Mapping

import numpy as np
from scipy.optimize import elementwise

from trispec.model.asperity import DeterministicSurface, GreenwoodWilliamson, gaussian_surface
from trispec.model.contact import HertzContact, hertz_contact
from trispec.model.errors import ConvergenceError, ModelInputError
from trispec.model.film import (
    ROELANDS_REFERENCE_PRESSURE,
    ROELANDS_VISCOSITY_INFINITY,
    mixed_central_film_number,
    moes_numbers,
    roelands_pressure_viscosity_coefficient,
    roelands_viscosity,
)

# Smallest F_H / F_N considered; the root search runs on ln(x) in [ln(X_MIN), 0].
_X_MIN = 1e-30


def eyring_friction_force(eyring_stress, area, viscosity, slip, sum_velocity, film_thickness):
    """Friction force of an Eyring fluid sheared across a film (EHL component) [N].

    Parameters
    ----------
    eyring_stress : array_like
        ``tau_0`` [Pa].
    area : array_like
        Hydrodynamic area ``A_H = A_nom - A_C`` [m^2].
    viscosity : array_like
        ``eta`` in the film (Eq. 3.3 at ``P_H``) [Pa s].
    slip : array_like
        Slide-to-roll ratio ``S = 2 |v_1 - v_2| / (v_1 + v_2)`` [-] (Eq. 3.21).
    sum_velocity : array_like
        ``v+`` [m/s].
    film_thickness : array_like
        ``h_c`` [m].

    Returns
    -------
    numpy.ndarray
        ``F_f,EHL = tau_0 A_H arcsinh(eta S v+ / (2 tau_0 h_c))`` [N].

    Notes
    -----
    Eq. 3.23-3.25 with the shear rate ``S v+ / (2 h_c) = v_dif / h_c`` (Eq. 3.22, 4.2).
    The thesis prints ``arcsin`` in Eq. 3.25; the Eyring law of Eq. 3.23 is
    ``arcsinh`` (``arcsin`` is undefined beyond 1).  For ``tau_0 -> inf`` it tends to
    the Newtonian ``A_H eta S v+ / (2 h_c)``.
    """
    tau0 = np.asarray(eyring_stress, dtype=float)
    rate = (
        np.asarray(slip, dtype=float)
        * np.asarray(sum_velocity, dtype=float)
        / (2.0 * np.asarray(film_thickness, dtype=float))
    )
    return (
        tau0
        * np.asarray(area, dtype=float)
        * np.arcsinh(np.asarray(viscosity, dtype=float) * rate / tau0)
    )


def boundary_friction_force(boundary_friction, asperity_load, slip, elastic_plastic_slip):
    """Friction force of the boundary layer between contacting asperities [N].

    Parameters
    ----------
    boundary_friction : array_like
        Coulomb coefficient ``f_C`` [-].
    asperity_load : array_like
        ``F_C`` [N].
    slip : array_like
        Slide-to-roll ratio ``S`` [-] (0 .. 2).
    elastic_plastic_slip : array_like
        ``S_ep`` [-] (a ratio, e.g. 0.015 in Table 3.1; Table 6.2's 0.34 % is 0.0034).

    Returns
    -------
    numpy.ndarray
        ``F_f,BL = f_C F_C (2/pi) arctan(pi S / (2 S_ep))`` [N].

    Notes
    -----
    Eq. 3.27-3.29 (Gelinck's arctangent fit [46]).
    """
    s = np.asarray(slip, dtype=float)
    return (
        np.asarray(boundary_friction, dtype=float)
        * np.asarray(asperity_load, dtype=float)
        * 2.0
        / np.pi
        * np.arctan(0.5 * np.pi * s / np.asarray(elastic_plastic_slip, dtype=float))
    )


def eyring_stress_linear(
    pressure,
    sum_velocity,
    reference_stress,
    reference_pressure,
    reference_velocity,
    pressure_slope,
    velocity_slope,
):
    """Eyring stress varying linearly with pressure and sum velocity [Pa].

    Parameters
    ----------
    pressure : array_like
        Mean contact pressure ``p`` [Pa].
    sum_velocity : array_like
        ``v+`` [m/s].
    reference_stress, reference_pressure, reference_velocity : float
        ``tau_0*`` [Pa], ``p_0*`` [Pa], ``v_0*`` [m/s].
    pressure_slope : float
        ``tg(alpha_p)`` [-].
    velocity_slope : float
        ``tg(alpha_v)`` [Pa s/m].

    Returns
    -------
    numpy.ndarray
        ``tau_0 = tau_0* + (p - p_0*) tg(alpha_p) + (v - v_0*) tg(alpha_v)`` [Pa].

    Notes
    -----
    Eq. 4.5 (Tables 4.4 and 6.1).
    """
    return (
        reference_stress
        + (np.asarray(pressure, dtype=float) - reference_pressure) * pressure_slope
        + (np.asarray(sum_velocity, dtype=float) - reference_velocity) * velocity_slope
    )


@dataclass(frozen=True)
class TriboSystem:
    """A lubricated elliptical contact: geometry, load, lubricant, boundary layer, roughness.

    All fields are SI.  Build one from a parameter set with :meth:`from_mapping`
    (see :mod:`trispec.model.parameters`).

    Attributes
    ----------
    radius_x, radius_y : float
        Combined principal radii ``R_x`` (rolling) and ``R_y`` [m].
    normal_load : float
        ``F_N`` [N].
    reduced_modulus : float
        ``E'`` [Pa].
    viscosity : float
        ``eta_0`` at ambient pressure and inlet temperature [Pa s].
    pressure_viscosity_index : float
        Roelands ``z`` [-].
    eyring_stress : float
        ``tau_0`` [Pa]; with the ``eyring_*`` fields set, ``tau_0*`` of Eq. 4.5.
    boundary_friction : float
        ``f_C`` [-].
    elastic_plastic_slip : float
        ``S_ep`` [-] (ratio).
    roughness : GreenwoodWilliamson or DeterministicSurface
        The asperity model.
    pressure_viscosity : float or None
        ``alpha`` [1/Pa] for the film (``G = alpha E'``); ``None``: from Roelands.
    viscosity_infinity, roelands_reference_pressure : float
        Roelands ``eta_inf`` [Pa s] and ``p_r`` [Pa].
    eyring_reference_pressure, eyring_reference_velocity : float or None
        ``p_0*`` [Pa] and ``v_0*`` [m/s] of Eq. 4.5.
    eyring_pressure_slope, eyring_velocity_slope : float
        ``tg(alpha_p)`` [-] and ``tg(alpha_v)`` [Pa s/m] of Eq. 4.5 (0: constant).
    approximation : {"exact", "reussner"}
        Elliptic integrals of the macro Hertz contact.
    temperature_viscosity_index : float or None
        Roelands ``S_0`` [-]; not used by the isothermal model (for Eq. 3.37 hooks).
    inlet_temperature : float or None
        Oil inlet temperature ``T_i`` [degC] at which ``viscosity`` holds; not used by
        the isothermal model.
    """

    radius_x: float
    radius_y: float
    normal_load: float
    reduced_modulus: float
    viscosity: float
    pressure_viscosity_index: float
    eyring_stress: float
    boundary_friction: float
    elastic_plastic_slip: float
    roughness: GreenwoodWilliamson | DeterministicSurface
    pressure_viscosity: float | None = None
    viscosity_infinity: float = ROELANDS_VISCOSITY_INFINITY
    roelands_reference_pressure: float = ROELANDS_REFERENCE_PRESSURE
    eyring_reference_pressure: float | None = None
    eyring_reference_velocity: float | None = None
    eyring_pressure_slope: float = 0.0
    eyring_velocity_slope: float = 0.0
    approximation: str = "exact"
    temperature_viscosity_index: float | None = None
    inlet_temperature: float | None = None

    def __post_init__(self):
        for name in (
            "radius_x",
            "radius_y",
            "normal_load",
            "reduced_modulus",
            "viscosity",
            "eyring_stress",
            "elastic_plastic_slip",
        ):
            v = getattr(self, name)
            if not (isinstance(v, (int, float, np.floating)) and v > 0):
                raise ModelInputError(f"TriboSystem.{name} must be a positive number, got {v!r}.")
        if not 0 <= self.boundary_friction:
            raise ModelInputError(
                f"boundary_friction must be >= 0, got {self.boundary_friction!r}."
            )

    # -- derived quantities ------------------------------------------------------------
    @property
    def alpha(self) -> float:
        """Pressure-viscosity coefficient used in the film thickness [1/Pa]."""
        if self.pressure_viscosity is not None:
            return float(self.pressure_viscosity)
        return float(
            roelands_pressure_viscosity_coefficient(
                self.viscosity,
                self.pressure_viscosity_index,
                self.viscosity_infinity,
                self.roelands_reference_pressure,
            )
        )

    def contact(self) -> HertzContact:
        """Nominal (smooth) Hertz contact of the macro geometry."""
        return hertz_contact(
            self.radius_x, self.radius_y, self.normal_load, self.reduced_modulus, self.approximation
        )

    def viscosity_at(self, pressure):
        """Roelands viscosity at ``pressure`` [Pa] (Eq. 3.3) [Pa s]."""
        return roelands_viscosity(
            pressure,
            self.viscosity,
            self.pressure_viscosity_index,
            self.viscosity_infinity,
            self.roelands_reference_pressure,
        )

    def eyring_stress_at(self, mean_pressure, sum_velocity):
        """Eyring stress [Pa]: constant, or Eq. 4.5 in mean pressure and sum velocity."""
        if self.eyring_pressure_slope == 0.0 and self.eyring_velocity_slope == 0.0:
            return np.full(
                np.broadcast_shapes(np.shape(mean_pressure), np.shape(sum_velocity)),
                float(self.eyring_stress),
            )
        p0 = 0.0 if self.eyring_reference_pressure is None else self.eyring_reference_pressure
        v0 = 0.0 if self.eyring_reference_velocity is None else self.eyring_reference_velocity
        tau = eyring_stress_linear(
            mean_pressure,
            sum_velocity,
            self.eyring_stress,
            p0,
            v0,
            self.eyring_pressure_slope,
            self.eyring_velocity_slope,
        )
        if np.any(~(tau > 0)):
            raise ModelInputError(
                "Eq. 4.5 gives a non-positive Eyring stress at these operating points "
                f"(min {np.min(tau):.3g} Pa); narrow the pressure / velocity range."
            )
        return tau

    def replace(self, **changes) -> "TriboSystem":
        """Return a copy with some fields changed (e.g. ``normal_load``, ``viscosity``)."""
        return dataclasses.replace(self, **changes)

    @classmethod
    def from_mapping(cls, params: Mapping) -> "TriboSystem":
        """Build from a flat parameter mapping (a named set or a parsed TOML file).

        Parameters
        ----------
        params : mapping
            Field names of this class; the roughness either as the GW numbers
            ``summit_density``, ``summit_radius``, ``summit_std`` (optional
            ``surface_std``) or as a ``roughness`` table
            ``{model = "gaussian_surface", std, correlation_length, spacing, n_x, n_y,
            seed, film_method}`` for the deterministic model on a generated surface.
            Keys ``name``, ``source`` and ``units`` are ignored (documentation).

        Returns
        -------
        TriboSystem

        Raises
        ------
        ModelInputError
            On unknown or missing keys.
        """
        p = dict(params)
        for k in ("name", "source", "units", "description"):
            p.pop(k, None)
        gw_keys = ("summit_density", "summit_radius", "summit_std", "surface_std")
        rough = p.pop("roughness", None)
        gw = {k: p.pop(k) for k in gw_keys if k in p}
        fields = {f.name for f in dataclasses.fields(cls)} - {"roughness"}
        unknown = set(p) - fields
        if unknown:
            raise ModelInputError(
                f"Unknown parameter(s) {sorted(unknown)}. Allowed keys are "
                f"{sorted(fields | set(gw_keys) | {'roughness'})}."
            )
        if "reduced_modulus" not in p:
            raise ModelInputError("The parameter set lacks 'reduced_modulus' [Pa].")
        e = float(p["reduced_modulus"])
        if rough is not None:
            roughness = _roughness_from_mapping(rough, e)
        elif {"summit_density", "summit_radius", "summit_std"} <= set(gw):
            roughness = GreenwoodWilliamson(reduced_modulus=e, **gw)
        else:
            raise ModelInputError(
                "No roughness: give summit_density, summit_radius and summit_std (GW) or a "
                "'roughness' table with model = 'gaussian_surface'."
            )
        missing = {
            f.name
            for f in dataclasses.fields(cls)
            if f.default is dataclasses.MISSING and f.name != "roughness"
        } - set(p)
        if missing:
            raise ModelInputError(f"The parameter set lacks {sorted(missing)}.")
        p = {
            k: (None if v is None else (str(v) if k == "approximation" else float(v)))
            for k, v in p.items()
        }
        return cls(roughness=roughness, **p)


def _roughness_from_mapping(rough: Mapping, reduced_modulus: float):
    r = dict(rough)
    model = r.pop("model", "gaussian_surface")
    if model != "gaussian_surface":
        raise ModelInputError(
            "Invalid value for roughness.model. Allowed values are 'gaussian_surface', "
            f"but got {model!r} instead."
        )
    spacing = float(r.pop("spacing"))
    n_x = int(r.pop("n_x"))
    n_y = int(r.pop("n_y", n_x))
    z = gaussian_surface(
        n_x,
        n_y,
        spacing,
        float(r.pop("std")),
        float(r.pop("correlation_length")),
        seed=int(r.pop("seed", 0)),
    )
    film_method = r.pop("film_method", "volume")
    if r:
        raise ModelInputError(f"Unknown roughness key(s) {sorted(r)}.")
    return DeterministicSurface.from_heights(z, spacing, reduced_modulus, film_method=film_method)


@dataclass(frozen=True)
class FilmState:
    """What a ``film_reduction`` hook sees inside the load-sharing solve.

    Attributes
    ----------
    system : TriboSystem
    sum_velocity, slip : numpy.ndarray
        Operating points [m/s], [-].
    gamma_1 : numpy.ndarray
        Current trial ``F_N / F_H`` [-].
    film_fully_flooded : numpy.ndarray
        Isothermal, fully flooded central film of Eq. 3.19 at ``gamma_1`` [m].
    hydrodynamic_pressure : numpy.ndarray
        ``P_H = F_H / A_nom`` [Pa].
    m_number, l_number : numpy.ndarray
        Moes numbers of the total load (Eq. 3.2) [-].
    theta : float
        ``R_x / R_y`` [-].
    ellipticity_ratio : float
        ``kappa = a / b`` of the nominal contact [-].
    """

    system: TriboSystem
    sum_velocity: np.ndarray
    slip: np.ndarray
    gamma_1: np.ndarray
    film_fully_flooded: np.ndarray
    hydrodynamic_pressure: np.ndarray
    m_number: np.ndarray
    l_number: np.ndarray
    theta: float
    ellipticity_ratio: float


@dataclass(frozen=True)
class MixedLubricationState:
    """Solved operating points of the mixed-lubrication model (arrays of one shape).

    Attributes
    ----------
    sum_velocity : numpy.ndarray
        ``v+`` [m/s].
    slip : numpy.ndarray
        Slide-to-roll ratio ``S`` [-].
    gamma_1, gamma_2 : numpy.ndarray
        ``F_N/F_H`` and ``F_N/F_C`` [-] (Eq. 3.17; ``inf`` where a part carries nothing).
    hydrodynamic_load, asperity_load : numpy.ndarray
        ``F_H``, ``F_C`` [N].
    hydrodynamic_pressure : numpy.ndarray
        ``P_H = F_H / A_nom`` [Pa].
    film_thickness : numpy.ndarray
        ``h_c`` [m] (after any ``film_reduction``).
    separation : numpy.ndarray
        ``h_s`` [m].
    asperity_area, hydrodynamic_area : numpy.ndarray
        ``A_C`` and ``A_H = A_nom - A_C`` [m^2].
    viscosity : numpy.ndarray
        ``eta(P_H)`` [Pa s] (Eq. 3.3).
    eyring_stress : numpy.ndarray
        ``tau_0`` [Pa].
    friction_boundary, friction_hydrodynamic : numpy.ndarray
        ``F_f,BL`` and ``F_f,EHL`` [N] (NaN until friction is computed).
    coefficient_of_friction : numpy.ndarray
        ``f`` [-] (Eq. 3.31).
    contact : HertzContact
        Nominal contact (scalar fields).
    system : TriboSystem
    """

    sum_velocity: np.ndarray
    slip: np.ndarray
    gamma_1: np.ndarray
    gamma_2: np.ndarray
    hydrodynamic_load: np.ndarray
    asperity_load: np.ndarray
    hydrodynamic_pressure: np.ndarray
    film_thickness: np.ndarray
    separation: np.ndarray
    asperity_area: np.ndarray
    hydrodynamic_area: np.ndarray
    viscosity: np.ndarray
    eyring_stress: np.ndarray
    friction_boundary: np.ndarray
    friction_hydrodynamic: np.ndarray
    coefficient_of_friction: np.ndarray
    contact: HertzContact
    system: TriboSystem

    @property
    def separation_ratio(self) -> np.ndarray:
        """``h_c / sigma`` [-], the right axis of the thesis' Stribeck plots."""
        return self.film_thickness / self.system.roughness.roughness_std

    @property
    def load_fraction_asperities(self) -> np.ndarray:
        """``F_C / F_N = 1 / gamma_2`` [-]."""
        return self.asperity_load / self.system.normal_load


class _Prepared:
    """Quantities of one system that do not change during the root search."""

    def __init__(self, system: TriboSystem, sum_velocity, slip):
        self.system = system
        self.contact = system.contact()
        self.area = float(self.contact.area)
        self.p_n = float(self.contact.mean_pressure)
        self.theta = system.radius_x / system.radius_y
        n = moes_numbers(
            system.normal_load,
            sum_velocity,
            system.viscosity,
            system.alpha,
            system.radius_x,
            system.reduced_modulus,
        )
        self.m, self.l, self.u = n.m, n.l, n.u
        self.v = sum_velocity
        self.s = slip


def _film(prep: _Prepared, x, film_reduction, idx=None):
    """Central film [m] at x = F_H/F_N (vectorised; idx selects a subset of points)."""
    m, lub, u = prep.m, prep.l, prep.u
    v, s = prep.v, prep.s
    if idx is not None:
        m, lub, u, v, s = m[idx], lub[idx], u[idx], v[idx], s[idx]
    g1 = 1.0 / x
    h = mixed_central_film_number(m, lub, prep.theta, g1) * prep.system.radius_x * np.sqrt(u)
    if film_reduction is not None:
        state = FilmState(
            system=prep.system,
            sum_velocity=v,
            slip=s,
            gamma_1=g1,
            film_fully_flooded=h,
            hydrodynamic_pressure=x * prep.p_n,
            m_number=m,
            l_number=lub,
            theta=prep.theta,
            ellipticity_ratio=float(prep.contact.ellipticity_ratio),
        )
        factor = np.asarray(film_reduction(state), dtype=float)
        if np.any(~(factor > 0)):
            raise ModelInputError("film_reduction must return positive factors.")
        h = h * factor
    return h


def load_sharing_residual(prep: _Prepared, x, film_reduction=None, idx=None):
    """``r(x) = P_C(h_s(h_c(x))) / P_N - (1 - x)`` (dimensionless, monotone in x)."""
    h = _film(prep, x, film_reduction, idx)
    rough = prep.system.roughness
    return rough.pressure(rough.separation(h)) / prep.p_n - (1.0 - x)


def _solve_x(prep: _Prepared, film_reduction):
    npts = prep.v.size

    def f(y, idx):
        # find_root passes the active subset's indices as an argument array.
        return load_sharing_residual(prep, np.exp(y), film_reduction, idx.astype(int))

    x = np.ones(npts)
    r1 = load_sharing_residual(prep, x, film_reduction)
    todo = np.nonzero(r1 > 0)[0]  # r(1) == 0: full film, x = 1 exactly
    if todo.size:
        lo = np.full(todo.size, np.log(_X_MIN))
        hi = np.zeros(todo.size)
        res = elementwise.find_root(
            f,
            (lo, hi),
            args=(todo.astype(float),),
            tolerances=dict(xatol=1e-13, xrtol=1e-13, fatol=0.0, frtol=0.0),
            maxiter=200,
        )
        if not np.all(res.success):
            bad = np.nonzero(~res.success)[0][:3]
            raise ConvergenceError(
                "The load-sharing solve did not converge at sum velocities "
                f"{prep.v[todo[bad]]} m/s."
            )
        x[todo] = np.exp(res.x)
    return x


def solve_load_sharing(system: TriboSystem, sum_velocity, slip=2.0, film_reduction=None):
    """Solve the load sharing between asperities and fluid for many points at once.

    Parameters
    ----------
    system : TriboSystem
    sum_velocity : array_like
        ``v+ > 0`` [m/s].
    slip : array_like, optional
        Slide-to-roll ratio ``S`` [-], broadcast against ``sum_velocity``; it only
        matters to the load sharing through ``film_reduction``.
    film_reduction : callable, optional
        ``film_reduction(FilmState) -> factor``, a positive array multiplying the
        central film (thermal, starvation, attack angle).  Without it the solve runs
        once per distinct sum velocity.

    Returns
    -------
    MixedLubricationState
        With NaN friction fields (see :func:`mixed_friction`).

    Notes
    -----
    Eq. 3.15-3.20 and 3.11-3.14 (App. B), solved as described in the module notes.
    """
    v = np.asarray(sum_velocity, dtype=float)
    s = np.asarray(slip, dtype=float)
    if np.any(~(v > 0)) or np.any(~np.isfinite(v)):
        raise ModelInputError(
            f"sum_velocity must be positive and finite [m/s], got {np.ravel(v)[:3]}."
        )
    if np.any((s < 0) | (s > 2)) or np.any(~np.isfinite(s)):
        raise ModelInputError(
            f"slip (slide-to-roll ratio) must lie in [0, 2], got {np.ravel(s)[:3]}."
        )
    shape = np.broadcast_shapes(v.shape, s.shape)
    vb = np.broadcast_to(v, shape).ravel()
    sb = np.broadcast_to(s, shape).ravel()
    if film_reduction is None:
        vu, inverse = np.unique(vb, return_inverse=True)
        prep = _Prepared(system, vu, np.zeros_like(vu))
        x = _solve_x(prep, None)[inverse]
        h = _film(prep, x, None, inverse)
    else:
        prep = _Prepared(system, vb, sb)
        x = _solve_x(prep, film_reduction)
        h = _film(prep, x, film_reduction)
    rough = system.roughness
    hs = rough.separation(h)
    fn = system.normal_load
    a_nom = prep.area
    f_c = rough.pressure(hs) * a_nom
    f_h = x * fn
    a_c = np.minimum(rough.area_fraction(hs), 1.0) * a_nom
    p_h = f_h / a_nom
    with np.errstate(divide="ignore", over="ignore"):     # gamma -> inf as a share -> 0
        g1 = fn / f_h
        g2 = np.where(f_c > 0, fn / np.where(f_c > 0, f_c, 1.0), np.inf)
    nan = np.full(vb.shape, np.nan)

    def rs(a):
        return np.reshape(a, shape)

    return MixedLubricationState(
        sum_velocity=rs(vb),
        slip=rs(sb),
        gamma_1=rs(g1),
        gamma_2=rs(g2),
        hydrodynamic_load=rs(f_h),
        asperity_load=rs(f_c),
        hydrodynamic_pressure=rs(p_h),
        film_thickness=rs(h),
        separation=rs(hs),
        asperity_area=rs(a_c),
        hydrodynamic_area=rs(a_nom - a_c),
        viscosity=rs(system.viscosity_at(p_h)),
        eyring_stress=rs(system.eyring_stress_at(prep.p_n, vb)),
        friction_boundary=rs(nan),
        friction_hydrodynamic=rs(nan),
        coefficient_of_friction=rs(nan),
        contact=prep.contact,
        system=system,
    )


def mixed_friction(
    system: TriboSystem,
    sum_velocity,
    slip=2.0,
    film_reduction=None,
    ehl_friction: Callable | None = None,
    bl_friction: Callable | None = None,
):
    """Coefficient of friction of the mixed-lubrication model at many operating points.

    Parameters
    ----------
    system : TriboSystem
    sum_velocity : array_like
        ``v+`` [m/s].
    slip : array_like, optional
        Slide-to-roll ratio ``S`` in [0, 2] [-]; 2 is simple sliding.  Broadcast with
        ``sum_velocity``.
    film_reduction : callable, optional
        ``film_reduction(FilmState) -> factor`` (see :func:`solve_load_sharing`).
    ehl_friction : callable, optional
        ``ehl_friction(MixedLubricationState) -> F_f,EHL [N]``; default Eq. 3.25.
    bl_friction : callable, optional
        ``bl_friction(MixedLubricationState) -> F_f,BL [N]``; default Eq. 3.29.

    Returns
    -------
    MixedLubricationState
        Load sharing, film and friction at each point.

    Notes
    -----
    Eq. 3.15-3.31: ``f = (F_f,BL + F_f,EHL) / F_N`` (Eq. 3.30-3.31) with Eq. 3.29 and
    3.25 (``arcsinh``, see :func:`eyring_friction_force`).

    Examples
    --------
    >>> from trispec.model.parameters import tribo_system
    >>> st = mixed_friction(tribo_system("table_3_1"), [1e-4, 100.0])
    >>> round(float(st.coefficient_of_friction[0]), 2)  # boundary lubrication: f_C
    0.13
    """
    st = solve_load_sharing(system, sum_velocity, slip, film_reduction)
    if bl_friction is None:
        f_bl = boundary_friction_force(
            system.boundary_friction, st.asperity_load, st.slip, system.elastic_plastic_slip
        )
    else:
        f_bl = np.broadcast_to(np.asarray(bl_friction(st), dtype=float), st.slip.shape)
    if ehl_friction is None:
        f_ehl = eyring_friction_force(
            st.eyring_stress,
            st.hydrodynamic_area,
            st.viscosity,
            st.slip,
            st.sum_velocity,
            st.film_thickness,
        )
    else:
        f_ehl = np.broadcast_to(np.asarray(ehl_friction(st), dtype=float), st.slip.shape)
    return dataclasses.replace(
        st,
        friction_boundary=f_bl,
        friction_hydrodynamic=f_ehl,
        coefficient_of_friction=(f_bl + f_ehl) / system.normal_load,
    )


def stribeck_curve(system: TriboSystem, sum_velocity, slip=2.0, **hooks):
    """Stribeck curve: friction against sum velocity at one slip, in one vectorised call.

    Parameters
    ----------
    system : TriboSystem
    sum_velocity : array_like
        Sum velocities [m/s].
    slip : float, optional
        Slide-to-roll ratio [-], default 2 (simple sliding).
    **hooks
        ``film_reduction``, ``ehl_friction``, ``bl_friction`` (see :func:`mixed_friction`).

    Returns
    -------
    MixedLubricationState

    Notes
    -----
    Section 3.1.6.1: a constant-slip line of the velocity field of Fig. 3.4 (b).
    """
    return mixed_friction(system, np.asarray(sum_velocity, dtype=float), slip, **hooks)


def traction_curve(system: TriboSystem, slip, sum_velocity, **hooks):
    """Traction curve: friction against slip at one sum velocity, in one vectorised call.

    Parameters
    ----------
    system : TriboSystem
    slip : array_like
        Slide-to-roll ratios in [0, 2] [-].
    sum_velocity : float
        ``v+`` [m/s].
    **hooks
        ``film_reduction``, ``ehl_friction``, ``bl_friction`` (see :func:`mixed_friction`).

    Returns
    -------
    MixedLubricationState

    Notes
    -----
    Section 3.1.6.2 (Fig. 3.11): the sum velocity is kept constant and the slip varied.
    """
    s = np.asarray(slip, dtype=float)
    return mixed_friction(system, np.full(s.shape, float(sum_velocity)), s, **hooks)


def slide_to_roll_ratio(slip_pct):
    """Convert the field creepage in per cent to the model's slide-to-roll ratio.

    Parameters
    ----------
    slip_pct : array_like
        Creepage ``c = 100 (v_wheel - v_train) / v_train`` [%], > -200.

    Returns
    -------
    numpy.ndarray
        ``S = 2 |v_wheel - v_train| / (v_wheel + v_train) = 2 |c| / (2 + c)`` with
        ``c = slip_pct / 100`` [-] (Eq. 3.21).

    Notes
    -----
    The two slips differ (thesis-notes "Definitions to keep apart"): for small
    creepage ``S ~ |c|``, but a 15 % creepage is S = 0.139.
    """
    c = np.asarray(slip_pct, dtype=float) / 100.0
    if np.any(~(c > -2.0)):
        raise ModelInputError(f"slip_pct must be > -200 %, got {np.ravel(c * 100)[:3]}.")
    return 2.0 * np.abs(c) / (2.0 + c)


def sum_velocity_from_train(train_speed, slip_pct):
    """Sum velocity ``v+ = v_wheel + v_train`` of a measuring wheel [m/s].

    Parameters
    ----------
    train_speed : array_like
        ``v_train`` [m/s] (the rail surface moves at this speed relative to the wheel axle).
    slip_pct : array_like
        Creepage ``100 (v_wheel - v_train) / v_train`` [%].

    Returns
    -------
    numpy.ndarray
        ``v+ = v_train (2 + slip_pct / 100)`` [m/s].

    Notes
    -----
    With Eq. 3.21, ``v_1 = v_wheel`` and ``v_2 = v_train``.
    """
    return np.asarray(train_speed, dtype=float) * (2.0 + np.asarray(slip_pct, dtype=float) / 100.0)
