"""A full-size wheel on the rail: contact, traction and braking (thesis ch. 2, 5.4.2.1, 7.3.2).

The rheology of a layer found on the measuring wheel (``trispec.model.layer``) predicts
the traction curve of the same layer under a full-size wheel.  The full-size contact is
the S1002 wheel on the UIC60 rail of thesis section 2.1.1 (App. F): rolling radius
460 mm, rail inclined at 1/40, the profile radii at the contact point of Table 2.1 for a
lateral shift of the wheelset, and a stated wheel load (default 90 kN, the total of
Table 2.3).  The Hertz ellipse of these radii reproduces Table 2.2 (a, b within 2 %,
p_0 within 1.3 %; the thesis used the Reussner approximations).

The default lateral shift is 0 mm, the centred wheelset (section 2.1.2: the contact is
then a pair of ellipses, whose equivalent ellipse of Table 2.3 has p_0 = 755 MPa; the
single Hertz ellipse at the contact point has 746 MPa, so the mean pressure, which sets
the layer's viscosity, is the same within 1.2 %).

Braking quantities (section 7.3.2.1): the wheel-slide protection (WSP) works at 15 %
slip; the thesis proposes 5 %.  The braking gain of moving the set point from ``s_old``
to ``s_new`` is ``|f(s_new)| / |f(s_old)| - 1``, the relative increase of the
adhesion the brake can use.  The curves are treated as odd in slip (braking side equal
to the traction side), as Eq. 5.2 and the layer model are.

Units: SI inside; ``slip_pct`` (field creepage, per cent) and ``speed_kmh`` at the edges.
"""

from __future__ import annotations

import numpy as np

from trispec.model.contact import combined_radii, hertz_contact, reduced_modulus
from trispec.model.empirical import lognormal_traction
from trispec.model.errors import ModelInputError
from trispec.model.layer import (
    MeasuringContact,
    bl_cof,
    contact_from_radii,
    ehl_cof,
)
from trispec.model.parameters import TRISPEC_WHEEL

__all__ = [
    "DETECTION_SLIP_PCT",
    "FULL_SIZE_WHEEL_LOAD",
    "KEY_POINT_NAMES",
    "PROPOSED_SET_POINT_PCT",
    "S1002_ROLLING_RADIUS",
    "TABLE_2_1",
    "TABLE_2_2",
    "WSP_SET_POINT_PCT",
    "braking_gain",
    "layers_cof",
    "lognormal_key_points",
    "s1002_uic60_contact",
    "s1002_uic60_hertz",
    "traction_key_points",
]

#: Rolling radius of the S1002 wheel [m] (section 2.1.1: "a radius in rolling direction
#: of 460 mm"; section 2.1.2 says "460 mm in diameter", but only the radius reproduces
#: Table 2.2).
S1002_ROLLING_RADIUS = 0.460

#: Wheel load of the full-size predictions [N]: 90 kN per wheel (Table 2.3's total, the
#: load with which Table 2.1 gives Table 2.2).
FULL_SIZE_WHEEL_LOAD = 90e3

#: Slip of today's wheel-slide protection [%] (sections 5.4.8, 7.3.2.1).
WSP_SET_POINT_PCT = 15.0

#: The set point the thesis proposes [%] (section 7.3.2.1).
PROPOSED_SET_POINT_PCT = 5.0

#: Slip of the low-friction detector [%] (section 7.3.2.2: "say 1 %").
DETECTION_SLIP_PCT = 1.0

#: Table 2.1 (left wheel, S1002 on UIC60 inclined 1/40): lateral shift of the wheelset
#: ``dy`` [mm] -> (wheel profile radius ``R_wy``, rail profile radius ``R_ry``) [m] at
#: the contact point (negative: concave).  Table 2.1's printed ``R_y`` column is not
#: used: on the flange rows it does not follow from these two (docs/thesis-findings.md).
TABLE_2_1 = {
    3: (-0.890, 0.300),
    2: (-0.655, 0.300),
    1: (-0.506, 0.300),
    0: (-0.390, 0.300),
    -1: (-0.199, 0.080),
    -2: (-0.180, 0.080),
    -3: (-0.160, 0.080),
    -4: (-0.138, 0.080),
    -5: (-0.112, 0.080),
}

