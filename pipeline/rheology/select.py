"""Which rheological model describes a curve (thesis section 6.2).

Per curve, by the Bayesian information criterion ``n ln(RSS/n) + k ln(n)`` of the
fits (:func:`bic`).  BL and Eyring are always fitted; Maxwell-Eyring only where Eyring
cannot describe the curve (section 6.2.3; :func:`eyring_misfit`: residual runs test,
RMS against the curve's own noise, parameters at bounds), and it is chosen only where
its ``G'`` is identified and it beats Eyring by more than
:data:`MAXWELL_MIN_BIC_GAIN`.  The reason is recorded with the numbers.  A Maxwell
layer whose curve an Eyring layer reproduces within the noise (Table 6.4 "Ex" at
80 km/h) is reported as Eyring, with the Eyring-equivalent ``tau_0``.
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
    "auto_choice",
    "bic",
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


def auto_choice(curve: PreparedCurve, fits: dict, try_maxwell) -> InversionResult:
    """Finish an automatic choice given BL and Eyring fits and a Maxwell fitter.

    Parameters
    ----------
    curve : PreparedCurve
    fits : dict
        ``{"bl": ..., "eyring": ...}`` (the Maxwell fit is added when tried).
    try_maxwell : callable
        ``() -> InversionResult``, called only where :func:`eyring_misfit` says so.

    Returns
    -------
    InversionResult
        :func:`choose_model`'s pick, its ``reason`` saying whether Maxwell was tried.
    """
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
