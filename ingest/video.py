"""Index of the AVI segments of a camera (format contract A.2).

Frame numbers in ``N.log`` count from 0 at START and run on across the segment files
``N/000.avi``, ``N/001.avi``, ... in name order.  The AVI files hold only the frames
that were written, in order, and ``N.log`` lists exactly those frames: so the k-th
line of ``N.log`` is the k-th frame of the concatenated segments.

Missing or unreadable segments
------------------------------
A segment number absent from the sequence (``000, 002``) or a file OpenCV cannot open
is recorded as such.  Its frame count is then unknown; the index assumes the
recorder's fixed segment length, taken as the most common frame count of the
readable segments other than the last, so frames after the hole still map to the
right file.  Frames inside a missing or unreadable segment map to no picture.
Opening is cheap: only the container headers are read (frame count and size).
"""

from __future__ import annotations

import dataclasses
import re
from pathlib import Path

import numpy as np

from .campaign import escapes

_SEGMENT_RE = re.compile(r"^(\d+)\.avi$", re.IGNORECASE)


@dataclasses.dataclass(frozen=True)
class VideoSegment:
    """One AVI segment file (or the hole where one is missing)."""

    number: int
    path: Path
    n_frames: int | None
    width: int | None
    height: int | None
    status: str  # "ok", "missing", "unreadable", "outside" (a link leaving the run: not read)


@dataclasses.dataclass(frozen=True)
class CameraVideo:
    """The segments of one camera and the written-frame -> file mapping."""

    camera: int
    segments: tuple[VideoSegment, ...]
    segment_length: int | None

    @property
    def first_written(self) -> np.ndarray:
        """Index of the first written frame held by each segment."""
        counts = [s.n_frames if s.n_frames is not None else (self.segment_length or 0)
                  for s in self.segments]
        return np.concatenate([[0], np.cumsum(counts)[:-1]]).astype(np.int64)

    def locate(self, written_index) -> tuple[np.ndarray, np.ndarray]:
        """Map written-frame indices (line order in ``N.log``) to (segment, frame).

        Returns the position of the segment in :attr:`segments` (``-1`` where the
        frame falls in a missing/unreadable segment or beyond the last) and the
        frame index within that segment.
        """
        k = np.asarray(written_index, dtype=np.int64)
        starts = self.first_written
        seg = np.searchsorted(starts, k, side="right") - 1
        within = k - starts[np.clip(seg, 0, None)]
        ok = seg >= 0
        status_ok = np.array([s.status == "ok" for s in self.segments] or [False])
        counts = np.array([s.n_frames or 0 for s in self.segments] or [0])
        ok &= status_ok[np.clip(seg, 0, len(status_ok) - 1)]
        ok &= within < counts[np.clip(seg, 0, len(counts) - 1)]
        return np.where(ok, seg, -1), within


def _probe(path: Path) -> tuple[int | None, int | None, int | None]:
    import cv2

    cap = cv2.VideoCapture(str(path))
    try:
        if not cap.isOpened():
            return None, None, None
        n = int(cap.get(cv2.CAP_PROP_FRAME_COUNT))
        w = int(cap.get(cv2.CAP_PROP_FRAME_WIDTH))
        h = int(cap.get(cv2.CAP_PROP_FRAME_HEIGHT))
        if n <= 0 or w <= 0:
            return None, None, None
        return n, w, h
    finally:
        cap.release()


def segment_listing(run_path: Path, camera: int) -> tuple[list[int], list[int]] | None:
    """The segment numbers present in ``run_path/<camera>/`` and the holes in their
    sequence from ``000``, by file names only (nothing is opened, no OpenCV).

    Returns None when the camera has no video folder; ``([], [])`` when the folder holds
    no ``NNN.avi`` file.  Used for the run's notes (a camera whose frame log is present
    but whose video is not, contract A.2), before any clip is cut.
    """
    found = _segment_files(run_path, camera)
    if found is None:
        return None
    present = sorted(found)
    holes = sorted(set(range(present[-1] + 1)) - set(present)) if present else []
    return present, holes


def _segment_files(run_path: Path, camera: int) -> dict[int, Path] | None:
    """Segment number -> file of ``run_path/<camera>/NNN.avi``; None without the folder."""
    folder = Path(run_path) / str(camera)
    if not folder.is_dir():
        return None
    found = {}
    for p in folder.iterdir():
        m = _SEGMENT_RE.match(p.name)
        if m and (p.is_file() or p.is_symlink()):
            found[int(m.group(1))] = p
    return found


def index_camera(run_path: Path, camera: int) -> CameraVideo | None:
    """Index ``run_path/<camera>/*.avi``; ``None`` if the camera has no video folder."""
    found = _segment_files(run_path, camera)
    if found is None:
        return None
    if not found:
        return CameraVideo(camera, (), None)
    folder = Path(run_path) / str(camera)
    segments = []
    for num in range(0, max(found) + 1):
        p = found.get(num, folder / f"{num:03d}.avi")
        if num not in found:
            segments.append(VideoSegment(num, p, None, None, None, "missing"))
            continue
        if escapes(p, run_path):  # a link to a file elsewhere is never opened
            segments.append(VideoSegment(num, p, None, None, None, "outside"))
            continue
        n, w, h = _probe(p)
        segments.append(VideoSegment(num, p, n, w, h, "ok" if n else "unreadable"))
    full = [s.n_frames for s in segments[:-1] if s.n_frames]
    seg_len = int(np.bincount(full).argmax()) if full else None
    return CameraVideo(camera, tuple(segments), seg_len)
