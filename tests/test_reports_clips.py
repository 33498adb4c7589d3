"""Video clips read back with OpenCV and checked against the classifier CSV and 1.log.

The simulator writes each frame's number as a 20-bit block code in the top rows
(``trispec.simulator.video.decode_frame_number``): decoding it from the clip frames
tells which camera frame each clip frame is.
"""

from __future__ import annotations

import cv2
import numpy as np
import pandas as pd
import pytest
from reports_helpers import run_dir, simulated

from trispec.ingest.video import index_camera
from trispec.reports import clips as clipmod
from trispec.reports.clips import RiffMjpgReader, jpeg_comment, write_run_clips
from trispec.simulator.video import decode_frame_number


@pytest.fixture(scope="module")
def sim(tmp_path_factory):
    return simulated(tmp_path_factory)


def _log_frames(run_path):
    """Frame numbers of 1.log, in line order, read independently of the reader."""
    tab = pd.read_csv(run_path / "1.log", sep="\t", comment="#", header=None,
                      names=["utc", "frame"])
    return tab["frame"].to_numpy()


def _read_all(path):
    cap = cv2.VideoCapture(str(path))
    assert cap.isOpened()
    size = (cap.get(cv2.CAP_PROP_FRAME_WIDTH), cap.get(cv2.CAP_PROP_FRAME_HEIGHT))
    n = int(cap.get(cv2.CAP_PROP_FRAME_COUNT))
    frames = []
    while True:
        ok, f = cap.read()
        if not ok:
            break
        frames.append(f)
    cap.release()
    return size, n, frames


def _picture_ok(run_path, frames_in_log):
    """Mark the written frames that lie in a readable segment."""
    video = index_camera(run_path, 1)
    seg, _ = video.locate(np.arange(len(frames_in_log)))
    return seg >= 0


def test_clip_frames_match_csv_and_log(sim):
    simres, result, df, out = sim
    spec = {(s.night, s.run): s for s in result.campaign.runs}
    n_checked_placeholders = 0
    logs = {k: _log_frames(s.path) for k, s in spec.items()}
    pics = {k: _picture_ok(s.path, logs[k]) for k, s in spec.items()}
    for row in df.itertuples():
        log = logs[(row.night, row.run)]
        ok_pic = pics[(row.night, row.run)]
        sel = (log >= row.frame1_start) & (log <= row.frame1_stop)
        expect = log[sel]
        clip = run_dir(out, row.night, row.run) / "clips" / f"{row.seq:04d}.avi"
        size, n, frames = _read_all(clip)
        assert size == (640.0, 511.0)
        assert n == len(frames) == len(expect)
        got = np.array([decode_frame_number(f) for f in frames])
        real = ok_pic[sel]
        assert np.array_equal(got[real], expect[real])
        if real[0]:
            assert got[0] == row.frame1_start
        if real[-1]:
            assert got[-1] == row.frame1_stop
        # dropped frames: the log skips numbers, the clip skips them too
        assert len(expect) <= row.frame1_stop - row.frame1_start + 1
        n_checked_placeholders += int((~real).sum())
        for f in (f for f, r in zip(frames, real, strict=True) if not r):
            assert np.ptp(f[:16].astype(int)) < 40  # no block code: placeholder frame
    # the campaign has a missing and an unreadable segment and dropped frames
    assert n_checked_placeholders > 0
    all_expect = sum(((logs[(r.night, r.run)] >= r.frame1_start)
                      & (logs[(r.night, r.run)] <= r.frame1_stop)).sum() for r in df.itertuples())
    assert all_expect < sum(r.frame1_stop - r.frame1_start + 1 for r in df.itertuples())


def read_overlay(img, prefix, n_chars, alphabet="0123456789"):
    """Read ``n_chars`` characters of the overlay after ``prefix`` back.

    Template matching, character by character: a tiny OCR for OpenCV's Hershey font.
    """
    font, scale = cv2.FONT_HERSHEY_SIMPLEX, 0.6
    h = img.shape[0]
    band = slice(h - clipmod.OVERLAY_BAND, h)
    grey = img[band].astype(float).mean(axis=2)
    text = ""
    for _ in range(n_chars):
        x0 = 8 + cv2.getTextSize(prefix + text, font, scale, 1)[0][0]
        best = None
        for d in alphabet:
            x1 = 8 + cv2.getTextSize(prefix + text + d, font, scale, 1)[0][0]
            ref = np.zeros((h, 640, 3), np.uint8)
            cv2.putText(ref, prefix + text + d, (8, h - 9), font, scale, (255, 255, 255), 1,
                        cv2.LINE_AA)
            a = grey[:, x0:max(x1, x0 + 2)].ravel()
            b = ref[band, x0:max(x1, x0 + 2), 0].astype(float).ravel()
            r = np.corrcoef(a, b)[0, 1] if b.std() > 0 else (1.0 if a.std() < 20 else -1.0)
            if best is None or r > best[0]:
                best = (r, d)
        text += best[1]
    return text


