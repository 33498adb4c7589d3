"""The pipeline on campaigns of a recorder written by someone else (``foreign_recorder.py``).

The foreign recorder was written from the format contract alone, blind to our simulator
and pipeline; its first run found a valid row without a class that stopped every
campaign output (exit 2), counters read late that lost 10 of 12 curves, millisecond
stamps of polled counters that put slip_max 2-3 % too high, and a 20 km/h run lost to
``too_slow`` by noise, and a run without ``tacho.log`` failed. Each variant here must
keep what it kept after the fixes: every cycle the truth calls valid and the pipeline's
documented limits admit (train speed >= ``min_train_speed_kmh``, programme >=
``min_slip_max_pct``) found valid, no invalid one called valid, ``cof_half_slip`` and
``slip_max_pct`` within the bounds, and a warning where the stamps are wrong under every
time base. The bounds are those of the robustness matrix (0.01 / 0.3 %) except where a
row says why.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest
from click.testing import CliRunner

import foreign_recorder
from trispec.cli import cli
from trispec.pipeline.config import Config

SKIP = "pictures,clips,mcap,report,rheology"

#: variant -> expectations: lost_ok (reasons a truly valid cycle may be rejected for,
#: with the pipeline's documented rule), cof / slip (p95 bounds), warn (text the
#: output must hold), rc (exit code), skip_runs (runs left out of the accuracy, with a
#: warning required instead).
CASES = {
    "v01_plain": {},                       # CRLF, header, 6 digits, a counter near its wrap
    "v02_noheader_ms": {},                 # no header, LF, millisecond stamps
    "v03_vardigits": {},                   # 1-6 fraction digits, trailing zeros dropped
    "v04_rates": {},                       # adcs 1024 / 960 Hz, counters 250 Hz, tacho 50 Hz
    "v05_jitter": {},                      # adcs read late, polled counters, polled tacho
    "v06_settings": {},                    # 1 s / 3 %, 2 s / 20 % at 108 km/h, a station stop
    "v07_lift_cut": {},                    # wheel lifts, runs cut mid-cycle
    # 150 and 200 ms adcs gaps: longer than max_interp_gap_s (0.1 s), rejected by rule
    "v08_faults": {"lost_ok": {"data_gap"}},
    # no 3.log / no GPS / no tacho.log (the cor sensor stands in, warned) / no 2+3.log
    "v09_missing": {"warn": "042000"},
    "v10_other": {},                       # reordered columns, 500 N, Fx drift, other gains
    "v11_speeds": {},                      # 5-30 km/h, 20 % in 1 s at 108 km/h, 1.5 % slip
    # vibration phase-locked to the cycles (+-150 N at 37 Hz) biases the Fx zero by
    # ~0.01 on every cycle; unlocked real vibration averages it out (README, known limits)
    "v12_noise": {"cof": 0.02},
    # polled counters stamped to the ms (wrong under both bases: warned), 100-300 ms gaps
    "v13_timing": {"lost_ok": {"data_gap"}, "warn": "counters.log", "slip": 0.4},
    "v14_misc": {},                        # extra column, blank lines, late lowering
    "v15_isolate": {"skip_runs": {"103000"}, "warn": "103000: tacho.log", "slip": 0.4},
    # counters read late by ~1 ms (up to 4 ms of a 5 ms period); 131000: up to 10 ms late
    # (two periods: stamps run backwards), beyond repair, must be warned about
    "v18_counter_late": {"skip_runs": {"131000"}, "warn": "131000: counters.log"},
    "v19_counter_late_mild": {},
}


def _seconds(col):
    t = pd.to_datetime(col, utc=True, format="ISO8601")
    return (t - pd.Timestamp("1970-01-01", tz="UTC")).dt.total_seconds().to_numpy()


def _match(truth: pd.DataFrame, det: pd.DataFrame) -> pd.DataFrame:
    """Each truth cycle with the detected cycle of its run starting nearest (< 0.5 s)."""
    truth = truth.copy()
    truth["t"], det = _seconds(truth["start_utc"]), det.assign(t=_seconds(det["start_utc"]))
    used, out = set(), []
    for _, r in truth.iterrows():
        c = det[(det["night"] == r["night"]) & (det["run"] == r["run"])]
        j = None
        if len(c):
            d = (c["t"] - r["t"]).abs()
            k = d.idxmin()
            if d[k] < 0.5 and k not in used:
                used.add(k)
                j = k
        out.append({**r.to_dict(), "det": j})
    m = pd.DataFrame(out)
    return m


@pytest.mark.parametrize("variant", sorted(CASES))
def test_foreign_recorder_variant(tmp_path, variant):
    exp = CASES[variant]
    base = foreign_recorder.main(str(tmp_path), [variant])[variant]
    out = tmp_path / "out"
    res = CliRunner().invoke(cli, ["run", f"{base}/campaign", "-o", str(out), "--skip", SKIP])
    assert res.exit_code == exp.get("rc", 0), res.output
    assert "Traceback" not in res.output, res.output
    if "warn" in exp:      # the line that names the run and the file
        lines = [ln for ln in res.output.splitlines() if exp["warn"] in ln]
        assert any(ln.startswith(("WARNING", "FAILED")) for ln in lines), res.output
    truth = pd.read_csv(f"{base}/truth.csv", dtype={"run": str, "night": str})
    det = pd.read_csv(out / "classifier.csv", dtype={"run": str, "night": str})
    det["valid_b"] = det["valid"].astype(str).str.lower() == "true"
    cfg = Config()
    m = _match(truth, det)
    m = m[~m["run"].isin(exp.get("skip_runs", set()))]
    # what the pipeline should call valid: the truth's valid cycles its documented
    # limits admit
    admitted = (m["valid"].astype(bool) & (m["speed_kmh"] >= cfg.min_train_speed_kmh)
                & (m["smax"] >= cfg.min_slip_max_pct))
    found = m["det"].notna()
    d = det.reindex(m["det"].fillna(-1).astype(int))
    d.index = m.index
    det_valid = found & d["valid_b"].fillna(False).astype(bool)
    # no invalid cycle called valid
    false_valid = m[~m["valid"].astype(bool) & det_valid]
    assert false_valid.empty, false_valid[["run", "idx", "why"]]
    # every admitted cycle found valid, or rejected for a reason the variant allows
    lost = m[admitted & ~det_valid]
    reasons = d.loc[lost.index, "reject_reason"].fillna("not detected")
    bad = [r for r in reasons if not set(str(r).split(";")) <= exp.get("lost_ok", set())]
    assert not bad, (lost[["run", "idx", "smax", "speed_kmh"]], reasons.tolist())
    assert admitted.sum() >= 5
    ok = admitted & det_valid
    dcof = (d.loc[ok, "cof_half_slip"] - m.loc[ok, "cof_half"]).abs()
    dslip = (d.loc[ok, "slip_max_pct"] - m.loc[ok, "smax"]).abs()
    assert np.percentile(dcof, 95) <= exp.get("cof", 0.01), dcof.describe()
    assert np.percentile(dslip, 95) <= exp.get("slip", 0.3), dslip.describe()
    # the class is the truth's wherever the value is not within 0.005 of a limit
    far = ok & ((m["cof_half"] - 0.07).abs() > 0.005) & ((m["cof_half"] - 0.15).abs() > 0.005)
    assert (d.loc[far, "friction_class"] == m.loc[far, "friction_class"]).all()
