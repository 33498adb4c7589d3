"""Processing configuration: every threshold and window in one documented place.

Defaults are what the pipeline uses unless a TOML file given with
``trispec-process run --config FILE`` overrides single keys (same names, one flat
table).  Every output records the configuration it was made with
(``OUT/provenance.json``).
"""

from __future__ import annotations

import dataclasses
import tomllib
from pathlib import Path

from ..model.errors import check_option
from .fit import FitConfig
from .representative import RepresentativeConfig
from .rheology.invert import CHOICES as RHEOLOGY_MODELS
from .rheology.prepare import MIN_SLIP_PCT
from .stats import HIGH_LIMIT, LOW_LIMIT


@dataclasses.dataclass(frozen=True)
class RheologyConfig:
    """Settings of the rheology stage (``rheology.csv``, thesis chapter 6).

    Attributes
    ----------
    model : {'auto', 'bl', 'eyring', 'maxwell'}
        The layer model fitted to each curve (``auto``: chosen per curve, see
        :mod:`trispec.pipeline.rheology.select`).
    min_slip_pct : float
        Slips below this [%] are left out of the inversion (the force filter shapes
        the start of a curve).

    The model-choice thresholds stay constants of
    :mod:`trispec.pipeline.rheology.select` (they are part of the method).
    """

    model: str = "auto"
    min_slip_pct: float = MIN_SLIP_PCT

    def __post_init__(self):
        check_option("model", self.model, RHEOLOGY_MODELS, ValueError)
        if not self.min_slip_pct >= 0:
            raise ValueError(f"Invalid min_slip_pct {self.min_slip_pct!r}: it must be >= 0.")


@dataclasses.dataclass(frozen=True)
class ClassLimits:
    """COF limits of the friction classes (thesis Table 5.3).

    Attributes
    ----------
    low : float
        Upper limit of ``low`` (0.07: braking from 140 km/h to standstill within the
        signal distance).
    high : float
        Lower limit of ``high`` (0.15: the value NS timetables assume).
    """

    low: float = LOW_LIMIT
    high: float = HIGH_LIMIT

    def __post_init__(self):
        if not (0 < self.low < self.high):
            raise ValueError(f"Invalid class limits low={self.low!r}, high={self.high!r}: "
                             "they must satisfy 0 < low < high.")


