"""Benchmark: clip writing against plain decoding of the same AVI; ms per curve picture.

Run: ``python benchmarks/bench_reports.py [duration_s] [seed]`` (default a 120 s run).

Simulates one run with camera-1 video (640 x 511 MJPG, 25 fps) and processes it, then
in the same process:

* baseline: plain decoding of every frame of the run's AVI segments with
  ``cv2.VideoCapture.read`` (what any tool reading the video must do at least);
* clip writing, ``overlay`` mode: every frame of every cycle read, decoded, the
  frame number and UTC drawn, encoded and written (frames written per second, and
  the ratio to the baseline; target >= 0.5), on one thread and with the default
  thread pool;
* clip writing, ``lossless`` mode: the JPEG packets copied with a COM stamp;
* curve pictures: ms per picture with the reused :class:`CurvePainter` (target
  < 20 ms on one core), against a fresh matplotlib figure and ``savefig`` per curve
  (the obvious way) as the baseline.
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

import cv2
import numpy as np


def main(duration_s: float = 120.0, seed: int = 7) -> None:
    from trispec.ingest.campaign import discover_campaign
    from trispec.pipeline.config import Config
    from trispec.pipeline.run import process_run
    from trispec.reports.clips import write_run_clips
    from trispec.reports.pictures import CurvePainter
    from trispec.simulator import SimConfig, simulate_campaign

    cv2.setNumThreads(1)
    with tempfile.TemporaryDirectory(prefix="bench-reports-") as td:
        td = Path(td)
        cfg = SimConfig.from_options(seed=seed, nights=1, runs_per_night=1,
                                     duration_s=duration_s, realities="none", video=True)
        sim = simulate_campaign(td / "sim", cfg)
        camp = discover_campaign(sim.campaign_dir)
        spec = camp.runs[0]
        res = process_run(spec, camp.calibration, Config())
        segs = sorted((spec.path / "1").glob("*.avi"))

        # baseline: plain decoding of the same AVI files
        best_dec = np.inf
        n_dec = 0
        for _ in range(2):
            t = time.perf_counter()
            n_dec = 0
            for p in segs:
                cap = cv2.VideoCapture(str(p))
                while True:
                    ok, _img = cap.read()
                    if not ok:
                        break
                    n_dec += 1
                cap.release()
            best_dec = min(best_dec, time.perf_counter() - t)
        fps_dec = n_dec / best_dec

        def clips(mode, threads=None):
            best, n = np.inf, 0
            for _ in range(2):
                out = td / f"out_{mode}_{threads}"
                t = time.perf_counter()
                paths = write_run_clips(out, spec.path, res.rows, night=spec.night,
                                        run=spec.run, mode=mode, threads=threads)
                best = min(best, time.perf_counter() - t)
                n = 0
                for p in paths:
                    cap = cv2.VideoCapture(str(p))
                    n += int(cap.get(cv2.CAP_PROP_FRAME_COUNT))
                    cap.release()
            return n / best, n, len(paths)

        fps_ov, n_ov, n_clips = clips("overlay")
        fps_ov1, _, _ = clips("overlay", threads=1)
        fps_ll, _, _ = clips("lossless")

        print(f"run of {duration_s:.0f} s: {n_dec} frames in {len(segs)} segments, "
              f"{len(res.rows)} cycles -> {n_clips} clips, {n_ov} clip frames")
        print(f"plain decoding (cv2.VideoCapture.read): {fps_dec:8.0f} frames/s  (baseline)")
        print(f"clip writing, overlay mode, 1 thread:  {fps_ov1:8.0f} frames/s  "
              f"ratio {fps_ov1 / fps_dec:.2f} (target >= 0.5)")
        print(f"clip writing, overlay mode, default:   {fps_ov:8.0f} frames/s  "
              f"ratio {fps_ov / fps_dec:.2f} (min(2, cpus) threads)")
        print(f"clip writing, lossless mode:           {fps_ll:8.0f} frames/s  "
              f"ratio {fps_ll / fps_dec:.2f}")

        # curve pictures
        rows = [(r, res.curves.get(int(r["seq"]))) for r in res.rows]
        painter = CurvePainter()
        for r, c in rows[:2]:
            painter.png_bytes(r, c)  # backgrounds cached
        reps = max(1, 60 // max(len(rows), 1))
        t = time.perf_counter()
        for _ in range(reps):
            for r, c in rows:
                painter.png_bytes(r, c)
        ms_fast = (time.perf_counter() - t) / (reps * len(rows)) * 1e3

        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure
        import io

        from trispec.reports.pictures import curve_legend_lines

        def naive(r, c):
            fig = Figure(figsize=(9.6, 5.6), dpi=100)
            FigureCanvasAgg(fig)
            ax = fig.add_axes((0.075, 0.1, 0.55, 0.8))
            nt = c.n_traction
            ax.plot(c.slip_pct[:nt], c.cof[:nt], ".", ms=2)
            ax.plot(c.slip_pct[nt:], c.cof[nt:], ".", ms=2)
            fig.text(0.65, 0.9, "\n".join(curve_legend_lines(r)), family="monospace",
                     fontsize=8, va="top")
            buf = io.BytesIO()
            fig.savefig(buf, format="png", metadata={"Software": None})
            return buf.getvalue()

        t = time.perf_counter()
        for r, c in rows:
            naive(r, c)
        ms_naive = (time.perf_counter() - t) / len(rows) * 1e3
        print(f"curve picture, new figure + savefig:   {ms_naive:8.1f} ms  (baseline)")
        print(f"curve picture, reused CurvePainter:    {ms_fast:8.1f} ms  "
              f"ratio {ms_naive / ms_fast:.1f}x faster (target < 20 ms)")


if __name__ == "__main__":
    args = sys.argv[1:]
    main(float(args[0]) if args else 120.0, int(args[1]) if len(args) > 1 else 7)
