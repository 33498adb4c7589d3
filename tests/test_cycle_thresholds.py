"""Cycle checks at the edges of the recorder settings of trispec-format.md part C.

Each simulates one short campaign (60-90 s runs) at a boundary the checks of
``trispec.pipeline.cycles`` must not lose curves at through measurement noise, and
compares with the ground truth (recall of the valid curves, ``cof_half_slip`` and
``slip_max_pct`` errors):

* a programme at exactly ``min_slip_max_pct`` (2 %): a measured 1.99 % is not
  ``slip_too_small``; a programme well below it (1.6 %) still is;
* slow flanks (2 % in 2 s steps: 2 s from +h to -h slip): the + and - excursions of
  every cycle are paired, also with rolling pauses between the cycles, and a pause
  never pairs the excursions of two different cycles;
* a train at exactly ``min_train_speed_kmh`` (20 km/h) is not ``too_slow`` by its
  quantisation ripple; one at 19.5 km/h still is;
* a cycle without a classifier value is never valid (``half_slip_unmeasured``), and
  the campaign reduction demotes, with a warning, a valid row without a class that a
  stored record may hold, instead of losing every campaign output.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from click.testing import CliRunner

from trispec.cli import cli
from trispec.reports.classifier import read_classifier
from trispec.simulator import SimConfig, simulate_campaign
from trispec.simulator import config as simcfg
from trispec.simulator import physics
from truth_compare import load_truth, match, metrics, utc_ns

REPO = Path(__file__).resolve().parents[1]
SKIP = "pictures,clips,mcap,report,rheology"
REALITIES = "vibration_noise,spikes,zero_drift"


def _process(campaign_dir, out, code=0):
    res = CliRunner().invoke(cli, ["run", str(campaign_dir), "-o", str(out), "-q",
                                   "--skip", SKIP])
    assert res.exit_code == code, res.output
    return res


def _simulate(tmp_path, *, runs=1, run_recorders=None, duration_s=90.0, seed=3, **opts):
    cfg = SimConfig.from_options(seed=seed, nights=1, runs_per_night=runs,
                                 duration_s=duration_s, realities=REALITIES, video=False,
                                 **opts)
    if run_recorders:
        night = dataclasses.replace(cfg.nights[0], run_recorders=run_recorders)
        cfg = dataclasses.replace(cfg, nights=(night,))
    return simulate_campaign(tmp_path / "sim", cfg)


def _codes(reason) -> list[str]:
    return [r for r in str(reason if isinstance(reason, str) else "").split(";") if r]


def _assert_accurate(m: pd.DataFrame, slip_err: float = 0.05):
    fig = metrics(m)
    assert fig["found_valid_fraction"] == 1.0, fig
    assert fig["false_valid"] == 0, fig
    assert fig["cof_err_p95"] <= 0.01, fig
    assert fig["slip_err_p95"] <= slip_err, fig
    assert fig["wrong_reason"] == 0, fig["wrong_reason_rows"]


# ---------------------------------------------------------------- slip_too_small


def test_programme_at_the_minimum_slip_is_kept_one_below_is_not(tmp_path):
    """Run 0: 2 % (= min_slip_max_pct) in 1.5 s steps, measured 1.99-2.01 %: all valid
    (6 of 15 were slip_too_small).  Run 1: 1.6 %, every complete cycle slip_too_small
    (the minimum keeps its physical meaning: half of it is the creep region).
    """
    sim = _simulate(tmp_path, runs=2, slip_max_pct=2.0, step_s=1.5,
                    run_recorders={1: {"slip_max_pct": 1.6}})
    out = tmp_path / "out"
    _process(sim.campaign_dir, out)
    m = match(out / "classifier.csv", sim.truth_dir)
    runs = sorted(m["run"].unique())
    at_min = m[m["run"] == runs[0]]
    assert at_min["slip_max_pct_det"][at_min["matched"]].between(1.95, 2.05).all()
    assert at_min["slip_max_pct_det"][at_min["matched"]].lt(2.0).any(), \
        "no measured slip below the nominal 2 %: the boundary is not tested"
    _assert_accurate(at_min)
    below = m[(m["run"] == runs[1]) & m["expected_valid"] & m["matched"]]
    assert len(below) >= 8
    assert below["reject_reason_det"].map(lambda r: "slip_too_small" in _codes(r)).all(), \
        below[["cycle_index", "slip_max_pct_det", "reject_reason_det"]]


# ---------------------------------------------------------------- pairing


def test_slow_flanks_pair_every_cycle(tmp_path):
    """2 % in 2 s steps: the slip needs 2 s from +1 % to -1 % (2 h step_s / A); a fixed
    2 s pairing gap lost 7 of 12 complete cycles as incomplete.
    """
    sim = _simulate(tmp_path, slip_max_pct=2.0, step_s=2.0)
    out = tmp_path / "out"
    _process(sim.campaign_dir, out)
    m = match(out / "classifier.csv", sim.truth_dir)
    _assert_accurate(m)
    det = read_classifier(out / "classifier.csv")
    assert len(det) == len(m), det[["curve_id", "reject_reason"]]


def _paused_programme(pause_s, traction_only, braking_only):
    """A programme with ``pause_s`` of rolling (wheel down, zero slip) after every
    cycle; cycle ``traction_only`` has no braking half, ``braking_only`` no traction.
    """
    def dv_programme(t, c0, n_cycles, step_s, delta_v_ms):
        q = 4.0 * step_s + pause_s
        x = np.asarray(t, float) - c0
        k = np.floor(x / q).astype(np.int64)
        u = (x - q * k) / step_s
        inside = (k >= 0) & (k < n_cycles) & (u < 4)
        tri = np.where(u < 1, u, np.where(u < 2, 2 - u, np.where(u < 3, -(u - 2), -(4 - u))))
        tri = np.where((k == traction_only) & (u >= 2), 0.0, tri)
        tri = np.where((k == braking_only) & (u < 2), 0.0, tri)
        return np.where(inside, tri * delta_v_ms, 0.0), np.where(inside, k, -1)
    return dv_programme


@pytest.mark.parametrize("step_s, slip, pause_s", [(2.0, 2.0, 1.0), (1.0, 12.0, 0.3)])
def test_pauses_between_cycles_never_pair_two_cycles(tmp_path, monkeypatch, step_s, slip,
                                                     pause_s):
    """Rolling pauses between the cycles; cycle 2 is only a traction half and cycle 3 only
    a braking half, so their excursions follow each other across a pause.  Every whole
    cycle is found valid where the programme put it, cycles 2 and 3 are two incomplete
    cycles, never one valid cycle spanning the pause.
    """
    monkeypatch.setattr(physics, "dv_programme", _paused_programme(pause_s, 2, 3))
    sim = _simulate(tmp_path, slip_max_pct=slip, step_s=step_s)
    out = tmp_path / "out"
    _process(sim.campaign_dir, out)
    truth = load_truth(sim.truth_dir)
    c0 = int(truth["start_ns"].min())
    wheel_up = int(utc_ns(truth["stop_utc"]).max()) + int(0.2e9)   # the final lift
    q_ns = int(round((4 * step_s + pause_s) * 1e9))
    starts = c0 + q_ns * np.arange(len(truth))
    whole = starts + int(4 * step_s * 1e9) < wheel_up - int(0.3e9)
    det = read_classifier(out / "classifier.csv")
    det_start = utc_ns(det["start_utc"])
    valid = det["valid"].astype(bool).to_numpy()
    for k in np.flatnonzero(whole):
        near = np.abs(det_start - starts[k]) < 0.1e9
        if k in (2, 3):
            assert not (near & valid).any(), det[near]
            continue
        assert (near & valid).sum() == 1, (k, det[["curve_id", "start_utc", "reject_reason"]])
        row = det[near & valid].iloc[0]
        assert abs(row["duration_s"] - 4 * step_s) < 0.1, row
        assert abs(row["slip_max_pct"] - slip) < 0.05 * slip, row
    # cycles 2 and 3: a traction half and a braking half, both incomplete
    # (a lone braking half starts where its excursion does, h / rate after its zero)
    for k, t0 in ((2, starts[2]), (3, starts[3] + int(2 * step_s * 1e9))):
        near = (det_start > t0 - 0.1e9) & (det_start < t0 + step_s * 1e9)
        assert near.sum() == 1 and not valid[near].any(), (k, det[near])
        assert "incomplete" in _codes(det.loc[near, "reject_reason"].iloc[0])
    # no detected cycle longer than one programme cycle
    assert det.loc[valid, "duration_s"].max() < 4 * step_s + 0.1


def test_crossing_gap_follows_the_flank_rate():
    """The pairing gap is 1.5 x 2 h / rate + 0.1 s, from the flank next to the gap, else
    from the other flanks, else the old fixed 2 s, and at least 0.75 of the shorter
    excursion (ramps that bend towards zero linger there); a pause between two cycles
    (four steps or more) is always longer.
    """
    from trispec.pipeline.cycles import _crossing_gap, _Excursion, _pairs

    fs, h = 1000.0, 1.0

    def exc(sign, a, b, r_in, r_out, z_in=np.nan, z_out=np.nan):
        return _Excursion(sign, a, b, (a + b) // 2, z_in, z_out, False, False, r_in, r_out)

    slow = 1.0 / fs           # 1 %/s: 2 % in 2 s steps
    e, n = exc(1, 0, 2000, slow, slow), exc(-1, 4000, 6000, slow, slow)
    assert _crossing_gap(e, n, h, fs) == pytest.approx(3100.0)
    assert len(_pairs([e, n], fs, h)) == 1                 # 2 s gap: one cycle
    steep = 20.0 / fs         # 20 %/s: 20 % in 1 s steps
    e2 = exc(1, 0, 1900, np.nan, steep)
    assert _crossing_gap(exc(1, 0, 200, np.nan, steep), exc(-1, 300, 500, np.nan, np.nan),
                         h, fs) == pytest.approx(250.0)
    # the excursions' length bounds it from below: 0.75 x 1900 samples
    assert _crossing_gap(e2, exc(-1, 2000, 3900, np.nan, np.nan), h, fs) == pytest.approx(1425.0)
    assert _crossing_gap(exc(1, 0, 1, np.nan, np.nan), exc(-1, 5, 6, steep, np.nan), h,
                         fs) == pytest.approx(250.0)
    assert _crossing_gap(exc(1, 0, 1, slow, np.nan), exc(-1, 5, 6, np.nan, np.nan), h,
                         fs) == pytest.approx(3100.0)
    assert _crossing_gap(exc(1, 0, 1, np.nan, np.nan), exc(-1, 5, 6, np.nan, np.nan), h,
                         fs) == 2000.0
    # a steep programme: the excursions of two cycles 1.5 s apart (zeros unknown) are
    # not one cycle (the fixed 2 s gap paired them)
    far = exc(-1, 1900 + 1500, 5300, steep, steep)
    assert [(p is not None, q is not None) for p, q in _pairs([e2, far], fs, h)] == [
        (True, False), (False, True)]


# ---------------------------------------------------------------- too_slow


def test_train_at_the_minimum_speed_is_kept_one_below_is_not(tmp_path, monkeypatch):
    """Run 0 at exactly 20 km/h (= min_train_speed_kmh): the quantisation ripple of the
    speed (+-0.02 km/h) put one sample of every cycle below the limit, and all 15 cycles
    were too_slow.  Run 1 at 19.5 km/h stays too_slow (the truth says so).
    """
    monkeypatch.setattr(simcfg.RecorderSettings, "check", lambda self, where="": None)
    sim = _simulate(tmp_path, runs=2, train_speed_kmh=20.0, slip_max_pct=5.0,
                    run_recorders={1: {"train_speed_kmh": 19.5, "slip_max_pct": 5.0}},
                    duration_s=70.0)
    out = tmp_path / "out"
    _process(sim.campaign_dir, out)
    m = match(out / "classifier.csv", sim.truth_dir)
    runs = sorted(m["run"].unique())
    at_min, below = m[m["run"] == runs[0]], m[m["run"] == runs[1]]
    assert at_min["min_train_speed_kmh"].ge(20.0 - 1e-6).all()
    # slip is noisier at 20 km/h (0.02 km/h of ripple on 1 km/h of amplitude)
    _assert_accurate(at_min, slip_err=0.3)
    slow = below[below["matched"] & below["complete"]]
    assert len(slow) >= 6 and (slow["expected_reason"] == "too_slow").all()
    assert metrics(below)["wrong_reason"] == 0, metrics(below)["wrong_reason_rows"]
    assert metrics(below)["false_valid"] == 0


def test_speed_tolerance_is_the_noise_capped():
    from trispec.pipeline.cycles import SPEED_TOLERANCE_MAX, speed_tolerance_kmh

    rng = np.random.default_rng(1)
    t = np.linspace(0, 6, 6000)
    braking = 25.0 - 2.88 * t           # 0.8 m/s^2: the parabola takes it
    tol = speed_tolerance_kmh(braking + rng.normal(0, 0.01, len(t)), 20.0)
    assert 0.03 < tol < 0.05
    assert speed_tolerance_kmh(braking, 20.0) < 1e-9
    assert speed_tolerance_kmh(braking + rng.normal(0, 1.0, len(t)), 20.0) == \
        pytest.approx(SPEED_TOLERANCE_MAX * 20.0)


# ---------------------------------------------------------------- half_slip_unmeasured


def test_cycle_without_classifier_value_is_not_valid(tmp_path, monkeypatch):
    """Where no branch fit finds the samples at slip_max / 2 (a slip that jumps over it),
    the cycle has no cof_half_slip and no class: half_slip_unmeasured, and the campaign
    outputs are written (a valid row without a class stopped them, exit 2).
    """
    import trispec.pipeline.cycles as cycles

    monkeypatch.setattr(cycles, "_branch_value", lambda *a, **k: np.nan)
    sim = _simulate(tmp_path, duration_s=60.0)
    out = tmp_path / "out"
    _process(sim.campaign_dir, out)
    det = read_classifier(out / "classifier.csv")
    assert not det["valid"].astype(bool).any(), det[["curve_id", "reject_reason"]]
    whole = det[~det["reject_reason"].map(lambda r: "incomplete" in _codes(r))]
    assert len(whole) >= 5
    assert (whole["reject_reason"] == "half_slip_unmeasured").all(), whole["reject_reason"]


def test_reduction_demotes_a_valid_row_without_class(tmp_path):
    """A stored record with a valid row whose class is empty (what an older version
    wrote): the reduction makes it invalid (half_slip_unmeasured), warns naming the
    curve, and the statistics are computed.
    """
    from trispec import manifest as manifest_mod
    from trispec.ingest.campaign import discover_campaign
    from trispec.pipeline.campaign import reduce
    from trispec.pipeline.config import Config

    campaign_dir = REPO / "sample_data" / "campaign"
    out = tmp_path / "out"
    _process(campaign_dir, out)
    campaign = discover_campaign(campaign_dir)
    runs = [manifest_mod.load_record(out, s.night, s.run) for s in campaign.runs]
    i_run, i_row = next((i, j) for i, r in enumerate(runs) for j, row in enumerate(r.rows)
                        if row["valid"] is True)
    bad = runs[i_run].rows[i_row]
    bad["cof_half_slip"], bad["friction_class"] = float("nan"), ""
    n_valid = sum(row["valid"] is True for r in runs for row in r.rows)
    said = []
    res = reduce(campaign, runs, Config(), out, notify=said.append)
    row = res.classifier[res.classifier["curve_id"] == bad["curve_id"]].iloc[0]
    assert not row["valid"] and row["reject_reason"] == "half_slip_unmeasured"
    assert int(res.classifier["valid"].astype(bool).sum()) == n_valid - 1
    assert int(res.statistics.class_table["count"].sum()) == n_valid - 1
    assert len(said) == 1 and bad["curve_id"] in said[0], said
    warned = res.runs_table.set_index("run").loc[runs[i_run].run, "warnings"]
    assert bad["curve_id"] in warned
    assert bad["valid"] is True            # the record given is not changed
    # without notify: a Python warning, never silence
    with pytest.warns(UserWarning, match=bad["curve_id"]):
        reduce(campaign, runs, Config(), out)
