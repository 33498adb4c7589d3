"""Simulate one START..STOP run: signals, realities, log bytes and ground truth."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from . import physics as ph
from . import textlog as tl
from .config import (
    STAMP_LOGS,
    CurveClass,
    NightSpec,
    Realities,
    RecorderSettings,
    SimConfig,
)
from .tracks import Track, rd_to_wgs84

__all__ = ["RunSpec", "RunOutput", "simulate_run", "plan_stamps", "aux_rng", "LOG_COLUMNS",
           "STAMP_KEYS"]

LOG_COLUMNS = {
    "adcs.log": ("utc", "fx_V", "fy_V", "fz_V"),
    "counters.log": ("utc", "wheel_pulses", "cor_pulses"),
    "tacho.log": ("utc", "train_pulses", "distance_m"),
    "wissel.gpslog": ("utc", "rd_x_m", "rd_y_m", "fix", "switch"),
    "1.log": ("utc", "frame"),
    "2.log": ("utc", "frame"),
    "3.log": ("utc", "frame"),
}
SIGNAL_LOGS = ("adcs.log", "counters.log", "tacho.log", "wissel.gpslog")
FRAME_LOGS = ("1.log", "2.log", "3.log")
# samples of the 1 kHz master grid per line
DECIMATION = {"adcs.log": 1, "counters.log": 5, "tacho.log": 10, "wissel.gpslog": 100,
              "1.log": 40, "2.log": 40, "3.log": 40}
# short names of the signal logs in the truth columns (stamps_<key>, ...)
STAMP_KEYS = {"adcs.log": "adcs", "counters.log": "counters", "tacho.log": "tacho",
              "wissel.gpslog": "gps"}
U32 = 2**32
V_LIMIT = 10.0  # charge-amplifier output limit [V]
DOWN = 0.5  # wheel-down threshold on the Fz envelope (fraction of the set point)


@dataclass
class RunSpec:
    """Everything fixed for one run before its signals are drawn."""

    night: NightSpec
    run_index: int
    run_name: str
    start_us: int  # recording start, microseconds since 1970 UTC
    duration_s: float
    track: Track
    direction: int
    s0_m: float
    calibration: dict
    realities: Realities
    night_index: int = 0
    recorder: RecorderSettings | None = None  # None: cfg.recorder_for(night, run_index)
    stamps: dict | None = None  # log -> plan (see plan_stamps); None: drawn here


def aux_rng(seed: int, night_index: int, run_index: int, purpose: int) -> np.random.Generator:
    """Generator of a feature added after the run generator's draws were fixed.

    New features draw from these so that a configuration which does not use them gives
    the same bytes as before they existed.
    """
    return np.random.default_rng([int(seed), int(night_index), int(run_index), 104729,
                                  int(purpose)])


def plan_stamps(night: NightSpec, run_index: int, realities: Realities,
                rng: np.random.Generator) -> dict:
    """Stamp kind, millisecond stamping and jitter of every log of one run.

    Parameters
    ----------
    night : NightSpec
        The run's night (its ``log_stamps`` / ``millisecond_logs`` overrides apply).
    run_index : int
        Index of the run in its night.
    realities : Realities
        The run's realities (``time_jitter``, ``sampling_jitter``,
        ``millisecond_stamps``).
    rng : numpy.random.Generator
        Generator for the random choices (not the run generator; see :func:`aux_rng`).

    Returns
    -------
    dict
        ``{log_name: {"kind": str, "millisecond": bool, "sigma_us": float}}`` for every
        log of :data:`LOG_COLUMNS`.  ``kind`` is one of ``config.STAMP_KINDS``: only
        ``time_jitter`` on gives ``stamp_jitter`` to every log; only
        ``sampling_jitter`` on gives ``sampling_jitter`` to the signal logs (frame logs
        exact); both on give each signal log one of the two at random, counters.log
        and tacho.log different ones (frame logs ``stamp_jitter``).  Then
        ``night.log_stamps[run_index]`` replaces the kinds of the logs it names.
        ``millisecond`` is set on ``night.millisecond_logs[run_index]`` if given, else,
        with ``millisecond_stamps`` on, on one of counters.log / tacho.log at random,
        the one that is not ``sampling_jitter`` when the other is.
        ``sigma_us`` is the sigma of the sample-time error of a ``sampling_jitter`` log
        (U(200, 800) us; 50 us for adcs.log), 0 otherwise.
    """
    tj, sj = realities.time_jitter, realities.sampling_jitter
    frame_kind = "stamp_jitter" if tj else "exact"
    if tj and sj:
        pick = rng.integers(0, 2, len(STAMP_LOGS))
        i_c, i_t = STAMP_LOGS.index("counters.log"), STAMP_LOGS.index("tacho.log")
        pick[i_t] = 1 - pick[i_c]
        kinds = {n: ("stamp_jitter", "sampling_jitter")[int(k)]
                 for n, k in zip(STAMP_LOGS, pick, strict=True)}
    else:
        kinds = dict.fromkeys(STAMP_LOGS, "sampling_jitter" if sj else frame_kind)
    kinds.update((night.log_stamps or {}).get(run_index, {}))
    if night.millisecond_logs is not None and run_index in night.millisecond_logs:
        ms = set(night.millisecond_logs[run_index])
    elif realities.millisecond_stamps:
        # a millisecond logger is a steady clock read coarsely: where the run also has
        # irregularly sampled logs, it is the other one (millisecond stamps of irregular
        # samples lose the timing for good; ask for them with ``millisecond_logs``)
        draw = int(rng.integers(0, 2))
        pool = [n for n in ("counters.log", "tacho.log") if kinds[n] != "sampling_jitter"]
        pool = pool or ["counters.log", "tacho.log"]
        ms = {pool[draw % len(pool)]}
    else:
        ms = set()
    plan = {}
    for name in LOG_COLUMNS:
        kind = kinds.get(name, frame_kind)
        sigma = 0.0
        if kind == "sampling_jitter":
            sigma = 50.0 if name == "adcs.log" else float(rng.uniform(200.0, 800.0))
        plan[name] = {"kind": kind, "millisecond": name in ms, "sigma_us": sigma}
    return plan


@dataclass
class RunOutput:
    """Bytes of the run's files, frames to encode, and the truth rows."""

    files: dict[str, bytes] = field(default_factory=dict)
    frames: dict[int, dict] = field(default_factory=dict)  # cam -> {numbers, t, odo}
    video_plan: dict = field(default_factory=dict)  # cam -> {"absent": bool, ...}
    cycles: list[dict] = field(default_factory=list)
    run_row: dict = field(default_factory=dict)
    applied: set = field(default_factory=set)


