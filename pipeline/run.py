"""One run, the unit of work: raw files -> checked, fitted curves (a :class:`RunResult`).

:func:`process_run` never raises: a broken run comes back as a failed
:class:`~trispec.pipeline.results.RunResult` with the file, line and what is wrong, so
the other runs of the campaign still finish.  It is what the executor
(:mod:`trispec.pipeline.executor`) maps over the runs, locally or on a cluster.
"""

from __future__ import annotations

import ctypes
import os
import traceback
from pathlib import Path

import numpy as np

from ..ingest.calibration import CalibrationError, load_calibration
from ..ingest.campaign import RunSpec
from ..ingest.readers import LOG_FILES, LogError, MissingLogError, read_log
from ..ingest.video import index_camera, segment_listing
from .config import Config
from .cycles import cut_cycles
from .diagnose import overlap_warnings, run_warnings
from .fit import fit_traction_curves
from .keypoints import key_points
from .results import CurveData, RunResult
from .sync import rd_to_wgs84, synchronise

#: Logs a run cannot do without (present and usable), except that an *absent*
#: ``tacho.log`` is replaced by the cor sensor of ``counters.log`` (train speed and
#: odometer, ``sync._train_from_cor``) with a warning; present but unusable, it fails
#: the run like the others.
REQUIRED_LOGS = ("adcs", "counters", "tacho")
#: Logs a run may lack (no positions / no frame numbers then).
OPTIONAL_LOGS = ("gps", "frames1", "frames2", "frames3")
_KIND = {"adcs": "adcs", "counters": "counters", "tacho": "tacho", "gps": "gps",
         "frames1": "frames", "frames2": "frames", "frames3": "frames"}


class RunError(Exception):
    """A run cannot be processed; the message names the file and line."""


def read_run_logs(spec: RunSpec, cfg: Config) -> tuple[dict, dict]:
    """Read every log of a run; returns (tables, issues).

    Raises
    ------
    RunError
        A required log is missing, has a bad header, or refuses more than
        ``cfg.max_bad_line_fraction`` of its lines.
    """
    logs, issues = {}, {}
    for key in REQUIRED_LOGS + OPTIONAL_LOGS:
        path = spec.log_path(key)
        outside = spec.outside(path)  # a link to a file elsewhere is never opened
        if outside:
            if key in REQUIRED_LOGS:
                raise RunError(outside)
            issues[path.name] = f"unusable: {outside}"
            logs[key] = None
            continue
        try:
            tab = read_log(path, _KIND[key])
        except MissingLogError as exc:
            if key == "tacho":
                # absent (not unreadable): the cor sensor of counters.log stands in for
                # the train speed and the odometer (trispec.pipeline.sync.synchronise)
                issues[path.name] = "absent: train speed and odometer from the cor sensor"
                logs[key] = None
                continue
            if key in REQUIRED_LOGS:
                raise RunError(f"{exc.path}: required log file not found") from None
            issues[path.name] = "absent"
            logs[key] = None
            continue
        except LogError as exc:
            if key in REQUIRED_LOGS:
                raise RunError(str(exc)) from None
            issues[path.name] = f"unusable: {exc}"
            logs[key] = None
            continue
        if tab.bad.count:
            issues[path.name] = tab.bad.summary()
        too_bad = tab.bad_fraction > cfg.max_bad_line_fraction or len(tab) < 2
        if too_bad:
            first = min(tab.bad.examples) if tab.bad.examples else None
            where = f", line {first[0]}" if first else ""
            msg = (f"{path}{where}: {tab.bad.count} of {tab.n_lines} lines refused "
                   f"({tab.bad.summary()})" if tab.bad.count else
                   f"{path}: fewer than two data lines")
            if key in REQUIRED_LOGS:
                raise RunError(msg)
            issues[path.name] = "ignored: " + msg
            logs[key] = None
            continue
        logs[key] = tab
    return logs, issues


def release_free_memory() -> None:
    """Give the C heap's free pages back to the system (glibc ``malloc_trim``).

    Arrays below glibc's (dynamic) ``mmap`` threshold are freed into a fragmented heap
    that glibc keeps: after the sync of a 1 h run ~240 MB of resident memory was such
    freed heap (measured), which the later stages (pictures, clips, MCAP) would carry.
    A no-op where there is no glibc.
    """
    global _MALLOC_TRIM
    if _MALLOC_TRIM is None:
        try:
            _MALLOC_TRIM = ctypes.CDLL("libc.so.6").malloc_trim
        except (OSError, AttributeError):
            _MALLOC_TRIM = False
    if _MALLOC_TRIM:
        _MALLOC_TRIM(0)


_MALLOC_TRIM = None


def _span(table) -> tuple[int, int] | None:
    """First and last stamp [ns] of the bulk of a log (1st and 99th percentile: a stray
    stamp does not widen it); None for a log absent or empty.
    """
    if table is None or len(table) < 2:
        return None
    lo, hi = np.percentile(table.utc_ns, [1.0, 99.0])
    return int(lo), int(hi)