#: Table 2.2 (Hertz columns): ``dy`` [mm] -> (a [m], b [m], p_0 [Pa]), for the tests.
TABLE_2_2 = {
    3: (6.5e-3, 6.4e-3, 1028e6),
    2: (6.3e-3, 7.1e-3, 961e6),
    1: (6.0e-3, 8.2e-3, 879e6),
    0: (5.4e-3, 10.7e-3, 746e6),
    -1: (7.8e-3, 3.4e-3, 1617e6),
    -2: (7.7e-3, 3.5e-3, 1574e6),
    -3: (7.6e-3, 3.7e-3, 1515e6),
    -4: (7.4e-3, 4.1e-3, 1425e6),
    -5: (7.1e-3, 4.9e-3, 1246e6),
}

#: Names of the key points :func:`traction_key_points` returns, in order.
KEY_POINT_NAMES = ("f_max", "slip_at_f_max_pct", "f_at_1_pct", "f_at_5_pct", "f_at_15_pct")


def _radii(lateral_shift_mm):
    try:
        rwy, rry = TABLE_2_1[int(lateral_shift_mm)]
    except (KeyError, ValueError, TypeError):
        raise ModelInputError(
            f"Invalid lateral_shift_mm {lateral_shift_mm!r}. Allowed values are "
            f"{', '.join(str(k) for k in TABLE_2_1)} (the rows of thesis Table 2.1)."
        ) from None
    return rwy, rry


def s1002_uic60_hertz(
    lateral_shift_mm=0,
    normal_load=FULL_SIZE_WHEEL_LOAD,
    *,
    youngs_modulus_pa=TRISPEC_WHEEL.youngs_modulus_pa,
    poisson_ratio=TRISPEC_WHEEL.poisson_ratio,
    approximation="exact",
):
    """Hertz contact of the S1002 wheel on the UIC60 rail (Table 2.1 -> Table 2.2).

    Parameters
    ----------
    lateral_shift_mm : int
        Lateral shift of the wheelset ``dy`` [mm], a row of :data:`TABLE_2_1` (3 .. -5).
    normal_load : float
        Wheel load [N] (default 90 kN).
    youngs_modulus_pa, poisson_ratio : float
        Steel of wheel and rail (210 GPa, 0.3).
    approximation : {"exact", "reussner"}
        As :func:`trispec.model.contact.hertz_contact`.

    Returns
    -------
    trispec.model.contact.HertzContact

    Notes
    -----
    Wheel ``R_1x`` = 460 mm, ``R_1y = R_wy``; rail flat along x, ``R_2y = R_ry``;
    Eq. E.15 for the combined radii and Eq. E.1-E.14 for the ellipse.

    Examples
    --------
    >>> c = s1002_uic60_hertz(3)
    >>> round(float(c.semi_axis_x) * 1e3, 1), round(float(c.max_pressure) / 1e6)
    (6.5, 1037)
    """
    rwy, rry = _radii(lateral_shift_mm)
    rx, ry = combined_radii(S1002_ROLLING_RADIUS, rwy, np.inf, rry)
    e = reduced_modulus(youngs_modulus_pa, poisson_ratio, youngs_modulus_pa, poisson_ratio)
    return hertz_contact(rx, ry, normal_load, e, approximation)


def s1002_uic60_contact(
    lateral_shift_mm=0,
    normal_load=FULL_SIZE_WHEEL_LOAD,
    *,
    youngs_modulus_pa=TRISPEC_WHEEL.youngs_modulus_pa,
    poisson_ratio=TRISPEC_WHEEL.poisson_ratio,
) -> MeasuringContact:
    """The full-size contact as the layer forward model takes it.

    Parameters
    ----------
    lateral_shift_mm : int
        Row of :data:`TABLE_2_1` (default 0: the centred wheelset, see the module notes).
    normal_load : float
        Wheel load [N] (default 90 kN per wheel).
    youngs_modulus_pa, poisson_ratio : float
        Steel (210 GPa, 0.3).

    Returns
    -------
    trispec.model.layer.MeasuringContact
        For :func:`trispec.model.layer.layer_cof` in place of the measuring wheel.

    Examples
    --------
    >>> c = s1002_uic60_contact()
    >>> round(c.mean_pressure / 1e6)
    501
    """
    rwy, rry = _radii(lateral_shift_mm)
    rx, ry = combined_radii(S1002_ROLLING_RADIUS, rwy, np.inf, rry)
    e = reduced_modulus(youngs_modulus_pa, poisson_ratio, youngs_modulus_pa, poisson_ratio)
    return contact_from_radii(float(rx), float(ry), normal_load, float(e))


