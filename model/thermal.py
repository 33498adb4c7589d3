"""Frictional heating of the lubricated contact (thesis section 3.2, Eq. 3.34-3.41).

* Flash temperature of Bos and Moes [49] (Eq. 3.34-3.36) with the dimensionless
  temperature numbers of App. C (Eq. C.1-C.4, Table C.1): uniform or semi-ellipsoidal
  heat source, mean or maximum temperature rise.
* The thermal film-thickness reduction of Pandey (Eq. 3.38) and Wilson (Eq. 3.39) with
  the thermal load parameter (Eq. 3.40) and Johnson's temperature coefficient of
  viscosity (Eq. 3.41).
* The App. D coupling: the EHL friction (Eyring, Eq. 3.23-3.25) depends on the contact
  temperature through the Roelands viscosity (Eq. 3.37), and the contact temperature on
  the friction (Eq. 3.34).  :func:`contact_temperature` gives ``T_f`` from the friction
  and speeds, :func:`solve_thermal_fixed_point` solves ``T = T_i + c F(T)`` for any
  vectorised friction law ``F(T)``, and :func:`thermal_eyring_friction` is the whole
  second half of the App. D scheme (from the load carried by the lubricant onward).

Temperatures are in degrees Celsius, as in the Roelands law (``135 + T``); temperature
differences are the same in kelvin.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.special import ellipk, gamma

from trispec.model.errors import ConvergenceError, ModelInputError, check_option
from trispec.model.film import (
    ROELANDS_REFERENCE_PRESSURE,
    ROELANDS_VISCOSITY_INFINITY,
    roelands_viscosity_thermal,
)
from trispec.model.shear import eyring_shear_stress

HEAT_SOURCES = ("uniform", "ellipsoidal")
"""Heat-source shapes of Table C.1 (``k = u`` and ``k = e``)."""

TEMPERATURE_MEASURES = ("mean", "max")
"""Temperature rises of Table C.1 (``l = a`` average and ``l = m`` maximum)."""

_SQ2, _SQPI = np.sqrt(2.0), np.sqrt(np.pi)

TEMPERATURE_NUMBERS = {
    ("uniform", "mean"): {
        "stationary": 8.0 / (3.0 * np.pi**2),
        "rolling": 32.0 * _SQ2 * gamma(0.75) / (5.0 * np.pi**2 * gamma(0.25)),
        "counter": 8.0 * _SQ2 / (5.0 * np.pi * _SQPI),
    },
    ("uniform", "max"): {
        "stationary": 1.0 / np.pi,
        "rolling": 2.0 * _SQ2 / (np.pi * _SQPI),
        # Table C.1 prints theta_r in this row; it is theta_c (thesis notes).  The exact
        # high-Peclet solution of the matched problem gives the same value as theta_r.
        "counter": 2.0 * _SQ2 / (np.pi * _SQPI),
    },
    ("ellipsoidal", "mean"): {"stationary": 9.0 / 32.0, "rolling": 0.322991, "counter": 0.437504},
    ("ellipsoidal", "max"): {"stationary": 3.0 / 8.0, "rolling": 0.589487, "counter": 0.700792},
}
"""Table C.1: ``theta_s`` (stationary), ``theta_r`` (velocities in the same direction),
``theta_c`` (opposite directions) for each (source, measure)."""

STEEL_TABLE_3_2 = {"conductivity": 45.0, "density": 7.85e3, "specific_heat": 477.0}
"""Table 3.2 thermal properties of the steel bodies [W/m/K, kg/m^3, J/kg/K]."""

LUBRICANT_CONDUCTIVITY_TABLE_3_2 = 0.12
"""Table 3.2 thermal conductivity of the lubricant ``K_lub`` [W/m/K]."""

REDUCTION_FORMS = ("pandey", "wilson")
"""Thermal film-thickness reduction factors, Eq. 3.38 (Pandey) and 3.39 (Wilson)."""


def _positive(name, value):
    v = np.asarray(value, dtype=float)
    if np.any(~(v > 0)):
        raise ModelInputError(f"{name} must be > 0, but got {value!r}.")
    return v


def temperature_numbers(source="ellipsoidal", measure="max"):
    """Table C.1 temperature numbers ``(theta_s, theta_r, theta_c)``.

    Parameters
    ----------
    source : {"uniform", "ellipsoidal"}
        Heat-source distribution (``k = u`` or ``k = e``).
    measure : {"mean", "max"}
        Mean (``l = a``) or maximum (``l = m``) temperature rise.

    Returns
    -------
    tuple of float
        ``theta_s`` (stationary solids), ``theta_r`` (surface velocities in the same
        direction, high Peclet), ``theta_c`` (opposite directions, high Peclet) [-].

    Notes
    -----
    Table C.1.  The uniform-source maximum column prints ``theta_r`` twice; the third
    row is ``theta_c`` (thesis notes), and the exact matched high-Peclet solution
    reproduces its value 0.508 (tests/test_model_thermal.py).
    """
    check_option("source", source, HEAT_SOURCES)
    check_option("measure", measure, TEMPERATURE_MEASURES)
    t = TEMPERATURE_NUMBERS[(source, measure)]
    return t["stationary"], t["rolling"], t["counter"]


def shape_factor(aspect_ratio):
    """Shape factor ``S(phi)`` of the stationary flash temperature, Eq. C.3.

    Parameters
    ----------
    aspect_ratio : array_like
        ``phi = b / a`` [-], ``a`` the semi-axis in the sliding direction, > 0.

    Returns
    -------
    numpy.ndarray
        ``S = 2 sqrt(phi) / (1 + phi) * (2/pi) * K(|1 - phi| / (1 + phi))`` [-]; 1 for a
        circle.

    Notes
    -----
    Eq. C.3 with ``K`` the complete elliptic integral of the *first* kind as defined
    by the integral Eq. C.4 (``K(m) = int dphi / sqrt(1 - m^2 sin^2)``, i.e. ``m`` is
    the modulus; scipy's ``ellipk`` takes the parameter ``m^2``).  The text calls it
    the second kind, and the approximation Eq. C.5 is garbled: the exact integral is
    used.  By Landen's transformation ``S(phi) theta_s^um`` is exactly the centre
    temperature of a uniform elliptical source, ``(2/pi^2) sqrt(b/a) K(sqrt(1-phi^2))``.
    """
    phi = _positive("aspect_ratio", aspect_ratio)
    k = np.abs(1.0 - phi) / (1.0 + phi)
    return 2.0 * np.sqrt(phi) / (1.0 + phi) * (2.0 / np.pi) * ellipk(k * k)


def peclet_number(semi_axis_x, velocity, conductivity, density, specific_heat):
    """Peclet number of a body, ``Pe = a v / (2 k)`` with ``k = K / (rho c)``, App. C.

    Parameters
    ----------
    semi_axis_x : array_like
        Contact semi-axis in the sliding direction ``a`` [m].
    velocity : array_like
        Surface velocity of the body relative to the contact ``v_i`` [m/s]; the sign
        gives the direction.
    conductivity : array_like
        Thermal conductivity ``K_i`` [W/m/K].
    density : array_like
        ``rho_i`` [kg/m^3].
    specific_heat : array_like
        ``c_i`` [J/kg/K].

    Returns
    -------
    numpy.ndarray
        Signed ``Pe_i`` [-].

    Notes
    -----
    Definitions below Eq. C.2.
    """
    k = _positive("conductivity", conductivity) / (
        _positive("density", density) * _positive("specific_heat", specific_heat)
    )
    return np.asarray(semi_axis_x, dtype=float) * np.asarray(velocity, dtype=float) / (2.0 * k)


def high_peclet_number(peclet_1, peclet_2, source="ellipsoidal", measure="max"):
    """High-Peclet flash temperature number ``theta_h``, Eq. C.2.

    Parameters
    ----------
    peclet_1, peclet_2 : array_like
        Signed Peclet numbers of the two bodies [-].
    source, measure : str
        See :func:`temperature_numbers`.

    Returns
    -------
    numpy.ndarray
        ``theta_h = [theta_r (1 + p)^2 + theta_c (1 - p)^2] / [2 (1 + p^2)]`` with
        ``p = Pe_2 / Pe_1`` [-]; ``theta_r`` for equal velocities, ``theta_c`` for
        opposite equal velocities.

    Notes
    -----
    Eq. C.2, written with ``Pe_1, Pe_2`` (multiplied through by ``Pe_1^2``) so that a
    stationary body (``Pe = 0``) is allowed; the form is symmetric in the two bodies.
    If both are 0 the mean ``(theta_r + theta_c)/2`` is returned (it is then
    irrelevant, Eq. C.1 gives the stationary number).
    """
    _, tr, tc = temperature_numbers(source, measure)
    p1 = np.asarray(peclet_1, dtype=float)
    p2 = np.asarray(peclet_2, dtype=float)
    den = 2.0 * (p1**2 + p2**2)
    with np.errstate(invalid="ignore", divide="ignore"):
        th = (tr * (p1 + p2) ** 2 + tc * (p1 - p2) ** 2) / den
    return np.where(den > 0, th, 0.5 * (tr + tc))


def flash_temperature_number(
    aspect_ratio, peclet_self, peclet_other, source="ellipsoidal", measure="max"
):
    """Flash temperature number ``theta_i`` of body ``i`` (Bos and Moes), Eq. C.1.

    Parameters
    ----------
    aspect_ratio : array_like
        ``phi = b / a`` [-] (``a`` in the sliding direction).
    peclet_self : array_like
        Signed Peclet number of body ``i`` [-].
    peclet_other : array_like
        Signed Peclet number of the other body [-].
    source, measure : str
        See :func:`temperature_numbers`.

    Returns
    -------
    numpy.ndarray
        ``theta_i = {(theta_s S(phi))^s + (theta_h / sqrt(2 phi |Pe_i|))^s}^(1/s)`` with
        ``s = 0.5 exp(1 - phi) - 2.5`` [-].

    Notes
    -----
    Eq. C.1-C.3.  ``s < 0``, so C.1 is a smooth minimum of the stationary
    (``Pe -> 0``: ``theta_s S(phi)``) and the high-Peclet (``theta_h / sqrt(2 phi Pe)``)
    asymptotes.  Both asymptotes are checked against the exact integrals in the tests.
    """
    phi = _positive("aspect_ratio", aspect_ratio)
    ts, _, _ = temperature_numbers(source, measure)
    s = 0.5 * np.exp(1.0 - phi) - 2.5
    low = ts * shape_factor(phi)
    th = high_peclet_number(peclet_self, peclet_other, source, measure)
    pe = np.abs(np.asarray(peclet_self, dtype=float))
    with np.errstate(divide="ignore"):
        high = th / np.sqrt(2.0 * phi * pe)
    # (low^s + high^s)^(1/s) written as low * (1 + (high/low)^s)^(1/s) (high may be inf)
    return low * (1.0 + (high / low) ** s) ** (1.0 / s)


def effective_conductivity(conductivity_1, theta_1, conductivity_2, theta_2):
    """Effective thermal conductivity ``K_eff = K_1/theta_1 + K_2/theta_2``, Eq. 3.36.

    Parameters
    ----------
    conductivity_1, conductivity_2 : array_like
        ``K_1, K_2`` [W/m/K].
    theta_1, theta_2 : array_like
        Flash temperature numbers (Eq. C.1) [-].

    Returns
    -------
    numpy.ndarray
        ``K_eff`` [W/m/K].

    Notes
    -----
    Eq. 3.36 (the heat partition that gives both surfaces the same temperature).
    """
    return np.asarray(conductivity_1, dtype=float) / _positive("theta_1", theta_1) + np.asarray(
        conductivity_2, dtype=float
    ) / _positive("theta_2", theta_2)


def flash_temperature(
    friction_force,
    sliding_velocity,
    semi_axis_x,
    semi_axis_y,
    effective_conductivity,
    inlet_temperature,
):
    """Oil temperature in the contact ``T_f = T_i + Q_F / (K_eff sqrt(a b))``, Eq. 3.34-3.35.

    Parameters
    ----------
    friction_force : array_like
        ``F_f`` [N].
    sliding_velocity : array_like
        ``v_dif = |v_1 - v_2|`` [m/s].
    semi_axis_x, semi_axis_y : array_like
        Contact semi-axes ``a`` (sliding direction) and ``b`` [m].
    effective_conductivity : array_like
        ``K_eff`` (Eq. 3.36) [W/m/K].
    inlet_temperature : array_like
        ``T_i`` [degC].

    Returns
    -------
    numpy.ndarray
        ``T_f`` [degC].

    Notes
    -----
    Eq. 3.34 with the heat flow ``Q_F = F_f v_dif`` of Eq. 3.35.
    """
    q = np.abs(np.asarray(friction_force, dtype=float) * np.asarray(sliding_velocity, dtype=float))
    return np.asarray(inlet_temperature, dtype=float) + q / (
        _positive("effective_conductivity", effective_conductivity)
        * np.sqrt(_positive("semi_axis_x", semi_axis_x) * _positive("semi_axis_y", semi_axis_y))
    )


def heating_coefficient(
    velocity_1,
    velocity_2,
    semi_axis_x,
    semi_axis_y,
    source="ellipsoidal",
    measure="max",
    body_1=None,
    body_2=None,
):
    """Temperature rise per newton of friction ``c = v_dif / (K_eff sqrt(a b))`` [K/N].

    Parameters
    ----------
    velocity_1, velocity_2 : array_like
        Signed surface velocities of the two bodies in the sliding direction [m/s].
    semi_axis_x, semi_axis_y : array_like
        Contact semi-axes ``a`` (sliding direction) and ``b`` [m].
    source, measure : str
        Table C.1 case, see :func:`temperature_numbers` (the thesis uses
        ``"ellipsoidal"``, ``"max"`` from Fig. 3.23 on).
    body_1, body_2 : dict, optional
        ``{"conductivity": K [W/m/K], "density": rho [kg/m^3], "specific_heat": c
        [J/kg/K]}``; default the Table 3.2 steel (:data:`STEEL_TABLE_3_2`).

    Returns
    -------
    numpy.ndarray
        ``c`` such that ``T_f = T_i + c F_f`` [K/N].

    Notes
    -----
    Eq. 3.34-3.36 and C.1-C.3.
    """
    b1 = dict(STEEL_TABLE_3_2 if body_1 is None else body_1)
    b2 = dict(STEEL_TABLE_3_2 if body_2 is None else body_2)
    a = _positive("semi_axis_x", semi_axis_x)
    b = _positive("semi_axis_y", semi_axis_y)
    v1 = np.asarray(velocity_1, dtype=float)
    v2 = np.asarray(velocity_2, dtype=float)
    pe1 = peclet_number(a, v1, b1["conductivity"], b1["density"], b1["specific_heat"])
    pe2 = peclet_number(a, v2, b2["conductivity"], b2["density"], b2["specific_heat"])
    phi = b / a
    th1 = flash_temperature_number(phi, pe1, pe2, source, measure)
    th2 = flash_temperature_number(phi, pe2, pe1, source, measure)
    keff = effective_conductivity(b1["conductivity"], th1, b2["conductivity"], th2)
    return np.abs(v1 - v2) / (keff * np.sqrt(a * b))


def contact_temperature(
    friction_force,
    velocity_1,
    velocity_2,
    semi_axis_x,
    semi_axis_y,
    inlet_temperature,
    source="ellipsoidal",
    measure="max",
    body_1=None,
    body_2=None,
):
    """Contact (flash) temperature from the friction force and the surface speeds [degC].

    The coupling function of App. D: given ``F_f`` and ``v_1, v_2``, Eq. 3.34-3.36 with
    the Bos and Moes numbers of App. C.

    Parameters
    ----------
    friction_force : array_like
        Friction force whose heat enters the contact ``F_f`` [N].
    velocity_1, velocity_2 : array_like
        Signed surface velocities [m/s] (rolling-sliding: same sign).
    semi_axis_x, semi_axis_y : array_like
        Contact semi-axes [m].
    inlet_temperature : array_like
        ``T_i`` [degC].
    source, measure, body_1, body_2
        See :func:`heating_coefficient`.

    Returns
    -------
    numpy.ndarray
        ``T_f`` [degC].

    Notes
    -----
    Eq. 3.34-3.36, C.1-C.3.
    """
    c = heating_coefficient(
        velocity_1, velocity_2, semi_axis_x, semi_axis_y, source, measure, body_1, body_2
    )
    return np.asarray(inlet_temperature, dtype=float) + c * np.abs(
        np.asarray(friction_force, dtype=float)
    )


# ------------------------------------------------------------------ film thickness correction


def temperature_viscosity_coefficient(
    viscosity_inlet,
    inlet_temperature,
    temperature_viscosity_index,
    viscosity_infinity=ROELANDS_VISCOSITY_INFINITY,
):
    """Temperature coefficient of viscosity ``beta_0`` [1/K], Eq. 3.41.

    Parameters
    ----------
    viscosity_inlet : array_like
        ``eta_i`` [Pa s].
    inlet_temperature : array_like
        ``T_i`` [degC].
    temperature_viscosity_index : array_like
        Roelands ``S_0`` [-].
    viscosity_infinity : float, optional
        ``eta_inf`` [Pa s].

    Returns
    -------
    numpy.ndarray
        ``beta_0 = ln(eta_i / eta_inf) S_0 / (135 + T_i)`` [1/K], the slope
        ``-d ln(eta)/dT`` of Eq. 3.37 at ``p = 0, T = T_i``.

    Notes
    -----
    Eq. 3.41 (Johnson [48]).
    """
    eta = _positive("viscosity_inlet", viscosity_inlet)
    return (
        np.log(eta / viscosity_infinity)
        * np.asarray(temperature_viscosity_index, dtype=float)
        / (135.0 + np.asarray(inlet_temperature, dtype=float))
    )


def thermal_load_parameter(
    temperature_coefficient,
    viscosity_inlet,
    sum_velocity,
    lubricant_conductivity=LUBRICANT_CONDUCTIVITY_TABLE_3_2,
):
    """Thermal load parameter ``Q = beta_0 eta_i (v+)^2 / (4 K_lub)``, Eq. 3.40.

    Parameters
    ----------
    temperature_coefficient : array_like
        ``beta_0`` (Eq. 3.41) [1/K].
    viscosity_inlet : array_like
        ``eta_i`` [Pa s].
    sum_velocity : array_like
        ``v+`` [m/s].
    lubricant_conductivity : array_like, optional
        ``K_lub`` [W/m/K], default Table 3.2 (0.12).

    Returns
    -------
    numpy.ndarray
        ``Q`` [-].

    Notes
    -----
    Eq. 3.40.
    """
    return (
        np.asarray(temperature_coefficient, dtype=float)
        * np.asarray(viscosity_inlet, dtype=float)
        * np.asarray(sum_velocity, dtype=float) ** 2
        / (4.0 * _positive("lubricant_conductivity", lubricant_conductivity))
    )


def thermal_reduction_factor(thermal_load, slip, form="pandey"):
    """Thermal reduction factor ``C`` of the film thickness, Eq. 3.38 / 3.39.

    Parameters
    ----------
    thermal_load : array_like
        ``Q`` (Eq. 3.40) [-], >= 0.
    slip : array_like
        Slide-to-roll ratio ``S`` (Eq. 3.21) [-], in ``[0, 2]``.
    form : {"pandey", "wilson"}
        Eq. 3.38 (Pandey [51], the thesis default) or Eq. 3.39 (Wilson [53]).

    Returns
    -------
    numpy.ndarray
        ``C`` in ``(0, 1]`` [-].

    Notes
    -----
    Eq. 3.38 ``1 / (1 + 0.113 Q^0.71 (1 + 5.650 S^0.96))``; Eq. 3.39
    ``1 / (1 + 0.241 Q^0.64 (1 + 8.325 S^0.83))``.
    """
    check_option("form", form, REDUCTION_FORMS)
    q = np.asarray(thermal_load, dtype=float)
    s = np.abs(np.asarray(slip, dtype=float))
    if np.any(q < 0):
        raise ModelInputError(f"thermal_load must be >= 0, but got {thermal_load!r}.")
    if form == "pandey":
        return 1.0 / (1.0 + 0.113 * q**0.71 * (1.0 + 5.650 * s**0.96))
    return 1.0 / (1.0 + 0.241 * q**0.64 * (1.0 + 8.325 * s**0.83))


def thermal_film_thickness(
    isothermal_film_thickness,
    slip,
    sum_velocity,
    viscosity_inlet,
    inlet_temperature,
    temperature_viscosity_index,
    lubricant_conductivity=LUBRICANT_CONDUCTIVITY_TABLE_3_2,
    form="pandey",
):
    """Film thickness corrected for inlet shear heating ``C h_c`` [m], Eq. 3.38-3.41.

    Parameters
    ----------
    isothermal_film_thickness : array_like
        ``h_c`` from Eq. 3.4/3.19 with the inlet viscosity [m].
    slip : array_like
        ``S`` [-].
    sum_velocity : array_like
        ``v+`` [m/s].
    viscosity_inlet : array_like
        ``eta_i`` [Pa s].
    inlet_temperature : array_like
        ``T_i`` [degC].
    temperature_viscosity_index : array_like
        ``S_0`` [-].
    lubricant_conductivity : array_like, optional
        ``K_lub`` [W/m/K].
    form : {"pandey", "wilson"}
        Reduction factor.

    Returns
    -------
    numpy.ndarray
        ``C h_c`` [m].

    Notes
    -----
    ``C`` depends on the inlet state and the slip only (not on ``T_f``), so in the
    mixed-lubrication solve it multiplies the film of Eq. 3.19 before the load sharing
    and needs no extra loop (section 3.2.3, App. D).
    """
    beta0 = temperature_viscosity_coefficient(
        viscosity_inlet, inlet_temperature, temperature_viscosity_index
    )
    q = thermal_load_parameter(beta0, viscosity_inlet, sum_velocity, lubricant_conductivity)
    return thermal_reduction_factor(q, slip, form) * np.asarray(
        isothermal_film_thickness, dtype=float
    )


# ------------------------------------------------------------------------- App. D coupling


def solve_thermal_fixed_point(
    friction_at_temperature, heating_coefficient, inlet_temperature, xtol=1e-6, max_iter=100
):
    """Solve ``T = T_i + c F(T)`` for the contact temperature, vectorised (App. D).

    Parameters
    ----------
    friction_at_temperature : callable
        ``F(T)`` [N]: vectorised, takes an array of temperatures [degC] of the broadcast
        shape of ``heating_coefficient`` and ``inlet_temperature`` and returns the
        friction force(s) whose heat enters the contact; ``F >= 0`` and non-increasing in
        ``T`` (viscosity falls with temperature).
    heating_coefficient : array_like
        ``c = v_dif / (K_eff sqrt(ab))`` [K/N], see :func:`heating_coefficient`.
    inlet_temperature : array_like
        ``T_i`` [degC].
    xtol : float, default 1e-6
        Absolute tolerance on ``T`` [K].
    max_iter : int, default 100
        Iteration limit.

    Returns
    -------
    temperature : numpy.ndarray
        ``T_f`` [degC].
    friction : numpy.ndarray
        ``F(T_f)`` [N].

    Raises
    ------
    ConvergenceError
        If the bracket is invalid (``F`` increasing in ``T``) or the tolerance is not
        met in ``max_iter`` iterations.

    Notes
    -----
    The system Eq. 3.34 + Eq. 3.25 (App. D, Fig. D).  Plain substitution
    ``T <- T_i + c F(T)`` diverges when ``c |dF/dT| > 1`` (hot, thin films), so the root
    of ``g(T) = T - T_i - c F(T)`` is bracketed by ``[T_i, T_i + c F(T_i)]`` (``g`` is
    increasing when ``F`` is non-increasing) and found by the Illinois variant of
    regula falsi, all points at once.
    """
    c = np.asarray(heating_coefficient, dtype=float)
    ti = np.asarray(inlet_temperature, dtype=float)
    c, ti = np.broadcast_arrays(c, ti)
    lo = ti.astype(float).copy()
    f_lo = np.asarray(friction_at_temperature(lo), dtype=float) * np.ones_like(lo)
    g_lo = -c * f_lo
    hi = ti + c * f_lo
    f_hi = np.asarray(friction_at_temperature(hi), dtype=float) * np.ones_like(lo)
    g_hi = hi - ti - c * f_hi
    # F may rise with T by round-off (or by the 2e-4 of a tabulated Maxwell field):
    # within 1e-3 of the heating c F(T_i) the root is T_i + c F(T_i) itself
    slack = 1e-3 * np.abs(c * f_lo)
    flat = (g_hi < 0) & (g_hi >= -slack - 1e-12 * np.maximum(1.0, np.abs(hi)))
    g_hi = np.where(flat, 0.0, g_hi)
    if np.any(g_hi < -1e-12 * np.maximum(1.0, np.abs(hi))):
        raise ConvergenceError(
            "solve_thermal_fixed_point: the friction increases with temperature, the "
            "bracket [T_i, T_i + c F(T_i)] does not hold the root; F(T) must be "
            "non-increasing."
        )
    done = ((hi - lo) <= xtol) | flat
    t = np.where(done, hi, lo)
    f_t = np.where(done, f_hi, f_lo)
    side = np.zeros(lo.shape, dtype=int)
    for _ in range(max_iter):
        if np.all(done):
            break
        den = g_hi - g_lo
        with np.errstate(invalid="ignore", divide="ignore"):
            t_new = np.where(den > 0, hi - g_hi * (hi - lo) / den, 0.5 * (lo + hi))
        t_new = np.clip(t_new, lo, hi)
        f_new = np.asarray(friction_at_temperature(t_new), dtype=float) * np.ones_like(lo)
        g_new = t_new - ti - c * f_new
        upper = g_new > 0
        # Illinois: halve the retained end's g when the same side is kept twice
        hi = np.where(~done & upper, t_new, hi)
        g_hi = np.where(
            ~done & upper, g_new, np.where(~done & ~upper & (side == -1), 0.5 * g_hi, g_hi)
        )
        lo = np.where(~done & ~upper, t_new, lo)
        g_lo = np.where(
            ~done & ~upper, g_new, np.where(~done & upper & (side == 1), 0.5 * g_lo, g_lo)
        )
        side = np.where(upper, 1, -1)
        t = np.where(done, t, t_new)
        f_t = np.where(done, f_t, f_new)
        done = done | (np.abs(g_new) <= xtol) | ((hi - lo) <= xtol)
    if not np.all(done):
        raise ConvergenceError(
            f"solve_thermal_fixed_point did not reach xtol={xtol} K in {max_iter} iterations "
            f"for {int(np.sum(~done))} point(s)."
        )
    return t, f_t


@dataclass(frozen=True)
class ThermalFriction:
    """Result of :func:`thermal_eyring_friction`.

    Attributes
    ----------
    friction_force : numpy.ndarray
        EHL friction force ``F_f,EHL`` at the contact temperature [N].
    temperature : numpy.ndarray
        Contact oil temperature ``T_f`` [degC].
    viscosity : numpy.ndarray
        Roelands viscosity at ``P_H`` and ``T_f`` (Eq. 3.37) [Pa s].
    """

    friction_force: np.ndarray
    temperature: np.ndarray
    viscosity: np.ndarray


def thermal_eyring_friction(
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
    other_friction_force=0.0,
    source="ellipsoidal",
    measure="max",
    body_1=None,
    body_2=None,
    isothermal=False,
    xtol=1e-6,
    shear_modulus=np.inf,
    maxwell_method="analytic",
):
    """EHL friction with frictional heating: the second half of the App. D scheme.

    Given what the load-sharing solve produced (film thickness, pressure and area carried
    by the lubricant), solve Eq. 3.34 (temperature) and Eq. 3.25 with the Roelands
    viscosity of Eq. 3.37 (friction) together.

    Parameters
    ----------
    slip : array_like
        Slide-to-roll ratio ``S`` (Eq. 3.21) [-], ``0 <= S <= 2``.
    sum_velocity : array_like
        ``v+`` [m/s].
    film_thickness : array_like
        Central film thickness ``h_c`` [m] (already multiplied by the thermal factor ``C``
        of Eq. 3.38 if wanted, see :func:`thermal_film_thickness`).
    hydrodynamic_pressure : array_like
        ``P_H`` [Pa], the pressure carried by the lubricant.
    hydrodynamic_area : array_like
        ``A_H = A_nom - A_C`` [m^2].
    semi_axis_x, semi_axis_y : array_like
        Hertz semi-axes [m] (for the flash temperature).
    eyring_stress : array_like
        ``tau_0`` [Pa].
    viscosity_inlet : array_like
        ``eta_i`` at ``T_i`` and ambient pressure [Pa s].
    inlet_temperature : array_like
        ``T_i`` [degC].
    pressure_viscosity_index, temperature_viscosity_index : array_like
        Roelands ``z`` and ``S_0`` [-].
    other_friction_force : array_like, default 0
        Temperature-independent friction also heating the contact, e.g. the BL part
        ``F_f,BL`` (Eq. 3.29) [N].  Eq. 3.35 takes "the friction force in contact"; App.
        D couples only ``F_f,EHL``.  Pass ``F_f,BL`` here to heat with the total.
    source, measure, body_1, body_2
        See :func:`heating_coefficient`.
    isothermal : bool, default False
        Skip the heating (``T_f = T_i``), for comparison.
    xtol : float
        Temperature tolerance [K].
    shear_modulus : array_like, default inf
        ``G'`` of a Maxwell-Eyring layer [Pa]; ``inf`` (per element) is the Eyring
        layer of Eq. 3.25.
    maxwell_method : {"analytic", "table"}
        The App. H field by quadrature, or its table
        (:func:`trispec.model.viscoelastic.eyring_ellipse_friction_table`, within
        2e-4, some 20 times faster; the rheology inversion uses it).

    Returns
    -------
    ThermalFriction

    Notes
    -----
    Eq. 3.22-3.25 (Eyring with ``arcsinh``, as Eq. 3.23), 3.34-3.37, 3.51 (the surface
    velocities ``v_1,2 = v+ (2 +- S)/4``), App. C and App. D.  A finite ``G'``: Eq.
    6.2, 6.14, 6.17 (App. H analytic field,
    :func:`trispec.model.viscoelastic.viscoelastic_friction_force`) with the Roelands
    viscosity of Eq. 3.37 at the contact temperature, the force scaled by
    ``A_H / (pi a b)``, and the same App. D coupling.  Section 7.2.2 asks for this
    combination (viscoelastic layer + Bos-Moes heating) as further research; here it
    is the plain composition of the two models.
    """
    s = np.asarray(slip, dtype=float)
    vp = np.asarray(sum_velocity, dtype=float)
    if np.any((s < 0) | (s > 2)):
        raise ModelInputError(f"slip (Eq. 3.21) must be within [0, 2], but got {slip!r}.")
    h = _positive("film_thickness", film_thickness)
    v1 = vp * (2.0 + s) / 4.0
    v2 = vp * (2.0 - s) / 4.0
    vdif = np.abs(v1 - v2)
    gd = vdif / h
    area = np.asarray(hydrodynamic_area, dtype=float)
    other = np.abs(np.asarray(other_friction_force, dtype=float))

    def viscosity(temp):
        return roelands_viscosity_thermal(
            hydrodynamic_pressure,
            temp,
            viscosity_inlet,
            inlet_temperature,
            pressure_viscosity_index,
            temperature_viscosity_index,
        )

    g = np.asarray(shear_modulus, dtype=float)
    maxwell = ~np.isinf(g)
    if maxwell.any():
        from trispec.model.viscoelastic import viscoelastic_friction_force

        g_finite = np.where(maxwell, g, 1e9)          # no inf into the App. H field
        scale = area / (np.pi * np.asarray(semi_axis_x, dtype=float)
                        * np.asarray(semi_axis_y, dtype=float))

    def friction(temp):
        eta = viscosity(temp)
        f = area * eyring_shear_stress(gd, eta, eyring_stress)
        if maxwell.any():
            fm = scale * viscoelastic_friction_force(gd, eta, eyring_stress, g_finite, vp,
                                                     semi_axis_x, semi_axis_y, law="eyring",
                                                     method=maxwell_method)
            f = np.where(maxwell, fm, f)
        return f

    ti = np.asarray(inlet_temperature, dtype=float)
    c = heating_coefficient(v1, v2, semi_axis_x, semi_axis_y, source, measure, body_1, body_2)
    shape = np.broadcast_shapes(c.shape, ti.shape, np.shape(friction(ti)), other.shape)
    c = np.broadcast_to(c, shape)
    ti_b = np.broadcast_to(ti, shape)
    if isothermal:
        temp = ti_b.astype(float)
    else:
        temp, _ = solve_thermal_fixed_point(lambda t: friction(t) + other, c, ti_b, xtol=xtol)
    return ThermalFriction(
        friction_force=np.broadcast_to(friction(temp), shape).copy(),
        temperature=temp,
        viscosity=np.broadcast_to(viscosity(temp), shape).copy(),
    )


# --------------------------------------------------- hooks for trispec.model.mixed


def _system_thermal_inputs(system):
    ti = getattr(system, "inlet_temperature", None)
    s0 = getattr(system, "temperature_viscosity_index", None)
    if ti is None or s0 is None:
        raise ModelInputError(
            "The thermal model needs the system's inlet_temperature [degC] and "
            f"temperature_viscosity_index S_0 [-], but got {ti!r} and {s0!r}."
        )
    return float(ti), float(s0)


def thermal_film_reduction(form="pandey", lubricant_conductivity=LUBRICANT_CONDUCTIVITY_TABLE_3_2):
    """Make a ``film_reduction`` hook for ``mixed.mixed_friction``: Eq. 3.38-3.41.

    Parameters
    ----------
    form : {"pandey", "wilson"}
        Eq. 3.38 (default, as the thesis from section 3.2.4 on) or Eq. 3.39.
    lubricant_conductivity : float
        ``K_lub`` [W/m/K], default Table 3.2.

    Returns
    -------
    callable
        ``hook(state) -> C``: takes the mixed model's ``FilmState`` (fields
        ``system``, ``sum_velocity``, ``slip``) and returns the factor ``C`` multiplying
        the central film inside the load-sharing solve.  The system must carry
        ``viscosity`` (``eta_i``), ``inlet_temperature`` and
        ``temperature_viscosity_index``.

    Notes
    -----
    Section 3.2.3: ``C`` depends on the inlet state and the slip, not on ``T_f``, so
    it enters the load sharing directly (App. D).
    """
    check_option("form", form, REDUCTION_FORMS)

    def hook(state):
        ti, s0 = _system_thermal_inputs(state.system)
        beta0 = temperature_viscosity_coefficient(
            state.system.viscosity,
            ti,
            s0,
            getattr(state.system, "viscosity_infinity", ROELANDS_VISCOSITY_INFINITY),
        )
        q = thermal_load_parameter(
            beta0, state.system.viscosity, state.sum_velocity, lubricant_conductivity
        )
        return thermal_reduction_factor(q, state.slip, form)

    return hook


def thermal_ehl_friction(
    source="ellipsoidal", measure="max", body_1=None, body_2=None, heat_from="ehl", xtol=1e-6
):
    """Make an ``ehl_friction`` hook for :func:`trispec.model.mixed.mixed_friction` (App. D).

    Parameters
    ----------
    source, measure : str
        Table C.1 case (default semi-ellipsoidal source, maximum rise, as the thesis
        from Fig. 3.23 on).
    body_1, body_2 : dict, optional
        Thermal properties of the bodies (default Table 3.2 steel).
    heat_from : {"ehl", "total"}
        Heat the contact with ``F_f,EHL`` only (App. D couples Eq. 3.34 with Eq. 3.25)
        or with ``F_f,EHL + F_f,BL`` (Eq. 3.35 says "the friction force in contact"; the
        BL part is Eq. 3.29 from the state's asperity load).
    xtol : float
        Temperature tolerance [K].

    Returns
    -------
    callable
        ``hook(state) -> F_f,EHL [N]`` taking the mixed model's
        ``MixedLubricationState`` (fields ``slip``, ``sum_velocity``, ``film_thickness``,
        ``hydrodynamic_pressure``, ``hydrodynamic_area``, ``asperity_load``,
        ``eyring_stress``, ``contact``, ``system``).

    Notes
    -----
    Eq. 3.23-3.25, 3.34-3.37, App. C and D via :func:`thermal_eyring_friction`.
    """
    check_option("heat_from", heat_from, ("ehl", "total"))

    def hook(st):
        sy = st.system
        ti, s0 = _system_thermal_inputs(sy)
        other = 0.0
        if heat_from == "total":
            other = (
                sy.boundary_friction
                * np.asarray(st.asperity_load, dtype=float)
                * (2.0 / np.pi)
                * np.arctan(
                    0.5 * np.pi * np.asarray(st.slip, dtype=float) / sy.elastic_plastic_slip
                )
            )
        r = thermal_eyring_friction(
            st.slip,
            st.sum_velocity,
            st.film_thickness,
            st.hydrodynamic_pressure,
            st.hydrodynamic_area,
            st.contact.semi_axis_x,
            st.contact.semi_axis_y,
            st.eyring_stress,
            sy.viscosity,
            ti,
            sy.pressure_viscosity_index,
            s0,
            other_friction_force=other,
            source=source,
            measure=measure,
            body_1=body_1,
            body_2=body_2,
            xtol=xtol,
        )
        hook.last_temperature = r.temperature
        return r.friction_force

    hook.last_temperature = None
    return hook


__all__ = [
    "HEAT_SOURCES",
    "LUBRICANT_CONDUCTIVITY_TABLE_3_2",
    "REDUCTION_FORMS",
    "ROELANDS_REFERENCE_PRESSURE",
    "STEEL_TABLE_3_2",
    "TEMPERATURE_MEASURES",
    "TEMPERATURE_NUMBERS",
    "ThermalFriction",
    "contact_temperature",
    "effective_conductivity",
    "flash_temperature",
    "flash_temperature_number",
    "heating_coefficient",
    "high_peclet_number",
    "peclet_number",
    "shape_factor",
    "solve_thermal_fixed_point",
    "temperature_numbers",
    "temperature_viscosity_coefficient",
    "thermal_ehl_friction",
    "thermal_eyring_friction",
    "thermal_film_reduction",
    "thermal_film_thickness",
    "thermal_load_parameter",
    "thermal_reduction_factor",
]
