"""Reject reasons come from the recorded part of a cycle only (issue 11, item 5).

``classifier.csv`` lists a rejected cycle's reasons joined by ``;`` in the order of
``trispec.pipeline.cycles.REASON_ORDER`` (incomplete, data_gap, wheel_lifted, too_slow,
speed_unreliable, force_saturated, slip_too_small, not_monotonic, half_slip_unmeasured;
fit_failed is added by the fit stage): every check that applies is listed, the first one
is the primary reason. A cycle cut by the start or end of the recording is
``incomplete`` first; the grid samples beyond the last (or before the first) stamp of
``counters.log`` and ``tacho.log`` (NaN speeds, outside the logs' records) are not a
``data_gap`` and not a train ``too_slow``, and the slip amplitude of a cut traction half
is not ``slip_too_small``.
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
from truth_compare import load_truth, match, utc_ns

REPO = Path(__file__).resolve().parents[1]
SKIP = "pictures,clips,mcap,report,rheology"


def _process(campaign_dir, out):
    res = CliRunner().invoke(cli, ["run", str(campaign_dir), "-o", str(out), "-q",
                                   "--skip", SKIP])
    assert res.exit_code == 0, res.output
    return read_classifier(out / "classifier.csv")


def _codes(reason) -> list[str]:
    return [r for r in str(reason if isinstance(reason, str) else "").split(";") if r]


def _primary(reason) -> str:
    codes = _codes(reason)
    return codes[0] if codes else ""


def test_sample_data_reasons_are_the_truth(tmp_path):
    """sample_data run 234330: the recording stops 1.5 s into cycle 6 (85 km/h)."""
    det = _process(REPO / "sample_data" / "campaign", tmp_path / "out")
    row = det[det["curve_id"] == "2008-11-04_zeeuwselijn/234330/0006"].iloc[0]
    assert row["train_speed_kmh"] > 80
    assert row["reject_reason"] == "incomplete"
    # cycle by cycle, the primary reason is the one the simulator wrote (the first
    # truth cycle of 234330 starts before the recording: compare in order, not by time)
    truth = load_truth(REPO / "sample_data" / "truth")
    for (night, run), t in truth.groupby(["night", "run"]):
        d = det[(det["night"] == night) & (det["run"] == run)].sort_values("seq")
        assert len(d) == len(t), (night, run)
        got = [_primary(r) for r in d["reject_reason"]]
        assert got == list(t.sort_values("cycle_index")["expected_reason"]), (run, got)


@pytest.mark.parametrize("realities, duration_s, seed", [
    ("partial_cycles,speed_changes", 100.0, 3),
    ("all", 60.0, 7),
])
def test_cycles_cut_by_the_record_are_incomplete(tmp_path, realities, duration_s, seed):
    cfg = SimConfig.from_options(seed=seed, nights=1, runs_per_night=2,
                                 duration_s=duration_s, realities=realities, video=False)
    sim = simulate_campaign(tmp_path / "sim", cfg)
    det = _process(sim.campaign_dir, tmp_path / "out")
    m = match(tmp_path / "out" / "classifier.csv", sim.truth_dir)
    hit = m[m["matched"]]
    inc = hit[hit["expected_reason"] == "incomplete"]
    assert len(inc) >= 2, "the simulator cut no detected cycle"
    assert (inc["reject_reason_det"].map(_primary) == "incomplete").all(), inc[
        ["run", "cycle_index", "reject_reason_det"]]
    # never too_slow while the train is faster than the minimum all through the cycle
    fast = hit[hit["min_train_speed_kmh"] > 20.0]
    slow = fast["reject_reason_det"].map(lambda r: "too_slow" in _codes(r))
    assert not slow.any(), fast.loc[slow, ["run", "cycle_index", "min_train_speed_kmh",
                                           "reject_reason_det"]]
    # the first and the last detected cycle of every run are cut by the record
    for _, g in det.sort_values("start_utc").groupby("run"):
        for reason in (g["reject_reason"].iloc[0], g["reject_reason"].iloc[-1]):
            assert _primary(reason) == "incomplete", g[["curve_id", "reject_reason"]]
    if realities == "partial_cycles,speed_changes":
        # no log of this campaign has a gap: no data_gap at all
        assert not det["reject_reason"].map(lambda r: "data_gap" in _codes(r)).any(), det[
            ["curve_id", "reject_reason"]]


def _cut_logs(run_dir: Path, lo_ns: int, hi_ns: int) -> None:
    """Keep only the lines stamped in [lo_ns, hi_ns): a recording started and stopped there."""
    for log in [*run_dir.glob("*.log"), *run_dir.glob("*.gpslog")]:
        lines = log.read_bytes().splitlines(keepends=True)
        head = lines[:1] if lines and lines[0].startswith(b"# ") else []
        body = lines[len(head):]
        stamps = utc_ns(pd.Series([ln.split(b"\t")[0].decode() for ln in body]))
        keep = (stamps >= lo_ns) & (stamps < hi_ns)
        log.write_bytes(b"".join(head + [ln for ln, k in zip(body, keep, strict=True) if k]))


def test_small_amplitude_record_cut_in_the_traction_half(tmp_path):
    """A 5 % programme whose recording starts in the traction fall and ends in the rise.

    The slip seen in the two cut traction halves stays below ``min_slip_max_pct``
    (2 %): that is the cut, not a small amplitude, so both are only ``incomplete``;
    the cycles in between are valid.
    """
    cfg = dataclasses.replace(
        SimConfig.from_options(seed=4, nights=1, runs_per_night=1, duration_s=40.0,
                               realities="none", video=False),
        delta_v_kmh=4.0, delta_v_spread_kmh=0.0)
    sim = simulate_campaign(tmp_path / "sim", cfg)
    truth = load_truth(sim.truth_dir)
    assert truth["slip_max_pct"].between(4.0, 6.0).all()
    starts = truth["start_ns"].to_numpy()
    step_ns = int(1.5e9)  # SimConfig.step_s
    run_dir = next(sim.campaign_dir.glob("*/*/adcs.log")).parent
    # slip 1.8 % (of 5 %) in the fall of cycle 1, 1.8 % in the rise of cycle 4
    _cut_logs(run_dir, int(starts[1] + 1.64 * step_ns), int(starts[4] + 0.36 * step_ns))
    det = _process(sim.campaign_dir, tmp_path / "out").sort_values("start_utc")
    assert len(det) == 4, det[["curve_id", "slip_max_pct", "reject_reason"]]
    assert det["slip_max_pct"].iloc[[0, -1]].lt(2.0).all(), det[["curve_id", "slip_max_pct"]]
    assert det["reject_reason"].iloc[0] == "incomplete", det[["curve_id", "reject_reason"]]
    assert det["reject_reason"].iloc[-1] == "incomplete", det[["curve_id", "reject_reason"]]
    assert det["valid"].iloc[1:-1].astype(bool).all(), det[["curve_id", "reject_reason"]]


def test_recorded_mask_excludes_only_the_record_edges():
    """Only the record's edges are outside it.

    Outside: NaN speeds and the gap mask before the first / after the last counter
    stamp.  A gap between recorded samples is inside the record.
    """
    from trispec.pipeline.config import Config
    from trispec.pipeline.cycles import recorded_mask

    cfg = Config()
    n = 1000
    v = np.full(n, 20.0)
    v[:3] = np.nan
    v[-5:] = np.nan
    gap = np.zeros(n, bool)
    gap[:4] = True
    gap[-5:] = True
    gap[400:600] = True

    @dataclasses.dataclass
    class Run:
        gap: np.ndarray
        v_train_ms: np.ndarray
        v_wheel_ms: np.ndarray

        def __len__(self):
            return len(self.gap)

    rec = recorded_mask(Run(gap, v, np.full(n, 21.0)), cfg)
    assert not rec[:4].any() and not rec[n - 5:].any()
    assert rec[4:n - 5].all()


def test_logs_that_do_not_overlap_in_time_are_said():
    from trispec.pipeline.diagnose import overlap_warnings

    s = 1_000_000_000
    t0 = 1_224_000_000 * s
    spans = {"adcs.log": (t0, t0 + 600 * s), "counters.log": (t0 + 3600 * s, t0 + 4200 * s),
             "tacho.log": (t0 + 10 * s, t0 + 590 * s), "gps.log": (t0 + 500 * s, t0 + 900 * s),
             "frames1.log": None}
    w = overlap_warnings(spans)
    assert len(w) == 2
    assert w[0].startswith("counters.log") and "0 % overlap" in w[0] and "no cycle" in w[0]
    assert w[1].startswith("gps.log") and "17 % overlap" in w[1]
    assert overlap_warnings({"adcs.log": (t0, t0 + 600 * s),
                             "tacho.log": (t0, t0 + 600 * s)}) == []


def test_half_slip_unmeasured_comes_after_the_checks_and_before_the_fit():
    """The classifier value is measured from a cycle that passed the data checks, and the
    fit stage appends fit_failed last: half_slip_unmeasured lies between them.
    """
    from trispec.pipeline.cycles import REASON_ORDER
    from trispec.pipeline.reasons import REASONS, check_reason

    assert check_reason("half_slip_unmeasured") == "half_slip_unmeasured"
    order = list(REASON_ORDER)
    assert order.index("not_monotonic") < order.index("half_slip_unmeasured")
    assert order[-2:] == ["half_slip_unmeasured", "fit_failed"]
    assert all(isinstance(v, str) and v and "\n" not in v for v in REASONS.values())
