"""Least squares with covariances, and a batched Levenberg-Marquardt (generic solvers).

* :func:`least_squares_with_covariance`: one bounded problem (scipy's trust-region
  reflective solver) with the covariance ``s^2 (J^T J)^+`` of its solution;
* :func:`batched_least_squares`: many independent small problems at once, one
  vectorised residual evaluation per trial for all of them, and
  :func:`batched_covariances` for their solutions;
* :func:`ar1_inflation`: the variance factor for residuals correlated along the
  abscissa, which the least-squares covariance ignores.

The rheology inversion (``trispec.pipeline.rheology``) runs on these.  The Eq. 5.2 fit
(``trispec.pipeline.fit``) keeps its own solver with the closed-form Jacobian.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import least_squares

__all__ = [
    "LsqSolution",
    "ar1_inflation",
    "batched_covariances",
    "batched_least_squares",
    "damped_steps",
    "least_squares_with_covariance",
]


@dataclass(frozen=True)
class LsqSolution:
    """The solution of one least-squares problem.

    Attributes
    ----------
    x : numpy.ndarray
        ``(p,)`` parameters at the solution.
    covariance : numpy.ndarray
        ``(p, p)`` covariance ``s^2 (J^T J)^+`` with ``s^2 = RSS / (n - p)``.
    residual : numpy.ndarray
        ``(n,)`` (weighted) residuals at the solution.
    converged : bool
    message : str
    cost : float
        ``RSS / 2``.
    """

    x: np.ndarray
    covariance: np.ndarray
    residual: np.ndarray
    converged: bool
    message: str = ""
    cost: float = float("nan")


def least_squares_with_covariance(fun, x0, lower, upper, max_nfev=200, tol=1e-10) -> LsqSolution:
    """Bounded nonlinear least squares with the covariance of the solution.

    Parameters
    ----------
    fun : callable
        ``fun(x) -> r``: the (weighted) residuals ``(n,)`` at parameters ``(p,)``.
    x0 : array_like
        ``(p,)`` starting values (moved inside the bounds by ``1e-9`` of the span).
    lower, upper : numpy.ndarray
        ``(p,)`` bounds.
    max_nfev : int
        Largest number of residual evaluations.
    tol : float
        ``xtol``, ``ftol`` and ``gtol`` of ``scipy.optimize.least_squares``.

    Returns
    -------
    LsqSolution

    Raises
    ------
    ValueError, ArithmeticError
        Whatever ``fun`` raises at a trial point.

    Notes
    -----
    ``scipy.optimize.least_squares(method="trf", x_scale="jac")``; the covariance is
    ``s^2 pinv(J^T J)`` with ``s^2 = RSS / max(n - p, 1)`` at the returned Jacobian.
    """
    x0 = np.clip(
        np.asarray(x0, float), lower + 1e-9 * (upper - lower), upper - 1e-9 * (upper - lower)
    )
    res = least_squares(
        fun,
        x0,
        bounds=(lower, upper),
        method="trf",
        x_scale="jac",
        xtol=tol,
        ftol=tol,
        gtol=tol,
        max_nfev=max_nfev,
    )
    n, k = res.fun.size, x0.size
    dof = max(n - k, 1)
    s2 = float(res.fun @ res.fun) / dof
    j = res.jac
    cov = np.linalg.pinv(j.T @ j) * s2
    return LsqSolution(
        x=res.x,
        covariance=cov,
        residual=res.fun,
        converged=bool(res.success),
        message=str(res.message),
        cost=float(res.cost),
    )


def ar1_inflation(residual) -> float:
    """Variance factor ``(1 + rho) / (1 - rho)`` for residuals correlated in sequence [-].

    Parameters
    ----------
    residual : array_like
        Residuals in the order of the abscissa (e.g. along slip).

    Returns
    -------
    float
        1 for fewer than 4 residuals or all equal.

    Notes
    -----
    ``rho`` is the lag-1 autocorrelation of the residuals (clipped to [0, 0.9]); the
    variance of a mean of AR(1) errors is ``(1 + rho) / (1 - rho)`` times that of
    independent ones.  On field traction curves the force filter and the vibration
    noise make neighbouring bins share their errors, which the least-squares
    covariance ignores.
    """
    r = np.asarray(residual, dtype=float)
    r = r - r.mean()
    den = float(r @ r)
    if r.size < 4 or den <= 0:
        return 1.0
    rho = float(np.clip((r[1:] @ r[:-1]) / den, 0.0, 0.9))
    return (1.0 + rho) / (1.0 - rho)


def damped_steps(m, rhs):
    """Steps ``m^-1 rhs`` of ``(k, p, p)`` damped normal matrices, and which are singular.

    One batched ``np.linalg.solve``; only if it raises (a matrix exactly singular in
    floating point, e.g. collinear Jacobian columns once ``1 + lambda == 1``) each
    matrix alone, the singular ones flagged (``step`` 0 there).  A solve that returns
    a NaN step counts as singular too (it was a refused trial before as well: a NaN
    cost).  The rows solved one at a time go
    through the same LAPACK call per matrix as the batched solve, so the other rows'
    steps are the same bits.
    """
    try:
        step = np.linalg.solve(m, rhs[..., None])[..., 0]
    except np.linalg.LinAlgError:
        step = np.zeros(rhs.shape)
        for i in range(m.shape[0]):  # rare: find the singular ones
            try:
                step[i] = np.linalg.solve(m[i : i + 1], rhs[i : i + 1, :, None])[0, :, 0]
            except np.linalg.LinAlgError:
                step[i] = np.nan
    singular = np.isnan(step).any(axis=1)
    step[singular] = 0.0
    return step, singular


def batched_least_squares(
    residual, x0, lower, upper, max_iter=100, ftol=1e-10, xtol=1e-10, stop_when=None
):
    """Levenberg-Marquardt for many independent small problems at once, within bounds.

    Parameters
    ----------
    residual : callable
        ``residual(X, idx) -> R``: weighted residuals ``(len(idx), n)`` of the problems
        ``idx`` at parameters ``X`` ``(len(idx), p)``; one vectorised call per trial.
    x0 : numpy.ndarray
        ``(K, p)`` starting values.
    lower, upper : numpy.ndarray
        ``(p,)`` bounds (steps are projected onto them).
    max_iter : int
        Iterations (each: ``p`` Jacobian evaluations and one trial, on the problems
        still active).
    ftol, xtol : float
        Relative cost decrease and relative step below which a problem stops.
    stop_when : callable, optional
        ``stop_when(X) -> (len(X),) bool``: problems whose accepted parameters satisfy
        it stop there (not counted as converged), e.g. a fit that has run into a
        limit where the model no longer depends on a parameter.

    Returns
    -------
    x : numpy.ndarray
        ``(K, p)`` solutions.
    jac : numpy.ndarray
        ``(K, n, p)`` forward-difference Jacobian at the solutions.
    res : numpy.ndarray
        ``(K, n)`` residuals at the solutions.
    converged : numpy.ndarray
        ``(K,)`` bool.

    Notes
    -----
    Marquardt's scaling (``A + lambda diag(A)``), ``lambda`` divided by 3 on success
    and multiplied by 4 on failure; a problem stops when its accepted step changes the
    cost or the parameters by less than the tolerances, or ``lambda > 1e10``.
    """
    lower = np.asarray(lower, float)
    upper = np.asarray(upper, float)
    span = upper - lower
    x = np.clip(np.asarray(x0, float), lower + 1e-9 * span, upper - 1e-9 * span)
    k_all, p = x.shape
    every = np.arange(k_all)
    r = residual(x, every)
    cost = np.sum(r**2, axis=1)
    lam = np.full(k_all, 1e-3)
    active = np.isfinite(cost)
    conv = np.zeros(k_all, bool)

    def jac(xa, idx, ra):
        j = np.empty(ra.shape + (p,))
        for c in range(p):  # a few parameter columns, each one vectorised call
            h = 1e-7 * np.maximum(np.abs(xa[:, c]), 1.0)
            up = xa[:, c] + h > upper[c]
            h = np.where(up, -h, h)
            xh = xa.copy()
            xh[:, c] += h
            j[..., c] = (residual(xh, idx) - ra) / h[:, None]
        return j

    for _ in range(max_iter):
        idx = np.nonzero(active)[0]
        if idx.size == 0:
            break
        xa, ra = x[idx], r[idx]
        j = jac(xa, idx, ra)
        a = np.einsum("knp,knq->kpq", j, j)
        g = np.einsum("knp,kn->kp", j, ra)
        d = np.einsum("kpp->kp", a)
        d = np.maximum(d, 1e-12 * np.max(d, axis=1, keepdims=True) + 1e-300)
        m = a + lam[idx, None, None] * (d[:, :, None] * np.eye(p))
        step, singular = damped_steps(m, -g)
        xn = np.where(singular[:, None], xa, np.clip(xa + step, lower, upper))
        rn = residual(xn, idx)
        cn = np.sum(rn**2, axis=1)
        # a singular damped matrix is a refused step (lambda grows), never a stop
        ok = np.isfinite(cn) & (cn < cost[idx]) & ~singular
        small = ~singular & ((np.abs(cost[idx] - cn) <= ftol * cost[idx]) | np.all(
            np.abs(xn - xa) <= xtol * (1.0 + np.abs(xa)), axis=1
        ))
        acc = idx[ok]
        x[acc], r[acc], cost[acc] = xn[ok], rn[ok], cn[ok]
        lam[acc] /= 3.0
        lam[idx[~ok]] *= 4.0
        stop = (ok & small) | (lam[idx] > 1e10) | (~ok & small)
        conv[idx[stop & (lam[idx] <= 1e10)]] = True
        if stop_when is not None:
            stop = stop | (ok & np.asarray(stop_when(xn), bool))
        active[idx[stop]] = False
    return x, jac(x, every, r), r, conv


def batched_covariances(jac, res, w_mask):
    """Per-problem covariance ``s^2 pinv(J^T J)`` of a batched solution.

    Parameters
    ----------
    jac : numpy.ndarray
        ``(K, n, p)`` Jacobians (as :func:`batched_least_squares` returns).
    res : numpy.ndarray
        ``(K, n)`` residuals.
    w_mask : numpy.ndarray
        ``(K, n)`` bool: the points that count (padding excluded from ``n``).

    Returns
    -------
    numpy.ndarray
        ``(K, p, p)`` with ``s^2 = RSS / max(n - p, 1)`` per problem.
    """
    n = np.sum(w_mask, axis=1)
    p = jac.shape[-1]
    s2 = np.sum(res**2, axis=1) / np.maximum(n - p, 1)
    return np.linalg.pinv(np.einsum("knp,knq->kpq", jac, jac)) * s2[:, None, None]
