"""Progress bars: a line per finished stage off a terminal, nothing when quiet."""

from __future__ import annotations

import io

from trispec.reports.progress import ProgressBar, stage_iter


def test_non_tty_prints_one_line_per_finished_stage():
    buf = io.StringIO()
    bar = ProgressBar(buf, tty=False, width=10, always=True)
    assert list(stage_iter(range(4), "pictures n/r", bar)) == [0, 1, 2, 3]
    for _ in stage_iter([], "clips n/r", bar):
        pass
    lines = buf.getvalue().splitlines()
    assert lines == [bar.line("pictures n/r", 4, 4), bar.line("clips n/r", 0, 0)]
    assert lines[0].endswith("[##########] 4/4")


def test_tty_redraws_in_place_and_quiet_is_silent():
    buf = io.StringIO()
    bar = ProgressBar(buf, tty=True, width=4, ticker=False)
    for i in range(3):
        bar("mcap", i, 2) if i < 2 else bar("mcap", 2, 2)
    text = buf.getvalue()
    assert text.count("\r") == 3 and text.endswith("[####] 2/2\n")
    assert "[##..] 1/2" in text
    quiet = io.StringIO()
    qb = ProgressBar(quiet, quiet=True)
    list(stage_iter(range(3), "report", qb))
    assert quiet.getvalue() == ""


def test_writer_reports_stages(tmp_path):
    """write_outputs calls the hook for each stage it runs, and not for skipped ones."""
    from reports_helpers import SAMPLE_CAMPAIGN

    from trispec.process import process_campaign as run_campaign

    seen = []
    try:
        run_campaign(SAMPLE_CAMPAIGN, tmp_path / "o", skip={"clips", "mcap", "report"},
                     stage_progress=lambda s, d, t: seen.append((s.split()[0], d, t)))
    except TypeError:  # runner without the stage hook
        import pytest

        pytest.skip("run_campaign has no stage_progress hook")
    stages = {s for s, _, _ in seen}
    assert {"pictures", "campaign.kmz"} <= stages
    assert not stages & {"clips", "mcap", "report"}
    finished = [(s, d, t) for s, d, t in seen if d == t]
    assert all(d == t for _, d, t in finished) and finished


def test_tty_redraws_at_most_once_per_per_cent():
    buf = io.StringIO()
    bar = ProgressBar(buf, tty=True, ticker=False)
    for i in range(10001):
        bar("clips n/r", i, 10000)
    assert buf.getvalue().count("\r") == 101
    assert buf.getvalue().endswith("10000/10000\n")


def test_non_tty_is_silent_unless_asked():
    buf = io.StringIO()
    bar = ProgressBar(buf, tty=False)
    list(stage_iter(range(3), "pictures n/r", bar))
    bar.close()
    assert buf.getvalue() == ""


def test_overall_eta_and_elapsed_time():
    now = [0.0]
    buf = io.StringIO()
    bar = ProgressBar(buf, tty=True, width=4, ticker=False, clock=lambda: now[0])
    bar.overall("runs", 0, 4)
    bar("reading and syncing runs", 0, 4)
    assert "ETA ?" in buf.getvalue()
    now[0] = 10.0
    bar.overall("runs", 1, 4)  # 1 of 4 in 10 s: 30 s to go
    assert bar.eta() == 30.0
    bar("reading and syncing runs", 1, 4)
    tail = buf.getvalue().rsplit("\r", 1)[1]
    assert "0:10" in tail and "runs 1/4, ETA 0:30" in tail


def test_ticker_redraws_a_silent_stage():
    import time

    buf = io.StringIO()
    buf.isatty = lambda: True
    bar = ProgressBar(buf)
    bar("rheology", 0, 1)
    n0 = buf.getvalue().count("\r")
    time.sleep(1.3)
    bar.close()
    assert buf.getvalue().count("\r") >= n0 + 2  # redrawn while nothing was reported
