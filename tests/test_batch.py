"""Incremental, resumable, distributed batch runs (issue 7)."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time

import numpy as np
import pandas as pd
import pytest
from click.testing import CliRunner

from conftest import make_campaign
from test_end_to_end import _tree_digest
from trispec.cli import cli
from trispec.pipeline.config import Config
from trispec.process import process_campaign as run_campaign

# The rheology stage (minutes of model fits, tested in tests/test_rheology_stage.py)
# is left out here so that the 20 kill-and-resume trials stay short.
SKIP = ["--skip", "rheology"]


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    root = tmp_path_factory.mktemp("batch")
    # video off keeps the 20 kill-and-resume trials short; the clip writer's atomicity
    # is the same atomic_path as every other writer's
    sim = make_campaign(root / "sim", seed=31, nights=2, runs_per_night=2, duration_s=24.0,
                        realities="all", video=False)
    clean = root / "clean"
    res = CliRunner().invoke(cli, ["run", str(sim.campaign_dir), "-o", str(clean), "-q", *SKIP])
    assert res.exit_code == 0, res.output
    return sim.campaign_dir, clean


def _copy(campaign, tmp_path):
    dst = tmp_path / "campaign"
    shutil.copytree(campaign, dst)
    return dst


def _invocations(out):
    return json.loads((out / "manifest.json").read_text())["invocations"]


def test_second_run_does_no_per_run_work(small, tmp_path):
    campaign, clean = small
    out = tmp_path / "out"
    shutil.copytree(clean, out)
    res = CliRunner().invoke(cli, ["run", str(campaign), "-o", str(out), "-q", *SKIP])
    assert res.exit_code == 0, res.output
    assert _invocations(out)[-1]["processed"] == []
    assert _tree_digest(out) == _tree_digest(clean)


def test_force_redoes_everything(small, tmp_path):
    campaign, clean = small
    out = tmp_path / "out"
    shutil.copytree(clean, out)
    res = CliRunner().invoke(cli, ["run", str(campaign), "-o", str(out), "-q", "--force", *SKIP])
    assert res.exit_code == 0
    assert len(_invocations(out)[-1]["processed"]) == 4
    assert _tree_digest(out) == _tree_digest(clean)


def test_touching_a_night_calibration_redoes_exactly_that_night(small, tmp_path):
    campaign, clean = small
    camp = _copy(campaign, tmp_path)
    out = tmp_path / "out"
    shutil.copytree(clean, out)
    nights = sorted(p for p in camp.iterdir() if p.is_dir())
    with_cal = [n for n in nights if (n / "calibration.toml").exists()]
    night = (with_cal or nights)[0]
    cal = night / "calibration.toml"
    had = cal.exists()
    cal.write_text((cal.read_text() if had else "") + "# re-checked gains\n")
    res = CliRunner().invoke(cli, ["run", str(camp), "-o", str(out), "-q", *SKIP])
    assert res.exit_code == 0
    processed = _invocations(out)[-1]["processed"]
    assert sorted(processed) == sorted(f"{night.name}/{r.name}" for r in night.iterdir()
                                       if (r / "adcs.log").exists())
    # the values are the same (a comment only): the curves are unchanged
    a = pd.read_csv(out / "classifier.csv")
    b = pd.read_csv(clean / "classifier.csv")
    pd.testing.assert_frame_equal(a, b)
    if had:  # (a new file would be listed among the calibration sources)
        assert _tree_digest(out) == _tree_digest(clean)


def test_changed_gain_changes_that_night_only_and_stats_follow(small, tmp_path):
    campaign, clean = small
    camp = _copy(campaign, tmp_path)
    out = tmp_path / "out"
    shutil.copytree(clean, out)
    night = sorted(p for p in camp.iterdir() if p.is_dir())[1]
    (night / "calibration.toml").write_text("[force]\nfx_newton_per_volt = 800.0\n")
    res = CliRunner().invoke(cli, ["run", str(camp), "-o", str(out), "-q",
                                   "--night", night.name, *SKIP])
    assert res.exit_code == 0
    new = pd.read_csv(out / "classifier.csv", dtype={"run": str})
    old = pd.read_csv(clean / "classifier.csv", dtype={"run": str})
    # every night still there; the other night untouched; this night's COF scaled
    assert set(new["night"]) == set(old["night"])
    other = new["night"] != night.name
    pd.testing.assert_frame_equal(new[other].reset_index(drop=True),
                                  old[old["night"] != night.name].reset_index(drop=True))
    mine_new = new[~other & new["cof_half_slip"].notna()]
    mine_old = old[(old["night"] == night.name) & old["cof_half_slip"].notna()]
    ratio = (mine_new["cof_half_slip"].to_numpy() / mine_old["cof_half_slip"].to_numpy())
    gain_old = 410.0 if (campaign / night.name / "calibration.toml").exists() else 400.0
    assert np.median(ratio) == pytest.approx(800.0 / gain_old, rel=0.02)
    # campaign statistics recomputed from all curves
    table = pd.read_csv(out / "class_table.csv")
    assert int(table["count"].sum()) == int(new["valid"].astype(str).str.lower()
                                            .eq("true").sum())


def test_local_cluster_gives_the_serial_outputs(small, tmp_path):
    distributed = pytest.importorskip("dask.distributed")
    campaign, clean = small
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  host="127.0.0.1", dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        run_campaign(campaign, tmp_path / "out", Config(), scheduler=client,
                     skip={"rheology"})
    assert _tree_digest(tmp_path / "out") == _tree_digest(clean)


def test_process_pool_gives_the_serial_outputs(small, tmp_path):
    campaign, clean = small
    res = CliRunner().invoke(cli, ["run", str(campaign), "-o", str(tmp_path / "out"), "-q",
                                   "--workers", "2", *SKIP])
    assert res.exit_code == 0
    assert _tree_digest(tmp_path / "out") == _tree_digest(clean)


def _cmd(campaign, out):
    return [sys.executable, "-c", "from trispec.cli import main; main()", "run",
            str(campaign), "-o", str(out), "-q", *SKIP]


def test_sigkill_at_random_points_then_rerun_gives_the_clean_outputs(small, tmp_path):
    campaign, clean = small
    t0 = time.perf_counter()
    subprocess.run(_cmd(campaign, tmp_path / "timing"), check=True, capture_output=True)
    full = time.perf_counter() - t0
    rng = np.random.default_rng(20261212)
    for trial in range(20):
        out = tmp_path / f"t{trial}"
        proc = subprocess.Popen(_cmd(campaign, out), stdout=subprocess.DEVNULL,
                                stderr=subprocess.DEVNULL)
        time.sleep(rng.uniform(0.3, full))
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait()
        # nothing half-written is visible: only complete files or hidden temporaries
        for p in out.rglob("*.csv") if out.exists() else []:
            assert p.read_text().endswith("\n"), p
        subprocess.run(_cmd(campaign, out), check=True, capture_output=True)
        assert _tree_digest(out) == _tree_digest(clean), f"trial {trial}"
        shutil.rmtree(out)


def test_unchanged_files_are_not_rehashed_and_content_decides(small, tmp_path, monkeypatch):
    from trispec import manifest as batch

    campaign, clean = small
    camp = _copy(campaign, tmp_path)
    out = tmp_path / "out"
    assert CliRunner().invoke(cli, ["run", str(camp), "-o", str(out), "-q", *SKIP]).exit_code == 0
    calls = []
    real = batch.file_sha256
    monkeypatch.setattr(batch, "file_sha256", lambda p, *a: calls.append(p) or real(p, *a))
    # the files were copied just before they were hashed ("racily clean", re-hashed
    # next time); this test is about the shortcut itself, so no racy window
    monkeypatch.setattr(batch, "_RACY_NS", 0)
    # nothing changed: no file is read for hashing, no run redone
    assert CliRunner().invoke(cli, ["run", str(camp), "-o", str(out), "-q", *SKIP]).exit_code == 0
    assert calls == [] and _invocations(out)[-1]["processed"] == []
    # a new time stamp with the same content: re-hashed, found unchanged, not redone
    victim = next(camp.rglob("tacho.log"))
    os.utime(victim, ns=(time.time_ns(), time.time_ns()))
    assert CliRunner().invoke(cli, ["run", str(camp), "-o", str(out), "-q", *SKIP]).exit_code == 0
    assert calls == [victim] and _invocations(out)[-1]["processed"] == []


def test_content_changed_with_same_size_and_mtime_is_redone(small, tmp_path, monkeypatch):
    """The README promises the content hash decides: a rewrite that keeps size and
    modification time (``touch -r``, ``cp -p``) is still seen (inode change time)."""
    from trispec import manifest as batch

    campaign, _ = small
    camp = _copy(campaign, tmp_path)
    out = tmp_path / "out"
    monkeypatch.setattr(batch, "_RACY_NS", 0)
    assert CliRunner().invoke(cli, ["run", str(camp), "-o", str(out), "-q", *SKIP]).exit_code == 0
    victim = next(camp.rglob("tacho.log"))
    st = victim.stat()
    data = bytearray(victim.read_bytes())
    i = data.rindex(b"\n", 0, len(data) - 1) + 1  # last line: change one digit
    j = next(k for k in range(len(data) - 2, i, -1) if data[k:k + 1].isdigit())
    data[j:j + 1] = b"7" if data[j:j + 1] != b"7" else b"3"
    victim.write_bytes(bytes(data))
    os.utime(victim, ns=(st.st_atime_ns, st.st_mtime_ns))
    assert victim.stat().st_size == st.st_size and victim.stat().st_mtime_ns == st.st_mtime_ns
    assert CliRunner().invoke(cli, ["run", str(camp), "-o", str(out), "-q", *SKIP]).exit_code == 0
    run_id = "/".join(victim.parent.relative_to(camp).parts[-2:])
    assert _invocations(out)[-1]["processed"] == [run_id]


def test_racily_clean_file_is_rehashed(tmp_path):
    """A file modified within the racy window of its hashing is read again."""
    from trispec import manifest as batch
    from trispec.ingest.campaign import RunSpec

    run = tmp_path / "c" / "n" / "r"
    run.mkdir(parents=True)
    (run / "adcs.log").write_text("x\n")
    (tmp_path / "c" / "calibration.toml").write_text("")
    spec = RunSpec("n", "r", run, run.parent)
    first = batch.input_hashes(spec, tmp_path / "c" / "calibration.toml")
    calls = []
    real = batch.file_sha256
    try:
        batch.file_sha256 = lambda p, *a: calls.append(p) or real(p, *a)
        batch.input_hashes(spec, tmp_path / "c" / "calibration.toml", first)
    finally:
        batch.file_sha256 = real
    assert run / "adcs.log" in calls


def test_stale_temporaries_removed_but_never_inside_the_campaign(tmp_path):
    from trispec.manifest import remove_stale_temporaries

    out = tmp_path / "out"
    camp = out / "campaign"
    (camp / "n" / "r").mkdir(parents=True)
    keep = camp / "n" / "r" / ".adcs.log.x.tmp"
    keep.write_text("raw")
    gone = out / "n" / "r" / ".classifier.csv.abc.tmp"
    gone.parent.mkdir(parents=True)
    gone.write_text("half")
    assert remove_stale_temporaries(out, camp) == 1
    assert keep.exists() and not gone.exists()


def test_outputs_skipped_before_are_made_when_asked_for(small, tmp_path):
    campaign, clean = small
    out = tmp_path / "out"
    quick = ["--skip", "pictures,report,rheology"]
    assert CliRunner().invoke(cli, ["run", str(campaign), "-o", str(out), "-q", *quick]
                              ).exit_code == 0
    assert not list(out.rglob("*.png")) and not (out / "report").exists()
    assert CliRunner().invoke(cli, ["run", str(campaign), "-o", str(out), "-q", *SKIP]
                              ).exit_code == 0
    assert len(_invocations(out)[-1]["processed"]) == 4
    assert _tree_digest(out) == _tree_digest(clean)
    # and skipping the report again removes the stale one
    assert CliRunner().invoke(cli, ["run", str(campaign), "-o", str(out), "-q",
                                    "--skip", "report,rheology"]).exit_code == 0
    assert not (out / "report").exists()
