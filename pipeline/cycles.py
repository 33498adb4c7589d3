"""Cutting a synchronised run into measuring cycles, and checking each one.

How cycles are found (from the data, never from ``run.toml``)
------------------------------------------------------------
The four-step programme (thesis Fig. 5.18) drives the slip 0 -> +max -> 0 -> -max -> 0.
Where ``|slip| > Config.slip_hysteresis_pct`` the slip is in a positive (traction) or
negative (braking) *excursion*.  Each flank of an excursion is a straight line in
time; its zero crossing is found by a least-squares line through the flank samples
between 15 % and 60 % of the excursion's peak, extrapolated to slip 0.  That is robust
to noise around zero slip, where a naive sign change would flicker.

A cycle is a positive excursion followed, through the same zero crossing, by a
negative one.  ``start`` is the zero crossing of the rising traction flank,
``middle`` that between traction and braking, ``stop`` that of the braking half's
return to zero.  An excursion cut by the start or end of the record (a run that starts
or stops mid-cycle) or without its partner gives an ``incomplete`` cycle.  Cycles
during which the wheel was never down (rocker arm lifted for a station) are not
measurements and are not listed.

Fx zero drift
-------------
At the zero-slip points of every cycle with the wheel down the friction force is
zero (thesis 5.4.6.1: "the coefficient of friction is zero when the two velocities
are equal").  Fx there is estimated by a local line over +-50 ms through the
crossing; together with the mean Fx of the wheel-up stretches these points give the
amplifier's zero, interpolated linearly in time and subtracted from Fx.

Checks (reason codes of ``trispec.pipeline.reasons``)
-----------------------------------------------------
incomplete, data_gap, wheel_lifted (Fz below ``wheel_down_fraction`` of the loaded
level anywhere in the cycle), too_slow (below ``min_train_speed_kmh`` by more than the
speed's own noise, :func:`speed_tolerance_kmh`), speed_unreliable, force_saturated,
slip_too_small (below ``min_slip_max_pct`` by more than :data:`SLIP_MAX_TOLERANCE`),
not_monotonic (half durations differ from the run's median half by
more than ``half_duration_tolerance``; a half crosses to the other sign by more than
a fifth of its amplitude; or the cycle overlaps its neighbour by more than 50 ms:
each a misplaced zero-slip point, which would shift the curve along slip and its Fx
zero), half_slip_unmeasured (no ``cof_half_slip``: neither traction branch has 10
samples within ``half_slip_band_pct`` of ``slip_max/2``, as where the slip jumps; a
cycle without the classifier value has no friction class and is never valid).
``cof_half_slip`` is computed for every cycle
that has a traction half, valid or not, so rejected curves can still be inspected.

The + and - excursions of a cycle are paired when the gap between them is one
straight crossing of the dead band ``+-slip_hysteresis_pct`` at the rate of their
flanks (:func:`_crossing_gap`), not a fixed time.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from .config import Config
from .stats import classify_cof
from .reasons import REASONS
from .sync import (_INTERP_CHUNK, POSITION_SOURCES, SyncedRun, cumsum0, rd_to_wgs84,
                   wheel_down_level)

#: Order in which reasons are listed when a cycle has several (``reasons.REASONS``).
REASON_ORDER = tuple(REASONS)

#: Relative tolerance of ``Config.min_slip_max_pct``: ``slip_too_small`` only below
#: ``(1 - SLIP_MAX_TOLERANCE) min_slip_max_pct`` (see the docstring of that setting).
SLIP_MAX_TOLERANCE = 0.05

#: The train-speed noise of a cycle (robust standard deviation about a parabola in
#: time) times this is the tolerance of ``Config.min_train_speed_kmh`` ...
SPEED_NOISE_SIGMAS = 4.0
#: ... but never more than this fraction of the minimum speed (a noisier speed is not
#: a reason to accept a slow train).
SPEED_TOLERANCE_MAX = 0.02


def speed_tolerance_kmh(v_kmh: np.ndarray, min_kmh: float) -> float:
    """How far below ``min_kmh`` a cycle's train speed may read before it is too slow.

    The measurement noise of the speed, from the data: the robust standard deviation
    (1.4826 MAD) of the cycle's speed samples about a least-squares parabola in time
    (the train's speed over a 4-8 s cycle, braking or accelerating, is smooth; what is
    left is the pulse quantisation and the stamp noise, about 0.01-0.03 km/h with the
    simulator's encoders), times :data:`SPEED_NOISE_SIGMAS`, at most
    :data:`SPEED_TOLERANCE_MAX` of ``min_kmh`` (0.4 km/h at 20 km/h).  A train run at
    the limit then reads below it only by noise and is not rejected sample by sample.

    Parameters
    ----------
    v_kmh : ndarray
        The finite train-speed samples of the cycle [km/h], in time order.
    min_kmh : float
        ``Config.min_train_speed_kmh``.

    Returns
    -------
    float
        The tolerance [km/h], >= 0.
    """
    v = np.asarray(v_kmh, dtype=np.float64)
    if len(v) < 10:
        return 0.0
    x = np.linspace(-1.0, 1.0, len(v))
    r = v - np.polyval(np.polyfit(x, v, 2), x)
    sd = 1.4826 * float(np.median(np.abs(r - np.median(r))))
    return float(min(SPEED_NOISE_SIGMAS * sd, SPEED_TOLERANCE_MAX * min_kmh))


@dataclasses.dataclass
class Cycle:
    """One detected measuring cycle of a run.

    Attributes
    ----------
    seq : int
        Number within the run, from 1, in time order.
    start, middle, stop : float
        Grid positions (fractional sample index) of the zero-slip points; NaN where
        the record does not reach them.
    reasons : list of str
        Reject reasons (empty: valid).
    slip_pct, cof : ndarray
        Filtered traction half followed by the braking half (zero-drift corrected).
    n_traction : int
        Number of samples of the traction half in ``slip_pct``/``cof``.
    row : dict
        The classifier.csv fields of this cycle.
    """

    seq: int
    start: float
    middle: float
    stop: float
    reasons: list
    slip_pct: np.ndarray
    cof: np.ndarray
    n_traction: int
    row: dict

    @property
    def valid(self) -> bool:
        """No reject reason."""
        return not self.reasons

    @property
    def traction(self) -> tuple[np.ndarray, np.ndarray]:
        """Slip [%] and COF of the traction half."""
        return self.slip_pct[: self.n_traction], self.cof[: self.n_traction]


def _runs(mask: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    m = np.concatenate([[False], mask, [False]]).astype(np.int8)
    d = np.diff(m)
    return np.flatnonzero(d == 1), np.flatnonzero(d == -1)


@dataclasses.dataclass
class _Excursion:
    sign: int
    a: int          # first index above threshold
    b: int          # one past last index above threshold
    peak: int
    zero_in: float  # fractional index of the zero crossing entering
    zero_out: float
    cut_in: bool    # starts at the record start / after NaN
    cut_out: bool
    slope_in: float = np.nan   # |slip| rate of the entering flank [%/sample], NaN: unknown
    slope_out: float = np.nan  # |slip| rate of the leaving flank [%/sample]


def _line_zero(tt: np.ndarray, ss: np.ndarray) -> tuple[float, float]:
    """Zero crossing and slope of the least-squares line through (tt, ss).

    In closed form: about the mean time the two columns of the design matrix are
    orthogonal, so the intercept is the mean of ``ss`` and the slope
    ``sum(dt ss) / sum(dt^2)`` (what ``lstsq`` gives, without its SVD).
    """
    t_mean = float(tt.mean())
    dt = tt - t_mean
    den = float(dt @ dt)
    slope = float(dt @ ss) / den if den > 0 else 0.0
    if slope == 0 or not np.isfinite(slope):
        return np.nan, 0.0
    return t_mean - float(ss.mean()) / slope, slope


def _flank_zero(t: np.ndarray, s: np.ndarray, level_lo: float, level_hi: float,
                rss: bool = False):
    """Zero crossing of a straight flank by a least-squares line.

    With ``rss``, ``(zero, (sum of squared residuals / level_hi^2, count))``: how
    straight the flank is in this variable (:func:`find_excursions` compares slip and
    dv with it).

    ``t`` and ``s`` run from the peak outwards (``s`` positive on the excursion side).
    Used are the contiguous flank samples with ``level_lo <= |s| <= level_hi``: on this
    side of zero, and, where the slip runs straight through zero into the opposite
    excursion (the middle of a cycle, the start of the next), on the far side too, up
    to ``-level_hi``.  A stay in the dead band ``|s| < level_lo`` longer than three
    times the time the flank needs to cross it (the rolling phase before the first
    and after the last cycle) ends the flank, as does the filter's edge at the end of
    the record: nothing beyond the flank enters the fit.
    """
    fin = np.isfinite(s)
    sv = np.where(fin, s, 0.0)
    a = np.abs(sv)
    below = np.flatnonzero(a < level_lo)
    end1 = below[0] if len(below) else len(a)
    near = np.zeros(len(a), bool)
    near[:end1] = (a[:end1] <= level_hi) & fin[:end1]
    if near.sum() < 5:
        return (np.nan, (0.0, 0)) if rss else np.nan
    t_near = t[near].astype(float)
    z1, slope = _line_zero(t_near, sv[near])

    def done(z, tt, ss, sl):
        if not rss:
            return z
        if not np.isfinite(z) or sl == 0:
            return z, (0.0, 0)
        r = ss - sl * (tt - z)
        return z, (float(r @ r) / level_hi ** 2, len(r))

    if end1 >= len(a) or not np.isfinite(z1) or slope == 0:
        return done(z1, t_near, sv[near], slope)
    dead = 2 * level_lo / abs(slope)
    out = np.flatnonzero(a[end1:] >= level_lo)
    if not len(out):
        return done(z1, t_near, sv[near], slope)
    exit_i = end1 + out[0]
    # the far side must come where the straight flank predicts it: -level_lo is
    # reached level_lo/|slope| after the zero
    predicted = z1 + np.sign(t[exit_i] - z1) * level_lo / abs(slope)
    if sv[exit_i] > 0 or abs(t[exit_i] - predicted) > 0.25 * dead + 10:
        return done(z1, t_near, sv[near], slope)
    far_bad = np.flatnonzero((sv[exit_i:] < -level_hi) | (sv[exit_i:] > -level_lo * 0.5)
                             | ~fin[exit_i:])
    end2 = exit_i + (far_bad[0] if len(far_bad) else len(a) - exit_i)
    if end2 - exit_i < 5:
        return done(z1, t_near, sv[near], slope)
    tt = np.concatenate([t_near, t[exit_i:end2].astype(float)])
    ss = np.concatenate([sv[near], sv[exit_i:end2]])
    z, sl = _line_zero(tt, ss)
    return done(z, tt, ss, sl)


def _flank_slope(t: np.ndarray, s: np.ndarray, level_lo: float, level_hi: float) -> float:
    """Rate |ds/dt| [per sample] of a straight flank, by a least-squares line.

    ``t`` and ``s`` as for :func:`_flank_zero` (from the peak outwards, ``s`` positive
    on the excursion side); the samples used are the near side of that function's
    fit: contiguous from the peak, finite, ``level_lo <= s <= level_hi``.  NaN when
    fewer than 5 such samples.
    """
    fin = np.isfinite(s)
    sv = np.where(fin, s, 0.0)
    below = np.flatnonzero(sv < level_lo)
    end1 = below[0] if len(below) else len(sv)
    near = (sv[:end1] <= level_hi) & fin[:end1]
    if near.sum() < 5:
        return np.nan
    _, slope = _line_zero(t[:end1][near].astype(float), sv[:end1][near])
    return abs(slope) if slope != 0 else np.nan


#: A flank votes for the variable (slip or dv) whose line residuals are below this
#: fraction of the other's (:func:`find_excursions`) ...
_STRAIGHTER = 0.5
#: ... and slip is taken with at least this many votes (and twice those of dv);
_MIN_VOTES = 3
#: or, where noise hides the bend in every single flank, when at least this many
#: flanks are straighter in slip by any margin and they are this share of all of them
#: (a sign test: a share of 0.75 of 6 or more is 1 in 9 by chance at 6, 1 in 400 at 20).
_MIN_WEAK_VOTES = 6
_WEAK_SHARE = 0.75


def find_excursions(slip: np.ndarray, cfg: Config, dv: np.ndarray | None = None,
                    info: dict | None = None, v_train: np.ndarray | None = None
                    ) -> list[_Excursion]:
    """Positive and negative slip excursions with their flank zero crossings.

    The excursions are found on the slip; the flank lines are fitted to the speed
    difference ``dv = v_wheel - v_train`` when given, because the motor programme is
    linear in dv (thesis 5.4.4: steps of Δv in km/h over t seconds), whereas the slip
    ``dv / v_train`` bends where the train accelerates or brakes: a line through the
    bent slip flank misses the zero by tens of milliseconds at 0.8 m/s^2.

    But a recorder may as well run its programme linear in slip (the contract says
    only that slip rises and falls): then dv bends where the train accelerates, and
    the dv lines missed the zeros by 13-24 ms, which moved the Fx zero by 12-33 N and
    the COF by 9-21 % on the cycles of a station departure or stop (an independently
    written recorder).  So the flanks are fitted in both, and the run takes the
    variable in which its flanks are straighter: each flank whose squared residuals
    about its line (relative to its 60 % level) are below :data:`_STRAIGHTER` of those
    in the other variable votes for it, and slip is taken where it has at least
    :data:`_MIN_VOTES` votes and more than twice those of dv (``info``: the variable
    and the votes).  At constant speed the two are proportional and tie (no vote):
    dv is kept.  A vote, not a sum: one odd flank near a standstill (residuals 10^4
    times the others) must not decide a run.  Where noise hides the bend in each
    flank (no flank has half the residuals of the other fit), a sign test decides:
    :data:`_WEAK_SHARE` of at least :data:`_MIN_WEAK_VOTES` flanks straighter in slip
    by any margin (a review: at 0.005 m/s of dv noise the strong votes found a slip
    programme in 1 run of 6, and its zeros were then 22 ms off).  With ``v_train``
    given, the flanks of an excursion over which the train speed changes by less than
    0.1 % are fitted in dv only (they would tie: speed).

    The rates of the flanks *in slip* (``slope_in``, ``slope_out`` [%/sample], least
    squares over the same 15-60 % of the slip peak, :func:`_flank_slope`) tell
    :func:`_pairs` how long the slip stays within ``+-slip_hysteresis_pct`` where it
    runs through zero from one excursion into the next.
    """
    if info is None:
        info = {}
    flank = slip if dv is None else dv
    fl = np.where(np.isfinite(flank), flank, 0.0)
    fs = cfg.fs_hz
    h = cfg.slip_hysteresis_pct
    finite = np.isfinite(slip)
    s = np.where(finite, slip, 0.0)
    out = []
    raw = []            # per excursion: its zeros in dv and in slip, before the choice
    votes = {"dv": 0, "slip": 0}
    weak = {"dv": 0, "slip": 0}
    min_len = int(0.2 * fs)
    n = len(s)
    for sign in (+1, -1):
        starts, ends = _runs(sign * s > h)
        # merge runs separated by short dips under the threshold (noise)
        if len(starts) > 1:
            join = (starts[1:] - ends[:-1]) < int(0.05 * fs)
            if join.any():
                keep_s = np.concatenate([[True], ~join])
                keep_e = np.concatenate([~join, [True]])
                starts, ends = starts[keep_s], ends[keep_e]
        long = (ends - starts) >= min_len
        for a, b in zip(starts[long], ends[long], strict=True):  # one iteration per excursion
            seg = sign * s[a:b]
            peak = a + int(np.argmax(seg))
            pk = float((sign * fl[a:b]).max())
            # flank samples: extend outwards from the excursion to the zero region
            # extend to both sides by 40 % of the excursion's length: enough to reach
            # the zero crossing, too little to reach the far flank of a neighbour
            ext = max(int(0.4 * (b - a)), 5)
            lo = max(0, a - ext)
            hi = min(n, b + ext)
            t_in = np.arange(peak, lo - 1, -1)[: peak - lo + 1]
            t_in = t_in[t_in >= lo]
            t_out = np.arange(peak, hi)
            z_in, (e_in, _) = _flank_zero(t_in, sign * fl[t_in], 0.15 * pk, 0.6 * pk, True)
            z_out, (e_out, _) = _flank_zero(t_out, sign * fl[t_out], 0.15 * pk, 0.6 * pk,
                                            True)
            pk_s = float(seg.max())
            zs_in, zs_out = z_in, z_out
            steady = False
            if v_train is not None:
                vv = v_train[lo:hi]
                vv = vv[np.isfinite(vv)]
                steady = bool(len(vv)) and float(vv.max() - vv.min()) < 1e-3 * float(
                    np.abs(vv).mean())
            if dv is not None and not steady:
                zs_in, (f_in, _) = _flank_zero(t_in, sign * s[t_in], 0.15 * pk_s,
                                               0.6 * pk_s, True)
                zs_out, (f_out, _) = _flank_zero(t_out, sign * s[t_out], 0.15 * pk_s,
                                                 0.6 * pk_s, True)
                for z_d, z_s, e_d, e_s in ((z_in, zs_in, e_in, f_in),
                                           (z_out, zs_out, e_out, f_out)):
                    if np.isfinite(z_d) and np.isfinite(z_s):
                        if e_s < _STRAIGHTER * e_d:
                            votes["slip"] += 1
                        elif e_d < _STRAIGHTER * e_s:
                            votes["dv"] += 1
                        if e_s != e_d:
                            weak["slip" if e_s < e_d else "dv"] += 1
            r_in = _flank_slope(t_in, sign * slip[t_in], 0.15 * pk_s, 0.6 * pk_s)
            r_out = _flank_slope(t_out, sign * slip[t_out], 0.15 * pk_s, 0.6 * pk_s)
            raw.append((sign, int(a), int(b), peak, z_in, z_out, zs_in, zs_out, r_in, r_out))
    n_weak = weak["slip"] + weak["dv"]
    use_slip = dv is not None and (
        (votes["slip"] >= _MIN_VOTES and votes["slip"] > 2 * votes["dv"])
        or (n_weak >= _MIN_WEAK_VOTES and weak["slip"] >= _WEAK_SHARE * n_weak))
    info["flank_variable"] = "slip" if use_slip else ("dv" if dv is not None else "slip")
    info["flank_votes"] = votes
    info["flank_weak_votes"] = weak
    for sign, a, b, peak, z_in, z_out, zs_in, zs_out, r_in, r_out in raw:
        if use_slip:
            z_in, z_out = zs_in, zs_out
        pk_s = float(sign * s[peak])
        ext = max(int(0.4 * (b - a)), 5)
        lo_b, hi_b = max(0, a - ext), min(n - 1, b + ext)
        # the excursion and its reach only (not the whole run's slip, twice per excursion)
        part = sign * s[lo_b:hi_b + 1]
        half_step = 0.25 * (b - a)     # the excursion above threshold: ~2 steps
        z_in = _bent_zero(part, z_in - lo_b, pk_s, -1, 0, half_step) + lo_b
        z_out = _bent_zero(part, z_out - lo_b, pk_s, +1, hi_b - lo_b, half_step) + lo_b
        cut_in = a == 0 or not finite[max(a - 1, 0)] or (np.isfinite(z_in) and z_in < 0)
        cut_out = b >= n or not finite[min(b, n - 1)] or (
            np.isfinite(z_out) and z_out > n - 1)
        cut_in = cut_in or not np.isfinite(z_in)
        cut_out = cut_out or not np.isfinite(z_out)
        out.append(_Excursion(sign, a, b, peak, z_in, z_out, bool(cut_in),
                              bool(cut_out), r_in, r_out))
    out.sort(key=lambda e: e.a)
    return out


#: A flank line's zero where the slip is still above this share of the peak (median of
#: +-5 samples) lies on a flank that bends towards zero ...
BEND_LEVEL = 0.03
#: ... and is moved outwards to where the slip has come down to this share of the peak.
BEND_ZERO_LEVEL = 0.01
#: ... and stays there for this many samples.
BEND_HOLD = 20


def _bent_zero(s: np.ndarray, z: float, peak: float, direction: int, limit: int,
               max_move: float = np.inf) -> float:
    """The zero of an excursion's flank where the flank is not straight.

    The flank lines (:func:`_flank_zero`, over 15-60 % of the peak) find the zero of a
    straight ramp to a few milliseconds.  A ramp that bends towards zero (an S-curve
    as a jerk-limited drive runs it, an exponential ramp) leaves zero slowly: its line
    meets zero ~0.15 step (S-curve) to ~0.3 step (e^3x) inside the excursion, where the
    slip is still 6-15 % of its peak, so the cycle would start 0.2-0.5 s late (a
    recorder written from the contract alone).  Where the slip at the line zero is
    above :data:`BEND_LEVEL` of the peak, the zero is moved outwards (``direction`` -1
    before the excursion, +1 after it, not beyond ``limit``) to the first sample at
    which the slip is down to :data:`BEND_ZERO_LEVEL` of it and stays there for
    :data:`BEND_HOLD` samples, at most ``max_move`` samples away (half a step: the
    line zeros of an e^3x ramp are 0.3 step inside).  On a straight flank the slip at
    the line zero is zero within its noise and nothing moves.

    ``s`` is the slip, positive on the excursion's side; ``z`` a fractional index.
    """
    if not np.isfinite(z) or not peak > 0:
        return z
    i0 = int(round(z))
    if i0 < 0 or i0 >= len(s):
        return z
    near = s[max(0, i0 - 5):i0 + 6]
    near = near[np.isfinite(near)]
    if not len(near) or float(np.partition(near, len(near) // 2)[len(near) // 2]) \
            <= BEND_LEVEL * peak:
        return z
    path = s[limit:i0 + 1][::-1] if direction < 0 else s[i0:limit + 1]
    path = path[:max(int(max_move), 1) + BEND_HOLD]
    below = ~(path > BEND_ZERO_LEVEL * peak)                  # NaN ends it too
    # down for good: BEND_HOLD samples in a row (noise dipping below the level once
    # moved a zero by a second on a synthetic noisy slip; a review)
    if len(below) < BEND_HOLD:
        return z
    run = np.convolve(below.astype(np.int32), np.ones(BEND_HOLD, np.int32), "valid")
    down = np.flatnonzero(run == BEND_HOLD)
    if not len(down) or down[0] > max_move:
        return z
    return float(i0 + direction * int(down[0]))


def _branch_value(slip: np.ndarray, cof: np.ndarray, target: float, band: float) -> float:
    """COF at ``target`` slip by a local least-squares parabola over ``target +- band``.

    A parabola rather than a line: a line through a curved stretch is biased by
    ``f'' band^2 / 6`` (about 0.002 in COF on the convex tail of Eq. 5.2 at 6 %).
    """
    sel = (np.abs(slip - target) <= band) & np.isfinite(cof)
    if sel.sum() < 10:
        return np.nan
    x, y = slip[sel] - target, cof[sel]
    if np.ptp(x) < 0.2 * band:
        return float(y.mean())
    A = np.vstack([x * x, x, np.ones_like(x)]).T
    return float(np.linalg.lstsq(A, y, rcond=None)[0][2])


def fx_zero_drift(run: SyncedRun, pairs, wheel_down: np.ndarray, cfg: Config) -> np.ndarray:
    """Amplifier zero of Fx [N] on the grid, from the zero-slip points.

    The zero-slip point used is the middle of each cycle, where the traction half
    turns into the braking half: the slip passes zero on one straight flank, and on
    both sides of it the COF belongs to the same piece of rail, so the mean of the
    unfiltered Fx over a window symmetric about the crossing (``zero_window_s``) is
    the zero, whatever the (odd) shape of the curve.  The cycle boundaries are not
    used: there the braking half of one cycle meets the traction half of the next,
    measured tens of metres apart, and the two sides need not balance.  A running
    median over three points removes outliers; the wheel-up stretches (no contact,
    Fx = 0) are zero references too.  Linear interpolation in time in between.
    """
    n = len(run)
    w = max(1, int(round(cfg.zero_window_s * cfg.fs_hz)))
    fx = run.fx_unfiltered_n
    cs = cumsum0(fx if np.isfinite(fx).all() else np.nan_to_num(fx))   # one float64 copy
    pts, vals = [], []
    for p, q in pairs:  # one per cycle
        if p is None or q is None or not np.isfinite(p.zero_out):
            continue
        mid = middle_zero(p, q)
        c = int(round(mid))
        a, b = c - w, c + w + 1
        if a < 0 or b > n or not wheel_down[a:b].all() or run.gap[a:b].any():
            continue
        pts.append(mid)
        vals.append((cs[b] - cs[a]) / (b - a))
    vals = np.asarray(vals)
    if len(vals) >= 3:
        stacked = np.vstack([np.r_[vals[0], vals[:-1]], vals, np.r_[vals[1:], vals[-1]]])
        vals = np.median(stacked, axis=0)
    rt = np.concatenate([np.asarray(pts, float), run.fx_up_zero_index])
    rv = np.concatenate([vals, run.fx_up_zero_n])
    ok = np.isfinite(rv)
    rt, rv = rt[ok], rv[ok]
    if not len(rt):
        return np.zeros(n)
    del cs
    order = np.argsort(rt)
    rt, rv = rt[order], rv[order]
    out = np.empty(n)
    for a in range(0, n, _INTERP_CHUNK):   # chunks: no grid-long index temporaries
        k = np.arange(a, min(a + _INTERP_CHUNK, n), dtype=np.float64)
        out[a:a + len(k)] = np.interp(k, rt, rv)
    return out


def wheel_down_mask(run: SyncedRun, cfg: Config) -> np.ndarray:
    """Where the wheel is down: Fz above ``wheel_down_fraction`` of the loaded level."""
    level = wheel_down_level(run.fz_n, cfg)
    if not np.isfinite(level):
        return np.zeros(len(run), bool)
    return run.fz_n > cfg.wheel_down_fraction * level


def recorded_mask(run: SyncedRun, cfg: Config) -> np.ndarray:
    """Grid samples inside the recording of every log the checks read.

    The grid spans ``adcs.log``; ``counters.log`` and ``tacho.log`` start a few
    milliseconds later and end earlier (their own sample periods, a truncated last
    line).  Outside a log's own record ``sync`` leaves the speeds NaN and marks ``gap``:
    that is the start or the end of the recording, not a gap in it.  Everything between
    the edges is recorded, gaps included.  An excursion running into an edge is cut
    there (``incomplete``).  (The speeds next to the edges are the Savitzky-Golay fit
    over the counter's own record, :func:`trispec.pipeline.sync.counter_speed`: no
    held counts beyond the last stamp.)
    """
    n = len(run)
    missing = run.gap | ~np.isfinite(run.v_train_ms) | ~np.isfinite(run.v_wheel_ms)
    have = np.flatnonzero(~missing)
    inside = np.zeros(n, bool)
    if len(have):
        inside[have[0]:have[-1] + 1] = True
    return inside


#: Margins of the pairing gap (:func:`_crossing_gap`): the time a straight flank needs
#: from ``+h`` to ``-h`` times this factor ...
PAIR_GAP_FACTOR = 1.5
#: ... plus this [s] (the threshold crossings of a noisy slip flicker by a few ms).
PAIR_GAP_MARGIN_S = 0.1
#: The pairing gap when no flank of the two excursions has a measurable rate [s]
#: (the rule before the gap was derived from the data; 2 h step_s / A at A = 2 h,
#: step_s = 2 s, the longest crossing of the programmes of format part C).
PAIR_GAP_FALLBACK_S = 2.0
#: ... and never less than this share of the shorter of the two excursions (their time
#: above the threshold, ~2 steps): a programme whose ramps are not straight (an S-curve
#: or exponential ramp, as a jerk-limited drive runs them) lingers near zero, and its
#: crossing takes ~0.4 step (an S-curve) to ~0.7 step (an exponential ramp e^3x) against
#: 2 h / r from the rate in the middle of the flank (a recorder written from the
#: contract alone lost every cycle of such runs, each split into two "incomplete"
#: halves).  Two excursions of different cycles are >= 4 steps apart
#: (:func:`_crossing_gap`), over 2.5 times this.
PAIR_GAP_SHARE = 0.75
#: The flank zeros of the two excursions of one crossing coincide within this [s], or
#: within :data:`PAIR_JOIN_SHARE` of the shorter excursion where that is longer; the
#: zeros of two different cycles are at least two steps (2 s) apart.  (0.5 s before:
#: the line zeros of an S-curve ramp lie ~0.15 step inside each excursion, 0.6 s apart
#: at step_s = 2 s; of an exponential ramp ~0.3 step.)
PAIR_MAX_JOIN_S = 1.0
PAIR_JOIN_SHARE = 0.6


def _crossing_gap(e: _Excursion, nxt: _Excursion, h: float, fs: float) -> float:
    """Longest gap [samples] between a traction excursion ``e`` and a braking ``nxt``
    that can still be one straight run of the slip through zero (the middle of a cycle).

    Within a cycle the slip falls from ``+h`` to ``-h`` on one flank (thesis Fig. 5.18:
    no pause between the traction and the braking half), which takes ``2 h / r`` at the
    flank's rate ``r`` [%/sample].  ``r`` is measured from the data: the least-squares
    rate of the flank between the two excursions (``e.slope_out``, ``nxt.slope_in``; the
    slower one), or, where neither is measurable, of their other flanks (the four steps
    have equal rates).  That is ``2 h step_s / A``: 2 s at ``A = 2 %`` with ``step_s =
    2 s``, 0.1 s at 20 % in 1 s steps, so a fixed constant either loses the small slow
    programmes or pairs across pauses of fast ones.  With :data:`PAIR_GAP_FACTOR` and
    :data:`PAIR_GAP_MARGIN_S` on top.  The traction excursion of one cycle is followed
    by the braking excursion of another only where the two excursions between them are
    missing (a gap in the logs, say); then the braking half of the one, the traction
    half of the other and any pause between the cycles lie in the gap: four steps
    (``4 A / r``) or more, beyond ``1.5 x 2 h / r + 0.1 s`` for every excursion above
    the threshold (``A > h``, one step >= 1 s); and where the flank zeros are known they
    must coincide as well (:func:`_pairs`).
    """
    rates = [r for r in (e.slope_out, nxt.slope_in) if np.isfinite(r) and r > 0]
    if not rates:
        rates = [r for r in (e.slope_in, nxt.slope_out) if np.isfinite(r) and r > 0]
    if not rates:
        return PAIR_GAP_FALLBACK_S * fs
    return max(PAIR_GAP_FACTOR * 2 * h / min(rates) + PAIR_GAP_MARGIN_S * fs,
               PAIR_GAP_SHARE * min(e.b - e.a, nxt.b - nxt.a))


def middle_zero(p, q) -> float:
    """The zero crossing in the middle of a cycle [fractional sample index]: the mean
    of the traction excursion's falling-flank zero and the braking excursion's rising
    one, each from its flank line.

    On a straight flank the two lines are one and their zeros agree (the mean halves
    their noise).  On a flank that bends towards zero (an S-curve or exponential ramp)
    each line zero lies inside its own excursion, ~0.15 step away from the crossing on
    either side, and only their mean is the zero-slip point where the Fx zero is read
    (:func:`fx_zero_drift`) and the traction half ends.  Either one alone where the
    other is unknown; NaN where neither is known.
    """
    z = [x for x in ((p.zero_out if p is not None else np.nan),
                     (q.zero_in if q is not None else np.nan)) if np.isfinite(x)]
    return float(np.mean(z)) if z else np.nan


def _pairs(exc, fs, h=1.0):
    """Pair excursions into cycles: (positive, negative), either may be None.

    A traction excursion pairs with the braking excursion right after it when the gap
    between them is one zero crossing (:func:`_crossing_gap`, from the flank rates and
    the excursions' lengths) and, where both flank zeros are known, the two zeros
    coincide within :data:`PAIR_MAX_JOIN_S` (or :data:`PAIR_JOIN_SHARE` of the shorter
    excursion): they lie on one flank; the zeros of two different cycles are at least
    two steps, 2 s, apart.
    """
    pairs = []
    i = 0
    max_join = PAIR_MAX_JOIN_S * fs
    while i < len(exc):  # loop over excursions (two per cycle), not samples
        e = exc[i]
        nxt = exc[i + 1] if i + 1 < len(exc) else None
        if e.sign > 0:
            join = (max(max_join, PAIR_JOIN_SHARE * min(e.b - e.a, nxt.b - nxt.a))
                    if nxt is not None else max_join)
            if (nxt is not None and nxt.sign < 0 and nxt.a - e.b < _crossing_gap(e, nxt, h, fs)
                    and (not np.isfinite(e.zero_out) or not np.isfinite(nxt.zero_in)
                         or abs(nxt.zero_in - e.zero_out) < join)):
                pairs.append((e, nxt))
                i += 2
                continue
            pairs.append((e, None))
        else:
            pairs.append((None, e))
        i += 1
    return pairs


@dataclasses.dataclass
class CycleCut:
    """What :func:`cut_cycles` found in a run (the run itself is left as it was).

    Attributes
    ----------
    cycles : list of Cycle
        The detected cycles, checked, in time order.
    fx_zero_n : ndarray
        The Fx amplifier zero on the run's grid [N] (:func:`fx_zero_drift`).
    wheel_down : ndarray of bool
        The wheel-down mask on the run's grid (:func:`wheel_down_mask`).
    """

    cycles: list
    fx_zero_n: np.ndarray
    wheel_down: np.ndarray
    notes: list = dataclasses.field(default_factory=list)


def cut_cycles(run: SyncedRun, cfg: Config) -> CycleCut:
    """Detect, correct and check the measuring cycles of a synchronised run."""
    fs = cfg.fs_hz
    n = len(run)
    info = {}
    exc = find_excursions(run.slip_pct, cfg, run.v_wheel_ms - run.v_train_ms, info,
                          run.v_train_ms)
    cut_notes = []
    if info.get("flank_variable") == "slip":
        v = info["flank_votes"]
        cut_notes.append("cycle flanks fitted in slip, not in v_wheel - v_train: "
                         f"{v['slip']} flanks are straighter in slip, {v['dv']} in dv "
                         "(a programme linear in slip)")
    wheel_down = wheel_down_mask(run, cfg)
    recorded = recorded_mask(run, cfg)

    pairs = _pairs(exc, fs, cfg.slip_hysteresis_pct)
    fx_zero = fx_zero_drift(run, pairs, wheel_down, cfg)
    fx = run.fx_n

    # durations of complete halves -> run median (the programme's 2 x step_s)
    halves = []
    for p, q in pairs:
        if p and q and not (p.cut_in or q.cut_out):
            halves += [p.zero_out - p.zero_in, q.zero_out - q.zero_in]
    median_half = float(np.median(halves)) if halves else np.nan

    cycles = []
    seq = 0
    for p, q in pairs:  # loop over cycles
        start = p.zero_in if p else np.nan
        middle = middle_zero(p, q) if p else (q.zero_in if q else np.nan)
        stop = q.zero_out if q else np.nan
        lo = int(np.floor(start)) if np.isfinite(start) else (p.a if p else q.a)
        hi = int(np.ceil(stop)) if np.isfinite(stop) else (q.b if q else p.b)
        lo, hi = max(lo, 0), min(hi, n - 1)
        if hi <= lo or not wheel_down[lo:hi + 1].any():
            continue  # wheel up during the whole cycle: not a measurement
        seq += 1
        reasons = []
        incomplete = (p is None or q is None or p.cut_in or (q.cut_out if q else True)
                      or not (np.isfinite(start) and np.isfinite(stop)))
        if incomplete:
            reasons.append("incomplete")
        sl = slice(lo, hi + 1)
        # every check reads only the recorded part of the cycle (``recorded``): the
        # samples beyond the start or end of the record are what makes it incomplete
        rec = recorded[sl]
        vt = run.v_train_ms[sl]
        vt_ok = np.isfinite(vt)
        # a gap inside the record; a train speed missing there is a gap in tacho.log
        if (run.gap[sl] & rec).any() or (rec & ~vt_ok).any():
            reasons.append("data_gap")
        down = wheel_down[sl] & rec
        if rec.any() and not down[rec].all():
            reasons.append("wheel_lifted")
        # below the minimum speed where the speed is known and the wheel is down, by more
        # than the speed's own noise (speed_tolerance_kmh: a train run at the limit)
        moving = down & vt_ok
        with np.errstate(invalid="ignore"):
            slow = moving & (vt * 3.6 < cfg.min_train_speed_kmh)
        if slow.any():
            v_kmh = vt * 3.6
            tol = speed_tolerance_kmh(v_kmh[moving], cfg.min_train_speed_kmh)
            if (v_kmh[slow] < cfg.min_train_speed_kmh - tol).any():
                reasons.append("too_slow")
        vc = run.v_cor_ms[sl]
        # the cor check where both speeds are known and the train moves (the relative
        # difference is undefined at standstill)
        with np.errstate(invalid="ignore"):
            both = rec & vt_ok & np.isfinite(vc) & (vt > 1.0)
            cor_ok = rec & np.isfinite(vc)
        if rec.any() and cor_ok[rec].mean() > 0.9 and both.any():
            rel = float(np.median(np.abs(vc[both] - vt[both]) / vt[both]))
            if rel > cfg.cor_tolerance:
                reasons.append("speed_unreliable")
        if (run.saturated[sl] & rec).any():
            reasons.append("force_saturated")
        with np.errstate(invalid="ignore", divide="ignore"):
            cof_all = (fx[sl] - fx_zero[sl]) / run.fz_n[sl]
            cof_unf = (run.fx_unfiltered_n[sl] - fx_zero[sl]) / run.fz_n[sl]
        slip_all = run.slip_pct[sl].astype(np.float64)   # float32 on the grid
        slip_rec = np.where(rec, slip_all, np.nan)  # what the checks read
        if p is not None:
            mid_i = int(round(middle)) if np.isfinite(middle) else p.b
            mid_i = min(max(mid_i, lo), hi)
            n_tr = mid_i - lo
        else:
            n_tr = 0
        slip_max = (float(np.nanmax(slip_rec[:n_tr]))
                    if n_tr > 0 and np.isfinite(slip_rec[:n_tr]).any() else np.nan)
        if np.isfinite(slip_max) and run.slip_peak_pct is not None:
            # the largest slip from the short-window speed (Config.peak_speed_window_s)
            peak = np.where(rec[:n_tr], run.slip_peak_pct[sl][:n_tr], np.nan)
            if np.isfinite(peak).any():
                slip_max = max(slip_max, float(np.nanmax(peak)))
        # the amplitude is known only when the record holds the whole traction rise and
        # fall: an excursion cut by the record's start or end is incomplete, not small
        # below the minimum by more than the measurement error of the peak
        # (SLIP_MAX_TOLERANCE, Config.min_slip_max_pct): a programme run at the minimum
        if (p is not None and not (p.cut_in or p.cut_out) and np.isfinite(slip_max)
                and slip_max < (1.0 - SLIP_MAX_TOLERANCE) * cfg.min_slip_max_pct):
            reasons.append("slip_too_small")
        if not incomplete and np.isfinite(median_half):
            d1, d2 = p.zero_out - p.zero_in, q.zero_out - q.zero_in
            tol = cfg.half_duration_tolerance * median_half
            if abs(d1 - median_half) > tol or abs(d2 - median_half) > tol:
                reasons.append("not_monotonic")
        # each half stays on its side of zero (beyond a fifth of its amplitude the
        # other sign is another step of the programme: a misplaced flank zero)
        if np.isfinite(slip_max) and n_tr > 0 and np.nanmin(slip_rec[:n_tr]) < -0.2 * slip_max:
            reasons.append("not_monotonic")
        brake = slip_rec[n_tr:]
        if brake.size and np.isfinite(brake).any():
            b_min = float(np.nanmin(brake))
            if b_min < 0 and np.nanmax(brake) > -0.2 * b_min:
                reasons.append("not_monotonic")
        cof_half = np.nan
        if n_tr > 0 and np.isfinite(slip_max):
            pk = int(np.nanargmax(slip_rec[:n_tr]))
            # the branch fits use the unfiltered COF: a least-squares line over the band
            # averages the vibration noise without the filter's smearing along slip
            s_tr, f_tr = slip_rec[:n_tr], cof_unf[:n_tr]
            vals = [_branch_value(s_tr[:pk + 1], f_tr[:pk + 1], slip_max / 2,
                                  cfg.half_slip_band_pct),
                    _branch_value(s_tr[pk:], f_tr[pk:], slip_max / 2, cfg.half_slip_band_pct)]
            vals = [v for v in vals if np.isfinite(v)]
            cof_half = float(np.mean(vals)) if vals else np.nan
        # no classifier value, no valid curve (a cut cycle is incomplete already)
        if not np.isfinite(cof_half) and "incomplete" not in reasons:
            reasons.append("half_slip_unmeasured")
        reasons = [r for r in REASON_ORDER if r in reasons]
        row = _row(run, cfg, seq, lo, hi, start, stop, slip_max, cof_half, reasons,
                   fx_zero, median_half)
        cycles.append(Cycle(seq, start, middle, stop, reasons, slip_all, cof_all, n_tr, row))
    # a cycle starts after the one before it has ended: where two overlap (by more
    # than 50 ms) one of their zero-slip points is misplaced, and which one the data
    # do not say, so both are not_monotonic
    def end(c):
        if np.isfinite(c.stop):
            return c.stop
        return c.start + len(c.slip_pct) - 1 if np.isfinite(c.start) else np.nan

    def flag(c):
        if "not_monotonic" not in c.reasons:
            c.reasons[:] = [r for r in REASON_ORDER if r in c.reasons or r == "not_monotonic"]
            c.row["valid"] = False
            c.row["reject_reason"] = ";".join(c.reasons)

    _add_wgs84([c.row for c in cycles])
    for k, b in enumerate(cycles):          # the three cycles before each (a 6 s cycle
        if not np.isfinite(b.start):        # cannot reach further back)
            continue
        for a in cycles[max(0, k - 3):k]:
            if b.start < end(a) - 0.05 * fs:
                flag(a)
                flag(b)
    return CycleCut(cycles, fx_zero, wheel_down, cut_notes)




def _add_wgs84(rows: list) -> None:
    """``lat``/``lon`` of the rows from their RD position: one pyproj call for the run."""
    have = [r for r in rows if np.isfinite(r["rd_x_m"])]
    if not have:
        return
    lat, lon = rd_to_wgs84(np.array([r["rd_x_m"] for r in have]),
                           np.array([r["rd_y_m"] for r in have]))
    for r, la, lo in zip(have, lat.tolist(), lon.tolist(), strict=True):  # per cycle
        r["lat"], r["lon"] = float(la), float(lo)


def _iso(ns: int) -> str:
    return np.datetime64(int(ns), "ns").astype("datetime64[us]").astype(str) + "Z"


def _row(run: SyncedRun, cfg, seq, lo, hi, start, stop, slip_max, cof_half, reasons, fx_zero,
         median_half) -> dict:
    t_start = start if np.isfinite(start) else lo
    t_stop = stop if np.isfinite(stop) else hi
    u0, u1 = int(run.utc_ns(t_start)), int(run.utc_ns(t_stop))
    i0 = int(np.clip(round(t_start), 0, len(run) - 1))
    i1 = int(np.clip(round(t_stop), 0, len(run) - 1))
    d0, d1 = run.distance_m[i0], run.distance_m[i1]
    x, y, src = run.position.at(d0)
    lat = lon = np.array([np.nan])   # from RD by _add_wgs84, for all cycles at once
    row = {
        "curve_id": f"{run.spec.night}/{run.spec.run}/{seq:04d}",
        "night": run.spec.night,
        "run": run.spec.run,
        "seq": seq,
        "start_utc": _iso(u0),
        "stop_utc": _iso(u1),
        "duration_s": (u1 - u0) * 1e-9,
        "lat": float(lat[0]),
        "lon": float(lon[0]),
        "rd_x_m": float(x[0]),
        "rd_y_m": float(y[0]),
        "position_source": POSITION_SOURCES[int(src[0])],
        "distance_m": float(d1 - d0),
        "odometer_m": float(d0),
        "train_speed_kmh": float(run.v_train_ms[i0] * 3.6),
        "train_speed_min_kmh": float(np.nanmin(run.v_train_ms[i0:i1 + 1]) * 3.6)
        if np.isfinite(run.v_train_ms[i0:i1 + 1]).any() else np.nan,
        "normal_force_n": float(np.nanmedian(run.fz_n[i0:i1 + 1])),
        "fx_zero_n": float(fx_zero[i0]),
        "slip_max_pct": slip_max,
        "slip_min_pct": float(np.nanmin(run.slip_pct[i0:i1 + 1]))
        if np.isfinite(run.slip_pct[i0:i1 + 1]).any() else np.nan,
        "cof_half_slip": cof_half,
        "friction_class": str(classify_cof([cof_half], cfg.classes.low, cfg.classes.high)[0]),
        "valid": not reasons,
        "reject_reason": ";".join(reasons),
    }
    for cam in (1, 2, 3):
        first = last = None
        if cam in run.frames:
            tf, fr = run.frames[cam]
            a = np.searchsorted(tf, u0, side="left")
            b = np.searchsorted(tf, u1, side="right")
            if b > a:
                first, last = int(fr[a]), int(fr[b - 1])
        row[f"frame{cam}_start"] = first
        row[f"frame{cam}_stop"] = last
    return row
