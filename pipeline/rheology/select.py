"""Which rheological model describes a curve (thesis section 6.2), and why.

Criteria (per fitted model, all reported in ``InversionResult.criteria`` and in the
``reason``):

* ``BIC = n ln(RSS/n) + k ln(n)`` (:func:`bic`) and the small-sample Akaike
  ``AICc = n ln(RSS/n) + 2k + 2k(k+1)/(n-k-1)`` (:func:`aicc`), with ``n`` the bins
  of the prepared curve, ``k`` the fitted parameters and ``RSS`` the weighted residual
  sum of squares.  The choice is made on BIC (the stronger penalty: a further
  parameter must earn ``ln n`` ~ 4 units), AICc is reported beside it.
* which parameters sit at a bound and which are identified by the data
  (``result.parameter_statuses``: the 95 % interval from the covariance lies inside
  the bounds of the fit);
* whether the fit describes the curve within its noise (:func:`within_noise`:
  residual runs test and RMS against the curve's own noise).

The rule (:func:`choose_model`):

1. Maxwell-Eyring is admissible only where its ``G'`` is identified: the interval of
   ``ln G'`` ends below ``ln`` :data:`~.invert.MAXWELL_MAX_SHEAR_MODULUS` and the
   profile likelihood excludes the Eyring limit ``G' -> inf``
   (:func:`shear_modulus_profile`).  A Maxwell layer whose curve an Eyring layer
   reproduces (Table 6.4 "Ex" at 80 km/h) is reported as Eyring.
2. A model with a parameter at a bound is not chosen while another admissible model
   without one describes the curve within noise; and whenever an admissible model
   without a parameter at a bound exists, that one is preferred (a value at a bound
   is a limit of the search box, not an estimate: the Eyring fit of the Low
   representative curve runs ``tau_0`` to its 300 MPa bound, the Newtonian limit of
   Eq. 3.23, where the Maxwell-Eyring fit finds Table 6.4 Ref).
3. Maxwell-Eyring over an admissible Eyring fit only with a BIC gain of at least
   :data:`MAXWELL_MIN_BIC_GAIN` ("very strong" on the Kass-Raftery scale).
4. Otherwise the lowest BIC.

Maxwell-Eyring is fitted (costly: the App. H field inside the heating fixed point)
only where the data can identify ``G'``: where the Eyring fit failed or has a
parameter at a bound, or where the score test of ``G'`` at the Eyring limit
(``invert.maxwell_screen``) says that a finite ``G'`` would explain part of the
Eyring residual beyond its noise.  (:func:`eyring_misfit`, residual runs and RMS
against the curve's own noise, is reported beside it; on field curves its noise
estimate from neighbouring points misses the noise the force filter correlates
over ~0.1 s, so it flagged nearly every Eyring curve of the simulator.)
"""

from __future__ import annotations

import math

import numpy as np

from .prepare import PreparedCurve
from .result import InversionResult

__all__ = [
    "MAXWELL_MIN_BIC_GAIN",
    "MISFIT_RMS_RATIO",
    "MISFIT_RUNS_Z",
    "PROFILE_CHI2_95",
    "aicc",
    "auto_choice",
    "shear_modulus_profile",
    "bic",
    "within_noise",
    "choose_model",
    "eyring_misfit",
    "runs_z",
]

MAXWELL_MIN_BIC_GAIN = 10.0
"""BIC improvement Maxwell-Eyring must make over Eyring to be chosen [-]."""

#: An Eyring fit "cannot describe" a curve when its residual runs z is below this ...
MISFIT_RUNS_Z = -2.0
#: ... or its RMS exceeds this many times what the curve's noise gives.
MISFIT_RMS_RATIO = 1.3


def bic(rss, n, k) -> float:
    """Bayesian information criterion ``n ln(RSS/n) + k ln(n)`` of a fit [-].

    Parameters
    ----------
    rss : float
        Residual sum of squares (floored at ``1e-300``).
    n, k : int
        Points and fitted parameters.
    """
    return float(n * math.log(max(rss, 1e-300) / n) + k * math.log(n))


