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
        coarse = fine_forces and len(us) > 0 and bool((us % 1000 == 0).all())
        if coarse:
            # the stamp error of a millisecond clock hides jitter, duplicates and drops
            found.add("millisecond_stamps")
        period = 1_000_000 // LOGS[name][1]
        resid = (us - us[0]) % period
        resid = np.minimum(resid, period - resid)
        if not coarse and np.percentile(resid, 90) > 5:
            found.add("time_jitter")
        d = np.diff(us) / period
        if name in SIGNAL:
            if coarse:
                continue
            if (d < 0.5).any():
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
