"""MCAP export per run ``OUT/<night>/<run>/<run>.mcap``, for Foxglove.

One file per run, zstd-compressed chunks, JSON messages with JSON schemas:

=======================  ==========================  ===================================
topic                    schema                      one message per
=======================  ==========================  ===================================
``/trispec/signals``     ``trispec.Signals``         sample of the synchronised signals
                                                     (``Config.signals_hz``, 100 Hz):
                                                     speeds [km/h], slip [%], forces [N],
                                                     COF, distance [m], wheel down
``/gps``                 ``foxglove.LocationFix``    accepted GPS fix (WGS84)
``/gps/quality``         ``trispec.GpsQuality``      accepted GPS fix: its quality (GPS,
                                                     DGPS) and nominal accuracy [m]
``/camera1/image``       ``foxglove.CompressedImage`` camera-1 frame with a picture
                                                     (the JPEG packet as recorded,
                                                     ``format: jpeg``, base64 in JSON),
                                                     ``frame_id`` always ``camera1``
``/camera1/frame``       ``trispec.CameraFrame``     the same frame: its number in
                                                     ``1.log`` and its AVI segment
``/trispec/curves``      ``trispec.Curve``           detected cycle, at its start: the
                                                     classifier row (key values)
``/trispec/events``      ``foxglove.Log``            detected cycle, at its start: one
                                                     line "curve 0003 high f=0.21" (INFO)
                                                     or "... invalid: reason" (WARNING)
=======================  ==========================  ===================================

Foxglove conventions: ``frame_id`` names a constant coordinate frame (``gps``,
``camera1``), never a per-message value (the frame number has its own topic);
``/gps`` carries the fix quality as a nominal ``position_covariance``
(``APPROXIMATED``: DGPS :data:`DGPS_SIGMA_M`, GPS :data:`GPS_SIGMA_M`; the recorder
logs no accuracy) and as the fix colour (green DGPS, orange GPS); positions bridged
by the odometer between fixes are not fixes, they appear as ``position_source:
odometer`` in ``/trispec/curves``.  A Foxglove layout for these topics is shipped as
``docs/foxglove-layout.json`` (:func:`foxglove_layout`; import it in Foxglove with
*Layouts > Import from file*).

Log and publish times are the UTC stamps [ns since 1970].  Non-finite numbers are
written as JSON ``null``.  Messages are written in time order; the file is
byte-identical for the same inputs (library string without a version clock, no
wall-clock time anywhere).  Read back with ``mcap.reader.make_reader``.
"""

from __future__ import annotations

import base64
import json
import math
from pathlib import Path

import numpy as np

from .. import __version__
from ..ingest.readers import LogError, read_log
from ..ingest.video import index_camera
from ..atomic import atomic_open
from ..pipeline.stats import is_true

__all__ = ["SIGNAL_FIELDS", "TOPICS", "foxglove_layout", "write_run_mcap"]

#: Nominal 1-sigma horizontal accuracy [m] of a DGPS fix (the recorder logs none).
DGPS_SIGMA_M = 1.0
#: Nominal 1-sigma horizontal accuracy [m] of a plain GPS fix.
GPS_SIGMA_M = 5.0
#: Coordinate frames (constant per sensor, Foxglove's convention).
CAMERA_FRAME = "camera1"
GPS_FRAME = "gps"

#: ``/trispec/signals`` fields: (message field, signals key, factor to the unit).
SIGNAL_FIELDS = (
    ("v_train_kmh", "v_train_ms", 3.6),
    ("v_wheel_kmh", "v_wheel_ms", 3.6),
    ("v_cor_kmh", "v_cor_ms", 3.6),
    ("slip_pct", "slip_pct", 1.0),
    ("fx_n", "fx_n", 1.0),
    ("fy_n", "fy_n", 1.0),
    ("fz_n", "fz_n", 1.0),
    ("cof", "cof", 1.0),
    ("distance_m", "distance_m", 1.0),
)
TOPICS = ("/trispec/signals", "/gps", "/camera1/image", "/trispec/curves", "/trispec/events",
          "/gps/quality", "/camera1/frame")
#: Field descriptions of ``/trispec/signals``.
SIGNAL_DESCRIPTIONS = {
    "v_train_kmh": "train speed from the train-wheel pulses [km/h]",
    "v_wheel_kmh": "measuring-wheel peripheral speed from its pulses [km/h]",
    "v_cor_kmh": "train speed from the optical cor sensor, an independent check [km/h]",
    "slip_pct": "slip S = 100 (v_wheel - v_train) / v_train [%]; > 0 while driving",
    "fx_n": "longitudinal (traction) force, calibrated, zero drift removed [N]",
    "fy_n": "lateral force, calibrated [N]",
    "fz_n": "normal force on the measuring wheel, calibrated [N]",
    "cof": "coefficient of friction Fx / Fz [-]",
    "distance_m": "distance travelled since the start of the run [m]",
}

