#!/usr/bin/env python
"""Independent TriSpec recorder (foreign3), kept as a test (tests/test_foreign_recorder3.py).

Written from /work/shared/trispec-format.md and the thesis only.  Writes one raw
campaign per variant into <root>/<variant>/campaign and its ground truth into
<root>/<variant>/truth (never inside the campaign).

Physics: true time on a 10 kHz grid; train speed v(t); a slip programme of a chosen
shape (linear, sine, exponential, asymmetric, dwell at peak) in slip or in speed
difference; measuring-wheel speed v_w = v (1 + S/100); cumulative counts from the
integrated distances; COF from Eq. 5.2 (thesis, S in %), odd in slip, per-cycle
parameters; Fx = f(S) Fz_true + vibration; voltages through the calibration gains
plus drifting zeros.  Stamps: each log sampled on its own regular clock, stamped
exactly, late (uniform fraction of a period), with dropped samples, clock steps.

usage: foreign_recorder3.py ROOT VARIANT [VARIANT ...]   (VARIANT: see VARIANTS, or 'all')
"""
import datetime as dt
import json
import math
import os
import shutil
import sys

import numpy as np

FINE_HZ = 10000.0
EPOCH = dt.datetime(1970, 1, 1, tzinfo=dt.timezone.utc)

CAL = dict(fx=400.0, fy=400.0, fz=800.0, dw=0.100, ppr_w=1024, dt=0.920, ppr_t=5000,
           cor=1800.0)

CAL_TOML = """[force]
fx_newton_per_volt = 400.0
fy_newton_per_volt = 400.0
fz_newton_per_volt = 800.0
[measuring_wheel]
diameter_m = 0.100
encoder_pulses_per_rev = 1024
profile_radius_m = 0.050
[train_wheel]
diameter_m = 0.920
encoder_pulses_per_rev = 5000
[cor_sensor]
pulses_per_m = 1800.0
[rail]
profile_radius_m = 0.300
[material]
youngs_modulus_pa = 2.1e11
poisson_ratio = 0.3
"""

# ----------------------------------------------------------------------------------
# stamps


