"""Configuration of the TriSpec recorder simulator: realities, nights, curve classes.

Everything the simulator does is decided by a :class:`SimConfig` and its seed; the
same configuration always gives a byte-identical campaign.
"""

from __future__ import annotations

import dataclasses
import datetime as _dt
from dataclasses import dataclass, field, fields

from .tracks import TRACKS

__all__ = [
    "CurveClass",
    "CURVE_CLASSES",
    "DEFAULT_CLASS_MIX",
    "GPS_RATES_HZ",
    "NightSpec",
    "RECORDER_FIELDS",
    "Realities",
    "RecorderSettings",
    "STAMP_KINDS",
    "STAMP_LOGS",
    "SimConfig",
    "SimConfigError",
]


class SimConfigError(ValueError):
    """A simulator configuration value is not allowed."""


@dataclass(frozen=True)
class Realities:
    """Switches for the field realities of trispec-format.md part C.

    Every field is a boolean; ``True`` makes the simulator produce that reality in
    every run of the campaign (items described as "in some run/log" pick their run
    or log at random, with at least one occurrence per run where the run is long
    enough).  ``Realities.none()`` gives clean logs: regular monotonic unique stamps,
    no gaps, no garbage, noise-free forces, constant train speed, all files present.
    """

    vibration_noise: bool = True
    """Broadband vibration noise on the three force channels (white, plus a component at
    the measuring-wheel rotation frequency; Fx std ~0.03 Fz) and a slow +-5 % variation
    of Fz."""
    spikes: bool = True
    """Occasional single-sample spikes of several volts on the force channels."""
    zero_drift: bool = True
    """Slow drift of the charge-amplifier zeros (up to +-0.05 V on fx)."""
    wheel_lifts: bool = True
    """Switch-detector lifts in the middle of cycles; an operator lift over whole cycles."""
    speed_changes: bool = True
    """Train accelerates and brakes; a station stop (wheel lifted below ~45 km/h) in
    runs >= ~90 s; a slow order to 15 km/h with the wheel down (too_slow) in runs >= 240 s."""
    time_jitter: bool = True
    """Stamp jitter (stamp kind ``"stamp_jitter"``): the log is sampled on its regular
    grid and its values are those of the grid time, but every stamp is off by
    U(-a, a) with a = U(50, 200) us per log.  Applies to every log (frame logs
    included); with ``sampling_jitter`` also on, see there."""
    sampling_jitter: bool = False
    """Polling jitter (stamp kind ``"sampling_jitter"``): the samples of the signal logs
    are taken at irregular times, nominal + N(0, sigma) clipped to +-0.45 of the period
    (order kept), and stamped exactly (to the microsecond) at that true time; the
    values are the signals at the true time (counters = floor(revolutions(t) x pulses
    per rev), forces interpolated from the 1 kHz master signals).  sigma is drawn
    per log, U(0.2, 0.8) ms for counters.log, tacho.log and wissel.gpslog, 50 us for
    adcs.log; the frame logs stay regular.  When ``time_jitter`` is on too, every
    signal log gets one of the two kinds at random, counters.log and tacho.log
    always different ones (frame logs keep the stamp jitter).  Off by default (not
    in ``Realities()``); on in ``Realities.all()``.  ``NightSpec.log_stamps`` sets
    the kinds of chosen logs explicitly."""
    millisecond_stamps: bool = False
    """One of counters.log and tacho.log (chosen at random per run) stamped to the
    millisecond by a logger that reads its clock up to 1 ms after the sample (the stamp
    is floor((t + U(0, 1 ms)) / 1 ms), within the format's 1 to 6 fractional digits):
    +-1 ms of stamp error on a log the speeds are differentiated from; the run then
    starts on a half millisecond.  ``NightSpec.millisecond_logs`` chooses the logs
    explicitly (both, for instance).  Off by default (not in ``Realities()``): the
    thesis recorder resolves the microsecond; on in ``Realities.all()``."""
    duplicated_stamps: bool = True
    """Repeated lines and pairs of lines with the same stamp but different values."""
    dropped_samples: bool = True
    """Random single lines missing in the signal logs."""
    short_gaps: bool = True
    """Blocks of 10..40 ms of lines missing in the signal logs (cycles stay valid)."""
    counter_wrap: bool = True
    """Counter start values chosen so that every 32-bit counter wraps mid-run."""
    counter_glitch: bool = True
    """One absurd (random 32-bit) value in one counter line."""
    gps_outage: bool = True
    """20..60 s (at most 40 % of the run) with fix = 0 and empty RD fields."""
    dgps_fallback: bool = True
    """Stretches with fix = 1 (GPS, ~3 m noise) instead of 2 (DGPS, ~0.5 m)."""
    truncated_last_line: bool = True
    """The last line of some signal logs is cut mid-field (power cut)."""
    garbage_line: bool = True
    """One line of random junk bytes inside some signal logs."""
    missing_optional_files: bool = True
    """run.toml absent; camera-1 AVI files absent too (1.log stays) unless the run also
    shows missing_avi_segment or unreadable_avi_segment, which need them.  (A night
    calibration override is absent simply in the nights that have none.)"""
    dropped_frames: bool = True
    """Frame numbers missing from N.log and from the AVI alike."""
    missing_avi_segment: bool = True
    """A middle camera-1 segment file is absent."""
    unreadable_avi_segment: bool = True
    """A camera-1 segment file holds garbage bytes."""
    partial_cycles: bool = True
    """The recording starts and stops in the middle of a cycle."""
    force_saturation: bool = True
    """fx_V clips at the +-10 V amplifier limit for ~0.2 s inside one cycle."""
    no_header: bool = True
    """Some logs written by old firmware without a header line."""
    lf_line_endings: bool = True
    """Some logs end their lines in LF instead of CRLF."""
    varied_fraction_digits: bool = True
    """Some logs write stamps with trailing zeros of the fraction dropped (1..6 digits)."""
    long_gap: bool = True
    """A 0.5 s gap in adcs.log inside one cycle: that cycle is invalid (data_gap)."""

    @classmethod
    def all(cls) -> "Realities":
        """Every reality switched on."""
        return cls(**{f.name: True for f in fields(cls)})

    @classmethod
    def none(cls) -> "Realities":
        """Every reality switched off: clean logs."""
        return cls(**{f.name: False for f in fields(cls)})

    @classmethod
    def names(cls) -> list[str]:
        """Return the field names, in declaration order."""
        return [f.name for f in fields(cls)]

    @classmethod
    def only(cls, *names: str) -> "Realities":
        """Only the named realities on, e.g. ``Realities.only("spikes", "short_gaps")``."""
        cls._check(names)
        return cls(**{f.name: f.name in names for f in fields(cls)})

    @classmethod
    def parse(cls, spec: "str | Realities | None") -> "Realities":
        """``"all"``, ``"none"`` or a comma list of field names (those switched on)."""
        if isinstance(spec, Realities):
            return spec
        if spec is None or spec == "all":
            return cls.all()
        if spec == "none" or spec == "":
            return cls.none()
        names = tuple(s.strip() for s in str(spec).split(",") if s.strip())
        return cls.only(*names)

    def on(self) -> list[str]:
        """Names of the realities switched on."""
        return [n for n in self.names() if getattr(self, n)]

    def replace(self, **changes: bool) -> "Realities":
        """Return a copy with some switches changed."""
        self._check(changes)
        return dataclasses.replace(self, **changes)

    @classmethod
    def _check(cls, names) -> None:
        bad = [n for n in names if n not in cls.names()]
        if bad:
            raise SimConfigError(
                f"Invalid reality name(s) {bad}. Allowed values are {cls.names()}, "
                "or 'all' / 'none'."
            )