_TIME = {"type": "object", "title": "time",
         "properties": {"sec": {"type": "integer", "minimum": 0},
                        "nsec": {"type": "integer", "minimum": 0, "maximum": 999999999}}}
_NUM = {"type": ["number", "null"]}

SCHEMAS = {
    "trispec.Signals": {
        "title": "trispec.Signals", "type": "object",
        "description": "Synchronised, calibrated TriSpec signals (one sample)",
        "properties": {"timestamp": _TIME,
                       **{f: {**_NUM, "description": SIGNAL_DESCRIPTIONS[f]}
                          for f, _, _ in SIGNAL_FIELDS},
                       "wheel_down": {"type": "boolean", "description":
                                      "measuring wheel lowered on the rail (Fz above the "
                                      "wheel-down threshold)"}},
    },
    "foxglove.LocationFix": {
        "title": "foxglove.LocationFix", "type": "object",
        "description": "A navigation satellite fix for any Global Navigation Satellite System",
        "properties": {
            "timestamp": _TIME, "frame_id": {"type": "string"},
            "latitude": {"type": "number"}, "longitude": {"type": "number"},
            "altitude": {"type": "number"},
            "position_covariance": {"type": "array", "items": {"type": "number"},
                                    "minItems": 9, "maxItems": 9},
            "position_covariance_type": {"type": "integer",
                                         "oneOf": [{"title": "UNKNOWN", "const": 0},
                                                   {"title": "APPROXIMATED", "const": 1},
                                                   {"title": "DIAGONAL_KNOWN", "const": 2},
                                                   {"title": "KNOWN", "const": 3}]},
            "color": {"type": "object", "title": "foxglove.Color",
                      "description": "Color used to visualize the location",
                      "properties": {"r": {"type": "number"}, "g": {"type": "number"},
                                     "b": {"type": "number"}, "a": {"type": "number"}}},
        },
    },
    "trispec.GpsQuality": {
        "title": "trispec.GpsQuality", "type": "object",
        "description": "Quality of one accepted GPS fix of wissel.gpslog",
        "properties": {
            "timestamp": _TIME,
            "fix_code": {"type": "integer", "description":
                         "fix column of wissel.gpslog: 1 = GPS, 2 = DGPS"},
            "fix": {"type": "string", "description": "GPS or DGPS"},
            "horizontal_sigma_m": {"type": "number", "description":
                                   "nominal 1-sigma horizontal accuracy of this fix "
                                   "type [m] (not measured)"}},
    },
    "trispec.CameraFrame": {
        "title": "trispec.CameraFrame", "type": "object",
        "description": "Identity of the camera frame published on /camera1/image at the "
                       "same time",
        "properties": {
            "timestamp": _TIME, "frame_id": {"type": "string",
                                             "description": "coordinate frame (camera1)"},
            "frame_number": {"type": "integer", "description":
                             "frame number as listed in 1.log (classifier frame1_start "
                             "... frame1_stop)"},
            "segment": {"type": "integer", "description": "AVI segment of the frame"}},
    },
    "foxglove.CompressedImage": {
        "title": "foxglove.CompressedImage", "type": "object",
        "description": "A compressed image",
        "properties": {"timestamp": _TIME, "frame_id": {"type": "string"},
                       "data": {"type": "string", "contentEncoding": "base64",
                                "description": "the JPEG packet as recorded"},
                       "format": {"type": "string", "description": "jpeg"}},
    },
    "trispec.Curve": {
        "title": "trispec.Curve", "type": "object",
        "description": "One detected measuring cycle (classifier.csv row)",
        "properties": {"timestamp": _TIME,
                       "curve_id": {"type": "string",
                                    "description": "<night>/<run>/<seq>, as classifier.csv"},
                       "valid": {"type": "boolean",
                                 "description": "passed every check (empty reject_reason)"},
                       "reject_reason": {"type": "string", "description":
                                         "reason codes joined by ';' (README)"},
                       "friction_class": {"type": "string", "description":
                                          "low / medium / high (thesis Table 5.3); empty "
                                          "when invalid"},
                       "cof_half_slip": {**_NUM, "description":
                                         "COF at half the maximum slip [-]"},
                       "slip_max_pct": {**_NUM, "description": "largest slip [%]"},
                       "train_speed_kmh": {**_NUM, "description": "train speed [km/h]"},
                       "position_source": {"type": ["string", "null"], "description":
                                           "dgps, gps, odometer (bridged from the last "
                                           "fix) or none"}},
        "additionalProperties": True,
    },
    "foxglove.Log": {
        "title": "foxglove.Log", "type": "object", "description": "A log message",
        "properties": {"timestamp": _TIME,
                       "level": {"type": "integer",
                                 "oneOf": [{"title": "UNKNOWN", "const": 0},
                                           {"title": "DEBUG", "const": 1},
                                           {"title": "INFO", "const": 2},
                                           {"title": "WARNING", "const": 3},
                                           {"title": "ERROR", "const": 4},
                                           {"title": "FATAL", "const": 5}]},
                       "message": {"type": "string"}, "name": {"type": "string"},
                       "file": {"type": "string"}, "line": {"type": "integer", "minimum": 0}},
    },
}
_TOPIC_SCHEMA = dict(zip(TOPICS, ("trispec.Signals", "foxglove.LocationFix",
                                  "foxglove.CompressedImage", "trispec.Curve",
                                  "foxglove.Log", "trispec.GpsQuality",
                                  "trispec.CameraFrame"), strict=True))
