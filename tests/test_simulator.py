"""Tests of the TriSpec recorder simulator against the format contract.

The campaign is read back with plain Python / numpy / pandas here (never with the
project's readers in trispec.ingest): the checks restate trispec-format.md part A and
the physics of its section A.5 independently of the simulator's code.
"""

from __future__ import annotations

import hashlib
import re
import tomllib
from pathlib import Path

import cv2
import numpy as np
import pandas as pd
import pytest

from trispec.model.empirical import lognormal_traction
from trispec.pipeline.reasons import REASONS
from trispec.simulator import (
    NightSpec,
    Realities,
    SimConfig,
    SimConfigError,
    SimulatorError,
    decode_frame_number,
    get_track,
    simulate_campaign,
)

LOGS = {  # trispec-format.md A.1: columns and nominal rate [Hz]
    "adcs.log": (("utc", "fx_V", "fy_V", "fz_V"), 1000),
    "counters.log": (("utc", "wheel_pulses", "cor_pulses"), 200),
    "tacho.log": (("utc", "train_pulses", "distance_m"), 100),
    "wissel.gpslog": (("utc", "rd_x_m", "rd_y_m", "fix", "switch"), 10),
    "1.log": (("utc", "frame"), 25),
    "2.log": (("utc", "frame"), 25),
    "3.log": (("utc", "frame"), 25),
}
SIGNAL = ("adcs.log", "counters.log", "tacho.log", "wissel.gpslog")
STAMP = r"\d{4}-\d\d-\d\dT\d\d:\d\d:\d\d\.\d{1,6}Z"
NUM = r"-?\d+(\.\d+)?"
U32 = 2**32
# A.3, verbatim values
CALIBRATION = {
    "force": {"fx_newton_per_volt": 400.0, "fy_newton_per_volt": 400.0,
              "fz_newton_per_volt": 800.0},
    "measuring_wheel": {"diameter_m": 0.100, "encoder_pulses_per_rev": 1024,
                        "profile_radius_m": 0.050},
    "train_wheel": {"diameter_m": 0.920, "encoder_pulses_per_rev": 5000},
    "cor_sensor": {"pulses_per_m": 1800.0},
    "rail": {"profile_radius_m": 0.300},
    "material": {"youngs_modulus_pa": 2.1e11, "poisson_ratio": 0.3},
}
VIDEO_ONLY = {"missing_avi_segment", "unreadable_avi_segment"}
INVALIDATING = {"partial_cycles": "incomplete", "wheel_lifts": "wheel_lifted",
                "force_saturation": "force_saturated", "long_gap": "data_gap"}


# ------------------------------------------------------------------ helpers
def one_night(realities, duration=25.0, runs=1, seed=1, video=False, **kw):
    night = NightSpec("2008-10-14_hoekselijn", "hoekselijn", runs=runs,
                      calibration_override=kw.pop("override", None))
    return SimConfig(seed=seed, nights=(night,), run_duration_s=duration,
                     realities=realities, video=video, **kw)


def run_dirs(campaign: Path):
    return sorted(p.parent for p in campaign.rglob("adcs.log"))


def read_lines(path: Path):
    """(header or None, data lines as bytes without EOL, raw bytes)."""
    raw = path.read_bytes()
    lines = raw.split(b"\n")
    if lines and lines[-1] == b"":
        lines = lines[:-1]
    lines = [ln[:-1] if ln.endswith(b"\r") else ln for ln in lines]
    header = None
    if lines and lines[0].startswith(b"# "):
        header, lines = lines[0], lines[1:]
    return header, lines, raw


def line_regex(name: str) -> str:
    """A.1: stamp, then one TAB-separated number per column (RD may be empty)."""
    n = len(LOGS[name][0]) - 1
    field = f"({NUM})?" if name == "wissel.gpslog" else NUM
    return STAMP + "".join(r"\t" + (field if i < 2 else NUM) for i in range(n))


def valid_mask(name: str, lines) -> np.ndarray:
    """Which lines are well-formed (vectorised; non-ASCII bytes never match)."""
    ser = pd.Series([ln.decode("latin-1") for ln in lines], dtype=object)
    ok = ser.str.fullmatch(line_regex(name)).fillna(False).to_numpy(bool)
    return ok


def table(path: Path) -> pd.DataFrame:
    """Parse a log with pandas, keeping only well-formed lines; utc -> us int64."""
    name = path.name
    _, lines, _ = read_lines(path)
    good = pd.Series([ln.decode("latin-1") for ln in lines], dtype=object)
    good = good[valid_mask(name, lines)]
    cols = LOGS[name][0]
    df = good.str.split("\t", expand=True)
    df.columns = list(cols)
    df = df.reset_index(drop=True)
    df["us"] = to_us(df["utc"])
    for c in cols[1:]:
        df[c] = pd.to_numeric(df[c], errors="coerce")
    return df


def to_us(values) -> np.ndarray:
    """ISO UTC strings -> integer microseconds since 1970."""
    return pd.to_datetime(pd.Series(values), utc=True).dt.as_unit("us").astype("int64").to_numpy()


def unwrap(c):
    d = np.diff(np.asarray(c, dtype=np.int64)) % U32
    return np.concatenate([[0], np.cumsum(d)])


def grid_position(us, period):
    """Nominal sample number of each stamp, from the stamps alone.

    The stamps are rounded onto the regular grid whose phase is their circular mean:
    any stamp or sample-time error below half a period lands on its own grid point.
    """
    x = (us - us[0]) % period
    phase = np.angle(np.mean(np.exp(2j * np.pi * x / period))) / (2 * np.pi) * period
    return np.rint((us - us[0] - phase) / period).astype(np.int64)


def off_line(x, c, ok):
    """Median |c_i - linear interpolation of c between its neighbours over x|."""
    x0, x1, x2 = x[:-2], x[1:-1], x[2:]
    c0, c1, c2 = c[:-2], c[1:-1], c[2:]
    with np.errstate(divide="ignore", invalid="ignore"):
        r = c1 - (c0 + (x1 - x0) / (x2 - x0) * (c2 - c0))
    return float(np.median(np.abs(r[ok])))


def values_follow_stamps(us, counts, period) -> bool:
    """Whether cumulative counts are locally linear in the stamps, not the grid times.

    Linear in the stamps: samples taken at irregular times, stamped exactly; linear in
    the nominal grid times: regular samples with stamp errors.  The train moves ~40
    pulses per ms, so 0.1 ms of either error shows as pulses.
    """
    pos = grid_position(us, period)
    c = unwrap(counts).astype(float)
    ok = (np.diff(pos)[:-1] == 1) & (np.diff(pos)[1:] == 1)
    ok &= (np.diff(us)[:-1] > 0) & (np.diff(us)[1:] > 0)
    return off_line(us.astype(float), c, ok) < off_line(pos * float(period), c, ok)


