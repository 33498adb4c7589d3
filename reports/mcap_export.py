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
``/camera1/image``       ``foxglove.CompressedImage`` camera-1 frame with a picture
                                                     (the JPEG packet as recorded,
                                                     ``format: jpeg``, base64 in JSON)
``/trispec/curves``      ``trispec.Curve``           detected cycle, at its start: the
                                                     classifier row (key values)
``/trispec/events``      ``foxglove.Log``            detected cycle, at its start: one
                                                     line "curve 0003 high f=0.21" (INFO)
                                                     or "... invalid: reason" (WARNING)
=======================  ==========================  ===================================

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

__all__ = ["SIGNAL_FIELDS", "TOPICS", "write_run_mcap"]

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
TOPICS = ("/trispec/signals", "/gps", "/camera1/image", "/trispec/curves", "/trispec/events")

_TIME = {"type": "object", "title": "time",
         "properties": {"sec": {"type": "integer", "minimum": 0},
                        "nsec": {"type": "integer", "minimum": 0, "maximum": 999999999}}}
_NUM = {"type": ["number", "null"]}

SCHEMAS = {
    "trispec.Signals": {
        "title": "trispec.Signals", "type": "object",
        "description": "Synchronised, calibrated TriSpec signals (one sample)",
        "properties": {"timestamp": _TIME,
                       **{f: {**_NUM, "description": f} for f, _, _ in SIGNAL_FIELDS},
                       "wheel_down": {"type": "boolean"}},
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
        },
    },
    "foxglove.CompressedImage": {
        "title": "foxglove.CompressedImage", "type": "object",
        "description": "A compressed image",
        "properties": {"timestamp": _TIME, "frame_id": {"type": "string"},
                       "data": {"type": "string", "contentEncoding": "base64"},
                       "format": {"type": "string"}},
    },
    "trispec.Curve": {
        "title": "trispec.Curve", "type": "object",
        "description": "One detected measuring cycle (classifier.csv row)",
        "properties": {"timestamp": _TIME, "curve_id": {"type": "string"},
                       "valid": {"type": "boolean"}, "reject_reason": {"type": "string"},
                       "friction_class": {"type": "string"}},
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
                                  "foxglove.Log"), strict=True))
#: Values of the classifier row copied into ``/trispec/curves``.
CURVE_FIELDS = ("curve_id", "seq", "start_utc", "stop_utc", "duration_s", "lat", "lon",
                "distance_m", "train_speed_kmh", "frame1_start", "frame1_stop",
                "frame2_start", "frame2_stop", "frame3_start", "frame3_stop",
                "slip_max_pct", "cof_half_slip", "friction_class", "valid", "reject_reason",
                "fit_a", "fit_b", "fit_c", "cof_max", "slip_at_cof_max", "cof_09max",
                "slip_at_cof_09max", "cof_15", "slope_15", "initial_slope")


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
    times = [t_sig, t_gps, t_cam, t_cur, t_cur]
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
                msg = {"timestamp": _stamp(t), "frame_id": "gps",
                       "latitude": float(gps["lat"][i]), "longitude": float(gps["lon"][i]),
                       "altitude": 0.0, "position_covariance": [0.0] * 9,
                       "position_covariance_type": 0}
            elif k == 2:
                _, number, s, within = frames[i]
                msg = {"timestamp": _stamp(t), "frame_id": f"camera1/frame/{number}",
                       "data": base64.b64encode(packets.packet(s, within)).decode(),
                       "format": "jpeg"}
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
