"""Stamps from loggers our simulator did not write at first (found by a recorder written
independently from the contract, and by an audit of the time-base decision).

* A steady clock read late: every stamp after its sample by a one-sided delay that
  reaches most of a period, so single steps run from 0.2 to 1.8 periods.  The rule
  on single steps broke such a log into hundreds of stretches too short to
  regularise (10 of 12 curves lost); the offset level decides the stretches now, the
  period of a stretch is fitted by least squares, the steady clock is smoothed over
  5 s and moved to the lower edge of one-sided (late) stamp errors.
* One read in ten late, the rest exact: the robust residual sizes tie, the tail
  decides (regularised), instead of dropping the late samples one by one.
* Irregular samples stamped to the millisecond: as written, never "regularised" by
  the coarse-stamp rule (2-3 % slip error before).
* The short-window slip is not read for ``slip_max_pct`` where it is noise.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from test_time_base import T0_NS, revolutions_pulses, speed_error
from trispec.pipeline.config import Config
from trispec.pipeline.sync import (
    _steady_stretches,
    _usable_peak_slip,
    decide_time_base,
    regularise_stamps,
    steady_period_ns,
)

PERIOD = 5e-3


def late_log(seed=0, n=12_000, mean=0.8e-3, cap=4e-3, frac=1.0, drops=()):
    """(stamps_ns, counts, true times): a 200 Hz counter read late (one-sided delays)."""
    rng = np.random.default_rng(seed)
    keep = np.ones(n, bool)
    keep[list(drops)] = False
    t_true = (np.arange(n) * PERIOD)[keep]
    delay = np.minimum(rng.exponential(mean, len(t_true)), cap)
    delay = np.where(rng.random(len(t_true)) < frac, delay, rng.uniform(0, 20e-6, len(t_true)))
    us = np.rint((t_true + delay) * 1e6).astype(np.int64)
    counts = (np.floor(revolutions_pulses(t_true)).astype(np.int64) + 4_294_000_000) % 2**32
    return T0_NS + us * 1000, counts, t_true


def test_reads_late_up_to_most_of_a_period_break_at_the_drops_as_before():
    """Reads up to 0.8 of a period late leave too little of the phase circle empty to
    tell a lost line from a late read (:data:`_PHASE_EMPTY`): there the stretches break
    at the lost lines, found from the offset levels, not at single steps.
    """
    drops = (2000, 2001, 5000, 9000)                 # a 2-sample and two 1-sample drops
    t_ns, _, t_true = late_log(drops=drops)
    starts, ends = _steady_stretches(t_ns, float(np.median(np.diff(t_ns))))
    # the breaks are at the first sample after each drop (index in the written log)
    expected = np.array([2000, 4998, 8997])
    assert len(starts) == 4, starts
    assert np.all(np.abs(starts[1:] - expected) <= 1), starts
    # the rule on single steps, as before, would break it at hundreds of places
    d = np.diff(t_ns)
    period = np.median(d)
    assert np.count_nonzero((d < 0.5 * period) | (d > 1.5 * period)) > 300


def test_late_reads_with_drops_make_one_stretch_and_count_the_lost_lines():
    """Lost lines do not end a steady stretch where the phases leave room: the sample
    index counts them (:func:`sample_index`), under reads up to 60 % of a period late.
    """
    from trispec.pipeline.sync import sample_index

    rng = np.random.default_rng(2)
    idx = np.delete(np.arange(12_000), [2000, 2001, 5000, 9000])
    t_ns = T0_NS + np.rint((idx + rng.uniform(0, 0.6, len(idx))) * PERIOD * 1e9).astype(
        np.int64)
    period = steady_period_ns(t_ns)                   # as decide_time_base passes it
    starts, ends = _steady_stretches(t_ns, period)
    assert len(starts) == 1, starts
    k = sample_index(t_ns, period)
    assert np.array_equal(k, idx - idx[0])


@pytest.mark.parametrize("share", [0.02, 0.1, 0.3])
def test_exact_or_late_stamps_with_many_lost_lines_keep_their_indices(share):
    """2-30 % of the lines lost, single and in bursts of up to 12, with exact stamps and
    with reads late by up to 60 % of a period: every index right (late reads + 2 %
    lost lines left 0-1 valid curves of 22 in a recorder written from the contract).
    """
    from trispec.pipeline.sync import sample_index

    rng = np.random.default_rng(11)
    n = 40_000
    keep = np.ones(n, bool)
    starts = rng.choice(n - 20, int(share * n / 6), replace=False)
    for a, m in zip(starts, rng.integers(1, 13, len(starts)), strict=True):
        keep[a:a + m] = False
    keep[0] = True
    idx = np.flatnonzero(keep)
    for late in (0.0, 0.6):
        t = T0_NS + np.rint((idx + rng.uniform(0, late, len(idx))) * PERIOD * 1e9).astype(
            np.int64)
        k = sample_index(t, PERIOD * 1e9)
        assert np.mean(k == idx - idx[0]) > 0.999, (late, share)
        assert len(_steady_stretches(t, PERIOD * 1e9)[0]) <= 3


def test_a_long_pause_still_ends_a_stretch():
    t_ns, _, _ = late_log(mean=0.0, cap=0.0)
    t_ns = np.concatenate([t_ns[:5000], t_ns[5000:] + 2_000_000_000])   # a 2 s pause
    starts, _ = _steady_stretches(t_ns, float(np.median(np.diff(t_ns))))
    assert starts.tolist() == [0, 5000]


@pytest.mark.parametrize("mean, cap", [(0.8e-3, 4e-3), (0.3e-3, 2.5e-3)])
def test_a_clock_read_late_is_regularised_to_the_true_times(mean, cap):
    t_ns, counts, t_true = late_log(mean=mean, cap=cap, drops=(3000, 8000))
    out, keep, tb = decide_time_base(t_ns, [counts], "counters.log")
    assert tb.method == "regularised", tb.summary()
    assert keep.all(), tb.n_outliers                  # no sample dropped as an outlier
    err = (out - T0_NS) * 1e-9 - t_true
    # the mean delay is taken out (one-sided errors: the lower edge), little is left
    assert abs(np.mean(err)) < 40e-6, np.mean(err)
    assert np.std(err) < 60e-6, np.std(err)
    v_err = speed_error(out, counts, t_true)
    assert v_err < 0.2 * speed_error(t_ns, counts, t_true), v_err
    assert v_err < 0.01, v_err


def test_rounding_keeps_the_mean_and_wide_jitter_moves_at_most_its_half_width():
    """Millisecond rounding is not shifted (its centre is the truth).  Deviations wider
    than three stamp resolutions are taken as delays (a stamp cannot come before its
    sample) and the clock goes to their lower edge: for symmetric jitter of +-400 us
    that costs at most its half-width, for uniform late reads it removes their mean.
    """
    rng = np.random.default_rng(3)
    n = 8000
    t_true = np.arange(n) * PERIOD
    ms = np.rint(t_true * 1e3).astype(np.int64)               # rounded to 1 ms
    reg = regularise_stamps(T0_NS + ms * 1_000_000, 5.0)
    assert abs(np.mean((reg - T0_NS) * 1e-9 - t_true)) < 20e-6
    us = np.rint(t_true * 1e6).astype(np.int64) + rng.integers(-400, 401, n)
    reg = regularise_stamps(T0_NS + us * 1000, 5.0)
    assert -420e-6 < np.mean((reg - T0_NS) * 1e-9 - t_true) < 10e-6


@pytest.mark.parametrize("rate_hz", [40.0, 100.0])
def test_uniform_late_reads_of_a_slow_counter_log_are_moved_to_their_edge(rate_hz):
    """Reads late by U(0, 0.6) of a period (no skew) left the log late by their mean,
    7.5 ms at 40 Hz (a third recorder written from the contract alone: COF +0.011).
    """
    rng = np.random.default_rng(7)
    period = 1.0 / rate_hz
    t_true = np.arange(int(600 * rate_hz)) * period
    us = np.rint((t_true + rng.uniform(0, 0.6 * period, len(t_true))) * 1e6).astype(np.int64)
    reg = regularise_stamps(T0_NS + us * 1000, 5.0)
    err = (reg - T0_NS) * 1e-9 - t_true
    assert abs(np.mean(err)) < 0.05 * period, np.mean(err)   # the mean was 0.3 period


def test_one_late_read_in_ten_is_regularised_not_dropped():
    t_ns, counts, t_true = late_log(seed=5, mean=1.0e-3, cap=3e-3, frac=0.1)
    out, keep, tb = decide_time_base(t_ns, [counts], "counters.log")
    # the median residuals tie (most reads are on time); the tail decides
    assert tb.residual_regularised_us > 0.6 * tb.residual_raw_us, tb.summary()
    assert tb.method == "regularised", tb.summary()
    assert keep.all()
    assert speed_error(out, counts, t_true) < 0.01


def test_polled_samples_stamped_to_the_millisecond_stay_as_written():
    rng = np.random.default_rng(7)
    n = 12_000
    t_true = np.cumsum(rng.uniform(2e-3, 8e-3, n))      # polling every 2-8 ms
    us = (np.floor(t_true * 1e3).astype(np.int64)) * 1000   # millisecond stamps
    t_ns = T0_NS + us * 1000
    counts = (np.floor(revolutions_pulses(t_true)).astype(np.int64) + 4_294_000_000) % 2**32
    uniq = np.concatenate([[True], np.diff(t_ns) > 0])
    t_ns, counts, t_true = t_ns[uniq], counts[uniq], t_true[uniq]
    out, keep, tb = decide_time_base(t_ns, [counts], "counters.log")
    assert tb.method == "as_written", tb.summary()
    assert np.array_equal(out, t_ns[keep])
    assert tb.warnings()                 # wrong under both bases: said, not hidden


def _slip_pair(noise_pct, seed=0, n=200_000):
    rng = np.random.default_rng(seed)
    slip = np.float32(10.0) * np.sin(np.arange(n) * 2 * np.pi / 6000).astype(np.float32)
    peak = slip + rng.normal(0.0, noise_pct, n).astype(np.float32)
    return peak, slip


def test_noisy_short_window_slip_is_not_read_for_the_maximum():
    cfg = Config()
    notes = []
    peak, slip = _slip_pair(1.0)
    assert _usable_peak_slip(peak, slip, cfg, notes) is None
    assert notes and "too noisy" in notes[0]
    notes = []
    peak, slip = _slip_pair(0.02)
    assert _usable_peak_slip(peak, slip, cfg, notes) is peak
    assert not notes


def test_late_reads_end_to_end(tmp_path):
    """A simulated run whose counters.log and tacho.log are read late (the simulator's
    ``late_reads`` stamp kind): every valid curve found, COF and slip as with exact
    stamps, no warning.
    """
    from click.testing import CliRunner

    from trispec.cli import cli
    from trispec.simulator import simulate_campaign
    from trispec.simulator.matrix import robustness_config
    from truth_compare import match, metrics

    cfg = robustness_config("recorder:late reads: counters and tacho", duration_s=60.0)
    sim = simulate_campaign(tmp_path / "sim", cfg)
    truth_runs = (sim.truth_dir / "runs.csv").read_text()
    assert "late_reads" in truth_runs
    out = tmp_path / "out"
    res = CliRunner().invoke(cli, ["run", str(sim.campaign_dir), "-o", str(out), "-q",
                                   "--skip", "pictures,clips,mcap,report,rheology"])
    assert res.exit_code == 0, res.output
    fig = metrics(match(out / "classifier.csv", sim.truth_dir))
    assert fig["found_valid_fraction"] >= 0.98, fig
    assert fig["false_valid"] == 0, fig
    assert fig["cof_err_p95"] <= 0.01, fig
    assert fig["slip_err_p95"] <= 0.1, fig
    assert "WARNING" not in res.output, res.output


def _coarse_train_campaign(tmp_path, ppr, ms_tacho):
    import dataclasses

    from trispec.simulator import simulate_campaign
    from trispec.simulator.config import SimConfig

    cfg = SimConfig.from_options(nights=1, runs_per_night=1, duration_s=75.0, video=False,
                                 realities="vibration_noise,spikes,zero_drift", seed=3)
    patch = {"calibration_override": {"train_wheel": {"encoder_pulses_per_rev": ppr}}}
    if ms_tacho:
        patch["millisecond_logs"] = {0: ("tacho.log",)}
    night = dataclasses.replace(cfg.nights[0], **patch)
    return simulate_campaign(tmp_path / "sim", dataclasses.replace(cfg, nights=(night,)))


def _run(sim, tmp_path):
    from click.testing import CliRunner

    from trispec.cli import cli
    from truth_compare import match, metrics

    out = tmp_path / "out"
    res = CliRunner().invoke(cli, ["run", str(sim.campaign_dir), "-o", str(out), "-q",
                                   "--skip", "pictures,clips,mcap,report,rheology"])
    assert res.exit_code == 0, res.output
    return out, metrics(match(out / "classifier.csv", sim.truth_dir)), res.output


def test_coarse_train_encoder_stamped_to_the_millisecond(tmp_path):
    """200 pulses/rev on the train wheel (15 pulses between tacho samples at 80 km/h:
    no evidence in the counts) and millisecond tacho stamps: every curve was lost as
    written; the coarse stamps are regularised for want of evidence now.
    """
    import pandas as pd

    sim = _coarse_train_campaign(tmp_path, 200, ms_tacho=True)
    out, fig, _ = _run(sim, tmp_path)
    assert fig["n_expected_valid"] >= 8, fig
    assert fig["found_valid_fraction"] >= 0.98, fig
    assert fig["false_valid"] == 0, fig
    assert fig["cof_err_p95"] <= 0.01, fig
    assert fig["slip_err_p95"] <= 0.3, fig
    tb = pd.read_csv(out / "runs.csv")["time_base"].iloc[0]
    assert "tacho.log: regularised by coarse_stamps" in tb, tb


def test_coarse_train_encoder_gets_a_longer_train_speed_window(tmp_path):
    """100 pulses/rev, exact stamps: the 101 ms window holds 78 pulses (slip error p95
    0.36 % before); the train speed's window grows to hold 1000 pulses (up to 0.5 s).
    """
    sim = _coarse_train_campaign(tmp_path, 100, ms_tacho=False)
    out, fig, _ = _run(sim, tmp_path)
    assert fig["found_valid_fraction"] >= 0.98, fig
    assert fig["slip_err_p95"] <= 0.15, fig
    assert fig["cof_err_p95"] <= 0.012, fig
    notes = json.loads(next(out.glob("*/*/run.json")).read_text())["notes"]
    assert any("train speed over 501 ms" in n for n in notes), notes


def test_train_speed_window_follows_the_pulse_rate():
    from trispec.pipeline.sync import train_speed_window

    cfg = Config()
    t = T0_NS + np.arange(6000) * 10_000_000                # 100 Hz, 60 s
    for ppr, expect in ((5000, cfg.speed_window_s), (500, None), (100, 0.501)):
        per_m = ppr / (np.pi * 0.92)
        c = np.floor(np.arange(6000) * 0.01 * 22.2 * per_m).astype(float)
        w = train_speed_window(t, c, cfg)
        if expect is None:
            assert cfg.speed_window_s < w < 0.501
            assert w == pytest.approx(1000 / (22.2 * per_m), rel=0.02)
        else:
            assert w == pytest.approx(expect)
    standing = np.full(6000, 7.0)
    assert train_speed_window(t, standing, cfg) == cfg.speed_window_s


def test_no_evidence_with_coarse_regular_stamps_is_regularised():
    rng = np.random.default_rng(2)
    n = 3000
    t_true = np.arange(n) * 9.9993e-3 + 0.37e-3              # 100 Hz, off the ms
    us = ((np.rint(t_true * 1e6).astype(np.int64) + rng.integers(0, 1000, n)) // 1000) * 1000
    t_ns = T0_NS + us * 1000
    counts = np.floor(t_true * 1500.0).astype(np.int64)     # 15 pulses per sample
    out, keep, tb = decide_time_base(t_ns, [counts], "tacho.log")
    assert tb.decided_by == "coarse_stamps" and tb.method == "regularised", tb.summary()
    assert np.std((out - T0_NS) * 1e-9 - t_true) < 0.25 * np.std(us * 1e-6 - t_true)
    # the same stamps with a standing train: nothing to regularise for, but no harm
    # either; exact fine stamps stay as written
    fine = T0_NS + np.rint(t_true * 1e9).astype(np.int64) + rng.integers(0, 999, n) * 1000
    out, keep, tb = decide_time_base(np.sort(fine), [counts], "tacho.log")
    assert tb.decided_by == "no_evidence" and np.array_equal(out, np.sort(fine))


def test_absent_tacho_log_is_replaced_by_the_cor_sensor(tmp_path):
    """A run without tacho.log (a missing file, format part C): its curves from the cor
    sensor's train speed and odometer, with a warning naming the file; a tacho.log
    that is present but unusable still fails the run (tests/test_hostile*.py).
    """
    import pandas as pd

    from trispec.simulator import simulate_campaign
    from trispec.simulator.config import SimConfig

    cfg = SimConfig.from_options(nights=1, runs_per_night=2, duration_s=60.0, video=False,
                                 realities="vibration_noise,spikes,zero_drift", seed=4)
    sim = simulate_campaign(tmp_path / "sim", cfg)
    victim = sorted(sim.campaign_dir.rglob("tacho.log"))[0]
    victim.unlink()
    out, fig, output = _run(sim, tmp_path)
    assert fig["found_valid_fraction"] >= 0.98, fig
    assert fig["false_valid"] == 0, fig
    assert fig["cof_err_p95"] <= 0.01, fig
    assert fig["slip_err_p95"] <= 0.3, fig
    assert "WARNING" in output and "cor sensor" in output and "tacho.log" in output, output
    runs = pd.read_csv(out / "runs.csv", dtype=str).fillna("")
    row = runs[runs["run"] == victim.parent.name].iloc[0]
    assert row["status"] == "ok" and "absent" in row["log_issues"], row.to_dict()
    # positions still come from the GPS, placed along the cor odometer
    cl = pd.read_csv(out / "classifier.csv", dtype={"run": str})
    mine = cl[cl["run"] == victim.parent.name]
    assert len(mine) >= 5 and mine["lat"].notna().all()


def _ms_log(rate_hz, n, seed=0):
    rng = np.random.default_rng(seed)
    t_true = np.arange(n) / rate_hz + 0.37e-3
    us = ((np.rint(t_true * 1e6).astype(np.int64) + rng.integers(0, 1000, n)) // 1000) * 1000
    counts = (np.floor(revolutions_pulses(t_true)).astype(np.int64) + 4_294_000_000) % 2**32
    return T0_NS + us * 1000, counts, t_true


@pytest.mark.parametrize("rate", [120.0, 195.0, 240.0, 260.0])
def test_millisecond_stamps_at_any_rate_are_regularised_in_few_stretches(rate):
    """The median single step of millisecond stamps is a whole millisecond (4 ms at
    240 Hz, 4 % off); the period for the stretches is the median over 256-sample spans,
    so the log is not cut into hundreds of flickering stretches (a review: 4,700
    samples dropped and 0.5 % slip error at 240 Hz).
    """
    from trispec.pipeline.sync import steady_period_ns

    t_ns, counts, t_true = _ms_log(rate, 12_000)
    assert steady_period_ns(t_ns) == pytest.approx(1e9 / rate, rel=2e-3)
    out, keep, tb = decide_time_base(t_ns, [counts], "counters.log")
    assert tb.method == "regularised", tb.summary()
    assert tb.units <= 20, tb.summary()
    assert keep.mean() > 0.999, tb.n_outliers
    assert speed_error(out, counts, t_true[keep]) < 0.01


def test_a_rate_change_without_a_gap_is_not_warped_into_one_clock():
    """Every other sample dropped in the first half (10 ms steps, then 5 ms), exact
    stamps: one run of level changes over the whole first half.  Cut by the single
    steps there (as before), never one stretch over both rates (a review: the steady
    clock of such a stretch moved stamps by up to 0.84 s).
    """
    n = 6000
    t_true = np.arange(n) * PERIOD
    keep = np.ones(n, bool)
    keep[1:n // 2:2] = False
    t_true = t_true[keep]
    t_ns = T0_NS + np.rint(t_true * 1e9).astype(np.int64)
    counts = (np.floor(revolutions_pulses(t_true)).astype(np.int64) + 4_294_000_000) % 2**32
    reg = regularise_stamps(t_ns, 5.0)
    assert np.max(np.abs(reg - t_ns)) < 100_000            # < 0.1 ms anywhere
    out, keep2, tb = decide_time_base(t_ns, [counts], "counters.log")
    err = (out - T0_NS) * 1e-9 - t_true[keep2]
    assert np.max(np.abs(err)) < 1e-4, tb.summary()


def test_absent_tacho_log_with_a_dead_cor_sensor(tmp_path):
    """No tacho.log and a cor count that freezes: where the cor speed leaves the
    measuring wheel's by more than 30 % the train speed is unknown, with a warning
    that says how long; frozen from the start, the run fails naming both files.
    """
    import shutil

    from trispec.simulator import simulate_campaign
    from trispec.simulator.config import SimConfig

    cfg = SimConfig.from_options(nights=1, runs_per_night=1, duration_s=60.0, video=False,
                                 realities="vibration_noise", seed=6)
    sim = simulate_campaign(tmp_path / "sim", cfg)
    run = next(sim.campaign_dir.rglob("counters.log")).parent
    (run / "tacho.log").unlink()
    counters = run / "counters.log"
    original = counters.read_text()

    def freeze(after_fraction):
        lines = original.splitlines()
        data = [i for i, ln in enumerate(lines) if ln and not ln.startswith("#")]
        k = data[int(len(data) * after_fraction)]
        frozen = lines[k].split("\t")[2]
        for i in data[data.index(k):]:
            f = lines[i].split("\t")
            f[2] = frozen
            lines[i] = "\t".join(f)
        counters.write_text("\n".join(lines) + "\n")

    freeze(0.8)                          # the last 12 s without a cor speed
    out, fig, output = _run(sim, tmp_path)
    assert "differs from the measuring wheel by more than 30 %" in output, output
    assert fig["false_valid"] == 0, fig
    assert fig["found_valid_fraction"] >= 0.6, fig          # the first 48 s kept
    shutil.rmtree(out)
    freeze(0.0)                          # dead from the start: the run fails
    from click.testing import CliRunner

    from trispec.cli import cli
    res = CliRunner().invoke(cli, ["run", str(sim.campaign_dir), "-o", str(out), "-q",
                                   "--skip", "pictures,clips,mcap,report,rheology"])
    assert res.exit_code == 1
    assert "tacho.log: file not found, and the cor sensor" in res.output, res.output


def _programme(linear_in, accel=0.8, v0=8.9, fs=1000.0, step=1.5, smax=10.0, cycles=3):
    """(slip_pct, dv, true zero-crossing sample indices) of back-to-back cycles on a
    train accelerating at ``accel`` m/s^2, the programme linear in slip or in dv.
    """
    t = np.arange(int((cycles * 4 * step + 4.0) * fs)) / fs
    v = v0 + accel * t
    tc = (t - 2.0) % (4 * step)
    inside = (t >= 2.0) & (t < 2.0 + cycles * 4 * step)
    shape = np.interp(tc, step * np.arange(5), [0, 1, 0, -1, 0]) * inside
    if linear_in == "slip":
        slip = smax * shape
        dv = v * slip / 100.0
    else:                                     # linear in dv: amplitude set at v0
        dv = v0 * smax / 100.0 * shape
        slip = 100.0 * dv / v
    zeros = (2.0 + 2 * step * np.arange(2 * cycles + 1)) * fs   # every zero crossing
    return slip, dv, zeros


@pytest.mark.parametrize("linear_in", ["slip", "dv"])
def test_flank_zeros_follow_the_programme_on_an_accelerating_train(linear_in):
    """The cycle flanks are fitted in the variable in which the run's flanks are
    straighter: a programme linear in slip on a train leaving a station missed its
    zeros by 13-24 ms in dv (Fx zero off by 12-33 N, COF by 9-21 %).
    """
    from trispec.pipeline.cycles import find_excursions

    slip, dv, zeros = _programme(linear_in)
    rng = np.random.default_rng(1)
    noisy = slip + rng.normal(0, 0.005, len(slip))
    info = {}
    exc = find_excursions(noisy, Config(), dv + rng.normal(0, 0.0005, len(dv)), info)
    assert info["flank_variable"] == linear_in, info
    found = np.sort([z for e in exc for z in (e.zero_in, e.zero_out) if np.isfinite(z)])
    err = [np.min(np.abs(found - z)) for z in zeros]
    assert max(err) < 3.0, err                  # samples (ms) at 1 kHz


def test_wheel_up_zero_leaves_out_the_ramps():
    """A 0.4 s lift with 0.25 s ramps: the zero of Fz is the median of the stretch
    without its ends, not its mean (which took in the ramp feet: the load 2-4 % low).
    """
    from trispec.pipeline.sync import wheel_up_zeros

    fs = 1000.0
    level, zero = 600.0, 7.0
    t = np.arange(3000) / fs
    down = np.clip(np.minimum((t - 0.2) / 0.25, 1.0), 0, 1)          # lowered by 0.45 s
    lift = np.clip(np.abs(t - 1.5) / 0.25 - 0.8, 0, 1)                # up 1.3-1.7 s
    fz = zero + level * down * lift
    up = fz < zero + 0.2 * level
    m = np.diff(np.concatenate([[0], up.view(np.int8), [0]]))
    s_idx, e_idx = np.flatnonzero(m == 1), np.flatnonzero(m == -1)
    inner = s_idx > 0                                                 # the lift itself
    zf, zx = wheel_up_zeros(fz, np.zeros_like(fz), s_idx[inner], e_idx[inner], fs)
    assert abs(zf[0] - zero) < 0.002 * level, zf
    mean = fz[s_idx[inner][0]:e_idx[inner][0]].mean()
    assert abs(mean - zero) > 0.01 * level          # what the mean gave


def _position_with_outage(t, x, y, lost, v, xs=None, ys=None):
    """``_position`` of a GPS log over the true track ``x, y`` [RD m] at times ``t``
    [s] with the fixes in ``lost`` missing, on a train at constant speed ``v`` [m/s]
    (odometer at 100 Hz); ``xs, ys`` the fixes as logged (default: the true track).
    """
    from pathlib import Path

    from trispec.ingest.readers import BadLines, LogTable
    from trispec.pipeline.sync import _position

    fix = np.where(lost, 0, 2)
    xs = np.where(lost, np.nan, x if xs is None else xs)
    ys = np.where(lost, np.nan, y if ys is None else ys)
    utc = T0_NS + np.rint(t * 1e9).astype(np.int64)
    gps = LogTable(Path("wissel.gpslog"), "gps", utc,
                   {"rd_x_m": xs, "rd_y_m": ys, "fix": fix, "switch": 0 * fix},
                   np.arange(1, len(t) + 1), len(t), False, BadLines())
    tt = np.arange(0, round(t[-1] + 0.1, 6), 0.01)
    odo_t = T0_NS + np.rint(tt * 1e9).astype(np.int64)
    return _position(gps, odo_t, v * tt, T0_NS, Config(), [])


@pytest.mark.parametrize("radius_m", [1500.0, -900.0, np.inf])
def test_an_outage_to_the_end_of_the_run_follows_the_curve(radius_m):
    """GPS lost for the last 600 m of a run on an arc: the position is extrapolated along
    the curvature of the last 150 m of fixes (a straight line was 120 m off on a
    1500 m arc); on straight track it stays straight.
    """
    v = 25.0
    t = np.arange(0, 80.0, 0.1)                       # 10 Hz GPS, 2 km of track
    s = v * t
    if np.isfinite(radius_m):
        th = s / radius_m
        x = 150_000 + radius_m * np.sin(th)
        y = 460_000 + radius_m * (1 - np.cos(th))
    else:
        x, y = 150_000 + s, 460_000 + 0 * s
    lost = s > s[-1] - 600.0
    pos = _position_with_outage(t, x, y, lost, v)
    px, py, src = pos.at(s[lost])
    err = np.hypot(px - x[lost], py - y[lost])
    assert (src == 4).all()                            # said: extrapolated
    assert err.max() < 10.0, err.max()


@pytest.mark.parametrize("radius_m", [600.0, -1200.0])
def test_an_outage_after_a_curve_ends_is_not_extrapolated_along_the_curve(radius_m):
    """The track curve ends 100 m before the GPS is lost for the last 600 m of the run:
    the curvature taken is the one at the last fix (a clothoid fit), not the mean over
    the last 300 m, which carried the ended curve on into the straight (126-184 m off in
    a recorder written from the contract alone).
    """
    v = 25.0
    t = np.arange(0, 80.0, 0.1)                       # 10 Hz GPS, 2 km of track
    s = v * t
    s_end = s[-1] - 700.0                             # the curve ends here ...
    th = np.minimum(s, s_end) / radius_m
    x = 150_000 + radius_m * np.sin(th) + np.maximum(s - s_end, 0) * np.cos(th)
    y = 460_000 + radius_m * (1 - np.cos(th)) + np.maximum(s - s_end, 0) * np.sin(th)
    lost = s > s[-1] - 600.0                          # ... 100 m before the outage
    pos = _position_with_outage(t, x, y, lost, v)
    px, py, src = pos.at(s[lost])
    err = np.hypot(px - x[lost], py - y[lost])
    assert (src == 4).all()
    # the mean curvature of the last 300 m (the fit before) gave 160-300 m here
    assert err.max() < 40.0, err.max()


def test_a_bridge_round_a_sharp_curve_follows_the_arc():
    """A GPS outage of 660 m across a 95 degree turn on R = 400 m: the Hermite bridge
    with arc-length tangents (not chord-long ones, 19 m inside the curve in a recorder
    written from the contract alone) stays within a few metres.
    """
    v, r = 25.0, 400.0
    t = np.arange(0, 120.0, 0.1)
    s = v * t
    a, b = 700.0, 700.0 + r * np.radians(95.0)        # the curve
    th = np.clip(s - a, 0, b - a) / r
    x = np.where(s < a, s, a + r * np.sin(th) + np.maximum(s - b, 0) * np.cos(th))
    y = np.where(s < a, 0.0, r * (1 - np.cos(th)) + np.maximum(s - b, 0) * np.sin(th))
    x, y = 150_000 + x, 460_000 + y
    lost = (s > a - 0.5) & (s < b + 0.5)
    inside = (s > a + 5.0) & (s < b - 5.0)
    pos = _position_with_outage(t, x, y, lost, v)
    px, py, src = pos.at(s[inside])
    err = np.hypot(px - x[inside], py - y[inside])
    assert (src == 3).all()                            # bridged
    assert err.max() < 8.0, err.max()


def test_despike_scale_is_local_not_of_the_whole_log():
    """A log whose wheel is up 60 % of the time: quiet Fz there, 30 N of noise while
    loaded.  One scale for the whole log called every loaded sample with more than
    6 quiet sigmas a spike (21,000 of 60,000 on a recorder written independently of
    ours); per second-long block only the 20 real spikes are found.
    """
    from trispec.pipeline.sync import despike

    rng = np.random.default_rng(0)
    n = 60_000
    loaded = np.arange(n) >= 36_000
    fz = np.where(loaded, 1000.0 + rng.normal(0, 30.0, n), rng.normal(0, 1.0, n))
    where = rng.choice(np.flatnonzero(loaded), 20, replace=False)
    fz[where] += 800.0
    clean, count = despike(fz.astype(np.float32), 7, 6.0)
    assert 20 <= count <= 40, count
    assert np.all(np.abs(clean[where] - 1000.0) < 150.0)


def test_gps_noise_on_straight_track_makes_no_curve():
    """DGPS noise (0.35 m per fix at 10 Hz) on straight track, fixes lost for the last
    600 m: the curvature must be significant to be used, so the extrapolation stays
    about as good as the straight line (a review: two chord headings made a curve of
    the noise, 14 m median and 55 m worst at the end of the outage).
    """
    from pathlib import Path

    from trispec.ingest.readers import BadLines, LogTable
    from trispec.pipeline.sync import _position

    v = 25.0
    t = np.arange(0, 80.0, 0.1)
    s = v * t
    ends = []
    for seed in range(10):
        rng = np.random.default_rng(seed)
        c, sn = np.cos(0.2), np.sin(0.2)                 # a straight line at 11 degrees
        x = 150_000 + c * s + rng.normal(0, 0.35, len(s))
        y = 460_000 + sn * s + rng.normal(0, 0.35, len(s))
        lost = s > s[-1] - 600.0
        fix = np.where(lost, 0, 2)
        gps = LogTable(Path("wissel.gpslog"), "gps",
                       T0_NS + np.rint(t * 1e9).astype(np.int64),
                       {"rd_x_m": np.where(lost, np.nan, x), "rd_y_m": np.where(lost, np.nan, y),
                        "fix": fix, "switch": 0 * fix},
                       np.arange(1, len(t) + 1), len(t), False, BadLines())
        odo_t = T0_NS + np.rint(np.arange(0, 80.0, 0.01) * 1e9).astype(np.int64)
        pos = _position(gps, odo_t, v * np.arange(0, 80.0, 0.01), T0_NS, Config(), [])
        px, py, _ = pos.at(np.array([s[-1]]))
        true_x, true_y = 150_000 + c * s[-1], 460_000 + sn * s[-1]
        ends.append(float(np.hypot(px[0] - true_x, py[0] - true_y)))
    assert np.median(ends) < 8.0, ends
    assert max(ends) < 30.0, ends


@pytest.mark.parametrize("share, late", [(0.2, 0.6), (0.3, 0.0), (0.02, 0.6), (0.0, 0.6)])
def test_the_period_is_not_stretched_by_lost_lines(share, late):
    """The median over 256-sample spans counted samples, not periods: with 2 % of the
    lines lost it was 2 % long, with 20 % in bursts 2.5 % (the first fix still 0.56 %:
    spans with many lost lines were rounded to one period too few).
    """
    from trispec.pipeline.sync import steady_period_ns

    rng = np.random.default_rng(int(share * 100) + 1)
    n, period = 60_000, 10e6
    keep = np.ones(n, bool)
    starts = rng.choice(n - 20, int(share * n / 4), replace=False)
    for a, m in zip(starts, rng.integers(1, 8, len(starts)), strict=True):
        keep[a:a + m] = False
    idx = np.flatnonzero(keep)
    t = T0_NS + np.rint((idx + rng.uniform(0, late, len(idx))) * period).astype(np.int64)
    # stamps written to the microsecond (a log whose every stamp is a whole 10 ms is
    # read as 10 ms stamps: then lost lines and a period off the tick grid cannot be
    # told apart, and the spans in samples are taken, see steady_period_ns)
    t += rng.integers(0, 2, len(t)) * 1000
    assert abs(steady_period_ns(t) / period - 1) < 2e-5


@pytest.mark.parametrize("rate_hz, res_ns", [(229.5, 1_000_000), (262.8, 1_000_000),
                                             (303.5, 1_000_000), (185.0, 1_000_000),
                                             (70.0, 10_000_000), (42.0, 10_000_000)])
def test_coarse_stamps_off_the_tick_grid_keep_their_period(rate_hz, res_ns):
    """Millisecond stamps at 263 Hz: the single steps say 3 ms and the spans counted in
    periods locked onto 9 periods per 8 samples, 11-30 % short (a review); 10 ms stamps
    of a 70 Hz log are perfectly coherent on 10 ms.  The spans in samples are taken.
    """
    from trispec.pipeline.sync import steady_period_ns

    rng = np.random.default_rng(5)
    period = 1e9 / rate_hz
    rel = np.arange(int(300 * rate_hz)) * period + rng.uniform(0, 0.3 * res_ns,
                                                               int(300 * rate_hz))
    t = T0_NS + (np.floor(rel / res_ns).astype(np.int64) * res_ns)   # T0 on every grid
    assert abs(steady_period_ns(t) / period - 1) < 2e-3


def test_a_rate_change_without_a_gap_counts_no_lost_lines():
    """200 Hz then 250 Hz with no gap: the phase window across the change is coherent
    on one side only, and must not count every 4th step as a lost line (a review).
    """
    from trispec.pipeline.sync import sample_index

    a = np.arange(4000) * 5e6
    b = a[-1] + np.arange(1, 4001) * 4e6
    t = (T0_NS + np.concatenate([a, b])).astype(np.int64)
    k = sample_index(t, 5e6)
    assert np.count_nonzero(np.diff(k[:4000]) != 1) == 0
    assert np.count_nonzero(np.diff(k) >= 2) == 0


def test_short_even_logs_count_their_lost_lines():
    from trispec.pipeline.sync import sample_index

    for n in (200, 240):
        idx = np.delete(np.arange(n + 6), [50, 51, 100, 150, 170, 190])
        t = (T0_NS + idx * 5_000_000).astype(np.int64)
        assert np.array_equal(sample_index(t, 5e6), idx - idx[0])


def test_the_curve_ending_in_a_transition_is_not_bent_the_other_way():
    """An arc, a 100 m transition curve and a straight from 200 m before the last fix:
    the cubic's end curvature overshot through zero (2-3 x worse than the plain arc, a
    review); clamped between 0 and the arc's, the extrapolation stays near the straight.
    """
    v, r = 25.0, 800.0
    t = np.arange(0, 100.0, 0.1)
    s = v * t
    s_lost = s[-1] - 600.0
    s1 = s_lost - 300.0                               # the arc ends, the clothoid begins
    s2 = s1 + 100.0                                   # the straight begins
    kappa = np.where(s < s1, 1 / r, np.where(s < s2, (s2 - s) / (s2 - s1) / r, 0.0))
    ds = np.diff(s, prepend=s[0])
    th = np.cumsum(kappa * ds)
    x = 150_000 + np.cumsum(np.cos(th) * ds)
    y = 460_000 + np.cumsum(np.sin(th) * ds)
    lost = s > s_lost
    rng = np.random.default_rng(3)
    pos = _position_with_outage(t, x, y, lost, v, x + rng.normal(0, 0.3, len(x)),
                                y + rng.normal(0, 0.3, len(y)))
    px, py, _ = pos.at(s[lost])
    err = np.hypot(px - x[lost], py - y[lost])
    # the plain arc of the last 300 m gave ~50 m here, the unclamped cubic ~115 m
    assert err.max() < 40.0, err.max()
