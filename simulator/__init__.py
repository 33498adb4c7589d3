"""trispec.simulator: a TriSpec recorder simulator written from the format contract.

``simulate_campaign(out_dir, SimConfig(...))`` writes ``out_dir/campaign`` exactly in
the raw layout of trispec-format.md part A (with the field realities of part C
switchable through :class:`Realities`) and the ground truth into ``out_dir/truth``.
Recorder settings (step time, slip amplitude, train speed, normal force, the true adcs
and GPS rates) are set per campaign on :class:`SimConfig` and per run with
``NightSpec.run_recorders`` (:class:`RecorderSettings`); the stamp kind of each log
(:data:`STAMP_KINDS`) and millisecond stamping follow the realities or
``NightSpec.log_stamps`` / ``NightSpec.millisecond_logs``.  The truth records what each
run got (``truth/runs.csv``).
It shares no code with the readers in ``trispec.ingest``.
"""

from .campaign import SimResult, SimulatorError, simulate_campaign
from .config import (
    CURVE_CLASSES,
    DEFAULT_CLASS_MIX,
    GPS_RATES_HZ,
    RECORDER_FIELDS,
    STAMP_KINDS,
    STAMP_LOGS,
    CurveClass,
    NightSpec,
    Realities,
    RecorderSettings,
    SimConfig,
    SimConfigError,
)
from .tracks import TRACKS, get_track
from .video import decode_frame_number

__all__ = [
    "CURVE_CLASSES",
    "DEFAULT_CLASS_MIX",
    "CurveClass",
    "GPS_RATES_HZ",
    "NightSpec",
    "RECORDER_FIELDS",
    "Realities",
    "RecorderSettings",
    "STAMP_KINDS",
    "STAMP_LOGS",
    "SimConfig",
    "SimConfigError",
    "SimResult",
    "SimulatorError",
    "TRACKS",
    "decode_frame_number",
    "get_track",
    "simulate_campaign",
]
