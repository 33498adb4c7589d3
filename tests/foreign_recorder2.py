"""A second independent TriSpec recorder, written blind to our simulator and pipeline.

Written by a helper agent from the format contract alone (``/work/shared/trispec-format.md``),
importing nothing of ``trispec``, to test the pipeline on data it did not make itself. It has
its own physics and its own realities:

* its own friction laws, odd in the slip S (%): a "rational" peak
  ``f = fm * 2x / (1 + x^2)``, ``x = |S| / Sp``, and an odd log-normal
  ``fm * exp(-(ln|S| - ln Sp)^2 / c)`` (thesis Eq. 5.2 written differently);
* a 4-step slip programme (0 -> +Smax -> 0 -> -Smax -> 0), normal force set points of
  600-2500 N, the wheel lowered before and lifted after each cycle (short and long lifts,
  back-to-back cycles), speed profiles integrated to distance (constant, accelerating,
  braking, a station stop, a departure), counters ``floor(dist * ppm) + offset mod 2^32``
  wrapping;
* 1-2 Hz GPS in RD coordinates with DGPS -> GPS fallback and outages on curves (one to
  the end of a run on an arc), a switch flag;
* frame logs with dropped frames, camera-1 MJPG video in segments with a barcode of the
  frame number in every frame, a missing middle segment, a corrupt segment;
* headerless / LF-only logs, night calibration overriding the campaign one, and a
  ``run.toml`` contradicting the data (speeds, step, normal force it did not use).

Every generator writes the campaign to ``camp`` and its own truth (one row per cycle) to
``truth_csv``, which must lie beside the campaign, never inside it. Campaigns:
:func:`make_c1` (2 nights, 4 runs), :func:`make_c2` (mid-arc outage, missing and corrupt
AVI segments, a departure), :func:`make_c3` (short vs long wheel lifts, a departure),
:func:`make_c4` (32 km/h constant / accelerating / braking, an Fx zero drift).
"""

from __future__ import annotations

import math
import os

import numpy as np
import pandas as pd
from pyproj import Transformer

U32 = 2 ** 32
RD2WGS = Transformer.from_crs("EPSG:28992", "EPSG:4326", always_xy=True)

CAMPAIGN_CAL = dict(fx=250.0, fy=400.0, fz=800.0, mw_d=0.098, mw_ppr=1024, tw_d=0.880,
                    tw_ppr=5000, cor_ppm=1800.0)


def cal_toml(c):
    """Campaign ``calibration.toml`` text from the gains ``c``."""
    return f"""# campaign calibration (foreign recorder)
[force]
fx_newton_per_volt = {c['fx']}
fy_newton_per_volt = {c['fy']}
fz_newton_per_volt = {c['fz']}
[measuring_wheel]
diameter_m = {c['mw_d']}
encoder_pulses_per_rev = {c['mw_ppr']}
profile_radius_m = 0.050
[train_wheel]
diameter_m = {c['tw_d']}
encoder_pulses_per_rev = {c['tw_ppr']}
[cor_sensor]
pulses_per_m = {c['cor_ppm']}
[rail]
profile_radius_m = 0.300
[material]
youngs_modulus_pa = 2.1e11
poisson_ratio = 0.3
"""


def stamps(t_epoch, digits):
    """Epoch seconds -> 'YYYY-MM-DDTHH:MM:SS.f..Z' with ``digits`` fraction digits."""
    us = np.round(np.asarray(t_epoch) * 1e6).astype("int64")
    s = np.datetime_as_string(us.astype("datetime64[us]"), unit="us")
    cut = 20 + digits  # 'YYYY-MM-DDTHH:MM:SS.' is 20 chars
    return [x[:cut] + "Z" for x in s]


def write_log(path, header, t, cols, fmts, digits, crlf=True, with_header=True):
    """One tab-separated log: stamp then ``cols`` formatted by ``fmts`` (NaN -> empty)."""
    nl = "\r\n" if crlf else "\n"
    ts = stamps(t, digits)
    strcols = []
    for c, f in zip(cols, fmts, strict=True):
        strcols.append([("" if (isinstance(v, float) and math.isnan(v)) else format(v, f))
                        for v in c])
    with open(path, "w", newline="") as fh:
        if with_header:
            fh.write("# " + "\t".join(header) + nl)
        for i in range(len(ts)):
            fh.write(ts[i] + "\t" + "\t".join(sc[i] for sc in strcols) + nl)