@dataclass(frozen=True)
class CurveClass:
    """Distribution of the Eq. 5.2 parameters of one traction-curve class.

    ``a ~ N(a, a_sd)`` (truncated to >= 0.02), ``b ~ N(b, b_sd)``,
    ``c ~ N(c, c_rel_sd * c)`` (truncated to >= 1).
    """

    a: float
    b: float
    c: float
    a_sd: float
    b_sd: float = 0.1
    c_rel_sd: float = 0.1


# Thesis Table 5.5 (means of a#, b#, c#) with the +- spread of the maximum COF of
# Table 5.4 as the standard deviation of a.
CURVE_CLASSES: dict[str, CurveClass] = {
    "High 1": CurveClass(a=0.37, b=0.98, c=7.58, a_sd=0.053),
    "High 2": CurveClass(a=0.30, b=1.03, c=4.98, a_sd=0.038),
    "High 3": CurveClass(a=0.18, b=1.28, c=6.19, a_sd=0.031),
    "Medium": CurveClass(a=0.11, b=1.05, c=5.94, a_sd=0.024),
    "Low": CurveClass(a=0.065, b=0.83, c=5.16, a_sd=0.018),
}

DEFAULT_CLASS_MIX: tuple[str, ...] = ("High 1", "High 2", "High 3", "Medium", "Low")


