"""Benchmark: spectral feature extraction against a plain decode of the same segments.

Run: ``python benchmarks/bench_spectral.py [duration_s] [seed] [noise]`` (default a
30 s run, full sensor noise).

Simulates one run with the layers scene on the VIS (476 x 350) and NIR (320 x 256)
cameras (16-bit FFV1) and measures, in the same process, on one thread, best of two:

* baseline: plain decoding of every frame of the run's camera-2 and camera-3
  segments with ``cv2.VideoCapture.read`` (16-bit, ``CAP_PROP_CONVERT_RGB = 0``):
  what any tool reading the spectra must do at least;
* feature extraction: :func:`trispec.pipeline.spectral.run_frame_features` for both
  cameras (log read, decode, layout, rail head, band spectra), and the part of it
  that is not decoding (frame_features on the decoded frames).

Target (issue 15): the extraction overhead is at most the decode time, i.e.
``extraction / decode <= 2`` (``overhead / decode <= 1``).
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

import cv2
import numpy as np


def _decode(segs) -> tuple[int, list]:
    n, frames = 0, []
    for p in segs:
        cap = cv2.VideoCapture(str(p), cv2.CAP_FFMPEG, [cv2.CAP_PROP_CONVERT_RGB, 0])
        while True:
            ok, img = cap.read()
            if not ok:
                break
            n += 1
            frames.append(img)
        cap.release()
    return n, frames


def main(duration_s: float = 30.0, seed: int = 3, noise: float = 1.0) -> None:
    from trispec.pipeline import spectral as sp
    from trispec.simulator import NightSpec, Realities, SimConfig, simulate_campaign

    cv2.setNumThreads(1)
    cv2.utils.logging.setLogLevel(cv2.utils.logging.LOG_LEVEL_ERROR)
    with tempfile.TemporaryDirectory(prefix="bench-spectral-") as td:
        td = Path(td)
        cfg = SimConfig(seed=seed, nights=(NightSpec("2008-10-14_hoekselijn", "hoekselijn",
                                                     runs=1),),
                        run_duration_s=duration_s, realities=Realities.none(), video=False,
                        spectral_video=True, spectral_scene="layers", spectral_noise=noise)
        t = time.perf_counter()
        sim = simulate_campaign(td / "sim", cfg)
        t_sim = time.perf_counter() - t
        run = next(sim.campaign_dir.rglob("adcs.log")).parent
        print(f"simulated {duration_s:.0f} s run in {t_sim:.1f} s (noise x{noise})")
        total_dec = total_ext = total_feat = 0.0
        for cam in (2, 3):
            segs = sorted((run / str(cam)).glob("*.avi"))
            best_dec = best_ext = best_feat = np.inf
            n = 0
            for _ in range(2):
                t = time.perf_counter()
                n, frames = _decode(segs)
                best_dec = min(best_dec, time.perf_counter() - t)
                stack = np.stack(frames)
                lay = sp.frame_layout(stack[: sp.LAYOUT_FRAMES])
                t = time.perf_counter()
                for i in range(0, len(stack), 64):
                    sp.frame_features(stack[i:i + 64], lay)
                best_feat = min(best_feat, time.perf_counter() - t)
                del frames, stack
                t = time.perf_counter()
                d = sp.run_frame_features(run, cam)
                best_ext = min(best_ext, time.perf_counter() - t)
            h, w = d["features"].shape if d is not None else (0, 0)
            print(f"camera {cam}: {n} frames; decode {best_dec / n * 1e3:.2f} ms/frame, "
                  f"features on decoded frames {best_feat / n * 1e3:.2f} ms/frame, "
                  f"full extraction {best_ext / n * 1e3:.2f} ms/frame; "
                  f"extraction / decode = {best_ext / best_dec:.2f}, "
                  f"overhead / decode = {(best_ext - best_dec) / best_dec:.2f}")
            total_dec += best_dec
            total_ext += best_ext
            total_feat += best_feat
        print(f"both cameras: extraction / decode = {total_ext / total_dec:.2f} "
              f"(target <= 2), features-only / decode = {total_feat / total_dec:.2f} "
              f"(target <= 1)")


if __name__ == "__main__":
    args = sys.argv[1:]
    main(float(args[0]) if args else 30.0, int(args[1]) if len(args) > 1 else 3,
         float(args[2]) if len(args) > 2 else 1.0)