def _run_toml(spec: RunSpec) -> dict:
    if spec.run_toml is None:
        return {}
    if spec.outside(spec.run_toml):
        return {"_error": "run.toml is a symbolic link to a file outside the run; refused, "
                          "nothing of it is read"}
    import tomllib

    try:
        with open(spec.run_toml, "rb") as fh:
            return tomllib.load(fh)
    except (tomllib.TOMLDecodeError, OSError, UnicodeDecodeError):
        return {"_error": "run.toml unreadable (metadata only, ignored)"}


def process_run(spec: RunSpec, campaign_calibration: Path, cfg: Config) -> RunResult:
    """Raw files of one run -> checked, fitted curves.  Never raises."""
    res = RunResult(spec.night, spec.run, "ok")
    try:
        if spec.night_calibration is not None and spec.outside(spec.night_calibration):
            raise RunError(spec.outside(spec.night_calibration))
        calib = load_calibration(campaign_calibration, spec.night_calibration)
        cal = calib.as_dict()
        # sources relative to the campaign: outputs do not depend on where it is mounted
        root = Path(campaign_calibration).parent
        cal["sources"] = [os.path.relpath(p, root) for p in calib.sources]
        res.metadata["calibration"] = cal
        meta = _run_toml(spec)
        res.metadata["run_toml"] = meta
        logs, issues = read_run_logs(spec, cfg)
        res.log_issues = issues
        spans = {spec.log_path(k).name: _span(t) for k, t in logs.items()}
        frame_lines = {k: (len(t) if t is not None else 0) for k, t in logs.items()}
        release_free_memory()
        # the force, counter and tacho logs are given up to synchronise (memory: it frees
        # each one as soon as it is on the grid)
        synced = synchronise(spec, logs, calib, cfg, release=True)
        res.notes = list(synced.notes)
        sync_warnings = list(synced.warnings)
        gps = logs.get("gps")
        del logs
        release_free_memory()
        cut = cut_cycles(synced, cfg)
        cycles = cut.cycles
        res.notes += cut.notes
        res.signals = export_signals(synced, cut, gps, cfg)
        time_base = synced.time_base
        del synced, cut, gps
        _fit(cycles, cfg)
        res.time_base = {k: tb.as_dict() for k, tb in time_base.items()}
        res.warnings = run_warnings([c.row for c in cycles], time_base)
        res.warnings += overlap_warnings(spans)
        res.warnings += sync_warnings
        res.notes += video_notes(spec, frame_lines)
        if isinstance(meta, dict) and meta.get("_error"):
            res.warnings.append(f"{spec.path / 'run.toml'}: {meta['_error']}")
        if str(issues.get("tacho.log", "")).startswith("absent"):
            res.warnings.append(f"{spec.log_path('tacho')}: absent; the train speed and the "
                                "odometer come from the cor sensor (counters.log "
                                "cor_pulses), speed_unreliable is not checked")
        step = max(1, int(cfg.tsv_decimation))
        for c in cycles:
            row = dict(c.row)
            row["track"] = str(meta.get("track", "")) if isinstance(meta, dict) else ""
            row["direction"] = str(meta.get("direction", "")) if isinstance(meta, dict) else ""
            res.rows.append(row)
            if len(c.slip_pct):
                tr = np.arange(0, c.n_traction, step)
                br = np.arange(c.n_traction, len(c.slip_pct), step)
                idx = np.concatenate([tr, br])
                res.curves[c.seq] = CurveData(c.slip_pct[idx], c.cof[idx], len(tr))
    except (CalibrationError, RunError, LogError) as exc:
        res.status, res.error = "failed", str(exc)
    except Exception as exc:  # a bug or an input we did not foresee: report, go on
        res.status = "failed"
        res.error = f"{spec.path}: unexpected {type(exc).__name__}: {exc}"
        res.notes.append(traceback.format_exc(limit=8))
    return res


def video_notes(spec: RunSpec, frame_lines: dict) -> list[str]:
    """Notes on cameras whose frame log and video do not match (contract A.2: "a
    camera's AVI files may be missing while its frame log is present").

    ``frame_lines``: log key (``frames1`` ...) -> number of lines read (0 or absent: no
    frame log).  Such a run is processed as any other (the frame numbers of
    ``classifier.csv`` come from the frame log); the note tells the reviewer why a curve
    has no clip (camera 1) or no spectral frames (cameras 2 and 3), or why part of a
    clip shows placeholder frames: a segment missing from the sequence (file names), a
    segment not readable or holding fewer frames than the log lists (the container
    headers, :func:`_frame_count_note`).
    """
    out, without = [], []
    for camera in (1, 2, 3):
        listing = segment_listing(spec.path, camera)
        if not frame_lines.get(f"frames{camera}"):
            if listing is not None and listing[0]:
                out.append(f"camera {camera}: {camera}/ holds AVI files but "
                           f"{LOG_FILES[f'frames{camera}']} is absent or empty: its frames "
                           "cannot be timed, no clips or frame numbers from this camera")
            continue
        if listing is None or not listing[0]:
            without.append(camera)
        elif listing[1]:
            names = ", ".join(f"{n:03d}.avi" for n in listing[1][:5])
            more = f" and {len(listing[1]) - 5} more" if len(listing[1]) > 5 else ""
            out.append(f"camera {camera}: segment(s) {names}{more} missing from "
                       f"{camera}/; their frames are placeholders in the clips")
        else:
            out += _frame_count_note(spec, camera, int(frame_lines[f"frames{camera}"]))
    if without:
        logs = ", ".join(LOG_FILES[f"frames{c}"] for c in without)
        folders = ", ".join(f"{c}/" for c in without)
        what = "; no clips (camera 1)" if 1 in without else ""
        out.insert(0, f"camera(s) {', '.join(map(str, without))}: frame log(s) {logs} "
                      f"present, no NNN.avi in {folders}{what}; frame numbers are kept "
                      "in classifier.csv")
    return out