STAMP_KINDS: tuple[str, ...] = ("exact", "stamp_jitter", "sampling_jitter", "late_reads")
"""How a log's stamps relate to its samples: ``exact`` (regular grid, exact stamps),
``stamp_jitter`` (regular grid, stamps off: reality ``time_jitter``),
``sampling_jitter`` (irregular sample times, exact stamps: reality ``sampling_jitter``),
``late_reads`` (regular grid, a logger that reads its clock late: every stamp late by
an exponential delay of mean 0.1-0.2 period, capped at 0.8 period; only by
``NightSpec.log_stamps``, never drawn by the realities, so that other campaigns keep
their random draws)."""
STAMP_LOGS: tuple[str, ...] = ("adcs.log", "counters.log", "tacho.log", "wissel.gpslog")
"""The signal logs whose stamp kind and millisecond stamping can be chosen per run."""
GPS_RATES_HZ: tuple[int, ...] = (2, 4, 5, 8, 10, 20, 25, 40, 50)
"""Allowed ``gps_rate_hz``: divisors of the 1 kHz master rate from 2 to 50 Hz."""
RECORDER_FIELDS: tuple[str, ...] = ("step_s", "train_speed_kmh", "delta_v_kmh",
                                    "delta_v_spread_kmh", "normal_force_n", "adcs_rate_hz",
                                    "gps_rate_hz")
"""The recorder settings a night may override per run (``NightSpec.run_recorders``);
``slip_max_pct`` is accepted there too (see :meth:`RecorderSettings.resolve`)."""


