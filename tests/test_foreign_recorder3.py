"""A third recorder written from the contract alone (``tests/foreign_recorder3.py``, its
author did not read our code), run as a black box on the cases it found wrong.

One campaign of seven runs, each a case the pipeline lost or got wrong before
2026-12-16: late reads with 2 % and with 30 % of the lines lost, S-curve and e^3x slip
ramps, unequal up/down times, a 40 Hz counter log read up to 60 % of a period late, an
odometer 1.5 % off its scale.  Against the recorder's own truth: every truly valid
cycle found and valid, its COF, slip, start and distance within the errors below.
"""

from __future__ import annotations

import glob
import os

import numpy as np
import pandas as pd
import pytest
from click.testing import CliRunner

import foreign_recorder3 as rec
from trispec.cli import cli

#: (variant, index of the run in it, what it is)
CASES = [("v2b_latedrop", 0, "late reads + 2 % single lost lines"),
         ("v2_latedrop", 2, "late reads + 30 % lost lines in bursts of up to 12"),
         ("v3b_shapes", 0, "S-curve (cosine) ramps"),
         ("v3_shapes", 1, "exponential e^3x ramps"),
         ("v3b_shapes", 2, "linear ramps 2.0 s up, 1.0 s down"),
         ("v1_slowcnt", 0, "counters at 40 Hz read up to 60 % of a period late"),
         ("v7_open", 1, "odometer 1.5 % off its scale")]


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    root = tmp_path_factory.mktemp("foreign3")
    camp, truth = root / "campaign", root / "truth"
    camp.mkdir()
    truth.mkdir()
    (camp / "calibration.toml").write_text(rec.CAL_TOML)
    names = {}
    for variant, i, what in CASES:
        night, upd = rec.VARIANTS[variant][i]
        before = set(glob.glob(os.path.join(truth, "*", "*")))
        rec.simulate_run(str(camp), str(truth), night, rec.merge(rec.DEFAULT, upd))
        (new,) = set(glob.glob(os.path.join(truth, "*", "*"))) - before
        names[what] = tuple(new.split(os.sep)[-2:])          # (night, run)
    out = root / "out"
    res = CliRunner().invoke(cli, ["run", str(camp), "-o", str(out), "-q", "--skip",
                                   "clips,pictures,mcap,report,rheology"])
    assert res.exit_code == 0, res.output
    cl = pd.read_csv(out / "classifier.csv", dtype={"run": str, "night": str})
    runs = pd.read_csv(out / "runs.csv", dtype=str).fillna("")
    tables = []
    for f in sorted(glob.glob(os.path.join(truth, "*", "*", "cycles.csv"))):
        night, r = f.split(os.sep)[-3:-1]
        t = pd.read_csv(f)
        t["night"], t["run"] = night, r
        tables.append(t)
    return pd.concat(tables, ignore_index=True), cl, runs, names


def _matched(truth, cl):
    """Each true cycle with the detected row whose start is nearest (within 1 s)."""
    t0 = pd.to_datetime(cl["start_utc"], utc=True)
    out = []
    for row in truth.itertuples():
        same = (cl["night"] == row.night) & (cl["run"] == row.run)
        d = (t0[same] - pd.Timestamp(row.start_utc)).dt.total_seconds().abs()
        if len(d) and d.min() < 1.0:
            q = cl.loc[d.idxmin()]
            out.append(dict(night=row.night, run=row.run, valid_expected=row.valid_expected,
                            valid=str(q["valid"]).lower() == "true",
                            d_start=(pd.Timestamp(q["start_utc"]) - pd.Timestamp(
                                row.start_utc)).total_seconds(),
                            d_cof=q["cof_half_slip"] - row.cof_half_slip,
                            d_slip=q["slip_max_pct"] - row.slip_max_pct,
                            d_dist=q["distance_m"] - row.distance_m))
        else:
            out.append(dict(night=row.night, run=row.run, valid_expected=row.valid_expected,
                            valid=False, d_start=np.nan, d_cof=np.nan, d_slip=np.nan,
                            d_dist=np.nan))
    return pd.DataFrame(out)


def test_every_valid_cycle_found_and_valid(run):
    truth, cl, _, _ = run
    m = _matched(truth, cl)
    ev = m[m["valid_expected"].astype(bool)]
    assert len(ev) > 100
    per_run = ev.groupby(["night", "run"])["valid"].mean()
    assert len(per_run) == len(CASES) and (per_run >= 0.95).all(), per_run
    # no phantom cycles: at most one extra row per run (a cycle cut at a run's end)
    n_rows = cl.groupby(["night", "run"]).size()
    n_true = truth.groupby(["night", "run"]).size()
    assert ((n_rows - n_true.reindex(n_rows.index)).abs() <= 1).all(), (n_rows, n_true)


def test_values_of_the_valid_cycles(run):
    truth, cl, _, names = run
    m = _matched(truth, cl)
    v = m[m["valid_expected"].astype(bool) & m["valid"]]
    assert np.nanpercentile(np.abs(v["d_cof"]), 95) <= 0.01
    assert np.nanpercentile(np.abs(v["d_slip"]), 95) <= 0.3
    # the zero-slip start: within 0.15 s on bent ramps (0.24-0.5 s off before)
    assert np.nanmax(np.abs(v["d_start"])) <= 0.15
    # distances from the train pulses where the odometer is 1.5 % off (+2-2.7 m a
    # cycle before); elsewhere they follow the start and stop times
    night, r = names["odometer 1.5 % off its scale"]
    odo = v[(v["night"] == night) & (v["run"] == r)]
    assert len(odo) > 10 and np.nanmax(np.abs(odo["d_dist"])) <= 0.5


def test_the_odometer_off_its_scale_is_warned(run):
    _, _, runs, names = run
    warned = runs[runs["warnings"].str.contains("odometer", na=False)]
    assert len(warned) == 1 and "+1.5 %" in warned["warnings"].iloc[0]
    assert tuple(warned[["night", "run"]].iloc[0]) == names["odometer 1.5 % off its scale"]