@dataclasses.dataclass(frozen=True)
class Config:
    """Pipeline settings (SI units unless the name says otherwise).

    Time base and filters
    ---------------------
    fs_hz : 1000.0
        Rate of the common time base: a uniform grid starting at the first force
        sample; every signal is interpolated onto it (the adcs rate of the recorder).
    force_window_s : 0.101
        Savitzky-Golay window of the force channels (101 samples at 1 kHz).
    force_polyorder : 3
    speed_window_s : 0.101
        Savitzky-Golay window of the differentiated pulse counts (speeds).
    speed_polyorder : 2
    peak_speed_window_s : 0.031
        Savitzky-Golay window of the measuring-wheel speed from which the largest slip
        of a cycle (``slip_max_pct``) is read.  The slip programme is a ramp up and down
        (thesis Fig. 5.18) with a corner at the top; a derivative filter of half width
        ``L`` rounds that corner by ``3/8 L`` times the ramp rate, 0.38 % slip for the
        101 ms window at 20 % in 1 s steps (0.17 % at the thesis' 13.75 % in 1.5 s).
        31 ms leaves 0.12 % at that extreme; the wheel counter's quantisation adds
        0.03 % of noise there; where the measured noise of that slip exceeds 0.1 %
        the maxima come from the ``speed_window_s`` slip
        (``trispec.pipeline.sync._usable_peak_slip``).  The train speed has no corner:
        its window is ``speed_window_s`` grown to hold 1000 encoder pulses, up to 0.5 s
        (:func:`trispec.pipeline.sync.train_speed_window`).
    stamp_window_s : 'auto'
        Time base of the counter and tacho logs.  ``'auto'`` decides per log and per
        steady stretch from the data whether the stamps are used as written (exact
        stamps of irregular samples) or regularised over 5 s (a steady clock stamped
        late or coarsely), see :func:`trispec.pipeline.sync.decide_time_base`.  A number
        overrides: the moving-mean window of
        :func:`trispec.pipeline.sync.regularise_stamps` [s], 0 for the stamps as written.
    despike_size : 7
        Median-filter length [samples] used to find single-sample spikes in forces.
    despike_threshold : 6.0
        A sample is a spike if it deviates from the running median by more than this
        many robust standard deviations (1.4826 MAD) of the whole channel.
    max_interp_gap_s : 0.1
        Gaps in any log up to this long are bridged by linear interpolation; longer
        gaps mark the affected samples, and cycles that hold them are ``data_gap``.

    Checks
    ------
    saturation_voltage_v : 10.0
        Charge-amplifier output limit; ``min_saturated_s`` or more at 99.9 % of it is
        ``force_saturated`` (isolated spike samples are not).
    min_saturated_s : 0.003
    wheel_down_fraction : 0.5
        The wheel is down where the smoothed Fz exceeds this fraction of the run's
        loaded level (the 90th percentile of Fz over samples above ``min_normal_load_n``).
    min_normal_load_n : 100.0
    min_train_speed_kmh : 20.0
        Below this the slip of a fixed Δv programme is ill-defined: ``too_slow``.  A
        cycle is too slow where its train speed (wheel down) reads below this by more
        than the speed's own measurement noise: 4 robust standard deviations of the
        cycle's speed about a parabola in time, at most 2 % of this limit
        (:func:`trispec.pipeline.cycles.speed_tolerance_kmh`; 0.03-0.1 km/h with the
        simulator's encoders).  A train run at the limit is then not rejected because
        one sample of quantisation ripple lies under it (a run at exactly 20 km/h lost
        all its curves before).
    max_train_speed_kmh : 250.0
        Pulse rates implying more than this are counter glitches.
    cor_tolerance : 0.05
        Relative disagreement tacho vs cor speed above which a cycle is
        ``speed_unreliable`` (median over the cycle; only when the cor log is usable).
    slip_hysteresis_pct : 1.0
        A slip excursion counts where |slip| exceeds this; flanks are found from the
        excursions (see ``trispec.pipeline.cycles``).
    min_slip_max_pct : 2.0
        A traction half that does not reach this slip is ``slip_too_small``.  Why a
        minimum: the classes of Table 5.3 compare the COF at half the largest slip, and
        for a programme much smaller than this, half of it lies in the creep region at
        the origin of the curve, where the COF says more about the programme than about
        the rail.  The comparison allows the measurement error of ``slip_max_pct``
        (:data:`trispec.pipeline.cycles.SLIP_MAX_TOLERANCE`, 5 %: ``slip_too_small``
        below 1.9 % for the default): the peak-speed filter rounds the programme's corner
        by ``3/8 L`` times the ramp rate (0.01 % at a 2 % programme) and the counters
        add a few hundredths of a per cent of noise, so a programme run at exactly the
        minimum reads 1.99 % as often as 2.01 % (6 of 15 curves of a 2 % programme
        were lost before).  A programme set at or above the minimum is kept; one set
        5 % or more below it is not.
    half_duration_tolerance : 0.3
        A half whose duration deviates from the run's median half by more than this
        fraction is ``not_monotonic`` (the four-step programme has equal steps).
    half_slip_band_pct : 1.0
        cof_half_slip is the mean of the rising and falling traction branch, each a
        least-squares line through the unfiltered (despiked) COF over slip_max/2 ± this
        band: about 250 samples per branch at 1 kHz and 8 %/s slip rate.
    zero_window_s : 0.06
        Half width of the window about each mid-cycle zero-slip point over which the
        unfiltered Fx is averaged to give the amplifier zero (see
        ``trispec.pipeline.cycles.fx_zero_drift``).
    signals_hz : 100.0
        Rate of the synchronised signals kept for exports (MCAP, velocity plots).
    tsv_decimation : 5
        Every n-th filtered sample goes into the curve TSV (200 Hz: ~600 rows a half).
    gps_bridge_max_m : 3000.0
        GPS gaps up to this odometer distance are bridged (Hermite curve through the
        positions and headings on both sides); longer ones leave the position empty.
    gps_smooth_s : 1.0
        Savitzky-Golay window for the RD positions (polyorder 2) within fixes.
    max_bad_line_fraction : 0.05
        A run whose required logs refuse more than this fraction of lines fails.

    Hostile values
    --------------
    max_stamp_outlier_s : 600.0
        The bulk of a log's stamps is the largest group of stamps with no step longer
        than this [s] between neighbours (sorted); stamps outside it (a clock glitch:
        1970, a day off) are refused and counted in the notes with their line numbers.
        Any stamp outside 1990-01-01..2100-01-01 is refused as well.
    max_run_s : 43200.0
        A run whose accepted force stamps span more than this [s] (12 h) fails with a
        message naming ``adcs.log`` instead of allocating its time grid.
    min_clock_jump_s : 1.0
        A step back of a log's stamps by more than this [s] is a clock jump (an NTP
        step, a reset), not jitter: the stretch the log covers twice is refused and
        counted (see ``trispec.pipeline.sync.clock_jumps``); smaller reversals are
        re-sorted as before.
    max_abs_voltage_v : 10.5
        Force samples with a voltage beyond this magnitude [V] (the amplifier's output
        cannot go there) are refused and counted; must be >= ``saturation_voltage_v``
        so that saturation at the limit itself is still found.
    gps_outlier_m : 30.0
        A fix farther than this [m] from the running median (over 21 fixes, ~2 s) of
        the fixes about it is dropped and counted (a GPS jump).  Fixes outside the RD
        area of the Netherlands (EPSG:28992) are dropped as well; if most are, the
        run gets no positions and a note says so.

    Sections (TOML tables of the same name)
    ---------------------------------------
    fit : FitConfig
        The Eq. 5.2 batch fit (:class:`trispec.pipeline.fit.FitConfig`), ``[fit]``.
    representative : RepresentativeConfig
        The representative curves (:class:`trispec.pipeline.representative.
        RepresentativeConfig`), ``[representative]``.
    classes : ClassLimits
        The COF limits of the friction classes (thesis Table 5.3), ``[classes]``.
    rheology : RheologyConfig
        The rheology stage, ``[rheology]``.
    """

    fs_hz: float = 1000.0
    force_window_s: float = 0.101
    force_polyorder: int = 3
    speed_window_s: float = 0.101
    speed_polyorder: int = 2
    peak_speed_window_s: float = 0.031
    stamp_window_s: float | str = "auto"
    despike_size: int = 7
    despike_threshold: float = 6.0
    max_interp_gap_s: float = 0.1
    saturation_voltage_v: float = 10.0
    min_saturated_s: float = 0.003
    wheel_down_fraction: float = 0.5
    min_normal_load_n: float = 100.0
    min_train_speed_kmh: float = 20.0
    max_train_speed_kmh: float = 250.0
    cor_tolerance: float = 0.05
    slip_hysteresis_pct: float = 1.0
    min_slip_max_pct: float = 2.0
    half_duration_tolerance: float = 0.3
    half_slip_band_pct: float = 1.0
    zero_window_s: float = 0.06
    signals_hz: float = 100.0
    tsv_decimation: int = 5
    gps_bridge_max_m: float = 3000.0
    gps_smooth_s: float = 1.0
    max_bad_line_fraction: float = 0.05
    max_stamp_outlier_s: float = 600.0
    max_run_s: float = 43200.0
    min_clock_jump_s: float = 1.0
    max_abs_voltage_v: float = 10.5
    gps_outlier_m: float = 30.0
    fit: FitConfig = dataclasses.field(default_factory=FitConfig)
    representative: RepresentativeConfig = dataclasses.field(
        default_factory=RepresentativeConfig)
    classes: ClassLimits = dataclasses.field(default_factory=lambda: ClassLimits())
    rheology: RheologyConfig = dataclasses.field(default_factory=lambda: RheologyConfig())

    def __post_init__(self):
        for name in _POSITIVE:
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not v > 0:
                raise ValueError(f"Invalid {name} {v!r}: it must be a number > 0.")
        if not self.max_abs_voltage_v >= self.saturation_voltage_v:
            raise ValueError(f"Invalid max_abs_voltage_v {self.max_abs_voltage_v!r}: it must "
                             f"be >= saturation_voltage_v ({self.saturation_voltage_v!r}).")
        w = self.stamp_window_s
        ok = w == "auto" or (isinstance(w, (int, float)) and not isinstance(w, bool)
                             and w >= 0 and w == w)
        if not ok:
            raise ValueError(f"Invalid stamp_window_s {w!r}. Allowed values are 'auto' or a "
                             "number of seconds >= 0 (0: the stamps as written).")

    @classmethod
    def from_toml(cls, path: str | Path) -> "Config":
        """Defaults overridden by a TOML file: top-level keys, and the sections
        ``[fit]``, ``[representative]``, ``[classes]``, ``[rheology]`` with the keys of
        their class.

        Raises ``ValueError`` naming the file and the unknown key or bad value.
        """
        with open(path, "rb") as fh:
            doc = tomllib.load(fh)
        return cls.from_dict(doc, where=str(path))

    @classmethod
    def from_dict(cls, doc: dict, where: str = "configuration") -> "Config":
        """Defaults overridden by a (nested) mapping, as :meth:`from_toml` reads it."""
        names = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(doc) - names)
        if unknown:
            raise ValueError(f"{where}: unknown configuration keys {unknown}. "
                             f"Allowed keys are {sorted(names)}.")
        values = dict(doc)
        for section, kind in _SECTIONS.items():
            if section not in values:
                continue
            sub = values[section]
            if not isinstance(sub, dict):
                raise ValueError(f"{where}: [{section}] must be a table of "
                                 f"{kind.__name__} keys, got {sub!r}.")
            allowed = {f.name: f for f in dataclasses.fields(kind)}
            bad = sorted(set(sub) - set(allowed))
            if bad:
                raise ValueError(f"{where}: unknown keys {bad} in [{section}]. Allowed keys "
                                 f"are {sorted(allowed)}.")
            conv = {k: tuple(v) if isinstance(v, list) else v for k, v in sub.items()}
            try:
                values[section] = dataclasses.replace(kind(), **conv)
            except (TypeError, ValueError) as exc:
                raise ValueError(f"{where}: [{section}]: {exc}") from None
        try:
            return cls(**values)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"{where}: {exc}") from None

    def as_dict(self) -> dict:
        """Plain dictionary for provenance records."""
        return dataclasses.asdict(self)


#: Settings that must be numbers > 0 (a zero rate or window cannot be processed).
_POSITIVE = ("fs_hz", "force_window_s", "speed_window_s", "peak_speed_window_s",
             "despike_size", "despike_threshold", "max_interp_gap_s", "saturation_voltage_v",
             "min_saturated_s", "wheel_down_fraction", "max_train_speed_kmh", "cor_tolerance",
             "slip_hysteresis_pct", "min_slip_max_pct", "half_duration_tolerance",
             "half_slip_band_pct", "zero_window_s", "signals_hz", "tsv_decimation",
             "gps_bridge_max_m", "gps_smooth_s", "max_bad_line_fraction",
             "max_stamp_outlier_s", "max_run_s", "min_clock_jump_s", "max_abs_voltage_v",
             "gps_outlier_m")

#: The nested sections of :class:`Config` and their classes.
_SECTIONS = {"fit": FitConfig, "representative": RepresentativeConfig,
             "classes": ClassLimits, "rheology": RheologyConfig}
