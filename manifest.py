"""Incremental, resumable batch processing: the manifest and the per-run records.

The manifest
------------
``OUT/manifest.json`` records, per run, a *key*: the SHA-256 over the content hashes of
every input file of the run (all files below the run directory, the campaign
``calibration.toml`` and the night's), the processing configuration and the software
version.  A run whose key is unchanged and whose record exists is not processed again;
a changed one is redone; ``--force`` redoes all.  The manifest also keeps, once, the
wall-clock times of each invocation and of each run's processing: the only place where
outputs depend on when they were made.

The per-run record
------------------
``OUT/<night>/<run>/run.json`` holds what the campaign stage needs from a run without
reprocessing it: status, error, classifier rows, log issues, notes, metadata and the GPS
track (decimated to 1 Hz) for the KMZ.  It is written after the run's other outputs and
before the manifest entry: a run killed anywhere before its manifest entry is simply
redone by the next invocation.

Every file is written atomically; temporary files a killed process left behind
(``.<name>.<random>.tmp``) are removed when the next invocation starts.
"""

from __future__ import annotations

import contextlib
import datetime as _dt
import hashlib
import json
import math
import os
import shutil
import time
import warnings
from pathlib import Path

import numpy as np

from . import __version__
from .ingest.campaign import RunSpec
from .atomic import atomic_write_text
from .pipeline.config import Config
from .pipeline.results import RunResult

MANIFEST = "manifest.json"
RECORD = "run.json"
_HASH_BLOCK = 1 << 22
_MIN_HASH_BLOCK = 1 << 20
#: a file modified less than this before it was hashed is re-hashed next time (2 s:
#: coarser than any file system's time stamp granularity but FAT's)
_RACY_NS = 2_000_000_000


class HashingStopped(Exception):
    """The hashing of inputs was stopped (:func:`file_sha256` ``stop``)."""


def file_sha256(path: Path, stop=None) -> str:
    """Content hash of a file.

    Read in blocks of up to :data:`_HASH_BLOCK` into one reused buffer (as
    :func:`hashlib.file_digest`, no new bytes object per block); both the read and the
    hashing of a block run without the GIL, so a thread hashing the inputs of the next
    run (``trispec.process``) hardly slows the one processing this run.
    """
    h = hashlib.sha256()
    with open(path, "rb", buffering=0) as fh:
        size = os.fstat(fh.fileno()).st_size
        # sized by the file, but never small: a file that grows while it is read, or
        # a file system that says 0, is still read in large blocks
        buf = bytearray(min(max(size + 1, _MIN_HASH_BLOCK), _HASH_BLOCK))
        view = memoryview(buf)
        while True:
            if stop is not None and stop.is_set():
                raise HashingStopped(str(path))
            n = fh.readinto(buf)
            if not n:
                break
            h.update(view[:n])
    return h.hexdigest()