@dataclass(frozen=True)
class RecorderSettings:
    """The recorder settings of one run (trispec-format.md part C: they vary between
    campaigns and runs).

    Parameters
    ----------
    step_s : float
        Time of one of the four steps of a measuring cycle [s], 1.0 to 2.0 (a cycle
        lasts ``4 step_s``).
    train_speed_kmh : float
        Nominal train speed [km/h], 30 to 108.
    delta_v_kmh : float
        Cycle amplitude of the wheel-rail speed difference [km/h]; each run draws its
        own amplitude in ``delta_v_kmh +- delta_v_spread_kmh``.  The largest nominal
        slip ``100 (delta_v_kmh + delta_v_spread_kmh) / train_speed_kmh`` must not
        exceed 20 % (16 km/h at 80 km/h with no spread).
    delta_v_spread_kmh : float
        Half width of the per-run spread of the amplitude [km/h], >= 0 and below
        ``delta_v_kmh``.
    normal_force_n : float
        Normal-force set point of the air cylinder [N], 300 to 3000 (1200 N is the
        load of thesis section 6).
    adcs_rate_hz : float
        True sample rate of adcs.log [Hz], 999.5 to 1000.5 (the ADC clock up to
        +-0.05 % off nominal): sample ``k`` is taken at ``k / adcs_rate_hz`` after
        START and stamped exactly (the stamps tell the truth); the forces are
        interpolated from the 1 kHz master signals.
    gps_rate_hz : float
        Rate of wissel.gpslog [Hz], one of :data:`GPS_RATES_HZ` (10 is nominal).
    """

    step_s: float = 1.5
    train_speed_kmh: float = 80.0
    delta_v_kmh: float = 11.0
    delta_v_spread_kmh: float = 1.0
    normal_force_n: float = 1200.0
    adcs_rate_hz: float = 1000.0
    gps_rate_hz: float = 10.0

    @property
    def slip_max_pct(self) -> float:
        """Largest nominal traction slip [%]: ``100 (dv + spread) / v`` at the set speed."""
        return 100.0 * (self.delta_v_kmh + self.delta_v_spread_kmh) / self.train_speed_kmh

    @property
    def gps_decimation(self) -> int:
        """Master-grid (1 kHz) samples per wissel.gpslog line."""
        return int(round(1000.0 / self.gps_rate_hz))

    @classmethod
    def resolve(cls, base: "RecorderSettings", changes: dict | None,
                where: str = "") -> "RecorderSettings":
        """Return ``base`` with ``changes`` applied, validated.

        Parameters
        ----------
        base : RecorderSettings
            The settings the changes apply to (the campaign's).
        changes : dict or None
            ``{field: value}`` for fields of :data:`RECORDER_FIELDS`, or
            ``slip_max_pct``: the largest nominal slip [%], which sets
            ``delta_v_kmh = slip_max_pct / 100 x train_speed_kmh`` (of the changed
            settings) and, unless given, ``delta_v_spread_kmh = 0``; it excludes
            ``delta_v_kmh``.
        where : str
            Prefix of the error messages (e.g. the night and run).

        Returns
        -------
        RecorderSettings

        Raises
        ------
        SimConfigError
            Unknown field, or a value outside its range.
        """
        changes = dict(changes or {})
        allowed = list(RECORDER_FIELDS) + ["slip_max_pct"]
        bad = [k for k in changes if k not in allowed]
        if bad:
            raise SimConfigError(
                f"{where}invalid recorder setting(s) {bad}. Allowed values are {allowed}."
            )
        slip = changes.pop("slip_max_pct", None)
        try:
            vals = {k: float(v) for k, v in changes.items()}
            slip = None if slip is None else float(slip)
        except (TypeError, ValueError):
            raise SimConfigError(
                f"{where}recorder settings must be numbers, got {changes}."
            ) from None
        if slip is not None:
            if "delta_v_kmh" in vals:
                raise SimConfigError(
                    f"{where}give slip_max_pct or delta_v_kmh, not both."
                )
            v = vals.get("train_speed_kmh", base.train_speed_kmh)
            vals["delta_v_kmh"] = slip / 100.0 * v
            vals.setdefault("delta_v_spread_kmh", 0.0)
        out = dataclasses.replace(base, **vals)
        out.check(where)
        return out

    def check(self, where: str = "") -> None:
        """Raise :class:`SimConfigError` if a setting lies outside its range."""
        if not (1.0 <= self.step_s <= 2.0):
            raise SimConfigError(f"{where}step_s must be within 1.0..2.0 s, got {self.step_s}.")
        if not (30.0 <= self.train_speed_kmh <= 108.0):
            raise SimConfigError(
                f"{where}train_speed_kmh must be within 30..108, got {self.train_speed_kmh}."
            )
        if self.delta_v_kmh <= 0:
            raise SimConfigError(f"{where}delta_v_kmh must be > 0, got {self.delta_v_kmh}.")
        if not (0.0 <= self.delta_v_spread_kmh < self.delta_v_kmh):
            raise SimConfigError(
                f"{where}delta_v_spread_kmh must be within 0..delta_v_kmh "
                f"({self.delta_v_kmh}), got {self.delta_v_spread_kmh}."
            )
        if self.slip_max_pct > 20.0 + 1e-9:
            raise SimConfigError(
                f"{where}the largest nominal slip 100 (delta_v_kmh + delta_v_spread_kmh) / "
                f"train_speed_kmh must be <= 20 %, got {self.slip_max_pct:.4g} % "
                f"(delta_v_kmh {self.delta_v_kmh}, delta_v_spread_kmh "
                f"{self.delta_v_spread_kmh}, train_speed_kmh {self.train_speed_kmh})."
            )
        if not (300.0 <= self.normal_force_n <= 3000.0):
            raise SimConfigError(
                f"{where}normal_force_n must be within 300..3000 N, got {self.normal_force_n}."
            )
        if not (999.5 <= self.adcs_rate_hz <= 1000.5):
            raise SimConfigError(
                f"{where}adcs_rate_hz must be within 999.5..1000.5 (+-0.05 % of 1 kHz), "
                f"got {self.adcs_rate_hz}."
            )
        if self.gps_rate_hz not in GPS_RATES_HZ:
            raise SimConfigError(
                f"{where}invalid gps_rate_hz {self.gps_rate_hz}. Allowed values are "
                f"{list(GPS_RATES_HZ)} (divisors of the 1 kHz master rate)."
            )


