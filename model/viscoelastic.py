"""Maxwell (viscoelastic) shear of an interfacial layer in an elliptical contact.

Thesis section 6.2.3 (Eq. 6.9-6.19) with Appendices G (fixed-step RK4), H (analytic
stress fields), I (friction of the Maxwell - Newton layer and its fit) and J (the shear
modulus from the slope of a traction curve at zero slip).

Coordinates: the layer enters the ellipse at ``X = X+ = sqrt(1 - Y^2)`` (Eq. 6.12,
6.15) and leaves at ``-X+``.  ``s = X+ - X`` (Eq. 6.11, made dimensionless by ``a``)
is the distance travelled inside the contact; the stress depends on ``s`` only, so one
solution ``tau_bar(s)`` on ``s in [0, 2]`` serves every strip ``Y`` of the ellipse.
In these terms Eq. 6.13 reads ``D dtau_bar/ds = xi - f(tau_bar)``, ``tau_bar(0) = 0``.

The friction integral Eq. 6.17 over the half ellipse becomes, with ``s = 2 sin(phi)``,

    F_bar = (2/pi) int_0^1 int_0^{2X+} tau_bar ds dY
          = (4/pi) int_0^{pi/2} tau_bar(2 sin phi) cos^2 phi dphi,

a smooth integral evaluated by Gauss-Legendre quadrature split at the entry boundary
layer (width ``~D`` in ``s``).
"""

from __future__ import annotations

import numpy as np

from trispec.model.errors import ModelInputError, check_option
from trispec.model.shear import (
    SHEAR_LAWS,
    _check_law,
    shear_rate_function,
    shear_rate_function_slope,
    shear_stress_from_rate,
)

ANALYTIC_LAWS = ("newtonian", "elastic_plastic", "eyring")
"""Laws with the analytic Maxwell solution of App. H."""

# Eq. I.6 parameters a, b, c, d, g (thesis-notes: the exponent is d = 2.076, printed as a)
FIT_I6 = {"a": 0.39, "b": 0.978, "c": 0.021, "d": 2.076, "g": 0.231}
"""Parameters of the App. I fit of ``f(D)`` (Eq. I.6)."""

_GL_X, _GL_W = np.polynomial.legendre.leggauss(48)


def _phi_nodes(layer):
    """Quadrature nodes/weights on ``phi in [0, pi/2]`` split at the entry layer.

    ``layer`` is the length of the entry transient in ``s`` (``D / f'(tau_ss)``).
    Returns arrays of shape ``layer.shape + (96,)``.
    """
    d = np.asarray(layer, dtype=float)[..., None]
    # s = 2 sin(phi) ~ 2 phi: the entry boundary layer of width ~ D in s is ~ D/2 in phi
    pc = np.minimum(np.pi / 4, 12.0 * d)
    x1 = 0.5 * pc * (_GL_X + 1.0)
    w1 = 0.5 * pc * _GL_W
    x2 = pc + 0.5 * (np.pi / 2 - pc) * (_GL_X + 1.0)
    w2 = 0.5 * (np.pi / 2 - pc) * _GL_W
    return np.concatenate([x1, x2], axis=-1), np.concatenate([w1, w2], axis=-1)


def _check_positive(name, value):
    v = np.asarray(value, dtype=float)
    if np.any(~(v > 0)):
        raise ModelInputError(f"{name} must be > 0, but got {value!r}.")
    return v


def deborah_number(viscosity, sum_velocity, semi_axis_x, shear_modulus):
    """Deborah number ``D = eta U / (a G')`` with ``U = v+/2``, Eq. 6.14.

    Parameters
    ----------
    viscosity : array_like
        Viscosity of the layer ``eta`` [Pa s].
    sum_velocity : array_like
        Sum velocity ``v+ = v1 + v2`` [m/s].
    semi_axis_x : array_like
        Contact semi-axis in rolling direction ``a`` [m].
    shear_modulus : array_like
        Shear modulus of the layer ``G'`` [Pa].

    Returns
    -------
    numpy.ndarray
        ``D`` [-]: ``D << 1`` viscous, ``D >~ 1`` elastic effects (section 6.2.3.1).

    Notes
    -----
    Eq. 6.14 of the thesis, ``D = eta v+ / (2 a G')``.
    """
    g = _check_positive("shear_modulus", shear_modulus)
    a = _check_positive("semi_axis_x", semi_axis_x)
    return (
        np.asarray(viscosity, dtype=float) * np.asarray(sum_velocity, dtype=float) / (2.0 * a * g)
    )