def _frame_count_note(spec: RunSpec, camera: int, n_logged: int) -> list[str]:
    """A note where the AVI segments of a camera hold fewer (or more) frames than its
    frame log lists, all segments present: frames lost from a segment (a truncated file,
    frames the recorder logged but did not write).  The clips show placeholders for
    frames beyond a segment's end; where frames are missing inside a segment the
    pictures after them cannot be placed and may be shifted (a recorder written from
    the contract alone: 60 frames, 2.4 s).  Only the container headers are read.
    """
    video = index_camera(spec.path, camera)
    if video is None or not video.segments:
        return []
    bad = [s for s in video.segments if s.status != "ok"]
    held = sum(s.n_frames or 0 for s in video.segments if s.status == "ok")
    log = LOG_FILES[f"frames{camera}"]
    if bad:
        names = ", ".join(f"{s.path.name} ({s.status})" for s in bad[:5])
        return [f"camera {camera}: {names} not read; their frames are placeholders "
                "in the clips"]
    if held == n_logged:
        return []
    return [f"camera {camera}: {log} lists {n_logged} frames, the AVI segments in "
            f"{camera}/ hold {held} ({held - n_logged:+d}); clips show placeholders "
            "beyond a segment's end, and where frames are missing inside a segment the "
            "pictures after them may be shifted"]


def export_signals(synced, cut, gps, cfg: Config) -> dict:
    """Decimated synchronised signals for the exports (see :class:`RunResult`)."""
    step = max(1, int(round(cfg.fs_hz / cfg.signals_hz)))
    idx = np.arange(0, len(synced), step)
    # only at the exported samples (not over the whole grid); float64 as before
    fx = synced.fx_n[idx] - cut.fx_zero_n[idx]
    fz = synced.fz_n[idx].astype(np.float64)
    down = cut.wheel_down[idx]
    with np.errstate(invalid="ignore", divide="ignore"):
        cof = np.where(down, fx / fz, np.nan)
    def f64(a):
        return a.astype(np.float64)

    sig = {"utc_ns": synced.utc_ns(idx), "v_train_ms": f64(synced.v_train_ms[idx]),
           "v_wheel_ms": f64(synced.v_wheel_ms[idx]), "v_cor_ms": f64(synced.v_cor_ms[idx]),
           "slip_pct": f64(synced.slip_pct[idx]), "fx_n": fx, "fy_n": f64(synced.fy_n[idx]),
           "fz_n": fz, "cof": cof, "distance_m": synced.distance_m[idx],
           "wheel_down": down}
    if gps is not None and len(gps):
        ok = (gps.values["fix"] > 0) & np.isfinite(gps.values["rd_x_m"])
        lat, lon = rd_to_wgs84(gps.values["rd_x_m"][ok], gps.values["rd_y_m"][ok])
        order = np.argsort(gps.utc_ns[ok], kind="stable")
        sig["gps"] = {"utc_ns": gps.utc_ns[ok][order], "rd_x_m": gps.values["rd_x_m"][ok][order],
                      "rd_y_m": gps.values["rd_y_m"][ok][order], "lat": lat[order],
                      "lon": lon[order], "fix": gps.values["fix"][ok][order]}
    return sig


def _fit(cycles, cfg: Config) -> None:
    """Fit Eq. 5.2 and the key points into the rows of the valid cycles."""
    valid = [c for c in cycles if c.valid and c.n_traction > 10]
    if not valid:
        return
    slips = [c.traction[0] for c in valid]
    cofs = [c.traction[1] for c in valid]
    fits = fit_traction_curves(slips, cofs, config=cfg.fit)
    kp = key_points(fits["fit_a"].to_numpy(), fits["fit_b"].to_numpy(),
                    fits["fit_c"].to_numpy(),
                    slip_max_pct=np.array([c.row["slip_max_pct"] for c in valid]))
    for i, c in enumerate(valid):
        f = fits.iloc[i].to_dict()
        ok = bool(f.pop("fit_ok", True))
        reason = f.pop("fit_reason", "")
        c.row.update(f)
        if ok:
            c.row.update(kp.iloc[i].to_dict())
        else:
            c.reasons.append(reason or "fit_failed")
            c.row["valid"] = False
            c.row["reject_reason"] = ";".join(c.reasons)