def _draw_params(rng, cls: CurveClass, n):
    a = np.maximum(rng.normal(cls.a, cls.a_sd, n), 0.02)
    b = rng.normal(cls.b, cls.b_sd, n)
    c = np.maximum(rng.normal(cls.c, cls.c_rel_sd * cls.c, n), 1.0)
    return a, b, c


def _class_sequence(rng, names, n):
    """Class of each cycle: a Markov chain that stays in its class with p = 0.7."""
    out = []
    cur = rng.integers(len(names))
    for _ in range(n):
        if rng.random() > 0.7:
            cur = rng.integers(len(names))
        out.append(names[cur])
    return out


def _iso(us: int) -> str:
    s = np.datetime_as_string(np.datetime64(int(us), "us"), unit="us")
    return f"{s}Z"


def simulate_run(cfg: SimConfig, spec: RunSpec, rng: np.random.Generator) -> RunOutput:
    """Simulate one run; see :mod:`trispec.simulator` for the model.

    Parameters
    ----------
    cfg : SimConfig
        The campaign configuration (curve classes, video settings).
    spec : RunSpec
        The run: its realities, recorder settings (``spec.recorder``; default
        ``cfg.recorder_for``) and stamp plan (``spec.stamps``; default drawn with
        :func:`plan_stamps`).
    rng : numpy.random.Generator
        The run generator (every draw of the features older than the stamp plan).

    Returns
    -------
    RunOutput
    """
    R = spec.realities
    out = RunOutput()
    ap = out.applied
    rec = spec.recorder or cfg.recorder_for(spec.night, spec.run_index)
    stamps = spec.stamps
    if stamps is None:
        stamps = plan_stamps(spec.night, spec.run_index, R,
                             aux_rng(cfg.seed, spec.night_index, spec.run_index, 0))
    step = rec.step_s
    P = 4.0 * step
    T = float(spec.duration_s)
    dvk = rec.delta_v_kmh + rng.uniform(-rec.delta_v_spread_kmh, rec.delta_v_spread_kmh)
    Fn = rec.normal_force_n
    cal = spec.calibration
    gx = cal["force"]["fx_newton_per_volt"]
    gy = cal["force"]["fy_newton_per_volt"]
    gz = cal["force"]["fz_newton_per_volt"]
    D_mw = cal["measuring_wheel"]["diameter_m"]
    ppr_mw = cal["measuring_wheel"]["encoder_pulses_per_rev"]
    D_tw = cal["train_wheel"]["diameter_m"]
    ppr_tw = cal["train_wheel"]["encoder_pulses_per_rev"]
    cor_ppm = cal["cor_sensor"]["pulses_per_m"]

    # ---------------------------------------------------------------- timeline
    if R.partial_cycles:
        ap.add("partial_cycles")
        c0 = -rng.uniform(0.25 * P, 0.75 * P)
        # the recording stops at STOP (power cut), moved into the middle half of a cycle
        k = math.floor((T - c0) / P)
        t_end = c0 + k * P + min(max(T - c0 - k * P, 0.25 * P), 0.75 * P)
        n_cyc = k + 1
        lower = None
        final_lift = None
    else:
        c0 = rng.uniform(1.2, 2.0)
        n_cyc = max(1, math.ceil((T - c0) / P))
        last_end = c0 + n_cyc * P
        t_end = last_end + rng.uniform(0.7, 1.0)
        lower = c0 - 0.55
        final_lift = last_end + 0.2
    N = int(round(t_end * 1000.0))
    t = np.arange(N) * 1e-3
    starts = c0 + P * np.arange(n_cyc)
    stops = starts + P

    # ---------------------------------------------------------------- speed
    kt, kv, stop = ph.speed_profile(T, rec.train_speed_kmh, R.speed_changes, rng)
    if len(kt) > 1:
        ap.add("speed_changes")
    vt = ph.smooth_knots(t, kt, kv) * ph.KMH  # m/s
    dv, kidx = ph.dv_programme(t, c0, n_cyc, step, dvk * ph.KMH)
    vw = np.maximum(vt + dv, 0.0)
    odo = np.concatenate([[0.0], np.cumsum(0.5 * (vt[1:] + vt[:-1]) * 1e-3)])
    wheel_rev = np.concatenate([[0.0], np.cumsum(0.5 * (vw[1:] + vw[:-1]) * 1e-3)]) / (np.pi * D_mw)

    # ---------------------------------------------------------------- wheel envelope
    env = np.ones(N)
    if lower is not None:
        env = np.minimum(env, np.clip((t - lower) / 0.3, 0, 1))
        env = np.minimum(env, 1 - np.clip((t - final_lift) / 0.25, 0, 1))

    def near_boundary(time_s, margin=0.25):
        ph_ = (time_s - c0) % P
        return ph_ < margin or ph_ > P - margin

    lifts = []  # (a, b) wheel-up intervals
    if stop is not None:
        # operator lifts before the speed falls below ~40 km/h, lowers after it is back
        tb, ts0, ts1, ta = stop
        sel_dec = (t >= tb) & (t <= ts0)
        a = t[sel_dec][np.argmax(vt[sel_dec] < 48.0 * ph.KMH)]
        sel_acc = (t >= ts1) & (t <= ta)
        b = t[sel_acc][np.argmax(vt[sel_acc] > 45.0 * ph.KMH)] + 0.5
        while near_boundary(a) or near_boundary(a + 0.3):
            a -= 0.3
        while near_boundary(b) or near_boundary(b - 0.3):
            b += 0.3
        lifts.append((a, b, "station"))
    switches = []  # (t_on, duration)
    complete = (starts >= 0) & (stops <= t_end)

    def free_cycles():
        """Complete cycles fully down so far and above 40 km/h."""
        res = []
        for i in np.nonzero(complete)[0]:
            sl = slice(int(starts[i] * 1000), int(stops[i] * 1000))
            e = env[sl]
            for (a_, b_, _) in lifts:
                e = np.minimum(e, ph.lift_factor(t[sl], a_, b_, 0.1))
            if e.min() >= 0.99 and vt[sl].min() > 40 * ph.KMH:
                res.append(int(i))
        return res

    used = set()
    if R.wheel_lifts:
        free = [i for i in free_cycles() if i not in used]
        rng.shuffle(free)
        # operator lift over one (two in long runs) whole cycle(s)
        if len(free) >= 6:
            m = 2 if len(free) >= 20 else 1
            i = free.pop()
            if i + m - 1 < n_cyc and all(j in free or j == i for j in range(i, i + m)):
                for j in range(i, i + m):
                    used.add(j)
                    if j in free:
                        free.remove(j)
                lifts.append((starts[i] - 0.45, starts[i] + m * P + 0.45, "operator"))
            ap.add("wheel_lifts")
        # switch-detector lifts in the middle of cycles
        n_sw = max(1, len(free) // 10) if free else 0
        for _ in range(n_sw):
            if not free:
                break
            i = free.pop()
            used.add(i)
            dur = rng.uniform(0.5, 1.5)
            ton = starts[i] + rng.uniform(1.0, P - 1.2 - dur)
            switches.append((ton, rng.uniform(1.0, 2.0)))
            lifts.append((ton + 0.1, ton + 0.1 + dur + 0.2, "switch"))
            ap.add("wheel_lifts")
    for (a_, b_, _) in lifts:
        env = np.minimum(env, ph.lift_factor(t, a_, b_, 0.1))
    # switches that do not lift the wheel (detector flag only)
    n_plain = int(T // 15) + 1
    for ton in rng.uniform(0, t_end - 2.0, n_plain):
        switches.append((float(ton), rng.uniform(1.0, 2.0)))

    # saturation and long gap: cycles that are otherwise valid
    free = [i for i in free_cycles() if i not in used]
    rng.shuffle(free)
    sat_cycle = gap_cycle = None
    if R.force_saturation and free:
        sat_cycle = free.pop()
        used.add(sat_cycle)
        ap.add("force_saturation")
    if R.long_gap and free:
        gap_cycle = free.pop()
        used.add(gap_cycle)
        ap.add("long_gap")

    # ---------------------------------------------------------------- friction
    names = list(spec.night.classes)
    cls_seq = _class_sequence(rng, names, n_cyc)
    pa_, pb_, pc_ = np.empty(n_cyc), np.empty(n_cyc), np.empty(n_cyc)
    for i, nm in enumerate(cls_seq):
        a1, b1, c1 = _draw_params(rng, cfg.curve_classes[nm], 1)
        pa_[i], pb_[i], pc_[i] = a1[0], b1[0], c1[0]
    inside = kidx >= 0
    kk = np.where(inside, kidx, 0)
    with np.errstate(divide="ignore", invalid="ignore"):
        slip = np.where(vt > 0.3, 100.0 * dv / np.maximum(vt, 1e-9), 0.0)
    f = np.where(inside, ph.cof(slip, pa_[kk], pb_[kk], pc_[kk]), 0.0)
    # classes defined by a rheology (rheology_layers.RheologyCurveClass): COF from the
    # friction model at the sample's slip and train speed, nominal load, this calibration
    rheo = sorted({nm for nm in cls_seq if getattr(cfg.curve_classes[nm], "rheology", None)})
    if rheo:
        from .rheology_layers import rheology_cof

        cyc_cls = np.array(cls_seq)
        for nm in rheo:
            sel = inside & (cyc_cls[kk] == nm)
            if sel.any():
                f[sel] = rheology_cof(cfg.curve_classes[nm].rheology, slip[sel],
                                      vt[sel] * 3.6, Fn, cal)
    fz_var = 1.0 + 0.05 * np.sin(2 * np.pi * t / rng.uniform(20, 60) + rng.uniform(0, 6.3))
    Fz = Fn * env * (fz_var if R.vibration_noise else 1.0)
    Fx = f * Fz
    Fy = 0.02 * Fz * np.sin(2 * np.pi * t / rng.uniform(8, 20) + rng.uniform(0, 6.3))
    fx = Fx / gx
    fy = Fy / gy
    fz = Fz / gz
    if R.vibration_noise:
        ap.add("vibration_noise")
        scale = 0.3 + 0.7 * env
        rot = 2 * np.pi * wheel_rev
        for arr, g, rel in ((fx, gx, 0.03), (fy, gy, 0.02), (fz, gz, 0.04)):
            sd = rel * Fn / g
            arr += scale * (rng.normal(0, sd, N) + 0.5 * sd * np.sin(rot + rng.uniform(0, 6.3)))
    if R.zero_drift:
        ap.add("zero_drift")
        # |drift| reaches 0.6..0.9 of amp by the end of the run, never more than ~amp
        for arr, amp in ((fx, 0.045), (fy, 0.03), (fz, 0.03)):
            lin = rng.choice([-1.0, 1.0]) * rng.uniform(0.6, 0.9) * amp
            sa = rng.uniform(0.05, 0.1) * amp
            per = rng.uniform(30, 120)
            ph0 = rng.uniform(0, 2 * np.pi)
            arr += lin * t / t_end + sa * (np.sin(2 * np.pi * t / per + ph0) - np.sin(ph0))
    if R.spikes:
        ap.add("spikes")
        for arr in (fx, fy, fz):
            m = max(1, int(t_end / 5))
            idx = rng.integers(0, N, m)
            arr[idx] += rng.choice([-1, 1], m) * rng.uniform(2.0, 5.0, m)
    if sat_cycle is not None:
        t0s = starts[sat_cycle] + rng.uniform(0.5, P - 0.8)
        sl = slice(int(t0s * 1000), int(t0s * 1000) + 200)
        fx[sl] += 25.0 * np.sin(2 * np.pi * 40 * (t[sl] - t0s))
    fx = np.clip(fx, -V_LIMIT, V_LIMIT)
    fy = np.clip(fy, -V_LIMIT, V_LIMIT)
    fz = np.clip(fz, -V_LIMIT, V_LIMIT)

    # ---------------------------------------------------------------- counters
    train_rev = odo / (np.pi * D_tw)
    total = {
        "wheel": wheel_rev[-1] * ppr_mw,
        "cor": odo[-1] * cor_ppm,
        "train": train_rev[-1] * ppr_tw,
    }
    start_cnt = {}
    for key, tot in total.items():
        if R.counter_wrap and tot > 10:
            start_cnt[key] = int(U32 - tot * rng.uniform(0.3, 0.7))
            ap.add("counter_wrap")
        else:
            start_cnt[key] = int(rng.integers(0, max(1, int(U32 - 2 * tot - 1000))))
    wheel_cnt = (np.floor(wheel_rev * ppr_mw).astype(np.int64) + start_cnt["wheel"]) % U32
    cor_cnt = (np.floor(odo * cor_ppm).astype(np.int64) + start_cnt["cor"]) % U32
    train_cnt = (np.floor(train_rev * ppr_tw).astype(np.int64) + start_cnt["train"]) % U32

    # ---------------------------------------------------------------- per-log rows
    logs_rng = {name: np.random.default_rng(rng.integers(2**63)) for name in LOG_COLUMNS}
    decim = dict(DECIMATION, **{"wissel.gpslog": rec.gps_decimation})
    offsets = {name: int(logs_rng[name].integers(0, decim[name])) for name in LOG_COLUMNS}
    gap_window = None
    if gap_cycle is not None:
        g0 = starts[gap_cycle] + rng.uniform(0.8, P - 1.3)
        gap_window = (g0, g0 + 0.5)
    applied_stamps = {name: dict(stamps[name], jitter_us=0.0) for name in LOG_COLUMNS}

    def rows(name):
        """Lines written: master-grid indices, stamps [us] and true sample times.

        Returns ``(sel, us, tt)``: ``sel`` the master-grid index of each line (the
        nearest one for a sample off the grid), ``us`` its stamp [us since 1970] and
        ``tt`` its true sample time [s after START], or ``None`` when every sample lies
        on the master grid (the values are then ``arr[sel]``; see ``at``).
        """
        lr = logs_rng[name]
        plan = applied_stamps[name]
        dec = decim[name]
        true_us = None  # true sample times [us after START] when off the master grid
        if name == "adcs.log" and rec.adcs_rate_hz != 1000.0:
            # the ADC clock runs off nominal: sample k at k / rate, stamped exactly
            rate = rec.adcs_rate_hz
            k = np.arange(int(np.floor((N - 1) * 1e-3 * rate)) + 1)
            true_us = np.rint(k * (1e6 / rate)).astype(np.int64)
        else:
            rate = 1000.0 / dec
            idx = np.arange(offsets[name], N, dec)
        if plan["kind"] == "sampling_jitter":
            # polling: the sample is taken at nominal + N(0, sigma), |error| <= 0.45
            # period (order kept), inside the recording, and stamped at that time
            base = idx * 1000 if true_us is None else true_us
            half = 0.45 * 1e6 / rate
            jr = aux_rng(cfg.seed, spec.night_index, spec.run_index,
                         1 + list(LOG_COLUMNS).index(name))
            err = np.clip(jr.normal(0.0, plan["sigma_us"], len(base)), -half, half)
            true_us = np.clip(base + np.rint(err).astype(np.int64), 0, (N - 1) * 1000)
            ap.add("sampling_jitter")
        if true_us is not None:
            idx = np.clip(np.rint(true_us / 1000.0), 0, N - 1).astype(np.int64)
        n = len(idx)
        keep = np.ones(n, bool)
        is_signal = name in SIGNAL_LOGS
        if is_signal and R.short_gaps and name != "wissel.gpslog":
            for _ in range(max(1, int(t_end // 20))):
                L = max(2, int(round(rate * lr.uniform(0.010, 0.040))))
                p0 = int(lr.integers(10, max(11, n - L - 10)))
                keep[p0 : p0 + L] = False
            ap.add("short_gaps")
        if is_signal and R.dropped_samples:
            m = max(1, n // 5000)
            cand = lr.integers(5, n - 5, m)
            # never next to a removed block (keeps short gaps short)
            ok = keep[cand - 3] & keep[cand + 3]
            keep[cand[ok]] = False
            ap.add("dropped_samples")
        if name == "adcs.log" and gap_window is not None:
            tt = idx * 1e-3 if true_us is None else true_us * 1e-6
            keep &= ~((tt >= gap_window[0]) & (tt < gap_window[1]))
        sel = idx[keep]
        if true_us is None:
            us = spec.start_us + sel.astype(np.int64) * 1000
        else:
            true_us = true_us[keep]
            us = spec.start_us + true_us
        if plan["kind"] == "stamp_jitter":
            amp = lr.uniform(50, 200)
            us = us + np.rint(lr.uniform(-amp, amp, len(us))).astype(np.int64)
            plan["jitter_us"] = round(float(amp), 3)
            ap.add("time_jitter")
        elif plan["kind"] == "sampling_jitter":
            plan["jitter_us"] = round(plan["sigma_us"], 3)
        elif plan["kind"] == "late_reads":
            # a steady clock read late: each stamp is its sample time plus an
            # exponential delay (mean U(0.1, 0.2) periods) capped at 0.8 period, so
            # single steps run from 0.2 to 1.8 periods (order kept); jitter_us: the mean
            mean = lr.uniform(0.1, 0.2) * 1e6 / rate
            delay = np.minimum(lr.exponential(mean, len(us)), 0.8e6 / rate)
            us = us + np.rint(delay).astype(np.int64)
            plan["jitter_us"] = round(float(mean), 3)
            ap.add("time_jitter")
        if is_signal and R.duplicated_stamps and len(sel) > 20:
            m = max(2, len(sel) // 20000)
            pos = np.sort(lr.choice(np.arange(5, len(sel) - 5), m, replace=False))
            exact = pos[: m // 2 + 1]
            same = pos[m // 2 + 1 :]
            us = us.copy()
            us[same + 1] = us[same]  # the next sample carries the same stamp
            order = np.sort(np.concatenate([np.arange(len(sel)), exact]))
            sel, us = sel[order], us[order]
            if true_us is not None:
                true_us = true_us[order]
            ap.add("duplicated_stamps")
        if plan["millisecond"]:
            late = lr.integers(0, 1000, len(us))
            us = ((us + late) // 1000) * 1000
            ap.add("millisecond_stamps")
        return sel, us, None if true_us is None else true_us * 1e-6

    def at(arr, sel, tt):
        """Values of a master-grid signal at the samples ``rows`` returned."""
        return arr[sel] if tt is None else np.interp(tt, t, arr)

    def count(key, full, rev, per_unit, sel, tt):
        """Counter values: ``full[sel]`` on the grid, else floor(rev(tt) x per_unit)."""
        if tt is None:
            return full[sel]
        return (np.floor(np.interp(tt, t, rev) * per_unit).astype(np.int64)
                + start_cnt[key]) % U32

    # which logs get which line-format reality
    all_logs = list(LOG_COLUMNS)

    no_header = _pick(rng, all_logs, R.no_header)
    lf_logs = _pick(rng, all_logs, R.lf_line_endings)
    frac_logs = _pick(rng, all_logs, R.varied_fraction_digits)
    trunc_logs = _pick(rng, list(SIGNAL_LOGS), R.truncated_last_line)
    garbage_logs = _pick(rng, list(SIGNAL_LOGS), R.garbage_line)
    for flag, chosen in (("no_header", no_header), ("lf_line_endings", lf_logs),
                         ("varied_fraction_digits", frac_logs),
                         ("truncated_last_line", trunc_logs), ("garbage_line", garbage_logs)):
        if chosen:
            ap.add(flag)
    ap.discard("")

    def finish(name, cols):
        eol = b"\n" if name in lf_logs else b"\r\n"
        body = tl.render(cols, eol)
        lr = logs_rng[name]
        if name in garbage_logs and len(body) > 1000:
            p = int(lr.integers(len(body) // 10, len(body) - len(body) // 10))
            p = body.index(eol, p) + len(eol)
            junk = lr.integers(1, 256, int(lr.integers(12, 60))).astype(np.uint8)
            junk[(junk == 10) | (junk == 13)] = 0x3F
            body = body[:p] + junk.tobytes() + eol + body[p:]
        if name in trunc_logs:
            last = body.rstrip(b"\r\n").rfind(b"\n") + 1
            line = body[last:].rstrip(b"\r\n")
            tab = line.index(b"\t")
            cut = tab + 1 + int(lr.integers(1, max(2, len(line) - tab - 2)))
            body = body[:last] + line[:cut]
        head = b""
        if name not in no_header:
            head = ("# " + "\t".join(LOG_COLUMNS[name])).encode("ascii") + eol
        out.files[name] = head + body

    # adcs
    sel, us, tt = rows("adcs.log")
    strip = "adcs.log" in frac_logs
    finish("adcs.log", [tl.stamps(us, strip), tl.fixed(at(fx, sel, tt), 4),
                        tl.fixed(at(fy, sel, tt), 4), tl.fixed(at(fz, sel, tt), 4)])
    # counters
    sel, us, tt = rows("counters.log")
    wc = count("wheel", wheel_cnt, wheel_rev, ppr_mw, sel, tt).copy()
    if R.counter_glitch and len(wc) > 10:
        j = int(rng.integers(len(wc) // 4, 3 * len(wc) // 4))
        wc[j] = int(rng.integers(0, U32))
        ap.add("counter_glitch")
    finish("counters.log", [tl.stamps(us, "counters.log" in frac_logs), tl.integers(wc),
                            tl.integers(count("cor", cor_cnt, odo, cor_ppm, sel, tt))])
    # tacho
    sel, us, tt = rows("tacho.log")
    finish("tacho.log", [tl.stamps(us, "tacho.log" in frac_logs),
                         tl.integers(count("train", train_cnt, train_rev, ppr_tw, sel, tt)),
                         tl.fixed(at(odo, sel, tt), 3)])
    # gps
    sel, us, tt = rows("wissel.gpslog")
    ng = len(sel)
    tg = sel * 1e-3 if tt is None else tt
    fix = np.full(ng, 2, np.int64)
    if R.dgps_fallback:
        for _ in range(max(1, int(t_end // 60))):
            a0 = rng.uniform(0, max(0.1, t_end - 5))
            fix[(tg >= a0) & (tg < a0 + rng.uniform(5, 15))] = 1
        ap.add("dgps_fallback")
    if R.gps_outage:
        dur = min(rng.uniform(20, 60), 0.4 * t_end)
        a0 = rng.uniform(0, t_end - dur)
        fix[(tg >= a0) & (tg < a0 + dur)] = 0
        ap.add("gps_outage")
    sd = np.where(fix == 2, 0.35, 3.0 / np.sqrt(2))
    x_true, y_true = spec.track.position(spec.s0_m + spec.direction * at(odo, sel, tt))
    gx_ = x_true + rng.normal(0, 1, ng) * sd
    gy_ = y_true + rng.normal(0, 1, ng) * sd
    sw = np.zeros(ng, np.int64)
    for ton, dur in switches:
        sw[(tg >= ton) & (tg < ton + dur)] = 1
    miss = fix == 0
    finish("wissel.gpslog", [tl.stamps(us, "wissel.gpslog" in frac_logs),
                             tl.fixed(gx_, 2, missing=miss), tl.fixed(gy_, 2, missing=miss),
                             tl.integers(fix), tl.integers(sw)])
    # frame logs
    for cam, name in enumerate(FRAME_LOGS, start=1):
        sel, us, _ = rows(name)  # frame logs: regular sampling (no sampling_jitter)
        numbers = np.arange(len(sel))
        keep = np.ones(len(sel), bool)
        if R.dropped_frames and len(sel) > 20:
            m = max(2, len(sel) // 200)
            keep[rng.choice(np.arange(1, len(sel) - 1), m, replace=False)] = False
            ap.add("dropped_frames")
        sel, us, numbers = sel[keep], us[keep], numbers[keep]
        finish(name, [tl.stamps(us, name in frac_logs), tl.integers(numbers)])
        out.frames[cam] = {"numbers": numbers, "us": us, "odo": odo[sel], "t": sel * 1e-3}

    # ---------------------------------------------------------------- truth
    rdx, rdy = spec.track.position(spec.s0_m + spec.direction * _odo_at(starts, t, odo, vt))
    lat, lon = rd_to_wgs84(rdx, rdy)
    for i in range(n_cyc):
        a0, b0 = starts[i], stops[i]
        lo, hi = max(0, int(round(a0 * 1000))), min(N, int(round(b0 * 1000)))
        e = env[lo:hi]
        down = e >= DOWN
        wd = "full" if down.all() else ("none" if not down.any() else "partial")
        vseg = vt[lo:hi]
        # true max traction slip over the traction half (the first two steps)
        vmin = float(vseg.min() * 3.6) if len(vseg) else float("nan")
        if a0 < 0:  # before recording: the speed there equals the speed at START
            vmin = min(vmin, float(vt[0] * 3.6))
        tr_t = np.arange(a0, a0 + 2 * step, 1e-3)
        v_tr = np.interp(tr_t, t, vt)
        dv_tr, _ = ph.dv_programme(tr_t, c0, n_cyc, step, dvk * ph.KMH)
        moving = v_tr > 1 * ph.KMH  # slip is undefined at standstill: NaN there
        smax = float("nan")
        if moving.any():
            smax = float(np.max(100 * dv_tr[moving] / v_tr[moving]))
        cof_half = float("nan")
        if np.isfinite(smax):
            cof_half = float(ph.cof(smax / 2, pa_[i], pb_[i], pc_[i]))
            if cls_seq[i] in rheo:
                cof_half = float(rheology_cof(cfg.curve_classes[cls_seq[i]].rheology, smax / 2,
                                              np.interp(a0, t, vt) * 3.6, Fn, cal))
        comp = bool(complete[i])
        gap = gap_cycle == i
        sat = sat_cycle == i
        too_slow = bool(np.any((vseg < 20 * ph.KMH) & down)) if len(vseg) else False
        if not comp:
            reason = "incomplete"
        elif gap:
            reason = "data_gap"
        elif wd != "full":
            reason = "wheel_lifted"
        elif too_slow:
            reason = "too_slow"
        elif sat:
            reason = "force_saturated"
        else:
            reason = ""
        if np.isfinite(cof_half):
            fcls = "low" if cof_half < 0.07 else ("medium" if cof_half <= 0.15 else "high")
        else:
            fcls = ""
        t_start_us = spec.start_us + int(round(a0 * 1e6))
        t_stop_us = spec.start_us + int(round(b0 * 1e6))
        row = {
            "night": spec.night.name,
            "run": spec.run_name,
            "cycle_index": i,
            "start_utc": _iso(t_start_us),
            "stop_utc": _iso(t_stop_us),
            "complete": comp,
            "wheel_down": wd,
            "expected_valid": reason == "",
            "expected_reason": reason,
            "friction_class": fcls,
            "class_name": cls_seq[i],
            "fit_a": round(float(pa_[i]), 6),
            "fit_b": round(float(pb_[i]), 6),
            "fit_c": round(float(pc_[i]), 6),
            "slip_max_pct": round(smax, 4),
            "cof_half_slip": round(cof_half, 6),
            "train_speed_kmh": round(float(np.interp(a0, t, vt) * 3.6), 3),
            "min_train_speed_kmh": round(vmin, 3),
            "distance_m": round(float(_odo_at(np.array([b0]), t, odo, vt)[0]
                                      - _odo_at(np.array([a0]), t, odo, vt)[0]), 3),
            "lat": round(float(lat[i]), 7),
            "lon": round(float(lon[i]), 7),
            "rd_x_m": round(float(rdx[i]), 2),
            "rd_y_m": round(float(rdy[i]), 2),
        }
        for cam in (1, 2, 3):
            fr = out.frames[cam]
            j0 = np.searchsorted(fr["us"], t_start_us, side="left")
            j1 = np.searchsorted(fr["us"], t_stop_us, side="right")
            if j1 > j0:
                row[f"frame{cam}_start"] = int(fr["numbers"][j0])
                row[f"frame{cam}_stop"] = int(fr["numbers"][j1 - 1])
            else:
                row[f"frame{cam}_start"] = ""
                row[f"frame{cam}_stop"] = ""
        out.cycles.append(row)

    out.run_row = {
        "night": spec.night.name,
        "run": spec.run_name,
        "start_utc": _iso(spec.start_us),
        "stop_utc": _iso(spec.start_us + int(round(t_end * 1e6))),
        "duration_s": round(t_end, 3),
        "track": spec.track.name,
        "direction": spec.direction,
        "delta_v_kmh": round(dvk, 3),
        "fx_newton_per_volt": gx,
        "n_cycles": n_cyc,
        "wheel_lifts": ";".join(f"{k}:{a:.3f}-{b:.3f}" for a, b, k in lifts),
        "station_stop": "" if stop is None else ";".join(f"{x:.3f}" for x in stop),
        "step_s": rec.step_s,
        "train_speed_kmh": rec.train_speed_kmh,
        "normal_force_n": rec.normal_force_n,
        "adcs_rate_hz": rec.adcs_rate_hz,
        "gps_rate_hz": rec.gps_rate_hz,
    }
    for name, key in STAMP_KEYS.items():
        st = applied_stamps[name]
        out.run_row[f"stamps_{key}"] = st["kind"]
        out.run_row[f"ms_{key}"] = st["millisecond"]
        out.run_row[f"jitter_us_{key}"] = st["jitter_us"]
    out.run_row["stamps_frames"] = applied_stamps["1.log"]["kind"]
    out.run_row["_delta_v_kmh"] = dvk
    scene = getattr(cfg, "spectral_scene", "pattern")
    if scene != "pattern" and cfg.spectral_video:
        _spectral_scenes(cfg, spec, out, starts, scene)
    return out


def _spectral_scenes(cfg: SimConfig, spec: RunSpec, out: RunOutput, starts, scene: str):
    """Attach a spectral scene to the camera-2/3 frames (``frames[cam]["scene"]``).

    Draws only from ``aux_rng`` purposes 200+ (see :mod:`trispec.simulator.spectra`),
    so logs, truth and camera 1 do not change.
    """
    from . import spectra
    from .video import CAM_SIZE

    mix = spectra.mix_names_for(out.cycles, scene,
                                aux_rng(cfg.seed, spec.night_index, spec.run_index, 200))
    for cam in (2, 3):
        fr = out.frames[cam]
        rng = aux_rng(cfg.seed, spec.night_index, spec.run_index, 200 + cam)
        key = (int(cfg.seed), int(spec.night_index), int(spec.run_index), 104729, 300 + cam)
        sc = spectra.SpectralRunScene.build(cam, CAM_SIZE[cam], fr["t"], np.asarray(starts),
                                            mix, rng, key,
                                            getattr(cfg, "spectral_noise", 1.0))
        fr["scene"] = sc
        fr["spectral_mix"] = mix


def _pick(rng, pool, flag):
    """Pick a random non-empty subset of ``pool`` when ``flag`` is on."""
    if not flag:
        return set()
    k = int(rng.integers(1, len(pool) + 1))
    return set(rng.choice(pool, k, replace=False).tolist())


def _odo_at(times, t, odo, vt):
    """Odometer [m] at times, extrapolated with the START speed before recording."""
    times = np.asarray(times, float)
    inside = np.interp(np.clip(times, 0, t[-1]), t, odo)
    before = np.where(times < 0, times * vt[0], 0.0)
    after = np.where(times > t[-1], (times - t[-1]) * vt[-1], 0.0)
    return inside + before + after
