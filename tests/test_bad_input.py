"""Bad input: a clear error naming file and line, and the other runs still done."""

from __future__ import annotations

import shutil

import pandas as pd
import pytest
from click.testing import CliRunner

from conftest import make_campaign
from trispec.cli import cli


@pytest.fixture()
def campaign(tmp_path_factory, tmp_path):
    base = tmp_path_factory.getbasetemp() / "bad_input_base"
    if not base.exists():
        make_campaign(base, seed=21, nights=2, runs_per_night=2, duration_s=30.0,
                      realities="none", video=False)
    dst = tmp_path / "campaign"
    shutil.copytree(base / "campaign", dst)
    return dst


def _runs(campaign):
    return sorted(p.parent for p in campaign.rglob("adcs.log"))


def _invoke(campaign, tmp_path):
    out = tmp_path / "out"
    res = CliRunner().invoke(cli, ["run", str(campaign), "-o", str(out), "-q",
                                   "--skip", "pictures,clips,mcap,report,rheology"])
    runs = pd.read_csv(out / "runs.csv", dtype=str).fillna("") if (out / "runs.csv").exists() \
        else None
    return res, runs, out


def test_missing_required_file(campaign, tmp_path):
    victim = _runs(campaign)[1]
    (victim / "counters.log").unlink()
    res, runs, out = _invoke(campaign, tmp_path)
    assert res.exit_code == 1
    failed = runs[runs["status"] == "failed"]
    assert list(failed["run"]) == [victim.name]
    assert "counters.log" in failed["error"].iloc[0] and "not found" in failed["error"].iloc[0]
    assert (runs["status"] == "ok").sum() == 3
    assert "FAILED" in res.output and "counters.log" in res.output
    df = pd.read_csv(out / "classifier.csv", dtype=str)
    assert set(df["run"]) == {r.name for r in _runs(campaign)} - {victim.name}


def test_missing_optional_files_degrade_gracefully(campaign, tmp_path):
    victim = _runs(campaign)[0]
    for name in ("wissel.gpslog", "2.log", "3.log", "run.toml"):
        (victim / name).unlink(missing_ok=True)
    res, runs, out = _invoke(campaign, tmp_path)
    assert res.exit_code == 0, res.output
    df = pd.read_csv(out / "classifier.csv", dtype={"run": str})
    mine = df[df["run"] == victim.name]
    assert len(mine) > 0
    assert mine["lat"].isna().all() and mine["frame2_start"].isna().all()
    assert mine["frame1_start"].notna().any()
    assert "absent" in runs.loc[runs["run"] == victim.name, "log_issues"].iloc[0]


def test_unreadable_campaign_calibration(campaign, tmp_path):
    cal = campaign / "calibration.toml"
    lines = cal.read_text().splitlines()
    lines.insert(3, "fz_newton_per_volt = = 800")
    cal.write_text("\n".join(lines) + "\n")
    res, runs, out = _invoke(campaign, tmp_path)
    assert res.exit_code == 1
    # every run needs the campaign calibration: each failure names file and line
    assert (runs["status"] == "failed").all()
    assert runs["error"].str.contains("calibration.toml, line 4").all(), runs["error"].iloc[0]


def test_missing_campaign_calibration(campaign, tmp_path):
    (campaign / "calibration.toml").unlink()
    res, runs, _ = _invoke(campaign, tmp_path)
    assert res.exit_code == 2
    assert "calibration.toml" in res.output and "not found" in res.output


def test_bad_night_calibration_fails_only_that_night(campaign, tmp_path):
    night = _runs(campaign)[0].parent
    (night / "calibration.toml").write_text("[force]\nfx_newton_per_volt = 'four hundred'\n")
    res, runs, _ = _invoke(campaign, tmp_path)
    assert res.exit_code == 1
    failed = runs[runs["status"] == "failed"]
    assert set(failed["night"]) == {night.name}
    assert failed["error"].str.contains(r"calibration.toml, line 2: \[force\] fx_newton_per_volt")\
        .all(), failed["error"].iloc[0]
    assert (runs[runs["night"] != night.name]["status"] == "ok").all()


def test_corrupt_log(campaign, tmp_path):
    victim = _runs(campaign)[2]
    adcs = victim / "adcs.log"
    lines = adcs.read_bytes().split(b"\n")
    # a third of the file overwritten with junk from line 1001 on
    for i in range(1000, 1000 + len(lines) // 3):
        lines[i] = b"\x00\xff garbage \x13"
    adcs.write_bytes(b"\n".join(lines))
    res, runs, _ = _invoke(campaign, tmp_path)
    assert res.exit_code == 1
    err = runs.loc[runs["run"] == victim.name, "error"].iloc[0]
    assert "adcs.log, line 1001" in err and "lines refused" in err
    assert (runs["status"] == "ok").sum() == 3


def test_header_with_missing_column(campaign, tmp_path):
    victim = _runs(campaign)[3]
    tacho = victim / "tacho.log"
    text = tacho.read_text().splitlines()
    text[0] = "# utc\ttrain_pulses"
    tacho.write_text("\n".join(text) + "\n")
    res, runs, _ = _invoke(campaign, tmp_path)
    err = runs.loc[runs["run"] == victim.name, "error"].iloc[0]
    assert "tacho.log, line 1" in err and "distance_m" in err
    assert res.exit_code == 1


def test_bad_config_option(campaign, tmp_path):
    conf = tmp_path / "conf.toml"
    conf.write_text("force_window_s = 0.05\nno_such_key = 1\n")
    res = CliRunner().invoke(cli, ["run", str(campaign), "-o", str(tmp_path / "o"),
                                   "--config", str(conf)])
    assert res.exit_code == 2
    assert "no_such_key" in res.output
