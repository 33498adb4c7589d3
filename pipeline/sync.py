"""Synchronisation of the logs of one run by UTC (thesis 5.4.6), and calibration.

The common time base
--------------------
Every signal of a run is put on one uniform grid: ``t = t0 + k / fs`` with
``fs = Config.fs_hz`` (1 kHz, the adcs rate) and ``t0`` the first accepted force stamp
(UTC, integer nanoseconds).  Signals are interpolated linearly from their own time
stamps (which also removes jitter and dropped samples); where a log has a gap longer
than ``Config.max_interp_gap_s`` the grid samples inside it are marked in ``gap``.

Plausibility (issue 16)
-----------------------
Before anything else, each log drops the stamps outside 1990..2099 and outside its
bulk (the largest group of sorted stamps without a step longer than
``Config.max_stamp_outlier_s``, 600 s: one stamp a day off would otherwise make a grid
of gigabytes), each drop a note with its line numbers; a run whose force stamps still
span more than ``Config.max_run_s`` (12 h) fails with a message naming ``adcs.log``.
Force samples beyond ``Config.max_abs_voltage_v`` (10.5 V; the amplifier stops at
10 V) are refused with a note; GPS fixes outside the RD area of the Netherlands, or
more than ``Config.gps_outlier_m`` from the running median of their neighbours, are
dropped with a note, and a log whose fixes mostly lie outside the area (degrees in the
RD columns?) gives no positions and says so.  A real gap of more than 10 minutes inside
one run would lose its smaller part (with a note): split such a recording into runs.

Clean-up of the stamps (format part C)
--------------------------------------
Rows are sorted by time (stable); of rows with the same stamp the first is kept;
the number of reversed and duplicated stamps is recorded in ``SyncedRun.notes``.
The counter and tacho logs, whose counts are differentiated into speeds, then get
the time base their recorder needs, decided from the data
(:func:`decide_time_base`): a steady clock with wrong stamps (read late, written to
the millisecond; allowed: 1 to 6 fractional digits) is regularised
(:func:`regularise_stamps`: within each stretch of steady sampling a smoothed mean over
5 s of the deviation from a steady clock replaces the jitter and rounding of each
stamp, moved to the lower edge where the errors are one-sided late reads), while
exact stamps of irregularly timed samples are used as written.  Both are tried per
log and per steady stretch; the one under which the pulse count is smoothest on its
stamps wins.  ``Config.stamp_window_s`` overrides the choice.  A
millisecond of stamp error on a 5 ms counter period, differentiated as written, is
several per cent of speed noise and, through the zero-slip points and the Fx zero,
0.1 of COF; regularising exact stamps of irregular samples moves each count by its
sample's timing error, and neighbouring cycles overlap.  The force log keeps its
stamps: COF is a ratio within one line, and a millisecond of force timing moves a
point of a 6 s cycle by 0.01 % slip.

Speeds
------
Counters are unsigned 32-bit and wrap: the count is unwrapped with modular
differences.  A glitch (one absurd value) is a sample whose modular step from its
predecessor implies more than ``Config.max_train_speed_kmh`` while the step over it
is plausible: such samples are dropped before unwrapping.  The unwrapped count is
interpolated onto the grid and differentiated with a Savitzky-Golay filter
(``speed_window_s``, ``speed_polyorder``): speed = derivative x metres per pulse.

Forces
------
Spikes (single samples far from the running median, see ``despike_*``) are replaced
by the running median, then ``F = gain x V``.  Fz's zero is re-estimated from the
wheel-up stretches (median Fz while the wheel is up, interpolated in time between
them): the charge amplifier is reset with the wheel up at START.  The Fx zero drift is
corrected later from the zero-slip points of each cycle (``trispec.pipeline.cycles``).
Then a Savitzky-Golay filter (``force_window_s``, ``force_polyorder``).

Position
--------
RD coordinates (EPSG:28992) of the samples with a fix are smoothed and expressed as a
function of the distance travelled (train pulses, :func:`_train_from_tacho`); GPS gaps
are bridged along that distance by a cubic
Hermite curve through the positions and headings on both sides (it follows a track
curve of constant radius closely, unlike a chord); before the first and after the
last fix positions are extrapolated along the heading for at most
``Config.gps_bridge_max_m / 2``.  WGS84 comes from pyproj.
"""

from __future__ import annotations

import dataclasses
import warnings
from functools import lru_cache

import numpy as np
from scipy.ndimage import median_filter
from scipy.signal import oaconvolve, savgol_coeffs, savgol_filter

from ..ingest.calibration import Calibration
from ..ingest.campaign import RunSpec
from .clockjump import clock_step_warnings, refuse_clock_jumps
from ..ingest.readers import LogError, LogTable
from .config import Config

_WRAP = 1 << 32

#: Window of the regularised candidate when ``Config.stamp_window_s`` is ``'auto'`` [s].
_AUTO_WINDOW_S = 5.0

#: Position source codes of ``SyncedRun.position_source``.
POSITION_SOURCES = {0: "none", 1: "gps", 2: "dgps", 3: "odometer", 4: "extrapolated"}


@dataclasses.dataclass
class Position:
    """Track position as a function of the odometer distance.

    Attributes
    ----------
    distance_m : ndarray
        Odometer distance of the knots, increasing [m].
    rd_x_m, rd_y_m : ndarray
        RD coordinates at the knots [m].
    source : ndarray of int8
        ``POSITION_SOURCES`` code at the knots.
    """

    distance_m: np.ndarray
    rd_x_m: np.ndarray
    rd_y_m: np.ndarray
    source: np.ndarray

    def at(self, distance_m) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """RD x, y and source code at odometer distances (NaN/0 where unknown)."""
        d = np.atleast_1d(np.asarray(distance_m, dtype=float))
        if len(self.distance_m) < 2:
            nan = np.full(d.shape, np.nan)
            return nan, nan.copy(), np.zeros(d.shape, np.int8)
        x = np.interp(d, self.distance_m, self.rd_x_m, left=np.nan, right=np.nan)
        y = np.interp(d, self.distance_m, self.rd_y_m, left=np.nan, right=np.nan)
        i = np.clip(np.searchsorted(self.distance_m, d), 0, len(self.source) - 1)
        src = np.where(np.isnan(x), 0, self.source[i]).astype(np.int8)
        return x, y, src


@dataclasses.dataclass
class SyncedRun:
    """All signals of one run on the common time base (SI units).

    The grid signals are float32 (forces, speeds, slip: seven significant digits, far
    below their noise; half the memory of a long run), the distance float64 (0.01 m at
    100 km needs it).  Sums over them are taken in float64.

    Attributes
    ----------
    spec : RunSpec
    t0_ns : int
        UTC of grid sample 0 [ns since epoch].
    fs_hz : float
        Grid rate [Hz].
    fx_n, fy_n, fz_n : ndarray
        Calibrated, despiked, Savitzky-Golay filtered forces [N]; Fz zero-corrected.
        Fx still carries the amplifier's zero drift (removed per cycle).
    fx_unfiltered_n : ndarray
        Calibrated, despiked Fx before the Savitzky-Golay filter [N] (noise checks).
    saturated : ndarray of bool
        A force channel at the amplifier limit.
    gap : ndarray of bool
        Inside a force or counter gap longer than ``max_interp_gap_s``.
    v_train_ms, v_wheel_ms, v_cor_ms : ndarray
        Train speed (tacho), measuring-wheel peripheral speed, cor sensor speed [m/s]
        (``v_cor_ms`` all NaN when the cor channel is unusable).
    slip_pct : ndarray
        ``100 (v_wheel - v_train) / v_train`` [%], NaN where the train is below 1 m/s.
    distance_m : ndarray
        Odometer distance since START [m].
    position : Position
        Position as a function of the odometer distance.
    frames : dict
        Camera number -> (utc_ns, frame number) arrays, sorted, from ``N.log``.
    notes : list of str
        What was cleaned up (duplicated/reversed stamps, glitches, gaps).
    fx_up_zero_index, fx_up_zero_n : ndarray
        Grid positions (centres) of the wheel-up stretches and the mean Fx there [N]:
        zero references of Fx besides the zero-slip points.
    slip_peak_pct : ndarray
        Slip as ``slip_pct`` with the measuring-wheel speed differentiated over the
        short ``Config.peak_speed_window_s`` [%]: the largest slip of a cycle is read
        from it (the long window rounds the corner of the slip programme, see
        ``Config.peak_speed_window_s``).
    time_base : dict of str to TimeBase
        How the sample times of ``counters.log`` and ``tacho.log`` were decided
        (:func:`decide_time_base`), with the evidence.
    """

    spec: RunSpec
    t0_ns: int
    fs_hz: float
    fx_n: np.ndarray
    fy_n: np.ndarray
    fz_n: np.ndarray
    fx_unfiltered_n: np.ndarray
    saturated: np.ndarray
    gap: np.ndarray
    v_train_ms: np.ndarray
    v_wheel_ms: np.ndarray
    v_cor_ms: np.ndarray
    slip_pct: np.ndarray
    distance_m: np.ndarray
    position: Position
    frames: dict
    notes: list
    fx_up_zero_index: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(0))
    fx_up_zero_n: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(0))
    time_base: dict = dataclasses.field(default_factory=dict)
    slip_peak_pct: np.ndarray | None = None
    warnings: list = dataclasses.field(default_factory=list)

    def __len__(self) -> int:
        return len(self.fx_n)

    def utc_ns(self, index) -> np.ndarray:
        """UTC [ns] of grid indices (may be fractional)."""
        return self.t0_ns + np.round(np.asarray(index, dtype=float) * 1e9 / self.fs_hz).astype(
            np.int64)


def clean_stamps(table: LogTable, notes: list) -> tuple[np.ndarray, np.ndarray]:
    """Sorted unique-stamp order of a log: returns (index array, utc_ns sorted)."""
    t = table.utc_ns
    name = table.path.name
    if len(t) == 0:
        return np.zeros(0, np.int64), t
    n_rev = int(np.count_nonzero(np.diff(t) < 0))
    order = np.argsort(t, kind="stable")
    ts = t[order]
    first = np.concatenate([[True], np.diff(ts) > 0])
    n_dup = int(len(ts) - first.sum())
    if n_rev:
        notes.append(f"{name}: {n_rev} reversed time stamps re-sorted")
    if n_dup:
        notes.append(f"{name}: {n_dup} duplicated time stamps dropped (first kept)")
    return order[first], ts[first]


def regularise_stamps(t_ns: np.ndarray, window_s: float, notes: list | None = None,
                      name: str = "", stretches: tuple | None = None,
                      edge: str = "both", clock: tuple | None = None) -> np.ndarray:
    """Sample times of a log sampled at a steady rate, from jittery or coarse stamps.

    The loggers sample on a steady clock but the stamps carry jitter and may be
    written to a coarse resolution (the format allows 1 to 6 fractional digits: a
    200 Hz counter stamped to the millisecond is off by up to 20 % of its period).
    Differentiating counts over such stamps turns the stamp error into speed noise,
    and at 80 km/h 0.3 % of train speed is a 0.3 % slip error.  So, within each
    stretch of steady sampling (:func:`_steady_stretches`: split where the offset
    from a steady clock changes for good, a reset, a pause over 1 s), the stamps are
    replaced by ``t_0 + k P + <r>``: ``k`` the sample's index on the clock with lost
    lines counted (:func:`sample_index`), ``P`` the stretch's least-squares
    period, ``r = t - (t_0 + k P)`` the residual, ``<r>`` its mean over ``window_s``
    (two moving means of half of it; fewer samples at the stretch's ends), moved to
    the lower edge of the residuals where they are one-sided late reads
    (:func:`_late_read_offset`).  A slow drift of the logger clock against UTC stays
    in ``<r>``; jitter and rounding average out.  Stretches shorter than 8 samples
    keep their stamps.

    Parameters
    ----------
    t_ns : ndarray of int64
        Sorted, unique stamps [ns].
    window_s : float
        Length of the moving mean [s]; 0 returns the stamps unchanged.
    stretches : tuple of ndarray, optional
        ``(starts, ends)`` of :func:`_steady_stretches` when the caller has them.
    edge : {'both', 'skew'}
        Which late-read rules of :func:`_late_read_offset` apply (``skew``: only the
        skewed one; :func:`decide_time_base` applies the spread rule after its
        decision, which compares the stamps as written with these).
    clock : (float, ndarray), optional
        ``(steady_period_ns(t), sample_index(t, period))`` when the caller has them.

    Returns
    -------
    ndarray of int64
        The regularised stamps, still sorted and unique.
    """
    t = np.asarray(t_ns, dtype=np.int64)
    if len(t) < 8 or window_s <= 0:
        return t
    period, kidx = clock if clock is not None else (steady_period_ns(t), None)
    if not period > 0:
        return t
    if kidx is None:
        kidx = sample_index(t, period)
    starts, ends = _steady_stretches(t, period, kidx) if stretches is None else stretches
    seg = np.repeat(np.arange(len(starts)), ends - starts)
    j = np.arange(len(t)) - starts[seg]                      # index within the stretch
    k = kidx - kidx[starts][seg]                  # its periods (lost lines counted)
    n = (ends - starts)[seg]
    # the stretch's period by least squares over all its stamps: anchored on its two
    # end stamps (as before), a late end stamp tilted the whole stretch
    x = (t - t[starts][seg]).astype(np.float64)
    kf = k.astype(np.float64)
    cnt = (ends - starts).astype(np.float64)
    sk, sx = np.bincount(seg, kf), np.bincount(seg, x)
    skk, skx = np.bincount(seg, kf * kf), np.bincount(seg, kf * x)
    var = skk - sk * sk / cnt
    with np.errstate(invalid="ignore", divide="ignore"):
        p_ls = (skx - sk * sx / cnt) / var
    p_end = (t[ends - 1] - t[starts]) / np.maximum(ends - starts - 1, 1)
    p_seg = np.where((var > 0) & np.isfinite(p_ls), p_ls, p_end)
    del x, kf
    ideal = t[starts][seg] + np.rint(k * p_seg[seg]).astype(np.int64)
    r = (t - ideal).astype(np.float64)
    # <r>: the moving mean over window_s applied as two moving means over half of it
    # each (a triangular weight over the same span): a single boxcar jumps each time a
    # stamp far off (a late read) enters or leaves it, and the speed differentiates
    # those jumps (0.1 % slip of noise for reads ~1 ms late on average)
    half = max(int(round(window_s * 1e9 / period / 4)), 1)
    lo = np.maximum(j - half, 0) + starts[seg]
    hi = np.minimum(j + half, n - 1) + starts[seg]
    span = (hi - lo + 1).astype(np.float64)
    mean_r = r
    for _ in range(2):
        c = np.concatenate([[0.0], np.cumsum(mean_r)])
        mean_r = (c[hi + 1] - c[lo]) / span
    del c, span
    out = ideal + np.rint(mean_r).astype(np.int64)
    short = (n < 8)
    out[short] = t[short]
    out[~short] += _late_read_offset(t, out, ~short, period, edge)
    # never reorder: where a regularised stamp meets or passes its neighbour (at a
    # stretch boundary, next to a raw stamp), both keep their stamps as written
    out = _keep_order(out, t)
    if notes is not None and name:
        err = np.abs(out - t)
        notes.append(f"{name}: stamps regularised over {len(starts)} steady stretch(es), "
                     f"median change {np.median(err) / 1e3:.0f} us")
    return out


#: Skewness of the stamps about the steady clock above which the stamp errors are taken
#: as late reads (one-sided, see :func:`_late_read_offset`): exponential delays give
#: about 2 (1.5 capped at a few means), rounding and symmetric jitter 0.
_LATE_SKEW = 1.0


#: Spread of the stamp deviations, in stamp resolutions, beyond which they are not the
#: printing's rounding but delays (:func:`_late_read_offset`).
_LATE_SPREAD = 3.0


