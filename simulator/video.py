"""Synthetic camera frames and AVI segment writing.

Camera-1 frames (640 x 511, BGR) show a grey rail scene: the rail head as a bright
vertical band and sleepers (every 0.6 m) as dark horizontal bands that move with the
odometer.  Each frame carries its frame number twice:

* machine-readable: the top 16 pixel rows hold ``FRAME_CODE_BITS`` = 20 blocks of
  32 x 16 px, most significant bit first (block ``i`` spans x = 32 i .. 32 i + 31);
  a white block (255) is a 1, a black block (0) a 0.  Decode with
  :func:`decode_frame_number` (mean of the inner 16 x 8 px of each block > 127);
  rows 16-23 are a mid-grey separator.  The spectral cameras (16-bit grey, 476 x 350
  and 320 x 256) carry the same code with blocks ``width // 20`` px wide, white =
  65535;
* human-readable: the number drawn large (OpenCV Hershey simplex) in the middle.

OpenCV 4.x/5.x's FFMPEG backend silently rounds a 511-pixel height to 510 when it
writes MJPG (the AVI then reads back as 640 x 510).  Its built-in ``CAP_OPENCV_MJPEG``
writer keeps 640 x 511 but needs a ``.avi`` file name and writes frames 2-3 times
larger than ``cv2.imencode`` with optimised Huffman tables (8.4 kB against 3.3 kB per
frame here at quality 30).  The simulator therefore encodes every frame with
``cv2.imencode`` (JPEG, the configured quality, optimised Huffman tables) and packs the
frames into a plain RIFF AVI 1.0 container itself (``hdrl``/``avih``/``strh``/``strf``
with fourcc ``MJPG``, ``movi`` with ``00dc`` chunks, ``idx1``): OpenCV's readers
(FFMPEG and the built-in MJPEG one) report 640 x 511, 25 fps, fourcc MJPG.
"""

from __future__ import annotations

import os
import struct
import tempfile
from pathlib import Path

import cv2
import numpy as np

from trispec.atomic import atomic_write_bytes

__all__ = [
    "CAM_SIZE",
    "FRAME_CODE_BITS",
    "SimVideoError",
    "decode_frame_number",
    "render_frame",
    "render_gray16",
    "mjpg_avi",
    "write_mjpg",
    "write_gray16",
]

CAM_SIZE = {1: (640, 511), 2: (476, 350), 3: (320, 256)}  # (width, height)
FRAME_CODE_BITS = 20
_BLOCK_W, _BLOCK_H = 32, 16
_SLEEPER_M = 0.6
_PX_PER_M = 400.0


class SimVideoError(RuntimeError):
    """OpenCV could not write a video segment as the format requires."""


def _code_strip(number: int, width: int, bits: int = FRAME_CODE_BITS) -> np.ndarray:
    bw = width // bits
    b = (int(number) >> np.arange(bits - 1, -1, -1)) & 1
    row = np.repeat(b.astype(np.uint8) * 255, bw)
    row = np.pad(row, (0, width - len(row)))
    return np.broadcast_to(row, (_BLOCK_H, width))


