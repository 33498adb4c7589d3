"""Write a whole simulated campaign and its ground truth.

``truth/cycles.csv`` (one row per measuring cycle the recorder performed, partial and
wheel-up ones included; comma separated, header line):

night, run
    directory names.
cycle_index
    0-based within the run, in time order (partial cycles counted).
start_utc, stop_utc
    zero-slip start of the traction rise and end of the 4th step (ISO, microseconds,
    ``Z``); for a cycle begun before recording, its nominal start.
complete
    all four steps inside the recording.
wheel_down
    ``full`` / ``partial`` / ``none``: the noise-free Fz envelope >= 50 % of the set
    point everywhere / somewhere / nowhere in the recorded part of the cycle.
expected_valid, expected_reason
    valid iff complete, wheel fully down, no saturation, no long gap and the train
    never below 20 km/h while the wheel is down; the reason is the first of
    incomplete > data_gap > wheel_lifted > too_slow > force_saturated
    (codes of ``trispec.pipeline.reasons.REASONS``).
friction_class
    ``low`` / ``medium`` / ``high`` from ``cof_half_slip`` (thesis Table 5.3: < 0.07,
    0.07 .. 0.15, > 0.15); empty when the train stood still (slip undefined).
class_name
    curve class the parameters were drawn from (``High 1`` ... ``Low``).
fit_a, fit_b, fit_c
    the generating Eq. 5.2 parameters (S in per cent).
slip_max_pct
    true largest traction slip of the cycle, ``max 100 dv / v_t`` over the first two
    steps [%] (NaN at standstill).
cof_half_slip
    noise-free Eq. 5.2 COF at ``slip_max_pct / 2``.
train_speed_kmh, min_train_speed_kmh
    train speed at the start, lowest inside the cycle [km/h].
distance_m
    distance travelled from start to stop [m].
lat, lon, rd_x_m, rd_y_m
    true position at the start (WGS84 via pyproj from RD EPSG:28992).
frame1_start ... frame3_stop
    first and last frame number of each camera whose ``N.log`` stamp lies in
    [start_utc, stop_utc]; empty if none.

``truth/runs.csv``: night, run, start_utc, stop_utc (last sample), duration_s,
track, direction (+1 along the station list, -1 back), delta_v_kmh (this run's cycle
amplitude), fx_newton_per_volt (gain used), realities (``;``-list of the realities
that took effect in this run), n_cycles, files_absent (``run.toml``, ``1/*.avi``),
avi_missing_segment, avi_unreadable_segment, wheel_lifts (``kind:t0-t1`` seconds
after START), station_stop (brake start; standstill start, end; back at speed [s]),
then the run's recorder settings (``SimConfig.recorder_for``): step_s [s],
train_speed_kmh (nominal set point), normal_force_n [N], adcs_rate_hz (true ADC rate:
sample k at k / adcs_rate_hz after START), gps_rate_hz, and per signal log
``<key>`` in adcs, counters, tacho, gps (wissel.gpslog):

stamps_<key>
    stamp kind applied: ``exact`` (regular samples, exact stamps), ``stamp_jitter``
    (regular samples, stamps off: reality time_jitter) or ``sampling_jitter``
    (irregular samples stamped exactly at their true time, values at that time).
ms_<key>
    ``True`` if that log is stamped to the millisecond (millisecond_stamps).
jitter_us_<key>
    ``stamp_jitter``: the half width a [us] of the U(-a, a) stamp error;
    ``sampling_jitter``: the sigma [us] of the sample-time error; ``exact``: 0.
stamps_frames
    stamp kind of the frame logs 1.log, 2.log, 3.log (``exact`` or ``stamp_jitter``).

``truth/config.json``: the SimConfig (seed, realities, nights ...) and library versions.
"""

from __future__ import annotations

import datetime as _dt
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from trispec.atomic import atomic_open, atomic_write_bytes, atomic_write_text

from . import video as vid
from .config import Realities, SimConfig
from .run import STAMP_KEYS, RunSpec, aux_rng, plan_stamps, simulate_run
from .tracks import get_track

__all__ = ["SimResult", "SimulatorError", "simulate_campaign", "CAMPAIGN_CALIBRATION",
           "CYCLE_COLUMNS", "RUN_COLUMNS"]