def input_hashes(spec: RunSpec, campaign_calibration: Path,
                 known: dict | None = None, stop=None) -> dict[str, dict]:
    """Content hash of every input file of a run, by path relative to the campaign.

    Returns ``{relative path: {"sha256", "size", "mtime_ns", "ctime_ns", "ino",
    "hashed_ns"}}``.  ``known`` is the same mapping from the previous manifest.

    The stored hash of a file is reused, without reading the file again, only when its
    size, modification time, inode change time and inode number are all unchanged and
    the file was last modified well before it was hashed (what git does for its index):
    a content change always changes the inode change time (``ctime``), which no user
    tool can set back, so content rewritten with the same size and a restored ``mtime``
    (``touch -r``, ``cp -p``, an editor that keeps times) is re-hashed; a file modified
    within :data:`_RACY_NS` of its hashing ("racily clean") is always re-hashed.  A file
    with the same content but new times is re-hashed and found unchanged.  A file that
    is a symbolic link leaving the run (or night) directory is not read: its entry says
    so, and the run refuses it (:meth:`RunSpec.outside`).
    """
    files = [p for p in sorted(spec.path.rglob("*")) if p.is_file()]
    files.append(Path(campaign_calibration))
    if spec.night_calibration is not None:
        files.append(spec.night_calibration)
    root = Path(campaign_calibration).parent
    known = known or {}
    out = {}
    for p in files:  # one iteration per file
        try:
            rel = str(p.relative_to(root))
        except ValueError:
            rel = str(p)
        if p != Path(campaign_calibration) and spec.outside(p):
            out[rel] = {"sha256": "refused: symbolic link leaving the run", "size": -1,
                        "mtime_ns": -1}
            continue
        try:
            st = p.stat()
            old = known.get(rel)
            if (isinstance(old, dict) and old.get("sha256")
                    and not str(old["sha256"]).startswith(("unreadable", "refused"))
                    and old.get("size") == st.st_size
                    and old.get("mtime_ns") == st.st_mtime_ns
                    and old.get("ctime_ns") == st.st_ctime_ns
                    and old.get("ino") == st.st_ino
                    and isinstance(old.get("hashed_ns"), int)
                    and st.st_mtime_ns < old["hashed_ns"] - _RACY_NS
                    and st.st_ctime_ns < old["hashed_ns"] - _RACY_NS):
                digest, hashed = old["sha256"], old["hashed_ns"]
            else:
                hashed = time.time_ns()
                digest = file_sha256(p, stop)
            out[rel] = {"sha256": digest, "size": st.st_size, "mtime_ns": st.st_mtime_ns,
                        "ctime_ns": st.st_ctime_ns, "ino": st.st_ino, "hashed_ns": hashed}
        except OSError as exc:  # unreadable: part of the key, the run will report it
            out[rel] = {"sha256": f"unreadable: {exc.strerror}", "size": -1, "mtime_ns": -1}
    return out


def run_key(spec: RunSpec, campaign_calibration: Path, cfg: Config,
            known: dict | None = None, outputs: dict | None = None,
            stop=None) -> tuple[str, dict]:
    """(key, input hashes) of a run: input contents, configuration, software version
    and the per-run outputs asked for (``outputs``: which of pictures, clips, MCAP
    were skipped, the clip mode), so that a run first made with ``--skip pictures`` gets
    its pictures when asked again without it.  ``stop``: a ``threading.Event``; once
    set, the hashing stops at the next block with :class:`HashingStopped`.
    """
    hashes = input_hashes(spec, campaign_calibration, known, stop)
    doc = {"inputs": {k: v["sha256"] for k, v in hashes.items()}, "config": cfg.as_dict(),
           "version": __version__, "outputs": outputs or {}}
    key = hashlib.sha256(json.dumps(doc, sort_keys=True).encode()).hexdigest()
    return key, hashes


def _now() -> str:
    return _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")


class Manifest:
    """The ``OUT/manifest.json`` of an output directory."""

    def __init__(self, out_dir: Path):
        self.path = Path(out_dir) / MANIFEST
        self.doc = {"software": "trispec-process", "runs": {}, "invocations": []}
        if self.path.is_file():
            try:
                doc = json.loads(self.path.read_text(encoding="utf-8"))
                ok = (isinstance(doc, dict) and isinstance(doc.get("runs"), dict)
                      and isinstance(doc.get("invocations", []), list)
                      and all(isinstance(v, dict) for v in doc["runs"].values()))
            except (json.JSONDecodeError, UnicodeDecodeError, OSError):
                ok = False
            if ok:
                doc.setdefault("invocations", [])
                self.doc = doc
            else:
                warnings.warn(f"{self.path}: unreadable or not a manifest; it is rebuilt "
                              "and every run is redone", stacklevel=2)
                self.doc = {"software": "trispec-process", "runs": {}, "invocations": [],
                            "note": "previous manifest unreadable: everything redone"}

    def entry(self, run_id: str) -> dict | None:
        """The stored entry of a run, if any."""
        return self.doc["runs"].get(run_id)

    def is_current(self, run_id: str, key: str, out_dir: Path, night: str, run: str) -> bool:
        """True when the run's key is unchanged and its record exists."""
        e = self.entry(run_id)
        return bool(e and e.get("key") == key and readable_record(out_dir, night, run))

    def record_run(self, run_id: str, key: str, hashes: dict, status: str,
                   started: str) -> None:
        """Store a processed run's entry and save the manifest."""
        self.doc["runs"][run_id] = {"key": key, "status": status, "inputs": hashes,
                                    "version": __version__, "processed_started": started,
                                    "processed_finished": _now()}
        self.save()

    def start_invocation(self, argv: dict) -> None:
        """Note when and how this invocation started."""
        self.doc.setdefault("invocations", []).append({"started": _now(), **argv})
        self.save()

    def finish_invocation(self, summary: dict) -> None:
        """Note when this invocation ended and what it did."""
        inv = self.doc.setdefault("invocations", [{}])
        inv[-1].update({"finished": _now(), **summary})
        self.save()

    def save(self) -> None:
        """Write atomically."""
        self.path.parent.mkdir(parents=True, exist_ok=True)
        atomic_write_text(self.path, json.dumps(self.doc, indent=1, sort_keys=True) + "\n")


