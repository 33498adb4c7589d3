"""Least-squares inversion of the layer models for one curve, many curves, a class.

The forward model is ``trispec.model.layer``: BL (Eq. 3.29, section 6.2.1), Eyring
(Eq. 3.22-3.25 with heating, section 6.2.2) and Maxwell-Eyring (Eq. 6.2, 6.14, 6.17,
section 6.2.3).  The inlet viscosity ``eta_0`` is *fixed* (default 0.6 Pa s, Table 6.3
L1 / Table 6.4 Ref) and reported as such; ``z`` is fitted conditional on it (the
package docstring says why).

Speed
-----
Low-friction layers on the measuring wheel run in full film, so the inversion
evaluates the full-film model directly (``model.layer.ehl_cof``) on a curve binned to
at most ``max_points`` slips.  :func:`invert_many` fits the BL and Eyring models of
all curves in one batched Levenberg-Marquardt
(:func:`trispec.pipeline.lsq.batched_least_squares`), one vectorised forward
evaluation per trial for all curves; only Maxwell-Eyring fits run per curve.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from trispec.model.errors import check_option
from trispec.model.film import (
    ROELANDS_REFERENCE_PRESSURE,
    ROELANDS_VISCOSITY_INFINITY,
    roelands_viscosity,
)
from trispec.model.layer import (
    DEFAULT_INLET_TEMPERATURE,
    DEFAULT_VISCOSITY,
    MODELS,
    LayerRheology,
    MeasuringContact,
    RheologyError,
    bl_cof,
    ehl_cof,
    measuring_contact,
)
from trispec.model.parameters import TRISPEC_WHEEL

from ..lsq import (
    LsqSolution,
    ar1_inflation,
    batched_covariances,
    batched_least_squares,
    least_squares_with_covariance,
)
from .estimates import app_j_shear_modulus, bl_start, eyring_start
from .prepare import MIN_SLIP_PCT, PreparedCurve, prepare_curve
from .result import IDENTIFIED_REL_SE, InversionResult, parameter_statuses, weighted_rms
from .select import auto_choice, bic, choose_model

__all__ = [
    "BL_NAMES",
    "BOUNDS",
    "CHOICES",
    "EYRING_NAMES",
    "MAXWELL_MAX_SHEAR_MODULUS",
    "fit_bl",
    "fit_bl_batch",
    "fit_class",
    "fit_eyring",
    "fit_eyring_batch",
    "invert_curve",
    "invert_many",
]

CHOICES = ("auto", *MODELS)
"""Values of the ``model`` argument of :func:`invert_curve`."""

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

BL_NAMES = ("boundary_friction", "log_elastic_plastic_slip")
"""Fitted parameters of the BL model, in order."""

EYRING_NAMES = ("log_eyring_stress", "pressure_viscosity_index", "temperature_viscosity_index")
"""Fitted parameters of the Eyring model with heating, in order."""

_BATCHED = "batched Levenberg-Marquardt"


def _bounds(names):
    return (
        np.array([BOUNDS[n][0] for n in names]),
        np.array([BOUNDS[n][1] for n in names]),
    )


def _check_model(model):
    check_option("model", model, CHOICES, RheologyError)


def _rss(wres, w):
    return float(np.sum(wres**2) / np.mean(w**2))


# --------------------------------------------------------------------------- results


def _bl_result(sol: LsqSolution, w) -> InversionResult:
    """InversionResult of a BL fit (:data:`BL_NAMES`) from its solution and weights."""
    names = list(BL_NAMES)
    lower, upper = _bounds(names)
    xb, wres = sol.x, sol.residual
    cov = sol.covariance * ar1_inflation(wres / w)
    st, se = parameter_statuses(xb, cov, lower, upper, names, np.array([xb[0], 1.0]))
    sep = math.exp(xb[1])
    rr = LayerRheology("bl", boundary_friction=float(xb[0]), elastic_plastic_slip=sep)
    return InversionResult(
        model="bl",
        rheology=rr,
        values={"f_c": float(xb[0]), "s_ep_pct": 100.0 * sep},
        errors={"f_c": float(se[0]), "s_ep_pct": 100.0 * sep * float(se[1])},
        status={"f_c": st["boundary_friction"], "s_ep_pct": st["log_elastic_plastic_slip"]},
        rms=weighted_rms(wres, w),
        bic=bic(_rss(wres, w), w.size, 2),
        n_points=int(w.size),
        converged=sol.converged,
        message=sol.message,
        residual=wres / w,
    )


def _ehl_result(
    sol: LsqSolution,
    w,
    names,
    *,
    contact: MeasuringContact,
    viscosity,
    inlet_temperature,
    tangent=None,
    app_j_shear_modulus_pa=float("nan"),
) -> InversionResult:
    """InversionResult of an Eyring / Maxwell-Eyring fit (single, batched, joint).

    ``names`` (a subsequence of :data:`BOUNDS` keys: ``log_eyring_stress``,
    ``pressure_viscosity_index``, then ``temperature_viscosity_index`` with heating and
    ``log_shear_modulus`` for Maxwell-Eyring) says which model was fitted; ``contact``
    gives ``p_m`` for the apparent viscosity; ``tangent`` and the App. J ``G'`` are
    reported as estimates.
    """
    heating = "temperature_viscosity_index" in names
    shear_modulus = names[-1] == "log_shear_modulus"
    model = "maxwell" if shear_modulus else "eyring"
    lower, upper = _bounds(names)
    xb, wres = sol.x, sol.residual
    rel = np.array(
        [1.0 if n.startswith("log_") else max(abs(v), 0.05) for n, v in zip(names, xb, strict=True)]
    )
    cov = sol.covariance * ar1_inflation(wres / w)
    st, se = parameter_statuses(xb, cov, lower, upper, names, rel)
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
        values["shear_modulus_app_j_pa"] = app_j_shear_modulus_pa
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
    return InversionResult(
        model=model,
        rheology=rr,
        values=values,
        errors=errors,
        status=status,
        rms=weighted_rms(wres, w),
        bic=bic(_rss(wres, w), w.size, len(names)),
        n_points=int(w.size),
        converged=sol.converged,
        message=sol.message,
        residual=wres / w,
    )


# --------------------------------------------------------------------------- one curve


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
    lower, upper = _bounds(BL_NAMES)
    # start: plateau from the top points, S_ep from the point at half of it
    x0 = bl_start(curve)

    def fun(p):
        return w * (bl_cof(x, p[0], math.exp(p[1])) - y)

    return _bl_result(least_squares_with_covariance(fun, x0, lower, upper), w)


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
        Inlet ``eta_0`` [Pa s], *fixed* (see the package docstring).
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
    tangent, tau0, z0 = eyring_start(curve, speed_kmh, contact, viscosity)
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
        g_app_j = app_j_shear_modulus(curve, speed_kmh, contact, viscosity, x0[1])
        g0 = g_app_j * 3.0 * math.pi / 4.0 if np.isfinite(g_app_j) and g_app_j > 0 else 1e8
        if start is not None and start.model == "maxwell" and np.isfinite(start.shear_modulus):
            g0 = start.shear_modulus
        x0.append(math.log(float(np.clip(g0, 2e5, 5e10))))
    lower, upper = _bounds(names)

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
            sol = least_squares_with_covariance(fun, xs, lower, upper)
        except (ValueError, ArithmeticError) as exc:  # model refused the trial point
            err = exc
            continue
        if best is None or sol.cost < best.cost:
            best = sol
    if best is None:
        return InversionResult(
            model=model, rheology=None, message=f"fit failed: {err}", n_points=int(x.size)
        )
    return _ehl_result(
        best,
        w,
        names,
        contact=contact,
        viscosity=viscosity,
        inlet_temperature=inlet_temperature,
        tangent=tangent,
        app_j_shear_modulus_pa=g_app_j,
    )


def invert_curve(
    slip_pct,
    cof,
    *,
    model="auto",
    speed_kmh=80.0,
    normal_load=TRISPEC_WHEEL.normal_load,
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
        Model to fit; ``auto`` fits all three and chooses (``select``).
    speed_kmh : float
        Train speed [km/h].
    normal_load : float
        ``F_z`` [N] (ignored when ``contact`` is given; default the nominal 1.2 kN of
        :data:`~trispec.model.parameters.TRISPEC_WHEEL`).
    calibration : Calibration, optional
        Measuring wheel and rail geometry (default: the thesis wheel).
    contact : MeasuringContact, optional
    viscosity, inlet_temperature, heating
        See :func:`fit_eyring`.
    side, min_slip_pct, max_points
        See :func:`~trispec.pipeline.rheology.prepare.prepare_curve`.

    Returns
    -------
    InversionResult
        With ``reason`` saying why the model was chosen and ``alternatives`` the
        ``(rms, bic)`` of the other fits.
    """
    _check_model(model)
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
    return auto_choice(
        curve,
        fits,
        lambda: fit_eyring(
            curve, speed_kmh, contact, shear_modulus=True, start=fits["eyring"].rheology, **kw
        ),
    )