def layers_cof(rheologies, slip_pct, speed_kmh, contact):
    """COF of many layers on one contact, in one vectorised call per model [-].

    Parameters
    ----------
    rheologies : sequence of LayerRheology
        ``K`` layers (any mix of ``bl``, ``eyring``, ``maxwell``).
    slip_pct : array_like
        ``(n,)`` field creepage [%].
    speed_kmh : array_like
        Train speed [km/h], scalar or ``(K,)``.
    contact : MeasuringContact or sequence of MeasuringContact
        One contact for all (e.g. :func:`s1002_uic60_contact`) or one per layer.

    Returns
    -------
    numpy.ndarray
        ``(K, n)``: row ``k`` equals
        ``layer_cof(rheologies[k], slip_pct, speed_kmh[k], contact)``.

    Notes
    -----
    The forward model of the inversion, :func:`trispec.model.layer.layer_cof`
    (full film, frictional heating when ``heating``).  The BL rows go through
    :func:`~trispec.model.layer.bl_cof` in one call with the parameters stacked as
    ``(K, 1)`` columns; the Eyring / Maxwell-Eyring rows one curve at a time, each
    curve's slips in one call: the thermal fixed point of a stacked batch iterates
    until its slowest member has converged, and measured on 40 full-size curves of
    160 slips the stacked call took 1.7 s against 0.96 s one by one.
    """
    rs = list(rheologies)
    sp = np.asarray(slip_pct, dtype=float).reshape(-1)
    v = np.broadcast_to(np.asarray(speed_kmh, dtype=float), (len(rs),))
    out = np.full((len(rs), sp.size), np.nan)
    if not rs:
        return out
    bl = np.array([r.model == "bl" for r in rs])
    if bl.any():
        fc = np.array([r.boundary_friction for r, b in zip(rs, bl, strict=True) if b])[:, None]
        sep = np.array([r.elastic_plastic_slip for r, b in zip(rs, bl, strict=True) if b])[:, None]
        out[bl] = bl_cof(sp[None, :], fc, sep)
    for k in np.nonzero(~bl)[0]:
        r = rs[k]
        out[k] = ehl_cof(
            sp,
            v[k],
            contact if isinstance(contact, MeasuringContact) else contact[k],
            r.eyring_stress,
            r.viscosity,
            r.pressure_viscosity_index,
            r.temperature_viscosity_index if r.heating else 1.0,
            r.inlet_temperature,
            r.shear_modulus if r.model == "maxwell" else np.inf,
            r.heating,
            oil_inlet_thickness=getattr(r, "oil_inlet_thickness", None),
        )
    return out


