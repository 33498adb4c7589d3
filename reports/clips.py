"""Video clips per curve ``OUT/<night>/<run>/clips/<seq>.avi`` (thesis 5.4.6.5).

For each cycle, the camera-1 frames from ``frame1_start`` to ``frame1_stop``: every
frame that the camera wrote in that range (``1.log`` lists them; dropped frames are
simply absent from log and files, so the clip goes from one written frame to the
next), found across the AVI segment files with
:meth:`trispec.ingest.video.CameraVideo.locate`.

Two modes:

``overlay`` (default)
    each frame is decoded once, the frame number and its UTC stamp are drawn into a
    dark band at the bottom and, above it, the curve (id, class or "rejected") with
    the live slip [%], COF and train speed at the frame's time (interpolated from the
    run's synchronised signals when given); the top rows of the picture are left as
    they are.  It is encoded again as JPEG at the quality of the source
    (:func:`matching_quality`: the quality at which re-encoding four frames spread
    over the run's log gives their recorded size), so clips take about the room of the raw video
    instead of 3.4 times it (quality 90 from quality-30 sources, issue 17); sources
    that are not MJPG use :data:`JPEG_QUALITY`.
``lossless``
    the JPEG packets of the range are copied byte for byte (every MJPG frame is a key
    frame); only a JPEG comment segment (``COM``, ignored by decoders) with
    ``"frame <n> <utc>"`` is inserted after the start-of-image marker, so the image
    data is untouched and nothing is decoded.

Frames that the log lists but whose segment file is missing or unreadable become
placeholder frames (mid grey, "frame <n>: no picture (<reason>)"), so a clip always
has one frame per written frame of the range and its length matches the log.

Each needed frame is read (and in overlay mode decoded and encoded) at most once per
run, also where consecutive cycles share a boundary frame: the JPEG goes to every
open clip that contains it.  Reading is sequential in one thread; decoding, drawing
and encoding run on a small thread pool (OpenCV releases the GIL), in batches, and
the frames are written in order, so the files do not depend on the thread count.
JPEG packets are read straight from the RIFF structure of the MJPG segments (AVI 1.0
and OpenDML ``AVIX`` parts); a segment that is not MJPG (the 16-bit spectral cameras
2 and 3, FFV1) is read with OpenCV instead, sequentially, and scaled to 8 bit.

Beside each clip, ``<seq>.srt`` (SubRip, one cue per frame: curve id, class, live
slip/COF/speed, frame number and UTC), in both modes: with ``lossless`` (the packet
copy, exactly the size of the raw frames) a player shows the overlay as subtitles.
An MP4 (H.264) option is not offered: OpenCV's FFmpeg here has no software H.264
encoder (only ``h264_v4l2m2m``, which needs hardware) and PyAV is not a dependency.

Clips are written as MJPG in a plain RIFF AVI 1.0 container by :class:`MjpgAviWriter`
(OpenCV's FFmpeg writer silently writes 640 x 510 for 640 x 511 input; this writer
keeps the camera's size), atomically, and are byte-identical for the same input.
"""

from __future__ import annotations

import dataclasses
import os
import struct
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import cv2
import numpy as np

from ..ingest.readers import LogError, read_log
from ..ingest.video import CameraVideo, index_camera
from ..atomic import atomic_path, atomic_write_text

__all__ = [
    "ClipSpec",
    "MjpgAviWriter",
    "RiffMjpgReader",
    "clip_specs",
    "draw_overlay",
    "jpeg_with_comment",
    "write_run_clips",
]

#: JPEG quality of re-encoded (overlay) frames when the source quality is unknown.
JPEG_QUALITY = 90
#: Range of the matched JPEG quality (:func:`matching_quality`).
QUALITY_RANGE = (20, 95)
#: Height [px] of the overlay band at the bottom of each frame.
OVERLAY_BAND = 28
#: Height [px] of the curve band above it (curve id, class, live slip/COF/speed).
INFO_BAND = 20
MODES = ("overlay", "lossless")
_BATCH = 32  # frames read, then transformed in parallel, per step


class ClipError(RuntimeError):
    """A clip cannot be written (bad arguments or unreadable input)."""