# ----------------------------------------------------------------------------- stresses


def maxwell_stress_analytic(s, xi, deborah, law="newtonian"):
    """Analytic Maxwell stress ``tau_bar(s)`` in the contact, App. H.

    Parameters
    ----------
    s : array_like
        Dimensionless distance from the entry, ``s = X+ - X`` in ``[0, 2 X+]`` [-].
    xi : array_like
        Dimensionless shear rate (Eq. 6.2) [-].
    deborah : array_like
        Deborah number (Eq. 6.14) [-], > 0.
    law : {"newtonian", "elastic_plastic", "eyring"}
        Viscous element of the Maxwell model.

    Returns
    -------
    numpy.ndarray
        ``tau_bar`` [-], broadcast over the inputs.

    Notes
    -----
    ``"newtonian"``: Eq. H.5, ``tau_bar = xi [1 - exp(-s/D)]``.
    ``"elastic_plastic"``: Eq. H.1-H.5 with the limit ``tau <= tau_L`` of H.1 (the
    stress follows H.5 until it reaches 1 and stays there).
    ``"eyring"``: Eq. H.11, ``tau_bar = 2 atanh{xi tanh(r s / 2D) / (r + tanh(r s/2D))}``,
    ``r = sqrt(1 + xi^2)``; it solves ``D dtau/ds = xi - sinh(tau)`` exactly (checked by
    substitution ``u = tanh(tau/2)``) and tends to ``asinh(xi)`` for ``s >> D``.
    It is evaluated as ``log((1 + u) / (1 - u))`` of its atanh argument ``u``, with
    ``1 - u`` from ``r - xi = 1 / (r + xi)`` and ``1 - tanh``: accurate up to
    ``xi ~ 1e300`` (the printed form overflows in ``xi^2`` and loses ``1 - u`` to
    round-off as ``u -> 1``).
    """
    check_option("law", law, ANALYTIC_LAWS)
    s = np.asarray(s, dtype=float)
    x = np.asarray(xi, dtype=float)
    d = _check_positive("deborah", deborah)
    sgn = np.sign(x)
    a = np.abs(x)
    if law in ("newtonian", "elastic_plastic"):
        t = -a * np.expm1(-s / d)
        if law == "elastic_plastic":
            t = np.minimum(t, 1.0)
    else:
        # 2 atanh(u), u = a th / (r + th), as log((1 + u) / (1 - u)) with
        # 1 - u = ((r - a) + a (1 - th) + th) / (r + th): no overflow of a^2 and no
        # cancellation in 1 - u when u is close to 1 (large xi or s >> D)
        r = np.hypot(1.0, a)
        y = r * s / (2.0 * d)
        th = np.tanh(y)
        with np.errstate(over="ignore"):
            one_minus_th = 2.0 / (1.0 + np.exp(2.0 * y))
        den = 1.0 / (r + a) + a * one_minus_th + th
        t = np.log(r + th * (1.0 + a)) - np.log(den)
    return sgn * t


def _layer(xi, d, law, n):
    """Length of the entry transient in s: D / f'(tau_steady) (1 / ODE eigenvalue)."""
    tau_ss = np.abs(shear_stress_from_rate(xi, law, n))
    slope = shear_rate_function_slope(np.minimum(tau_ss, 1.0 - 1e-9), law, n)
    slope = np.where(np.isfinite(slope), slope, 1.0)
    return d / np.maximum(slope, 1.0)


def _rk4_rate(t, xi, d, law, n):
    if law == "elastic_plastic":
        return np.where(t < 1.0, (xi - t) / d, 0.0)
    if law in ("bair_winer", "gecim_winer", "elsharkawy_hamrock"):
        t = np.minimum(t, 1.0 - 1e-12)
    return (xi - shear_rate_function(t, law, n)) / d


