"""The result of inverting a curve, and the status of each fitted parameter.

Every fitted parameter carries a standard error from the Jacobian (the covariance
``s^2 (J^T J)^-1`` inflated by :func:`trispec.pipeline.lsq.ar1_inflation` for
residuals correlated along slip), and a status (:data:`STATUSES`):

``fitted``
    identified by the data: the 95 % interval ``x +- 1.96 se`` of the fitted form
    (``ln tau_0``, ``z``, ``S_0``, ``ln G'``, ``f_C``, ``ln S_ep``) lies inside the
    bounds of the fit, i.e. the curve excludes the ends of the parameter's range
    (for ``G'``: the interval ends below
    :data:`~trispec.pipeline.rheology.invert.MAXWELL_MAX_SHEAR_MODULUS`, the curve
    excludes the Eyring limit ``G' -> inf``).  The standard error is the marginal
    one, so it includes the correlation with the other fitted parameters
    (``InversionResult.correlation``);
``fixed``
    not fitted (given);
``at_bound``
    the fit ran into a bound (the value is a limit, not an estimate);
``not_identified``
    fitted, but the curve does not constrain it: its 95 % interval reaches a bound
    (typically a correlation near +-1 with another parameter: the curve fixes a
    combination, not each);
``estimate``
    a closed-form estimate reported beside the fit (tangent method, App. J).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from trispec.model.layer import LayerRheology

__all__ = [
    "IDENTIFIED_REL_SE",
    "STATUSES",
    "Z95",
    "InversionResult",
    "correlations",
    "parameter_statuses",
    "weighted_rms",
]

STATUSES = ("fitted", "fixed", "at_bound", "not_identified", "estimate")
"""Statuses of a reported parameter (module docstring)."""

IDENTIFIED_REL_SE = 0.25
"""Largest relative standard error of the *derived* apparent viscosity still called
identified [-] (fitted parameters are judged by their interval, module docstring)."""

Z95 = 1.959963984540054
"""Two-sided 95 % quantile of the normal distribution [-]."""


@dataclass
class InversionResult:
    """The rheology fitted to one curve with one model.

    Attributes
    ----------
    model : str
    rheology : LayerRheology or None
        ``None`` when the fit failed.
    values, errors : dict
        Reported parameters and their standard errors, in the output units
        (``f_c`` [-], ``s_ep_pct`` [%], ``eyring_stress_pa``, ``viscosity_pa_s``,
        ``pressure_viscosity_index``, ``temperature_viscosity_index``,
        ``shear_modulus_pa``, ``apparent_viscosity_pa_s``, ...).
    status : dict
        Per parameter: one of :data:`STATUSES`.
    rms : float
        Weighted root-mean-square residual of COF [-].
    bic : float
        Bayesian information criterion of the fit.
    n_points : int
    converged : bool
    message : str
    reason : str
        Why this model was chosen (set by ``invert_curve``).
    alternatives : dict
        ``model -> (rms, bic)`` of the fits not chosen.
    residual : numpy.ndarray or None
        Unweighted residuals of COF at the bins [-].
    aicc : float
        Small-sample Akaike criterion of the fit (``select.information_criteria``).
    correlation : dict
        ``"a/b" -> r`` correlation of the fitted parameters (fitted forms).
    intervals : dict
        ``name -> (low, high)``: 95 % interval of each fitted parameter in output units.
    criteria : dict
        Set by the model choice: ``model -> {"rms", "bic", "aicc", "at_bound",
        "identified", "admissible"}`` of every model tried.
    profile : dict
        Maxwell-Eyring: the profile check of ``G'`` at the Eyring limit
        (``select.shear_modulus_profile``).
    """

    model: str
    rheology: LayerRheology | None
    values: dict = field(default_factory=dict)
    errors: dict = field(default_factory=dict)
    status: dict = field(default_factory=dict)
    rms: float = float("nan")
    bic: float = float("nan")
    n_points: int = 0
    converged: bool = False
    message: str = ""
    reason: str = ""
    alternatives: dict = field(default_factory=dict)
    residual: np.ndarray | None = field(default=None, repr=False)
    aicc: float = float("nan")
    correlation: dict = field(default_factory=dict)
    intervals: dict = field(default_factory=dict)
    criteria: dict = field(default_factory=dict)
    profile: dict = field(default_factory=dict)

    @property
    def identified(self) -> list:
        """Names of the parameters whose status is ``fitted`` (identified by the data)."""
        return [k for k, v in self.status.items() if v == "fitted"]

    def to_dict(self) -> dict:
        """Flat, JSON-friendly record (``model``, the values, ``<name>_se``, statuses)."""
        d = {"model": self.model}
        for k, v in self.values.items():
            d[k] = _num(v)
            if k in self.errors:
                d[f"{k}_se"] = _num(self.errors[k])
        d["status"] = dict(self.status)
        if self.intervals:
            d["interval_95"] = {k: [_num(a), _num(b)] for k, (a, b) in self.intervals.items()}
        if self.correlation:
            d["correlation"] = {k: _num(v) for k, v in self.correlation.items()}
        d.update(
            rms=_num(self.rms),
            bic=_num(self.bic),
            aicc=_num(self.aicc),
            n_points=int(self.n_points),
            converged=bool(self.converged),
            reason=self.reason,
            message=self.message,
        )
        if self.alternatives:
            d["alternatives"] = {
                k: {"rms": _num(v[0]), "bic": _num(v[1])} for k, v in self.alternatives.items()
            }
        if self.profile:
            d["shear_modulus_profile"] = {k: _num(v) for k, v in self.profile.items()}
        if self.criteria:
            d["criteria"] = {
                m: {k: (_num(v) if isinstance(v, float) else v) for k, v in c.items()}
                for m, c in self.criteria.items()
            }
        return d


def _num(v):
    v = float(v)
    return v if math.isfinite(v) else None


def parameter_statuses(x, cov, lower, upper, names, rel_scale=None, ceiling=None):
    """Status and standard error of each fitted parameter (module docstring).

    Parameters
    ----------
    x : numpy.ndarray
        ``(p,)`` fitted parameters (in the fitted, possibly logarithmic, form).
    cov : numpy.ndarray
        ``(p, p)`` their covariance.
    lower, upper : numpy.ndarray
        ``(p,)`` bounds of the fit.
    names : sequence of str
        Parameter names (the keys of the returned statuses).
    rel_scale : numpy.ndarray, optional
        Unused (kept for one release: the status no longer compares a relative
        standard error with a fixed threshold).
    ceiling : dict, optional
        ``name -> value``: a tighter upper end for the interval than the bound
        (``log_shear_modulus``: ``ln`` of the Eyring-equivalent ``G'``).

    Returns
    -------
    status : dict
        ``name -> "at_bound" | "not_identified" | "fitted"``: ``at_bound`` within
        ``1e-4`` of the span from a bound; ``fitted`` where ``x +- 1.96 se`` lies inside
        ``[lower, min(upper, ceiling)]``.
    se : numpy.ndarray
        ``(p,)`` standard errors.
    """
    se = np.sqrt(np.maximum(np.diag(cov), 0.0))
    ceiling = ceiling or {}
    out = {}
    span = upper - lower
    for i, nm in enumerate(names):
        if min(x[i] - lower[i], upper[i] - x[i]) < 1e-4 * span[i]:
            out[nm] = "at_bound"
            continue
        top = min(upper[i], ceiling.get(nm, np.inf))
        lo, hi = x[i] - Z95 * se[i], x[i] + Z95 * se[i]
        out[nm] = "fitted" if (np.isfinite(se[i]) and lo > lower[i] and hi < top) else (
            "not_identified"
        )
    return out, se


def correlations(cov, names) -> dict:
    """``"a/b" -> r`` correlation coefficients of the fitted parameters (upper triangle)."""
    se = np.sqrt(np.maximum(np.diag(cov), 0.0))
    out = {}
    for i in range(len(names)):
        for j in range(i + 1, len(names)):
            den = se[i] * se[j]
            out[f"{names[i]}/{names[j]}"] = float(cov[i, j] / den) if den > 0 else float("nan")
    return out


def weighted_rms(wres, w) -> float:
    """Weighted RMS ``sqrt(sum (w r)^2 / sum w^2)`` of residuals ``r`` from ``w r`` [-]."""
    return float(np.sqrt(np.sum(wres**2) / np.sum(w**2)))