_FIX = {1: ("GPS", GPS_SIGMA_M, {"r": 1.0, "g": 0.5, "b": 0.05, "a": 1.0}),
        2: ("DGPS", DGPS_SIGMA_M, {"r": 0.17, "g": 0.63, "b": 0.17, "a": 1.0})}
#: Values of the classifier row copied into ``/trispec/curves``.
CURVE_FIELDS = ("curve_id", "seq", "start_utc", "stop_utc", "duration_s", "lat", "lon",
                "distance_m", "train_speed_kmh", "frame1_start", "frame1_stop",
                "frame2_start", "frame2_stop", "frame3_start", "frame3_stop",
                "slip_max_pct", "cof_half_slip", "friction_class", "valid", "reject_reason",
                "fit_a", "fit_b", "fit_c", "cof_max", "slip_at_cof_max", "cof_09max",
                "slip_at_cof_09max", "cof_15", "slope_15", "initial_slope",
                "normal_force_n", "position_source", "track", "direction")


def foxglove_layout() -> dict:
    """A Foxglove layout for the run MCAP files (``docs/foxglove-layout.json``).

    Map of ``/gps`` (fixes coloured by quality), camera-1 images, plots of slip, COF,
    normal force and speeds, the curve events as a log and the curve rows as raw
    messages.  The panel configuration keys are those Foxglove writes when it exports
    a layout; Foxglove fills in any key it does not find.
    """
    sig = "/trispec/signals"

    def plot(title, fields):
        return {"title": title, "paths": [{"value": f"{sig}.{f}", "enabled": True,
                                            "timestampMethod": "receiveTime"}
                                           for f in fields],
                "showXAxisLabels": True, "showYAxisLabels": True, "showLegend": True,
                "legendDisplay": "floating", "isSynced": True, "xAxisVal": "timestamp"}

    return {
        "configById": {
            "Map!trispec": {"layers": {}, "topicConfig": {"/gps": {}},
                            "disabledTopics": [], "followTopic": "/gps",
                            "followMode": "follow", "zoomLevel": 15},
            "Image!camera1": {"imageMode": {"imageTopic": "/camera1/image"},
                              "cameraState": {}},
            "Plot!slip": plot("slip [%] and COF [-]", ["slip_pct", "cof"]),
            "Plot!forces": plot("forces [N]", ["fx_n", "fz_n"]),
            "Plot!speeds": plot("speeds [km/h]", ["v_train_kmh", "v_wheel_kmh",
                                                  "v_cor_kmh"]),
            "Log!events": {"searchTerms": [], "minLogLevel": 1,
                           "topicToRender": "/trispec/events"},
            "RawMessages!curves": {"topicPath": "/trispec/curves", "diffEnabled": False,
                                   "expansion": "all"},
        },
        "globalVariables": {}, "userNodes": {}, "playbackConfig": {"speed": 1},
        "layout": {
            "direction": "row", "splitPercentage": 40,
            "first": {"direction": "column", "splitPercentage": 55,
                      "first": "Map!trispec", "second": "Image!camera1"},
            "second": {"direction": "column", "splitPercentage": 70,
                       "first": {"direction": "column", "first": "Plot!slip",
                                 "second": {"direction": "column", "first": "Plot!forces",
                                            "second": "Plot!speeds"},
                                 "splitPercentage": 34},
                       "second": {"direction": "row", "first": "Log!events",
                                  "second": "RawMessages!curves"}},
        },
    }