def _rk4_march(xi, d, law, n, n_steps, s_max, max_steps):
    """RK4 on (tau, C = int tau ds); returns step, tau[k], C[k] for k = 0..N (flat batch)."""
    tau_ss = shear_stress_from_rate(xi, law, n)
    lam = shear_rate_function_slope(np.minimum(tau_ss, 1.0 - 1e-9), law, n) / d
    lam = np.where(np.isfinite(lam), lam, 1.0 / d)
    need = int(np.ceil(s_max * float(np.max(lam, initial=0.0)) / 0.1))
    nst = max(int(n_steps), need)
    if nst > max_steps:
        raise ModelInputError(
            f"The fixed-step RK4 (App. G) needs {nst} steps for this (xi, D) "
            f"(stiff: D small or xi large), more than max_steps={max_steps}. "
            "Use method='analytic' for the Newtonian/elastic-plastic/Eyring laws, the "
            "viscous limit shear_stress_from_rate for D << 1, or raise max_steps."
        )
    h = s_max / nst
    tau = np.zeros((nst + 1,) + xi.shape)
    cum = np.zeros_like(tau)
    t = np.zeros_like(xi)
    c = np.zeros_like(xi)
    for k in range(nst):
        k1 = _rk4_rate(t, xi, d, law, n)
        k2 = _rk4_rate(t + 0.5 * h * k1, xi, d, law, n)
        k3 = _rk4_rate(t + 0.5 * h * k2, xi, d, law, n)
        k4 = _rk4_rate(t + h * k3, xi, d, law, n)
        # C' = tau, so the C-stages are the tau-stage values
        c = c + h / 6.0 * (t + 2.0 * (t + 0.5 * h * k1) + 2.0 * (t + 0.5 * h * k2) + (t + h * k3))
        t = t + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        if law in ("elastic_plastic", "bair_winer", "gecim_winer", "elsharkawy_hamrock"):
            t = np.minimum(t, 1.0 if law == "elastic_plastic" else 1.0 - 1e-12)
        tau[k + 1] = t
        cum[k + 1] = c
    return h, tau, cum


def _hermite(q, h, y, dy):
    """Cubic Hermite interpolation on a uniform grid; y, dy of shape (N+1, B); q (B, K)."""
    nst = y.shape[0] - 1
    k = np.clip(np.floor(q / h).astype(int), 0, nst - 1)
    u = q / h - k
    b = np.broadcast_to(np.arange(q.shape[0])[:, None], q.shape)
    y0, y1 = y[k, b], y[k + 1, b]
    d0, d1 = dy[k, b] * h, dy[k + 1, b] * h
    h00 = 2 * u**3 - 3 * u**2 + 1
    h10 = u**3 - 2 * u**2 + u
    h01 = -2 * u**3 + 3 * u**2
    h11 = u**3 - u**2
    return h00 * y0 + h10 * d0 + h01 * y1 + h11 * d1


def maxwell_stress_rk4(s, xi, deborah, law="eyring", n=None, n_steps=400, max_steps=20000):
    """Maxwell stress ``tau_bar(s)`` by fixed-step fourth-order Runge-Kutta, App. G.

    Integrates Eq. 6.13/6.16, ``D dtau_bar/ds = xi - f(tau_bar)`` with ``tau_bar(0) = 0``
    on a uniform grid over ``[0, max(s)]`` (the RKDUMP driver the thesis chose) and
    interpolates to ``s`` with cubic Hermite polynomials (the slope is the ODE rate).

    Parameters
    ----------
    s : array_like
        Distances from the entry where the stress is wanted [-], ``>= 0``; 1-D.
    xi : array_like
        Dimensionless shear rate(s) (Eq. 6.2) [-].
    deborah : array_like
        Deborah number(s) (Eq. 6.14) [-], > 0; broadcast with ``xi``.
    law : str, default "eyring"
        Any of :data:`trispec.model.shear.SHEAR_LAWS`.
    n : float, optional
        Exponent of Eq. 6.8.
    n_steps : int, default 400
        Minimum number of fixed steps; raised automatically so that the step times the
        largest ODE eigenvalue ``f'(tau)/D`` stays below 0.1 (stability and accuracy).
    max_steps : int, default 20000
        Refuse (``ModelInputError``) problems that would need more steps.

    Returns
    -------
    numpy.ndarray
        ``tau_bar`` of shape ``broadcast(xi, deborah).shape + s.shape``.

    Notes
    -----
    Eq. 6.9-6.16 and App. G (fixed-step RK4).  Odd in ``xi``.
    """
    _check_law(law, n)
    s = np.atleast_1d(np.asarray(s, dtype=float))
    if s.ndim != 1 or np.any(s < 0):
        raise ModelInputError("s must be a 1-D array of distances >= 0 from the contact entry.")
    x, d = np.broadcast_arrays(np.asarray(xi, dtype=float), _check_positive("deborah", deborah))
    shape = x.shape
    xf, df = np.abs(x).ravel(), d.ravel()
    s_max = max(float(s.max()), 1e-12)
    h, tau, _ = _rk4_march(xf, df, law, n, n_steps, s_max, max_steps)
    dtau = _rk4_rate(tau, xf[None, :], df[None, :], law, n)
    q = np.broadcast_to(s[None, :], (xf.size, s.size))
    out = _hermite(q, h, tau, dtau)
    return (np.sign(x).ravel()[:, None] * out).reshape(shape + s.shape)