class SimulatorError(RuntimeError):
    """The simulator cannot write where it was asked to."""


@dataclass(frozen=True)
class SimResult:
    """Where :func:`simulate_campaign` wrote the raw campaign and the truth."""

    campaign_dir: Path
    truth_dir: Path


CAMPAIGN_CALIBRATION_TEXT = """\
[force]                     # gains after the summation box and charge amplifiers
fx_newton_per_volt = 400.0  # +Fx: the measuring wheel drives (traction side)
fy_newton_per_volt = 400.0
fz_newton_per_volt = 800.0  # +Fz: wheel pressed on the rail
[measuring_wheel]
diameter_m = 0.100
encoder_pulses_per_rev = 1024
profile_radius_m = 0.050    # crown radius across the rail (R_wy)
[train_wheel]               # the wheelset that carries the tacho encoder
diameter_m = 0.920
encoder_pulses_per_rev = 5000
[cor_sensor]
pulses_per_m = 1800.0
[rail]
profile_radius_m = 0.300    # rail head crown radius (UIC60 centre)
[material]                  # wheel and rail steel
youngs_modulus_pa = 2.1e11
poisson_ratio = 0.3
"""

CAMPAIGN_CALIBRATION = {
    "force": {"fx_newton_per_volt": 400.0, "fy_newton_per_volt": 400.0,
              "fz_newton_per_volt": 800.0},
    "measuring_wheel": {"diameter_m": 0.100, "encoder_pulses_per_rev": 1024,
                        "profile_radius_m": 0.050},
    "train_wheel": {"diameter_m": 0.920, "encoder_pulses_per_rev": 5000},
    "cor_sensor": {"pulses_per_m": 1800.0},
    "rail": {"profile_radius_m": 0.300},
    "material": {"youngs_modulus_pa": 2.1e11, "poisson_ratio": 0.3},
}

CYCLE_COLUMNS = [
    "night", "run", "cycle_index", "start_utc", "stop_utc", "complete", "wheel_down",
    "expected_valid", "expected_reason", "friction_class", "class_name", "fit_a", "fit_b",
    "fit_c", "slip_max_pct", "cof_half_slip", "train_speed_kmh", "min_train_speed_kmh",
    "distance_m", "lat", "lon", "rd_x_m", "rd_y_m", "frame1_start", "frame1_stop",
    "frame2_start", "frame2_stop", "frame3_start", "frame3_stop",
]
RUN_COLUMNS = [
    "night", "run", "start_utc", "stop_utc", "duration_s", "track", "direction",
    "delta_v_kmh", "fx_newton_per_volt", "realities", "n_cycles", "files_absent",
    "avi_missing_segment", "avi_unreadable_segment", "wheel_lifts", "station_stop",
    "step_s", "train_speed_kmh", "normal_force_n", "adcs_rate_hz", "gps_rate_hz",
    *(f"{c}_{k}" for k in STAMP_KEYS.values() for c in ("stamps", "ms", "jitter_us")),
    "stamps_frames",
]


def _toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return repr(v)
    return json.dumps(str(v))


def _toml(d: dict) -> str:
    lines = []
    for sec, kv in d.items():
        lines.append(f"[{sec}]")
        lines += [f"{k} = {_toml_value(v)}" for k, v in kv.items()]
    return "\n".join(lines) + "\n"


def _merge(base: dict, over: dict | None) -> dict:
    out = {k: dict(v) for k, v in base.items()}
    for sec, kv in (over or {}).items():
        if sec not in out:
            raise SimulatorError(
                f"Invalid calibration override section {sec!r}. Allowed values are {list(out)}."
            )
        for k, v in kv.items():
            if k not in out[sec]:
                raise SimulatorError(
                    f"Invalid calibration override key {sec}.{k}. "
                    f"Allowed values are {list(out[sec])}."
                )
            out[sec][k] = v
    return out


