"""Layers defined by a rheology: traction curves from the friction model, not Eq. 5.2.

A layer is a BL (``f_C``, ``S_ep``), Eyring (``tau_0``, ``eta_0``, ``z``, ``S_0``) or
Maxwell-Eyring (plus ``G'``) parameter set; its COF at the measuring wheel follows from
the forward model of :mod:`trispec.model.layer` (``layer_cof``: Hertz contact of the
wheel from the calibration, Nijenbanning film, Eyring / Maxwell shear with frictional
heating) at the sample's slip and train speed and the nominal load.

How the simulator uses it (``simulator/run.py``): a class in
``SimConfig.curve_classes`` may be a :class:`RheologyCurveClass`; for the samples of
its cycles the COF is ``rheology_cof(cls.rheology, slip_pct, speed_kmh, Fn, cal)``
instead of Eq. 5.2 (:func:`cof_for_class` does the dispatch).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from trispec.model.empirical import lognormal_traction
from trispec.model.layer import LayerRheology, layer_cof, measuring_contact
from trispec.model.parameters import TRISPEC_WHEEL

from .config import CurveClass

#: Calibration keys the contact needs, with the thesis wheel (``TRISPEC_WHEEL``) as default.
DEFAULT_GEOMETRY = TRISPEC_WHEEL.geometry()


MAXWELL_SLIP_QUANTUM_PCT = 0.002
"""Slip cell [%] of the Maxwell-Eyring COF evaluation on many samples."""

MAXWELL_SPEED_QUANTUM_KMH = 0.25
"""Speed cell [km/h] of the same."""


def _geometry(calibration):
    """Wheel/rail geometry from a Calibration, a calibration.toml dict, or defaults."""
    g = dict(DEFAULT_GEOMETRY)
    if calibration is None:
        return g
    if hasattr(calibration, "wheel_diameter_m"):
        return {k: float(getattr(calibration, k)) for k in g}
    c = calibration  # the nested calibration.toml mapping of the simulator
    pick = {
        "wheel_diameter_m": ("measuring_wheel", "diameter_m"),
        "wheel_profile_radius_m": ("measuring_wheel", "profile_radius_m"),
        "rail_profile_radius_m": ("rail", "profile_radius_m"),
        "youngs_modulus_pa": ("material", "youngs_modulus_pa"),
        "poisson_ratio": ("material", "poisson_ratio"),
    }
    for k, (sec, key) in pick.items():
        if isinstance(c.get(sec), dict) and key in c[sec]:
            g[k] = float(c[sec][key])
    return g


def as_rheology(rheology):
    """Return a ``LayerRheology`` from itself, a LAYERS name or a mapping with ``model``."""
    if isinstance(rheology, LayerRheology):
        return rheology
    if isinstance(rheology, str):
        return LayerRheology.from_parameter_set(rheology)
    d = dict(rheology)
    model = d.pop("model", None)
    return LayerRheology.from_parameter_set(d, model=model)


def rheology_cof(
    rheology, slip_pct, speed_kmh, normal_load=TRISPEC_WHEEL.normal_load, calibration=None
):
    """COF of a rheology-defined layer at the measuring wheel [-].

    Parameters
    ----------
    rheology : LayerRheology, str or mapping
        ``LayerRheology``, a ``model.parameters.LAYERS`` name (e.g. ``"table_6_4_ref"``)
        or a mapping of its fields with ``model`` in {"bl", "eyring", "maxwell"}.
    slip_pct : array_like
        Field creepage [%] (signed; braking gives negative COF).
    speed_kmh : array_like
        Train speed [km/h], broadcast with ``slip_pct``; where it is below 1 km/h the
        COF is 0 (slip is undefined at standstill).
    normal_load : float
        Nominal ``F_z`` [N] for the contact (default that of ``TRISPEC_WHEEL``, 1.2 kN).
    calibration : Calibration or dict, optional
        Wheel diameter and crown radius, rail crown radius, steel (default: the
        thesis wheel ``trispec.model.parameters.TRISPEC_WHEEL``, 0.1 m / 0.05 m /
        0.3 m, E = 210 GPa, nu = 0.3).

    Returns
    -------
    numpy.ndarray
        COF, shape of ``broadcast(slip_pct, speed_kmh)``.
    """
    r = as_rheology(rheology)
    contact = measuring_contact(None, float(normal_load), **_geometry(calibration))
    sp = np.asarray(slip_pct, dtype=float)
    v = np.asarray(speed_kmh, dtype=float)
    sp, v = np.broadcast_arrays(sp, v)
    out = np.zeros(sp.shape)
    ok = (v >= 1.0) & (np.abs(sp) > 0) & np.isfinite(sp) & (sp > -150)
    if not ok.any():
        return out
    if r.model == "maxwell" and ok.sum() > 2000:
        # the App. H field inside the heating fixed point costs ~70 us a point: evaluate
        # once per (slip to MAXWELL_SLIP_QUANTUM_PCT, speed to MAXWELL_SPEED_QUANTUM_KMH)
        # cell (COF error < 1e-4: the Maxwell curve starts with a small slope)
        q = np.stack(
            [
                np.round(sp[ok] / MAXWELL_SLIP_QUANTUM_PCT),
                np.round(v[ok] / MAXWELL_SPEED_QUANTUM_KMH),
            ],
            axis=1,
        )
        cells, inverse = np.unique(q, axis=0, return_inverse=True)
        f = layer_cof(
            r,
            cells[:, 0] * MAXWELL_SLIP_QUANTUM_PCT,
            cells[:, 1] * MAXWELL_SPEED_QUANTUM_KMH,
            contact,
        )
        out[ok] = f[inverse.ravel()]
        return out
    out[ok] = layer_cof(r, sp[ok], v[ok], contact)
    return out


@dataclass(frozen=True)
class RheologyCurveClass(CurveClass):
    """A curve class whose layer is a rheology (``rheology``, see :func:`rheology_cof`).

    ``a, b, c`` (and their spreads) only describe the class in the truth table
    (``fit_a`` ...); the COF of its cycles comes from the rheology.
    """

    rheology: dict = field(default_factory=dict)


def cof_for_class(cls, slip_pct, speed_kmh, a, b, c, normal_load, calibration):
    """COF of a class: its rheology if it has one, else Eq. 5.2 with ``a, b, c``."""
    rh = getattr(cls, "rheology", None)
    if rh:
        return rheology_cof(rh, slip_pct, speed_kmh, normal_load, calibration)
    return lognormal_traction(slip_pct, a, b, c)