# ----------------------------------------------------------------------------- friction


def ellipse_friction(xi, deborah, law="eyring", n=None, method="rk4", n_steps=400, max_steps=20000):
    """Dimensionless friction of a Maxwell layer sheared over the ellipse, Eq. 6.17.

    Parameters
    ----------
    xi : array_like
        Dimensionless shear rate (Eq. 6.2) [-].
    deborah : array_like
        Deborah number (Eq. 6.14) [-], > 0.
    law : str, default "eyring"
        Viscous element, one of :data:`trispec.model.shear.SHEAR_LAWS`.
    n : float, optional
        Exponent of Eq. 6.8.
    method : {"rk4", "analytic", "table"}
        ``"rk4"``: App. G numerical stress field; ``"analytic"``: App. H stress fields
        (laws ``"newtonian"``, ``"elastic_plastic"``, ``"eyring"`` only; the Newtonian
        case uses the closed form Eq. I.4 with the exact ``f(D)`` of Eq. I.5);
        ``"table"``: law ``"eyring"`` only, the ``"analytic"`` values interpolated
        (:func:`eyring_ellipse_friction_table`, some 20 times faster, within 2e-4).
    n_steps, max_steps : int
        RK4 step control, see :func:`maxwell_stress_rk4`.

    Returns
    -------
    numpy.ndarray
        ``F_bar = F_f / (tau_i pi a b)`` [-] (Eq. 6.17), odd in ``xi``.

    Notes
    -----
    Eq. 6.17-6.18, evaluated as ``(4/pi) int_0^{pi/2} tau_bar(2 sin phi) cos^2 phi dphi``
    (``s = 2 sin(phi)``, see the module docstring).  Limits: ``D -> 0`` (``G' -> inf``)
    gives the viscous ``tau_bar(xi)`` of the law; ``D -> inf`` gives the elastic
    ``8 xi / (3 pi D)``.
    """
    check_option("method", method, ("rk4", "analytic", "table"))
    _check_law(law, n)
    x, d = np.broadcast_arrays(np.asarray(xi, dtype=float), _check_positive("deborah", deborah))
    if method == "table":
        check_option("law", law, ("eyring",))
        return eyring_ellipse_friction_table(x, d)
    if method == "analytic":
        check_option("law", law, ANALYTIC_LAWS)
        if law == "newtonian":
            return maxwell_newton_friction(x, d, form="exact")
        phi, w = _phi_nodes(_layer(x, d, law, n))
        t = maxwell_stress_analytic(2.0 * np.sin(phi), x[..., None], d[..., None], law)
        return 4.0 / np.pi * np.sum(w * t * np.cos(phi) ** 2, axis=-1)
    shape = x.shape
    xf, df = np.abs(x).ravel(), d.ravel()
    h, tau, _ = _rk4_march(xf, df, law, n, n_steps, 2.0, max_steps)
    dtau = _rk4_rate(tau, xf[None, :], df[None, :], law, n)
    phi, w = _phi_nodes(_layer(xf, df, law, n))
    t = _hermite(2.0 * np.sin(phi), h, tau, dtau)
    fbar = 4.0 / np.pi * np.sum(w * t * np.cos(phi) ** 2, axis=-1)
    return (np.sign(x).ravel() * fbar).reshape(shape)


# Grid of the tabulated Maxwell-Eyring ellipse friction: u = ln(xi), w = ln(D / sqrt(1 + xi^2))
_TABLE_U = (-12.0, 60.0, 0.5)
_TABLE_W = (-16.0, 12.0, 0.1)
_TABLE = []


_TABLE_PAD = 4  # nodes beyond each end, so that the spline's end conditions stay outside
_TABLE_ROWS_PER_CHUNK = 8  # rows of u per quadrature call when the table is built


