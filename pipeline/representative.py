"""Representative traction curves of a campaign (thesis 5.4.7.3-5.4.7.4, Tables 5.4, 5.5).

The thesis condensed ~6000 fitted curves into five characteristic ones: per
friction class of Table 5.3, and for the high class per group of nights (the first
three nights, "High 1" and "High 2", and the rest, "High 3"), it located the
summits of the 1D and 2D Botev densities of the key points (Figs. 5.28-5.48) and
read the values of Table 5.4 off them; Table 5.5 gives Eq. 5.2 for each.  This
module automates that reading.

Method
------
1. Curves.  Valid rows with ``fit_ok`` (when present) and finite key points.
2. Night groups (``group_nights=True``), per class.  The distance of two nights
   with at least ``min_night_curves`` curves of the class each is the
   separation of their curves, ``d' = sqrt(2) Phi^-1(AUC)`` per mode feature
   (:func:`night_separation`: for two normal samples of equal spread the
   difference of the means in standard deviations), summed in quadrature over
   the features.  Nights are joined by single linkage with the threshold
   ``night_link`` (3.0: only nights whose curves barely overlap are kept apart,
   like the thesis's September nights against the rest; a slow drift from
   night to night chains into one group, and the sampling noise of nights with a
   dozen curves does not split a class).  The separation is rank based, so a
   night holding two families (High 1 and High 2) is not brought near the
   others by the wide spread of its mixture, as a difference of medians over
   the spreads was.  Smaller nights join the group of the nearest median (in
   units of the RMS within-night spread, 1.4826 MAD); a group with fewer than
   ``max(min_curves, min_group_share * class size)`` curves joins the nearest
   group.  Groups are ordered by their first night (night names start with the
   date).  The features are taken as in step 3 (logarithm of the initial slope).
3. Modes, per group.  The 2D Botev density (:func:`trispec.pipeline.kde.kde2d`)
   of the mode features, by default ``cof_09max`` against ``ln(initial_slope)``:
   the pair by which the thesis told High 1 from High 2 (Fig. 5.30 b; the initial
   slope differs by a factor 2 between them while the maxima overlap).  The
   summits are the local maxima of the density on its grid above ``min_peak_ratio``
   of the highest; every grid cell is assigned to a summit by steepest ascent and
   every curve to the summit of its cell.  Summits with fewer than
   ``max(min_curves, min_mode_share * group size)`` curves are dropped and their
   curves go to the nearest kept summit (distance in bandwidth units); two summits
   whose connecting line never drops below ``saddle_ratio`` of the lower summit are
   one summit (merged into the higher).  Then the split test of G-means (Hamerly
   & Elkan 2003): the curves of two summits, projected on the line through the
   summits (each feature in units of its standard deviation over the two), are
   tested for normality with the Anderson-Darling statistic ``A*^2`` (Stephens
   1974, mean and variance estimated).  Below the critical value at significance
   1e-4, ``split_critical_a2 = 1.8692``, the two are one family cut in two by an
   undersmoothed density and are merged (the most normal pair first, then
   again).  The test is made with the initial slope in logarithm and in linear
   scale, and one normal projection suffices: a family of a positive quantity
   may be normal or log-normal, and the logarithm skews a family whose relative
   spread is large (Low, ``a = 0.065 +- 0.018``, whose lower tail made a summit
   of its own in log scale, ``A*^2`` 2.05 there and 0.54 in linear scale).  Two
   families such as High 1 and High 2 project to a clearly bimodal sample
   (the smaller of the two ``A*^2`` 3.2-6.7 on eleven simulated campaigns); a
   single family split by noise, or a class whose upper edge holds the tail of
   the next class's family (the High 3 tail under 0.15, which made a summit of
   its own beside the Medium curves), stays near normal along that line
   (1.1-1.6).
4. Rows.  For each representative curve, each key point and each fit parameter
   of its member curves gets a 1D Botev density (:func:`trispec.pipeline.kde.kde1d`);
   the *value* is its mode (the highest point), the *spread* the standard deviation
   equivalent of its peak: the half width at half maximum around the mode divided
   by ``sqrt(2 ln 2)``, with the kernel's own width removed in quadrature
   (``sqrt(s^2 - h^2)``).  For normally distributed members this is their standard
   deviation, and it is not inflated by a neighbouring mode or by outliers, which
   a plain standard deviation would be.  The thesis does not say how its ± values
   of Table 5.4 were taken; its 0.9 max row has 0.9 times the spread of its max
   row, as any spread proportional to the quantity has (this one included, since
   the Botev estimate is scale-equivariant and ``cof_09max = 0.9 cof_max``).
5. Eq. 5.2 per representative (Table 5.5), two ways: ``a, b, c`` are the modes of
   the members' fitted parameters (with their spreads); ``a_keypoints``,
   ``b_keypoints``, ``c_keypoints`` is Eq. 5.2 through the three modal points
   ``(slip_at_cof_max, cof_max)``, ``(slip_at_cof_09max, cof_09max)``,
   ``(15, cof_15)``: solved exactly as a parabola in ``ln S`` in log space.  The
   latter is how Table 5.5 follows from Table 5.4: the printed High 2 and High 3
   points give back the printed ``a, b, c`` to all digits.

Limits
------
The classes cut the continuous distribution of ``cof_half_slip`` at 0.07 and 0.15,
which has two consequences the per-class reading of the thesis shares:

- A class holds the tails of its neighbours' families (a High 3 curve,
  ``a = 0.18``, has ``cof_half_slip`` about 0.165 and often falls below 0.15).
  Step 3 keeps such a tail with the class's own curves while the two look like
  one family along the line between their summits, as on every simulated
  campaign of the tests; a tail large and distinct enough to fail the test
  (a neighbouring family several times larger than the class's own) becomes a
  representative curve of its own.  Telling it apart would need the families
  beyond the class limit; a rule that tried (a summit merged into the
  neighbour's when the two classes' curves together made one summit) also
  took the class's own family away when the families overlap as much as
  Medium and Low, and is not used.
- A family cut near its mode keeps only a plateau on the class side, and the
  mode of its members lies anywhere on that plateau: with High 3 cut at
  ``a`` about 0.167, the mode of ``a`` over the high class falls between 0.18
  and 0.20 (beyond its spread from 0.18 in 3 of 40 synthetic campaigns that
  put 43 % of High 3 below the limit).

A family neither normal nor log-normal along the line to a neighbouring summit
can be split in two.

Names
-----
A class with one representative curve is named after it ("Medium", "Low"); a class
with several is numbered in group order and, within a group, by decreasing
``cof_max`` ("High 1", "High 2", "High 3"), as in the thesis.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any, Mapping

import numpy as np
import pandas as pd
from scipy import special
from scipy.cluster.hierarchy import fcluster, linkage

from trispec.pipeline.kde import KDEInputError, kde1d, kde2d
from trispec.pipeline.keypoints import HIGH_SLIP_PCT, KEY_POINT_COLUMNS
from trispec.pipeline.stats import CLASSES, _valid_with_class

KEY_POINT_UNITS = {
    "cof_max": "-", "slip_at_cof_max": "%", "cof_09max": "-", "slip_at_cof_09max": "%",
    "cof_15": "-", "slope_15": "1/%", "initial_slope": "1/%",
}
# Table 5.4 row order of the thesis
TABLE_5_4_ORDER = ("initial_slope", "cof_max", "slip_at_cof_max", "cof_09max",
                   "slip_at_cof_09max", "cof_15", "slope_15")


@dataclasses.dataclass(frozen=True)
class RepresentativeConfig:
    """Settings of :func:`representative_curves` (see the module docstring).

    Attributes
    ----------
    mode_features : tuple of str
        The two key points whose 2D density separates the curve families.
    log_features : tuple of str
        Mode features whose logarithm is used for the 2D density (positive,
        right-skewed scale quantities; the initial slope spans 0.07 .. 1.7 and its
        spread grows with its value, so that in linear scale a single family
        breaks into many small summits of a narrow-bandwidth density).
    min_curves : int
        Smallest number of curves for a class, a night group or a mode.
    min_mode_share : float
        A mode needs at least this share of its group's curves.
    min_peak_ratio : float
        Local maxima lower than this fraction of the highest are ignored.
    saddle_ratio : float
        Two summits are merged if the density between them stays above this
        fraction of the lower one.
    night_link : float
        Single-linkage threshold between night medians [within-night spreads].
    min_group_share : float
        A night group needs at least this share of its class's curves.
    min_night_curves : int
        A night with fewer curves of a class joins the nearest group.
    grid_2d : int
        Grid size of the 2D densities.
    split_critical_a2 : float
        Two summits stay apart only if their curves together, projected on the
        line through the summits, are not normal: Anderson-Darling ``A*^2`` at
        least this.  1.8692 is the critical value at significance 1e-4 (Stephens
        1974, case 3), the one G-means uses to decide a split (Hamerly & Elkan
        2003).
    """

    mode_features: tuple = ("cof_09max", "initial_slope")
    log_features: tuple = ("initial_slope",)
    min_curves: int = 20
    min_mode_share: float = 0.05
    min_peak_ratio: float = 0.1
    saddle_ratio: float = 0.8
    night_link: float = 3.0
    min_group_share: float = 0.1
    min_night_curves: int = 10
    grid_2d: int = 256
    split_critical_a2: float = 1.8692

    @classmethod
    def from_any(cls, config: Any = None) -> "RepresentativeConfig":
        """From ``None``, an instance or a mapping of field names."""
        if config is None:
            return cls()
        if isinstance(config, cls):
            return config
        if isinstance(config, Mapping):
            names = {f.name for f in dataclasses.fields(cls)}
            bad = sorted(set(config) - names)
            if bad:
                raise ValueError(f"Invalid representative-curve settings {bad}. "
                                 f"Allowed keys are {sorted(names)}.")
            return cls(**config)
        raise TypeError(f"config must be a RepresentativeConfig or a mapping, got "
                        f"{type(config).__name__}.")


# ----------------------------------------------------------------- 1D mode, spread

def mode_and_spread(values) -> tuple[float, float]:
    """Mode of the Botev density of ``values`` and its σ-equivalent spread.

    The spread is ``sqrt(s^2 - h^2)`` with ``s = HWHM / sqrt(2 ln 2)`` of the
    density peak at the mode (the mean of the two half widths; one side alone if
    the other does not fall to half within the grid) and ``h`` the bandwidth.
    Fewer than 3 finite values: the median and 1.4826 MAD.  The density is taken
    on 2^12 grid points (the reference default is 2^14; a mode needs no finer
    grid, and the bandwidth changes by far less than the spread's uncertainty).
    """
    x = np.asarray(values, dtype=float)
    x = x[np.isfinite(x)]
    if x.size == 0:
        return math.nan, math.nan
    if x.size < 3 or np.ptp(x) == 0:
        med = float(np.median(x))
        return med, float(1.4826 * np.median(np.abs(x - med)))
    r = kde1d(x, n=2 ** 12)
    i = int(np.argmax(r.density))
    peak = r.density[i]
    half = peak / 2
    below_left = np.flatnonzero(r.density[:i] < half)
    below_right = np.flatnonzero(r.density[i:] < half)
    widths = []
    if below_left.size:
        j = below_left[-1]       # interpolate the crossing between j and j + 1
        xl = np.interp(half, [r.density[j], r.density[j + 1]], [r.grid[j], r.grid[j + 1]])
        widths.append(r.grid[i] - xl)
    if below_right.size:
        j = i + below_right[0]
        xr = np.interp(half, [r.density[j], r.density[j - 1]], [r.grid[j], r.grid[j - 1]])
        widths.append(xr - r.grid[i])
    if not widths:
        return float(r.grid[i]), math.nan
    s = float(np.mean(widths)) / math.sqrt(2 * math.log(2))
    return float(r.grid[i]), math.sqrt(max(s * s - r.bandwidth ** 2, 0.0))


def lognormal_through_points(slip_pct, cof) -> tuple[float, float, float]:
    """Eq. 5.2 through three points ``(S_i [%], f_i)``: exact in log space.

    ``ln f = ln a - b^2/c + (2b/c) ln S - (ln S)^2 / c`` is a parabola in ``ln S``;
    three points fix it.  Returns NaNs if the parabola is not concave or
    its maximum overflows.
    """
    x = np.log(np.asarray(slip_pct, dtype=float))
    y = np.asarray(cof, dtype=float)
    if x.size != 3 or y.size != 3 or not np.all(np.isfinite(x)) or not np.all(y > 0):
        return math.nan, math.nan, math.nan
    try:
        p = np.linalg.solve(np.c_[np.ones(3), x, x * x], np.log(y))
    except np.linalg.LinAlgError:
        return math.nan, math.nan, math.nan
    if not p[2] < 0:
        return math.nan, math.nan, math.nan
    c = -1.0 / p[2]
    b = p[1] * c / 2
    with np.errstate(over="ignore"):
        a = float(np.exp(p[0] + b * b / c))
    if not np.isfinite(a):
        return math.nan, math.nan, math.nan
    return a, float(b), float(c)


# ------------------------------------------------------------------- night groups

def night_separation(x, y) -> np.ndarray:
    """Separation ``d' = sqrt(2) Phi^-1(AUC)`` of two samples, per column.

    ``AUC`` is the probability that a value of ``y`` exceeds one of ``x`` (ties
    count half: the Mann-Whitney ``U / (n_x n_y)``), clipped to half a pair from
    0 and 1.  For two normal samples of equal spread ``d'`` is the difference of
    their means in standard deviations; unlike a difference of medians over the
    spreads it is not shrunk when a night holds two families (the September
    nights of the thesis, High 1 with High 2), whose mixture has a wide spread.
    Distribution-free and independent of the sample sizes.
    """
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    if x.ndim == 1:
        x, y = x[:, None], y[:, None]
    out = np.empty(x.shape[1])
    for k in range(x.shape[1]):
        xs = np.sort(x[:, k])
        below = np.searchsorted(xs, y[:, k], side="left")
        upto = np.searchsorted(xs, y[:, k], side="right")
        pairs = xs.size * y.shape[0]
        auc = (below.sum() + 0.5 * (upto - below).sum()) / pairs
        auc = min(max(auc, 0.5 / pairs), 1 - 0.5 / pairs)
        out[k] = math.sqrt(2) * special.ndtri(auc)
    return np.abs(out)


def night_groups(df: pd.DataFrame, features, cfg: RepresentativeConfig) -> list[list[str]]:
    """Split the nights of one class into groups with different key-point medians."""
    nights = sorted(df["night"].astype(str).unique())
    if len(nights) < 2:
        return [nights]
    g = df.groupby(df["night"].astype(str))
    sizes = g.size()
    big = [n for n in nights if sizes[n] >= cfg.min_night_curves]
    if len(big) < 2:
        return [nights]
    med = g[list(features)].median().loc[big].to_numpy(dtype=float)
    mad = g[list(features)].agg(lambda v: 1.4826 * np.median(np.abs(v - np.median(v))))
    mad = mad.loc[big].to_numpy(dtype=float)
    floor = 1e-3 * np.maximum(np.nanstd(df[list(features)].to_numpy(float), axis=0), 1e-12)
    mad = np.maximum(mad, floor)
    # distance of two nights: the separation d' of their curves, per feature, in
    # quadrature (see night_separation)
    values = {n: df.loc[df["night"].astype(str) == n, list(features)].to_numpy(float)
              for n in big}
    dist = np.zeros((len(big), len(big)))
    for i, j in zip(*np.triu_indices(len(big), 1), strict=True):
        dist[i, j] = dist[j, i] = float(np.sqrt(np.sum(
            night_separation(values[big[i]], values[big[j]]) ** 2)))
    iu = np.triu_indices(len(big), 1)
    labels = fcluster(linkage(dist[iu], method="single"), t=cfg.night_link,
                      criterion="distance")
    groups: dict[int, list[str]] = {}
    for n, lab in zip(big, labels, strict=True):
        groups.setdefault(int(lab), []).append(n)
    scale = np.sqrt(np.mean(mad ** 2, axis=0))     # for attaching the small nights
    z = med / scale
    for n in nights:
        if n in big:
            continue
        zn = g[list(features)].median().loc[n].to_numpy(float) / scale
        if not np.all(np.isfinite(zn)):
            lab = int(labels[0])
        else:
            lab = int(labels[np.argmin(np.sum((z - zn) ** 2, axis=1))])
        groups[lab].append(n)
    # groups too small to stand alone join the nearest one
    need = max(cfg.min_curves, int(math.ceil(cfg.min_group_share * len(df))))
    out = [sorted(v) for v in groups.values()]
    while len(out) > 1:
        sizes_g = [int(sizes[v].sum()) for v in out]
        k = int(np.argmin(sizes_g))
        if sizes_g[k] >= need:
            break
        centre = [df.loc[df["night"].astype(str).isin(v), list(features)].median()
                  .to_numpy(float) / scale for v in out]
        d = [np.sum((centre[k] - centre[j]) ** 2) if j != k else np.inf
             for j in range(len(out))]
        j = int(np.argmin(d))
        out[j] = sorted(out[j] + out[k])
        del out[k]
    return sorted(out, key=lambda v: v[0])


# --------------------------------------------------------------------- 2D modes

def _grid_summits(density, min_ratio):
    """Local maxima (8-neighbourhood) and a steepest-ascent basin label per cell."""
    ny, nx = density.shape
    pad = np.pad(density, 1, mode="constant", constant_values=-np.inf)
    # index of the highest cell among the 3x3 neighbourhood (itself included)
    offsets = [(dy, dx) for dy in (-1, 0, 1) for dx in (-1, 0, 1)]
    stack = np.stack([pad[1 + dy:1 + dy + ny, 1 + dx:1 + dx + nx] for dy, dx in offsets])
    best = np.argmax(stack, axis=0)
    dy = np.array([o[0] for o in offsets])[best]
    dx = np.array([o[1] for o in offsets])[best]
    iy, ix = np.indices((ny, nx))
    target = ((iy + dy) * nx + (ix + dx)).ravel()
    # pointer jumping until every cell points at its summit
    for _ in range(64):
        nxt = target[target]
        if np.array_equal(nxt, target):
            break
        target = nxt
    flat = density.ravel()
    summits = np.unique(target)
    summits = summits[flat[summits] >= min_ratio * flat.max()]
    return summits, target


def _density(pts, cfg: RepresentativeConfig):
    """The 2D Botev density of ``pts`` on a robust box, or None if it cannot be had.

    The box is the 1st..99th percentile, padded by a quarter range like kde2d.
    """
    lo, hi = np.percentile(pts, 1, axis=0), np.percentile(pts, 99, axis=0)
    rng = np.where(hi > lo, hi - lo, np.maximum(np.abs(hi), 1e-6))
    lims = ((lo[0] - rng[0] / 4, hi[0] + rng[0] / 4), (lo[1] - rng[1] / 4, hi[1] + rng[1] / 4))
    try:
        return kde2d(pts, n=cfg.grid_2d, limits=lims)
    except KDEInputError:
        return None


def _cells(r, xy):
    """Grid indices ``(iy, ix)`` of the points ``xy`` (..., 2) on the grid of ``r``."""
    xy = np.asarray(xy, dtype=float)
    dxg = r.x_grid[1] - r.x_grid[0]
    dyg = r.y_grid[1] - r.y_grid[0]
    ix = np.clip(np.rint((xy[..., 0] - r.x_grid[0]) / dxg).astype(int), 0, r.x_grid.size - 1)
    iy = np.clip(np.rint((xy[..., 1] - r.y_grid[0]) / dyg).astype(int), 0, r.y_grid.size - 1)
    return iy, ix


def _saddle_ratio(r, p, q) -> float:
    """Lowest density on the straight line from ``p`` to ``q`` over the lower end's.

    ``r`` is a 2D density (:func:`trispec.pipeline.kde.kde2d`); ``p``, ``q`` points
    in its coordinates.  1 means no dip between them, 0 a gap.
    """
    tt = np.linspace(0.0, 1.0, 101)[:, None]
    line = np.asarray(p, float)[None, :] + tt * (np.asarray(q, float) - np.asarray(p, float))
    dens = r.density[_cells(r, line)]
    ends = min(dens[0], dens[-1])
    return float(dens.min() / ends) if ends > 0 else 0.0


def find_modes(points, cfg: RepresentativeConfig, log_columns=None):
    """Summits of the 2D Botev density of ``points`` (N, 2) and each point's summit.

    ``log_columns`` (two booleans) marks the columns that hold the logarithm of a
    feature; the normality test of the summit merging (module docstring, step 3)
    is then also made on the feature itself.  Returns ``(centres (k, 2), labels
    (N,))``, centres ordered by decreasing density; ``labels[i]`` indexes
    ``centres``.
    """
    pts = np.asarray(points, dtype=float)
    N = pts.shape[0]
    if N < max(cfg.min_curves, 3):
        return np.nanmedian(pts, axis=0)[None, :], np.zeros(N, dtype=int)
    r = _density(pts, cfg)
    if r is None:
        return np.nanmedian(pts, axis=0)[None, :], np.zeros(N, dtype=int)
    dens = r.density
    summits, basin = _grid_summits(dens, cfg.min_peak_ratio)
    nx = r.x_grid.size
    iy, ix = _cells(r, pts)
    cell_summit = basin[iy * nx + ix]
    flat = dens.ravel()
    order = summits[np.argsort(-flat[summits])]
    centres = np.c_[r.x_grid[order % nx], r.y_grid[order // nx]]
    labels = np.full(N, -1)
    for k, s in enumerate(order):
        labels[cell_summit == s] = k
    h = np.maximum(r.bandwidth, 1e-12)

    def reassign(keep):
        """Points of dropped summits go to the nearest kept centre (bandwidth units)."""
        lab = labels.copy()
        lost = ~np.isin(lab, keep)
        if lost.any():
            d = (((pts[lost, None, :] - centres[None, keep, :]) / h) ** 2).sum(-1)
            lab[lost] = np.asarray(keep)[np.argmin(d, axis=1)]
        return lab

    keep = list(range(len(order)))
    need = max(cfg.min_curves, int(math.ceil(cfg.min_mode_share * N)))
    while True:
        counts = np.array([np.sum(labels == k) for k in keep])
        if len(keep) <= 1 or counts.min() >= need:
            break
        keep.pop(int(np.argmin(counts)))        # drop the smallest, re-count
        labels = reassign(keep)
    # merge summits without a real saddle between them
    merged = True
    while merged and len(keep) > 1:
        merged = False
        for i in range(len(keep)):
            for j in range(i + 1, len(keep)):
                if _saddle_ratio(r, centres[keep[i]], centres[keep[j]]) >= cfg.saddle_ratio:
                    labels[labels == keep[j]] = keep[i]
                    keep.pop(j)
                    merged = True
                    break
            if merged:
                break
    labels = reassign(keep)
    # merge summits whose curves together are one family: normal along their line,
    # in the features as given or with the log features taken back to linear
    spaces = [(pts, centres)]
    logs = np.zeros(pts.shape[1], bool) if log_columns is None else np.asarray(log_columns)
    if logs.any():
        spaces.append((np.where(logs, np.exp(pts), pts), np.where(logs, np.exp(centres), centres)))
    while len(keep) > 1:
        pairs = [(min(anderson_darling_normal(_projection(x, labels, keep[i], keep[j], c))
                      for x, c in spaces), i, j)
                 for i in range(len(keep)) for j in range(i + 1, len(keep))]
        stat, i, j = min(pairs)
        if not stat < cfg.split_critical_a2:
            break
        labels[labels == keep[j]] = keep[i]     # into the higher summit
        keep.pop(j)
    remap = {k: n for n, k in enumerate(keep)}
    return centres[keep], np.array([remap[v] for v in labels])


def _projection(pts, labels, i, j, centres):
    """The points of summits ``i`` and ``j`` projected on the line through them.

    Each feature in units of its standard deviation over the two summits' points,
    so that the direction does not depend on the units of the features.
    """
    u = pts[(labels == i) | (labels == j)]
    sd = np.maximum(u.std(axis=0), 1e-300)
    v = (centres[j] - centres[i]) / sd
    return (u / sd) @ (v / max(np.linalg.norm(v), 1e-300))


def anderson_darling_normal(x) -> float:
    """Anderson-Darling statistic for normality, mean and variance estimated.

    ``A*^2 = A^2 (1 + 4/n - 25/n^2)`` (Stephens 1974, case 3), the form whose
    critical values do not depend on ``n``; ``A^2`` is the statistic of
    :func:`scipy.stats.anderson` (sample standard deviation with ``ddof=1``).
    Returns inf for fewer than 8 values or no spread (nothing to merge on).
    """
    x = np.sort(np.asarray(x, dtype=float))
    n = x.size
    sd = x.std(ddof=1) if n > 1 else 0.0
    if n < 8 or not sd > 0:
        return math.inf
    z = (x - x.mean()) / sd
    logcdf = special.log_ndtr(z)
    logsf = special.log_ndtr(-z)
    i = np.arange(1, n + 1)
    a2 = -n - np.sum((2 * i - 1) * (logcdf + logsf[::-1])) / n
    return float(a2 * (1 + 4 / n - 25 / n ** 2))


@dataclasses.dataclass
class _Family:
    """One summit of a class and night group, before naming (internal)."""

    cls: str
    group: int
    nights: list
    members: pd.DataFrame
    centre: np.ndarray           # the summit, in the mode features (log where configured)
    logs: list


def _usable(classifier: pd.DataFrame) -> pd.DataFrame:
    df = _valid_with_class(classifier)
    if "fit_ok" in df.columns:
        ok = df["fit_ok"]
        if ok.dtype != bool:
            ok = ok.astype(str).str.strip().str.lower().isin(["true", "1", "yes"])
        df = df.loc[ok.to_numpy()]
    need = list(KEY_POINT_COLUMNS) + [c for c in ("fit_a", "fit_b", "fit_c") if c in df.columns]
    missing = [c for c in KEY_POINT_COLUMNS if c not in df.columns]
    if missing:
        raise ValueError(f"representative_curves needs the key-point columns {missing}.")
    vals = df[need].apply(pd.to_numeric, errors="coerce")
    df = df.assign(**{c: vals[c] for c in need})
    return df.loc[np.isfinite(vals[list(KEY_POINT_COLUMNS)].to_numpy(float)).all(axis=1)]


def representative_curves(classifier: pd.DataFrame, *, group_nights: bool = True,
                          config: Any = None) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Find the representative traction curves per friction class and night group.

    Parameters
    ----------
    classifier : pandas.DataFrame
        The classifier table (contract B.1): ``valid``, ``friction_class``,
        ``night``, the key points and ``fit_a``, ``fit_b``, ``fit_c``
        (``fit_ok`` is honoured when present).
    group_nights : bool, default True
        Split each class into groups of nights with different key points first
        (the thesis's first three nights); needs a ``night`` column.
    config : RepresentativeConfig or mapping, optional

    Returns
    -------
    keypoints : pandas.DataFrame
        Table 5.4: one row per representative curve and key point, columns
        ``representative``, ``friction_class``, ``night_group`` (1-based),
        ``nights`` (``;``-joined), ``n_curves``, ``parameter``, ``unit``,
        ``value`` (mode), ``spread`` (σ-equivalent, see the module docstring).
    fits : pandas.DataFrame
        Table 5.5: one row per representative curve: ``representative``,
        ``friction_class``, ``night_group``, ``nights``, ``n_curves``, ``a``,
        ``a_spread``, ``b``, ``b_spread``, ``c``, ``c_spread`` (modes of the
        members' fits), ``a_keypoints``, ``b_keypoints``, ``c_keypoints``
        (Eq. 5.2 through the modal key points), and ``mode_x``, ``mode_y``
        (the 2D summit in the mode features).

    Notes
    -----
    Thesis section 5.4.7.3-5.4.7.4; the method is described in the module
    docstring.
    """
    cfg = RepresentativeConfig.from_any(config)
    df = _usable(classifier)
    feats = list(cfg.mode_features)
    families: list[_Family] = []
    for cls in reversed(CLASSES):                   # high, medium, low as in Table 5.4
        sub = df.loc[df["friction_class"] == cls]
        if len(sub) < cfg.min_curves:
            continue
        # the mode features, logarithmic where configured and possible
        tf = sub[feats].astype(float)
        logs = [f in cfg.log_features and bool(np.all(tf[f] > 0)) for f in feats]
        for f, use in zip(feats, logs, strict=True):
            if use:
                tf[f] = np.log(tf[f])
        if "night" in sub.columns:
            tf["night"] = sub["night"].astype(str)
        if group_nights and "night" in sub.columns:
            groups = night_groups(tf, feats, cfg)
        else:
            groups = [sorted(sub["night"].astype(str).unique())] if "night" in sub else [[]]
        for gi, nights in enumerate(groups, start=1):
            inside = (np.ones(len(sub), bool) if not nights
                      else sub["night"].astype(str).isin(nights).to_numpy())
            members = sub.loc[inside]
            if len(members) < cfg.min_curves:
                continue
            pts = tf.loc[inside, feats].to_numpy(float)
            centres, labels = find_modes(pts, cfg, logs)
            for k in range(len(centres)):
                m = members.loc[labels == k]
                if len(m) >= min(cfg.min_curves, len(members)):
                    families.append(_Family(cls, gi, list(nights), m, centres[k].copy(), logs))
    reps = []
    for cls in reversed(CLASSES):
        found = sorted((f for f in families if f.cls == cls),
                       key=lambda f: (f.group, -float(np.median(f.members["cof_max"]))))
        for number, f in enumerate(found, start=1):
            name = cls.capitalize() if len(found) == 1 else f"{cls.capitalize()} {number}"
            centre = np.array([np.exp(v) if use else v
                               for v, use in zip(f.centre, f.logs, strict=True)])
            reps.append((name, f, centre))

    kp_rows, fit_rows = [], []
    for name, f, centre in reps:
        m = f.members
        base = {"representative": name, "friction_class": f.cls, "night_group": f.group,
                "nights": ";".join(f.nights), "n_curves": len(m)}
        modes = {}
        for col in TABLE_5_4_ORDER:
            value, spread = mode_and_spread(m[col])
            modes[col] = value
            kp_rows.append({**base, "parameter": col, "unit": KEY_POINT_UNITS[col],
                            "value": value, "spread": spread})
        row = dict(base)
        for p in ("a", "b", "c"):
            col = f"fit_{p}"
            v, s = mode_and_spread(m[col]) if col in m else (math.nan, math.nan)
            row[p], row[f"{p}_spread"] = v, s
        ak, bk, ck = lognormal_through_points(
            [modes["slip_at_cof_max"], modes["slip_at_cof_09max"], HIGH_SLIP_PCT],
            [modes["cof_max"], modes["cof_09max"], modes["cof_15"]])
        row.update(a_keypoints=ak, b_keypoints=bk, c_keypoints=ck,
                   mode_x=float(centre[0]), mode_y=float(centre[1]))
        fit_rows.append(row)
    kp_cols = ["representative", "friction_class", "night_group", "nights", "n_curves",
               "parameter", "unit", "value", "spread"]
    fit_cols = ["representative", "friction_class", "night_group", "nights", "n_curves",
                "a", "a_spread", "b", "b_spread", "c", "c_spread",
                "a_keypoints", "b_keypoints", "c_keypoints", "mode_x", "mode_y"]
    return pd.DataFrame(kp_rows, columns=kp_cols), pd.DataFrame(fit_rows, columns=fit_cols)
