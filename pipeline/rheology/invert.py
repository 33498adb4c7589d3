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
at most ``max_points`` slips.  :func:`invert_many` fits the BL model of all curves in
one batched Levenberg-Marquardt (:func:`trispec.pipeline.lsq.batched_least_squares`)
and the Eyring and Maxwell-Eyring models in one each on ``batch.FullFilmBatch``
(``ehl_cof`` point for point, the constants of every curve made once, the heating
fixed point solved only where not yet converged and warm-started from the previous
step, the Jacobian implicit and in closed form, :func:`batch.levenberg_marquardt`):
per iteration one fixed-point solve and no further one for the Jacobian.
Maxwell-Eyring is fitted only for the curves that can identify ``G'``
(:func:`maxwell_screen`), with the App. H field tabulated (:data:`MAXWELL_METHOD`).
With a ``mapper`` the curves are cut into parts inverted as parallel tasks, the
Maxwell-Eyring fits in a second map with the App. H table built only then (a curve's
answer does not depend on its batch: every batch is padded to one width,
:data:`PAD_POINTS`).  A curve that cannot be inverted (a load below
:data:`MIN_NORMAL_LOAD_N`, fewer distinct slip bins than the model needs,
:func:`bins_needed`, a fit the model refuses, a singular Levenberg-Marquardt step)
gets ``model = none`` or a refused step, never an exception for its batch.  The
per-curve path (:func:`invert_curve`: scipy per curve and model, forward-difference
Jacobians) is the reference the tests hold the batches to.
"""

from __future__ import annotations

import math

import numpy as np

from trispec.model import viscoelastic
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
from .batch import FullFilmBatch, levenberg_marquardt
from .estimates import app_j_shear_modulus, bl_start, eyring_start
from .prepare import MIN_SLIP_PCT, PreparedCurve, prepare_curve
from .result import (
    IDENTIFIED_REL_SE,
    Z95,
    InversionResult,
    correlations,
    parameter_statuses,
    weighted_rms,
)
from .select import aicc, auto_choice, bic, choose_model, shear_modulus_profile

__all__ = [
    "BL_NAMES",
    "BOUNDS",
    "CHOICES",
    "EYRING_NAMES",
    "MAXWELL_MAX_SHEAR_MODULUS",
    "MAXWELL_NAMES",
    "fit_bl",
    "fit_bl_batch",
    "fit_class",
    "fit_eyring",
    "fit_eyring_batch",
    "fit_maxwell_batch",
    "contacts_for_loads",
    "invert_curve",
    "maxwell_screen",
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

MAXWELL_NAMES = (*EYRING_NAMES, "log_shear_modulus")
"""Fitted parameters of the Maxwell-Eyring model with heating, in order."""

MAXWELL_LM = {"max_iter": 60, "ftol": 1e-9, "xtol": 1e-9}
"""Levenberg-Marquardt settings of the batched Maxwell-Eyring fits (a cost change of
1e-9 is far below what a parameter's standard error moves it by)."""

MAXWELL_METHOD = "table"
"""App. H field of the Maxwell-Eyring fits: the table of the analytic quadrature
(``model.viscoelastic.eyring_ellipse_friction_table``, within 2e-4 of it)."""

_BATCHED = "batched Levenberg-Marquardt"

MIN_BINS_EXTRA = 2
"""Bins a fit needs beyond its ``p`` parameters: a curve with fewer than ``p + 2``
distinct slip bins gets no fit of that model.  ``p`` bins determine the parameters
exactly (the residual vanishes, so do the standard errors), one more gives the
residual variance behind every standard error, and one more a finite AICc
(``n - p - 1 > 0``, :func:`~.select.aicc`)."""

MIN_NORMAL_LOAD_N = 10.0
"""Smallest normal load inverted [N]: the contacts are made to 0.1 N
(:func:`contacts_for_loads`), which moves a load of 10 N by at most 0.5 %; no
measuring wheel runs below it (nominal 1.2 kN).  A smaller load gets a ``model =
none`` row naming it (it used to round to a 0 N contact and raise for every curve)."""

PAD_POINTS = 60
"""Width [bins] every batch of per-curve problems is padded to (at least; the default
``max_points`` of :func:`invert_many`, which passes its own): with one width for
every part, a curve's sums over its bins (the ``einsum`` of the normal matrices and
covariances, the costs) are the same bits whatever the other curves of its part, so
the answers do not depend on how the curves are dealt to workers."""


def _parameter_count(model, heating=True):
    """Fitted parameters of ``model`` (``bl`` 2, ``eyring`` 2 + heating, ``maxwell`` one more)."""
    return {"bl": 2, "eyring": 2 + heating, "maxwell": 3 + heating}[model]


def bins_needed(model, heating=True) -> int:
    """Distinct slip bins a curve needs for ``model`` (:data:`MIN_BINS_EXTRA`).

    ``auto`` needs those of its cheapest model (BL); ``maxwell`` those of the
    Maxwell-Eyring fit (its Eyring start needs fewer).
    """
    if model == "auto":
        return _parameter_count("bl") + MIN_BINS_EXTRA
    return _parameter_count(model, heating) + MIN_BINS_EXTRA


def _few_bins_reason(n) -> str:
    return f"only {n} distinct slip bin{'' if n == 1 else 's'}"


def _few_bins_message(n, model, heating=True) -> str:
    p = _parameter_count("bl" if model == "auto" else model, heating)
    what = {"auto": "a BL fit (the cheapest model)", "bl": "a BL fit",
            "eyring": "an Eyring fit", "maxwell": "a Maxwell-Eyring fit"}[model]
    return (
        f"{_few_bins_reason(n)}: {what} of {p} parameters needs at least "
        f"{p + MIN_BINS_EXTRA} (one residual degree of freedom for the standard errors, "
        "one more for AICc)"
    )


def _few_bins_fit(curve, model, heating=True) -> InversionResult:
    """The failed fit of ``model`` on a curve with too few bins (no fit was run)."""
    n = int(curve.slip_pct.size)
    return InversionResult(model=model, rheology=None, n_points=n,
                           message=_few_bins_message(n, model, heating))


def _few_bins_none(curve, model, heating=True) -> InversionResult:
    """The ``model = none`` answer for a curve with too few bins for ``model``."""
    n = int(curve.slip_pct.size)
    return InversionResult(model="none", rheology=None, n_points=n,
                           reason=_few_bins_reason(n),
                           message=_few_bins_message(n, model, heating))


def _no_fit_is_none(r: InversionResult) -> InversionResult:
    """An answer without a fitted rheology is ``model = none`` (the reason says why)."""
    if r.rheology is None and r.model != "none":
        if r.reason in ("", "requested"):
            r.reason = f"{r.model} fit failed"
        r.model = "none"
    return r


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


def _interval(v, se, log=False, scale=1.0):
    """95 % interval in output units of a fitted form ``v +- 1.96 se`` (``exp`` if log)."""
    lo, hi = v - Z95 * se, v + Z95 * se
    if log:
        return (scale * math.exp(lo), scale * math.exp(min(hi, 700.0)))
    return (scale * lo, scale * hi)



def _bl_result(sol: LsqSolution, w) -> InversionResult:
    """InversionResult of a BL fit (:data:`BL_NAMES`) from its solution and weights."""
    names = list(BL_NAMES)
    lower, upper = _bounds(names)
    xb, wres = sol.x, sol.residual
    cov = sol.covariance * ar1_inflation(wres / w)
    st, se = parameter_statuses(xb, cov, lower, upper, names, np.array([xb[0], 1.0]))
    sep = math.exp(xb[1])
    rr = LayerRheology("bl", boundary_friction=float(xb[0]), elastic_plastic_slip=sep)
    rss, n = _rss(wres, w), w.size
    return InversionResult(
        model="bl",
        rheology=rr,
        values={"f_c": float(xb[0]), "s_ep_pct": 100.0 * sep},
        errors={"f_c": float(se[0]), "s_ep_pct": 100.0 * sep * float(se[1])},
        status={"f_c": st["boundary_friction"], "s_ep_pct": st["log_elastic_plastic_slip"]},
        rms=weighted_rms(wres, w),
        bic=bic(rss, n, 2),
        aicc=aicc(rss, n, 2),
        n_points=int(n),
        converged=sol.converged,
        message=sol.message,
        residual=wres / w,
        correlation=correlations(cov, ["f_c", "s_ep_pct"]),
        intervals={
            "f_c": _interval(float(xb[0]), float(se[0])),
            "s_ep_pct": _interval(float(xb[1]), float(se[1]), log=True, scale=100.0),
        },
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
    st, se = parameter_statuses(
        xb, cov, lower, upper, names, rel,
        ceiling={"log_shear_modulus": math.log(MAXWELL_MAX_SHEAR_MODULUS)},
    )
    out_names = {
        "log_eyring_stress": "eyring_stress_pa",
        "pressure_viscosity_index": "pressure_viscosity_index",
        "temperature_viscosity_index": "temperature_viscosity_index",
        "log_shear_modulus": "shear_modulus_pa",
    }
    intervals = {
        out_names[nm]: _interval(float(xb[i]), float(se[i]), log=nm.startswith("log_"))
        for i, nm in enumerate(names)
    }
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
        aicc=aicc(_rss(wres, w), w.size, len(names)),
        n_points=int(w.size),
        converged=sol.converged,
        message=sol.message,
        residual=wres / w,
        correlation=correlations(cov, [out_names[nm] for nm in names]),
        intervals=intervals,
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
    if x.size < bins_needed("bl"):
        return _few_bins_fit(curve, "bl")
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
    which = "maxwell" if shear_modulus else "eyring"
    if x.size < bins_needed(which, heating):
        return _few_bins_fit(curve, which, heating)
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
        f = ehl_cof(
            x, speed_kmh, contact, tau_, viscosity, z_, s0_, inlet_temperature, g_, heating,
            maxwell_method=MAXWELL_METHOD,
        )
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
        ``(rms, bic)`` of the other fits; ``model = none`` (the reason says why) where
        no fit could be made: a failed fit, or a curve binned to fewer distinct slips
        than the model needs (:func:`bins_needed`: "only N distinct slip bins").
    """
    _check_model(model)
    if contact is None:
        contact = measuring_contact(calibration, normal_load)
    curve = prepare_curve(
        slip_pct, cof, side=side, min_slip_pct=min_slip_pct, max_points=max_points
    )
    if curve.slip_pct.size < bins_needed(model, heating):
        return _few_bins_none(curve, model, heating)
    kw = dict(viscosity=viscosity, inlet_temperature=inlet_temperature, heating=heating)
    if model == "bl":
        r = fit_bl(curve)
        r.reason = "requested"
        return _no_fit_is_none(r)
    if model == "eyring":
        r = fit_eyring(curve, speed_kmh, contact, **kw)
        r.reason = "requested"
        return _no_fit_is_none(r)
    if model == "maxwell":
        e = fit_eyring(curve, speed_kmh, contact, **kw)
        r = fit_eyring(curve, speed_kmh, contact, shear_modulus=True, start=e.rheology, **kw)
        shear_modulus_profile(r, e)
        r.reason = "requested"
        return _no_fit_is_none(r)
    fits = {"bl": fit_bl(curve)}
    fits["eyring"] = fit_eyring(curve, speed_kmh, contact, **kw)
    kw.pop("heating")
    # the score test needs the heated model's S_0; isothermal fits keep eyring_misfit
    screen = (
        maxwell_screen([curve], [speed_kmh], [contact], [fits["eyring"]], **kw)[0]
        if heating
        else None
    )
    return _no_fit_is_none(auto_choice(
        curve,
        fits,
        lambda: fit_eyring(
            curve, speed_kmh, contact, shear_modulus=True, start=fits["eyring"].rheology,
            heating=heating, **kw
        ),
        screen,
    ))


# --------------------------------------------------------------------------- batches


def _pad(curves, width=PAD_POINTS):
    """Stack prepared curves to ``max(width, longest)`` bins (padding repeats the last
    bin with weight 0; :data:`PAD_POINTS` says why one width).
    """
    n = max(width, *(c.slip_pct.size for c in curves))
    k = len(curves)
    x, y, w = np.empty((k, n)), np.empty((k, n)), np.zeros((k, n))
    for i, c in enumerate(curves):  # one copy per curve, no per-point work
        m = c.slip_pct.size
        x[i, :m], y[i, :m], w[i, :m] = c.slip_pct, c.cof, c.weight
        x[i, m:], y[i, m:] = c.slip_pct[-1], c.cof[-1]
    return x, y, w


def _covariances(jac, res, w_mask):
    """``lsq.batched_covariances`` of the problems with a finite residual and Jacobian.

    The others (a curve the model refused) get NaN: their NaN Jacobian would stop the
    SVD of the whole batch.  Per problem the same arithmetic as the whole batch.
    """
    fin = np.isfinite(res).all(axis=1) & np.isfinite(jac).all(axis=(1, 2))
    p = jac.shape[-1]
    cov = np.full((jac.shape[0], p, p), np.nan)
    if fin.any():
        cov[fin] = batched_covariances(jac[fin], res[fin], w_mask[fin])
    return cov


def _split_by_bins(curves, model):
    """Indices of the curves with enough bins for ``model`` (:func:`bins_needed`)."""
    need = bins_needed(model)
    return [i for i, c in enumerate(curves) if c.slip_pct.size >= need]


def _fit_where_enough_bins(curves, model, fit):
    """``fit(indices)`` on the curves with enough bins, the failed fit on the others;
    ``None`` when every curve has enough (the caller fits all).
    """
    use = _split_by_bins(curves, model)
    if len(use) == len(curves):
        return None
    out = [_few_bins_fit(c, model) for c in curves]
    if use:
        for i, r in zip(use, fit(use), strict=True):
            out[i] = r
    return out


def _batch_solution(xb, cov, r, conv, i, m, message=_BATCHED):
    return LsqSolution(
        x=xb[i], covariance=cov[i], residual=r[i, :m], converged=bool(conv[i]), message=message
    )


def fit_bl_batch(curves, *, width=PAD_POINTS) -> list:
    """:func:`fit_bl` for many prepared curves in one batched Levenberg-Marquardt.

    ``width``: bins the batch is padded to (:data:`PAD_POINTS`).  A curve with fewer
    bins than BL needs (:func:`bins_needed`) gets a failed fit; so does a curve whose
    fit ``lsq.batched_least_squares`` cannot solve (a singular normal matrix raises
    there: the batch is then fitted curve by curve, each alone as in the batch).
    """
    few = _fit_where_enough_bins(
        curves, "bl", lambda use: fit_bl_batch([curves[i] for i in use], width=width))
    if few is not None:
        return few
    x, y, w = _pad(curves, width)
    lower, upper = _bounds(BL_NAMES)
    x0 = np.array([bl_start(c) for c in curves])

    def resid(p, idx):
        return w[idx] * (bl_cof(x[idx], p[:, :1], np.exp(p[:, 1:2])) - y[idx])

    try:
        xb, j, r, conv = batched_least_squares(resid, x0, lower, upper)
    except np.linalg.LinAlgError:
        if len(curves) == 1:
            return [InversionResult(model="bl", rheology=None,
                                    n_points=int(curves[0].slip_pct.size),
                                    message="fit failed: singular normal matrix")]
        return [fit_bl_batch([c], width=width)[0] for c in curves]
    cov = _covariances(j, r, w > 0)
    out = []
    for i, c in enumerate(curves):
        m = c.slip_pct.size
        if not (np.all(np.isfinite(r[i, :m])) and np.isfinite(cov[i]).all()):
            out.append(InversionResult(model="bl", rheology=None, n_points=int(m),
                                       message="fit failed: the BL model refused the start"))
            continue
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
    One forward evaluation covers all curves (``batch.FullFilmBatch``: the model of
    ``ehl_cof`` point for point), the Jacobian is the implicit one of the heating
    fixed point (``batch.levenberg_marquardt``), so the cost per iteration is one
    fixed-point solve and four friction evaluations of one long vectorised curve.
    """
    return _eyring_batch(curves, speed_kmh, contacts, viscosity, inlet_temperature)


def _eyring_batch(curves, speed_kmh, contacts, viscosity, inlet_temperature,
                  width=PAD_POINTS):
    """:func:`fit_eyring_batch` on a batch padded to ``width`` bins.

    A curve with too few bins (:func:`bins_needed`) is not fitted, one the model
    refuses at its start gets a failed fit ("fit failed"); the covariances are those
    of the other curves only (:func:`_covariances`).
    """
    k = len(curves)
    v = np.asarray(speed_kmh, float).reshape(k)
    few = _fit_where_enough_bins(curves, "eyring", lambda use: _eyring_batch(
        [curves[i] for i in use], v[use], [contacts[i] for i in use], viscosity,
        inlet_temperature, width))
    if few is not None:
        return few
    x, y, w = _pad(curves, width)
    lower, upper = _bounds(EYRING_NAMES)
    starts, tangents = [], []
    for c, vi, ci in zip(curves, v, contacts, strict=True):
        t, tau0, z0 = eyring_start(c, vi, ci, viscosity)
        tangents.append(t)
        starts.append([math.log(max(tau0, 1.1e5)), float(np.clip(z0, 0.1, 1.4)), 1.5])
    model = FullFilmBatch(x, y, w, v, contacts, viscosity=viscosity,
                          inlet_temperature=inlet_temperature, maxwell=False)
    xb, j, r, conv = levenberg_marquardt(model, np.array(starts), lower, upper)
    cov = _covariances(j, r, w > 0)
    out = []
    for i, c in enumerate(curves):
        m = c.slip_pct.size
        if not (np.all(np.isfinite(r[i, :m])) and np.isfinite(cov[i]).all()):
            out.append(InversionResult(
                model="eyring", rheology=None, n_points=int(m),
                message=f"fit failed: the Eyring model refused the start {starts[i]}"))
            continue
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


def _maxwell_starts(curve, speed_kmh, contact, viscosity, eyring):
    """The three starts of a Maxwell-Eyring fit (as :func:`fit_eyring`) and App. J ``G'``.

    From the Eyring fit with the App. J ``G'`` (times ``3 pi / 4``), and from the tangent
    method (Eq. 4.3-4.4) with that ``G'`` and with a layer four times softer: Maxwell
    fits have local minima towards ``G' -> inf`` (the Eyring curve with a larger
    ``tau_0``).
    """
    tangent, tau_t, z_t = eyring_start(curve, speed_kmh, contact, viscosity)
    start = eyring.rheology if eyring is not None else None
    if start is not None and start.model != "bl":
        tau0 = start.eyring_stress
        z0, s00 = start.pressure_viscosity_index, start.temperature_viscosity_index
    else:
        tau0, z0, s00 = tau_t, z_t, 1.5
    x0 = [
        math.log(max(tau0, 1.1e5)),
        float(np.clip(z0, 0.1, 1.4)),
        float(np.clip(s00 if np.isfinite(s00) else 1.5, 0.1, 5.0)),
    ]
    g_app_j = app_j_shear_modulus(curve, speed_kmh, contact, viscosity, x0[1])
    g0 = g_app_j * 3.0 * math.pi / 4.0 if np.isfinite(g_app_j) and g_app_j > 0 else 1e8
    lg = math.log(float(np.clip(g0, 2e5, 5e10)))
    xt = [math.log(max(tau_t, 1.1e5)), float(np.clip(z_t, 0.1, 1.4)), 1.5]
    return [[*x0, lg], [*xt, lg], [*xt, lg - math.log(4.0)]], tangent, g_app_j


def fit_maxwell_batch(
    curves,
    speed_kmh,
    contacts,
    eyring=None,
    *,
    viscosity=DEFAULT_VISCOSITY,
    inlet_temperature=DEFAULT_INLET_TEMPERATURE,
    width=PAD_POINTS,
) -> list:
    """:func:`fit_eyring` with ``shear_modulus=True`` for many curves at once.

    Parameters
    ----------
    curves : list of PreparedCurve
    speed_kmh : array_like
        Train speed per curve [km/h].
    contacts : list of MeasuringContact
        Per curve.
    eyring : list of InversionResult, optional
        The Eyring fits of the curves: the warm start (else the tangent method).
    viscosity, inlet_temperature : float
        As :func:`fit_eyring`.
    width : int
        Bins the batch is padded to (:data:`PAD_POINTS`).

    Returns
    -------
    list of InversionResult
        A failed fit for a curve with too few bins (:func:`bins_needed`) or that the
        model refuses at every start.

    Notes
    -----
    Eq. 6.2, 6.14, 6.17 (App. H field, tabulated: :data:`MAXWELL_METHOD`) inside the
    heating fixed point (App. D).  The three starts of every curve
    (:func:`_maxwell_starts`) are ``3 K`` problems of one batched Levenberg-Marquardt
    (``batch.levenberg_marquardt`` on ``batch.FullFilmBatch``: one vectorised forward
    evaluation per trial for all of them, the implicit Jacobian from its state):
    first the warm start from the Eyring fit for every curve, then the two
    tangent-method starts for the curves whose first fit stalled or ran towards the
    Eyring limit; the best of each curve's starts is kept.
    """
    k = len(curves)
    if k == 0:
        return []
    few = _fit_where_enough_bins(curves, "maxwell", lambda use: fit_maxwell_batch(
        [curves[i] for i in use], np.asarray(speed_kmh, float).reshape(k)[use],
        [contacts[i] for i in use], None if eyring is None else [eyring[i] for i in use],
        viscosity=viscosity, inlet_temperature=inlet_temperature, width=width))
    if few is not None:
        return few
    x, y, w = _pad(curves, width)
    v = np.asarray(speed_kmh, float).reshape(k, 1)
    starts, tangents, g_app = [], [], []
    for i, c in enumerate(curves):
        st, t, g = _maxwell_starts(
            c, float(v[i, 0]), contacts[i], viscosity, None if eyring is None else eyring[i]
        )
        starts += st
        tangents.append(t)
        g_app.append(g)
    names = list(MAXWELL_NAMES)
    lower, upper = _bounds(names)
    model = FullFilmBatch(x, y, w, v[:, 0], contacts, viscosity=viscosity,
                          inlet_temperature=inlet_temperature, maxwell=True,
                          maxwell_method=MAXWELL_METHOD)
    x0 = np.array(starts)
    # pass 1: the warm start from the Eyring fit of every curve; pass 2: the two
    # tangent-method starts only where pass 1 ran towards the Eyring limit or stalled
    xb = np.empty_like(x0)
    j = np.empty((3 * k, x.shape[1], len(names)))
    r = np.full((3 * k, x.shape[1]), np.nan)
    conv = np.zeros(3 * k, bool)
    first = np.arange(k) * 3
    limit = math.log(MAXWELL_MAX_SHEAR_MODULUS)

    def at_eyring_limit(p):  # beyond it the curve no longer depends on G': stop there
        return p[:, 3] > limit

    xb[first], j[first], r[first], conv[first] = levenberg_marquardt(
        model, x0[first], lower, upper, stop_when=at_eyring_limit, rows=first // 3,
        **MAXWELL_LM
    )
    again = np.nonzero(~conv[first] | (xb[first, 3] > limit))[0]
    tried = np.zeros(3 * k, bool)
    tried[first] = True
    if again.size:
        more = (3 * again[:, None] + np.array([1, 2])).ravel()
        xb[more], j[more], r[more], conv[more] = levenberg_marquardt(
            model, x0[more], lower, upper, stop_when=at_eyring_limit, rows=more // 3,
            **MAXWELL_LM
        )
        tried[more] = True
    ok = tried & np.isfinite(r).all(axis=1)
    cost = np.where(ok, np.nansum(r**2, axis=1), np.inf).reshape(k, 3)
    best = 3 * np.arange(k) + np.argmin(cost, axis=1)
    cov = _covariances(j[best], r[best], w > 0)
    out = []
    for i, c in enumerate(curves):
        m = c.slip_pct.size
        if not (np.isfinite(cost[i].min()) and np.isfinite(cov[i]).all()):
            out.append(InversionResult(
                model="maxwell", rheology=None, n_points=int(m),
                message="fit failed: the Maxwell-Eyring model refused every start",
            ))
            continue
        sol = LsqSolution(
            x=xb[best[i]], covariance=cov[i], residual=r[best[i], :m],
            converged=bool(conv[best[i]]), message=_BATCHED,
        )
        out.append(
            _ehl_result(
                sol, w[i, :m], names, contact=contacts[i], viscosity=viscosity,
                inlet_temperature=inlet_temperature, tangent=tangents[i],
                app_j_shear_modulus_pa=g_app[i],
            )
        )
    return out


SCREEN_PROBE_SHEAR_MODULUS = 1e9
"""``G'`` [Pa] of the score-test probe: Deborah numbers small enough for the change of
COF to be linear in the compliance ``1/G'``, large enough to stand above round-off."""

SCREEN_Z = 1.6448536269514722
"""One-sided 5 % quantile of the score test (a finite ``G'`` only lowers the COF)."""


def maxwell_screen(curves, speed_kmh, contacts, eyring, *, viscosity=DEFAULT_VISCOSITY,
                   inlet_temperature=DEFAULT_INLET_TEMPERATURE, width=PAD_POINTS):
    """Which curves can identify ``G'``: the score test at the Eyring limit, batched.

    Parameters
    ----------
    curves : list of PreparedCurve
    speed_kmh : array_like
        Per curve [km/h].
    contacts : list of MeasuringContact
    eyring : list of InversionResult
        Their Eyring fits.
    viscosity, inlet_temperature : float
    width : int
        Bins the batch is padded to (:data:`PAD_POINTS`).

    Returns
    -------
    list of (bool, str)
        Try Maxwell-Eyring, and why (the statistic).

    Notes
    -----
    Rao's score test of the compliance ``c = 1/G'`` at ``c = 0`` (the Eyring layer,
    Eq. 3.25, is the Maxwell-Eyring layer of Eq. 6.17 at ``G' = inf``): with ``d`` the
    change of the weighted COF from ``c = 0`` to the probe
    :data:`SCREEN_PROBE_SHEAR_MODULUS` (App. H quadrature), ``J`` the Jacobian of the
    Eyring fit, ``r`` its weighted residual and ``d_perp`` the part of ``d`` the Eyring
    parameters cannot absorb, ``t = (d_perp . r) / (s |d_perp|)`` with ``s^2 =
    RSS / (n - 3)`` times the AR(1) variance factor of the residuals
    (``lsq.ar1_inflation``) is ~N(0, 1) where the layer is Eyring.  Maxwell-Eyring is
    tried where ``t > `` :data:`SCREEN_Z`, where the Eyring fit failed and where it has
    a parameter at a bound.  Cost: one Eyring evaluation of all curves with its
    implicit Jacobian (``batch.FullFilmBatch``) and one Maxwell-Eyring evaluation.
    """
    k = len(curves)
    out = [None] * k
    good = []
    for i, e in enumerate(eyring):
        bound = sorted(p for p, v in e.status.items() if v == "at_bound") if e.rheology else []
        if e.rheology is None:
            out[i] = (True, "eyring fit failed")
        elif bound:
            out[i] = (True, f"eyring at bound: {', '.join(bound)}")
        else:
            good.append(i)
    if not good:
        return out
    sub = [curves[i] for i in good]
    x, y, w = _pad(sub, width)
    v = np.asarray(speed_kmh, float).reshape(-1)[good]
    sub_contacts = [contacts[i] for i in good]
    p = np.array([[math.log(eyring[i].rheology.eyring_stress),
                   eyring[i].rheology.pressure_viscosity_index,
                   eyring[i].rheology.temperature_viscosity_index] for i in good])
    rows = np.arange(len(good))
    kw = dict(viscosity=viscosity, inlet_temperature=inlet_temperature)
    eyring_model = FullFilmBatch(x, y, w, v, sub_contacts, maxwell=False, **kw)
    probe = FullFilmBatch(x, y, w, v, sub_contacts, maxwell=True, maxwell_method="analytic",
                          **kw)
    res0, state = eyring_model.evaluate(p, rows)
    jac = eyring_model.jacobian(p, rows, state, _bounds(EYRING_NAMES)[1])
    # the probe's contact temperature lies next to the Eyring one: warm start there
    res_g, _ = probe.evaluate(
        np.column_stack([p, np.full(len(good), math.log(SCREEN_PROBE_SHEAR_MODULUS))]), rows,
        start=state,
    )
    d = res_g - res0  # w (f(G' probe) - f(G' = inf))
    r = -res0  # w (y - f0)
    failed = ~(np.isfinite(d).all(axis=1) & np.isfinite(jac).all(axis=(1, 2)))
    d[failed], r[failed], jac[failed] = 0.0, 0.0, 0.0
    a = np.einsum("knp,knq->kpq", jac, jac)
    b = np.einsum("knp,kn->kp", jac, d)
    coef = np.einsum("kpq,kq->kp", np.linalg.pinv(a), b)
    d_perp = d - np.einsum("knp,kp->kn", jac, coef)
    n = np.sum(w > 0, axis=1)
    for j, i in enumerate(good):
        if failed[j]:
            out[i] = (True, "score test not computable (the model refused the probe)")
            continue
        m = curves[i].slip_pct.size
        rr = r[j, :m]
        s2 = float(rr @ rr) / max(m - 3, 1) * ar1_inflation(rr / w[j, :m])
        norm = float(np.sqrt(d_perp[j] @ d_perp[j]))
        t = float(d_perp[j] @ r[j]) / math.sqrt(s2) / norm if norm > 0 and s2 > 0 else 0.0
        # d < 0 (a compliant layer lowers the COF): a positive t wants a finite G'
        t = -t if np.sum(d[j]) < 0 else t
        out[i] = (
            bool(t > SCREEN_Z),
            f"score test of G' at the Eyring limit t = {t:.1f} (try above {SCREEN_Z:.2f}; "
            f"{int(n[j])} bins)",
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
    workers=None,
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
        (default) or ``concurrent.futures.Executor.map``: the curves are cut into
        parts (:data:`BULK_PART_CURVES`), each inverted whole (all fits and the
        model choice) as one task on other processes or machines; the answers are
        those of one batch.  ``func`` is a module-level function and the tasks
        pickle.  The Maxwell-Eyring fits (where asked for or where ``auto``'s screen
        wants them) are a second map, with the App. H table built here only then.
    workers : int, optional
        Processes or cluster workers behind ``mapper`` (default its ``workers``
        attribute, if any): the number of parts is rounded up to a multiple of it
        (:func:`_part_count`).

    Returns
    -------
    list of InversionResult
        Curves that cannot be inverted get ``model = "none"`` and the reason: no
        positive speed or load, a load below :data:`MIN_NORMAL_LOAD_N`, a curve that
        is not numbers ("curve not readable") or has too few usable points, fewer
        distinct slip bins than the model needs (:func:`bins_needed`), a fit the
        model refused.

    Notes
    -----
    BL and Eyring fits run batched over all curves (:func:`fit_bl_batch`,
    :func:`fit_eyring_batch`); Maxwell-Eyring fits (costlier, App. H field inside the
    heating fixed point) run batched too (:func:`fit_maxwell_batch`, warm-started from
    the Eyring fits) and, under ``auto``, only for the curves that can identify ``G'``
    (:func:`maxwell_screen`: the score test at the Eyring limit, or an Eyring fit at a
    bound).  The contact is made once per load (to 0.1 N,
    :func:`contacts_for_loads`).
    """
    return _invert_many(
        curves, speed_kmh=speed_kmh, normal_load=normal_load, model=model,
        calibration=calibration, viscosity=viscosity, inlet_temperature=inlet_temperature,
        side=side, min_slip_pct=min_slip_pct, max_points=max_points, mapper=mapper,
        workers=workers,
    )[0]


def _invert_many(curves, *, speed_kmh, normal_load, model, calibration, viscosity,
                 inlet_temperature, side, min_slip_pct, max_points, mapper, workers=None):
    """:func:`invert_many`, and the detail of every inverted curve.

    Returns ``(results, {i: (prepared curve, contact, BL fit, Eyring fit)})``.
    """
    _check_model(model)
    curves = list(curves)
    n = len(curves)
    v = np.broadcast_to(np.asarray(speed_kmh, float), (n,))
    fn = np.broadcast_to(np.asarray(normal_load, float), (n,))
    out: list = [None] * n
    prepared, keep = [], []
    for i, ((sp, f), vi, fi) in enumerate(zip(curves, v, fn, strict=True)):
        if not (np.isfinite(vi) and vi > 0 and np.isfinite(fi) and fi > 0):
            out[i] = InversionResult(
                model="none",
                rheology=None,
                reason="not invertible",
                message=f"speed {vi} km/h / load {fi} N not positive",
            )
            continue
        if fi < MIN_NORMAL_LOAD_N:
            out[i] = InversionResult(
                model="none",
                rheology=None,
                reason=f"normal load {fi:g} N below {MIN_NORMAL_LOAD_N:g} N",
                message=_small_load_message(fi),
            )
            continue
        try:
            c = prepare_curve(sp, f, side=side, min_slip_pct=min_slip_pct,
                              max_points=max_points)
        except RheologyError as exc:
            out[i] = InversionResult(
                model="none", rheology=None, message=str(exc), reason="not invertible"
            )
            continue
        except (ValueError, TypeError) as exc:  # not numbers
            out[i] = InversionResult(
                model="none", rheology=None, message=f"curve not readable: {exc}",
                reason="not invertible",
            )
            continue
        if c.slip_pct.size < bins_needed(model):
            out[i] = _few_bins_none(c, model)
            continue
        prepared.append(c)
        keep.append(i)
    if not keep:
        return out, {}
    contacts = contacts_for_loads(calibration, fn[keep])
    kw = dict(viscosity=viscosity, inlet_temperature=inlet_temperature)
    results, bl, ey = _invert_prepared(model, prepared, v[keep], contacts, kw, mapper,
                                       width=max(int(max_points), PAD_POINTS),
                                       workers=workers)
    detail = {}
    for j, (i, r) in enumerate(zip(keep, results, strict=True)):
        out[i] = r
        detail[i] = (prepared[j], contacts[j], bl[j], ey[j])
    return out, detail


def contacts_for_loads(calibration, loads) -> list:
    """The measuring contact of every load, made once per load to 0.1 N.

    Parameters
    ----------
    calibration : Calibration or MeasuringWheel, optional
        As :func:`~trispec.model.layer.measuring_contact`.
    loads : array_like
        ``F_N`` per curve [N], at least :data:`MIN_NORMAL_LOAD_N`.

    Returns
    -------
    list of MeasuringContact
        ``measuring_contact(calibration).with_load(round(F_N, 1))`` per load (the Hertz
        solve vectorised over the distinct loads, ``MeasuringContact.with_loads``).

    Raises
    ------
    RheologyError
        For a load below :data:`MIN_NORMAL_LOAD_N` (naming it; rounded it could be a
        0 N contact).
    """
    f = np.asarray(loads, float).reshape(-1)
    small = ~(f >= MIN_NORMAL_LOAD_N)
    if small.any():
        raise RheologyError(_small_load_message(float(f[small][0])))
    keys = [round(float(q), 1) for q in f]
    if not keys:
        return []
    base = measuring_contact(calibration, TRISPEC_WHEEL.normal_load)
    distinct = sorted(set(keys))
    made = dict(zip(distinct, base.with_loads(distinct), strict=True))
    return [made[key] for key in keys]


def _small_load_message(fi) -> str:
    return (
        f"normal load {fi:g} N is below the {MIN_NORMAL_LOAD_N:g} N the inversion accepts "
        "(the contacts are made to 0.1 N; the measuring wheel runs at about "
        f"{TRISPEC_WHEEL.normal_load:g} N)"
    )


BULK_PART_CURVES = 64
"""Curves per part when :func:`invert_many` is given a ``mapper``: ``max(2, K // 64)``
parts (rounded up to a multiple of the workers where their number is known,
:func:`_part_count`), each one batched task (curves dealt round-robin); a part keeps
enough curves for the vectorised evaluations to outweigh their per-call cost."""


def _part_count(k, workers=None) -> int:
    """Parts of ``k`` curves: ``max(2, k // BULK_PART_CURVES)``, rounded up to a
    multiple of ``workers`` (so that no worker idles through the last round), at most
    ``k``.
    """
    m = max(2, k // BULK_PART_CURVES)
    if workers is not None and int(workers) > 1:
        w = int(workers)
        m = w * -(-m // w)
    return max(1, min(k, m))


def _deal(k, m):
    """``m`` parts of ``range(k)``, dealt round-robin."""
    return [np.arange(i, k, m) for i in range(m)]


def _invert_prepared(model, prepared, speed_kmh, contacts, kw, mapper=None, *,
                     width=PAD_POINTS, workers=None):
    """:func:`invert_many` on prepared curves: results, and the BL and Eyring fits.

    Returns
    -------
    results, bl, eyring : list
        Per curve: the chosen fit, and the BL and Eyring fits (``None`` where not
        fitted), e.g. for the starting values of :func:`fit_class`.

    Notes
    -----
    Without ``mapper`` one batch here (the same steps on one part).  With one, two maps: the
    curves dealt into parts (:func:`_part_count`) for BL, Eyring and the screen
    (:func:`_fit_part`), then the curves that get a Maxwell-Eyring fit dealt into
    parts of their own (:func:`_maxwell_part`), with the App. H table built here and
    shipped with those tasks only (so that no worker builds its own, and none is built
    when no curve needs it); the model choice is made here.  The batched fits treat
    every curve as its own problem (its own damping, steps and stopping; the forward
    model acts point by point) padded to one ``width`` (:data:`PAD_POINTS`), so a
    curve's answer does not depend on the other curves of its batch: the parts give
    the bits one batch gives.
    """
    k = len(prepared)
    v = np.asarray(speed_kmh, float).reshape(k)
    serial = mapper is None or k < 2
    if serial:   # one batch, in this process: the same two steps on one part
        mapper, parts = _serial_map, [np.arange(k)]
    else:
        if workers is None:
            workers = getattr(mapper, "workers", None)
        parts = _deal(k, _part_count(k, workers))
    tasks = [
        (model, [prepared[j] for j in ix], v[ix], [contacts[j] for j in ix], kw, width)
        for ix in parts
    ]
    bl, ey, screens = [None] * k, [None] * k, [None] * k
    for ix, got in zip(parts, mapper(_fit_part, tasks), strict=True):
        for lst, res in zip((bl, ey, screens), got, strict=True):
            for j, r in zip(ix, res, strict=True):
                lst[j] = r
    try_mx = _maxwell_wanted(model, k, screens)
    mx = [None] * k
    if try_mx:
        ids = np.array(try_mx)
        table = viscoelastic._eyring_table()  # once, here, and only when needed
        mparts = [ids] if serial else [ids[ix] for ix in _deal(ids.size,
                                                                _part_count(ids.size, workers))]
        tasks = [
            ([prepared[j] for j in ix], v[ix], [contacts[j] for j in ix],
             [ey[j] for j in ix], kw, width, table)
            for ix in mparts
        ]
        for ix, got in zip(mparts, mapper(_maxwell_part, tasks), strict=True):
            for j, r in zip(ix, got, strict=True):
                mx[j] = r
    results = [
        _finish_one((model, prepared[j], float(v[j]), contacts[j], bl[j], ey[j], kw, mx[j],
                     screens[j]))
        for j in range(k)
    ]
    return results, bl, ey


def _maxwell_wanted(model, n, screens) -> list:
    """Curves that get a Maxwell-Eyring fit: all under ``maxwell``; under ``auto``
    those the screen lets identify ``G'``.
    """
    if model == "maxwell":
        return list(range(n))
    if model == "auto":
        return [j for j in range(n) if screens[j][0]]
    return []


def _fit_part(task):
    """BL, Eyring and the screen of one part (a module-level function, mapped over
    processes or a dask cluster).

    ``task = (model, prepared curves, speeds, contacts, kw, width)``; returns
    ``(bl fits, eyring fits, screens)``, one per curve (``None`` where not made).
    """
    model, prepared, vk, contacts, kw, width = task
    n = len(prepared)
    vk = np.asarray(vk, float)
    bl = fit_bl_batch(prepared, width=width) if model in ("auto", "bl") else [None] * n
    ey = (
        _eyring_batch(prepared, vk, contacts, kw["viscosity"], kw["inlet_temperature"], width)
        if model in ("auto", "eyring", "maxwell")
        else [None] * n
    )
    screens = (
        maxwell_screen(prepared, vk, contacts, ey, width=width, **kw)
        if model == "auto"
        else [None] * n
    )
    return bl, ey, screens


def _maxwell_part(task):
    """The Maxwell-Eyring fits of one part (mapped as :func:`_fit_part`): one batch,
    warm-started from the Eyring fits, with the profile check of ``G'``.

    ``task = (prepared curves, speeds, contacts, eyring fits, kw, width[, App. H
    table])``; returns the fits, one per curve.
    """
    prepared, vk, contacts, ey, kw, width, *table = task
    if table:
        viscoelastic._install_eyring_table(table[0])
    fitted = fit_maxwell_batch(prepared, np.asarray(vk, float), contacts, ey, width=width,
                               **kw)
    for r, e in zip(fitted, ey, strict=True):
        shear_modulus_profile(r, e)
    return fitted


def _serial_map(func, tasks):
    """The builtin ``map`` as a list: the mapper of the one-batch path."""
    return [func(t) for t in tasks]


def _finish_one(task) -> InversionResult:
    """The per-curve end of :func:`invert_many`: the model choice, with the
    Maxwell-Eyring fit where asked for or where ``auto`` finds Eyring wanting.
    """
    model, c, vi, ci, bl, ey, kw, *rest = task
    done = rest[0] if rest else None
    screen = rest[1] if len(rest) > 1 else None

    def mx():
        if done is not None:
            return done
        return fit_eyring(c, vi, ci, shear_modulus=True, start=ey.rheology, **kw)

    if model == "bl":
        r = bl
    elif model == "eyring":
        r = ey
    elif model == "maxwell":
        r = mx()
    else:
        r = auto_choice(c, {"bl": bl, "eyring": ey}, mx, screen)
    if model != "auto":
        r.reason = "requested"
    return _no_fit_is_none(r)


def _fitted_only(fits, message, what):
    """The fits with a rheology (the starting values of :func:`fit_class`)."""
    got = [r for r in fits if r is not None and r.rheology is not None]
    if not got:
        raise RheologyError(f"{message}: no curve has a {what} fit to start from")
    return got


class _JointModel:
    """One problem whose parameters are shared by all rows of a ``FullFilmBatch``.

    The joint fit of a class: residual ``(1, K n)``, Jacobian ``(1, K n, p)``.
    """

    def __init__(self, batch):
        self.batch = batch
        self.rows = np.arange(batch.k)

    def evaluate(self, x, idx, start=None):
        r, state = self.batch.evaluate(np.repeat(x, self.batch.k, axis=0), self.rows, start)
        return r.reshape(1, -1), state

    def jacobian(self, x, idx, state, upper):
        j = self.batch.jacobian(np.repeat(x, self.batch.k, axis=0), self.rows, state, upper)
        return j.reshape(1, -1, j.shape[-1])


def fit_class(
    curves,
    speed_kmh,
    contacts,
    *,
    viscosity=DEFAULT_VISCOSITY,
    inlet_temperature=DEFAULT_INLET_TEMPERATURE,
    fits=None,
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
    fits : tuple of (list, list), optional
        The per-curve BL and Eyring fits of ``curves`` (as :func:`fit_bl_batch` and
        :func:`fit_eyring_batch` give them, e.g. from :func:`invert_many`): their
        medians are the starting values; default: fitted here.

    Returns
    -------
    InversionResult
        BL or Eyring (with heating), chosen by BIC; ``n_points`` counts the bins of all
        curves; the apparent viscosity refers to the first curve's contact.

    Notes
    -----
    The per-curve fits (:func:`fit_bl_batch`, :func:`fit_eyring_batch`) give the
    starting values (their medians); the joint fit then shares ``f_C, S_ep`` or
    ``tau_0, z, S_0`` over all curves, each at its own speed and load (the Eyring one
    with the implicit Jacobian of ``batch.FullFilmBatch``).  On field curves a single
    curve pins ``tau_0`` to some 15-30 %; the joint fit of a class averages that down.
    """
    k = len(curves)
    if k == 0:
        raise RheologyError("fit_class needs at least one curve.")
    x, y, w = _pad(curves, 0)  # one problem: padded to its longest curve
    keep = w.ravel() > 0
    v = np.asarray(speed_kmh, float).reshape(k, 1)
    mask = np.ones((1, int(w.size)), bool)
    message = f"joint fit of {k} curves"

    def solution(xb, j, r, conv):
        cov = batched_covariances(j[:, keep], r[:, keep], mask[:, keep])
        return LsqSolution(
            x=xb[0],
            covariance=cov[0],
            residual=r[0, keep],
            converged=bool(conv[0]),
            message=message,
        )

    bl_each, ey_each = fits if fits is not None else (None, None)
    if bl_each is None or any(r is None or r.rheology is None for r in bl_each):
        bl_each = fit_bl_batch(curves)
    bl_each = _fitted_only(bl_each, message, "BL")
    bl0 = np.median(
        [[r.values["f_c"], math.log(r.values["s_ep_pct"] / 100.0)] for r in bl_each],
        axis=0,
    )

    def resid_bl(p, idx):
        return (w * (bl_cof(x, p[0, 0], math.exp(p[0, 1])) - y)).reshape(1, -1)

    lower, upper = _bounds(BL_NAMES)
    bl = _bl_result(
        solution(*batched_least_squares(resid_bl, bl0[None, :], lower, upper)), w.ravel()[keep]
    )
    if ey_each is None or any(r is None or r.rheology is None for r in ey_each):
        ey_each = fit_eyring_batch(
            curves, v[:, 0], contacts, viscosity=viscosity, inlet_temperature=inlet_temperature
        )
    ey_each = _fitted_only(ey_each, message, "Eyring")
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
    names = list(EYRING_NAMES)
    lower, upper = _bounds(names)
    joint = _JointModel(FullFilmBatch(x, y, w, v[:, 0], contacts, viscosity=viscosity,
                                      inlet_temperature=inlet_temperature, maxwell=False))
    xb, j, r, conv = levenberg_marquardt(joint, ey0[None, :], lower, upper)
    if not np.all(np.isfinite(r)):
        raise RheologyError(f"{message}: the Eyring model refused the start {ey0.tolist()}")
    ey = _ehl_result(
        solution(xb, j, r, conv),
        w.ravel()[keep],
        names,
        contact=contacts[0],
        viscosity=viscosity,
        inlet_temperature=inlet_temperature,
    )
    r = choose_model({"bl": bl, "eyring": ey})
    r.reason += f"; joint fit of {k} curves (Maxwell-Eyring not fitted jointly)"
    return r
