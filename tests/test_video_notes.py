"""Notes for cameras whose frame log is present but whose video is not (contract A.2)."""

from pathlib import Path

from trispec.ingest.campaign import RunSpec
from trispec.ingest.video import segment_listing
from trispec.pipeline.run import video_notes


def _run(tmp_path: Path, segments: dict) -> RunSpec:
    run = tmp_path / "night" / "120000"
    run.mkdir(parents=True)
    for cam, names in segments.items():
        (run / str(cam)).mkdir()
        for name in names:
            (run / str(cam) / name).write_bytes(b"RIFF")
    return RunSpec("night", "120000", run, run.parent)


def test_listing_finds_segments_and_holes(tmp_path):
    spec = _run(tmp_path, {1: ["000.avi", "001.avi", "003.AVI", "notes.txt"], 2: []})
    assert segment_listing(spec.path, 1) == ([0, 1, 3], [2])
    assert segment_listing(spec.path, 2) == ([], [])
    assert segment_listing(spec.path, 3) is None


def test_camera_without_video_is_named_once(tmp_path):
    spec = _run(tmp_path, {2: []})
    notes = video_notes(spec, {"frames1": True, "frames2": True, "frames3": False})
    assert len(notes) == 1
    assert notes[0].startswith("camera(s) 1, 2: frame log(s) 1.log, 2.log present")
    assert "no clips (camera 1)" in notes[0]
    # camera 3 has no frame log: nothing to say about its video
    assert "3.log" not in notes[0]


def test_spectral_cameras_only_do_not_mention_clips(tmp_path):
    spec = _run(tmp_path, {1: ["000.avi"]})
    notes = video_notes(spec, {"frames1": True, "frames2": True, "frames3": True})
    assert notes[0] == ("camera(s) 2, 3: frame log(s) 2.log, 3.log present, no NNN.avi in "
                        "2/, 3/; frame numbers are kept in classifier.csv")
    # the 4-byte stand-in for camera 1's AVI is no video OpenCV opens
    assert notes[1:] == ["camera 1: 000.avi (unreadable) not read; their frames are "
                         "placeholders in the clips"]


def test_missing_segment_in_the_sequence(tmp_path):
    spec = _run(tmp_path, {1: ["000.avi", "002.avi"]})
    notes = video_notes(spec, {"frames1": True})
    assert notes == ["camera 1: segment(s) 001.avi missing from 1/; their frames are "
                     "placeholders in the clips"]


def test_no_frame_logs_no_notes(tmp_path):
    spec = _run(tmp_path, {})
    assert video_notes(spec, {"frames1": False, "frames2": False, "frames3": False}) == []


def test_video_without_frame_log(tmp_path):
    spec = _run(tmp_path, {1: ["000.avi"]})
    notes = video_notes(spec, {"frames1": 0})
    assert notes == ["camera 1: 1/ holds AVI files but 1.log is absent or empty: its "
                     "frames cannot be timed, no clips or frame numbers from this camera"]


def test_frame_count_against_the_log(tmp_path):
    """The AVI holds fewer frames than the log lists (frames lost from a segment)."""
    import cv2
    import numpy as np

    spec = _run(tmp_path, {})
    (spec.path / "1").mkdir()
    w = cv2.VideoWriter(str(spec.path / "1" / "000.avi"), cv2.VideoWriter_fourcc(*"MJPG"),
                        25.0, (64, 48))
    for k in range(20):
        w.write(np.full((48, 64, 3), k * 10, np.uint8))
    w.release()
    assert video_notes(spec, {"frames1": 20}) == []
    notes = video_notes(spec, {"frames1": 26})
    assert len(notes) == 1 and "1.log lists 26 frames" in notes[0] and "hold 20 (-6)" in notes[0]