def simulate_campaign(out_dir, config: SimConfig) -> SimResult:
    """Simulate a TriSpec campaign into ``out_dir/campaign`` and its truth into ``out_dir/truth``.

    Parameters
    ----------
    out_dir : path-like
        Output folder; ``out_dir/campaign`` must not exist or be empty.
    config : SimConfig
        What to simulate; the same configuration gives a byte-identical campaign.

    Returns
    -------
    SimResult
        ``campaign_dir`` (raw layout of trispec-format.md part A) and ``truth_dir``
        (``cycles.csv``, ``runs.csv``, ``config.json``).
    """
    if not isinstance(config, SimConfig):
        raise TypeError(f"config must be a SimConfig, got {type(config).__name__}.")
    out_dir = Path(out_dir)
    camp = out_dir / "campaign"
    truth = out_dir / "truth"
    if camp.exists() and any(camp.iterdir()):
        raise SimulatorError(
            f"{camp} exists and is not empty; the simulator only writes into a new or "
            "empty campaign folder."
        )
    camp.mkdir(parents=True, exist_ok=True)
    truth.mkdir(parents=True, exist_ok=True)
    atomic_write_text(camp / "calibration.toml", CAMPAIGN_CALIBRATION_TEXT)

    cycles, runs = [], []
    for ni, night in enumerate(config.nights):
        ndir = camp / night.name
        ndir.mkdir(parents=True, exist_ok=True)
        cal = _merge(CAMPAIGN_CALIBRATION, night.calibration_override)
        if night.calibration_override:
            atomic_write_text(ndir / "calibration.toml", _toml(night.calibration_override))
        track = get_track(night.track)
        nrng = np.random.default_rng([config.seed, ni, 7919])
        d = night.date
        t_start = _dt.datetime(d.year, d.month, d.day, 22, 30, tzinfo=_dt.timezone.utc)
        t_start += _dt.timedelta(seconds=int(nrng.integers(0, 3600)))
        for ri in range(night.runs):
            real = config.realities_for(night, ri)
            duration = config.duration_for(night, ri)
            recorder = config.recorder_for(night, ri)
            stamps = plan_stamps(night, ri, real, aux_rng(config.seed, ni, ri, 0))
            # a millisecond logger's clock is not in phase with the sampling: then
            # the run starts on a half millisecond (visible without jitter too)
            ms_run = any(p["millisecond"] for p in stamps.values())
            us0 = (int(t_start.timestamp()) * 1_000_000
                   + int(nrng.integers(0, 1000)) * 1000
                   + (500 if ms_run else 0))
            run_name = _dt.datetime.fromtimestamp(us0 // 1_000_000, _dt.timezone.utc).strftime(
                "%H%M%S"
            )
            direction = 1 if ri % 2 == 0 else -1
            frac = nrng.uniform(0.03, 0.25)
            s0 = frac * track.length_m if direction > 0 else (1 - frac) * track.length_m
            spec = RunSpec(night=night, run_index=ri, run_name=run_name, start_us=us0,
                           duration_s=duration, track=track, direction=direction, s0_m=s0,
                           calibration=cal, realities=real, night_index=ni,
                           recorder=recorder, stamps=stamps)
            rng = np.random.default_rng([config.seed, ni, ri])
            res = simulate_run(config, spec, rng)
            rdir = ndir / run_name
            rdir.mkdir(parents=True, exist_ok=True)
            absent = _write_run(config, rdir, res, real, rng, spec, track)
            row = dict(res.run_row)
            row.pop("_delta_v_kmh", None)
            applied = set(res.applied) | absent["applied"]
            row["realities"] = ";".join(n for n in Realities.names() if n in applied)
            row["files_absent"] = ";".join(absent["files"])
            row["avi_missing_segment"] = absent["missing_segment"]
            row["avi_unreadable_segment"] = absent["unreadable_segment"]
            runs.append(row)
            cycles += res.cycles
            t_start = t_start + _dt.timedelta(
                seconds=duration + int(nrng.integers(15 * 60, 40 * 60))
            )

    cdf = pd.DataFrame(cycles, columns=CYCLE_COLUMNS)
    rdf = pd.DataFrame(runs, columns=RUN_COLUMNS)
    with atomic_open(truth / "cycles.csv", "w") as fh:
        cdf.to_csv(fh, index=False, lineterminator="\n")
    with atomic_open(truth / "runs.csv", "w") as fh:
        rdf.to_csv(fh, index=False, lineterminator="\n")
    atomic_write_text(truth / "config.json", json.dumps(_provenance(config), indent=2) + "\n")
    # atomic temp files are created 0600: make the campaign readable like a copied disk
    for p in list(camp.rglob("*")) + list(truth.rglob("*")):
        if p.is_file():
            p.chmod(0o644)
    return SimResult(campaign_dir=camp, truth_dir=truth)