# ---------------- friction laws (odd in S, S in %) ----------------
def law(S, kind, p):
    """The recorder's friction laws: ``'rational'`` peak or odd log-normal (else)."""
    S = np.asarray(S, float)
    a = np.abs(S)
    if kind == "rational":  # f = fm * 2x/(1+x^2), x=S/Sp ; max fm at Sp
        x = a / p["Sp"]
        f = p["fm"] * 2 * x / (1 + x * x)
    else:  # odd log-normal Eq.5.2: a*exp(-(ln|S|-b)^2/c)
        with np.errstate(divide="ignore"):
            lg = np.log(np.maximum(a, 1e-12)) - math.log(p["Sp"])
            f = np.where(a > 1e-9, p["fm"] * np.exp(-lg ** 2 / p["c"]), 0.0)
    return np.sign(S) * f


def keypoints(kind, p, smax):
    """True key points of a law on a fine slip grid up to ``smax``."""
    s = np.linspace(1e-4, smax, 200001)
    f = law(s, kind, p)
    i = int(np.argmax(f))
    fmax, smx = f[i], s[i]
    j = int(np.argmax(f >= 0.9 * fmax))
    half = float(law(smax / 2, kind, p))
    f15 = float(law(15.0, kind, p))
    d15 = float((law(15.0001, kind, p) - law(14.9999, kind, p)) / 0.0002)
    init = float(law(0.05, kind, p) / 0.05)
    return dict(cof_max=fmax, slip_at_cof_max=smx, cof_09max=f[j], slip_at_cof_09max=s[j],
                cof_half_slip=half, cof_15=f15, slope_15=d15, initial_slope_law=init)


def fclass(c):
    """Friction class of a ``cof_half_slip``."""
    return "low" if c < 0.07 else ("high" if c > 0.15 else "medium")


# ---------------- track geometry ----------------
class Track:
    """A track in RD metres from straights and arcs: ``segments`` (length_m, radius_m|None)."""

    def __init__(self, x0, y0, h0_deg, segments):
        ds = 0.5
        xs, ys, ss = [x0], [y0], [0.0]
        h = math.radians(h0_deg)
        s = 0.0
        for L, R in segments:
            n = int(round(L / ds))
            for _ in range(n):
                if R:
                    h += ds / R
                xs.append(xs[-1] + ds * math.cos(h))
                ys.append(ys[-1] + ds * math.sin(h))
                s += ds
                ss.append(s)
        self.s = np.array(ss)
        self.x = np.array(xs)
        self.y = np.array(ys)

    def pos(self, s):
        """RD x, y at distance ``s``."""
        return np.interp(s, self.s, self.x), np.interp(s, self.s, self.y)


def _write_avi(path, frame_numbers):
    import cv2

    vw = cv2.VideoWriter(path, cv2.VideoWriter_fourcc(*"MJPG"), 25.0, (640, 511))
    for fn in frame_numbers:
        vw.write(barcode_frame(int(fn)))
    vw.release()


