"""A foreign TriSpec recorder: raw campaigns written to the format contract by someone else.

Our simulator (``trispec.simulator``) and our pipeline share our assumptions, so their
agreement proves little.  This recorder was written from the contract
(``trispec-format.md``) and the thesis alone, by an engineer who did not read the
pipeline or the simulator, with its own physics: its own friction laws (arctan,
saturating exponential, a peaked law), a 10 kHz physics grid, its own stamp
realities (late clock reads of 0.2-3 ms mean, polling, millisecond and variable-digit
stamps), rates off nominal (adcs 960/1024 Hz, counters 250 Hz, tacho 50 Hz), other
gains, reordered and extra columns, and its own faults.  It writes a ground truth
``truth.csv`` beside each campaign (never inside).  It imports nothing of ``trispec``;
keep it that way (``tests/test_foreign_recorder.py`` runs the pipeline on it).

usage: python tests/foreign_recorder.py OUT_DIR [variant ...]   (default: all)
       writes OUT_DIR/<variant>/campaign/ and OUT_DIR/<variant>/truth.csv
"""
import math
import os
import shutil
import sys

import numpy as np
import pandas as pd

FS = 10000.0
LATE = [0.0008, 0.004]  # late clock read: mean, max delay (s)  # physics grid, Hz
WRAP = 2 ** 32

CAL_DEFAULT = dict(fx=500.0, fy=500.0, fz=1000.0, d_mw=0.100, ppr_mw=1024, r_mw=0.050,
                   d_tw=0.920, ppr_tw=5000, cor_ppm=1800.0)


def cal_toml(c):
    return f"""# written by the foreign recorder
[force]
fx_newton_per_volt = {c['fx']}
fy_newton_per_volt = {c['fy']}
fz_newton_per_volt = {c['fz']}
[measuring_wheel]
diameter_m = {c['d_mw']}
encoder_pulses_per_rev = {c['ppr_mw']}
profile_radius_m = {c['r_mw']}
[train_wheel]
diameter_m = {c['d_tw']}
encoder_pulses_per_rev = {c['ppr_tw']}
[cor_sensor]
pulses_per_m = {c['cor_ppm']}
[rail]
profile_radius_m = 0.300
[material]
youngs_modulus_pa = 2.1e11
poisson_ratio = 0.3
"""


# ---------------------------------------------------------------- friction laws (odd in S)
def law(kind, mu, s0, S):
    S = np.asarray(S, float)
    a = np.abs(S)
    if kind == "atan":
        f = mu * (2 / np.pi) * np.arctan(a / s0)
    elif kind == "exp":
        f = mu * (1 - np.exp(-a / s0))
    elif kind == "peak":  # peak mu at s0, falling afterwards
        f = mu * (a / s0) * np.exp(1 - a / s0)
    else:
        raise ValueError(kind)
    return np.sign(S) * f


def fclass(c):
    return "low" if c < 0.07 else ("medium" if c <= 0.15 else "high")