def _provenance(config: SimConfig) -> dict:
    import cv2
    import pyarrow
    import pyproj

    try:
        from importlib.metadata import version

        tv = version("trispec-process")
    except Exception:  # pragma: no cover - not installed
        tv = "unknown"
    return {
        "config": config.to_dict(),
        "versions": {
            "trispec-process": tv,
            "numpy": np.__version__,
            "pandas": pd.__version__,
            "pyarrow": pyarrow.__version__,
            "pyproj": pyproj.__version__,
            "opencv": cv2.__version__,
        },
    }


def _write_run(config, rdir: Path, res, real: Realities, rng, spec, track) -> dict:
    """Write the files of one run; returns what was left out on purpose."""
    info = {"files": [], "missing_segment": "", "unreadable_segment": "", "applied": set()}
    video = config.video_for(spec.night, spec.run_index)
    drop_runtoml = drop_avi1 = False
    if real.missing_optional_files:
        # run.toml is absent; so are the camera-1 AVI files (1.log stays) unless the run
        # is to show the segment realities, which need them
        drop_runtoml = True
        drop_avi1 = video and not (real.missing_avi_segment or real.unreadable_avi_segment)
        info["applied"].add("missing_optional_files")
    for name, data in res.files.items():
        atomic_write_bytes(rdir / name, data)
    if not drop_runtoml:
        st = track.stations
        direction = f"{st[0]} -> {st[-1]}" if spec.direction > 0 else f"{st[-1]} -> {st[0]}"
        run_toml = {
            "track": spec.night.track,
            "direction": direction,
            "train_speed_kmh": float(spec.recorder.train_speed_kmh),
            "delta_v_kmh": round(float(res.run_row["_delta_v_kmh"]), 1),
            "step_s": float(spec.recorder.step_s),
            "normal_force_n": float(spec.recorder.normal_force_n),
        }
        atomic_write_text(rdir / "run.toml",
                          "\n".join(f"{k} = {_toml_value(v)}" for k, v in run_toml.items()) + "\n")
    else:
        info["files"].append("run.toml")
    # video
    fps = config.frames_per_segment
    if video and not drop_avi1:
        fr = res.frames[1]
        nums, odo = fr["numbers"], fr["odo"]
        nseg = (len(nums) + fps - 1) // fps
        missing = unreadable = None
        if real.missing_avi_segment and nseg >= 3:
            missing = int(rng.integers(1, nseg - 1))
            info["applied"].add("missing_avi_segment")
        if real.unreadable_avi_segment and nseg >= 2:
            cands = [k for k in range(1, nseg) if k != missing]
            if cands:
                unreadable = int(rng.choice(cands))
                info["applied"].add("unreadable_avi_segment")
        for k in range(nseg):
            path = rdir / "1" / f"{k:03d}.avi"
            if k == missing:
                info["missing_segment"] = f"1/{k:03d}.avi"
                continue
            if k == unreadable:
                junk = rng.integers(0, 256, int(rng.integers(4000, 20000))).astype(np.uint8)
                atomic_write_bytes(path, junk.tobytes())
                info["unreadable_segment"] = f"1/{k:03d}.avi"
                continue
            sl = slice(k * fps, (k + 1) * fps)
            frames = (vid.render_frame(n, o) for n, o in zip(nums[sl], odo[sl], strict=True))
            vid.write_mjpg(path, frames, quality=config.jpeg_quality)
    elif video:
        info["files"].append("1/*.avi")
    if config.spectral_video:
        for cam in (2, 3):
            fr = res.frames[cam]
            nums, odo, scene = fr["numbers"], fr["odo"], fr.get("scene")
            nseg = (len(nums) + fps - 1) // fps
            for k in range(nseg):
                sl = slice(k * fps, (k + 1) * fps)
                frames = (vid.render_gray16(cam, n, o, scene=scene, index=i)
                          for i, n, o in zip(range(k * fps, len(nums)), nums[sl], odo[sl]))
                vid.write_gray16(rdir / str(cam) / f"{k:03d}.avi", cam, frames)
    return info
