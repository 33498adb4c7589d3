"""Kernel density estimation via diffusion (Botev, Grotowski & Kroese 2010), 1D and 2D.

The thesis plotted the densities of the key points with Botev's Matlab codes
``kde.m`` and ``kde2d.m`` (its reference [75]).  This module follows those
reference codes step by step, so that the bandwidth, the grid and the density are
the ones the thesis's tools produce:

1D (``kde.m``)
    grid of ``n`` points (rounded up to a power of two, default 2^14) from
    ``min - range/10`` to ``max + range/10``; data binned with Matlab's ``histc``
    on that grid (bin ``k`` holds ``grid[k] <= x < grid[k+1]``, the last holds
    ``x == grid[-1]``); ``N`` = the number of *unique* data values; the DCT of the
    normalised histogram; the fixed point ``t = xi gamma^[7](t)`` solved on
    ``[0, 0.1]`` (fzero there, brentq here); when that interval holds no sign
    change (tiny or degenerate samples) the reference's fallback
    ``t = 0.28 N^(-2/5)``; bandwidth ``sqrt(t) R``; density from the inverse DCT
    divided by ``R``; the cdf as in ``kde.m`` (own diffusion time ``t_cdf``).
2D (``kde2d.m``)
    ``n x n`` grid (default 2^8), limits ``min - range/4 .. max + range/4`` per
    axis; the data scaled to the unit square and binned in ``n`` bins per axis;
    ``N`` = the number of rows; the root of ``t - evolve(t)`` on ``[0, 0.1]``
    (as printed in the reference, where ``evolve`` already returns
    ``(t - time) / time``: the reference's root has ``time = t / (1 + t)``);
    the two diffusion times ``t_x, t_y`` from ``psi_02, psi_20, psi_11``; the
    density ``n^2 / (range_x range_y)`` times the inverse DCT.  The density is
    returned in Matlab's orientation: ``density[iy, ix]`` (rows are y, as for
    ``surf(X, Y, density)`` or ``matplotlib.pyplot.contour(x_grid, y_grid,
    density)``).  As in the reference, the grid runs from the lower to the upper
    limit in ``n - 1`` steps although the bins are ``range / n`` wide.

Deviations from the references, all in cases where they fail
------------------------------------------------------------
- Negative densities from round-off are set to 0 (later File Exchange versions of
  the reference set them to ``eps``; the version the checks here follow leaves them).
- All-equal data along an axis (range 0, the reference divides by zero): the
  limits are widened to ``x +- max(1e-3 |x|, 1e-9)`` (a spike, finite everywhere).
- 2D: where the reference's ``(-2 C K_i K_j / N / Sum)^(...)`` has a negative base
  (Matlab turns complex), its magnitude is used, as the ``kde-diffusion``
  package does; where ``[0, 0.1]`` holds no sign change, ``|t - evolve(t)|`` is
  minimised on ``[0, 0.1]`` (later versions of kde2d.m search a growing interval
  and end with ``fminbnd`` of ``|t - evolve(t)|`` on ``[0, 0.1]``); if
  ``t_x, t_y`` are not finite, both fall back to ``t_star``.
- Non-finite data values are dropped.

References
----------
.. [75] Z. I. Botev, J. F. Grotowski, D. P. Kroese, "Kernel density estimation via
   diffusion", Annals of Statistics 38(5), 2916-2957 (2010); Matlab codes
   ``kde.m`` (File Exchange 14034) and ``kde2d.m`` (File Exchange 17204).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from scipy.fft import dct
from scipy.optimize import brentq, fminbound


class KDEInputError(ValueError):
    """Data or arguments the density estimator cannot work with."""


@dataclasses.dataclass(frozen=True)
class KDE1DResult:
    """Result of :func:`kde1d`.

    Attributes
    ----------
    bandwidth : float
        Optimal Gaussian kernel standard deviation [data unit].
    density : numpy.ndarray
        Density on ``grid`` [1/data unit], shape (n,).
    grid : numpy.ndarray
        Grid points [data unit], shape (n,).
    cdf : numpy.ndarray
        Cumulative distribution on ``grid`` [-], shape (n,).
    fallback : bool
        True when the fixed-point equation had no root on [0, 0.1] and the
        reference's rule of thumb ``t = 0.28 N^(-2/5)`` was used.
    """

    bandwidth: float
    density: np.ndarray
    grid: np.ndarray
    cdf: np.ndarray
    fallback: bool = False


@dataclasses.dataclass(frozen=True)
class KDE2DResult:
    """Result of :func:`kde2d`.

    Attributes
    ----------
    bandwidth : numpy.ndarray
        Kernel standard deviations ``[h_x, h_y]`` [data units], shape (2,).
    density : numpy.ndarray
        Density, shape (n, n), indexed ``[iy, ix]`` [1/(unit_x unit_y)].
    x_grid, y_grid : numpy.ndarray
        Grid axes, shape (n,) each.
    fallback : bool
        True when ``t_star`` came from the bounded minimisation, not a root.
    """

    bandwidth: np.ndarray
    density: np.ndarray
    x_grid: np.ndarray
    y_grid: np.ndarray
    fallback: bool = False


def _next_pow2(n) -> int:
    n = int(n)
    if n < 2:
        raise KDEInputError(f"Invalid grid size n={n}: it must be at least 2.")
    return 1 << (n - 1).bit_length()


def _limits(x, low, high, pad):
    """Default limits ``min - pad*range, max + pad*range``; widen a zero range."""
    lo, hi = float(np.min(x)), float(np.max(x))
    rng = hi - lo
    low = lo - rng * pad if low is None else float(low)
    high = hi + rng * pad if high is None else float(high)
    if not high > low:
        if low == high:
            w = max(1e-3 * abs(low), 1e-9)
            low, high = low - w, high + w
        else:
            raise KDEInputError(f"Invalid limits: low={low} must be below high={high}.")
    return low, high


def _dct_ref(x, axis=0):
    """Botev's ``dct1d``: DCT-II with weight 1 (not 2) on component 0."""
    a = dct(x, type=2, axis=axis)
    idx = [slice(None)] * a.ndim
    idx[axis] = 0
    a[tuple(idx)] /= 2.0
    return a