# --------------------------------------------------------------------------- reading
class RiffMjpgReader:
    """JPEG packets of the first video stream of an MJPG AVI, read from the RIFF tree.

    Opening scans the chunk headers only (one small read per frame); :meth:`packet`
    then reads one frame's bytes.  Handles AVI 1.0 files and OpenDML files with
    ``RIFF AVIX`` continuation parts, ``LIST rec`` groups and ``JUNK`` padding.

    Raises
    ------
    ClipError
        Not a RIFF AVI, or the stream is not MJPG.
    """

    def __init__(self, path):
        self.path = Path(path)
        self._fh = open(self.path, "rb")
        self.entries: list[tuple[int, int]] = []
        self.fourcc = b""
        try:
            self._scan()
        except (struct.error, ValueError) as exc:
            self._fh.close()
            raise ClipError(f"{self.path}: not a readable RIFF AVI ({exc})") from None
        if self.fourcc.upper() not in (b"MJPG", b"AVRN", b"LJPG", b"JPEG", b"MJPA"):
            self._fh.close()
            raise ClipError(f"{self.path}: video stream is {self.fourcc!r}, not MJPG")

    def _scan(self):
        fh = self._fh
        fh.seek(0, 2)
        size = fh.tell()
        pos = 0
        first = True
        while pos + 12 <= size:
            fh.seek(pos)
            tag, length, kind = struct.unpack("<4sI4s", fh.read(12))
            if tag != b"RIFF" or kind not in (b"AVI ", b"AVIX"):
                if first:
                    raise ValueError("no RIFF AVI header")
                break
            first = False
            self._walk(pos + 12, min(pos + 8 + length, size))
            pos += 8 + length + (length & 1)

    def _walk(self, start, end):
        fh = self._fh
        pos = start
        while pos + 8 <= end:
            fh.seek(pos)
            tag, length = struct.unpack("<4sI", fh.read(8))
            if tag == b"LIST":
                kind = fh.read(4)
                if kind in (b"hdrl", b"strl", b"movi", b"rec "):
                    self._walk(pos + 12, min(pos + 8 + length, end))
            elif tag == b"strh" and not self.fourcc:
                head = fh.read(8)
                if head[:4] == b"vids":
                    self.fourcc = head[4:8]
            elif tag == b"strf" and self.fourcc in (b"\0\0\0\0", b""):
                self.fourcc = fh.read(20)[16:20]
            elif tag[:2] == b"00" and tag[2:] in (b"dc", b"db") and length > 0:
                self.entries.append((pos + 8, length))
            pos += 8 + length + (length & 1)

    def __len__(self) -> int:
        return len(self.entries)

    def packet(self, i: int) -> bytes:
        """Return the JPEG bytes of frame ``i`` of this file."""
        off, n = self.entries[i]
        self._fh.seek(off)
        return self._fh.read(n)

    def frame(self, i: int) -> np.ndarray:
        """Frame ``i`` decoded (BGR uint8)."""
        img = cv2.imdecode(np.frombuffer(self.packet(i), np.uint8), cv2.IMREAD_COLOR)
        if img is None:
            raise ClipError(f"{self.path}: frame {i} is not a decodable JPEG")
        return img

    def close(self) -> None:
        """Close the file."""
        self._fh.close()


class CvSequentialReader:
    """Frames of a non-MJPG segment through OpenCV, read forward only.

    16-bit grey frames are scaled to 8 bit (``>> 8``) and made BGR.
    """

    def __init__(self, path):
        self.path = Path(path)
        self.cap = cv2.VideoCapture(str(self.path))
        if not self.cap.isOpened():
            raise ClipError(f"{self.path}: OpenCV cannot open this video")
        self.cap.set(cv2.CAP_PROP_CONVERT_RGB, 0)
        self.pos = 0

    def frame(self, i: int) -> np.ndarray:
        """Frame ``i`` (``i`` must not decrease between calls)."""
        if i < self.pos:
            raise ClipError(f"{self.path}: frames must be read in order ({i} < {self.pos})")
        while self.pos < i:
            if not self.cap.grab():
                raise ClipError(f"{self.path}: frame {self.pos} missing")
            self.pos += 1
        ok, img = self.cap.read()
        self.pos += 1
        if not ok or img is None:
            raise ClipError(f"{self.path}: frame {i} missing")
        if img.dtype != np.uint8:
            img = (img >> 8).astype(np.uint8)
        if img.ndim == 2:
            img = cv2.cvtColor(img, cv2.COLOR_GRAY2BGR)
        return img

    def close(self) -> None:
        """Release the capture."""
        self.cap.release()