def aicc(rss, n, k) -> float:
    """Small-sample Akaike criterion ``n ln(RSS/n) + 2k + 2k(k+1)/(n-k-1)`` [-]."""
    corr = 2.0 * k * (k + 1) / (n - k - 1) if n - k - 1 > 0 else np.inf
    return float(n * math.log(max(rss, 1e-300) / n) + 2 * k + corr)


def within_noise(curve: PreparedCurve | None, fit: InversionResult) -> bool:
    """Tell whether the fit describes the curve within its noise.

    Residual runs z >= :data:`MISFIT_RUNS_Z` and RMS <= :data:`MISFIT_RMS_RATIO` times
    the curve's expected RMS.
    """
    if curve is None or fit.residual is None or fit.rheology is None:
        return False
    exp = curve.expected_rms
    return bool(
        runs_z(fit.residual) >= MISFIT_RUNS_Z and exp > 0 and fit.rms <= MISFIT_RMS_RATIO * exp
    )


PROFILE_CHI2_95 = 3.841458820694124
"""95 % quantile of chi-square with one degree of freedom [-]."""


def shear_modulus_profile(maxwell: InversionResult, eyring: InversionResult | None) -> bool:
    """Profile check of ``G'`` at the Eyring limit; downgrade its status if it fails.

    ``G'`` is called identified (status ``fitted``) only where, besides its 95 %
    interval ending below the Eyring-equivalent modulus
    (``result.parameter_statuses``), the curve excludes ``G' -> inf`` on the profile
    likelihood: the Eyring fit (the Maxwell-Eyring model at ``G' = inf``, the other
    parameters re-fitted) leaves ``RSS_E - RSS_M > chi2_1(0.95) s^2`` with
    ``s^2 = RSS_M / (n - 4)``.  The interval alone can mislead where the fit is
    degenerate (a curve without its rise at small slip: every other interval then
    spans decades and that of ``G'`` is an artefact of the linearisation).

    Parameters
    ----------
    maxwell, eyring : InversionResult
        The Maxwell-Eyring and Eyring fits of one curve (same bins).

    Returns
    -------
    bool
        Whether ``G'`` stays identified; ``maxwell.profile`` records
        ``{"delta_rss_over_s2", "threshold"}``.
    """
    st = maxwell.status.get("shear_modulus_pa")
    if maxwell.rheology is None or st is None:
        return False
    if eyring is None or eyring.rheology is None or eyring.residual is None:
        return st == "fitted"
    # same bins and weights: the weighted RSS are n_w rms^2 with one n_w
    n = maxwell.n_points
    rss_m, rss_e = float(maxwell.rms) ** 2, float(eyring.rms) ** 2
    stat = (rss_e - rss_m) / rss_m * max(n - 4, 1) if rss_m > 0 else np.inf
    maxwell.profile = {"delta_rss_over_s2": float(stat), "threshold": PROFILE_CHI2_95}
    if st == "fitted" and not stat > PROFILE_CHI2_95:
        maxwell.status["shear_modulus_pa"] = "not_identified"
    return maxwell.status["shear_modulus_pa"] == "fitted"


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


def auto_choice(curve: PreparedCurve, fits: dict, try_maxwell, screen=None) -> InversionResult:
    """Finish an automatic choice given BL and Eyring fits and a Maxwell fitter.

    Parameters
    ----------
    curve : PreparedCurve
    fits : dict
        ``{"bl": ..., "eyring": ...}`` (the Maxwell fit is added when tried).
    try_maxwell : callable or InversionResult
        ``() -> InversionResult``, called only where :func:`eyring_misfit` says so
        (or the Maxwell-Eyring fit itself, done beforehand in a batch).
    screen : tuple of (bool, str), optional
        Whether to try Maxwell-Eyring and why (``invert.maxwell_screen``, the score
        test); default :func:`eyring_misfit`.

    Returns
    -------
    InversionResult
        :func:`choose_model`'s pick, its ``reason`` saying whether Maxwell was tried.
    """
    bad, why = eyring_misfit(curve, fits["eyring"]) if screen is None else screen
    if bad and try_maxwell is not None:
        fits["maxwell"] = try_maxwell if isinstance(try_maxwell, InversionResult) else try_maxwell()
        shear_modulus_profile(fits["maxwell"], fits["eyring"])
        note = f"; {why}: maxwell tried"
    else:
        note = f"; {why}: eyring describes the curve, maxwell not tried"
    r = choose_model(fits, curve)
    r.reason += note
    return r