def _idct_ref(a, axis=0):
    """``sum_k a_k cos(pi k (2j + 1) / 2n)`` along ``axis`` (Botev's 1-D ``idct1d``)."""
    idx = [slice(None)] * a.ndim
    idx[axis] = slice(0, 1)
    return 0.5 * (dct(a, type=3, axis=axis) + a[tuple(idx)])


def _clean(data):
    x = np.asarray(data, dtype=float).ravel()
    return x[np.isfinite(x)]


def _fixed_point(t, N, isq, a2, tables=None):
    """``t - xi gamma^[7](t)`` of kde.m (Botev et al. 2010, Eq. 29 with l = 7).

    ``tables``: :func:`_fixed_point_tables` of ``(isq, a2)``, made once per density
    (the root search calls this some 20 times): the same products, so the same bits.
    Each ``exp(-isq pi^2 time)`` is :func:`_exp_scaled`: only its entries that do not
    underflow are computed, the same bits.
    """
    ell = 7
    neg, w, pos = tables if tables is not None else _fixed_point_tables(isq, a2)
    f = 2.0 * math.pi ** (2 * ell) * np.sum(w[ell] * _exp_scaled(neg, pos, t))
    for s in range(ell - 1, 1, -1):
        k0 = math.prod(range(1, 2 * s, 2)) / math.sqrt(2 * math.pi)
        const = (1 + 0.5 ** (s + 0.5)) / 3.0
        time = (2 * const * k0 / N / f) ** (2.0 / (3 + 2 * s))
        f = 2.0 * math.pi ** (2 * s) * np.sum(w[s] * _exp_scaled(neg, pos, time))
    return t - (2 * N * math.sqrt(math.pi) * f) ** (-2.0 / 5)