def record_path(out_dir: Path, night: str, run: str) -> Path:
    """Where the run record lives."""
    return Path(out_dir) / night / run / RECORD


def _clean(obj):
    """JSON-safe copy: NaN -> None, numpy scalars -> Python."""
    if isinstance(obj, dict):
        return {str(k): _clean(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_clean(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _clean(obj.tolist())
    if isinstance(obj, (np.floating, float)):
        f = float(obj)
        return None if math.isnan(f) or math.isinf(f) else f
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, (np.bool_,)):
        return bool(obj)
    return obj


def record_of(res) -> dict:
    """The per-run record of a :class:`~trispec.pipeline.runner.RunResult`."""
    gps = res.signals.get("gps") if isinstance(res.signals, dict) else None
    track = None
    if gps is not None and len(gps.get("utc_ns", [])):
        t = np.asarray(gps["utc_ns"])
        # one point a second is plenty for a track line in Google Earth
        keep = np.concatenate([[True], np.diff(t // 1_000_000_000) > 0])
        track = {k: np.asarray(v)[keep] for k, v in gps.items()}
    return _clean({"night": res.night, "run": res.run, "status": res.status,
                   "error": res.error, "rows": res.rows, "log_issues": res.log_issues,
                   "notes": [n for n in res.notes if "\n" not in n],
                   "metadata": res.metadata, "gps": track,
                   "time_base": res.time_base, "warnings": res.warnings})


def write_record(out_dir: Path, res) -> None:
    """Write the run record (atomically)."""
    atomic_write_text(record_path(out_dir, res.night, res.run),
                      json.dumps(record_of(res), indent=1, sort_keys=True) + "\n")


def load_record(out_dir: Path, night: str, run: str):
    """A light :class:`~trispec.pipeline.runner.RunResult` from a stored record.

    ``curves`` stay empty (they are on disk as TSV) and ``cached`` is True, so the
    writers leave the run's own files as they are.
    """
    doc = json.loads(record_path(out_dir, night, run).read_text(encoding="utf-8"))
    rows = [{k: (np.nan if v is None else v) for k, v in r.items()} for r in doc["rows"]]
    for r in rows:  # frame columns: keep empty as None for the Int64 column
        for cam in (1, 2, 3):
            for end in ("start", "stop"):
                k = f"frame{cam}_{end}"
                if k in r and isinstance(r[k], float) and math.isnan(r[k]):
                    r[k] = None
    res = RunResult(doc["night"], doc["run"], doc["status"], doc["error"], rows, {},
                    doc["log_issues"], doc["notes"], doc["metadata"])
    if doc.get("gps"):
        res.signals = {"gps": {k: np.asarray([np.nan if x is None else x for x in v])
                               for k, v in doc["gps"].items()}}
        res.signals["gps"]["utc_ns"] = res.signals["gps"]["utc_ns"].astype(np.int64)
    res.time_base = doc.get("time_base") or {}
    res.warnings = list(doc.get("warnings") or [])
    res.cached = True
    return res


class RawDataError(ValueError):
    """An output operation would touch a path of the raw campaign."""


def _related(a: Path, b: Path) -> bool:
    """True when ``a`` and ``b`` (resolved) are the same path or one contains the other."""
    return a == b or a in b.parents or b in a.parents


def guard_outside_campaign(path: Path, campaign_root: Path, what: str = "touch") -> None:
    """Raise :class:`RawDataError` if ``path`` is, lies inside or contains the campaign.

    Symbolic links are resolved on both sides, so a link from OUT into the campaign
    counts as the campaign.  The raw data are never written, moved or deleted.
    """
    if campaign_root is None:
        raise RawDataError(f"refusing to {what} {path}: campaign root unknown")
    p, c = Path(path).resolve(), Path(campaign_root).resolve()
    if _related(p, c):
        raise RawDataError(f"refusing to {what} {path} (resolves to {p}): it is, contains or "
                           f"lies inside the raw campaign {campaign_root} (resolves to {c})")


def remove_run_outputs(out_dir: Path, night: str, run: str, campaign_root: Path) -> None:
    """Remove a run's previous outputs before it is redone (stale curves go too).

    Raises :class:`RawDataError` (nothing removed) if ``OUT/<night>/<run>`` is, contains
    or lies inside ``campaign_root`` (symbolic links resolved).
    """
    d = Path(out_dir) / night / run
    guard_outside_campaign(d, campaign_root, "remove")
    if d.is_symlink():  # a link elsewhere: drop the link, never what it points to
        d.unlink()
    elif d.is_dir():
        shutil.rmtree(d)


def remove_stale_temporaries(out_dir: Path, campaign_root: Path | None = None) -> int:
    """Delete ``.<name>.<random>.tmp`` files left by a killed process; return the count.

    Nothing at or below ``campaign_root`` is touched (nor even listed), even when the
    campaign lies inside OUT; symbolic links are not followed.  Raises
    :class:`RawDataError` if OUT itself is, or lies inside, the campaign.
    """
    out_dir = Path(out_dir)
    guard = Path(campaign_root).resolve() if campaign_root is not None else None
    if guard is not None:
        o = out_dir.resolve()
        if o == guard or guard in o.parents:
            raise RawDataError(f"refusing to clean {out_dir}: it lies inside the raw "
                               f"campaign {campaign_root}")
    n = 0
    for dirpath, dirnames, filenames in os.walk(out_dir):
        base = Path(dirpath)
        if guard is not None:  # never descend into the campaign
            dirnames[:] = [d for d in dirnames if (base / d).resolve() != guard]
        for name in filenames:
            if not (name.startswith(".") and name.endswith(".tmp")):
                continue
            p = base / name
            if guard is not None and _related(p.resolve(), guard):
                continue
            if p.is_file() and not p.is_symlink():
                p.unlink()
                n += 1
    return n


class OutLockedError(ValueError):
    """Another invocation is writing into the same OUT."""


@contextlib.contextmanager
def locked(out_dir: Path):
    """Hold the lock of ``out_dir`` for one invocation.

    A second ``run`` into the same OUT is refused at once with
    :class:`OutLockedError` instead of racing the first (its start-up clean-up would
    remove the other's temporaries).  The lock is an advisory ``flock`` on the OUT
    directory itself: no lock file is left, and the lock goes with the process however
    it ends, so a killed run leaves no stale lock.
    """
    import fcntl

    fd = os.open(out_dir, os.O_RDONLY)
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            raise OutLockedError(
                f"{out_dir}: another trispec-process run is writing into this output "
                "directory; wait for it to finish or choose another -o") from None
        yield
    finally:
        os.close(fd)


def readable_record(out_dir: Path, night: str, run: str) -> bool:
    """True when the run's stored record exists and can be read back."""
    p = record_path(out_dir, night, run)
    if not p.is_file():
        return False
    try:
        load_record(out_dir, night, run)
    except (OSError, ValueError, KeyError, TypeError):
        warnings.warn(f"{p}: damaged run record; the run is processed again", stacklevel=2)
        return False
    return True