@dataclass(frozen=True)
class NightSpec:
    """One measuring night.

    Parameters
    ----------
    name : str
        Night directory name, ``YYYY-MM-DD_<track>``; the date is the evening the
        night starts (runs after midnight keep the night's name).
    track : str
        Key of :data:`trispec.simulator.tracks.TRACKS`.
    runs : int
        Number of START..STOP runs.
    classes : tuple of str
        Curve classes (keys of ``SimConfig.curve_classes``) the night's cycles draw from.
    calibration_override : dict or None
        Keys of the campaign ``calibration.toml`` to override in the night's own
        ``calibration.toml``, as ``{"force": {"fx_newton_per_volt": 410.0}}``; the
        night's signals are generated with the overridden constants.
    run_realities : dict or None
        ``{run_index: Realities}`` overriding the campaign realities for some runs.
    run_durations_s : tuple of float or None
        Per-run STOP times [s] overriding ``SimConfig.run_duration_s``.
    video_runs : tuple of int or None
        Indices of the runs that get camera-1 AVI files (when ``SimConfig.video``);
        ``None``: every run.  The other runs keep ``1.log`` without AVI files, which
        the format allows (A.2).
    run_recorders : dict or None
        ``{run_index: {setting: value}}`` overriding the campaign's recorder settings
        for some runs: keys of :data:`RECORDER_FIELDS` (``step_s``,
        ``train_speed_kmh``, ``delta_v_kmh``, ``delta_v_spread_kmh``,
        ``normal_force_n``, ``adcs_rate_hz``, ``gps_rate_hz``) or ``slip_max_pct``
        (see :meth:`RecorderSettings.resolve`); unnamed settings stay the campaign's.
    log_stamps : dict or None
        ``{run_index: {log_name: kind}}`` with ``log_name`` in :data:`STAMP_LOGS` and
        ``kind`` in :data:`STAMP_KINDS`: the stamp kind of those logs in that run,
        whatever the run's ``time_jitter`` / ``sampling_jitter`` switches say (the
        logs not named follow the switches).  E.g. ``{0: {"counters.log":
        "sampling_jitter", "tacho.log": "exact"}}``.
    millisecond_logs : dict or None
        ``{run_index: tuple of log_name}``: exactly these logs of :data:`STAMP_LOGS`
        get millisecond stamps in that run (see ``Realities.millisecond_stamps``),
        whatever the run's ``millisecond_stamps`` switch says; ``()`` gives none.
        ``{0: ("counters.log", "tacho.log")}`` stamps both to the millisecond, as
        the recorder before per-log stamping did.
    """

    name: str
    track: str
    runs: int = 2
    classes: tuple[str, ...] = DEFAULT_CLASS_MIX
    calibration_override: dict | None = None
    run_realities: dict | None = None
    run_durations_s: tuple | None = None
    video_runs: tuple | None = None
    run_recorders: dict | None = None
    log_stamps: dict | None = None
    millisecond_logs: dict | None = None

    def __post_init__(self):
        if self.track not in TRACKS:
            raise SimConfigError(
                f"Invalid track {self.track!r} for night {self.name!r}. "
                f"Allowed values are {sorted(TRACKS)}."
            )
        try:
            _dt.date.fromisoformat(self.name[:10])
        except ValueError:
            raise SimConfigError(
                f"Invalid night name {self.name!r}: it must start with a date YYYY-MM-DD."
            ) from None
        if int(self.runs) < 1:
            raise SimConfigError(f"Night {self.name!r}: runs must be >= 1, got {self.runs}.")
        object.__setattr__(self, "classes", tuple(self.classes))
        if self.run_durations_s is not None:
            d = tuple(float(x) for x in self.run_durations_s)
            if len(d) != self.runs or min(d) < 10:
                raise SimConfigError(
                    f"Night {self.name!r}: run_durations_s needs {self.runs} values >= 10 s, "
                    f"got {self.run_durations_s}."
                )
            object.__setattr__(self, "run_durations_s", d)
        if self.video_runs is not None:
            object.__setattr__(self, "video_runs", tuple(int(i) for i in self.video_runs))
        for what in ("run_recorders", "log_stamps", "millisecond_logs"):
            table = getattr(self, what)
            if table is None:
                continue
            if not isinstance(table, dict):
                raise SimConfigError(
                    f"Night {self.name!r}: {what} must be a dict {{run_index: ...}}, "
                    f"got {table!r}."
                )
            bad = [k for k in table if not (isinstance(k, int) and 0 <= k < self.runs)]
            if bad:
                raise SimConfigError(
                    f"Night {self.name!r}: invalid run index(es) {bad} in {what}. "
                    f"Allowed values are 0..{self.runs - 1}."
                )
        for ri, per_log in (self.log_stamps or {}).items():
            if not isinstance(per_log, dict):
                raise SimConfigError(
                    f"Night {self.name!r}: log_stamps[{ri}] must be a dict "
                    f"{{log_name: kind}}, got {per_log!r}."
                )
            bad = [n for n in per_log if n not in STAMP_LOGS]
            if bad:
                raise SimConfigError(
                    f"Night {self.name!r}: invalid log name(s) {bad} in log_stamps[{ri}]. "
                    f"Allowed values are {list(STAMP_LOGS)}."
                )
            bad = [k for k in per_log.values() if k not in STAMP_KINDS]
            if bad:
                raise SimConfigError(
                    f"Night {self.name!r}: invalid stamp kind(s) {bad} in log_stamps[{ri}]. "
                    f"Allowed values are {list(STAMP_KINDS)}."
                )
        if self.millisecond_logs is not None:
            ms = {}
            for ri, names in self.millisecond_logs.items():
                names = (names,) if isinstance(names, str) else tuple(names)
                bad = [n for n in names if n not in STAMP_LOGS]
                if bad:
                    raise SimConfigError(
                        f"Night {self.name!r}: invalid log name(s) {bad} in "
                        f"millisecond_logs[{ri}]. Allowed values are {list(STAMP_LOGS)}."
                    )
                ms[ri] = names
            object.__setattr__(self, "millisecond_logs", ms)

    @property
    def date(self) -> _dt.date:
        """The evening date of the night."""
        return _dt.date.fromisoformat(self.name[:10])