#: an exponent below -745.14 underflows ``exp`` to +0.0; this one leaves a margin
_UNDERFLOW = 760.0


def _exp_scaled(neg, pos, time):
    """``np.exp(neg * time)`` for ``neg = -pos`` with ``pos`` ascending and >= 0.

    Why exact: for a positive finite ``time`` the entries with ``pos * time >
    _UNDERFLOW`` have ``neg * time < -760`` (rounding moves the product by a relative
    1e-16), whose ``exp`` is +0.0; they are a tail (``pos`` ascending), found by one
    ``searchsorted``, and left 0 while ``exp`` runs on the head only: elementwise the
    same function on the same products.  Any other ``time`` takes the plain formula.
    """
    if isinstance(time, float) and 0.0 < time < math.inf:
        k = int(np.searchsorted(pos, _UNDERFLOW / time, side="right"))
        if k < len(neg):
            out = np.zeros(len(neg))
            np.exp(neg[:k] * time, out=out[:k])
            return out
    return np.exp(neg * time)


def _fixed_point_tables(isq, a2):
    """``(-isq pi^2, {s: isq^s a2}, isq pi^2)`` of :func:`_fixed_point`, evaluated as it
    writes them (``isq`` ascending, as :func:`kde1d` makes it).
    """
    neg = -isq * math.pi ** 2
    return neg, {s: isq ** s * a2 for s in range(2, 8)}, -neg


def _bracketed_root(func, lo=0.0, hi=0.1):
    """Root of ``func`` on [lo, hi] like Matlab's fzero, or None without a sign change."""
    with np.errstate(all="ignore"):
        f_lo, f_hi = func(lo), func(hi)
    if not (np.isfinite(f_lo) and np.isfinite(f_hi)):
        return None
    if f_lo == 0:
        return lo
    if f_hi == 0:
        return hi
    if np.sign(f_lo) == np.sign(f_hi):
        return None
    with np.errstate(all="ignore"):
        try:
            return brentq(func, lo, hi, xtol=1e-300, rtol=4 * np.finfo(float).eps, maxiter=500)
        except (ValueError, RuntimeError):
            return None