def detect(run: Path, truth_cycles: pd.DataFrame, video: bool) -> set[str]:
    """Which part-C realities are visible in one run's files (independent of the simulator)."""
    found = set()
    frames = {}

    def on_the_millisecond(name):
        us = table(run / name)["us"].to_numpy()
        return len(us) > 0 and bool((us % 1000 == 0).all())

    # a clean recording may start on the millisecond: only a log on the millisecond
    # beside a force log that is not shows a coarser clock
    fine_forces = not on_the_millisecond("adcs.log")
    for name in LOGS:
        header, lines, raw = read_lines(run / name)
        if header is None:
            found.add("no_header")
        if re.search(rb"(?<!\r)\n", raw):
            found.add("lf_line_endings")
        if not raw.endswith(b"\n"):
            found.add("truncated_last_line")
            lines = lines[:-1]
        if not valid_mask(name, lines).all():
            found.add("garbage_line")
        df = table(run / name)
        if (df["utc"].str.extract(r"\.(\d+)Z")[0].str.len() != 6).any():
            found.add("varied_fraction_digits")
        us = df["us"].to_numpy()
        # (frame logs regularly sampled on a run start on the millisecond are exact)
        coarse = (fine_forces and name in ("counters.log", "tacho.log") and len(us) > 0
                  and bool((us % 1000 == 0).all()))
        if coarse:
            # the stamp error of a millisecond clock hides jitter, duplicates and drops
            found.add("millisecond_stamps")
        period = 1_000_000 // LOGS[name][1]
        resid = (us - us[0]) % period
        resid = np.minimum(resid, period - resid)
        if not coarse and np.percentile(resid, 90) > 5:
            # off the grid: stamp errors of regular samples, or exact stamps of irregular
            # samples; the counts tell them apart (adcs.log and wissel.gpslog follow the
            # same switches but their values cannot: they are left undecided)
            if name in ("counters.log", "tacho.log"):
                col = "cor_pulses" if name == "counters.log" else "train_pulses"
                follows = values_follow_stamps(us, df[col].to_numpy(np.int64), period)
                found.add("sampling_jitter" if follows else "time_jitter")
            elif name not in SIGNAL:
                found.add("time_jitter")
        # gaps counted in nominal sample numbers (irregular sampling moves the stamps)
        d = np.diff(grid_position(us, period)) if len(us) else np.array([])
        if name in SIGNAL:
            if coarse:
                continue
            if (np.diff(us) <= 0).any():
                found.add("duplicated_stamps")
            if ((d > 1.5) & (d < 2.5)).any():
                found.add("dropped_samples")
            if ((d > 2.5) & (d * period <= 50_000 + period)).any():
                found.add("short_gaps")
            if name == "adcs.log" and (d * period > 400_000).any():
                found.add("long_gap")
        else:
            frames[name] = df["frame"].to_numpy()
            if (np.diff(frames[name]) != 1).any():
                found.add("dropped_frames")
    for name in ("counters.log", "tacho.log"):
        df = table(run / name)
        for c in df.columns[1:2] if name == "tacho.log" else df.columns[1:3]:
            raw_d = np.diff(df[c].to_numpy(np.int64))
            mod = raw_d % U32
            if ((raw_d < -(2**31)) & (mod < 10_000)).any():
                found.add("counter_wrap")
            if (mod > 1_000_000).any():
                found.add("counter_glitch")
    g = table(run / "wissel.gpslog")
    if (g["fix"] == 0).any():
        found.add("gps_outage")
    if (g["fix"] == 1).any():
        found.add("dgps_fallback")
    if not (run / "run.toml").exists() or (video and not list((run / "1").glob("*.avi"))):
        found.add("missing_optional_files")
    a = table(run / "adcs.log")
    fx, fz = a["fx_V"].to_numpy(), a["fz_V"].to_numpy()
    if (np.abs(fx) >= 9.9999).any():
        found.add("force_saturation")
    med = pd.Series(fx).rolling(5, center=True, min_periods=1).median().to_numpy()
    if (np.abs(fx - med) > 1.5).any():
        found.add("spikes")
    down = fz > 1.2
    if np.median(np.abs(np.diff(fz[down]))) > 0.005:
        found.add("vibration_noise")
    cyc = truth_cycles[truth_cycles["run"].astype(str) == run.name]
    if not cyc["complete"].iloc[0] or not cyc["complete"].iloc[-1]:
        found.add("partial_cycles")
    # f is odd in slip and the programme antisymmetric: over a full cycle at steady
    # speed the mean COF is zero unless the amplifier zero drifted
    st = to_us(cyc["start_utc"])
    sp = to_us(cyc["stop_utc"])
    aus = a["us"].to_numpy()
    fz_n = np.where(fz > 0.5, fz, np.nan)
    steady = (cyc["complete"] & (cyc["wheel_down"] == "full")
              & (cyc["train_speed_kmh"] - cyc["min_train_speed_kmh"] < 0.2)).to_numpy().copy()
    steady[:-1] &= (np.abs(np.diff(cyc["train_speed_kmh"])) < 0.2)
    means = []
    for i in np.nonzero(steady)[0]:
        m = (aus >= st[i]) & (aus < sp[i])
        # saturated stretches and data gaps break the symmetry: skip those cycles
        if (np.abs(fx[m]) < 9.99).all() and np.diff(aus[m]).max() < 100_000:
            means.append(np.nanmean((fx / fz_n)[m]))
    if means and np.nanmax(np.abs(means)) > 0.002:
        found.add("zero_drift")
    tc = table(run / "tacho.log").drop_duplicates("us")
    v = np.gradient(unwrap(tc["train_pulses"]), tc["us"].to_numpy() * 1e-6)
    v_kmh = pd.Series(v / 5000 * np.pi * 0.92 * 3.6).rolling(50, center=True).mean()
    if v_kmh.max() - v_kmh.min() > 5:
        found.add("speed_changes")
    # wheel up between the first and the last cycle while the train runs fast
    ts, te = st[0], sp[-1]
    sel = (a["us"].to_numpy() > ts) & (a["us"].to_numpy() < te)
    if (pd.Series(fz[sel]).rolling(50).median() < 0.3).any():
        found.add("wheel_lifts")
    return found


@pytest.fixture(scope="module")
def clean(tmp_path_factory):
    out = tmp_path_factory.mktemp("clean")
    cfg = one_night(Realities.none(), duration=30.0, runs=2, video=True,
                    frames_per_segment=300, override={"force": {"fx_newton_per_volt": 410.0}})
    return simulate_campaign(out, cfg), cfg