def _eyring_table():
    """B-spline coefficients of :func:`eyring_ellipse_friction_table` (once per process)."""
    if not _TABLE:
        from scipy import ndimage

        pad = _TABLE_PAD
        nu = round((_TABLE_U[1] - _TABLE_U[0]) / _TABLE_U[2])
        nw = round((_TABLE_W[1] - _TABLE_W[0]) / _TABLE_W[2])
        u = _TABLE_U[0] + _TABLE_U[2] * np.arange(-pad, nu + 1 + pad)
        w = _TABLE_W[0] + _TABLE_W[2] * np.arange(-pad, nw + 1 + pad)
        xi = np.exp(u)[:, None]
        d = np.hypot(1.0, xi) * np.exp(w)[None, :]
        # the quadrature node by node, a few rows of u at a time (the same element-wise
        # values as one call, at half the time: the work arrays stay in cache)
        step = _TABLE_ROWS_PER_CHUNK
        f = np.concatenate([
            ellipse_friction(xi[i : i + step], d[i : i + step], law="eyring", method="analytic")
            for i in range(0, xi.shape[0], step)
        ])
        _TABLE.append(ndimage.spline_filter(np.log(f / np.arcsinh(xi)), order=3, mode="nearest"))
    return _TABLE[0]


def _install_eyring_table(coefficients):
    """Use the B-spline coefficients of :func:`_eyring_table` made by another process.

    For process pools and clusters: the parent builds the table once and ships it with
    the tasks, so that the workers do not each build it again (same array, same
    values).  A table already built here is kept.
    """
    if not _TABLE and coefficients is not None:
        _TABLE.append(np.asarray(coefficients, dtype=float))


def eyring_ellipse_friction_table(xi, deborah):
    """Maxwell-Eyring ``F_bar(xi, D)`` of Eq. 6.17 from a table of the App. H values [-].

    Parameters
    ----------
    xi : array_like
        Dimensionless shear rate (Eq. 6.2) [-].
    deborah : array_like
        Deborah number (Eq. 6.14) [-], > 0.

    Returns
    -------
    numpy.ndarray
        ``F_bar``, odd in ``xi``.

    Notes
    -----
    ``ln(F_bar / asinh|xi|)`` is smooth in ``u = ln|xi|`` and ``w = ln(D / sqrt(1 +
    xi^2))`` (``D / sqrt(1 + xi^2)`` is the length of the entry transient, see
    ``_layer``): a bicubic spline of the App. H quadrature (``method="analytic"``,
    Eq. H.11 in Eq. 6.17) on ``u`` in [-12, 60] (step 0.5) and ``w`` in [-16, 12]
    (step 0.1).  Outside: ``u`` is clamped (below, ``F_bar`` is linear in ``xi``;
    above, ``xi > 1e26``, far beyond any contact (``xi`` ~ 1e12 at most), the error
    grows by ~1 % per unit of ``u``), ``w < -16`` is the viscous limit
    ``asinh(xi)`` (to 1e-7) and ``w > 12`` the elastic limit ``8 xi / (3 pi D)``
    (section 6.2.3.1).  Against the analytic quadrature within 2e-4 relative, the
    size of that quadrature's own error (48 against 96 Gauss nodes: 3e-4).  Used by
    the rheology inversion, where the Maxwell-Eyring field is evaluated some 10^5
    times a curve inside the heating fixed point (App. D).
    """
    x = np.asarray(xi, dtype=float)
    d = _check_positive("deborah", deborah)
    x, d = np.broadcast_arrays(x, d)
    a = np.abs(x)
    with np.errstate(divide="ignore"):
        u = np.log(a)
        w = np.log(d) - np.log(np.hypot(1.0, a))
    from scipy import ndimage

    iu = (np.clip(u, _TABLE_U[0], _TABLE_U[1]) - _TABLE_U[0]) / _TABLE_U[2] + _TABLE_PAD
    iw = (np.clip(w, _TABLE_W[0], _TABLE_W[1]) - _TABLE_W[0]) / _TABLE_W[2] + _TABLE_PAD
    ratio = np.exp(
        ndimage.map_coordinates(
            _eyring_table(), [iu.ravel(), iw.ravel()], order=3, prefilter=False, mode="nearest"
        )
    ).reshape(x.shape)
    f = ratio * np.arcsinh(a)
    f = np.where(w > _TABLE_W[1], 8.0 * a / (3.0 * np.pi * d), f)
    return np.sign(x) * f


def maxwell_newton_integral(deborah):
    """Compute ``f(D) = int_0^1 exp(-(2/D) sqrt(1 - Y^2)) dY`` of Eq. I.5 exactly.

    Parameters
    ----------
    deborah : array_like
        Deborah number [-], > 0.

    Returns
    -------
    numpy.ndarray
        ``f(D)`` [-], from ``~D^2/4`` (``D -> 0``) to 1 (``D -> inf``).

    Notes
    -----
    Eq. I.5, written as ``int_0^{pi/2} exp(-(2/D) sin phi) sin phi dphi`` and evaluated
    by Gauss-Legendre quadrature split at the layer of width ``~D`` near ``phi = 0``
    (relative accuracy ~1e-12).
    """
    d = _check_positive("deborah", deborah)
    phi, w = _phi_nodes(d)
    sp = np.sin(phi)
    return np.sum(w * np.exp(-2.0 / d[..., None] * sp) * sp, axis=-1)