# ---------------- one run ----------------
def make_run(rundir, spec, cal, rng, truth_rows, night, run, kin_dir=None):
    """Write one run into ``rundir`` and append its cycles' truth to ``truth_rows``.

    ``kin_dir``: where to save the fine kinematics (``.npz``) for a self-check; None: not
    saved. It must not be inside the campaign.
    """
    os.makedirs(rundir, exist_ok=True)
    t0 = spec["t0"]
    T = spec["T"]
    # fine time grid for kinematics
    dt = 1e-3
    tg = np.arange(0, T + 1.0, dt)
    v = spec["v"](tg)  # m/s
    dist = np.concatenate([[0], np.cumsum(0.5 * (v[1:] + v[:-1]) * dt)])
    # slip programme and Fz state
    S = np.zeros_like(tg)
    fz_on = np.zeros_like(tg)
    fcoef = np.zeros_like(tg)
    cycles = spec["cycles"]  # list of dict(ts, step, smax, kind, p)
    for c in cycles:
        ts, st, sm = c["ts"], c["step"], c["smax"]
        u = (tg - ts) / st
        m = (u >= 0) & (u < 4)
        prog = np.where(u < 1, u, np.where(u < 2, 2 - u,
                                           np.where(u < 3, -(u - 2), -(4 - u))))
        S[m] = sm * prog[m]
        fcoef[m] = law(S[m], c["kind"], c["p"])
        # wheel lowered 1.0 s before, lifted 0.6 s after, 0.25 s ramps
        down0, up0 = ts - c.get("pre", 1.0), ts + 4 * st + c.get("post", 0.6)
        fz_on = np.maximum(fz_on, np.clip((tg - down0) / 0.25, 0, 1)
                           * np.clip((up0 + 0.25 - tg) / 0.25, 0, 1))
    wheel = np.concatenate([[0], np.cumsum(0.5 * (v[1:] * (1 + S[1:] / 100)
                                                  + v[:-1] * (1 + S[:-1] / 100)) * dt)])

    # --- adcs 1000 Hz (real rate per spec), stamps with jitter
    fs_a = spec.get("fs_adcs", 1000.0)
    ta = np.arange(0, T, 1 / fs_a)
    Fz_set = spec["fz_set"]
    fzon = np.interp(ta, tg, fz_on)
    Fz = (Fz_set * fzon * (1 + 0.03 * rng.standard_normal(ta.size))
          + 0.02 * Fz_set * np.sin(2 * np.pi * 37 * ta) * fzon)
    f = np.interp(ta, tg, fcoef)
    Fx = f * Fz + 0.015 * Fz_set * rng.standard_normal(ta.size) * (0.3 + fzon)
    Fy = 0.01 * Fz_set * rng.standard_normal(ta.size)
    drift = spec.get("fx_drift_V_per_s", 0.0) * ta
    fxV = Fx / cal["fx"] + drift + 0.001 * rng.standard_normal(ta.size)
    fyV = Fy / cal["fy"]
    fzV = Fz / cal["fz"] + 0.001 * rng.standard_normal(ta.size)
    hdr = spec.get("headers", {})
    crlf = spec.get("crlf", True)
    write_log(os.path.join(rundir, "adcs.log"), ["utc", "fx_V", "fy_V", "fz_V"],
              t0 + ta + rng.uniform(0, 2e-4, ta.size),
              [fxV, fyV, fzV], [".5f"] * 3, 6, crlf, hdr.get("adcs", True))
    # --- counters 200 Hz
    tc = np.arange(0, T, 1 / spec.get("fs_cnt", 200.0))
    d_c = np.interp(tc, tg, dist)
    w_c = np.interp(tc, tg, wheel)
    mw_ppm = cal["mw_ppr"] / (math.pi * cal["mw_d"])
    off_w, off_c = spec["off_w"], spec["off_c"]
    wp = (np.floor(w_c * mw_ppm).astype("int64") + off_w) % U32
    cp = (np.floor(d_c * cal["cor_ppm"]).astype("int64") + off_c) % U32
    write_log(os.path.join(rundir, "counters.log"), ["utc", "wheel_pulses", "cor_pulses"],
              t0 + tc, [wp, cp], ["d", "d"], 3, crlf, hdr.get("counters", True))
    # --- tacho 100 Hz
    tt = np.arange(0, T, 1 / spec.get("fs_tacho", 100.0))
    d_t = np.interp(tt, tg, dist)
    tw_ppm = cal["tw_ppr"] / (math.pi * cal["tw_d"])
    tp = (np.floor(d_t * tw_ppm).astype("int64") + spec["off_t"]) % U32
    write_log(os.path.join(rundir, "tacho.log"), ["utc", "train_pulses", "distance_m"],
              t0 + tt, [tp, np.round(d_t, 2)], ["d", ".2f"], 2, crlf, hdr.get("tacho", True))
    # --- GPS
    trk = spec.get("track")
    gps = spec.get("gps")
    if gps:
        tq = np.arange(0.3, T, 1 / gps["hz"])
        sx, sy = trk.pos(np.interp(tq, tg, dist))
        fix = np.full(tq.size, 2)
        for a, b in gps.get("gps_only", []):
            fix[(tq >= a) & (tq < b)] = 1
        for a, b in gps.get("outage", []):
            fix[(tq >= a) & (tq < b)] = 0
        sig = np.where(fix == 2, 0.4, 2.0)
        gx = sx + sig * rng.standard_normal(tq.size)
        gy = sy + sig * rng.standard_normal(tq.size)
        gx = np.where(fix == 0, np.nan, gx)
        gy = np.where(fix == 0, np.nan, gy)
        sw = np.zeros(tq.size, int)
        for a, b in gps.get("switch", []):
            sw[(tq >= a) & (tq < b)] = 1
        write_log(os.path.join(rundir, "wissel.gpslog"),
                  ["utc", "rd_x_m", "rd_y_m", "fix", "switch"], t0 + tq,
                  [gx, gy, fix, sw], [".2f", ".2f", "d", "d"], 1, crlf, hdr.get("gps", True))
    # --- frame logs + video
    frames = {}
    for cam, cs in spec.get("cams", {}).items():
        nfr = int(T * 25)
        n = np.arange(nfr)
        tf = 0.011 + n / 25.0
        keep = np.ones(nfr, bool)
        for a, b in cs.get("drop", []):
            keep[a:b] = False
        n, tf = n[keep], tf[keep]
        frames[cam] = (n, tf)
        write_log(os.path.join(rundir, f"{cam}.log"), ["utc", "frame"], t0 + tf, [n], ["d"], 3,
                  crlf, cs.get("header", True))
        if cs.get("avi"):
            d = os.path.join(rundir, str(cam))
            os.makedirs(d, exist_ok=True)
            seglen = cs.get("seglen", 750)
            nseg = int(math.ceil(n.size / seglen))
            for k in range(nseg):
                fr = n[k * seglen:(k + 1) * seglen]
                if k in cs.get("missing_segments", []):
                    continue
                if k in cs.get("corrupt_segments", []):
                    junk = bytes(rng.integers(0, 256, 20000, dtype=np.uint8))
                    with open(os.path.join(d, f"{k:03d}.avi"), "wb") as fh:
                        fh.write(b"RIFF\x00\x10\x00\x00AVI LIST" + junk)
                    continue
                _write_avi(os.path.join(d, f"{k:03d}.avi"), fr)
    # --- run.toml (lies)
    if spec.get("runtoml"):
        with open(os.path.join(rundir, "run.toml"), "w") as fh:
            fh.write(spec["runtoml"])
    # --- truth
    for k, c in enumerate(cycles):
        ts, te = c["ts"], c["ts"] + 4 * c["step"]
        kp = keypoints(c["kind"], c["p"], c["smax"])
        row = dict(night=night, run=run, k=k + 1, start_utc=stamps([t0 + ts], 6)[0],
                   stop_utc=stamps([t0 + te], 6)[0], t_start=t0 + ts, t_stop=t0 + te,
                   duration_s=4 * c["step"], step_s=c["step"],
                   distance_m=float(np.interp(te, tg, dist) - np.interp(ts, tg, dist)),
                   train_speed_kmh=float(np.interp(ts, tg, v) * 3.6), slip_max_pct=c["smax"],
                   law=c["kind"], fm=c["p"]["fm"], Sp=c["p"]["Sp"],
                   lawc=c["p"].get("c", np.nan), fz_set=Fz_set)
        row.update(kp)
        row["friction_class"] = fclass(kp["cof_half_slip"])
        if trk is not None and gps:
            x, y = trk.pos(np.interp(ts, tg, dist))
            lon, lat = RD2WGS.transform(x, y)
            row.update(lat=lat, lon=lon, rd_x=x, rd_y=y)
            row["gps_outage"] = any(a <= ts < b for a, b in gps.get("outage", []))
        else:
            row.update(lat=np.nan, lon=np.nan, gps_outage=False)
        for cam in (1, 2, 3):
            if cam in frames:
                n, tf = frames[cam]
                m = (tf >= ts) & (tf <= te)
                row[f"frame{cam}_start"] = int(n[m][0])
                row[f"frame{cam}_stop"] = int(n[m][-1])
                row[f"frames{cam}_logged"] = int(m.sum())
            else:
                row[f"frame{cam}_start"] = row[f"frame{cam}_stop"] = ""
        if 1 in spec.get("cams", {}) and spec["cams"][1].get("avi"):
            cs = spec["cams"][1]
            n, tf = frames[1]
            seglen = cs.get("seglen", 750)
            m = (tf >= ts) & (tf <= te)
            idx = np.nonzero(m)[0]
            segs = set((idx // seglen).tolist())
            missing = set(cs.get("missing_segments", []))
            bad = missing | set(cs.get("corrupt_segments", []))
            row["clip_frames_expected"] = int(sum(1 for i in idx if (i // seglen) not in bad))
            row["clip_avail"] = " ".join(str(int(n[i])) for i in idx if (i // seglen) not in bad)
            row["clip_all"] = " ".join(str(int(n[i])) for i in idx)
            row["clip_in_missing_segment"] = bool(segs & missing)
            row["clip_after_missing"] = bool(any(s > min(missing or {10 ** 9}) for s in segs))
        truth_rows.append(row)
    if kin_dir is not None:
        np.savez_compressed(os.path.join(kin_dir, f"kin_{night}_{run}.npz"),
                            tg=tg[::10], v=v[::10], dist=dist[::10], S=S[::10], f=fcoef[::10])


def barcode_frame(fn):
    """A 640x511 frame with frame number ``fn`` as a 16-bit barcode (rows 236-276)."""
    import cv2

    img = np.full((511, 640, 3), 90, np.uint8)
    # 16-bit barcode, blocks 36x40 starting at x=32, rows 236..276
    for b in range(16):
        bit = (fn >> (15 - b)) & 1
        x = 32 + b * 36
        img[236:276, x:x + 36] = 250 if bit else 10
    cv2.putText(img, f"{fn}", (250, 400), cv2.FONT_HERSHEY_SIMPLEX, 2.0, (255, 255, 255), 3)
    return img


def decode_barcode(img):
    """Frame number of a frame written by :func:`barcode_frame`."""
    row = img[256, :, :].mean(axis=1) if img.ndim == 3 else img[256]
    fn = 0
    for b in range(16):
        x = 32 + b * 36 + 18
        fn = (fn << 1) | int(row[x - 8:x + 8].mean() > 130)
    return fn


def cyc_list(starts, step, smaxes, kinds, params, **kw):
    """Cycle dicts from parallel lists of starts, Smax, law kinds and law parameters."""
    return [dict(ts=s, step=step, smax=sm, kind=k, p=p, **kw)
            for s, sm, k, p in zip(starts, smaxes, kinds, params, strict=True)]


def P(fm, Sp, c=None):
    """Law parameters (``c`` only for the log-normal)."""
    return dict(fm=fm, Sp=Sp, **({"c": c} if c else {}))


def _campaign(camp):
    os.makedirs(camp, exist_ok=True)
    with open(os.path.join(camp, "calibration.toml"), "w") as fh:
        fh.write(cal_toml(CAMPAIGN_CAL))


def _check_truth_outside(camp, truth_csv):
    c = os.path.abspath(camp) + os.sep
    if os.path.abspath(truth_csv).startswith(c):
        raise ValueError("the truth must lie beside the campaign, not inside it")


def _epoch(s):
    return pd.Timestamp(s).timestamp()


def make_c1(camp, truth_csv, seed=7, kin_dir=None):
    """Campaign C1: 2 nights, 4 runs.

    Night A (its own fz gain): 231507 at 80 km/h on a 1500 m arc, 600 N, 1 Hz GPS with a
    DGPS->GPS fallback and an outage from 50 s to the end of the run on the arc, a switch,
    camera 1 video with dropped frames and the middle segment missing, camera 2 log only;
    233010 a station stop at 2500 N, odd log-normal law, 2 Hz GPS outage at the station,
    headerless frame logs. Night B: 001200 headerless LF logs without GPS or video at
    100 km/h; 002000 accelerating 50->90 km/h, camera 1 video clean, camera 3 log.
    Every ``run.toml`` contradicts the data.
    """
    _check_truth_outside(camp, truth_csv)
    rng = np.random.default_rng(seed)
    _campaign(camp)
    rows = []

    # ---------- night A: override fz gain
    nA = "2026-10-14_hoekselijn"
    calA = dict(CAMPAIGN_CAL, fz=1000.0)
    os.makedirs(os.path.join(camp, nA), exist_ok=True)
    with open(os.path.join(camp, nA, "calibration.toml"), "w") as fh:
        fh.write("[force]\nfz_newton_per_volt = 1000.0\n")
    # run A1: 80 km/h constant on a curve, 1 Hz GPS with DGPS->GPS fallback and 40 s
    # outage on the arc to the end of the run
    v80 = 80 / 3.6
    trkA1 = Track(80500.0, 441200.0, 30.0, [(300, None), (2500, 1500.0), (300, None)])
    cA1 = cyc_list([8.0, 20.0, 34.0, 40.0, 46.0, 62.0, 76.0], 1.5,
                   [10, 10, 12, 12, 12, 10, 10], ["rational"] * 7,
                   [P(0.30, 3.0), P(0.12, 2.5), P(0.05, 2.0), P(0.20, 4.0), P(0.11, 3.0),
                    P(0.35, 2.0), P(0.045, 1.5)], pre=1.0, post=0.6)
    # back to back: cycles at 34,40,46 (6 s each) -> the wheel stays down between them
    specA1 = dict(cycles=cA1, t0=_epoch("2026-10-14T23:15:07.250Z"), T=90.0,
                  v=lambda t: np.full_like(t, v80),
                  fz_set=600.0, off_w=4294967295 - 600000, off_c=123456789, off_t=4294000000,
                  track=trkA1,
                  gps=dict(hz=1.0, gps_only=[(10, 30)], outage=[(50, 90)],
                           switch=[(70, 72)]),
                  cams={1: dict(avi=True, seglen=750, drop=[(300, 304), (1230, 1233)],
                                missing_segments=[1], header=True),
                        2: dict(avi=False, header=True)},
                  runtoml='track = "hoekselijn"\ndirection = "west"\ntrain_speed_kmh = 120\n'
                          'delta_v_kmh = 5\nstep_s = 2.0\nnormal_force_n = 1500\n')
    make_run(os.path.join(camp, nA, "231507"), specA1, calA, rng, rows, nA, "231507", kin_dir)

    # run A2: station stop, 2500 N, step 1.25, odd-lognormal law, 2 Hz GPS outage 25 s at
    # the station
    def vA2(t):
        v1, v2 = 75 / 3.6, 60 / 3.6
        a_b, a_a = 0.7, 0.5
        tb0 = 28.0
        tb1 = tb0 + v1 / a_b
        ts1 = tb1 + 12.0
        ta1 = ts1 + v2 / a_a
        return np.where(t < tb0, v1, np.where(t < tb1, v1 - a_b * (t - tb0),
                                              np.where(t < ts1, 0.0,
                                                       np.where(t < ta1, a_a * (t - ts1), v2))))
    # tb1 = 28+29.76=57.76 ; ts1=69.76 ; ta1=103.1 -> T=115
    trkA2 = Track(92000.0, 437500.0, -60.0, [(800, None), (2000, -900.0), (500, None)])
    cA2 = cyc_list([6.0, 14.0, 30.0, 40.0, 84.0, 92.0, 106.0], 1.25, [15] * 7,
                   ["lognormal"] * 7,
                   [P(0.28, 3.0, 3.0), P(0.14, 2.5, 2.5), P(0.06, 2.0, 2.0), P(0.22, 3.5, 3.5),
                    P(0.10, 3.0, 4.0), P(0.32, 2.5, 3.0), P(0.05, 1.8, 2.5)], pre=0.8, post=0.5)
    specA2 = dict(cycles=cA2, t0=_epoch("2026-10-14T23:30:10.5Z"), T=115.0, v=vA2,
                  fz_set=2500.0, off_w=17, off_c=4294967000, off_t=3000000000, track=trkA2,
                  gps=dict(hz=2.0, gps_only=[(20, 45)], outage=[(52, 77)]),
                  cams={1: dict(avi=False, header=False), 2: dict(avi=False, header=False),
                        3: dict(avi=False, header=False)},
                  runtoml='track = "hoekselijn"\ndirection = "east"\ntrain_speed_kmh = 80\n'
                          'delta_v_kmh = 8\nstep_s = 1.5\nnormal_force_n = 600\n')
    make_run(os.path.join(camp, nA, "233010"), specA2, calA, rng, rows, nA, "233010", kin_dir)
    # ---------- night B (campaign calibration only)
    nB = "2026-10-15_zeeuwselijn"
    # run B1: only adcs+counters+tacho, headerless, LF endings, step 1.0, 100 km/h
    cB1 = cyc_list([5.0, 15.0, 22.0, 35.0, 47.0], 1.0, [8, 8, 20, 20, 8], ["rational"] * 5,
                   [P(0.25, 2.0), P(0.13, 2.0), P(0.06, 3.0), P(0.22, 5.0), P(0.14, 1.5)],
                   pre=1.0, post=0.6)
    specB1 = dict(cycles=cB1, t0=_epoch("2026-10-15T00:12:00.0Z"), T=55.0,
                  v=lambda t: np.full_like(t, 100 / 3.6),
                  fz_set=2500.0, off_w=4294960000, off_c=5, off_t=4294967000, track=None,
                  gps=None, cams={}, headers=dict(adcs=False, counters=False, tacho=False),
                  crlf=False)
    make_run(os.path.join(camp, nB, "001200"), specB1, CAMPAIGN_CAL, rng, rows, nB, "001200",
             kin_dir)
    # run B2: accelerating 50->90 km/h, step 2.0, 600 N, video cam1 clean + cam3 log,
    # GPS 1 Hz
    trkB2 = Track(31000.0, 390000.0, 110.0, [(3000, None)])
    cB2 = cyc_list([6.0, 20.0, 36.0, 50.0], 2.0, [10, 10, 10, 10], ["lognormal"] * 4,
                   [P(0.30, 2.7, 3.0), P(0.12, 2.0, 3.0), P(0.20, 3.0, 2.0), P(0.04, 2.0, 3.0)],
                   pre=1.0, post=0.6)
    specB2 = dict(cycles=cB2, t0=_epoch("2026-10-15T00:20:00.125Z"), T=62.0,
                  v=lambda t: (50 + 40 * np.clip(t / 60, 0, 1)) / 3.6, fz_set=600.0, off_w=99,
                  off_c=4294967290, off_t=12345, track=trkB2,
                  gps=dict(hz=1.0, gps_only=[], outage=[]),
                  cams={1: dict(avi=True, seglen=500, header=False),
                        3: dict(avi=False, header=True)},
                  fx_drift_V_per_s=0.0,
                  runtoml="step_s = 1.5\nnormal_force_n = 2500\ntrain_speed_kmh = 108\n")
    make_run(os.path.join(camp, nB, "002000"), specB2, CAMPAIGN_CAL, rng, rows, nB, "002000",
             kin_dir)
    df = pd.DataFrame(rows)
    df.to_csv(truth_csv, index=False)
    return df


def make_c2(camp, truth_csv, seed=7, kin_dir=None):
    """Campaign C2: a 90 km/h S-curve with a 2 Hz GPS outage in the middle of the left
    arc (the fix returns), 2 missing + 1 corrupt AVI segment, and a departure 0->100 km/h.
    Seed 7: the recorder's command line passed its default 7, not the 11 of its function.
    """
    _check_truth_outside(camp, truth_csv)
    rng = np.random.default_rng(seed)
    _campaign(camp)
    rows = []
    n1 = "2026-11-02_utrecht"
    trk = Track(136000.0, 455000.0, 75.0,
                [(200, None), (1400, 1200.0), (1400, -1200.0), (300, None)])
    cyc = cyc_list([10.0, 30.0, 50.0, 56.0, 62.0, 68.0, 86.0], 1.5, [12] * 7, ["rational"] * 7,
                   [P(0.28, 3.0), P(0.12, 2.0), P(0.05, 2.0), P(0.22, 3.5), P(0.13, 3.0),
                    P(0.30, 2.5), P(0.045, 2.0)])
    spec = dict(cycles=cyc, t0=_epoch("2026-11-02T22:05:33.4Z"), T=96.0,
                v=lambda t: np.full_like(t, 25.0),
                fz_set=1500.0, off_w=4294967000, off_c=4000000000, off_t=4294967290, track=trk,
                gps=dict(hz=2.0, gps_only=[(15, 40)], outage=[(44, 76)]),
                cams={1: dict(avi=True, seglen=250, drop=[(249, 252), (548, 551), (1701, 1703)],
                              missing_segments=[2, 5], corrupt_segments=[7], header=False),
                      2: dict(avi=False, header=True), 3: dict(avi=False, header=False)},
                runtoml='track = "utrecht-arnhem"\nstep_s = 1.0\nnormal_force_n = 600\n'
                        'delta_v_kmh = 20\ntrain_speed_kmh = 60\n')
    make_run(os.path.join(camp, n1, "220533"), spec, CAMPAIGN_CAL, rng, rows, n1, "220533",
             kin_dir)
    trk2 = Track(137500.0, 456200.0, 10.0, [(2500, None)])
    cyc2 = cyc_list([16.0, 24.0, 32.0, 40.0, 48.0], 1.5, [10] * 5, ["lognormal"] * 5,
                    [P(0.25, 2.5, 3.0), P(0.12, 2.0, 3.0), P(0.05, 2.0, 3.0), P(0.30, 3.0, 2.5),
                     P(0.10, 2.5, 3.5)])
    spec2 = dict(cycles=cyc2, t0=_epoch("2026-11-02T22:20:00.0Z"), T=56.0,
                 v=lambda t: np.minimum(0.8 * np.maximum(t - 5.0, 0), 100 / 3.6), fz_set=600.0,
                 off_w=1, off_c=2, off_t=3, track=trk2, gps=dict(hz=1.0, gps_only=[], outage=[]),
                 cams={1: dict(avi=False, header=True)})
    make_run(os.path.join(camp, n1, "222000"), spec2, CAMPAIGN_CAL, rng, rows, n1, "222000",
             kin_dir)
    df = pd.DataFrame(rows)
    df.to_csv(truth_csv, index=False)
    return df


def make_c3(camp, truth_csv, seed=5, kin_dir=None):
    """Campaign C3, the normal-force / Fx-zero bias: 600 N, odd log-normal law; 000100
    short wheel lifts (0.4 s) at 80 km/h, 000200 long lifts (4.4 s) at 80 km/h, 000300 a
    departure (0.8 m/s^2 to 100 km/h) with long lifts.
    """
    _check_truth_outside(camp, truth_csv)
    rng = np.random.default_rng(seed)
    _campaign(camp)
    rows = []
    n = "2026-11-03_gaps"
    pars = [P(0.25, 2.5, 3.0), P(0.12, 2.0, 3.0), P(0.30, 3.0, 2.5), P(0.10, 2.5, 3.5),
            P(0.25, 2.5, 3.0)]
    base = dict(fz_set=600.0, off_w=1, off_c=2, off_t=3,
                track=Track(137500.0, 456200.0, 10.0, [(4000, None)]),
                gps=dict(hz=1.0, gps_only=[], outage=[]), cams={})
    runs = [("000100", lambda t: np.full_like(t, 80 / 3.6), [10, 18, 26, 34, 42]),
            ("000200", lambda t: np.full_like(t, 80 / 3.6), [10, 22, 34, 46, 58]),
            ("000300", lambda t: np.minimum(0.8 * np.maximum(t - 5.0, 0), 100 / 3.6),
             [16, 28, 40, 52, 64])]
    for run, v, starts in runs:
        cyc = cyc_list(starts, 1.5, [10] * 5, ["lognormal"] * 5, pars, pre=1.0, post=0.6)
        spec = dict(base, cycles=cyc, t0=_epoch(f"2026-11-03T01:{run[2:4]}:00.0Z"),
                    T=starts[-1] + 9.0, v=v)
        make_run(os.path.join(camp, n, run), spec, CAMPAIGN_CAL, rng, rows, n, run, kin_dir)
    df = pd.DataFrame(rows)
    df.to_csv(truth_csv, index=False)
    return df


def make_c4(camp, truth_csv, seed=9, kin_dir=None):
    """Campaign C4, the Fx-zero bias under acceleration: 1000 N, one cycle at t = 20 s
    through 32 km/h: 000101 constant, 000102 accelerating (+0.8 m/s^2), 000103 braking
    (-0.8 m/s^2), 000104 constant with the odd log-normal law (initial slope ~0); 000105
    four cycles at 80 km/h with an Fx zero drift of 0.4 mV/s (0.1 N/s).
    """
    _check_truth_outside(camp, truth_csv)
    rng = np.random.default_rng(seed)
    _campaign(camp)
    rows = []
    n = "2026-11-04_accel"
    base = dict(fz_set=1000.0, off_w=7, off_c=8, off_t=9,
                track=Track(137500.0, 456200.0, 10.0, [(4000, None)]),
                gps=dict(hz=1.0, gps_only=[], outage=[]), cams={})
    pars = [P(0.20, 3.0)]
    vc = 32 / 3.6
    runs = [("000101", lambda t: np.full_like(t, vc), 0.0),
            ("000102", lambda t: np.maximum(vc + 0.8 * (t - 20.0), 0.5), 0.0),
            ("000103", lambda t: np.maximum(vc - 0.8 * (t - 20.0), 1.0), 0.0),
            ("000104", lambda t: np.full_like(t, vc), 0.0),
            ("000105", lambda t: np.full_like(t, 80 / 3.6), 0.0004)]
    for run, v, drift in runs:
        st = [20.0] if run != "000105" else [10.0, 30.0, 50.0, 70.0]
        if run == "000104":  # constant speed, lognormal (initial slope ~0) for comparison
            cyc = cyc_list(st, 1.5, [10], ["lognormal"], [P(0.20, 3.0, 3.0)], pre=1.0, post=0.6)
        else:
            cyc = cyc_list(st, 1.5, [10] * len(st), ["rational"] * len(st), pars * len(st),
                           pre=1.0, post=0.6)
        spec = dict(base, cycles=cyc, t0=_epoch(f"2026-11-04T02:{run[3:5]}:00.0Z"),
                    T=st[-1] + 9.0, v=v, fx_drift_V_per_s=drift)
        make_run(os.path.join(camp, n, run), spec, CAMPAIGN_CAL, rng, rows, n, run, kin_dir)
    df = pd.DataFrame(rows)
    df.to_csv(truth_csv, index=False)
    return df
