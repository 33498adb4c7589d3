"""The full-film layer model of many curves with its Jacobian, and their batched fit.

:class:`FullFilmBatch` is ``model.layer.ehl_cof`` (Eq. 3.4-3.10 and 3.38-3.41 film,
Eq. 3.22-3.25 Eyring or Eq. 6.2, 6.14, 6.17 Maxwell-Eyring friction, Eq. 3.34-3.37
and App. C/D heating) evaluated at the bins of ``K`` curves, arranged so that a
Levenberg-Marquardt over all of them (:func:`levenberg_marquardt`) costs per
iteration one warm-started solve of the heating fixed point and a Jacobian without
any further solve:

* everything that does not depend on the fitted parameters is computed once per
  batch: the operating points (slide-to-roll ratio, sum and surface velocities), the
  heating coefficient ``c`` of Eq. 3.34-3.36 (App. C) and the contact of each curve's
  load;
* the cold fixed point ``T = T_i + c F(T)`` (App. D, :meth:`FullFilmBatch.solve`) is
  the Illinois iteration of ``model.thermal.solve_thermal_fixed_point`` with the same
  bracket, updates and stopping rule, evaluating the friction only at the points not
  yet converged: every point goes through the same arithmetic as in ``ehl_cof``, so
  the COF is the same (a test holds it equal to the batched ``ehl_cof`` bit for bit);
* a trial step starts the fixed point from the temperatures of the accepted point
  (:meth:`FullFilmBatch.solve_from`, secant steps to a tolerance 1e-4 of ``ehl_cof``'s
  1e-6 K): two or three friction evaluations instead of some fifteen, closer to the
  root than the cold solve;
* the Jacobian is implicit: with ``T*`` the solution and ``F_theta``, ``F_T`` the
  partial derivatives of the friction at fixed temperature,
  ``dF*/dtheta = F_theta / (1 - c F_T)`` (differentiate ``T* = T_i + c F(T*, theta)``),
  the partials in closed form through ``ln eta``, ``ln h_c`` and ``ln tau_0``
  (:meth:`FullFilmBatch.jacobian`).  This is the derivative that the
  forward-difference Jacobian of the whole model approximates, without its ``p``
  further fixed-point solves and without their tolerance noise (a test holds it to
  central differences of the model).

Every curve is its own problem (own damping, steps, stopping; the model acts point
by point), so a curve's answer does not depend on the other curves of its batch.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from trispec.model.errors import ConvergenceError, ModelInputError
from trispec.pipeline.lsq import damped_steps
from trispec.model.film import (
    ROELANDS_REFERENCE_PRESSURE,
    ROELANDS_VISCOSITY_INFINITY,
    central_film_thickness,
    roelands_pressure_viscosity_coefficient,
    roelands_viscosity_thermal,
)
from trispec.model.layer import MeasuringContact, operating_points
from trispec.model.shear import eyring_shear_stress
from trispec.model.thermal import (
    heating_coefficient,
    temperature_viscosity_coefficient,
    thermal_load_parameter,
    thermal_reduction_factor,
)
from trispec.model.viscoelastic import ellipse_friction, viscoelastic_friction_force

__all__ = ["FullFilmBatch", "levenberg_marquardt"]

#: Step in ``ln xi`` and ``ln D`` of the forward differences of the App. H field
#: (truncation ~5e-7 of the derivative, round-off ~1e-10).
FIELD_LOG_STEP = 1e-6

#: Secant iterations of a warm-started fixed point before the bracketed solve takes over.
WARM_ITERATIONS = 8

#: Tolerance of a warm-started fixed point, relative to ``xtol``: tighter than the cold
#: solve's, so that the residual's dependence on the parameters stays smooth far below
#: the Levenberg-Marquardt cost tolerance (secant steps converge superlinearly: about
#: one iteration more).
WARM_TOLERANCE = 1e-4

_FAILURES = (ValueError, ArithmeticError, ConvergenceError, ModelInputError)


def _stack_contacts(contacts, n):
    """Per-point arrays ``(K * n,)`` of the fields of ``K`` contacts."""
    return MeasuringContact(**{
        f.name: np.repeat(np.array([getattr(c, f.name) for c in contacts], float), n)
        for f in dataclasses.fields(MeasuringContact)
    })


class FullFilmBatch:
    """``ehl_cof`` with heating at the bins of ``K`` curves, flattened to points.

    Parameters
    ----------
    slip_pct, cof, weight : numpy.ndarray
        ``(K, n)`` bins, COF and weights (padding: weight 0).
    speed_kmh : array_like
        ``(K,)`` train speed [km/h].
    contacts : list of MeasuringContact
        ``K`` contacts (each curve's load).
    viscosity, inlet_temperature : float
        ``eta_0`` [Pa s] (fixed) and ``T_i`` [degC].
    maxwell : bool
        Maxwell-Eyring (parameters ``ln tau_0, z, S_0, ln G'``) or Eyring
        (``ln tau_0, z, S_0``).
    maxwell_method : {"table", "analytic"}
        The App. H field (as ``ehl_cof``).
    xtol : float
        Temperature tolerance of the fixed point [K] (``ehl_cof``'s 1e-6).

    Notes
    -----
    Parameters are given per curve as ``(k, p)`` rows with the curve rows ``idx``;
    ``cof(x, idx)`` equals ``ehl_cof(slip[idx], speed[idx], contacts[idx], exp(x0), eta_0,
    x1, x2, T_i, exp(x3) or inf, maxwell_method=...)`` point for point.
    """

    def __init__(self, slip_pct, cof, weight, speed_kmh, contacts, *, viscosity,
                 inlet_temperature, maxwell, maxwell_method="table", xtol=1e-6):
        x = np.asarray(slip_pct, float)
        self.k, self.n = x.shape
        self.y = np.asarray(cof, float)
        self.w = np.asarray(weight, float)
        v = np.asarray(speed_kmh, float).reshape(self.k, 1)
        sp, s, vp = operating_points(x, v)
        self.sign = np.sign(sp).ravel()
        self.s = s.ravel()
        self.vp = vp.ravel()
        v1 = self.vp * (2.0 + self.s) / 4.0
        v2 = self.vp * (2.0 - self.s) / 4.0
        self.vdif = np.abs(v1 - v2)
        ct = _stack_contacts(contacts, self.n)
        self.contact = ct
        self.c = heating_coefficient(v1, v2, ct.semi_axis_x, ct.semi_axis_y)
        self.scale = ct.area / (np.pi * ct.semi_axis_x * ct.semi_axis_y)
        self.viscosity = float(viscosity)
        self.ti = float(inlet_temperature)
        self.maxwell = bool(maxwell)
        self.method = maxwell_method
        self.xtol = float(xtol)
        self.p = 4 if maxwell else 3

    # ------------------------------------------------------------------ pieces

    def points(self, idx):
        """Point indices ``(len(idx) * n,)`` of the curve rows ``idx``."""
        return (np.asarray(idx)[:, None] * self.n + np.arange(self.n)).ravel()

    def film_parts(self, pts, z, s0):
        """Isothermal film and Pandey factor at points ``pts``: ``h_c = h_iso C``.

        ``layer_film_thickness`` with heating, operation for operation (the
        Nijenbanning film, Eq. 3.4-3.10, with the Roelands ``alpha``, Eq. 3.3, times the
        thermal reduction ``C`` of Eq. 3.38-3.41), kept apart because ``h_iso``
        depends on ``z`` only and ``C`` on ``S_0`` only (``eta_0`` and ``T_i`` fixed):
        the Jacobian re-evaluates one of them per parameter.
        """
        return self.iso_film(pts, z), self.thermal_factor(pts, s0)

    def iso_film(self, pts, z):
        """Isothermal central film ``h_iso`` [m] (Eq. 3.3-3.10)."""
        ct = self.contact
        alpha = roelands_pressure_viscosity_coefficient(self.viscosity, z)
        return central_film_thickness(ct.normal_load[pts], self.vp[pts], self.viscosity, alpha,
                                      ct.radius_x[pts], ct.radius_y[pts],
                                      ct.reduced_modulus[pts])

    def thermal_factor(self, pts, s0):
        """Pandey thermal reduction ``C`` [-] of the inlet (Eq. 3.38-3.41)."""
        q = thermal_load_parameter(
            temperature_viscosity_coefficient(self.viscosity, self.ti, s0), self.viscosity,
            self.vp[pts])
        return thermal_reduction_factor(q, self.s[pts])

    def friction(self, pts, temp, tau, z, s0, g, h):
        """Friction force [N] at contact temperatures ``temp`` (Eq. 3.25 / 6.17, 3.37).

        As ``thermal_eyring_friction``'s ``friction(T)``: the Roelands viscosity at
        ``p_m`` and ``T`` (Eq. 3.37), the shear rate ``v_dif / h_c`` (Eq. 3.22), the
        Eyring stress over ``A_H`` or the Maxwell-Eyring force of App. H scaled by
        ``A_H / (pi a b)``.
        """
        ct = self.contact
        eta = roelands_viscosity_thermal(ct.mean_pressure[pts], temp, self.viscosity, self.ti,
                                         z, s0)
        gd = self.vdif[pts] / h
        if self.maxwell:
            return self.scale[pts] * viscoelastic_friction_force(
                gd, eta, tau, g, self.vp[pts], ct.semi_axis_x[pts], ct.semi_axis_y[pts],
                law="eyring", method=self.method)
        return ct.area[pts] * eyring_shear_stress(gd, eta, tau)

    def _params(self, x, pts_per_row):
        """Per-point ``tau_0, z, S_0, G'`` of parameter rows ``x`` ``(k, p)``."""
        rep = np.repeat
        tau = rep(np.exp(x[:, 0]), pts_per_row)
        z = rep(x[:, 1], pts_per_row)
        s0 = rep(x[:, 2], pts_per_row)
        g = rep(np.exp(x[:, 3]), pts_per_row) if self.maxwell else np.inf
        return tau, z, s0, g

    # ------------------------------------------------------------------ fixed point

    def solve(self, pts, fric):
        """``T = T_i + c F(T)`` at points ``pts`` (App. D), Illinois on the open points.

        The iteration of ``model.thermal.solve_thermal_fixed_point`` (same bracket,
        updates and stopping rule), with ``fric(T, sel)`` evaluated only where the
        root is not yet found: each point sees the same sequence of operations.

        Returns
        -------
        temperature, friction : numpy.ndarray
            ``T_f`` and ``F(T_f)`` [degC], [N].
        failed : numpy.ndarray
            bool: no bracket (``F`` increasing in ``T``) or no convergence.
        """
        xtol = self.xtol
        c = self.c[pts]
        ti = np.full(pts.size, self.ti)
        every = np.arange(pts.size)
        lo = ti.copy()
        f_lo = fric(lo, every)
        g_lo = -c * f_lo
        hi = ti + c * f_lo
        f_hi = fric(hi, every)
        g_hi = hi - ti - c * f_hi
        slack = 1e-3 * np.abs(c * f_lo)
        flat = (g_hi < 0) & (g_hi >= -slack - 1e-12 * np.maximum(1.0, np.abs(hi)))
        g_hi = np.where(flat, 0.0, g_hi)
        failed = ~(g_hi >= -1e-12 * np.maximum(1.0, np.abs(hi)))
        done = ((hi - lo) <= xtol) | flat | failed
        t = np.where(done, hi, lo)
        f_t = np.where(done, f_hi, f_lo)
        side = np.zeros(pts.size, dtype=int)
        open_ = np.nonzero(~done)[0]
        for _ in range(100):
            if open_.size == 0:
                break
            lo_o, hi_o, glo_o, ghi_o = lo[open_], hi[open_], g_lo[open_], g_hi[open_]
            den = ghi_o - glo_o
            with np.errstate(invalid="ignore", divide="ignore"):
                t_new = np.where(den > 0, hi_o - ghi_o * (hi_o - lo_o) / den, 0.5 * (lo_o + hi_o))
            t_new = np.clip(t_new, lo_o, hi_o)
            f_new = fric(t_new, open_)
            g_new = t_new - ti[open_] - c[open_] * f_new
            upper = g_new > 0
            sd = side[open_]
            hi[open_] = np.where(upper, t_new, hi_o)
            g_hi[open_] = np.where(upper, g_new, np.where(sd == -1, 0.5 * ghi_o, ghi_o))
            lo[open_] = np.where(upper, lo_o, t_new)
            g_lo[open_] = np.where(upper, np.where(sd == 1, 0.5 * glo_o, glo_o), g_new)
            side[open_] = np.where(upper, 1, -1)
            t[open_] = t_new
            f_t[open_] = f_new
            fin = (np.abs(g_new) <= xtol) | ((hi[open_] - lo[open_]) <= xtol)
            open_ = open_[~fin]
        failed[open_] = True
        return t, f_t, failed

    def solve_from(self, pts, fric, start, slope):
        """``T = T_i + c F(T)`` started from nearby temperatures (a warm start).

        Secant iterations on ``g(T) = T - T_i - c F(T)`` from ``start`` (the solution at
        the parameters of the previous accepted step) with the first slope ``slope``
        (``g' = 1 - c F_T >= 1`` where ``F`` falls with ``T``, App. D), stopping at
        ``|g| <= xtol`` as :meth:`solve` does; points not converged in
        :data:`WARM_ITERATIONS` go to :meth:`solve`.  A root with ``|g| <= xtol`` lies
        within ``xtol`` of the one :meth:`solve` finds (``g' >= 1``), so the friction
        agrees with the cold solve to ``|F_T| xtol`` (~1e-8 of it).

        Returns
        -------
        temperature, friction, failed, slope : numpy.ndarray
            As :meth:`solve`, and the last secant slope (the next warm start's).
        """
        xtol = WARM_TOLERANCE * self.xtol
        c = self.c[pts]
        ti = self.ti
        every = np.arange(pts.size)
        t = np.maximum(np.asarray(start, float), ti)
        f = fric(t, every)
        g = t - ti - c * f
        sl = np.where(np.isfinite(slope) & (slope >= 0.5), slope, 1.0)
        open_ = np.nonzero(~(np.abs(g) <= xtol))[0]
        for _ in range(WARM_ITERATIONS):
            if open_.size == 0:
                break
            t_o, g_o = t[open_], g[open_]
            t_new = np.maximum(t_o - g_o / sl[open_], ti)
            f_new = fric(t_new, open_)
            g_new = t_new - ti - c[open_] * f_new
            dt = t_new - t_o
            with np.errstate(invalid="ignore", divide="ignore"):
                sec = (g_new - g_o) / dt
            sl[open_] = np.where((dt != 0) & np.isfinite(sec) & (sec >= 0.5), sec, sl[open_])
            t[open_], f[open_], g[open_] = t_new, f_new, g_new
            open_ = open_[~(np.abs(g_new) <= xtol)]
        failed = np.zeros(pts.size, bool)
        if open_.size:
            t_c, f_c, failed_c = self.solve(pts[open_], lambda temp, sel: fric(temp, open_[sel]))
            t[open_], f[open_], failed[open_] = t_c, f_c, failed_c
            sl[open_] = 1.0
        return t, f, failed, sl

    # ------------------------------------------------------------------ model

    def evaluate(self, x, idx, start=None):
        """Weighted residuals ``w (f - y)`` of rows ``x`` ``(k, p)`` of curves ``idx``.

        ``start``: the state of an evaluation at nearby parameters of the same rows
        (warm start of the fixed point, :meth:`solve_from`); without it the fixed point
        is :meth:`solve`'s, and the COF that of ``ehl_cof`` point for point.

        Returns
        -------
        residual : numpy.ndarray
            ``(k, n)``; NaN for a problem the model refuses (no bracket, no
            convergence, an input out of range), as a refused trial step.
        state : tuple
            ``(temperature, friction, h_iso, C, slope)`` per point, for :meth:`jacobian`
            and the next warm start.
        """
        idx = np.asarray(idx)
        k = idx.size
        pts = self.points(idx)
        shape = (k, self.n)
        try:
            with np.errstate(over="ignore", invalid="ignore"):
                tau, z, s0, g = self._params(x, self.n)
                h_iso, cfac = self.film_parts(pts, z, s0)
                h = h_iso * cfac

                def fric(temp, sel):
                    return self.friction(pts[sel], temp, tau[sel], z[sel], s0[sel],
                                         g if np.isscalar(g) else g[sel], h[sel])

                if start is None:
                    t, f, failed = self.solve(pts, fric)
                    slope = np.ones(pts.size)
                else:
                    t, f, failed, slope = self.solve_from(pts, fric, start[0], start[4])
        except _FAILURES:
            if k == 1:
                nan = np.full(shape, np.nan)
                return nan, (nan.ravel(),) * 5
            # find which problem the model refused, one at a time (rare)
            parts = [
                self.evaluate(x[i : i + 1], idx[i : i + 1],
                              None if start is None else tuple(
                                  a[i * self.n : (i + 1) * self.n] for a in start))
                for i in range(k)
            ]
            r = np.concatenate([q[0] for q in parts])
            st = tuple(np.concatenate([q[1][j] for q in parts]) for j in range(5))
            return r, st
        cof = self.sign[pts] * f / self.contact.normal_load[pts]
        r = (self.w[idx] * (cof.reshape(shape) - self.y[idx]))
        bad = failed.reshape(shape).any(axis=1) | ~np.isfinite(r).all(axis=1)
        r[bad] = np.nan
        return r, (t, f, h_iso, cfac, slope)

    def jacobian(self, x, idx, state, upper):
        """Jacobian ``(k, n, p)`` of :meth:`evaluate` at ``x`` from its ``state``.

        Implicit differentiation of the fixed point (module docstring),
        ``dF*/dtheta = F_theta / (1 - c F_T)``, with the partial derivatives at fixed
        ``T*`` in closed form through ``ln eta`` (Eq. 3.37), ``ln h_c`` and ``ln tau_0``:

        * Eyring (Eq. 3.23, 3.25): ``F = A tau_0 asinh(x)``, ``x = eta gammadot / tau_0``,
          ``d ln F / d ln x = x / (sqrt(1 + x^2) asinh x)``;
        * Maxwell-Eyring (Eq. 6.2, 6.14, 6.17): ``F = A tau_0 F_bar(xi, D)`` with
          ``xi = x`` and ``D = eta v+ / (2 a G')``: the two logarithmic derivatives of
          ``F_bar`` by forward differences of the App. H field (step
          :data:`FIELD_LOG_STEP` in ``ln xi``, ``ln D``; ``F_bar`` itself is ``F`` of
          the state over ``A tau_0``);
        * ``d ln eta / d(T, z, S_0)`` of Eq. 3.37 in closed form; ``d ln h_c / dz`` and
          ``d ln h_c / dS_0`` by forward differences of ``h_iso`` (Eq. 3.4-3.10) and of
          ``C`` (Eq. 3.38-3.41) alone (:meth:`film_parts`; step ``1e-7 max(|x|, 1)``,
          backwards at an upper bound, as ``lsq.batched_least_squares``).
        """
        idx = np.asarray(idx)
        k = idx.size
        pts = self.points(idx)
        t, f, h_iso, cfac = state[:4]
        h = h_iso * cfac
        tau, z, s0, g = self._params(x, self.n)
        ct = self.contact
        with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
            # Eq. 3.37: ln eta = ln eta_0 + L (ratio^S0 press - 1)
            ratio = (135.0 + self.ti) / (135.0 + t)
            lp = np.log1p(ct.mean_pressure[pts] / ROELANDS_REFERENCE_PRESSURE)
            big = np.log(self.viscosity / ROELANDS_VISCOSITY_INFINITY) * ratio**s0 * np.exp(z * lp)
            eta = roelands_viscosity_thermal(ct.mean_pressure[pts], t, self.viscosity, self.ti,
                                             z, s0)
            dln_eta = {"T": -big * s0 / (135.0 + t), "z": big * lp, "s0": big * np.log(ratio)}
            xi = eta * (self.vdif[pts] / h) / tau
            if self.maxwell:
                d = eta * self.vp[pts] / (2.0 * ct.semi_axis_x[pts] * g)
                e = np.exp(FIELD_LOG_STEP)

                def field(q, dd):
                    return np.log(ellipse_friction(q, dd, law="eyring", method=self.method))

                # F_bar at (xi, D) is F / (A tau_0) (Eq. 6.17 scaled as in friction())
                base = np.log(f / (self.scale[pts] * tau * np.pi * ct.semi_axis_x[pts]
                                   * ct.semi_axis_y[pts]))
                fx = (field(xi * e, d) - base) / FIELD_LOG_STEP
                fd = (field(xi, d * e) - base) / FIELD_LOG_STEP
            else:
                fx = xi / (np.hypot(1.0, xi) * np.arcsinh(xi))
                fx = np.where(xi > 0, fx, 1.0)
                fd = 0.0
            f_eta = f * (fx + fd)  # dF / d ln eta
            f_t = f_eta * dln_eta["T"]
            gain = (self.sign[pts] / ct.normal_load[pts]) / np.maximum(1.0 - self.c[pts] * f_t,
                                                                       1e-3)
            cols = [f * (1.0 - fx)]  # d ln tau_0
            for col, key in ((1, "z"), (2, "s0")):
                step = 1e-7 * np.maximum(np.abs(x[:, col]), 1.0)
                step = np.where(x[:, col] + step > upper[col], -step, step)
                moved = np.repeat(x[:, col] + step, self.n)
                ratio_h = (self.iso_film(pts, moved) / h_iso if key == "z"
                           else self.thermal_factor(pts, moved) / cfac)
                dln_h = np.log(ratio_h) / np.repeat(step, self.n)
                cols.append(f_eta * dln_eta[key] - f * fx * dln_h)
            if self.maxwell:
                cols.append(-f * fd)  # d ln G'
            out = np.stack(cols, axis=-1) * gain[:, None]
        return out.reshape(k, self.n, self.p) * self.w[idx][..., None]


def levenberg_marquardt(model, x0, lower, upper, max_iter=100, ftol=1e-10, xtol=1e-10,
                        stop_when=None, rows=None):
    """``lsq.batched_least_squares`` on a model that gives its own Jacobian.

    Parameters
    ----------
    model : FullFilmBatch
        ``evaluate(x, idx) -> (residual, state)`` and ``jacobian(x, idx, state, upper)``.
    x0 : numpy.ndarray
        ``(K, p)`` starts.
    lower, upper : numpy.ndarray
        ``(p,)`` bounds.
    max_iter, ftol, xtol, stop_when
        As ``lsq.batched_least_squares``.
    rows : numpy.ndarray, optional
        ``(K,)`` curve row of each problem in ``model`` (default ``arange(K)``).

    Returns
    -------
    x, jac, res, converged
        As ``lsq.batched_least_squares``.

    Notes
    -----
    The same iteration as ``lsq.batched_least_squares`` (Marquardt's scaling, ``lambda``
    divided by 3 on success and multiplied by 4 on failure, the same stopping rules),
    with the model's Jacobian at the accepted point (from the state of its residual
    evaluation) in place of ``p`` further residual evaluations.  A damped normal
    matrix that is singular in floating point (collinear Jacobian columns once
    ``1 + lambda`` rounds to 1) is a refused step of that problem (``lambda``
    multiplied by 4, no stop), not an exception for the whole batch.
    """
    lower = np.asarray(lower, float)
    upper = np.asarray(upper, float)
    span = upper - lower
    x = np.clip(np.asarray(x0, float), lower + 1e-9 * span, upper - 1e-9 * span)
    k_all, p = x.shape
    rows = np.arange(k_all) if rows is None else np.asarray(rows)
    r, st = model.evaluate(x, rows)
    n = r.shape[1]
    states = [np.asarray(a).reshape(k_all, n).copy() for a in st]
    cost = np.sum(r**2, axis=1)
    lam = np.full(k_all, 1e-3)
    active = np.isfinite(cost)
    conv = np.zeros(k_all, bool)

    def state_of(ids):
        return tuple(a[ids].ravel() for a in states)

    for _ in range(max_iter):
        idx = np.nonzero(active)[0]
        if idx.size == 0:
            break
        xa, ra = x[idx], r[idx]
        j = model.jacobian(xa, rows[idx], state_of(idx), upper)
        a = np.einsum("knp,knq->kpq", j, j)
        g = np.einsum("knp,kn->kp", j, ra)
        d = np.einsum("kpp->kp", a)
        d = np.maximum(d, 1e-12 * np.max(d, axis=1, keepdims=True) + 1e-300)
        m = a + lam[idx, None, None] * (d[:, :, None] * np.eye(p))
        step, singular = damped_steps(m, -g)
        xn = np.where(singular[:, None], xa, np.clip(xa + step, lower, upper))
        rn, stn = model.evaluate(xn, rows[idx], start=state_of(idx))
        cn = np.sum(rn**2, axis=1)
        # a singular damped matrix is a refused step (lambda grows), never a stop
        ok = np.isfinite(cn) & (cn < cost[idx]) & ~singular
        small = ~singular & ((np.abs(cost[idx] - cn) <= ftol * cost[idx]) | np.all(
            np.abs(xn - xa) <= xtol * (1.0 + np.abs(xa)), axis=1
        ))
        acc = idx[ok]
        x[acc], r[acc], cost[acc] = xn[ok], rn[ok], cn[ok]
        for a, b in zip(states, stn, strict=True):
            a[acc] = np.asarray(b).reshape(idx.size, n)[ok]
        lam[acc] /= 3.0
        lam[idx[~ok]] *= 4.0
        stop = (ok & small) | (lam[idx] > 1e10) | (~ok & small)
        conv[idx[stop & (lam[idx] <= 1e10)]] = True
        if stop_when is not None:
            stop = stop | (ok & np.asarray(stop_when(xn), bool))
        active[idx[stop]] = False
    every = np.arange(k_all)
    fin = np.isfinite(cost)
    jac = np.full((k_all, n, p), np.nan)
    if fin.any():
        jac[fin] = model.jacobian(x[fin], rows[fin], state_of(every[fin]), upper)
    return x, jac, r, conv
