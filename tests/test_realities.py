"""One test per field reality of trispec-format.md part C.

Each simulates a short campaign with only that reality switched on, runs the CLI and
checks against the ground truth that the reality is handled (cycles stay valid and
accurate) or marks the affected cycles invalid with the right reason: never a crash,
never an invalid cycle marked valid.
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd
import pytest
from click.testing import CliRunner

from conftest import make_campaign
from trispec.cli import cli
from trispec.reports.classifier import read_classifier
from trispec.simulator import Realities
from truth_compare import match, metrics

#: reality -> reason the pipeline must give the cycles it spoils ("" : none spoiled)
EXPECTED_REASON = {
    "wheel_lifts": "wheel_lifted",
    "force_saturation": "force_saturated",
    "long_gap": "data_gap",
    "partial_cycles": "incomplete",
}


def _run(tmp_path, realities, duration_s=100.0, seed=3, video=False):
    sim = make_campaign(tmp_path / "sim", seed=seed, nights=1, runs_per_night=1,
                        duration_s=duration_s, realities=realities, video=video)
    out = tmp_path / "out"
    # the cycle logic is under test here; pictures, clips, MCAP and the report are
    # tested in tests/test_reports_*.py
    res = CliRunner().invoke(cli, ["run", str(sim.campaign_dir), "-o", str(out), "-q",
                                   "--skip", "pictures,clips,mcap,report,rheology"])
    return sim, out, res


@pytest.mark.parametrize("reality", Realities.names())
def test_each_reality_is_handled(tmp_path, reality):
    video = reality in ("dropped_frames", "missing_avi_segment", "unreadable_avi_segment",
                        "missing_optional_files")
    sim, out, res = _run(tmp_path, reality, video=video)
    assert res.exit_code == 0, res.output
    m = match(out / "classifier.csv", sim.truth_dir)
    fig = metrics(m)
    assert fig["false_valid"] == 0, fig
    assert fig["found_valid_fraction"] >= 0.98, fig
    assert fig["cof_err_p95"] <= 0.01, fig
    assert fig["slip_err_p95"] <= 0.3, fig
    assert fig["wrong_reason"] == 0, fig["wrong_reason_rows"]
    assert fig["position_err_median_m"] <= 5.0, fig
    reason = EXPECTED_REASON.get(reality)
    if reason:
        spoiled = m[m["matched"] & (m["expected_reason"] == reason)]
        assert len(spoiled) >= 1, f"the simulator made no {reason} cycle"
        assert spoiled["reject_reason_det"].str.contains(reason).all(), spoiled[
            ["cycle_index", "reject_reason_det"]]


def test_counter_wrap_and_glitch_leave_speeds_right(tmp_path):
    sim, out, res = _run(tmp_path, "counter_wrap,counter_glitch", duration_s=60.0)
    assert res.exit_code == 0, res.output
    runs = pd.read_csv(out / "runs.csv", dtype=str).fillna("")
    assert runs["notes"].str.contains("wrapped").all()
    assert runs["notes"].str.contains("glitch").all()
    m = match(out / "classifier.csv", sim.truth_dir)
    ok = m[m["expected_valid"]]
    assert (ok["train_speed_kmh_det"] - ok["train_speed_kmh"]).abs().max() < 0.2


def test_gps_outage_is_bridged_by_the_odometer(tmp_path):
    sim, out, res = _run(tmp_path, "gps_outage", duration_s=150.0)
    assert res.exit_code == 0, res.output
    m = match(out / "classifier.csv", sim.truth_dir)
    from pyproj import Geod

    bridged = m[m["matched"] & (m["position_source_det"] == "odometer")]
    assert len(bridged) >= 2
    _, _, dist = Geod(ellps="WGS84").inv(bridged["lon"], bridged["lat"],
                                         bridged["lon_det"], bridged["lat_det"])
    assert max(dist) < 15.0, dist


def test_no_cycle_when_the_wheel_never_touches(tmp_path):
    sim, out, res = _run(tmp_path, "wheel_lifts", duration_s=60.0)
    truth = pd.read_csv(sim.truth_dir / "cycles.csv")
    det = read_classifier(out / "classifier.csv")
    # cycles run entirely with the wheel up are not measurements
    assert len(det) == (truth["wheel_down"] != "none").sum()


def test_too_slow_cycles_are_rejected(tmp_path):
    """A long run with speed changes crawls at ~15 km/h with the wheel down."""
    sim, out, res = _run(tmp_path, "speed_changes", duration_s=400.0)
    assert res.exit_code == 0, res.output
    m = match(out / "classifier.csv", sim.truth_dir)
    slow = m[m["expected_reason"] == "too_slow"]
    assert len(slow) >= 1
    assert slow["matched"].all()
    assert slow["reject_reason_det"].str.contains("too_slow").all()
    assert metrics(m)["false_valid"] == 0


def test_counters_at_half_the_nominal_rate_never_give_a_wrong_valid_curve(tmp_path):
    """sample_data with counters.log thinned to 100 Hz (rates are nominal).

    In the run with every reality, a counter disturbance is then large enough to
    split a traction flank and misplace a cycle's start by 0.9 s into the cycle
    before; that cycle must not come out valid with a COF shifted along slip.
    Every valid curve starts where a recorded cycle starts and has its COF.
    """
    import shutil

    import numpy as np

    from truth_compare import load_truth, utc_ns

    repo = Path(__file__).resolve().parents[1]
    camp = tmp_path / "campaign"
    shutil.copytree(repo / "sample_data" / "campaign", camp)
    for log in camp.glob("*/*/counters.log"):
        lines = log.read_bytes().splitlines(keepends=True)
        head = lines[:1] if lines[0].startswith(b"# ") else []
        log.write_bytes(b"".join(head + lines[len(head):][::2]))
    out = tmp_path / "out"
    res = CliRunner().invoke(cli, ["run", str(camp), "-o", str(out), "-q",
                                   "--skip", "pictures,clips,mcap,report,rheology"])
    assert res.exit_code == 0, res.output
    det = read_classifier(out / "classifier.csv")
    truth = load_truth(repo / "sample_data" / "truth")
    valid = det[det["valid"].astype(bool)]
    assert len(valid) >= 8
    for _, row in valid.iterrows():
        t = truth[(truth["night"] == row["night"]) & (truth["run"] == row["run"])]
        d = np.abs(t["start_ns"].to_numpy() - utc_ns(pd.Series([row["start_utc"]]))[0])
        k = int(np.argmin(d))
        assert d[k] < 0.1e9, row["curve_id"]
        assert abs(row["cof_half_slip"] - t["cof_half_slip"].iloc[k]) < 0.01, row["curve_id"]