@pytest.fixture(scope="module")
def messy(tmp_path_factory):
    out = tmp_path_factory.mktemp("messy")
    cfg = one_night(Realities.all(), duration=40.0, runs=2, seed=5, video=True,
                    frames_per_segment=120)
    return simulate_campaign(out, cfg), cfg


# ------------------------------------------------------------------ layout
def test_layout_headers_crlf_and_clean_stamps(clean):
    res, cfg = clean
    camp = res.campaign_dir
    assert tomllib.loads((camp / "calibration.toml").read_text()) == CALIBRATION
    night = camp / "2008-10-14_hoekselijn"
    assert tomllib.loads((night / "calibration.toml").read_text()) == {
        "force": {"fx_newton_per_volt": 410.0}}
    runs = run_dirs(camp)
    assert len(runs) == 2 and all(r.parent == night for r in runs)
    for run in runs:
        rt = tomllib.loads((run / "run.toml").read_text())
        assert set(rt) == {"track", "direction", "train_speed_kmh", "delta_v_kmh", "step_s",
                           "normal_force_n"}
        assert rt["track"] == "hoekselijn" and rt["step_s"] == 1.5
        for name, (cols, rate) in LOGS.items():
            header, lines, raw = read_lines(run / name)
            assert header == ("# " + "\t".join(cols)).encode()
            assert raw.count(b"\n") == raw.count(b"\r\n") == len(lines) + 1
            assert valid_mask(name, lines).all()
            us = table(run / name)["us"].to_numpy()
            # clean: strictly regular at the nominal rate, 6 fraction digits
            assert np.all(np.diff(us) == 1_000_000 // rate), name
            assert all(len(ln.split(b"\t")[0]) == 27 for ln in lines)
        first = table(run / "adcs.log")["utc"].iloc[0]
        assert first[11:19].replace(":", "") == run.name  # run dir = HHMMSS of START
        assert sorted(p.name for p in (run / "1").iterdir()) == ["000.avi", "001.avi", "002.avi"]
        assert not (run / "2").exists() and not (run / "3").exists()
    assert not any(p.name.startswith(".") for p in camp.rglob("*"))


def test_clean_run_shows_no_reality(clean):
    res, _ = clean
    cyc = pd.read_csv(res.truth_dir / "cycles.csv", dtype={"run": str})
    for run in run_dirs(res.campaign_dir):
        assert detect(run, cyc, video=True) == set()
    # every complete cycle is valid; the recorder completed the last cycle after STOP
    assert cyc["complete"].all() and cyc["expected_valid"].all()
    assert (cyc["wheel_down"] == "full").all()


def test_refuses_non_empty_campaign(tmp_path):
    (tmp_path / "campaign").mkdir()
    (tmp_path / "campaign" / "x").write_text("x")
    with pytest.raises(SimulatorError, match="not empty"):
        simulate_campaign(tmp_path, one_night(Realities.none()))


def test_config_errors():
    with pytest.raises(SimConfigError, match="Allowed values"):
        Realities.parse("spikes,bogus")
    with pytest.raises(SimConfigError, match="track"):
        NightSpec("2008-10-14_x", "nowhere")
    with pytest.raises(SimConfigError, match="curve classes"):
        SimConfig(nights=(NightSpec("2008-10-14_h", "hoekselijn", classes=("Huge",)),))
    assert Realities.parse("spikes, short_gaps").on() == ["spikes", "short_gaps"]
    assert set(Realities.all().on()) == set(Realities.names()) and not Realities.none().on()


# ------------------------------------------------------------------ physics
def test_counters_reproduce_speeds_and_cof_follows_eq52(tmp_path):
    """Speeds from the three counters (A.5) and COF = Eq. 5.2 at the counters' slip."""
    cfg = one_night(Realities.only("counter_wrap", "speed_changes"), duration=40.0,
                    override={"force": {"fx_newton_per_volt": 410.0}})
    res = simulate_campaign(tmp_path, cfg)
    run = run_dirs(res.campaign_dir)[0]
    cyc = pd.read_csv(res.truth_dir / "cycles.csv", dtype={"run": str})
    c, tc, a = table(run / "counters.log"), table(run / "tacho.log"), table(run / "adcs.log")
    # every 32-bit counter wraps inside the run
    for col, df in (("wheel_pulses", c), ("cor_pulses", c), ("train_pulses", tc)):
        assert (np.diff(df[col].to_numpy(np.int64)) < -(2**31)).sum() == 1, col
    tt = tc["us"].to_numpy() * 1e-6
    ct = c["us"].to_numpy() * 1e-6
    v_train = np.gradient(unwrap(tc["train_pulses"]) / 5000 * np.pi * 0.92, tt)
    v_cor = np.gradient(unwrap(c["cor_pulses"]) / 1800.0, ct)
    v_wheel = np.gradient(unwrap(c["wheel_pulses"]) / 1024 * np.pi * 0.100, ct)
    # odometer = integral of the tacho speed
    odo = tc["distance_m"].to_numpy()
    integ = np.concatenate([[0], np.cumsum(0.5 * (v_train[1:] + v_train[:-1]) * np.diff(tt))])
    assert np.max(np.abs((odo - odo[0]) - integ)) < 1.0
    # speeds at the cycle starts against the truth (smoothed over 0.2 s)
    st = to_us(cyc["start_utc"]) * 1e-6
    sm = lambda v, n: pd.Series(v).rolling(n, center=True, min_periods=1).mean().to_numpy()  # noqa
    for v, tv, n in ((v_train, tt, 20), (v_cor, ct, 40)):
        vk = np.interp(st, tv, sm(v, n)) * 3.6
        ok = (st > tv[0] + 0.2) & (st < tv[-1] - 0.2)
        np.testing.assert_allclose(vk[ok], cyc["train_speed_kmh"][ok], atol=0.3)
    assert cyc["train_speed_kmh"].max() - cyc["min_train_speed_kmh"].min() > 15
    # the wheel speed swings by +-delta_v about the train speed (thesis Fig. 5.20)
    slip = 100 * (sm(v_wheel, 4) - np.interp(ct, tt, sm(v_train, 20))) / np.interp(
        ct, tt, sm(v_train, 20))
    smax = cyc.loc[cyc["complete"], "slip_max_pct"]
    assert abs(np.nanmax(slip) - smax.max()) < 1.5
    assert abs(np.nanmin(slip) + smax.max()) < 2.5
    # COF (night gain 410 N/V, Fz 800 N/V) against Eq. 5.2 of the cycle's parameters
    at = a["us"].to_numpy() * 1e-6
    fz_n = a["fz_V"].to_numpy() * 800.0
    f = a["fx_V"].to_numpy() * 410.0 / np.where(fz_n > 100, fz_n, np.nan)
    s_at = np.interp(at, ct, slip)
    for _, r in cyc[cyc["expected_valid"]].iterrows():
        t0 = to_us([r["start_utc"]])[0] * 1e-6
        m = (at > t0 + 0.3) & (at < t0 + 2.7)  # traction half, away from zero slip
        expect = lognormal_traction(s_at[m], r["fit_a"], r["fit_b"], r["fit_c"])
        assert np.median(np.abs(f[m] - expect)) < 0.01 * r["fit_a"] + 0.002
        # peak COF is a (or f(slip_max) when the maximum lies beyond the swing)
        peak = lognormal_traction(min(np.exp(r["fit_b"]), r["slip_max_pct"]),
                                  r["fit_a"], r["fit_b"], r["fit_c"])
        m = (at > t0 + 0.01) & (at < t0 + 2.99)
        assert abs(f[m].max() - peak) < 0.005 * peak
        assert r["cof_half_slip"] == pytest.approx(
            lognormal_traction(r["slip_max_pct"] / 2, r["fit_a"], r["fit_b"], r["fit_c"]),
            rel=1e-4)


def test_station_stop_lifts_the_wheel(tmp_path):
    cfg = one_night(Realities.only("speed_changes"), duration=100.0)
    res = simulate_campaign(tmp_path, cfg)
    run = run_dirs(res.campaign_dir)[0]
    tc, a = table(run / "tacho.log"), table(run / "adcs.log")
    tt = tc["us"].to_numpy() * 1e-6
    v = pd.Series(np.gradient(unwrap(tc["train_pulses"]) / 5000 * np.pi * 0.92 * 3.6, tt))
    v = v.rolling(30, center=True, min_periods=1).mean().to_numpy()
    assert v.min() < 1.0  # the train stands still
    vz = np.interp(a["us"].to_numpy() * 1e-6, tt, v)
    fz_n = a["fz_V"].to_numpy() * 800.0
    assert np.all(fz_n[vz < 40.0] < 100.0)  # wheel up whenever slower than 40 km/h
    cyc = pd.read_csv(res.truth_dir / "cycles.csv", dtype={"run": str})
    slow = cyc["min_train_speed_kmh"] < 40
    assert slow.any() and (cyc.loc[slow, "wheel_down"] != "full").all()
    assert set(cyc.loc[slow, "expected_reason"]) == {"wheel_lifted"}


def test_slow_order_gives_too_slow_cycles(tmp_path):
    """A long run with speed changes passes a slow order (15 km/h) with the wheel down."""
    res = simulate_campaign(tmp_path, one_night(Realities.only("speed_changes"), duration=420.0))
    cyc = pd.read_csv(res.truth_dir / "cycles.csv", dtype={"run": str}, keep_default_na=False)
    slow = cyc[cyc["expected_reason"] == "too_slow"]
    assert len(slow) >= 3
    assert (slow["wheel_down"] == "full").all() and (slow["min_train_speed_kmh"] < 20).all()
    # ...and the tacho agrees: the train runs below 20 km/h inside those cycles
    tc = table(run_dirs(res.campaign_dir)[0] / "tacho.log")
    tt = tc["us"].to_numpy() * 1e-6
    v = np.gradient(unwrap(tc["train_pulses"]) / 5000 * np.pi * 0.92 * 3.6, tt)
    v = pd.Series(v).rolling(50, center=True, min_periods=1).mean().to_numpy()
    for t0, t1 in zip(to_us(slow["start_utc"]) * 1e-6, to_us(slow["stop_utc"]) * 1e-6,
                      strict=True):
        assert v[(tt >= t0) & (tt <= t1)].min() < 20.5


def test_positions_lie_on_the_dutch_track(clean):
    res, _ = clean
    track = get_track("hoekselijn")
    for run in run_dirs(res.campaign_dir):
        g = table(run / "wissel.gpslog")
        assert (g["fix"] == 2).all()
        x, y = g["rd_x_m"].to_numpy(), g["rd_y_m"].to_numpy()
        assert np.all((x > 0) & (x < 300_000) & (y > 300_000) & (y < 625_000))
        assert np.max(track.distance_to(x, y)) < 3.0
        # Hoekse lijn: between Rotterdam Centraal and Hoek van Holland
        assert np.all((x > 68_000) & (x < 93_000) & (y > 435_000) & (y < 445_000))
    cyc = pd.read_csv(res.truth_dir / "cycles.csv", dtype={"run": str})
    assert cyc["lat"].between(51.85, 52.0).all() and cyc["lon"].between(4.1, 4.5).all()
    # Rotterdam Centraal is at about RD (92 000, 437 700)
    assert np.hypot(*(track.station_rd[0] - [92000, 437700])) < 500


def test_truth_columns_and_reasons(messy):
    res, _ = messy
    cyc = pd.read_csv(res.truth_dir / "cycles.csv", dtype={"run": str}, keep_default_na=False)
    runs = pd.read_csv(res.truth_dir / "runs.csv", dtype={"run": str}, keep_default_na=False)
    assert set(cyc["expected_reason"]) - {""} <= set(REASONS)
    assert (cyc["expected_valid"] == (cyc["expected_reason"] == "")).all()
    # partial_cycles: first and last cycle of every run are incomplete
    for _, g in cyc.groupby("run"):
        assert list(g["cycle_index"]) == list(range(len(g)))
        assert g["expected_reason"].iloc[0] == g["expected_reason"].iloc[-1] == "incomplete"
    assert {"data_gap", "force_saturated", "wheel_lifted"} <= set(cyc["expected_reason"])
    hf = pd.to_numeric(cyc["cof_half_slip"])
    cls = np.where(hf < 0.07, "low", np.where(hf <= 0.15, "medium", "high"))
    assert (cls == cyc["friction_class"]).all()  # thesis Table 5.3 limits
    assert (runs["n_cycles"].sum() == len(cyc))
    assert all(set(r.split(";")) <= set(Realities.names()) for r in runs["realities"])


def test_saturation_and_long_gap_sit_in_their_cycles(messy):
    res, _ = messy
    cyc = pd.read_csv(res.truth_dir / "cycles.csv", dtype={"run": str}, keep_default_na=False)
    for run in run_dirs(res.campaign_dir):
        c = cyc[cyc["run"].astype(str) == run.name]
        a = table(run / "adcs.log")
        us = a["us"].to_numpy()
        sat = us[np.abs(a["fx_V"].to_numpy()) >= 9.9999]
        gi = np.nonzero(np.diff(us) > 400_000)[0]
        assert len(sat) > 20 and len(gi) == 1
        st = to_us(c["start_utc"])
        sp = to_us(c["stop_utc"])
        k_sat = np.nonzero((st <= sat.min()) & (sp >= sat.max()))[0]
        k_gap = np.nonzero((st <= us[gi[0]]) & (sp >= us[gi[0] + 1]))[0]
        assert c["expected_reason"].iloc[k_sat[0]] == "force_saturated"
        assert c["expected_reason"].iloc[k_gap[0]] == "data_gap"
        assert 0.45e6 < us[gi[0] + 1] - us[gi[0]] < 0.55e6


# ------------------------------------------------------------------ realities
@pytest.mark.parametrize("flag", [n for n in Realities.names() if n not in VIDEO_ONLY])
def test_each_reality_switch_changes_exactly_its_own_thing(tmp_path, flag):
    cfg = one_night(Realities.only(flag), duration=28.0, seed=11)
    res = simulate_campaign(tmp_path, cfg)
    cyc = pd.read_csv(res.truth_dir / "cycles.csv", dtype={"run": str})
    run = run_dirs(res.campaign_dir)[0]
    assert detect(run, cyc, video=False) == {flag}
    runs = pd.read_csv(res.truth_dir / "runs.csv", dtype={"run": str}, keep_default_na=False)
    assert runs["realities"].iloc[0] == flag
    # only four realities invalidate cycles, each with its own reason code; the others
    # (short gaps included: the pipeline must interpolate across them) leave all valid
    reasons = set(cyc["expected_reason"].dropna())  # empty reason reads as NaN
    assert reasons == ({INVALIDATING[flag]} if flag in INVALIDATING else set())


def test_all_realities_visible(messy):
    res, _ = messy
    cyc = pd.read_csv(res.truth_dir / "cycles.csv", dtype={"run": str})
    seen = set()
    for run in run_dirs(res.campaign_dir):
        seen |= detect(run, cyc, video=True)
    # zero_drift is checked alone (test above): in a short run with every reality on,
    # speed changes, lifts and saturation leave no steady full cycle to see it in.
    # sampling_jitter shows on whichever of counters/tacho has it unless that one is
    # also the run's millisecond log (run 0 of this seed: tacho, ms on counters).
    assert seen - {"zero_drift"} == set(Realities.names()) - VIDEO_ONLY - {"zero_drift"}


# ------------------------------------------------------------------ video
def _avi_frames(path: Path):
    cap = cv2.VideoCapture(str(path))
    size = (cap.get(cv2.CAP_PROP_FRAME_WIDTH), cap.get(cv2.CAP_PROP_FRAME_HEIGHT))
    nums = []
    while True:
        ok, img = cap.read()
        if not ok:
            break
        assert img.shape == (511, 640, 3)
        nums.append(decode_frame_number(img))
    return size, nums


def test_video_segments_match_frame_log(clean):
    res, cfg = clean
    cyc = pd.read_csv(res.truth_dir / "cycles.csv", dtype={"run": str})
    for run in run_dirs(res.campaign_dir)[:1]:
        fl = table(run / "1.log")
        numbers = fl["frame"].to_numpy()
        got = []
        for seg in sorted((run / "1").glob("*.avi")):
            size, nums = _avi_frames(seg)
            assert size == (640.0, 511.0)
            k = int(seg.stem)
            assert nums == list(numbers[k * 300 : (k + 1) * 300])
            got += nums
        assert got == list(numbers)
        # truth frames = first/last 1.log frame with utc inside [start, stop]
        c = cyc[cyc["run"].astype(str) == run.name]
        for _, r in c.iterrows():
            t0, t1 = to_us([r["start_utc"], r["stop_utc"]])
            inside = numbers[(fl["us"] >= t0) & (fl["us"] <= t1)]
            assert (r["frame1_start"], r["frame1_stop"]) == (inside[0], inside[-1])
            assert len(inside) in (150, 151)  # 6 s at 25 Hz


def test_video_realities(messy):
    res, cfg = messy
    runs = pd.read_csv(res.truth_dir / "runs.csv", dtype={"run": str}, keep_default_na=False)
    assert sorted(runs["run"]) == [r.name for r in run_dirs(res.campaign_dir)]
    for _, row in runs.iterrows():
        run = res.campaign_dir / row["night"] / row["run"]
        numbers = table(run / "1.log")["frame"].to_numpy()
        assert (np.diff(numbers) > 1).any()  # dropped frames
        if "1/*.avi" in row["files_absent"]:
            assert not (run / "1").exists() and (run / "1.log").exists()
            continue
        segs = sorted((run / "1").glob("*.avi"))
        nseg = (len(numbers) + 119) // 120
        missing = row["avi_missing_segment"]
        bad = row["avi_unreadable_segment"]
        assert missing and bad and missing != bad
        assert not (run / missing).exists() and len(segs) == nseg - 1
        for seg in segs:
            k = int(seg.stem)
            if f"1/{seg.name}" == bad:
                assert not cv2.VideoCapture(str(seg)).read()[0]
                continue
            size, nums = _avi_frames(seg)
            assert size == (640.0, 511.0)
            assert nums == list(numbers[k * 120 : (k + 1) * 120])


# ------------------------------------------------------------------ determinism
def _digest(root: Path) -> dict:
    return {str(p.relative_to(root)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(root.rglob("*")) if p.is_file()}


def test_same_seed_gives_byte_identical_campaign(tmp_path):
    cfg = one_night(Realities.all(), duration=20.0, seed=3, video=True, frames_per_segment=200)
    a = simulate_campaign(tmp_path / "a", cfg)
    b = simulate_campaign(tmp_path / "b", cfg)
    da, db = _digest(a.campaign_dir), _digest(b.campaign_dir)
    assert da == db and len(da) > 8
    assert (a.truth_dir / "cycles.csv").read_bytes() == (b.truth_dir / "cycles.csv").read_bytes()
    c = simulate_campaign(tmp_path / "c", one_night(Realities.all(), duration=20.0, seed=4,
                                                    video=True, frames_per_segment=200))
    assert _digest(c.campaign_dir) != da
    # the truth sits beside the campaign, never inside it
    assert not (a.campaign_dir / "truth").exists()
    assert {p.name for p in a.campaign_dir.iterdir()} == {"calibration.toml",
                                                          "2008-10-14_hoekselijn"}


def test_spectral_cameras_write_16_bit_grey(tmp_path):
    """Cameras 2/3 (thesis Table 5.2): 16-bit grey AVIs of 476 x 350 and 320 x 256."""
    cfg = one_night(Realities.none(), duration=12.0, spectral_video=True, frames_per_segment=200)
    res = simulate_campaign(tmp_path, cfg)
    run = run_dirs(res.campaign_dir)[0]
    for cam, (w, h) in ((2, (476, 350)), (3, (320, 256))):
        numbers = table(run / f"{cam}.log")["frame"].to_numpy()
        got = []
        for seg in sorted((run / str(cam)).glob("*.avi")):
            cap = cv2.VideoCapture(str(seg), cv2.CAP_FFMPEG, [cv2.CAP_PROP_CONVERT_RGB, 0])
            while True:
                ok, img = cap.read()
                if not ok:
                    break
                assert img.dtype == np.uint16 and img.shape == (h, w)
                got.append(decode_frame_number(img))
        assert got == list(numbers)


# ------------------------------------------------------------------ recorders (issue 11)
V80 = 80 / 3.6  # m/s
PER_M = {"train_pulses": 5000 / (np.pi * 0.92), "cor_pulses": 1800.0,
         "wheel_pulses": 1024 / (np.pi * 0.100)}
PERIOD = {name: 1_000_000 // rate for name, (_, rate) in LOGS.items()}
STAMP_KEY = {"adcs.log": "adcs", "counters.log": "counters", "tacho.log": "tacho",
             "wissel.gpslog": "gps"}


def read_runs(res) -> pd.DataFrame:
    return pd.read_csv(res.truth_dir / "runs.csv", dtype={"run": str}, keep_default_na=False)


def grid_error(us, t0, period):
    """Stamp minus its nominal time [us], and the grid position.

    The grid of ``period`` lies on the 1 kHz master clock started at ``t0`` (START);
    its phase (a whole number of ms) comes from the stamps.
    """
    x = (us - t0) % period
    phase = np.angle(np.mean(np.exp(2j * np.pi * x / period))) / (2 * np.pi) * period
    phase = 1000 * np.rint(phase / 1000) % period
    pos = np.rint((us - t0 - phase) / period).astype(np.int64)
    return us - t0 - phase - pos * period, pos


def spread_about_line(t_s, counts, per_m, v=V80):
    """Peak-to-peak [pulses] of the cumulative counts minus ``v t per_m``.

    At most 1 (+1e-6 for float ties) when the counts are floor(distance(t) x per_m)
    at the times t.
    """
    return float(np.ptp(unwrap(counts) - v * t_s * per_m))


def wheel_distance(t_s, cyc, runs_row):
    """Measuring-wheel distance [m] at times t_s after START, train at 80 km/h.

    ``v t`` plus the integral of the four-step programme (A.5), restated from the truth.
    """
    step = float(runs_row["step_s"])
    amp = float(runs_row["delta_v_kmh"]) / 3.6
    t0 = to_us([runs_row["start_utc"]])[0]
    starts = (to_us(cyc["start_utc"]) - t0) * 1e-6
    fine = np.arange(0.0, t_s.max() + 0.01, 1e-4)
    dv = np.zeros_like(fine)
    for s in starts:
        u = (fine - s) / step
        tri = np.where(u < 1, u, np.where(u < 2, 2 - u, np.where(u < 3, 2 - u, u - 4)))
        dv += np.where((u >= 0) & (u < 4), tri, 0.0) * amp
    integ = np.concatenate([[0], np.cumsum(0.5 * (dv[1:] + dv[:-1]) * 1e-4)])
    return V80 * t_s + np.interp(t_s, fine, integ)


def test_sampling_jitter_stamps_irregular_values_at_the_stamps(tmp_path):
    """Polling: samples off the regular grid, stamped exactly, counts = floor(rev(t_stamp))."""
    cfg = SimConfig.from_options(seed=3, nights=1, runs_per_night=1, duration_s=16,
                                 realities="sampling_jitter", video=False, step_s=1.0)
    res = simulate_campaign(tmp_path / "sj", cfg)
    run = run_dirs(res.campaign_dir)[0]
    row = read_runs(res).iloc[0]
    cyc = pd.read_csv(res.truth_dir / "cycles.csv", dtype={"run": str})
    t0 = to_us([row["start_utc"]])[0]
    assert row["realities"] == "sampling_jitter" and row["stamps_frames"] == "exact"
    for name, key, cols in (("counters.log", "counters", ("cor_pulses", "wheel_pulses")),
                            ("tacho.log", "tacho", ("train_pulses",)),
                            ("wissel.gpslog", "gps", ()), ("adcs.log", "adcs", ())):
        assert row[f"stamps_{key}"] == "sampling_jitter" and not row[f"ms_{key}"]
        sigma = row[f"jitter_us_{key}"]
        assert sigma == 50.0 if key == "adcs" else 200.0 <= sigma <= 800.0
        df = table(run / name)
        us = df["us"].to_numpy()
        period = PERIOD[name]
        err, pos = grid_error(us, t0, period)
        # irregular: the error about the grid is N(0, sigma), clipped to 0.45 period
        assert np.std(err) == pytest.approx(sigma, rel=0.2), name
        assert np.abs(err).max() <= 0.45 * period + 0.2 * sigma
        assert (np.diff(pos) == 1).all() and (np.diff(us) > 0).all()  # order kept
        t = (us - t0) * 1e-6
        for col in cols:
            c = df[col].to_numpy(np.int64)
            if col == "wheel_pulses":  # rounded amplitude in runs.csv: 0.7 pulse
                assert np.ptp(unwrap(c) - wheel_distance(t, cyc, row) * PER_M[col]) < 2
                continue
            assert spread_about_line(t, c, PER_M[col]) <= 1 + 1e-6, col  # at the stamps
            t_grid = t - err * 1e-6  # the nominal times: counts are far off the line
            assert spread_about_line(t_grid, c, PER_M[col]) > 10, col
        if name == "tacho.log":
            assert np.abs(df["distance_m"].to_numpy() - V80 * t).max() < 0.001
    # cycles of 4 steps of 1.0 s in the truth, and run.toml says so
    assert ((to_us(cyc["stop_utc"]) - to_us(cyc["start_utc"])) == 4_000_000).all()
    assert row["step_s"] == 1.0
    assert tomllib.loads((run / "run.toml").read_text())["step_s"] == 1.0
    # separate generators: the same run without the new reality has the same truth
    # cycles and the same (regular) frame logs
    ref = simulate_campaign(tmp_path / "none", SimConfig.from_options(
        seed=3, nights=1, runs_per_night=1, duration_s=16, realities="none", video=False,
        step_s=1.0))
    assert ((ref.truth_dir / "cycles.csv").read_bytes()
            == (res.truth_dir / "cycles.csv").read_bytes())
    ref_run = run_dirs(ref.campaign_dir)[0]
    assert ref_run.name == run.name
    for name in ("1.log", "2.log", "3.log"):
        assert (ref_run / name).read_bytes() == (run / name).read_bytes()


def test_time_jitter_counts_lie_on_the_regular_grid(tmp_path):
    """Stamp jitter: values of the regular grid times, stamps off by U(-a, a)."""
    res = simulate_campaign(tmp_path, one_night(Realities.only("time_jitter"), duration=12.0))
    run = run_dirs(res.campaign_dir)[0]
    row = read_runs(res).iloc[0]
    t0 = to_us([row["start_utc"]])[0]
    assert row["stamps_frames"] == "stamp_jitter"
    for name, key, col in (("counters.log", "counters", "cor_pulses"),
                           ("tacho.log", "tacho", "train_pulses")):
        assert row[f"stamps_{key}"] == "stamp_jitter"
        df = table(run / name)
        us = df["us"].to_numpy()
        err, _ = grid_error(us, t0, PERIOD[name])
        assert np.abs(err).max() <= row[f"jitter_us_{key}"] + 0.5
        assert 50 <= row[f"jitter_us_{key}"] <= 200
        c = df[col].to_numpy(np.int64)
        t = (us - t0) * 1e-6
        assert spread_about_line(t - err * 1e-6, c, PER_M[col]) <= 1 + 1e-6  # on the grid
        assert spread_about_line(t, c, PER_M[col]) > 3  # not at the stamps


def test_both_jitters_mix_per_log(tmp_path):
    """Both kinds on: one kind per log, counters.log and tacho.log always different."""
    res = simulate_campaign(tmp_path, one_night(
        Realities.only("time_jitter", "sampling_jitter"), duration=12.0, runs=3, seed=8))
    runs = read_runs(res)
    kinds = {"stamp_jitter", "sampling_jitter"}
    for _, row in runs.iterrows():
        run = res.campaign_dir / row["night"] / row["run"]
        assert {row["stamps_counters"], row["stamps_tacho"]} == kinds
        assert {row["stamps_adcs"], row["stamps_gps"]} <= kinds
        assert row["stamps_frames"] == "stamp_jitter"
        assert set(row["realities"].split(";")) == {"time_jitter", "sampling_jitter"}
        for name, key, col in (("counters.log", "counters", "cor_pulses"),
                               ("tacho.log", "tacho", "train_pulses")):
            df = table(run / name)
            follows = values_follow_stamps(df["us"].to_numpy(), df[col].to_numpy(np.int64),
                                           PERIOD[name])
            assert follows == (row[f"stamps_{key}"] == "sampling_jitter"), name


def test_millisecond_stamps_on_the_chosen_logs(tmp_path):
    """The reality stamps one of counters/tacho to the ms; the override chooses any."""
    night = NightSpec("2008-10-14_hoekselijn", "hoekselijn", runs=3,
                      millisecond_logs={0: ("counters.log", "tacho.log"), 1: ()},
                      log_stamps={1: {"counters.log": "sampling_jitter"}})
    cfg = SimConfig(seed=6, nights=(night,), run_duration_s=12.0,
                    realities=Realities.only("millisecond_stamps"), video=False)
    res = simulate_campaign(tmp_path, cfg)
    runs = read_runs(res)
    ms_cols = [f"ms_{k}" for k in ("adcs", "counters", "tacho", "gps")]
    chosen = [set(np.array(["adcs.log", "counters.log", "tacho.log", "wissel.gpslog"])[
        row[ms_cols].to_numpy(bool)]) for _, row in runs.iterrows()]
    assert chosen[0] == {"counters.log", "tacho.log"}  # override: both
    assert chosen[1] == set()  # override: none
    assert chosen[2] in ({"counters.log"}, {"tacho.log"})  # the reality: exactly one
    for (_, row), ms in zip(runs.iterrows(), chosen, strict=True):
        run = res.campaign_dir / row["night"] / row["run"]
        for name in SIGNAL:
            us = table(run / name)["us"].to_numpy()
            if name in ms:
                assert (us % 1000 == 0).all(), (row["run"], name)
            elif ms:  # the run starts on a half millisecond, the other logs follow it
                assert (us % 1000 == 500).all(), (row["run"], name)
            elif row[f"stamps_{STAMP_KEY[name]}"] == "exact":  # no ms log: all regular
                assert (np.diff(us) == PERIOD[name]).all(), (row["run"], name)
            else:
                assert (us % 1000 != 0).mean() > 0.9
        assert ("millisecond_stamps" in row["realities"]) == bool(ms)
    # log_stamps applies to its run only
    assert list(runs["stamps_counters"]) == ["exact", "sampling_jitter", "exact"]
    assert set(runs["stamps_tacho"]) == {"exact"}
    assert runs["realities"].iloc[1] == "sampling_jitter"


@pytest.mark.parametrize("rate", [1000.5, 999.5])
def test_adcs_clock_off_nominal(tmp_path, rate):
    """Sample k of adcs.log at k / rate after START, stamped exactly; other logs unchanged."""
    kw = dict(seed=4, nights=1, runs_per_night=1, duration_s=12, realities="none",
              video=False)
    res = simulate_campaign(tmp_path / "a", SimConfig.from_options(adcs_rate_hz=rate, **kw))
    ref = simulate_campaign(tmp_path / "b", SimConfig.from_options(**kw))
    run, ref_run = run_dirs(res.campaign_dir)[0], run_dirs(ref.campaign_dir)[0]
    row = read_runs(res).iloc[0]
    assert row["adcs_rate_hz"] == rate
    a = table(run / "adcs.log")
    us = a["us"].to_numpy()
    k = np.arange(len(us))
    t0 = to_us([row["start_utc"]])[0]
    assert np.abs(us - t0 - k * 1e6 / rate).max() <= 0.5 + 1e-6
    assert np.median(np.diff(us[::1000])) / 1000 == pytest.approx(1e6 / rate, abs=0.002)
    assert np.median(a["fz_V"]) == pytest.approx(1200 / 800, abs=1e-4)
    for name in ("counters.log", "tacho.log", "wissel.gpslog", "1.log"):
        assert (run / name).read_bytes() == (ref_run / name).read_bytes()
    assert ((res.truth_dir / "cycles.csv").read_bytes()
            == (ref.truth_dir / "cycles.csv").read_bytes())


def test_recorder_settings_in_the_files_and_the_truth(tmp_path):
    """5 Hz GPS, 900 N, 108 km/h and 20 % slip (delta_v 21.6 km/h, no spread)."""
    cfg = SimConfig.from_options(seed=2, nights=1, runs_per_night=1, duration_s=14,
                                 realities="none", video=False, gps_rate_hz=5,
                                 normal_force_n=900, train_speed_kmh=108, slip_max_pct=20)
    assert cfg.delta_v_kmh == pytest.approx(21.6) and cfg.delta_v_spread_kmh == 0
    res = simulate_campaign(tmp_path, cfg)
    run = run_dirs(res.campaign_dir)[0]
    row = read_runs(res).iloc[0]
    assert (row["gps_rate_hz"], row["normal_force_n"], row["train_speed_kmh"]) == (5, 900, 108)
    assert row["delta_v_kmh"] == pytest.approx(21.6)
    rt = tomllib.loads((run / "run.toml").read_text())
    assert (rt["normal_force_n"], rt["train_speed_kmh"], rt["delta_v_kmh"]) == (900, 108, 21.6)
    g = table(run / "wissel.gpslog")["us"].to_numpy()
    assert np.median(np.diff(g)) == 200_000
    a = table(run / "adcs.log")
    assert np.median(a["fz_V"]) * 800 == pytest.approx(900, abs=0.1)
    tc = table(run / "tacho.log")
    v = np.diff(tc["train_pulses"]) / PER_M["train_pulses"] / np.diff(tc["us"] * 1e-6)
    assert np.median(v) * 3.6 == pytest.approx(108, rel=1e-3)
    cyc = pd.read_csv(res.truth_dir / "cycles.csv", dtype={"run": str})
    assert np.allclose(cyc["slip_max_pct"], 20.0, atol=1e-3)
    assert np.allclose(cyc["cof_half_slip"], lognormal_traction(
        10.0, cyc["fit_a"], cyc["fit_b"], cyc["fit_c"]), rtol=1e-4)
    assert ((to_us(cyc["stop_utc"]) - to_us(cyc["start_utc"])) == 6_000_000).all()


def test_per_run_recorder_overrides_apply_to_their_run_only(tmp_path):
    night = NightSpec("2008-10-14_hoekselijn", "hoekselijn", runs=2,
                      run_recorders={1: {"step_s": 2.0, "gps_rate_hz": 5,
                                         "normal_force_n": 900}},
                      log_stamps={1: {"tacho.log": "sampling_jitter"}})
    cfg = SimConfig(seed=1, nights=(night,), run_duration_s=17.0,
                    realities=Realities.none(), video=False)
    assert cfg.recorder_for(night, 0) == cfg.recorder
    res = simulate_campaign(tmp_path, cfg)
    runs = read_runs(res)
    cyc = pd.read_csv(res.truth_dir / "cycles.csv", dtype={"run": str})
    assert list(runs["step_s"]) == [1.5, 2.0] and list(runs["gps_rate_hz"]) == [10, 5]
    assert list(runs["stamps_tacho"]) == ["exact", "sampling_jitter"]
    for (_, row), step, gps, fn in zip(runs.iterrows(), (1.5, 2.0), (100_000, 200_000),
                                       (1200, 900), strict=True):
        run = res.campaign_dir / row["night"] / row["run"]
        c = cyc[cyc["run"] == row["run"]]
        assert ((to_us(c["stop_utc"]) - to_us(c["start_utc"])) == 4 * step * 1e6).all()
        assert np.median(np.diff(table(run / "wissel.gpslog")["us"])) == gps
        assert np.median(table(run / "adcs.log")["fz_V"]) * 800 == pytest.approx(fn, abs=0.1)
        rt = tomllib.loads((run / "run.toml").read_text())
        assert (rt["step_s"], rt["normal_force_n"]) == (step, fn)
        us = table(run / "tacho.log")["us"].to_numpy()
        assert bool((np.diff(us) == 10_000).all()) == (row["stamps_tacho"] == "exact")


@pytest.mark.parametrize("kw, match", [
    ({"step_s": 0.9}, "step_s"),
    ({"step_s": 2.1}, "step_s"),
    ({"train_speed_kmh": 109}, "train_speed_kmh"),
    ({"train_speed_kmh": 20}, "train_speed_kmh"),
    ({"delta_v_kmh": 16.0}, "20 %"),  # 16 + spread 1 at 80 km/h
    ({"slip_max_pct": 21}, "20 %"),
    ({"slip_max_pct": 15, "delta_v_kmh": 12.0}, "not both"),
    ({"delta_v_kmh": 5.0, "delta_v_spread_kmh": 5.0}, "delta_v_spread_kmh"),
    ({"delta_v_kmh": -1.0}, "delta_v_kmh"),
    ({"normal_force_n": 100}, "normal_force_n"),
    ({"adcs_rate_hz": 1001}, "adcs_rate_hz"),
    ({"adcs_rate_hz": 999.4}, "adcs_rate_hz"),
    ({"gps_rate_hz": 3}, "gps_rate_hz"),
    ({"gps_rate_hz": 100}, "gps_rate_hz"),
])
def test_recorder_settings_refused_outside_the_contract(kw, match):
    with pytest.raises(SimConfigError, match=match):
        SimConfig.from_options(nights=1, runs_per_night=1, **kw)


def test_invalid_overrides_refused():
    SimConfig.from_options(delta_v_kmh=16.0, delta_v_spread_kmh=0.0)  # 20 % exactly
    SimConfig.from_options(slip_max_pct=20, train_speed_kmh=108)
    h = ("2008-10-14_h", "hoekselijn")
    with pytest.raises(SimConfigError, match="run index"):
        NightSpec(*h, runs=2, run_recorders={2: {"step_s": 1.0}})
    with pytest.raises(SimConfigError, match="recorder setting"):
        SimConfig(nights=(NightSpec(*h, run_recorders={0: {"speed": 1.0}}),))
    with pytest.raises(SimConfigError, match="run 1: step_s"):
        SimConfig(nights=(NightSpec(*h, run_recorders={1: {"step_s": 3.0}}),))
    with pytest.raises(SimConfigError, match="stamp kind"):
        NightSpec(*h, log_stamps={0: {"tacho.log": "jittery"}})
    with pytest.raises(SimConfigError, match="log name"):
        NightSpec(*h, log_stamps={0: {"1.log": "exact"}})
    with pytest.raises(SimConfigError, match="log name"):
        NightSpec(*h, millisecond_logs={0: ("odometer.log",)})
    with pytest.raises(SimConfigError, match="run index"):
        NightSpec(*h, runs=1, millisecond_logs={1: ("tacho.log",)})
