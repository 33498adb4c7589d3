"""A layer's traction curve on other wheels and at other temperatures (sections 5.4, 7.2).

A rheology extracted on the measuring wheel (``trispec.model.layer``) predicts the
traction curve of the same layer on a full-size wheel (Table 5.1, Fig. 5.12) and at
another ambient temperature (section 7.2.2, Fig. 7.6).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from trispec.model.layer import (
    LayerRheology,
    MeasuringContact,
    RheologyError,
    ehl_cof,
    full_size_contact,
    inlet_viscosity_at,
    layer_cof,
    measuring_contact,
)
from trispec.model.parameters import TABLE_5_1, TRISPEC_WHEEL

__all__ = [
    "TABLE_5_1",
    "TemperatureSensitivity",
    "predict_traction_curve",
    "temperature_sensitivity",
    "wheel_scale_curves",
]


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
        Default :func:`~trispec.model.layer.full_size_contact` (Table 5.1 row 1:
        R_wx = 475 mm flat profile, 77.5 kN, p_m ~ 750 MPa).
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


def wheel_scale_curves(
    rheology: LayerRheology,
    slip_pct,
    speed_kmh,
    geometries=TABLE_5_1,
    rail_profile_radius_m=TRISPEC_WHEEL.rail_profile_radius_m,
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
        Default :data:`~trispec.model.parameters.TABLE_5_1`.
    rail_profile_radius_m : float
        Rail crown [m] (default that of
        :data:`~trispec.model.parameters.TRISPEC_WHEEL`, 300 mm).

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
        Default: :data:`~trispec.model.parameters.TRISPEC_WHEEL` at its nominal
        1.2 kN.

    Returns
    -------
    TemperatureSensitivity

    Raises
    ------
    RheologyError
        For a BL layer (no temperature dependence in the model).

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
    c = measuring_contact(TRISPEC_WHEEL, TRISPEC_WHEEL.normal_load) if contact is None else contact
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