_TRACK_ORDER = ("hoekselijn", "zeeuwselijn", "utrecht_arnhem")


@dataclass(frozen=True)
class SimConfig:
    """Everything the simulator needs; see the module docs of ``trispec.simulator``.

    Units: seconds, km/h for speeds (as the operator sets them), N for forces.
    ``delta_v_kmh`` is the cycle amplitude (max slip ``100 delta_v / v_t``, 13.75 % at
    80 km/h; thesis Fig. 5.20 shows 70..90 km/h); each run varies it by
    ``+-delta_v_spread_kmh``.  ``normal_force_n`` 1200 N is the load of thesis
    section 6 (R_wx = R_wy = 50 mm).  ``step_s``, ``train_speed_kmh``,
    ``delta_v_kmh``, ``delta_v_spread_kmh``, ``normal_force_n``, ``adcs_rate_hz`` and
    ``gps_rate_hz`` are the campaign's recorder settings (ranges and meaning in
    :class:`RecorderSettings`); ``NightSpec.run_recorders`` overrides them per run.
    ``spectral_scene`` chooses what the camera-2/3 frames show when ``spectral_video``
    is on (:data:`trispec.simulator.spectra.SCENES`: ``pattern``, the default moving
    sine pattern; ``layers``, rail-head spectra of the friction-setting layer;
    ``layers_no_information``, the same layers mixed independently of friction);
    ``spectral_noise`` scales their sensor noise (1 = a ~12-bit camera; 0..10).
    Neither changes any other file of the campaign or the truth.
    """

    seed: int = 0
    nights: tuple[NightSpec, ...] = ()
    run_duration_s: float = 120.0
    train_speed_kmh: float = 80.0
    delta_v_kmh: float = 11.0
    delta_v_spread_kmh: float = 1.0
    step_s: float = 1.5
    normal_force_n: float = 1200.0
    adcs_rate_hz: float = 1000.0
    gps_rate_hz: float = 10.0
    realities: Realities = field(default_factory=Realities.all)
    video: bool = True
    spectral_video: bool = False
    spectral_scene: str = "pattern"
    spectral_noise: float = 1.0
    frames_per_segment: int = 250
    jpeg_quality: int = 50
    curve_classes: dict = field(default_factory=lambda: dict(CURVE_CLASSES))

    def __post_init__(self):
        object.__setattr__(self, "nights", tuple(self.nights))
        object.__setattr__(self, "realities", Realities.parse(self.realities))
        if not self.nights:
            raise SimConfigError("SimConfig.nights is empty: give at least one NightSpec.")
        names = [n.name for n in self.nights]
        if len(set(names)) != len(names):
            raise SimConfigError(f"Night names must be unique, got {names}.")
        for n in self.nights:
            bad = [c for c in n.classes if c not in self.curve_classes]
            if bad or not n.classes:
                raise SimConfigError(
                    f"Night {n.name!r}: invalid curve classes {bad or list(n.classes)}. "
                    f"Allowed values are {sorted(self.curve_classes)}."
                )
        if self.run_duration_s < 10:
            raise SimConfigError(f"run_duration_s must be >= 10 s, got {self.run_duration_s}.")
        self.recorder.check()
        for n in self.nights:
            for ri in n.run_recorders or {}:
                self.recorder_for(n, ri)
        from .spectra import SCENES

        if self.spectral_scene not in SCENES:
            raise SimConfigError(
                f"Invalid spectral_scene {self.spectral_scene!r}. Allowed values are "
                f"{list(SCENES)}."
            )
        if not (0.0 <= float(self.spectral_noise) <= 10.0):
            raise SimConfigError(
                f"spectral_noise must be within 0..10, got {self.spectral_noise}."
            )
        if self.spectral_scene != "pattern" and not self.spectral_video:
            raise SimConfigError(
                f"spectral_scene={self.spectral_scene!r} needs spectral_video=True."
            )
        if self.frames_per_segment < 2:
            raise SimConfigError(
                f"frames_per_segment must be >= 2, got {self.frames_per_segment}."
            )

    # ------------------------------------------------------------------ presets
    @classmethod
    def small(cls, seed: int = 2008) -> "SimConfig":
        """Build the sample_data campaign: 2 nights x 2 runs, camera-1 video in two runs.

        Night 1 (hoekselijn) uses the campaign calibration; night 2 (zeeuwselijn)
        overrides ``fx_newton_per_volt = 410.0``.  Runs 1-3 stop after 18 s (three
        complete cycles) with the physical realities only (vibration noise, spikes,
        zero drift, time jitter, DGPS falling back to GPS); the last run (night 2,
        run 2) is 27 s long with every part-C reality on (but ``sampling_jitter``, and
        with counters.log and tacho.log both stamped to the millisecond: the recorder
        sample_data was made with) and the only camera-1 video (JPEG quality 30,
        segments of 125 frames, one missing, one unreadable).
        The runs are short to keep the sample under 8 MB: one second of recording is
        ~66 kB of logs and ~100 kB of MJPG video.
        """
        base = Realities.only(
            "vibration_noise", "spikes", "zero_drift", "time_jitter", "dgps_fallback"
        )
        nights = (
            NightSpec("2008-10-14_hoekselijn", "hoekselijn", runs=2,
                      run_durations_s=(18.0, 18.0), video_runs=()),
            NightSpec(
                "2008-11-04_zeeuwselijn",
                "zeeuwselijn",
                runs=2,
                calibration_override={"force": {"fx_newton_per_volt": 410.0}},
                run_realities={1: Realities.all().replace(sampling_jitter=False)},
                run_durations_s=(18.0, 27.0),
                video_runs=(1,),
                millisecond_logs={1: ("counters.log", "tacho.log")},
            ),
        )
        return cls(seed=seed, nights=nights, run_duration_s=18.0, realities=base, video=True,
                   frames_per_segment=125, jpeg_quality=30)

    @classmethod
    def default(cls, seed: int = 2008) -> "SimConfig":
        """Three nights (one per track), 3 runs of 120 s each, all realities on."""
        return cls.from_options(seed=seed, nights=3, runs_per_night=3, duration_s=120.0)

    @classmethod
    def from_options(
        cls,
        seed: int = 0,
        nights: int = 2,
        runs_per_night: int = 2,
        duration_s: float = 120.0,
        realities: "str | Realities" = "all",
        video: bool = True,
        spectral_video: bool = False,
        step_s: float = 1.5,
        spectral_scene: str = "pattern",
        spectral_noise: float = 1.0,
        train_speed_kmh: float = 80.0,
        delta_v_kmh: float | None = None,
        delta_v_spread_kmh: float | None = None,
        slip_max_pct: float | None = None,
        normal_force_n: float = 1200.0,
        adcs_rate_hz: float = 1000.0,
        gps_rate_hz: float = 10.0,
    ) -> "SimConfig":
        """Build a configuration from plain options (what the CLI passes).

        Nights cycle over the tracks hoekselijn, zeeuwselijn, utrecht_arnhem, one week
        apart from 2008-10-14; the second night overrides ``fx_newton_per_volt``.

        Parameters
        ----------
        seed, nights, runs_per_night, duration_s, realities, video, spectral_video
            Seed, number of nights, runs per night, run length [s], realities
            (``Realities.parse``), camera-1 video, spectral (cameras 2 and 3) video.
        spectral_scene : str
            What the spectral frames show (``trispec.simulator.spectra.SCENES``):
            ``pattern`` (default), ``layers`` or ``layers_no_information``.
        spectral_noise : float
            Factor on the spectral cameras' sensor noise (0..10, default 1).
        step_s, train_speed_kmh, normal_force_n, adcs_rate_hz, gps_rate_hz : float
            Recorder settings of every run (:class:`RecorderSettings`).
        delta_v_kmh, delta_v_spread_kmh : float or None
            Cycle amplitude and its per-run spread [km/h]; ``None``: 11 and 1.
        slip_max_pct : float or None
            Instead of ``delta_v_kmh``: the largest nominal slip [%], giving
            ``delta_v_kmh = slip_max_pct / 100 x train_speed_kmh`` and, unless
            ``delta_v_spread_kmh`` is given, no spread (``slip_max_pct=20`` at 80 km/h
            is 16 km/h).

        Raises
        ------
        SimConfigError
            A value outside its range.
        """
        if int(nights) < 1 or int(runs_per_night) < 1:
            raise SimConfigError(
                f"nights and runs_per_night must be >= 1, got {nights} and {runs_per_night}."
            )
        changes = {"step_s": step_s, "train_speed_kmh": train_speed_kmh,
                   "normal_force_n": normal_force_n, "adcs_rate_hz": adcs_rate_hz,
                   "gps_rate_hz": gps_rate_hz}
        for k, v in (("delta_v_kmh", delta_v_kmh), ("delta_v_spread_kmh", delta_v_spread_kmh),
                     ("slip_max_pct", slip_max_pct)):
            if v is not None:
                changes[k] = v
        rec = RecorderSettings.resolve(RecorderSettings(), changes)
        start = _dt.date(2008, 10, 14)
        specs = []
        for i in range(int(nights)):
            track = _TRACK_ORDER[i % len(_TRACK_ORDER)]
            day = start + _dt.timedelta(days=7 * i)
            override = {"force": {"fx_newton_per_volt": 410.0}} if i == 1 else None
            specs.append(
                NightSpec(
                    f"{day.isoformat()}_{track}",
                    track,
                    runs=int(runs_per_night),
                    calibration_override=override,
                )
            )
        return cls(
            seed=int(seed),
            nights=tuple(specs),
            run_duration_s=float(duration_s),
            realities=Realities.parse(realities),
            video=bool(video),
            spectral_video=bool(spectral_video),
            spectral_scene=str(spectral_scene),
            spectral_noise=float(spectral_noise),
            **dataclasses.asdict(rec),
        )

    @property
    def recorder(self) -> RecorderSettings:
        """The campaign's recorder settings."""
        return RecorderSettings(**{k: float(getattr(self, k)) for k in RECORDER_FIELDS})

    def recorder_for(self, night: NightSpec, run_index: int) -> RecorderSettings:
        """Return the recorder settings of one run (night override or the campaign's).

        Raises
        ------
        SimConfigError
            An override value outside its range.
        """
        changes = (night.run_recorders or {}).get(run_index)
        return RecorderSettings.resolve(self.recorder, changes,
                                        f"Night {night.name!r} run {run_index}: ")

    def duration_for(self, night: NightSpec, run_index: int) -> float:
        """Return the STOP time [s] of one run."""
        if night.run_durations_s is not None:
            return night.run_durations_s[run_index]
        return float(self.run_duration_s)

    def video_for(self, night: NightSpec, run_index: int) -> bool:
        """Return whether the run gets camera-1 AVI files."""
        return bool(self.video) and (night.video_runs is None or run_index in night.video_runs)

    def realities_for(self, night: NightSpec, run_index: int) -> Realities:
        """Return the realities of one run (night override or the campaign's)."""
        if night.run_realities and run_index in night.run_realities:
            return Realities.parse(night.run_realities[run_index])
        return self.realities

    def to_dict(self) -> dict:
        """JSON-ready description (for truth/config.json)."""

        def conv(x):
            if isinstance(x, Realities):
                return {n: getattr(x, n) for n in x.names()}
            if isinstance(x, CurveClass):
                return dataclasses.asdict(x)
            if isinstance(x, NightSpec):
                d = {f.name: conv(getattr(x, f.name)) for f in fields(x)}
                return d
            if isinstance(x, dict):
                return {str(k): conv(v) for k, v in x.items()}
            if isinstance(x, (list, tuple)):
                return [conv(v) for v in x]
            return x

        out = {f.name: conv(getattr(self, f.name)) for f in fields(self)}
        if out.get("spectral_scene") == "pattern":
            # the default: config.json as before the options existed
            del out["spectral_scene"]
            if out.get("spectral_noise") == 1.0:
                del out["spectral_noise"]
        return out