def traction_key_points(slip_pct, cof):
    """Maximum, slip at the maximum and the COF at 1, 5 and 15 % of sampled curves.

    Parameters
    ----------
    slip_pct : array_like
        ``(n,)`` increasing positive slips [%]; they must reach 15 %.
    cof : array_like
        ``(..., n)`` COF on those slips [-] (magnitudes are used).

    Returns
    -------
    dict
        :data:`KEY_POINT_NAMES` -> ``(...)`` arrays.  ``slip_at_f_max_pct`` is refined by
        a parabola through the three samples around the largest (in ``ln S``; exact for
        Eq. 5.2, whose logarithm is a parabola in ``ln S``), ``f_max`` by the same
        parabola; the other points interpolate linearly in ``ln S``.

    Raises
    ------
    ModelInputError
        If the slips are not increasing, positive and reaching 15 %.
    """
    s = np.asarray(slip_pct, dtype=float)
    f = np.abs(np.asarray(cof, dtype=float))
    if s.ndim != 1 or s.size < 3 or not (np.all(np.diff(s) > 0) and s[0] > 0):
        raise ModelInputError("slip_pct must be increasing positive slips [%], at least 3.")
    if s[-1] < WSP_SET_POINT_PCT:
        raise ModelInputError(f"slip_pct must reach {WSP_SET_POINT_PCT} %, got {s[-1]} %.")
    x = np.log(s)
    i = np.clip(np.argmax(f, axis=-1), 1, s.size - 2)
    x0, x1, x2 = x[i - 1], x[i], x[i + 1]
    y0, y1, y2 = (np.take_along_axis(f, (i + d)[..., None], -1)[..., 0] for d in (-1, 0, 1))
    # vertex of the parabola through (x0,y0), (x1,y1), (x2,y2)
    d01, d12 = (y1 - y0) / (x1 - x0), (y2 - y1) / (x2 - x1)
    curv = (d12 - d01) / (x2 - x0)
    with np.errstate(divide="ignore", invalid="ignore"):
        xv = 0.5 * (x0 + x1) - d01 / (2.0 * curv)
    ok = (curv < 0) & (xv >= x0) & (xv <= x2)
    xv = np.where(ok, xv, x1)
    fv = np.where(ok, y0 + d01 * (xv - x0) + curv * (xv - x0) * (xv - x1), y1)
    # a curve still rising at the last slip has its maximum there
    last = np.argmax(f, axis=-1) == s.size - 1
    xv = np.where(last, x[-1], xv)
    fv = np.where(last, f[..., -1], fv)

    def at(p):
        j = np.searchsorted(x, np.log(p))
        j = int(np.clip(j, 1, s.size - 1))
        t = (np.log(p) - x[j - 1]) / (x[j] - x[j - 1])
        return f[..., j - 1] + t * (f[..., j] - f[..., j - 1])

    return {
        "f_max": fv,
        "slip_at_f_max_pct": np.exp(xv),
        "f_at_1_pct": at(DETECTION_SLIP_PCT),
        "f_at_5_pct": at(PROPOSED_SET_POINT_PCT),
        "f_at_15_pct": at(WSP_SET_POINT_PCT),
    }


def lognormal_key_points(a, b, c):
    """The key points of :func:`traction_key_points` for Eq. 5.2 fits, in closed form.

    Parameters
    ----------
    a, b, c : array_like
        Eq. 5.2 parameters (``a = f_max``, maximum at ``S = exp(b)`` per cent).

    Returns
    -------
    dict
        :data:`KEY_POINT_NAMES` -> arrays broadcast over the inputs.

    Examples
    --------
    >>> k = lognormal_key_points(0.37, 0.98, 7.58)  # Table 5.5 High 1
    >>> round(float(k["f_at_15_pct"]), 3)  # Table 5.4: 0.25
    0.25
    """
    a, b, c = (np.asarray(v, dtype=float) for v in (a, b, c))
    return {
        "f_max": np.abs(a) + 0.0 * b * c,
        "slip_at_f_max_pct": np.exp(b) + 0.0 * a * c,
        "f_at_1_pct": np.abs(lognormal_traction(DETECTION_SLIP_PCT, a, b, c)),
        "f_at_5_pct": np.abs(lognormal_traction(PROPOSED_SET_POINT_PCT, a, b, c)),
        "f_at_15_pct": np.abs(lognormal_traction(WSP_SET_POINT_PCT, a, b, c)),
    }


def braking_gain(f_new, f_old):
    """Braking gain of moving the WSP set point: ``|f_new| / |f_old| - 1`` [-].

    Parameters
    ----------
    f_new : array_like
        COF at the new set point (e.g. 5 %, or the optimum slip) [-].
    f_old : array_like
        COF at the old set point (15 %) [-].

    Returns
    -------
    numpy.ndarray
        The relative increase of the usable adhesion (section 7.3.2.1); NaN where
        ``f_old`` is 0.

    Examples
    --------
    >>> round(float(braking_gain(0.35, 0.25)), 2)
    0.4
    """
    fn = np.abs(np.asarray(f_new, dtype=float))
    fo = np.abs(np.asarray(f_old, dtype=float))
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(fo > 0, fn / fo - 1.0, np.nan)