def kde1d(data, n: int = 2 ** 14, low: float | None = None,
          high: float | None = None) -> KDE1DResult:
    """Diffusion kernel density estimate of 1-D data (Botev's ``kde.m``).

    Parameters
    ----------
    data : array_like
        Sample values; non-finite values are dropped.
    n : int, default 2**14
        Grid points, rounded up to a power of two.
    low, high : float, optional
        Grid limits; default ``min - range/10`` and ``max + range/10``.

    Returns
    -------
    KDE1DResult
        ``bandwidth`` (kernel standard deviation, data unit), ``density`` on
        ``grid`` [1/unit], ``cdf`` [-], ``fallback``.

    Raises
    ------
    KDEInputError
        No finite data, ``n < 2`` or ``low >= high``.

    Notes
    -----
    Botev, Grotowski & Kroese (2010), the thesis's reference [75]; steps and
    deviations in the module docstring.  ``N`` is the number of unique values, so
    tied or quantised data count each value once in the bandwidth selection (the
    histogram still weights them by their multiplicity).

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> r = kde1d(rng.standard_normal(1000))
    >>> 0.2 < r.bandwidth < 0.4, round(float(np.trapezoid(r.density, r.grid)), 3)
    (True, 1.0)
    """
    x = _clean(data)
    if x.size == 0:
        raise KDEInputError("kde1d needs at least one finite data value, got none.")
    n = _next_pow2(n)
    low, high = _limits(x, low, high, 0.1)
    R = high - low
    grid = np.linspace(low, high, n)
    dx = R / (n - 1)
    N = np.unique(x).size
    # Matlab histc(data, xmesh): [e_k, e_k+1) bins, the last bin holds x == e_end
    k = np.searchsorted(grid, x, side="right") - 1
    inside = (k >= 0) & (x <= grid[-1])
    counts = np.bincount(k[inside], minlength=n).astype(float)
    if counts.sum() == 0:
        raise KDEInputError(f"No data inside the limits [{low}, {high}].")
    initial = counts / N
    initial /= initial.sum()
    a = _dct_ref(initial)
    isq = np.arange(1, n, dtype=float) ** 2
    a2 = (a[1:] / 2.0) ** 2
    tables = _fixed_point_tables(isq, a2)
    t_star = _bracketed_root(lambda t: _fixed_point(t, N, isq, a2, tables))
    fallback = t_star is None
    if fallback:
        t_star = 0.28 * N ** (-2.0 / 5)
    k2 = np.arange(n, dtype=float) ** 2
    a_t = a * np.exp(-k2 * math.pi ** 2 * t_star / 2)
    density = _idct_ref(a_t) / R
    density[density < 0] = 0.0
    # cdf: its own optimal diffusion time (kde.m)
    f = 2 * math.pi ** 2 * np.sum(isq * a2 * np.exp(-isq * math.pi ** 2 * t_star))
    t_cdf = (math.sqrt(math.pi) * f * N) ** (-2.0 / 3)
    a_cdf = a * np.exp(-k2 * math.pi ** 2 * t_cdf / 2)
    cdf = np.cumsum(_idct_ref(a_cdf)) * (dx / R)
    return KDE1DResult(bandwidth=math.sqrt(t_star) * R, density=density, grid=grid,
                       cdf=cdf, fallback=fallback)


class _Psi2D:
    """The functionals psi_{i,j} of kde2d.m on one transformed histogram."""

    def __init__(self, a, N):
        n = a.shape[0]
        self.isq = np.arange(n, dtype=float) ** 2
        self.A2 = a * a
        self.N = N
        self.half = np.full(n, 0.5)
        self.half[0] = 1.0

    def psi(self, s1, s2, time):
        w = np.exp(-self.isq * math.pi ** 2 * time) * self.half
        wx = w * self.isq ** s1
        wy = w * self.isq ** s2
        return (-1) ** (s1 + s2) * (wy @ self.A2 @ wx) * math.pi ** (2 * (s1 + s2))

    @staticmethod
    def K(s):
        return (-1) ** s * math.prod(range(1, 2 * s, 2)) / math.sqrt(2 * math.pi)

    def func(self, s1, s2, t, memo):
        key = (s1, s2)
        if key in memo:
            return memo[key]
        if s1 + s2 <= 4:
            total = self.func(s1 + 1, s2, t, memo) + self.func(s1, s2 + 1, t, memo)
            const = (1 + 1 / 2 ** (s1 + s2 + 1)) / 3
            base = -2 * const * self.K(s1) * self.K(s2) / self.N / total
            time = abs(base) ** (1.0 / (2 + s1 + s2))
            out = self.psi(s1, s2, time)
        else:
            out = self.psi(s1, s2, t)
        memo[key] = out
        return out

    def evolve(self, t):
        memo: dict = {}
        total = self.func(0, 2, t, memo) + self.func(2, 0, t, memo) + 2 * self.func(1, 1, t, memo)
        time = (2 * math.pi * self.N * total) ** (-1.0 / 3)
        return (t - time) / time