def fmt_stamps(epoch_us0, t_rel, digits=6):
    """UTC strings for times t_rel [s] after the integer microsecond epoch_us0."""
    us = epoch_us0 + np.round(np.asarray(t_rel) * 1e6).astype(np.int64)
    q = 10 ** (6 - digits)
    us = (us + q // 2) // q * q
    sec = us // 1_000_000
    frac = us % 1_000_000
    pre = {}
    out = []
    for s, f in zip(sec.tolist(), frac.tolist()):
        p = pre.get(s)
        if p is None:
            p = (EPOCH + dt.timedelta(seconds=s)).strftime("%Y-%m-%dT%H:%M:%S")
            pre[s] = p
        out.append(f"{p}.{f:06d}"[: 20 + digits] + "Z")
    return out


def iso(epoch_us0, t_rel):
    return fmt_stamps(epoch_us0, [t_rel], 6)[0]


def burst_mask(n, frac, mean_burst, rng, max_burst=None):
    """True = kept. Markov on/off with drop fraction frac and mean burst length."""
    keep = np.ones(n, bool)
    if frac <= 0:
        return keep
    q = frac / (mean_burst * (1 - frac))
    i = 0
    while i < n:
        if rng.random() < q:
            L = max(1, int(rng.geometric(1.0 / mean_burst)))
            if max_burst:
                L = min(L, max_burst)
            keep[i:i + L] = False
            i += L + 1  # at least one sample between bursts
        else:
            i += 1
    return keep


# ----------------------------------------------------------------------------------
# programme shapes: u(tau) for one traction half, 0..1..0


def half_shape(kind, tau, p):
    """tau: time since the zero-slip start of the half. Returns u in [0,1]."""
    tu, td, tw = p["t_up"], p["t_down"], p.get("dwell", 0.0)
    u = np.zeros_like(tau)
    th = tu + tw + td
    if kind == "sine":
        m = (tau >= 0) & (tau <= th)
        u[m] = np.sin(np.pi * tau[m] / th)
        return u
    r = (tau >= 0) & (tau < tu)
    w = (tau >= tu) & (tau < tu + tw)
    f = (tau >= tu + tw) & (tau <= th)
    x_r = tau[r] / tu
    x_f = 1.0 - (tau[f] - tu - tw) / td
    if kind == "exp":
        k = p.get("k", 3.0)
        g = lambda x: (np.exp(k * x) - 1) / (np.exp(k) - 1)
        u[r] = g(x_r)
        u[f] = g(x_f)
    elif kind == "smoothstep":  # cosine ramps
        u[r] = 0.5 - 0.5 * np.cos(np.pi * x_r)
        u[f] = 0.5 - 0.5 * np.cos(np.pi * x_f)
    else:  # linear
        u[r] = x_r
        u[f] = x_f
    u[w] = 1.0
    return u


def half_len(p):
    return p["t_up"] + p.get("dwell", 0.0) + p["t_down"]


# ----------------------------------------------------------------------------------
# track geometry (RD)


def make_track(spec, s_max):
    """spec: x0, y0, heading_deg (from east, ccw), segments [(length_m, radius_m or 0, sign)]"""
    ds = 0.05
    s = np.arange(0, s_max + 200, ds)
    kappa = np.zeros_like(s)
    pos = 0.0
    for L, R, sgn in spec["segments"]:
        m = (s >= pos) & (s < pos + L)
        if R:
            kappa[m] = sgn / R
        pos += L
    th = math.radians(spec["heading_deg"]) + np.concatenate([[0], np.cumsum(0.5 * (kappa[1:] + kappa[:-1]) * ds)])
    x = spec["x0"] + np.concatenate([[0], np.cumsum(0.5 * (np.cos(th[1:]) + np.cos(th[:-1])) * ds)])
    y = spec["y0"] + np.concatenate([[0], np.cumsum(0.5 * (np.sin(th[1:]) + np.sin(th[:-1])) * ds)])
    return s, x, y, th


# ----------------------------------------------------------------------------------
# friction law, Eq. 5.2 (S in %), odd in slip


def eq52(S, a, b, c):
    S = np.asarray(S, float)
    out = np.zeros_like(S)
    m = np.abs(S) > 1e-9
    out[m] = np.sign(S[m]) * a * np.exp(-((np.log(np.abs(S[m])) - b) ** 2) / c)
    return out


CLASS_TARGETS = {"low": (0.035, 0.060), "medium": (0.085, 0.135), "high": (0.17, 0.32)}


def klass(v):
    return "low" if v < 0.07 else ("medium" if v <= 0.15 else "high")


# ----------------------------------------------------------------------------------
# one run


DEFAULT = dict(
    start="2008-10-21T23:15:07.000000", duration_cycles=24, step_s=1.5, shape="linear",
    prog="slip", smax=10.0, t_up=None, t_down=None, dwell=0.0, exp_k=3.0,
    speed_kmh=80.0, accel=[],  # list of (t0, t1, m/s2)
    fz_n=1200.0, lifts=[],
    rates=dict(adcs=1000.0, counters=200.0, tacho=100.0, gps=10.0, cam=25.0),
    stamps=dict(),  # log -> dict(kind='exact'|'late', late_frac=(0,0.6), drop=0, burst=1, max_burst=None, digits=6)
    clock_steps=[],  # list of (t_rel_true, jump_s, [logs])
    gps=dict(track=None, noise_m=0.4, fix=2, outages=[], latency_s=0.0, glitch_free=True),
    odo=dict(scale=1.0, res=0.01),
    cams=dict(n=3, video=False, seg_frames=1500, faults={}),
    missing=[],  # file names not written
    fmt=dict(volts="%.5f", header=True, eol="\r\n"),
    log_starts=dict(),  # log -> start offset s
    seed=1, classes=None,
)


def merge(base, upd):
    out = json.loads(json.dumps(base))
    for k, v in upd.items():
        if isinstance(v, dict) and isinstance(out.get(k), dict):
            out[k] = merge(out[k], v)
        else:
            out[k] = v
    return out


def write_log(path, header, stamps, cols, fmts, eol="\r\n", with_header=True, tail=""):
    lines = []
    if with_header:
        lines.append("# " + "\t".join(header))
    colstr = []
    for c, f in zip(cols, fmts):
        if callable(f):
            colstr.append([f(v) for v in c])
        else:
            colstr.append([f % v for v in c])
    for i, st in enumerate(stamps):
        lines.append("\t".join([st] + [cs[i] for cs in colstr]))
    with open(path, "w", newline="") as fh:
        fh.write(eol.join(lines) + eol + tail)


def simulate_run(campaign, truth_root, night, cfg):
    rng = np.random.default_rng(cfg["seed"])
    t_start = dt.datetime.fromisoformat(cfg["start"]).replace(tzinfo=dt.timezone.utc)
    e0 = int(round((t_start - EPOCH).total_seconds() * 1e6))
    run = t_start.strftime("%H%M%S") if "run" not in cfg else cfg["run"]
    rdir = os.path.join(campaign, night, run)
    tdir = os.path.join(truth_root, night, run)
    os.makedirs(rdir, exist_ok=True)
    os.makedirs(tdir, exist_ok=True)

    # ---- programme timing
    step = cfg["step_s"]
    p = dict(t_up=cfg["t_up"] or step, t_down=cfg["t_down"] or step, dwell=cfg["dwell"], k=cfg["exp_k"])
    Th = half_len(p)
    pause = cfg.get("pause_s", 0.0)  # zero-slip pause between cycles
    Tc = 2 * Th + pause
    n_cyc = cfg["duration_cycles"]
    t_lower = 1.0
    t_prog = 2.0 + cfg.get("prog_offset", 0.0)
    t_prog_end = t_prog + n_cyc * Tc - pause
    t_lift_end = t_prog_end + 0.4
    T = t_prog_end + 1.6
    N = int(T * FINE_HZ) + 1
    tf = np.arange(N) / FINE_HZ

    # ---- train speed
    v0 = cfg["speed_kmh"] / 3.6
    acc = np.zeros(N)
    for a0, a1, a in cfg["accel"]:
        acc[(tf >= a0) & (tf < a1)] += a
    vt = v0 + np.concatenate([[0], np.cumsum(0.5 * (acc[1:] + acc[:-1]) / FINE_HZ)])

    # ---- programme
    u = np.zeros(N)
    cyc_starts = t_prog + np.arange(n_cyc) * Tc
    for cs in cyc_starts:
        m = (tf >= cs - 0.01) & (tf <= cs + 2 * Th + 0.01)
        tau = tf[m] - cs
        u[m] += half_shape(cfg["shape"], tau, p) - half_shape(cfg["shape"], tau - Th, p)
    smax = cfg["smax"]
    if cfg["prog"] == "slip":
        S = smax * u
        vw = vt * (1 + S / 100)
    else:  # linear in dv: amplitude set as slip at the nominal speed
        dv = smax / 100 * v0 * u
        vw = vt + dv
        S = 100 * dv / vt
    xt = np.concatenate([[0], np.cumsum(0.5 * (vt[1:] + vt[:-1]) / FINE_HZ)])
    xw = np.concatenate([[0], np.cumsum(0.5 * (vw[1:] + vw[:-1]) / FINE_HZ)])

    # ---- friction per cycle
    classes = cfg["classes"] or ["medium", "high", "low"]
    pars = []
    for k in range(n_cyc):
        cl = classes[k % len(classes)]
        lo, hi = CLASS_TARGETS[cl]
        target = rng.uniform(lo, hi)
        b = rng.uniform(0.8, 1.3)
        c = rng.uniform(4.5, 7.5)
        smax_k = float(np.max(S[(tf >= cyc_starts[k]) & (tf <= cyc_starts[k] + Th)]))
        a = target / math.exp(-((math.log(smax_k / 2) - b) ** 2) / c)
        pars.append((a, b, c))
    A = np.zeros(N)
    B = np.ones(N)
    C = np.ones(N)
    for k, cs in enumerate(cyc_starts):  # later cycles overwrite: piecewise per cycle
        m = tf >= cs - 1e-6
        A[m], B[m], C[m] = pars[k]
    fcof = np.zeros(N)
    nz = np.abs(S) > 1e-9
    fcof[nz] = np.sign(S[nz]) * A[nz] * np.exp(-((np.log(np.abs(S[nz])) - B[nz]) ** 2) / C[nz])

    # ---- load state
    def smooth(x):
        x = np.clip(x, 0, 1)
        return x * x * (3 - 2 * x)
    ramp = 0.25
    L = smooth((tf - t_lower) / ramp) * (1 - smooth((tf - t_prog_end - 0.15) / ramp))
    for l0, l1 in cfg["lifts"]:
        L *= 1 - smooth((tf - l0) / 0.1) * (1 - smooth((tf - (l1 - 0.15)) / 0.15))
    fz_true = cfg["fz_n"] * L * (1 + 0.03 * np.sin(2 * np.pi * 0.31 * tf + 0.7))
    fx_true = fcof * fz_true

    rates = cfg["rates"]
    starts = cfg["log_starts"]

    def sample_times(log):
        r = rates[log]
        t0 = starts.get(log, {"adcs": 0.0, "counters": 0.0031, "tacho": 0.0067}.get(log, 0.0))
        n = int((T - 0.01 - t0) * r)
        return t0 + np.arange(n) / r

    def stamp_times(log, ts):
        sc = cfg["stamps"].get(log, {})
        r = rates[log]
        kind = sc.get("kind", "exact")
        st = ts.copy()
        if kind == "late":
            lo, hi = sc.get("late_frac", (0.0, 0.6))
            st = ts + rng.uniform(lo, hi, len(ts)) / r
        elif kind == "late_exp":  # skewed: exponential delays, capped
            st = ts + np.minimum(rng.exponential(sc.get("mean_frac", 0.15), len(ts)), sc.get("cap_frac", 0.9)) / r
        elif kind == "const":
            st = ts + sc.get("offset_s", 0.0)
        keep = burst_mask(len(ts), sc.get("drop", 0.0), sc.get("burst", 1.0), rng, sc.get("max_burst"))
        for tj, J, logs in cfg["clock_steps"]:
            if log in logs:
                st = st + np.where(ts >= tj, J, 0.0)
        return st, keep, sc.get("digits", 6)

    def interp(arr, ts):
        return np.interp(ts, tf, arr)

    truth_log = {}
    eol = cfg["fmt"]["eol"]
    hdr = cfg["fmt"]["header"]

    # ---- adcs
    ts = sample_times("adcs")
    st, keep, dg = stamp_times("adcs", ts)
    fw = interp(vw, ts) / (np.pi * CAL["dw"])  # wheel rotation frequency
    Lk = interp(L, ts)
    noise_x = rng.normal(0, 15, len(ts)) * (0.3 + 0.7 * Lk) + 8 * np.sin(2 * np.pi * np.cumsum(fw) / rates["adcs"]) * Lk
    noise_z = rng.normal(0, 25, len(ts)) * (0.2 + 0.8 * Lk)
    zx = 0.010 + 0.030 * ts / T + 0.004 * np.sin(2 * np.pi * ts / 70.0)  # V drift
    zz = -0.012 + 0.003 * ts / T
    zy = 0.004
    fx_v = (interp(fx_true, ts) + noise_x) / CAL["fx"] + zx
    fz_v = (interp(fz_true, ts) + noise_z) / CAL["fz"] + zz
    fy_v = (0.04 * interp(fz_true, ts) * np.sin(2 * np.pi * ts / 13.0) + rng.normal(0, 10, len(ts))) / CAL["fy"] + zy
    q = 20.0 / 65536  # 16-bit ADC over +-10 V
    fx_v, fy_v, fz_v = [np.round(v / q) * q for v in (fx_v, fy_v, fz_v)]
    truth_log["adcs"] = dict(t_true=ts[keep], stamp=st[keep])
    if "adcs.log" not in cfg["missing"]:
        vf = cfg["fmt"]["volts"]
        write_log(os.path.join(rdir, "adcs.log"), ["utc", "fx_V", "fy_V", "fz_V"],
                  fmt_stamps(e0, st[keep], dg), [fx_v[keep], fy_v[keep], fz_v[keep]], [vf, vf, vf], eol, hdr)

    # ---- counters
    ts = sample_times("counters")
    st, keep, dg = stamp_times("counters", ts)
    c0w, c0c = int(rng.integers(0, 2**32)), int(rng.integers(0, 2**32))
    if cfg.get("wrap_soon"):
        c0w = 2**32 - 3_000_000
    wp = (c0w + np.floor(interp(xw, ts) / (np.pi * CAL["dw"]) * CAL["ppr_w"]).astype(np.int64)) % 2**32
    cp = (c0c + np.floor(interp(xt, ts) * CAL["cor"]).astype(np.int64)) % 2**32
    truth_log["counters"] = dict(t_true=ts[keep], stamp=st[keep], c0w=c0w, c0c=c0c)
    if "counters.log" not in cfg["missing"]:
        write_log(os.path.join(rdir, "counters.log"), ["utc", "wheel_pulses", "cor_pulses"],
                  fmt_stamps(e0, st[keep], dg), [wp[keep], cp[keep]], ["%d", "%d"], eol, hdr)

    # ---- tacho
    ts = sample_times("tacho")
    st, keep, dg = stamp_times("tacho", ts)
    c0t = int(rng.integers(0, 2**32))
    tp = (c0t + np.floor(interp(xt, ts) / (np.pi * CAL["dt"]) * CAL["ppr_t"]).astype(np.int64)) % 2**32
    res = cfg["odo"]["res"]
    odo = np.floor(interp(xt, ts) * cfg["odo"]["scale"] / res) * res
    truth_log["tacho"] = dict(t_true=ts[keep], stamp=st[keep], c0t=c0t)
    odfmt = "%.0f" if res >= 1 else ("%.1f" if res >= 0.1 else "%.2f")
    if "tacho.log" not in cfg["missing"]:
        write_log(os.path.join(rdir, "tacho.log"), ["utc", "train_pulses", "distance_m"],
                  fmt_stamps(e0, st[keep], dg), [tp[keep], odo[keep]], ["%d", odfmt], eol, hdr)

    # ---- GPS
    g = cfg["gps"]
    trk = g["track"] or dict(x0=71500.0, y0=444200.0, heading_deg=30.0, segments=[(1e6, 0, 1)])
    s_grid, tx, ty, tth = make_track(trk, xt[-1] + 100)
    r = rates["gps"]
    tg0 = math.ceil((e0 / 1e6) * r) / r - e0 / 1e6 + 1.0 / r  # fixes on the receiver's epoch grid
    tg = tg0 + np.arange(int((T - 0.05 - tg0) * r) + 1) / r
    tg = tg[tg < T - 0.01]
    sg = interp(xt, tg)
    gx = np.interp(sg, s_grid, tx)
    gy = np.interp(sg, s_grid, ty)
    # correlated error (AR(1), tau 8 s) + white
    nz_ = g["noise_m"]
    phi = math.exp(-1.0 / (8.0 * r))
    ex = np.zeros(len(tg))
    ey = np.zeros(len(tg))
    for i in range(1, len(tg)):
        ex[i] = phi * ex[i - 1] + math.sqrt(1 - phi * phi) * rng.normal(0, nz_ * 0.8)
        ey[i] = phi * ey[i - 1] + math.sqrt(1 - phi * phi) * rng.normal(0, nz_ * 0.8)
    gx = gx + ex + rng.normal(0, nz_ * 0.3, len(tg))
    gy = gy + ey + rng.normal(0, nz_ * 0.3, len(tg))
    fix = np.full(len(tg), g["fix"], int)
    for o0, o1 in g["outages"]:
        fix[(tg >= o0) & (tg < o1)] = 0
    sw = np.zeros(len(tg), int)
    for l0, l1 in cfg["lifts"]:
        sw[(tg >= l0 - 0.3) & (tg < l0 + 0.2)] = 1
    gst = tg + g["latency_s"]
    for tj, J, logs in cfg["clock_steps"]:
        if "gps" in logs:
            gst = gst + np.where(tg >= tj, J, 0.0)
    truth_log["gps"] = dict(t_true=tg, stamp=gst)
    if "wissel.gpslog" not in cfg["missing"]:
        xs = [("%.2f" % x) if f else "" for x, f in zip(gx, fix)]
        ys = [("%.2f" % y) if f else "" for y, f in zip(gy, fix)]
        write_log(os.path.join(rdir, "wissel.gpslog"), ["utc", "rd_x_m", "rd_y_m", "fix", "switch"],
                  fmt_stamps(e0, gst, g.get("digits", 3)), [xs, ys, fix, sw], ["%s", "%s", "%d", "%d"], eol, hdr)

    # ---- cameras
    cams = cfg["cams"]
    cam_frames = {}
    for ci in range(1, cams["n"] + 1):
        tc0 = 0.15 + 0.011 * ci
        tcam = tc0 + np.arange(int((T - 0.2 - tc0) * rates["cam"])) / rates["cam"]
        fn = np.arange(len(tcam))
        cst = tcam + rng.uniform(0, 0.004, len(tcam))
        for tj, J, logs in cfg["clock_steps"]:
            if f"{ci}.log" in logs:
                cst = cst + np.where(tcam >= tj, J, 0.0)
        cam_frames[ci] = dict(t_true=tcam, stamp=cst, frame=fn)
        if f"{ci}.log" not in cfg["missing"]:
            write_log(os.path.join(rdir, f"{ci}.log"), ["utc", "frame"], fmt_stamps(e0, cst, 3), [fn], ["%d"], eol, hdr)
    if cams.get("video"):
        write_video(rdir, cam_frames[1]["frame"], cams, rng)

    # ---- run.toml
    if "run.toml" not in cfg["missing"]:
        with open(os.path.join(rdir, "run.toml"), "w") as fh:
            fh.write(f'track = "{night.split("_", 1)[-1]}"\ndirection = "A -> B"\n'
                     f'train_speed_kmh = {cfg["speed_kmh"]}\ndelta_v_kmh = {cfg["speed_kmh"] * smax / 100:.2f}\n'
                     f'step_s = {step}\nnormal_force_n = {cfg["fz_n"]}\n')

    # ---- truth per cycle
    def clock(t):  # logger stamp of true time t (clock of adcs)
        o = 0.0
        for tj, J, logs in cfg["clock_steps"]:
            if "adcs" in logs and t >= tj:
                o += J
        return t + o

    def gps_clock(t):
        o = g["latency_s"] * 0
        for tj, J, logs in cfg["clock_steps"]:
            if "gps" in logs and t >= tj:
                o += J
        return t + o

    from pyproj import Transformer
    tr = Transformer.from_crs("EPSG:28992", "EPSG:4326", always_xy=True)
    rows = []
    adc_t = truth_log["adcs"]["t_true"]
    for k, cs in enumerate(cyc_starts):
        a, b, c = pars[k]
        stop = cs + 2 * Th
        m = (tf >= cs) & (tf <= cs + Th)
        smax_k = float(np.max(S[m]))
        chs = float(eq52([smax_k / 2], a, b, c)[0])
        s_at = math.exp(b)
        s09 = math.exp(b - math.sqrt(c * math.log(1 / 0.9)))
        f15 = float(eq52([15.0], a, b, c)[0])
        sl15 = f15 * (-2 * (math.log(15) - b) / (c * 15))
        x_s = float(np.interp(cs, tf, xt))
        rx = float(np.interp(x_s, s_grid, tx))
        ry = float(np.interp(x_s, s_grid, ty))
        lon, lat = tr.transform(rx, ry)
        # gaps of each essential log inside the cycle (true time)
        gaps = {}
        for lg in ("adcs", "counters", "tacho"):
            tt = truth_log[lg]["stamp"]
            tt_true = truth_log[lg]["t_true"]
            mm = (tt_true >= cs - 0.2) & (tt_true <= stop + 0.2)
            gaps[lg] = float(np.max(np.diff(np.sort(tt[mm])))) if mm.sum() > 2 else 99.0
        lifted = any((l1 > cs) and (l0 < stop) for l0, l1 in cfg["lifts"])
        fz_min = float(np.min(L[(tf >= cs) & (tf <= stop)]))
        frames = {}
        for ci, cf in cam_frames.items():
            if f"{ci}.log" in cfg["missing"]:
                frames[ci] = (None, None)
                continue
            inside = (cf["t_true"] >= cs) & (cf["t_true"] <= stop)
            fr = cf["frame"][inside]
            frames[ci] = (int(fr[0]), int(fr[-1])) if len(fr) else (None, None)
        steps = [(tj, J) for tj, J, logs in cfg["clock_steps"] if cs - 0.5 <= tj <= stop + 0.5]
        valid = (not lifted) and fz_min > 0.5 and max(gaps.values()) <= 0.1 and not steps
        reason = []
        if lifted or fz_min <= 0.5:
            reason.append("wheel_lifted")
        if max(gaps.values()) > 0.1:
            reason.append("data_gap(%.3fs)" % max(gaps.values()))
        if steps:
            reason.append("clock_step%s" % steps)
        rows.append(dict(
            seq=k + 1, start_utc=iso(e0, clock(cs)), stop_utc=iso(e0, clock(stop)),
            start_true_utc=iso(e0, cs), start_rel_s=cs, stop_rel_s=stop, duration_s=stop - cs,
            slip_max_pct=smax_k, cof_half_slip=chs, friction_class=klass(chs), fit_a=a, fit_b=b, fit_c=c,
            cof_max=a, slip_at_cof_max=s_at, cof_09max=0.9 * a, slip_at_cof_09max=s09,
            cof_15=f15, slope_15=sl15, rd_x_m=rx, rd_y_m=ry, lat=lat, lon=lon,
            distance_m=float(np.interp(stop, tf, xt) - x_s),
            train_speed_kmh=float(np.interp(cs, tf, vt)) * 3.6, normal_force_n=cfg["fz_n"],
            frame1_start=frames.get(1, (None, None))[0], frame1_stop=frames.get(1, (None, None))[1],
            frame2_start=frames.get(2, (None, None))[0], frame2_stop=frames.get(2, (None, None))[1],
            frame3_start=frames.get(3, (None, None))[0], frame3_stop=frames.get(3, (None, None))[1],
            max_gap_adcs=gaps["adcs"], max_gap_counters=gaps["counters"], max_gap_tacho=gaps["tacho"],
            valid_expected=valid, reason_expected=";".join(reason)))
    import csv
    with open(os.path.join(tdir, "cycles.csv"), "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0].keys()))
        w.writeheader()
        for r_ in rows:
            w.writerow(r_)
    # truth arrays for the self-check (sample times, true slip/cof on a 1 kHz grid)
    g1 = np.arange(0, T, 0.001)
    np.savez_compressed(os.path.join(tdir, "arrays.npz"),
                        e0=e0, t=g1, slip=np.interp(g1, tf, S), cof=np.interp(g1, tf, fcof),
                        vt=np.interp(g1, tf, vt), xt=np.interp(g1, tf, xt), load=np.interp(g1, tf, L),
                        fz_true=np.interp(g1, tf, fz_true),
                        **{f"{lg}_t_true": v["t_true"] for lg, v in truth_log.items()},
                        **{f"{lg}_stamp": v["stamp"] for lg, v in truth_log.items()},
                        **{f"cam{ci}_t_true": v["t_true"] for ci, v in cam_frames.items()},
                        **{f"cam{ci}_stamp": v["stamp"] for ci, v in cam_frames.items()},
                        track_s=s_grid[::20], track_x=tx[::20], track_y=ty[::20])
    meta = dict(cfg)
    meta.update(night=night, run=run, e0=e0, T=T, counts0=dict(w=c0w, c=c0c, t=c0t))
    with open(os.path.join(tdir, "run.json"), "w") as fh:
        json.dump(meta, fh, indent=1, default=str)
    return rows


# ----------------------------------------------------------------------------------
# video: frame number coded as 16 blocks (white = 1) plus a grey gradient


def frame_image(n):
    img = np.full((511, 640, 3), 60, np.uint8)
    img[200:, :, :] = (np.arange(640)[None, :, None] // 5 + 40).astype(np.uint8)
    for bit in range(16):
        v = 255 if (n >> bit) & 1 else 0
        x = 10 + bit * 38
        img[20:70, x:x + 32, :] = v
    img[80:100, 10:620, :] = 128
    return img


def decode_frame(img):
    bits = 0
    for bit in range(16):
        x = 10 + bit * 38
        if img[30:60, x + 6:x + 26].mean() > 128:
            bits |= 1 << bit
    return bits


def write_video(rdir, frames, cams, rng):
    import cv2
    f = cams.get("faults", {})
    vdir = os.path.join(rdir, "1")
    if f.get("no_video_dir"):
        return
    os.makedirs(vdir, exist_ok=True)
    frames = list(frames)
    if "drop_in_avi" in f:  # writer lost these frames that the log lists
        a0, a1 = f["drop_in_avi"]
        frames = [x for x in frames if not (a0 <= x < a1)]
    if "avi_short_by" in f:  # the last k frames never reached the AVI
        frames = frames[: len(frames) - f["avi_short_by"]]
    seg = cams["seg_frames"]
    segs = [frames[i:i + seg] for i in range(0, len(frames), seg)]
    for si, fr in enumerate(segs):
        if si in f.get("missing_segments", []):
            continue
        p = os.path.join(vdir, "%03d.avi" % si)
        w = cv2.VideoWriter(p, cv2.VideoWriter_fourcc(*"MJPG"), 25.0, (640, 511))
        assert w.isOpened()
        for n in fr:
            w.write(frame_image(int(n)))
        w.release()
        if si in f.get("truncate_segments", []):
            sz = os.path.getsize(p)
            with open(p, "r+b") as fh:
                fh.truncate(int(sz * f.get("truncate_frac", 0.5)))


# ----------------------------------------------------------------------------------
# variants


def trk(R, sign=1, heading=40.0, pre=600.0, curve_len=2500.0, x0=82000.0, y0=447000.0):
    return dict(x0=x0, y0=y0, heading_deg=heading, segments=[(pre, 0, 1), (curve_len, R, sign), (1e6, 0, 1)])


def late(frac=(0.0, 0.6), **kw):
    d = dict(kind="late", late_frac=list(frac))
    d.update(kw)
    return d


VARIANTS = {
    # 1. counters slower than 100 Hz, read late 0-60 % of a period
    "v1_slowcnt": [
        ("2008-10-21_hoekselijn", dict(start="2008-10-21T22:10:03.412000", seed=11, duration_cycles=22,
                                       rates=dict(counters=40.0), stamps=dict(counters=late()))),
        ("2008-10-21_hoekselijn", dict(start="2008-10-21T22:20:11.077000", seed=12, duration_cycles=22,
                                       rates=dict(counters=60.0), stamps=dict(counters=late()))),
        ("2008-10-21_hoekselijn", dict(start="2008-10-21T22:30:45.901000", seed=13, duration_cycles=22,
                                       rates=dict(counters=80.0, tacho=50.0),
                                       stamps=dict(counters=late(), tacho=late()))),
        ("2008-10-21_hoekselijn", dict(start="2008-10-21T22:40:00.250000", seed=14, duration_cycles=22,
                                       rates=dict(counters=50.0), stamps=dict(counters=dict(kind="exact")))),
    ],
    # 2. late reads + dropped samples in bursts
    "v2_latedrop": [
        ("2008-10-22_zeeuwselijn", dict(start="2008-10-22T21:05:00.130000", seed=21, duration_cycles=22,
                                        stamps=dict(counters=late(drop=0.10, burst=2.0, max_burst=8)))),
        ("2008-10-22_zeeuwselijn", dict(start="2008-10-22T21:15:00.530000", seed=22, duration_cycles=22,
                                        rates=dict(counters=100.0),
                                        stamps=dict(counters=late(drop=0.20, burst=3.0, max_burst=6)))),
        ("2008-10-22_zeeuwselijn", dict(start="2008-10-22T21:25:00.770000", seed=23, duration_cycles=22,
                                        stamps=dict(counters=late(drop=0.30, burst=4.0, max_burst=12),
                                                    tacho=late(drop=0.20, burst=2.0, max_burst=6)))),
        ("2008-10-22_zeeuwselijn", dict(start="2008-10-22T21:35:00.310000", seed=24, duration_cycles=22,
                                        stamps=dict(counters=dict(kind="exact", drop=0.25, burst=3.0, max_burst=10),
                                                    tacho=dict(kind="exact", drop=0.25, burst=3.0, max_burst=6)))),
    ],
    # 3. programme shapes
    "v3_shapes": [
        ("2008-10-23_hoekselijn", dict(start="2008-10-23T22:00:00.000000", seed=31, shape="sine", duration_cycles=22)),
        ("2008-10-23_hoekselijn", dict(start="2008-10-23T22:05:00.000000", seed=32, shape="exp", exp_k=3.0,
                                       duration_cycles=22)),
        ("2008-10-23_hoekselijn", dict(start="2008-10-23T22:10:00.000000", seed=33, shape="linear", t_up=1.0,
                                       t_down=2.0, duration_cycles=22)),
        ("2008-10-23_hoekselijn", dict(start="2008-10-23T22:15:00.000000", seed=34, shape="linear", dwell=0.5,
                                       duration_cycles=20)),
        ("2008-10-23_hoekselijn", dict(start="2008-10-23T22:20:00.000000", seed=35, shape="sine", prog="dv",
                                       speed_kmh=60.0, accel=[(10.0, 60.0, 0.25)], duration_cycles=20)),
        ("2008-10-23_hoekselijn", dict(start="2008-10-23T22:25:00.000000", seed=36, shape="smoothstep",
                                       t_up=2.0, t_down=1.0, dwell=0.3, duration_cycles=20)),
    ],
    # 4. GPS 1 Hz on curves with outages mid-run and to the end; constant latency
    "v4_gps": [
        ("2008-10-24_utrecht-arnhem", dict(start="2008-10-24T23:00:00.437000", seed=41, duration_cycles=28,
                                           rates=dict(gps=1.0),
                                           gps=dict(track=trk(400, 1, pre=300, curve_len=2000), outages=[(60, 90), (150, 1e9)], noise_m=0.5))),
        ("2008-10-24_utrecht-arnhem", dict(start="2008-10-24T23:10:00.811000", seed=42, duration_cycles=28,
                                           rates=dict(gps=1.0),
                                           gps=dict(track=trk(800, -1, pre=500), outages=[(50, 85), (140, 1e9)], noise_m=0.5))),
        ("2008-10-24_utrecht-arnhem", dict(start="2008-10-24T23:20:00.190000", seed=43, duration_cycles=28,
                                           rates=dict(gps=1.0), speed_kmh=100.0,
                                           gps=dict(track=trk(1500, 1, pre=800, curve_len=4000), outages=[(40, 70), (130, 1e9)], noise_m=2.0, fix=1))),
        ("2008-10-24_utrecht-arnhem", dict(start="2008-10-24T23:30:00.640000", seed=44, duration_cycles=28,
                                           rates=dict(gps=1.0),
                                           gps=dict(track=trk(800, 1, pre=300), outages=[(70, 100)], latency_s=0.35, noise_m=0.5))),
    ],
    # 5. cameras and missing non-essential logs
    "v5_camera": [
        ("2008-10-25_zeeuwselijn", dict(start="2008-10-25T21:00:00.000000", seed=51, duration_cycles=14,
                                        cams=dict(n=3, video=True, seg_frames=1000, faults=dict(no_video_dir=True)))),
        ("2008-10-25_zeeuwselijn", dict(start="2008-10-25T21:05:00.000000", seed=52, duration_cycles=14,
                                        cams=dict(n=3, video=True, seg_frames=1000, faults=dict(truncate_segments=[0], truncate_frac=0.6)))),
        ("2008-10-25_zeeuwselijn", dict(start="2008-10-25T21:10:00.000000", seed=53, duration_cycles=14,
                                        cams=dict(n=3, video=True, seg_frames=1000, faults=dict(drop_in_avi=[400, 460])))),
        ("2008-10-25_zeeuwselijn", dict(start="2008-10-25T21:15:00.000000", seed=54, duration_cycles=14,
                                        cams=dict(n=3, video=True, seg_frames=1000, faults=dict(avi_short_by=700)))),
        ("2008-10-25_zeeuwselijn", dict(start="2008-10-25T21:20:00.000000", seed=55, duration_cycles=14,
                                        missing=["wissel.gpslog"],
                                        cams=dict(n=3, video=True, seg_frames=777))),
        ("2008-10-25_zeeuwselijn", dict(start="2008-10-25T21:25:00.000000", seed=56, duration_cycles=14,
                                        missing=["1.log", "3.log"],
                                        cams=dict(n=3, video=True, seg_frames=1000))),
    ],
    # 6. clock steps of the logger's UTC
    "v6_clockstep": [
        ("2008-10-26_hoekselijn", dict(start="2008-10-26T22:00:00.000000", seed=61, duration_cycles=22,
                                       clock_steps=[(70.3, 0.5, ["adcs", "counters", "tacho", "gps", "1.log", "2.log", "3.log"])])),
        ("2008-10-26_hoekselijn", dict(start="2008-10-26T22:05:00.000000", seed=62, duration_cycles=22,
                                       clock_steps=[(70.3, -0.3, ["adcs", "counters", "tacho", "gps", "1.log", "2.log", "3.log"])])),
        ("2008-10-26_hoekselijn", dict(start="2008-10-26T22:10:00.000000", seed=63, duration_cycles=22,
                                       clock_steps=[(70.3, -0.3, ["counters"])])),
        ("2008-10-26_hoekselijn", dict(start="2008-10-26T22:15:00.000000", seed=64, duration_cycles=22,
                                       clock_steps=[(70.3, 0.5, ["tacho"])])),
        ("2008-10-26_hoekselijn", dict(start="2008-10-26T22:20:00.000000", seed=65, duration_cycles=22,
                                       clock_steps=[(50.0, -0.8, ["adcs", "counters", "tacho", "gps", "1.log", "2.log", "3.log"])])),
    ],
    # 7. other choices the contract leaves open
    "v7_open": [
        # %g voltages (C printf %g: exponents for small values)
        ("2008-10-27_hoekselijn", dict(start="2008-10-27T22:00:00.000000", seed=71, duration_cycles=18,
                                       fmt=dict(volts="%g"))),
        # odometer 1.5 % off its true scale, whole metres, GPS outage to the end on a curve
        ("2008-10-27_hoekselijn", dict(start="2008-10-27T22:05:00.000000", seed=72, duration_cycles=24,
                                       odo=dict(scale=1.015, res=1.0),
                                       gps=dict(track=trk(600, 1, pre=400), outages=[(110, 1e9)]))),
        # run crossing UTC midnight
        ("2008-10-27_hoekselijn", dict(start="2008-10-27T23:59:10.500000", seed=73, duration_cycles=18, run="235910")),
        # logs starting at different times: counters 1.2 s before adcs? (adcs late by 0.8 s), tacho 0.5 s after
        ("2008-10-27_hoekselijn", dict(start="2008-10-28T00:10:00.000000", seed=74, duration_cycles=18,
                                       log_starts=dict(adcs=0.8, counters=0.0, tacho=1.3), run="001000")),
        # programme with a zero-slip pause between cycles and cycles starting right after lowering
        ("2008-10-27_hoekselijn", dict(start="2008-10-28T00:15:00.000000", seed=75, duration_cycles=18,
                                       pause_s=0.8, run="001500")),
        # counter wrap early + GPS 10 Hz with 1-digit stamps + 3-digit stamps everywhere
        ("2008-10-27_hoekselijn", dict(start="2008-10-28T00:20:00.000000", seed=76, duration_cycles=18,
                                       wrap_soon=True, run="002000",
                                       stamps=dict(adcs=dict(digits=4), counters=dict(digits=4), tacho=dict(digits=4)),
                                       gps=dict(digits=1))),
    ],
}

VARIANTS.update({
    # 3b. isolating the shape effects
    "v3b_shapes": [
        ("2008-10-23_hoekselijn", dict(start="2008-10-23T23:00:00.000000", seed=301, shape="smoothstep", duration_cycles=20)),
        ("2008-10-23_hoekselijn", dict(start="2008-10-23T23:05:00.000000", seed=302, shape="exp", exp_k=1.5, duration_cycles=20)),
        ("2008-10-23_hoekselijn", dict(start="2008-10-23T23:10:00.000000", seed=303, shape="linear", t_up=2.0, t_down=1.0, duration_cycles=20)),
        ("2008-10-23_hoekselijn", dict(start="2008-10-23T23:15:00.000000", seed=304, shape="linear", t_up=1.35, t_down=1.65, duration_cycles=20)),
        ("2008-10-23_hoekselijn", dict(start="2008-10-23T23:20:00.000000", seed=305, shape="linear", t_up=1.0, t_down=2.0, smax=20.0, duration_cycles=20)),
        ("2008-10-23_hoekselijn", dict(start="2008-10-23T23:25:00.000000", seed=306, shape="smoothstep", smax=5.0, duration_cycles=20)),
    ],
    # 1b. late-read distributions at other rates
    "v1b_late": [
        ("2008-10-21_hoekselijn", dict(start="2008-10-21T23:10:00.100000", seed=111, duration_cycles=22,
                                       stamps=dict(counters=late()))),                       # 200 Hz uniform 0-60 %
        ("2008-10-21_hoekselijn", dict(start="2008-10-21T23:20:00.200000", seed=112, duration_cycles=22,
                                       rates=dict(counters=40.0), stamps=dict(counters=late((0.2, 0.6))))),  # never prompt
        ("2008-10-21_hoekselijn", dict(start="2008-10-21T23:30:00.300000", seed=113, duration_cycles=22,
                                       rates=dict(counters=40.0, tacho=40.0), stamps=dict(counters=late(), tacho=late()))),
    ],
    # 2b. milder drop rates with late reads
    "v2b_latedrop": [
        ("2008-10-22_zeeuwselijn", dict(start="2008-10-22T22:05:00.130000", seed=221, duration_cycles=22,
                                        stamps=dict(counters=late(drop=0.02, burst=1.0, max_burst=1)))),
        ("2008-10-22_zeeuwselijn", dict(start="2008-10-22T22:15:00.130000", seed=222, duration_cycles=22,
                                        stamps=dict(counters=late(drop=0.05, burst=2.0, max_burst=4)))),
        ("2008-10-22_zeeuwselijn", dict(start="2008-10-22T22:25:00.130000", seed=223, duration_cycles=22,
                                        stamps=dict(counters=late((0.0, 0.3), drop=0.10, burst=2.0, max_burst=6)))),
    ],
    # 4b. controls: 10 Hz GPS on the same geometries
    "v4b_gps": [
        ("2008-10-24_utrecht-arnhem", dict(start="2008-10-24T22:00:00.437000", seed=41, duration_cycles=28,
                                           gps=dict(track=trk(400, 1, pre=300, curve_len=2000), outages=[(60, 90), (150, 1e9)], noise_m=0.5))),
        ("2008-10-24_utrecht-arnhem", dict(start="2008-10-24T22:10:00.811000", seed=42, duration_cycles=28,
                                           gps=dict(track=trk(800, -1, pre=500), outages=[(50, 85), (140, 1e9)], noise_m=0.5))),
        ("2008-10-24_utrecht-arnhem", dict(start="2008-10-24T22:20:00.000000", seed=45, duration_cycles=28,
                                           gps=dict(track=trk(1200, 1, pre=300, curve_len=1e6), outages=[(60, 80)], noise_m=0.5))),
    ],
    # 6b. clock steps back of other sizes / places (all logs)
    "v6b_clockstep": [
        ("2008-10-26_hoekselijn", dict(start="2008-10-26T23:00:00.000000", seed=601, duration_cycles=22,
                                       clock_steps=[(51.0, -0.8, ["adcs", "counters", "tacho", "gps", "1.log", "2.log", "3.log"])])),
        ("2008-10-26_hoekselijn", dict(start="2008-10-26T23:05:00.000000", seed=602, duration_cycles=22,
                                       clock_steps=[(53.0, -0.5, ["adcs", "counters", "tacho", "gps", "1.log", "2.log", "3.log"])])),
        ("2008-10-26_hoekselijn", dict(start="2008-10-26T23:10:00.000000", seed=603, duration_cycles=22,
                                       clock_steps=[(50.0, -0.3, ["counters", "tacho"])])),
        ("2008-10-26_hoekselijn", dict(start="2008-10-26T23:15:00.000000", seed=604, duration_cycles=22,
                                       clock_steps=[(50.0, -1.5, ["adcs", "counters", "tacho", "gps", "1.log", "2.log", "3.log"])])),
    ],
})

VARIANTS.update({
    "v1c_late": [
        ("2008-10-21_hoekselijn", dict(start="2008-10-21T23:40:00.100000", seed=121, duration_cycles=22,
                                       rates=dict(counters=40.0), stamps=dict(counters=dict(kind="late_exp", mean_frac=0.3, cap_frac=0.9)))),
        ("2008-10-21_hoekselijn", dict(start="2008-10-21T23:50:00.200000", seed=122, duration_cycles=22,
                                       rates=dict(counters=100.0), stamps=dict(counters=late()))),
    ],
})


def build(root, variant):
    vroot = os.path.join(root, variant)
    if os.path.exists(vroot):
        shutil.rmtree(vroot)
    camp = os.path.join(vroot, "campaign")
    truth = os.path.join(vroot, "truth")
    os.makedirs(camp)
    os.makedirs(truth)
    with open(os.path.join(camp, "calibration.toml"), "w") as fh:
        fh.write(CAL_TOML)
    for night, upd in VARIANTS[variant]:
        cfg = merge(DEFAULT, upd)
        rows = simulate_run(camp, truth, night, cfg)
        print(variant, night, rows[0]["start_utc"], len(rows), "cycles")


if __name__ == "__main__":
    root = sys.argv[1]
    vs = sys.argv[2:]
    if vs == ["all"]:
        vs = list(VARIANTS)
    for v in vs:
        build(root, v)