def maxwell_newton_integral_fit(deborah):
    """Evaluate the App. I fit of ``f(D)``, Eq. I.6.

    Parameters
    ----------
    deborah : array_like
        Deborah number [-], > 0.

    Returns
    -------
    numpy.ndarray
        ``f(D)`` [-].

    Notes
    -----
    Eq. I.6 as corrected in the thesis notes: ``a {1 - exp[-(b (D - c))^d]}`` for
    ``D <= 1`` and ``g^(1/D)`` for ``D >= 1`` with ``a = 0.39, b = 0.978, c = 0.021,
    d = 2.076, g = 0.231`` (:data:`FIT_I6`).  The OCR prints the exponent as ``a``, and
    the second branch ``g^(1/D)`` is the one that tends to 1 for ``D -> inf`` like the
    integral.  For ``D < c`` the base is negative; the fit is taken as 0 there (the
    integral is ``< c^2/4 ~ 1e-4``).
    """
    d = _check_positive("deborah", deborah)
    p = FIT_I6
    base = np.maximum(p["b"] * (d - p["c"]), 0.0)
    low = p["a"] * (1.0 - np.exp(-(base ** p["d"])))
    high = p["g"] ** (1.0 / d)
    return np.where(d <= 1.0, low, high)


def maxwell_newton_friction(xi, deborah, form="exact"):
    """Friction of the Maxwell - Newton layer, Eq. I.4 / I.7, dimensionless as Eq. 6.17.

    Parameters
    ----------
    xi : array_like
        Dimensionless shear rate [-].
    deborah : array_like
        Deborah number [-], > 0.
    form : {"exact", "fit"}
        ``f(D)`` from the exact integral (:func:`maxwell_newton_integral`) or from the
        App. I fit (:func:`maxwell_newton_integral_fit`).

    Returns
    -------
    numpy.ndarray
        ``F_bar = (2 xi / pi) [pi/2 - D + D f(D)]`` [-].

    Notes
    -----
    Eq. I.4 (``F_f = 2 eta gammadot a b [pi/2 - D + D f(D)]``) divided by
    ``tau_i pi a b`` as in Eq. 6.17; Eq. I.7 with ``form="fit"``.
    """
    check_option("form", form, ("exact", "fit"))
    d = _check_positive("deborah", deborah)
    f = maxwell_newton_integral(d) if form == "exact" else maxwell_newton_integral_fit(d)
    return 2.0 * np.asarray(xi, dtype=float) / np.pi * (np.pi / 2 - d + d * f)


def viscoelastic_friction_force(
    shear_rate,
    viscosity,
    reference_stress,
    shear_modulus,
    sum_velocity,
    semi_axis_x,
    semi_axis_y,
    law="eyring",
    n=None,
    method="rk4",
):
    """Friction force of a Maxwell layer sheared over a contact ellipse [N], Eq. 6.17.

    Parameters
    ----------
    shear_rate : array_like
        ``gammadot = v_dif / h`` [1/s] (Eq. 3.22).
    viscosity : array_like
        Layer viscosity ``eta`` [Pa s].
    reference_stress : array_like
        ``tau_0`` or ``tau_L`` [Pa].
    shear_modulus : array_like
        ``G'`` [Pa].
    sum_velocity : array_like
        ``v+`` [m/s].
    semi_axis_x, semi_axis_y : array_like
        Contact semi-axes in and across the rolling direction [m].
    law : str, default "eyring"
        Viscous element (:data:`trispec.model.shear.SHEAR_LAWS`).
    n : float, optional
        Exponent of Eq. 6.8.
    method : {"rk4", "analytic", "table"}
        See :func:`ellipse_friction`.

    Returns
    -------
    numpy.ndarray
        ``F_f = tau_i pi a b F_bar`` [N].

    Notes
    -----
    Eq. 6.2, 6.14 and 6.17.
    """
    tau_i = _check_positive("reference_stress", reference_stress)
    a = _check_positive("semi_axis_x", semi_axis_x)
    b = _check_positive("semi_axis_y", semi_axis_y)
    xi = np.asarray(viscosity, dtype=float) * np.asarray(shear_rate, dtype=float) / tau_i
    d = deborah_number(viscosity, sum_velocity, a, shear_modulus)
    return tau_i * np.pi * a * b * ellipse_friction(xi, d, law=law, n=n, method=method)