def kde2d(data_nx2, n: int = 2 ** 8, limits=None) -> KDE2DResult:
    """Diffusion kernel density estimate of 2-D data (Botev's ``kde2d.m``).

    Parameters
    ----------
    data_nx2 : array_like, shape (N, 2)
        One observation ``(x, y)`` per row; rows with a non-finite value dropped.
    n : int, default 2**8
        Grid points per axis, rounded up to a power of two.
    limits : ((xmin, xmax), (ymin, ymax)), optional
        Bounding box; any entry ``None`` takes the default ``min - range/4`` /
        ``max + range/4`` of that axis.

    Returns
    -------
    KDE2DResult
        ``bandwidth`` ``[h_x, h_y]``, ``density[iy, ix]``, ``x_grid``, ``y_grid``.

    Raises
    ------
    KDEInputError
        Data not of shape (N, 2) with ``N > 2`` finite rows (the reference needs
        more rows than columns), or invalid limits.

    Notes
    -----
    Botev, Grotowski & Kroese (2010), the thesis's reference [75]; see the module
    docstring for the steps and the deviations.
    """
    d = np.asarray(data_nx2, dtype=float)
    if d.ndim != 2 or d.shape[1] != 2:
        raise KDEInputError(f"kde2d needs an (N, 2) array, got shape {d.shape}.")
    d = d[np.isfinite(d).all(axis=1)]
    N = d.shape[0]
    if N <= 2:
        raise KDEInputError(f"kde2d needs more than 2 finite rows, got {N}.")
    n = _next_pow2(n)
    lim = limits if limits is not None else ((None, None), (None, None))
    (xlo, xhi), (ylo, yhi) = lim
    xlo, xhi = _limits(d[:, 0], xlo, xhi, 0.25)
    ylo, yhi = _limits(d[:, 1], ylo, yhi, 0.25)
    lo = np.array([xlo, ylo])
    scaling = np.array([xhi - xlo, yhi - ylo])
    u = (d - lo) / scaling
    # ndhist: histc on 0:1/n:1, the value 1 goes to the last bin, outside dropped
    edges = np.linspace(0.0, 1.0, n + 1)
    bins = np.minimum(np.searchsorted(edges, u, side="right"), n)
    keep = ((u >= 0) & (u <= 1)).all(axis=1)
    flat = (bins[keep, 0] - 1) * n + (bins[keep, 1] - 1)
    initial = np.bincount(flat, minlength=n * n).reshape(n, n) / N   # [ix, iy]
    a = _dct_ref(_dct_ref(initial, axis=0), axis=1)
    ps = _Psi2D(a, N)

    # the reference solves t - evolve(t) = 0 with evolve = (t - time) / time
    # (sic: not evolve = 0; the root differs from time = t by a factor 1 + t)
    def gap(t):
        return t - ps.evolve(t)

    t_star = _bracketed_root(gap)
    fallback = t_star is None
    if fallback:
        with np.errstate(all="ignore"):
            t_star = fminbound(lambda t: abs(gap(t)), 0.0, 0.1, xtol=1e-4)
    memo: dict = {}
    p02 = ps.func(0, 2, t_star, memo)
    p20 = ps.func(2, 0, t_star, memo)
    p11 = ps.func(1, 1, t_star, memo)
    with np.errstate(all="ignore"):
        cross = p11 + np.sqrt(p20 * p02)
        t_y = (p02 ** 0.75 / (4 * math.pi * N * p20 ** 0.75 * cross)) ** (1 / 3)
        t_x = (p20 ** 0.75 / (4 * math.pi * N * p02 ** 0.75 * cross)) ** (1 / 3)
    if not (np.isfinite(t_x) and np.isfinite(t_y) and t_x > 0 and t_y > 0):
        t_x = t_y = t_star
    k2 = np.arange(n, dtype=float) ** 2
    a_t = np.outer(np.exp(-k2 * math.pi ** 2 * t_x / 2), np.exp(-k2 * math.pi ** 2 * t_y / 2)) * a
    density = _idct_ref(_idct_ref(a_t, axis=0), axis=1).T / np.prod(scaling)
    density[density < 0] = 0.0
    return KDE2DResult(
        bandwidth=np.sqrt([t_x, t_y]) * scaling,
        density=density,
        x_grid=np.linspace(xlo, xhi, n),
        y_grid=np.linspace(ylo, yhi, n),
        fallback=fallback,
    )