def _late_read_offset(t: np.ndarray, steady: np.ndarray, use: np.ndarray,
                      period_ns: float = 0.0, rules: str = "both") -> int:
    """Shift [ns] that puts a steady clock fitted to late-read stamps at the true times.

    The moving mean of :func:`regularise_stamps` places the samples at their stamps'
    mean error.  That is right for rounding and symmetric jitter, but a logger that
    reads its clock late (format part C) stamps every sample after it was taken: its
    errors are one-sided, and the mean puts the whole log late by the mean delay (an
    independently written recorder: 0.8 ms on the wheel counter, which moved each
    zero-slip point and so the Fx zero by up to 10 N, +0.01 in COF on steep curves).
    Where the stamps about the steady clock are clearly skewed to late (moment
    skewness above :data:`_LATE_SKEW`, of the deviations clipped to +-5 ms (or one period) so that a
    stamp glitch does not decide; a quantile skewness is no good here, since the two
    values of millisecond stamps make it +-1), the clock is moved to their lower edge,
    the 2nd percentile (the reads that came on time; biased by 2 % of the mean delay
    for exponential delays).

    Uniform delays are not skewed: reads up to 60 % of a period late (a slow counter
    log, 40-100 Hz) left the log late by their mean, 3-8 ms, +0.004 to +0.011 in COF
    (a third recorder written from the contract alone).  A stamp cannot come before the
    sample it stamps, so apart from its printing (1 to 6 fraction digits: rounding or
    truncation) its error is one-sided: where the spread of the deviations (2nd to 98th
    percentile) exceeds :data:`_LATE_SPREAD` stamp resolutions, it is not the printing,
    and the lower edge is taken too.  For symmetric jitter of standard deviation
    ``sigma`` that costs ``2 sigma`` (0.2 ms for the simulator's 92 us); millisecond
    stamps, whose deviations span one resolution, keep their mean (the rounding's
    centre).  Otherwise 0.  ``rules``: ``both``, ``skew`` or ``spread`` (which of the
    two rules may move the clock).
    """
    u = (t[use] - steady[use]).astype(np.float64)
    if u.size < 200:
        return 0
    # clipped to +-5 ms or one period, if longer (reads up to 60 % of a 25 ms period
    # late span 15 ms)
    clip = max(5e6, float(period_ns)) if np.isfinite(period_ns) else 5e6
    u = np.clip(u, -clip, clip)
    c = u - u.mean()
    m2 = float(np.mean(c * c))
    if not m2 > 0:
        return 0
    lo, hi = np.percentile(u, [2, 98])
    skewed = rules != "spread" and float(np.mean(c * c * c)) / m2 ** 1.5 > _LATE_SKEW
    wide = rules != "skew" and (hi - lo) > _LATE_SPREAD * stamp_resolution_ns(t[use])
    if not (skewed or wide):
        return 0
    return int(np.rint(lo))


#: Stamp resolutions recognised, coarse to fine [ns] (the format: 1 to 6 fraction digits).
_RESOLUTIONS_NS = (1_000_000_000, 100_000_000, 10_000_000, 1_000_000, 100_000, 10_000, 1_000)

#: A stretch or log is regularised when its timing residual with regularised stamps is
#: below this fraction of the residual with the stamps as written.
_REGULARISE_GAIN = 0.7

#: Fewest usable samples behind a decision of its own (a stretch with fewer takes the
#: log's decision; a log with fewer keeps its stamps).
_MIN_EVIDENCE = 50

#: Fewest pulses between neighbouring samples for a sample to count as evidence (below,
#: the quantisation of the count, +-1 pulse, hides timing errors).
_MIN_PULSES = 20.0

#: Length of the blocks a steady stretch is cut into for the decision [s]: a logger
#: that changes mid-stretch (a new logger behind the same file) is decided per block.
_DECISION_BLOCK_S = 5.0

#: A sample whose count lies further than this from the line through its neighbours
#: (in time, and at least ``_OUTLIER_MIN_PULSES``), under the time base chosen, has a
#: stamp that is off on its own (a late read among good ones): it is dropped.
_OUTLIER_MIN_S = 100e-6
_OUTLIER_FACTOR = 8.0
_OUTLIER_MIN_PULSES = 3.0


@dataclasses.dataclass
class TimeBase:
    """How the sample times of one log were decided, with the evidence.

    Attributes
    ----------
    log : str
        File name, e.g. ``counters.log``.
    method : {'as_written', 'regularised', 'mixed'}
        The stamps used as written, replaced by a steady clock
        (:func:`regularise_stamps`) in every steady stretch, or in some of them.
    decided_by : {'data', 'override', 'no_evidence', 'coarse_stamps', 'not_differentiated'}
        How the method was chosen: from the timing residuals, from a numeric
        ``Config.stamp_window_s``, kept as written for want of evidence (train standing,
        too few samples), regularised for want of evidence because the stamps are
        coarse (0.1 ms or coarser, varying steps, each within 1.5 resolutions of a
        steady clock), or as written by design (logs not differentiated).
    resolution_us : float
        Coarsest of 1 s ... 1 us that divides every stamp [us] (1000: millisecond stamps).
    median_interval_ms : float
        Median step between stamps [ms].
    jitter_us : float
        Robust standard deviation (1.4826 MAD) of the steps about their median [us].
    residual_raw_us, residual_regularised_us : float
        Robust size (1.4826 x median absolute) of the timing residual of the pulse count
        under each time base [us]: how far each count lies, in time, from the line
        through its two neighbours.  Quantisation floor a few us at speed; NaN without
        evidence.
    units : int
        Decision units of the log (steady stretches, cut into blocks of 5 s);
        ``units_regularised`` of them regularised.
    n_evidence : int
        Residuals that carried evidence (samples moving fast enough, times the number
        of counters of the log).
    n_outliers : int
        Samples dropped because their count contradicted their stamp under the time
        base chosen (:func:`_stamp_outliers`).
    n_samples, n_shared_stamps : int
        Lines of the log with a stamp, and how many of them repeated the stamp of
        another line (dropped by :func:`clean_stamps`).
    """

    log: str
    method: str
    decided_by: str
    resolution_us: float
    median_interval_ms: float
    jitter_us: float
    residual_raw_us: float = np.nan
    residual_regularised_us: float = np.nan
    units: int = 0
    units_regularised: int = 0
    n_evidence: int = 0
    n_outliers: int = 0
    n_samples: int = 0
    n_shared_stamps: int = 0

    def as_dict(self) -> dict:
        """Plain dictionary (JSON-ready, rounded)."""
        d = dataclasses.asdict(self)
        for k, v in d.items():
            if isinstance(v, float):
                d[k] = None if not np.isfinite(v) else round(v, 3)
        return d

    @property
    def residual_used_us(self) -> float:
        """Timing residual under the time base chosen [us] (the smaller one if mixed)."""
        if self.method == "as_written":
            return self.residual_raw_us
        if self.method == "regularised":
            return self.residual_regularised_us
        return float(np.fmin(self.residual_raw_us, self.residual_regularised_us))

    def warnings(self) -> list:
        """What about these stamps is unlike any recorder we know (empty if nothing).

        Lines sharing a stamp with different values (over 1 %), or stamps coarser than
        half the step whose steps scatter by the resolution; steps that scatter by more
        than a quarter of the step and twice the resolution while the counts do not
        follow them; counts that stay off their stamps by more than 100 us (and 2 % of
        the step) under the time base used (speeds and slip then carry that error;
        known recorders leave 1-40 us); more than 1 % of the samples dropped as stamp
        outliers.
        """
        out = []
        step_us = self.median_interval_ms * 1e3
        if not np.isfinite(step_us) or step_us <= 0:
            return out
        shared = self.n_shared_stamps / max(self.n_samples, 1)
        if shared > 0.01:
            out.append(f"{self.log}: {100 * shared:.0f} % of the lines repeat the stamp of "
                       "another line with other counts (stamps resolve "
                       f"{self.resolution_us / 1e3:g} ms, median step "
                       f"{self.median_interval_ms:.3f} ms): the stamps are coarser than the "
                       f"sampling and the repeats are dropped; check the logger of {self.log}")
        elif self.resolution_us > 0.5 * step_us and self.jitter_us >= 0.25 * self.resolution_us:
            # steps scatter by the resolution: the rounding of coarse stamps, not a clock
            # ticking on round times (whose steps are all equal)
            out.append(f"{self.log}: stamps resolve only {self.resolution_us / 1e3:g} ms, "
                       f"coarser than half the {self.median_interval_ms:.3f} ms sampling step: "
                       "check the logger of " + self.log)
        r = self.residual_used_us
        fits = np.isfinite(r) and r <= max(100.0, 0.02 * step_us)
        if (self.jitter_us > 0.25 * step_us and self.jitter_us > 2 * self.resolution_us
                and not fits):
            # (a scatter of the order of the resolution is the rounding of the stamps;
            # one the counts follow is irregular sampling with exact stamps: both fine)
            out.append(f"{self.log}: sampling steps scatter by {self.jitter_us:.0f} us about "
                       f"the median {self.median_interval_ms:.3f} ms, unlike a steady logger: "
                       "check the stamps of " + self.log)
        # known recorders leave the quantisation of the count: 1-40 us at speed
        if np.isfinite(r) and not fits:
            better = ""
            if self.decided_by == "override":
                alt = (self.residual_raw_us if self.method == "regularised"
                       else self.residual_regularised_us)
                if np.isfinite(alt) and alt < _REGULARISE_GAIN * r:
                    better = (f" (the other time base leaves {alt:.0f} us: the "
                              "stamp_window_s override contradicts the data)")
            out.append(f"{self.log}: pulse counts stay {r:.0f} us off their stamps under "
                       f"the time base used, {self.method.replace('_', ' ')} by "
                       f"{self.decided_by.replace('_', ' ')} (step "
                       f"{self.median_interval_ms:.3f} ms){better}: speeds and slip carry "
                       "that error; check the stamps of " + self.log)
        if self.n_outliers > 0.01 * max(self.n_samples, 1):
            out.append(f"{self.log}: {self.n_outliers} of {self.n_samples} samples dropped "
                       "because their counts contradict their stamps (stamps off on their "
                       f"own by more than 100 us): check the logger of {self.log}")
        return out

    def summary(self) -> str:
        """One line for ``runs.csv`` (:func:`time_base_summary`)."""
        return time_base_summary(self.as_dict())


def time_base_summary(tb: dict) -> str:
    """One line of ``runs.csv`` from a :meth:`TimeBase.as_dict` (as stored in run records).

    ``counters.log: as_written by data (resolution 1 us, step 5.000 ms, jitter 420 us,
    residual 6/310 us as written/regularised)``.
    """
    def f(key, fmt):
        v = tb.get(key)
        return "-" if v is None else fmt.format(v)
    return (f"{tb.get('log')}: {tb.get('method')} by {tb.get('decided_by')} "
            f"(resolution {f('resolution_us', '{:g}')} us, step "
            f"{f('median_interval_ms', '{:.3f}')} ms, jitter {f('jitter_us', '{:.0f}')} us, "
            f"residual {f('residual_raw_us', '{:.0f}')}/{f('residual_regularised_us', '{:.0f}')}"
            " us as written/regularised)")


def stamp_resolution_ns(t_ns: np.ndarray) -> int:
    """Coarsest of 1 s, 100 ms, ... 1 us that divides every stamp [ns]."""
    t = np.asarray(t_ns, dtype=np.int64)
    for r in _RESOLUTIONS_NS:
        if len(t) and not np.any(t % r):
            return r
    return 1