def maxwell_boundary_friction(
    asperity_semi_axis_x,
    asperity_semi_axis_y,
    sliding_velocity,
    sum_velocity,
    layer_thickness,
    viscosity,
    reference_stress,
    shear_modulus,
    law="eyring",
    n=None,
    method="rk4",
):
    """Boundary-lubrication friction of viscoelastic boundary layers on asperities, Eq. 6.19.

    Parameters
    ----------
    asperity_semi_axis_x, asperity_semi_axis_y : array_like
        Semi-axes of the asperity micro-contacts (Hertz per asperity, Eq. 3.11-3.14)
        [m]; the last axis runs over the ``N`` asperity pairs in contact.  Non-positive
        entries (no contact) contribute nothing.
    sliding_velocity : array_like
        ``v_dif`` [m/s], the same for every micro-contact (section 6.2.3.3).
    sum_velocity : array_like
        ``v+`` [m/s].
    layer_thickness : array_like
        Thickness of the boundary layer sheared in the micro-contacts [m].
    viscosity, reference_stress, shear_modulus : array_like
        Layer rheology ``eta`` [Pa s], ``tau_i`` [Pa], ``G'`` [Pa].
    law : str, default "eyring"
        Viscous element of the Maxwell model.
    n : float, optional
        Exponent of Eq. 6.8.
    method : {"rk4", "analytic"}
        See :func:`ellipse_friction`.

    Returns
    -------
    numpy.ndarray
        ``F_f,BL = sum_i F_f,i`` [N], the sum over the last axis.

    Notes
    -----
    Eq. 6.19 with each ``F_f,i`` from Eq. 6.17 on the micro-contact ellipse (Deborah
    number with the micro-contact semi-axis, Eq. 6.14) under the assumptions of section
    6.2.3.3.  The thesis does not give the thickness of the boundary layer: it is an
    input here.
    """
    ax = np.asarray(asperity_semi_axis_x, dtype=float)
    ay = np.asarray(asperity_semi_axis_y, dtype=float)
    ax, ay = np.broadcast_arrays(ax, ay)
    inside = (ax > 0) & (ay > 0)
    if not np.any(inside):
        return np.zeros(np.broadcast_shapes(ax.shape[:-1], np.shape(sliding_velocity)))
    # placeholders for the empty slots: the smallest contact (largest D, least stiff)
    fill = float(np.min(ax[inside]))
    axs = np.where(inside, ax, fill)
    ays = np.where(inside, ay, fill)
    h = _check_positive("layer_thickness", layer_thickness)
    gd = np.asarray(sliding_velocity, dtype=float) / h
    f = viscoelastic_friction_force(
        np.asarray(gd)[..., None],
        np.asarray(viscosity, dtype=float)[..., None],
        np.asarray(reference_stress, dtype=float)[..., None],
        np.asarray(shear_modulus, dtype=float)[..., None],
        np.asarray(sum_velocity, dtype=float)[..., None],
        axs,
        ays,
        law=law,
        n=n,
        method=method,
    )
    return np.sum(np.where(inside, f, 0.0), axis=-1)


def shear_modulus_from_slope(slope_at_zero_slip, mean_pressure, film_thickness, semi_axis_x):
    """Shear modulus ``G'`` of the layer from the traction-curve slope at zero slip, App. J.

    Parameters
    ----------
    slope_at_zero_slip : array_like
        ``tg(alpha_0) = df/dS`` at ``S = 0`` per unit slide-to-roll ratio [-] (a slope
        per cent slip, as in Table 5.4, must be multiplied by 100 first; see
        :func:`shear_modulus_from_slope_pct`).
    mean_pressure : array_like
        Mean Hertz pressure ``p_m`` [Pa].
    film_thickness : array_like
        Thickness ``h`` of the sheared layer [m].
    semi_axis_x : array_like
        Contact semi-axis in rolling direction ``a`` [m].

    Returns
    -------
    numpy.ndarray
        ``G' = p_m h tg(alpha_0) / (2 a)`` [Pa].

    Notes
    -----
    Eq. J.1-J.4: at low slip the Maxwell - Eyring layer (H.6) is elastic
    (``t / t_r << 1``), ``tau = G' t gammadot`` with the transit time ``t = 2a/U``
    and ``gammadot = S U / h``, and ``tau = f p_m`` gives ``f = 2 a G' S / (p_m h)``.
    App. J equates the friction with the stress at the *exit* of the centre line.  The
    friction integral Eq. 6.17 of the same elastic field averages the stress over the
    ellipse, ``f = (8/(3 pi)) a G' S / (p_m h)`` (the ``D -> inf`` limit of
    :func:`ellipse_friction`), so a ``G'`` from App. J is ``3 pi / 4 ~ 2.36`` times
    smaller than the one that makes Eq. 6.17 reproduce the slope.  This function keeps
    the thesis form.
    """
    a = _check_positive("semi_axis_x", semi_axis_x)
    return (
        np.asarray(mean_pressure, dtype=float)
        * np.asarray(film_thickness, dtype=float)
        * np.asarray(slope_at_zero_slip, dtype=float)
        / (2.0 * a)
    )