# ---------------------------------------------------------------- time stamps
def fmt_stamps(epoch_us, digits):
    """epoch_us int64 microseconds -> list of strings. digits: 6, 3 or 'var'."""
    epoch_us = np.asarray(epoch_us, np.int64)
    if digits == 6:
        s = np.datetime_as_string(epoch_us.astype("datetime64[us]"), unit="us")
        return [x + "Z" for x in s]
    if digits == 3:  # logger truncates to the millisecond
        s = np.datetime_as_string((epoch_us // 1000).astype("datetime64[ms]"), unit="ms")
        return [x + "Z" for x in s]
    if digits == "var":  # trailing zeros dropped, at least one digit
        s = np.datetime_as_string(epoch_us.astype("datetime64[us]"), unit="us")
        out = []
        for x in s:
            a, b = x.split(".")
            b = b.rstrip("0") or "0"
            out.append(a + "." + b + "Z")
        return out
    raise ValueError(digits)


# ---------------------------------------------------------------- one run
class Run:
    def __init__(self, night, run, t0, T, speed, cycles, down, **kw):
        """speed: list of (t, v_kmh) knots (linear); cycles: list of dicts
        {t, step, smax, mu, s0, law}; down: list of (t_on, t_off) wheel-down intervals."""
        self.night, self.run, self.t0, self.T = night, run, pd.Timestamp(t0), T
        self.speed, self.cycles, self.down = speed, cycles, down
        self.kw = kw

    def opt(self, k, d):
        return self.kw.get(k, d)


def simulate(R, cal, rng):
    T = R.T
    pre = 30.0  # simulate before the recording start, for runs that start mid-cycle
    n = int((T + pre) * FS) + 1
    t = np.arange(n) / FS - pre
    kn = np.array(R.speed, float)
    v = np.interp(t, kn[:, 0], kn[:, 1]) / 3.6
    S = np.zeros(n)
    cid = -np.ones(n, int)
    for i, c in enumerate(R.cycles):
        st, sm = c["step"], c["smax"]
        kt = c["t"] + st * np.arange(5)
        ks = [0, sm, 0, -sm, 0]
        m = (t >= kt[0]) & (t < kt[4])
        S[m] = np.interp(t[m], kt, ks)
        cid[m] = i
    f = np.zeros(n)
    for i, c in enumerate(R.cycles):
        m = cid == i
        f[m] = law(c.get("law", "atan"), c["mu"], c["s0"], S[m])
    # normal force: smooth 0.2 s lowering / lifting ramps
    fz0 = R.opt("fz0", 1200.0)
    fz = np.zeros(n)
    for a, b in R.down:
        up = np.clip((t - a) / 0.2, 0, 1)
        dn = np.clip((b - t) / 0.2, 0, 1)
        fz = np.maximum(fz, np.minimum(up, dn))
    fz = fz * fz0 * (1 + 0.02 * np.sin(2 * np.pi * 0.3 * t))
    fx = f * fz
    vw = v * (1 + S / 100.0)
    # distances relative to recording start t=0
    dtr = np.concatenate([[0], np.cumsum((v[1:] + v[:-1]) / 2 / FS)])
    dwh = np.concatenate([[0], np.cumsum((vw[1:] + vw[:-1]) / 2 / FS)])
    i0 = int(pre * FS)
    dtr -= dtr[i0]
    dwh -= dwh[i0]
    return dict(t=t, v=v, S=S, f=f, fz=fz, fx=fx, dtr=dtr, dwh=dwh, cid=cid)


def sample_times(rate, T, mode, rng, phase=None):
    """returns (true_t, stamp_t) in s since recording start"""
    if phase is None:
        phase = rng.uniform(0, 1 / rate)
    if mode in ("regular", "late", "late10", "late02"):
        tt = phase + np.arange(int((T - phase) * rate)) / rate
    elif mode == "poll":  # irregular polling, exact stamps
        dt = rng.uniform(0.4, 1.6, int(T * rate * 1.3) + 10) / rate
        tt = phase + np.concatenate([[0], np.cumsum(dt)])
        tt = tt[tt < T]
    else:
        raise ValueError(mode)
    st = tt.copy()
    if mode == "late":  # clock read late: stamp = true + positive random delay
        st = tt + np.minimum(rng.exponential(LATE[0], tt.size), LATE[1])
    if mode == "late02":  # mild: mean 0.2 ms, at most 1 ms late
        st = tt + np.minimum(rng.exponential(0.0002, tt.size), 0.001)
    if mode == "late10":  # a slow logger: mean 3 ms, up to 10 ms late (stamps may go backwards)
        st = tt + np.minimum(rng.exponential(0.003, tt.size), 0.010)
    return tt, st


def write_log(path, header, stamps_s, cols, R, digits, eol, header_on, faults=None,
              rng=None, t0us=None):
    logname = os.path.basename(path)
    digits = R.opt("digits_by_log", {}).get(logname, digits)
    header_on = R.opt("header_by_log", {}).get(logname, header_on)
    us = t0us + np.round(np.asarray(stamps_s) * 1e6).astype(np.int64)
    ss = fmt_stamps(us, digits)
    lines = [s + "\t" + "\t".join(c[i] for c in cols) for i, s in enumerate(ss)]
    faults = faults or {}
    if "dup" in faults:  # duplicated lines (identical) and equal stamps on next sample
        for k in sorted(faults["dup"], reverse=True):
            lines.insert(k + 1, lines[k])
    if "samestamp" in faults:
        for k in faults["samestamp"]:
            a = lines[k].split("\t")[0]
            b = lines[k + 1].split("\t")
            b[0] = a
            lines[k + 1] = "\t".join(b)
    if "garbage" in faults:
        lines.insert(faults["garbage"], "\x1a\x00#@!garbage 12,5;;;\t\txx")
    txt = ""
    if header_on:
        txt += "# " + "\t".join(header) + eol
    txt += eol.join(lines) + eol
    if faults.get("truncate"):
        txt = txt[: -len(eol) - 9]  # cut the last line mid-field, no EOL
    if R.opt("trailing_blank", False):
        txt += eol + eol
    with open(path, "w", newline="") as fh:
        fh.write(txt)


def fmtf(x, nd):
    return [f"{a:.{nd}f}" for a in x]


def record(R, camp_dir, calibration, rng):
    cal = dict(calibration)
    cal.update(R.opt("cal_override", {}))
    sim = simulate(R, cal, rng)
    t, T = sim["t"], R.T
    rd = os.path.join(camp_dir, R.night, R.run)
    os.makedirs(rd, exist_ok=True)
    t0us = int(R.t0.value // 1000)
    digits = R.opt("digits", 6)
    eol = R.opt("eol", "\r\n")
    hdr = R.opt("header", True)
    rates = dict(adcs=1000.0, counters=200.0, tacho=100.0, gps=10.0, frames=25.0)
    rates.update(R.opt("rates", {}))
    modes = dict(adcs="regular", counters="regular", tacho="regular")
    modes.update(R.opt("modes", {}))
    faults = R.opt("faults", {})
    missing = R.opt("missing", [])

    def at(x, tt):
        return np.interp(tt, t, x)

    # ---------------- adcs
    tt, st = sample_times(rates["adcs"], T, modes["adcs"], rng)
    fzN = at(sim["fz"], tt)
    fxN = at(sim["fx"], tt)
    noise = R.opt("force_noise_N", 4.0)
    drift = R.opt("fx_drift_V", 0.0) * tt / T
    vib = R.opt("vib_N", 0.0) * np.sin(2 * np.pi * R.opt("vib_hz", 37.0) * tt + 1.0)
    fxv = (fxN + vib + rng.normal(0, noise, tt.size)) / cal["fx"] + drift
    fyv = (rng.normal(0, noise, tt.size) + 0.05 * fzN) / cal["fy"]
    fzv = (fzN + rng.normal(0, noise, tt.size)) / cal["fz"] + 0.002
    if R.opt("spikes_per_s", 0):
        k = rng.uniform(size=tt.size) < R.opt("spikes_per_s", 0) / rates["adcs"]
        fxv[k] += rng.choice([-1, 1], k.sum()) * R.opt("spike_N", 1500.0) / cal["fx"]
        k2 = rng.uniform(size=tt.size) < R.opt("spikes_per_s", 0) / rates["adcs"]
        fzv[k2] += rng.choice([-1, 1], k2.sum()) * R.opt("spike_N", 1500.0) / cal["fz"]
    keep = np.ones(tt.size, bool)
    for (a, b) in faults.get("adcs_gaps", []):
        keep &= ~((tt >= a) & (tt < b))
    if faults.get("adcs_drop"):
        keep &= rng.uniform(size=tt.size) > faults["adcs_drop"]
    tt, st, fxv, fyv, fzv = tt[keep], st[keep], fxv[keep], fyv[keep], fzv[keep]
    order = R.opt("adcs_order", ["fx_V", "fy_V", "fz_V"])
    colmap = {"fx_V": fmtf(fxv, 5), "fy_V": fmtf(fyv, 5), "fz_V": fmtf(fzv, 5),
              "temp_C": fmtf(21.5 + 0 * fxv, 1)}
    af = {k: faults[k] for k in ("truncate",) if k in faults}
    if "adcs_dup" in faults:
        af["dup"] = faults["adcs_dup"]
    if "adcs_samestamp" in faults:
        af["samestamp"] = faults["adcs_samestamp"]
    write_log(os.path.join(rd, "adcs.log"), ["utc"] + order, st, [colmap[c] for c in order],
              R, digits, eol, hdr, af, rng, t0us)

    # ---------------- counters
    tt, st = sample_times(rates["counters"], T, modes["counters"], rng)
    keep = np.ones(tt.size, bool)
    for (a, b) in faults.get("counters_gaps", []):
        keep &= ~((tt >= a) & (tt < b))
    tt, st = tt[keep], st[keep]
    ppm_w = cal["ppr_mw"] / (math.pi * cal["d_mw"])
    off_w, off_c = R.opt("off_w", int(rng.integers(0, WRAP))), int(rng.integers(0, WRAP))
    wp = (np.floor(at(sim["dwh"], tt) * ppm_w).astype(np.int64) + off_w) % WRAP
    cp = (np.floor(at(sim["dtr"], tt) * cal["cor_ppm"]).astype(np.int64) + off_c) % WRAP
    if "counter_glitch" in faults:
        k = faults["counter_glitch"]
        wp[k] = 3141592653
    if "cor_glitch" in faults:
        cp[faults["cor_glitch"]] = 12345
    cf = {}
    if "counters_garbage" in faults:
        cf["garbage"] = faults["counters_garbage"]
    if "counters_dup" in faults:
        cf["dup"] = faults["counters_dup"]
    write_log(os.path.join(rd, "counters.log"), ["utc", "wheel_pulses", "cor_pulses"], st,
              [[str(x) for x in wp], [str(x) for x in cp]], R, digits, eol, hdr, cf, rng, t0us)

    # ---------------- tacho
    if "tacho" not in missing:
        tt, st = sample_times(rates["tacho"], T, modes["tacho"], rng)
        keep = np.ones(tt.size, bool)
        for (a, b) in faults.get("tacho_gaps", []):
            keep &= ~((tt >= a) & (tt < b))
        tt, st = tt[keep], st[keep]
        ppm_t = cal["ppr_tw"] / (math.pi * cal["d_tw"])
        off_t = int(rng.integers(0, WRAP))
        tp = (np.floor(at(sim["dtr"], tt) * ppm_t).astype(np.int64) + off_t) % WRAP
        dm = at(sim["dtr"], tt)
        if "tacho_glitch" in faults:
            tp[faults["tacho_glitch"]] = 7
        write_log(os.path.join(rd, "tacho.log"), ["utc", "train_pulses", "distance_m"], st,
                  [[str(x) for x in tp], fmtf(dm, 2)], R, digits, eol, hdr, {}, rng, t0us)

    # ---------------- GPS
    if "gps" not in missing:
        tt, st = sample_times(rates["gps"], T, "regular", rng)
        d = at(sim["dtr"], tt)
        x0, y0, th = R.opt("rd0", (155000.0, 463000.0, 0.6))
        # gentle curve: heading changes 1 mrad per metre... keep it mild
        head = th + d / 3000.0
        x = x0 + np.cumsum(np.concatenate([[0], np.diff(d) * np.cos(head[1:])]))
        y = y0 + np.cumsum(np.concatenate([[0], np.diff(d) * np.sin(head[1:])]))
        fix = np.where(rng.uniform(size=tt.size) < 0.1, 1, 2)
        sw = np.zeros(tt.size, int)
        sw[(tt > T * 0.3) & (tt < T * 0.3 + 1.5)] = 1
        xs, ys = fmtf(x, 2), fmtf(y, 2)
        for (a, b) in faults.get("gps_nofix", []):
            for i in np.nonzero((tt >= a) & (tt < b))[0]:
                xs[i], ys[i], fix[i] = "", "", 0
        write_log(os.path.join(rd, "wissel.gpslog"), ["utc", "rd_x_m", "rd_y_m", "fix", "switch"],
                  st, [xs, ys, [str(a) for a in fix], [str(a) for a in sw]], R, digits, eol, hdr,
                  {}, rng, t0us)

    # ---------------- frame logs
    for cam in ("1", "2", "3"):
        if cam in missing:
            continue
        tt, st = sample_times(rates["frames"], T, "regular", rng)
        write_log(os.path.join(rd, f"{cam}.log"), ["utc", "frame"], st,
                  [[str(i) for i in range(tt.size)]], R, digits, eol, hdr, {}, rng, t0us)

    if R.opt("run_toml", None):
        with open(os.path.join(rd, "run.toml"), "w") as fh:
            fh.write(R.opt("run_toml", ""))

    # ---------------- truth
    rows = []
    for i, c in enumerate(R.cycles):
        ts = c["t"]
        te = ts + 4 * c["step"]
        lw = c.get("law", "atan")
        half = float(law(lw, c["mu"], c["s0"], c["smax"] / 2))
        inside = ts >= 0 and te <= T
        m = (t >= ts) & (t < te)
        down = bool(np.all(sim["fz"][m] > 0.5 * R.opt("fz0", 1200.0))) if m.any() else False
        moving = bool(np.all(sim["v"][m] > 1.0)) if m.any() else False
        valid = inside and down and moving
        why = "" if valid else ("cut by run start/end" if not inside else
                                ("wheel lifted" if not down else "train stopped"))
        rows.append(dict(night=R.night, run=R.run, idx=i + 1,
                         start_utc=(R.t0 + pd.Timedelta(seconds=ts)).isoformat(),
                         t_rel=ts, step_s=c["step"], smax=c["smax"], mu=c["mu"], s0=c["s0"],
                         law=lw, cof_half=half, friction_class=fclass(half),
                         speed_kmh=float(np.interp(ts, np.array(R.speed)[:, 0],
                                                   np.array(R.speed)[:, 1])),
                         valid=valid, why=why))
    return rows


# ---------------------------------------------------------------- variants
MUS = [(0.05, "low"), (0.15, "medium"), (0.35, "high")]


def cycles_seq(rng, t_first, n, step=1.5, smax=10.0, pause=0.0, s0=None, lawk="atan", mus=None):
    cs = []
    t = t_first
    for i in range(n):
        mu = (mus or [m for m, _ in MUS])[i % len(mus or MUS)]
        mu = mu * rng.uniform(0.93, 1.07)
        cs.append(dict(t=t, step=step, smax=smax, mu=mu,
                       s0=s0 if s0 else smax * rng.uniform(0.15, 0.3), law=lawk))
        t += 4 * step + (pause if np.isscalar(pause) else pause[i % len(pause)])
    return cs


def const(v, T):
    return [(-100, v), (T + 100, v)]


def std_run(rng, night, run, t0, T=80.0, v=80.0, n=None, step=1.5, smax=10.0, pause=0.0,
            first=3.0, **kw):
    if n is None:
        n = int((T - first - 3.0) // (4 * step + pause))
    cs = cycles_seq(rng, first, n, step, smax, pause)
    te = cs[-1]["t"] + 4 * step
    return Run(night, run, t0, T, const(v, T), cs, [(first - 1.0, te + 1.0)], **kw)


def variants(rng):
    V = {}
    N1 = "2026-03-02_foreignline"
    V["v01_plain"] = [
        std_run(rng, N1, "220001", "2026-03-02T22:00:01.250Z", T=80, v=80, pause=0.0,
                off_w=WRAP - 2_000_000),
        std_run(rng, N1, "221500", "2026-03-02T22:15:00.500Z", T=80, v=80, pause=2.0),
    ]
    V["v02_noheader_ms"] = [
        std_run(rng, N1, "230000", "2026-03-02T23:00:00.000Z", T=80, v=80, pause=1.0,
                header=False, eol="\n", digits=3)]
    V["v03_vardigits"] = [
        std_run(rng, N1, "231000", "2026-03-02T23:10:00.000Z", T=80, v=80, pause=1.0,
                digits="var")]
    V["v04_rates"] = [
        std_run(rng, N1, "232000", "2026-03-02T23:20:00.000Z", T=70, v=80, pause=1.0,
                rates=dict(adcs=1024.0, counters=250.0, tacho=50.0)),
        std_run(rng, N1, "233000", "2026-03-02T23:30:00.000Z", T=70, v=80, pause=1.0,
                rates=dict(adcs=960.0, counters=250.0, tacho=50.0)),
    ]
    V["v05_jitter"] = [
        std_run(rng, N1, "234000", "2026-03-02T23:40:00.000Z", T=80, v=80, pause=1.0,
                modes=dict(adcs="late", counters="poll", tacho="regular")),
        std_run(rng, N1, "234500", "2026-03-02T23:45:00.000Z", T=70, v=80, pause=1.0,
                modes=dict(adcs="regular", counters="regular", tacho="poll")),
    ]
    # v06: settings
    runs = [
        std_run(rng, N1, "010000", "2026-03-03T01:00:00Z", T=70, v=40, step=1.0, smax=3.0,
                pause=0.5),
        std_run(rng, N1, "011000", "2026-03-03T01:10:00Z", T=90, v=108, step=2.0, smax=20.0,
                pause=1.0),
    ]
    # station stop: 70 km/h, brake at 0.6 m/s2 to stop at ~55 s, stand 10 s, accelerate
    v0 = 70.0
    tb, dec = 30.0, 0.6
    tstop = tb + v0 / 3.6 / dec
    tgo = tstop + 8.0
    tacc = tgo + v0 / 3.6 / 0.6
    sp = [(-100, v0), (tb, v0), (tstop, 0.0), (tgo, 0.0), (tacc, v0), (300, v0)]
    cs = cycles_seq(rng, 3.0, 6, 1.5, 10.0, 0.5)  # 3 .. 57: last ones while braking
    cs = [c for c in cs if c["t"] + 6 < tstop - 4]
    cs2 = cycles_seq(rng, tgo + 8.0, 30, 1.5, 10.0, 0.5)
    T6 = 120.0
    cs2 = [c for c in cs2 if c["t"] + 6 < T6 - 2]
    runs.append(Run(N1, "012000", "2026-03-03T01:20:00Z", T6, sp, cs + cs2,
                    [(2.0, cs[-1]["t"] + 7), (cs2[0]["t"] - 1, cs2[-1]["t"] + 7)]))
    V["v06_settings"] = runs
    # v07: lifts and cut runs
    cs = cycles_seq(rng, 3.0, 11, 1.5, 10.0, 0.5)
    T7 = 80.0
    # lift 0.5 s in cycle 3 (traction side), 2 s in cycle 7 (braking side)
    c3, c7 = cs[2], cs[6]
    down = [(2.0, c3["t"] + 2.0), (c3["t"] + 2.5, c7["t"] + 4.0), (c7["t"] + 6.0, cs[-1]["t"] + 7)]
    runs = [Run(N1, "020000", "2026-03-03T02:00:00Z", T7, const(80, T7), cs, down)]
    cs = cycles_seq(rng, -2.5, 12, 1.5, 10.0, 0.0)  # starts mid-cycle
    T7b = cs[-1]["t"] + 3.7  # ends mid-cycle (in the braking half)
    runs.append(Run(N1, "021000", "2026-03-03T02:10:00Z", T7b, const(80, T7b), cs,
                    [(-10, T7b + 10)]))
    V["v07_lift_cut"] = runs
    # v08: faults
    R = std_run(rng, N1, "030000", "2026-03-03T03:00:00Z", T=90, v=80, pause=1.0,
                faults=dict(adcs_gaps=[(12.3, 12.45), (31.0, 31.2), (50.05, 50.10)],
                            adcs_drop=0.01, adcs_dup=[5000, 40000, 60000],
                            adcs_samestamp=[20000, 70000], counter_glitch=4321,
                            counters_garbage=9000, counters_dup=[3000],
                            gps_nofix=[(40.0, 60.0)], truncate=True))
    V["v08_faults"] = [R]
    # v09: missing files
    V["v09_missing"] = [
        std_run(rng, N1, "040000", "2026-03-03T04:00:00Z", T=60, v=80, pause=1.0, missing=["3"]),
        std_run(rng, N1, "041000", "2026-03-03T04:10:00Z", T=60, v=80, pause=1.0,
                missing=["gps"]),
        std_run(rng, N1, "042000", "2026-03-03T04:20:00Z", T=60, v=80, pause=1.0,
                missing=["tacho"]),
        std_run(rng, N1, "043000", "2026-03-03T04:30:00Z", T=60, v=80, pause=1.0,
                missing=["2", "3"]),
    ]
    # v10: other manufacturer's choices
    runs = [
        std_run(rng, N1, "050000", "2026-03-03T05:00:00Z", T=60, v=80, pause=1.0,
                adcs_order=["fz_V", "fx_V", "fy_V"]),
        std_run(rng, N1, "051000", "2026-03-03T05:10:00Z", T=60, v=80, pause=1.0,
                fz0=500.0, force_noise_N=2.0,
                run_toml='track = "X"\ndirection = "up"\ntrain_speed_kmh = 140\n'
                         'delta_v_kmh = 2.0\nstep_s = 3.0\nnormal_force_n = 2000\n'),
    ]
    # pause with wheel lowered at zero slip (3 s), peaked law, Fx zero drift, vibration
    cs = cycles_seq(rng, 3.0, 6, 1.5, 10.0, 3.0, lawk="peak")
    for c in cs:
        c["s0"] = 2.5
    runs.append(Run(N1, "052000", "2026-03-03T05:20:00Z", 60, const(80, 60), cs,
                    [(2.0, cs[-1]["t"] + 7)], fx_drift_V=0.03, vib_N=30.0))
    V["v10_other"] = runs
    # separate night with calibration override (worn wheel, other encoder)
    N2 = "2026-03-04_override"
    V["v10_other"].append(
        std_run(rng, N2, "010000", "2026-03-04T01:00:00Z", T=60, v=80, pause=1.0,
                cal_override=dict(d_mw=0.0955, ppr_mw=2048, fx=-500.0)))
    # v11: low speeds (where is the limit?) and very fast ramps
    V["v11_speeds"] = [
        std_run(rng, N1, f"06{k:02d}00", f"2026-03-03T06:{k:02d}:00Z", T=45, v=v, pause=1.0)
        for k, v in enumerate([10.0, 15.0, 20.0, 25.0, 30.0])] + [
        std_run(rng, N1, "061000", "2026-03-03T06:10:00Z", T=60, v=108, step=1.0, smax=20.0),
        std_run(rng, N1, "061100", "2026-03-03T06:11:00Z", T=60, v=80, step=1.0, smax=1.5,
                pause=0.5),
        std_run(rng, N1, "061200", "2026-03-03T06:12:00Z", T=60, v=5.0, step=2.0, smax=10.0,
                pause=0.5)]
    # v12: heavy vibration noise and spikes
    V["v12_noise"] = [
        std_run(rng, N1, "070000", "2026-03-03T07:00:00Z", T=80, v=80, pause=1.0,
                vib_N=150.0, force_noise_N=40.0, spikes_per_s=2.0, spike_N=2000.0),
        std_run(rng, N1, "071000", "2026-03-03T07:10:00Z", T=80, v=80, pause=1.0,
                vib_N=60.0, force_noise_N=15.0, spikes_per_s=0.5, spike_N=800.0,
                fx_drift_V=0.1)]
    # v13: harder timing faults
    V["v13_timing"] = [
        std_run(rng, N1, "080000", "2026-03-03T08:00:00Z", T=70, v=80, pause=1.0,
                modes=dict(adcs="late10", counters="poll", tacho="poll"),
                digits_by_log={"counters.log": 3}),
        std_run(rng, N1, "081000", "2026-03-03T08:10:00Z", T=70, v=80, pause=1.0,
                faults=dict(counters_gaps=[(12.0, 12.1), (20.2, 20.5)],
                            tacho_gaps=[(33.0, 33.3)], tacho_glitch=2000, cor_glitch=5000,
                            gps_nofix=[(0.0, 30.0)])),
        std_run(rng, N1, "082000", "2026-03-03T08:20:00Z", T=60, v=80, pause=1.0,
                faults=dict(gps_nofix=[(0.0, 1000.0)])),
    ]
    # v15: isolate the v13/080000 failure
    V["v15_isolate"] = [
        std_run(rng, N1, "100000", "2026-03-03T10:00:00Z", T=60, v=80, pause=1.0,
                modes=dict(counters="poll"), digits_by_log={"counters.log": 3}),
        std_run(rng, N1, "101000", "2026-03-03T10:10:00Z", T=60, v=80, pause=1.0,
                modes=dict(adcs="late10")),
        std_run(rng, N1, "102000", "2026-03-03T10:20:00Z", T=60, v=80, pause=1.0,
                modes=dict(adcs="late10", counters="poll", tacho="poll")),
        std_run(rng, N1, "103000", "2026-03-03T10:30:00Z", T=60, v=80, pause=1.0,
                modes=dict(counters="poll", tacho="poll"), digits=3),
    ]
    # v16: isolate the v12 bias
    V["v16_noise_isolate"] = [
        std_run(rng, N1, "110000", "2026-03-03T11:00:00Z", T=60, v=80, pause=1.0, vib_N=150.0),
        std_run(rng, N1, "111000", "2026-03-03T11:10:00Z", T=60, v=80, pause=1.0,
                spikes_per_s=2.0, spike_N=2000.0),
        std_run(rng, N1, "112000", "2026-03-03T11:20:00Z", T=60, v=80, pause=1.0,
                force_noise_N=40.0),
        std_run(rng, N1, "113000", "2026-03-03T11:30:00Z", T=60, v=80, pause=1.0,
                force_noise_N=80.0),
    ]
    V["v17_vib"] = [
        std_run(rng, N1, "120000", "2026-03-03T12:00:00Z", T=45, v=80, pause=1.0, vib_N=75.0),
        std_run(rng, N1, "121000", "2026-03-03T12:10:00Z", T=45, v=80, pause=1.0, vib_N=300.0),
        std_run(rng, N1, "122000", "2026-03-03T12:20:00Z", T=45, v=80, pause=1.0, vib_N=150.0,
                vib_hz=23.0),
        std_run(rng, N1, "123000", "2026-03-03T12:30:00Z", T=45, v=80, pause=1.0, vib_N=150.0,
                vib_hz=80.0),
    ]
    V["v18_counter_late"] = [
        std_run(rng, N1, "130000", "2026-03-03T13:00:00Z", T=50, v=80, pause=1.0,
                modes=dict(counters="late", tacho="late")),
        std_run(rng, N1, "131000", "2026-03-03T13:10:00Z", T=50, v=80, pause=1.0,
                modes=dict(counters="late10")),
    ]
    V["v19_counter_late_mild"] = [
        std_run(rng, N1, "140000", "2026-03-03T14:00:00Z", T=50, v=80, pause=1.0,
                modes=dict(counters="late02")),
        std_run(rng, N1, "141000", "2026-03-03T14:10:00Z", T=50, v=80, pause=1.0,
                modes=dict(tacho="late")),
    ]
    # v14: format extras and wheel handling
    runs = [std_run(rng, N1, "090000", "2026-03-03T09:00:00Z", T=60, v=80, pause=1.0,
                    adcs_order=["fx_V", "fy_V", "fz_V", "temp_C"], trailing_blank=True,
                    header_by_log={"tacho.log": False, "1.log": False})]
    cs = cycles_seq(rng, 3.0, 7, 1.5, 10.0, 2.0)
    # wheel lifted in every pause (2 s at zero slip), but lowered LATE for cycle 4 (0.7 s
    # into the rise) and lifted EARLY for cycle 6 (0.6 s before the end)
    down = []
    for i, c in enumerate(cs):
        a, b = c["t"] - 0.6, c["t"] + 6.3
        if i == 3:
            a = c["t"] + 0.7
        if i == 5:
            b = c["t"] + 5.4
        down.append((a, b))
    runs.append(Run(N1, "091000", "2026-03-03T09:10:00Z", 70, const(80, 70), cs, down))
    V["v14_misc"] = runs
    return V


def main(root, names=()):
    """Write the variants ``names`` (all when empty) under ``root``; return their paths."""
    rng = np.random.default_rng(20261216)
    V = variants(rng)
    written = {}
    for name, runs in V.items():
        if names and name not in names:
            continue
        base = os.path.join(root, name)
        camp = os.path.join(base, "campaign")
        shutil.rmtree(camp, ignore_errors=True)
        os.makedirs(camp)
        with open(os.path.join(camp, "calibration.toml"), "w", newline="") as fh:
            fh.write(cal_toml(CAL_DEFAULT).replace("\n", "\r\n"))
        rows = []
        nights_over = {}
        for R in runs:
            ov = R.opt("cal_override", None)
            if ov:
                nights_over[R.night] = ov
            rows += record(R, camp, CAL_DEFAULT, np.random.default_rng(rng.integers(1 << 31)))
        for night, ov in nights_over.items():
            keys = {"d_mw": ("measuring_wheel", "diameter_m"),
                    "ppr_mw": ("measuring_wheel", "encoder_pulses_per_rev"),
                    "fx": ("force", "fx_newton_per_volt")}
            secs = {}
            for k, val in ov.items():
                s, key = keys[k]
                secs.setdefault(s, []).append(f"{key} = {val}")
            txt = "".join(f"[{s}]\n" + "\n".join(v) + "\n" for s, v in secs.items())
            with open(os.path.join(camp, night, "calibration.toml"), "w") as fh:
                fh.write(txt)
        pd.DataFrame(rows).to_csv(os.path.join(base, "truth.csv"), index=False)
        written[name] = base
    return written


if __name__ == "__main__":
    for name, path in main(sys.argv[1], sys.argv[2:]).items():
        print(name, path)