def steady_period_ns(t_ns: np.ndarray) -> float:
    """The sampling period [ns] of a log, robust to coarse stamps, jitter and drops.

    Two candidates, each the median over the log of a span's duration over its length:
    over 256-sample spans counted in samples (as before: exact without lost lines, but
    2 % long with 2 % of the lines lost), and counted in periods (below: right with lost
    lines).  Stamps coarser than an eighth of the period take the first; otherwise the
    one on which the stamps' phases hold together best (:func:`_block_coherence`).
    The one taken is refined by the drift of the phases (:func:`_phase_refined_period`).
    Single steps alone are no estimate: their median is a whole number of stamp ticks
    (a 240 Hz log stamped to the millisecond gives 4 ms, 4 % off, and the stretches of
    :func:`_steady_stretches` then flickered at every sample), and a mean over all
    steps counts gaps.
    """
    t = np.asarray(t_ns, dtype=np.int64)
    if len(t) < 3:
        return float(np.median(np.diff(t))) if len(t) == 2 else np.nan
    k_max = int(min(256, max(1, (len(t) - 1) // 4)))
    # Each span is counted in periods, not in samples: m = rint(duration / P) by the
    # estimate of the span before (single steps, then 8, 32, 128, 256 samples; each
    # estimate good to well under half a period over the next span), so that lost lines
    # do not stretch the period: with 2 % of the lines dropped every 256-sample span
    # held some, the median span was 2 % long, and the stretches, the regularised
    # stamps and the speeds went wrong with it (late reads with 2-30 % dropped lines,
    # a recorder written from the contract alone).  Without drops m is the span's
    # sample count and the estimate is the one before.
    d = np.diff(t).astype(np.float64)
    period = float(np.median(d))
    for _ in range(2):      # single steps without the lost lines' longer ones
        if period > 0 and (d < 1.5 * period).any():
            period = float(np.median(d[d < 1.5 * period]))
    for k in (8, 32, 128, 256):
        k = min(k, k_max)
        dur = (t[k:] - t[:-k]).astype(np.float64)
        m_prev = None
        for _ in range(3):  # again with the period found: spans with many lost lines
            if not period > 0:
                break
            m = np.rint(dur / period)
            if m_prev is not None and np.array_equal(m, m_prev):
                break                     # the same periods: the same estimate
            m_prev = m
            ok = m >= k                   # never fewer periods than steps
            if not ok.any():
                break
            period = float(np.median(dur[ok] / m[ok]))
        if k == k_max:
            break
    # the spans counted in samples (the estimate before): right without lost lines,
    # never fooled by coarse stamps; the one counted in periods: right with lost lines,
    # but a period that is no whole number of stamp ticks can lock it onto a wrong count
    # (millisecond stamps at 263 Hz: the single steps say 3 ms, 8-sample spans then
    # count 9 periods, consistently, 11-30 % short; a review).  The stamps' phases on
    # the right period hold together within short blocks, on a wrong one they turn:
    # the more coherent candidate is refined.
    k = k_max
    by_samples = float(np.median((t[k:] - t[:-k]) / k))
    if stamp_resolution_ns(t) > by_samples / 8:
        # coarse stamps: a period of whole ticks is perfectly coherent on them (10 ms
        # stamps of a 70 Hz log on 10 ms), and steps of one and two ticks are a 70 Hz
        # log rounded or a 100 Hz log with lost lines alike: the spans in samples, as
        # before, refined by the phase where it holds together (it does not on a
        # 10 ms grid: there lost lines still lengthen the period)
        best = by_samples
    else:
        best = max((period, by_samples), key=lambda p: _block_coherence(t, p))
    return _phase_refined_period(t, best)


def _block_phases(t: np.ndarray, period: float, block: int):
    """Per block of ``block`` samples: its mean time in periods and the mean of its
    stamps' phase vectors on ``period`` (cosine, sine); the samples after the last whole
    block are left out.
    """
    n = len(t) // block
    x = (t[:n * block] - t[0]).astype(np.float64) / period
    ph = 2.0 * np.pi * (x - np.floor(x))
    return (x.reshape(n, block).mean(axis=1), np.cos(ph).reshape(n, block).mean(axis=1),
            np.sin(ph).reshape(n, block).mean(axis=1))


def _block_coherence(t: np.ndarray, period: float, block: int = 33) -> float:
    """Mean resultant length of the stamps' phases on ``period`` in blocks of ``block``
    samples (1: every block's stamps at one phase; near 0 for a wrong period, whose
    phase turns within a block); 0 for a log shorter than one block.
    """
    if len(t) // block < 1 or not period > 0:
        return 0.0
    _, mc, ms = _block_phases(t, period, block)
    return float(np.mean(np.hypot(mc, ms)))


def _phase_refined_period(t: np.ndarray, period: float, block: int = 33) -> float:
    """The period refined by the drift of the stamps' phase on it.

    With ``P`` off by a share ``e``, the phase of the stamps on ``P`` turns by ``e`` per
    sample: the circular mean phase of blocks of ``block`` samples, unwrapped, grows
    linearly with the time in periods, and its slope is ``P_true / P - 1``.  The spans
    of :func:`steady_period_ns` leave ~0.2 % where the reads are late by up to 0.9 of a
    period (exponential delays, 40 Hz): over the 257 samples of :func:`sample_index`
    the phase then turns by half a cycle, and the lost-line counting failed (a third
    recorder).  Twice; blocks whose phases have no common centre (resultant below
    :data:`_PHASE_COHERENCE`) are left out; unchanged with fewer than 8 such blocks.
    """
    n = len(t) // block
    if n < 8 or not period > 0:
        return period
    for _ in range(2):
        xb, mc, ms = _block_phases(t, period, block)
        ok = np.hypot(mc, ms) > _PHASE_COHERENCE
        if ok.sum() < 8:
            return period
        centre = np.unwrap(np.arctan2(ms[ok], mc[ok])) / (2.0 * np.pi)
        xb = xb[ok]
        # a straight line through the unwrapped phases, refitted without the blocks
        # off it by more than 4 robust deviations (a step of the clock, a wrongly
        # unwrapped block)
        use = np.ones(len(xb), bool)
        slope = 0.0
        for _ in range(2):
            if use.sum() < 8:
                return period
            slope, icpt = np.polyfit(xb[use], centre[use], 1)
            res = centre - (slope * xb + icpt)
            mad = float(np.median(np.abs(res[use] - np.median(res[use]))))
            use = np.abs(res) <= 4.0 * 1.4826 * max(mad, 1e-6)
        if not np.isfinite(slope) or abs(slope) > 0.05:
            return period
        period *= 1.0 + float(slope)
    return period


#: Samples on each side of a possible break of a stretch whose median offsets from a
#: steady clock are compared (:func:`_steady_stretches`).
_LEVEL_WINDOW = 15
#: A pause in a log longer than this [s] always ends a stretch (the logger may have
#: been restarted); shorter runs of lost lines are counted in periods
#: (:func:`sample_index`).
_STRETCH_GAP_S = 1.0
#: Samples over which the phase of the stamps on the period is averaged
#: (:func:`sample_index`), and the resultant length below which the phase is taken as
#: unknown (polling, a rate the period does not fit).
_PHASE_WINDOW = 257
_PHASE_COHERENCE = 0.3
#: Least share of the circle the stamps' phases must leave empty (after the smoothing
#: over one bin each side: about 0.18 of the raw phases) for lost lines to be
#: counted (:func:`sample_index`).
_PHASE_EMPTY = 0.12
#: ... and the two halves of the window must agree on the phase within this share of
#: a period.
_PHASE_HALVES_AGREE = 0.1


def sample_index(t_ns: np.ndarray, period: float) -> np.ndarray:
    """The index of each stamp on the log's steady sampling clock, lost lines counted.

    A logger that samples on a steady clock and loses lines (format part C: dropped
    samples) leaves holes in the sample sequence; its stamps, whatever their error,
    lie near ``t_0 + k P + c`` with ``c`` the log's (slowly varying) mean stamp error.
    So ``k`` is the stamp's time in periods less the local mean phase ``c``, rounded:
    ``c`` is the circular mean of the stamps' phases on ``P`` over
    :data:`_PHASE_WINDOW` samples (reads up to 60 % of a period late spread the phases
    over 0.6 of the circle, resultant 0.5, and round to the right ``k``; exact stamps
    give the holes exactly).  Where the phases have no common centre (resultant below
    :data:`_PHASE_COHERENCE`: polled samples, a rate the period does not fit) each
    line is the next sample, as before.  Never less than one period apart.

    Before, every lost line ended a steady stretch (:func:`_steady_stretches`), and
    with late reads and 2 % of the lines lost (bursts of up to 12, or single ones) the
    stretches were a few dozen samples, breaks closer than the level window merged,
    and the samples between them were placed a period off: 0-1 valid curves of 22
    and phantom cycles (a recorder written from the contract alone).
    """
    t = np.asarray(t_ns, dtype=np.int64)
    n = len(t)
    if n < 2 or not period > 0:
        return np.arange(n, dtype=np.int64)
    x = (t - t[0]).astype(np.float64) / period
    ph = 2.0 * np.pi * (x - np.floor(x))
    w = min(_PHASE_WINDOW, n - 1 + n % 2)           # odd, at most n
    h = w // 2
    cz = np.concatenate([[0.0], np.cumsum(np.cos(ph))])
    sz = np.concatenate([[0.0], np.cumsum(np.sin(ph))])
    i = np.arange(n)
    lo, hi = np.clip(i - h, 0, n - w), np.clip(i - h, 0, n - w) + w
    mc, ms = (cz[hi] - cz[lo]) / w, (sz[hi] - sz[lo]) / w
    # and each half of the window on its own, with the same centre: a window across a
    # rate change without a gap is coherent on one side only, and counted every 4th
    # step of a 250 Hz stretch after a 200 Hz one as a lost line (a review)
    lh, rh = np.maximum(i - h, 0), np.minimum(i + h, n - 1) + 1
    left = ((cz[i + 1] - cz[lh]) + 1j * (sz[i + 1] - sz[lh])) / np.maximum(i + 1 - lh, 1)
    right = ((cz[rh] - cz[i]) + 1j * (sz[rh] - sz[i])) / np.maximum(rh - i, 1)
    agree = np.abs(np.angle(left * np.conj(right))) < 2.0 * np.pi * _PHASE_HALVES_AGREE
    coherent = ((np.hypot(mc, ms) > _PHASE_COHERENCE) & (np.abs(left) > _PHASE_COHERENCE)
                & (np.abs(right) > _PHASE_COHERENCE) & agree)
    centre = np.unwrap(np.arctan2(ms, mc)) / (2.0 * np.pi)
    rel = x - centre
    # the rounding cut: the emptiest arc of the phases about their centre (late reads
    # fill [-0.2, 0.6] of a period about the mean and leave the rest empty; rounding at
    # the mean + 0.5 put the latest reads a period on); 0.5 for symmetric errors
    if coherent.any():
        f = rel[coherent] - np.floor(rel[coherent])
        hist = np.bincount(np.minimum((f * 32).astype(np.int64), 31), minlength=32)
        # smoothed over the stamp resolution (a 200 Hz log stamped to the millisecond
        # occupies only every 6th-7th bin; its empty bins in between are no gap)
        hw = int(min(8, max(1, np.ceil(16.0 * stamp_resolution_ns(t) / period))))
        smooth = sum(np.roll(hist, j) for j in range(-hw, hw + 1))
        # the middle of the widest run of empty smoothed bins; where the phases leave
        # less than :data:`_PHASE_EMPTY` of the circle empty (reads up to 0.9 of a
        # period late), a lost line cannot be told from a late read: each line is the
        # next sample, as before (the stretches then break at lost lines)
        # ("empty": under 0.1 % of the fullest smoothed bin, so that a few stray stamps,
        # glitches or a burst, do not fill the arc)
        low = smooth <= 1e-3 * smooth.max()
        if not low.any() or low.all():
            return np.arange(n, dtype=np.int64)
        start = int(np.argmin(low))              # a bin that is not empty
        ring = np.roll(low, -start).astype(np.int8)
        edges = np.diff(np.concatenate([[0], ring, [0]]))
        rs, re_ = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
        best = int(np.argmax(re_ - rs))
        if (re_[best] - rs[best]) / 32.0 < _PHASE_EMPTY:
            return np.arange(n, dtype=np.int64)
        cut = (((rs[best] + re_[best] - 1) / 2.0 + start) % 32 + 0.5) / 32.0
    else:
        cut = 0.5
    k_phase = np.floor(rel + 1.0 - cut).astype(np.int64)
    # a line placed on the slot of the next one: moved back one slot where that is free
    bad = np.flatnonzero(k_phase[1:] <= k_phase[:-1])
    if len(bad):
        prev = np.concatenate([[np.iinfo(np.int64).min], k_phase[:-1]])
        back = k_phase[bad + 1] - 1
        ok = back > prev[bad]
        k_phase[bad[ok]] = back[ok]
    dk = np.diff(k_phase)
    step = np.where(coherent[1:] & coherent[:-1], np.maximum(dk, 1), 1)
    return np.concatenate([[0], np.cumsum(step)]).astype(np.int64)


def _steady_stretches(t: np.ndarray, period: float,
                      kidx: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Start and end (exclusive) indices of the stretches of steady sampling.

    A stretch breaks where the offset of the stamps from a steady clock,
    ``r_i = t_i - t_0 - k_i P``, changes for good by more than half a period, and at
    every pause over :data:`_STRETCH_GAP_S`.  ``k_i`` is the sample's index on the
    clock with lost lines counted (:func:`sample_index`), so a lost line moves no
    offset; where they cannot be counted (``k_i = i``) a dropped sample, like a reset
    of the logger, moves every later offset by whole periods and breaks the stretch.
    A stamp that is off on its own does not break it: a logger that reads
    its clock late (format part C) writes single steps anywhere from near 0 to near
    2 ``P`` and a rule on single steps (the rule used before: a step under 0.5 or over
    1.5 ``P``) broke such a log into hundreds of stretches too short to regularise
    (found by a recorder written independently of our simulator: stamps up to 4 ms
    late on a 5 ms log lost 10 of 12 curves).  So the offset level on each side of
    every sample is the median of ``r`` over :data:`_LEVEL_WINDOW` samples; where the
    levels differ by more than ``P / 2`` a break lies nearby, and it is placed, within
    that stretch of candidates, where splitting the samples between the two levels
    costs least (sum of absolute deviations; exact for exact stamps).  Two breaks
    closer than about half the window merge into one: the few samples between them
    then sit one period off and are dropped as stamp outliers by
    :func:`decide_time_base`.  A stretch of candidates longer than two windows is no
    single break but unsteady sampling (a rate change without a gap, polling): there
    the rule on single steps cuts, so that no stretch spans two rates (one did, and
    its steady clock moved stamps by up to 0.84 s).  Logs shorter than twice the
    window keep the rule on single steps.  ``period`` is the log's steady period
    (:func:`steady_period_ns`).  A logger restarted after a pause under 1 s, off its
    old phase by less than half a period, is not broken off: its phase step is smeared
    over the 5 s mean of :func:`regularise_stamps` (up to 1 ms at 200 Hz; a rule on the
    offset levels across counted lost lines broke late-read logs with 30 % lost lines
    at noise and lost 2 curves of 22, so it is not used).
    """
    t = np.asarray(t, dtype=np.int64)
    n = len(t)
    d = np.diff(t)
    w = _LEVEL_WINDOW
    if n < 2 * w + 2:
        brk = np.flatnonzero((d < 0.5 * period) | (d > 1.5 * period)) + 1
        return np.concatenate([[0], brk]), np.concatenate([brk, [n]])
    if kidx is None:
        kidx = sample_index(t, period)
    r = (t - t[0]).astype(np.float64) - kidx * period
    m = median_filter(r, size=w, mode="nearest")     # centred medians
    h = w // 2
    i = np.arange(1, n)
    # level over the w samples ending at i-1 and over the w starting at i
    jump = m[np.minimum(i + h, n - 1)] - m[np.maximum(i - 1 - h, 0)]
    cand = np.zeros(n, bool)
    cand[1:] = np.abs(jump) > 0.5 * period
    cand[1:] |= d > _STRETCH_GAP_S * 1e9
    if not cand.any():
        return np.array([0]), np.array([n])
    edge = np.diff(np.concatenate([[0], cand.view(np.int8), [0]]))
    rs, re_ = np.flatnonzero(edge == 1), np.flatnonzero(edge == -1)   # runs [rs, re_)
    # a run of candidates much longer than the window is no single break but unsteady
    # sampling (the rate changes without a gap, every other sample dropped, polling):
    # there the rule on single steps cuts, as it did before, and no stretch spans two
    # rates (a stretch over both was warped into one steady clock by 0.8 s)
    long_run = (re_ - rs) > 2 * w
    cover = np.zeros(n + 1, np.int64)
    np.add.at(cover, rs[long_run], 1)
    np.add.at(cover, re_[long_run], -1)
    in_long = np.cumsum(cover[:-1]) > 0
    step_brk = np.zeros(n, bool)
    dk = np.diff(kidx)
    step_brk[1:] = (d < (dk - 0.5) * period) | (d > (dk + 0.5) * period)
    step_brk[1:] |= d > _STRETCH_GAP_S * 1e9    # a gap: each side is fitted on its own
    # inside a long run the single steps cut; its ends cut too (the steady parts on
    # either side are stretches of their own)
    parts = [np.flatnonzero(step_brk & in_long), rs[long_run], re_[long_run]]
    rs, re_ = rs[~long_run], re_[~long_run]
    if len(rs):
        idx = np.flatnonzero(cand & ~in_long)      # the candidates of the short runs
        reg = np.repeat(np.arange(len(rs)), re_ - rs)
        left = m[np.maximum(rs - 1 - h, 0)][reg]            # level before the run
        right = m[np.minimum(re_ - 1 + h, n - 1)][reg]      # level after it
        # cost of a break before idx[k]: the run's samples from k on at the right level
        g = np.abs(r[idx] - right) - np.abs(r[idx] - left)
        off = np.concatenate([[0], np.cumsum(re_ - rs)])
        cs = np.concatenate([[0.0], np.cumsum(g)])
        gain = cs[:-1] - cs[off[:-1]][reg]  # what the run's samples before k would add
        total = cs[off[1:]] - cs[off[:-1]]  # a break after the run: all samples left
        best = np.maximum.reduceat(gain, off[:-1])
        pos = np.arange(len(idx))
        first = np.minimum.reduceat(np.where(gain >= best[reg], pos, len(idx)), off[:-1])
        parts.append(np.where(total > best, re_, idx[np.minimum(first, len(idx) - 1)]))
    brk = np.unique(np.concatenate(parts))
    brk = brk[(brk >= 1) & (brk < n)]
    return np.concatenate([[0], brk]), np.concatenate([brk, [n]])


def count_timing_residual(t_ns: np.ndarray, counts: np.ndarray, pulses: bool = False):
    """Timing residual of a cumulative count under a time base [s], per sample.

    For every inner sample, how far in time its count lies from the straight line
    through the counts of its two neighbours: ``(c_i - c_line(t_i)) / rate``.  A count
    taken at the time its stamp says lies on that line up to the curvature of the
    speed (micro-seconds at 2 m/s^2 over 5 ms) and the quantisation of the count
    (half a pulse); a stamp off by ``d`` moves it by about ``d``.  NaN where the
    neighbours are fewer than ``_MIN_PULSES`` apart (standing or creeping: no evidence).

    Parameters
    ----------
    t_ns : ndarray of int64
        Sorted, unique stamps [ns].
    counts : ndarray
        Unwrapped cumulative counts at those stamps [pulses].

    pulses : bool
        Also return the residual in pulses.

    Returns
    -------
    ndarray of float64, length ``len(t_ns)`` (NaN at both ends)
        The timing residual [s]; with ``pulses``, a tuple (timing [s], pulses).
    """
    t = (np.asarray(t_ns, dtype=np.int64) - int(t_ns[0])) * 1e-9 if len(t_ns) else np.zeros(0)
    c = np.asarray(counts, dtype=np.float64)
    out = np.full(len(t), np.nan)
    if len(t) < 3:
        return (out, out.copy()) if pulses else out
    dl, dr = c[1:-1] - c[:-2], c[2:] - c[1:-1]
    span_t = t[2:] - t[:-2]
    rate = (c[2:] - c[:-2]) / span_t
    off = c[1:-1] - c[:-2] - rate * (t[1:-1] - t[:-2])      # pulses
    with np.errstate(invalid="ignore", divide="ignore"):
        e = off / rate
    ok = (np.minimum(dl, dr) >= _MIN_PULSES) & np.isfinite(e)
    out[1:-1] = np.where(ok, e, np.nan)
    if pulses:
        p = np.full(len(t), np.nan)
        p[1:-1] = np.where(ok, off, np.nan)
        return out, p
    return out


def _robust_size(x: np.ndarray) -> float:
    """1.4826 x median |x| over the finite values (NaN when none)."""
    x = x[np.isfinite(x)]
    return float(1.4826 * np.median(np.abs(x))) if len(x) else np.nan


def _group_robust_size(x: np.ndarray, group: np.ndarray, n_groups: int):
    """Per group: 1.4826 x median |x| over the finite values, and their number.

    One stable sort by group (the groups come in runs: cheap), then the middle
    element(s) of each group by ``np.partition`` (a loop over the decision units, not
    over samples): the value of ``np.median``, which partitions the same way and
    averages the two middle elements of an even group as ``(a + b) / 2``, without its
    per-call overhead (a run has hundreds of units).
    """
    ok = np.isfinite(x)
    g, v = group[ok], np.abs(x[ok])
    count = np.bincount(g, minlength=n_groups)
    med = np.full(n_groups, np.nan)
    if len(v):
        vs = v[np.argsort(g, kind="stable")]
        ends = np.cumsum(count)
        for j in np.flatnonzero(count):   # one median per decision unit
            c = int(count[j])
            seg = vs[ends[j] - c:ends[j]]
            k = c // 2
            if c % 2:
                m = np.partition(seg, k)[k]
            else:
                part = np.partition(seg, (k - 1, k))
                m = (part[k - 1] + part[k]) / 2
            med[j] = 1.4826 * m
    return med, count


def _keep_order(out: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Where a changed stamp meets or passes its neighbour, both keep their raw stamps."""
    out = out.copy()
    for _ in range(8):
        bad = np.flatnonzero(np.diff(out) <= 0)
        if not bad.size:
            return out
        out[bad] = t[bad]
        out[bad + 1] = t[bad + 1]
    return t


def _unwrapped_for_evidence(counts: np.ndarray) -> np.ndarray:
    """Cumulative count with 32-bit wraps undone (glitches left: the medians ignore them)."""
    c = np.asarray(counts, dtype=np.int64)
    if len(c) < 2:
        return c.astype(np.float64)
    return np.concatenate([[0.0], np.cumsum(np.mod(np.diff(c), _WRAP).astype(np.float64))])


def _stamp_outliers(t: np.ndarray, counts: list, period_ns: float,
                    evidence: list | None = None) -> np.ndarray:
    """Samples whose stamp is off on its own under the time base ``t`` (bool mask).

    A sample whose count lies, in time, more than ``max(_OUTLIER_MIN_S, _OUTLIER_FACTOR
    x`` the log's robust residual ``)`` from the line through its neighbours, and more
    than ``_OUTLIER_MIN_PULSES`` in pulses (beyond the count's quantisation), where that
    distance is the largest of its neighbourhood (the neighbours of a late stamp are
    pulled half as far) and below two sample periods (beyond, a counter glitch, which
    :func:`unwrap_counter` handles).  ``evidence``: per count, its unwrapped count and
    ``count_timing_residual(t, ..., pulses=True)`` when already made under ``t``.
    """
    bad = np.zeros(len(t), bool)
    for k, c in enumerate(counts):
        if evidence is not None:
            cu, (e, p) = evidence[k]
        else:
            cu = _unwrapped_for_evidence(c)
            e, p = count_timing_residual(t, cu, pulses=True)
        size = _robust_size(e)
        if not np.isfinite(size):
            continue
        a = np.abs(np.nan_to_num(e, nan=0.0))
        thr = max(_OUTLIER_MIN_S, _OUTLIER_FACTOR * size)
        # only where the pulse steps on both sides are plausible: an absurd count (a
        # glitch) is unwrap_counter's, and its neighbours' lines run through it
        step = np.diff(cu)
        sane = step <= 3.0 * max(float(np.percentile(step, 90)), 1.0)
        both = np.zeros(len(t), bool)
        both[1:-1] = sane[:-1] & sane[1:]
        big = (both & (a > thr) & (a < 2e-9 * period_ns)
               & (np.abs(np.nan_to_num(p)) > _OUTLIER_MIN_PULSES))
        peak = np.ones(len(t), bool)
        peak[1:] &= a[1:] >= a[:-1]
        peak[:-1] &= a[:-1] >= a[1:]
        bad |= big & peak
    return bad


def decide_time_base(t_ns: np.ndarray, counts: list, name: str, window_s="auto",
                     n_shared_stamps: int = 0) -> tuple[np.ndarray, np.ndarray, TimeBase]:
    """Sample times of a counter log: stamps as written or regularised, from the data.

    Two recorders write the same format and need opposite treatment (format part C):
    a regular clock whose stamps are wrong (read late, rounded to the millisecond)
    must be regularised, and irregularly timed samples whose stamps are exact (USB
    polling) must be used as written: regularising them moves each count by the
    sample's timing error (tens of pulses at 80 km/h).  No file says which it is, so
    both time bases are tried and the one under which the counts are smoothest wins:
    :func:`count_timing_residual` measures, in time, how far each count lies from the
    line through its neighbours.  Under the right time base that is the quantisation
    of the count (a few microseconds at speed); under the wrong one, the timing error
    itself (hundreds of microseconds).  The regularised stamps win where their
    residual is below ``_REGULARISE_GAIN`` (0.7) of the raw one.

    The choice is made per decision unit, a steady stretch (:func:`_steady_stretches`)
    or a block of ``_DECISION_BLOCK_S`` (5 s) of it, with at least ``_MIN_EVIDENCE``
    usable residuals where one base fits clearly better (its residual below 0.7 of
    the other's); where both fit alike, stamps on 0.1 ms or coarser whose steps vary
    are regularised (they cannot be exact) and finer ones go as the whole log decides; a log without
    evidence (standing train, fewer than
    50 residuals of samples more than ``_MIN_PULSES`` apart) keeps its stamps, since
    with no motion the time base does not change a speed.  Then single samples whose
    counts contradict their stamps under the chosen base are dropped
    (:func:`_stamp_outliers`).

    Where it can fail: a stamp error that wanders slowly (milliseconds over seconds,
    not sample to sample) is smooth under both bases and stays in the times used
    (regularisation keeps it in its moving mean); millisecond stamps of irregular
    samples are wrong under both bases (the smaller residual wins and
    :meth:`TimeBase.warnings` says the counts do not fit); a constant offset or a
    drift of one log's clock against another's leaves no trace in its own counts;
    a steady logger whose stamps scatter by nearly half a period or more, or repeat
    (a coarse tick), breaks into stretches too short to regularise and is warned
    about, not repaired; pulses counted on a different clock from the stamps' cannot
    be told apart from either.

    Parameters
    ----------
    t_ns : ndarray of int64
        Sorted, unique stamps of the log [ns].
    counts : list of ndarray
        The log's raw cumulative counters (32-bit, may wrap), each as long as ``t_ns``.
    name : str
        File name for the record.
    window_s : 'auto' or float
        ``'auto'`` decides from the data (regularising over 5 s); a number forces
        :func:`regularise_stamps` with that window (0: the stamps as written).
    n_shared_stamps : int
        Lines dropped before because they repeated another line's stamp (evidence).

    Returns
    -------
    t_out : ndarray of int64
        The sample times to use, sorted and unique (outliers left out).
    keep : ndarray of bool
        Which of the input samples ``t_out`` holds: a sample whose stamp is off on its
        own (a late read among good ones, :func:`_stamp_outliers`) is dropped, since
        its count would put a spike into the speed.
    time_base : TimeBase
    """
    t = np.asarray(t_ns, dtype=np.int64)
    d = np.diff(t)
    period = float(np.median(d)) if len(d) else np.nan
    jitter = float(1.4826 * np.median(np.abs(d - period))) if len(d) else np.nan
    tb = TimeBase(name, "as_written", "no_evidence", stamp_resolution_ns(t) / 1e3,
                  period / 1e6, jitter / 1e3)
    override = window_s != "auto"
    res_raw = res_reg = None
    e_raw = e_reg = segs = None
    if override:
        tb.decided_by = "override"
        w = float(window_s)
    if len(t) < 8 or not period > 0:
        out = t
    else:
        # the evidence is gathered under an override too: the warnings then say when
        # the data contradict it
        p_steady = steady_period_ns(t)
        kidx = sample_index(t, p_steady)
        starts, ends = _steady_stretches(t, p_steady, kidx)
        t_reg = regularise_stamps(t, w if override and w > 0 else _AUTO_WINDOW_S,
                                  stretches=(starts, ends), edge="skew",
                                  clock=(p_steady, kidx))
        del kidx
        # decision units: the steady stretches cut into blocks of _DECISION_BLOCK_S
        k = np.arange(len(t)) - np.repeat(starts, ends - starts)
        block = max(4 * _MIN_EVIDENCE, int(round(_DECISION_BLOCK_S * 1e9 / period)))
        unit = np.repeat(np.arange(len(starts)), ends - starts) * (len(t) // block + 2) \
            + k // block
        _, seg = np.unique(unit, return_inverse=True)
        n_seg = int(seg.max()) + 1
        del k, unit
        # each count unwrapped once, its residuals under both bases kept for the
        # outlier pass below (which needs them under the base chosen)
        cus = [_unwrapped_for_evidence(c) for c in counts]
        res_raw = [count_timing_residual(t, cu, pulses=True) for cu in cus]
        res_reg = [count_timing_residual(t_reg, cu, pulses=True) for cu in cus]
        e_raw = np.concatenate([r[0] for r in res_raw])
        e_reg = np.concatenate([r[0] for r in res_reg])
        segs = np.tile(seg, len(counts))
        tb.residual_raw_us = _robust_size(e_raw) * 1e6
        tb.residual_regularised_us = _robust_size(e_reg) * 1e6
        tb.n_evidence = int(np.count_nonzero(np.isfinite(e_raw)))
        tb.units = n_seg
        if override:
            out = t_reg if w > 0 else t
            tb.method = "regularised" if w > 0 and not np.array_equal(out, t) else "as_written"
            tb.units_regularised = n_seg if tb.method == "regularised" else 0
        elif tb.n_evidence < _MIN_EVIDENCE:
            # no evidence in the counts (a standing train, or an encoder too coarse for
            # _MIN_PULSES between samples); but stamps on 0.1 ms or coarser whose steps
            # vary cannot be exact, and where a steady clock explains every one of them
            # to its resolution they are a steady clock read coarsely (a 200 pulses/rev
            # train wheel stamped to the millisecond lost every curve as written)
            res = float(stamp_resolution_ns(t))
            coarse = (res >= 1e5 and bool(np.any(d != int(period)))
                      and np.count_nonzero(np.abs(t_reg - t) > 1.5 * res) <= 0.05 * len(t))
            out = t_reg if coarse else t
            if coarse:
                tb.decided_by, tb.method = "coarse_stamps", "regularised"
                tb.units_regularised = n_seg
        else:
            tb.decided_by = "data"
            log_reg = tb.residual_regularised_us < _REGULARISE_GAIN * tb.residual_raw_us
            m_raw, n_raw = _group_robust_size(e_raw, segs, n_seg)
            m_reg, n_reg = _group_robust_size(e_reg, segs, n_seg)
            own = (n_raw >= _MIN_EVIDENCE) & (n_reg >= _MIN_EVIDENCE)
            # a unit decides on its own where its evidence is clear either way; where
            # both bases fit alike (stamps that happen to be nearly right), the log does
            with np.errstate(invalid="ignore"):
                reg = own & (m_reg < _REGULARISE_GAIN * m_raw)
                raw = own & (m_raw < _REGULARISE_GAIN * m_reg)
            # a tie in a unit of coarse stamps (all on 0.1 ms or coarser): such stamps
            # cannot be exact, so the steady clock read coarsely is regularised
            fine = ((np.bincount(seg, weights=(t % 100_000 != 0), minlength=n_seg) > 0)
                    | (np.bincount(seg, minlength=n_seg) < 20))   # too few to tell
            steps_vary = np.bincount(seg[1:], weights=(np.diff(t) != int(period)),
                                     minlength=n_seg) > 0
            # ... but only where regularising moves the stamps by no more than their
            # resolution, as reading a steady clock coarsely does: irregular samples
            # stamped coarsely (polling, millisecond stamps) move by the polling error,
            # several resolutions, and are wrong under both bases; as written they
            # keep only the rounding (found by an independently written recorder)
            res_unit = np.full(n_seg, 1e5)          # each unit's own resolution
            for res in _RESOLUTIONS_NS[::-1]:
                if res > 1e5:
                    off_grid = np.bincount(seg, weights=(t % res != 0), minlength=n_seg)
                    res_unit[off_grid == 0] = res
            moved = np.bincount(seg, weights=np.abs(t_reg - t) > 1.5 * res_unit[seg],
                                minlength=n_seg)
            coarse_read = moved <= 0.05 * np.bincount(seg, minlength=n_seg)
            # a tie in the robust sizes can hide a tail: a steady clock of which one read
            # in ten comes late leaves the median residual at the quantisation under
            # both bases, but only the regularised one puts those counts on their line
            # (as written they must be dropped, and a burst of them is not found)
            thr = max(_OUTLIER_MIN_S, _OUTLIER_FACTOR * min(
                tb.residual_raw_us, tb.residual_regularised_us) * 1e-6)
            with np.errstate(invalid="ignore"):
                far_raw = np.bincount(segs, weights=np.abs(e_raw) > thr, minlength=n_seg)
                far_reg = np.bincount(segs, weights=np.abs(e_reg) > thr, minlength=n_seg)
            n_res = np.bincount(segs, weights=np.isfinite(e_raw), minlength=n_seg)
            tail = (far_raw >= 0.01 * n_res) & (3 * far_reg < far_raw)
            sel = np.where(reg, True, np.where(
                raw, False, log_reg | tail | (~fine & steps_vary & coarse_read)))
            if sel.any():
                # the spread rule of the late reads, once the units are decided (it
                # moves every stamp of a widely spread log by the same amount, which
                # the decision's own tests of how far stamps moved must not see);
                # a constant shift: the count residuals are unchanged
                t_reg = t_reg + _late_read_offset(t, t_reg, sel[seg], period, "spread")
            out = _keep_order(np.where(sel[seg], t_reg, t), t)
            tb.units_regularised = int(sel.sum())
            tb.method = ("regularised" if sel.all() else
                         "as_written" if not sel.any() else "mixed")
    del e_raw, e_reg, segs   # the evidence of the decision (memory: a long log's)
    tb.n_samples = len(t) + int(n_shared_stamps)
    tb.n_shared_stamps = int(n_shared_stamps)
    keep = np.ones(len(out), bool)
    if tb.decided_by in ("data", "override") and len(out) >= 8:
        evidence = None     # the first pass runs under t or t_reg: residuals made above
        if res_raw is not None and out is t:
            evidence = list(zip(cus, res_raw, strict=True))
        elif res_reg is not None and np.array_equal(out, t_reg):
            evidence = list(zip(cus, res_reg, strict=True))
        for _ in range(3):      # a burst of bad stamps: the worst first, then the next
            if evidence is not None:
                bad = _stamp_outliers(out, counts, period, evidence)
                evidence = None
            else:
                bad = _stamp_outliers(out[keep], [np.asarray(c)[keep] for c in counts],
                                      period)
            if not bad.any():
                break
            keep[np.flatnonzero(keep)[bad]] = False
    tb.n_outliers = int(np.count_nonzero(~keep))
    return out[keep], keep, tb


def _shared_stamps(table: LogTable, columns) -> int:
    """Lines that repeat another line's stamp with other values (a coarse stamp).

    A line written twice (same stamp, same values) is a repeat, not evidence of coarse
    stamps; :func:`clean_stamps` drops both kinds.
    """
    t = table.utc_ns
    if len(t) < 2:
        return 0
    order = np.argsort(t, kind="stable")
    same = np.diff(t[order]) == 0
    differ = np.zeros(len(same), bool)
    for col in columns:
        v = table.values[col][order]
        differ |= v[1:] != v[:-1]
    return int(np.count_nonzero(same & differ))


def _note_outliers(tb: TimeBase, notes: list) -> None:
    if tb.n_outliers:
        notes.append(f"{tb.log}: {tb.n_outliers} samples dropped whose counts contradict "
                     "their stamps (a stamp off on its own)")


def _gap_mask(grid_ns: np.ndarray, stamps_ns: np.ndarray, max_gap_ns: float) -> np.ndarray:
    """Grid samples lying in a gap of the stamps longer than ``max_gap_ns``.

    Also every grid sample before the first or from the last stamp on (outside the
    log's record).  Found from the gaps themselves (few), not per grid sample.
    """
    n = len(grid_ns)
    if len(stamps_ns) < 2:
        return np.ones(n, bool)
    wide = np.flatnonzero(np.diff(stamps_ns) > max_gap_ns)
    # grid samples in [stamps[j], stamps[j+1]) of each wide step j, and outside the record
    lo = np.searchsorted(grid_ns, np.concatenate([stamps_ns[wide], stamps_ns[-1:]]), "left")
    hi = np.concatenate([np.searchsorted(grid_ns, stamps_ns[wide + 1], "left"), [n]])
    edge = np.zeros(n + 1, np.int32)
    np.add.at(edge, lo, 1)
    np.add.at(edge, hi, -1)
    out = np.cumsum(edge[:n], out=edge[:n]) > 0   # in place: no grid-long int64 sums
    out[:np.searchsorted(grid_ns, stamps_ns[0], "left")] = True
    return out


def unwrap_counter(t_ns: np.ndarray, counts: np.ndarray, m_per_pulse: float,
                   max_speed_ms: float, notes: list, name: str) -> tuple[np.ndarray, np.ndarray]:
    """Unwrap a 32-bit cumulative pulse counter and drop glitch samples.

    Returns the kept time stamps and the unwrapped counts (float64, starting at the
    first kept raw value).
    """
    c = np.asarray(counts, dtype=np.int64)
    t = np.asarray(t_ns, dtype=np.int64)
    if len(c) < 3:
        return t, c.astype(float)
    dt = np.diff(t) * 1e-9
    max_step = max_speed_ms / m_per_pulse * dt + 2.0
    step = np.mod(np.diff(c), _WRAP)
    bad_step = step > max_step  # implausible step into sample i+1
    # step over sample i (from i-1 to i+1) plausible?
    skip = np.mod(c[2:] - c[:-2], _WRAP)
    skip_ok = skip <= (max_speed_ms / m_per_pulse * (dt[:-1] + dt[1:]) + 2.0)
    glitch = np.zeros(len(c), bool)
    glitch[1:-1] = bad_step[:-1] & skip_ok
    # a glitch in the very first or last sample
    if bad_step[0] and not glitch[1]:
        glitch[0] = True
    if bad_step[-1] and not glitch[-2]:
        glitch[-1] = True
    if glitch.any():
        notes.append(f"{name}: {int(glitch.sum())} counter glitch samples dropped")
    t, c = t[~glitch], c[~glitch]
    step = np.mod(np.diff(c), _WRAP).astype(np.float64)
    dt = np.diff(t) * 1e-9
    still_bad = step > max_speed_ms / m_per_pulse * dt + 2.0
    if still_bad.any():
        # an unexplained jump: keep time continuity, do not invent pulses
        notes.append(f"{name}: {int(still_bad.sum())} implausible counter steps set to 0")
        step[still_bad] = np.nan
    n_wraps = int(np.count_nonzero(np.diff(c) < 0))
    if n_wraps:
        notes.append(f"{name}: counter wrapped {n_wraps} time(s)")
    counts_unwrapped = np.concatenate([[0.0], np.nancumsum(step)]) + float(c[0])
    if still_bad.any():
        counts_unwrapped[1:][still_bad] = np.nan
    return t, counts_unwrapped


#: Samples per chunk of the FFT convolution of :func:`_savgol` (memory bound).
_FILTER_CHUNK = 1 << 18


def _savgol(x: np.ndarray, window_s: float, polyorder: int, fs: float, deriv: int = 0,
            dtype=np.float64):
    """Savitzky-Golay filter of ``scipy.signal.savgol_filter`` (``mode="interp"``), fast.

    The interior is one overlap-add FFT convolution with the filter's coefficients
    (``scipy.signal.oaconvolve``; 2-3 times faster than the direct convolution over a
    101-sample window, equal to it to ~1e-15 of the signal's size), the first and last
    half windows are ``savgol_filter``'s own polynomial fit over the end windows.
    ``dtype=np.float32`` filters in single precision (the forces: 7 significant digits
    against a noise of percents; half the memory and time).
    """
    n = int(round(window_s * fs)) | 1
    n = max(n, polyorder + 2 | 1)
    if len(x) < n:
        if deriv:
            return (np.gradient(x) * fs).astype(dtype, copy=False)
        return x.astype(dtype, copy=True)
    if len(x) < 4 * n:
        return savgol_filter(x, n, polyorder, deriv=deriv, delta=1.0 / fs,
                             mode="interp").astype(dtype, copy=False)
    coeffs = savgol_coeffs(n, polyorder, deriv=deriv, delta=1.0 / fs).astype(dtype)
    # a derivative ignores a constant: subtract one (a count of 4e9 pulses) for precision
    x0 = x[0] if deriv else 0.0
    h = n // 2
    out = np.empty(len(x), dtype)
    for a in range(0, len(x), _FILTER_CHUNK):   # bounded memory: chunks of 256 k samples
        lo, hi = max(a - h, 0), min(a + _FILTER_CHUNK + h, len(x))
        seg = oaconvolve((x[lo:hi] - x0).astype(dtype, copy=False), coeffs, mode="same")
        out[a:a + _FILTER_CHUNK] = seg[a - lo:a - lo + min(_FILTER_CHUNK, len(x) - a)]
    for sl in (slice(0, n), slice(len(x) - n, len(x))):   # the two ends
        end = savgol_filter(x[sl], n, polyorder, deriv=deriv, delta=1.0 / fs, mode="interp")
        if sl.start == 0:
            out[:h] = end[:h]
        else:
            out[-h:] = end[-h:]
    return out


def counter_speed(grid_ns, t_ns, unwrapped, m_per_pulse, cfg: Config, windows_s=None):
    """Speed [m/s] on the grid from an unwrapped count (Savitzky-Golay derivative).

    With ``windows_s`` (a tuple of window lengths [s]) a list of speeds is returned,
    one per window, from one interpolation of the count; else one speed over
    ``cfg.speed_window_s``.
    """
    wins = (cfg.speed_window_s,) if windows_s is None else tuple(windows_s)
    ok = np.isfinite(unwrapped)
    if ok.sum() < 2:
        out = [np.full(len(grid_ns), np.nan) for _ in wins]
        return out if windows_s is not None else out[0]
    t_first, t_last = t_ns[ok][0], t_ns[ok][-1]
    # only the grid inside the counter's own record: np.interp would hold the end
    # values beyond it, and a filter window reaching into held counts reads a false
    # deceleration at the ends (the Savitzky-Golay fit of mode "interp" covers them)
    a = int(np.searchsorted(grid_ns, t_first, side="left"))
    b = int(np.searchsorted(grid_ns, t_last, side="right"))
    out = []
    if b - a >= 2:
        # interpolate in float seconds relative to the first grid stamp
        tg = (grid_ns[a:b] - grid_ns[0]) * 1e-9
        ts = (t_ns[ok] - grid_ns[0]) * 1e-9
        counts = np.interp(tg, ts, unwrapped[ok])
    for w in wins:
        v = np.full(len(grid_ns), np.nan)
        if b - a >= 2:
            v[a:b] = _savgol(counts, w, cfg.speed_polyorder, cfg.fs_hz, deriv=1) * m_per_pulse
        out.append(v)
    return out if windows_s is not None else out[0]


#: Fewest pulses of the train wheel encoder the train speed's Savitzky-Golay window
#: holds (:func:`train_speed_window`), and the longest it grows to [s].
_TRAIN_MIN_PULSES = 1000
_TRAIN_WINDOW_MAX_S = 0.501


def train_speed_window(t_ns: np.ndarray, unwrapped: np.ndarray, cfg: Config) -> float:
    """Savitzky-Golay window [s] of the train speed, from the encoder's pulse rate.

    ``Config.speed_window_s`` (101 ms) holds ~3,900 pulses of the contract's example
    encoder (5000 pulses/rev, 0.92 m wheel) at 80 km/h, and the quantisation of the
    count is invisible.  A coarser train wheel encoder is inside the contract: at 100
    pulses/rev the same window holds 78 pulses and the slip error p95 came out 0.36 %
    (an audit; COF 0.014).  The train speed has no corner to keep sharp (unlike the
    measuring wheel, thesis Fig. 5.18), so its window grows to hold
    :data:`_TRAIN_MIN_PULSES` at the run's median moving pulse rate, up to
    :data:`_TRAIN_WINDOW_MAX_S` (a quadratic over 0.5 s follows braking and
    accelerating trains; the slip is formed against it).  Never shorter than
    ``speed_window_s``: for the example encoder nothing changes down to 20 km/h.
    """
    t = np.asarray(t_ns, dtype=np.int64)
    c = np.asarray(unwrapped, dtype=np.float64)
    ok = np.isfinite(c)
    if ok.sum() < 3:
        return cfg.speed_window_s
    dt = np.diff(t[ok]) * 1e-9
    dc = np.diff(c[ok])
    moving = (dc > 0) & (dt > 0)
    if moving.sum() < 10:
        return cfg.speed_window_s
    rate = float(np.median(dc[moving] / dt[moving]))     # pulses/s while moving
    if not rate > 0:
        return cfg.speed_window_s
    return float(min(max(cfg.speed_window_s, _TRAIN_MIN_PULSES / rate),
                     max(cfg.speed_window_s, _TRAIN_WINDOW_MAX_S)))


def despike(x: np.ndarray, size: int, threshold: float) -> tuple[np.ndarray, int]:
    """Replace single-sample spikes by the running median; return (clean, count).

    A spike: a sample further than ``threshold`` robust standard deviations from the
    running median, the scale taken per second-long block (:func:`_above_local_mad`).
    The running median is ``scipy.ndimage.median_filter(x, size, mode="nearest")``,
    computed for the short windows of a despike (odd ``size`` up to
    ``_NETWORK_MAX_SIZE``) by :func:`_running_median_network` on finite data: the same
    values (a median is one of the window's samples, the network picks it exactly),
    three times faster.
    """
    if len(x) < size:
        return x, 0
    med = _running_median(x, size)
    dev = np.subtract(x, med)
    np.abs(dev, out=dev)            # in place: signal-long arrays fewer (memory)
    spike = _above_local_mad(dev, threshold)
    del dev
    if spike is None:
        return x, 0
    np.copyto(med, x, where=~spike)     # med becomes the output: x except at the spikes
    return med, int(spike.sum())


#: Samples per block of the despike's robust scale (:func:`_above_local_mad`).
_SPIKE_BLOCK = 1024


def _above_local_mad(dev: np.ndarray, threshold: float) -> np.ndarray | None:
    """``dev > threshold x`` the robust scale (1.4826 MAD) of ``dev`` around each sample.

    The scale is taken per block of :data:`_SPIKE_BLOCK` samples (about 1 s of forces;
    the last block takes the remainder), not over the whole log: a run whose wheel is
    up much of the time has a quiet Fz there, and one scale for the log made every
    sample of the loaded stretches a "spike" (an independently written recorder: 21,000
    of 60,000 Fz samples median-filtered, reported as spikes).  A block with no spread
    (scale 0) takes the median scale of the blocks.  None where nothing has a spread.
    The block medians are taken 256 blocks at a time (``np.median`` copies).
    """
    n = len(dev)
    nb = n // _SPIKE_BLOCK
    if nb < 2:
        mad = float(np.median(dev)) * 1.4826
        return dev > threshold * mad if mad > 0 else None
    head = dev[:nb * _SPIKE_BLOCK].reshape(nb, _SPIKE_BLOCK)
    mad = np.empty(nb)
    for a in range(0, nb, 256):     # 256 blocks at a time: np.median copies (memory)
        mad[a:a + 256] = np.median(head[a:a + 256], axis=1)
    mad *= 1.4826
    tail = dev[nb * _SPIKE_BLOCK:]
    if len(tail):
        mad[-1] = float(np.median(np.concatenate([head[-1], tail]))) * 1.4826
    if not (mad > 0).any():
        return None
    # a block without spread (a lifted wheel on one ADC code) takes the median scale
    # of the blocks (the smallest one where most blocks have none):
    # its spikes are still spikes (a review: 0 of 10 found with no scale there)
    whole = float(np.median(mad)) if len(mad) else 0.0   # the median block scale
    fallback = threshold * whole if whole > 0 else threshold * float(mad[mad > 0].min())
    lim = np.where(mad > 0, threshold * mad, fallback).astype(dev.dtype)
    spike = np.empty(n, bool)
    np.greater(head, lim[:, None], out=spike[:nb * _SPIKE_BLOCK].reshape(nb, _SPIKE_BLOCK))
    if len(tail):
        np.greater(tail, lim[-1], out=spike[nb * _SPIKE_BLOCK:])
    return spike


#: Largest window [samples] of :func:`_running_median_network` (beyond, median_filter).
_NETWORK_MAX_SIZE = 11


def _running_median(x: np.ndarray, size: int) -> np.ndarray:
    """``median_filter(x, size, mode="nearest")``, by a selection network where it is
    exact and faster (odd ``size <= _NETWORK_MAX_SIZE``, finite ``x``, float64/32).
    """
    if (size % 2 == 1 and 3 <= size <= _NETWORK_MAX_SIZE and x.ndim == 1
            and x.dtype in (np.float64, np.float32) and len(x) >= size
            and bool(np.isfinite(x).all())):
        return _running_median_network(x, size)
    return median_filter(x, size=size, mode="nearest")


def _median_network(size: int) -> list:
    """Comparators ``(i, j, need_min, need_max)`` selecting the median of ``size`` wires.

    Odd-even transposition sort (``size`` rounds of neighbour compare-exchanges: a
    sorting network for any ``size``), pruned backwards to the comparators that reach
    the middle wire, each computing only the outputs used later.
    """
    comps = [(i, i + 1) for r in range(size) for i in range(r % 2, size - 1, 2)]
    needed = {size // 2}
    out = []
    for i, j in reversed(comps):
        lo, hi = i in needed, j in needed
        if lo or hi:
            out.append((i, j, lo, hi))
            needed |= {i, j}
    return out[::-1]


#: Samples per block of :func:`_running_median_network` (its arrays stay in cache).
_NETWORK_BLOCK = 1 << 14


def _running_median_network(x: np.ndarray, size: int) -> np.ndarray:
    """Running median over ``size`` samples (edges: the end sample repeated), float
    ``x`` without NaN: ``size`` shifted views through :func:`_median_network`, block
    by block (``_NETWORK_BLOCK`` samples: the element-wise minima and maxima then run
    in the CPU cache, twice as fast as over the whole signal).
    """
    h = size // 2
    xp = np.concatenate([np.repeat(x[:1], h), x, np.repeat(x[-1:], h)])
    n = len(x)
    net = _median_network(size)
    out = np.empty(n, x.dtype)
    for a in range(0, n, _NETWORK_BLOCK):
        m = min(_NETWORK_BLOCK, n - a)
        wires = [xp[a + k:a + k + m] for k in range(size)]   # views, copied when written
        owned = [False] * size
        for i, j, need_min, need_max in net:
            u, v = wires[i], wires[j]
            if need_min and need_max:
                lo = np.minimum(u, v)     # a new array: u and v are read again below
                wires[j] = np.maximum(u, v, out=v if owned[j] else None)
                wires[i] = lo
                owned[i] = owned[j] = True
            elif need_min:
                wires[i] = np.minimum(u, v, out=u if owned[i] else None)
                owned[i] = True
            else:
                wires[j] = np.maximum(u, v, out=v if owned[j] else None)
                owned[j] = True
        out[a:a + m] = wires[h]
    return out


def _runs_of(mask: np.ndarray, min_len: int) -> np.ndarray:
    """Keep only the runs of True in ``mask`` at least ``min_len`` long."""
    if not mask.any() or min_len <= 1:
        return mask
    m = np.concatenate([[False], mask, [False]]).astype(np.int8)
    d = np.diff(m)
    starts, ends = np.flatnonzero(d == 1), np.flatnonzero(d == -1)
    keep = (ends - starts) >= min_len
    out = np.zeros(len(mask) + 1, np.int32)
    np.add.at(out, starts[keep], 1)
    np.add.at(out, ends[keep], -1)
    return np.cumsum(out[:-1], out=out[:-1]) > 0   # in place: no grid-long int64 sums


#: Part of each end of a wheel-up stretch left out of its zero [s] (at most a quarter
#: of the stretch): the lowering and lifting ramps of the rocker arm.
_UP_MARGIN_S = 0.05


def wheel_up_zeros(fz: np.ndarray, fx: np.ndarray, starts: np.ndarray, ends: np.ndarray,
                   fs: float) -> tuple[np.ndarray, np.ndarray]:
    """Amplifier zeros of Fz and Fx [N] in each wheel-up stretch ``[starts, ends)``.

    The median over the stretch without :data:`_UP_MARGIN_S` at each end.  The
    stretch is where the 50 ms running median of Fz is below a fifth of the loaded
    level, so it holds the feet of the ramps on both sides; their mean (the rule
    before) put the zero 2-4 % of the load too high where the wheel is lifted for
    only 0.4-0.5 s between cycles (an independently written recorder with 0.25 s
    ramps: ``normal_force_n`` 575-587 N for 600 N, every COF of those cycles 2-4 %
    high).  One median per stretch (a stretch is seconds long: a loop over stretches,
    not samples).
    """
    zf = np.empty(len(starts))
    zx = np.empty(len(starts))
    for k, (a, b) in enumerate(zip(starts.tolist(), ends.tolist(), strict=True)):
        m = min(int(round(_UP_MARGIN_S * fs)), (b - a) // 4)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)    # an all-NaN stretch
            zf[k] = float(np.nanmedian(fz[a + m:b - m]))
            zx[k] = float(np.nanmedian(fx[a + m:b - m]))
    return zf, zx


def wheel_down_level(fz_n: np.ndarray, cfg: Config) -> float:
    """The run's loaded Fz level [N] (90th percentile of Fz above the minimum load)."""
    loaded = fz_n[fz_n > cfg.min_normal_load_n]
    if len(loaded) < 10:
        return np.nan
    return float(np.percentile(loaded, 90))


#: Stamps outside [1990-01-01, 2100-01-01) UTC are refused [ns since epoch].
_UTC_MIN_NS = 631_152_000 * 1_000_000_000
_UTC_MAX_NS = 4_102_444_800 * 1_000_000_000

#: RD New (EPSG:28992) area of use, the Netherlands with margin [m]: x, y ranges.
RD_AREA_X_M = (-7000.0, 300000.0)
RD_AREA_Y_M = (289000.0, 629000.0)

#: Running-median length [fixes] of the GPS jump check (~2 s at 10 Hz).
_GPS_MEDIAN_FIXES = 21


def _where_lines(table: LogTable, mask: np.ndarray, n: int = 3) -> str:
    """`` (line 12, 40, ...)``: the first line numbers of the rows in ``mask``."""
    lines = np.asarray(table.line)[mask] if len(table.line) == len(mask) else []
    return _lines_text(lines, n)


def _lines_text(lines, n: int = 3) -> str:
    """`` (line 12, 40, ...)`` of the first ``n`` of ``lines``; empty if none."""
    if len(lines) == 0:
        return ""
    more = ", ..." if len(lines) > n else ""
    return " (line " + ", ".join(str(int(v)) for v in lines[:n]) + more + ")"


def _drop_rows(table: LogTable, bad: np.ndarray, notes: list, what: str) -> LogTable:
    """``table`` without the rows in ``bad``; a note counts and locates them."""
    if not bad.any():
        return table
    n = int(np.count_nonzero(bad))
    notes.append(f"{table.path.name}: {n} {what}{_where_lines(table, bad)}")
    keep = ~bad
    line = np.asarray(table.line)
    return dataclasses.replace(
        table, utc_ns=table.utc_ns[keep], values={k: v[keep] for k, v in table.values.items()},
        line=line[keep] if len(line) == len(keep) else line)


def stamp_outliers(t_ns: np.ndarray, max_step_s: float) -> np.ndarray:
    """Stamps far outside the bulk of a log: boolean mask.

    The bulk is the largest group of stamps (sorted) with no step longer than
    ``max_step_s`` between neighbours; every stamp outside it, and every stamp outside
    1990..2099, is an outlier.  A clock glitch (one stamp in 1970 or a day off) would
    otherwise stretch the time grid over the whole gap.
    """
    t = np.asarray(t_ns, np.int64)
    bad = (t < _UTC_MIN_NS) | (t >= _UTC_MAX_NS)
    idx = np.flatnonzero(~bad)
    if len(idx) < 2:
        return bad
    ti = t[idx]
    # stamps already in order (the usual case) need no sort: the stable sort of sorted
    # stamps is the identity; without a wide step they are one group, the bulk
    step = np.diff(ti)
    if bool(np.all(step >= 0)):
        if not bool(np.any(step > max_step_s * 1e9)):
            return bad          # in order and no wide step: all one bulk
        order = idx
    else:
        order = idx[np.argsort(ti, kind="stable")]
    group = np.concatenate([[0], np.cumsum(np.diff(t[order]) > max_step_s * 1e9)])
    bulk = int(np.argmax(np.bincount(group)))
    bad[order[group != bulk]] = True
    return bad


def _drop_stamp_outliers(table: LogTable | None, cfg: Config, notes: list):
    """``table`` without its stamps far outside the bulk (see :func:`stamp_outliers`)."""
    if table is None or len(table) == 0:
        return table
    bad = stamp_outliers(table.utc_ns, cfg.max_stamp_outlier_s)
    n = int(np.count_nonzero(bad))
    return _drop_rows(table, bad, notes,
                      f"time stamp{'s' if n > 1 else ''} far outside the run refused (more "
                      f"than max_stamp_outlier_s = {cfg.max_stamp_outlier_s:g} s from the bulk "
                      "of the stamps, or outside 1990..2099)")


def _drop_absurd_volts(adcs: LogTable, cfg: Config, notes: list) -> LogTable:
    """``adcs`` without samples beyond ``Config.max_abs_voltage_v`` on any channel."""
    vmax = cfg.max_abs_voltage_v
    bad = np.zeros(len(adcs), bool)
    for ch in ("fx_V", "fy_V", "fz_V"):
        with np.errstate(invalid="ignore"):
            bad |= ~(np.abs(adcs.values[ch]) <= vmax)
    return _drop_rows(adcs, bad, notes, f"samples with a force voltage beyond +-{vmax:g} V "
                      "(max_abs_voltage_v; the amplifier cannot output it) refused")


def cumsum0(x: np.ndarray) -> np.ndarray:
    """``np.concatenate([[0.0], np.cumsum(x, dtype=np.float64)])`` in one array.

    The same sums, without a second grid-long copy.
    """
    out = np.empty(len(x) + 1, np.float64)
    out[0] = 0.0
    np.cumsum(x, dtype=np.float64, out=out[1:])
    return out


def _grid_offsets_ns(n: int, fs: float) -> np.ndarray:
    """``round(k * 1e9 / fs)`` for k < n, float64 (whole numbers), built in place."""
    g = np.arange(n, dtype=np.float64)
    g *= 1e9 / fs
    return np.round(g, out=g)


#: Grid samples per chunk of :func:`_interp_on_grid` (memory bound).
_INTERP_CHUNK = 1 << 20


def _interp_on_grid(n: int, fs: float, xp: np.ndarray, fp: np.ndarray, dtype=np.float64):
    """``np.interp`` at the grid times ``(grid - t0) * 1e-9`` [s], chunk by chunk.

    The same values as one call over the whole grid, without the grid-long float64
    time and result arrays (3 h at 1 kHz: 86 MB each).
    """
    out = np.empty(n, dtype)
    for a in range(0, n, _INTERP_CHUNK):   # over chunks of a million samples
        k = np.arange(a, min(a + _INTERP_CHUNK, n), dtype=np.float64)
        k *= 1e9 / fs
        np.round(k, out=k)
        k *= 1e-9
        out[a:a + len(k)] = np.interp(k, xp, fp)
    return out


#: Relative disagreement over a run between the tacho unit's odometer and the train
#: pulses times the calibrated wheel circumference beyond which the run is warned about
#: (format A.5: the odometer is an independent check of the train speed) ...
ODOMETER_TOLERANCE = 0.01
#: ... over at least this distance [m] (the odometer may count whole metres).
ODOMETER_CHECK_M = 200.0


def _train_from_tacho(tacho, grid, t0, n, fs, max_v, max_gap_ns, gap, time_base, calib,
                      cfg, notes, warnings_out=None):
    """Train speed [m/s] and distance travelled [m] on the grid from ``tacho.log``.

    The train wheel's pulse count differentiated (time base decided from the data,
    :func:`decide_time_base`; window :func:`train_speed_window`); ``gap`` (the grid's
    gap mask) and ``time_base`` are updated.

    The distance is the train pulses times the calibrated wheel circumference
    (``train_wheel`` of ``calibration.toml``), as the train speed is (format A.5:
    "train speed from train_pulses and the train wheel diameter; the cor sensor and the
    odometer are independent checks of it"), offset to the odometer's reading at the
    first sample so that ``odometer_m`` still reads as the tacho unit's.  The odometer
    column (made monotonic) is the check: where it disagrees with the pulses by more
    than :data:`ODOMETER_TOLERANCE` over a run of :data:`ODOMETER_CHECK_M` or more, a
    warning names both (a wrong wheel diameter in the calibration or in the tacho
    unit).  Before, the distance was the odometer's: a 1.5 % odometer scale error went
    into every ``distance_m`` and position (a recorder written from the contract
    alone).  Without usable pulses the odometer is the distance.

    Returns ``(v_train, distance, odo_t, odo)``: the last two the distance at the
    tacho samples (stamps [ns], metres), along which the GPS positions are placed.
    """
    it, tt = clean_stamps(tacho, notes)
    tt, keep, time_base["tacho.log"] = decide_time_base(
        tt, [tacho.values["train_pulses"][it]], "tacho.log", cfg.stamp_window_s,
        n_shared_stamps=_shared_stamps(tacho, ("train_pulses",)))
    it = it[keep]
    _note_outliers(time_base["tacho.log"], notes)
    ttr, ctr = unwrap_counter(tt, tacho.values["train_pulses"][it], calib.train_m_per_pulse,
                              max_v, notes, "tacho.log train_pulses")
    w_train = train_speed_window(ttr, ctr, cfg)
    if w_train > cfg.speed_window_s:
        notes.append(f"train speed over {w_train * 1e3:.0f} ms (not "
                     f"{cfg.speed_window_s * 1e3:.0f} ms): the train wheel encoder gives "
                     f"fewer than {_TRAIN_MIN_PULSES} pulses in that window")
    v_train = counter_speed(grid, ttr, ctr, calib.train_m_per_pulse, cfg, (w_train,))[0]
    gap |= _gap_mask(grid, tt, max_gap_ns)
    odo = tacho.values["distance_m"][it]
    odo_t = tt
    # the odometer never runs backwards: drop samples that break monotonicity
    if len(odo) > 2:
        dt = np.diff(odo_t) * 1e-9
        jump = np.abs(np.diff(odo)) > max_v * dt + 1.0
        badp = np.zeros(len(odo), bool)
        badp[1:-1] = jump[:-1] & jump[1:]
        if badp.any():
            notes.append(f"tacho.log distance_m: {int(badp.sum())} glitch samples dropped")
        odo, odo_t = odo[~badp], odo_t[~badp]
    ok = np.isfinite(ctr)
    if np.count_nonzero(ok) >= 2:
        p_t = ttr[ok]
        p_d = (ctr[ok] - ctr[ok][0]) * calib.train_m_per_pulse
        if len(odo) >= 2:
            mono = np.maximum.accumulate(odo)
            p_d = p_d + float(np.interp(p_t[0], odo_t, mono))
            _check_odometer(odo_t, mono, p_t, p_d, warnings_out, notes)
        distance = _interp_on_grid(n, fs, (p_t - t0) * 1e-9, p_d)
        return v_train, distance, p_t, p_d
    if len(odo) >= 2:
        distance = _interp_on_grid(n, fs, (odo_t - t0) * 1e-9, np.maximum.accumulate(odo))
    else:
        distance = np.cumsum(np.nan_to_num(v_train)) / fs
    return v_train, distance, odo_t, odo


def _check_odometer(odo_t, odo, p_t, p_d, warnings_out, notes) -> None:
    """Warn where the odometer and the train pulses disagree over the run
    (:data:`ODOMETER_TOLERANCE`); ``odo`` monotonic, ``p_d`` the pulse distance [m].
    """
    a, b = max(odo_t[0], p_t[0]), min(odo_t[-1], p_t[-1])
    if b <= a:
        return
    d_odo = float(np.diff(np.interp([a, b], odo_t, odo))[0])
    d_pulse = float(np.diff(np.interp([a, b], p_t, p_d))[0])
    if d_pulse < ODOMETER_CHECK_M:
        return
    rel = d_odo / d_pulse - 1.0
    if abs(rel) > ODOMETER_TOLERANCE:
        msg = (f"tacho.log: the odometer (distance_m) reads {rel * 100:+.1f} % against the "
               f"train pulses times the calibrated wheel circumference ({d_odo:.0f} m "
               f"against {d_pulse:.0f} m); distances and positions follow the pulses: check "
               "train_wheel diameter_m and encoder_pulses_per_rev in calibration.toml, "
               "or the tacho unit's wheel setting")
        (warnings_out if warnings_out is not None else notes).append(msg)


def _train_from_cor(v_cor, v_wheel, grid, spec, fs, notes, warnings_out):
    """Train speed and odometer from the cor sensor, for a run without ``tacho.log``.

    The contactless (cor) speed sensor measures the train speed independently of the
    tacho (format A.5: "the cor sensor and the odometer are independent checks of
    it"); where ``tacho.log`` is absent it stands in, and the odometer is its
    integral.  ``speed_unreliable`` (tacho against cor) can then not be checked, so
    the cor speed is checked against the measuring wheel instead, wherever that runs
    faster than 2 m/s (pressed on the rail it rolls at the train speed within the
    slip programme, +-20 %): where they differ by more than 30 % (a dead or frozen
    cor sensor) the train speed is unknown, the slip there is NaN and no cycle is
    cut there, and a warning gives the seconds lost; where that is more than half of
    the moving time, the run fails with that reason.
    """
    if not np.isfinite(v_cor).any():
        raise LogError(spec.log_path("tacho"), None,
                       "file not found, and the cor sensor of counters.log gives no "
                       "speed to stand in for it")
    v_train = v_cor.astype(np.float64)
    moving = np.flatnonzero(np.isfinite(v_wheel) & (v_wheel > 2.0))
    if moving.size > fs:                          # at least a second of motion
        with np.errstate(invalid="ignore", divide="ignore"):
            off = ~(np.abs(v_train[moving] / v_wheel[moving] - 1.0) <= 0.3)
        lost_s, moving_s = off.sum() / fs, moving.size / fs
        if off.sum() > 0.5 * moving.size:
            raise LogError(spec.log_path("tacho"), None,
                           f"file not found, and the cor sensor of counters.log, which "
                           f"would stand in for it, differs from the measuring wheel by "
                           f"more than 30 % over {lost_s:.0f} s of {moving_s:.0f} s "
                           "with the wheel running")
        if off.any():
            v_train[moving[off]] = np.nan
            warnings_out.append(
                f"{spec.log_path('tacho')}: absent, and the cor sensor standing in for it "
                f"differs from the measuring wheel by more than 30 % over {lost_s:.1f} s "
                f"of {moving_s:.0f} s: no train speed, slip or cycles there; check "
                "cor_pulses in counters.log")
    distance = np.cumsum(np.nan_to_num(v_train)) / fs
    step = max(1, int(round(0.01 * fs)))           # the odometer at 100 Hz, as a tacho
    odo_t, odo = grid[::step].copy(), distance[::step].copy()
    notes.append("tacho.log absent: train speed and odometer from the cor sensor "
                 "(counters.log cor_pulses); speed_unreliable not checked")
    return v_train, distance, odo_t, odo


#: Largest noise [% slip, robust sd] of the short-window slip for its maximum to be read
#: as a cycle's ``slip_max_pct``: the maximum of noise of sd s is biased by about +2 s,
#: and at 0.1 % that is about the corner rounding of the ``speed_window_s`` slip at
#: common programmes (0.13-0.17 % slip), the error taken instead.  Seen: 0.01-0.06 %
#: on our simulated runs and an independent recorder's at speed, 0.08-0.24 % at
#: 5-20 km/h (the count's quantisation), 1.2 % for millisecond stamps of polled
#: counters.
_PEAK_SLIP_NOISE_PCT = 0.1


def _usable_peak_slip(slip_peak, slip, cfg: Config, notes: list):
    """The short-window slip, or None where it is too noisy to read a maximum from.

    ``Config.peak_speed_window_s`` (31 ms) keeps the corner of the slip programme sharp
    where the counts carry only their quantisation; where the pulse counts carry
    timing noise (coarse stamps of irregular samples: a recorder written independently
    of our simulator polled its counters and stamped them to the millisecond), the
    maximum over a cycle of that noisy slip came out 2-3 % slip too high.  The noise is
    measured from the data: the robust sd (1.4826 MAD) of the change of
    ``slip_peak - slip`` from one peak window to the next over the run (the two differ
    by noise, and near the corners by a slow, smooth sharpening), divided by sqrt(2).  Above
    :data:`_PEAK_SLIP_NOISE_PCT` the maxima are read from the ``speed_window_s`` slip
    (whose corner rounding is at most 0.38 % slip at 20 % in 1 s steps, see
    ``Config.peak_speed_window_s``) and a note says so.
    """
    if slip_peak is None:
        return None
    step = max(1, int(round(cfg.peak_speed_window_s * cfg.fs_hz)))
    d = np.diff(slip_peak[::step].astype(np.float64) - slip[::step])
    d = d[np.isfinite(d)]
    if d.size < 50:
        return slip_peak
    noise = float(1.4826 * np.median(np.abs(d - np.median(d)))) / np.sqrt(2.0)
    if noise <= _PEAK_SLIP_NOISE_PCT:
        return slip_peak
    notes.append(f"slip_max from the {cfg.speed_window_s * 1e3:.0f} ms speed: the "
                 f"{cfg.peak_speed_window_s * 1e3:.0f} ms speed is too noisy for it "
                 f"({noise:.2f} % slip, limit {_PEAK_SLIP_NOISE_PCT} %: the wheel pulse "
                 "counts carry timing noise, or too few pulses per window)")
    return None


def synchronise(spec: RunSpec, logs: dict, calib: Calibration, cfg: Config, *,
                release: bool = False) -> SyncedRun:
    """Put all logs of one run on the common time base, calibrated and filtered.

    Memory: the grid signals are float32 where seven significant digits are far below
    their noise (forces, speeds, slip: ``SyncedRun``), float64 where they are not
    (the odometer distance, the stamps); the filters work in bounded chunks.

    Parameters
    ----------
    spec : RunSpec
    logs : dict of str to LogTable
        Keys ``adcs``, ``counters``, ``tacho`` (required; ``tacho`` may be None, then
        the cor sensor gives the train speed and odometer), ``gps``, ``frames1..3``
        (optional; absent or None).
    calib : Calibration
    cfg : Config
    release : bool, optional
        Remove ``adcs``, ``counters`` and ``tacho`` from ``logs`` as soon as they are on
        the grid, so that their memory is freed during the run (the caller gives them
        up; ``trispec.pipeline.run.process_run`` does).

    Returns
    -------
    SyncedRun
    """
    notes: list[str] = []
    fs = cfg.fs_hz
    max_gap_ns = cfg.max_interp_gap_s * 1e9
    max_v = cfg.max_train_speed_kmh / 3.6

    # hostile values: stamps far outside the run, impossible volts (Config: max_stamp_outlier_s,
    # max_run_s, max_abs_voltage_v)
    caller_logs = logs
    logs = dict(logs)
    if release:
        # given up by the caller: only this function holds them from here, so a copy
        # made below (rows refused) frees the original at once (memory)
        for key in ("adcs", "counters", "tacho"):
            caller_logs.pop(key, None)
    for key in ("adcs", "counters", "tacho", "gps", "frames1", "frames2", "frames3"):
        logs[key] = _drop_stamp_outliers(logs.get(key), cfg, notes)
    # a clock stepping back by less than min_clock_jump_s: said loudly (re-sorted below)
    step_warnings = clock_step_warnings(logs, cfg.min_clock_jump_s)
    # a recorder clock stepping back by seconds: the stretch covered twice is refused
    # (trispec.pipeline.clockjump; in file order, before anything is sorted)
    logs = refuse_clock_jumps(logs, cfg.min_clock_jump_s, notes, _drop_rows)
    adcs = _drop_absurd_volts(logs["adcs"], cfg, notes)
    # rows already in strictly increasing stamp order (the usual case): no index or copy
    in_order = len(adcs) > 1 and bool(np.all(adcs.utc_ns[1:] > adcs.utc_ns[:-1]))
    if in_order:
        ia, ta = None, adcs.utc_ns
    else:
        ia, ta = clean_stamps(adcs, notes)
    if len(ta) < 2:
        raise LogError(adcs.path, None, "fewer than two usable force samples")
    t0 = int(ta[0])
    span_s = (int(ta[-1]) - t0) * 1e-9
    if span_s > cfg.max_run_s:
        raise LogError(adcs.path, None, (
            f"the force stamps span {span_s / 3600:.1f} h "
            f"({np.datetime64(t0, 'ns')} to {np.datetime64(int(ta[-1]), 'ns')}), more than "
            f"max_run_s = {cfg.max_run_s:g} s: not one run (no time grid of "
            f"{span_s * fs:.3g} samples built)"))
    n = int((ta[-1] - t0) * 1e-9 * fs) + 1
    tsa = (ta - t0) * 1e-9

    # saturation on raw volts, then despike + calibrate + interpolate
    sat_raw = np.zeros(len(ta), bool)
    forces = {}
    n_spikes = 0
    for ch, gain in (("fx", calib.fx_newton_per_volt), ("fy", calib.fy_newton_per_volt),
                     ("fz", calib.fz_newton_per_volt)):
        raw = adcs.values[f"{ch}_V"]
        v = raw if in_order else raw[ia]
        sat_raw |= np.abs(v) >= 0.999 * cfg.saturation_voltage_v
        v, ns = despike(v, cfg.despike_size, cfg.despike_threshold)
        n_spikes += ns
        if v is raw:
            v = v * gain
        else:
            v *= gain
        forces[ch] = _interp_on_grid(n, fs, tsa, v, np.float32)
        del v, raw
        if release:
            adcs.values.pop(f"{ch}_V")   # this channel's raw volts are on the grid
    if release:
        del adcs
        logs["adcs"] = None
    grid = _grid_offsets_ns(n, fs).astype(np.int64)
    grid += t0
    gap = _gap_mask(grid, ta, max_gap_ns)
    if n_spikes:
        notes.append(f"adcs.log: {n_spikes} spike samples replaced by the running median")
    sat_raw = _runs_of(sat_raw, max(1, int(round(cfg.min_saturated_s * fs))))
    saturated = np.zeros(n, bool)
    if sat_raw.any():
        idx = np.clip(np.round(tsa[sat_raw] * fs).astype(np.int64), 0, n - 1)
        saturated[idx] = True
        saturated = np.convolve(saturated, np.ones(3), mode="same") > 0
    del ta, tsa, sat_raw, ia

    # counters and tacho
    cnt = logs["counters"]
    ic, tc = clean_stamps(cnt, notes)
    time_base = {}
    sync_warnings = list(step_warnings)
    tc, keep, time_base["counters.log"] = decide_time_base(
        tc, [cnt.values["wheel_pulses"][ic], cnt.values["cor_pulses"][ic]], "counters.log",
        cfg.stamp_window_s,
        n_shared_stamps=_shared_stamps(cnt, ("wheel_pulses", "cor_pulses")))
    ic = ic[keep]
    _note_outliers(time_base["counters.log"], notes)
    tw, cw = unwrap_counter(tc, cnt.values["wheel_pulses"][ic], calib.wheel_m_per_pulse,
                            max_v * 1.5, notes, "counters.log wheel_pulses")
    v_wheel, v_wheel_peak = counter_speed(grid, tw, cw, calib.wheel_m_per_pulse, cfg,
                                          (cfg.speed_window_s, cfg.peak_speed_window_s))
    tcor, ccor = unwrap_counter(tc, cnt.values["cor_pulses"][ic], 1.0 / calib.cor_pulses_per_m,
                                max_v, notes, "counters.log cor_pulses")
    v_cor = counter_speed(grid, tcor, ccor, 1.0 / calib.cor_pulses_per_m, cfg).astype(
        np.float32)
    gap |= _gap_mask(grid, tc, max_gap_ns)
    del tw, cw, tcor, ccor, ic
    if release:
        del cnt
        logs["counters"] = None

    tacho = logs["tacho"]
    if tacho is None:
        v_train, distance, odo_t, odo = _train_from_cor(v_cor, v_wheel, grid, spec, fs,
                                                        notes, sync_warnings)
    else:
        v_train, distance, odo_t, odo = _train_from_tacho(
            tacho, grid, t0, n, fs, max_v, max_gap_ns, gap, time_base, calib, cfg, notes,
            sync_warnings)
        del tacho
    del grid
    if release:
        logs["tacho"] = None

    def slip_of(v_w):   # 100 (v_w - v_train) / v_train in float64, in place; then float32
        with np.errstate(invalid="ignore", divide="ignore"):
            out = np.subtract(v_w, v_train)
            out *= 100.0
            out /= v_train
        out[~(v_train > 1.0)] = np.nan
        return out.astype(np.float32)

    slip_peak = slip_of(v_wheel_peak)
    del v_wheel_peak
    slip = slip_of(v_wheel)
    slip_peak = _usable_peak_slip(slip_peak, slip, cfg, notes)
    # speeds to float32 after the slip is formed in float64 (2e-6 m/s at 30 m/s)
    v_train, v_wheel = v_train.astype(np.float32), v_wheel.astype(np.float32)

    # Fz zero from wheel-up stretches, then filters
    fz_med = median_filter(forces["fz"], size=int(0.05 * fs) | 1, mode="nearest")
    level = wheel_down_level(fz_med, cfg)
    if np.isfinite(level):
        up = fz_med < 0.2 * level
        up_runs = _runs_of(up, int(0.2 * fs))
        if up_runs.any():
            # median per wheel-up stretch, placed at the stretch centre
            m = np.concatenate([[False], up_runs, [False]]).astype(np.int8)
            d = np.diff(m)
            s_idx, e_idx = np.flatnonzero(d == 1), np.flatnonzero(d == -1)
            zeros, fx_up_zero = wheel_up_zeros(forces["fz"], forces["fx"], s_idx, e_idx,
                                               fs)
            centres = (s_idx + e_idx) / 2.0
            fin = np.isfinite(zeros) & np.isfinite(fx_up_zero)    # NaN never spread
            zeros, fx_up_zero, centres = zeros[fin], fx_up_zero[fin], centres[fin]
            s_idx = s_idx[fin]
            # minus the zero line, in place and chunk by chunk (no grid-long float64
            # temporaries: 3 x 86 MB for 3 h); each chunk is computed in float64 and
            # rounded to float32 as ``(fz - interp).astype(float32)`` would
            fz = forces["fz"]
            for a in range(0, n if len(centres) else 0, _INTERP_CHUNK):  # chunks of 1e6
                k = np.arange(a, min(a + _INTERP_CHUNK, n), dtype=np.float64)
                np.subtract(fz[a:a + len(k)], np.interp(k, centres, zeros),
                            out=fz[a:a + len(k)], casting="same_kind")
            del fz
            notes.append(f"Fz zero re-estimated from {len(s_idx)} wheel-up stretches")
        else:
            centres, fx_up_zero = np.zeros(0), np.zeros(0)
    else:
        centres, fx_up_zero = np.zeros(0), np.zeros(0)
    del fz_med
    fx_unf = forces["fx"]
    fx, fy, fz = (_savgol(forces[ch], cfg.force_window_s, cfg.force_polyorder, fs,
                          dtype=np.float32) for ch in ("fx", "fy", "fz"))
    del forces

    position = _position(logs.get("gps"), odo_t, odo, t0, cfg, notes)

    frames = {}
    for cam in (1, 2, 3):
        tab = logs.get(f"frames{cam}")
        if tab is None or len(tab) == 0:
            continue
        i, tf = clean_stamps(tab, notes)
        frames[cam] = (tf, tab.values["frame"][i])

    return SyncedRun(spec, t0, fs, fx, fy, fz, fx_unf, saturated, gap, v_train, v_wheel,
                     v_cor, slip, distance, position, frames, notes, centres, fx_up_zero,
                     time_base=time_base, slip_peak_pct=slip_peak, warnings=sync_warnings)


def _position(gps: LogTable | None, odo_t, odo, t0, cfg: Config, notes) -> Position:
    """Position as a function of the odometer distance (see module docstring)."""
    empty = Position(np.zeros(0), np.zeros(0), np.zeros(0), np.zeros(0, np.int8))
    if gps is None or len(gps) == 0 or len(odo) < 2:
        if gps is None:
            notes.append("wissel.gpslog absent: no positions")
        return empty
    i, tgps = clean_stamps(gps, notes)
    fix = gps.values["fix"][i]
    x, y = gps.values["rd_x_m"][i], gps.values["rd_y_m"][i]
    ok = (fix > 0) & np.isfinite(x) & np.isfinite(y)
    ok = _drop_bad_fixes(gps, i, tgps, x, y, ok, cfg, notes)
    if ok is None:
        return empty
    if ok.sum() < 2:
        notes.append("wissel.gpslog: fewer than two fixes: no positions")
        return empty
    d = np.interp(tgps[ok], odo_t, np.maximum.accumulate(odo))
    x, y, src = x[ok], y[ok], np.where(fix[ok] >= 2, 2, 1).astype(np.int8)
    tk = tgps[ok]
    # segments of consecutive fixes (break where the time step exceeds 2 s)
    brk = np.flatnonzero(np.diff(tk) > 2e9) + 1
    seg_id = np.zeros(len(tk), np.int64)
    seg_id[brk] = 1
    seg_id = np.cumsum(seg_id)
    # smooth within segments (Savitzky-Golay over ~gps_smooth_s at 10 Hz)
    win = max(5, int(round(cfg.gps_smooth_s * 10)) | 1)
    xs, ys = x.copy(), y.copy()
    bounds = np.concatenate([[0], brk, [len(tk)]])
    for a, b in zip(bounds[:-1], bounds[1:], strict=True):  # loop over fix segments, not samples
        if b - a >= win:
            xs[a:b] = savgol_filter(x[a:b], win, 2)
            ys[a:b] = savgol_filter(y[a:b], win, 2)
    # merge samples with equal distance (train standing): average
    order = np.argsort(d, kind="stable")
    d, xs, ys, src, seg_id = d[order], xs[order], ys[order], src[order], seg_id[order]
    keep = np.concatenate([[True], np.diff(d) > 0.05])
    d, xs, ys, src, seg_id = d[keep], xs[keep], ys[keep], src[keep], seg_id[keep]
    if len(d) < 2:
        return empty
    # bridge gaps between segments by Hermite curves along the odometer
    knots_d, knots_x, knots_y, knots_s = [d], [xs], [ys], [src]
    seg_change = np.flatnonzero(np.diff(seg_id) != 0)
    n_bridged = 0
    for j in seg_change:  # one iteration per GPS outage
        d0, d1 = d[j], d[j + 1]
        length = d1 - d0
        if length <= 1.0 or length > cfg.gps_bridge_max_m:
            continue
        h0 = _heading(d, xs, ys, j, -1)
        h1 = _heading(d, xs, ys, j + 1, +1)
        u = np.linspace(0, 1, max(3, int(length / 5.0)))[1:-1]
        h00, h10 = 2 * u**3 - 3 * u**2 + 1, u**3 - 2 * u**2 + u
        h01, h11 = -2 * u**3 + 3 * u**2, u**3 - u**2
        chord = np.hypot(xs[j + 1] - xs[j], ys[j + 1] - ys[j])
        scale = max(chord, 1e-3) * _hermite_arc_factor(h0, h1)
        bx = h00 * xs[j] + h10 * scale * h0[0] + h01 * xs[j + 1] + h11 * scale * h1[0]
        by = h00 * ys[j] + h10 * scale * h0[1] + h01 * ys[j + 1] + h11 * scale * h1[1]
        knots_d.append(d0 + u * length)
        knots_x.append(bx)
        knots_y.append(by)
        knots_s.append(np.full(len(u), 3, np.int8))
        n_bridged += 1
    # extrapolation before the first and after the last fix
    ext = cfg.gps_bridge_max_m / 2
    d_first, d_last = float(odo.min()), float(odo.max())
    for end, sign in ((0, -1), (len(d) - 1, +1)):
        reach = (d[0] - d_first) if sign < 0 else (d_last - d[-1])
        reach = min(reach, ext)
        if reach > 1.0:
            h = _heading(d, xs, ys, end, -sign)
            kappa = _end_curvature(d, xs, ys, end, sign, reach)
            step = np.linspace(0, reach, max(2, int(reach / 5.0)))[1:]
            ex, ey = _arc(xs[end], ys[end], np.arctan2(h[1], h[0]), kappa, sign * step)
            knots_d.append(d[end] + sign * step)
            knots_x.append(ex)
            knots_y.append(ey)
            # "extrapolated", not "odometer": no fix on the far side, the track's shape
            # beyond the last fix is a guess (a bridged gap is held at both ends)
            knots_s.append(np.full(len(step), 4, np.int8))
    if n_bridged:
        notes.append(f"wissel.gpslog: {n_bridged} GPS outage(s) bridged with the odometer")
    kd = np.concatenate(knots_d)
    order = np.argsort(kd, kind="stable")
    return Position(kd[order], np.concatenate(knots_x)[order], np.concatenate(knots_y)[order],
                    np.concatenate(knots_s)[order])


def _drop_bad_fixes(gps: LogTable, rows, t_ns, x, y, ok, cfg: Config,
                    notes) -> np.ndarray | None:
    """Mask ``ok`` (fixes in time order) without fixes that cannot be right.

    Dropped, each kind counted in a note with line numbers: fixes outside the RD area
    of the Netherlands (:data:`RD_AREA_X_M`, :data:`RD_AREA_Y_M`: a 1e308, a fix 100 km
    off the map) and fixes farther than ``Config.gps_outlier_m`` from the running
    median of the fixes about them within their stretch of consecutive fixes (a GPS
    jump; the median over ~2 s follows the track, straight or curved, to a metre or
    two).  If most fixes lie outside the
    RD area (degrees written into the RD columns, a wrong datum) there is no position
    at all: returns None after a note that says so.
    """
    name = gps.path.name
    lines = np.asarray(gps.line)
    lines = lines[rows] if len(lines) == len(gps) else np.zeros(0, np.int64)

    def where(mask):
        return _lines_text(lines[mask] if len(lines) == len(mask) else [])

    with np.errstate(invalid="ignore"):
        inside = ((x >= RD_AREA_X_M[0]) & (x <= RD_AREA_X_M[1])
                  & (y >= RD_AREA_Y_M[0]) & (y <= RD_AREA_Y_M[1]))
    outside = ok & ~inside
    n_out, n_fix = int(outside.sum()), int(ok.sum())
    if n_out:
        if n_out > 0.5 * n_fix:
            pct = int(100.0 * n_out / n_fix)
            notes.append(f"{name}: {pct} % of the fixes lie outside the RD area of the "
                         "Netherlands (degrees in the RD columns?): no positions")
            return None
        notes.append(f"{name}: {n_out} fix{'es' if n_out > 1 else ''} outside the RD area "
                     f"of the Netherlands dropped{where(outside)}")
        ok = ok & ~outside
    idx = np.flatnonzero(ok)
    jump = np.zeros(len(idx), bool)
    # within stretches of consecutive fixes (a median across an outage would mix places)
    bounds = np.concatenate([[0], np.flatnonzero(np.diff(t_ns[idx]) > 2e9) + 1, [len(idx)]])
    for a, b in zip(bounds[:-1], bounds[1:], strict=True):  # per GPS stretch, not sample
        if b - a < 5:
            continue
        size = min(_GPS_MEDIAN_FIXES, (b - a) - (1 - (b - a) % 2))
        mx = median_filter(x[idx[a:b]], size=size, mode="nearest")
        my = median_filter(y[idx[a:b]], size=size, mode="nearest")
        jump[a:b] = np.hypot(x[idx[a:b]] - mx, y[idx[a:b]] - my) > cfg.gps_outlier_m
    if jump.any():
        bad = np.zeros(len(ok), bool)
        bad[idx[jump]] = True
        n_j = int(jump.sum())
        notes.append(f"{name}: {n_j} fix{'es' if n_j > 1 else ''} more than "
                     f"gps_outlier_m = {cfg.gps_outlier_m:g} m off the track of the fixes "
                     f"about {'them' if n_j > 1 else 'it'} dropped{where(bad)}")
        ok = ok & ~bad
    return ok


def _heading(d, x, y, j, direction, span_m: float = 30.0) -> np.ndarray:
    """Unit direction of travel (towards increasing distance) at knot ``j``.

    Estimated from the knots within ``span_m`` on the side ``direction`` (-1 before,
    +1 after) of ``j``.
    """
    if direction < 0:
        k = np.searchsorted(d, d[j] - span_m)
        a, b = min(k, j - 1), j
    else:
        k = np.searchsorted(d, d[j] + span_m)
        a, b = j, max(min(k, len(d) - 1), j + 1)
    a, b = max(a, 0), min(b, len(d) - 1)
    if a == b:
        return np.array([1.0, 0.0])
    v = np.array([x[b] - x[a], y[b] - y[a]])
    norm = np.hypot(*v)
    return v / norm if norm > 0 else np.array([1.0, 0.0])


#: Track length [m] of fixes over which the curvature at an end is fitted, the least
#: length of fixes it needs, the tightest radius believed [m], the significance of the
#: curvature [standard errors] and the largest sideways bulge it may add [m].
_CURVE_SPAN_M = 300.0
_CURVE_MIN_FIXES_M = 120.0
_CURVE_MIN_RADIUS_M = 300.0
_CURVE_SIGMAS = 5.0
_CURVE_MAX_BULGE_M = 400.0


#: Curvature change over the span, as a share of the arc's curvature, from which the
#: end curvature is that of a clothoid fit (:func:`_end_curvature`).
_CLOTHOID_CHANGE = 0.8


def _end_curvature(d, x, y, end: int, sign: int, reach: float = 0.0) -> float:
    """Track curvature [1/m] at an end of the fixes, towards increasing distance.

    Least squares over the fixes within :data:`_CURVE_SPAN_M` inwards of the end: in
    the frame of the end heading (:func:`_heading`), the sideways offset ``q`` of each
    fix against its distance ``u`` along the track, ``q = a + b u + kappa u^2 / 2``.
    The cubic term (a clothoid, curvature changing along the span) is fitted too, and
    ``kappa`` is the curvature at the end fix.  ``kappa`` is kept only where it is
    significant (:data:`_CURVE_SIGMAS` standard
    errors from the fit's own residuals), else 0: on straight track the GPS noise
    made a curvature out of two chord headings and an extrapolation worse than the
    straight line (a review: 88 m median at 1450 m reach for DGPS noise).  It is
    clipped to 1/:data:`_CURVE_MIN_RADIUS_M` and to a bulge ``kappa reach^2 / 2`` of
    :data:`_CURVE_MAX_BULGE_M` over ``reach``.  0 where the fixes reach less than
    :data:`_CURVE_MIN_FIXES_M` inwards.  An outage that lasts to the end (or from the
    start) of a run is extrapolated along this arc (position source ``extrapolated``):
    a straight line left a 1500 m arc by 120 m after 600 m (an independently written
    recorder).
    """
    if sign > 0:
        lo = int(np.searchsorted(d, d[end] - _CURVE_SPAN_M))
        sel = slice(lo, end + 1)
    else:
        hi = int(np.searchsorted(d, d[end] + _CURVE_SPAN_M, side="right"))
        sel = slice(end, hi)
    dd, xx, yy = d[sel], x[sel], y[sel]
    if len(dd) < 8 or not float(np.ptp(dd)) >= _CURVE_MIN_FIXES_M:
        return 0.0
    h = _heading(d, x, y, end, -sign)
    u = (xx - x[end]) * h[0] + (yy - y[end]) * h[1]          # along the end heading
    q = -(xx - x[end]) * h[1] + (yy - y[end]) * h[0]         # to its left
    def fit(cols):
        A = np.column_stack(cols)
        coef, _, rank, _ = np.linalg.lstsq(A, q, rcond=None)
        if rank < A.shape[1]:
            return None
        res = q - A @ coef
        s2 = float(res @ res) / max(len(q) - A.shape[1], 1)
        return coef, np.linalg.pinv(A.T @ A) * s2

    base = [np.ones_like(u), u, 0.5 * u * u]
    # a clothoid (curvature linear in distance, the transition curves of railway
    # track) where its term is significant: kappa is then the curvature AT the end,
    # not the mean over the span; a track curve that ends just before the last fix had
    # its mean curvature extrapolated beyond it (126-184 m off after 600 m on the
    # straight that followed: a recorder written from the contract alone).  On a
    # steady arc the cubic term is noise and only widens the curvature's spread (1 Hz
    # GPS: 10 m instead of 3 m after 600 m), so the plain arc is kept there.
    chosen = fit(base)
    if chosen is None:
        return 0.0
    cubic = fit(base + [u ** 3 / 6.0])
    # ... and where the curvature it finds changes by more than 0.8 of the plain arc's
    # over the span: on a steady arc the end heading (a chord's) and the circle's
    # non-polynomial terms give it a change of 5-40 % (noise-free arcs of R = 1500 to
    # 600 m; more with 3 m of GPS noise), a curve ending inside the span 160 %
    if (cubic is not None
            and abs(cubic[0][3]) > _CURVE_SIGMAS * np.sqrt(max(cubic[1][3, 3], 0))
            and abs(cubic[0][3]) * float(np.ptp(u)) > _CLOTHOID_CHANGE * abs(chosen[0][2])):
        # the clothoid's end curvature only between 0 and the plain arc's (same sign,
        # never larger): past a transition curve the cubic overshoots through zero and
        # bent the straight the other way (2-3 x worse than the plain arc; a review)
        k_arc, k_end = float(chosen[0][2]), float(cubic[0][2])
        k_end = float(np.clip(k_end, min(0.0, k_arc), max(0.0, k_arc)))
        se_end = float(np.sqrt(max(cubic[1][2, 2], 0.0)))
        # and only where the end curvature differs from the plain arc's by more than
        # its own error: with 3 m of GPS noise on a steady arc the cubic is picked now
        # and then, and its end curvature is then no better than the arc's (a review:
        # p90 193 m against 129 m after 600 m on R = 600 m)
        if abs(k_end - k_arc) > _CURVE_SIGMAS * se_end:
            lim = 1.0 / _CURVE_MIN_RADIUS_M
            if reach > 0:
                lim = min(lim, 2.0 * _CURVE_MAX_BULGE_M / reach ** 2)
            return float(np.clip(k_end, -lim, lim))
    coef, cov = chosen
    kappa, se = float(coef[2]), float(np.sqrt(max(cov[2, 2], 0.0)))
    if not np.isfinite(kappa) or abs(kappa) <= _CURVE_SIGMAS * se:
        return 0.0
    lim = 1.0 / _CURVE_MIN_RADIUS_M
    if reach > 0:
        lim = min(lim, 2.0 * _CURVE_MAX_BULGE_M / reach ** 2)
    return float(np.clip(kappa, -lim, lim))


def _hermite_arc_factor(h0, h1) -> float:
    """Tangent length of a cubic Hermite bridge over its chord, so that it follows a
    circular arc between two headings (unit vectors ``h0``, ``h1``).

    The cubic closest to an arc of turn angle ``phi`` has end tangents of length
    ``4 R tan(phi / 4)`` (the Bezier handles ``4/3 R tan(phi / 4)``), that is
    ``2 tan(phi / 4) / sin(phi / 2)`` times the chord: 1 for a straight or gently
    curved gap (as the chord-long tangents before), 1.19 for a 95 degree turn, where
    the chord-long tangents cut the curve by 19 m on R = 400 m (a recorder written from
    the contract alone).  ``phi`` is clipped to 150 degrees.
    """
    phi = float(np.arccos(np.clip(h0[0] * h1[0] + h0[1] * h1[1], -1.0, 1.0)))
    phi = min(phi, np.radians(150.0))
    if phi < 1e-6:
        return 1.0
    return float(2.0 * np.tan(phi / 4.0) / np.sin(phi / 2.0))


def _arc(x0: float, y0: float, theta: float, kappa: float, s: np.ndarray):
    """Points at signed track distances ``s`` [m] along a circle (a line for kappa 0).

    From ``(x0, y0)`` with heading ``theta`` [rad] towards increasing distance.
    """
    s = np.asarray(s, dtype=float)
    if abs(kappa) < 1e-9:
        return x0 + s * np.cos(theta), y0 + s * np.sin(theta)
    return (x0 + (np.sin(theta + kappa * s) - np.sin(theta)) / kappa,
            y0 - (np.cos(theta + kappa * s) - np.cos(theta)) / kappa)


@lru_cache(maxsize=1)
def _rd_to_wgs84():
    from pyproj import Transformer

    return Transformer.from_crs("EPSG:28992", "EPSG:4326", always_xy=True)


def rd_to_wgs84(rd_x_m, rd_y_m) -> tuple[np.ndarray, np.ndarray]:
    """RD New (EPSG:28992) to WGS84 (EPSG:4326): returns (lat, lon) in degrees."""
    lon, lat = _rd_to_wgs84().transform(np.asarray(rd_x_m, float), np.asarray(rd_y_m, float))
    return np.asarray(lat), np.asarray(lon)
