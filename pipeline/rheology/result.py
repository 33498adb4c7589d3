"""The result of inverting a curve, and the status of each fitted parameter.

Every fitted parameter carries a standard error from the Jacobian (the covariance
``s^2 (J^T J)^-1`` inflated by :func:`trispec.pipeline.lsq.ar1_inflation` for
residuals correlated along slip), and a status (:data:`STATUSES`):

``fitted``
    identified: relative standard error at most :data:`IDENTIFIED_REL_SE` (for ``z``
    and ``S_0`` relative to ``max(|value|, 0.05)``);
``fixed``
    not fitted (given);
``at_bound``
    the fit ran into a bound (the value is a limit, not an estimate);
``not_identified``
    fitted, but the curve does not constrain it: its marginal standard error (which
    includes its correlation with the other fitted parameters) is large;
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
    "InversionResult",
    "parameter_statuses",
    "weighted_rms",
]

STATUSES = ("fitted", "fixed", "at_bound", "not_identified", "estimate")
"""Statuses of a reported parameter (module docstring)."""

IDENTIFIED_REL_SE = 0.25
"""Largest relative standard error of a parameter still called identified [-]."""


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

    def to_dict(self) -> dict:
        """Flat, JSON-friendly record (``model``, the values, ``<name>_se``, statuses)."""
        d = {"model": self.model}
        for k, v in self.values.items():
            d[k] = _num(v)
            if k in self.errors:
                d[f"{k}_se"] = _num(self.errors[k])
        d["status"] = dict(self.status)
        d.update(
            rms=_num(self.rms),
            bic=_num(self.bic),
            n_points=int(self.n_points),
            converged=bool(self.converged),
            reason=self.reason,
            message=self.message,
        )
        if self.alternatives:
            d["alternatives"] = {
                k: {"rms": _num(v[0]), "bic": _num(v[1])} for k, v in self.alternatives.items()
            }
        return d


def _num(v):
    v = float(v)
    return v if math.isfinite(v) else None


def parameter_statuses(x, cov, lower, upper, names, rel_scale):
    """Status and standard error of each fitted parameter.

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
    rel_scale : numpy.ndarray
        ``(p,)`` scale the standard error is compared with (1 for a logarithm).

    Returns
    -------
    status : dict
        ``name -> "at_bound" | "not_identified" | "fitted"``: ``at_bound`` within
        ``1e-4`` of the span from a bound, ``fitted`` where ``se / rel_scale`` is at most
        :data:`IDENTIFIED_REL_SE`.
    se : numpy.ndarray
        ``(p,)`` standard errors.
    """
    se = np.sqrt(np.maximum(np.diag(cov), 0.0))
    out = {}
    span = upper - lower
    for i, nm in enumerate(names):
        if min(x[i] - lower[i], upper[i] - x[i]) < 1e-4 * span[i]:
            out[nm] = "at_bound"
            continue
        if not se[i] / rel_scale[i] <= IDENTIFIED_REL_SE:
            out[nm] = "not_identified"
        else:
            out[nm] = "fitted"
    return out, se


def weighted_rms(wres, w) -> float:
    """Weighted RMS ``sqrt(sum (w r)^2 / sum w^2)`` of residuals ``r`` from ``w r`` [-]."""
    return float(np.sqrt(np.sum(wres**2) / np.sum(w**2)))