# --------------------------------------------------------------------------- writing
def _chunk_header(fourcc: bytes, n: int) -> bytes:
    return fourcc + struct.pack("<I", n)


class MjpgAviWriter:
    """Streams JPEG frames into an MJPG RIFF AVI 1.0 file (written atomically).

    Use as a context manager; the headers (frame count, largest frame) are patched
    when it closes.  The frame size is written as given (640 x 511 stays 640 x 511).
    """

    def __init__(self, path, width: int, height: int, fps: float = 25.0):
        self.path = Path(path)
        self.width, self.height = int(width), int(height)
        self.fps = float(fps)
        self._ctx = None
        self._fh = None
        self._index = bytearray()
        self._movi_start = 0
        self.n_frames = 0
        self._max = 0

    def _headers(self, riff_size: int, movi_size: int) -> bytes:
        n, maxsz, w, h = self.n_frames, self._max, self.width, self.height
        rate_num, rate_den = int(round(self.fps * 1000)), 1000
        usec = int(round(1e6 / self.fps))
        avih = struct.pack("<IIIIIIIIII4I", usec, int(maxsz * self.fps), 0, 0x10, n, 0, 1,
                           maxsz, w, h, 0, 0, 0, 0)
        strh = struct.pack("<4s4sIHHIIIIIIIIhhhh", b"vids", b"MJPG", 0, 0, 0, 0, rate_den,
                           rate_num, 0, n, maxsz, 0xFFFFFFFF, 0, 0, 0, w, h)
        strf = struct.pack("<IiiHH4sIiiII", 40, w, h, 1, 24, b"MJPG", w * h * 3, 0, 0, 0, 0)
        strl = (b"strl" + _chunk_header(b"strh", len(strh)) + strh
                + _chunk_header(b"strf", len(strf)) + strf)
        hdrl = (b"hdrl" + _chunk_header(b"avih", len(avih)) + avih
                + b"LIST" + struct.pack("<I", len(strl)) + strl)
        return (b"RIFF" + struct.pack("<I", riff_size) + b"AVI "
                + b"LIST" + struct.pack("<I", len(hdrl)) + hdrl
                + b"LIST" + struct.pack("<I", movi_size) + b"movi")

    def __enter__(self):
        self._ctx = atomic_path(self.path)
        tmp = self._ctx.__enter__()
        self._fh = open(tmp, "wb")
        self._fh.write(self._headers(0, 0))
        self._movi_start = self._fh.tell() - 4  # offsets in idx1 count from 'movi'
        return self

    def write(self, jpeg: bytes) -> None:
        """Append one JPEG frame."""
        n = len(jpeg)
        off = self._fh.tell() - self._movi_start
        self._fh.write(_chunk_header(b"00dc", n))
        self._fh.write(jpeg)
        if n & 1:
            self._fh.write(b"\0")
        self._index += struct.pack("<4sIII", b"00dc", 0x10, off, n)
        self.n_frames += 1
        self._max = max(self._max, n)

    def __exit__(self, exc_type, exc, tb):
        try:
            if exc_type is None:
                movi_end = self._fh.tell()
                self._fh.write(_chunk_header(b"idx1", len(self._index)))
                self._fh.write(self._index)
                end = self._fh.tell()
                self._fh.seek(0)
                self._fh.write(self._headers(end - 8, movi_end - self._movi_start))
        finally:
            self._fh.close()
            self._ctx.__exit__(exc_type, exc, tb)
        return False


# --------------------------------------------------------------------------- frames
def utc_text(utc_ns: int) -> str:
    """``YYYY-MM-DD HH:MM:SS.mmm UTC`` of a time stamp [ns]."""
    s = np.datetime_as_string(np.datetime64(int(utc_ns), "ns"), unit="ms")
    return s.replace("T", " ") + " UTC"


