"""Hostile values in otherwise good logs: absurd stamps, impossible dates, absurd volts,
absurd positions.  Each is refused and counted, and the run is processed from the rest.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from conftest import make_campaign
from trispec.ingest.campaign import discover_campaign
from trispec.ingest.calibration import load_calibration
from trispec.ingest.readers import BadLines, LogError, LogTable, read_log
from trispec.pipeline.config import Config
from trispec.pipeline.cycles import cut_cycles
from trispec.pipeline.run import read_run_logs
from trispec.pipeline.sync import _position, synchronise


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    root = tmp_path_factory.mktemp("hostile")
    make_campaign(root, seed=5, nights=1, runs_per_night=1, duration_s=30.0,
                  realities="none", video=False)
    camp = discover_campaign(root / "campaign")
    spec = camp.runs[0]
    calib = load_calibration(camp.calibration, spec.night_calibration)
    return spec, calib


def _logs(run):
    spec, _ = run
    logs, _ = read_run_logs(spec, Config())
    return logs


def _copy(tab: LogTable) -> LogTable:
    return dataclasses.replace(tab, utc_ns=tab.utc_ns.copy(),
                               values={k: v.copy() for k, v in tab.values.items()})


def _n_valid(synced, cfg):
    return sum(c.valid for c in cut_cycles(synced, cfg).cycles)


# -- 1. stamps far outside the run ------------------------------------------------------

@pytest.mark.parametrize("stamp", [0, 4102444800 * 10**9 + 5, "hour"])
def test_one_absurd_stamp_is_refused_and_the_run_survives(run, stamp):
    spec, calib = run
    cfg = Config()
    logs = _logs(run)
    good = synchronise(spec, logs, calib, cfg)
    adcs = _copy(logs["adcs"])
    k = len(adcs) // 2
    adcs.utc_ns[k] = adcs.utc_ns[k] + 3600 * 10**9 if stamp == "hour" else stamp
    logs["adcs"] = adcs
    synced = synchronise(spec, logs, calib, cfg)
    assert abs(len(synced) - len(good)) <= 2
    note = " ".join(synced.notes)
    assert "adcs.log" in note and f"line {adcs.line[k]}" in note, synced.notes
    assert _n_valid(synced, cfg) == _n_valid(good, cfg) > 0


def test_absurd_stamps_in_counter_logs_are_refused(run):
    spec, calib = run
    cfg = Config()
    logs = _logs(run)
    good = synchronise(spec, logs, calib, cfg)
    for key in ("counters", "tacho", "gps"):
        tab = _copy(logs[key])
        tab.utc_ns[len(tab) // 3] = 0
        logs[key] = tab
    synced = synchronise(spec, logs, calib, cfg)
    note = " ".join(synced.notes)
    for name in ("counters.log", "tacho.log", "wissel.gpslog"):
        assert f"{name}: 1 time stamp" in note, synced.notes
    assert _n_valid(synced, cfg) == _n_valid(good, cfg)


def test_a_run_longer_than_the_maximum_fails_naming_the_file(run):
    spec, calib = run
    cfg = Config(max_run_s=10.0)
    with pytest.raises(LogError, match=r"adcs\.log.*max_run_s"):
        synchronise(spec, _logs(run), calib, cfg)


# -- 2. impossible dates ----------------------------------------------------------------

def test_impossible_dates_are_refused(tmp_path):
    stamps = ["2008-02-28T23:59:59.5Z",   # good
              "2008-02-29T00:00:00.1Z",   # good: leap year
              "2008-02-30T00:00:00.2Z",   # no such day
              "2007-02-29T00:00:00.3Z",   # not a leap year
              "1900-02-29T00:00:00.3Z",   # not a leap year (and too early)
              "2008-04-31T00:00:00.4Z",   # April has 30 days
              "2008-13-01T00:00:00.5Z",   # month 13
              "2008-00-01T00:00:00.5Z",   # month 0
              "2008-03-00T00:00:00.5Z",   # day 0
              "2008-03-01T24:00:00.6Z",   # hour 24
              "2008-03-01T23:60:00.7Z",   # minute 60
              "2008-03-01T23:59:60.8Z",   # leap second: refused (documented)
              "1970-01-01T00:00:00.0Z",   # before 1990
              "2100-01-01T00:00:00.0Z",   # 2100 and later
              "9999-12-31T00:00:00.0Z",   # would overflow int64 ns
              "2000-02-29T12:00:00.0Z"]   # good: 400-year leap
    text = "# utc\tframe\r\n" + "".join(f"{s}\t{i}\r\n" for i, s in enumerate(stamps))
    p = tmp_path / "1.log"
    p.write_text(text, newline="")
    tab = read_log(p, "frames")
    assert list(tab.values["frame"]) == [0, 1, 15]
    assert tab.bad.by_reason == {"utc": len(stamps) - 3}
    assert sorted(ln for ln, _, _ in tab.bad.examples) == list(range(4, 4 + len(stamps) - 3))
    assert np.all(np.diff(tab.utc_ns[:2]) == 600_000_000)


# -- 3. absurd volts --------------------------------------------------------------------

def test_absurd_volts_are_refused_and_saturation_still_found(run):
    spec, calib = run
    cfg = Config()
    logs = _logs(run)
    good = synchronise(spec, logs, calib, cfg)
    assert not good.saturated.any()
    orig = logs["adcs"]
    adcs = _copy(orig)
    k = len(adcs) // 2
    adcs.values["fx_V"][k] = 1e308
    adcs.values["fz_V"][k + 7] = -11.0
    logs["adcs"] = adcs
    synced = synchronise(spec, logs, calib, cfg)
    assert np.isfinite(synced.fx_n).all() and np.isfinite(synced.fz_n).all()
    note = " ".join(synced.notes)
    assert "adcs.log: 2 samples" in note and f"line {adcs.line[k]}" in note, synced.notes
    assert _n_valid(synced, cfg) == _n_valid(good, cfg) > 0
    # at the limit itself the amplifier saturates: still found
    sat = _copy(orig)
    sat.values["fx_V"][k:k + 20] = 10.0
    logs["adcs"] = sat
    synced = synchronise(spec, logs, calib, cfg)
    assert synced.saturated.any()
    assert not any("beyond" in n for n in synced.notes)


# -- 4. absurd positions ----------------------------------------------------------------

def _gps_table(x, y, fix=None, t=None):
    n = len(x)
    t = np.arange(n) * 0.1 if t is None else t
    fix = np.full(n, 2) if fix is None else fix
    return LogTable(path=Path("wissel.gpslog"), kind="gps", utc_ns=(t * 1e9).astype(np.int64),
                    values={"rd_x_m": np.asarray(x, float), "rd_y_m": np.asarray(y, float),
                            "fix": fix, "switch": np.zeros(n)},
                    line=np.arange(2, n + 2), n_lines=n + 1, has_header=True, bad=BadLines())


def _straight(seconds=120.0, v=22.0):
    t = np.arange(0, seconds, 0.1)
    s = v * t
    x, y = 120000 + 0.6 * s, 450000 + 0.8 * s
    odo_t = (np.arange(0, seconds, 0.01) * 1e9).astype(np.int64)
    odo = v * np.arange(0, seconds, 0.01)
    return t, x, y, odo_t, odo


def _max_error(pos, odo):
    d = np.linspace(10, odo.max() - 10, 400)
    px, py, _ = pos.at(d)
    return np.nanmax(np.hypot(px - (120000 + 0.6 * d), py - (450000 + 0.8 * d)))


@pytest.mark.parametrize("how", ["100km", "1e308", "1e308y", "nan_like"])
def test_one_absurd_fix_is_dropped(how):
    t, x, y, odo_t, odo = _straight()
    k = 500
    if how == "100km":
        x[k] += 100000.0
    elif how == "1e308":
        x[k] = 1e308
    elif how == "1e308y":
        y[k] = -1e308
    else:
        x[k] += 200.0  # inside the RD area, but 200 m off the track
    notes = []
    pos = _position(_gps_table(x, y), odo_t, odo, 0, Config(), notes)
    assert _max_error(pos, odo) < 1.0
    assert any("wissel.gpslog: 1 fix" in n and f"line {k + 2}" in n for n in notes), notes


def test_degrees_in_the_rd_columns_say_so_loudly():
    t, x, y, odo_t, odo = _straight()
    lon, lat = 5.0 + (x - 120000) * 1.5e-5, 52.0 + (y - 450000) * 9e-6
    lon[:5], lat[:5] = x[:5], y[:5]  # a few real RD fixes
    notes = []
    pos = _position(_gps_table(lon, lat), odo_t, odo, 0, Config(), notes)
    assert len(pos.distance_m) == 0
    loud = [n for n in notes if "outside the RD area" in n]
    assert loud and "99 %" in loud[0] and "degrees" in loud[0] and "no positions" in loud[0], notes


def test_good_track_keeps_every_fix():
    t, x, y, odo_t, odo = _straight()
    notes = []
    pos = _position(_gps_table(x, y), odo_t, odo, 0, Config(), notes)
    assert _max_error(pos, odo) < 0.5
    assert not any("fix" in n for n in notes), notes


def test_tight_curve_fast_with_outage_keeps_every_fix():
    """The jump check follows a 300 m curve at 108 km/h and does not look across an
    outage (where the track turns back on itself).
    """
    R, v = 300.0, 30.0
    t = np.arange(0, 60, 0.1)
    s = v * t
    x, y = 100000 + R * np.sin(s / R), 450000 + R * (1 - np.cos(s / R))
    fix = np.full(len(t), 2)
    fix[(t > 20) & (t < 35)] = 0
    notes = []
    _position(_gps_table(np.where(fix > 0, x, np.nan), np.where(fix > 0, y, np.nan), fix),
              (t * 1e9).astype(np.int64), s, 0, Config(), notes)
    assert not any("fix" in n for n in notes), notes


# -- clock jumps (issue 16 item 10) -----------------------------------------------------

def _jump(tab: LogTable, at_ns: int, back_s: float) -> LogTable:
    """The log as a recorder whose clock stepped back by ``back_s`` at ``at_ns`` writes it."""
    tab = _copy(tab)
    late = tab.utc_ns > at_ns
    tab.utc_ns[late] -= int(back_s * 1e9)
    return tab


@pytest.mark.parametrize("which", [("adcs",), ("adcs", "counters", "tacho", "gps")])
def test_clock_jumping_back_gives_no_wrong_curve(run, which):
    """A 10 s step back of a recorder clock: the stretch covered twice is refused (and,
    when only one log jumped, its part offset against the others); no curve is valid
    with forces paired to the slip of another moment."""
    spec, calib = run
    cfg = Config()
    logs = _logs(run)
    good = [c.row for c in cut_cycles(synchronise(spec, logs, calib, cfg), cfg).cycles
            if c.valid]
    t = logs["adcs"].utc_ns
    at = int(t[0] + 0.55 * (t[-1] - t[0]))
    for key in which:
        logs[key] = _jump(logs[key], at, 10.0)
    synced = synchronise(spec, logs, calib, cfg)
    note = " ".join(synced.notes)
    assert "adcs.log" in note and "clock jumped back (10.0 s at line" in note, synced.notes
    assert ("in this log only" in note) == (len(which) == 1)
    valid = [c.row for c in cut_cycles(synced, cfg).cycles if c.valid]
    assert valid, "the cycles away from the jump must survive"
    for row in valid:  # each surviving curve is one of the clean run (same place), same COF
        twin = min(good, key=lambda g: abs(g["odometer_m"] - row["odometer_m"]))
        assert abs(twin["odometer_m"] - row["odometer_m"]) < 20.0, (row, twin)
        assert abs(row["cof_half_slip"] - twin["cof_half_slip"]) < 0.01, (row, twin)
