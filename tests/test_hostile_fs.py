"""Hostile file-system layouts and faults (issue 16 items 6, 7): symbolic links that
leave the campaign are refused with a message and never read, symlinked run
directories inside it are handled, Ctrl-C with worker processes ends in one message.
"""

from __future__ import annotations

import csv
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from click.testing import CliRunner

from trispec.cli import cli
from trispec.ingest.campaign import discover_campaign, escapes

SAMPLE = Path(__file__).resolve().parents[1] / "sample_data" / "campaign"
SKIP = ["--skip", "pictures,clips,mcap,report,rheology"]
SECRET = "TOP-SECRET-CONTENT-0xDEADBEEF"


def _copy(tmp_path) -> Path:
    camp = tmp_path / "campaign"
    shutil.copytree(SAMPLE, camp, symlinks=True)
    return camp


def _runs(camp):
    return sorted(p.parent for p in camp.glob("*/*/adcs.log"))


def _all_text(out: Path) -> str:
    return "\n".join(p.read_text(errors="replace") for p in out.rglob("*")
                     if p.is_file() and p.suffix in (".csv", ".json", ".html", ".kml"))


def test_escapes_tells_links_leaving_a_directory(tmp_path):
    home, away = tmp_path / "home", tmp_path / "away"
    home.mkdir(), away.mkdir()
    (away / "f").write_text("x")
    (home / "g").write_text("y")
    (home / "out").symlink_to(away / "f")
    (home / "in").symlink_to(home / "g")
    (home / "dangling").symlink_to(tmp_path / "nothing")
    assert escapes(home / "out", home) and not escapes(home / "in", home)
    assert not escapes(home / "g", home) and not escapes(home / "missing", home)
    assert escapes(home / "dangling", home)


def test_log_linked_outside_is_refused_and_never_read(tmp_path):
    camp = _copy(tmp_path)
    secret = tmp_path / "secret.log"
    secret.write_text(f"{SECRET}\n{SECRET}\n")
    runs = _runs(camp)
    victim = runs[0] / "wissel.gpslog"  # optional log: the run goes on without it
    victim.unlink()
    victim.symlink_to(secret)
    req = runs[1] / "tacho.log"         # required log: the run fails, with a message
    req.unlink()
    req.symlink_to(secret)
    out = tmp_path / "out"
    res = CliRunner().invoke(cli, ["run", str(camp), "-o", str(out), "-q", *SKIP])
    assert res.exit_code == 1, res.output
    assert "Traceback" not in res.output
    assert SECRET not in res.output and SECRET not in _all_text(out)
    rows = {f"{r['night']}/{r['run']}": r for r in csv.DictReader(open(out / "runs.csv"))}
    failed = rows["/".join(runs[1].parts[-2:])]
    assert failed["status"] == "failed" and "symbolic link" in failed["error"]
    ok = rows["/".join(runs[0].parts[-2:])]
    assert ok["status"] == "ok" and "symbolic link" in ok["log_issues"]


def test_run_directory_linked_outside_is_not_followed_but_said(tmp_path):
    camp = _copy(tmp_path)
    elsewhere = tmp_path / "elsewhere"
    run = _runs(camp)[0]
    shutil.move(str(run), elsewhere)
    run.symlink_to(elsewhere, target_is_directory=True)
    c = discover_campaign(camp)
    assert all(r.path != run for r in c.runs)
    assert any(str(run) in n and "outside the campaign" in n for n in c.notes)
    res = CliRunner().invoke(cli, ["run", str(camp), "-o", str(tmp_path / "out"), "-q", *SKIP])
    assert res.exit_code == 0 and "outside the campaign" in res.output, res.output


def test_run_directory_linked_inside_is_processed_once(tmp_path):
    camp = _copy(tmp_path)
    run = _runs(camp)[0]
    # a night that is a link to another folder of the campaign: its runs are processed
    store = camp / "store"
    store.mkdir()
    night = run.parent
    shutil.move(str(night), store / night.name)
    night.symlink_to(store / night.name, target_is_directory=True)
    # and an alias of one run beside it: processed once, with a note
    alias = camp / "alias_night"
    alias.mkdir()
    (alias / "alias_run").symlink_to(store / night.name / run.name, target_is_directory=True)
    # and a loop
    (store / night.name / "loop").symlink_to(store, target_is_directory=True)
    c = discover_campaign(camp)
    ids = [r.run_id for r in c.runs]
    assert len(ids) == len(set(ids)) == len(_runs(SAMPLE))
    assert any("alias_run" in n and "processed once" in n for n in c.notes)
    assert any("loop" in n and "ancestor" in n for n in c.notes)


def test_calibration_linked_outside_is_refused(tmp_path):
    camp = _copy(tmp_path)
    secret = tmp_path / "calibration.toml"
    shutil.copy(camp / "calibration.toml", secret)
    (camp / "calibration.toml").unlink()
    (camp / "calibration.toml").symlink_to(secret)
    res = CliRunner().invoke(cli, ["run", str(camp), "-o", str(tmp_path / "out"), "-q", *SKIP])
    assert res.exit_code == 2 and "symbolic link" in res.output, res.output


def _children(pid: int) -> list[int]:
    kids = []
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                if int((d / "stat").read_text().rsplit(")", 1)[1].split()[1]) == pid:
                    kids.append(int(d.name))
            except (OSError, IndexError, ValueError):
                pass
    return kids


_SLOW_RUNS = """
import sys, time
from trispec.pipeline import executor
real = executor.process_run
def slow(*task):          # a long run: the workers are busy when Ctrl-C comes
    time.sleep(60)
    return real(*task)
executor.process_run = slow
from trispec.cli import cli
cli(sys.argv[1:])
"""


@pytest.mark.skipif(not Path("/proc").is_dir(), reason="needs /proc")
def test_ctrl_c_with_workers_is_one_message(tmp_path):
    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-c", _SLOW_RUNS, "run", str(SAMPLE), "-o",
                             str(out), "--workers", "2", "--force", *SKIP],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            start_new_session=True, text=True)
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and len(_children(proc.pid)) < 2:
        time.sleep(0.05)
    time.sleep(0.5)                                  # both workers are inside a run
    os.killpg(proc.pid, signal.SIGINT)               # what a terminal's Ctrl-C does
    # the busy workers are stopped, not waited for (their runs take a minute)
    stdout, stderr = proc.communicate(timeout=30)
    assert proc.returncode == 130, (proc.returncode, stderr)
    assert "Traceback" not in stderr and "KeyboardInterrupt" not in stderr, stderr
    said = [ln for ln in stderr.splitlines() if ln.strip() and "[#" not in ln]
    assert len(said) == 1 and said[0].startswith("interrupted"), stderr


def test_video_segment_linked_outside_is_never_opened(tmp_path, monkeypatch):
    from trispec.ingest import video

    run = tmp_path / "c" / "n" / "r"
    (run / "1").mkdir(parents=True)
    outside = tmp_path / "elsewhere.avi"
    outside.write_bytes(b"RIFF not really")
    (run / "1" / "000.avi").symlink_to(outside)
    (run / "1" / "001.avi").write_bytes(b"RIFF")
    opened = []
    monkeypatch.setattr(video, "_probe", lambda p: opened.append(p) or (None, None, None))
    cam = video.index_camera(run, 1)
    assert [s.status for s in cam.segments] == ["outside", "unreadable"]
    assert opened == [run / "1" / "001.avi"]
