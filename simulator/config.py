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
    "NightSpec",
    "Realities",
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
    """+-(50..200) us jitter on the stamps of every log."""
    millisecond_stamps: bool = False
    """counters.log and tacho.log stamped to the millisecond by a logger that reads
    its clock up to 1 ms after the sample (the stamp is floor((t + U(0, 1 ms)) / 1 ms),
    within the format's 1 to 6 fractional digits): +-1 ms of stamp error on the
    logs the speeds are differentiated from.  Off by default (not in ``Realities()``):
    the thesis recorder resolves the microsecond; on in ``Realities.all()``."""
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
    """

    name: str
    track: str
    runs: int = 2
    classes: tuple[str, ...] = DEFAULT_CLASS_MIX
    calibration_override: dict | None = None
    run_realities: dict | None = None
    run_durations_s: tuple | None = None
    video_runs: tuple | None = None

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
    section 6 (R_wx = R_wy = 50 mm).
    """

    seed: int = 0
    nights: tuple[NightSpec, ...] = ()
    run_duration_s: float = 120.0
    train_speed_kmh: float = 80.0
    delta_v_kmh: float = 11.0
    delta_v_spread_kmh: float = 1.0
    step_s: float = 1.5
    normal_force_n: float = 1200.0
    realities: Realities = field(default_factory=Realities.all)
    video: bool = True
    spectral_video: bool = False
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
        if not (30 <= self.train_speed_kmh <= 160):
            raise SimConfigError(
                f"train_speed_kmh must be within 30..160, got {self.train_speed_kmh}."
            )
        if self.delta_v_kmh <= 0 or self.delta_v_kmh >= 0.5 * self.train_speed_kmh:
            raise SimConfigError(
                f"delta_v_kmh must be within 0..{0.5 * self.train_speed_kmh}, "
                f"got {self.delta_v_kmh}."
            )
        if self.step_s <= 0.2:
            raise SimConfigError(f"step_s must be > 0.2 s, got {self.step_s}.")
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
        run 2) is 27 s long with every part-C reality on and the only camera-1 video
        (JPEG quality 30, segments of 125 frames, one missing, one unreadable).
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
                run_realities={1: Realities.all()},
                run_durations_s=(18.0, 27.0),
                video_runs=(1,),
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
    ) -> "SimConfig":
        """Build a configuration from plain options (what the CLI passes).

        Nights cycle over the tracks hoekselijn, zeeuwselijn, utrecht_arnhem, one week
        apart from 2008-10-14; the second night overrides ``fx_newton_per_volt``.
        """
        if int(nights) < 1 or int(runs_per_night) < 1:
            raise SimConfigError(
                f"nights and runs_per_night must be >= 1, got {nights} and {runs_per_night}."
            )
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
        )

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

        return {f.name: conv(getattr(self, f.name)) for f in fields(self)}
