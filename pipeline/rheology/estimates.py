"""Closed-form estimates from a curve: the tangent method, the initial slope, App. J.

They give the starting values of the least-squares fits (``invert``) and are reported
beside them (status ``estimate``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from trispec.model.film import (
    ROELANDS_REFERENCE_PRESSURE,
    ROELANDS_VISCOSITY_INFINITY,
    central_film_thickness,
    roelands_pressure_viscosity_coefficient,
)
from trispec.model.layer import (
    DEFAULT_VISCOSITY,
    MeasuringContact,
    RheologyError,
    layer_film_thickness,
    operating_points,
)
from trispec.model.mixed import slide_to_roll_ratio
from trispec.model.viscoelastic import shear_modulus_from_slope_pct

from .prepare import PreparedCurve

__all__ = [
    "TangentResult",
    "app_j_shear_modulus",
    "bl_start",
    "eyring_start",
    "eyring_tangent",
    "initial_slope_per_pct",
    "shear_stress_and_rate",
    "z_from_apparent_viscosity",
]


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
    sp, s, vp = operating_points(slip_pct, speed_kmh)
    h = layer_film_thickness(contact, vp, s, viscosity, pressure_viscosity_index, 0.0, 1.0, False)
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

    Raises
    ------
    RheologyError
        With too few points, or where the stress does not rise with the rate.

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
    if not -700.0 < ln_gd0 < 700.0:  # a slope near 0: the tangent crosses tau = 0 nowhere
        raise RheologyError(
            f"The tangent of slope {tau0:.3g} Pa crosses zero stress at ln(gammadot) = "
            f"{ln_gd0:.3g}: no Eyring behaviour to read (Eq. 4.4)."
        )
    return TangentResult(
        eyring_stress=tau0,
        apparent_viscosity=tau0 / (2.0 * math.exp(ln_gd0)),
        log_rate_inflection=float(xk),
        inflection_inside=bool(0 < k < grid.size - 1),
    )


def z_from_apparent_viscosity(apparent_viscosity, mean_pressure, viscosity=DEFAULT_VISCOSITY):
    """Roelands ``z`` that makes ``eta(p_m)`` equal an apparent viscosity [-].

    Parameters
    ----------
    apparent_viscosity : array_like
        ``eta(p_m)`` [Pa s] (at least ``1.0001 viscosity`` is used).
    mean_pressure : array_like
        ``p_m`` [Pa].
    viscosity : float
        ``eta_0`` [Pa s].

    Returns
    -------
    numpy.ndarray

    Notes
    -----
    Eq. 3.3 solved for ``z``:
    ``z = ln(1 + ln(eta/eta_0) / ln(eta_0/eta_inf)) / ln(1 + p_m / p_r)``.
    """
    ratio = np.log(np.maximum(apparent_viscosity, viscosity * 1.0001) / viscosity)
    return np.log1p(ratio / np.log(viscosity / ROELANDS_VISCOSITY_INFINITY)) / np.log1p(
        mean_pressure / ROELANDS_REFERENCE_PRESSURE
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


def app_j_shear_modulus(curve: PreparedCurve, speed_kmh, contact: MeasuringContact, viscosity, z):
    """App. J shear modulus ``G'`` of a layer from the initial slope of its curve [Pa].

    Parameters
    ----------
    curve : PreparedCurve
    speed_kmh : float
        Train speed [km/h] (``v+ = 2 v``).
    contact : MeasuringContact
    viscosity, z : float
        ``eta_0`` [Pa s] and Roelands ``z`` [-] of the Nijenbanning film.

    Returns
    -------
    float

    Notes
    -----
    Eq. J.4 (``model.viscoelastic.shear_modulus_from_slope_pct``) with
    :func:`initial_slope_per_pct` and the isothermal film of Eq. 3.4-3.10.
    """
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


def bl_start(curve: PreparedCurve) -> list:
    """Starting ``[f_C, ln S_ep]`` of a BL fit: the plateau and the slip at half of it."""
    s = slide_to_roll_ratio(curve.slip_pct)
    fc0 = max(float(np.quantile(curve.cof, 0.9)), 2e-3)
    half = s[np.argmin(np.abs(curve.cof - 0.5 * fc0))]
    return [fc0, math.log(max(half, 1e-4))]


def eyring_start(curve: PreparedCurve, speed_kmh, contact: MeasuringContact, viscosity):
    """Starting ``tau_0`` [Pa] and ``z`` [-] of an Eyring fit by the tangent method.

    Returns
    -------
    tangent : TangentResult or None
        ``None`` where the tangent method finds nothing to read.
    eyring_stress, pressure_viscosity_index : float
        From :func:`eyring_tangent` and :func:`z_from_apparent_viscosity`, else a
        third of the largest ``tau_H`` and 0.45.
    """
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
