"""Reading the 16-bit frames of the spectral cameras (2 = VIS, 3 = NIR; format A.2).

The segments are indexed as camera 1's (:func:`trispec.ingest.video.index_camera`):
the k-th line of ``N.log`` is the k-th written frame of the concatenated segments,
a missing or unreadable segment is noted and its frames have no picture.

Decoding: OpenCV's FFMPEG backend with ``CAP_PROP_CONVERT_RGB = 0`` returns the
frames in their stored format: ``uint16`` (h, w) for 16-bit grey codecs (FFV1, raw
``Y16``...).  Any other codec OpenCV reads is accepted too; 8-bit frames are scaled to
16 bits (x 257) and colour frames averaged to grey, with a note (the spectra are then
coarser, not wrong).  A segment that opens but yields fewer frames than its header
says is noted; the frames it lacks have no picture.  Nothing here knows physics.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

from .readers import LogError, read_log
from .video import CameraVideo, index_camera

__all__ = ["SpectralLog", "read_frame_log", "iter_segment_frames", "spectral_camera"]


@dataclasses.dataclass(frozen=True)
class SpectralLog:
    """The frame log of one camera, sorted by frame number.

    Attributes
    ----------
    numbers : numpy.ndarray of int64
        Frame numbers (sorted, unique).
    written : numpy.ndarray of int64
        Written-frame index of each (its line position among the data lines).
    utc_ns : numpy.ndarray of int64
        Time stamp of each frame [ns since 1970 UTC].
    """

    numbers: np.ndarray
    written: np.ndarray
    utc_ns: np.ndarray


def read_frame_log(run_path: Path, camera: int) -> SpectralLog | None:
    """Read ``N.log`` of a run; ``None`` when the log is absent or unreadable."""
    path = Path(run_path) / f"{camera}.log"
    if not path.is_file():
        return None
    try:
        tab = read_log(path, "frames")
    except LogError:
        return None
    numbers = tab.values["frame"].astype(np.int64)
    written = tab.line - 1 - int(tab.has_header)  # k-th data line = k-th written frame
    order = np.argsort(numbers, kind="stable")
    numbers, written, utc = numbers[order], written[order], tab.utc_ns[order]
    keep = np.r_[True, np.diff(numbers) > 0]
    return SpectralLog(numbers[keep], written[keep], utc[keep])


def spectral_camera(run_path: Path, camera: int) -> CameraVideo | None:
    """Index camera ``camera``'s segments (``None``: no video folder)."""
    return index_camera(Path(run_path), camera)


def _open(path: Path):
    import cv2

    level = cv2.utils.logging.getLogLevel()
    cv2.utils.logging.setLogLevel(cv2.utils.logging.LOG_LEVEL_ERROR)
    try:
        return cv2.VideoCapture(str(path), cv2.CAP_FFMPEG, [cv2.CAP_PROP_CONVERT_RGB, 0])
    finally:
        cv2.utils.logging.setLogLevel(level)


def _to_gray16(img: np.ndarray) -> tuple[np.ndarray, str]:
    if img.ndim == 3 and img.shape[2] == 1:
        img = img[:, :, 0]
    note = ""
    if img.ndim == 3:
        img = img.mean(axis=2)
        note = "colour frames averaged to grey"
    if img.dtype == np.uint8:
        return img.astype(np.uint16) * 257, (note + "; " if note else "") + "8-bit frames"
    if img.dtype != np.uint16:
        img = np.clip(img, 0, 65535).astype(np.uint16)
    return img, note


def iter_segment_frames(video: CameraVideo, wanted_written: np.ndarray | None = None,
                        batch: int = 64, notes: list | None = None):
    """Decode the frames of a camera in batches, in written order.

    Parameters
    ----------
    video : CameraVideo
        The camera's segment index.
    wanted_written : numpy.ndarray or None
        Written-frame indices to return (sorted); ``None``: every frame.  Segments that
        hold none of them are not opened; frames are decoded sequentially (FFV1 and
        most codecs cannot seek cheaply) and the unwanted ones dropped.
    batch : int
        Frames per yielded block.
    notes : list or None
        Receives one line per missing, unreadable or short segment and per format
        conversion.

    Yields
    ------
    (numpy.ndarray, numpy.ndarray)
        Written-frame indices (n,) and frames (n, h, w) uint16.
    """
    notes = notes if notes is not None else []
    starts = video.first_written
    want = None if wanted_written is None else np.unique(np.asarray(wanted_written, np.int64))
    for pos, seg in enumerate(video.segments):
        first = int(starts[pos])
        n_hdr = seg.n_frames or video.segment_length or 0
        if want is not None:
            lo, hi = np.searchsorted(want, [first, first + n_hdr])
            if hi <= lo:
                continue
            seg_want = want[lo:hi] - first
        else:
            seg_want = None
        if seg.status != "ok":
            notes.append(f"camera {video.camera}: segment {seg.path.name} is {seg.status}; "
                         "its frames have no picture.")
            continue
        cap = _open(seg.path)
        ids, frames, k = [], [], 0
        conv = ""
        try:
            last = int(seg_want[-1]) if seg_want is not None else n_hdr - 1
            wanted = None if seg_want is None else set(seg_want.tolist())
            while k <= last:
                ok, img = cap.read()
                if not ok or img is None:
                    notes.append(f"camera {video.camera}: segment {seg.path.name} ended "
                                 f"after {k} of {n_hdr} frames.")
                    break
                if wanted is None or k in wanted:
                    g, c = _to_gray16(img)
                    conv = conv or c
                    ids.append(first + k)
                    frames.append(g)
                    if len(frames) == batch:
                        yield np.asarray(ids, np.int64), np.stack(frames)
                        ids, frames = [], []
                k += 1
        finally:
            cap.release()
        if frames:
            yield np.asarray(ids, np.int64), np.stack(frames)
        if conv:
            notes.append(f"camera {video.camera}: segment {seg.path.name}: {conv}.")