def shear_modulus_from_slope_pct(slope_per_pct, mean_pressure, film_thickness, semi_axis_x):
    """App. J ``G'`` [Pa] from a slope given per cent slip (Table 5.4 units).

    Parameters
    ----------
    slope_per_pct : array_like
        ``df/dS`` at zero slip with ``S`` in per cent [1/%].
    mean_pressure, film_thickness, semi_axis_x : array_like
        As in :func:`shear_modulus_from_slope` [Pa, m, m].

    Returns
    -------
    numpy.ndarray
        ``G'`` [Pa].

    Notes
    -----
    Eq. J.4 with ``tg(alpha_0) = 100 * slope_per_pct`` (field slip in per cent and the
    slide-to-roll ratio agree to first order at small slip).
    """
    return shear_modulus_from_slope(
        100.0 * np.asarray(slope_per_pct, dtype=float), mean_pressure, film_thickness, semi_axis_x
    )


def maxwell_ehl_friction(shear_modulus, law="eyring", n=None, method="rk4"):
    """Make an ``ehl_friction`` hook for ``mixed.mixed_friction``: a Maxwell layer, Eq. 6.17.

    Parameters
    ----------
    shear_modulus : float
        ``G'`` of the interfacial layer [Pa] (section 6.2.3.2: 45 MPa for Table 6.4).
    law : str, default "eyring"
        Viscous element (:data:`trispec.model.shear.SHEAR_LAWS`); the reference stress
        is the state's Eyring stress ``tau_0``.
    n : float, optional
        Exponent of Eq. 6.8.
    method : {"rk4", "analytic"}
        See :func:`ellipse_friction`.

    Returns
    -------
    callable
        ``hook(state) -> F_f,EHL [N]`` taking the mixed model's
        ``MixedLubricationState`` (fields ``slip``, ``sum_velocity``, ``film_thickness``,
        ``viscosity``, ``eyring_stress``, ``hydrodynamic_area``, ``contact``).

    Notes
    -----
    Eq. 6.2, 6.14 and 6.17 on the Hertz ellipse with the shear rate of Eq. 3.22
    (``gammadot = S v+ / (2 h_c)``) and the Roelands viscosity at ``P_H``; the force
    over the nominal ellipse is scaled by ``A_H / A_nom`` as Eq. 3.25 scales its stress
    by ``A_H``.  For ``G' -> inf`` it is Eq. 3.25.
    """
    g = float(_check_positive("shear_modulus", shear_modulus))

    def hook(st):
        a = np.asarray(st.contact.semi_axis_x, dtype=float)
        b = np.asarray(st.contact.semi_axis_y, dtype=float)
        gd = (
            np.asarray(st.slip, dtype=float)
            * np.asarray(st.sum_velocity, dtype=float)
            / (2.0 * np.asarray(st.film_thickness, dtype=float))
        )
        f = viscoelastic_friction_force(
            gd,
            st.viscosity,
            st.eyring_stress,
            g,
            st.sum_velocity,
            a,
            b,
            law=law,
            n=n,
            method=method,
        )
        return f * np.asarray(st.hydrodynamic_area, dtype=float) / (np.pi * a * b)

    return hook


__all__ = [
    "ANALYTIC_LAWS",
    "FIT_I6",
    "SHEAR_LAWS",
    "deborah_number",
    "ellipse_friction",
    "maxwell_boundary_friction",
    "maxwell_ehl_friction",
    "maxwell_newton_friction",
    "maxwell_newton_integral",
    "maxwell_newton_integral_fit",
    "maxwell_stress_analytic",
    "maxwell_stress_rk4",
    "shear_modulus_from_slope",
    "shear_modulus_from_slope_pct",
    "viscoelastic_friction_force",
]