def draw_overlay(img: np.ndarray, frame_number: int, utc_ns: int, camera: int = 1,
                 info: str = "") -> np.ndarray:
    """Draw ``cam <c>  frame <n>  <UTC>`` into a dark band at the bottom (in place) and
    ``info`` (the curve and live values) into a band above it.
    """
    h = img.shape[0]
    if info:
        top = img[h - OVERLAY_BAND - INFO_BAND:h - OVERLAY_BAND]
        top //= 4
        cv2.putText(img, info, (8, h - OVERLAY_BAND - 5), cv2.FONT_HERSHEY_SIMPLEX, 0.45,
                    (255, 255, 255), 1, cv2.LINE_AA)
    band = img[h - OVERLAY_BAND:]
    band //= 4  # darken, keep the scene faintly visible
    cv2.putText(img, f"cam {camera}  frame {int(frame_number)}  {utc_text(utc_ns)}",
                (8, h - 9), cv2.FONT_HERSHEY_SIMPLEX, 0.6, (255, 255, 255), 1, cv2.LINE_AA)
    return img


def placeholder_frame(width: int, height: int, frame_number: int, utc_ns: int, reason: str,
                      camera: int = 1) -> np.ndarray:
    """Draw a mid-grey frame saying that the written frame has no picture."""
    img = np.full((height, width, 3), 96, np.uint8)
    cv2.putText(img, f"frame {int(frame_number)}: no picture", (20, height // 2 - 14),
                cv2.FONT_HERSHEY_SIMPLEX, 0.9, (255, 255, 255), 2, cv2.LINE_AA)
    cv2.putText(img, f"({reason})", (20, height // 2 + 22), cv2.FONT_HERSHEY_SIMPLEX, 0.6,
                (255, 255, 255), 1, cv2.LINE_AA)
    return draw_overlay(img, frame_number, utc_ns, camera)


def matching_quality(packets, lo: int = QUALITY_RANGE[0], hi: int = QUALITY_RANGE[1]):
    """The JPEG quality that re-encodes ``packets`` (recorded JPEGs) at their size.

    Decodes the packets and bisects the OpenCV quality whose encoded total size does
    not exceed the recorded one: a data-driven match of the recorder's setting
    (quality 30 for the TriSpec cameras, thesis 5.2) without parsing quantisation
    tables.  Returns None when no packet decodes.
    """
    imgs = [cv2.imdecode(np.frombuffer(p, np.uint8), cv2.IMREAD_COLOR) for p in packets]
    pairs = [(im, len(p)) for im, p in zip(imgs, packets, strict=True) if im is not None]
    if not pairs:
        return None
    target = sum(n for _, n in pairs)

    def size(q):
        return sum(len(cv2.imencode(".jpg", im, [cv2.IMWRITE_JPEG_QUALITY, q,
                                                 cv2.IMWRITE_JPEG_OPTIMIZE, 1])[1])
                   for im, _ in pairs)

    while lo < hi:
        mid = (lo + hi + 1) // 2
        if size(mid) <= target:
            lo = mid
        else:
            hi = mid - 1
    return lo


def jpeg_with_comment(jpeg: bytes, comment: str) -> bytes:
    """``jpeg`` with a COM segment holding ``comment`` right after SOI (no re-encoding)."""
    if jpeg[:2] != b"\xff\xd8":
        raise ClipError("packet is not a JPEG image (no SOI marker)")
    text = comment.encode("ascii", "replace")[:65000]
    return jpeg[:2] + b"\xff\xfe" + struct.pack(">H", len(text) + 2) + text + jpeg[2:]


def jpeg_comment(jpeg: bytes) -> str | None:
    """Return the first COM segment of a JPEG (the one :func:`jpeg_with_comment` adds)."""
    if jpeg[2:4] != b"\xff\xfe":
        return None
    (n,) = struct.unpack(">H", jpeg[4:6])
    return jpeg[6:4 + n].decode("ascii", "replace")


# --------------------------------------------------------------------------- clips
@dataclasses.dataclass(frozen=True)
class ClipSpec:
    """One clip: which lines of the frame log (positions ``first..last``) go in."""

    seq: int
    first: int
    last: int

    @property
    def n_frames(self) -> int:
        """Frames in the clip."""
        return self.last - self.first + 1


def clip_specs(rows, frame_numbers: np.ndarray, camera: int = 1) -> list[ClipSpec]:
    """Clip ranges (positions in the frame log) for the classifier rows of a run.

    A row whose ``frame<camera>_start`` / ``_stop`` is empty gets no clip.  The frame
    numbers of the log must not decrease (the camera counts up).
    """
    specs = []
    for row in rows:
        a, b = row.get(f"frame{camera}_start"), row.get(f"frame{camera}_stop")
        if a is None or b is None:
            continue
        try:
            a, b = int(a), int(b)
        except (TypeError, ValueError):
            continue
        i0 = int(np.searchsorted(frame_numbers, a, side="left"))
        i1 = int(np.searchsorted(frame_numbers, b, side="right")) - 1
        if i1 >= i0:
            specs.append(ClipSpec(int(row["seq"]), i0, i1))
    return specs


def _frame_log(run_path: Path, camera: int):
    try:
        tab = read_log(run_path / f"{camera}.log", "frames")
    except LogError:
        return None
    if len(tab) == 0:
        return None
    written = tab.line - 1 - int(tab.has_header)  # k-th line = k-th written frame
    numbers = tab.values["frame"].astype(np.int64)
    order = np.argsort(numbers, kind="stable")
    return numbers[order], written[order], tab.utc_ns[order]


class _Segments:
    """Opens each segment once, on first use, and keeps at most one open."""

    def __init__(self, video: CameraVideo):
        self.video = video
        self.current = None
        self.current_i = -1

    def reader(self, i: int):
        if i != self.current_i:
            self.close()
            seg = self.video.segments[i]
            try:
                self.current = RiffMjpgReader(seg.path)
            except ClipError:
                self.current = CvSequentialReader(seg.path)
            self.current_i = i
        return self.current

    def close(self):
        if self.current is not None:
            self.current.close()
        self.current, self.current_i = None, -1


def write_run_clips(out_dir, run_path, rows, *, night: str, run: str, camera: int = 1,
                    mode: str = "overlay", fps: float = 25.0, progress=None,
                    threads: int | None = None, signals=None,
                    quality: int | None = None) -> list[Path]:
    """Write the clips of one run; returns the files written.

    Parameters
    ----------
    out_dir : path-like
        The campaign output folder; clips go to ``<night>/<run>/clips/<seq>.avi``
        (camera 1) or ``<seq>_cam<N>.avi`` (cameras 2 and 3).
    run_path : path-like
        The raw run directory (its ``<camera>.log`` and ``<camera>/*.avi``).
    rows : list of dict
        The classifier rows of the run (``seq``, ``frame<camera>_start/_stop``).
    camera : {1, 2, 3}
    mode : {'overlay', 'lossless'}
        See the module docstring.  ``lossless`` needs MJPG segments.
    fps : float
        Frame rate written into the clip headers [1/s].
    progress : callable, optional
        Progress hook ``progress(stage, done, total)`` (frames).
    threads : int, optional
        Threads for decoding, drawing and encoding in ``overlay`` mode (OpenCV
        releases the GIL); default ``min(2, cpu count)``.  The files do not depend
        on it.
    signals : dict, optional
        The run's synchronised signals (``RunResult.signals``: ``utc_ns``,
        ``slip_pct``, ``cof``, ``v_train_ms``) for the live values of the overlay.
    quality : int, optional
        JPEG quality of the overlay frames (default: :func:`matching_quality` of the
        run's first packets, else :data:`JPEG_QUALITY`).

    Returns
    -------
    list of pathlib.Path
        Empty when the camera has no video folder or no frame log.
    """
    if mode not in MODES:
        raise ClipError(f"Invalid clip mode {mode!r}. Allowed values are {MODES}.")
    if camera not in (1, 2, 3):
        raise ClipError(f"Invalid camera {camera!r}. Allowed values are 1, 2, 3.")
    run_path = Path(run_path)
    video = index_camera(run_path, camera)
    log = _frame_log(run_path, camera)
    if video is None or not video.segments or log is None:
        return []
    numbers, written, utc = log
    specs = clip_specs(rows, numbers, camera)
    if not specs:
        return []
    sizes = [(s.width, s.height) for s in video.segments if s.status == "ok" and s.width]
    width, height = sizes[0] if sizes else (640, 511)
    seg_of, within = video.locate(written)
    base = Path(out_dir) / night / run / "clips"
    suffix = "" if camera == 1 else f"_cam{camera}"
    needed = np.zeros(len(numbers), bool)
    for s in specs:
        needed[s.first:s.last + 1] = True
    positions = np.flatnonzero(needed)
    starts = sorted(specs, key=lambda s: (s.first, s.seq))
    hook = progress or (lambda *a: None)
    stage = f"clips {night}/{run}" + (f" cam {camera}" if camera != 1 else "")
    hook(stage, 0, len(positions))
    segments = _Segments(video)
    open_clips: dict[int, tuple[ClipSpec, MjpgAviWriter]] = {}
    paths = []
    next_start = 0
    if quality is None:  # also in lossless mode, for the placeholder frames
        sample = []
        # four frames spread over the whole log: the same quality for every clip
        # subset of the run
        for p in np.unique(np.linspace(0, len(numbers) - 1, 4).astype(int)):
            kind, payload = _fetch(segments, video, int(seg_of[p]), int(within[p]),
                                   "overlay")
            if kind == "packet":
                sample.append(payload)
        quality = matching_quality(sample) if sample else None
    # optimised Huffman tables: about half the size of OpenCV's default tables
    params = [cv2.IMWRITE_JPEG_QUALITY, int(quality or JPEG_QUALITY),
              cv2.IMWRITE_JPEG_OPTIMIZE, 1]
    texts, owner = _overlay_info(rows, specs, positions, utc, signals)
    info = {p: texts.get((q, p), "") for p, q in owner.items()} if mode == "overlay" else {}
    cues: dict[int, list] = {}
    n_threads = max(1, int(threads if threads is not None else min(2, os.cpu_count() or 1)))
    pool = ThreadPoolExecutor(n_threads) if n_threads > 1 and mode == "overlay" else None

    def finish(args):
        return _finish(*args, camera=camera, mode=mode, width=width, height=height,
                       params=params)

    done = 0
    try:
        for b0 in range(0, len(positions), _BATCH):
            batch = positions[b0:b0 + _BATCH]
            # reading stays in this thread (in order: one pass over the segments);
            # decoding, drawing and encoding release the GIL and go to the threads
            items = [(_fetch(segments, video, int(seg_of[p]), int(within[p]), mode),
                      int(numbers[p]), int(utc[p]), info.get(int(p), "")) for p in batch]
            jpegs = list(pool.map(finish, items)) if pool else [finish(x) for x in items]
            for p, jpeg in zip(batch, jpegs, strict=True):
                while next_start < len(starts) and starts[next_start].first <= p:
                    s = starts[next_start]
                    w = MjpgAviWriter(base / f"{s.seq:04d}{suffix}.avi", width, height, fps)
                    w.__enter__()
                    open_clips[s.seq] = (s, w)
                    next_start += 1
                for seq in list(open_clips):
                    s, w = open_clips[seq]
                    if s.first <= p <= s.last:
                        w.write(jpeg)
                        cues.setdefault(seq, []).append(
                            (int(numbers[p]), int(utc[p]), texts.get((seq, int(p)), "")))
                    if p >= s.last:
                        w.__exit__(None, None, None)
                        paths.append(w.path)
                        atomic_write_text(w.path.with_suffix(".srt"),
                                          srt_text(cues.pop(seq, []), fps))
                        del open_clips[seq]
                done += 1
                hook(stage, done, len(positions))
    except BaseException as exc:
        for _, w in open_clips.values():
            w.__exit__(type(exc), exc, None)
        raise
    finally:
        segments.close()
        if pool is not None:
            pool.shutdown()
    return sorted(paths)


def _fetch(segments, video, seg, k, mode):
    """Read what frame ``k`` of segment ``seg`` needs: ``(kind, payload)``.

    ``kind`` is ``"done"`` (a finished lossless JPEG), ``"packet"`` (JPEG bytes to
    decode), ``"image"`` (a frame decoded by OpenCV's reader) or ``"missing"``
    (payload: the reason).
    """
    if seg < 0:
        return "missing", "segment missing or unreadable"
    name = video.segments[seg].path.name
    try:
        reader = segments.reader(seg)
    except ClipError:
        return "missing", f"{name} unreadable"
    if isinstance(reader, RiffMjpgReader):
        if k >= len(reader):
            return "missing", f"{name} too short"
        return ("done" if mode == "lossless" else "packet"), reader.packet(k)
    try:
        return "image", reader.frame(k)
    except (ClipError, IndexError):
        return "missing", f"{name}: frame {k} unreadable"


def _overlay_info(rows, specs, positions, utc, signals) -> tuple[dict, dict]:
    """The curve line of each frame of each clip.

    Returns ``texts`` ((seq, position) -> text) and ``owner`` (position -> seq of the
    curve the burned-in overlay shows: at a frame shared by two clips, their boundary,
    the curve that starts there).  The live values are the signals interpolated at
    the frame's UTC time.
    """
    from ..pipeline.stats import is_true

    by_seq = {int(r["seq"]): r for r in rows if r.get("seq") is not None}
    owner = {}
    for s in sorted(specs, key=lambda s: s.first):
        for p in range(s.first, s.last + 1):
            owner[p] = s.seq
    live = {}
    if signals and len(signals.get("utc_ns", ())) >= 2:
        t = np.asarray(signals["utc_ns"], dtype=np.int64)
        tp = np.asarray([utc[p] for p in positions], dtype=np.int64)
        x = (tp - t[0]).astype(float)
        tt = (t - t[0]).astype(float)
        for key in ("slip_pct", "cof", "v_train_ms"):
            if key in signals:
                live[key] = dict(zip((int(p) for p in positions),
                                     np.interp(x, tt, np.asarray(signals[key], float)),
                                     strict=True))
    texts = {}
    for spec in specs:
        row = by_seq.get(spec.seq)
        if row is None:
            continue
        cls = (row.get("friction_class") or "-") if is_true(row.get("valid")) else \
            f"rejected: {str(row.get('reject_reason') or '?').replace(';', ', ')}"
        head = f"{row.get('curve_id', '')}  {cls}"
        for p in range(spec.first, spec.last + 1):
            text = head
            if live:
                s_, f_, v_ = (live.get(k, {}).get(p, np.nan) for k in ("slip_pct", "cof",
                                                                       "v_train_ms"))
                text += f"  S {s_:+5.1f} %  f {f_:+.3f}  {3.6 * v_:5.1f} km/h"
            texts[(spec.seq, p)] = text
    return texts, owner


def _srt_time(seconds: float) -> str:
    ms = int(round(seconds * 1000))
    h, rem = divmod(ms, 3_600_000)
    m, rem = divmod(rem, 60_000)
    sec, ms = divmod(rem, 1000)
    return f"{h:02d}:{m:02d}:{sec:02d},{ms:03d}"


def srt_text(entries, fps: float) -> str:
    """A SubRip sidecar: one cue per frame (``(frame number, utc_ns, curve text)``),
    shown for one frame period; players (VLC, mpv) load ``<clip>.srt`` beside
    ``<clip>.avi`` by themselves.
    """
    out = []
    for k, (number, utc_ns, text) in enumerate(entries):
        out.append(f"{k + 1}\n{_srt_time(k / fps)} --> {_srt_time((k + 1) / fps)}\n"
                   f"{text}\nframe {number}  {utc_text(utc_ns)}\n")
    return "\n".join(out)


def _finish(item, number, utc_ns, info, *, camera, mode, width, height, params) -> bytes:
    """Turn a fetched frame into the clip's JPEG (decode, overlay, encode)."""
    kind, payload = item
    stamp = f"frame {number} {utc_text(utc_ns)}"
    if kind == "done":
        return jpeg_with_comment(payload, stamp)
    img, reason = None, None
    if kind == "packet":
        img = cv2.imdecode(np.frombuffer(payload, np.uint8), cv2.IMREAD_COLOR)
        reason = "JPEG packet not decodable" if img is None else None
    elif kind == "image":
        img = payload
    else:
        reason = payload
    if img is None:
        img = placeholder_frame(width, height, number, utc_ns, reason or "no picture", camera)
    else:
        if img.shape[1::-1] != (width, height):
            img = cv2.resize(img, (width, height), interpolation=cv2.INTER_AREA)
        draw_overlay(img, number, utc_ns, camera, info)
    ok, buf = cv2.imencode(".jpg", img, params)
    if not ok:
        raise ClipError("cv2.imencode failed to encode a clip frame")
    data = buf.tobytes()
    return jpeg_with_comment(data, stamp) if mode == "lossless" else data