def _fmt_interval(fit, name):
    lo, hi = fit.intervals.get(name, (np.nan, np.nan))
    return f"[{lo:.3g}, {hi:.3g}]"


def choose_model(fits: dict, curve: PreparedCurve | None = None) -> InversionResult:
    """Pick the model of a curve from its fits (module docstring), with the reason.

    Parameters
    ----------
    fits : dict
        ``model -> InversionResult``.
    curve : PreparedCurve, optional
        The curve (for :func:`within_noise`); without it no fit counts as within noise.

    Returns
    -------
    InversionResult
        The chosen fit, with ``reason`` (criteria of every model and why the others
        were not chosen), ``criteria`` and ``alternatives``.
    """
    ok = {k: v for k, v in fits.items() if v.rheology is not None and np.isfinite(v.bic)}
    if not ok:
        r = fits.get("bl") or next(iter(fits.values()))
        r.reason = "no model could be fitted"
        return r
    crit = {}
    for k, v in fits.items():
        crit[k] = {
            "rms": float(v.rms),
            "bic": float(v.bic),
            "aicc": float(v.aicc),
            "at_bound": sorted(p for p, st in v.status.items() if st == "at_bound"),
            "identified": v.identified,
            "within_noise": within_noise(curve, v),
            "admissible": k in ok,
        }
    dropped = {}
    cand = dict(ok)
    mx = cand.get("maxwell")
    if mx is not None and mx.status.get("shear_modulus_pa") != "fitted":
        prof = mx.profile.get("delta_rss_over_s2", np.nan)
        dropped["maxwell"] = (
            f"G' {mx.status.get('shear_modulus_pa')} (95 % interval "
            f"{_fmt_interval(mx, 'shear_modulus_pa')} Pa, profile dRSS/s2 at the Eyring "
            f"limit {prof:.1f} vs {PROFILE_CHI2_95:.2f}: the Eyring limit is not excluded)"
        )
        cand.pop("maxwell")
    free = [k for k in cand if not crit[k]["at_bound"]]
    if free:
        for k in [k for k in cand if crit[k]["at_bound"]]:
            quiet = [f for f in free if crit[f]["within_noise"]]
            why = (
                f"within noise: {', '.join(quiet)}"
                if quiet
                else f"not at a bound: {', '.join(free)}"
            )
            dropped[k] = f"{', '.join(crit[k]['at_bound'])} at bound ({why})"
            cand.pop(k)
    mx, ey = cand.get("maxwell"), cand.get("eyring")
    if mx is not None and ey is not None:
        gain = ey.bic - mx.bic
        if gain < MAXWELL_MIN_BIC_GAIN:
            dropped["maxwell"] = f"BIC gain over eyring {gain:.1f} < {MAXWELL_MIN_BIC_GAIN:g}"
            cand.pop("maxwell")
    for k in fits:
        crit[k]["admissible"] = k in cand
    best = min(cand, key=lambda k: cand[k].bic)
    r = cand[best]
    table = ", ".join(
        f"{k} BIC {c['bic']:.1f} AICc {c['aicc']:.1f} rms {c['rms']:.2g}"
        for k, c in crit.items()
        if np.isfinite(c["bic"])
    )
    note = "".join(f"; {k} not chosen: {why}" for k, why in dropped.items())
    ident = ", ".join(r.identified) or "none"
    r.reason = f"{best}: lowest BIC of the admissible fits ({table}){note}; identified: {ident}"
    r.criteria = crit
    r.alternatives = {k: (v.rms, v.bic) for k, v in fits.items() if k != best}
    return r