def render_frame(number: int, odometer_m: float) -> np.ndarray:
    """Camera-1 frame (511 x 640 x 3 uint8) for frame ``number`` at ``odometer_m``."""
    w, h = CAM_SIZE[1]
    y = (np.arange(h) // 8) * 8  # band edges on the 8-px JPEG block grid: small files
    # sleepers move down the picture as the train advances
    phase = ((y / _PX_PER_M + odometer_m) % _SLEEPER_M) / _SLEEPER_M
    rowv = np.where(phase < 0.3, 55, 95).astype(np.uint8)
    img = np.empty((h, w, 3), np.uint8)
    img[:] = rowv[:, None, None]
    img[:, 272:368] = 170  # rail head
    img[:_BLOCK_H, :, :] = _code_strip(number, w)[:, :, None]
    img[_BLOCK_H : _BLOCK_H + 8] = 128
    txt = str(int(number))
    cv2.putText(img, txt, (40, 300), cv2.FONT_HERSHEY_SIMPLEX, 2.0, (255, 255, 255), 3)
    return img


def decode_frame_number(img: np.ndarray) -> int:
    """Read the frame number back from the block code of a (decoded) frame."""
    g = img[:_BLOCK_H]
    g = (g if g.ndim == 2 else g.mean(axis=2)).astype(float)
    bw = g.shape[1] // FRAME_CODE_BITS
    mid = 127.5 if img.dtype == np.uint8 else 32767.5
    inset = max(1, bw // 4)
    val = 0
    for i in range(FRAME_CODE_BITS):
        m = g[4:12, i * bw + inset : (i + 1) * bw - inset].mean()
        val = (val << 1) | int(m > mid)
    return val


def render_gray16(cam: int, number: int, odometer_m: float, scene=None,
                  index: int = 0) -> np.ndarray:
    """16-bit grey spectral frame with the same 20-bit block code at the top.

    Without ``scene`` (``SimConfig.spectral_scene="pattern"``, the default) the frame is
    a grey sine pattern moving with the odometer.  With a
    :class:`trispec.simulator.spectra.SpectralRunScene` the frame (written frame
    ``index`` of the run) shows the rail head and its layer spectra (layout in
    :mod:`trispec.simulator.spectra`).
    """
    w, h = CAM_SIZE[cam]
    if scene is not None:
        img = np.clip(np.rint(scene.render(index, float(odometer_m))), 0, 65535)
        img = img.astype(np.uint16)
        img[:_BLOCK_H] = _code_strip(number, w).astype(np.uint16) * 257
        return img
    x = np.arange(w)
    base = (20000 + 8000 * np.sin(2 * np.pi * (x / w + 0.1 * odometer_m))).astype(np.uint16)
    img = np.broadcast_to(base, (h, w)).copy()
    img[:_BLOCK_H] = _code_strip(number, w).astype(np.uint16) * 257
    return img


def _chunk(fourcc: bytes, data: bytes) -> bytes:
    pad = b"\0" if len(data) % 2 else b""
    return fourcc + struct.pack("<I", len(data)) + data + pad


def _list(kind: bytes, body: bytes) -> bytes:
    return b"LIST" + struct.pack("<I", len(body) + 4) + kind + body


def mjpg_avi(jpegs: list[bytes], width: int, height: int, fps: int = 25) -> bytes:
    """Pack JPEG images into a RIFF AVI 1.0 file as one MJPG video stream."""
    n = len(jpegs)
    maxsz = max((len(j) for j in jpegs), default=0)
    avih = struct.pack("<IIIIIIIIII4I", int(round(1e6 / fps)), maxsz * fps, 0, 0x10, n, 0, 1,
                       maxsz, width, height, 0, 0, 0, 0)
    strh = struct.pack("<4s4sIHHIIIIIIIIhhhh", b"vids", b"MJPG", 0, 0, 0, 0, 1, int(fps), 0, n,
                       maxsz, 0xFFFFFFFF, 0, 0, 0, width, height)
    strf = struct.pack("<IiiHH4sIiiII", 40, width, height, 1, 24, b"MJPG", width * height * 3,
                       0, 0, 0, 0)
    hdrl = _list(b"hdrl", _chunk(b"avih", avih)
                 + _list(b"strl", _chunk(b"strh", strh) + _chunk(b"strf", strf)))
    movi = bytearray()
    idx = bytearray()
    for j in jpegs:
        idx += struct.pack("<4sIII", b"00dc", 0x10, 4 + len(movi), len(j))  # AVIIF_KEYFRAME
        movi += _chunk(b"00dc", j)
    body = b"AVI " + hdrl + _list(b"movi", bytes(movi)) + _chunk(b"idx1", bytes(idx))
    return b"RIFF" + struct.pack("<I", len(body)) + body


def write_mjpg(path: Path, frames, quality: int = 50, fps: int = 25) -> None:
    """Write BGR 640 x 511 frames to ``path`` as an MJPG AVI, atomically."""
    w, h = CAM_SIZE[1]
    params = [cv2.IMWRITE_JPEG_QUALITY, int(quality), cv2.IMWRITE_JPEG_OPTIMIZE, 1]
    jpegs = []
    for f in frames:
        if f.shape[:2] != (h, w):
            raise SimVideoError(f"camera-1 frame must be {h} x {w}, got {f.shape[:2]}.")
        ok, buf = cv2.imencode(".jpg", f, params)
        if not ok:
            raise SimVideoError("cv2.imencode failed to encode a JPEG frame.")
        jpegs.append(buf.tobytes())
    atomic_write_bytes(path, mjpg_avi(jpegs, w, h, fps))


def write_gray16(path: Path, cam: int, frames, fps: float = 25.0) -> None:
    """Write 16-bit grey frames as an FFV1 AVI through OpenCV's FFMPEG backend."""
    w, h = CAM_SIZE[cam]
    with tempfile.TemporaryDirectory(prefix="trispec-sim-") as td:
        tmp = os.path.join(td, "seg.avi")
        params = [cv2.VIDEOWRITER_PROP_DEPTH, cv2.CV_16U, cv2.VIDEOWRITER_PROP_IS_COLOR, 0]
        wr = cv2.VideoWriter(tmp, cv2.CAP_FFMPEG, cv2.VideoWriter_fourcc(*"FFV1"), fps,
                             (w, h), params)
        if not wr.isOpened():
            raise SimVideoError(
                "OpenCV could not open a 16-bit FFV1 writer for the spectral cameras; "
                "use spectral_video=False."
            )
        for f in frames:
            wr.write(f)
        wr.release()
        data = Path(tmp).read_bytes()
    atomic_write_bytes(path, data)