def _stamp(t_ns: int) -> dict:
    t = int(t_ns)
    return {"sec": t // 1_000_000_000, "nsec": t % 1_000_000_000}


def _clean(v):
    if isinstance(v, (bool, np.bool_)):
        return bool(v)
    if isinstance(v, (int, np.integer)):
        return int(v)
    if isinstance(v, (float, np.floating)):
        f = float(v)
        return f if math.isfinite(f) else None
    if v is None:
        return None
    return str(v)


def _dumps(obj) -> bytes:
    return json.dumps(obj, separators=(",", ":"), allow_nan=False).encode()


def _utc_ns(text) -> int | None:
    import pandas as pd

    try:
        return int(pd.Timestamp(text).value)
    except (TypeError, ValueError):
        return None


class _Packets:
    """JPEG packets of the camera segments; at most one segment file open at a time."""

    def __init__(self):
        self.entries = {}   # segment -> (path, [(offset, size), ...])
        self._open = (None, None)

    def add(self, seg: int, path: Path, entries) -> None:
        self.entries[seg] = (Path(path), list(entries))

    def packet(self, seg: int, k: int) -> bytes:
        path, entries = self.entries[seg]
        cur, fh = self._open
        if cur != seg:
            if fh is not None:
                fh.close()
            fh = open(path, "rb")
            self._open = (seg, fh)
        off, n = entries[k]
        fh.seek(off)
        return fh.read(n)

    def close(self) -> None:
        if self._open[1] is not None:
            self._open[1].close()
        self._open = (None, None)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False


def _camera_frames(run_path: Path, camera: int = 1):
    """List the frames with pictures and index their packets.

    Returns a list of (utc_ns, frame number, segment, frame-in-segment) and the
    :class:`_Packets` to read them.
    """
    from .clips import ClipError, RiffMjpgReader

    packets = _Packets()
    video = index_camera(run_path, camera)
    try:
        tab = read_log(run_path / f"{camera}.log", "frames")
    except LogError:
        return [], packets
    if video is None or not video.segments or len(tab) == 0:
        return [], packets
    written = tab.line - 1 - int(tab.has_header)
    seg, within = video.locate(written)
    counts = {}
    for s in np.unique(seg[seg >= 0]):
        try:
            r = RiffMjpgReader(video.segments[int(s)].path)
        except ClipError:
            counts[int(s)] = 0
            continue
        packets.add(int(s), r.path, r.entries)
        counts[int(s)] = len(r)
        r.close()
    frames = [(int(tab.utc_ns[i]), int(tab.values["frame"][i]), int(seg[i]), int(within[i]))
              for i in np.flatnonzero(seg >= 0) if within[i] < counts[int(seg[i])]]
    return frames, packets


def _fix(gps, i):
    """(name, nominal sigma [m], colour) of fix ``i`` (GPS when the code is unknown)."""
    code = int(np.asarray(gps["fix"])[i]) if "fix" in gps else 1
    return _FIX.get(code, _FIX[1])


def write_run_mcap(path, run_result, run_path=None, *, camera: bool = True,
                   progress=None) -> Path:
    """Write the MCAP file of one run.

    Parameters
    ----------
    path : path-like
        The ``.mcap`` file (written atomically).
    run_result : trispec.pipeline.runner.RunResult
        Its ``signals`` (and ``signals["gps"]``) and ``rows``.
    run_path : path-like, optional
        The raw run directory, for the camera-1 frames (none without it).
    camera : bool
        Include ``/camera1/image``.
    progress : callable, optional
        Progress hook ``progress(stage, done, total)`` (messages).
    """
    from mcap.writer import CompressionType, Writer

    sig = run_result.signals or {}
    t_sig = np.asarray(sig.get("utc_ns", []), dtype=np.int64)
    gps = sig.get("gps") or {}
    t_gps = np.asarray(gps.get("utc_ns", []), dtype=np.int64)
    frames, packets = [], _Packets()
    if camera and run_path is not None:
        frames, packets = _camera_frames(Path(run_path))
    t_cam = np.array([f[0] for f in frames], dtype=np.int64)
    curves = [(t, row) for row in run_result.rows
              if (t := _utc_ns(row.get("start_utc"))) is not None]
    t_cur = np.array([t for t, _ in curves], dtype=np.int64)
    times = [t_sig, t_gps, t_cam, t_cur, t_cur, t_gps, t_cam]
    all_t = np.concatenate(times) if any(len(t) for t in times) else np.zeros(0, np.int64)
    topic_of = np.concatenate([np.full(len(t), k, np.int8) for k, t in enumerate(times)])
    index_of = np.concatenate([np.arange(len(t)) for t in times])
    order = np.lexsort((index_of, topic_of, all_t))  # time, then topic, then index

    cols = {f: np.asarray(sig[k], dtype=float) * fac for f, k, fac in SIGNAL_FIELDS if k in sig}
    down = np.asarray(sig.get("wheel_down", np.zeros(len(t_sig), bool)), dtype=bool)
    rid = run_result.run_id
    stage = f"mcap {rid}"
    hook = progress or (lambda *a: None)
    total = len(order)
    hook(stage, 0, total)
    path = Path(path)
    with packets, atomic_open(path, "wb") as fh:
        w = Writer(fh, chunk_size=4 * 1024 * 1024, compression=CompressionType.ZSTD)
        w.start(profile="", library=f"trispec-process {__version__}")
        channels = []
        for topic in TOPICS:
            name = _TOPIC_SCHEMA[topic]
            sid = w.register_schema(name=name, encoding="jsonschema",
                                    data=json.dumps(SCHEMAS[name], sort_keys=True).encode())
            channels.append(w.register_channel(topic=topic, message_encoding="json",
                                               schema_id=sid))
        seqs = [0] * len(TOPICS)
        for done, j in enumerate(order, 1):
            k, i = int(topic_of[j]), int(index_of[j])
            t = int(all_t[j])
            if k == 0:
                msg = {"timestamp": _stamp(t),
                       **{f: _clean(v[i]) for f, v in cols.items()},
                       "wheel_down": bool(down[i])}
            elif k == 1:
                name, sigma, colour = _fix(gps, i)
                msg = {"timestamp": _stamp(t), "frame_id": GPS_FRAME,
                       "latitude": float(gps["lat"][i]), "longitude": float(gps["lon"][i]),
                       "altitude": 0.0,
                       "position_covariance": [sigma ** 2, 0.0, 0.0, 0.0, sigma ** 2, 0.0,
                                               0.0, 0.0, (2 * sigma) ** 2],
                       "position_covariance_type": 1, "color": colour}
            elif k == 2:
                _, number, s, within = frames[i]
                msg = {"timestamp": _stamp(t), "frame_id": CAMERA_FRAME,
                       "data": base64.b64encode(packets.packet(s, within)).decode(),
                       "format": "jpeg"}
            elif k == 5:
                name, sigma, _ = _fix(gps, i)
                code = int(np.asarray(gps["fix"])[i]) if "fix" in gps else 0
                msg = {"timestamp": _stamp(t), "fix_code": code, "fix": name,
                       "horizontal_sigma_m": sigma}
            elif k == 6:
                _, number, s, _ = frames[i]
                msg = {"timestamp": _stamp(t), "frame_id": CAMERA_FRAME,
                       "frame_number": int(number), "segment": int(s)}
            elif k == 3:
                row = curves[i][1]
                msg = {"timestamp": _stamp(t),
                       **{c: _clean(row.get(c)) for c in CURVE_FIELDS if c in row}}
                msg["valid"] = is_true(row.get("valid"))
                msg["reject_reason"] = str(row.get("reject_reason") or "")
                msg["friction_class"] = str(row.get("friction_class") or "")
            else:
                row = curves[i][1]
                ok = is_true(row.get("valid"))
                f = _clean(row.get("cof_half_slip"))
                text = (f"curve {int(row['seq']):04d} {row.get('friction_class') or '-'} "
                        f"f={f:.3f}" if f is not None else f"curve {int(row['seq']):04d}")
                if not ok:
                    text += f" invalid: {row.get('reject_reason') or '?'}"
                msg = {"timestamp": _stamp(t), "level": 2 if ok else 3, "message": text,
                       "name": str(row.get("curve_id", "")), "file": "", "line": 0}
            w.add_message(channels[k], log_time=t, data=_dumps(msg), publish_time=t,
                          sequence=seqs[k])
            seqs[k] += 1
            if done % 2000 == 0 or done == total:
                hook(stage, done, total)
        w.add_metadata("trispec.run", {"run_id": rid, "night": run_result.night,
                                       "run": run_result.run, "status": run_result.status})
        w.finish()
    return path
