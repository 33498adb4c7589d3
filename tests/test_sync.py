"""Synchronisation building blocks: counters, stamps, positions, RD to WGS84."""

from __future__ import annotations

import numpy as np
import pytest

from trispec.pipeline.config import Config
from trispec.pipeline.sync import (Position, _position, clean_stamps, counter_speed,
                                   rd_to_wgs84, unwrap_counter)
from trispec.ingest.readers import BadLines, LogTable


def _counter(v_ms, m_per_pulse, fs=200.0, seconds=10.0, start=4294960000):
    t = np.arange(0, seconds, 1 / fs)
    counts = (np.floor(v_ms * t / m_per_pulse).astype(np.int64) + start) % (1 << 32)
    return (t * 1e9).astype(np.int64), counts


def test_unwrap_across_wrap_and_glitch_gives_constant_speed():
    mpp = np.pi * 0.1 / 1024
    t, c = _counter(22.2, mpp)
    c[700] = 123  # a glitch: one absurd value
    notes = []
    tk, cu = unwrap_counter(t, c, mpp, 70.0, notes, "wheel")
    assert len(tk) == len(t) - 1
    assert any("glitch" in n for n in notes) and any("wrapped" in n for n in notes)
    assert np.all(np.diff(cu) >= 0)
    grid = np.arange(t[0], t[-1], 1_000_000)
    v = counter_speed(grid, tk, cu, mpp, Config())
    inner = v[200:-200]
    assert np.allclose(inner, 22.2, rtol=2e-3)


def test_clean_stamps_sorts_and_drops_duplicates():
    t = np.array([0, 10, 10, 5, 20], dtype=np.int64)
    tab = LogTable(path=__import__("pathlib").Path("x.log"), kind="frames", utc_ns=t,
                   values={"frame": np.arange(5)}, line=np.arange(5), n_lines=5,
                   has_header=False, bad=BadLines())
    notes = []
    idx, ts = clean_stamps(tab, notes)
    assert list(ts) == [0, 5, 10, 20] and list(idx) == [0, 3, 1, 4]
    assert len(notes) == 2


def test_rd_origin_amersfoort():
    # The RD origin (Amersfoort, OLV tower) 155000, 463000 is 52.1551744 N, 5.3872036 E
    lat, lon = rd_to_wgs84([155000.0], [463000.0])
    assert lat[0] == pytest.approx(52.1551744, abs=2e-5)
    assert lon[0] == pytest.approx(5.3872036, abs=2e-5)


def test_gps_gap_on_a_curve_is_bridged_close_to_the_arc():
    """A 1200 m GPS outage on a 2000 m radius curve: the Hermite bridge stays on the arc
    (a chord would be up to c^2 / 8R = 90 m off).
    """
    R, v = 2000.0, 22.0
    t = np.arange(0, 150, 0.1)
    s = v * t
    x, y = 100000 + R * np.sin(s / R), 450000 + R * (1 - np.cos(s / R))
    fix = np.full(len(t), 2)
    gap = (s > 1000) & (s < 2200)
    fix[gap] = 0
    tab = LogTable(path=__import__("pathlib").Path("g.log"), kind="gps",
                   utc_ns=(t * 1e9).astype(np.int64),
                   values={"rd_x_m": np.where(gap, np.nan, x), "rd_y_m": np.where(gap, np.nan, y),
                           "fix": fix, "switch": np.zeros(len(t))},
                   line=np.arange(len(t)), n_lines=len(t), has_header=True, bad=BadLines())
    odo_t = (np.arange(0, 150, 0.01) * 1e9).astype(np.int64)
    odo = v * np.arange(0, 150, 0.01)
    pos = _position(tab, odo_t, odo, 0, Config(), [])
    assert isinstance(pos, Position)
    d = np.linspace(1050, 2150, 50)
    px, py, src = pos.at(d)
    err = np.hypot(px - (100000 + R * np.sin(d / R)), py - (450000 + R * (1 - np.cos(d / R))))
    assert (src == 3).all()
    assert err.max() < 3.0, err.max()


def test_regularise_stamps_recovers_the_sample_instants():
    """200 Hz samples stamped to the millisecond up to 1 ms late, with drops and a gap."""
    from trispec.pipeline.sync import regularise_stamps

    rng = np.random.default_rng(4)
    true = 1_224_025_095_000_500_000 + np.arange(20_000) * 5_000_000          # ns
    keep = np.ones(true.size, bool)
    keep[rng.integers(10, true.size - 10, 30)] = False                       # drops
    keep[8_000:8_040] = False                                                 # a 0.2 s gap
    true = true[keep]
    stamps = (true + rng.integers(0, 1_000_000, true.size)) // 1_000_000 * 1_000_000
    # a sample stamped (nearly) with its predecessor's time: 1 ms after its stamp,
    # which is early: the regularised predecessor meets it
    stamps[5_000] = (true[5_000] // 1_000_000 - 1) * 1_000_000
    stamps[5_001] = stamps[5_000] + 1_000_000
    raw_err = np.abs(stamps - true)
    out = regularise_stamps(stamps, 0.5)
    err = np.abs(out - true)
    assert np.all(np.diff(out) > 0) and out.dtype == np.int64
    assert np.median(raw_err) > 400_000                        # 0.5 ms as written
    # the mean of ~100 errors of +-0.5 ms: about 0.05 ms
    assert np.median(err) < 50_000 and np.percentile(err, 99) < 200_000
    # untouched: clean stamps stay (within a ns), a window of 0, tiny logs
    clean = true[:500]
    assert np.max(np.abs(regularise_stamps(clean, 0.5) - clean)) <= 1
    assert np.array_equal(regularise_stamps(stamps, 0.0), stamps)
    assert np.array_equal(regularise_stamps(stamps[:5], 0.5), stamps[:5])


def test_counter_speed_is_right_up_to_the_end_of_the_record():
    """The grid runs on past the counter's last stamp (adcs.log is longer): the speed
    next to the end comes from the counter's own record, not from counts held there.
    """
    from trispec.pipeline.config import Config
    from trispec.pipeline.sync import counter_speed

    cfg = Config()
    grid = np.arange(3000) * 1_000_000                     # 3 s at 1 kHz [ns]
    t = np.arange(5_000_000, 2_800_000_000, 5_000_000)     # counter: 5 ms .. 2.8 s
    m = 3e-4
    counts = np.floor(22.0 * t * 1e-9 / m)                 # 22 m/s
    v = counter_speed(grid, t, counts, m, cfg)
    inside = (grid >= t[0]) & (grid <= t[-1])
    assert np.isnan(v[~inside]).all()
    assert np.nanmax(np.abs(v[inside] - 22.0)) < 0.02 * 22.0