# --------------------------------------------------------------------------- batches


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


def _batch_solution(xb, cov, r, conv, i, m, message=_BATCHED):
    return LsqSolution(
        x=xb[i], covariance=cov[i], residual=r[i, :m], converged=bool(conv[i]), message=message
    )


def fit_bl_batch(curves) -> list:
    """:func:`fit_bl` for many prepared curves in one batched Levenberg-Marquardt."""
    x, y, w = _pad(curves)
    lower, upper = _bounds(BL_NAMES)
    x0 = np.array([bl_start(c) for c in curves])

    def resid(p, idx):
        return w[idx] * (bl_cof(x[idx], p[:, :1], np.exp(p[:, 1:2])) - y[idx])

    xb, j, r, conv = batched_least_squares(resid, x0, lower, upper)
    cov = batched_covariances(j, r, w > 0)
    out = []
    for i, c in enumerate(curves):
        m = c.slip_pct.size
        out.append(_bl_result(_batch_solution(xb, cov, r, conv, i, m), w[i, :m]))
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
    lower, upper = _bounds(EYRING_NAMES)
    starts, tangents = [], []
    for c, vi, ci in zip(curves, v[:, 0], contacts, strict=True):
        t, tau0, z0 = eyring_start(c, vi, ci, viscosity)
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
    cov = batched_covariances(j, r, w > 0)
    out = []
    for i, c in enumerate(curves):
        m = c.slip_pct.size
        out.append(
            _ehl_result(
                _batch_solution(xb, cov, r, conv, i, m),
                w[i, :m],
                list(EYRING_NAMES),
                contact=contacts[i],
                viscosity=viscosity,
                inlet_temperature=inlet_temperature,
                tangent=tangents[i],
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
    Eyring cannot describe (:func:`~trispec.pipeline.rheology.select.eyring_misfit`).
    """
    _check_model(model)
    curves = list(curves)
    n = len(curves)
    v = np.broadcast_to(np.asarray(speed_kmh, float), (n,))
    fn = np.broadcast_to(np.asarray(normal_load, float), (n,))
    base = measuring_contact(calibration, TRISPEC_WHEEL.normal_load)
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
    tasks = [
        (
            model,
            prepared[j],
            float(vk[j]),
            contacts[j],
            bl[j] if bl is not None else None,
            ey[j] if ey is not None else None,
            kw,
        )
        for j in range(len(keep))
    ]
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
        r = auto_choice(c, {"bl": bl, "eyring": ey}, mx)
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
    message = f"joint fit of {k} curves"

    def finish(names, resid, x0):
        lower, upper = _bounds(names)
        xb, j, r, conv = batched_least_squares(resid, x0[None, :], lower, upper)
        cov = batched_covariances(j[:, keep], r[:, keep], mask[:, keep])
        return LsqSolution(
            x=xb[0],
            covariance=cov[0],
            residual=r[0, keep],
            converged=bool(conv[0]),
            message=message,
        )

    bl0 = np.median(
        [[r.values["f_c"], math.log(r.values["s_ep_pct"] / 100.0)] for r in fit_bl_batch(curves)],
        axis=0,
    )

    def resid_bl(p, idx):
        return (w * (bl_cof(x, p[0, 0], math.exp(p[0, 1])) - y)).reshape(1, -1)

    bl = _bl_result(finish(list(BL_NAMES), resid_bl, bl0), w.ravel()[keep])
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
    ey = _ehl_result(
        finish(names, resid_ey, ey0),
        w.ravel()[keep],
        names,
        contact=contacts[0],
        viscosity=viscosity,
        inlet_temperature=inlet_temperature,
    )
    r = choose_model({"bl": bl, "eyring": ey})
    r.reason += f"; joint fit of {k} curves (Maxwell-Eyring not fitted jointly)"
    return r