def test_overlay_shows_the_frame_number_and_utc(sim):
    """First and last overlaid numbers read back equal the CSV frames; UTC as in 1.log."""
    from trispec.ingest.readers import read_log

    simres, result, df, out = sim
    spec = {(s.night, s.run): s for s in result.campaign.runs}
    for row in df.iloc[[0, 3, len(df) - 1]].itertuples():
        tab = read_log(spec[(row.night, row.run)].path / "1.log", "frames")
        clip = run_dir(out, row.night, row.run) / "clips" / f"{row.seq:04d}.avi"
        _, _, frames = _read_all(clip)
        for k, n in ((0, row.frame1_start), (len(frames) - 1, row.frame1_stop)):
            prefix = "cam 1  frame "
            assert read_overlay(frames[k], prefix, len(str(n))) == str(n)
            utc = int(tab.utc_ns[np.flatnonzero(tab.values["frame"] == n)[0]])
            stamp = pd.Timestamp(utc, unit="ns").strftime("%H:%M:%S")
            prefix += f"{n}  {pd.Timestamp(utc, unit='ns'):%Y-%m-%d} "
            assert read_overlay(frames[k], prefix, 8, "0123456789:") == stamp


def test_lossless_copies_packets(sim, tmp_path):
    simres, result, df, out = sim
    spec = {(s.night, s.run): s for s in result.campaign.runs}
    r = result.runs[0]
    run_path = spec[(r.night, r.run)].path
    paths = write_run_clips(tmp_path, run_path, r.rows, night=r.night, run=r.run,
                            mode="lossless")
    assert len(paths) == len(r.rows)
    video = index_camera(run_path, 1)
    log = _log_frames(run_path)
    seg, within = video.locate(np.arange(len(log)))
    readers = {}
    for p, row in zip(paths, r.rows, strict=True):
        clip = RiffMjpgReader(p)
        sel = np.flatnonzero((log >= row["frame1_start"]) & (log <= row["frame1_stop"]))
        assert len(clip) == len(sel)
        for k, pos in enumerate(sel):
            pkt = clip.packet(k)
            com = jpeg_comment(pkt)
            assert com.startswith(f"frame {log[pos]} ")
            if seg[pos] >= 0:
                src = readers.setdefault(seg[pos], RiffMjpgReader(video.segments[seg[pos]].path))
                n = 4 + int.from_bytes(pkt[4:6], "big")
                assert pkt[:2] + pkt[n:] == src.packet(within[pos])  # bytes untouched
        clip.close()
        _, n, frames = _read_all(p)  # and OpenCV reads it
        assert n == len(sel) and frames[0].shape == (511, 640, 3)


def test_each_frame_decoded_once(sim, tmp_path, monkeypatch):
    simres, result, df, out = sim
    spec = {(s.night, s.run): s for s in result.campaign.runs}
    r = result.runs[1]
    # consecutive cycles share no frame here; make them overlap to test sharing
    rows = [dict(x) for x in r.rows[:4]]
    for a, b in zip(rows, rows[1:], strict=False):
        b["frame1_start"] = a["frame1_stop"] - 10
    calls = []
    real = cv2.imdecode
    monkeypatch.setattr(clipmod.cv2, "imdecode", lambda *a: calls.append(1) or real(*a))
    paths = write_run_clips(tmp_path, spec[(r.night, r.run)].path, rows, night=r.night,
                            run=r.run)
    log = _log_frames(spec[(r.night, r.run)].path)
    union = np.zeros(len(log), bool)
    total = 0
    for row in rows:
        sel = (log >= row["frame1_start"]) & (log <= row["frame1_stop"])
        union |= sel
        total += sel.sum()
    assert len(calls) <= union.sum() < total
    for p, row in zip(paths, rows, strict=True):
        _, n, frames = _read_all(p)
        assert n == ((log >= row["frame1_start"]) & (log <= row["frame1_stop"])).sum()


def test_clips_deterministic(sim, tmp_path):
    simres, result, df, out = sim
    spec = {(s.night, s.run): s for s in result.campaign.runs}
    r = result.runs[0]
    paths = write_run_clips(tmp_path, spec[(r.night, r.run)].path, r.rows[:2], night=r.night,
                            run=r.run, signals=r.signals)
    for p in paths:
        assert p.read_bytes() == (out / p.relative_to(tmp_path)).read_bytes()


