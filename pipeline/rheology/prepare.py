"""One side of a measured traction curve, binned on slip for the fits (thesis chapter 6).

Field curves: slips below :data:`MIN_SLIP_PCT` are left out by default (the force
filter shapes the start of a measured curve, see :func:`prepare_curve`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from trispec.model.errors import check_option
from trispec.model.layer import RheologyError

__all__ = ["MIN_SLIP_PCT", "PreparedCurve", "prepare_curve"]


@dataclass(frozen=True)
class PreparedCurve:
    """Traction-side points of a curve for fitting: binned medians.

    Attributes
    ----------
    slip_pct, cof : numpy.ndarray
        Bin medians (positive slip, COF with the traction sign) [%], [-].
    weight : numpy.ndarray
        ``sqrt(points in the bin)`` [-].
    n_raw : int
        Points of the side before binning.
    noise : float
        Robust standard deviation of the raw points about the curve [-]:
        ``1.4826 median|y_(i+1) - y_i| / sqrt(2)`` over the points sorted by slip
        (vibration noise and up/down hysteresis; insensitive to the curve's slope).
    """

    slip_pct: np.ndarray
    cof: np.ndarray
    weight: np.ndarray
    n_raw: int
    noise: float = float("nan")

    @property
    def expected_rms(self) -> float:
        """Weighted RMS residual of the bin medians that noise alone gives [-].

        ``noise sqrt((pi/2) n_bins / n_raw)`` (variance of a median, weights
        ``sqrt(count)``).
        """
        return float(self.noise * math.sqrt(0.5 * math.pi * self.slip_pct.size / self.n_raw))


MIN_SLIP_PCT = 0.3
"""Points below this slip are left out of the fits [%] (see :func:`prepare_curve`)."""


def prepare_curve(slip_pct, cof, side="traction", min_slip_pct=MIN_SLIP_PCT, max_points=60):
    """Select one side of a measured curve and bin it on slip.

    Parameters
    ----------
    slip_pct, cof : array_like
        The curve of the output contract (traction half then braking half) [%], [-].
    side : {"traction", "braking", "both"}
        Positive slips, negative slips (mirrored), or both mirrored onto positive.
    min_slip_pct : float
        Points closer to zero slip are left out [%].  Default 0.3 %: on field curves the
        first few tenths of a per cent are shaped by the force filter (101-sample
        Savitzky-Golay across the zero-slip start) and the zero offset of Fx; fitting
        them biased tau_0 by 20-60 % on simulated field cycles with standard errors of
        8-16 %, leaving them out gives estimates within 2 standard errors.
    max_points : int
        Bins (equal width in slip); a bin's value is the median of its points, which
        ignores single spikes.

    Returns
    -------
    PreparedCurve

    Raises
    ------
    RheologyError
        With fewer than 8 usable points.
    """
    sp = np.asarray(slip_pct, dtype=float)
    f = np.asarray(cof, dtype=float)
    if sp.shape != f.shape or sp.ndim != 1:
        raise RheologyError(
            f"slip_pct and cof must be 1-D of one length, got {sp.shape} and {f.shape}."
        )
    ok = np.isfinite(sp) & np.isfinite(f)
    if side == "traction":
        ok &= sp >= min_slip_pct
    elif side == "braking":
        ok &= sp <= -min_slip_pct
    elif side == "both":
        ok &= np.abs(sp) >= min_slip_pct
    else:
        check_option("side", side, ("traction", "braking", "both"), RheologyError)
    x = np.abs(sp[ok])
    y = np.sign(sp[ok]) * f[ok]
    if x.size < 8:
        raise RheologyError(f"Only {x.size} usable points on the {side} side (need 8).")
    edges = np.linspace(x.min(), x.max() * (1 + 1e-12), max_points + 1)
    idx = np.clip(np.searchsorted(edges, x, side="right") - 1, 0, max_points - 1)
    order = np.lexsort((y, idx))
    idx_s, y_s = idx[order], y[order]
    bins, start, counts = np.unique(idx_s, return_index=True, return_counts=True)
    # medians per bin without a Python loop: average of the two middle elements
    lo = start + (counts - 1) // 2
    hi = start + counts // 2
    ym = 0.5 * (y_s[lo] + y_s[hi])
    xs_sorted = np.lexsort((x, idx))
    x_by = x[xs_sorted]
    xm = 0.5 * (x_by[lo] + x_by[hi])
    ys = y[np.argsort(x, kind="stable")]
    noise = 1.4826 * float(np.median(np.abs(np.diff(ys)))) / math.sqrt(2.0)
    return PreparedCurve(
        slip_pct=xm, cof=ym, weight=np.sqrt(counts.astype(float)), n_raw=int(x.size), noise=noise
    )