def test_bad_mode_message():
    with pytest.raises(clipmod.ClipError, match="Allowed values are"):
        write_run_clips("/nonexistent", "/nonexistent", [], night="n", run="r", mode="fast")


def test_spectral_camera_clips_on_request(tmp_path):
    """Cameras 2 and 3 (16-bit grey FFV1): clips at their own size, right frames."""
    from trispec.ingest.campaign import discover_campaign
    from trispec.pipeline.config import Config
    from trispec.pipeline.run import process_run
    from trispec.simulator import SimConfig, simulate_campaign

    cfg = SimConfig.from_options(seed=2, nights=1, runs_per_night=1, duration_s=10.0,
                                 realities="none", video=True, spectral_video=True)
    sim = simulate_campaign(tmp_path / "sim", cfg)
    camp = discover_campaign(sim.campaign_dir)
    spec = camp.runs[0]
    res = process_run(spec, camp.calibration, Config())
    assert res.rows
    for cam, size in ((2, (476.0, 350.0)), (3, (320.0, 256.0))):
        paths = write_run_clips(tmp_path / "out", spec.path, res.rows, night=spec.night,
                                run=spec.run, camera=cam)
        assert [p.name for p in paths] == [f"{r['seq']:04d}_cam{cam}.avi" for r in res.rows]
        log = _log_frames_n(spec.path, cam)
        for p, row in zip(paths, res.rows, strict=True):
            got_size, n, frames = _read_all(p)
            assert got_size == size
            sel = log[(log >= row[f"frame{cam}_start"]) & (log <= row[f"frame{cam}_stop"])]
            assert n == len(frames) == len(sel)
            assert decode_frame_number(frames[0]) == row[f"frame{cam}_start"]
            assert decode_frame_number(frames[-1]) == row[f"frame{cam}_stop"]


def _log_frames_n(run_path, cam):
    tab = pd.read_csv(run_path / f"{cam}.log", sep="\t", comment="#", header=None,
                      names=["utc", "frame"])
    return tab["frame"].to_numpy()


def test_thread_count_does_not_change_the_files(sim, tmp_path):
    simres, result, df, out = sim
    spec = {(s.night, s.run): s for s in result.campaign.runs}
    r = result.runs[1]
    p1 = write_run_clips(tmp_path / "a", spec[(r.night, r.run)].path, r.rows[3:5],
                         night=r.night, run=r.run, threads=1)
    p3 = write_run_clips(tmp_path / "b", spec[(r.night, r.run)].path, r.rows[3:5],
                         night=r.night, run=r.run, threads=3)
    assert [p.read_bytes() for p in p1] == [p.read_bytes() for p in p3]
    assert len(p1) == 2


def test_copy_clips_fit_the_disk_and_carry_a_subtitle(tmp_path):
    """Packet copy: clips plus their .srt take about the room of the raw video (issue
    17: 3.4x before); the .srt names the curve, its class and the live slip of every
    frame.  A clean simulated run (no missing segments, whose placeholders cost extra).
    """
    import dataclasses

    from trispec.ingest.campaign import discover_campaign
    from trispec.ingest.video import index_camera
    from trispec.pipeline.config import Config
    from trispec.pipeline.run import process_run
    from trispec.simulator import SimConfig, simulate_campaign

    cfg = SimConfig.from_options(seed=5, nights=1, runs_per_night=1, duration_s=30.0,
                                 realities="none", video=True)
    sim = simulate_campaign(tmp_path / "sim", dataclasses.replace(cfg, frames_per_segment=100))
    camp = discover_campaign(sim.campaign_dir)
    spec = camp.runs[0]
    r = process_run(spec, camp.calibration, Config())
    paths = write_run_clips(tmp_path / "out", spec.path, r.rows, night=r.night, run=r.run,
                            mode="lossless", signals=r.signals)
    assert len(paths) == len(r.rows) > 2
    raw = sum(s.path.stat().st_size for s in index_camera(spec.path, 1).segments)
    clips = sum(p.stat().st_size + p.with_suffix(".srt").stat().st_size for p in paths)
    print(f"clips + srt {clips / 1e6:.2f} MB for {raw / 1e6:.2f} MB of raw video "
          f"({clips / raw:.2f}x)")
    assert clips <= 1.2 * raw
    row = r.rows[1]
    srt = paths[1].with_suffix(".srt").read_text()
    cues = srt.strip().split("\n\n")
    _, n, _ = _read_all(paths[1])
    assert len(cues) == n
    mid = cues[len(cues) // 2].splitlines()
    assert mid[2].startswith(f"{row['curve_id']}  {row['friction_class']}")
    slip = float(mid[2].split(" S ")[1].split("%")[0])
    assert -0.5 <= slip <= row["slip_max_pct"] + 0.5
